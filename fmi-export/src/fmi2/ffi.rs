//! The FMI 2.0 part of the C boundary: what only FMI 2.0 has (its logger callback,
//! `fmi2Instantiate`, the status queries, input and output derivatives, `fmi2DoStep`, the
//! event info) and the instance's [`crate::entry::FrontEnd`] implementation. Everything both versions
//! share, with the pointer rules, is in [`crate::entry`]; [`crate::export_fmi2!`] emits the
//! `#[no_mangle]` symbols that call these, once per shared library.

#![allow(clippy::missing_safety_doc)]

use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;

use crate::entry::{self, FrontEnd, null_argument, severity_status, with_instance};
use crate::instance::{Instance, Snapshot, Status};
use crate::logger::{Severity, Sink, to_c_string};
use crate::model::Model;
use crate::model_exchange::{EventInfo, ModelExchange};
use crate::registry::{c_str, register_component};
use crate::state_abi::SavesStates;
use crate::state_machine::Call;
use crate::state_machine_me::Interface;
use crate::variables::ModelDescription;

// fmi2GetBoolean converts on the way with `From<bool> for fmi2Boolean`, which gives these.
const _: () = assert!(fmi2True == 1 && fmi2False == 0);

/// Calls the importer's logger with the message as a "%s" argument.
struct CallbackSink {
    logger: fmi2CallbackLogger,
    environment: fmi2ComponentEnvironment,
    instance_name: std::ffi::CString,
}

// SAFETY: the environment pointer is only passed back to the importer's own logger;
// FMI 2.0 lets an instance be used from one thread at a time, whichever it is.
unsafe impl Send for CallbackSink {}

impl Sink for CallbackSink {
    fn emit(&self, severity: Severity, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: all strings are valid NUL-terminated C strings that outlive the call;
        // the message is an argument of a constant "%s" format, never a format itself.
        unsafe {
            logger(
                self.environment,
                self.instance_name.as_ptr(),
                severity_status(severity),
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

impl<M: ModelExchange> FrontEnd for Instance<M> {
    type Model = M;
    const VALUE_ARGUMENTS: &'static str = "vr or value";

    #[inline]
    fn core(&mut self) -> &mut Instance<M> {
        self
    }
    #[inline]
    fn check_configured(&mut self, _function: &str) -> Result<(), Status> {
        Ok(())
    }
    #[inline]
    fn admit(&mut self, call: Call, function: &str) -> Result<(), Status> {
        self.enter(call, function)
    }
    fn reset(&mut self) -> Status {
        Instance::reset(self)
    }
}

impl<M: Model> SavesStates for Instance<M> {
    type Saved = Snapshot<M>;
    const STATE_ARGUMENT: &'static str = "FMUstate";
    const SIZE_FUNCTION: &'static str = "fmi2SerializedFMUstateSize";

    fn check_state_call(&mut self, function: &str) -> Result<(), Status> {
        self.check_fmu_state_call(function)
    }
    fn save(&mut self) -> Result<Snapshot<M>, Status> {
        self.get_fmu_state()
    }
    fn save_into(&mut self, saved: &mut Snapshot<M>) -> Status {
        self.update_fmu_state(saved)
    }
    fn restore(&mut self, saved: &Snapshot<M>) -> Status {
        self.set_fmu_state(saved)
    }
    fn serialize(&self, saved: &Snapshot<M>) -> Vec<u8> {
        Instance::serialize(self, saved)
    }
    fn deserialize(&mut self, bytes: &[u8]) -> Result<Snapshot<M>, Status> {
        Instance::deserialize(self, bytes)
    }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: ModelExchange>(
    description: &'static ModelDescription<M::Slot>,
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    _resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-null pointer to the importer's callback struct.
        let functions = unsafe { *functions };
        // SAFETY: NUL-terminated strings or null.
        let name = unsafe { c_str(instance_name) };
        let sink = CallbackSink {
            logger: functions.logger,
            environment: functions.componentEnvironment,
            instance_name: to_c_string(name.unwrap_or("?")),
        };
        let refuse = |message: String| {
            sink.emit(Severity::Error, "logStatusError", &message);
            std::ptr::null_mut()
        };
        let Some(name) = name.filter(|n| !n.is_empty()) else {
            return refuse("fmi2Instantiate: instanceName is null or empty".into());
        };
        let interface = match fmu_type {
            t if t == fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            t if t == fmi2Type_fmi2ModelExchange && description.model_exchange => {
                Interface::ModelExchange
            }
            _ => {
                return refuse(format!(
                    "fmi2Instantiate: {name}: fmuType {fmu_type} is neither fmi2ModelExchange ({}) nor fmi2CoSimulation ({}) as {} offers them",
                    fmi2Type_fmi2ModelExchange,
                    fmi2Type_fmi2CoSimulation,
                    description.model_identifier
                ));
            }
        };
        // SAFETY: NUL-terminated string or null.
        let guid = unsafe { c_str(guid) };
        if guid != Some(description.guid.as_str()) {
            return refuse(format!(
                "fmi2Instantiate: {name}: GUID {} does not match this binary's {} (modelDescription.xml and binary are from different builds)",
                guid.unwrap_or("(null)"),
                description.guid
            ));
        }
        let instance = Instance::<M>::with_interface(
            description,
            interface,
            &super::FUNCTION_NAMES,
            Box::new(sink),
            logging_on != 0,
        );
        register_component(instance) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// fmi2GetStatus/GetRealStatus/...: only fmi2LastSuccessfulTime (Real) and fmi2Terminated
/// (Boolean, always false) are available; the rest answer fmi2Discard, as the standard asks.
pub unsafe fn get_status<M: ModelExchange, T>(
    c: fmi2Component,
    function: &'static str,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        with_instance::<Instance<M>>(c, function, |inst| {
            if let Err(s) = inst.enter_status_call(function) {
                return s;
            }
            if value.is_null() {
                return null_argument(inst, function, "value");
            }
            match answer(inst, kind) {
                Some(v) => {
                    *value = v;
                    Status::Ok
                }
                None => {
                    inst.warn(&format!(
                        "{function}: status kind {kind} is not available from this FMU"
                    ));
                    Status::Discard
                }
            }
        })
    }
}

pub unsafe fn new_discrete_states<M: ModelExchange>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let given = !event_info.is_null();
    unsafe {
        entry::new_discrete_states::<Instance<M>>(
            c,
            "fmi2NewDiscreteStates",
            "fmi2EventInfo",
            given,
            |info| *event_info = to_fmi_event_info(info),
        )
    }
}

fn to_fmi_event_info(info: &EventInfo) -> fmi2EventInfo {
    fmi2EventInfo {
        newDiscreteStatesNeeded: info.new_discrete_states_needed.into(),
        terminateSimulation: info.terminate_simulation.into(),
        nominalsOfContinuousStatesChanged: info.nominals_of_continuous_states_changed.into(),
        valuesOfContinuousStatesChanged: info.values_of_continuous_states_changed.into(),
        nextEventTimeDefined: info.next_event_time.is_some().into(),
        nextEventTime: info.next_event_time.unwrap_or(0.0),
    }
}

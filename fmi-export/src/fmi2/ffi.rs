//! The C boundary: the only `unsafe` code of the project.
//!
//! Each generic function here converts the C arguments (null checks, pointer + length
//! to slices), looks the instance up, and calls the safe method of [`Instance`] inside
//! `catch_unwind`, so that no panic crosses into the importer. [`crate::export_fmu!`]
//! emits the `#[no_mangle]` symbols that call these, once per shared library.
//!
//! Pointer rules (decided where the standard requires valid pointers): a component or an
//! in-memory FMU state is only dereferenced if this library allocated it and has not
//! freed it: two registries of live addresses (with the model type they hold) are checked
//! before any dereference. A null, foreign, freed or double-freed component returns
//! fmi2Error without logging (there is no logger to reach) and without touching its
//! memory; a stale state is refused with a message. Null array arguments with a non-zero
//! count are an error; with a zero count they are fine.

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi2::*;

use crate::instance::{Instance, Snapshot, Status};
use crate::logger::{Severity, Sink, to_c_string};
use crate::model::Model;
use crate::model_exchange::{EventInfo, ModelExchange};
use crate::registry::{
    c_str, component, free_component, panic_message, register_component, slice, slice_mut,
};
use crate::state_abi::{self, SavesStates};
use crate::state_machine::Call;
use crate::state_machine_me::Interface;
use crate::variables::ModelDescription;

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
        let status = match severity {
            Severity::Ok => fmi2Status_fmi2OK,
            Severity::Warning => fmi2Status_fmi2Warning,
            Severity::Discard => fmi2Status_fmi2Discard,
            Severity::Error => fmi2Status_fmi2Error,
            Severity::Fatal => fmi2Status_fmi2Fatal,
        };
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: all strings are valid NUL-terminated C strings that outlive the call;
        // the message is an argument of a constant "%s" format, never a format itself.
        unsafe {
            logger(
                self.environment,
                self.instance_name.as_ptr(),
                status,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            );
        }
    }
}

fn to_fmi(status: Status) -> fmi2Status {
    match status {
        Status::Ok => fmi2Status_fmi2OK,
        Status::Warning => fmi2Status_fmi2Warning,
        Status::Discard => fmi2Status_fmi2Discard,
        Status::Error => fmi2Status_fmi2Error,
        Status::Fatal => fmi2Status_fmi2Fatal,
    }
}

/// Resolves a component to its instance, or None unless it is live (nothing is read from
/// a pointer that is not).
unsafe fn instance<'a, M: Model>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    // SAFETY: FMI 2.0 lets one thread at a time use an instance.
    unsafe { component::<Instance<M>>(c) }
}

/// Runs `f` on the instance behind `c`, catching panics. A fatal instance refuses all.
unsafe fn with_instance<M: Model>(
    c: fmi2Component,
    function: &str,
    f: impl FnOnce(&mut Instance<M>) -> Status,
) -> fmi2Status {
    // SAFETY: forwarded contract of `instance`.
    let Some(instance) = (unsafe { instance::<M>(c) }) else {
        return fmi2Status_fmi2Error;
    };
    if instance.state == crate::state_machine::FmiState::Fatal {
        return fmi2Status_fmi2Fatal;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *instance))) {
        Ok(status) => to_fmi(status),
        Err(payload) => {
            let message = format!("{function}: internal error: {}", panic_message(&*payload));
            to_fmi(instance.fatal(&message))
        }
    }
}

fn null_argument<M: Model>(instance: &mut Instance<M>, function: &str, what: &str) -> Status {
    instance.fail(&format!("{function}: {what} is a null pointer"))
}

pub fn get_types_platform() -> *const c_char {
    fmi2TypesPlatform.as_ptr() as *const c_char
}

pub fn get_version() -> *const c_char {
    fmi2Version.as_ptr() as *const c_char
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: Model>(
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
        let instance =
            Instance::<M>::with_interface(description, interface, Box::new(sink), logging_on != 0);
        register_component(instance) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// Frees a live instance; a null, foreign, freed or double-freed pointer is ignored
/// (fmi2FreeInstance returns nothing) without being read.
pub unsafe fn free_instance<M: Model>(c: fmi2Component) {
    free_component::<Instance<M>>(c);
}

pub unsafe fn set_debug_logging<M: Model>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    const F: &str = "fmi2SetDebugLogging";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            let Some(names) = slice(categories, n) else {
                return null_argument(inst, F, "categories");
            };
            let mut parsed = Vec::with_capacity(names.len());
            for &p in names {
                match c_str(p) {
                    Some(s) => parsed.push(s),
                    None => return null_argument(inst, F, "a category name"),
                }
            }
            inst.set_debug_logging(logging_on != 0, &parsed)
        })
    }
}

pub unsafe fn setup_experiment<M: Model>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2SetupExperiment", |inst| {
            inst.setup_experiment(start_time, (stop_time_defined != 0).then_some(stop_time))
        })
    }
}

pub unsafe fn enter_initialization_mode<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2EnterInitializationMode", |i| {
            i.enter_initialization_mode()
        })
    }
}

pub unsafe fn exit_initialization_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2ExitInitializationMode", |i| i.exit_initialization()) }
}

pub unsafe fn terminate<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2Terminate", |i| i.terminate()) }
}

pub unsafe fn reset<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2Reset", |i| i.reset()) }
}

/// Shared shape of the fmi2Get* functions: the instance writes straight into the C array
/// (Booleans converted on the way by `From<bool> for fmi2Boolean`), so nothing is allocated.
unsafe fn get<M: Model, C>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *mut C,
    read: impl FnOnce(&mut Instance<M>, &[u32], &mut [C]) -> Status,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                return null_argument(inst, function, "vr or value");
            };
            read(inst, vrs, out)
        })
    }
}

pub unsafe fn get_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut fmi2Real,
) -> fmi2Status {
    unsafe { get::<M, _>(c, "fmi2GetReal", vr, nvr, value, |i, v, o| i.get_real(v, o)) }
}

pub unsafe fn get_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe {
        get::<M, _>(c, "fmi2GetInteger", vr, nvr, value, |i, v, o| {
            i.get_integer(v, o)
        })
    }
}

pub unsafe fn get_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    const _: () = assert!(fmi2True == 1 && fmi2False == 0); // what From<bool> for i32 gives
    unsafe {
        get::<M, _>(c, "fmi2GetBoolean", vr, nvr, value, |i, v, o| {
            i.get_boolean(v, o)
        })
    }
}

pub unsafe fn get_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe {
        get::<M, _>(c, "fmi2GetString", vr, nvr, value, |i, v, _| {
            i.get_string(v)
        })
    }
}

/// Shared shape of the fmi2Set* functions.
unsafe fn set<M: Model, C: Copy>(
    c: fmi2Component,
    function: &'static str,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const C,
    write: impl FnOnce(&mut Instance<M>, &[u32], &[C]) -> Status,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
            let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, nvr)) else {
                return null_argument(inst, function, "vr or value");
            };
            write(inst, vrs, values)
        })
    }
}

pub unsafe fn set_real<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const fmi2Real,
) -> fmi2Status {
    unsafe { set::<M, f64>(c, "fmi2SetReal", vr, nvr, value, |i, v, x| i.set_real(v, x)) }
}

pub unsafe fn set_integer<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const fmi2Integer,
) -> fmi2Status {
    unsafe {
        set::<M, i32>(c, "fmi2SetInteger", vr, nvr, value, |i, v, x| {
            i.set_integer(v, x)
        })
    }
}

pub unsafe fn set_boolean<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const fmi2Boolean,
) -> fmi2Status {
    unsafe {
        set::<M, fmi2Boolean>(c, "fmi2SetBoolean", vr, nvr, value, |i, v, x| {
            i.set_boolean(v, x)
        })
    }
}

pub unsafe fn set_string<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    unsafe {
        set::<M, fmi2String>(c, "fmi2SetString", vr, nvr, value, |i, v, _| {
            i.set_string(v)
        })
    }
}

pub unsafe fn set_real_input_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    order: *const fmi2Integer,
    value: *const fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2SetRealInputDerivatives";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            let (Some(vrs), Some(orders), Some(values)) =
                (slice(vr, nvr), slice(order, nvr), slice(value, nvr))
            else {
                return null_argument(inst, F, "vr, order or value");
            };
            inst.set_real_input_derivatives(vrs, orders, values)
        })
    }
}

pub unsafe fn get_real_output_derivatives<M: Model>(
    c: fmi2Component,
    vr: *const u32,
    nvr: usize,
    order: *const fmi2Integer,
    value: *mut fmi2Real,
) -> fmi2Status {
    const F: &str = "fmi2GetRealOutputDerivatives";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            let (Some(vrs), Some(orders), Some(values)) =
                (slice(vr, nvr), slice(order, nvr), slice_mut(value, nvr))
            else {
                return null_argument(inst, F, "vr, order or value");
            };
            inst.get_real_output_derivatives(vrs, orders, values)
        })
    }
}

pub unsafe fn do_step<M: Model>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2DoStep", |i| i.do_step(t, h)) }
}

pub unsafe fn cancel_step<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2CancelStep", |i| {
            i.fail("fmi2CancelStep: no step is in progress (fmi2DoStep runs synchronously)")
        })
    }
}

pub unsafe fn get_directional_derivative<M: Model>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2GetDirectionalDerivative", |i| {
            i.get_directional_derivative()
        })
    }
}

/// fmi2GetStatus/GetRealStatus/...: only fmi2LastSuccessfulTime (Real) and fmi2Terminated
/// (Boolean, always false) are available; the rest answer fmi2Discard, as the standard asks.
pub unsafe fn get_status<M: Model, T>(
    c: fmi2Component,
    function: &'static str,
    kind: fmi2StatusKind,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>, fmi2StatusKind) -> Option<T>,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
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
    fn fail(&mut self, message: &str) -> Status {
        Instance::fail(self, message)
    }
}

pub unsafe fn get_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2GetFMUstate";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::get(inst, F, state)) }
}

pub unsafe fn set_fmu_state<M: Model>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2SetFMUstate";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::set(inst, F, state)) }
}

pub unsafe fn free_fmu_state<M: Model>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    const F: &str = "fmi2FreeFMUstate";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::free(inst, F, state)) }
}

pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializedFMUstateSize";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::size(inst, F, state, size)) }
}

pub unsafe fn serialize_fmu_state<M: Model>(
    c: fmi2Component,
    state: fmi2FMUstate,
    bytes: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    const F: &str = "fmi2SerializeFMUstate";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            state_abi::serialize(inst, F, state, bytes as *mut u8, size)
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: Model>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    const F: &str = "fmi2DeSerializeFMUstate";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            state_abi::deserialize(inst, F, bytes as *const u8, size, state)
        })
    }
}

// ---- Model Exchange (semantics section 10) ----

pub unsafe fn enter_event_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2EnterEventMode", |i| i.enter_event_mode()) }
}

pub unsafe fn new_discrete_states<M: ModelExchange>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    const F: &str = "fmi2NewDiscreteStates";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            if let Err(s) = inst.enter(Call::NewDiscreteStates, F) {
                return s;
            }
            if event_info.is_null() {
                return null_argument(inst, F, "fmi2EventInfo");
            }
            match inst.new_discrete_states() {
                Ok(info) => {
                    *event_info = to_fmi_event_info(&info);
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

fn to_fmi_bool(b: bool) -> fmi2Boolean {
    fmi2Boolean::from(b)
}

fn to_fmi_event_info(info: &EventInfo) -> fmi2EventInfo {
    fmi2EventInfo {
        newDiscreteStatesNeeded: to_fmi_bool(info.new_discrete_states_needed),
        terminateSimulation: to_fmi_bool(info.terminate_simulation),
        nominalsOfContinuousStatesChanged: to_fmi_bool(info.nominals_of_continuous_states_changed),
        valuesOfContinuousStatesChanged: to_fmi_bool(info.values_of_continuous_states_changed),
        nextEventTimeDefined: to_fmi_bool(info.next_event_time.is_some()),
        nextEventTime: info.next_event_time.unwrap_or(0.0),
    }
}

pub unsafe fn enter_continuous_time_mode<M: ModelExchange>(c: fmi2Component) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, "fmi2EnterContinuousTimeMode", |i| {
            i.enter_continuous_time_mode()
        })
    }
}

pub unsafe fn completed_integrator_step<M: ModelExchange>(
    c: fmi2Component,
    _no_set_fmu_state_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    const F: &str = "fmi2CompletedIntegratorStep";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            if let Err(s) = inst.enter(Call::CompletedIntegratorStep, F) {
                return s;
            }
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return null_argument(inst, F, "enterEventMode or terminateSimulation");
            }
            match inst.completed_integrator_step() {
                Ok((event, terminate)) => {
                    *enter_event_mode = to_fmi_bool(event);
                    *terminate_simulation = to_fmi_bool(terminate);
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn set_time<M: ModelExchange>(c: fmi2Component, time: fmi2Real) -> fmi2Status {
    unsafe { with_instance::<M>(c, "fmi2SetTime", |i| i.set_time(time)) }
}

pub unsafe fn set_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *const fmi2Real,
    nx: usize,
) -> fmi2Status {
    const F: &str = "fmi2SetContinuousStates";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            if let Err(s) = inst.enter(Call::SetContinuousStates, F) {
                return s;
            }
            match slice(x, nx) {
                Some(states) => inst.set_continuous_states(states),
                None => null_argument(inst, F, "x"),
            }
        })
    }
}

/// Shared shape of the getters of state- or indicator-sized arrays: the instance writes
/// straight into the C array.
unsafe fn get_array<M: ModelExchange>(
    c: fmi2Component,
    function: &'static str,
    call: Call,
    out: *mut fmi2Real,
    n: usize,
    read: impl FnOnce(&mut Instance<M>, &mut [f64]) -> Status,
) -> fmi2Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
            if let Err(s) = inst.enter(call, function) {
                return s;
            }
            match slice_mut(out, n) {
                Some(values) => read(inst, values),
                None => null_argument(inst, function, "the array"),
            }
        })
    }
}

pub unsafe fn get_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    x: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        get_array::<M>(
            c,
            "fmi2GetContinuousStates",
            Call::GetContinuousStates,
            x,
            nx,
            |i, v| i.get_continuous_states(v),
        )
    }
}

pub unsafe fn get_derivatives<M: ModelExchange>(
    c: fmi2Component,
    derivatives: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        get_array::<M>(
            c,
            "fmi2GetDerivatives",
            Call::GetContinuousStates,
            derivatives,
            nx,
            |i, v| i.get_derivatives(v),
        )
    }
}

pub unsafe fn get_event_indicators<M: ModelExchange>(
    c: fmi2Component,
    indicators: *mut fmi2Real,
    ni: usize,
) -> fmi2Status {
    unsafe {
        get_array::<M>(
            c,
            "fmi2GetEventIndicators",
            Call::GetContinuousStates,
            indicators,
            ni,
            |i, v| i.get_event_indicators(v),
        )
    }
}

pub unsafe fn get_nominals_of_continuous_states<M: ModelExchange>(
    c: fmi2Component,
    nominals: *mut fmi2Real,
    nx: usize,
) -> fmi2Status {
    unsafe {
        get_array::<M>(
            c,
            "fmi2GetNominalsOfContinuousStates",
            Call::GetNominalsOfContinuousStates,
            nominals,
            nx,
            |i, v| i.get_nominals_of_continuous_states(v),
        )
    }
}

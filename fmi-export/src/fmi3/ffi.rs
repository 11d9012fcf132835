//! The FMI 3.0 C boundary: each function converts the C arguments, looks the instance up
//! in the shared registry (an FMI 2.0 component passed here is refused as foreign) and
//! calls the safe method of [`Instance3`] inside `catch_unwind`. The pointer rules are
//! those of the FMI 2.0 front end (`crate::fmi2::ffi`).

#![allow(clippy::missing_safety_doc)]

use std::ffi::c_char;
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi3::*;

use super::instance::{Descriptions, Instance3};
use crate::instance::Status;
use crate::logger::{Severity, Sink, to_c_string};
use crate::model_exchange::ModelExchange;
use crate::registry::{
    c_str, component, free_component, panic_message, register_component, slice, slice_mut,
};
use crate::state_abi;
use crate::state_machine::FmiState;
use crate::state_machine_me::Interface;

/// Calls the importer's logMessage.
struct CallbackSink {
    log_message: fmi3LogMessageCallback,
    environment: fmi3InstanceEnvironment,
}

// SAFETY: the environment pointer is only passed back to the importer's own callback;
// FMI 3.0 lets an instance be used from one thread at a time, whichever it is.
unsafe impl Send for CallbackSink {}

impl Sink for CallbackSink {
    fn emit(&self, severity: Severity, category: &str, message: &str) {
        let Some(log_message) = self.log_message else {
            return;
        };
        let status = match severity {
            Severity::Ok => fmi3Status_fmi3OK,
            Severity::Warning => fmi3Status_fmi3Warning,
            Severity::Discard => fmi3Status_fmi3Discard,
            Severity::Error => fmi3Status_fmi3Error,
            Severity::Fatal => fmi3Status_fmi3Fatal,
        };
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: valid NUL-terminated strings that outlive the call (FMI 3.0 passes the
        // message itself, no format).
        unsafe {
            log_message(
                self.environment,
                status,
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
}

fn to_fmi(status: Status) -> fmi3Status {
    match status {
        Status::Ok => fmi3Status_fmi3OK,
        Status::Warning => fmi3Status_fmi3Warning,
        Status::Discard => fmi3Status_fmi3Discard,
        Status::Error => fmi3Status_fmi3Error,
        Status::Fatal => fmi3Status_fmi3Fatal,
    }
}

/// Runs `f` on the instance behind `c`, catching panics. A fatal instance refuses all.
unsafe fn with_instance<M: ModelExchange>(
    c: fmi3Instance,
    function: &str,
    f: impl FnOnce(&mut Instance3<M>) -> Status,
) -> fmi3Status {
    // SAFETY: FMI 3.0 lets one thread at a time use an instance.
    let Some(instance) = (unsafe { component::<Instance3<M>>(c) }) else {
        return fmi3Status_fmi3Error;
    };
    if instance.inner.state == FmiState::Fatal {
        return fmi3Status_fmi3Fatal;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *instance))) {
        Ok(status) => to_fmi(status),
        Err(payload) => {
            let message = format!("{function}: internal error: {}", panic_message(&*payload));
            to_fmi(instance.inner.fatal(&message))
        }
    }
}

/// As [`with_instance`], for the calls configuration mode does not allow.
unsafe fn with_configured<M: ModelExchange>(
    c: fmi3Instance,
    function: &str,
    f: impl FnOnce(&mut Instance3<M>) -> Status,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
            match inst.check_not_configuring(function) {
                Ok(()) => f(inst),
                Err(s) => s,
            }
        })
    }
}

fn null_argument<M: ModelExchange>(inst: &mut Instance3<M>, function: &str, what: &str) -> Status {
    inst.inner
        .fail(&format!("{function}: {what} is a null pointer"))
}

pub fn get_version() -> *const c_char {
    fmi3Version.as_ptr() as *const c_char
}

/// What both instantiation functions share.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: ModelExchange>(
    function: &str,
    interface: Interface,
    descriptions: Descriptions<M>,
    default_n: usize,
    token: &str,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let result = catch_unwind(AssertUnwindSafe(|| {
        let sink = CallbackSink {
            log_message,
            environment,
        };
        let refuse = |message: String| {
            sink.emit(Severity::Error, "logStatusError", &message);
            std::ptr::null_mut()
        };
        // SAFETY: NUL-terminated strings or null.
        let Some(name) = (unsafe { c_str(instance_name) }).filter(|n| !n.is_empty()) else {
            return refuse(format!("{function}: instanceName is null or empty"));
        };
        // SAFETY: as above.
        let given = unsafe { c_str(instantiation_token) };
        if given != Some(token) {
            return refuse(format!(
                "{function}: {name}: instantiationToken {} does not match this binary's {token} (modelDescription.xml and binary are from different builds)",
                given.unwrap_or("(null)")
            ));
        }
        if event_mode_used {
            return refuse(format!(
                "{function}: {name}: eventModeUsed = true, but this FMU has no event mode in Co-Simulation (hasEventMode=false)"
            ));
        }
        if interface == Interface::ModelExchange && !descriptions(default_n).model_exchange {
            return refuse(format!(
                "{function}: {name}: this FMU offers no Model Exchange"
            ));
        }
        let instance = Instance3::<M>::new(
            descriptions,
            default_n,
            interface,
            Box::new(sink),
            logging_on,
        );
        register_component(instance) as fmi3Instance
    }));
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: ModelExchange>(c: fmi3Instance) {
    free_component::<Instance3<M>>(c);
}

pub unsafe fn set_debug_logging<M: ModelExchange>(
    c: fmi3Instance,
    logging_on: fmi3Boolean,
    n: usize,
    categories: *const fmi3String,
) -> fmi3Status {
    const F: &str = "fmi3SetDebugLogging";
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
            inst.inner.set_debug_logging(logging_on, &parsed)
        })
    }
}

pub unsafe fn enter_configuration_mode<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, "fmi3EnterConfigurationMode", |i| {
            i.enter_configuration_mode()
        })
    }
}

pub unsafe fn exit_configuration_mode<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, "fmi3ExitConfigurationMode", |i| {
            i.exit_configuration_mode()
        })
    }
}

pub unsafe fn enter_initialization_mode<M: ModelExchange>(
    c: fmi3Instance,
    _tolerance_defined: fmi3Boolean,
    _tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3Boolean,
    stop_time: fmi3Float64,
) -> fmi3Status {
    unsafe {
        with_configured::<M>(c, "fmi3EnterInitializationMode", |i| {
            match i
                .inner
                .setup_experiment(start_time, stop_time_defined.then_some(stop_time))
            {
                Status::Ok => i.inner.enter_initialization_mode(),
                s => s,
            }
        })
    }
}

pub unsafe fn exit_initialization_mode<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_configured::<M>(c, "fmi3ExitInitializationMode", |i| {
            i.inner.exit_initialization()
        })
    }
}

pub unsafe fn terminate<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe { with_configured::<M>(c, "fmi3Terminate", |i| i.inner.terminate()) }
}

pub unsafe fn reset<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe { with_instance::<M>(c, "fmi3Reset", |i| i.reset()) }
}

/// Shared shape of the fmi3Get* functions of the types the FMU has.
pub unsafe fn get<M: ModelExchange, C>(
    c: fmi3Instance,
    function: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut C,
    n_values: usize,
    read: impl FnOnce(&mut Instance3<M>, &[u32], &mut [C]) -> Status,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, n_values)) else {
                return null_argument(inst, function, "valueReferences or values");
            };
            read(inst, vrs, out)
        })
    }
}

/// Shared shape of the fmi3Set* functions of the types the FMU has.
pub unsafe fn set<M: ModelExchange, C>(
    c: fmi3Instance,
    function: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const C,
    n_values: usize,
    write: impl FnOnce(&mut Instance3<M>, &[u32], &[C]) -> Status,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, function, |inst| {
            let (Some(vrs), Some(values)) = (slice(vr, nvr), slice(value, n_values)) else {
                return null_argument(inst, function, "valueReferences or values");
            };
            write(inst, vrs, values)
        })
    }
}

/// fmi3Get*/fmi3Set* of a type the FMU has no variables of (`ty`): refused for any value
/// reference; no value is read or written.
pub unsafe fn other_type<M: ModelExchange>(
    c: fmi3Instance,
    function: &'static str,
    ty: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    unsafe {
        with_instance::<M>(c, function, |inst| match slice(vr, nvr) {
            Some(vrs) => inst.no_variables_of(function, ty, vrs),
            None => null_argument(inst, function, "valueReferences"),
        })
    }
}

/// A function of a capability the FMU does not declare (clocks, scheduled execution,
/// variable dependencies, directional and adjoint derivatives, event mode in Co-Simulation).
pub unsafe fn unsupported<M: ModelExchange>(
    c: fmi3Instance,
    function: &'static str,
    why: &'static str,
) -> fmi3Status {
    unsafe { with_instance::<M>(c, function, |i| i.inner.fail(&format!("{function}: {why}"))) }
}

#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: ModelExchange>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3DoStep";
    unsafe {
        with_configured::<M>(c, F, |inst| {
            if event_handling_needed.is_null()
                || terminate_simulation.is_null()
                || early_return.is_null()
                || last_successful_time.is_null()
            {
                return null_argument(
                    inst,
                    F,
                    "eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime",
                );
            }
            let status = inst.inner.do_step(t, h);
            *event_handling_needed = false;
            *terminate_simulation = false;
            *early_return = false;
            *last_successful_time = inst.inner.time();
            status
        })
    }
}

pub unsafe fn get_output_derivatives<M: ModelExchange>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    const F: &str = "fmi3GetOutputDerivatives";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            let (Some(vrs), Some(orders), Some(out)) = (
                slice(vr, nvr),
                slice(orders, nvr),
                slice_mut(values, n_values),
            ) else {
                return null_argument(inst, F, "valueReferences, orders or values");
            };
            inst.get_output_derivatives(vrs, orders, out)
        })
    }
}

pub unsafe fn get_fmu_state<M: ModelExchange>(
    c: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3GetFMUState";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::get(inst, F, state)) }
}

pub unsafe fn set_fmu_state<M: ModelExchange>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    const F: &str = "fmi3SetFMUState";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::set(inst, F, state)) }
}

pub unsafe fn free_fmu_state<M: ModelExchange>(
    c: fmi3Instance,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3FreeFMUState";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::free(inst, F, state)) }
}

pub unsafe fn serialized_fmu_state_size<M: ModelExchange>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    const F: &str = "fmi3SerializedFMUStateSize";
    unsafe { with_instance::<M>(c, F, |inst| state_abi::size(inst, F, state, size)) }
}

pub unsafe fn serialize_fmu_state<M: ModelExchange>(
    c: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    const F: &str = "fmi3SerializeFMUState";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            state_abi::serialize(inst, F, state, bytes, size)
        })
    }
}

pub unsafe fn deserialize_fmu_state<M: ModelExchange>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    const F: &str = "fmi3DeserializeFMUState";
    unsafe {
        with_instance::<M>(c, F, |inst| {
            state_abi::deserialize(inst, F, bytes, size, state)
        })
    }
}

// ---- Model Exchange ----

pub unsafe fn enter_event_mode<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe { with_configured::<M>(c, "fmi3EnterEventMode", |i| i.inner.enter_event_mode()) }
}

pub unsafe fn enter_continuous_time_mode<M: ModelExchange>(c: fmi3Instance) -> fmi3Status {
    unsafe {
        with_configured::<M>(c, "fmi3EnterContinuousTimeMode", |i| {
            i.inner.enter_continuous_time_mode()
        })
    }
}

pub unsafe fn update_discrete_states<M: ModelExchange>(
    c: fmi3Instance,
    needs_update: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_defined: *mut fmi3Boolean,
    next_time: *mut fmi3Float64,
) -> fmi3Status {
    const F: &str = "fmi3UpdateDiscreteStates";
    unsafe {
        with_configured::<M>(c, F, |inst| {
            if [
                needs_update,
                terminate,
                nominals_changed,
                values_changed,
                next_defined,
            ]
            .iter()
            .any(|p| p.is_null())
                || next_time.is_null()
            {
                return null_argument(inst, F, "an output argument");
            }
            match inst.inner.new_discrete_states() {
                Ok(info) => {
                    *needs_update = info.new_discrete_states_needed;
                    *terminate = info.terminate_simulation;
                    *nominals_changed = info.nominals_of_continuous_states_changed;
                    *values_changed = info.values_of_continuous_states_changed;
                    *next_defined = info.next_event_time.is_some();
                    *next_time = info.next_event_time.unwrap_or(0.0);
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn completed_integrator_step<M: ModelExchange>(
    c: fmi3Instance,
    enter_event_mode: *mut fmi3Boolean,
    terminate: *mut fmi3Boolean,
) -> fmi3Status {
    const F: &str = "fmi3CompletedIntegratorStep";
    unsafe {
        with_configured::<M>(c, F, |inst| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return null_argument(inst, F, "enterEventMode or terminateSimulation");
            }
            match inst.inner.completed_integrator_step() {
                Ok((event, stop)) => {
                    *enter_event_mode = event;
                    *terminate = stop;
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

pub unsafe fn set_time<M: ModelExchange>(c: fmi3Instance, time: fmi3Float64) -> fmi3Status {
    unsafe { with_configured::<M>(c, "fmi3SetTime", |i| i.inner.set_time(time)) }
}

pub unsafe fn set_continuous_states<M: ModelExchange>(
    c: fmi3Instance,
    x: *const fmi3Float64,
    nx: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetContinuousStates";
    unsafe {
        with_configured::<M>(c, F, |inst| match slice(x, nx) {
            Some(states) => inst.inner.set_continuous_states(states),
            None => null_argument(inst, F, "continuousStates"),
        })
    }
}

/// Shared shape of the getters of state- or indicator-sized arrays.
unsafe fn get_array<M: ModelExchange>(
    c: fmi3Instance,
    function: &'static str,
    out: *mut fmi3Float64,
    n: usize,
    read: impl FnOnce(&mut crate::instance::Instance<M>, &mut [f64]) -> Status,
) -> fmi3Status {
    unsafe {
        with_configured::<M>(c, function, |inst| match slice_mut(out, n) {
            Some(values) => read(&mut inst.inner, values),
            None => null_argument(inst, function, "the array"),
        })
    }
}

pub unsafe fn get_continuous_states<M: ModelExchange>(
    c: fmi3Instance,
    x: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    unsafe {
        get_array::<M>(c, "fmi3GetContinuousStates", x, n, |i, v| {
            i.get_continuous_states(v)
        })
    }
}

pub unsafe fn get_derivatives<M: ModelExchange>(
    c: fmi3Instance,
    dx: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    unsafe {
        get_array::<M>(c, "fmi3GetContinuousStateDerivatives", dx, n, |i, v| {
            i.get_derivatives(v)
        })
    }
}

pub unsafe fn get_event_indicators<M: ModelExchange>(
    c: fmi3Instance,
    z: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    unsafe {
        get_array::<M>(c, "fmi3GetEventIndicators", z, n, |i, v| {
            i.get_event_indicators(v)
        })
    }
}

pub unsafe fn get_nominals_of_continuous_states<M: ModelExchange>(
    c: fmi3Instance,
    nominals: *mut fmi3Float64,
    n: usize,
) -> fmi3Status {
    unsafe {
        get_array::<M>(
            c,
            "fmi3GetNominalsOfContinuousStates",
            nominals,
            n,
            |i, v| i.get_nominals_of_continuous_states(v),
        )
    }
}

/// Shared shape of the two counts (after configuration, the current dimension's).
unsafe fn get_count<M: ModelExchange>(
    c: fmi3Instance,
    function: &'static str,
    out: *mut usize,
    count: impl FnOnce(&crate::instance::Instance<M>) -> usize,
) -> fmi3Status {
    unsafe {
        with_configured::<M>(c, function, |inst| {
            if out.is_null() {
                return null_argument(inst, function, "the count");
            }
            *out = count(&inst.inner);
            Status::Ok
        })
    }
}

pub unsafe fn get_number_of_event_indicators<M: ModelExchange>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe {
        get_count::<M>(c, "fmi3GetNumberOfEventIndicators", n, |i| {
            i.description.event_indicators
        })
    }
}

pub unsafe fn get_number_of_continuous_states<M: ModelExchange>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe { get_count::<M>(c, "fmi3GetNumberOfContinuousStates", n, |i| i.state_count) }
}

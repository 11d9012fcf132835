//! The FMI 3.0 part of the C boundary: what only FMI 3.0 has (its logger callback, the
//! two instantiation functions, configuration mode's initialization, `fmi3DoStep`'s output
//! arguments, the functions of types and capabilities the FMU does not have). Everything
//! both versions share, with the pointer rules, is in [`crate::entry`]; an FMI 2.0
//! component passed here is refused as foreign by the registry.

#![allow(clippy::missing_safety_doc)]

use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::fmi3::*;

use super::instance::{Descriptions, Instance3};
use crate::entry::{
    self, FrontEnd, null_argument, severity_status, with_configured, with_instance,
};
use crate::instance::{Instance, Status};
use crate::logger::{Severity, Sink, to_c_string};
use crate::model_exchange::ModelExchange;
use crate::registry::{c_str, register_component, slice, slice_mut};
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
        let category = to_c_string(category);
        let message = to_c_string(message);
        // SAFETY: valid NUL-terminated strings that outlive the call (FMI 3.0 passes the
        // message itself, no format).
        unsafe {
            log_message(
                self.environment,
                severity_status(severity),
                category.as_ptr(),
                message.as_ptr(),
            )
        };
    }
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
        if interface == Interface::ModelExchange && !descriptions(default_n).model_exchange {
            return refuse(format!(
                "{function}: {name}: this FMU offers no Model Exchange"
            ));
        }
        let instance = Instance3::<M>::new(
            descriptions,
            default_n,
            interface,
            event_mode_used,
            Box::new(sink),
            logging_on,
        );
        register_component(instance) as fmi3Instance
    }));
    result.unwrap_or(std::ptr::null_mut())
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
        with_instance::<Instance3<M>>(c, function, |inst| match slice(vr, nvr) {
            Some(vrs) => inst.no_variables_of(function, ty, vrs),
            None => null_argument(inst, function, "valueReferences"),
        })
    }
}

/// fmi3GetClock.
pub unsafe fn get_clock<M: ModelExchange>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    const F: &str = "fmi3GetClock";
    unsafe {
        with_instance::<Instance3<M>>(c, F, |inst| {
            match (slice(vr, nvr), slice_mut(values, nvr)) {
                (Some(vrs), Some(values)) => inst.get_clock(vrs, values),
                _ => null_argument(inst, F, "valueReferences or values"),
            }
        })
    }
}

/// fmi3SetClock: refused (the FMU's clocks are outputs).
pub unsafe fn set_clock<M: ModelExchange>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
) -> fmi3Status {
    const F: &str = "fmi3SetClock";
    unsafe {
        with_instance::<Instance3<M>>(c, F, |inst| match slice(vr, nvr) {
            Some(vrs) => inst.set_clock(vrs),
            None => null_argument(inst, F, "valueReferences"),
        })
    }
}

/// A function of a capability the FMU does not declare (clock intervals and shifts,
/// scheduled execution, variable dependencies, adjoint derivatives).
pub unsafe fn unsupported<M: ModelExchange>(
    c: fmi3Instance,
    function: &'static str,
    why: &'static str,
) -> fmi3Status {
    unsafe {
        with_instance::<Instance3<M>>(c, function, |i| {
            i.core().fail(&format!("{function}: {why}"))
        })
    }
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
        with_configured::<Instance3<M>>(c, F, |inst| {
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
            *event_handling_needed = status == Status::Ok && inst.step_ticked();
            *terminate_simulation = false;
            *early_return = false;
            *last_successful_time = inst.inner.time();
            status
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
    let flags = [
        needs_update,
        terminate,
        nominals_changed,
        values_changed,
        next_defined,
    ];
    let given = !flags.iter().any(|p| p.is_null()) && !next_time.is_null();
    unsafe {
        entry::new_discrete_states::<Instance3<M>>(
            c,
            "fmi3UpdateDiscreteStates",
            "an output argument",
            given,
            |info| {
                *needs_update = info.new_discrete_states_needed;
                *terminate = info.terminate_simulation;
                *nominals_changed = info.nominals_of_continuous_states_changed;
                *values_changed = info.values_of_continuous_states_changed;
                *next_defined = info.next_event_time.is_some();
                *next_time = info.next_event_time.unwrap_or(0.0);
            },
        )
    }
}

/// Shared shape of the two counts (after configuration, the current dimension's).
unsafe fn get_count<M: ModelExchange>(
    c: fmi3Instance,
    function: &'static str,
    out: *mut usize,
    count: impl FnOnce(&Instance<M>) -> usize,
) -> fmi3Status {
    unsafe {
        with_configured::<Instance3<M>>(c, function, |inst| {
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
    const F: &str = "fmi3GetNumberOfEventIndicators";
    unsafe { get_count::<M>(c, F, n, |i| i.description.event_indicators) }
}

pub unsafe fn get_number_of_continuous_states<M: ModelExchange>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    unsafe { get_count::<M>(c, "fmi3GetNumberOfContinuousStates", n, |i| i.state_count) }
}

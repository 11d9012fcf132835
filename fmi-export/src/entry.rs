//! The entry-point shim both front ends share: every `fmi2*` and `fmi3*` symbol that
//! [`crate::export_fmi2!`] and [`crate::export_fmi3!`] emit is its version's C signature
//! and one call of a function here (or of the version's `ffi` module, for what only one
//! version has). Each converts the C arguments (null checks, pointer + length to slices),
//! looks the instance up in the registry and runs the safe method of the version's instance
//! inside `catch_unwind`, so that no panic crosses into the importer.
//!
//! Pointer rules (decided where the standard requires valid pointers): a component or an
//! in-memory FMU state is only dereferenced if this library allocated it and has not
//! freed it: two registries of live addresses (with the instance type they hold) are
//! checked before any dereference. A null, foreign, freed or double-freed component (a
//! component of the other version included) returns Error without logging (there is no
//! logger to reach) and without touching its memory; a stale state is refused with a
//! message. Null array arguments with a non-zero count are an error; with a zero count
//! they are fine.

#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_uint, c_void};
use std::panic::{AssertUnwindSafe, catch_unwind};

use fmi_sys::{fmi2, fmi3};

use crate::directional::Request;
use crate::instance::{Instance, Status};
use crate::logger::Severity;
use crate::model_exchange::{EventInfo, ModelExchange};
use crate::registry::{c_str, component, free_component, panic_message, slice, slice_mut};
use crate::state_abi::SavesStates;
use crate::state_machine::{Call, FmiState};

/// `fmi2Status` and `fmi3Status`: the same C type with the same five values.
pub type CStatus = c_uint;

const _: () = assert!(
    fmi2::fmi2Status_fmi2OK == fmi3::fmi3Status_fmi3OK
        && fmi2::fmi2Status_fmi2Warning == fmi3::fmi3Status_fmi3Warning
        && fmi2::fmi2Status_fmi2Discard == fmi3::fmi3Status_fmi3Discard
        && fmi2::fmi2Status_fmi2Error == fmi3::fmi3Status_fmi3Error
        && fmi2::fmi2Status_fmi2Fatal == fmi3::fmi3Status_fmi3Fatal
);

/// The C status of a call's outcome (either version: their values agree).
pub(crate) fn to_c_status(status: Status) -> CStatus {
    match status {
        Status::Ok => fmi2::fmi2Status_fmi2OK,
        Status::Warning => fmi2::fmi2Status_fmi2Warning,
        Status::Discard => fmi2::fmi2Status_fmi2Discard,
        Status::Error => fmi2::fmi2Status_fmi2Error,
        Status::Fatal => fmi2::fmi2Status_fmi2Fatal,
    }
}

/// The C status a logged message of `severity` is reported with.
pub(crate) fn severity_status(severity: Severity) -> CStatus {
    to_c_status(match severity {
        Severity::Ok => Status::Ok,
        Severity::Warning => Status::Warning,
        Severity::Discard => Status::Discard,
        Severity::Error => Status::Error,
        Severity::Fatal => Status::Fatal,
    })
}

/// What a front end's instance offers the shared entry points: the version-neutral
/// instance inside it and the checks its version adds before a call.
pub trait FrontEnd: SavesStates + 'static {
    type Model: ModelExchange;
    /// The version's names of the value-reference and value arguments, for messages.
    const VALUE_ARGUMENTS: &'static str;

    /// The version-neutral instance.
    fn core(&mut self) -> &mut Instance<Self::Model>;
    /// Refuses what the version does not allow now for a reason of its own (FMI 3.0:
    /// configuration mode); FMI 2.0 has none.
    fn check_configured(&mut self, function: &str) -> Result<(), Status>;
    /// The check a Model Exchange call makes before it reads its arguments: FMI 2.0 the
    /// state machine, FMI 3.0 configuration mode.
    fn admit(&mut self, call: Call, function: &str) -> Result<(), Status>;
    /// Back to the state after instantiation.
    fn reset(&mut self) -> Status;
}

/// Runs `f` on the instance behind `c`, catching panics. A fatal instance refuses all.
///
/// # Safety
/// The importer uses an instance from one thread at a time (FMI 2.0 and 3.0 both ask so).
pub unsafe fn with_instance<I: FrontEnd>(
    c: *mut c_void,
    function: &str,
    f: impl FnOnce(&mut I) -> Status,
) -> CStatus {
    // SAFETY: forwarded contract.
    let Some(instance) = (unsafe { component::<I>(c) }) else {
        return fmi2::fmi2Status_fmi2Error;
    };
    if instance.core().state == FmiState::Fatal {
        return fmi2::fmi2Status_fmi2Fatal;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *instance))) {
        Ok(status) => to_c_status(status),
        Err(payload) => {
            let message = format!("{function}: internal error: {}", panic_message(&*payload));
            to_c_status(instance.core().fatal(&message))
        }
    }
}

/// As [`with_instance`], after the version's own check ([`FrontEnd::check_configured`]).
pub unsafe fn with_configured<I: FrontEnd>(
    c: *mut c_void,
    function: &str,
    f: impl FnOnce(&mut I) -> Status,
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| match inst.check_configured(function) {
            Ok(()) => f(inst),
            Err(s) => s,
        })
    }
}

/// The error of a null pointer argument `what`.
pub(crate) fn null_argument<I: FrontEnd>(inst: &mut I, function: &str, what: &str) -> Status {
    inst.core()
        .fail(&format!("{function}: {what} is a null pointer"))
}

/// Frees a live instance; a null, foreign, freed or double-freed pointer is ignored (the
/// function returns nothing) without being read.
///
/// # Safety
/// The importer does not use the instance from another thread meanwhile.
pub unsafe fn free_instance<I: FrontEnd>(c: *mut c_void) {
    free_component::<I>(c);
}

pub unsafe fn set_debug_logging<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
    logging_on: bool,
    n: usize,
    categories: *const *const c_char,
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| {
            let Some(names) = slice(categories, n) else {
                return null_argument(inst, function, "categories");
            };
            let mut parsed = Vec::with_capacity(names.len());
            for &p in names {
                match c_str(p) {
                    Some(s) => parsed.push(s),
                    None => return null_argument(inst, function, "a category name"),
                }
            }
            inst.core().set_debug_logging(logging_on, &parsed)
        })
    }
}

/// Leaves initialization mode, for either interface.
pub unsafe fn exit_initialization_mode<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
) -> CStatus {
    unsafe { with_configured::<I>(c, function, |i| i.core().exit_initialization()) }
}

pub unsafe fn terminate<I: FrontEnd>(c: *mut c_void, function: &'static str) -> CStatus {
    unsafe { with_configured::<I>(c, function, |i| i.core().terminate()) }
}

pub unsafe fn reset<I: FrontEnd>(c: *mut c_void, function: &'static str) -> CStatus {
    unsafe { with_instance::<I>(c, function, |i| i.reset()) }
}

/// A C array argument (`*const T` of an input, `*mut T` of an output) as a Rust slice.
pub trait CArray<'a> {
    type Slice;
    /// The slice of `n` elements; None when the pointer is null but `n` is not zero.
    ///
    /// # Safety
    /// A non-null pointer points to `n` elements (the FMI argument contract).
    unsafe fn to_slice(self, n: usize) -> Option<Self::Slice>;
}

impl<'a, T: 'a> CArray<'a> for *const T {
    type Slice = &'a [T];
    unsafe fn to_slice(self, n: usize) -> Option<&'a [T]> {
        // SAFETY: forwarded contract.
        unsafe { slice(self, n) }
    }
}

/// fmi2GetDirectionalDerivative and fmi3GetDirectionalDerivative: the value references,
/// the seed and the sensitivity as slices of their lengths (FMI 2.0 passes one seed per
/// known and one sensitivity per unknown), then `compute` on the version's instance.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
    unknowns: *const u32,
    n_unknowns: usize,
    knowns: *const u32,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
    compute: impl FnOnce(&mut I, Request) -> Status,
) -> CStatus {
    unsafe {
        with_configured::<I>(c, function, |inst| {
            let (Some(unknowns), Some(knowns), Some(seed), Some(sensitivity)) = (
                slice(unknowns, n_unknowns),
                slice(knowns, n_knowns),
                slice(seed, n_seed),
                slice_mut(sensitivity, n_sensitivity),
            ) else {
                return null_argument(inst, function, "unknowns, knowns, seed or sensitivity");
            };
            let request = Request {
                unknowns,
                knowns,
                seed,
                sensitivity,
            };
            compute(inst, request)
        })
    }
}

impl<'a, T: 'a> CArray<'a> for *mut T {
    type Slice = &'a mut [T];
    unsafe fn to_slice(self, n: usize) -> Option<&'a mut [T]> {
        // SAFETY: forwarded contract.
        unsafe { slice_mut(self, n) }
    }
}

/// The getter and the setter of values by value reference have one shape: the instance
/// reads or writes the C array of `n_values` elements in place, so nothing is allocated.
/// (Two functions, not one over [`CArray`]: the exchange cycle's get and set compile to
/// fewer instructions this way.)
macro_rules! value_access {
    ($(#[$doc:meta])* $name:ident, $pointer:ty, $values:ty, $to_slice:ident) => {
        $(#[$doc])*
        pub unsafe fn $name<I: FrontEnd, C>(
            c: *mut c_void,
            function: &'static str,
            vr: *const u32,
            nvr: usize,
            value: $pointer,
            n_values: usize,
            access: impl FnOnce(&mut I, &[u32], $values) -> Status,
        ) -> CStatus {
            unsafe {
                with_instance::<I>(c, function, |inst| {
                    let (Some(vrs), Some(values)) = (slice(vr, nvr), $to_slice(value, n_values))
                    else {
                        return null_argument(inst, function, I::VALUE_ARGUMENTS);
                    };
                    access(inst, vrs, values)
                })
            }
        }
    };
}

value_access!(
    /// fmi2Get*, fmi3Get*: the values into the importer's array.
    get, *mut C, &mut [C], slice_mut
);
value_access!(
    /// fmi2Set*, fmi3Set*: the values from the importer's array.
    set, *const C, &[C], slice
);

/// Shared shape of the input and output derivatives: one order per value reference, the
/// values in place; `what` names the three arguments in the version's words.
#[allow(clippy::too_many_arguments)]
pub unsafe fn derivatives<'a, I: FrontEnd, A: CArray<'a>>(
    c: *mut c_void,
    function: &'static str,
    what: &str,
    vr: *const u32,
    nvr: usize,
    order: *const i32,
    value: A,
    n_values: usize,
    access: impl FnOnce(&mut I, &[u32], &[i32], A::Slice) -> Status,
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| {
            let (Some(vrs), Some(orders), Some(values)) =
                (slice(vr, nvr), slice(order, nvr), value.to_slice(n_values))
            else {
                return null_argument(inst, function, what);
            };
            access(inst, vrs, orders, values)
        })
    }
}

// ---- Model Exchange (semantics section 10) ----

pub unsafe fn enter_event_mode<I: FrontEnd>(c: *mut c_void, function: &'static str) -> CStatus {
    unsafe { with_configured::<I>(c, function, |i| i.core().enter_event_mode()) }
}

pub unsafe fn enter_continuous_time_mode<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
) -> CStatus {
    unsafe { with_configured::<I>(c, function, |i| i.core().enter_continuous_time_mode()) }
}

pub unsafe fn set_time<I: FrontEnd>(c: *mut c_void, function: &'static str, time: f64) -> CStatus {
    unsafe { with_configured::<I>(c, function, |i| i.core().set_time(time)) }
}

/// The event update; `write` hands the result to the importer's output arguments, which
/// `outputs_given` says are all non-null (`what` names them otherwise).
pub(crate) unsafe fn new_discrete_states<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
    what: &str,
    outputs_given: bool,
    write: impl FnOnce(&EventInfo),
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| {
            if let Err(s) = inst.admit(Call::NewDiscreteStates, function) {
                return s;
            }
            if !outputs_given {
                return null_argument(inst, function, what);
            }
            match inst.core().new_discrete_states() {
                Ok(info) => {
                    write(&info);
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// fmi2/fmi3CompletedIntegratorStep: the models have no step events, so both outputs are
/// false.
pub unsafe fn completed_integrator_step<I: FrontEnd, B: From<bool>>(
    c: *mut c_void,
    function: &'static str,
    enter_event_mode: *mut B,
    terminate_simulation: *mut B,
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| {
            if let Err(s) = inst.admit(Call::CompletedIntegratorStep, function) {
                return s;
            }
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return null_argument(inst, function, "enterEventMode or terminateSimulation");
            }
            match inst.core().completed_integrator_step() {
                Ok((event, terminate)) => {
                    *enter_event_mode = B::from(event);
                    *terminate_simulation = B::from(terminate);
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// Sets the continuous states; `what` is the version's name of the array argument.
pub unsafe fn set_continuous_states<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
    what: &'static str,
    x: *const f64,
    nx: usize,
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| {
            if let Err(s) = inst.admit(Call::SetContinuousStates, function) {
                return s;
            }
            match slice(x, nx) {
                Some(states) => inst.core().set_continuous_states(states),
                None => null_argument(inst, function, what),
            }
        })
    }
}

/// Shared shape of the getters of state- or indicator-sized arrays (`call` is the one the
/// state machine checks): the instance writes straight into the C array.
pub unsafe fn get_array<I: FrontEnd>(
    c: *mut c_void,
    function: &'static str,
    call: Call,
    out: *mut f64,
    n: usize,
    read: impl FnOnce(&mut Instance<I::Model>, &mut [f64]) -> Status,
) -> CStatus {
    unsafe {
        with_instance::<I>(c, function, |inst| {
            if let Err(s) = inst.admit(call, function) {
                return s;
            }
            match slice_mut(out, n) {
                Some(values) => read(inst.core(), values),
                None => null_argument(inst, function, "the array"),
            }
        })
    }
}

//! A small FMI export layer: FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange, served
//! from one binary as the Reference FMUs do.
//!
//! A model implements [`Model`] (its variable table, start values, initialization and
//! step) and [`ModelExchange`] (states, derivatives, event indicators, event update) and
//! knows nothing of C or of FMI versions. The version-neutral core owns the lifecycle
//! state machine of both interfaces ([`state_machine`], [`state_machine_me`]),
//! value-reference dispatch and type checks, tunables, FMU states and their serialized form
//! ([`instance`]), the logger ([`logger`]), the GUID ([`guid`]) and the C ABI: the registry
//! of live instances and states (`registry`) and the entry-point shim both versions call
//! ([`entry`], [`state_abi`]), which holds with the registry the `unsafe` code. The front
//! ends [`fmi2`] and [`fmi3`] hold what is each version's own: its instance type, its
//! function names ([`function_names`]), the entry points only it has, its export macro and
//! its modelDescription.xml writer. [`export_fmu!`] emits the `fmi2*` and `fmi3*` symbols
//! for one model, once per shared library.

pub mod clocks;
pub mod directional;
mod dispatch;
/// The entry-point shim behind [`export_fmi2!`] and [`export_fmi3!`]: public only so that
/// the macros' expansion in a model's crate can call it; not an API of its own.
#[doc(hidden)]
pub mod entry;
pub mod fmi2;
pub mod fmi3;
pub mod function_names;
pub mod guid;
pub mod instance;
pub mod logger;
pub mod model;
pub mod model_exchange;
mod registry;
/// The FMU-state entry points behind the macros: public for the same reason as [`entry`].
#[doc(hidden)]
pub mod state_abi;
pub mod state_machine;
pub mod state_machine_me;
pub mod variables;
pub mod xml;

pub use fmi_sys;
pub use instance::{Instance, Status};
pub use logger::Log;
pub use model::{Model, ModelResult, StepFailure, StepResult};
pub use model_exchange::{DiscreteUpdate, EventInfo, ModelExchange};
/// The byte codec of serialized FMU states (its own crate, so that model cores use it
/// without the FMI layer).
pub use state_codec as codec;
pub use state_machine_me::Interface;
pub use variables::*;

/// Emits the entry points of both versions for `$model`: FMI 2.0 (Co-Simulation and Model
/// Exchange) with state dimension `$n`, and FMI 3.0 with `$n` as the start value of its
/// structural parameter (any n up to [`fmi3::MAX_DIMENSION`] is set in configuration mode).
/// Use it once, in the crate that builds the shared library.
#[macro_export]
macro_rules! export_fmu {
    ($model:ty, $n:expr) => {
        $crate::export_fmi2!($model, $n);
        $crate::export_fmi3!($model, $n);
    };
    // For the front ends' macros: one `#[no_mangle]` entry point per row, its C signature
    // (fmi2Status and fmi3Status are both `entry::CStatus`) and the one call it makes, in
    // which `F` is the function's name and `I` the front end's instance type.
    (@entries $( $name:ident ( $($arg:ident : $ty:ty),* ) => $call:expr ; )*) => {
        $(
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) -> $crate::entry::CStatus {
                #[allow(dead_code)]
                const F: &str = stringify!($name);
                unsafe { $call }
            }
        )*
    };
    // The getter and setter of one C type by value reference, per row: their names, the C
    // type and what each does with the instance, the value references and the values. The
    // bracket holds what the version's signatures add after the values (FMI 3.0: their
    // count `n_values`; FMI 2.0: nothing, the count is `nvr`).
    (@values $extra:tt ; $( $get:ident $set:ident $c_type:ty : $read:expr, $write:expr ; )*) => {
        $( $crate::export_fmu! { @value_pair $extra $get $set $c_type : $read, $write } )*
    };
    (@value_pair [$($extra:tt)*] $get:ident $set:ident $c_type:ty : $read:expr, $write:expr) => {
        $crate::export_fmu! { @entries
            $get(c: *mut std::ffi::c_void, vr: *const u32, nvr: usize, value: *mut $c_type $($extra)*)
                => entry::get::<I, _>(c, F, vr, nvr, value, $crate::export_fmu!(@count nvr $($extra)*), $read);
            $set(c: *mut std::ffi::c_void, vr: *const u32, nvr: usize, value: *const $c_type $($extra)*)
                => entry::set::<I, _>(c, F, vr, nvr, value, $crate::export_fmu!(@count nvr $($extra)*), $write);
        }
    };
    // The six FMU-state functions, by their names in the version's spelling, and its byte
    // type.
    (@fmu_state $get:ident $set:ident $free:ident $size:ident $serialize:ident $deserialize:ident $byte:ty) => {
        $crate::export_fmu! { @entries
            $get(c: *mut std::ffi::c_void, state: *mut *mut std::ffi::c_void)
                => $crate::state_abi::get::<I>(c, F, state);
            $set(c: *mut std::ffi::c_void, state: *mut std::ffi::c_void)
                => $crate::state_abi::set::<I>(c, F, state);
            $free(c: *mut std::ffi::c_void, state: *mut *mut std::ffi::c_void)
                => $crate::state_abi::free::<I>(c, F, state);
            $size(c: *mut std::ffi::c_void, state: *mut std::ffi::c_void, size: *mut usize)
                => $crate::state_abi::size::<I>(c, F, state, size);
            $serialize(c: *mut std::ffi::c_void, state: *mut std::ffi::c_void, bytes: *mut $byte, size: usize)
                => $crate::state_abi::serialize::<I>(c, F, state, bytes.cast(), size);
            $deserialize(c: *mut std::ffi::c_void, bytes: *const $byte, size: usize, state: *mut *mut std::ffi::c_void)
                => $crate::state_abi::deserialize::<I>(c, F, bytes.cast(), size, state);
        }
    };
    // The Model Exchange functions of the same signature in both versions, by their names
    // in the version's spelling, the name of the states argument and its Boolean type.
    (@model_exchange $completed:ident $set_time:ident $set_states:ident $states_argument:literal
        $derivatives:ident $indicators:ident $states:ident $nominals:ident $boolean:ty) => {
        $crate::export_fmu! { @entries
            $completed(c: *mut std::ffi::c_void, _no_set_prior: $boolean, enter_event_mode: *mut $boolean, terminate: *mut $boolean)
                => entry::completed_integrator_step::<I, _>(c, F, enter_event_mode, terminate);
            $set_time(c: *mut std::ffi::c_void, time: f64) => entry::set_time::<I>(c, F, time);
            $set_states(c: *mut std::ffi::c_void, x: *const f64, nx: usize)
                => entry::set_continuous_states::<I>(c, F, $states_argument, x, nx);
            $derivatives(c: *mut std::ffi::c_void, values: *mut f64, n: usize)
                => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetContinuousStates, values, n, |i, v| i.get_derivatives(v));
            $indicators(c: *mut std::ffi::c_void, values: *mut f64, n: usize)
                => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetContinuousStates, values, n, |i, v| i.get_event_indicators(v));
            $states(c: *mut std::ffi::c_void, values: *mut f64, n: usize)
                => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetContinuousStates, values, n, |i, v| i.get_continuous_states(v));
            $nominals(c: *mut std::ffi::c_void, values: *mut f64, n: usize)
                => entry::get_array::<I>(c, F, $crate::state_machine::Call::GetNominalsOfContinuousStates, values, n, |i, v| i.get_nominals_of_continuous_states(v));
        }
    };
    (@count $nvr:ident) => { $nvr };
    (@count $nvr:ident , $n_values:ident : usize) => { $n_values };
}

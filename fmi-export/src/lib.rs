//! A small FMI export layer: FMI 2.0 and FMI 3.0, Co-Simulation and Model Exchange, served
//! from one binary as the Reference FMUs do.
//!
//! A model implements [`Model`] (its variable table, start values, initialization and
//! step) and [`ModelExchange`] (states, derivatives, event indicators, event update) and
//! knows nothing of C or of FMI versions. The version-neutral core owns the lifecycle
//! state machines ([`state_machine`], [`state_machine_me`]), value-reference dispatch and
//! type checks, tunables, FMU states and their serialized form ([`instance`]), the logger
//! ([`logger`]), the GUID ([`guid`]) and the C ABI's registry of live instances and states
//! (`registry`). The front ends [`fmi2`] and [`fmi3`] hold each version's entry points (the
//! only `unsafe` code besides the registry) and its modelDescription.xml writer.
//! [`export_fmu!`] emits the `fmi2*` and `fmi3*` symbols for one model, once per shared
//! library.

pub mod directional;
mod dispatch;
/// The entry-point shim behind [`export_fmi2!`] and [`export_fmi3!`]: public only so that
/// the macros' expansion in a model's crate can call it; not an API of its own.
#[doc(hidden)]
pub mod entry;
pub mod fmi2;
pub mod fmi3;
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
pub use model::{Model, ModelResult, StepFailure};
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
}

//! The controller core (semantics sections 1-4): event-triggered sliding mode control with a
//! disturbance estimator, after Kong & Wang.
//!
//! - [`parameters`]: the parameters, their defaults and validation;
//! - [`constants`]: the gains computed once (semantics section 1);
//! - [`law`]: the pointwise equations (6)-(9), (13);
//! - [`trigger`]: the triggering rules (12), (14), (16)-(19);
//! - [`estimator`]: the error-controlled integration of the estimator (7) over a step;
//! - [`linearization`]: the directional derivatives of continuous monitoring's equations;
//! - [`Controller`]: the co-simulation slave (semantics section 4), with its state serialization, and
//!   the core of continuous monitoring in Model Exchange (semantics section 10, module
//!   `continuous`).

pub mod constants;
mod continuous;
pub mod estimator;
mod instance;
pub mod law;
pub mod limits;
pub mod linearization;
pub mod parameters;
mod snapshot;
pub mod trigger;

pub use constants::Constants;
pub use continuous::EventUpdate;
pub use estimator::StepError;
pub use instance::{Controller, Inputs, Outputs};
pub use parameters::{ParameterError, Parameters, TriggerMode};

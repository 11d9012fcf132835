//! `pendulum`: a damped pendulum whose actuator saturates, as an FMI 2.0 Co-Simulation slave
//! and Model Exchange model (docs/actuator-limits.md). It is the nonlinear plant of the
//! actuator-limit tests: the controller is given only its linearization at rest.
//!
//! - [`dynamics`]: the equations and their integration over a communication step;
//! - [`PendulumFmu`]: the FMI variables and calls ([`pendulum_fmu`]).

pub mod dynamics;
pub mod pendulum_fmu;

pub use pendulum_fmu::PendulumFmu;

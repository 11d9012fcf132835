//! The two models as FMI 2.0 Co-Simulation slaves: variable tables (semantics sections 5
//! and 6) and the glue between value slots and the pure cores. No FFI here: the
//! `fmi2-export` layer owns the C boundary and the state machine.

pub mod controller_fmu;
pub mod matrix_variables;
pub mod plant_fmu;

pub use controller_fmu::ControllerFmu;
pub use plant_fmu::PlantFmu;

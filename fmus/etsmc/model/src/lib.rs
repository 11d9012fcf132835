//! The `etsmc` FMU's model: the controller of semantics sections 2-5 as an FMI 2.0
//! Co-Simulation slave and Model Exchange model over the core `etsmc::controller`. The
//! shared library (`fmus/etsmc`) exports it; `packaging` writes its description and pages.

pub mod controller_fmu;

pub use controller_fmu::ControllerFmu;

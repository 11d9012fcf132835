//! The `lti_plant` FMU's model: the plant of semantics section 6 as an FMI 2.0
//! Co-Simulation slave and Model Exchange model over the core `etsmc::plant`. The shared
//! library (`fmus/lti_plant`) exports it; `packaging` writes its description and pages.

pub mod plant_fmu;

pub use plant_fmu::PlantFmu;

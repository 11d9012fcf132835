//! Native co-simulation of two FMI 2.0 Co-Simulation FMUs, a controller and a plant,
//! connected by variable names: the coupling loops of the studies (the reference master of
//! semantics section 4, the hold-u master, optionally the plant's output derivatives handed
//! to the controller), compiled. It works with any FMI 2.0 CS FMUs: names, causalities and
//! types come from their modelDescription.xml, and a connection that does not fit is refused
//! with a message.
//!
//! ```no_run
//! use cosim::{Experiment, Runner};
//! let mut r = Runner::new("dist/etsmc.fmu", "dist/lti_plant.fmu").unwrap();
//! let exp = Experiment::from_json(r#"{
//!     "h": 0.001, "steps": 30000,
//!     "connections": [["plant.x[1]", "controller.x[1]"], ["plant.x[2]", "controller.x[2]"],
//!                     ["plant.y", "controller.y"], ["controller.u", "plant.u"]],
//!     "start": [["controller.gamma", 2.0]],
//!     "record": ["plant.y", "controller.eventCount"]
//! }"#).unwrap();
//! let out = r.run(&exp).unwrap();
//! assert!(out.error.is_none());
//! ```

pub mod config;
pub mod cvode;
mod exchange;
pub mod fmu;
pub mod me_config;
pub mod me_plan;
pub mod me_runner;
mod model;
pub mod plan;
mod recording;
pub mod runner;
pub mod summary;

pub use config::{Coupling, Experiment};
pub use me_config::MeExperiment;
pub use me_runner::{MeRunOutput, MeRunner, MeStats, RowKind};
pub use model::Stats;
pub use runner::{RunOutput, Runner};
pub use summary::{Summary, SummaryOp};

//! FMI 2.0 Co-Simulation export layer.
pub mod codec;
pub use fmi_sys;

//! Event-triggered sliding mode control after Kong & Wang, and the LTI plant it is
//! demonstrated on, as pure Rust models. No FFI lives here: the FMI 2.0 layer is the
//! `fmi2-export` crate, and `fmus/*` turn these models into shared libraries.
#![forbid(unsafe_code)]

pub mod controller;
#[cfg(feature = "fmi")]
pub mod fmu;
pub mod plant;

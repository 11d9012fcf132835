//! Event-triggered sliding mode control after Kong & Wang, and the LTI plant it is
//! demonstrated on, as pure Rust cores. No FFI and no FMI live here: the FMI 2.0 layer is the
//! `fmi-export` crate, and each FMU's model crate (`fmus/<id>/model`) and shared library
//! (`fmus/<id>`) build on these cores.
#![forbid(unsafe_code)]

pub mod controller;
mod model_checks;
pub mod plant;
mod state_header;

use std::sync::Arc;

/// Makes `dst` share `src`'s value. When both already share it (the steady state of repeated
/// copies of a model, as the FMI layer's scratch copy) nothing is done, not even a reference
/// count.
pub fn share<T>(dst: &mut Arc<T>, src: &Arc<T>) {
    if !Arc::ptr_eq(dst, src) {
        *dst = Arc::clone(src);
    }
}

//! Event-triggered sliding mode control after Kong & Wang, and the LTI plant it is
//! demonstrated on, as pure Rust cores. No FFI and no FMI live here: the FMI 2.0 layer is the
//! `fmi-export` crate, and each FMU's model crate (`fmus/<id>/model`) and shared library
//! (`fmus/<id>`) build on these cores.
#![forbid(unsafe_code)]

pub mod controller;
pub mod linear_model;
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

/// `Clone` for a core whose copies share its `Arc` fields (`shared`, through [`share`]),
/// copy its plain ones (`copied`) and clone the others into the copy's own buffers
/// (`cloned`, through `clone_from`): the FMI layer's scratch copy allocates nothing. Every
/// field is named, so that a field left out does not compile.
macro_rules! clone_sharing {
    ($ty:ident { shared: [$($s:ident),*], copied: [$($c:ident),*], cloned: [$($k:ident),*] }) => {
        impl Clone for $ty {
            fn clone(&self) -> Self {
                Self {
                    $($s: std::sync::Arc::clone(&self.$s),)*
                    $($c: self.$c,)*
                    $($k: self.$k.clone(),)*
                }
            }

            fn clone_from(&mut self, source: &Self) {
                let Self { $($s,)* $($c,)* $($k,)* } = source;
                $(crate::share(&mut self.$s, $s);)*
                $(self.$c = *$c;)*
                $(self.$k.clone_from($k);)*
            }
        }
    };
}
pub(crate) use clone_sharing;

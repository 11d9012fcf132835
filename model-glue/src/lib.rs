//! What the FMUs' models (`fmus/<id>/model`) share: the one declaration per variable
//! ([`variables!`], [`declared_items!`]), the plant model `A`, `B`, `C` as rows
//! ([`with_plant_model!`]), vector indices held in slots, the check of input values, the
//! description common to the FMUs ([`about`], [`documentation!`]) and the state dimension a shared library is
//! built for.

pub mod about;
pub mod index;
pub mod inputs;
pub mod plant_model;
pub mod table;
pub mod value;
pub mod variables;

// What the macros' expansions name, through `$crate`.
#[doc(hidden)]
pub use fmi_export::{
    Clock, Documentation, Model, ModelDescription, ModelResult, VarType, Variable, codec,
};
#[doc(hidden)]
pub use index::Index;

/// The state dimension a shared library is built for, from its build script's
/// `FMU_STATE_DIM` (`fmus/build_fmu.rs` has checked it is an integer >= 1).
pub fn dimension(state_dim: &str) -> usize {
    state_dim
        .parse()
        .expect("build_fmu.rs checked FMU_STATE_DIM")
}

//! What the FMUs' models (`fmus/*/model`) share: vector indices held in slots, the plant
//! model `A`, `B`, `C` as variables, the check of input values, and the state dimension
//! a shared library is built for.

pub mod matrix_variables;

/// The state dimension a shared library is built for, from its build script's
/// `FMU_STATE_DIM` (`fmus/build_fmu.rs` has checked it is an integer >= 1).
pub fn dimension(state_dim: &str) -> usize {
    state_dim
        .parse()
        .expect("build_fmu.rs checked FMU_STATE_DIM")
}

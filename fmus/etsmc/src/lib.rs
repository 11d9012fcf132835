//! The `etsmc` shared library: the FMI 2.0 entry points for [`etsmc::fmu::ControllerFmu`],
//! built for the state dimension in the environment variable `FMU_STATE_DIM` (default 2).

use etsmc::fmu::ControllerFmu;

fmi2_export::export_fmu!(
    ControllerFmu,
    env!("FMU_STATE_DIM")
        .parse::<usize>()
        .expect("build_fmu.rs checked FMU_STATE_DIM")
);

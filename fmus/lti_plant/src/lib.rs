//! The `lti_plant` shared library: the FMI 2.0 entry points for [`etsmc::fmu::PlantFmu`],
//! built for the state dimension in the environment variable `FMU_STATE_DIM` (default 2).

use etsmc::fmu::PlantFmu;

fmi2_export::export_fmu!(
    PlantFmu,
    env!("FMU_STATE_DIM")
        .parse::<usize>()
        .expect("build_fmu.rs checked FMU_STATE_DIM")
);

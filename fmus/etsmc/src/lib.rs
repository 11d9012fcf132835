//! The `etsmc` shared library: the FMI 2.0 entry points for [`etsmc_model::ControllerFmu`],
//! built for the state dimension in the environment variable `FMU_STATE_DIM` (default 2).

fmi_export::export_fmu!(
    etsmc_model::ControllerFmu,
    model_glue::dimension(env!("FMU_STATE_DIM"))
);

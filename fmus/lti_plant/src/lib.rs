//! The `lti_plant` shared library: the FMI 2.0 entry points for
//! [`lti_plant_model::PlantFmu`], built for the state dimension in the environment variable
//! `FMU_STATE_DIM` (default 2).

fmi_export::export_fmu!(
    lti_plant_model::PlantFmu,
    model_glue::dimension(env!("FMU_STATE_DIM"))
);

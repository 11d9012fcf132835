//! The names of the C functions behind the version-neutral instance's methods, as its
//! messages quote them. Each front end has its table (`fmi2::FUNCTION_NAMES`,
//! `fmi3::FUNCTION_NAMES`), so that a refused FMI 3.0 call names the FMI 3.0 function.

/// One version's function names, by the instance method that serves the function.
pub struct FunctionNames {
    pub set_debug_logging: &'static str,
    /// FMI 2.0's fmi2SetupExperiment; in FMI 3.0 part of fmi3EnterInitializationMode.
    pub setup_experiment: &'static str,
    pub enter_initialization_mode: &'static str,
    pub exit_initialization_mode: &'static str,
    pub terminate: &'static str,
    pub reset: &'static str,
    pub get_real: &'static str,
    pub get_integer: &'static str,
    pub get_boolean: &'static str,
    pub set_real: &'static str,
    pub set_integer: &'static str,
    pub set_boolean: &'static str,
    pub get_real_output_derivatives: &'static str,
    pub do_step: &'static str,
    pub get_fmu_state: &'static str,
    pub set_fmu_state: &'static str,
    pub deserialize_fmu_state: &'static str,
    pub enter_event_mode: &'static str,
    pub new_discrete_states: &'static str,
    pub enter_continuous_time_mode: &'static str,
    pub completed_integrator_step: &'static str,
    pub set_time: &'static str,
    pub set_continuous_states: &'static str,
    pub get_continuous_states: &'static str,
    pub get_derivatives: &'static str,
    pub get_event_indicators: &'static str,
    pub get_nominals_of_continuous_states: &'static str,
}

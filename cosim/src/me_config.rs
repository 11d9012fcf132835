//! What one Model Exchange run asks for: the horizon, the solver's tolerances and step limit,
//! the output grid, the connections by variable names, start values and the signals to
//! record. Read from JSON (the file of `cosim --model-exchange`, the Python module's string).

use serde::Deserialize;
use serde_json::Value;

/// One Model Exchange run of the loop. Variable names are `controller.NAME` or `plant.NAME`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeExperiment {
    /// Start time t0.
    #[serde(default)]
    pub t0: f64,
    /// End time (declared to the FMUs in fmi2SetupExperiment). It is not a monitoring
    /// instant: an event due exactly at it is not taken.
    pub stop_time: f64,
    /// CVODE's relative tolerance (also handed to the FMUs in fmi2SetupExperiment).
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance of every state; absent: rtol times each state's nominal
    /// (fmi2GetNominalsOfContinuousStates after initialization).
    #[serde(default)]
    pub atol: Option<f64>,
    /// CVODE's largest step; absent: no limit.
    #[serde(default)]
    pub max_step: Option<f64>,
    /// Spacing of the output grid t0 + k h (k >= 1) at which rows are recorded from the
    /// solver's dense output; absent: event rows only.
    #[serde(default)]
    pub output_interval: Option<f64>,
    /// The run stops after this many event iterations.
    #[serde(default = "default_max_events")]
    pub max_events: u64,
    /// (from, to) pairs: an output of one FMU to an input of the other, of the same type.
    pub connections: Vec<(String, String)>,
    /// Start values (parameters, inputs), set before fmi2EnterInitializationMode, in order.
    #[serde(default)]
    pub start: Vec<(String, Value)>,
    /// Signals recorded at every row (after the connections of that instant are exchanged).
    #[serde(default)]
    pub record: Vec<String>,
}

fn default_rtol() -> f64 {
    1e-8
}

fn default_max_events() -> u64 {
    50_000_000
}

impl MeExperiment {
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| format!("bad Model Exchange run configuration: {e}"))
    }
}

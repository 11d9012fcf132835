//! What one run asks for: the coupling, the connections by variable names, start values,
//! tunable changes, the time grid and the signals to record. Read from JSON (the command's
//! file, the Python module's string) with serde.

use serde::Deserialize;
use serde_json::Value;

use crate::summary::Summary;

/// How the controller's outputs reach the plant over a step [t, t+h].
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Coupling {
    /// The reference master of semantics section 4: the plant gets u(t) and the ramp
    /// (u(t+h) - u(t)) / h through fmi2SetRealInputDerivatives.
    #[default]
    Derivative,
    /// u(t) held over the step (a master without input derivatives).
    Hold,
}

/// One run of the loop. Variable names are `controller.NAME` or `plant.NAME` (the name as in
/// that FMU's modelDescription.xml).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Start time t0.
    #[serde(default)]
    pub t0: f64,
    /// Communication step h.
    pub h: f64,
    /// Number of communication steps: the grid is t_i = t0 + i h, i = 0..=steps.
    pub steps: usize,
    /// Declare the stop time t0 + steps h in fmi2SetupExperiment (default true).
    #[serde(default = "yes")]
    pub set_stop_time: bool,
    #[serde(default)]
    pub coupling: Coupling,
    /// Also hand the plant's output derivatives (order 1) of the plant-to-controller Real
    /// connections to the controller with fmi2SetRealInputDerivatives.
    #[serde(default)]
    pub ctrl_derivatives: bool,
    /// (from, to) pairs: an output of one FMU to an input of the other, of the same type.
    pub connections: Vec<(String, String)>,
    /// Start values (parameters, inputs), set before fmi2EnterInitializationMode, in order.
    #[serde(default)]
    pub start: Vec<(String, Value)>,
    /// (t, name, value): set at the first communication point t_i >= t (inputs and tunable
    /// parameters only), before that point's inputs are exchanged.
    #[serde(default)]
    pub changes: Vec<(f64, String, Value)>,
    /// Signals recorded at every communication point t_i: a controller variable after the
    /// master set the controller's inputs of t_i, a plant variable after it set the plant's.
    #[serde(default)]
    pub record: Vec<String>,
    /// Figures folded from signals at every communication point (sampled as `record`
    /// samples them), returned by name; a signal summarized but not in `record` is not
    /// kept.
    #[serde(default)]
    pub summaries: Vec<Summary>,
}

fn yes() -> bool {
    true
}

impl Experiment {
    pub fn from_json(text: &str) -> Result<Self, String> {
        serde_json::from_str(text).map_err(|e| format!("bad run configuration: {e}"))
    }
}

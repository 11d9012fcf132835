//! Plant parameters (semantics section 6), their Section V-A defaults and validation.

use nalgebra::DVector;
use std::fmt;

use crate::linear_model::LinearModel;
use crate::model_checks::{BrokenRule, dimensions, finite_entries, finite_scalars};

/// The parameters of `x' = A x + B (u + d)`, `y = C x`, with
/// `d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParameters {
    /// `A`, `B`, `C`.
    pub model: LinearModel,
    /// Initial state, length n.
    pub x0: DVector<f64>,
    /// `dAmplitude`.
    pub d_amplitude: f64,
    /// `dFrequency` in rad/s.
    pub d_frequency: f64,
    /// `dPhase` in rad.
    pub d_phase: f64,
    /// `dOffset`.
    pub d_offset: f64,
}

impl PlantParameters {
    /// Defaults for dimension `n`: the paper's Section V-A plant, the model
    /// [`LinearModel::section_va`] with `x0 = [1, 0]` (`[1]` for n == 1, padded with zeros
    /// for n > 2) and `d = 0.5 sin(10 t)`.
    pub fn section_va(n: usize) -> Self {
        let mut x0 = DVector::zeros(n);
        if n >= 1 {
            x0[0] = 1.0;
        }
        Self {
            model: LinearModel::section_va(n),
            x0,
            d_amplitude: 0.5,
            d_frequency: 10.0,
            d_phase: 0.0,
            d_offset: 0.0,
        }
    }

    /// The state dimension n (the number of rows of `A`).
    pub fn n(&self) -> usize {
        self.model.n()
    }

    /// Checks that every value is finite and the dimensions agree (`A` square with
    /// n >= 1, `B`, `C`, `x0` of length n). The error names the parameter by its FMI name.
    pub fn validate(&self) -> Result<(), PlantParameterError> {
        let LinearModel { a, b, c } = &self.model;
        let vectors = [("B", b), ("C", c), ("x0", &self.x0)];
        dimensions(a, &vectors.map(|(name, v)| (name, v.len())))
            .and_then(|()| finite_entries(a, &vectors))
            .and_then(|()| finite_scalars(&self.disturbance_parameters()))
            .map_err(PlantParameterError::from)
    }

    /// The tunable parameters of d(t) with their names [`DISTURBANCE_NAMES`].
    pub(crate) fn disturbance_parameters(&self) -> [(&'static str, f64); 4] {
        let values = [
            self.d_amplitude,
            self.d_frequency,
            self.d_phase,
            self.d_offset,
        ];
        std::array::from_fn(|i| (DISTURBANCE_NAMES[i], values[i]))
    }
}

/// The FMI names of the disturbance's tunable parameters, in the order of the serialized state.
pub(crate) const DISTURBANCE_NAMES: [&str; 4] = ["dAmplitude", "dFrequency", "dPhase", "dOffset"];

/// A plant parameter breaks a rule; `parameter` is its FMI name (`"A"`, `"B"`, `"C"`,
/// `"x0"`, `"dAmplitude"`, `"dFrequency"`, `"dPhase"`, `"dOffset"`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlantParameterError {
    /// The FMI name of the offending parameter.
    pub parameter: &'static str,
    /// The rule it breaks, as a sentence naming the parameter (e.g. "B[2] = NaN must be
    /// finite").
    pub message: String,
}

impl From<BrokenRule> for PlantParameterError {
    fn from((parameter, message): BrokenRule) -> Self {
        Self { parameter, message }
    }
}

impl fmt::Display for PlantParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plant parameter {}: {}", self.parameter, self.message)
    }
}

impl std::error::Error for PlantParameterError {}

//! Controller parameters, their defaults and their validation (semantics sections 1, 3, 5, 8).

use std::fmt;

use nalgebra::{DMatrix, DVector};

use super::constants::{induced_norm, relative_degree_gain};
use crate::linear_model::LinearModel;
use crate::model_checks::{BrokenRule, dimensions, each_scalar, finite_entries, finite_scalars};

/// Which triggering rule decides the sampling instants t_k (semantics section 3, Table I).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TriggerMode {
    /// Baseline: `t - t_k >= samplePeriod` (0: every monitoring instant).
    Periodic = 1,
    /// Output sampling with continuous monitoring: `g |y(t) - y_k| - gamma >= 0`.
    OutputSampling = 2,
    /// Output-estimate sampling with continuous monitoring, eqs. (12), (14):
    /// `g |y(t) - yhat_k| - gamma >= 0`.
    EstimateSampling = 3,
    /// Output-estimate sampling with intermittent monitoring, eqs. (17)-(19), as the
    /// self-trigger of semantics [I-4].
    Intermittent = 4,
}

impl TriggerMode {
    /// Every mode, in enumeration order.
    pub const ALL: [TriggerMode; 4] = [
        TriggerMode::Periodic,
        TriggerMode::OutputSampling,
        TriggerMode::EstimateSampling,
        TriggerMode::Intermittent,
    ];

    /// The mode with enumeration value `v` (1..=4), if any.
    pub fn from_i32(v: i32) -> Option<Self> {
        Self::ALL.into_iter().find(|m| *m as i32 == v)
    }

    /// The enumeration item's name in the FMU's model description.
    pub fn name(self) -> &'static str {
        match self {
            TriggerMode::Periodic => "periodic",
            TriggerMode::OutputSampling => "outputSampling",
            TriggerMode::EstimateSampling => "estimateSampling",
            TriggerMode::Intermittent => "intermittent",
        }
    }
}

/// Every parameter of the controller FMU (semantics section 5), with the names of docs/semantics.md in the docs.
#[derive(Clone, Debug, PartialEq)]
pub struct Parameters {
    /// `A`, `B`, `C`: the plant model, eq. (1).
    pub model: LinearModel,
    /// `lambda`: sliding surface s = y' + lambda y, eq. (2).
    pub lambda: f64,
    /// `K`: switching gain, eq. (13).
    pub k: f64,
    /// `beta`: linear estimator gain, eq. (7).
    pub beta: f64,
    /// `rho`: nonlinear estimator gain, eq. (7).
    pub rho: f64,
    /// `epsilon`: boundary layer of nu, eq. (7).
    pub epsilon: f64,
    /// `gamma`: triggering threshold, eqs. (14), (18).
    pub gamma: f64,
    /// `theta`: intermittent rule, eq. (19).
    pub theta: f64,
    /// `trigger`: the triggering rule (semantics section 3).
    pub trigger: TriggerMode,
    /// `samplePeriod`: period of [`TriggerMode::Periodic`]; 0 samples at every communication point.
    pub sample_period: f64,
    /// `tauMin`: minimum inter-event time, honoured in every mode (default 1e-3 s:
    /// continuous monitoring needs it, semantics section 10).
    pub tau_min: f64,
    /// `uStart`: u(t0) unless `start_on_surface`.
    pub u_start: f64,
    /// `startOnSurface`: u(t0) = -sx x0 / CB, so that shat(t0) = 0 (semantics section 4).
    pub start_on_surface: bool,
    /// `estimatorTolerance`: absolute local error bound (units of y) of the estimator's integration.
    pub estimator_tolerance: f64,
    /// `uMin`, `uMax`: actuator limits, u kept in [uMin, uMax] with conditional integration
    /// of the law (semantics section 11; default -inf, +inf: the paper's law).
    pub u_min: f64,
    pub u_max: f64,
}

/// A parameter breaks a rule; `parameter` is its name, `message` a sentence naming both.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ParameterError {
    /// Name of the offending parameter ("A", "epsilon", "tauMin", ...).
    pub parameter: &'static str,
    /// What is wrong, naming the parameter and the rule it breaks.
    pub message: String,
}

impl ParameterError {
    pub(crate) fn new(parameter: &'static str, message: String) -> Self {
        Self { parameter, message }
    }
}

impl fmt::Display for ParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ParameterError {}

impl From<BrokenRule> for ParameterError {
    fn from((parameter, message): BrokenRule) -> Self {
        Self::new(parameter, message)
    }
}

impl Default for Parameters {
    fn default() -> Self {
        Self::section_va(2)
    }
}

impl Parameters {
    /// Defaults (semantics section 5) for state dimension n: the model of the paper's
    /// Section V-A example ([`LinearModel::section_va`]) and its gains.
    pub fn section_va(n: usize) -> Self {
        Self {
            model: LinearModel::section_va(n),
            lambda: 20.0,
            k: 50.0,
            beta: 0.1,
            rho: 50.0,
            epsilon: 0.5,
            gamma: 1.0,
            theta: 0.5,
            trigger: TriggerMode::EstimateSampling,
            sample_period: 0.0,
            tau_min: 1e-3,
            u_start: 0.0,
            start_on_surface: false,
            estimator_tolerance: 1e-10,
            u_min: f64::NEG_INFINITY,
            u_max: f64::INFINITY,
        }
    }

    /// The spring-mass-damper example of Section V-B, eqs. (28)-(29), with semantics section 8's
    /// completions: startOnSurface true, theta = 0.5 (x0 = [0.1, 0] is the caller's).
    pub fn spring_mass_damper() -> Self {
        Self {
            model: LinearModel {
                a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -30.0, -0.65]),
                b: DVector::from_column_slice(&[0.0, 0.001]),
                c: DVector::from_column_slice(&[1.0, 8.5]),
            },
            lambda: 0.05,
            k: 0.001,
            beta: 2.0,
            rho: 5.0,
            epsilon: 1e-5,
            gamma: 0.1,
            theta: 0.5,
            start_on_surface: true,
            ..Self::section_va(2)
        }
    }

    /// State dimension n (the number of rows of A).
    pub fn n(&self) -> usize {
        self.model.n()
    }

    /// Checks every rule of semantics sections 1, 3 and 5: dimensions consistent (n >= 1), all
    /// values finite, CB != 0, ||A|| > 0, epsilon, rho, gamma, theta, estimatorTolerance > 0,
    /// beta, K, samplePeriod, tauMin >= 0, uMin < uMax (infinite allowed, NaN not). The first
    /// broken rule is reported.
    pub fn validate(&self) -> Result<(), ParameterError> {
        let LinearModel { a, b, c } = &self.model;
        dimensions(a, &[("B", b.len()), ("C", c.len())])
            .and_then(|()| finite_entries(a, &[("B", b), ("C", c)]))
            .and_then(|()| {
                finite_scalars(&[
                    ("lambda", self.lambda),
                    ("K", self.k),
                    ("beta", self.beta),
                    ("rho", self.rho),
                    ("epsilon", self.epsilon),
                    ("gamma", self.gamma),
                    ("theta", self.theta),
                    ("samplePeriod", self.sample_period),
                    ("tauMin", self.tau_min),
                    ("uStart", self.u_start),
                    ("estimatorTolerance", self.estimator_tolerance),
                ])
            })
            .map_err(ParameterError::from)?;
        if relative_degree_gain(self).is_none() {
            let cb = c.dot(b);
            return Err(ParameterError::new(
                "C",
                format!(
                    "CB = C B = {cb}: the output must have relative degree one, CB != 0 (semantics section 1)"
                ),
            ));
        }
        if induced_norm(a) <= 0.0 {
            return Err(ParameterError::new(
                "A",
                "||A|| = 0: A must be non-zero, beta1 = gamma / ||A|| (semantics section 1)".into(),
            ));
        }
        each_scalar(
            &[
                ("epsilon", self.epsilon),
                ("rho", self.rho),
                ("gamma", self.gamma),
                ("theta", self.theta),
                ("estimatorTolerance", self.estimator_tolerance),
            ],
            |v| v <= 0.0,
            "must be > 0",
        )
        .and_then(|()| {
            each_scalar(
                &[
                    ("beta", self.beta),
                    ("K", self.k),
                    ("samplePeriod", self.sample_period),
                    ("tauMin", self.tau_min),
                ],
                |v| v < 0.0,
                "must be >= 0",
            )
        })
        .map_err(ParameterError::from)?;
        self.validate_limits()
    }

    /// uMin < uMax, neither NaN (semantics section 11): an empty or undefined range of the
    /// control is refused.
    pub fn validate_limits(&self) -> Result<(), ParameterError> {
        each_scalar(
            &[("uMin", self.u_min), ("uMax", self.u_max)],
            f64::is_nan,
            "is refused: an actuator limit must be a number (+-inf for none)",
        )?;
        if self.u_min >= self.u_max {
            return Err(ParameterError::new(
                "uMin",
                format!(
                    "uMin = {} must be < uMax = {}: the control's range [uMin, uMax] would be empty or a point",
                    self.u_min, self.u_max
                ),
            ));
        }
        Ok(())
    }
}

//! Plant parameters (semantics section 6), their Section V-A defaults and validation.

use nalgebra::{DMatrix, DVector};
use std::fmt;

/// The parameters of `x' = A x + B (u + d)`, `y = C x`, with
/// `d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn`.
#[derive(Clone, Debug, PartialEq)]
pub struct PlantParameters {
    /// `A`, n x n.
    pub a: DMatrix<f64>,
    /// `B`, length n.
    pub b: DVector<f64>,
    /// `C` (a row), length n.
    pub c: DVector<f64>,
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
    /// Defaults for dimension `n`.
    ///
    /// `n == 2` is exactly the paper's Section V-A plant: `A = [[0, 0.5], [-15, -0.5]]`,
    /// `B = [0, 0.02]`, `C = [0.8, 1.5]`, `x0 = [1, 0]`, `d = 0.5 sin(10 t)`.
    /// `n > 2`: that 2x2 block top-left, -1 on the rest of the diagonal, `B`, `C` and `x0`
    /// padded with zeros. `n == 1`: `A = [[-0.5]]`, `B = [0.02]`, `C = [1.5]`, `x0 = [1]`.
    /// `n == 0` gives empty matrices (which [`validate`](Self::validate) rejects).
    pub fn section_va(n: usize) -> Self {
        let mut a = DMatrix::zeros(n, n);
        let mut b = DVector::zeros(n);
        let mut c = DVector::zeros(n);
        let mut x0 = DVector::zeros(n);
        if n == 1 {
            a[(0, 0)] = -0.5;
            b[0] = 0.02;
            c[0] = 1.5;
            x0[0] = 1.0;
        } else if n >= 2 {
            a[(0, 1)] = 0.5;
            a[(1, 0)] = -15.0;
            a[(1, 1)] = -0.5;
            for i in 2..n {
                a[(i, i)] = -1.0;
            }
            b[1] = 0.02;
            c[0] = 0.8;
            c[1] = 1.5;
            x0[0] = 1.0;
        }
        Self {
            a,
            b,
            c,
            x0,
            d_amplitude: 0.5,
            d_frequency: 10.0,
            d_phase: 0.0,
            d_offset: 0.0,
        }
    }

    /// The state dimension n (the number of rows of `A`).
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Checks that every value is finite and the dimensions agree (`A` square with
    /// n >= 1, `B`, `C`, `x0` of length n). The error names the parameter by its FMI name.
    pub fn validate(&self) -> Result<(), PlantParameterError> {
        let n = self.a.nrows();
        if n == 0 {
            return Err(PlantParameterError::new(
                "A",
                "must have at least one row (n >= 1)",
            ));
        }
        if self.a.ncols() != n {
            return Err(PlantParameterError::new(
                "A",
                format!("must be square, but is {} x {}", n, self.a.ncols()),
            ));
        }
        for (name, len) in [
            ("B", self.b.len()),
            ("C", self.c.len()),
            ("x0", self.x0.len()),
        ] {
            if len != n {
                return Err(PlantParameterError::new(
                    name,
                    format!("must have length n = {n} (the size of A), but has length {len}"),
                ));
            }
        }
        if let Some((k, v)) = self.a.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            // nalgebra stores column-major: element k is row k % n, column k / n.
            return Err(PlantParameterError::new(
                "A",
                format!("must be finite, but A[{},{}] is {v}", k % n + 1, k / n + 1),
            ));
        }
        for (name, vec) in [("B", &self.b), ("C", &self.c), ("x0", &self.x0)] {
            if let Some((i, v)) = vec.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(PlantParameterError::new(
                    name,
                    format!("must be finite, but {name}[{}] is {v}", i + 1),
                ));
            }
        }
        for (name, v) in [
            ("dAmplitude", self.d_amplitude),
            ("dFrequency", self.d_frequency),
            ("dPhase", self.d_phase),
            ("dOffset", self.d_offset),
        ] {
            if !v.is_finite() {
                return Err(PlantParameterError::new(
                    name,
                    format!("must be finite, but is {v}"),
                ));
            }
        }
        Ok(())
    }
}

/// A plant parameter breaks a rule; `parameter` is its FMI name (`"A"`, `"B"`, `"C"`,
/// `"x0"`, `"dAmplitude"`, `"dFrequency"`, `"dPhase"`, `"dOffset"`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlantParameterError {
    /// The FMI name of the offending parameter.
    pub parameter: &'static str,
    /// The rule it breaks, as a sentence fragment (e.g. "must be finite, but is NaN").
    pub message: String,
}

impl PlantParameterError {
    pub(crate) fn new(parameter: &'static str, message: impl Into<String>) -> Self {
        Self {
            parameter,
            message: message.into(),
        }
    }
}

impl fmt::Display for PlantParameterError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "plant parameter {} {}", self.parameter, self.message)
    }
}

impl std::error::Error for PlantParameterError {}

//! Constants computed once at initialization, never per step (semantics section 1).

use nalgebra::{DMatrix, DVector};

use super::parameters::{ParameterError, Parameters};
use crate::linear_model::LinearModel;

/// The gains and bounds derived from the parameters (semantics section 1). `||.||` is the induced
/// 2-norm (largest singular value) of a matrix and the Euclidean norm of a vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Constants {
    /// CB = C B, non-zero (relative degree one), eq. (5).
    pub cb: f64,
    /// CA = C A (a row, stored as a column), eq. (5).
    pub ca: DVector<f64>,
    /// kx = C A A + lambda C A (row), the state gain of eqs. (4), (13).
    pub kx: DVector<f64>,
    /// ku = C A B + lambda C B, the control gain of eqs. (4), (13).
    pub ku: f64,
    /// sx = C A + lambda C (row), the state part of the sliding variable, eqs. (3), (9).
    pub sx: DVector<f64>,
    /// g = ||A||^2 + |lambda| ||A||, the gain of trigger (14).
    pub g: f64,
    /// ||A||.
    pub norm_a: f64,
    /// ||C||.
    pub norm_c: f64,
    /// rho1(r) = rho1_gain r with rho1_gain = ||A|| + |lambda| ||C||, semantics [I-1].
    pub rho1_gain: f64,
    /// beta1 = gamma / ||A||, eqs. (16), (18).
    pub beta1: f64,
    /// The ultimate band of Theorem 2, |s| < gamma / ||A||.
    pub s_band: f64,
}

/// The induced 2-norm (largest singular value) of `a`; 0 for an empty matrix.
pub(crate) fn induced_norm(a: &DMatrix<f64>) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    a.clone().svd(false, false).singular_values.max()
}

/// CB = C B when it is usable as a relative-degree-one gain: non-zero and not a rounding
/// residue (|CB| > 8 eps ||C|| ||B||, i.e. C and B are not numerically orthogonal).
pub(crate) fn relative_degree_gain(p: &Parameters) -> Option<f64> {
    let LinearModel { b, c, .. } = &p.model;
    let cb = c.dot(b);
    let floor = 8.0 * f64::EPSILON * c.norm() * b.norm();
    (cb.is_finite() && cb != 0.0 && cb.abs() > floor).then_some(cb)
}

impl Constants {
    /// Validates `p` ([`Parameters::validate`]) and computes the constants of semantics section 1.
    pub fn new(p: &Parameters) -> Result<Self, ParameterError> {
        p.validate()?;
        let LinearModel { a, b, c } = &p.model;
        let cb = c.dot(b);
        let ca: DVector<f64> = a.tr_mul(c); // (C A)^T = A^T C^T
        let caa: DVector<f64> = a.tr_mul(&ca); // (C A A)^T
        let kx = &caa + &ca * p.lambda;
        let ku = ca.dot(b) + p.lambda * cb;
        let sx = &ca + c * p.lambda;
        let norm_a = induced_norm(a);
        let norm_c = c.norm();
        let g = norm_a * norm_a + p.lambda.abs() * norm_a;
        let rho1_gain = norm_a + p.lambda.abs() * norm_c;
        let beta1 = p.gamma / norm_a;
        let derived_finite = [cb, ku, norm_a, norm_c, g, rho1_gain, beta1]
            .iter()
            .chain(ca.iter())
            .chain(kx.iter())
            .chain(sx.iter())
            .all(|v| v.is_finite());
        if !derived_finite {
            return Err(ParameterError::new(
                "A",
                format!(
                    "the constants of semantics section 1 (C A, C A A + lambda C A, ||A||, g = {g}, ...) overflow: A, B, C or lambda are too large"
                ),
            ));
        }
        Ok(Self {
            cb,
            ca,
            kx,
            ku,
            sx,
            g,
            norm_a,
            norm_c,
            rho1_gain,
            beta1,
            s_band: beta1,
        })
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.ca.len()
    }
}

//! Integration of the output estimator over one communication step (SPEC section 4).
//!
//! With e = y - yhat, eqs. (5)-(7) give the scalar error ODE (the paper's (10) with the
//! measured y' in place of CB d):
//!
//! ```text
//! e'(tau) = y' - CA x(tau) - CB (u(tau) + nu(e)) - beta e,     nu(e) = rho e / (|e| + epsilon)
//! ```
//!
//! Over a step, x(tau) and y(tau) are linear (held, or extrapolated with the master's input
//! derivatives) and u(tau) is a ramp, so the forcing is affine in tau: e' = p + q tau - phi(e)
//! with phi(e) = CB rho e / (|e| + epsilon) + beta e. Inside the boundary layer |e| < epsilon
//! the problem is stiff (phi' = CB rho / epsilon + beta at e = 0), so it is solved with the
//! L-stable, stiffly accurate Rosenbrock method RODAS3 (order 3, embedded order 2; Sandu et
//! al. 1997, Hairer & Wanner IV.7) under absolute local error control. The scalar Jacobian is
//! exact, so the linear system of each stage is a division.

use std::fmt;

/// The estimator could not finish a step (the only failure of [`super::Controller::step`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StepError(pub String);

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for StepError {}

/// Upper bound on the sub-steps (accepted and rejected) of one call of [`integrate`].
pub const MAX_SUBSTEPS: u32 = 1_000_000;

/// e' = p + q tau - CB rho e / (|e| + epsilon) - beta e over tau in [0, h].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorOde {
    /// Forcing at tau = 0: y' - CA x(t) - CB u(t).
    pub p: f64,
    /// Slope of the forcing: -CA x' - CB u' = -CA x' - omega.
    pub q: f64,
    /// CB rho.
    pub cb_rho: f64,
    /// epsilon.
    pub epsilon: f64,
    /// beta.
    pub beta: f64,
}

impl ErrorOde {
    /// The right-hand side at (tau, e).
    pub fn rhs(&self, tau: f64, e: f64) -> f64 {
        self.p + self.q * tau - self.cb_rho * e / (e.abs() + self.epsilon) - self.beta * e
    }

    /// d rhs / d e = -(CB rho epsilon / (|e| + epsilon)^2 + beta).
    pub fn jacobian(&self, e: f64) -> f64 {
        let d = e.abs() + self.epsilon;
        -(self.cb_rho * self.epsilon / (d * d) + self.beta)
    }
}

/// Result of one RODAS3 step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rodas3Step {
    /// The order-3 solution.
    pub e: f64,
    /// The embedded error estimate (order-3 minus order-2 solution).
    pub err: f64,
    /// A bound on the rounding error of the update, |e| + sum |M_i K_i| times a few ulps.
    pub rounding: f64,
}

/// One step of RODAS3 from (tau, e) with step dt, in the formulation
/// (1/(dt gamma) - J) K_i = f(tau + alpha_i dt, e + sum a_ij K_j) + sum c_ij K_j / dt + dt gamma_i f_t,
/// e_new = e + sum m_i K_i, err = sum e_i K_i. Returns `None` if the stage matrix is singular.
pub fn rodas3_step(ode: &ErrorOde, tau: f64, e: f64, dt: f64) -> Option<Rodas3Step> {
    const GAMMA: f64 = 0.5;
    const C21: f64 = 4.0;
    const C31: f64 = 1.0;
    const C32: f64 = -1.0;
    const C41: f64 = 1.0;
    const C42: f64 = -1.0;
    const C43: f64 = -8.0 / 3.0;
    const GAMMA1: f64 = 0.5;
    const GAMMA2: f64 = 1.5;
    let j = ode.jacobian(e);
    let g = 1.0 / (dt * GAMMA) - j;
    if !(g.is_finite() && g.abs() > f64::MIN_POSITIVE) {
        return None;
    }
    let ft = ode.q;
    // Stage 1 (alpha = 0).
    let f1 = ode.rhs(tau, e);
    let k1 = (f1 + dt * GAMMA1 * ft) / g;
    // Stage 2: a_2j = 0, alpha = 0, so f2 = f1.
    let k2 = (f1 + C21 * k1 / dt + dt * GAMMA2 * ft) / g;
    // Stage 3: e + 2 K1 at tau + dt.
    let f3 = ode.rhs(tau + dt, e + 2.0 * k1);
    let k3 = (f3 + (C31 * k1 + C32 * k2) / dt) / g;
    // Stage 4: e + 2 K1 + K3 at tau + dt.
    let f4 = ode.rhs(tau + dt, e + 2.0 * k1 + k3);
    let k4 = (f4 + (C41 * k1 + C42 * k2 + C43 * k3) / dt) / g;
    let e_new = e + 2.0 * k1 + k3 + k4;
    let rounding = 16.0 * f64::EPSILON * (e.abs() + 2.0 * k1.abs() + k3.abs() + k4.abs());
    Some(Rodas3Step {
        e: e_new,
        err: k4.abs(),
        rounding,
    })
}

/// Outcome of [`integrate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Integration {
    /// e(h).
    pub e: f64,
    /// The sub-step size to try first in the next call.
    pub next_dt: f64,
    /// Accepted sub-steps.
    pub accepted: u32,
    /// Rejected sub-steps.
    pub rejected: u32,
}

const SAFETY: f64 = 0.9;
const FAC_MIN: f64 = 0.2;
const FAC_MAX: f64 = 5.0;

fn step_factor(err: f64, tol: f64) -> f64 {
    if err <= 0.0 {
        FAC_MAX
    } else {
        SAFETY * (tol / err).cbrt()
    }
}

/// Integrates `ode` from e(0) = `e0` over [0, h] with local error |err| <= `tol` per accepted
/// sub-step (absolute; never below a few ulps of the solution, which rounding cannot beat),
/// starting with sub-step min(`dt0`, h) (pass `f64::INFINITY` for "the whole step").
/// At most `max_substeps` attempts, else [`StepError`].
pub fn integrate(
    ode: &ErrorOde,
    e0: f64,
    h: f64,
    tol: f64,
    dt0: f64,
    max_substeps: u32,
) -> Result<Integration, StepError> {
    let mut dt = if dt0 > 0.0 { dt0.min(h) } else { h };
    let dt_min = h * 1e-15;
    let mut tau = 0.0;
    let mut e = e0;
    let mut accepted = 0u32;
    let mut rejected = 0u32;
    let mut last_rejected = false;
    let mut next_dt = dt;
    while tau < h {
        if accepted + rejected >= max_substeps {
            return Err(StepError(format!(
                "the estimator could not reach its tolerance {tol:e} within {max_substeps} \
                 sub-steps (reached {tau:e} of a step of {h:e}, e = {e:e})"
            )));
        }
        let remaining = h - tau;
        // Take the rest of the step if it is within 1% of the proposal.
        let last = dt >= remaining * 0.99;
        let this_dt = if last { remaining } else { dt };
        let attempt = rodas3_step(ode, tau, e, this_dt);
        match attempt {
            Some(s) if s.e.is_finite() && s.err.is_finite() && s.err <= tol.max(s.rounding) => {
                accepted += 1;
                let tol_eff = tol.max(s.rounding);
                let cap = if last_rejected { 1.0 } else { FAC_MAX };
                let fac = step_factor(s.err, tol_eff).clamp(FAC_MIN, cap);
                let proposal = this_dt * fac;
                tau = if last { h } else { tau + this_dt };
                e = s.e;
                last_rejected = false;
                // A clipped final sub-step says nothing against the unclipped proposal.
                next_dt = if last && fac >= 1.0 {
                    proposal.max(dt)
                } else {
                    proposal
                };
                dt = next_dt;
            }
            other => {
                rejected += 1;
                let fac = match other {
                    Some(s) if s.err.is_finite() => {
                        step_factor(s.err, tol.max(s.rounding)).clamp(FAC_MIN, SAFETY)
                    }
                    _ => FAC_MIN,
                };
                dt = this_dt * fac;
                last_rejected = true;
                if dt.is_nan() || dt <= dt_min {
                    return Err(StepError(format!(
                        "the estimator's sub-step fell below {dt_min:e} at {tau:e} of a step of \
                         {h:e} (e = {e:e}): its equation is not finite or the tolerance {tol:e} \
                         is out of reach"
                    )));
                }
            }
        }
    }
    Ok(Integration {
        e,
        next_dt,
        accepted,
        rejected,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A smooth, non-autonomous, nonlinear case (e stays > 0): RODAS3 must show order 3.
    #[test]
    fn rodas3_has_order_three() {
        let ode = ErrorOde {
            p: 3.0,
            q: -2.0,
            cb_rho: 1.5,
            epsilon: 0.5,
            beta: 0.1,
        };
        let solve = |n: u32| {
            let dt = 1.0 / f64::from(n);
            let mut e = 1.0;
            for i in 0..n {
                e = rodas3_step(&ode, f64::from(i) * dt, e, dt).unwrap().e;
            }
            e
        };
        let reference = solve(20_000);
        let e1 = (solve(20) - reference).abs();
        let e2 = (solve(40) - reference).abs();
        let ratio = e1 / e2;
        assert!(ratio > 6.5 && ratio < 10.0, "global error ratio {ratio}");
    }
}

//! Integration of the output estimator over one communication step (semantics section 4).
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
//! the problem is stiff (phi' = CB rho / epsilon + beta at e = 0) and strongly nonlinear on the
//! scale epsilon (phi has a kink in its curvature at e = 0). It is solved with the L-stable,
//! stiffly accurate SDIRK4 of Hairer & Wanner (order 4, embedded order 3) under absolute local
//! error control: a step never straddles a fast zero crossing of e, where nu(e) jumps
//! ([`crossing_fraction`]), and a step across e = 0 inside the boundary layer is checked
//! by step doubling ([`kink_checked_step`]); each stage's scalar implicit equation is solved
//! in closed form for CB rho >= 0 (a quadratic, `StageQuadratic`), else by Newton's method
//! (to 1e-3 of the tolerance, or a few ulps). (A linearly implicit Rosenbrock method was
//! tried first: its single linearization per step misjudges steps across the kink, and its
//! error estimate accepted wrong steps at loose tolerances when epsilon = 1e-9.)

use std::fmt;

use super::law;

/// The controller could not finish a step (the only failure of [`super::Controller::step`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepError {
    /// The work budget of one step ([`MAX_SUBSTEPS`]) ran out: a shorter step would succeed.
    OverBudget(String),
    /// No step can succeed: the equation is not finite, or an input is malformed.
    Failed(String),
}

impl StepError {
    /// The sentence that names the cause.
    pub fn message(&self) -> &str {
        match self {
            StepError::OverBudget(m) | StepError::Failed(m) => m,
        }
    }
}

impl fmt::Display for StepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.message())
    }
}

impl std::error::Error for StepError {}

/// The work budget of one communication step: at most this many sub-steps (accepted and
/// rejected) per call of [`integrate`]. Chosen from measurements (docs/reliability.md, "The step budget"):
/// a sub-step costs at most about 0.5 us, so a step gives up within about 50 ms, while the
/// most demanding successful steps of the adversarial search need far fewer.
pub const MAX_SUBSTEPS: u32 = 100_000;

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
        self.p + self.q * tau - self.phi(e)
    }

    /// phi(e) = CB rho e / (|e| + epsilon) + beta e = CB nu(e) + beta e, eq. (7): the
    /// injection of yhat' ([`law::yhat_dot`]), so that e' = y' - yhat'.
    pub fn phi(&self, e: f64) -> f64 {
        law::estimator_injection(e, self.cb_rho, self.epsilon, self.beta)
    }

    /// phi'(e) = CB rho epsilon / (|e| + epsilon)^2 + beta (= -d rhs / d e).
    pub fn dphi(&self, e: f64) -> f64 {
        let d = e.abs() + self.epsilon;
        self.cb_rho * self.epsilon / (d * d) + self.beta
    }

    /// (phi(e), phi'(e)) with one division.
    fn phi_and_dphi(&self, e: f64) -> (f64, f64) {
        let inv = 1.0 / (e.abs() + self.epsilon);
        let nu_gain = self.cb_rho * inv;
        (
            nu_gain * e + self.beta * e,
            nu_gain * self.epsilon * inv + self.beta,
        )
    }
}

/// Result of one SDIRK4 step.
#[derive(Clone, Copy, Debug, PartialEq)]
struct SdirkStep {
    /// The order-4 solution (the last stage: the method is stiffly accurate).
    e: f64,
    /// The embedded error estimate |order-4 - order-3 solution|, filtered by
    /// (1 + dt gamma phi')^-1 (Hairer & Wanner IV.8) so that damped stiff transients do not
    /// inflate it.
    err: f64,
    /// A bound on the rounding error of the step, a few ulps of the values combined.
    rounding: f64,
    /// Whether the step's values (start, stages, end) take both signs: e crossed zero, where
    /// nu(e) turns within |e| ~ epsilon.
    crosses_kink: bool,
}

/// SDIRK4 (Hairer & Wanner, Solving ODEs II, Table IV.6.5): 5 stages, gamma = 1/4, order 4,
/// L-stable and stiffly accurate, with an embedded order-3 solution.
const GAMMA: f64 = 0.25;
/// 1 / gamma (a power of two: multiplying by it is exact).
const INV_GAMMA: f64 = 4.0;
const C: [f64; 5] = [0.25, 0.75, 11.0 / 20.0, 0.5, 1.0];
const A: [[f64; 4]; 5] = [
    [0.0, 0.0, 0.0, 0.0],
    [0.5, 0.0, 0.0, 0.0],
    [17.0 / 50.0, -1.0 / 25.0, 0.0, 0.0],
    [371.0 / 1360.0, -137.0 / 2720.0, 15.0 / 544.0, 0.0],
    [25.0 / 24.0, -49.0 / 48.0, 125.0 / 16.0, -85.0 / 12.0],
];
/// b - bhat, with b = the last row of A (and gamma), bhat = [59/48, -17/96, 225/32, -85/12, 0].
const B_MINUS_BHAT: [f64; 5] = [
    25.0 / 24.0 - 59.0 / 48.0,
    -49.0 / 48.0 + 17.0 / 96.0,
    125.0 / 16.0 - 225.0 / 32.0,
    0.0,
    0.25,
];

/// Newton iterations allowed per stage.
const MAX_NEWTON: u32 = 60;

/// The stage equation E = R - dt gamma phi(E), R = known + dt gamma r, for CB rho >= 0, with
/// the parts that depend only on the step (dt gamma) computed once per step.
///
/// With CB rho >= 0 (beta >= 0 is validated) the left side minus the right is strictly
/// increasing and odd in (E, R), so the root has the sign of R, and multiplying by
/// |E| + epsilon turns the equation into a quadratic with exactly one root of that sign:
/// solved in closed form, with the cancellation-free formula. (Newton's method is a poor fit
/// here: on the steep side of the boundary layer its corrections are tiny far from the root.)
struct StageQuadratic {
    epsilon: f64,
    /// s epsilon + dt gamma CB rho, with s = 1 + dt gamma beta.
    b_offset: f64,
    /// 4 s epsilon.
    four_s_epsilon: f64,
    /// 2 s.
    two_s: f64,
}

impl StageQuadratic {
    fn new(ode: &ErrorOde, dtg: f64) -> Self {
        let s = 1.0 + dtg * ode.beta;
        Self {
            epsilon: ode.epsilon,
            b_offset: s * ode.epsilon + dtg * ode.cb_rho,
            four_s_epsilon: 4.0 * s * ode.epsilon,
            two_s: 2.0 * s,
        }
    }

    /// E for R = `big_r`: s |E| (|E| + eps) + dtg CB rho |E| = |R| (|E| + eps) for |E|, then
    /// sign(E) = sign(R), with `root(b, c)` = sqrt(b^2 + c). `None` if the root is not
    /// finite, or if `root` gives none.
    #[inline(always)]
    fn solve(&self, big_r: f64, root: impl Fn(f64, f64) -> Option<f64>) -> Option<f64> {
        let m = big_r.abs();
        let b = self.b_offset - m;
        let root_disc = root(b, m * self.four_s_epsilon)?;
        let magnitude = if b < 0.0 {
            (root_disc - b) / self.two_s
        } else {
            2.0 * m * self.epsilon / (b + root_disc)
        };
        // Both finite, as comparisons: `is_finite`, or `abs() < INFINITY`, compiles to integer
        // tests on the critical path of every stage. magnitude is >= 0 or NaN (epsilon > 0,
        // and s >= 1 with dt >= 0, beta >= 0), so this is |E| < INFINITY; root_disc likewise.
        let finite = magnitude < f64::INFINITY && root_disc < f64::INFINITY;
        finite.then_some(if m == 0.0 {
            0.0
        } else {
            magnitude.copysign(big_r)
        })
    }
}

/// The stage equation E = R - dt gamma phi(E), R = known + dt gamma r, for CB rho < 0: not
/// monotone, so Newton's method from `guess` is used, the error control keeping dt small.
/// Returns `None` if no finite root is found.
fn newton_stage(ode: &ErrorOde, big_r: f64, dtg: f64, guess: f64, stage_tol: f64) -> Option<f64> {
    let mut x = guess;
    for _ in 0..MAX_NEWTON {
        let (phi, dphi) = ode.phi_and_dphi(x);
        let g = x - big_r + dtg * phi;
        let dg = 1.0 + dtg * dphi;
        if !(g.is_finite() && dg.is_finite()) || dg <= 0.0 {
            return None;
        }
        let next = x - g / dg;
        let dx = (next - x).abs();
        x = next;
        if dx <= stage_tol.max(4.0 * f64::EPSILON * x.abs()) {
            return Some(x);
        }
    }
    None
}

/// sqrt(b^2 + c) for c >= 0 with one square root, wherever b^2 + c neither overflows nor
/// loses precision to underflow; `None` elsewhere, where [`scaled_root_of_sum_of_squares`]
/// takes over. (`hypot(b, sqrt(c))` everywhere would put two square roots and a division on
/// the critical path of every stage.)
#[inline]
fn root_of_sum_of_squares(b: f64, c: f64) -> Option<f64> {
    let sum = b * b + c;
    (sum > 1e-290 && sum < 1e300).then(|| sum.sqrt())
}

/// sqrt(b^2 + c) for c >= 0 (within about an ulp) for any b, c: [`root_of_sum_of_squares`]
/// where it applies, else `hypot`, which scales.
fn scaled_root_of_sum_of_squares(b: f64, c: f64) -> Option<f64> {
    Some(root_of_sum_of_squares(b, c).unwrap_or_else(|| libm::hypot(b, c.sqrt())))
}

/// The larger of two numbers (either of two equal ones), `a` if `b` is NaN: f64::max for an
/// `a` that is not NaN, without its NaN handling's cost.
#[inline]
fn larger(a: f64, b: f64) -> f64 {
    if b > a { b } else { a }
}

/// One SDIRK4 step from (tau, e) with step dt. Each stage's implicit equation is solved in
/// closed form (`StageQuadratic`) for CB rho >= 0, else by Newton's method
/// (`newton_stage`). The stages are combined through their increments d_i = E_i - known_i =
/// dt gamma f_i, taken from the stage equations, which stays accurate when dt phi' is huge:
/// known_i = e + sum_j (A_ij / gamma) d_j and the error estimate sum_i ((b - bhat)_i / gamma) d_i,
/// with 1 / gamma = 4 exact, so no division by dt gamma is on the critical path.
/// Returns `None` if a stage equation could not be solved.
fn sdirk4_step(ode: &ErrorOde, tau: f64, e: f64, dt: f64, stage_tol: f64) -> Option<SdirkStep> {
    let dtg = dt * GAMMA;
    if ode.cb_rho >= 0.0 {
        let quadratic = StageQuadratic::new(ode, dtg);
        // First with square roots only, so that the stages call no function (which would
        // make every step save and restore what lives in registers); where a stage's sum of
        // squares needs scaling (or a stage fails), the step again with `hypot`: the same
        // step where the first succeeds.
        sdirk4_stages(ode, tau, e, dt, |known, r, _| {
            quadratic.solve(known + dtg * r, root_of_sum_of_squares)
        })
        .or_else(|| sdirk4_step_scaled(ode, tau, e, dt))
    } else {
        sdirk4_step_newton(ode, tau, e, dt, stage_tol)
    }
}

/// [`sdirk4_step`] for CB rho >= 0 with [`scaled_root_of_sum_of_squares`].
#[cold]
#[inline(never)]
fn sdirk4_step_scaled(ode: &ErrorOde, tau: f64, e: f64, dt: f64) -> Option<SdirkStep> {
    let dtg = dt * GAMMA;
    let quadratic = StageQuadratic::new(ode, dtg);
    sdirk4_stages(ode, tau, e, dt, |known, r, _| {
        quadratic.solve(known + dtg * r, scaled_root_of_sum_of_squares)
    })
}

/// [`sdirk4_step`] for CB rho < 0, apart so that the closed-form stages stay a tight body.
#[cold]
#[inline(never)]
fn sdirk4_step_newton(
    ode: &ErrorOde,
    tau: f64,
    e: f64,
    dt: f64,
    stage_tol: f64,
) -> Option<SdirkStep> {
    let dtg = dt * GAMMA;
    sdirk4_stages(ode, tau, e, dt, |known, r, guess| {
        newton_stage(ode, known + dtg * r, dtg, guess, stage_tol)
    })
}

/// The five stages of [`sdirk4_step`], with `solve(known_i, r_i, guess_i)` solving stage i's
/// equation E = known_i + dt gamma (r_i - phi(E)), r_i the forcing at tau + c_i dt.
///
/// Written out stage by stage: the compiler keeps the loops over i and j (it loads A and C
/// and tests j at every term), and the stages are most of the work of a step. The sums are
/// those of the loops, term by term in the order of j.
#[inline(always)]
fn sdirk4_stages(
    ode: &ErrorOde,
    tau: f64,
    e: f64,
    dt: f64,
    solve: impl Fn(f64, f64, f64) -> Option<f64>,
) -> Option<SdirkStep> {
    let mut magnitude = e.abs();
    let (mut lowest, mut highest) = (e, e);
    // Stage i from known_i and the predictor `guess` (for Newton's method): its increment d_i
    // and value E_i.
    let mut stage = |i: usize, known: f64, guess: f64| {
        let r = ode.p + ode.q * (tau + C[i] * dt);
        let value = solve(known, r, guess)?;
        // Plain comparisons, not f64::max/min, whose NaN handling costs a few instructions
        // each: value is finite here, and so is known once stage 0 was (known_0 = e).
        magnitude = larger(larger(magnitude, known.abs()), value.abs());
        lowest = if value < lowest { value } else { lowest };
        highest = larger(highest, value);
        Some((value - known, value))
    };
    let a = |i: usize, j: usize| INV_GAMMA * A[i][j];
    // The predictor of stage i > 0 (the last argument): the previous stage's increment
    // carried over (one Newton step fewer).
    let (d0, _) = stage(0, e, e)?;
    let known = e + a(1, 0) * d0;
    let (d1, _) = stage(1, known, known + d0)?;
    let known = e + a(2, 0) * d0 + a(2, 1) * d1;
    let (d2, _) = stage(2, known, known + d1)?;
    let known = e + a(3, 0) * d0 + a(3, 1) * d1 + a(3, 2) * d2;
    let (d3, _) = stage(3, known, known + d2)?;
    let known = e + a(4, 0) * d0 + a(4, 1) * d1 + a(4, 2) * d2 + a(4, 3) * d3;
    let (d4, end) = stage(4, known, known + d3)?;
    let w = |i: usize| INV_GAMMA * B_MINUS_BHAT[i];
    let raw = w(0) * d0 + w(1) * d1 + w(2) * d2 + w(3) * d3 + w(4) * d4;
    Some(SdirkStep {
        e: end,
        err: raw.abs(),
        rounding: 64.0 * f64::EPSILON * magnitude,
        crosses_kink: lowest < 0.0 && highest > 0.0,
    })
}

/// Where a step that crosses e = 0 outside the boundary layer should end instead, as a
/// fraction of it; `None` when the step may stand.
///
/// When e crosses zero fast (the crossing takes far less than the step, as when epsilon is
/// tiny), nu(e) jumps from -rho to rho within the step: e' is practically discontinuous, the
/// method's order and its error estimate collapse there, and the step must not straddle the
/// crossing. So it is cut at the crossing (linear interpolation of e, kept within
/// [0.05, 0.95] of the step) until the step starts within `tol` of zero, where what is left
/// of the jump costs at most about `tol`. Inside the boundary layer (|e| <= epsilon on both
/// ends) nu is smooth on the scale of the step and nothing is done.
fn crossing_fraction(ode: &ErrorOde, e: f64, s: &SdirkStep, tol: f64) -> Option<f64> {
    // (`larger` differs from f64::max only for a NaN e, where `e.abs() > tol` fails anyway.)
    let leaves_layer = larger(e.abs(), s.e.abs()) > ode.epsilon;
    if !(s.crosses_kink && s.e.is_finite() && leaves_layer && e.abs() > tol) {
        return None;
    }
    let fraction = if e.signum() != s.e.signum() {
        e / (e - s.e)
    } else {
        0.5
    };
    Some(fraction.clamp(0.05, 0.95))
}

/// A step across e = 0 inside the boundary layer, checked by step doubling: phi is only C^1
/// at e = 0 (phi'' jumps by 4 CB rho / epsilon^2), which the embedded estimate does not see;
/// the difference between the step and two half steps (whose result is kept) does. Not
/// inlined: it is rare, and inlined it costs [`integrate`]'s every sub-step a few instructions.
#[inline(never)]
fn kink_checked_step(
    ode: &ErrorOde,
    tau: f64,
    e: f64,
    dt: f64,
    stage_tol: f64,
    full: SdirkStep,
) -> Option<SdirkStep> {
    let first = sdirk4_step(ode, tau, e, 0.5 * dt, stage_tol)?;
    let second = sdirk4_step(ode, tau + 0.5 * dt, first.e, 0.5 * dt, stage_tol)?;
    Some(SdirkStep {
        e: second.e,
        err: (full.e - second.e).abs().max(first.err + second.err),
        rounding: full.rounding.max(first.rounding).max(second.rounding),
        crosses_kink: true,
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

/// The step-size factor for an error `err` against `tol`: local error ~ dt^5 where phi is
/// smooth, ~ dt^3 across its C^1 point e = 0.
fn step_factor(err: f64, tol: f64, across_kink: bool) -> f64 {
    if err <= 0.0 {
        FAC_MAX
    } else if across_kink {
        SAFETY * libm::cbrt(tol / err)
    } else {
        SAFETY * (tol / err).sqrt().sqrt()
    }
}

/// Integrates `ode` from e(0) = `e0` over [0, h] with local error |err| <= `tol` per accepted
/// sub-step (absolute; never below a few ulps of the solution, which rounding cannot beat),
/// starting with sub-step min(`dt0`, h) (pass `f64::INFINITY` for "the whole step").
/// At most `max_substeps` attempts, else [`StepError`]. Always inlined: into
/// [`super::Controller::step`], its caller on every communication step, it saves the call and
/// the passing of its arguments and result through memory.
#[inline(always)]
pub fn integrate(
    ode: &ErrorOde,
    e0: f64,
    h: f64,
    tol: f64,
    dt0: f64,
    max_substeps: u32,
) -> Result<Integration, StepError> {
    // dt0.min(h), ignoring a NaN h as f64::min does, without the cost of its NaN handling.
    let mut dt = if dt0 > 0.0 {
        if h < dt0 { h } else { dt0 }
    } else {
        h
    };
    let dt_min = h * 1e-15;
    let mut tau = 0.0;
    let mut e = e0;
    let mut accepted = 0u32;
    let mut rejected = 0u32;
    let mut last_rejected = false;
    let mut next_dt = dt;
    while tau < h {
        if accepted + rejected >= max_substeps {
            return Err(StepError::OverBudget(format!(
                "the estimator could not reach its tolerance {tol:e} within {max_substeps} \
                 sub-steps (reached {tau:e} of a step of {h:e}, e = {e:e})"
            )));
        }
        let remaining = h - tau;
        // Take the rest of the step if it is within 1% of the proposal.
        let last = dt >= remaining * 0.99;
        let this_dt = if last { remaining } else { dt };
        let attempt = sdirk4_step(ode, tau, e, this_dt, tol * 1e-3);
        if let Some(s) = attempt
            && let Some(fraction) = crossing_fraction(ode, e, &s, tol)
        {
            // Land just short of the crossing instead; the next steps approach it.
            dt = this_dt * fraction;
            rejected += 1;
            last_rejected = true;
            continue;
        }
        let attempt = match attempt {
            Some(full) if full.crosses_kink && full.e.is_finite() => {
                kink_checked_step(ode, tau, e, this_dt, tol * 1e-3, full)
            }
            other => other,
        };
        match attempt {
            // Comparisons instead of is_finite and max (integer classification, on the path
            // of every sub-step): err is >= 0 or NaN, rounding is not NaN, and `larger`
            // ignores a NaN second argument as f64::max does.
            Some(s)
                if s.e.abs() < f64::INFINITY
                    && s.err < f64::INFINITY
                    && s.err <= larger(s.rounding, tol) =>
            {
                accepted += 1;
                let tol_eff = larger(s.rounding, tol);
                let cap = if last_rejected { 1.0 } else { FAC_MAX };
                let fac = step_factor(s.err, tol_eff, s.crosses_kink).clamp(FAC_MIN, cap);
                let proposal = this_dt * fac;
                tau = if last { h } else { tau + this_dt };
                e = s.e;
                last_rejected = false;
                // A clipped final sub-step says nothing against the unclipped proposal.
                next_dt = if last && fac >= 1.0 {
                    larger(proposal, dt)
                } else {
                    proposal
                };
                dt = next_dt;
            }
            other => {
                rejected += 1;
                let fac = match other {
                    Some(s) if s.err.is_finite() => {
                        step_factor(s.err, tol.max(s.rounding), s.crosses_kink)
                            .clamp(FAC_MIN, SAFETY)
                    }
                    _ => FAC_MIN,
                };
                dt = this_dt * fac;
                last_rejected = true;
                if dt.is_nan() || dt <= dt_min {
                    return Err(StepError::Failed(format!(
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

    /// A smooth, non-autonomous, nonlinear case (e stays > 0): SDIRK4 must show order 4.
    #[test]
    fn sdirk4_has_order_four() {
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
                e = sdirk4_step(&ode, f64::from(i) * dt, e, dt, 0.0).unwrap().e;
            }
            e
        };
        let reference = solve(20_000);
        let e1 = (solve(20) - reference).abs();
        let e2 = (solve(40) - reference).abs();
        let ratio = e1 / e2;
        assert!(ratio > 13.0 && ratio < 19.0, "global error ratio {ratio}");
    }

    /// The estimator's own forms of nu (one division in `phi_and_dphi`, the closed-form
    /// stage solution of `StageQuadratic`) against the law's nu of eq. (7): the injection
    /// CB nu(e) + beta e agrees within rounding, and each closed-form stage value satisfies
    /// its stage equation E + dt gamma (CB nu(E) + beta E) = R written with the law's nu.
    #[test]
    fn fast_nu_is_the_laws_nu() {
        // (CB, rho, epsilon, beta): Section V-A's CB = 0.03 with rho = 50, and others.
        let cases = [
            (0.03, 50.0, 0.5, 0.1),
            (0.03, 50.0, 1e-6, 0.0),
            (2.0, 20.0, 1e-9, 2.0),
        ];
        let es = [0.0, 1e-12, -3e-7, 0.25, -0.5, 1.0, -7.5, 1e6, -1e-300];
        for (cb, rho, epsilon, beta) in cases {
            let cb_rho = cb * rho;
            let law_phi_of = |e: f64| cb * law::nu(e, rho, epsilon) + beta * e;
            let ode = ErrorOde {
                p: 0.0,
                q: 0.0,
                cb_rho,
                epsilon,
                beta,
            };
            for e in es {
                let law_phi = law_phi_of(e);
                let (phi, dphi) = ode.phi_and_dphi(e);
                let scale = law_phi.abs().max(f64::MIN_POSITIVE);
                assert!(
                    (phi - law_phi).abs() <= 8.0 * f64::EPSILON * scale,
                    "phi({e}) = {phi}, the law's {law_phi}"
                );
                assert_eq!(
                    ode.phi(e).to_bits(),
                    law::estimator_injection(e, cb_rho, epsilon, beta).to_bits()
                );
                let dscale = dphi.abs().max(f64::MIN_POSITIVE);
                assert!((dphi - ode.dphi(e)).abs() <= 4.0 * f64::EPSILON * dscale);
                for dt in [1e-6, 1e-3, 1.0] {
                    let dtg = dt * GAMMA;
                    let big_r = e;
                    let stage = StageQuadratic::new(&ode, dtg)
                        .solve(big_r, scaled_root_of_sum_of_squares)
                        .unwrap();
                    let law_phi = law_phi_of(stage);
                    let residual = stage + dtg * law_phi - big_r;
                    let size = big_r.abs().max(stage.abs()).max(dtg * law_phi.abs());
                    assert!(
                        residual.abs() <= 16.0 * f64::EPSILON * size.max(f64::MIN_POSITIVE),
                        "stage {stage} for R = {big_r}, dt = {dt}: residual {residual}"
                    );
                }
            }
        }
    }
}

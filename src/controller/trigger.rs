//! Triggering rules (semantics section 3): when a monitoring instant becomes an event, the
//! intermittent self-trigger's schedule (eqs. (17)-(19), semantics [I-4]) and the Zeno bound (16).

use super::constants::Constants;
use super::parameters::{Parameters, TriggerMode};

/// Relative time tolerance: time comparisons allow 1e-6 h (a millionth of the current
/// communication step), so that accumulated floating-point time never delays an event by a step.
pub const TIME_TOLERANCE: f64 = 1e-6;

/// `t >= target`, up to the tolerance `tol`.
pub fn reached(t: f64, target: f64, tol: f64) -> bool {
    t >= target - tol
}

/// What the rule of the current mode looks at, at a monitoring instant t.
#[derive(Clone, Copy, Debug)]
pub struct Monitor {
    /// The monitoring instant t.
    pub t: f64,
    /// y(t), the measured output.
    pub y: f64,
    /// t_k, the last event.
    pub t_k: f64,
    /// y_k = y(t_k).
    pub y_k: f64,
    /// yhat_k = yhat(t_k), eq. (11).
    pub yhat_k: f64,
    /// t_{k+1} scheduled at t_k (intermittent mode).
    pub t_next: f64,
    /// Time tolerance (1e-6 h).
    pub tol: f64,
}

/// f(t) of the level rule (14) for the mode's sampled reference: g |y - y_k| - gamma
/// (outputSampling) or g |e(t)| - gamma with the sampled error e(t) = y - yhat_k of eq. (12)
/// (estimateSampling); `None` in the modes that have no level (periodic, intermittent).
/// The one expression of f: the Co-Simulation trigger ([`fires`]) and the Model Exchange
/// event indicator and event update evaluate it.
#[inline]
pub fn level(p: &Parameters, c: &Constants, y: f64, y_k: f64, yhat_k: f64) -> Option<f64> {
    let reference = match p.trigger {
        TriggerMode::OutputSampling => y_k,
        TriggerMode::EstimateSampling => yhat_k,
        TriggerMode::Periodic | TriggerMode::Intermittent => return None,
    };
    Some(c.g * (y - reference).abs() - p.gamma)
}

/// Whether the level rule holds: t_{k+1} = min{ t >= t_k + tauMin : f(t) >= 0 } (semantics
/// section 3). The paper's min{ t : f(t) > 0 } (Theorem 2) has no least element for a
/// continuous f that crosses zero (the set is open); its infimum is the instant at which f
/// reaches 0, and that is where an event happens under continuous monitoring: the Model
/// Exchange indicator -f reaches 0 there (FMI 2.0 counts z <= 0 as crossed). At discrete
/// monitoring instants the two readings differ only when f is exactly 0 there.
#[inline]
pub fn level_reached(f: f64) -> bool {
    f >= 0.0
}

/// Whether reaching an actuator limit is a triggering instant in the mode (semantics
/// section 11): in the modes that monitor their inputs continuously (the level rule), not
/// in the clock-driven ones (periodic, intermittent), which look at their inputs only at
/// their scheduled instants.
#[inline]
pub fn samples_at_limits(p: &Parameters) -> bool {
    matches!(
        p.trigger,
        TriggerMode::OutputSampling | TriggerMode::EstimateSampling
    )
}

/// t_k + max(samplePeriod, tauMin): the periodic baseline's next event, honouring the dwell.
#[inline]
pub fn periodic_due(p: &Parameters, t_k: f64) -> f64 {
    t_k + p.tau_min.max(p.sample_period)
}

/// Does the monitoring instant `m.t` trigger? (semantics section 3; tauMin honoured in every mode.)
pub fn fires(p: &Parameters, c: &Constants, m: &Monitor) -> bool {
    let since = m.t - m.t_k;
    if !reached(since, p.tau_min, m.tol) {
        return false;
    }
    match p.trigger {
        TriggerMode::Periodic => reached(since, p.sample_period, m.tol),
        // F(t) = ebar - Y(t_k) >= 0, eq. (17), i.e. t >= t_{k+1} (semantics [I-4])
        TriggerMode::Intermittent => reached(m.t, m.t_next, m.tol),
        TriggerMode::OutputSampling | TriggerMode::EstimateSampling => {
            level(p, c, m.y, m.y_k, m.yhat_k).is_some_and(level_reached)
        }
    }
}

/// c_k = gamma ||C|| / (||A|| + |lambda|) + rho1(|y_k|) + beta1, the integrand of eq. (18)
/// (semantics [I-1], [I-4]).
pub fn intermittent_rate(p: &Parameters, c: &Constants, y_k: f64) -> f64 {
    p.gamma * c.norm_c / (c.norm_a + p.lambda.abs()) + c.rho1_gain * y_k.abs() + c.beta1
}

/// t_{k+1} = t_k + max(theta |yhat_k| / c_k, tauMin): the zero of F in eq. (17) with
/// ebar = (t - t_k) c_k (18) and Y = theta |yhat_k| (19), semantics [I-4].
pub fn next_scheduled(p: &Parameters, c: &Constants, t_k: f64, y_k: f64, yhat_k: f64) -> f64 {
    let c_k = intermittent_rate(p, c, y_k);
    t_k + (p.theta * yhat_k.abs() / c_k).max(p.tau_min)
}

/// Tzeno_k = (1/||A||) ln(1 + gamma / ((||A|| + |lambda|) (rho1(||x_k||) + beta1))), eq. (16).
pub fn zeno_bound(p: &Parameters, c: &Constants, norm_x_k: f64) -> f64 {
    let denom = (c.norm_a + p.lambda.abs()) * (c.rho1_gain * norm_x_k + c.beta1);
    libm::log1p(p.gamma / denom) / c.norm_a
}

/// The output `nextEventTime`: t_{k+1} in intermittent mode, else the earliest allowed next
/// event t_k + max(tauMin, samplePeriod if periodic else 0).
pub fn next_event_time(p: &Parameters, t_k: f64, t_next: f64) -> f64 {
    match p.trigger {
        TriggerMode::Intermittent => t_next,
        TriggerMode::Periodic => periodic_due(p, t_k),
        TriggerMode::OutputSampling | TriggerMode::EstimateSampling => t_k + p.tau_min,
    }
}

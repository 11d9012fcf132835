//! Continuous monitoring (semantics section 10): the controller as the core of a Model
//! Exchange model. The importer's solver integrates yhat and u with the plant and locates
//! the events; this module gives it the derivatives (7), (13), the event indicator and
//! time events of the level rule with the dwell tauMin, and the event update, which
//! samples and holds exactly as in Co-Simulation ([`super::instance`]'s `sample`).
//!
//! The level rule ([`trigger::level`], [`trigger::level_reached`]):
//! t_{k+1} = min{ t >= t_k + tauMin : f(t) >= 0 } with
//! f = g |y - y_k| - gamma (outputSampling) or g |y - yhat_k| - gamma (estimateSampling).
//! During the dwell (t < t_k + tauMin) the event indicator is the positive constant gamma,
//! and a time event at t_k + tauMin arms the rule; armed, the indicator is -f, whose
//! downward zero crossing is the state event. The intermittent schedule and the periodic
//! baseline are time events only (their indicator stays gamma).

use super::instance::{Controller, Estimates, sample};
use super::law;
use super::limits::{self, Saturation};
use super::parameters::{ParameterError, Parameters, TriggerMode};
use super::trigger;

/// Relative tolerance of time comparisons under continuous monitoring, in units of
/// max(1, |t|): the importer lands on the time events we announce to within rounding.
const TIME_ULPS: f64 = 1e-12;

fn time_tolerance(t: f64) -> f64 {
    TIME_ULPS * t.abs().max(1.0)
}

/// Relative distance from a limit at which an event holds u at it: the importer locates
/// the crossing of a limit indicator to within its own tolerance, on either side.
const LIMIT_TOLERANCE: f64 = 1e-10;

/// What an event update did: whether the rule fired (a sample), and whether u moved (to a
/// limit: the importer must take the new continuous state).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EventUpdate {
    pub fired: bool,
    pub u_moved: bool,
}

impl Parameters {
    /// The rules continuous monitoring adds (semantics section 10): without a dwell,
    /// estimate sampling and the intermittent schedule can be Zeno, and a periodic
    /// sampling with period 0 would sample at every instant.
    pub fn validate_for_continuous_monitoring(&self) -> Result<(), ParameterError> {
        self.validate()?;
        match self.trigger {
            TriggerMode::EstimateSampling if self.tau_min <= 0.0 => Err(ParameterError::new(
                "tauMin",
                "tauMin = 0 is refused for trigger = estimateSampling in Model Exchange: \
                 right after an event f = g |e(t_k)| - gamma can be positive (nothing keeps \
                 |e(t_k)| below gamma / g), so the rule would fire again at once (Zeno); \
                 set tauMin > 0 (default 1e-3 s)"
                    .into(),
            )),
            TriggerMode::Intermittent if self.tau_min <= 0.0 => Err(ParameterError::new(
                "tauMin",
                "tauMin = 0 is refused for trigger = intermittent in Model Exchange: the \
                 interval theta |yhat_k| / c_k goes to 0 as yhat_k crosses 0, so the schedule \
                 accumulates there (Zeno); set tauMin > 0 (default 1e-3 s)"
                    .into(),
            )),
            TriggerMode::Periodic if self.sample_period <= 0.0 => Err(ParameterError::new(
                "samplePeriod",
                "samplePeriod = 0 is refused for trigger = periodic in Model Exchange: it \
                 means sampling at every monitoring instant, and under continuous \
                 monitoring every instant is one; set samplePeriod > 0"
                    .into(),
            )),
            _ => Ok(()),
        }
    }
}

impl Controller {
    /// The continuous states (yhat, u).
    pub fn continuous_states(&self) -> [f64; 2] {
        [self.state.yhat, self.state.u]
    }

    /// Sets the continuous states (yhat, u); nothing else changes.
    pub fn set_continuous_states(&mut self, yhat: f64, u: f64) {
        self.state.yhat = yhat;
        self.state.u = u;
    }

    /// (yhat', u') with the measurements x, y: yhat' of eq. (7) ([`law::yhat_dot`]) and
    /// u' = omega_k / CB of eq. (13), 0 while saturated (semantics section 11).
    pub fn derivatives(&self, x: &[f64], y: f64) -> [f64; 2] {
        let (p, c, s) = (&self.params, &self.consts, &self.state);
        let e = law::output_error(y, s.yhat);
        let yhat_dot = law::yhat_dot(law::dot(&c.ca, x), c.cb, s.u, e, p.rho, p.epsilon, p.beta);
        [yhat_dot, limits::rate(s.saturation, s.omega / c.cb)]
    }

    /// Whether the dwell tauMin since t_k is over at t.
    fn armed(&self, t: f64) -> bool {
        trigger::reached(t, self.state.t_k + self.params.tau_min, time_tolerance(t))
    }

    /// f(t) of the level rule (14) with the output y ([`trigger::level`]).
    fn level(&self, y: f64) -> Option<f64> {
        let s = &self.state;
        trigger::level(&self.params, &self.consts, y, s.y_k, s.yhat_k)
    }

    /// The event indicator at time t with the output y: -f(t) while the rule is armed,
    /// the positive constant gamma during the dwell and in the time-event modes. It
    /// reaches zero from above exactly when the level rule fires.
    pub fn event_indicator(&self, t: f64, y: f64) -> f64 {
        match self.level(y) {
            Some(f) if self.armed(t) => -f,
            _ => self.params.gamma,
        }
    }

    /// The indicators of the actuator limits (semantics section 11), [upper, lower]. Free:
    /// uMax - u and u - uMin, which reach zero from above when u reaches the limit (1 for
    /// an infinite limit). Saturated at a limit: its indicator is minus the law's outward
    /// rate, negative while the law drives u outward; it turns when an event resamples
    /// omega_k (the rate is held in between), where the event update lets u leave.
    pub fn limit_indicators(&self) -> [f64; 2] {
        let (p, s) = (&self.params, &self.state);
        let law_rate = s.omega / self.consts.cb;
        let distance = |limit: f64, d: f64| if limit.is_finite() { d } else { 1.0 };
        match s.saturation {
            Saturation::Upper | Saturation::ReachedUpper => {
                [-law_rate, distance(p.u_min, s.u - p.u_min)]
            }
            Saturation::Lower | Saturation::ReachedLower => {
                [distance(p.u_max, p.u_max - s.u), law_rate]
            }
            Saturation::Free | Saturation::Outside => [
                distance(p.u_max, p.u_max - s.u),
                distance(p.u_min, s.u - p.u_min),
            ],
        }
    }

    /// The next time event after the event state at t: t_k + max(samplePeriod, tauMin)
    /// (periodic), t_{k+1} (intermittent), or the end of the dwell while it lasts.
    pub fn next_time_event(&self, t: f64) -> Option<f64> {
        let (p, s) = (&self.params, &self.state);
        match p.trigger {
            TriggerMode::Periodic => Some(trigger::periodic_due(p, s.t_k)),
            TriggerMode::Intermittent => Some(s.t_next),
            TriggerMode::OutputSampling | TriggerMode::EstimateSampling => {
                (!self.armed(t)).then_some(s.t_k + p.tau_min)
            }
        }
    }

    /// The event update at t with the measurements x, y (event mode): if the rule holds at
    /// t, or u has just reached a limit where that is a triggering instant (semantics section
    /// 11, [`trigger::samples_at_limits`]), sample and hold as in section 2 ((13), (26),
    /// [I-3]) and update the event outputs. One call settles it:
    /// right after a sample the rule cannot hold again at t (the dwell, or f = -gamma in
    /// output sampling). Never fires twice at the same instant, so the initial event
    /// iteration at t0 does not repeat event 1. Around the sample the limits settle u
    /// ([`limits::settle`]): a u left outside by a change of the limits moves to the nearest
    /// one first (not a reached limit), a free u at the limit it moves toward (within the
    /// importer's location of the crossing) has reached it, and after the sample u is held
    /// at a limit while the new rate drives it outward, or leaves it.
    pub fn event_update(&mut self, t: f64, x: &[f64], y: f64) -> EventUpdate {
        let u_before = self.state.u;
        let before = self.state.saturation;
        self.settle_limits();
        let reached = trigger::samples_at_limits(&self.params)
            && limits::reached(before, self.state.saturation);
        let fired = self.sample_if_due(t, x, y, reached);
        self.settle_limits();
        EventUpdate {
            fired,
            u_moved: self.state.u.to_bits() != u_before.to_bits(),
        }
    }

    /// [`limits::settle`] at an event, with a tolerance for where the importer located the
    /// crossing of a limit (relative 1e-10 of the limit).
    fn settle_limits(&mut self) {
        let (p, s) = (&self.params, &mut self.state);
        let tol = LIMIT_TOLERANCE * s.u.abs().max(1.0);
        (s.u, s.saturation) = limits::settle(s.u, s.omega / self.consts.cb, p.u_min, p.u_max, tol);
    }

    /// The trigger part of [`Controller::event_update`]: samples if the rule holds at t or
    /// u has `reached` a limit there.
    fn sample_if_due(&mut self, t: f64, x: &[f64], y: f64, reached: bool) -> bool {
        let tol = time_tolerance(t);
        if t <= self.state.t_k + tol {
            return false;
        }
        let fire = reached
            || match self.params.trigger {
                TriggerMode::Periodic => {
                    trigger::reached(t, trigger::periodic_due(&self.params, self.state.t_k), tol)
                }
                TriggerMode::Intermittent => trigger::reached(t, self.state.t_next, tol),
                TriggerMode::OutputSampling | TriggerMode::EstimateSampling => {
                    // A state event lands where the indicator -f reached zero.
                    self.armed(t) && self.level(y).is_some_and(trigger::level_reached)
                }
            };
        if fire {
            let shat = sample(&self.params, &self.consts, &mut self.state, t, x, y);
            let (e, dhat, _) = self.estimates_for(x, y);
            self.estimates = Estimates {
                e,
                dhat,
                shat,
                triggered: true,
            };
        } else {
            self.estimates.triggered = false;
        }
        fire
    }
}

//! The controller as a co-simulation slave (semantics section 4): trigger evaluation at each
//! communication point, sample and hold, and exact/error-controlled integration over the step.

use std::sync::Arc;

use super::constants::Constants;
use super::estimator::{self, ErrorOde, MAX_SUBSTEPS, StepError};
use super::law;
use super::limits::{self, Saturation};
use super::parameters::{ParameterError, Parameters, TriggerMode};
use super::trigger::{self, Monitor, TIME_TOLERANCE};

/// Everything the controller exposes (semantics section 5), at the end of the last step:
/// derived from the state and the estimates of the last step by [`Controller::outputs`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outputs {
    /// Control u, eq. (13) integrated.
    pub u: f64,
    /// Held rate omega = CB u', eqs. (13), (26).
    pub omega: f64,
    /// Sliding variable estimate, eq. (9).
    pub shat: f64,
    /// Disturbance estimate, eq. (8) (semantics [I-2]).
    pub dhat: f64,
    /// Output estimate, eq. (7).
    pub yhat: f64,
    /// e = y - yhat, eq. (6).
    pub e: f64,
    /// Did the last communication point trigger?
    pub triggered: bool,
    /// Events so far; the sample at t0 counts.
    pub event_count: i32,
    /// The last inter-event time T_k (0 before the second event).
    pub inter_event_time: f64,
    /// t_{k+1} (intermittent) or the earliest allowed next event.
    pub next_event_time: f64,
    /// Tzeno_k, eq. (16), at the last event.
    pub zeno_bound: f64,
}

/// What the last step (or event) computed that the state does not hold: e (6), dhat (8) and
/// shat (9) at its end with the inputs extrapolated over it (or held), and whether its
/// start (or the event instant) triggered.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Estimates {
    pub e: f64,
    pub dhat: f64,
    pub shat: f64,
    pub triggered: bool,
}

/// The controller's inputs at a communication point t.
#[derive(Clone, Copy, Debug)]
pub struct Inputs<'a> {
    /// x(t), the measured state.
    pub x: &'a [f64],
    /// y(t), the measured output.
    pub y: f64,
    /// x'(t) from the master (linear extrapolation inside the step); `None`: held.
    pub x_dot: Option<&'a [f64]>,
    /// y'(t) from the master; `None`: held.
    pub y_dot: Option<f64>,
}

/// The dynamic state: plain scalars, so that a step works on a copy and commits on success.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct State {
    /// yhat at the end of the last step (the estimator's state).
    pub yhat: f64,
    /// u at the end of the last step.
    pub u: f64,
    /// The held omega_k.
    pub omega: f64,
    /// t_k, y_k = y(t_k), yhat_k = yhat(t_k).
    pub t_k: f64,
    pub y_k: f64,
    pub yhat_k: f64,
    /// t_{k+1} scheduled at t_k (intermittent mode; t_k + tauMin otherwise).
    pub t_next: f64,
    /// The last instant at which the trigger rule was evaluated.
    pub last_eval: f64,
    /// The estimator's remembered sub-step size.
    pub dt_sub: f64,
    /// Events so far, the last T_k and Tzeno_k.
    pub event_count: i32,
    pub inter_event_time: f64,
    pub zeno_bound: f64,
    /// shat(t_k), the value whose sign the law (13) holds.
    pub shat_k: f64,
    /// u with respect to the actuator limits (semantics section 11).
    pub saturation: Saturation,
}

/// The event-triggered sliding mode controller of Kong & Wang (semantics sections 1-4).
///
/// Parameters and constants are shared (`Arc`): they do not change during a step, so a
/// copy of the controller (as the FMI layer takes for a change of tunables) allocates nothing.
#[derive(Debug)]
pub struct Controller {
    pub(super) params: Arc<Parameters>,
    pub(super) consts: Arc<Constants>,
    pub(crate) state: State,
    pub(crate) estimates: Estimates,
}

crate::clone_sharing!(Controller {
    shared: [params, consts],
    copied: [state, estimates],
    cloned: []
});

fn check_len(what: &'static str, len: usize, n: usize) -> Result<(), StepError> {
    if len == n {
        Ok(())
    } else {
        Err(length_mismatch(what, len, n))
    }
}

/// The error of [`check_len`], apart so that the check costs a step only its comparison.
#[cold]
#[inline(never)]
fn length_mismatch(what: &'static str, len: usize, n: usize) -> StepError {
    StepError::Failed(format!(
        "{what} has {len} entries, the controller's n is {n}"
    ))
}

impl Controller {
    /// Validates, computes constants, initializes (semantics section 4: yhat(t0) = y0, u(t0) = uStart or
    /// -sx x0 / CB when start_on_surface, so that shat(t0) = 0 by eq. (9) with e = 0) and
    /// takes the first sample at t0 (event 1).
    pub fn new(params: Parameters, t0: f64, x0: &[f64], y0: f64) -> Result<Self, ParameterError> {
        let consts = Constants::new(&params)?;
        let n = consts.n();
        if x0.len() != n {
            return Err(ParameterError::new(
                "x",
                format!("x(t0) has {} entries: it must have n = {n}", x0.len()),
            ));
        }
        if let Some((i, v)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(ParameterError::new(
                "x",
                format!("x[{}](t0) = {v} must be finite", i + 1),
            ));
        }
        if !y0.is_finite() {
            return Err(ParameterError::new(
                "y",
                format!("y(t0) = {y0} must be finite"),
            ));
        }
        if !t0.is_finite() {
            return Err(ParameterError::new(
                "t0",
                format!("t0 = {t0} must be finite"),
            ));
        }
        let u0 = requested_start(&params, &consts, x0).clamp(params.u_min, params.u_max);
        let mut state = State {
            yhat: y0,
            u: u0,
            omega: 0.0,
            t_k: t0,
            y_k: y0,
            yhat_k: y0,
            t_next: t0,
            last_eval: t0,
            dt_sub: f64::INFINITY,
            event_count: 0,
            inter_event_time: 0.0,
            zeno_bound: 0.0,
            shat_k: 0.0,
            saturation: Saturation::Free,
        };
        let shat0 = sample(&params, &consts, &mut state, t0, x0, y0);
        (state.u, state.saturation) = limits::settle(
            state.u,
            state.omega / consts.cb,
            params.u_min,
            params.u_max,
            0.0,
        );
        Ok(Self {
            params: Arc::new(params),
            consts: Arc::new(consts),
            state,
            estimates: Estimates {
                e: 0.0,
                dhat: 0.0,
                shat: shat0,
                triggered: true,
            },
        })
    }

    /// Changes the tunable parameters (K, gamma, theta, tauMin, samplePeriod, trigger,
    /// estimatorTolerance, uMin and uMax) between steps, effective from the next step: the
    /// held samples (omega_k, t_k, y_k, yhat_k, a scheduled t_{k+1}) stay until the next
    /// event, the constants that depend on them (beta1, the band gamma / ||A||) are
    /// recomputed, and the outputs that describe the rule (nextEventTime) follow. Limits that
    /// leave u outside them mark it [`Saturation::Outside`]: u moves to the nearest limit at
    /// the next step or event. The plant model, lambda, beta, rho, epsilon and the start
    /// values must stay as they are. Nothing changes on error.
    pub fn retune(&mut self, params: Parameters) -> Result<(), ParameterError> {
        let fixed = |p: &Parameters| {
            (
                p.model.clone(),
                [p.lambda, p.beta, p.rho, p.epsilon, p.u_start],
                p.start_on_surface,
            )
        };
        if fixed(&params) != fixed(&self.params) {
            return Err(ParameterError::new(
                "parameters",
                "only K, gamma, theta, tauMin, samplePeriod, trigger, estimatorTolerance, uMin and uMax can change after initialization".to_string(),
            ));
        }
        let consts = Constants::new(&params)?;
        let s = &mut self.state;
        if !(params.u_min..=params.u_max).contains(&s.u) {
            s.saturation = Saturation::Outside;
        } else if s.saturation == Saturation::Outside
            || (params.u_min, params.u_max) != (self.params.u_min, self.params.u_max)
        {
            // Inside the new limits: the next step or event decides at which it sits.
            s.saturation = Saturation::Free;
        }
        self.params = Arc::new(params);
        self.consts = Arc::new(consts);
        Ok(())
    }

    /// One communication step [t, t+h] (semantics section 4): evaluate the trigger rule at t with the
    /// inputs at t (never twice at the same instant; the t0 sample counts as evaluated at t0),
    /// sample and hold on a trigger (13)/(26) [I-3], then integrate u exactly and yhat with the
    /// error-controlled estimator; outputs become the values at t+h. Returns whether an event
    /// happened at t (also true for the first step from t0, whose event is the t0 sample).
    /// On error nothing changes.
    pub fn step(&mut self, t: f64, h: f64, inputs: &Inputs) -> Result<bool, StepError> {
        let (p, c) = (&self.params, &self.consts);
        let n = c.n();
        check_len("x", inputs.x.len(), n)?;
        if let Some(xd) = inputs.x_dot {
            check_len("der(x)", xd.len(), n)?;
        }
        let (x, y) = (inputs.x, inputs.y);
        let tol_t = TIME_TOLERANCE * h;
        let mut s = self.state;
        if s.saturation == Saturation::Outside {
            // Limits changed since the last step left u outside: to the nearest limit first.
            s.u = s.u.clamp(p.u_min, p.u_max);
            s.saturation = Saturation::Free;
        }

        // Trigger rule at t (semantics section 3), once per instant.
        let triggered = if t > s.last_eval + tol_t {
            s.last_eval = t;
            let monitor = Monitor {
                t,
                y,
                t_k: s.t_k,
                y_k: s.y_k,
                yhat_k: s.yhat_k,
                t_next: s.t_next,
                tol: tol_t,
            };
            // A limit reached inside the last step is a triggering instant (section 11).
            let fire = trigger::fires(p, c, &monitor) || s.saturation.sample_due();
            if fire {
                sample(p, c, &mut s, t, x, y);
            }
            fire
        } else {
            (t - s.t_k).abs() <= tol_t
        };

        // Integrate over [t, t+h]: u' = omega / CB (13) exactly, e by the estimator (7).
        let y_dot = inputs.y_dot.unwrap_or(0.0);
        let ((ca_x, sx_x), (ca_xd, sx_xd)) = match inputs.x_dot {
            Some(xd) => law::dot2_of_two(&c.ca, &c.sx, x, xd),
            None => (law::dot2(&c.ca, &c.sx, x), (0.0, 0.0)),
        };
        let e0 = law::output_error(y, s.yhat);
        let u_end = s.u + h * (s.omega / c.cb);
        let e_end = if s.saturation == Saturation::Free && u_end >= p.u_min && u_end <= p.u_max {
            // u stays inside the limits over the step (always, without limits).
            let ode = ErrorOde {
                p: y_dot - ca_x - c.cb * s.u,
                q: -ca_xd - s.omega,
                cb_rho: c.cb * p.rho,
                epsilon: p.epsilon,
                beta: p.beta,
            };
            let run =
                estimator::integrate(&ode, e0, h, p.estimator_tolerance, s.dt_sub, MAX_SUBSTEPS)?;
            s.u = u_end;
            s.dt_sub = run.next_dt;
            run.e
        } else {
            integrate_at_limits(p, c, &mut s, h, y_dot - ca_x, ca_xd, e0)?
        };
        let y1 = y + h * y_dot;
        s.yhat = y1 - e_end;

        // Outputs at t+h, with x(t+h) = x + h x' (or held).
        let (e1, dhat1) = error_and_dhat(p, c, y1, s.yhat);
        let sx_x1 = sx_x + h * sx_xd;
        self.estimates = Estimates {
            e: e1,
            dhat: dhat1,
            shat: law::shat(sx_x1, c.cb, s.u, dhat1),
            triggered,
        };
        self.state = s;
        Ok(triggered)
    }

    /// The outputs at the end of the last step (at t0 before the first; in Model Exchange,
    /// the states as last set, the estimates of the last event).
    #[inline]
    pub fn outputs(&self) -> Outputs {
        let (s, o) = (&self.state, &self.estimates);
        Outputs {
            u: s.u,
            omega: s.omega,
            shat: o.shat,
            dhat: o.dhat,
            yhat: s.yhat,
            e: o.e,
            triggered: o.triggered,
            event_count: s.event_count,
            inter_event_time: s.inter_event_time,
            next_event_time: trigger::next_event_time(&self.params, s.t_k, s.t_next),
            zeno_bound: s.zeno_bound,
        }
    }

    /// The constants of semantics section 1.
    pub fn constants(&self) -> &Constants {
        &self.consts
    }

    /// e (6), dhat (8) and shat (9) at the end of the last step for measurements `x`, `y`
    /// taken then (the outputs use the inputs extrapolated over the step instead).
    pub fn estimates_for(&self, x: &[f64], y: f64) -> (f64, f64, f64) {
        let (p, c) = (&self.params, &self.consts);
        let (e, dhat) = error_and_dhat(p, c, y, self.state.yhat);
        (
            e,
            dhat,
            law::shat(law::dot(&c.sx, x), c.cb, self.state.u, dhat),
        )
    }

    /// shat(t_k) at the last event: the value that decided sgn(shat) in (13).
    pub fn shat_at_last_event(&self) -> f64 {
        self.state.shat_k
    }

    /// The parameters the controller was built with.
    pub fn params(&self) -> &Parameters {
        &self.params
    }

    /// u' = omega / CB, eq. (13), or 0 while saturated: the first output derivative of u.
    pub fn u_derivative(&self) -> f64 {
        limits::rate(self.state.saturation, self.state.omega / self.consts.cb)
    }

    /// Whether u sits at an actuator limit with the law's integration stopped (the output
    /// `saturated`, semantics section 11).
    pub fn saturated(&self) -> bool {
        self.state.saturation.is_saturated()
    }

    /// u(t0) as the parameters ask for it with the measured x(t0) = `x0`, before the
    /// actuator limits (u(t0) itself is the nearest value inside them).
    pub fn requested_start_for(&self, x0: &[f64]) -> f64 {
        requested_start(&self.params, &self.consts, x0)
    }

    /// Whether a change of the limits left u outside them (it moves to the nearest limit at
    /// the next step or event).
    pub fn u_outside_limits(&self) -> bool {
        self.state.saturation == Saturation::Outside
    }

    /// t_k, the last event.
    pub fn last_event_time(&self) -> f64 {
        self.state.t_k
    }
}

/// u(t0) as the parameters ask for it, before the actuator limits: uStart, or -sx x0 / CB
/// with startOnSurface, so that shat(t0) = 0 by eq. (9) with e = 0.
pub(crate) fn requested_start(p: &Parameters, c: &Constants, x0: &[f64]) -> f64 {
    if p.start_on_surface {
        -law::dot(&c.sx, x0) / c.cb
    } else {
        p.u_start
    }
}

/// The step's integration where the limits act (semantics section 11), apart from the free
/// step's path: at t, u settles ([`limits::settle`]; held at a limit while the law drives it
/// outward); a free u that reaches a limit at tau < h within the step is held there from
/// tau on, so the estimator's forcing p + q tau (with the affine part `forcing` = y' - CA x
/// and CA x' = `ca_xd`) loses the ramp -CB u' = -omega_k at tau, and the estimator is
/// integrated over [0, tau] and [tau, h] apart; in the modes where reaching a limit is a
/// triggering instant ([`trigger::samples_at_limits`]) the next step's start samples there.
/// Returns e(t+h); u, its saturation and the remembered sub-step are updated in `s`.
#[cold]
#[inline(never)]
fn integrate_at_limits(
    p: &Parameters,
    c: &Constants,
    s: &mut State,
    h: f64,
    forcing: f64,
    ca_xd: f64,
    e0: f64,
) -> Result<f64, StepError> {
    let law_rate = s.omega / c.cb;
    (s.u, s.saturation) = limits::settle(s.u, law_rate, p.u_min, p.u_max, 0.0);
    let ode = ErrorOde {
        p: forcing - c.cb * s.u,
        q: if s.saturation.is_saturated() {
            -ca_xd
        } else {
            -ca_xd - s.omega
        },
        cb_rho: c.cb * p.rho,
        epsilon: p.epsilon,
        beta: p.beta,
    };
    let tol = p.estimator_tolerance;
    let (tau, limit) = if s.saturation.is_saturated() {
        (f64::INFINITY, s.u)
    } else {
        limits::time_to_limit(s.u, law_rate, p.u_min, p.u_max)
    };
    if tau < h {
        let first = estimator::integrate(&ode, e0, tau, tol, s.dt_sub, MAX_SUBSTEPS)?;
        let held = ErrorOde {
            p: ode.p + ode.q * tau,
            q: -ca_xd,
            ..ode
        };
        let rest = estimator::integrate(&held, first.e, h - tau, tol, first.next_dt, MAX_SUBSTEPS)?;
        let (u, held) = limits::settle(limit, law_rate, p.u_min, p.u_max, 0.0);
        s.u = u;
        s.saturation = if trigger::samples_at_limits(p) {
            held.reached()
        } else {
            held
        };
        s.dt_sub = rest.next_dt;
        Ok(rest.e)
    } else {
        let run = estimator::integrate(&ode, e0, h, tol, s.dt_sub, MAX_SUBSTEPS)?;
        // tau >= h: the ramp ends inside the limits (clamped against rounding).
        s.u = (s.u + h * limits::rate(s.saturation, law_rate)).clamp(p.u_min, p.u_max);
        s.dt_sub = run.next_dt;
        Ok(run.e)
    }
}

/// e = y - yhat (6) and dhat = beta e / CB + nu(e) (7), (8) [I-2]: the estimates that
/// the step's end, an event's sample and the importer's reads share.
#[inline(always)]
fn error_and_dhat(p: &Parameters, c: &Constants, y: f64, yhat: f64) -> (f64, f64) {
    let e = law::output_error(y, yhat);
    (e, law::dhat(e, p.beta, c.cb, law::nu(e, p.rho, p.epsilon)))
}

/// Samples and holds at the event t (semantics section 2, [I-3]): omega_k from eqs. (13)/(26) with
/// shat(t_k) of eq. (9), y_k, yhat_k (11), T_k, Tzeno_k (16) and, in intermittent mode,
/// t_{k+1} ([I-4]). Returns shat(t_k).
pub(super) fn sample(
    p: &Parameters,
    c: &Constants,
    s: &mut State,
    t: f64,
    x: &[f64],
    y: f64,
) -> f64 {
    let (_, dhat) = error_and_dhat(p, c, y, s.yhat);
    let (sx_x, kx_x, norm_x) = law::dot2_and_norm(&c.sx, &c.kx, x);
    let shat = law::shat(sx_x, c.cb, s.u, dhat);
    s.omega = law::omega(kx_x, c.ku, s.u, p.k, shat);
    s.shat_k = shat;
    if s.event_count > 0 {
        s.inter_event_time = t - s.t_k;
    }
    s.event_count = s.event_count.saturating_add(1);
    s.t_k = t;
    s.y_k = y;
    s.yhat_k = s.yhat;
    s.t_next = match p.trigger {
        TriggerMode::Intermittent => trigger::next_scheduled(p, c, t, y, s.yhat),
        _ => t + p.tau_min,
    };
    // Last: little is live across the call of ln_1p.
    s.zeno_bound = trigger::zeno_bound(p, c, norm_x);
    shat
}

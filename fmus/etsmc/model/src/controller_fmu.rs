//! `etsmc`: the controller of semantics sections 2-5 as an FMI 2.0 Co-Simulation slave and,
//! with continuous monitoring, a Model Exchange model (semantics section 10).

use std::sync::Arc;

use fmi_export::codec::{DecodeError, Reader, Writer};
use fmi_export::directional::Seeds;
use fmi_export::{
    DiscreteUpdate, Log, Model, ModelExchange, ModelResult, StepFailure, StepResult, Variability,
};
use model_glue::about::About;
use model_glue::inputs::finite_input;

use etsmc::controller::linearization::Direction;
use etsmc::controller::{
    Constants, Controller, Inputs, Outputs, Parameters, StepError, TriggerMode,
};

model_glue::with_plant_model! {
    /// The variables of `etsmc`, in value-reference order after the plant model (semantics
    /// section 5).
    pub enum ControllerSlot for ControllerFmu(self, n = self.x.len()) {
        Lambda: parameter Real "lambda" in params.lambda;
            "sliding variable s = y' + lambda y, eq. (9)";
        K: parameter Real "K" .tunable() in params.k;
            "switching gain of the law (13)";
        Beta: parameter Real "beta" in params.beta;
            "estimator gain of (7)";
        Rho: parameter Real "rho" in params.rho;
            "estimator gain of nu (7)";
        Epsilon: parameter Real "epsilon" in params.epsilon;
            "boundary layer of nu (7), > 0";
        Gamma: parameter Real "gamma" .tunable() in params.gamma;
            "triggering threshold of (14)";
        Theta: parameter Real "theta" .tunable() in params.theta;
            "intermittent rule (19)";
        Trigger: parameter Integer "trigger" .with_range(TRIGGER_CODES.0, TRIGGER_CODES.1)
            .tunable() = self.params.trigger as i32,
            set |v| self.params_mut().trigger = trigger_mode(v)?;
            trigger_description();
        SamplePeriod: parameter Real "samplePeriod" .with_unit("s") .tunable()
            in params.sample_period;
            "periodic mode: period (0: every communication point)";
        TauMin: parameter Real "tauMin" .with_unit("s") .tunable() in params.tau_min;
            "minimum inter-event time, every mode";
        UStart: parameter Real "uStart" in params.u_start;
            "u(t0) unless startOnSurface";
        StartOnSurface: parameter Boolean "startOnSurface" in params.start_on_surface;
            "start with u(t0) = -sx x(t0) / CB, so that shat(t0) = 0";
        EstimatorTolerance: parameter Real "estimatorTolerance" .tunable()
            in params.estimator_tolerance;
            "local error bound of the estimator's integration, in units of y";
        X(i < n): input Real "x" = self.x[i],
            set |v| (self.x[i], self.inputs_fresh) = (finite_input(v)?, true);
            "measured plant state";
        Y: input Real "y" = self.y,
            set |v| (self.y, self.inputs_fresh) = (finite_input(v)?, true);
            "measured plant output";
        U: output Real "u" = self.states().map_or(self.params.u_start, |s| s[1]);
            "control to the plant (integral of omega / CB, (13))";
        Omega: output Real "omega" .with_variability(Variability::Discrete)
            = self.outputs().map_or(0.0, |o| o.omega);
            "held rate of the law (13) [I-3]";
        // e, dhat and shat follow inputs set after a step (docs/behaviour.md): direct feedthrough.
        Shat: output(X, Y) Real "shat" = self.estimates().2;
            "estimated sliding variable (9)";
        Dhat: output(Y) Real "dhat" = self.estimates().1;
            "disturbance estimate (8) [I-2]";
        Yhat: output Real "yhat" = self.states().map_or(self.y, |s| s[0]);
            "output estimate (7)";
        E: output(Y) Real "e" = self.estimates().0;
            "estimation error y - yhat (6)";
        Triggered: output Boolean "triggered" = self.outputs().is_some_and(|o| o.triggered);
            "did the last communication point trigger";
        EventCount: output Integer "eventCount" = self.outputs().map_or(0, |o| o.event_count);
            "events so far (t0 counts)";
        InterEventTime: output Real "interEventTime" .with_variability(Variability::Discrete)
            .with_unit("s") = self.outputs().map_or(0.0, |o| o.inter_event_time);
            "last inter-event time T_k";
        NextEventTime: output Real "nextEventTime" .with_variability(Variability::Discrete)
            .with_unit("s") = self.outputs().map_or(0.0, |o| o.next_event_time);
            "scheduled t_{k+1} (intermittent) or earliest allowed next event";
        ZenoBound: output Real "zenoBound" .with_variability(Variability::Discrete)
            .with_unit("s") = self.outputs().map_or(0.0, |o| o.zeno_bound);
            "Tzeno_k of Theorem 3 (16)";
        Cb: calculated Real "CB" = self.constant(|c| c.cb);
            "C B (relative degree one: non-zero)";
        G: calculated Real "g" = self.constant(|c| c.g);
            "trigger gain ||A||^2 + |lambda| ||A|| of (14)";
        SBand: calculated Real "sBand" = self.constant(|c| c.s_band);
            "Theorem 2 band gamma / ||A||";
        // The continuous states of Model Exchange (semantics section 10): yhat and u.
        DerYhat: der(Yhat) Real "der(yhat)" = self.state_derivatives()[0];
            "yhat' = CA x + CB (u + nu) + beta e, eq. (7)";
        DerU: der(U) Real "der(u)" = self.state_derivatives()[1];
            "u' = omega / CB, eq. (13); 0 while saturated";
        // The actuator limits (semantics section 11), after every earlier variable so that
        // their value references keep theirs.
        UMin: parameter Real "uMin" .tunable() in params.u_min;
            "lower actuator limit of u (-inf: none), < uMax; conditional integration";
        UMax: parameter Real "uMax" .tunable() in params.u_max;
            "upper actuator limit of u (+inf: none), > uMin; conditional integration";
        Saturated: output Boolean "saturated"
            = self.controller.as_ref().is_some_and(Controller::saturated);
            "u sits at uMin or uMax and the law drives it outward: u' = 0";
        // FMI 3.0's output Clock of the events (semantics section 12); FMI 2.0 has none.
        Event: clock(X, Y) Integer "event" = self.outputs().map_or(0, |o| o.event_count);
            "ticks at every event of section 3 (t0 included): Model Exchange, Co-Simulation with event mode";
    }
}

/// The controller FMU: parameters and inputs as set by the master, the core once its
/// initial values are calculated. (The layer holds the input derivatives.)
#[derive(Debug)]
pub struct ControllerFmu {
    /// Shared until a set changes them, so that the layer's copy for a tunable change is cheap.
    params: Arc<Parameters>,
    x: Vec<f64>,
    y: f64,
    /// Whether x or y was set since the last step: then e, dhat and shat follow them.
    inputs_fresh: bool,
    /// Initialized for Model Exchange: outputs follow the states and inputs at `time`.
    model_exchange: bool,
    /// The time of the evaluations (Model Exchange).
    time: f64,
    controller: Option<Controller>,
}

/// `clone_from` reuses the input vector and shares the rest: the copy the layer takes
/// for a change of tunable parameters allocates nothing.
impl Clone for ControllerFmu {
    fn clone(&self) -> Self {
        let mut copy = Self {
            params: self.params.clone(),
            x: Vec::new(),
            y: 0.0,
            inputs_fresh: false,
            model_exchange: false,
            time: 0.0,
            controller: None,
        };
        copy.clone_from(self);
        copy
    }

    fn clone_from(&mut self, source: &Self) {
        etsmc::share(&mut self.params, &source.params);
        self.x.clone_from(&source.x);
        self.controller.clone_from(&source.controller);
        (self.y, self.time) = (source.y, source.time);
        (self.inputs_fresh, self.model_exchange) = (source.inputs_fresh, source.model_exchange);
    }
}

/// What each triggering rule fires on (semantics section 3).
fn rule(mode: TriggerMode) -> &'static str {
    match mode {
        TriggerMode::Periodic => "every samplePeriod, 0: every communication point",
        TriggerMode::OutputSampling => "g |y - y_k| - gamma >= 0",
        TriggerMode::EstimateSampling => "g |y - yhat_k| - gamma >= 0, eqs. (12), (14)",
        TriggerMode::Intermittent => "self-triggered schedule of eqs. (17)-(19)",
    }
}

/// The codes of `trigger` with their names, e.g. "1 = periodic, 2 = outputSampling, ...".
fn trigger_codes() -> String {
    TriggerMode::ALL
        .map(|m| format!("{} = {}", m as i32, m.name()))
        .join(", ")
}

/// The range of the codes of `trigger`.
const TRIGGER_CODES: (i32, i32) = (
    TriggerMode::ALL[0] as i32,
    TriggerMode::ALL[TriggerMode::ALL.len() - 1] as i32,
);

/// `trigger` is an Integer, not an FMI Enumeration: libcosim (Open Simulation Platform)
/// drops Enumeration variables, and every FMI 2.0 importer handles an Integer. The names
/// travel in the description (shown by fmpy, FMI Library-based tools and libcosim) and in
/// the log message of the initialization (docs/other-tools.md, "`trigger` is an Integer").
fn trigger_description() -> String {
    let items = TriggerMode::ALL.map(|m| format!("{} = {} ({})", m as i32, m.name(), rule(m)));
    format!("triggering rule, semantics section 3: {}", items.join("; "))
}

/// The triggering rule of a code, or the refusal that lists the codes.
fn trigger_mode(code: i32) -> ModelResult<TriggerMode> {
    TriggerMode::from_i32(code).ok_or_else(|| {
        format!(
            "trigger = {code} is not a triggering rule ({})",
            trigger_codes()
        )
    })
}

/// `etsmc` besides its variables.
const ABOUT: About = About {
    identifier: "etsmc",
    description: "Event-triggered sliding mode controller (Kong & Wang) with an output estimator and four triggering rules",
    stop_time: 30.0,
    // the level rule (14), the upper and the lower actuator limit
    event_indicators: 3,
    directional_derivatives: true,
    log_events: "Controller events and other discrete changes",
    documentation: model_glue::documentation!(),
};

impl Model for ControllerFmu {
    // Nothing to save: a failed step changes nothing. The core's step works on a copy of
    // its plain state and commits it only on success (`Controller::step`: "on error nothing
    // changes"), and `do_step` below changes `inputs_fresh` only after it succeeded.
    model_glue::declared_items!(ControllerSlot, ABOUT, no_checkpoint);

    fn new(n: usize) -> Self {
        Self {
            params: Arc::new(Parameters::section_va(n)),
            x: vec![0.0; n],
            y: 0.0,
            inputs_fresh: false,
            model_exchange: false,
            time: 0.0,
            controller: None,
        }
    }

    fn calculate_initial_values(&mut self, start_time: f64) -> ModelResult<()> {
        let controller = Controller::new((*self.params).clone(), start_time, &self.x, self.y)
            .map_err(|e| e.to_string())?;
        self.controller = Some(controller);
        Ok(())
    }

    fn exit_initialization(&mut self, start_time: f64, log: &Log) -> ModelResult<()> {
        self.calculate_initial_values(start_time)?;
        if let Some(controller) = &self.controller {
            let mode = self.params.trigger;
            log.event(|| format!("triggering rule {} = {}", mode as i32, mode.name()));
            let requested = controller.requested_start_for(&self.x);
            let u0 = controller.outputs().u;
            if requested != u0 {
                log.warning(&format!(
                    "u(t0) = {requested} is outside [uMin, uMax] = [{}, {}]: u starts at the nearest limit, {u0}",
                    self.params.u_min, self.params.u_max
                ));
            }
            log_event(log, controller, start_time);
        }
        Ok(())
    }

    fn update_tunables(&mut self) -> ModelResult<()> {
        if self.model_exchange {
            self.params
                .validate_for_continuous_monitoring()
                .map_err(|e| e.to_string())?;
        }
        match &mut self.controller {
            Some(controller) => controller
                .retune((*self.params).clone())
                .map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }

    fn do_step(&mut self, t: f64, h: f64, input_derivatives: &[f64], log: &Log) -> StepResult {
        let controller = self
            .controller
            .as_mut()
            .ok_or_else(|| StepFailure::Error("the controller is not initialized".into()))?;
        // Inputs in value-reference order: x[1..n], then y.
        let (x_dot, y_dot) = input_derivatives.split_at(self.x.len());
        let inputs = Inputs {
            x: &self.x,
            y: self.y,
            x_dot: Some(x_dot),
            y_dot: Some(y_dot[0]),
        };
        let events_before = controller.outputs().event_count;
        if controller.u_outside_limits() {
            log_moved_to_limit(log, controller, t);
        }
        controller.step(t, h, &inputs).map_err(|e| match e {
            StepError::OverBudget(m) => StepFailure::Discard(m),
            StepError::Failed(m) => StepFailure::Error(m),
        })?;
        self.inputs_fresh = false;
        // The t0 sample also reads as "triggered" after the first step; it was logged at exit.
        if controller.outputs().event_count != events_before {
            log_event(log, controller, t);
        }
        Ok(())
    }

    fn output_derivative(&self, slot: ControllerSlot, _order: i32) -> ModelResult<f64> {
        let controller = self
            .controller
            .as_ref()
            .ok_or("the controller is not initialized")?;
        use ControllerSlot as S;
        match slot {
            S::U => Ok(controller.u_derivative()),
            // Held between events: piecewise constant.
            S::Omega | S::InterEventTime | S::NextEventTime | S::ZenoBound => Ok(0.0),
            _ => Err("only u, omega and the event times have output derivatives".into()),
        }
    }

    fn encode(&self, w: &mut Writer) {
        self.encode_declared(w);
        w.bool(self.inputs_fresh);
        w.bool(self.model_exchange);
        w.f64(self.time);
        w.bool(self.controller.is_some());
        if let Some(c) = &self.controller {
            // decode rebuilds the core from the parameters, then overwrites its dynamic state.
            c.encode_state(w);
        }
    }

    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        self.decode_declared(r)?;
        self.inputs_fresh = r.bool()?;
        self.model_exchange = r.bool()?;
        self.time = r.f64()?;
        self.controller = None;
        if r.bool()? {
            let mut c =
                Controller::new((*self.params).clone(), 0.0, &self.x, self.y).map_err(|e| {
                    DecodeError(format!("serialized state holds invalid parameters: {e}"))
                })?;
            c.decode_state(r)?;
            self.controller = Some(c);
        }
        Ok(())
    }
}

impl ModelExchange for ControllerFmu {
    fn exit_initialization_model_exchange(
        &mut self,
        start_time: f64,
        log: &Log,
    ) -> ModelResult<()> {
        self.params
            .validate_for_continuous_monitoring()
            .map_err(|e| e.to_string())?;
        self.exit_initialization(start_time, log)?;
        self.model_exchange = true;
        Ok(())
    }

    fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    fn continuous_states(&self, out: &mut [f64]) {
        let states = self.states().unwrap_or([self.y, self.params.u_start]);
        out.copy_from_slice(&states);
    }

    fn set_continuous_states(&mut self, states: &[f64]) {
        if let Some(c) = &mut self.controller {
            c.set_continuous_states(states[0], states[1]);
        }
    }

    fn derivatives(&self, out: &mut [f64]) {
        let d = self
            .controller
            .as_ref()
            .map_or([0.0; 2], |c| c.derivatives(&self.x, self.y));
        out.copy_from_slice(&d);
    }

    /// The Jacobian of (7), (13), (6), (8), (9) along the seed
    /// ([`Controller::tangent`]); the discrete outputs are held between events (0).
    fn directional_derivative(&self, seeds: Seeds<'_, ControllerSlot>) -> ModelResult<()> {
        let Some(controller) = &self.controller else {
            return Err("the controller is not initialized".into());
        };
        let mut dx = vec![0.0; self.x.len()];
        let (mut dy, mut dyhat, mut du) = (0.0, 0.0, 0.0);
        for &(slot, seed) in seeds.known {
            match slot {
                ControllerSlot::X(i) => dx[i.get()] += seed,
                ControllerSlot::Y => dy += seed,
                ControllerSlot::Yhat => dyhat += seed,
                ControllerSlot::U => du += seed,
                other => return Err(format!("{other:?} is not a known of the controller")),
            }
        }
        let direction = Direction {
            x: &dx,
            y: dy,
            yhat: dyhat,
            u: du,
        };
        let tangent = controller.tangent(self.y, &direction);
        for (slot, value) in seeds.unknown.iter().zip(seeds.out) {
            *value = match slot {
                ControllerSlot::DerYhat => tangent.yhat_dot,
                ControllerSlot::DerU => tangent.u_dot,
                ControllerSlot::E => tangent.e,
                ControllerSlot::Dhat => tangent.dhat,
                ControllerSlot::Shat => tangent.shat,
                ControllerSlot::U => du,
                ControllerSlot::Yhat => dyhat,
                _ => 0.0,
            };
        }
        Ok(())
    }

    fn event_indicators(&self, out: &mut [f64]) {
        match &self.controller {
            Some(c) => {
                out[0] = c.event_indicator(self.time, self.y);
                out[1..].copy_from_slice(&c.limit_indicators());
            }
            None => out.fill(self.params.gamma),
        }
    }

    /// yhat on the scale the estimator and the trigger resolve y (the boundary layer
    /// epsilon, the trigger's gamma / g, at most 1); u on 1.
    fn nominals(&self, out: &mut [f64]) {
        let p = &self.params;
        let g = self.constant(|c| c.g);
        let resolution = (p.gamma / g).min(p.epsilon).min(1.0);
        out[0] = if resolution.is_finite() && resolution > 0.0 {
            resolution
        } else {
            1.0
        };
        out[1] = 1.0;
    }

    fn update_discrete_states(&mut self, log: &Log) -> ModelResult<DiscreteUpdate> {
        let t = self.time;
        let controller = self
            .controller
            .as_mut()
            .ok_or("the controller is not initialized")?;
        if controller.u_outside_limits() {
            log_moved_to_limit(log, controller, t);
        }
        let update = controller.event_update(t, &self.x, self.y);
        if update.fired {
            log_event(log, controller, t);
        }
        Ok(DiscreteUpdate {
            next_event_time: controller.next_time_event(t),
            states_changed: update.u_moved,
        })
    }
}

impl ControllerFmu {
    /// The parameters, to be written (shared copies are left as they are).
    fn params_mut(&mut self) -> &mut Parameters {
        Arc::make_mut(&mut self.params)
    }

    /// The core's outputs once initialized.
    #[inline]
    fn outputs(&self) -> Option<Outputs> {
        self.controller.as_ref().map(Controller::outputs)
    }

    /// The continuous states (yhat, u) once initialized: the estimator's and the law's
    /// state after the last step (Co-Simulation) or as the importer set them (Model Exchange).
    fn states(&self) -> Option<[f64; 2]> {
        self.controller.as_ref().map(Controller::continuous_states)
    }

    /// (yhat', u') once initialized (Model Exchange), else 0.
    fn state_derivatives(&self) -> [f64; 2] {
        self.controller
            .as_ref()
            .map_or([0.0; 2], |c| c.derivatives(&self.x, self.y))
    }

    /// (e, dhat, shat): with the inputs as last set when they were set after the last step
    /// (direct feedthrough), else the step's own values at its end (inputs extrapolated or
    /// held); 0 before initialization.
    #[inline]
    fn estimates(&self) -> (f64, f64, f64) {
        let Some(controller) = &self.controller else {
            return (0.0, 0.0, 0.0);
        };
        if self.inputs_fresh || self.model_exchange {
            controller.estimates_for(&self.x, self.y)
        } else {
            let o = controller.outputs();
            (o.e, o.dhat, o.shat)
        }
    }

    /// CB, g or sBand: from the core once initialized, computed from the current
    /// parameters before (NaN while they are invalid).
    fn constant(&self, pick: impl Fn(&Constants) -> f64) -> f64 {
        match &self.controller {
            Some(controller) => pick(controller.constants()),
            None => Constants::new(&self.params).map_or(f64::NAN, |c| pick(&c)),
        }
    }
}

/// The logEvents message of an event: time, shat, interval since the last event.
fn log_event(log: &Log, controller: &Controller, t: f64) {
    log.event(|| {
        let o = controller.outputs();
        format!(
            "event {} at t = {t}: shat = {:.6e}, omega = {:.6e}, {} s since the last event",
            o.event_count,
            controller.shat_at_last_event(),
            o.omega,
            o.inter_event_time
        )
    });
}

/// The warning when a change of the limits left u outside them (semantics section 11).
fn log_moved_to_limit(log: &Log, controller: &Controller, t: f64) {
    let p = controller.params();
    let u = controller.outputs().u;
    let limit = u.clamp(p.u_min, p.u_max);
    log.warning(&format!(
        "at t = {t}: u = {u} is outside the limits [uMin, uMax] = [{}, {}] set since: u moves to the nearest limit, {limit}",
        p.u_min, p.u_max
    ));
}

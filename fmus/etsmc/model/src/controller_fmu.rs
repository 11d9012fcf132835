//! `etsmc`: the controller of semantics sections 2-5 as an FMI 2.0 Co-Simulation slave and,
//! with continuous monitoring, a Model Exchange model (semantics section 10).

use std::sync::Arc;

use fmi2_export::codec::{DecodeError, Reader, Writer};
use fmi2_export::{
    DefaultExperiment, DiscreteUpdate, Documentation, Log, Model, ModelDescription, ModelExchange,
    ModelResult, Start, StepFailure, VarType, Variability, Variable, VariableTable,
};

use etsmc::controller::{Constants, Controller, Inputs, Parameters, StepError, TriggerMode};
use model_glue::matrix_variables::{
    Index, MatrixElement, declare_plant_model, decode_plant_model, encode_plant_model,
    finite_input, get_element, set_element,
};

/// The variables of `etsmc`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerSlot {
    Model(MatrixElement),
    Lambda,
    K,
    Beta,
    Rho,
    Epsilon,
    Gamma,
    Theta,
    Trigger,
    SamplePeriod,
    TauMin,
    UStart,
    StartOnSurface,
    EstimatorTolerance,
    X(Index),
    Y,
    U,
    Omega,
    Shat,
    Dhat,
    Yhat,
    E,
    Triggered,
    EventCount,
    InterEventTime,
    NextEventTime,
    ZenoBound,
    Cb,
    G,
    SBand,
    DerYhat,
    DerU,
    UMin,
    UMax,
    Saturated,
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
        let Self {
            params,
            x,
            y,
            inputs_fresh,
            model_exchange,
            time,
            controller,
        } = source;
        etsmc::share(&mut self.params, params);
        self.x.clone_from(x);
        self.y = *y;
        self.inputs_fresh = *inputs_fresh;
        self.model_exchange = *model_exchange;
        self.time = *time;
        self.controller.clone_from(controller);
    }
}

const NO_FEEDTHROUGH: Vec<u32> = Vec::new();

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

/// `trigger` is an Integer, not an FMI Enumeration: libcosim (Open Simulation Platform)
/// drops Enumeration variables, and every FMI 2.0 importer handles an Integer. The names
/// travel in the description (shown by fmpy, FMI Library-based tools and libcosim) and in
/// the log message of the initialization (docs/other-tools.md, "`trigger` is an Integer").
fn trigger_variable(start: TriggerMode) -> Variable<ControllerSlot> {
    let items = TriggerMode::ALL.map(|m| format!("{} = {} ({})", m as i32, m.name(), rule(m)));
    Variable::parameter(
        "trigger",
        ControllerSlot::Trigger,
        Start::Integer(start as i32),
        format!("triggering rule, semantics section 3: {}", items.join("; ")),
    )
    .with_range(
        TriggerMode::ALL[0] as i32,
        TriggerMode::ALL[TriggerMode::ALL.len() - 1] as i32,
    )
}

impl Model for ControllerFmu {
    type Slot = ControllerSlot;
    /// Nothing to save: a failed step changes nothing. The core's step works on a copy of
    /// its plain state and commits it only on success (`Controller::step`: "on error nothing
    /// changes"), and `do_step` below changes `inputs_fresh` only after it succeeded.
    type Checkpoint = ();

    fn checkpoint(&self) {}

    fn rollback(&mut self, _checkpoint: ()) {}

    fn describe(n: usize) -> ModelDescription<ControllerSlot> {
        use ControllerSlot as S;
        let p = Parameters::section_va(n);
        let mut t = VariableTable::default();
        declare_plant_model(&mut t, &p.a, &p.b, &p.c, S::Model);
        let real =
            |name: &str, slot, v: f64, d: &str| Variable::parameter(name, slot, Start::Real(v), d);
        t.add(real(
            "lambda",
            S::Lambda,
            p.lambda,
            "sliding variable s = y' + lambda y, eq. (9)",
        ));
        t.add(real("K", S::K, p.k, "switching gain of the law (13)").tunable());
        t.add(real("beta", S::Beta, p.beta, "estimator gain of (7)"));
        t.add(real("rho", S::Rho, p.rho, "estimator gain of nu (7)"));
        t.add(real(
            "epsilon",
            S::Epsilon,
            p.epsilon,
            "boundary layer of nu (7), > 0",
        ));
        t.add(real("gamma", S::Gamma, p.gamma, "triggering threshold of (14)").tunable());
        t.add(real("theta", S::Theta, p.theta, "intermittent rule (19)").tunable());
        t.add(trigger_variable(p.trigger).tunable());
        t.add(
            real(
                "samplePeriod",
                S::SamplePeriod,
                p.sample_period,
                "periodic mode: period (0: every communication point)",
            )
            .with_unit("s")
            .tunable(),
        );
        t.add(
            real(
                "tauMin",
                S::TauMin,
                p.tau_min,
                "minimum inter-event time, every mode",
            )
            .with_unit("s")
            .tunable(),
        );
        t.add(real(
            "uStart",
            S::UStart,
            p.u_start,
            "u(t0) unless startOnSurface",
        ));
        t.add(Variable::parameter(
            "startOnSurface",
            S::StartOnSurface,
            Start::Boolean(p.start_on_surface),
            "start with u(t0) = -sx x(t0) / CB, so that shat(t0) = 0",
        ));
        t.add(
            real(
                "estimatorTolerance",
                S::EstimatorTolerance,
                p.estimator_tolerance,
                "local error bound of the estimator's integration, in units of y",
            )
            .tunable(),
        );
        let mut x_and_y = Vec::with_capacity(n + 1);
        for i in 0..n {
            x_and_y.push(t.add(Variable::input(
                format!("x[{}]", i + 1),
                S::X(Index::new(i)),
                Start::Real(0.0),
                "measured plant state",
            )));
        }
        let y = t.add(Variable::input(
            "y",
            S::Y,
            Start::Real(0.0),
            "measured plant output",
        ));
        x_and_y.push(y);
        // e, dhat and shat follow inputs set after a step (docs/behaviour.md): direct feedthrough.
        let fed = |name: &str, slot, inputs: &[u32], d: &str| {
            Variable::output(name, slot, VarType::Real, inputs.to_vec(), d)
        };
        let out = |name: &str, slot, d: &str| {
            Variable::output(name, slot, VarType::Real, NO_FEEDTHROUGH, d)
        };
        let u = t.add(out(
            "u",
            S::U,
            "control to the plant (integral of omega / CB, (13))",
        ));
        t.add(
            out("omega", S::Omega, "held rate of the law (13) [I-3]")
                .with_variability(Variability::Discrete),
        );
        t.add(fed(
            "shat",
            S::Shat,
            &x_and_y,
            "estimated sliding variable (9)",
        ));
        t.add(fed("dhat", S::Dhat, &[y], "disturbance estimate (8) [I-2]"));
        let yhat = t.add(out("yhat", S::Yhat, "output estimate (7)"));
        t.add(fed("e", S::E, &[y], "estimation error y - yhat (6)"));
        t.add(Variable::output(
            "triggered",
            S::Triggered,
            VarType::Boolean,
            NO_FEEDTHROUGH,
            "did the last communication point trigger",
        ));
        t.add(Variable::output(
            "eventCount",
            S::EventCount,
            VarType::Integer,
            NO_FEEDTHROUGH,
            "events so far (t0 counts)",
        ));
        t.add(
            out(
                "interEventTime",
                S::InterEventTime,
                "last inter-event time T_k",
            )
            .with_variability(Variability::Discrete)
            .with_unit("s"),
        );
        t.add(
            out(
                "nextEventTime",
                S::NextEventTime,
                "scheduled t_{k+1} (intermittent) or earliest allowed next event",
            )
            .with_variability(Variability::Discrete)
            .with_unit("s"),
        );
        t.add(
            out("zenoBound", S::ZenoBound, "Tzeno_k of Theorem 3 (16)")
                .with_variability(Variability::Discrete)
                .with_unit("s"),
        );
        t.add(Variable::calculated_parameter(
            "CB",
            S::Cb,
            "C B (relative degree one: non-zero)",
        ));
        t.add(Variable::calculated_parameter(
            "g",
            S::G,
            "trigger gain ||A||^2 + |lambda| ||A|| of (14)",
        ));
        t.add(Variable::calculated_parameter(
            "sBand",
            S::SBand,
            "Theorem 2 band gamma / ||A||",
        ));
        // The continuous states of Model Exchange (semantics section 10): yhat and u.
        t.add(Variable::derivative(
            "der(yhat)",
            S::DerYhat,
            yhat,
            "yhat' = CA x + CB (u + nu) + beta e, eq. (7)",
        ));
        t.add(Variable::derivative(
            "der(u)",
            S::DerU,
            u,
            "u' = omega / CB, eq. (13); 0 while saturated",
        ));
        // The actuator limits (semantics section 11), after every earlier variable so that
        // their value references keep theirs.
        t.add(
            real(
                "uMin",
                S::UMin,
                p.u_min,
                "lower actuator limit of u (-inf: none), < uMax; conditional integration",
            )
            .tunable(),
        );
        t.add(
            real(
                "uMax",
                S::UMax,
                p.u_max,
                "upper actuator limit of u (+inf: none), > uMin; conditional integration",
            )
            .tunable(),
        );
        t.add(Variable::output(
            "saturated",
            S::Saturated,
            VarType::Boolean,
            NO_FEEDTHROUGH,
            "u sits at uMin or uMax and the law drives it outward: u' = 0",
        ));
        ModelDescription {
            model_name: "etsmc",
            model_identifier: "etsmc",
            description: "Event-triggered sliding mode controller (Kong & Wang) with an output estimator and four triggering rules",
            version: env!("CARGO_PKG_VERSION"),
            dimension: n,
            variables: t.into_variables(),
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 30.0,
                step_size: 1e-3,
            },
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            model_exchange: true,
            // the level rule (14), the upper and the lower actuator limit
            event_indicators: 3,
            log_events: "Controller events and other discrete changes",
            documentation: Documentation {
                model_html: include_str!("../doc.html"),
                example: r#"from fmpy import simulate_fmu
# standalone: the controller with the measured state held at x = [1, 0], y = 0.8
result = simulate_fmu('etsmc.fmu', stop_time=1.0, output_interval=1e-3,
                      start_values={'x[1]': 1.0, 'y': 0.8, 'trigger': 3},
                      output=['u', 'shat', 'eventCount'])
print(result['eventCount'][-1])"#,
            },
            guid: String::new(),
        }
        .with_fingerprint()
    }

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

    #[inline]
    fn get_real(&self, slot: ControllerSlot) -> f64 {
        use ControllerSlot as S;
        let p = &self.params;
        let out = || self.controller.as_ref().map(Controller::outputs);
        match slot {
            S::Model(e) => get_element(&p.a, &p.b, &p.c, e),
            S::Lambda => p.lambda,
            S::K => p.k,
            S::Beta => p.beta,
            S::Rho => p.rho,
            S::Epsilon => p.epsilon,
            S::Gamma => p.gamma,
            S::Theta => p.theta,
            S::SamplePeriod => p.sample_period,
            S::TauMin => p.tau_min,
            S::UStart => p.u_start,
            S::EstimatorTolerance => p.estimator_tolerance,
            S::UMin => p.u_min,
            S::UMax => p.u_max,
            S::X(i) => self.x[i.get()],
            S::Y => self.y,
            S::U => self.states().map_or(p.u_start, |s| s[1]),
            S::Omega => out().map_or(0.0, |o| o.omega),
            S::E | S::Dhat | S::Shat => self.estimate(slot),
            S::Yhat => self.states().map_or(self.y, |s| s[0]),
            S::DerYhat | S::DerU => self.controller.as_ref().map_or(0.0, |c| {
                c.derivatives(&self.x, self.y)[usize::from(slot == S::DerU)]
            }),
            S::InterEventTime => out().map_or(0.0, |o| o.inter_event_time),
            S::NextEventTime => out().map_or(0.0, |o| o.next_event_time),
            S::ZenoBound => out().map_or(0.0, |o| o.zeno_bound),
            S::Cb | S::G | S::SBand => self.calculated_parameter(slot),
            S::Trigger | S::StartOnSurface | S::Triggered | S::EventCount | S::Saturated => {
                unreachable!("not a Real variable")
            }
        }
    }

    #[inline]
    fn set_real(&mut self, slot: ControllerSlot, value: f64) -> ModelResult<()> {
        use ControllerSlot as S;
        match slot {
            S::X(i) => self.x[i.get()] = finite_input(value)?,
            S::Y => self.y = finite_input(value)?,
            _ => {
                self.set_parameter(slot, value);
                return Ok(());
            }
        }
        self.inputs_fresh = true;
        Ok(())
    }

    fn get_integer(&self, slot: ControllerSlot) -> i32 {
        match slot {
            ControllerSlot::Trigger => self.params.trigger as i32,
            ControllerSlot::EventCount => self
                .controller
                .as_ref()
                .map_or(0, |c| c.outputs().event_count),
            _ => unreachable!("not an Integer variable"),
        }
    }

    fn set_integer(&mut self, slot: ControllerSlot, value: i32) -> ModelResult<()> {
        debug_assert_eq!(slot, ControllerSlot::Trigger);
        Arc::make_mut(&mut self.params).trigger =
            TriggerMode::from_i32(value).ok_or_else(|| {
                format!(
                    "trigger = {value} is not a triggering rule ({})",
                    trigger_codes()
                )
            })?;
        Ok(())
    }

    fn get_boolean(&self, slot: ControllerSlot) -> bool {
        match slot {
            ControllerSlot::StartOnSurface => self.params.start_on_surface,
            ControllerSlot::Triggered => self
                .controller
                .as_ref()
                .is_some_and(|c| c.outputs().triggered),
            ControllerSlot::Saturated => {
                self.controller.as_ref().is_some_and(Controller::saturated)
            }
            _ => unreachable!("not a Boolean variable"),
        }
    }

    fn set_boolean(&mut self, slot: ControllerSlot, value: bool) -> ModelResult<()> {
        debug_assert_eq!(slot, ControllerSlot::StartOnSurface);
        Arc::make_mut(&mut self.params).start_on_surface = value;
        Ok(())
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

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        input_derivatives: &[f64],
        log: &Log,
    ) -> Result<(), StepFailure> {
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
        let p = &self.params;
        encode_plant_model(w, &p.a, &p.b, &p.c);
        for v in [
            p.lambda,
            p.k,
            p.beta,
            p.rho,
            p.epsilon,
            p.gamma,
            p.theta,
            p.sample_period,
            p.tau_min,
            p.u_start,
            p.estimator_tolerance,
            p.u_min,
            p.u_max,
        ] {
            w.f64(v);
        }
        w.i32(p.trigger as i32);
        w.bool(p.start_on_surface);
        w.f64s(&self.x);
        w.f64(self.y);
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
        let p = Arc::make_mut(&mut self.params);
        decode_plant_model(r, &mut p.a, &mut p.b, &mut p.c)?;
        for v in [
            &mut p.lambda,
            &mut p.k,
            &mut p.beta,
            &mut p.rho,
            &mut p.epsilon,
            &mut p.gamma,
            &mut p.theta,
            &mut p.sample_period,
            &mut p.tau_min,
            &mut p.u_start,
            &mut p.estimator_tolerance,
            &mut p.u_min,
            &mut p.u_max,
        ] {
            *v = r.f64()?;
        }
        let trigger = r.i32()?;
        p.trigger = TriggerMode::from_i32(trigger).ok_or_else(|| {
            DecodeError(format!(
                "serialized state is corrupted: trigger = {trigger}"
            ))
        })?;
        p.start_on_surface = r.bool()?;
        r.f64s_into(&mut self.x)?;
        self.y = r.f64()?;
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
        let g = self.calculated_parameter(ControllerSlot::G);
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
    /// The continuous states (yhat, u) once initialized: the estimator's and the law's
    /// state after the last step (Co-Simulation) or as the importer set them (Model Exchange).
    fn states(&self) -> Option<[f64; 2]> {
        self.controller.as_ref().map(Controller::continuous_states)
    }

    /// e, dhat or shat: with the inputs as last set when they were set after the last step
    /// (direct feedthrough), else the step's own values at its end (inputs extrapolated or held).
    /// The parameter part of `set_real`, out of the inputs' hot path.
    #[inline(never)]
    fn set_parameter(&mut self, slot: ControllerSlot, value: f64) {
        use ControllerSlot as S;
        let p = Arc::make_mut(&mut self.params);
        match slot {
            S::Model(e) => set_element(&mut p.a, &mut p.b, &mut p.c, e, value),
            S::Lambda => p.lambda = value,
            S::K => p.k = value,
            S::Beta => p.beta = value,
            S::Rho => p.rho = value,
            S::Epsilon => p.epsilon = value,
            S::Gamma => p.gamma = value,
            S::Theta => p.theta = value,
            S::SamplePeriod => p.sample_period = value,
            S::TauMin => p.tau_min = value,
            S::UStart => p.u_start = value,
            S::EstimatorTolerance => p.estimator_tolerance = value,
            S::UMin => p.u_min = value,
            S::UMax => p.u_max = value,
            _ => unreachable!("the layer only sets parameters and inputs"),
        }
    }

    #[inline]
    fn estimate(&self, slot: ControllerSlot) -> f64 {
        let Some(controller) = &self.controller else {
            return 0.0;
        };
        let (e, dhat, shat) = if self.inputs_fresh || self.model_exchange {
            controller.estimates_for(&self.x, self.y)
        } else {
            let o = controller.outputs();
            (o.e, o.dhat, o.shat)
        };
        match slot {
            ControllerSlot::E => e,
            ControllerSlot::Dhat => dhat,
            _ => shat,
        }
    }

    /// CB, g and sBand: from the core once initialized, computed from the current
    /// parameters before (NaN while they are invalid).
    fn calculated_parameter(&self, slot: ControllerSlot) -> f64 {
        let pick = |c: &Constants| match slot {
            ControllerSlot::Cb => c.cb,
            ControllerSlot::G => c.g,
            _ => c.s_band,
        };
        match &self.controller {
            Some(controller) => pick(controller.constants()),
            None => Constants::new(&self.params).map_or(f64::NAN, |c| pick(&c)),
        }
    }
}

/// The logEvents message of issue 3: time, shat, interval since the last event.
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

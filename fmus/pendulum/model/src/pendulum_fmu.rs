//! The pendulum's FMI variables and calls: parameters, the input u, the outputs x[1] (angle),
//! x[2] (rate), y and uApplied; in Model Exchange the states x[1], x[2] (no events).

use fmi2_export::codec::{DecodeError, Reader, Writer};
use fmi2_export::{
    DefaultExperiment, Documentation, Log, Model, ModelDescription, ModelExchange, ModelResult,
    Start, StepFailure, VarType, Variable, VariableTable,
};

use crate::dynamics::PendulumParameters;

/// The variables of `pendulum`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PendulumSlot {
    Gravity,
    Damping,
    Gain,
    ULimit,
    RateWeight,
    X0(usize),
    U,
    X(usize),
    Y,
    UApplied,
    D,
    DerX(usize),
}

/// The pendulum FMU: parameters and the input as set, the state once initialized.
#[derive(Clone, Debug)]
pub struct PendulumFmu {
    params: PendulumParameters,
    /// u as last set.
    u: f64,
    /// u at `time`: as set, or extrapolated along the last step's ramp.
    u_now: f64,
    /// The time of the outputs.
    time: f64,
    /// (phi, w) once initialized.
    x: Option<[f64; 2]>,
}

const NO_DEPENDENCIES: Vec<u32> = Vec::new();

impl Model for PendulumFmu {
    type Slot = PendulumSlot;
    /// A step changes nothing before it has succeeded.
    type Checkpoint = ();

    fn checkpoint(&self) {}

    fn rollback(&mut self, _checkpoint: ()) {}

    fn describe(_n: usize) -> ModelDescription<PendulumSlot> {
        use PendulumSlot as S;
        let p = PendulumParameters::default();
        let mut t = VariableTable::default();
        let real =
            |name: &str, slot, v: f64, d: &str| Variable::parameter(name, slot, Start::Real(v), d);
        t.add(
            real(
                "gravity",
                S::Gravity,
                p.gravity,
                "g / l in w' = -gravity sin(phi) - damping w + gain sat(u)",
            )
            .with_unit("1/s2"),
        );
        t.add(real("damping", S::Damping, p.damping, "viscous damping").with_unit("1/s"));
        t.add(real(
            "gain",
            S::Gain,
            p.gain,
            "angular acceleration per unit of applied input",
        ));
        t.add(real(
            "uLimit",
            S::ULimit,
            p.u_limit,
            "actuator limit: the applied input is u clamped to [-uLimit, uLimit]",
        ));
        t.add(real(
            "rateWeight",
            S::RateWeight,
            p.rate_weight,
            "y = phi + rateWeight w",
        ));
        for i in 0..2 {
            t.add(real(
                &format!("x0[{}]", i + 1),
                S::X0(i),
                p.x0[i],
                ["initial angle phi(t0)", "initial rate w(t0)"][i],
            ));
        }
        let u = t.add(Variable::input(
            "u",
            S::U,
            Start::Real(0.0),
            "commanded input (held, or a ramp given its derivative)",
        ));
        let mut states = Vec::with_capacity(2);
        for (i, d) in [
            "angle phi (rad, 0: hanging at rest)",
            "rate w = phi' (rad/s)",
        ]
        .into_iter()
        .enumerate()
        {
            states.push(t.add(Variable::output(
                format!("x[{}]", i + 1),
                S::X(i),
                VarType::Real,
                NO_DEPENDENCIES,
                d,
            )));
        }
        t.add(Variable::output(
            "y",
            S::Y,
            VarType::Real,
            NO_DEPENDENCIES,
            "measured output y = phi + rateWeight w",
        ));
        t.add(Variable::output(
            "uApplied",
            S::UApplied,
            VarType::Real,
            vec![u],
            "the input the actuator applies, sat(u)",
        ));
        t.add(Variable::output(
            "d",
            S::D,
            VarType::Real,
            vec![u],
            "what the linearization misses, as a matched input: x' = A x + B (u + d) with A, B at rest",
        ));
        for (i, state) in states.into_iter().enumerate() {
            t.add(Variable::derivative(
                format!("der(x[{}])", i + 1),
                S::DerX(i),
                state,
                [
                    "phi' = w",
                    "w' = -gravity sin(phi) - damping w + gain sat(u)",
                ][i],
            ));
        }
        ModelDescription {
            model_name: "pendulum",
            model_identifier: "pendulum",
            description: "Damped pendulum with a saturating actuator, phi'' = -gravity sin(phi) - damping phi' + gain sat(u), y = phi + rateWeight phi' (a nonlinear test plant)",
            version: env!("CARGO_PKG_VERSION"),
            dimension: 2,
            variables: t.into_variables(),
            default_experiment: DefaultExperiment {
                start_time: 0.0,
                stop_time: 10.0,
                step_size: 1e-3,
            },
            can_interpolate_inputs: true,
            max_output_derivative_order: 1,
            model_exchange: true,
            event_indicators: 0,
            log_events: "Events and other discrete changes",
            documentation: Documentation {
                model_html: include_str!("../doc.html"),
                example: r#"from fmpy import simulate_fmu
# released from 2.5 rad without input: it swings down and settles at rest
result = simulate_fmu('pendulum.fmu', stop_time=10.0, output_interval=1e-2,
                      start_values={'x0[1]': 2.5}, output=['x[1]', 'y'])
print(result['x[1]'][-1])"#,
            },
            guid: String::new(),
        }
        .with_fingerprint()
    }

    fn new(_n: usize) -> Self {
        Self {
            params: PendulumParameters::default(),
            u: 0.0,
            u_now: 0.0,
            time: 0.0,
            x: None,
        }
    }

    fn get_real(&self, slot: PendulumSlot) -> f64 {
        use PendulumSlot as S;
        let p = &self.params;
        let x = self.x.unwrap_or(p.x0);
        match slot {
            S::Gravity => p.gravity,
            S::Damping => p.damping,
            S::Gain => p.gain,
            S::ULimit => p.u_limit,
            S::RateWeight => p.rate_weight,
            S::X0(i) => p.x0[i],
            S::U => self.u,
            S::X(i) => x[i],
            S::Y => p.output(x),
            S::UApplied => p.applied(self.u_now),
            S::D => p.matched_mismatch(x, self.u_now),
            S::DerX(i) => p.derivatives(x, self.u_now)[i],
        }
    }

    fn set_real(&mut self, slot: PendulumSlot, value: f64) -> ModelResult<()> {
        use PendulumSlot as S;
        let p = &mut self.params;
        match slot {
            S::U => {
                if !value.is_finite() {
                    return Err(format!("u = {value} must be finite"));
                }
                self.u = value;
                self.u_now = value;
            }
            S::Gravity => p.gravity = value,
            S::Damping => p.damping = value,
            S::Gain => p.gain = value,
            S::ULimit => p.u_limit = value,
            S::RateWeight => p.rate_weight = value,
            S::X0(i) => p.x0[i] = value,
            S::X(_) | S::Y | S::UApplied | S::D | S::DerX(_) => {
                unreachable!("outputs are not settable")
            }
        }
        Ok(())
    }

    fn calculate_initial_values(&mut self, start_time: f64) -> ModelResult<()> {
        self.params.validate()?;
        self.x = Some(self.params.x0);
        self.time = start_time;
        Ok(())
    }

    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        input_derivatives: &[f64],
        _log: &Log,
    ) -> Result<(), StepFailure> {
        let x = self
            .x
            .ok_or_else(|| StepFailure::Error("the pendulum is not initialized".into()))?;
        let u_dot = input_derivatives.first().copied().unwrap_or(0.0);
        let next = self.params.advance(x, self.u, u_dot, h);
        if !(next[0].is_finite() && next[1].is_finite()) {
            return Err(StepFailure::Error(format!(
                "the state is not finite at t = {}: {next:?}",
                t + h
            )));
        }
        self.x = Some(next);
        self.time = t + h;
        self.u_now = self.u + h * u_dot;
        Ok(())
    }

    fn output_derivative(&self, slot: PendulumSlot, _order: i32) -> ModelResult<f64> {
        let x = self.x.ok_or("the pendulum is not initialized")?;
        let p = &self.params;
        let d = p.derivatives(x, self.u_now);
        match slot {
            PendulumSlot::X(i) => Ok(d[i]),
            PendulumSlot::Y => Ok(d[0] + p.rate_weight * d[1]),
            _ => Err("only x and y have output derivatives".into()),
        }
    }

    fn encode(&self, w: &mut Writer) {
        let p = &self.params;
        for v in [
            p.gravity,
            p.damping,
            p.gain,
            p.u_limit,
            p.rate_weight,
            p.x0[0],
            p.x0[1],
        ] {
            w.f64(v);
        }
        for v in [self.u, self.u_now, self.time] {
            w.f64(v);
        }
        w.bool(self.x.is_some());
        if let Some(x) = self.x {
            w.f64s(&x);
        }
    }

    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        let p = &mut self.params;
        let [x0_1, x0_2] = &mut p.x0;
        for v in [
            &mut p.gravity,
            &mut p.damping,
            &mut p.gain,
            &mut p.u_limit,
            &mut p.rate_weight,
            x0_1,
            x0_2,
        ] {
            *v = r.f64()?;
        }
        for v in [&mut self.u, &mut self.u_now, &mut self.time] {
            *v = r.f64()?;
        }
        self.x = None;
        if r.bool()? {
            let mut x = [0.0; 2];
            r.f64s_into(&mut x)?;
            self.x = Some(x);
        }
        Ok(())
    }
}

impl ModelExchange for PendulumFmu {
    fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    fn continuous_states(&self, out: &mut [f64]) {
        out.copy_from_slice(&self.x.unwrap_or(self.params.x0));
    }

    fn set_continuous_states(&mut self, states: &[f64]) {
        if self.x.is_some() {
            self.x = Some([states[0], states[1]]);
        }
    }

    fn derivatives(&self, out: &mut [f64]) {
        let x = self.x.unwrap_or(self.params.x0);
        out.copy_from_slice(&self.params.derivatives(x, self.u_now));
    }
}

//! The pendulum's FMI variables and calls: parameters, the input u, the outputs x[1] (angle),
//! x[2] (rate), y and uApplied; in Model Exchange the states x[1], x[2] (no events).

use fmi_export::codec::{DecodeError, Reader, Writer};
use fmi_export::{Log, Model, ModelExchange, ModelResult, StepFailure, StepResult};
use model_glue::about::About;
use model_glue::inputs::finite_input;

use crate::dynamics::PendulumParameters;

model_glue::variables! {
    /// The variables of `pendulum`.
    pub enum PendulumSlot for PendulumFmu(self, n = 2) {
        Gravity: parameter Real "gravity" .with_unit("1/s2") in params.gravity;
            "g / l in w' = -gravity sin(phi) - damping w + gain sat(u)";
        Damping: parameter Real "damping" .with_unit("1/s") in params.damping;
            "viscous damping";
        Gain: parameter Real "gain" in params.gain;
            "angular acceleration per unit of applied input";
        ULimit: parameter Real "uLimit" in params.u_limit;
            "actuator limit: the applied input is u clamped to [-uLimit, uLimit]";
        RateWeight: parameter Real "rateWeight" in params.rate_weight;
            "y = phi + rateWeight w";
        X0(i < n): parameter Real "x0" in params.x0[i];
            ["initial angle phi(t0)", "initial rate w(t0)"][i];
        U: input Real "u" = self.u, set |v| (self.u, self.u_now) = (finite_input(v)?, v);
            "commanded input (held, or a ramp given its derivative)";
        X(i < n): output Real "x" = self.state()[i];
            ["angle phi (rad, 0: hanging at rest)", "rate w = phi' (rad/s)"][i];
        Y: output Real "y" = self.params.output(self.state());
            "measured output y = phi + rateWeight w";
        UApplied: output(U) Real "uApplied" = self.params.applied(self.u_now);
            "the input the actuator applies, sat(u)";
        D: output(U) Real "d" = self.params.matched_mismatch(self.state(), self.u_now);
            "what the linearization misses, as a matched input: x' = A x + B (u + d) with A, B at rest";
        DerX(i < n): der(X) Real "der(x)" = self.params.derivatives(self.state(), self.u_now)[i];
            ["phi' = w", "w' = -gravity sin(phi) - damping w + gain sat(u)"][i];
    }
}

/// `pendulum` besides its variables.
const ABOUT: About = About {
    identifier: "pendulum",
    description: "Damped pendulum with a saturating actuator, phi'' = -gravity sin(phi) - damping phi' + gain sat(u), y = phi + rateWeight phi' (a nonlinear test plant)",
    stop_time: 10.0,
    event_indicators: 0,
    directional_derivatives: false,
    log_events: "Events and other discrete changes",
    documentation: model_glue::documentation!(),
};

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

impl Model for PendulumFmu {
    // A step changes nothing before it has succeeded; two states whatever the build's
    // dimension.
    model_glue::declared_items!(PendulumSlot, ABOUT, dimension = 2, no_checkpoint);

    fn new(_n: usize) -> Self {
        Self {
            params: PendulumParameters::default(),
            u: 0.0,
            u_now: 0.0,
            time: 0.0,
            x: None,
        }
    }

    fn calculate_initial_values(&mut self, start_time: f64) -> ModelResult<()> {
        self.params.validate()?;
        self.x = Some(self.params.x0);
        self.time = start_time;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, input_derivatives: &[f64], _log: &Log) -> StepResult {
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
            PendulumSlot::X(i) => Ok(d[i.get()]),
            PendulumSlot::Y => Ok(d[0] + p.rate_weight * d[1]),
            _ => Err("only x and y have output derivatives".into()),
        }
    }

    fn encode(&self, w: &mut Writer) {
        self.encode_declared(w);
        for v in [self.u_now, self.time] {
            w.f64(v);
        }
        w.bool(self.x.is_some());
        if let Some(x) = self.x {
            w.f64s(&x);
        }
    }

    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        self.decode_declared(r)?;
        for v in [&mut self.u_now, &mut self.time] {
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

impl PendulumFmu {
    /// The parameters, to be written.
    fn params_mut(&mut self) -> &mut PendulumParameters {
        &mut self.params
    }

    /// (phi, w): the state once initialized, else its initial value.
    fn state(&self) -> [f64; 2] {
        self.x.unwrap_or(self.params.x0)
    }
}

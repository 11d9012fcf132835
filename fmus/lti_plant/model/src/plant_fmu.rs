//! `lti_plant`: the plant of semantics section 6 as an FMI 2.0 Co-Simulation slave and a
//! Model Exchange model (states x, no events; semantics section 10).

use std::sync::Arc;

use fmi_export::codec::{DecodeError, Reader, Writer};
use fmi_export::directional::Seeds;
use fmi_export::{Log, Model, ModelExchange, ModelResult, StepFailure, StepResult};
use model_glue::about::About;
use model_glue::inputs::finite_input;

use etsmc::plant::{Plant, PlantParameters};

/// The disturbance, as its parameters describe it.
const DISTURBANCE: &str = "d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn";

model_glue::with_plant_model! {
    /// The variables of `lti_plant`, in value-reference order after the plant model
    /// (semantics section 6).
    pub enum PlantSlot for PlantFmu(self, n = self.params.x0.len()) {
        X0(i < n): parameter Real "x0" in params.x0[i];
            "initial state";
        DAmplitude: parameter Real "dAmplitude" .tunable() in params.d_amplitude;
            DISTURBANCE;
        DFrequency: parameter Real "dFrequency" .with_unit("1/s") .tunable()
            in params.d_frequency;
            DISTURBANCE;
        DPhase: parameter Real "dPhase" .tunable() in params.d_phase;
            DISTURBANCE;
        DOffset: parameter Real "dOffset" .tunable() in params.d_offset;
            DISTURBANCE;
        U: input Real "u" = self.u, set |v| (self.u, self.u_now) = (finite_input(v)?, v);
            "control (held, or a ramp given its derivative)";
        DIn: input Real "dIn" = self.d_in,
            set |v| (self.d_in, self.d_in_now) = (finite_input(v)?, v);
            "extra external disturbance (held, or a ramp given its derivative)";
        X(i < n): output Real "x"
            = self.plant.as_ref().map_or(self.params.x0[i], |pl| pl.x()[i]);
            "state";
        Y: output Real "y"
            = self.plant.as_ref().map_or_else(|| self.params.model.c.dot(&self.params.x0), Plant::y);
            "output y = C x";
        D: output(DIn) Real "d" = self.disturbance(); "disturbance actually applied";
        // The continuous states of Model Exchange: x.
        DerX(i < n): der(X) Real "der(x)" = self.plant.as_ref().map_or(0.0, |pl| {
                pl.x_dot_component(self.time, self.u_now, self.d_in_now, i)
            });
            "x' = A x + B (u + d)";
    }
}

/// `lti_plant` besides its variables.
const ABOUT: About = About {
    identifier: "lti_plant",
    description: "LTI plant x' = A x + B (u + d), y = C x with a sinusoidal matched disturbance, integrated exactly for held or ramp inputs",
    stop_time: 30.0,
    event_indicators: 0,
    directional_derivatives: true,
    log_events: "Controller events and other discrete changes",
    documentation: model_glue::documentation!(),
};

/// The plant FMU: parameters and inputs as set by the master, and the core once its
/// initial values are calculated. (The layer holds the input derivatives.)
#[derive(Debug)]
pub struct PlantFmu {
    /// Shared until a set changes them, so that the layer's copy for a tunable change is cheap.
    params: Arc<PlantParameters>,
    /// Inputs u and dIn as last set.
    u: f64,
    d_in: f64,
    /// Time of the outputs: start time, then the end of the last step (Co-Simulation) or
    /// the time the importer set (Model Exchange).
    time: f64,
    /// u and dIn at `time`: as set, or extrapolated along the last step's ramps.
    u_now: f64,
    d_in_now: f64,
    plant: Option<Plant>,
}

/// `clone_from` reuses the core's buffers: the layer's copy for a tunable change allocates
/// nothing.
impl Clone for PlantFmu {
    fn clone(&self) -> Self {
        Self {
            params: self.params.clone(),
            plant: self.plant.clone(),
            ..*self
        }
    }

    fn clone_from(&mut self, source: &Self) {
        etsmc::share(&mut self.params, &source.params);
        self.plant.clone_from(&source.plant);
        (self.u, self.d_in, self.time) = (source.u, source.d_in, source.time);
        (self.u_now, self.d_in_now) = (source.u_now, source.d_in_now);
    }
}

impl Model for PlantFmu {
    // Nothing to save: a step fails only before it changes anything. It fails with no
    // plant yet, with a wrong number of input derivatives, or when the core's exact
    // discretization is not finite; the core then changes nothing, and `do_step` below
    // changes its own fields only after the core's step.
    model_glue::declared_items!(PlantSlot, ABOUT, no_checkpoint);

    fn new(n: usize) -> Self {
        Self {
            params: Arc::new(PlantParameters::section_va(n)),
            u: 0.0,
            d_in: 0.0,
            time: 0.0,
            u_now: 0.0,
            d_in_now: 0.0,
            plant: None,
        }
    }

    fn calculate_initial_values(&mut self, start_time: f64) -> ModelResult<()> {
        let plant = Plant::new((*self.params).clone(), start_time).map_err(|e| e.to_string())?;
        self.plant = Some(plant);
        self.time = start_time;
        Ok(())
    }

    fn update_tunables(&mut self) -> ModelResult<()> {
        let p = &self.params;
        match &mut self.plant {
            Some(plant) => plant
                .set_disturbance(p.d_amplitude, p.d_frequency, p.d_phase, p.d_offset)
                .map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }

    /// Exact over the step for ramps of u and dIn: both enter as B (u + dIn), so dIn's ramp
    /// joins u's and its value at t is held in the disturbance.
    fn do_step(&mut self, t: f64, h: f64, input_derivatives: &[f64], _log: &Log) -> StepResult {
        // Inputs in value-reference order: u, dIn.
        let [u_dot, d_in_dot] = input_derivatives else {
            return Err(StepFailure::Error(format!(
                "{} input derivatives for the 2 inputs u and dIn",
                input_derivatives.len()
            )));
        };
        let plant = self
            .plant
            .as_mut()
            .ok_or_else(|| StepFailure::Error("the plant is not initialized".into()))?;
        plant
            .step(t, h, self.u, u_dot + d_in_dot, self.d_in)
            .map_err(StepFailure::Error)?;
        self.time = t + h;
        self.u_now = self.u + h * u_dot;
        self.d_in_now = self.d_in + h * d_in_dot;
        Ok(())
    }

    fn output_derivative(&self, slot: PlantSlot, _order: i32) -> ModelResult<f64> {
        let plant = self.plant.as_ref().ok_or("the plant is not initialized")?;
        match slot {
            PlantSlot::X(i) => {
                Ok(plant.x_dot_component(self.time, self.u_now, self.d_in_now, i.get()))
            }
            PlantSlot::Y => Ok(plant.y_dot(self.time, self.u_now, self.d_in_now)),
            _ => Err("only x and y have output derivatives".into()),
        }
    }

    fn encode(&self, w: &mut Writer) {
        self.encode_declared(w);
        for v in [self.time, self.u_now, self.d_in_now] {
            w.f64(v);
        }
        w.bool(self.plant.is_some());
        if let Some(plant) = &self.plant {
            w.f64(plant.time());
            plant.encode_state(w);
        }
    }

    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        self.decode_declared(r)?;
        for v in [&mut self.time, &mut self.u_now, &mut self.d_in_now] {
            *v = r.f64()?;
        }
        self.plant = match r.bool()? {
            false => None,
            true => {
                let t = r.f64()?;
                let mut plant = Plant::new((*self.params).clone(), t).map_err(|e| {
                    DecodeError(format!("serialized state holds invalid parameters: {e}"))
                })?;
                plant.decode_state(r)?;
                Some(plant)
            }
        };
        Ok(())
    }
}

impl ModelExchange for PlantFmu {
    fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    fn continuous_states(&self, out: &mut [f64]) {
        match &self.plant {
            Some(plant) => out.copy_from_slice(plant.x()),
            None => out.copy_from_slice(self.params.x0.as_slice()),
        }
    }

    fn set_continuous_states(&mut self, states: &[f64]) {
        if let Some(plant) = &mut self.plant {
            plant.set_state(states);
        }
    }

    /// The exact Jacobian of x' = A x + B (u + d(t) + dIn), y = C x, d = d(t) + dIn along
    /// the seed: d x' = A dx + B (du + d dIn), dy = C dx, dd = d dIn.
    fn directional_derivative(&self, seeds: Seeds<'_, PlantSlot>) -> ModelResult<()> {
        let p = &self.params;
        let mut dx = vec![0.0; p.x0.len()];
        let (mut du, mut d_din) = (0.0, 0.0);
        for &(slot, seed) in seeds.known {
            match slot {
                PlantSlot::X(i) => dx[i.get()] += seed,
                PlantSlot::U => du += seed,
                PlantSlot::DIn => d_din += seed,
                other => return Err(format!("{other:?} is not a known of the plant")),
            }
        }
        let row_times_dx = |row: &mut dyn Iterator<Item = f64>| -> f64 {
            row.zip(&dx).map(|(a, dxj)| a * dxj).sum()
        };
        for (slot, value) in seeds.unknown.iter().zip(seeds.out) {
            *value = match *slot {
                PlantSlot::DerX(i) => {
                    let r = i.get();
                    row_times_dx(&mut p.model.a.row(r).iter().copied())
                        + p.model.b[r] * (du + d_din)
                }
                PlantSlot::X(i) => dx[i.get()],
                PlantSlot::Y => row_times_dx(&mut p.model.c.iter().copied()),
                PlantSlot::D => d_din,
                _ => 0.0,
            };
        }
        Ok(())
    }

    /// x' = A x + B (u + d(t)) with u and dIn as set (Model Exchange inputs are values).
    fn derivatives(&self, out: &mut [f64]) {
        match &self.plant {
            Some(plant) => plant.x_dot_into(self.time, self.u_now, self.d_in_now, out),
            None => out.fill(0.0),
        }
    }
}

impl PlantFmu {
    /// The parameters, to be written (shared copies are left as they are).
    fn params_mut(&mut self) -> &mut PlantParameters {
        Arc::make_mut(&mut self.params)
    }

    /// d at the output time, with dIn as set (or extrapolated along its ramp).
    fn disturbance(&self) -> f64 {
        match &self.plant {
            Some(plant) => plant.disturbance(self.time, self.d_in_now),
            None => {
                let p = &self.params;
                p.d_amplitude * libm::sin(p.d_frequency * self.time + p.d_phase)
                    + p.d_offset
                    + self.d_in
            }
        }
    }
}

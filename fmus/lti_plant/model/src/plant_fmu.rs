//! `lti_plant`: the plant of semantics section 6 as an FMI 2.0 Co-Simulation slave and a
//! Model Exchange model (states x, no events; semantics section 10).

use std::sync::Arc;

use fmi2_export::codec::{DecodeError, Reader, Writer};
use fmi2_export::{
    DefaultExperiment, Documentation, Log, Model, ModelDescription, ModelExchange, ModelResult,
    Start, StepFailure, VarType, Variable, VariableTable,
};

use etsmc::plant::{Plant, PlantParameters};
use model_glue::matrix_variables::{
    Index, MatrixElement, declare_plant_model, decode_plant_model, encode_plant_model,
    finite_input, get_element, set_element,
};

/// The variables of `lti_plant`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlantSlot {
    Model(MatrixElement),
    X0(Index),
    DAmplitude,
    DFrequency,
    DPhase,
    DOffset,
    U,
    DIn,
    X(Index),
    Y,
    D,
    DerX(Index),
}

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
        let Self {
            params,
            u,
            d_in,
            time,
            u_now,
            d_in_now,
            plant,
        } = source;
        etsmc::share(&mut self.params, params);
        (self.u, self.d_in, self.time) = (*u, *d_in, *time);
        (self.u_now, self.d_in_now) = (*u_now, *d_in_now);
        self.plant.clone_from(plant);
    }
}

const VR_NONE: Vec<u32> = Vec::new();

impl Model for PlantFmu {
    type Slot = PlantSlot;
    /// Nothing to save: a step fails only before it changes anything. It fails with no
    /// plant yet, with a wrong number of input derivatives, or when the core's exact
    /// discretization is not finite; the core then changes nothing, and `do_step` below
    /// changes its own fields only after the core's step.
    type Checkpoint = ();

    fn checkpoint(&self) {}

    fn rollback(&mut self, _checkpoint: ()) {}

    fn describe(n: usize) -> ModelDescription<PlantSlot> {
        let p = PlantParameters::section_va(n);
        let mut t = VariableTable::default();
        declare_plant_model(&mut t, &p.a, &p.b, &p.c, PlantSlot::Model);
        for i in 0..n {
            t.add(Variable::parameter(
                format!("x0[{}]", i + 1),
                PlantSlot::X0(Index::new(i)),
                Start::Real(p.x0[i]),
                "initial state",
            ));
        }
        let disturbance = "d(t) = dAmplitude sin(dFrequency t + dPhase) + dOffset + dIn";
        t.add(
            Variable::parameter(
                "dAmplitude",
                PlantSlot::DAmplitude,
                Start::Real(p.d_amplitude),
                disturbance,
            )
            .tunable(),
        );
        t.add(
            Variable::parameter(
                "dFrequency",
                PlantSlot::DFrequency,
                Start::Real(p.d_frequency),
                disturbance,
            )
            .with_unit("1/s")
            .tunable(),
        );
        t.add(
            Variable::parameter(
                "dPhase",
                PlantSlot::DPhase,
                Start::Real(p.d_phase),
                disturbance,
            )
            .tunable(),
        );
        t.add(
            Variable::parameter(
                "dOffset",
                PlantSlot::DOffset,
                Start::Real(p.d_offset),
                disturbance,
            )
            .tunable(),
        );
        t.add(Variable::input(
            "u",
            PlantSlot::U,
            Start::Real(0.0),
            "control (held, or a ramp given its derivative)",
        ));
        let d_in = t.add(Variable::input(
            "dIn",
            PlantSlot::DIn,
            Start::Real(0.0),
            "extra external disturbance (held, or a ramp given its derivative)",
        ));
        let mut states = Vec::with_capacity(n);
        for i in 0..n {
            states.push(t.add(Variable::output(
                format!("x[{}]", i + 1),
                PlantSlot::X(Index::new(i)),
                VarType::Real,
                VR_NONE,
                "state",
            )));
        }
        t.add(Variable::output(
            "y",
            PlantSlot::Y,
            VarType::Real,
            VR_NONE,
            "output y = C x",
        ));
        t.add(Variable::output(
            "d",
            PlantSlot::D,
            VarType::Real,
            vec![d_in],
            "disturbance actually applied",
        ));
        // The continuous states of Model Exchange: x.
        for (i, state) in states.into_iter().enumerate() {
            t.add(Variable::derivative(
                format!("der(x[{}])", i + 1),
                PlantSlot::DerX(Index::new(i)),
                state,
                "x' = A x + B (u + d)",
            ));
        }
        ModelDescription {
            model_name: "lti_plant",
            model_identifier: "lti_plant",
            description: "LTI plant x' = A x + B (u + d), y = C x with a sinusoidal matched disturbance, integrated exactly for held or ramp inputs",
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
            event_indicators: 0,
            log_events: "Controller events and other discrete changes",
            documentation: Documentation {
                model_html: include_str!("../doc.html"),
                example: r#"from fmpy import simulate_fmu
# standalone: the plant with u = 0 (the disturbance still acts)
result = simulate_fmu('lti_plant.fmu', stop_time=5.0, output_interval=1e-3,
                      output=['x[1]', 'x[2]', 'y', 'd'])
print(result['y'][-1])"#,
            },
            guid: String::new(),
        }
        .with_fingerprint()
    }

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

    fn get_real(&self, slot: PlantSlot) -> f64 {
        let p = &self.params;
        match slot {
            PlantSlot::Model(e) => get_element(&p.a, &p.b, &p.c, e),
            PlantSlot::X0(i) => p.x0[i.get()],
            PlantSlot::DAmplitude => p.d_amplitude,
            PlantSlot::DFrequency => p.d_frequency,
            PlantSlot::DPhase => p.d_phase,
            PlantSlot::DOffset => p.d_offset,
            PlantSlot::U => self.u,
            PlantSlot::DIn => self.d_in,
            PlantSlot::X(i) => self
                .plant
                .as_ref()
                .map_or(p.x0[i.get()], |pl| pl.x()[i.get()]),
            PlantSlot::Y => self.plant.as_ref().map_or_else(|| p.c.dot(&p.x0), Plant::y),
            PlantSlot::D => self.disturbance(),
            PlantSlot::DerX(i) => self.plant.as_ref().map_or(0.0, |pl| {
                pl.x_dot_component(self.time, self.u_now, self.d_in_now, i.get())
            }),
        }
    }

    fn set_real(&mut self, slot: PlantSlot, value: f64) -> ModelResult<()> {
        match slot {
            PlantSlot::U => {
                self.u = finite_input(value)?;
                self.u_now = self.u;
                return Ok(());
            }
            PlantSlot::DIn => {
                self.d_in = finite_input(value)?;
                self.d_in_now = self.d_in;
                return Ok(());
            }
            _ => {}
        }
        let p = Arc::make_mut(&mut self.params);
        match slot {
            PlantSlot::Model(e) => set_element(&mut p.a, &mut p.b, &mut p.c, e, value),
            PlantSlot::X0(i) => p.x0[i.get()] = value,
            PlantSlot::DAmplitude => p.d_amplitude = value,
            PlantSlot::DFrequency => p.d_frequency = value,
            PlantSlot::DPhase => p.d_phase = value,
            PlantSlot::DOffset => p.d_offset = value,
            PlantSlot::U
            | PlantSlot::DIn
            | PlantSlot::X(_)
            | PlantSlot::Y
            | PlantSlot::D
            | PlantSlot::DerX(_) => {
                unreachable!("inputs are set above, outputs are not settable")
            }
        }
        Ok(())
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
    fn do_step(
        &mut self,
        t: f64,
        h: f64,
        input_derivatives: &[f64],
        _log: &Log,
    ) -> Result<(), StepFailure> {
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
        let p = &self.params;
        encode_plant_model(w, &p.a, &p.b, &p.c);
        w.f64s(p.x0.as_slice());
        for v in [p.d_amplitude, p.d_frequency, p.d_phase, p.d_offset] {
            w.f64(v);
        }
        for v in [self.u, self.d_in, self.time, self.u_now, self.d_in_now] {
            w.f64(v);
        }
        w.bool(self.plant.is_some());
        if let Some(plant) = &self.plant {
            w.f64(plant.time());
            plant.encode_state(w);
        }
    }

    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        let p = Arc::make_mut(&mut self.params);
        decode_plant_model(r, &mut p.a, &mut p.b, &mut p.c)?;
        r.f64s_into(p.x0.as_mut_slice())?;
        for v in [
            &mut p.d_amplitude,
            &mut p.d_frequency,
            &mut p.d_phase,
            &mut p.d_offset,
        ] {
            *v = r.f64()?;
        }
        for v in [
            &mut self.u,
            &mut self.d_in,
            &mut self.time,
            &mut self.u_now,
            &mut self.d_in_now,
        ] {
            *v = r.f64()?;
        }
        self.plant = None;
        if r.bool()? {
            let t = r.f64()?;
            let mut plant = Plant::new((*self.params).clone(), t).map_err(|e| {
                DecodeError(format!("serialized state holds invalid parameters: {e}"))
            })?;
            plant.decode_state(r)?;
            self.plant = Some(plant);
        }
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

    /// x' = A x + B (u + d(t)) with u and dIn as set (Model Exchange inputs are values).
    fn derivatives(&self, out: &mut [f64]) {
        match &self.plant {
            Some(plant) => plant.x_dot_into(self.time, self.u_now, self.d_in_now, out),
            None => out.fill(0.0),
        }
    }
}

impl PlantFmu {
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

//! Model Exchange (semantics section 10): what a model adds to [`Model`] to serve it, and
//! the Model Exchange calls as safe methods of [`Instance`]. The C entry points in `ffi`
//! only convert pointers and call these; the state machine is [`crate::state_machine_me`].
//!
//! The layer owns the modes (initialization, event, continuous-time), the time, the
//! array sizes and the checks of what the importer passes; the model only computes its
//! states, derivatives, event indicators and its event update.

use crate::directional::Seeds;
use crate::instance::{Instance, Status};
use crate::logger::Log;
use crate::model::{Model, ModelResult};
use crate::state_machine::{Call, FmiState};
use crate::state_machine_me::Interface;

/// A model that also serves Model Exchange. Its continuous states are the variables the
/// derivative variables of its table point to ([`crate::Variable::derivative`]), in that
/// order; it has `event_indicators` event indicators (see [`crate::ModelDescription`]).
///
/// Every getter is a pure function of the time, the states, the inputs and what the last
/// event held: calling them in any order, or repeatedly, changes nothing.
pub trait ModelExchange: Model {
    /// Leaves initialization mode at `start_time` in Model Exchange: as
    /// [`Model::exit_initialization`] (the default), plus the rules continuous monitoring adds.
    fn exit_initialization_model_exchange(
        &mut self,
        start_time: f64,
        log: &Log,
    ) -> ModelResult<()> {
        self.exit_initialization(start_time, log)
    }

    /// The time of the next evaluations (`fmi2SetTime`, finite: checked by the layer).
    fn set_time(&mut self, time: f64);

    /// Writes the continuous states (`out.len()` is the state count).
    fn continuous_states(&self, out: &mut [f64]);

    /// Sets the continuous states (finite, of the right count: checked by the layer).
    fn set_continuous_states(&mut self, states: &[f64]);

    /// Writes the derivatives of the continuous states.
    fn derivatives(&self, out: &mut [f64]);

    /// Writes the event indicators (`out.len()` is their number; the default: none).
    fn event_indicators(&self, _out: &mut [f64]) {}

    /// Writes the nominal values of the continuous states (positive; the default: 1).
    fn nominals(&self, out: &mut [f64]) {
        out.fill(1.0);
    }

    /// The Jacobian along a direction (`fmi2GetDirectionalDerivative`): writes into
    /// `seeds.out[j]` the sum over `seeds.known` of the partial derivative of
    /// `seeds.unknown[j]` with respect to the known's variable times its seed, at the
    /// current time, states and inputs. The layer has checked that every known is a
    /// continuous state or a continuous Real input and every unknown a state derivative or
    /// a Real output, and calls it only for models whose description says
    /// `provides_directional_derivative`. An error names why it cannot be computed now.
    fn directional_derivative(&self, _seeds: Seeds<'_, Self::Slot>) -> ModelResult<()> {
        Err("the model does not provide directional derivatives".into())
    }

    /// `fmi2NewDiscreteStates` at the current time: handles whatever event is due now, in
    /// one call (the model has no event iteration loops). Returns the next time event, if
    /// there is one, and whether the continuous states changed. On an error the layer
    /// drops what the call changed. The default: a model without events.
    fn update_discrete_states(&mut self, _log: &Log) -> ModelResult<DiscreteUpdate> {
        Ok(DiscreteUpdate {
            next_event_time: None,
            states_changed: false,
        })
    }
}

/// What [`ModelExchange::update_discrete_states`] reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteUpdate {
    /// The next time event, if there is one.
    pub next_event_time: Option<f64>,
    /// Whether the event moved a continuous state (fmi2EventInfo's
    /// valuesOfContinuousStatesChanged: the importer must read the states again).
    pub states_changed: bool,
}

/// What `fmi2NewDiscreteStates` reports (fmi2EventInfo).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_of_continuous_states_changed: bool,
    pub values_of_continuous_states_changed: bool,
    pub next_event_time: Option<f64>,
}

impl<M: ModelExchange> Instance<M> {
    /// fmi2ExitInitializationMode for either interface; Co-Simulation with event mode
    /// (FMI 3.0's eventModeUsed) leaves it into event mode, as the standard says. The
    /// event of the start time activates the clocks that tick there.
    pub fn exit_initialization(&mut self) -> Status {
        let status = match self.interface {
            Interface::CoSimulation if self.event_mode_used => {
                self.leave_initialization(FmiState::EventMode, M::exit_initialization)
            }
            Interface::CoSimulation => return self.exit_initialization_mode(),
            Interface::ModelExchange => self.exit_initialization_model_exchange(),
        };
        if status == Status::Ok {
            self.clocks.note(self.description, &self.model);
        }
        status
    }

    /// The model's exit rule in Model Exchange; the model is at the start time after it.
    fn exit_initialization_model_exchange(&mut self) -> Status {
        self.leave_initialization(FmiState::EventMode, |model, start_time, log| {
            model.exit_initialization_model_exchange(start_time, log)?;
            model.set_time(start_time);
            Ok(())
        })
    }

    /// Model Exchange: from continuous-time mode (or event mode). Co-Simulation: after a
    /// step, only for an instance with event mode (FMI 3.0's eventModeUsed).
    pub fn enter_event_mode(&mut self) -> Status {
        let f = self.names.enter_event_mode;
        if self.interface == Interface::CoSimulation && !self.event_mode_used {
            let state = self.state.name();
            return self.fail(&format!(
                "{f} is not allowed in state {state}: a Co-Simulation instance has an event mode only when instantiated with eventModeUsed (FMI 3.0)"
            ));
        }
        self.transition(Call::EnterEventMode, f, FmiState::EventMode)
    }

    /// The event update. Model Exchange: the model handles the event due now, and the
    /// clocks that tick in it become active. Co-Simulation (event mode): the step that
    /// asked for the event has handled it, so the update is settled at once.
    pub fn new_discrete_states(&mut self) -> Result<EventInfo, Status> {
        let f = self.names.new_discrete_states;
        self.enter(Call::NewDiscreteStates, f)?;
        if self.interface == Interface::CoSimulation {
            return Ok(EventInfo {
                new_discrete_states_needed: false,
                terminate_simulation: false,
                nominals_of_continuous_states_changed: false,
                values_of_continuous_states_changed: false,
                next_event_time: None,
            });
        }
        match self.change_atomically(M::update_discrete_states) {
            Ok(update) => {
                self.clocks.note(self.description, &self.model);
                Ok(EventInfo {
                    new_discrete_states_needed: false,
                    terminate_simulation: false,
                    nominals_of_continuous_states_changed: false,
                    values_of_continuous_states_changed: update.states_changed,
                    next_event_time: update.next_event_time,
                })
            }
            Err(message) => {
                let t = self.time;
                Err(self.fail(&format!("{f} at t = {t}: {message}")))
            }
        }
    }

    /// Leaves event mode in Model Exchange; the clocks are inactive again.
    pub fn enter_continuous_time_mode(&mut self) -> Status {
        let f = self.names.enter_continuous_time_mode;
        self.leave_event_mode(
            Call::EnterContinuousTimeMode,
            f,
            FmiState::ContinuousTimeMode,
        )
    }

    /// fmi3EnterStepMode: leaves event mode in Co-Simulation (`function` is its name:
    /// FMI 2.0 has no such function); the clocks are inactive again.
    pub fn enter_step_mode(&mut self, function: &str) -> Status {
        self.leave_event_mode(Call::EnterStepMode, function, FmiState::StepComplete)
    }

    fn leave_event_mode(&mut self, call: Call, function: &str, to: FmiState) -> Status {
        let status = self.transition(call, function, to);
        if status == Status::Ok {
            self.clocks.end_event_mode();
        }
        status
    }

    /// fmi2CompletedIntegratorStep: (enterEventMode, terminateSimulation). The models have
    /// no step events, so both are false.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), Status> {
        self.enter(
            Call::CompletedIntegratorStep,
            self.names.completed_integrator_step,
        )?;
        Ok((false, false))
    }

    pub fn set_time(&mut self, time: f64) -> Status {
        if let Err(s) = self.enter(Call::SetTime, self.names.set_time) {
            return s;
        }
        if !time.is_finite() {
            return self.time_not_finite(time);
        }
        self.time = time;
        self.model.set_time(time);
        Status::Ok
    }

    #[cold]
    #[inline(never)]
    fn time_not_finite(&mut self, time: f64) -> Status {
        let f = self.names.set_time;
        self.fail(&format!("{f}: time = {time} is not finite"))
    }

    /// Checks that the importer's array has one entry per continuous state (or event
    /// indicator, as `what` says).
    #[inline]
    fn check_count(
        &mut self,
        function: &str,
        what: &str,
        given: usize,
        expected: usize,
    ) -> Result<(), Status> {
        self.require(given == expected, || {
            format!("{function}: {given} {what} passed, this FMU has {expected}")
        })
    }

    pub fn set_continuous_states(&mut self, states: &[f64]) -> Status {
        let f = self.names.set_continuous_states;
        if let Err(s) = self.enter(Call::SetContinuousStates, f) {
            return s;
        }
        let expected = self.state_count;
        if let Err(s) = self.check_count(f, "states", states.len(), expected) {
            return s;
        }
        if let Some(i) = states.iter().position(|x| !x.is_finite()) {
            return self.state_not_finite(f, i, states[i]);
        }
        self.model.set_continuous_states(states);
        Status::Ok
    }

    #[cold]
    #[inline(never)]
    fn state_not_finite(&mut self, function: &str, i: usize, value: f64) -> Status {
        let name = self.state_name(i);
        self.fail(&format!(
            "{function}: state {} (\"{name}\") = {value} is not finite",
            i + 1
        ))
    }

    /// The name of continuous state `i` (0-based), for messages.
    fn state_name(&self, i: usize) -> &'static str {
        let description = self.description;
        description
            .continuous_states()
            .nth(i)
            .map_or("?", |(state, _)| {
                description.variables[state as usize].name.as_str()
            })
    }

    /// Shared shape of the four getters of state-sized or indicator-sized arrays.
    fn get_array(
        &mut self,
        function: &str,
        call: Call,
        what: &str,
        expected: usize,
        out: &mut [f64],
        read: impl FnOnce(&M, &mut [f64]),
    ) -> Status {
        if let Err(s) = self.enter(call, function) {
            return s;
        }
        if let Err(s) = self.check_count(function, what, out.len(), expected) {
            return s;
        }
        if self.state == FmiState::InitializationMode && self.initial_values_stale {
            // As for the calculated variables: bring the initial values up to date first.
            match self.model.calculate_initial_values(self.start_time) {
                Ok(()) => self.initial_values_stale = false,
                Err(message) => {
                    return self.fail(&format!(
                        "{function}: cannot be calculated from the parameters and inputs set so far: {message}"
                    ));
                }
            }
        }
        read(&self.model, out);
        Status::Ok
    }

    pub fn get_continuous_states(&mut self, out: &mut [f64]) -> Status {
        let n = self.state_count;
        self.get_array(
            self.names.get_continuous_states,
            Call::GetContinuousStates,
            "states",
            n,
            out,
            M::continuous_states,
        )
    }

    pub fn get_derivatives(&mut self, out: &mut [f64]) -> Status {
        let n = self.state_count;
        self.get_array(
            self.names.get_derivatives,
            Call::GetContinuousStates,
            "derivatives",
            n,
            out,
            M::derivatives,
        )
    }

    pub fn get_event_indicators(&mut self, out: &mut [f64]) -> Status {
        let n = self.description.event_indicators;
        self.get_array(
            self.names.get_event_indicators,
            Call::GetContinuousStates,
            "event indicators",
            n,
            out,
            M::event_indicators,
        )
    }

    pub fn get_nominals_of_continuous_states(&mut self, out: &mut [f64]) -> Status {
        let n = self.state_count;
        self.get_array(
            self.names.get_nominals_of_continuous_states,
            Call::GetNominalsOfContinuousStates,
            "nominals",
            n,
            out,
            M::nominals,
        )
    }
}

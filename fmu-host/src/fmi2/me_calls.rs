//! The Model Exchange calls of an instance (FMI 2.0 section 3.2): time, continuous states,
//! derivatives, event indicators, nominals and the mode changes of the event iteration.

use fmi_sys::fmi2::*;

use crate::fmi2::instance::Instance;
use crate::status::Status;

/// What fmi2NewDiscreteStates reports.
#[derive(Clone, Copy, Debug, Default)]
pub struct EventInfo {
    pub new_discrete_states_needed: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_of_states_changed: bool,
    /// The next time event, if the FMU defines one.
    pub next_event_time: Option<f64>,
}

/// An event info for fmi2NewDiscreteStates to fill in (all flags false).
pub fn cleared_event_info() -> fmi2EventInfo {
    fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: 0,
        nominalsOfContinuousStatesChanged: 0,
        valuesOfContinuousStatesChanged: 0,
        nextEventTimeDefined: 0,
        nextEventTime: 0.0,
    }
}

impl Instance {
    status_calls! {
        set_time(t: f64) => fmi2SetTime(t);
        set_continuous_states(x: &[f64]) => fmi2SetContinuousStates(x.as_ptr(), x.len());
        get_continuous_states(x: &mut [f64]) => fmi2GetContinuousStates(x.as_mut_ptr(), x.len());
        get_derivatives(dx: &mut [f64]) => fmi2GetDerivatives(dx.as_mut_ptr(), dx.len());
        get_event_indicators(z: &mut [f64]) => fmi2GetEventIndicators(z.as_mut_ptr(), z.len());
        get_nominals(x: &mut [f64])
            => fmi2GetNominalsOfContinuousStates(x.as_mut_ptr(), x.len());
        enter_event_mode() => fmi2EnterEventMode();
        enter_continuous_time_mode() => fmi2EnterContinuousTimeMode();
    }

    pub fn new_discrete_states(&self) -> (Status, EventInfo) {
        let mut ei = cleared_event_info();
        // SAFETY: an event info struct the FMU fills in.
        let s = unsafe { self.table().fmi2NewDiscreteStates(self.c, &mut ei) };
        let info = EventInfo {
            new_discrete_states_needed: ei.newDiscreteStatesNeeded != 0,
            terminate_simulation: ei.terminateSimulation != 0,
            nominals_changed: ei.nominalsOfContinuousStatesChanged != 0,
            values_of_states_changed: ei.valuesOfContinuousStatesChanged != 0,
            next_event_time: (ei.nextEventTimeDefined != 0).then_some(ei.nextEventTime),
        };
        (s, info)
    }

    /// fmi2CompletedIntegratorStep with noSetFMUStatePriorToCurrentPoint = true; returns the
    /// status and (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&self) -> (Status, bool, bool) {
        let (mut enter, mut terminate) = (0, 0);
        // SAFETY: two fmi2Boolean the FMU writes.
        let s = unsafe {
            self.table()
                .fmi2CompletedIntegratorStep(self.c, 1, &mut enter, &mut terminate)
        };
        (s, enter != 0, terminate != 0)
    }
}

//! The Model Exchange calls of an instance (FMI 2.0 section 3.2): time, continuous states,
//! derivatives, event indicators, nominals and the mode changes of the event iteration.

use fmi_sys::fmi2::*;

use crate::fmi2::instance::Instance;
use crate::fmi2::status::Status;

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

impl Instance {
    #[inline]
    pub fn set_time(&self, t: f64) -> Status {
        // SAFETY: FMI calls take any component pointer; the FMU checks it.
        unsafe { self.table().fmi2SetTime(self.c, t) }
    }

    #[inline]
    pub fn set_continuous_states(&self, x: &[f64]) -> Status {
        // SAFETY: a slice of x.len() values.
        unsafe {
            self.table()
                .fmi2SetContinuousStates(self.c, x.as_ptr(), x.len())
        }
    }

    pub fn get_continuous_states(&self, x: &mut [f64]) -> Status {
        // SAFETY: a slice of x.len() values.
        unsafe {
            self.table()
                .fmi2GetContinuousStates(self.c, x.as_mut_ptr(), x.len())
        }
    }

    #[inline]
    pub fn get_derivatives(&self, dx: &mut [f64]) -> Status {
        // SAFETY: a slice of dx.len() values.
        unsafe {
            self.table()
                .fmi2GetDerivatives(self.c, dx.as_mut_ptr(), dx.len())
        }
    }

    #[inline]
    pub fn get_event_indicators(&self, z: &mut [f64]) -> Status {
        // SAFETY: a slice of z.len() values.
        unsafe {
            self.table()
                .fmi2GetEventIndicators(self.c, z.as_mut_ptr(), z.len())
        }
    }

    pub fn get_nominals(&self, x: &mut [f64]) -> Status {
        // SAFETY: a slice of x.len() values.
        unsafe {
            self.table()
                .fmi2GetNominalsOfContinuousStates(self.c, x.as_mut_ptr(), x.len())
        }
    }

    pub fn enter_event_mode(&self) -> Status {
        // SAFETY: as above.
        unsafe { self.table().fmi2EnterEventMode(self.c) }
    }

    pub fn enter_continuous_time_mode(&self) -> Status {
        // SAFETY: as above.
        unsafe { self.table().fmi2EnterContinuousTimeMode(self.c) }
    }

    pub fn new_discrete_states(&self) -> (Status, EventInfo) {
        let mut ei = fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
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

//! The Model Exchange calls of an FMI 3.0 instance (FMI 3.0 section 3.2): mode changes, time,
//! continuous states, their derivatives and nominals, event indicators, the discrete-state
//! update and the counts of states and indicators.

use crate::fmi3::instance::Instance;
use crate::status::Status;

/// What fmi3UpdateDiscreteStates reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateInfo {
    pub discrete_states_need_update: bool,
    pub terminate_simulation: bool,
    pub nominals_changed: bool,
    pub values_of_states_changed: bool,
    /// The next time event, if the FMU defines one.
    pub next_event_time: Option<f64>,
}

impl Instance {
    status_calls! {
        enter_event_mode() => fmi3EnterEventMode();
        enter_continuous_time_mode() => fmi3EnterContinuousTimeMode();
        set_time(t: f64) => fmi3SetTime(t);
        set_continuous_states(x: &[f64]) => fmi3SetContinuousStates(x.as_ptr(), x.len());
        get_continuous_states(x: &mut [f64]) => fmi3GetContinuousStates(x.as_mut_ptr(), x.len());
        get_derivatives(dx: &mut [f64])
            => fmi3GetContinuousStateDerivatives(dx.as_mut_ptr(), dx.len());
        get_event_indicators(z: &mut [f64]) => fmi3GetEventIndicators(z.as_mut_ptr(), z.len());
        get_nominals(x: &mut [f64])
            => fmi3GetNominalsOfContinuousStates(x.as_mut_ptr(), x.len());
    }

    pub fn update_discrete_states(&self) -> (Status, UpdateInfo) {
        let (mut update, mut terminate, mut nominals, mut values, mut defined) =
            (false, false, false, false, false);
        let mut next = 0.0;
        // SAFETY: six output arguments the FMU writes.
        let s = unsafe {
            self.table().fmi3UpdateDiscreteStates(
                self.c,
                &mut update,
                &mut terminate,
                &mut nominals,
                &mut values,
                &mut defined,
                &mut next,
            )
        };
        let info = UpdateInfo {
            discrete_states_need_update: update,
            terminate_simulation: terminate,
            nominals_changed: nominals,
            values_of_states_changed: values,
            next_event_time: defined.then_some(next),
        };
        (s, info)
    }

    /// fmi3CompletedIntegratorStep with noSetFMUStatePriorToCurrentPoint = true; returns the
    /// status and (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&self) -> (Status, bool, bool) {
        let (mut enter, mut terminate) = (false, false);
        // SAFETY: two fmi3Boolean the FMU writes.
        let s = unsafe {
            self.table()
                .fmi3CompletedIntegratorStep(self.c, true, &mut enter, &mut terminate)
        };
        (s, enter, terminate)
    }

    /// fmi3GetNumberOfContinuousStates.
    pub fn number_of_continuous_states(&self) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: one count the FMU writes.
        let s = unsafe { self.table().fmi3GetNumberOfContinuousStates(self.c, &mut n) };
        (s, n)
    }

    /// fmi3GetNumberOfEventIndicators.
    pub fn number_of_event_indicators(&self) -> (Status, usize) {
        let mut n = usize::MAX;
        // SAFETY: one count the FMU writes.
        let s = unsafe { self.table().fmi3GetNumberOfEventIndicators(self.c, &mut n) };
        (s, n)
    }
}

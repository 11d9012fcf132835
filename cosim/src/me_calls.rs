//! The Model Exchange calls of an instance (FMI 2.0 section 3.2): time, continuous states,
//! derivatives, event indicators, nominals and the mode changes of the event iteration.

use fmi::fmi2::binding;

use crate::fmu::Instance;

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
    pub fn set_time(&mut self, t: f64) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2SetTime(self.c, t) };
        self.check(s, || format!("fmi2SetTime({t})"))
    }

    #[inline]
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        if x.is_empty() {
            return Ok(());
        }
        // SAFETY: a slice of x.len() values.
        let s = unsafe {
            self.lib
                .fmi2SetContinuousStates(self.c, x.as_ptr(), x.len())
        };
        self.check(s, || "fmi2SetContinuousStates".into())
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), String> {
        if x.is_empty() {
            return Ok(());
        }
        // SAFETY: a slice of x.len() values.
        let s = unsafe {
            self.lib
                .fmi2GetContinuousStates(self.c, x.as_mut_ptr(), x.len())
        };
        self.check(s, || "fmi2GetContinuousStates".into())
    }

    #[inline]
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        if dx.is_empty() {
            return Ok(());
        }
        // SAFETY: a slice of dx.len() values.
        let s = unsafe {
            self.lib
                .fmi2GetDerivatives(self.c, dx.as_mut_ptr(), dx.len())
        };
        self.check(s, || "fmi2GetDerivatives".into())
    }

    #[inline]
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), String> {
        if z.is_empty() {
            return Ok(());
        }
        // SAFETY: a slice of z.len() values.
        let s = unsafe {
            self.lib
                .fmi2GetEventIndicators(self.c, z.as_mut_ptr(), z.len())
        };
        self.check(s, || "fmi2GetEventIndicators".into())
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), String> {
        if x.is_empty() {
            return Ok(());
        }
        // SAFETY: a slice of x.len() values.
        let s = unsafe {
            self.lib
                .fmi2GetNominalsOfContinuousStates(self.c, x.as_mut_ptr(), x.len())
        };
        self.check(s, || "fmi2GetNominalsOfContinuousStates".into())
    }

    pub fn enter_event_mode(&mut self) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2EnterEventMode(self.c) };
        self.check(s, || "fmi2EnterEventMode".into())
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), String> {
        // SAFETY: a live component.
        let s = unsafe { self.lib.fmi2EnterContinuousTimeMode(self.c) };
        self.check(s, || "fmi2EnterContinuousTimeMode".into())
    }

    pub fn new_discrete_states(&mut self) -> Result<EventInfo, String> {
        let mut ei = binding::fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        // SAFETY: a live component and an event info struct it fills in.
        let s = unsafe { self.lib.fmi2NewDiscreteStates(self.c, &mut ei) };
        self.check(s, || "fmi2NewDiscreteStates".into())?;
        Ok(EventInfo {
            new_discrete_states_needed: ei.newDiscreteStatesNeeded != 0,
            terminate_simulation: ei.terminateSimulation != 0,
            nominals_changed: ei.nominalsOfContinuousStatesChanged != 0,
            values_of_states_changed: ei.valuesOfContinuousStatesChanged != 0,
            next_event_time: (ei.nextEventTimeDefined != 0).then_some(ei.nextEventTime),
        })
    }

    /// fmi2CompletedIntegratorStep (the importer never restores a state before this point);
    /// returns (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), String> {
        let (mut enter, mut terminate) = (0, 0);
        // SAFETY: a live component and two fmi2Boolean it writes.
        let s = unsafe {
            self.lib
                .fmi2CompletedIntegratorStep(self.c, 1, &mut enter, &mut terminate)
        };
        self.check(s, || "fmi2CompletedIntegratorStep".into())?;
        Ok((enter != 0, terminate != 0))
    }
}

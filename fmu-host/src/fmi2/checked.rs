//! An instance for a master: every call returns `Err` with a sentence (the role, the call, its
//! status and what the FMU logged about it) unless the status is fmi2OK or fmi2Warning, and the
//! instance is terminated before it is freed.

use std::sync::Arc;

use crate::fmi2::instance::{Instance, InstanceOptions};
use crate::fmi2::library::{Interface, Library};
use crate::fmi2::me_calls::EventInfo;
use crate::fmi2::status::{FATAL, Status, status_name, succeeded};

/// The status word of a failure sentence after fmi2Fatal (only fmi2FreeInstance is allowed
/// then).
const FATAL_WORD: &str = "returned Fatal";

/// Whether a failure sentence reports fmi2Fatal.
pub fn is_fatal(message: &str) -> bool {
    message.contains(FATAL_WORD)
}

/// An instance whose calls are checked.
pub struct CheckedInstance {
    pub raw: Instance,
    /// The role in the loop, used in messages ("controller", "plant").
    pub role: String,
}

impl CheckedInstance {
    /// A new instance named `name` of `interface`.
    pub fn instantiate(
        lib: Arc<Library>,
        role: &str,
        name: &str,
        interface: Interface,
    ) -> Result<Self, String> {
        let raw = Instance::instantiate(
            lib,
            InstanceOptions {
                name,
                fmu_type: interface.fmu_type(),
                ..Default::default()
            },
        )
        .map_err(|msgs| {
            let said: Vec<String> = msgs.into_iter().map(|m| m.message).collect();
            sentence(role, "fmi2Instantiate returned NULL", &said)
        })?;
        Ok(Self {
            raw,
            role: role.to_owned(),
        })
    }

    /// Forgets what the FMU logged so far.
    pub fn clear_messages(&self) {
        self.raw.log.clear();
    }

    /// `Ok` for fmi2OK and fmi2Warning; the sentence is made (out of line) only on failure.
    #[inline(always)]
    fn check(&self, status: Status, what: impl FnOnce() -> String) -> Result<(), String> {
        if succeeded(status) {
            Ok(())
        } else {
            Err(self.failure(status, what))
        }
    }

    #[cold]
    #[inline(never)]
    fn failure(&self, status: Status, what: impl FnOnce() -> String) -> String {
        let word = if status == FATAL {
            FATAL_WORD.to_owned()
        } else {
            format!("returned {}", status_name(status))
        };
        sentence(
            &self.role,
            &format!("{} {word}", what()),
            &self.raw.log.problems(),
        )
    }

    pub fn setup_experiment(
        &mut self,
        t0: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> Result<(), String> {
        let s = self.raw.setup_experiment(t0, stop, tolerance);
        self.check(s, || "fmi2SetupExperiment".into())
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), String> {
        let s = self.raw.enter_initialization_mode();
        self.check(s, || "fmi2EnterInitializationMode".into())
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), String> {
        let s = self.raw.exit_initialization_mode();
        self.check(s, || "fmi2ExitInitializationMode".into())
    }

    pub fn reset(&mut self) -> Result<(), String> {
        let s = self.raw.reset();
        self.check(s, || "fmi2Reset".into())
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), String> {
        let s = self.raw.set_real(vrs, vals);
        self.check(s, || format!("fmi2SetReal(vr {vrs:?} = {vals:?})"))
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], vals: &mut [f64]) -> Result<(), String> {
        let s = self.raw.get_real(vrs, vals);
        self.check(s, || format!("fmi2GetReal(vr {vrs:?})"))
    }

    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], vals: &[i32]) -> Result<(), String> {
        let s = self.raw.set_integer(vrs, vals);
        self.check(s, || format!("fmi2SetInteger(vr {vrs:?} = {vals:?})"))
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], vals: &mut [i32]) -> Result<(), String> {
        let s = self.raw.get_integer(vrs, vals);
        self.check(s, || format!("fmi2GetInteger(vr {vrs:?})"))
    }

    /// fmi2SetBoolean; values are fmi2Boolean (0 or 1).
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], vals: &[i32]) -> Result<(), String> {
        let s = self.raw.set_boolean(vrs, vals);
        self.check(s, || format!("fmi2SetBoolean(vr {vrs:?} = {vals:?})"))
    }

    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], vals: &mut [i32]) -> Result<(), String> {
        let s = self.raw.get_boolean(vrs, vals);
        self.check(s, || format!("fmi2GetBoolean(vr {vrs:?})"))
    }

    pub fn set_string(&mut self, vr: u32, val: &str) -> Result<(), String> {
        let s = self.raw.set_string(vr, val);
        self.check(s, || format!("fmi2SetString(vr {vr} = {val:?})"))
    }

    #[inline]
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &[f64],
    ) -> Result<(), String> {
        let s = self.raw.set_input_derivatives(vrs, orders, vals);
        self.check(s, || {
            format!("fmi2SetRealInputDerivatives(vr {vrs:?} = {vals:?})")
        })
    }

    #[inline]
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &mut [f64],
    ) -> Result<(), String> {
        let s = self.raw.get_output_derivatives(vrs, orders, vals);
        self.check(s, || format!("fmi2GetRealOutputDerivatives(vr {vrs:?})"))
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        let s = self.raw.do_step(t, h);
        self.check(s, || format!("fmi2DoStep(t = {t}, h = {h})"))
    }

    #[inline]
    pub fn set_time(&mut self, t: f64) -> Result<(), String> {
        let s = self.raw.set_time(t);
        self.check(s, || format!("fmi2SetTime({t})"))
    }

    /// The calls on the continuous states, derivatives and event indicators are not made for
    /// an empty vector (a model without states or indicators).
    #[inline]
    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), String> {
        if x.is_empty() {
            return Ok(());
        }
        let s = self.raw.set_continuous_states(x);
        self.check(s, || "fmi2SetContinuousStates".into())
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), String> {
        if x.is_empty() {
            return Ok(());
        }
        let s = self.raw.get_continuous_states(x);
        self.check(s, || "fmi2GetContinuousStates".into())
    }

    #[inline]
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), String> {
        if dx.is_empty() {
            return Ok(());
        }
        let s = self.raw.get_derivatives(dx);
        self.check(s, || "fmi2GetDerivatives".into())
    }

    #[inline]
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), String> {
        if z.is_empty() {
            return Ok(());
        }
        let s = self.raw.get_event_indicators(z);
        self.check(s, || "fmi2GetEventIndicators".into())
    }

    pub fn get_nominals(&mut self, x: &mut [f64]) -> Result<(), String> {
        if x.is_empty() {
            return Ok(());
        }
        let s = self.raw.get_nominals(x);
        self.check(s, || "fmi2GetNominalsOfContinuousStates".into())
    }

    pub fn enter_event_mode(&mut self) -> Result<(), String> {
        let s = self.raw.enter_event_mode();
        self.check(s, || "fmi2EnterEventMode".into())
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), String> {
        let s = self.raw.enter_continuous_time_mode();
        self.check(s, || "fmi2EnterContinuousTimeMode".into())
    }

    pub fn new_discrete_states(&mut self) -> Result<EventInfo, String> {
        let (s, info) = self.raw.new_discrete_states();
        self.check(s, || "fmi2NewDiscreteStates".into())?;
        Ok(info)
    }

    /// fmi2CompletedIntegratorStep (the importer never restores a state before this point);
    /// returns (enterEventMode, terminateSimulation).
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), String> {
        let (s, enter, terminate) = self.raw.completed_integrator_step();
        self.check(s, || "fmi2CompletedIntegratorStep".into())?;
        Ok((enter, terminate))
    }
}

/// An error sentence: what failed, and what the FMU logged about it.
fn sentence(role: &str, what: &str, said: &[String]) -> String {
    if said.is_empty() {
        format!("{role}: {what}")
    } else {
        format!("{role}: {what}: {}", said.join(" | "))
    }
}

impl Drop for CheckedInstance {
    fn drop(&mut self) {
        // fmi2Terminate may refuse (e.g. not initialized, or after an error): that is fine,
        // fmi2FreeInstance (when `raw` drops) is allowed in every state.
        self.raw.terminate();
    }
}

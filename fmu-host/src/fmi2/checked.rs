//! An instance for a master: every call returns `Err` with a sentence (the role, the call, its
//! status and what the FMU logged about it) unless the status is fmi2OK or fmi2Warning, and the
//! instance is terminated before it is freed.

use std::sync::Arc;

use crate::fmi2::instance::{Instance, InstanceOptions};
use crate::fmi2::library::Library;
use crate::fmi2::me_calls::EventInfo;
use crate::library::Interface;
use crate::status::{FATAL, Status, status_name, succeeded};

/// The status word of a failure sentence after fmi2Fatal (only fmi2FreeInstance is allowed
/// then).
const FATAL_WORD: &str = "returned Fatal";

/// Whether a failure sentence reports fmi2Fatal.
pub fn is_fatal(message: &str) -> bool {
    message.contains(FATAL_WORD)
}

/// Checked forms of unchecked calls that return a status alone: `name(args) => what`, where
/// `what` (evaluated on failure only) names the call in the error sentence; `if nonempty`
/// skips the call (and succeeds) when its one slice is empty.
macro_rules! checked_calls {
    ($($name:ident($($arg:ident: $ty:ty),*) => $what:expr;)*) => {$(
        #[inline]
        pub fn $name(&mut self, $($arg: $ty),*) -> Result<(), String> {
            let s = self.raw.$name($($arg),*);
            self.check(s, || $what)
        }
    )*};
    ($(if nonempty $name:ident($x:ident: $ty:ty) => $what:expr;)*) => {$(
        #[inline]
        pub fn $name(&mut self, $x: $ty) -> Result<(), String> {
            if $x.is_empty() {
                return Ok(());
            }
            let s = self.raw.$name($x);
            self.check(s, || $what)
        }
    )*};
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
                interface: interface.fmu_type(),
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

    checked_calls! {
        setup_experiment(t0: f64, stop: Option<f64>, tolerance: Option<f64>)
            => "fmi2SetupExperiment".into();
        enter_initialization_mode() => "fmi2EnterInitializationMode".into();
        exit_initialization_mode() => "fmi2ExitInitializationMode".into();
        reset() => "fmi2Reset".into();
        set_real(vrs: &[u32], vals: &[f64]) => format!("fmi2SetReal(vr {vrs:?} = {vals:?})");
        get_real(vrs: &[u32], vals: &mut [f64]) => format!("fmi2GetReal(vr {vrs:?})");
        set_integer(vrs: &[u32], vals: &[i32]) => format!("fmi2SetInteger(vr {vrs:?} = {vals:?})");
        get_integer(vrs: &[u32], vals: &mut [i32]) => format!("fmi2GetInteger(vr {vrs:?})");
        set_boolean(vrs: &[u32], vals: &[i32]) => format!("fmi2SetBoolean(vr {vrs:?} = {vals:?})");
        get_boolean(vrs: &[u32], vals: &mut [i32]) => format!("fmi2GetBoolean(vr {vrs:?})");
        set_string(vr: u32, val: &str) => format!("fmi2SetString(vr {vr} = {val:?})");
        set_input_derivatives(vrs: &[u32], orders: &[i32], vals: &[f64])
            => format!("fmi2SetRealInputDerivatives(vr {vrs:?} = {vals:?})");
        get_output_derivatives(vrs: &[u32], orders: &[i32], vals: &mut [f64])
            => format!("fmi2GetRealOutputDerivatives(vr {vrs:?})");
        do_step(t: f64, h: f64) => format!("fmi2DoStep(t = {t}, h = {h})");
        set_time(t: f64) => format!("fmi2SetTime({t})");
        enter_event_mode() => "fmi2EnterEventMode".into();
        enter_continuous_time_mode() => "fmi2EnterContinuousTimeMode".into();
    }

    // The calls on the continuous states, derivatives, nominals and event indicators are not
    // made for an empty vector (a model without states or indicators).
    checked_calls! {
        if nonempty set_continuous_states(x: &[f64]) => "fmi2SetContinuousStates".into();
        if nonempty get_continuous_states(x: &mut [f64]) => "fmi2GetContinuousStates".into();
        if nonempty get_derivatives(x: &mut [f64]) => "fmi2GetDerivatives".into();
        if nonempty get_event_indicators(x: &mut [f64]) => "fmi2GetEventIndicators".into();
        if nonempty get_nominals(x: &mut [f64]) => "fmi2GetNominalsOfContinuousStates".into();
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

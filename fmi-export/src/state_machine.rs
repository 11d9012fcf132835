//! The FMI 2.0 Co-Simulation state machine as one declarative table: for each entry
//! point, the mask of states it may be called in (semantics section 9). The Model Exchange
//! table beside it is in [`crate::state_machine_me`].

/// The states of a Co-Simulation slave or a Model Exchange instance, as bits so that a set
/// of states is a mask.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u16)]
pub enum FmiState {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8,
    /// Model Exchange only.
    EventMode = 1 << 9,
    /// Model Exchange only.
    ContinuousTimeMode = 1 << 10,
}

impl FmiState {
    pub fn name(self) -> &'static str {
        match self {
            FmiState::Instantiated => "instantiated",
            FmiState::InitializationMode => "initialization mode",
            FmiState::StepComplete => "step complete",
            FmiState::StepInProgress => "step in progress",
            FmiState::StepFailed => "step failed",
            FmiState::StepCanceled => "step canceled",
            FmiState::Terminated => "terminated",
            FmiState::Error => "error",
            FmiState::Fatal => "fatal",
            FmiState::EventMode => "event mode",
            FmiState::ContinuousTimeMode => "continuous-time mode",
        }
    }

    pub fn code(self) -> u16 {
        self as u16
    }

    /// Inverse of [`FmiState::code`] (for serialized states).
    pub fn from_code(code: u16) -> Option<FmiState> {
        ALL_STATES.iter().copied().find(|s| s.code() == code)
    }
}

pub(crate) const ALL_STATES: [FmiState; 11] = [
    FmiState::Instantiated,
    FmiState::InitializationMode,
    FmiState::StepComplete,
    FmiState::StepInProgress,
    FmiState::StepFailed,
    FmiState::StepCanceled,
    FmiState::Terminated,
    FmiState::Error,
    FmiState::Fatal,
    FmiState::EventMode,
    FmiState::ContinuousTimeMode,
];

use FmiState::*;

pub(crate) const fn mask(states: &[FmiState]) -> u16 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i] as u16;
        i += 1;
    }
    m
}

/// Every state but fatal.
const ALIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);
/// Every live state but a step in progress.
const NOT_STEPPING: u16 = ALIVE & !(StepInProgress as u16);
/// Where the standard lets a master read values (fmi2GetReal etc.,
/// fmi2GetDirectionalDerivative): from initialization mode on, but not while stepping.
const READABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
]);

/// The entry points whose calls are checked against the state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Call {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetVariable,
    SetVariable,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetDirectionalDerivative,
    FmuState,
    // Model Exchange only (table in `state_machine_me`).
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

impl Call {
    /// The states in which the call is allowed in Co-Simulation: the whole table.
    pub const fn allowed(self) -> u16 {
        match self {
            Call::SetDebugLogging => ALIVE,
            Call::SetupExperiment | Call::EnterInitializationMode => mask(&[Instantiated]),
            Call::ExitInitializationMode => mask(&[InitializationMode]),
            Call::Terminate => mask(&[StepComplete, StepFailed]),
            Call::Reset | Call::FmuState => NOT_STEPPING,
            Call::GetVariable => READABLE,
            Call::SetVariable => mask(&[Instantiated, InitializationMode, StepComplete]),
            Call::SetRealInputDerivatives => {
                mask(&[Instantiated, InitializationMode, StepComplete])
            }
            Call::GetRealOutputDerivatives => {
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error])
            }
            Call::DoStep => mask(&[StepComplete]),
            // fmi2DoStep is synchronous: a step is never in progress when the master can call.
            Call::CancelStep => mask(&[StepInProgress]),
            Call::GetDirectionalDerivative => READABLE,
            Call::GetStatus => mask(&[
                StepComplete,
                StepInProgress,
                StepFailed,
                StepCanceled,
                Terminated,
            ]),
            Call::EnterEventMode
            | Call::NewDiscreteStates
            | Call::EnterContinuousTimeMode
            | Call::CompletedIntegratorStep
            | Call::SetTime
            | Call::SetContinuousStates
            | Call::GetContinuousStates
            | Call::GetNominalsOfContinuousStates => 0,
        }
    }

    pub fn is_allowed_in(self, state: FmiState) -> bool {
        self.allowed() & state.code() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spec_table_rows() {
        assert!(Call::DoStep.is_allowed_in(StepComplete));
        assert!(!Call::DoStep.is_allowed_in(InitializationMode));
        assert!(!Call::DoStep.is_allowed_in(Error));
        assert!(Call::GetVariable.is_allowed_in(Error));
        assert!(!Call::GetVariable.is_allowed_in(Instantiated));
        assert!(!Call::SetVariable.is_allowed_in(Error));
        assert!(!Call::SetVariable.is_allowed_in(Terminated));
        assert!(Call::Reset.is_allowed_in(Error));
        assert!(!Call::Reset.is_allowed_in(Fatal));
        assert!(Call::FmuState.is_allowed_in(Instantiated));
        assert!(!Call::CancelStep.is_allowed_in(StepComplete));
        assert!(!Call::SetDebugLogging.is_allowed_in(Fatal));
        assert!(!Call::GetStatus.is_allowed_in(Instantiated));
        assert!(!Call::GetStatus.is_allowed_in(InitializationMode));
        assert!(Call::GetStatus.is_allowed_in(StepFailed));
        assert!(!Call::GetDirectionalDerivative.is_allowed_in(Instantiated));
        for s in ALL_STATES {
            assert_eq!(FmiState::from_code(s.code()), Some(s));
        }
    }
}

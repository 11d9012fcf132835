//! The FMI 2.0 state machines of Co-Simulation (semantics section 9) and Model Exchange
//! (section 10; FMI 2.0.4, section 3.2.3) as one declarative table: for each entry point,
//! the masks of states it may be called in, one per interface ([`Call::allowed`]). The
//! Model Exchange states' masks and the interface are in [`crate::state_machine_me`].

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
    /// Model Exchange, and Co-Simulation with event mode (FMI 3.0's eventModeUsed).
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

use crate::state_machine_me::{ALIVE as ME_ALIVE, READABLE as ME_READABLE};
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

/// Every state but fatal (event mode: FMI 3.0 Co-Simulation with eventModeUsed only).
const ALIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    StepComplete,
    StepInProgress,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    EventMode,
]);
/// Every live state but a step in progress.
const NOT_STEPPING: u16 = ALIVE & !(StepInProgress as u16);
/// Where the standard lets a master read values (fmi2GetReal etc.,
/// fmi2GetDirectionalDerivative): from initialization mode on, but not while stepping.
const READABLE: u16 = mask(&[
    InitializationMode,
    StepComplete,
    EventMode,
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
    // FMI 3.0 only.
    EnterStepMode,
    GetClock,
}

impl Call {
    /// The states in which the call is allowed, as masks (Co-Simulation, Model Exchange):
    /// the whole table of both interfaces. The Co-Simulation-only calls (fmi2DoStep, the
    /// input and output derivatives, the status functions) are allowed nowhere in Model
    /// Exchange, the Model Exchange calls nowhere in Co-Simulation but the event mode's
    /// (FMI 3.0 Co-Simulation with eventModeUsed: fmi3EnterEventMode after a step,
    /// fmi3UpdateDiscreteStates and fmi3GetClock in event mode, fmi3EnterStepMode back;
    /// an instance without eventModeUsed refuses fmi3EnterEventMode and so never gets there).
    pub const fn allowed(self) -> (u16, u16) {
        match self {
            Call::SetDebugLogging => (ALIVE, ME_ALIVE),
            Call::SetupExperiment | Call::EnterInitializationMode => {
                (mask(&[Instantiated]), mask(&[Instantiated]))
            }
            Call::ExitInitializationMode => {
                (mask(&[InitializationMode]), mask(&[InitializationMode]))
            }
            Call::Terminate => (
                mask(&[StepComplete, StepFailed, EventMode]),
                mask(&[EventMode, ContinuousTimeMode]),
            ),
            Call::Reset | Call::FmuState => (NOT_STEPPING, ME_ALIVE),
            Call::GetVariable | Call::GetDirectionalDerivative => (READABLE, ME_READABLE),
            // Which variables may be set in which state is decided per variable.
            Call::SetVariable => (
                mask(&[Instantiated, InitializationMode, StepComplete, EventMode]),
                mask(&[
                    Instantiated,
                    InitializationMode,
                    EventMode,
                    ContinuousTimeMode,
                ]),
            ),
            Call::SetRealInputDerivatives => {
                (mask(&[Instantiated, InitializationMode, StepComplete]), 0)
            }
            Call::GetRealOutputDerivatives => (
                mask(&[StepComplete, StepFailed, StepCanceled, Terminated, Error]),
                0,
            ),
            Call::DoStep => (mask(&[StepComplete]), 0),
            // fmi2DoStep is synchronous: a step is never in progress when the master can call.
            Call::CancelStep => (mask(&[StepInProgress]), 0),
            Call::GetStatus => (
                mask(&[
                    StepComplete,
                    StepInProgress,
                    StepFailed,
                    StepCanceled,
                    Terminated,
                ]),
                0,
            ),
            Call::EnterEventMode => (
                mask(&[StepComplete]),
                mask(&[EventMode, ContinuousTimeMode]),
            ),
            Call::SetTime => (0, mask(&[EventMode, ContinuousTimeMode])),
            Call::NewDiscreteStates | Call::GetClock => (mask(&[EventMode]), mask(&[EventMode])),
            Call::EnterContinuousTimeMode => (0, mask(&[EventMode])),
            Call::EnterStepMode => (mask(&[EventMode]), 0),
            Call::CompletedIntegratorStep | Call::SetContinuousStates => {
                (0, mask(&[ContinuousTimeMode]))
            }
            Call::GetContinuousStates => (0, ME_READABLE),
            Call::GetNominalsOfContinuousStates => (
                0,
                mask(&[
                    Instantiated,
                    EventMode,
                    ContinuousTimeMode,
                    Terminated,
                    Error,
                ]),
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state_machine_me::Interface::{self, CoSimulation as CS, ModelExchange as ME};

    /// Rows of both tables (interface, call, state, allowed).
    #[test]
    fn table_rows() {
        let rows = [
            (CS, Call::DoStep, StepComplete, true),
            (CS, Call::DoStep, InitializationMode, false),
            (CS, Call::DoStep, Error, false),
            (CS, Call::GetVariable, Error, true),
            (CS, Call::GetVariable, Instantiated, false),
            (CS, Call::SetVariable, Error, false),
            (CS, Call::SetVariable, Terminated, false),
            (CS, Call::Reset, Error, true),
            (CS, Call::Reset, Fatal, false),
            (CS, Call::FmuState, Instantiated, true),
            (CS, Call::CancelStep, StepComplete, false),
            (CS, Call::SetDebugLogging, Fatal, false),
            (CS, Call::GetStatus, Instantiated, false),
            (CS, Call::GetStatus, InitializationMode, false),
            (CS, Call::GetStatus, StepFailed, true),
            (CS, Call::GetDirectionalDerivative, Instantiated, false),
            (CS, Call::EnterEventMode, StepComplete, true),
            (CS, Call::EnterEventMode, InitializationMode, false),
            (CS, Call::EnterEventMode, Error, false),
            (CS, Call::NewDiscreteStates, EventMode, true),
            (CS, Call::NewDiscreteStates, StepComplete, false),
            (CS, Call::EnterStepMode, EventMode, true),
            (CS, Call::EnterStepMode, StepComplete, false),
            (CS, Call::EnterStepMode, Error, false),
            (CS, Call::GetClock, EventMode, true),
            (CS, Call::GetClock, StepComplete, false),
            (CS, Call::GetClock, Error, false),
            (CS, Call::DoStep, EventMode, false),
            (CS, Call::GetVariable, EventMode, true),
            (CS, Call::SetVariable, EventMode, true),
            (CS, Call::Terminate, EventMode, true),
            (CS, Call::EnterContinuousTimeMode, EventMode, false),
            (ME, Call::GetClock, EventMode, true),
            (ME, Call::GetClock, ContinuousTimeMode, false),
            (ME, Call::EnterStepMode, EventMode, false),
            (ME, Call::NewDiscreteStates, EventMode, true),
            (ME, Call::NewDiscreteStates, ContinuousTimeMode, false),
            (ME, Call::CompletedIntegratorStep, ContinuousTimeMode, true),
            (ME, Call::CompletedIntegratorStep, EventMode, false),
            (ME, Call::SetTime, EventMode, true),
            (ME, Call::SetTime, InitializationMode, false),
            (ME, Call::SetContinuousStates, EventMode, false),
            (ME, Call::GetContinuousStates, Error, true),
            (ME, Call::SetVariable, Error, false),
            (ME, Call::SetVariable, Terminated, false),
            (ME, Call::DoStep, EventMode, false),
            (ME, Call::GetStatus, ContinuousTimeMode, false),
            (ME, Call::Reset, Fatal, false),
            (ME, Call::GetNominalsOfContinuousStates, Instantiated, true),
            (
                ME,
                Call::GetNominalsOfContinuousStates,
                InitializationMode,
                false,
            ),
        ];
        for (interface, call, state, expected) in rows {
            let allowed = interface.allows(call, state);
            assert_eq!(allowed, expected, "{interface:?}: {call:?} in {state:?}");
        }
        for s in ALL_STATES {
            assert_eq!(FmiState::from_code(s.code()), Some(s));
        }
    }

    /// No Co-Simulation state is reachable in Model Exchange, nor continuous-time mode in
    /// Co-Simulation (its event mode is FMI 3.0's, with eventModeUsed).
    #[test]
    fn the_interfaces_share_no_stepping_state() {
        let calls = [
            Call::GetVariable,
            Call::SetVariable,
            Call::FmuState,
            Call::Terminate,
        ];
        for s in [StepComplete, StepInProgress, StepFailed, StepCanceled] {
            for c in calls {
                assert!(!Interface::ModelExchange.allows(c, s));
            }
        }
        for c in calls {
            assert!(!Interface::CoSimulation.allows(c, ContinuousTimeMode));
        }
    }
}

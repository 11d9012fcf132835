//! The FMI 2.0 Model Exchange state machine as one declarative table beside the
//! Co-Simulation one (semantics section 10; FMI 2.0.4, section 3.2.3): for each entry
//! point, the mask of states it may be called in.

use crate::state_machine::{Call, FmiState, mask};

use FmiState::*;

/// Every state of a Model Exchange instance but fatal.
const ALIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
/// The states in which values can be read: the error state for diagnosis only.
const READABLE: u16 = mask(&[
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);

/// The interface an instance serves, chosen by fmi2Instantiate's fmuType.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    /// Whether `call` is allowed in `state` by this interface's table.
    pub fn allows(self, call: Call, state: FmiState) -> bool {
        match self {
            Interface::CoSimulation => call.is_allowed_in(state),
            Interface::ModelExchange => call.is_allowed_in_model_exchange(state),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }

    /// The code of the interface in serialized states (fmi2Type's values).
    pub fn code(self) -> u32 {
        match self {
            Interface::ModelExchange => 0,
            Interface::CoSimulation => 1,
        }
    }

    /// Inverse of [`Interface::code`].
    pub fn from_code(code: u32) -> Option<Interface> {
        [Interface::ModelExchange, Interface::CoSimulation]
            .into_iter()
            .find(|i| i.code() == code)
    }
}

impl Call {
    /// The states in which the call is allowed in Model Exchange: the whole table.
    /// The Co-Simulation-only calls (fmi2DoStep, the input and output derivatives, the
    /// status functions) are allowed nowhere.
    pub const fn allowed_in_model_exchange(self) -> u16 {
        match self {
            Call::SetDebugLogging | Call::Reset | Call::FmuState => ALIVE,
            Call::SetupExperiment | Call::EnterInitializationMode => mask(&[Instantiated]),
            Call::ExitInitializationMode => mask(&[InitializationMode]),
            Call::Terminate | Call::EnterEventMode | Call::SetTime => {
                mask(&[EventMode, ContinuousTimeMode])
            }
            Call::GetVariable | Call::GetContinuousStates | Call::GetDirectionalDerivative => {
                READABLE
            }
            // Which variables may be set in which state is decided per variable.
            Call::SetVariable => mask(&[
                Instantiated,
                InitializationMode,
                EventMode,
                ContinuousTimeMode,
            ]),
            Call::NewDiscreteStates | Call::EnterContinuousTimeMode => mask(&[EventMode]),
            Call::CompletedIntegratorStep | Call::SetContinuousStates => {
                mask(&[ContinuousTimeMode])
            }
            Call::GetNominalsOfContinuousStates => mask(&[
                Instantiated,
                EventMode,
                ContinuousTimeMode,
                Terminated,
                Error,
            ]),
            Call::SetRealInputDerivatives
            | Call::GetRealOutputDerivatives
            | Call::DoStep
            | Call::CancelStep
            | Call::GetStatus => 0,
        }
    }

    pub fn is_allowed_in_model_exchange(self, state: FmiState) -> bool {
        self.allowed_in_model_exchange() & state.code() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn model_exchange_table_rows() {
        assert!(Call::NewDiscreteStates.is_allowed_in_model_exchange(EventMode));
        assert!(!Call::NewDiscreteStates.is_allowed_in_model_exchange(ContinuousTimeMode));
        assert!(Call::CompletedIntegratorStep.is_allowed_in_model_exchange(ContinuousTimeMode));
        assert!(!Call::CompletedIntegratorStep.is_allowed_in_model_exchange(EventMode));
        assert!(Call::SetTime.is_allowed_in_model_exchange(EventMode));
        assert!(!Call::SetTime.is_allowed_in_model_exchange(InitializationMode));
        assert!(!Call::SetContinuousStates.is_allowed_in_model_exchange(EventMode));
        assert!(Call::GetContinuousStates.is_allowed_in_model_exchange(Error));
        assert!(!Call::SetVariable.is_allowed_in_model_exchange(Error));
        assert!(!Call::SetVariable.is_allowed_in_model_exchange(Terminated));
        assert!(!Call::DoStep.is_allowed_in_model_exchange(EventMode));
        assert!(!Call::GetStatus.is_allowed_in_model_exchange(ContinuousTimeMode));
        assert!(!Call::Reset.is_allowed_in_model_exchange(Fatal));
        assert!(Call::GetNominalsOfContinuousStates.is_allowed_in_model_exchange(Instantiated));
        assert!(
            !Call::GetNominalsOfContinuousStates.is_allowed_in_model_exchange(InitializationMode)
        );
        // No Co-Simulation state is reachable in Model Exchange, and the other way round.
        for s in [StepComplete, StepInProgress, StepFailed, StepCanceled] {
            for c in [
                Call::GetVariable,
                Call::SetVariable,
                Call::FmuState,
                Call::Terminate,
            ] {
                assert!(!c.is_allowed_in_model_exchange(s));
            }
        }
        for s in [EventMode, ContinuousTimeMode] {
            assert!(!Call::GetVariable.is_allowed_in(s));
        }
    }
}

//! The interface an instance serves and the sets of Model Exchange states the table of
//! [`crate::state_machine`] uses (semantics section 10; FMI 2.0.4, section 3.2.3).

use crate::state_machine::{Call, FmiState, mask};

use FmiState::*;

/// Every state of a Model Exchange instance but fatal.
pub(crate) const ALIVE: u16 = mask(&[
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
]);
/// The states in which values can be read: the error state for diagnosis only.
pub(crate) const READABLE: u16 = mask(&[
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
    #[inline]
    pub fn allows(self, call: Call, state: FmiState) -> bool {
        let (co_simulation, model_exchange) = call.allowed();
        let states = match self {
            Interface::CoSimulation => co_simulation,
            Interface::ModelExchange => model_exchange,
        };
        states & state.code() != 0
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

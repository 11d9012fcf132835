//! The harnesses' shadow of the FMI 2.0 state machines: the state each instance is in, and
//! for each interface which calls the standard allows in which state. Written from the
//! standard and semantics sections 9 and 10, not from fmi-export/src/state_machine*.rs.

use fmu_host::library::Interface;

/// The state an instance is in, as far as the harness knows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shadow {
    Instantiated,
    Init,
    /// Co-Simulation.
    StepComplete,
    /// Co-Simulation: after fmi2DoStep returned fmi2Discard.
    StepFailed,
    /// Model Exchange.
    Event,
    /// Model Exchange.
    Continuous,
    Terminated,
    Error,
    /// After restoring a state whose content the harness does not know (a blob mutated
    /// with a recomputed CRC that the FMU accepted).
    Unknown,
}

impl Shadow {
    /// The state's name in the FMU's messages.
    pub fn name(self) -> &'static str {
        match self {
            Shadow::Instantiated => "instantiated",
            Shadow::Init => "initialization mode",
            Shadow::StepComplete => "step complete",
            Shadow::StepFailed => "step failed",
            Shadow::Event => "event mode",
            Shadow::Continuous => "continuous-time mode",
            Shadow::Terminated => "terminated",
            Shadow::Error => "error",
            Shadow::Unknown => "(unknown)",
        }
    }
}

/// What the standard says about a call in a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    Allowed,
    Forbidden,
    /// Depends on the arguments (which variables are set), or the state is unknown.
    DontCare,
}

/// The calls of the Model Exchange interface only.
pub const MODEL_EXCHANGE_CALLS: [&str; 10] = [
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2GetNominalsOfContinuousStates",
];

/// The calls of the Co-Simulation interface only.
pub const CO_SIMULATION_CALLS: [&str; 5] = [
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2GetRealStatus",
];

/// The FMU-state calls, allowed in every state of both interfaces (but a step in progress,
/// which never happens here).
const FMU_STATE_CALLS: [&str; 6] = [
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
];

/// May `call` be made in state `s` of an instance of `interface`?
pub fn rule(interface: Interface, call: &str, s: Shadow) -> Rule {
    if s == Shadow::Unknown {
        return Rule::DontCare;
    }
    match interface {
        Interface::CoSimulation => co_simulation(call, s),
        Interface::ModelExchange => model_exchange(call, s),
    }
}

fn yes(b: bool) -> Rule {
    if b { Rule::Allowed } else { Rule::Forbidden }
}

/// Semantics section 9 (the standard's Co-Simulation table, with the step-failed state).
fn co_simulation(call: &str, s: Shadow) -> Rule {
    use Shadow::*;
    match call {
        "fmi2SetDebugLogging" => Rule::Allowed,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => yes(s == Instantiated),
        "fmi2ExitInitializationMode" => yes(s == Init),
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => {
            yes(matches!(s, Instantiated | Init | StepComplete))
        }
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" => yes(matches!(
            s,
            Init | StepComplete | StepFailed | Terminated | Error
        )),
        "fmi2SetRealInputDerivatives" => yes(matches!(s, Instantiated | Init | StepComplete)),
        "fmi2GetRealOutputDerivatives" => match s {
            StepComplete | StepFailed | Terminated => Rule::Allowed,
            Error => Rule::DontCare,
            _ => Rule::Forbidden,
        },
        "fmi2DoStep" => yes(s == StepComplete),
        "fmi2Terminate" => yes(matches!(s, StepComplete | StepFailed)),
        // The standard's table: step complete, step failed, terminated (and a step in
        // progress or canceled, which never happen here).
        "fmi2Get*Status" | "fmi2GetRealStatus" => {
            yes(matches!(s, StepComplete | StepFailed | Terminated))
        }
        "fmi2Reset" => Rule::Allowed,
        c if FMU_STATE_CALLS.contains(&c) => Rule::Allowed,
        "fmi2CancelStep" | "fmi2GetDirectionalDerivative" => Rule::Forbidden,
        c if MODEL_EXCHANGE_CALLS.contains(&c) => Rule::Forbidden,
        _ => Rule::DontCare,
    }
}

/// FMI 2.0.4 section 3.2.3 and semantics section 10.
fn model_exchange(call: &str, s: Shadow) -> Rule {
    use Shadow::*;
    let readable = matches!(s, Init | Event | Continuous | Terminated | Error);
    match call {
        "fmi2SetDebugLogging" | "fmi2Reset" => Rule::Allowed,
        c if FMU_STATE_CALLS.contains(&c) => Rule::Allowed,
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => yes(s == Instantiated),
        "fmi2ExitInitializationMode" => yes(s == Init),
        // Which variables may be set depends on the state (decided per variable).
        "fmi2SetReal" | "fmi2SetInteger" | "fmi2SetBoolean" => match s {
            Instantiated | Init | Event | Continuous => Rule::DontCare,
            _ => Rule::Forbidden,
        },
        "fmi2GetReal"
        | "fmi2GetInteger"
        | "fmi2GetBoolean"
        | "fmi2GetDerivatives"
        | "fmi2GetEventIndicators"
        | "fmi2GetContinuousStates" => yes(readable),
        "fmi2GetNominalsOfContinuousStates" => yes(matches!(
            s,
            Instantiated | Event | Continuous | Terminated | Error
        )),
        "fmi2Terminate" | "fmi2EnterEventMode" | "fmi2SetTime" => {
            yes(matches!(s, Event | Continuous))
        }
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => yes(s == Event),
        "fmi2CompletedIntegratorStep" | "fmi2SetContinuousStates" => yes(s == Continuous),
        c if CO_SIMULATION_CALLS.contains(&c) => Rule::Forbidden,
        _ => Rule::DontCare,
    }
}

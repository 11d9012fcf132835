//! An FMI 3.0 instance and the calls of both interfaces that return a status (FMI 3.0
//! sections 2.3 and 4); the Model Exchange calls are in `me_calls`. Each call passes its
//! arguments to the C function as they are and returns the FMU's status: nothing is checked on
//! the importer's side (nValues is the length of the value slice given, whatever the value
//! references hold), so that a harness can make wrong calls on purpose (a freed instance's
//! pointer, an FMI 2.0 component, another instance's FMU state, a forged one) through `table`
//! and `c`.

use std::ptr;
use std::sync::Arc;

use fmi_sys::fmi3::*;

use crate::fmi3::library::{Fmi3, Library};
use crate::fmi3::logger::log_message;
use crate::library::Interface;
use crate::log_capture::{LogCapture, LogMsg, c_argument};
use crate::status::Status;

/// How to instantiate.
pub type InstanceOptions<'a> = crate::instance::InstanceOptions<'a, Fmi3>;

/// A saved FMU state (fmi3FMUState), as the FMU handed it out.
pub type FmuState = fmi3FMUState;

/// What fmi3DoStep reports besides its status.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepResult {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// An FMI 3.0 instance.
pub type Instance = crate::instance::Instance<Fmi3>;

impl Instance {
    /// fmi3InstantiateCoSimulation or fmi3InstantiateModelExchange; on NULL the messages the
    /// FMU logged.
    pub fn instantiate(lib: Arc<Library>, o: InstanceOptions) -> Result<Self, Vec<LogMsg>> {
        let log = Box::new(LogCapture::new(o.keep_messages));
        let name = c_argument(o.name, "name", o.name)?;
        let token = c_argument(
            o.name,
            "instantiationToken",
            o.token.unwrap_or(&lib.md.instantiation_token),
        )?;
        let resources = c_argument(o.name, "resource path", &lib.resources)?;
        let env = &*log as *const LogCapture as fmi3InstanceEnvironment;
        // SAFETY: NUL-terminated strings that outlive the call; the environment (log) lives as
        // long as the instance.
        let c = unsafe {
            match o.interface {
                Interface::CoSimulation => lib.table.fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    resources.as_ptr(),
                    false,
                    o.logging_on,
                    o.event_mode_used,
                    false,
                    ptr::null(),
                    0,
                    env,
                    Some(log_message),
                    None,
                ),
                Interface::ModelExchange => lib.table.fmi3InstantiateModelExchange(
                    name.as_ptr(),
                    token.as_ptr(),
                    resources.as_ptr(),
                    false,
                    o.logging_on,
                    env,
                    Some(log_message),
                ),
            }
        };
        Self::instantiated(lib, c, log, o.name, o.interface)
    }

    /// fmi3EnterInitializationMode.
    pub fn enter_initialization_mode(
        &self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        // SAFETY: FMI calls take any instance pointer; the FMU checks it (see module docs).
        unsafe {
            self.table().fmi3EnterInitializationMode(
                self.c,
                tolerance.is_some(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some(),
                stop.unwrap_or(0.0),
            )
        }
    }

    value_calls! { values_counted:
        get_float64, set_float64: f64 => fmi3GetFloat64, fmi3SetFloat64;
        get_int32, set_int32: i32 => fmi3GetInt32, fmi3SetInt32;
        get_uint64, set_uint64: u64 => fmi3GetUInt64, fmi3SetUInt64;
        get_boolean, set_boolean: bool => fmi3GetBoolean, fmi3SetBoolean;
    }

    status_calls! {
        enter_configuration_mode() => fmi3EnterConfigurationMode();
        exit_configuration_mode() => fmi3ExitConfigurationMode();
        exit_initialization_mode() => fmi3ExitInitializationMode();
        enter_step_mode() => fmi3EnterStepMode();
        terminate() => fmi3Terminate();
        reset() => fmi3Reset();
        get_output_derivatives(vrs: &[u32], orders: &[i32], out: &mut [f64])
            [vrs.len() == orders.len()]
            => fmi3GetOutputDerivatives(
                vrs.as_ptr(), vrs.len(), orders.as_ptr(), out.as_mut_ptr(), out.len());
        get_clock(vrs: &[u32], out: &mut [bool]) [vrs.len() == out.len()]
            => fmi3GetClock(vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
        set_fmu_state(s: FmuState) => fmi3SetFMUState(s);
        free_fmu_state(s: &mut FmuState) => fmi3FreeFMUState(s);
    }

    /// fmi3DoStep with noSetFMUStatePriorToCurrentPoint = true.
    pub fn do_step(&self, t: f64, h: f64) -> (Status, StepResult) {
        let mut r = StepResult::default();
        // SAFETY: four output arguments the FMU writes.
        let s = unsafe {
            self.table().fmi3DoStep(
                self.c,
                t,
                h,
                true,
                &mut r.event_handling_needed,
                &mut r.terminate_simulation,
                &mut r.early_return,
                &mut r.last_successful_time,
            )
        };
        (s, r)
    }

    fmu_state_calls!(
        fmi3GetFMUState,
        fmi3SerializedFMUStateSize,
        fmi3SerializeFMUState,
        fmi3DeserializeFMUState,
        fmi3Byte
    );
}

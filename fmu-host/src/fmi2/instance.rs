//! An FMI 2.0 instance and the calls of both interfaces that return a status (FMI 2.0
//! sections 2.1 and 4.2); the Model Exchange calls are in `me_calls`. Each call passes its
//! arguments to the C function as they are and returns the FMU's status: nothing is checked on
//! the importer's side, so that a harness can make wrong calls on purpose (a freed instance's
//! pointer, another instance's FMU state, a forged one) through `table` and `c`.

use std::ffi::CString;
use std::sync::Arc;

use fmi_sys::fmi2::*;

use crate::fmi2::library::{Fmi2, Library};
use crate::fmi2::logger::callbacks;
use crate::log_capture::{LogCapture, LogMsg, c_argument};
use crate::status::Status;

/// How to instantiate.
pub type InstanceOptions<'a> = crate::instance::InstanceOptions<'a, Fmi2>;

/// A saved FMU state (fmi2FMUstate), as the FMU handed it out.
pub type FmuState = fmi2FMUstate;

/// An FMI 2.0 instance.
pub type Instance = crate::instance::Instance<Fmi2>;

impl Instance {
    /// fmi2Instantiate; on NULL the messages the FMU logged.
    pub fn instantiate(lib: Arc<Library>, o: InstanceOptions) -> Result<Self, Vec<LogMsg>> {
        let log = Box::new(LogCapture::new(o.keep_messages));
        let cb = callbacks(&log);
        let name = c_argument(o.name, "name", o.name)?;
        let guid = c_argument(o.name, "GUID", o.token.unwrap_or(&lib.md.guid))?;
        let resources = c_argument(o.name, "resource URI", &lib.resources)?;
        // SAFETY: NUL-terminated strings that outlive the call; the FMU copies the callbacks
        // struct, whose environment (log) lives as long as the instance.
        let c = unsafe {
            lib.table.fmi2Instantiate(
                name.as_ptr(),
                o.interface,
                guid.as_ptr(),
                resources.as_ptr(),
                &cb,
                0,
                o.logging_on as fmi2Boolean,
            )
        };
        Self::instantiated(lib, c, log, o.name, o.interface)
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&self, t0: f64, stop: Option<f64>, tolerance: Option<f64>) -> Status {
        // SAFETY: FMI calls take any component pointer; the FMU checks it (see module docs).
        unsafe {
            self.table().fmi2SetupExperiment(
                self.c,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                t0,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }

    value_calls! { one_value_per_reference:
        get_real, set_real: f64 => fmi2GetReal, fmi2SetReal;
        get_integer, set_integer: i32 => fmi2GetInteger, fmi2SetInteger;
        get_boolean, set_boolean: fmi2Boolean => fmi2GetBoolean, fmi2SetBoolean;
    }

    status_calls! {
        enter_initialization_mode() => fmi2EnterInitializationMode();
        exit_initialization_mode() => fmi2ExitInitializationMode();
        terminate() => fmi2Terminate();
        reset() => fmi2Reset();
        set_input_derivatives(vrs: &[u32], orders: &[i32], vals: &[f64])
            [vrs.len() == vals.len() && vrs.len() == orders.len()]
            => fmi2SetRealInputDerivatives(vrs.as_ptr(), vrs.len(), orders.as_ptr(), vals.as_ptr());
        get_output_derivatives(vrs: &[u32], orders: &[i32], out: &mut [f64])
            [vrs.len() == out.len() && vrs.len() == orders.len()]
            => fmi2GetRealOutputDerivatives(
                vrs.as_ptr(), vrs.len(), orders.as_ptr(), out.as_mut_ptr());
        set_fmu_state(s: FmuState) => fmi2SetFMUstate(s);
        free_fmu_state(s: &mut FmuState) => fmi2FreeFMUstate(s);
    }

    /// fmi2DoStep with noSetFMUStatePriorToCurrentPoint = true.
    #[inline]
    pub fn do_step(&self, t: f64, h: f64) -> Status {
        // SAFETY: as the calls above.
        unsafe { self.table().fmi2DoStep(self.c, t, h, 1) }
    }

    /// fmi2SetString of one variable (a value holding a NUL is refused as fmi2Error without
    /// calling the FMU).
    pub fn set_string(&self, vr: u32, val: &str) -> Status {
        let Ok(v) = CString::new(val) else {
            return crate::status::ERROR;
        };
        let p = v.as_ptr();
        // SAFETY: one value reference and one NUL-terminated string that outlives the call.
        unsafe { self.table().fmi2SetString(self.c, &vr, 1, &p) }
    }

    fmu_state_calls!(
        fmi2GetFMUstate,
        fmi2SerializedFMUstateSize,
        fmi2SerializeFMUstate,
        fmi2DeSerializeFMUstate,
        fmi2Byte
    );
}

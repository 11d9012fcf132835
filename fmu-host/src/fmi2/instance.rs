//! An FMI 2.0 instance and the calls of both interfaces that return a status (FMI 2.0
//! sections 2.1 and 4.2); the Model Exchange calls are in `me_calls`. Each call passes its
//! arguments to the C function as they are and returns the FMU's status: nothing is checked on
//! the importer's side, so that a harness can make wrong calls on purpose (a freed instance's
//! pointer, another instance's FMU state, a forged one) through `table` and `c`.

use std::ffi::CString;
use std::ptr;
use std::sync::Arc;

use fmi_sys::fmi2::*;

use crate::fmi2::library::{Interface, Library};
use crate::fmi2::logger::callbacks;
use crate::log_capture::{LogCapture, LogMsg};
use crate::status::Status;

/// How to instantiate.
pub struct InstanceOptions<'a> {
    pub name: &'a str,
    /// The GUID passed; default the model description's.
    pub guid: Option<&'a str>,
    /// The fmi2Type passed as it is (a harness may pass one outside the enumeration).
    pub fmu_type: fmi2Type,
    pub logging_on: bool,
    /// Keep the logged messages (else they are counted only).
    pub keep_messages: bool,
}

impl Default for InstanceOptions<'_> {
    fn default() -> Self {
        Self {
            name: "instance",
            guid: None,
            fmu_type: Interface::CoSimulation.fmu_type(),
            logging_on: false,
            keep_messages: true,
        }
    }
}

/// A saved FMU state (fmi2FMUstate), as the FMU handed it out.
pub type FmuState = fmi2FMUstate;

/// An instance, freed (fmi2FreeInstance) on drop.
pub struct Instance {
    pub lib: Arc<Library>,
    pub c: fmi2Component,
    /// Where its logger callback records; the componentEnvironment, alive as long as `c`.
    pub log: Box<LogCapture>,
    pub name: String,
}

// SAFETY: FMI 2.0 requires only that calls on one instance are not concurrent; an Instance is
// not Sync, so moving it to another thread between calls is sound. Its callbacks struct and log
// have no thread affinity.
unsafe impl Send for Instance {}

impl Instance {
    /// fmi2Instantiate; on NULL the messages the FMU logged.
    pub fn instantiate(lib: Arc<Library>, o: InstanceOptions) -> Result<Self, Vec<LogMsg>> {
        let log = Box::new(LogCapture::new(o.keep_messages));
        let cb = callbacks(&log);
        let refused = |why: &str| {
            vec![LogMsg {
                instance: o.name.to_owned(),
                status: crate::status::ERROR,
                category: "importer".into(),
                message: why.to_owned(),
            }]
        };
        let name = CString::new(o.name).map_err(|_| refused("the name holds a NUL"))?;
        let guid = CString::new(o.guid.unwrap_or(&lib.md.guid))
            .map_err(|_| refused("the GUID holds a NUL"))?;
        let resources = CString::new(lib.resource_uri.as_str())
            .map_err(|_| refused("the resource URI holds a NUL"))?;
        // SAFETY: NUL-terminated strings that outlive the call; the FMU copies the callbacks
        // struct, whose environment (log) lives as long as the instance.
        let c = unsafe {
            lib.table.fmi2Instantiate(
                name.as_ptr(),
                o.fmu_type,
                guid.as_ptr(),
                resources.as_ptr(),
                &cb,
                0,
                o.logging_on as fmi2Boolean,
            )
        };
        if c.is_null() {
            return Err(log.messages());
        }
        Ok(Self {
            lib,
            c,
            log,
            name: o.name.to_owned(),
        })
    }

    /// The table of the library this instance came from.
    #[inline]
    pub fn table(&self) -> &Fmi2Binding {
        &self.lib.table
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

    status_calls! {
        enter_initialization_mode() => fmi2EnterInitializationMode();
        exit_initialization_mode() => fmi2ExitInitializationMode();
        terminate() => fmi2Terminate();
        reset() => fmi2Reset();
        set_real(vrs: &[u32], vals: &[f64]) [vrs.len() == vals.len()]
            => fmi2SetReal(vrs.as_ptr(), vrs.len(), vals.as_ptr());
        get_real(vrs: &[u32], out: &mut [f64]) [vrs.len() == out.len()]
            => fmi2GetReal(vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
        set_integer(vrs: &[u32], vals: &[i32]) [vrs.len() == vals.len()]
            => fmi2SetInteger(vrs.as_ptr(), vrs.len(), vals.as_ptr());
        get_integer(vrs: &[u32], out: &mut [i32]) [vrs.len() == out.len()]
            => fmi2GetInteger(vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
        set_boolean(vrs: &[u32], vals: &[fmi2Boolean]) [vrs.len() == vals.len()]
            => fmi2SetBoolean(vrs.as_ptr(), vrs.len(), vals.as_ptr());
        get_boolean(vrs: &[u32], out: &mut [fmi2Boolean]) [vrs.len() == out.len()]
            => fmi2GetBoolean(vrs.as_ptr(), vrs.len(), out.as_mut_ptr());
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

    /// fmi2GetFMUstate into a new state.
    pub fn get_fmu_state(&self) -> (Status, FmuState) {
        let mut s: FmuState = ptr::null_mut();
        // SAFETY: a pointer to a state variable the FMU writes.
        let st = unsafe { self.table().fmi2GetFMUstate(self.c, &mut s) };
        (st, s)
    }

    /// fmi2SerializedFMUstateSize, then fmi2SerializeFMUstate.
    pub fn serialize_fmu_state(&self, s: FmuState) -> (Status, Vec<u8>) {
        let mut size = 0usize;
        // SAFETY: as above; size is written by the FMU.
        let st = unsafe {
            self.table()
                .fmi2SerializedFMUstateSize(self.c, s, &mut size)
        };
        if st != crate::status::OK {
            return (st, Vec::new());
        }
        let mut bytes = vec![0u8; size];
        // SAFETY: a buffer of the size the FMU asked for.
        let st = unsafe {
            self.table()
                .fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size)
        };
        (st, bytes)
    }

    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> (Status, FmuState) {
        let mut s: FmuState = ptr::null_mut();
        // SAFETY: a byte slice and its length; the FMU writes the new state.
        let st = unsafe {
            self.table().fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        };
        (st, s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if !self.c.is_null() {
            // SAFETY: the component came from fmi2Instantiate of this library and is freed once.
            unsafe { self.lib.table.fmi2FreeInstance(self.c) };
            self.c = ptr::null_mut();
        }
    }
}

//! What an instance of either FMI version is and does alike: its library, the FMU's pointer
//! (fmi2Component, fmi3Instance), the capture its logger callback records into, its name and
//! the interface it was made for; made from what an instantiation function returned, and freed
//! once when dropped. Each version's calls are in `fmi2::instance` and `fmi3::instance`.

use std::ffi::c_void;
use std::sync::Arc;

use crate::library::{Interface, Library, Version};
use crate::log_capture::{LogCapture, LogMsg};

/// How to instantiate.
pub struct InstanceOptions<'a, V: Version> {
    pub name: &'a str,
    /// The GUID (FMI 2.0) or instantiationToken (FMI 3.0) passed; default the model
    /// description's.
    pub token: Option<&'a str>,
    /// The interface asked for (FMI 2.0: the fmi2Type, passed as it is: a harness may pass
    /// one outside the enumeration).
    pub interface: V::InterfaceArgument,
    pub logging_on: bool,
    /// eventModeUsed, for the instantiation that takes it (FMI 3.0 Co-Simulation).
    pub event_mode_used: bool,
    /// Keep the logged messages (else they are counted only).
    pub keep_messages: bool,
}

impl<V: Version> Default for InstanceOptions<'_, V> {
    fn default() -> Self {
        Self {
            name: "instance",
            token: None,
            interface: V::interface_argument(Interface::CoSimulation),
            logging_on: false,
            event_mode_used: false,
            keep_messages: true,
        }
    }
}

/// An instance, freed (fmi2FreeInstance, fmi3FreeInstance) on drop.
pub struct Instance<V: Version> {
    pub lib: Arc<Library<V>>,
    pub c: *mut c_void,
    /// Where its logger callback records; the FMU's environment, alive as long as `c`.
    pub log: Box<LogCapture>,
    pub name: String,
    /// The interface instantiation was asked for (FMI 2.0: the fmi2Type as it was passed).
    pub interface: V::InterfaceArgument,
}

// SAFETY: FMI requires only that calls on one instance are not concurrent; an Instance is not
// Sync, so moving it to another thread between calls is sound. Its log has no thread affinity.
unsafe impl<V: Version> Send for Instance<V> {}

impl<V: Version> Instance<V> {
    /// The instance `c` an instantiation function returned, or on NULL the messages the FMU
    /// logged into `log`.
    pub(crate) fn instantiated(
        lib: Arc<Library<V>>,
        c: *mut c_void,
        log: Box<LogCapture>,
        name: &str,
        interface: V::InterfaceArgument,
    ) -> Result<Self, Vec<LogMsg>> {
        if c.is_null() {
            return Err(log.messages());
        }
        Ok(Self {
            lib,
            c,
            log,
            name: name.to_owned(),
            interface,
        })
    }

    /// The table of the library this instance came from.
    #[inline]
    pub fn table(&self) -> &V::Table {
        &self.lib.table
    }
}

impl<V: Version> Drop for Instance<V> {
    fn drop(&mut self) {
        if !self.c.is_null() {
            // SAFETY: the instance came from this library's instantiation and is freed once.
            unsafe { V::free_instance(&self.lib.table, self.c) };
            self.c = std::ptr::null_mut();
        }
    }
}

//! The importer's callbacks (FMI 2.0 section 2.1.5): memory from the C allocator and a logger
//! that records every (instance, status, category, message) in the instance's own
//! [`LogCapture`](crate::log_capture::LogCapture), passed to the FMU as its
//! componentEnvironment. The logger is a small C
//! function (csrc/fmi2_logger.c: stable Rust cannot define a C-variadic one) that formats the
//! message and hands it to [`fmu_host_fmi2_log_sink`].

use std::ffi::{c_char, c_void};

use fmi_sys::fmi2::*;

use crate::log_capture::{LogCapture, record_from_c};

unsafe extern "C" {
    /// csrc/fmi2_logger.c: formats the message and calls [`fmu_host_fmi2_log_sink`].
    fn fmu_host_fmi2_logger(
        env: fmi2ComponentEnvironment,
        instance_name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

/// Called from the C logger with the formatted message.
///
/// # Safety
/// `env` is NULL or the [`LogCapture`] given to the FMU as componentEnvironment, alive; the
/// strings are NULL or NUL-terminated.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn fmu_host_fmi2_log_sink(
    env: *mut c_void,
    instance_name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: the caller's contract, which is record_from_c's.
    unsafe { record_from_c(env, instance_name, status, category, message) }
}

/// # Safety
/// The FMI 2.0 allocateMemory contract.
unsafe extern "C" fn alloc_memory(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc accepts any sizes.
    unsafe { libc::calloc(n, size) }
}

/// # Safety
/// The FMI 2.0 freeMemory contract: NULL or memory from [`alloc_memory`].
unsafe extern "C" fn free_memory(p: *mut c_void) {
    // SAFETY: see above.
    unsafe { libc::free(p) }
}

/// Callback functions whose environment is `cap` (which must outlive every instance made with
/// them).
pub fn callbacks(cap: &LogCapture) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(fmu_host_fmi2_logger),
        allocateMemory: Some(alloc_memory),
        freeMemory: Some(free_memory),
        stepFinished: None,
        componentEnvironment: cap as *const LogCapture as *mut c_void,
    }
}

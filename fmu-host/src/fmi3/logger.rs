//! The importer's logMessage callback (FMI 3.0 section 2.3.1): FMI 3.0 passes the message
//! itself (no format), so the callback is Rust; it records (status, category, message) in the
//! instance's own [`LogCapture`](crate::log_capture::LogCapture), given to the FMU as its
//! instanceEnvironment.

use fmi_sys::fmi3::{fmi3InstanceEnvironment, fmi3Status, fmi3String};

use crate::log_capture::record_from_c;

/// fmi3LogMessageCallback.
///
/// # Safety
/// `environment` is NULL or the instance's live `LogCapture`; the strings are NULL or
/// NUL-terminated.
pub unsafe extern "C" fn log_message(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the caller's contract, which is record_from_c's (FMI 3.0 names no instance).
    unsafe { record_from_c(environment, std::ptr::null(), status, category, message) }
}

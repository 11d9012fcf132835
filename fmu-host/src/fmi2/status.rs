//! The fmi2Status values and their names (FMI 2.0 section 2.1.3).

use fmi_sys::fmi2::*;

pub type Status = fmi2Status;

pub const OK: Status = fmi2Status_fmi2OK;
pub const WARNING: Status = fmi2Status_fmi2Warning;
pub const DISCARD: Status = fmi2Status_fmi2Discard;
pub const ERROR: Status = fmi2Status_fmi2Error;
pub const FATAL: Status = fmi2Status_fmi2Fatal;
pub const PENDING: Status = fmi2Status_fmi2Pending;

/// "OK", "Warning", ... ("INVALID" for a value outside the enumeration).
pub fn status_name(s: Status) -> &'static str {
    match s {
        OK => "OK",
        WARNING => "Warning",
        DISCARD => "Discard",
        ERROR => "Error",
        FATAL => "Fatal",
        PENDING => "Pending",
        _ => "INVALID",
    }
}

/// fmi2OK or fmi2Warning: the call did what was asked.
#[inline]
pub fn succeeded(s: Status) -> bool {
    s == OK || s == WARNING
}

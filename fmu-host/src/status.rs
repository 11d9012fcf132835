//! The status values and their names (FMI 2.0 section 2.1.3, FMI 3.0 section 2.2.3): fmi3Status
//! has fmi2Status's values OK to Fatal (the same C type), FMI 2.0 adds Pending.

use fmi_sys::fmi2::*;

pub type Status = fmi2Status;

pub const OK: Status = fmi2Status_fmi2OK;
pub const WARNING: Status = fmi2Status_fmi2Warning;
pub const DISCARD: Status = fmi2Status_fmi2Discard;
pub const ERROR: Status = fmi2Status_fmi2Error;
pub const FATAL: Status = fmi2Status_fmi2Fatal;
pub const PENDING: Status = fmi2Status_fmi2Pending;

const _: () = {
    use fmi_sys::fmi3::*;
    assert!(fmi3Status_fmi3OK == OK && fmi3Status_fmi3Warning == WARNING);
    assert!(fmi3Status_fmi3Discard == DISCARD && fmi3Status_fmi3Error == ERROR);
    assert!(fmi3Status_fmi3Fatal == FATAL);
};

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

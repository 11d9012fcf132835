//! The logger callback and the log categories of the FMU (semantics section 7).

use std::ffi::CString;

/// Log categories declared in modelDescription.xml, in declaration order; `events` is the
/// model's own description of what it logs in logEvents ([`ModelDescription::log_events`]).
///
/// [`ModelDescription::log_events`]: crate::variables::ModelDescription::log_events
pub fn log_categories(events: &str) -> [(&str, &str); 4] {
    [
        ("logEvents", events),
        (
            "logStatusWarning",
            "Calls that return fmi2Warning or fmi2Discard",
        ),
        ("logStatusError", "Calls that return fmi2Error or fmi2Fatal"),
        ("logAll", "Everything"),
    ]
}

/// Which categories are on. Warnings and errors are reported unless a master switches
/// their category off by name; events only when debug logging asks for them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Categories {
    pub events: bool,
    pub warnings: bool,
    pub errors: bool,
}

impl Categories {
    pub const ALL: Categories = Categories {
        events: true,
        warnings: true,
        errors: true,
    };

    /// Switches one category by name; false when the name is not a declared category.
    pub fn set(&mut self, name: &str, on: bool) -> bool {
        match name {
            "logEvents" => self.events = on,
            "logStatusWarning" => self.warnings = on,
            "logStatusError" => self.errors = on,
            "logAll" => {
                *self = if on {
                    Categories::ALL
                } else {
                    Categories::default()
                }
            }
            _ => return false,
        }
        true
    }
}

/// Severity of a message, mapped to an fmi2Status for the callback.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Severity {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// The sink the FFI layer provides: it calls the importer's logger.
pub trait Sink {
    fn emit(&self, severity: Severity, category: &str, message: &str);
}

/// What a model may log through, without knowing about callbacks.
pub struct Log<'a> {
    sink: &'a dyn Sink,
    categories: Categories,
}

impl<'a> Log<'a> {
    pub fn new(sink: &'a dyn Sink, categories: Categories) -> Self {
        Self { sink, categories }
    }

    /// Logs an event message in category logEvents, formatting it only when enabled.
    pub fn event(&self, message: impl FnOnce() -> String) {
        if self.categories.events {
            self.sink.emit(Severity::Ok, "logEvents", &message());
        }
    }

    /// Logs why a call returns fmi2Discard, in category logStatusWarning.
    pub fn discard(&self, message: &str) {
        if self.categories.warnings {
            self.sink
                .emit(Severity::Discard, "logStatusWarning", message);
        }
    }

    /// Logs a warning in category logStatusWarning.
    pub fn warning(&self, message: &str) {
        if self.categories.warnings {
            self.sink
                .emit(Severity::Warning, "logStatusWarning", message);
        }
    }
}

/// Turns a message into a C string, replacing interior NULs so nothing is lost.
pub fn to_c_string(message: &str) -> CString {
    CString::new(message.replace('\0', "\\0")).expect("interior NULs were replaced")
}

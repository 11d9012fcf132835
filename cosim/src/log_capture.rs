//! What the FMUs say through their logger callback, kept per thread so that a failed call can
//! be reported with the FMU's own sentence.
//!
//! The `fmi` crate's logger (`fmi_sys::fmi2::logger::callback_logger_handler`, a small C
//! function, since stable Rust cannot define a variadic one) formats the message and hands it
//! to the `log` crate with the instance name as target. [`install`] registers a `log::Log`
//! that appends those records to a thread-local buffer (FMI calls are synchronous, so a
//! message arrives on the thread that made the call). If the process already has another
//! `log` logger, nothing is captured and errors are reported by status alone.

use std::cell::RefCell;
use std::sync::Once;

/// One message an FMU logged.
#[derive(Clone, Debug)]
pub struct Message {
    pub instance: String,
    pub level: log::Level,
    pub text: String,
}

thread_local! {
    static MESSAGES: RefCell<Vec<Message>> = const { RefCell::new(Vec::new()) };
}

/// Messages kept per thread at most (a chatty FMU with logging on must not grow memory).
const MAX_MESSAGES: usize = 256;

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }

    fn log(&self, record: &log::Record) {
        // fmi-sys marks the records of its FMU logger with module path "logger"
        if record.module_path() != Some("logger") {
            return;
        }
        MESSAGES.with(|m| {
            let mut m = m.borrow_mut();
            if m.len() == MAX_MESSAGES {
                m.remove(0);
            }
            m.push(Message {
                instance: record.target().to_owned(),
                level: record.level(),
                text: record.args().to_string(),
            });
        });
    }

    fn flush(&self) {}
}

static CAPTURE: Capture = Capture;
static INSTALL: Once = Once::new();

/// Registers the capturing logger (once per process; a no-op if another logger is set).
pub fn install() {
    INSTALL.call_once(|| {
        if log::set_logger(&CAPTURE).is_ok() {
            log::set_max_level(log::LevelFilter::Trace);
        }
    });
}

/// Forgets this thread's messages.
pub fn clear() {
    MESSAGES.with(|m| m.borrow_mut().clear());
}

/// This thread's messages of one instance with a status other than fmi2OK (warning,
/// discard, error, fatal), oldest first.
pub fn problems_of(instance: &str) -> Vec<String> {
    MESSAGES.with(|m| {
        m.borrow()
            .iter()
            .filter(|r| r.instance == instance && r.level != log::Level::Info)
            .map(|r| r.text.clone())
            .collect()
    })
}

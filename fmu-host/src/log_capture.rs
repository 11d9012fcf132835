//! What an instance's logger callback records, whichever FMI version calls it: every
//! (instance, status, category, message) in the instance's own [`LogCapture`], which the
//! importer hands to the FMU as its environment (fmi2ComponentEnvironment,
//! fmi3InstanceEnvironment).

use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use crate::status::{OK, Status, status_name};

/// One message received by the logger callback.
#[derive(Clone, Debug)]
pub struct LogMsg {
    pub instance: String,
    pub status: Status,
    pub category: String,
    pub message: String,
}

/// Messages kept per instance at most (a chatty FMU with logging on must not grow memory).
const MAX_MESSAGES: usize = 4096;

/// Where the logger callback of one instance records its messages.
#[derive(Default)]
pub struct LogCapture {
    messages: Mutex<Vec<LogMsg>>,
    /// When false, messages are counted only.
    pub keep: bool,
    count: AtomicU64,
}

impl LogCapture {
    pub fn new(keep: bool) -> Self {
        Self {
            keep,
            ..Default::default()
        }
    }

    /// The messages so far, oldest first.
    pub fn messages(&self) -> Vec<LogMsg> {
        self.messages.lock().map(|m| m.clone()).unwrap_or_default()
    }

    pub fn clear(&self) {
        if let Ok(mut m) = self.messages.lock() {
            m.clear();
        }
    }

    /// How many messages arrived, kept or not.
    pub fn count(&self) -> u64 {
        self.count.load(Ordering::Relaxed)
    }

    /// The texts of the messages with a status other than fmi2OK (warning, discard, error,
    /// fatal), oldest first.
    pub fn problems(&self) -> Vec<String> {
        self.messages
            .lock()
            .map(|m| {
                m.iter()
                    .filter(|r| r.status != OK)
                    .map(|r| r.message.clone())
                    .collect()
            })
            .unwrap_or_default()
    }

    /// All messages as `[instance|status|category] text` lines, then forgotten.
    pub fn take_text(&self) -> String {
        let Ok(mut m) = self.messages.lock() else {
            return String::new();
        };
        let text = m
            .iter()
            .map(|m| {
                format!(
                    "[{}|{}|{}] {}",
                    m.instance,
                    status_name(m.status),
                    m.category,
                    m.message
                )
            })
            .collect::<Vec<_>>()
            .join("\n");
        m.clear();
        text
    }

    pub(crate) fn record(&self, msg: impl FnOnce() -> LogMsg) {
        self.count.fetch_add(1, Ordering::Relaxed);
        if self.keep
            && let Ok(mut m) = self.messages.lock()
        {
            if m.len() == MAX_MESSAGES {
                m.remove(0);
            }
            m.push(msg());
        }
    }
}

/// # Safety
/// `s` is NULL or a NUL-terminated string.
unsafe fn lossy(s: *const c_char) -> String {
    if s.is_null() {
        "(null)".into()
    } else {
        // SAFETY: NUL-terminated by the caller's contract.
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// The C string of an instantiation argument (`what` names it), or the importer's own
/// refusal of an argument holding a NUL, as the message of instance `instance`.
pub(crate) fn c_argument(
    instance: &str,
    what: &str,
    value: &str,
) -> Result<std::ffi::CString, Vec<LogMsg>> {
    std::ffi::CString::new(value).map_err(|_| {
        vec![LogMsg {
            instance: instance.to_owned(),
            status: crate::status::ERROR,
            category: "importer".into(),
            message: format!("the {what} holds a NUL"),
        }]
    })
}

/// Records one message from a logger callback in the [`LogCapture`] at `env`; `instance` is
/// the name the FMU passed (FMI 2.0), or null where the version passes none (FMI 3.0: the
/// capture then names no instance). Never unwinds into the FMU.
///
/// # Safety
/// `env` is NULL or a [`LogCapture`] given to the FMU as its environment, alive; the strings
/// are NULL or NUL-terminated.
pub(crate) unsafe fn record_from_c(
    env: *mut c_void,
    instance: *const c_char,
    status: Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: env is the LogCapture passed as the environment, kept alive by the
        // instance that owns it.
        let cap = unsafe { &*(env as *const LogCapture) };
        // SAFETY: strings from the FMU, NULL or NUL-terminated.
        cap.record(|| unsafe {
            LogMsg {
                instance: if instance.is_null() {
                    String::new()
                } else {
                    lossy(instance)
                },
                status,
                category: lossy(category),
                message: lossy(message),
            }
        });
    });
}

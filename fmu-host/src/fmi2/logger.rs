//! The importer's callbacks (FMI 2.0 section 2.1.5): memory from the C allocator and a logger
//! that records every (instance, status, category, message) in the instance's own
//! [`LogCapture`], passed to the FMU as its componentEnvironment. The logger is a small C
//! function (csrc/fmi2_logger.c: stable Rust cannot define a C-variadic one) that formats the
//! message and hands it to [`fmu_host_fmi2_log_sink`].

use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use fmi_sys::fmi2::*;

use crate::fmi2::status::{OK, Status, status_name};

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

    fn record(&self, msg: impl FnOnce() -> LogMsg) {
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
    let _ = std::panic::catch_unwind(|| {
        if env.is_null() {
            return;
        }
        // SAFETY: env is the LogCapture passed as componentEnvironment, kept alive by the
        // instance that owns it.
        let cap = unsafe { &*(env as *const LogCapture) };
        // SAFETY: strings from the FMU, NULL or NUL-terminated.
        cap.record(|| unsafe {
            LogMsg {
                instance: lossy(instance_name),
                status,
                category: lossy(category),
                message: lossy(message),
            }
        });
    });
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

//! Importer-side access to the two FMU shared libraries, as a co-simulation master would
//! use them: the raw `fmi2*` entry points (through `fmi-sys`'s libloading binding), a
//! logger callback that records every (status, category, message), and the variable
//! table read from the FMU's modelDescription.xml.
//!
//! Where the libraries are: `ETSMC_LIB_DIR` (default `<workspace>/target/release`) holds
//! `libetsmc_fmu.so` and `liblti_plant_fmu.so` (`etsmc_fmu.dll`, `lti_plant_fmu.dll` on
//! Windows); `ETSMC_FMU_DIR` (default
//! `<workspace>/dist`) holds `etsmc.fmu` and `lti_plant.fmu`, whose modelDescription.xml
//! gives the GUID and value references. Build them with
//! `cargo run --release -p packaging -- --out dist`.

#![allow(clippy::missing_safety_doc)]
// The harness hands arbitrary (foreign, freed, forged) FMU-state pointers to the C API on
// purpose: refusing them is what it tests, so these wrappers take raw pointers safely.
#![allow(clippy::not_unsafe_ptr_arg_deref)]

pub mod abuse;
pub mod abuse_me;
pub mod abuse_mixed;
pub mod harness;
pub mod md;
pub mod param_rules;
pub mod shadow;
pub mod sim;

use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::PathBuf;
use std::ptr;
use std::sync::{Arc, Mutex, OnceLock};

pub use fmi_sys::fmi2;
use fmi_sys::fmi2::*;

pub use md::{ModelInfo, VarInfo};

pub const OK: fmi2Status = fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = fmi2Status_fmi2Fatal;
pub const PENDING: fmi2Status = fmi2Status_fmi2Pending;

pub fn status_name(s: fmi2Status) -> &'static str {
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

/// The two FMUs of the workspace.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Which {
    Etsmc,
    Plant,
}

impl Which {
    pub const BOTH: [Which; 2] = [Which::Etsmc, Which::Plant];
    pub fn identifier(self) -> &'static str {
        match self {
            Which::Etsmc => "etsmc",
            Which::Plant => "lti_plant",
        }
    }
    /// The shared library's file name in cargo's output directory, on the platform this
    /// harness is built for (`libetsmc_fmu.so`, `etsmc_fmu.dll`).
    pub fn lib_file(self) -> String {
        let name = match self {
            Which::Etsmc => "etsmc_fmu",
            Which::Plant => "lti_plant_fmu",
        };
        format!("{DLL_PREFIX}{name}{DLL_SUFFIX}")
    }
    pub fn other(self) -> Which {
        match self {
            Which::Etsmc => Which::Plant,
            Which::Plant => Which::Etsmc,
        }
    }
}

/// The FMU's binaries directory for the platform this harness is built for (FMI 2.0 names;
/// on Linux aarch64 importers look in linux64 too: docs/platforms.md).
const FMI2_PLATFORM: &str = if cfg!(windows) { "win64" } else { "linux64" };

pub fn workspace_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("reliability/ is inside the workspace")
        .to_path_buf()
}

pub fn lib_dir() -> PathBuf {
    std::env::var_os("ETSMC_LIB_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_dir().join("target/release"))
}

pub fn fmu_dir() -> PathBuf {
    std::env::var_os("ETSMC_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_dir().join("dist"))
}

/// The shared library of `which`. `ETSMC_LIB_DIR=fmu` takes the binary packed inside the
/// .fmu of [`fmu_dir`] (extracted to a private temporary directory), so that binary and
/// modelDescription.xml are from one build even while target/release is being rebuilt.
pub fn lib_path(which: Which) -> PathBuf {
    if std::env::var("ETSMC_LIB_DIR").as_deref() == Ok("fmu") {
        return extract_binary(which);
    }
    lib_dir().join(which.lib_file())
}

fn extract_binary(which: Which) -> PathBuf {
    use std::io::Read;
    let dir = std::env::temp_dir().join(format!("reliability-{}", std::process::id()));
    let out = dir.join(which.lib_file());
    if out.exists() {
        return out;
    }
    std::fs::create_dir_all(&dir).unwrap();
    let fmu = fmu_dir().join(format!("{}.fmu", which.identifier()));
    let file = std::fs::File::open(&fmu).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let mut entry = zip
        .by_name(&format!(
            "binaries/{FMI2_PLATFORM}/{}{DLL_SUFFIX}",
            which.identifier()
        ))
        .unwrap_or_else(|e| panic!("{}: no {FMI2_PLATFORM} binary: {e}", fmu.display()));
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).unwrap();
    let tmp = dir.join(format!("{}.tmp", which.lib_file()));
    std::fs::write(&tmp, bytes).unwrap();
    std::fs::rename(&tmp, &out).unwrap();
    out
}

/// One loaded FMU library and its model description.
pub struct Lib {
    pub which: Which,
    pub b: Fmi2Binding,
    pub md: ModelInfo,
}

// SAFETY: the binding is a table of function pointers plus the library handle.
unsafe impl Send for Lib {}
unsafe impl Sync for Lib {}

/// Loads (once per process) the library of `which`; panics with a clear message when the
/// files are missing.
pub fn lib(which: Which) -> Arc<Lib> {
    static LIBS: OnceLock<Mutex<Vec<Arc<Lib>>>> = OnceLock::new();
    let libs = LIBS.get_or_init(|| Mutex::new(Vec::new()));
    let mut libs = libs.lock().unwrap();
    if let Some(l) = libs.iter().find(|l| l.which == which) {
        return l.clone();
    }
    let path = lib_path(which);
    if !path.exists() {
        panic!(
            "{} not found: build the FMUs first (cargo run --release -p packaging -- --out dist) \
             or point ETSMC_LIB_DIR at the directory holding {}",
            path.display(),
            which.lib_file()
        );
    }
    let fmu = fmu_dir().join(format!("{}.fmu", which.identifier()));
    let md = ModelInfo::from_fmu(&fmu).unwrap_or_else(|e| {
        panic!(
            "cannot read modelDescription.xml from {}: {e} (build with cargo run --release -p \
             packaging -- --out dist, or set ETSMC_FMU_DIR)",
            fmu.display()
        )
    });
    // SAFETY: loading our own FMU library; its initializers are Rust statics only.
    let b = unsafe { Fmi2Binding::new(&path) }
        .unwrap_or_else(|e| panic!("cannot load {}: {e}", path.display()));
    let l = Arc::new(Lib { which, b, md });
    check_guid(&l, &fmu);
    libs.push(l.clone());
    l
}

/// The .fmu's modelDescription.xml and the shared library must come from one build.
fn check_guid(l: &Lib, fmu: &std::path::Path) {
    let cap = LogCapture {
        keep: true,
        ..Default::default()
    };
    let cb = callbacks(&cap);
    let guid = CString::new(l.md.guid.as_str()).unwrap();
    let c = unsafe {
        l.b.fmi2Instantiate(
            c"guid-probe".as_ptr(),
            fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        )
    };
    if c.is_null() {
        let msgs = cap.messages.lock().unwrap();
        panic!(
            "{} and {} are from different builds ({}): rebuild both with \
             `cargo run --release -p packaging -- --out dist` (or set ETSMC_FMU_DIR / ETSMC_LIB_DIR)",
            fmu.display(),
            lib_path(l.which).display(),
            msgs.first()
                .map_or("instantiate returned NULL", |m| m.message.as_str())
        );
    }
    unsafe { l.b.fmi2FreeInstance(c) };
}

/// One message received by the logger callback.
#[derive(Clone, Debug)]
pub struct LogMsg {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

/// The component environment: where the logger callback records messages.
#[derive(Default)]
pub struct LogCapture {
    pub messages: Mutex<Vec<LogMsg>>,
    /// When false, messages are counted only (the abuse harness).
    pub keep: bool,
    pub count: std::sync::atomic::AtomicU64,
}

unsafe extern "C" {
    /// csrc/logger_shim.c: formats the message and calls [`reliability_log_sink`].
    fn reliability_logger(
        env: fmi2ComponentEnvironment,
        instance_name: fmi2String,
        status: fmi2Status,
        category: fmi2String,
        message: fmi2String,
        ...
    );
}

unsafe fn lossy(s: *const c_char) -> String {
    if s.is_null() {
        "(null)".into()
    } else {
        unsafe { CStr::from_ptr(s) }.to_string_lossy().into_owned()
    }
}

/// Called from the C shim with the formatted message.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn reliability_log_sink(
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
        // SAFETY: env is the LogCapture we passed as componentEnvironment, kept alive by Inst.
        let cap = unsafe { &*(env as *const LogCapture) };
        cap.count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        if cap.keep {
            let msg = unsafe {
                LogMsg {
                    instance: lossy(instance_name),
                    status,
                    category: lossy(category),
                    message: lossy(message),
                }
            };
            if let Ok(mut m) = cap.messages.lock() {
                m.push(msg);
            }
        }
    });
}

unsafe extern "C" fn alloc_memory(n: usize, size: usize) -> *mut c_void {
    unsafe { libc::calloc(n, size) }
}
unsafe extern "C" fn free_memory(p: *mut c_void) {
    unsafe { libc::free(p) }
}

/// Callback functions whose environment is `cap`.
pub fn callbacks(cap: &LogCapture) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(reliability_logger),
        allocateMemory: Some(alloc_memory),
        freeMemory: Some(free_memory),
        stepFinished: None,
        componentEnvironment: cap as *const LogCapture as *mut c_void,
    }
}

/// Options of [`Inst::instantiate_with`].
pub struct InstOpts<'a> {
    pub name: &'a str,
    pub guid: Option<&'a str>,
    pub fmu_type: fmi2Type,
    pub logging_on: bool,
    pub keep_messages: bool,
}

impl Default for InstOpts<'_> {
    fn default() -> Self {
        Self {
            name: "inst",
            guid: None,
            fmu_type: fmi2Type_fmi2CoSimulation,
            logging_on: false,
            keep_messages: true,
        }
    }
}

/// An instance, freed on drop.
pub struct Inst {
    pub lib: Arc<Lib>,
    pub c: fmi2Component,
    pub log: Box<LogCapture>,
}

// SAFETY: FMI 2.0 allows an instance to be used by one thread at a time, any thread.
unsafe impl Send for Inst {}

/// A saved in-memory FMU state together with the library it came from.
pub type State = fmi2FMUstate;

impl Inst {
    pub fn new(which: Which, name: &str) -> Inst {
        Self::instantiate_with(
            which,
            InstOpts {
                name,
                ..Default::default()
            },
        )
        .unwrap_or_else(|msgs| panic!("fmi2Instantiate failed: {msgs:?}"))
    }

    /// Instantiates; on NULL returns the messages logged.
    pub fn instantiate_with(which: Which, o: InstOpts) -> Result<Inst, Vec<LogMsg>> {
        let lib = lib(which);
        let log = Box::new(LogCapture {
            keep: o.keep_messages,
            ..Default::default()
        });
        let cb = callbacks(&log);
        let name = CString::new(o.name).unwrap();
        let guid = CString::new(o.guid.unwrap_or(&lib.md.guid)).unwrap();
        let resources = CString::new("file:///tmp/").unwrap();
        // SAFETY: valid strings and callback struct; the environment (log) outlives the instance.
        let c = unsafe {
            lib.b.fmi2Instantiate(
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
            let msgs = log.messages.lock().unwrap().clone();
            return Err(msgs);
        }
        Ok(Inst { lib, c, log })
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.lib.md.vr(name)
    }
    pub fn messages(&self) -> Vec<LogMsg> {
        self.log.messages.lock().unwrap().clone()
    }
    pub fn clear_messages(&self) {
        self.log.messages.lock().unwrap().clear();
    }
    /// The last message, or "" when none.
    pub fn last_message(&self) -> String {
        self.log
            .messages
            .lock()
            .unwrap()
            .last()
            .map(|m| m.message.clone())
            .unwrap_or_default()
    }
    /// All messages joined (for `contains` checks), then cleared.
    pub fn take_text(&self) -> String {
        let mut m = self.log.messages.lock().unwrap();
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

    pub fn setup(&self, start: f64, stop: Option<f64>) -> fmi2Status {
        unsafe {
            self.lib.b.fmi2SetupExperiment(
                self.c,
                0,
                0.0,
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter_init(&self) -> fmi2Status {
        unsafe { self.lib.b.fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit_init(&self) -> fmi2Status {
        unsafe { self.lib.b.fmi2ExitInitializationMode(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        unsafe { self.lib.b.fmi2Terminate(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        unsafe { self.lib.b.fmi2Reset(self.c) }
    }
    pub fn do_step(&self, t: f64, h: f64) -> fmi2Status {
        unsafe { self.lib.b.fmi2DoStep(self.c, t, h, 1) }
    }
    pub fn set_real(&self, vrs: &[u32], v: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), v.len());
        unsafe {
            self.lib
                .b
                .fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr())
        }
    }
    pub fn set_real_by(&self, name: &str, v: f64) -> fmi2Status {
        self.set_real(&[self.vr(name)], &[v])
    }
    pub fn set_integer(&self, vrs: &[u32], v: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), v.len());
        unsafe {
            self.lib
                .b
                .fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), v.as_ptr())
        }
    }
    pub fn set_boolean(&self, vrs: &[u32], v: &[bool]) -> fmi2Status {
        let raw: Vec<fmi2Boolean> = v.iter().map(|&b| b as fmi2Boolean).collect();
        unsafe {
            self.lib
                .b
                .fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr())
        }
    }
    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = unsafe {
            self.lib
                .b
                .fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }
    pub fn get_real_by(&self, name: &str) -> f64 {
        let (s, v) = self.get_real(&[self.vr(name)]);
        assert_eq!(s, OK, "fmi2GetReal({name}): {}", self.last_message());
        v[0]
    }
    pub fn get_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        let s = unsafe {
            self.lib
                .b
                .fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }
    pub fn get_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<fmi2Boolean>) {
        let mut out = vec![-1; vrs.len()];
        let s = unsafe {
            self.lib
                .b
                .fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        (s, out)
    }
    pub fn set_input_derivatives(&self, vrs: &[u32], v: &[f64]) -> fmi2Status {
        let order = vec![1; vrs.len()];
        unsafe {
            self.lib.b.fmi2SetRealInputDerivatives(
                self.c,
                vrs.as_ptr(),
                vrs.len(),
                order.as_ptr(),
                v.as_ptr(),
            )
        }
    }
    pub fn get_state(&self) -> (fmi2Status, State) {
        let mut s: fmi2FMUstate = ptr::null_mut();
        let st = unsafe { self.lib.b.fmi2GetFMUstate(self.c, &mut s) };
        (st, s)
    }
    pub fn get_state_ok(&self) -> State {
        let (st, s) = self.get_state();
        assert_eq!(st, OK, "fmi2GetFMUstate: {}", self.last_message());
        s
    }
    pub fn set_state(&self, s: State) -> fmi2Status {
        unsafe { self.lib.b.fmi2SetFMUstate(self.c, s) }
    }
    pub fn free_state(&self, s: &mut State) -> fmi2Status {
        unsafe { self.lib.b.fmi2FreeFMUstate(self.c, s) }
    }
    pub fn serialize(&self, s: State) -> (fmi2Status, Vec<u8>) {
        let mut size = 0usize;
        let st = unsafe { self.lib.b.fmi2SerializedFMUstateSize(self.c, s, &mut size) };
        if st != OK {
            return (st, Vec::new());
        }
        let mut bytes = vec![0u8; size];
        let st = unsafe {
            self.lib
                .b
                .fmi2SerializeFMUstate(self.c, s, bytes.as_mut_ptr() as *mut fmi2Byte, size)
        };
        (st, bytes)
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, State) {
        let mut s: fmi2FMUstate = ptr::null_mut();
        let st = unsafe {
            self.lib.b.fmi2DeSerializeFMUstate(
                self.c,
                bytes.as_ptr() as *const fmi2Byte,
                bytes.len(),
                &mut s,
            )
        };
        (st, s)
    }
}

impl Drop for Inst {
    fn drop(&mut self) {
        if !self.c.is_null() {
            unsafe { self.lib.b.fmi2FreeInstance(self.c) };
            self.c = ptr::null_mut();
        }
    }
}

/// Bits of a list of f64 values, for bit-identical comparisons.
pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Resident memory in kB (VmRSS of /proc/self/status).
pub fn vm_rss_kb() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

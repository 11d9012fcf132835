//! The two FMU shared libraries of the workspace, loaded through `fmu-host` as a
//! co-simulation master would use them (the raw `fmi2*` entry points, a logger callback that
//! records every (status, category, message), the variable table of modelDescription.xml),
//! and the harnesses and tests that drive them.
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
pub mod abuse3;
pub mod abuse_me;
pub mod abuse_mixed;
pub mod fmi3;
pub mod harness;
pub mod param_rules;
pub mod shadow;
pub mod sim;

use std::env::consts::{DLL_PREFIX, DLL_SUFFIX};
use std::ops::Deref;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

pub use fmi_sys::fmi2;
use fmi_sys::fmi2::*;
use fmu_host::archive::FMI2_PLATFORM;
use fmu_host::fmi2::instance::{FmuState, Instance, InstanceOptions};
use fmu_host::fmi2::library::Library;
use fmu_host::fmi2::model_description::ModelDescription;
use fmu_host::log_capture::LogMsg;
pub use fmu_host::status::{DISCARD, ERROR, FATAL, OK, PENDING, WARNING, status_name};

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
    /// The FMU a loaded library belongs to.
    pub fn of(lib: &Library) -> Which {
        if lib.md.model_name == Which::Etsmc.identifier() {
            Which::Etsmc
        } else {
            Which::Plant
        }
    }
}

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

/// Loads (once per process) the library of `which`; panics with a clear message when the
/// files are missing.
pub fn lib(which: Which) -> Arc<Library> {
    static LIBS: OnceLock<Mutex<Vec<Arc<Library>>>> = OnceLock::new();
    let libs = LIBS.get_or_init(|| Mutex::new(Vec::new()));
    let mut libs = libs.lock().unwrap();
    if let Some(l) = libs.iter().find(|l| Which::of(l) == which) {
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
    // SAFETY: loading our own FMU library; its initializers are Rust statics only.
    let l = unsafe { Library::load_described(&path, &fmu, "file:///tmp/".into()) }.unwrap_or_else(
        |e| {
            panic!(
                "{e} (build with cargo run --release -p packaging -- --out dist, or set \
                 ETSMC_FMU_DIR)"
            )
        },
    );
    let l = Arc::new(l);
    check_guid(&l, &fmu);
    libs.push(l.clone());
    l
}

/// The .fmu's modelDescription.xml and the shared library must come from one build.
fn check_guid(l: &Arc<Library>, fmu: &std::path::Path) {
    let probe = Instance::instantiate(
        l.clone(),
        InstanceOptions {
            name: "guid-probe",
            ..Default::default()
        },
    );
    if let Err(msgs) = probe {
        panic!(
            "{} and {} are from different builds ({}): rebuild both with \
             `cargo run --release -p packaging -- --out dist` (or set ETSMC_FMU_DIR / ETSMC_LIB_DIR)",
            fmu.display(),
            l.path.display(),
            msgs.first()
                .map_or("instantiate returned NULL", |m| m.message.as_str())
        );
    }
}

/// An instance of one of the workspace's FMUs (a `fmu_host` instance, whose calls it
/// dereferences to), with the conveniences of the tests: values by name, reads into new
/// vectors, messages as text.
pub struct Inst(Instance);

impl Deref for Inst {
    type Target = Instance;
    fn deref(&self) -> &Instance {
        &self.0
    }
}

/// A saved in-memory FMU state.
pub type State = FmuState;

impl Inst {
    pub fn new(which: Which, name: &str) -> Inst {
        Self::instantiate_with(
            which,
            InstanceOptions {
                name,
                ..Default::default()
            },
        )
        .unwrap_or_else(|msgs| panic!("fmi2Instantiate failed: {msgs:?}"))
    }

    /// Instantiates; on NULL returns the messages logged.
    pub fn instantiate_with(which: Which, o: InstanceOptions) -> Result<Inst, Vec<LogMsg>> {
        Instance::instantiate(lib(which), o).map(Inst)
    }

    pub fn which(&self) -> Which {
        Which::of(&self.lib)
    }
    pub fn vr(&self, name: &str) -> u32 {
        vr(&self.lib.md, name)
    }
    pub fn messages(&self) -> Vec<LogMsg> {
        self.log.messages()
    }
    pub fn clear_messages(&self) {
        self.log.clear();
    }
    /// The last message, or "" when none.
    pub fn last_message(&self) -> String {
        self.log
            .messages()
            .last()
            .map(|m| m.message.clone())
            .unwrap_or_default()
    }
    /// All messages joined (for `contains` checks), then cleared.
    pub fn take_text(&self) -> String {
        self.log.take_text()
    }

    pub fn set_real_by(&self, name: &str, v: f64) -> fmi2Status {
        self.set_real(&[self.vr(name)], &[v])
    }
    pub fn set_bools(&self, vrs: &[u32], v: &[bool]) -> fmi2Status {
        let raw: Vec<fmi2Boolean> = v.iter().map(|&b| b as fmi2Boolean).collect();
        self.set_boolean(vrs, &raw)
    }
    pub fn read_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        let s = self.get_real(vrs, &mut out);
        (s, out)
    }
    pub fn get_real_by(&self, name: &str) -> f64 {
        let (s, v) = self.read_real(&[self.vr(name)]);
        assert_eq!(s, OK, "fmi2GetReal({name}): {}", self.last_message());
        v[0]
    }
    pub fn read_integer(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        let s = self.get_integer(vrs, &mut out);
        (s, out)
    }
    pub fn read_boolean(&self, vrs: &[u32]) -> (fmi2Status, Vec<fmi2Boolean>) {
        let mut out = vec![-1; vrs.len()];
        let s = self.get_boolean(vrs, &mut out);
        (s, out)
    }
    /// fmi2SetRealInputDerivatives of order 1.
    pub fn set_input_rates(&self, vrs: &[u32], v: &[f64]) -> fmi2Status {
        self.set_input_derivatives(vrs, &vec![1; vrs.len()], v)
    }
    pub fn get_state_ok(&self) -> State {
        let (st, s) = self.get_fmu_state();
        assert_eq!(st, OK, "fmi2GetFMUstate: {}", self.last_message());
        s
    }
}

/// The value reference of the variable called `name` (panics naming the model when missing).
pub fn vr(md: &ModelDescription, name: &str) -> u32 {
    md.variable(name)
        .unwrap_or_else(|| panic!("{} has no variable {name}", md.model_name))
        .vr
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

//! The FMI 3.0 side of the two FMUs: the same shared libraries as [`crate::lib`], loaded
//! through `fmu-host`'s FMI 3.0 table with the model description of `dist/fmi3/*.fmu`
//! (`ETSMC_FMU_DIR/fmi3`), and an instance with the conveniences of the tests.

use std::ops::Deref;
use std::sync::{Arc, Mutex, OnceLock};

use fmu_host::fmi3::instance::{Instance, InstanceOptions};
use fmu_host::fmi3::library::Library;
use fmu_host::library::Interface;
use fmu_host::log_capture::LogMsg;
use fmu_host::status::{OK, Status};

use crate::{Which, fmu_dir, lib_path};

/// The value reference of the structural parameter `n` (docs/fmi3.md).
pub const N_VR: u32 = 0;

/// The FMI 3.0 archive of `which`.
pub fn fmu3_path(which: Which) -> std::path::PathBuf {
    fmu_dir()
        .join("fmi3")
        .join(format!("{}.fmu", which.identifier()))
}

/// Loads (once per process) the FMI 3.0 table of `which`'s library; panics with a clear
/// message when the files are missing or from different builds.
pub fn lib3(which: Which) -> Arc<Library> {
    type Loaded = Vec<(Which, Arc<Library>)>;
    static LIBS: OnceLock<Mutex<Loaded>> = OnceLock::new();
    let mut libs = LIBS.get_or_init(Default::default).lock().unwrap();
    if let Some((_, l)) = libs.iter().find(|(w, _)| *w == which) {
        return l.clone();
    }
    let fmu = fmu3_path(which);
    let path = lib_path(which);
    // SAFETY: loading our own FMU library; its initializers are Rust statics only.
    let l = unsafe { Library::load_described(&path, &fmu, "/tmp/".into()) }.unwrap_or_else(|e| {
        panic!("{e} (build the FMUs with scripts/build-fmus, or set ETSMC_FMU_DIR)")
    });
    let l = Arc::new(l);
    if let Err(msgs) = Instance::instantiate(l.clone(), InstanceOptions::default()) {
        panic!(
            "{} and {} are from different builds: {}",
            fmu.display(),
            path.display(),
            msgs.first()
                .map_or("instantiation returned NULL", |m| m.message.as_str())
        );
    }
    libs.push((which, l.clone()));
    l
}

/// An FMI 3.0 instance of one of the workspace's FMUs, dereferencing to `fmu_host`'s.
pub struct Inst3(pub Instance);

impl Deref for Inst3 {
    type Target = Instance;
    fn deref(&self) -> &Instance {
        &self.0
    }
}

impl Inst3 {
    pub fn new(which: Which, interface: Interface, name: &str) -> Inst3 {
        Self::instantiate_with(
            which,
            InstanceOptions {
                name,
                interface,
                ..Default::default()
            },
        )
        .unwrap_or_else(|msgs| panic!("fmi3Instantiate failed: {msgs:?}"))
    }

    /// Instantiates; on NULL returns the messages logged.
    pub fn instantiate_with(which: Which, o: InstanceOptions) -> Result<Inst3, Vec<LogMsg>> {
        Instance::instantiate(lib3(which), o).map(Inst3)
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.lib
            .md
            .variable(name)
            .unwrap_or_else(|| panic!("{} has no variable {name}", self.lib.md.model_name))
            .vr
    }

    /// All messages joined, then cleared.
    pub fn take_text(&self) -> String {
        self.log.take_text()
    }

    /// Sets n in configuration mode.
    pub fn configure_n(&self, n: u64) -> Status {
        let s = self.enter_configuration_mode();
        if s != OK {
            return s;
        }
        let s = self.set_uint64(&[N_VR], &[n]);
        if s != OK {
            return s;
        }
        self.exit_configuration_mode()
    }

    pub fn read_f64(&self, vrs: &[u32], count: usize) -> (Status, Vec<f64>) {
        let mut out = vec![f64::NAN; count];
        let s = self.get_float64(vrs, &mut out);
        (s, out)
    }

    /// fmi3GetFloat64 of `name`'s `count` elements, asserted OK.
    pub fn f64s(&self, name: &str, count: usize) -> Vec<f64> {
        let (s, v) = self.read_f64(&[self.vr(name)], count);
        assert_eq!(s, OK, "fmi3GetFloat64({name}): {}", self.take_text());
        v
    }
}

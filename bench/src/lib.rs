//! Shared pieces of the benchmark binaries: loading an FMI 2.0 FMU (through `fmu-host`), the
//! Real inputs/outputs of its modelDescription, the closed loop of two instances, the
//! LD_PRELOAD malloc counter and small statistics helpers; robust timing in [`timing`].

use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use fmu_host::fmi2::checked::CheckedInstance;
use fmu_host::fmi2::library::Library;
use fmu_host::fmi2::model_description::{Causality, Variability};
use fmu_host::library::Interface;

pub mod timing;

pub type Error = Box<dyn std::error::Error>;

/// Unzips, parses and loads an FMU for `interface`.
pub fn import(path: impl AsRef<Path>, interface: Interface) -> Result<Arc<Library>, Error> {
    let path = path.as_ref();
    Library::import(path, interface).map_err(|e| format!("cannot import the FMU: {e}").into())
}

/// A Real variable of the modelDescription.
#[derive(Clone, Debug)]
pub struct RealVar {
    pub name: String,
    pub vr: u32,
    pub start: Option<f64>,
}

/// Real variables of a causality, in modelDescription order.
pub fn real_vars(lib: &Library, causality: Causality) -> Vec<RealVar> {
    lib.md
        .variables
        .iter()
        .filter(|v| v.causality == causality && v.is_real())
        .map(|v| RealVar {
            name: v.name.clone(),
            vr: v.vr,
            start: v.real_start(),
        })
        .collect()
}

/// Real parameters and inputs that declare a start value and may be set before
/// initialization (not constant): what "set start values" writes back.
pub fn settable_real_starts(lib: &Library) -> (Vec<u32>, Vec<f64>) {
    lib.md
        .variables
        .iter()
        .filter(|v| matches!(v.causality, Causality::Parameter | Causality::Input))
        .filter(|v| v.variability != Variability::Constant)
        .filter_map(|v| v.real_start().map(|s| (v.vr, s)))
        .unzip()
}

/// The Co-Simulation model identifier.
pub fn cs_identifier(lib: &Library) -> Result<String, Error> {
    Ok(lib
        .md
        .co_simulation
        .as_ref()
        .ok_or("the FMU does not support Co-Simulation")?
        .model_identifier
        .clone())
}

/// A Co-Simulation instance.
pub fn instantiate(lib: &Arc<Library>, name: &str) -> Result<CheckedInstance, Error> {
    Ok(CheckedInstance::instantiate(
        lib.clone(),
        name,
        name,
        Interface::CoSimulation,
    )?)
}

/// fmi2SetupExperiment (no tolerance) and fmi2EnterInitializationMode.
pub fn setup_and_enter(s: &mut CheckedInstance, t0: f64, stop: Option<f64>) -> Result<(), Error> {
    s.setup_experiment(t0, stop, None)?;
    Ok(s.enter_initialization_mode()?)
}

/// The closed loop of semantics section 4 over a controller and a plant FMU through their C APIs
/// (Gauss-Seidel, controller first, u as a ramp through fmi2SetRealInputDerivatives, or held):
/// the controller's inputs x[1..n], y are the plant's outputs of the same names.
pub struct ClosedLoop {
    pub ctrl: CheckedInstance,
    pub plant: CheckedInstance,
    pub c_in: Vec<u32>,
    pub c_u: [u32; 1],
    pub p_u: [u32; 1],
    pub p_out: Vec<u32>,
    pub c_ec: [u32; 1],
    pub buf: Vec<f64>,
}

impl ClosedLoop {
    /// Both instances initialized at t = 0 with their default start values.
    pub fn new(ci: &Arc<Library>, pi: &Arc<Library>, n: usize) -> Result<Self, Error> {
        let xs: Vec<String> = (1..=n).map(|i| format!("x[{i}]")).collect();
        let mut c_in_names = xs.clone();
        c_in_names.push("y".into());
        let c_in = vrs_by_name(ci, &c_in_names)?;
        let c_u = [vrs_by_name(ci, &["u".into()])?[0]];
        let c_ec = [vrs_by_name(ci, &["eventCount".into()])?[0]];
        let p_u = [vrs_by_name(pi, &["u".into()])?[0]];
        let p_out = vrs_by_name(pi, &c_in_names)?;
        let mut plant = instantiate(pi, "plant")?;
        let mut ctrl = instantiate(ci, "controller")?;
        setup_and_enter(&mut plant, 0.0, None)?;
        plant.exit_initialization_mode()?;
        let mut buf = vec![0.0; n + 1];
        plant.get_real(&p_out, &mut buf)?;
        setup_and_enter(&mut ctrl, 0.0, None)?;
        ctrl.set_real(&c_in, &buf)?;
        ctrl.exit_initialization_mode()?;
        Ok(Self {
            ctrl,
            plant,
            c_in,
            c_u,
            p_u,
            p_out,
            c_ec,
            buf,
        })
    }

    #[inline]
    pub fn step(&mut self, t: f64, h: f64, derivative: bool) -> Result<(), Error> {
        let u = self.controller_step(t, h)?;
        self.plant_step(t, h, derivative, u)
    }

    /// The same step with the controller's and the plant's calls timed apart.
    pub fn step_split(&mut self, t: f64, h: f64, derivative: bool) -> Result<(u64, u64), Error> {
        let a = Instant::now();
        let u = self.controller_step(t, h)?;
        let b = Instant::now();
        self.plant_step(t, h, derivative, u)?;
        let c = Instant::now();
        Ok(((b - a).as_nanos() as u64, (c - b).as_nanos() as u64))
    }

    /// The controller's calls: u at the start and at the end of the step.
    #[inline]
    fn controller_step(&mut self, t: f64, h: f64) -> Result<(f64, f64), Error> {
        let mut u0 = [0.0];
        let mut u1 = [0.0];
        self.ctrl.set_real(&self.c_in, &self.buf)?;
        self.ctrl.get_real(&self.c_u, &mut u0)?;
        self.ctrl.do_step(t, h)?;
        self.ctrl.get_real(&self.c_u, &mut u1)?;
        Ok((u0[0], u1[0]))
    }

    /// The plant's calls: u held at u0, or the ramp from u0 to u1.
    #[inline]
    fn plant_step(
        &mut self,
        t: f64,
        h: f64,
        derivative: bool,
        (u0, u1): (f64, f64),
    ) -> Result<(), Error> {
        self.plant.set_real(&self.p_u, &[u0])?;
        if derivative {
            self.plant
                .set_input_derivatives(&self.p_u, &[1], &[(u1 - u0) / h])?;
        }
        self.plant.do_step(t, h)?;
        self.plant.get_real(&self.p_out, &mut self.buf)?;
        Ok(())
    }

    pub fn event_count(&mut self) -> i32 {
        let mut v = [0i32];
        self.ctrl.raw.get_integer(&self.c_ec, &mut v);
        v[0]
    }
}

/// Value references of the named variables (panics with the name when one is missing).
pub fn vrs_by_name(lib: &Library, names: &[String]) -> Result<Vec<u32>, Error> {
    names
        .iter()
        .map(|n| {
            lib.md
                .variable(n)
                .map(|v| v.vr)
                .ok_or_else(|| format!("{}: no variable {n}", lib.md.model_name).into())
        })
        .collect()
}

/// The LD_PRELOAD malloc counter (bench/shim/malloc_count.c), if preloaded: the number of
/// malloc + calloc + realloc (+ posix_memalign, aligned_alloc, memalign) calls in the
/// whole process so far.
pub fn preloaded_malloc_counter() -> Option<extern "C" fn() -> u64> {
    // SAFETY: dlsym with RTLD_DEFAULT and a NUL-terminated name.
    let p = unsafe { libc::dlsym(libc::RTLD_DEFAULT, c"bench_malloc_count".as_ptr()) };
    if p.is_null() {
        None
    } else {
        // SAFETY: the shim defines `uint64_t bench_malloc_count(void)`.
        Some(unsafe { std::mem::transmute::<*mut libc::c_void, extern "C" fn() -> u64>(p) })
    }
}

/// min, median, max of a sample.
pub fn min_med_max(xs: &[f64]) -> (f64, f64, f64) {
    let mut v = xs.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    let med = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (v[0], med, v[n - 1])
}

/// Least-squares slope of log(y) against log(x).
pub fn loglog_slope(xs: &[f64], ys: &[f64]) -> f64 {
    let lx: Vec<f64> = xs.iter().map(|x| x.ln()).collect();
    let ly: Vec<f64> = ys.iter().map(|y| y.ln()).collect();
    let n = lx.len() as f64;
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = lx.iter().map(|x| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

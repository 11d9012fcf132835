//! Shared pieces of the benchmark binaries (issue 6): loading an FMI 2.0 Co-Simulation FMU
//! through the `fmi` crate, the Real inputs/outputs of its modelDescription, a raw C-API
//! slave (for the calls the `fmi` crate does not wrap, e.g. fmi2SetRealInputDerivatives),
//! the LD_PRELOAD malloc counter and small statistics helpers; robust timing in [`timing`].

use std::ffi::CString;
use std::path::Path;
use std::time::Instant;

use fmi::fmi2::binding::{self, Fmi2Binding};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::{Causality, ScalarVariableElement, Variability};
use fmi::traits::FmiImport;

pub mod timing;

pub type Error = Box<dyn std::error::Error>;

/// Unzips and parses an FMU (through the fmi crate).
pub fn import(path: impl AsRef<Path>) -> Result<Fmi2Import, Error> {
    let path = path.as_ref();
    fmi::import::from_path::<Fmi2Import>(path)
        .map_err(|e| format!("{}: cannot import the FMU: {e}", path.display()).into())
}

/// A Real variable of the modelDescription.
#[derive(Clone, Debug)]
pub struct RealVar {
    pub name: String,
    pub vr: u32,
    pub start: Option<f64>,
}

/// Real variables of a causality, in modelDescription order.
pub fn real_vars(import: &Fmi2Import, causality: Causality) -> Vec<RealVar> {
    import
        .model_description()
        .get_model_variables()
        .filter(|v| v.causality == causality)
        .filter_map(|v| match &v.elem {
            ScalarVariableElement::Real(r) => Some(RealVar {
                name: v.name.clone(),
                vr: v.value_reference,
                start: r.start,
            }),
            _ => None,
        })
        .collect()
}

/// Real parameters and inputs that declare a start value and may be set before
/// initialization (not constant): what "set start values" writes back.
pub fn settable_real_starts(import: &Fmi2Import) -> (Vec<u32>, Vec<f64>) {
    let mut vrs = Vec::new();
    let mut vals = Vec::new();
    for v in import.model_description().get_model_variables() {
        if !matches!(v.causality, Causality::Parameter | Causality::Input) {
            continue;
        }
        if matches!(v.variability, Some(Variability::Constant)) {
            continue;
        }
        if let ScalarVariableElement::Real(r) = &v.elem
            && let Some(s) = r.start
        {
            vrs.push(v.value_reference);
            vals.push(s);
        }
    }
    (vrs, vals)
}

/// The Co-Simulation model identifier.
pub fn cs_identifier(import: &Fmi2Import) -> Result<String, Error> {
    Ok(import
        .model_description()
        .co_simulation
        .as_ref()
        .ok_or("the FMU does not support Co-Simulation")?
        .model_identifier
        .clone())
}

/// The default experiment's step size, if any.
pub fn default_step(import: &Fmi2Import) -> Option<f64> {
    import
        .model_description()
        .default_experiment
        .as_ref()
        .and_then(|d| d.step_size)
}

/// A Co-Simulation instance driven through the raw FMI 2.0 C functions of its shared
/// library (loaded by the fmi crate's binding). Used where the fmi crate 0.8 wraps no
/// method (fmi2SetRealInputDerivatives) and for the closed loop.
pub struct RawSlave {
    pub lib: Fmi2Binding,
    pub c: binding::fmi2Component,
    _callbacks: Box<fmi::fmi2::CallbackFunctions>,
}

fn check(status: binding::fmi2Status, what: &str) -> Result<(), Error> {
    if status == binding::fmi2Status_fmi2OK || status == binding::fmi2Status_fmi2Warning {
        Ok(())
    } else {
        Err(format!("{what} returned status {status}").into())
    }
}

impl RawSlave {
    pub fn instantiate(import: &Fmi2Import, name: &str) -> Result<Self, Error> {
        let id = cs_identifier(import)?;
        let lib = import.binding(&id)?;
        let callbacks = Box::<fmi::fmi2::CallbackFunctions>::default();
        let name = CString::new(name)?;
        let guid = CString::new(import.model_description().guid.as_bytes())?;
        let resources = CString::new(import.canonical_resource_path_string())?;
        // SAFETY: arguments are valid NUL-terminated strings and a callbacks struct that
        // lives as long as the instance (boxed, moved into the result).
        let c = unsafe {
            lib.fmi2Instantiate(
                name.as_ptr(),
                binding::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                resources.as_ptr(),
                &*callbacks as *const _ as *const binding::fmi2CallbackFunctions,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err(format!("fmi2Instantiate of {id} returned NULL").into());
        }
        Ok(Self {
            lib,
            c,
            _callbacks: callbacks,
        })
    }

    pub fn setup_and_enter(&mut self, t0: f64, stop: Option<f64>) -> Result<(), Error> {
        // SAFETY: valid component.
        unsafe {
            check(
                self.lib.fmi2SetupExperiment(
                    self.c,
                    0,
                    0.0,
                    t0,
                    stop.is_some() as i32,
                    stop.unwrap_or(0.0),
                ),
                "fmi2SetupExperiment",
            )?;
            check(
                self.lib.fmi2EnterInitializationMode(self.c),
                "fmi2EnterInitializationMode",
            )
        }
    }

    pub fn exit_init(&mut self) -> Result<(), Error> {
        // SAFETY: valid component.
        unsafe {
            check(
                self.lib.fmi2ExitInitializationMode(self.c),
                "fmi2ExitInitializationMode",
            )
        }
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], vals: &[f64]) -> Result<(), Error> {
        debug_assert_eq!(vrs.len(), vals.len());
        // SAFETY: slices of equal length.
        unsafe {
            check(
                self.lib
                    .fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_ptr()),
                "fmi2SetReal",
            )
        }
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], vals: &mut [f64]) -> Result<(), Error> {
        debug_assert_eq!(vrs.len(), vals.len());
        // SAFETY: slices of equal length.
        unsafe {
            check(
                self.lib
                    .fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), vals.as_mut_ptr()),
                "fmi2GetReal",
            )
        }
    }

    #[inline]
    pub fn set_input_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &[f64],
    ) -> Result<(), Error> {
        // SAFETY: slices of equal length.
        unsafe {
            check(
                self.lib.fmi2SetRealInputDerivatives(
                    self.c,
                    vrs.as_ptr(),
                    vrs.len(),
                    orders.as_ptr(),
                    vals.as_ptr(),
                ),
                "fmi2SetRealInputDerivatives",
            )
        }
    }

    #[inline]
    pub fn get_output_derivatives(
        &mut self,
        vrs: &[u32],
        orders: &[i32],
        vals: &mut [f64],
    ) -> Result<(), Error> {
        // SAFETY: slices of equal length.
        unsafe {
            check(
                self.lib.fmi2GetRealOutputDerivatives(
                    self.c,
                    vrs.as_ptr(),
                    vrs.len(),
                    orders.as_ptr(),
                    vals.as_mut_ptr(),
                ),
                "fmi2GetRealOutputDerivatives",
            )
        }
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), Error> {
        // SAFETY: valid component.
        unsafe { check(self.lib.fmi2DoStep(self.c, t, h, 1), "fmi2DoStep") }
    }
}

impl Drop for RawSlave {
    fn drop(&mut self) {
        // SAFETY: the component came from fmi2Instantiate of this library.
        unsafe {
            self.lib.fmi2Terminate(self.c);
            self.lib.fmi2FreeInstance(self.c);
        }
    }
}

/// The closed loop of semantics section 4 over a controller and a plant FMU through their C APIs
/// (Gauss-Seidel, controller first, u as a ramp through fmi2SetRealInputDerivatives, or held):
/// the controller's inputs x[1..n], y are the plant's outputs of the same names.
pub struct ClosedLoop {
    pub ctrl: RawSlave,
    pub plant: RawSlave,
    pub c_in: Vec<u32>,
    pub c_u: [u32; 1],
    pub p_u: [u32; 1],
    pub p_out: Vec<u32>,
    pub c_ec: [u32; 1],
    pub buf: Vec<f64>,
}

impl ClosedLoop {
    /// Both instances initialized at t = 0 with their default start values.
    pub fn new(ci: &Fmi2Import, pi: &Fmi2Import, n: usize) -> Result<Self, Error> {
        let xs: Vec<String> = (1..=n).map(|i| format!("x[{i}]")).collect();
        let mut c_in_names = xs.clone();
        c_in_names.push("y".into());
        let c_in = vrs_by_name(ci, &c_in_names)?;
        let c_u = [vrs_by_name(ci, &["u".into()])?[0]];
        let c_ec = [vrs_by_name(ci, &["eventCount".into()])?[0]];
        let p_u = [vrs_by_name(pi, &["u".into()])?[0]];
        let p_out = vrs_by_name(pi, &c_in_names)?;
        let mut plant = RawSlave::instantiate(pi, "plant")?;
        let mut ctrl = RawSlave::instantiate(ci, "controller")?;
        plant.setup_and_enter(0.0, None)?;
        plant.exit_init()?;
        let mut buf = vec![0.0; n + 1];
        plant.get_real(&p_out, &mut buf)?;
        ctrl.setup_and_enter(0.0, None)?;
        ctrl.set_real(&c_in, &buf)?;
        ctrl.exit_init()?;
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
        let mut u0 = [0.0];
        let mut u1 = [0.0];
        self.ctrl.set_real(&self.c_in, &self.buf)?;
        self.ctrl.get_real(&self.c_u, &mut u0)?;
        self.ctrl.do_step(t, h)?;
        self.ctrl.get_real(&self.c_u, &mut u1)?;
        self.plant.set_real(&self.p_u, &u0)?;
        if derivative {
            self.plant
                .set_input_derivatives(&self.p_u, &[1], &[(u1[0] - u0[0]) / h])?;
        }
        self.plant.do_step(t, h)?;
        self.plant.get_real(&self.p_out, &mut self.buf)?;
        Ok(())
    }

    /// The same step with the controller's and the plant's calls timed apart.
    pub fn step_split(&mut self, t: f64, h: f64, derivative: bool) -> Result<(u64, u64), Error> {
        let mut u0 = [0.0];
        let mut u1 = [0.0];
        let a = Instant::now();
        self.ctrl.set_real(&self.c_in, &self.buf)?;
        self.ctrl.get_real(&self.c_u, &mut u0)?;
        self.ctrl.do_step(t, h)?;
        self.ctrl.get_real(&self.c_u, &mut u1)?;
        let b = Instant::now();
        self.plant.set_real(&self.p_u, &u0)?;
        if derivative {
            self.plant
                .set_input_derivatives(&self.p_u, &[1], &[(u1[0] - u0[0]) / h])?;
        }
        self.plant.do_step(t, h)?;
        self.plant.get_real(&self.p_out, &mut self.buf)?;
        let c = Instant::now();
        Ok(((b - a).as_nanos() as u64, (c - b).as_nanos() as u64))
    }

    pub fn event_count(&mut self) -> i32 {
        let mut v = [0i32];
        // SAFETY: valid component, one value reference.
        unsafe {
            self.ctrl
                .lib
                .fmi2GetInteger(self.ctrl.c, self.c_ec.as_ptr(), 1, v.as_mut_ptr());
        }
        v[0]
    }
}

/// Value references of the named variables (panics with the name when one is missing).
pub fn vrs_by_name(import: &Fmi2Import, names: &[String]) -> Result<Vec<u32>, Error> {
    let md = import.model_description();
    names
        .iter()
        .map(|n| {
            md.model_variable_by_name(n)
                .map(|v| v.value_reference)
                .map_err(|_| format!("{}: no variable {n}", md.model_name).into())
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

//! `etsmc_cosim`: the native co-simulation runner as a Python module (PyO3, stable ABI of
//! CPython >= 3.11). The wrapper `python/etsmc_tools/native.py` is what the tools call.
//!
//! ```python
//! r = etsmc_cosim.Runner("dist/etsmc.fmu", "dist/lti_plant.fmu")
//! out = r.run(json.dumps({"h": 1e-3, "steps": 30000, "connections": [...], "record": [...]}))
//! # {"status": "ok" | "error", "error": str, "steps": int, "signals": {name: bytes},
//! #  "summaries": {name: float}}
//! ```
//!
//! A refused configuration raises ValueError; an FMU error during the run is a result with
//! status "error". Signals are float64 arrays in native byte order (`numpy.frombuffer`).

use std::sync::Mutex;

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// A controller FMU and a plant FMU, imported once; instances are made on the first run and
/// reused through fmi2Reset. Usable from any thread (a Dask worker loads in one thread and
/// runs tasks in another); concurrent runs on one Runner wait for each other.
#[pyclass]
struct Runner {
    inner: Mutex<cosim::Runner>,
}

impl Runner {
    fn lock(&self) -> std::sync::MutexGuard<'_, cosim::Runner> {
        // a panic in a run cannot leave the runner half-updated in a way a later run trusts:
        // every run resets or re-instantiates first
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl Runner {
    #[new]
    fn new(controller_fmu: &str, plant_fmu: &str) -> PyResult<Self> {
        cosim::Runner::new(controller_fmu, plant_fmu)
            .map(|r| Self {
                inner: Mutex::new(r),
            })
            .map_err(PyValueError::new_err)
    }

    /// Runs one configuration (a JSON string); see the module documentation. The GIL is
    /// released while the loop runs.
    fn run<'py>(&self, py: Python<'py>, config: &str) -> PyResult<Bound<'py, PyDict>> {
        let exp = cosim::Experiment::from_json(config).map_err(PyValueError::new_err)?;
        let out = py
            .detach(|| self.lock().run(&exp))
            .map_err(PyValueError::new_err)?;
        let d = PyDict::new(py);
        d.set_item("status", if out.error.is_none() { "ok" } else { "error" })?;
        d.set_item("error", out.error.unwrap_or_default())?;
        d.set_item("steps", out.steps)?;
        let signals = PyDict::new(py);
        for (name, v) in &out.signals {
            let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_ne_bytes()).collect();
            signals.set_item(name, PyBytes::new(py, &bytes))?;
        }
        d.set_item("signals", signals)?;
        let summaries = PyDict::new(py);
        for (name, v) in &out.summaries {
            summaries.set_item(name, *v)?;
        }
        d.set_item("summaries", summaries)?;
        Ok(d)
    }

    /// Instances made, resets done and runs so far: {"instantiations", "resets", "runs"}.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let s = self.lock().stats;
        d.set_item("instantiations", s.instantiations)?;
        d.set_item("resets", s.resets)?;
        d.set_item("runs", s.runs)?;
        Ok(d)
    }
}

#[pymodule]
fn etsmc_cosim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Runner>()?;
    Ok(())
}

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
//!
//! The Model Exchange loop (both FMUs integrated together by CVODE, `cosim::me_runner`):
//!
//! ```python
//! r = etsmc_cosim.MeRunner("dist/etsmc.fmu", "dist/lti_plant.fmu")
//! out = r.run(json.dumps({"stop_time": 30.0, "rtol": 1e-10, "output_interval": 1e-3,
//!                         "connections": [...], "record": [...]}))
//! # {"status", "error", "terminated": bool, "time": bytes (float64), "kind": bytes (uint8),
//! #  "signals": {name: bytes}, "stats": {"steps", "rhs", "roots", "time_events", ...}}
//! ```

use std::sync::{Mutex, MutexGuard};

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

/// A runner's lock. A panic in a run cannot leave the runner half-updated in a way a later
/// run trusts: every run resets or re-instantiates first.
fn locked<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

/// A dictionary of fields of `s` under their own names: `{"a": s.a, "b": s.b}` for
/// `counters!(py, s: a, b)`.
macro_rules! counters {
    ($py:expr, $s:ident: $($field:ident),*) => {{
        let d = PyDict::new($py);
        $( d.set_item(stringify!($field), $s.$field)?; )*
        d
    }};
}

/// A run's result dictionary, with "status" ("ok" or "error") and "error" ("" when none).
fn outcome(py: Python<'_>, error: Option<String>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("status", if error.is_none() { "ok" } else { "error" })?;
    d.set_item("error", error.unwrap_or_default())?;
    Ok(d)
}

/// `runner_class! { Name(cosim runner, its experiment) |py, d, out| { fill d } methods }`: a
/// Python class over a runner of the `cosim` crate, made from the controller's and the
/// plant's FMU paths (a refusal is a ValueError), whose `run(config)` parses the JSON
/// configuration, runs it with the GIL released and returns the result dictionary `d`
/// ([`outcome`], then what the block adds from the run's output `out`).
macro_rules! runner_class {
    (
        $(#[$doc:meta])*
        $name:ident($runner:ty, $experiment:ty) |$py:ident, $d:ident, $out:ident| { $($fill:tt)* }
        $($methods:tt)*
    ) => {
        $(#[$doc])*
        #[pyclass]
        struct $name {
            inner: Mutex<$runner>,
        }

        #[pymethods]
        impl $name {
            #[new]
            fn new(controller_fmu: &str, plant_fmu: &str) -> PyResult<Self> {
                let runner =
                    <$runner>::new(controller_fmu, plant_fmu).map_err(PyValueError::new_err)?;
                Ok(Self {
                    inner: Mutex::new(runner),
                })
            }

            /// Runs one configuration (a JSON string); see the module documentation. The GIL
            /// is released while the loop runs.
            fn run<'py>(&self, $py: Python<'py>, config: &str) -> PyResult<Bound<'py, PyDict>> {
                let exp = <$experiment>::from_json(config).map_err(PyValueError::new_err)?;
                let $out = $py
                    .detach(|| locked(&self.inner).run(&exp))
                    .map_err(PyValueError::new_err)?;
                let $d = outcome($py, $out.error)?;
                $($fill)*
                Ok($d)
            }

            $($methods)*
        }
    };
}

/// The signals of a run as {name: bytes of float64}.
fn signal_dict<'py>(
    py: Python<'py>,
    signals: &[(String, Vec<f64>)],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, v) in signals {
        d.set_item(name, PyBytes::new(py, &f64_bytes(v)))?;
    }
    Ok(d)
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_ne_bytes()).collect()
}

runner_class! {
    /// A controller FMU and a plant FMU, imported once; instances are made on the first run and
    /// reused through fmi2Reset. Usable from any thread (a Dask worker loads in one thread and
    /// runs tasks in another); concurrent runs on one Runner wait for each other.
    Runner(cosim::Runner, cosim::Experiment) |py, d, out| {
        d.set_item("steps", out.steps)?;
        d.set_item("signals", signal_dict(py, &out.signals)?)?;
        let summaries = PyDict::new(py);
        for (name, v) in &out.summaries {
            summaries.set_item(name, *v)?;
        }
        d.set_item("summaries", summaries)?;
    }

    /// Instances made, resets done and runs so far: {"instantiations", "resets", "runs"}.
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = locked(&self.inner).stats;
        Ok(counters!(py, s: instantiations, resets, runs))
    }
}

runner_class! {
    /// A controller FMU and a plant FMU imported for Model Exchange, run in one ODE by CVODE;
    /// instances are made on the first run and reused through fmi2Reset. Usable from any thread;
    /// concurrent runs on one MeRunner wait for each other.
    MeRunner(cosim::MeRunner, cosim::MeExperiment) |py, d, out| {
        d.set_item("terminated", out.terminated)?;
        d.set_item("time", PyBytes::new(py, &f64_bytes(&out.time)))?;
        d.set_item("kind", PyBytes::new(py, &out.kind))?;
        d.set_item("signals", signal_dict(py, &out.signals)?)?;
        let s = out.stats;
        let stats = counters!(
            py,
            s: steps,
            rhs,
            roots,
            time_events,
            state_events,
            step_events,
            max_iterations
        );
        d.set_item("stats", stats)?;
    }
}

#[pymodule]
fn etsmc_cosim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Runner>()?;
    m.add_class::<MeRunner>()?;
    Ok(())
}

//! The parameter rules of both FMUs, written here from docs/behaviour.md ("Rejected values are
//! never stored") and semantics section 1, independently of `src/controller/parameters.rs`
//! and `src/plant/params.rs`: the abuse harnesses predict with them exactly when
//! `fmi2ExitInitializationMode` and the initial unknowns read in initialization mode
//! (computed lazily from the parameters set so far) must return fmi2Error.

use std::collections::HashMap;

use nalgebra::{DMatrix, DVector};

use crate::Which;

/// Parameter values by name (Real and Integer parameters, as f64).
pub type Values = HashMap<String, f64>;

fn vector(v: &Values, name: &str, n: usize) -> DVector<f64> {
    DVector::from_iterator(n, (1..=n).map(|i| v[&format!("{name}[{i}]")]))
}

fn matrix(v: &Values, n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, j| v[&format!("A[{},{}]", i + 1, j + 1)])
}

fn dimension(v: &Values) -> usize {
    (1..)
        .take_while(|i| v.contains_key(&format!("B[{i}]")))
        .count()
}

/// The first rule the values break, or None if the FMU can initialize with them.
pub fn broken(which: Which, v: &Values) -> Option<String> {
    match which {
        Which::Etsmc => controller(v),
        Which::Plant => plant(v),
    }
}

/// Whether a tunable change that sets parameter `name` to the non-finite `x` must be refused
/// whatever the other parameters are: every non-finite value, except an actuator limit that
/// is no limit (uMin = -inf, uMax = +inf, docs/semantics.md section 11).
pub fn non_finite_refused(name: &str, x: f64) -> bool {
    match name {
        "uMin" => x != f64::NEG_INFINITY,
        "uMax" => x != f64::INFINITY,
        _ => true,
    }
}

fn plant(v: &Values) -> Option<String> {
    // Every value finite (A, B, C, x0 and the disturbance).
    v.iter()
        .find(|(_, x)| !x.is_finite())
        .map(|(k, x)| format!("{k} = {x} must be finite"))
}

fn controller(v: &Values) -> Option<String> {
    let n = dimension(v);
    let real = |k: &str| v[k];
    // The actuator limits may be infinite (none), not NaN (docs/semantics.md section 11).
    let is_limit = |k: &str| k == "uMin" || k == "uMax";
    if let Some((k, x)) = v
        .iter()
        .filter(|(k, _)| k.as_str() != "trigger" && k.as_str() != "startOnSurface")
        .find(|(k, x)| {
            if is_limit(k) {
                x.is_nan()
            } else {
                !x.is_finite()
            }
        })
    {
        return Some(format!("{k} = {x} must be finite"));
    }
    let (a, b, c) = (matrix(v, n), vector(v, "B", n), vector(v, "C", n));
    let lambda = real("lambda");
    // Relative degree one: CB non-zero and not a rounding residue of orthogonal C and B.
    let cb = c.dot(&b);
    if !(cb.is_finite() && cb.abs() > 8.0 * f64::EPSILON * c.norm() * b.norm()) {
        return Some(format!("CB = {cb} must be usable as a gain"));
    }
    let norm_a = a.clone().svd(false, false).singular_values.max();
    if norm_a <= 0.0 || norm_a.is_nan() {
        return Some("||A|| must be > 0".into());
    }
    for k in ["epsilon", "rho", "gamma", "theta", "estimatorTolerance"] {
        if real(k) <= 0.0 {
            return Some(format!("{k} must be > 0"));
        }
    }
    for k in ["beta", "K", "samplePeriod", "tauMin"] {
        if real(k) < 0.0 {
            return Some(format!("{k} must be >= 0"));
        }
    }
    if real("uMin") >= real("uMax") {
        return Some("uMin must be < uMax".into());
    }
    // The constants of semantics section 1 must be finite.
    let ca = a.tr_mul(&c);
    let kx = a.tr_mul(&ca) + &ca * lambda;
    let sx = &ca + &c * lambda;
    let norm_c = c.norm();
    let derived = [
        ca.dot(&b) + lambda * cb,
        norm_a,
        norm_c,
        norm_a * norm_a + lambda.abs() * norm_a,
        norm_a + lambda.abs() * norm_c,
        real("gamma") / norm_a,
    ];
    if !derived
        .iter()
        .chain(ca.iter())
        .chain(kx.iter())
        .chain(sx.iter())
        .all(|x| x.is_finite())
    {
        return Some("the constants of semantics section 1 overflow".into());
    }
    None
}

/// Model Exchange only (docs/model-exchange.md, "tauMin"): the dwell that makes a trigger non-Zeno.
pub fn refused_dwell(v: &Values) -> Option<&'static str> {
    let trigger = v["trigger"];
    if (trigger == 3.0 || trigger == 4.0) && v["tauMin"] == 0.0 {
        Some("tauMin = 0")
    } else if trigger == 1.0 && v["samplePeriod"] == 0.0 {
        Some("samplePeriod = 0")
    } else {
        None
    }
}

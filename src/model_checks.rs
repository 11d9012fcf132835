//! The checks the controller's and the plant's parameters share (semantics sections 1, 5, 6):
//! the dimensions of the model `x' = A x + B (u + d)`, `y = C x` (eq. (1)) and finite values.
//! Each gives the first broken rule as the parameter's FMI name and a sentence naming it.

use nalgebra::{DMatrix, DVector};

/// A broken rule: the parameter's FMI name and a sentence that names it and the rule.
pub(crate) type BrokenRule = (&'static str, String);

/// `A` square, n x n with n >= 1, and each of `vectors` (name, length) of length n.
pub(crate) fn dimensions(
    a: &DMatrix<f64>,
    vectors: &[(&'static str, usize)],
) -> Result<(), BrokenRule> {
    let n = a.nrows();
    if n == 0 {
        return Err((
            "A",
            "A is empty: the state dimension n must be at least 1".into(),
        ));
    }
    if a.ncols() != n {
        return Err((
            "A",
            format!("A is {n} x {}: it must be square (n x n)", a.ncols()),
        ));
    }
    match vectors.iter().find(|(_, len)| *len != n) {
        Some(&(name, len)) => Err((
            name,
            format!("{name} has {len} entries: it must have n = {n} (one per state)"),
        )),
        None => Ok(()),
    }
}

/// Every entry of `A` and of `vectors` finite; the first that is not (row by row), located
/// from 1.
pub(crate) fn finite_entries(
    a: &DMatrix<f64>,
    vectors: &[(&'static str, &DVector<f64>)],
) -> Result<(), BrokenRule> {
    for i in 0..a.nrows() {
        if let Some((j, v)) = a.row(i).iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(("A", format!("A[{},{}] = {v} must be finite", i + 1, j + 1)));
        }
    }
    for &(name, vector) in vectors {
        if let Some((i, v)) = vector.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err((name, format!("{name}[{}] = {v} must be finite", i + 1)));
        }
    }
    Ok(())
}

/// Each of `scalars` (name, value) keeps a rule: the first for which `breaks` holds is
/// reported as "{name} = {value} {rule}".
pub(crate) fn each_scalar(
    scalars: &[(&'static str, f64)],
    breaks: impl Fn(f64) -> bool,
    rule: &str,
) -> Result<(), BrokenRule> {
    match scalars.iter().find(|(_, v)| breaks(*v)) {
        Some(&(name, v)) => Err((name, format!("{name} = {v} {rule}"))),
        None => Ok(()),
    }
}

/// Every one of `scalars` (name, value) finite.
pub(crate) fn finite_scalars(scalars: &[(&'static str, f64)]) -> Result<(), BrokenRule> {
    each_scalar(scalars, |v| !v.is_finite(), "must be finite")
}

//! The check of input values (semantics section 7).

/// Rejects a non-finite input value.
#[inline]
pub fn finite_input(value: f64) -> Result<f64, String> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(not_finite(value))
    }
}

/// The error of [`finite_input`], kept out of the hot path.
#[cold]
#[inline(never)]
fn not_finite(value: f64) -> String {
    format!("input value {value} is not finite")
}

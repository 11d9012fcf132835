//! Exact discretization of the plant over one communication step, via the matrix
//! exponential of an augmented system, and a small cache of it per step size.
//!
//! Augmented state (n + 5): `z = [x; u; u_dot; s; c; k]` with `s = a sin(w t + phi)`,
//! `c = a cos(w t + phi)`, `k = offset + dIn`:
//!
//! ```text
//! x'     = A x + B (u + s + k)
//! u'     = u_dot,   u_dot' = 0
//! s'     = w c,     c'     = -w s
//! k'     = 0
//! ```
//!
//! so `z(t + h) = expm(M h) z(t)` exactly for a ramp control, a held `dIn` and the
//! sinusoid. The amplitude `a` is carried in the state, so `M` depends only on `A`, `B`
//! and `w`. Only the top n rows of the exponential are kept: `Phi` (n x n, acting on x)
//! and `G` (n x 5, acting on `[u0, u_dot, s(t), c(t), k]`).

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

/// Number of exogenous augmented states: u, u_dot, s, c, k.
pub(crate) const EXO: usize = 5;

/// How many distinct step sizes are remembered.
const CAPACITY: usize = 4;

/// The largest 1-norm of `M h` handed to nalgebra's `exp`. Its scaling-and-squaring chooses
/// the number of squarings from a norm of `|M h|^27`, which overflows for norms above about
/// 1e11 and then asks for an unbounded number of squarings (a step that never returns). Above
/// this norm we scale by 2^-s ourselves and square s times: at most about 1100 squarings for
/// any finite norm.
const EXP_NORM_LIMIT: f64 = 1e10;

/// The generator `M` of the augmented system (unscaled by h).
pub(crate) fn augmented_generator(a: &DMatrix<f64>, b: &DVector<f64>, w: f64) -> DMatrix<f64> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + EXO, n + EXO);
    m.view_mut((0, 0), (n, n)).copy_from(a);
    for i in 0..n {
        m[(i, n)] = b[i]; // u
        m[(i, n + 2)] = b[i]; // s = a sin(.)
        m[(i, n + 4)] = b[i]; // k = offset + dIn
    }
    m[(n, n + 1)] = 1.0; // u' = u_dot
    m[(n + 2, n + 3)] = w; // s' = w c
    m[(n + 3, n + 2)] = -w; // c' = -w s
    m
}

/// `Phi` and `G` for one step size, row-major.
#[derive(Debug)]
struct Entry {
    h_bits: u64,
    phi: Vec<f64>,
    g: Vec<f64>,
}

/// `expm(m)` by scaling and squaring around nalgebra's Pade approximant; `None` when it
/// cannot be computed in double precision: the result is not finite, or our scaling would
/// flush a nonzero entry of `m` to zero (or a subnormal), losing it.
fn bounded_exp(m: DMatrix<f64>) -> Option<DMatrix<f64>> {
    let norm = m.column_iter().map(|c| c.lp_norm(1)).fold(0.0, f64::max);
    if !norm.is_finite() {
        return None;
    }
    let squarings = if norm > EXP_NORM_LIMIT {
        libm::log2(norm / EXP_NORM_LIMIT).ceil() as i32
    } else {
        0
    };
    let scale = 2f64.powi(-squarings);
    if m.iter()
        .any(|&v| v != 0.0 && (v * scale).abs() < f64::MIN_POSITIVE)
    {
        return None;
    }
    let mut e = (m * scale).exp();
    for _ in 0..squarings {
        e = &e * &e;
        if !e.iter().all(|v| v.is_finite()) {
            return None;
        }
    }
    e.iter().all(|v| v.is_finite()).then_some(e)
}

impl Entry {
    fn new(generator: &DMatrix<f64>, h: f64) -> Result<Self, String> {
        let n = generator.nrows() - EXO;
        let e = bounded_exp(generator * h).ok_or_else(|| {
            format!(
                "the exact discretization over h = {h} cannot be computed in double precision \
                 (A h is too large or too badly scaled)"
            )
        })?;
        let mut phi = Vec::with_capacity(n * n);
        let mut g = Vec::with_capacity(n * EXO);
        for i in 0..n {
            phi.extend((0..n).map(|j| e[(i, j)]));
            g.extend((n..n + EXO).map(|j| e[(i, j)]));
        }
        Ok(Self {
            h_bits: h.to_bits(),
            phi,
            g,
        })
    }
}

/// The last few distinct discretizations, most recently used first. Entries are shared, so
/// a copy of the cache (`clone_from`) copies pointers into its own buffer.
#[derive(Debug, Default)]
pub(crate) struct DiscretizationCache {
    entries: Vec<Arc<Entry>>,
}

impl Clone for DiscretizationCache {
    fn clone(&self) -> Self {
        let mut copy = Self::new();
        copy.clone_from(self);
        copy
    }

    fn clone_from(&mut self, source: &Self) {
        let same = self.entries.len() == source.entries.len()
            && self
                .entries
                .iter()
                .zip(&source.entries)
                .all(|(a, b)| Arc::ptr_eq(a, b));
        if !same {
            self.entries.clone_from(&source.entries);
        }
    }
}

impl DiscretizationCache {
    pub(crate) fn new() -> Self {
        Self {
            entries: Vec::with_capacity(CAPACITY),
        }
    }

    /// Forgets everything (the generator changed).
    pub(crate) fn clear(&mut self) {
        self.entries.clear();
    }

    /// `(Phi, G)` for step `h`, row-major (n x n and n x 5). A hit allocates nothing; an
    /// error (nothing cached) when the discretization is not finite.
    pub(crate) fn get(
        &mut self,
        generator: &DMatrix<f64>,
        h: f64,
    ) -> Result<(&[f64], &[f64]), String> {
        let bits = h.to_bits();
        match self.entries.iter().position(|e| e.h_bits == bits) {
            Some(i) => self.entries[..=i].rotate_right(1),
            None => {
                let entry = Arc::new(Entry::new(generator, h)?);
                if self.entries.len() < CAPACITY {
                    self.entries.push(entry);
                } else {
                    // Replace the least recently used slot (the last one).
                    let last = self.entries.len() - 1;
                    self.entries[last] = entry;
                }
                self.entries.rotate_right(1);
            }
        }
        let front = &self.entries[0];
        Ok((&front.phi, &front.g))
    }

    /// Number of cached step sizes (for tests and diagnostics).
    pub(crate) fn len(&self) -> usize {
        self.entries.len()
    }
}

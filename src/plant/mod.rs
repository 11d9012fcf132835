//! The LTI plant core (semantics section 6).
//!
//! `x' = A x + B (u + d)`, `y = C x`, `d(t) = a sin(w t + phi) + offset + dIn`. Each
//! communication step `[t, t + h]` is integrated exactly for a control ramp
//! `u(s) = u0 + u_dot (s - t)` (`u_dot = 0`: zero-order hold) and a held `dIn`, with the
//! matrix exponential of an augmented system (module `discretize`), cached per step size.
//! A fixed-step run computes the exponential once and allocates nothing per step after it.

mod discretize;
mod params;
mod state;

pub use params::{PlantParameterError, PlantParameters};

use std::sync::Arc;

use discretize::{DiscretizationCache, EXO, augmented_generator};
use nalgebra::DMatrix;

/// The plant: parameters, state x at the current time, and the discretization cache.
///
/// What a step does not change is shared (`Arc`), and `clone_from` reuses the state
/// vectors, so a copy (as the FMI layer takes for a change of tunables) allocates nothing.
#[derive(Debug)]
pub struct Plant {
    params: Arc<PlantParameters>,
    /// Current state (at `t`).
    x: Vec<f64>,
    /// Scratch for the next state, so a step allocates nothing.
    x_next: Vec<f64>,
    /// Time x refers to.
    t: f64,
    /// `C A` as a row, for y'.
    ca: Vec<f64>,
    /// `C B`.
    cb: f64,
    /// Generator of the augmented system (depends on A, B and dFrequency).
    generator: Arc<DMatrix<f64>>,
    cache: DiscretizationCache,
}

crate::clone_sharing!(Plant {
    shared: [params, generator],
    copied: [t, cb],
    cloned: [x, x_next, ca, cache]
});

impl Plant {
    /// A plant with `x = x0` at `t0`, after validating `params`.
    pub fn new(params: PlantParameters, t0: f64) -> Result<Self, PlantParameterError> {
        params.validate()?;
        let n = params.n();
        let ca = (params.model.c.transpose() * &params.model.a)
            .iter()
            .copied()
            .collect();
        let cb = params.model.c.dot(&params.model.b);
        let generator = augmented_generator(&params.model.a, &params.model.b, params.d_frequency);
        Ok(Self {
            x: params.x0.iter().copied().collect(),
            x_next: vec![0.0; n],
            t: t0,
            ca,
            cb,
            generator: Arc::new(generator),
            cache: DiscretizationCache::new(),
            params: Arc::new(params),
        })
    }

    /// The parameters the plant was built with (disturbance ones as last set).
    pub fn params(&self) -> &PlantParameters {
        &self.params
    }

    /// State dimension n.
    pub fn n(&self) -> usize {
        self.x.len()
    }

    /// The time `x()` and `y()` refer to: `t0`, then `t + h` of the last step.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Exact step over `[t, t + h]` for `u(s) = u0 + u_dot (s - t)` and a held `d_in`;
    /// afterwards `x()`, `y()` and `time()` are at `t + h`.
    ///
    /// The caller (the FMU adapter) checks that the inputs are finite and `h > 0`. The
    /// step fails, and changes nothing, only when the exact discretization over `h` is not
    /// finite (`A h` too large). The sinusoid is evaluated at `t` and propagated exactly,
    /// so results do not drift with t. No heap allocation when `h` is cached.
    pub fn step(&mut self, t: f64, h: f64, u0: f64, u_dot: f64, d_in: f64) -> Result<(), String> {
        let p = &self.params;
        let arg = p.d_frequency * t + p.d_phase;
        let v: [f64; EXO] = [
            u0,
            u_dot,
            p.d_amplitude * libm::sin(arg),
            p.d_amplitude * libm::cos(arg),
            p.d_offset + d_in,
        ];
        let n = self.x.len();
        let (phi, g) = self.cache.get(&self.generator, h)?;
        for (i, out) in self.x_next.iter_mut().enumerate() {
            let phi_row = &phi[i * n..(i + 1) * n];
            let g_row = &g[i * EXO..(i + 1) * EXO];
            let mut acc = 0.0;
            for (pij, xj) in phi_row.iter().zip(&self.x) {
                acc += pij * xj;
            }
            for (gij, vj) in g_row.iter().zip(&v) {
                acc += gij * vj;
            }
            *out = acc;
        }
        std::mem::swap(&mut self.x, &mut self.x_next);
        self.t = t + h;
        Ok(())
    }

    /// Current state.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// Current output `C x`.
    pub fn y(&self) -> f64 {
        self.params
            .model
            .c
            .iter()
            .zip(&self.x)
            .map(|(c, x)| c * x)
            .sum()
    }

    /// The disturbance actually applied at time t: `a sin(w t + phi) + offset + d_in`.
    pub fn disturbance(&self, t: f64, d_in: f64) -> f64 {
        let p = &self.params;
        p.d_amplitude * libm::sin(p.d_frequency * t + p.d_phase) + p.d_offset + d_in
    }

    /// `x' = A x + B (u + d(t))` at the current state, written to `out` (length n).
    ///
    /// # Panics
    /// If `out.len() != n`.
    pub fn x_dot_into(&self, t: f64, u: f64, d_in: f64, out: &mut [f64]) {
        assert_eq!(
            out.len(),
            self.x.len(),
            "x_dot_into: output length must be n"
        );
        let f = u + self.disturbance(t, d_in);
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.x_dot_row(i, f);
        }
    }

    /// Row `i` of `A x + B f`, summed as [`Plant::x_dot_component`] sums it.
    fn x_dot_row(&self, i: usize, f: f64) -> f64 {
        let a = &self.params.model.a;
        let mut acc = self.params.model.b[i] * f;
        for (j, xj) in self.x.iter().enumerate() {
            acc += a[(i, j)] * xj;
        }
        acc
    }

    /// Component `i` of `x' = A x + B (u + d(t))` (O(n), no allocation).
    pub fn x_dot_component(&self, t: f64, u: f64, d_in: f64, i: usize) -> f64 {
        self.x_dot_row(i, u + self.disturbance(t, d_in))
    }

    /// `y' = C A x + C B (u + d(t))` at the current state.
    pub fn y_dot(&self, t: f64, u: f64, d_in: f64) -> f64 {
        let cax: f64 = self.ca.iter().zip(&self.x).map(|(c, x)| c * x).sum();
        cax + self.cb * (u + self.disturbance(t, d_in))
    }

    /// Overwrites the state (the time is unchanged).
    ///
    /// # Panics
    /// If `x.len() != n`.
    pub fn set_state(&mut self, x: &[f64]) {
        assert_eq!(x.len(), self.x.len(), "set_state: state length must be n");
        self.x.copy_from_slice(x);
    }

    /// Changes the disturbance parameters (`dAmplitude`, `dFrequency`, `dPhase`,
    /// `dOffset`), e.g. when they are tuned between steps. A new frequency drops the
    /// cached discretizations. Nothing changes on error.
    pub fn set_disturbance(
        &mut self,
        amplitude: f64,
        frequency: f64,
        phase: f64,
        offset: f64,
    ) -> Result<(), PlantParameterError> {
        let mut p = (*self.params).clone();
        p.d_amplitude = amplitude;
        p.d_frequency = frequency;
        p.d_phase = phase;
        p.d_offset = offset;
        p.validate()?;
        self.apply_disturbance(amplitude, frequency, phase, offset);
        Ok(())
    }

    /// Sets already-validated disturbance parameters.
    fn apply_disturbance(&mut self, amplitude: f64, frequency: f64, phase: f64, offset: f64) {
        if frequency.to_bits() != self.params.d_frequency.to_bits() {
            self.generator = Arc::new(augmented_generator(
                &self.params.model.a,
                &self.params.model.b,
                frequency,
            ));
            self.cache.clear();
        }
        let p = Arc::make_mut(&mut self.params);
        p.d_amplitude = amplitude;
        p.d_frequency = frequency;
        p.d_phase = phase;
        p.d_offset = offset;
    }

    /// Number of step sizes currently cached (at most 4).
    pub fn cached_step_sizes(&self) -> usize {
        self.cache.len()
    }
}

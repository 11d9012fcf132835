//! The plant against scipy: `x(t) = expm(M t) z(0)` in one shot (no stepping) from
//! `scipy.linalg.expm` (scipy 1.17.1, numpy float64), for the Section V-A plant with
//! u = 0.3 - 0.2 t, d = 0.5 sin(10 t + 0.3) + 0.1 (dOffset) + 0.05 (dIn).
//!
//! Generator (Python):
//! ```text
//! import numpy as np; from scipy.linalg import expm
//! def ref(A, B, x0, u0, ud, a, w, phi, k, times):
//!     A = np.array(A, float); B = np.array(B, float); n = len(B)
//!     M = np.zeros((n+5, n+5))
//!     M[:n,:n] = A; M[:n,n] = B; M[:n,n+2] = B; M[:n,n+4] = B
//!     M[n,n+1] = 1.0; M[n+2,n+3] = w; M[n+3,n+2] = -w
//!     z0 = np.concatenate([x0, [u0, ud, a*np.sin(phi), a*np.cos(phi), k]])
//!     return [expm(M*t) @ z0 for t in times]
//! ref([[0,0.5],[-15,-0.5]], B, [1.0, 0.0], 0.3, -0.2, 0.5, 10.0, 0.3, 0.1+0.05,
//!     [0.5, 1.0, 2.0, 5.0, 10.0])   # B = [0, 0.02] and [0, 2]
//! ```

use etsmc::plant::{Plant, PlantParameters};

const TIMES: [f64; 5] = [0.5, 1.0, 2.0, 5.0, 10.0];
const B_PAPER: [[f64; 2]; 5] = [
    [0.26133825749520234, -4.7482484901321005],
    [-0.6832374144819038, -1.7247910258703354],
    [0.36855400242988, 2.4577458318849725],
    [0.15996584273448136, -1.3825596502868094],
    [-0.03982910717080511, -0.3819777741843161],
];
const B_STRONG: [[f64; 2]; 5] = [
    [0.32234872185703434, -4.5676242849080735],
    [-0.5948232600835697, -1.7248413813539076],
    [0.33716015947268685, 2.321013838967547],
    [0.08617206634342814, -1.4423057622282986],
    [-0.23754342284569321, -0.5251425673808048],
];

fn params(b1: f64) -> PlantParameters {
    let mut p = PlantParameters::section_va(2);
    p.model.b[1] = b1;
    p.d_phase = 0.3;
    p.d_offset = 0.1;
    p
}

/// Worst relative error (infinity norm, per checkpoint) stepping with `hs` cycled; the
/// step start times are `t0 + k h` within each constant-h stretch, as a master computes.
fn worst_error(b1: f64, reference: &[[f64; 2]; 5], hs: &[f64]) -> f64 {
    let mut plant = Plant::new(params(b1), 0.0).unwrap();
    let mut worst: f64 = 0.0;
    let mut t = 0.0;
    let mut k = 0;
    for (&t_check, r) in TIMES.iter().zip(reference) {
        while t < t_check - 1e-12 {
            let h = hs[k % hs.len()].min(t_check - t);
            plant.step(t, h, 0.3 - 0.2 * t, -0.2, 0.05).unwrap();
            k += 1;
            t = if hs.len() == 1 && h == hs[0] {
                k as f64 * h
            } else {
                t + h
            };
        }
        let x = plant.x();
        let err = (x[0] - r[0]).abs().max((x[1] - r[1]).abs());
        worst = worst.max(err / r[0].abs().max(r[1].abs()));
    }
    println!("B[2] = {b1}, hs = {hs:?}: worst relative error vs scipy {worst:.2e}");
    worst
}

#[test]
fn matches_scipy_expm() {
    for (b1, reference) in [(0.02, &B_PAPER), (2.0, &B_STRONG)] {
        for hs in [&[1e-3][..], &[0.1], &[0.02, 0.1, 0.001, 0.037]] {
            let e = worst_error(b1, reference, hs);
            assert!(e < 1e-10, "B[2] = {b1}, hs = {hs:?}: {e:e}");
        }
    }
}

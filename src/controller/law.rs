//! The pointwise equations of the controller (semantics section 2): estimator injection,
//! disturbance and sliding-variable estimates, and the sampled control rate.

use nalgebra::DVector;

/// sgn with sgn(0) = 0 (semantics section 1); NaN maps to NaN.
pub fn sgn(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        v * 0.0 // 0 for +-0, NaN for NaN
    }
}

/// Row vector times a state slice, `r x`, without allocating. Lengths must agree. Over the
/// vector's contiguous storage: nalgebra's strided element iterator costs several times the
/// multiply-adds at small n (the same products, summed in the same order).
#[inline]
pub fn dot(r: &DVector<f64>, x: &[f64]) -> f64 {
    r.as_slice().iter().zip(x).map(|(a, b)| a * b).sum()
}

/// `(r x, s x)` in one pass over x, each summed exactly as [`dot`] sums it (from -0.0, as
/// `Sum for f64` starts, in order of the index), so the results are [`dot`]'s to the bit.
#[inline]
pub fn dot2(r: &DVector<f64>, s: &DVector<f64>, x: &[f64]) -> (f64, f64) {
    let (mut rx, mut sx) = (-0.0, -0.0);
    for ((ri, si), xi) in r.as_slice().iter().zip(s.as_slice()).zip(x) {
        rx += ri * xi;
        sx += si * xi;
    }
    (rx, sx)
}

/// `((r x, s x), (r z, s z))` in one pass over x and z, each summed exactly as [`dot`] sums
/// it, so the results are [`dot2`]'s to the bit (one loop instead of two: at small n its
/// overhead is most of a dot product's cost).
#[inline]
pub fn dot2_of_two(
    r: &DVector<f64>,
    s: &DVector<f64>,
    x: &[f64],
    z: &[f64],
) -> ((f64, f64), (f64, f64)) {
    let (mut rx, mut sx, mut rz, mut sz) = (-0.0, -0.0, -0.0, -0.0);
    for (((ri, si), xi), zi) in r.as_slice().iter().zip(s.as_slice()).zip(x).zip(z) {
        rx += ri * xi;
        sx += si * xi;
        rz += ri * zi;
        sz += si * zi;
    }
    ((rx, sx), (rz, sz))
}

/// `(r x, s x, ||x||)` (the Euclidean norm) in one pass over x, the sums as [`dot2`] forms
/// them, the sum of squares likewise (from -0.0, in order of the index).
#[inline]
pub fn dot2_and_norm(r: &DVector<f64>, s: &DVector<f64>, x: &[f64]) -> (f64, f64, f64) {
    let (mut rx, mut sx, mut xx) = (-0.0, -0.0, -0.0);
    for ((ri, si), xi) in r.as_slice().iter().zip(s.as_slice()).zip(x) {
        rx += ri * xi;
        sx += si * xi;
        xx += xi * xi;
    }
    (rx, sx, xx.sqrt())
}

/// e = y - yhat, eq. (6).
pub fn output_error(y: f64, yhat: f64) -> f64 {
    y - yhat
}

/// nu = rho e / (|e| + epsilon), eq. (7).
pub fn nu(e: f64, rho: f64, epsilon: f64) -> f64 {
    rho * e / (e.abs() + epsilon)
}

/// d nu / d e = rho epsilon / (|e| + epsilon)^2, the slope of eq. (7)'s nu on both sides of
/// e = 0 (rho / epsilon there).
pub fn nu_slope(e: f64, rho: f64, epsilon: f64) -> f64 {
    let denominator = e.abs() + epsilon;
    rho * epsilon / (denominator * denominator)
}

/// CB nu(e) + beta e = CB rho e / (|e| + epsilon) + beta e: the estimator's injection in
/// (7), with `cb_rho` = CB rho.
pub fn estimator_injection(e: f64, cb_rho: f64, epsilon: f64, beta: f64) -> f64 {
    cb_rho * e / (e.abs() + epsilon) + beta * e
}

/// yhat' = CA x + CB (u + nu(e)) + beta e, eq. (7); `ca_x` is CA x. The one expression of
/// the estimator: Model Exchange's derivative calls it, and the Co-Simulation integrator
/// solves e' = y' - yhat' with its injection ([`estimator_injection`]).
pub fn yhat_dot(ca_x: f64, cb: f64, u: f64, e: f64, rho: f64, epsilon: f64, beta: f64) -> f64 {
    ca_x + cb * u + estimator_injection(e, cb * rho, epsilon, beta)
}

/// dhat = beta e / CB + nu, eq. (8) read as algebraic (semantics [I-2]).
pub fn dhat(e: f64, beta: f64, cb: f64, nu: f64) -> f64 {
    beta * e / cb + nu
}

/// shat = sx x + CB (u + dhat), eq. (9); `sx_x` is sx x.
pub fn shat(sx_x: f64, cb: f64, u: f64, dhat: f64) -> f64 {
    sx_x + cb * (u + dhat)
}

/// omega_k = CB u' = -kx x_k - ku u_k - K sgn(shat_k), eqs. (13), (26) with every term
/// sampled at t_k (semantics [I-3]); `kx_x` is kx x_k.
pub fn omega(kx_x: f64, ku: f64, u: f64, k: f64, shat: f64) -> f64 {
    -kx_x - ku * u - k * sgn(shat)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sgn_of_zero_is_zero() {
        assert_eq!(sgn(0.0), 0.0);
        assert_eq!(sgn(-0.0), 0.0);
        assert_eq!(sgn(2.0), 1.0);
        assert_eq!(sgn(-1e-300), -1.0);
        assert!(sgn(f64::NAN).is_nan());
    }

    #[test]
    fn dot2_is_two_dots_to_the_bit() {
        let r = DVector::from_vec(vec![0.1, -3.0, 7.25e-9, -0.0]);
        let s = DVector::from_vec(vec![-0.0, 1.0 / 3.0, 2.0e300, 5.5]);
        for x in [
            [1.0, 2.0, -3.0, 0.5],
            [-0.0, -0.0, -0.0, -0.0],
            [1e-300, -7.0, 1e-10, f64::MIN_POSITIVE],
        ] {
            let (rx, sx) = dot2(&r, &s, &x);
            assert_eq!(rx.to_bits(), dot(&r, &x).to_bits());
            assert_eq!(sx.to_bits(), dot(&s, &x).to_bits());
        }
    }

    #[test]
    fn fused_dots_are_dots_to_the_bit() {
        let r = DVector::from_vec(vec![0.1, -3.0, 7.25e-9, -0.0]);
        let s = DVector::from_vec(vec![-0.0, 1.0 / 3.0, 2.0e300, 5.5]);
        let xs = [
            [1.0, 2.0, -3.0, 0.5],
            [-0.0, -0.0, -0.0, -0.0],
            [1e-300, -7.0, 1e-10, f64::MIN_POSITIVE],
        ];
        for x in xs {
            let bits = |(a, b): (f64, f64)| (a.to_bits(), b.to_bits());
            let (rx, sx, norm) = dot2_and_norm(&r, &s, &x);
            assert_eq!(bits((rx, sx)), bits(dot2(&r, &s, &x)));
            let squares: f64 = x.iter().map(|v| v * v).sum();
            assert_eq!(norm.to_bits(), squares.sqrt().to_bits());
            for z in xs {
                let (of_x, of_z) = dot2_of_two(&r, &s, &x, &z);
                assert_eq!(bits(of_x), bits(dot2(&r, &s, &x)));
                assert_eq!(bits(of_z), bits(dot2(&r, &s, &z)));
            }
        }
    }

    #[test]
    fn nu_slope_is_the_central_difference_of_nu() {
        for e in [-3.0_f64, -0.2, -1e-3, 0.0, 1e-3, 0.4, 7.0] {
            let step = 1e-7 * e.abs().max(1e-3);
            let difference = (nu(e + step, 50.0, 0.5) - nu(e - step, 50.0, 0.5)) / (2.0 * step);
            let slope = nu_slope(e, 50.0, 0.5);
            assert!(
                (difference - slope).abs() <= 1e-6 * slope.abs(),
                "{e}: {difference} {slope}"
            );
        }
    }

    #[test]
    fn nu_saturates_at_rho() {
        assert_eq!(nu(0.0, 50.0, 0.5), 0.0);
        assert!((nu(0.5, 50.0, 0.5) - 25.0).abs() < 1e-12);
        assert!((nu(-1e9, 50.0, 0.5) + 50.0).abs() < 1e-6);
    }
}

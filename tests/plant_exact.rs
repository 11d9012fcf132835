//! The plant's exact step against independent closed forms (hand-derived for n = 1,
//! Cayley-Hamilton exponential plus particular solutions for n = 2) and fine RK4.

use etsmc::linear_model::LinearModel;
use etsmc::plant::{Plant, PlantParameters};
use nalgebra::{DMatrix, DVector};

/// Forcing `f(s) = u0 + ud s + a sin(w s + phi) + k` on `x' = A x + B f`, from s = 0.
#[derive(Clone, Copy)]
struct Forcing {
    u0: f64,
    ud: f64,
    a: f64,
    w: f64,
    phi: f64,
    k: f64,
}

/// Step patterns (each cycled to the end time): one small step, one large, a mixed cycle.
const SCALAR_GRIDS: &[&[f64]] = &[&[1e-3], &[0.1], &[0.013, 0.1, 0.0007, 0.05]];
const VA_GRIDS: &[&[f64]] = &[&[1e-3], &[0.1], &[0.02, 0.1, 0.001, 0.037]];

/// u = 0.3 - 0.7 t and d = 0.5 sin(10 t + 0.4) + 0.25 (offset and dIn together).
const RAMP_AND_SINE: Forcing = Forcing {
    u0: 0.3,
    ud: -0.7,
    a: 0.5,
    w: 10.0,
    phi: 0.4,
    k: 0.25,
};

impl Forcing {
    fn f(&self, s: f64) -> f64 {
        self.u0 + self.ud * s + self.a * (self.w * s + self.phi).sin() + self.k
    }
}

/// Particular solution p(s) of `p' = A p + B f(s)`:
/// constant part `-(u0 + k) A^-1 B`; ramp `ud (p1 s + p0)` with `p1 = -A^-1 B`,
/// `p0 = A^-1 p1`; sinusoid `a (alpha sin + beta cos)` with
/// `beta = -w (A^2 + w^2 I)^-1 B`, `alpha = A beta / w`.
fn particular(a: &DMatrix<f64>, b: &DVector<f64>, f: &Forcing, s: f64) -> DVector<f64> {
    let n = a.nrows();
    let lu = a.clone().lu();
    let ainv_b = lu.solve(b).unwrap();
    let p1 = -&ainv_b;
    let p0 = lu.solve(&p1).unwrap();
    let m = a * a + DMatrix::identity(n, n) * (f.w * f.w);
    let beta = m.lu().solve(b).unwrap() * (-f.w);
    let alpha = a * &beta / f.w;
    let arg = f.w * s + f.phi;
    -&ainv_b * (f.u0 + f.k) + (p1 * s + p0) * f.ud + (alpha * arg.sin() + beta * arg.cos()) * f.a
}

/// e^{A t} without a general matrix exponential: n = 1 scalar; n = 2 Cayley-Hamilton
/// with complex (mu +- i nu) or real distinct eigenvalues.
fn expm_closed(a: &DMatrix<f64>, t: f64) -> DMatrix<f64> {
    match a.nrows() {
        1 => DMatrix::from_element(1, 1, (a[(0, 0)] * t).exp()),
        2 => {
            let i = DMatrix::<f64>::identity(2, 2);
            let tr = a.trace();
            let det = a.determinant();
            let mu = tr / 2.0;
            let disc = mu * mu - det;
            if disc < 0.0 {
                let nu = (-disc).sqrt();
                ((&i * (nu * t).cos()) + (a - &i * mu) * ((nu * t).sin() / nu)) * (mu * t).exp()
            } else {
                let l1 = mu + disc.sqrt();
                let l2 = mu - disc.sqrt();
                ((a - &i * l2) * (l1 * t).exp() - (a - &i * l1) * (l2 * t).exp()) / (l1 - l2)
            }
        }
        _ => unreachable!(),
    }
}

/// x(t) for the global forcing: `e^{At} (x0 - p(0)) + p(t)`.
fn closed_form(p: &PlantParameters, f: &Forcing, t: f64) -> DVector<f64> {
    let p_t = particular(&p.model.a, &p.model.b, f, t);
    let p_0 = particular(&p.model.a, &p.model.b, f, 0.0);
    expm_closed(&p.model.a, t) * (&p.x0 - p_0) + p_t
}

/// Classic RK4 of `x' = A x + B f(s)` from 0 to t with step dt.
fn rk4(p: &PlantParameters, f: &Forcing, t_end: f64, steps: usize) -> DVector<f64> {
    let dt = t_end / steps as f64;
    let rhs = |s: f64, x: &DVector<f64>| &p.model.a * x + &p.model.b * f.f(s);
    let mut x = p.x0.clone();
    for k in 0..steps {
        let s = k as f64 * dt;
        let k1 = rhs(s, &x);
        let k2 = rhs(s + dt / 2.0, &(&x + &k1 * (dt / 2.0)));
        let k3 = rhs(s + dt / 2.0, &(&x + &k2 * (dt / 2.0)));
        let k4 = rhs(s + dt, &(&x + &k3 * dt));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (dt / 6.0);
    }
    x
}

fn plant_params(base: PlantParameters, f: &Forcing, d_offset: f64) -> PlantParameters {
    PlantParameters {
        d_amplitude: f.a,
        d_frequency: f.w,
        d_phase: f.phi,
        d_offset,
        ..base
    }
}

/// Relative error in the infinity norm, with a floor so a state passing zero is fair.
fn rel_err(x: &[f64], reference: &DVector<f64>, floor: f64) -> f64 {
    let diff = x
        .iter()
        .zip(reference.iter())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    diff / reference.amax().max(floor)
}

/// Steps the plant with `hs` (cycled) to `t_end`, feeding the global ramp sampled at each
/// step start, and checks every point against the closed form. Returns the worst error.
fn run_against_closed_form(
    params: PlantParameters,
    f: &Forcing,
    d_in: f64,
    hs: &[f64],
    t_end: f64,
) -> f64 {
    let mut plant = Plant::new(params.clone(), 0.0).unwrap();
    // Pointwise relative error, with a floor of 1% of the largest value seen so far so a
    // component (or y) passing through zero is judged against the trajectory's scale.
    let mut x_scale = params.x0.amax();
    let mut y_scale = params.model.c.dot(&params.x0).abs();
    // The master's clock. Plain `t += h` drifts by up to an ulp of t per step (1e-10 s
    // after 30 000 steps), which the plant faithfully follows (its sinusoid is anchored
    // at each step's t while it integrates exactly h), so it would show up here as a
    // ~1e-9 error that is not the plant's. Keep the clock as a compensated sum instead:
    // t is then within an ulp of the exact sum of the steps, as a careful master does.
    let mut clock = Clock::default();
    let mut worst: f64 = 0.0;
    let mut k = 0;
    while clock.t() < t_end - 1e-12 {
        let t = clock.t();
        let h = hs[k % hs.len()].min(t_end - t);
        plant.step(t, h, f.u0 + f.ud * t, f.ud, d_in).unwrap();
        clock.add(h);
        let t = clock.t();
        k += 1;
        let reference = closed_form(&params, f, t);
        x_scale = x_scale.max(reference.amax());
        worst = worst.max(rel_err(plant.x(), &reference, 1e-2 * x_scale));
        let y_ref = params.model.c.dot(&reference);
        y_scale = y_scale.max(y_ref.abs());
        worst = worst.max((plant.y() - y_ref).abs() / y_ref.abs().max(1e-2 * y_scale));
    }
    println!("hs = {hs:?}, {k} steps to t = {t_end}: worst relative error {worst:.2e}");
    worst
}

/// Neumaier-compensated running sum of step sizes.
#[derive(Default)]
struct Clock {
    sum: f64,
    comp: f64,
}

impl Clock {
    fn add(&mut self, h: f64) {
        let t = self.sum + h;
        self.comp += if self.sum.abs() >= h.abs() {
            (self.sum - t) + h
        } else {
            (h - t) + self.sum
        };
        self.sum = t;
    }
    fn t(&self) -> f64 {
        self.sum + self.comp
    }
}

const TOL: f64 = 1e-10;

fn scalar_params() -> PlantParameters {
    // x' = -0.5 x + 0.02 (u + d); use a larger B so the forcing matters.
    let mut p = PlantParameters::section_va(1);
    p.model.b = DVector::from_element(1, 0.8);
    p
}

#[test]
fn scalar_closed_form_by_hand_matches_helper() {
    // For n = 1 derive x(t) by hand and check the helper itself:
    // x(t) = e^{at} x0 + b [ c0 (e^{at} - 1)/a + ud (e^{at} - 1 - a t)/a^2
    //        + A (I_s(t)) ],  I_s(t) = ∫0^t e^{a(t-s)} sin(w s + phi) ds
    //        = [ -a sin(w t + phi) - w cos(w t + phi) + e^{at} (a sin phi + w cos phi) ] / (a^2 + w^2).
    let p = scalar_params();
    let f = RAMP_AND_SINE;
    let (a, b, x0) = (p.model.a[(0, 0)], p.model.b[0], p.x0[0]);
    for &t in &[0.001, 0.1, 1.0, 3.7, 10.0] {
        let eat = (a * t).exp();
        let c0 = f.u0 + f.k;
        let i_s = (-a * (f.w * t + f.phi).sin() - f.w * (f.w * t + f.phi).cos()
            + eat * (a * f.phi.sin() + f.w * f.phi.cos()))
            / (a * a + f.w * f.w);
        let by_hand = eat * x0
            + b * (c0 * (eat - 1.0) / a + f.ud * (eat - 1.0 - a * t) / (a * a) + f.a * i_s);
        let helper = closed_form(&p, &f, t)[0];
        assert!(
            (by_hand - helper).abs() <= 1e-13 * by_hand.abs().max(1.0),
            "t={t}"
        );
    }
}

#[test]
fn scalar_constant_u() {
    let f = Forcing {
        u0: 1.5,
        ud: 0.0,
        a: 0.0,
        w: 10.0,
        phi: 0.0,
        k: 0.0,
    };
    let p = plant_params(scalar_params(), &f, 0.0);
    assert_exact_on_grids(&p, &f, 0.0, SCALAR_GRIDS, 10.0);
}

#[test]
fn scalar_ramp_u_and_sinusoidal_d() {
    // d = 0.5 sin(10 t + 0.4) + 0.2 (offset) + 0.05 (dIn); u = 0.3 - 0.7 t.
    let f = RAMP_AND_SINE;
    let p = plant_params(scalar_params(), &f, 0.2);
    assert_exact_on_grids(&p, &f, 0.05, SCALAR_GRIDS, 10.0);
}

#[test]
fn scalar_against_fine_rk4() {
    let f = RAMP_AND_SINE;
    let p = plant_params(scalar_params(), &f, 0.25);
    assert_steps_match_rk4(&p, &f, &[0.1], 20, 20_000);
}

/// `steps` steps of the sizes `hs` in turn against classical RK4 with `rk4_steps` steps over
/// the same span, relative error below [`TOL`].
fn assert_steps_match_rk4(
    p: &PlantParameters,
    f: &Forcing,
    hs: &[f64],
    steps: usize,
    rk4_steps: usize,
) {
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    let mut t = 0.0;
    for k in 0..steps {
        let h = hs[k % hs.len()];
        plant.step(t, h, f.u0 + f.ud * t, f.ud, 0.0).unwrap();
        t += h;
    }
    let reference = rk4(p, f, t, rk4_steps);
    let e = rel_err(plant.x(), &reference, 1e-3);
    println!("relative error vs RK4: {e:.2e}");
    assert!(e < TOL, "rel err {e:e}");
}

/// The step against the closed form on each grid of steps `grids` (each repeated up to `t_end`).
fn assert_exact_on_grids(
    p: &PlantParameters,
    f: &Forcing,
    d_in: f64,
    grids: &[&[f64]],
    t_end: f64,
) {
    for hs in grids {
        let e = run_against_closed_form(p.clone(), f, d_in, hs, t_end);
        assert!(e < TOL, "hs={hs:?}: rel err {e:e}");
    }
}

fn va_forcing(u0: f64, ud: f64) -> Forcing {
    // The Section V-A disturbance 0.5 sin(10 t) plus a phase to exercise it.
    Forcing {
        u0,
        ud,
        a: 0.5,
        w: 10.0,
        phi: 0.3,
        k: 0.0,
    }
}

/// The Section V-A plant with a B large enough that u and d visibly move the state.
fn va_params(f: &Forcing) -> PlantParameters {
    let mut p = plant_params(PlantParameters::section_va(2), f, 0.0);
    p.model.b[1] = 2.0;
    p
}

#[test]
fn second_order_held_u() {
    let f = va_forcing(0.8, 0.0);
    assert_exact_on_grids(&va_params(&f), &f, 0.0, VA_GRIDS, 30.0);
}

#[test]
fn second_order_ramp_u() {
    let f = va_forcing(-0.4, 0.15);
    assert_exact_on_grids(&va_params(&f), &f, 0.0, VA_GRIDS, 30.0);
}

#[test]
fn second_order_paper_defaults() {
    // Exactly the Section V-A plant and disturbance, u = 0.
    let p = PlantParameters::section_va(2);
    let f = Forcing {
        u0: 0.0,
        ud: 0.0,
        a: 0.5,
        w: 10.0,
        phi: 0.0,
        k: 0.0,
    };
    assert_exact_on_grids(&p, &f, 0.0, &[&[1e-3][..], &[0.1]], 30.0);
}

#[test]
fn second_order_real_eigenvalues_with_offset_and_d_in() {
    // Spring-mass-damper-like but overdamped: eigenvalues real and distinct.
    let f = Forcing {
        u0: 0.2,
        ud: 0.05,
        a: 0.8,
        w: 1.0,
        phi: -0.2,
        k: 0.3 + 0.1,
    };
    let p = PlantParameters {
        model: LinearModel {
            a: DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -3.0, -4.5]),
            b: DVector::from_vec(vec![0.0, 1.0]),
            c: DVector::from_vec(vec![1.0, 8.5]),
        },
        x0: DVector::from_vec(vec![0.1, 0.0]),
        ..plant_params(PlantParameters::section_va(2), &f, 0.3)
    };
    assert_exact_on_grids(
        &p,
        &f,
        0.1,
        &[&[1e-3][..], &[0.1], &[0.25, 0.003, 0.1]],
        20.0,
    );
}

#[test]
fn second_order_against_fine_rk4() {
    let f = va_forcing(-0.4, 0.15);
    let p = va_params(&f);
    assert_steps_match_rk4(&p, &f, &[0.1, 0.03, 0.07], 30, 40_000);
}

#[test]
fn third_order_default_against_fine_rk4() {
    // n = 3 default (extra state decoupled from the input, x0[2] = 0): give it a start.
    let f = va_forcing(0.5, -0.1);
    let mut p = plant_params(PlantParameters::section_va(3), &f, 0.0);
    p.model.b[1] = 2.0;
    p.model.b[2] = 1.0;
    p.x0[2] = 0.7;
    assert_steps_match_rk4(&p, &f, &[0.05], 40, 40_000);
}

#[test]
fn piecewise_held_u_step_by_step() {
    // ZOH with a different u on every step: compare each step with the closed form
    // restarted at the step's start (local time), so nothing leaks between steps.
    let f0 = va_forcing(0.0, 0.0);
    let p = va_params(&f0);
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    let mut t = 0.0;
    for k in 0..200 {
        let h = if k % 2 == 0 { 0.1 } else { 0.004 };
        let u = (k as f64 * 0.7).sin();
        let x_start = DVector::from_column_slice(plant.x());
        // Shift time so the local forcing starts at s = 0: phase becomes w t + phi.
        let local = Forcing {
            u0: u,
            phi: f0.w * t + f0.phi,
            ..f0
        };
        let local_p = PlantParameters {
            x0: x_start,
            ..p.clone()
        };
        let reference = closed_form(&local_p, &local, h);
        plant.step(t, h, u, 0.0, 0.0).unwrap();
        t += h;
        let e = rel_err(plant.x(), &reference, 1e-3);
        assert!(e < 1e-12, "step {k}: rel err {e:e}");
    }
}

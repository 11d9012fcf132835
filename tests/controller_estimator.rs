//! The estimator's integration over a step (semantics section 4): convergence to the exact
//! solution as the tolerance shrinks, stability for stiff boundary layers, bounded work.

mod controller_common;

use controller_common::{closed_loop, lcg};
use etsmc::controller::estimator::{ErrorOde, MAX_SUBSTEPS, StepError, integrate};
use etsmc::controller::{Constants, Parameters};

/// epsilon = 1e-9: CB rho / epsilon = 1.5e9 /s, with a forcing 0.5 - 20 tau that changes sign
/// inside the step.
const STIFF_LAYER: ErrorOde = ErrorOde {
    p: 0.5,
    q: -20.0,
    cb_rho: 1.5,
    epsilon: 1e-9,
    beta: 0.1,
};

/// Classical RK4 with n fixed steps: an independent reference for moderately stiff cases.
fn rk4(ode: &ErrorOde, e0: f64, h: f64, n: usize) -> f64 {
    let dt = h / n as f64;
    let mut e = e0;
    for i in 0..n {
        let t = i as f64 * dt;
        let k1 = ode.rhs(t, e);
        let k2 = ode.rhs(t + dt / 2.0, e + dt / 2.0 * k1);
        let k3 = ode.rhs(t + dt / 2.0, e + dt / 2.0 * k2);
        let k4 = ode.rhs(t + dt, e + dt * k3);
        e += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    e
}

fn solve(ode: &ErrorOde, e0: f64, h: f64, tol: f64) -> f64 {
    integrate(ode, e0, h, tol, f64::INFINITY, MAX_SUBSTEPS)
        .unwrap()
        .e
}

#[test]
fn converges_to_an_independent_reference_as_the_tolerance_shrinks() {
    // Spring-mass-damper scale: CB rho / epsilon = 4250 /s; e starts outside the boundary
    // layer and the forcing changes sign inside the step, so e crosses 0.
    let ode = ErrorOde {
        p: 0.02,
        q: -0.8,
        cb_rho: 0.0085 * 5.0,
        epsilon: 1e-5,
        beta: 2.0,
    };
    let (e0, h) = (2e-4, 0.1);
    let reference = rk4(&ode, e0, h, 400_000);
    let check = rk4(&ode, e0, h, 200_000);
    assert!((reference - check).abs() < 1e-15, "reference not converged");
    let mut previous = f64::INFINITY;
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let err = (solve(&ode, e0, h, tol) - reference).abs();
        eprintln!("tolerance {tol:e}: |e - reference| = {err:e}");
        assert!(err <= 10.0 * tol, "tol {tol:e}: error {err:e}");
        assert!(err < previous || err < 1e-15);
        previous = err;
    }
}

#[test]
fn converges_in_a_very_stiff_boundary_layer() {
    // e0 far outside the layer, corner, then the slow manifold crossing e = 0 where the
    // forcing changes sign.
    let ode = STIFF_LAYER;
    let (e0, h) = (1e-3, 0.1);
    let reference = solve(&ode, e0, h, 1e-15);
    let mut errors = Vec::new();
    for tol in [1e-6, 1e-8, 1e-10, 1e-12] {
        let err = (solve(&ode, e0, h, tol) - reference).abs();
        eprintln!("stiff, tolerance {tol:e}: |e - reference| = {err:e}");
        assert!(err <= 10.0 * tol, "tol {tol:e}: error {err:e}");
        errors.push(err);
    }
    // Here the forcing reaches -CB rho at the end and e leaves the layer. With q = -15 instead
    // it ends at -1 and e sits on the slow manifold phi(e) = p + q h - e', e' = O(q epsilon / (CB rho)).
    let ode = ErrorOde { q: -15.0, ..ode };
    let reference = solve(&ode, e0, h, 1e-15);
    let r = ode.p + ode.q * h; // -1.5 < r < 0
    let e_manifold = {
        // e < 0: CB rho e / (epsilon - e) + beta e = r
        let (a, b) = (ode.cb_rho, ode.beta);
        let mut e = -1e-9;
        for _ in 0..100 {
            let f = a * e / (ode.epsilon - e) + b * e - r;
            let df = a * ode.epsilon / (ode.epsilon - e).powi(2) + b;
            e -= f / df;
        }
        e
    };
    assert!((e_manifold + 2e-9).abs() < 1e-15, "{e_manifold:e}");
    assert!(
        (reference - e_manifold).abs() < 1e-14,
        "{reference:e} vs {e_manifold:e}"
    );
}

#[test]
fn linear_regime_matches_the_analytic_solution() {
    // For |e| << epsilon, nu(e) ~ rho e / epsilon: e' = p + q tau - a e with
    // a = CB rho / epsilon + beta. Choose epsilon = 1 and tiny forcing so that |e| < 1e-12:
    // the nonlinearity then contributes below 1e-24.
    let ode = ErrorOde {
        p: 1e-12,
        q: -3e-12,
        cb_rho: 2.0,
        epsilon: 1.0,
        beta: 0.5,
    };
    let a = 2.5;
    let h = 0.3;
    let exact = {
        // e(t) = (p a - q) / a^2 + q t / a + (e0 - (p a - q) / a^2) exp(-a t), e0 = 0
        let c0 = (ode.p * a - ode.q) / (a * a);
        c0 + ode.q * h / a - c0 * (-a * h).exp()
    };
    let got = solve(&ode, 0.0, h, 1e-24);
    assert!(
        (got - exact).abs() < 1e-9 * exact.abs(),
        "{got:e} vs {exact:e}"
    );
}

#[test]
fn bounded_and_accurate_for_any_epsilon_and_step() {
    // epsilon in [1e-9, 1], h in [1e-5, 0.5] (log-uniform), forcing within and beyond what
    // nu can cancel, e0 in and outside the boundary layer.
    let mut rng = 2024u64;
    let mut worst = 0.0f64;
    let mut max_steps = 0;
    for case in 0..400 {
        let epsilon = 10f64.powf(-9.0 * lcg(&mut rng));
        let h = 10f64.powf(-5.0 + (0.5f64.log10() + 5.0) * lcg(&mut rng));
        let cb_rho = [1.5, 0.0425][case % 2];
        let ode = ErrorOde {
            p: (2.0 * lcg(&mut rng) - 1.0) * 2.0 * cb_rho,
            q: (2.0 * lcg(&mut rng) - 1.0) * 40.0 * cb_rho,
            cb_rho,
            epsilon,
            beta: [0.1, 2.0][case % 2],
        };
        let e0 = (2.0 * lcg(&mut rng) - 1.0) * 10f64.powf(-10.0 * lcg(&mut rng));
        let tol = 1e-10;
        let run = integrate(&ode, e0, h, tol, f64::INFINITY, MAX_SUBSTEPS).unwrap();
        max_steps = max_steps.max(run.accepted + run.rejected);
        // A priori bound: d|e|/dt <= |p| + |q| h - beta |e|.
        let bound = e0.abs() + (ode.p.abs() + ode.q.abs() * h) * h;
        assert!(
            run.e.abs() <= bound * (1.0 + 1e-9) + 1e-15,
            "case {case}: {} > {bound}",
            run.e
        );
        let reference = solve(&ode, e0, h, 1e-15);
        let err = (run.e - reference).abs();
        worst = worst.max(err);
        assert!(
            err <= 1e-8,
            "case {case} (epsilon {epsilon:e}, h {h:e}): error {err:e}"
        );
    }
    eprintln!(
        "worst error vs 1e-15 reference at tolerance 1e-10: {worst:e}; max sub-steps {max_steps}"
    );
}

#[test]
fn sub_step_budget_is_an_over_budget_step_error() {
    let err = integrate(&STIFF_LAYER, 1e-3, 0.1, 1e-12, f64::INFINITY, 5).unwrap_err();
    assert!(
        matches!(&err, StepError::OverBudget(m) if m.contains("sub-steps")),
        "{err:?}"
    );
}

#[test]
fn remembered_sub_step_is_reused() {
    let ode = ErrorOde {
        p: 0.02,
        q: -0.8,
        cb_rho: 0.0425,
        epsilon: 1e-5,
        beta: 2.0,
    };
    let first = integrate(&ode, 2e-4, 0.1, 1e-10, f64::INFINITY, MAX_SUBSTEPS).unwrap();
    assert!(first.next_dt > 0.0 && first.next_dt.is_finite());
    // Continuing from the remembered sub-step gives the same solution as a cold start.
    let again = integrate(&ode, first.e, 0.1, 1e-10, first.next_dt, MAX_SUBSTEPS).unwrap();
    let cold = integrate(&ode, first.e, 0.1, 1e-10, f64::INFINITY, MAX_SUBSTEPS).unwrap();
    assert!((again.e - cold.e).abs() < 1e-9, "{} vs {}", again.e, cold.e);
}

#[test]
fn spring_mass_damper_closed_loop_estimator_stays_bounded() {
    for (h, bound) in [(1e-3, 1e-4), (0.1, 1e-2)] {
        let p = Parameters::spring_mass_damper();
        let r = closed_loop(&p, &[0.1, 0.0], 0.8, 1.0, h, 50.0);
        eprintln!(
            "spring-mass-damper h = {h}: events {}, tail max |y| {:.3e}, second-half max |e| {:.3e} \
             (Theorem 1 n1 = {:.3e}), max |shat| {:.3e} (band {:.3e})",
            r.events,
            r.tail_max_abs_y,
            r.tail_max_abs_e,
            1e-5 * 0.8 / (5.0 - 0.8),
            r.tail_max_abs_shat,
            Constants::new(&p).unwrap().s_band
        );
        // With x held over a step the estimator sees CA (x(t) - x(t_n)) as extra disturbance,
        // so |e| grows with h; it must stay bounded.
        assert!(
            r.tail_max_abs_e.is_finite() && r.tail_max_abs_e < bound,
            "h = {h}"
        );
    }
}

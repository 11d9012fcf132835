//! Actuator limits with conditional integration (semantics section 11): u kept in
//! [uMin, uMax], the law's integration stopped at a limit while it drives u outward, in
//! Co-Simulation (exact within the step) and in the Model Exchange core; against
//! hand-computed values and an independent fine integration of the estimator.

mod controller_common;

use controller_common::ExactPlant;
use etsmc::controller::{Controller, Inputs, Parameters, TriggerMode};

fn held<'a>(x: &'a [f64], y: f64) -> Inputs<'a> {
    Inputs {
        x,
        y,
        x_dot: None,
        y_dot: None,
    }
}

/// Section V-A's controller with the rule `trigger`, no dwell, and the limits.
fn limited(trigger: TriggerMode, u_min: f64, u_max: f64) -> Parameters {
    Parameters {
        trigger,
        tau_min: 0.0,
        sample_period: 1.0,
        u_min,
        u_max,
        ..Parameters::section_va(2)
    }
}

/// yhat(h) from yhat(0) = y with x, y held and u(t) = min(u0 + rate t, limit): eq. (7)
/// integrated by the classical Runge-Kutta method on 20,000 steps.
fn reference_yhat(
    p: &Parameters,
    x: &[f64],
    y: f64,
    u0: f64,
    rate: f64,
    limit: f64,
    h: f64,
) -> f64 {
    let cb = p.model.c.dot(&p.model.b);
    let ca_x = (p.model.a.transpose() * &p.model.c).dot(&nalgebra::DVector::from_column_slice(x));
    let f = |t: f64, yhat: f64| {
        let u = (u0 + rate * t).min(limit);
        let e = y - yhat;
        ca_x + cb * (u + p.rho * e / (e.abs() + p.epsilon)) + p.beta * e
    };
    let steps = 20_000;
    let dt = h / f64::from(steps);
    let mut yhat = y;
    for i in 0..steps {
        let t = f64::from(i) * dt;
        let k1 = f(t, yhat);
        let k2 = f(t + 0.5 * dt, yhat + 0.5 * dt * k1);
        let k3 = f(t + 0.5 * dt, yhat + 0.5 * dt * k2);
        let k4 = f(t + dt, yhat + dt * k3);
        yhat += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    yhat
}

#[test]
fn u_stops_at_the_limit_inside_the_step() {
    // At t0: omega = 494.75 (semantics section 2 by hand, see controller_trigger.rs), so
    // u' = 494.75 / 0.03 and u reaches uMax = 5 after 3.03e-4 s, inside the 1 ms step.
    let p = limited(TriggerMode::Periodic, -5.0, 5.0);
    let (x, y, h) = ([1.0, 0.0], 0.8, 1e-3);
    let mut ctrl = Controller::new(p.clone(), 0.0, &x, y).unwrap();
    let rate = ctrl.u_derivative();
    assert!((rate - 494.75 / 0.03).abs() < 1e-9 * rate);
    assert!(!ctrl.saturated());
    ctrl.step(0.0, h, &held(&x, y)).unwrap();
    let o = ctrl.outputs();
    assert_eq!(o.u, 5.0);
    assert!(ctrl.saturated());
    assert_eq!(ctrl.u_derivative(), 0.0);
    let reference = reference_yhat(&p, &x, y, 0.0, rate, 5.0, h);
    assert!(
        (o.yhat - reference).abs() < 1e-10,
        "yhat {} vs {reference}",
        o.yhat
    );
    // Held while the law drives it outward: the rest of the period.
    for k in 1..20 {
        ctrl.step(f64::from(k) * h, h, &held(&x, y)).unwrap();
        assert_eq!(ctrl.outputs().u, 5.0);
        assert!(ctrl.saturated());
    }
}

#[test]
fn u_leaves_the_limit_when_an_event_turns_the_law() {
    // uMin far enough away that u does not reach it within the step after leaving uMax.
    let p = limited(TriggerMode::OutputSampling, -1e3, 5.0);
    let h = 1e-3;
    let (x, y) = ([1.0, 0.0], 0.8);
    let mut ctrl = Controller::new(p, 0.0, &x, y).unwrap();
    ctrl.step(0.0, h, &held(&x, y)).unwrap();
    assert!(ctrl.saturated());
    // The mirrored state: g |y - y_k| > gamma fires, and the new omega points inward.
    let (x2, y2) = ([-1.0, 0.0], -0.8);
    ctrl.step(h, h, &held(&x2, y2)).unwrap();
    let o = ctrl.outputs();
    assert!(o.triggered && o.omega < 0.0, "omega = {}", o.omega);
    assert!(!ctrl.saturated());
    let expected = 5.0 + h * o.omega / ctrl.constants().cb;
    assert!(
        (o.u - expected).abs() < 1e-12 * expected.abs(),
        "u = {}",
        o.u
    );
}

#[test]
fn limits_that_are_never_reached_change_no_bit() {
    let run = |p: Parameters| {
        let h = 1e-3;
        let mut plant = ExactPlant::new(&p, &[1.0, 0.0], 0.5, 10.0, h);
        let mut ctrl = Controller::new(p, 0.0, &[1.0, 0.0], plant.y()).unwrap();
        let mut trace = Vec::new();
        for k in 0..3000 {
            let t = f64::from(k) * h;
            let x: Vec<f64> = plant.x.iter().copied().collect();
            let u0 = ctrl.outputs().u;
            ctrl.step(t, h, &held(&x, plant.y())).unwrap();
            let o = ctrl.outputs();
            plant.step(t, u0, (o.u - u0) / h);
            trace.push([o.u, o.yhat, o.shat, o.omega].map(f64::to_bits));
        }
        trace
    };
    let paper = Parameters::section_va(2);
    let wide = Parameters {
        u_min: -1e9,
        u_max: 1e9,
        ..Parameters::section_va(2)
    };
    assert_eq!(run(paper), run(wide));
}

#[test]
fn limits_that_leave_u_outside_move_it_to_the_nearest() {
    let h = 1e-3;
    let (x, y) = ([1.0, 0.0], 0.8);
    let mut ctrl = Controller::new(limited(TriggerMode::Periodic, -1e3, 1e3), 0.0, &x, y).unwrap();
    ctrl.step(0.0, h, &held(&x, y)).unwrap();
    let u = ctrl.outputs().u;
    assert!(u > 10.0 && !ctrl.saturated());
    ctrl.retune(limited(TriggerMode::Periodic, -2.0, 2.0))
        .unwrap();
    assert!(ctrl.u_outside_limits());
    assert_eq!(ctrl.outputs().u, u, "u moves at the next step, not before");
    ctrl.step(h, h, &held(&x, y)).unwrap();
    assert_eq!(ctrl.outputs().u, 2.0);
    assert!(ctrl.saturated() && !ctrl.u_outside_limits());
    // A uStart outside the limits starts at the nearest one.
    let p = Parameters {
        u_start: -7.0,
        ..limited(TriggerMode::Periodic, -2.0, 2.0)
    };
    let ctrl = Controller::new(p, 0.0, &x, y).unwrap();
    assert_eq!(ctrl.outputs().u, -2.0);
    assert_eq!(ctrl.requested_start_for(&x), -7.0);
}

#[test]
fn bad_limits_are_refused_and_change_nothing() {
    let (x, y) = ([1.0, 0.0], 0.8);
    for (u_min, u_max) in [(1.0, 1.0), (2.0, -2.0), (f64::NAN, 1.0), (0.0, f64::NAN)] {
        let p = limited(TriggerMode::Periodic, u_min, u_max);
        let err = Controller::new(p.clone(), 0.0, &x, y).unwrap_err();
        assert!(err.parameter == "uMin" || err.parameter == "uMax", "{err}");
        let mut ctrl =
            Controller::new(limited(TriggerMode::Periodic, -5.0, 5.0), 0.0, &x, y).unwrap();
        let before = ctrl.outputs();
        assert!(ctrl.retune(p).is_err());
        assert_eq!(ctrl.params().u_max, 5.0);
        assert_eq!(ctrl.outputs(), before);
    }
    let unlimited = limited(TriggerMode::Periodic, f64::NEG_INFINITY, f64::INFINITY);
    assert!(Controller::new(unlimited, 0.0, &x, y).is_ok());
}

#[test]
fn model_exchange_holds_u_at_a_limit_it_reaches() {
    let p = Parameters {
        tau_min: 1e-3,
        ..limited(TriggerMode::OutputSampling, -5.0, 5.0)
    };
    let (x, y) = ([1.0, 0.0], 0.8);
    let mut ctrl = Controller::new(p, 0.0, &x, y).unwrap();
    // Free: u' = omega / CB > 0, the upper indicator uMax - u, the lower u - uMin.
    let [_, u_dot] = ctrl.derivatives(&x, y);
    assert!(u_dot > 0.0);
    assert_eq!(ctrl.limit_indicators(), [5.0, 5.0]);
    // The importer located the crossing a hair before uMax: the event holds u there.
    let yhat = ctrl.continuous_states()[0];
    ctrl.set_continuous_states(yhat, 5.0 - 1e-12);
    assert!(ctrl.limit_indicators()[0] > 0.0);
    // Reaching the limit is a triggering instant under output sampling: a sample with
    // u = uMax, whose rate still points outward here (x, y as at t0), so u is held.
    let omega0 = ctrl.outputs().omega;
    let update = ctrl.event_update(2e-4, &x, y);
    assert!(update.fired && update.u_moved);
    let o = ctrl.outputs();
    assert_eq!(o.event_count, 2);
    let ku = ctrl.constants().ku;
    assert!(
        (o.omega - (omega0 - ku * 5.0)).abs() < 1e-9 * omega0.abs(),
        "omega = {} after {omega0}",
        o.omega
    );
    assert_eq!(ctrl.continuous_states()[1], 5.0);
    assert!(ctrl.saturated());
    assert_eq!(ctrl.derivatives(&x, y)[1], 0.0);
    // Saturated: the upper indicator is minus the outward rate, the lower u - uMin.
    let held_rate = o.omega / ctrl.constants().cb;
    assert!(held_rate > 0.0);
    assert_eq!(ctrl.limit_indicators(), [-held_rate, 10.0]);
    // At the same instant nothing more happens.
    let again = ctrl.event_update(2e-4, &x, y);
    assert!(!again.fired && !again.u_moved);
    // An event that turns the law lets u leave.
    let (x2, y2) = ([-1.0, 0.0], -0.8);
    let update = ctrl.event_update(2e-3, &x2, y2);
    assert!(update.fired && !update.u_moved);
    assert!(!ctrl.saturated());
    assert!(ctrl.derivatives(&x2, y2)[1] < 0.0);
    assert_eq!(ctrl.limit_indicators()[0], 0.0);
}

#[test]
fn reaching_a_limit_is_sampled_under_the_level_rule_only() {
    // As in u_stops_at_the_limit_inside_the_step: u reaches uMax = 5 inside the first
    // step. Under output and estimate sampling the next step's start samples there (event
    // 2) with u = 5; the clock-driven modes wait for their schedule.
    let (x, y, h) = ([1.0, 0.0], 0.8, 1e-3);
    for trigger in TriggerMode::ALL {
        let p = Parameters {
            sample_period: 0.1,
            ..limited(trigger, -5.0, 5.0)
        };
        let mut ctrl = Controller::new(p, 0.0, &x, y).unwrap();
        let omega0 = ctrl.outputs().omega;
        ctrl.step(0.0, h, &held(&x, y)).unwrap();
        assert!(ctrl.saturated() && ctrl.outputs().u == 5.0);
        let fired = ctrl.step(h, h, &held(&x, y)).unwrap();
        let o = ctrl.outputs();
        let level = matches!(
            trigger,
            TriggerMode::OutputSampling | TriggerMode::EstimateSampling
        );
        assert_eq!(fired, level, "{trigger:?}");
        assert_eq!(o.event_count, if level { 2 } else { 1 }, "{trigger:?}");
        if level {
            let expected = omega0 - ctrl.constants().ku * 5.0;
            assert!(
                (o.omega - expected).abs() < 1e-9 * omega0.abs(),
                "{trigger:?}"
            );
            assert_eq!(ctrl.last_event_time(), h);
        } else {
            assert_eq!(o.omega, omega0);
        }
        // the rate still points outward: held either way
        assert!(ctrl.saturated() && o.u == 5.0, "{trigger:?}");
    }
}

//! The controller's equations at events and its triggering rules (semantics sections 2-4),
//! against hand-computed values.

mod controller_common;

use controller_common::lcg;
use etsmc::controller::{Controller, Inputs, Parameters, TriggerMode};

fn held<'a>(x: &'a [f64], y: f64) -> Inputs<'a> {
    Inputs {
        x,
        y,
        x_dot: None,
        y_dot: None,
    }
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + b.abs())
}

/// The rule of `trigger` alone, without the default dwell tauMin = 1e-3 s (tested apart).
fn mode(trigger: TriggerMode) -> Parameters {
    Parameters {
        trigger,
        tau_min: 0.0,
        ..Parameters::section_va(2)
    }
}

#[test]
fn initialization_takes_the_first_sample() {
    let ctrl = Controller::new(mode(TriggerMode::EstimateSampling), 0.0, &[1.0, 0.0], 0.8).unwrap();
    let o = ctrl.outputs();
    let c = ctrl.constants();
    // e = 0, nu = 0, dhat = 0, shat = sx x0 + CB u0 = -6.5 with u0 = uStart = 0.
    assert_eq!((o.u, o.yhat, o.e, o.dhat), (0.0, 0.8, 0.0, 0.0));
    assert!(close(o.shat, -6.5, 1e-14));
    // omega = -kx x0 - ku u0 - K sgn(shat) = 444.75 + 50
    assert!(close(o.omega, 494.75, 1e-14));
    assert!(close(ctrl.u_derivative(), 494.75 / 0.03, 1e-14));
    assert_eq!(
        (o.event_count, o.triggered, o.inter_event_time),
        (1, true, 0.0)
    );
    assert_eq!(ctrl.last_event_time(), 0.0);
    // Tzeno_0 = ln(1 + gamma / ((||A|| + lambda)(rho1_gain ||x0|| + beta1))) / ||A||, eq. (16)
    let na = c.norm_a;
    let tz = (1.0 + 1.0 / ((na + 20.0) * ((na + 20.0 * 1.7) * 1.0 + 1.0 / na))).ln() / na;
    assert!(close(o.zeno_bound, tz, 1e-13), "{} vs {tz}", o.zeno_bound);
    assert_eq!(o.next_event_time, 0.0);
}

#[test]
fn start_on_surface_gives_zero_shat() {
    for p in [
        Parameters {
            start_on_surface: true,
            ..Parameters::section_va(2)
        },
        Parameters::spring_mass_damper(),
    ] {
        let x0 = [0.3, -0.7];
        let y0 = p.model.c[0] * x0[0] + p.model.c[1] * x0[1];
        let ctrl = Controller::new(p, 0.0, &x0, y0).unwrap();
        let c = ctrl.constants();
        let u0 = -(c.sx[0] * x0[0] + c.sx[1] * x0[1]) / c.cb;
        assert_eq!(ctrl.outputs().u, u0);
        let scale = c.sx[0].abs() * x0[0].abs() + c.sx[1].abs() * x0[1].abs();
        assert!(
            ctrl.outputs().shat.abs() <= 4.0 * f64::EPSILON * scale,
            "{}",
            ctrl.outputs().shat
        );
    }
}

#[test]
fn omega_and_outputs_after_a_step() {
    // With derivatives: x(t+h) = x + h x', y(t+h) = y + h y', u ramps with omega / CB.
    let p = Parameters {
        trigger: TriggerMode::Periodic,
        ..Parameters::section_va(2)
    };
    let mut ctrl = Controller::new(p.clone(), 0.0, &[1.0, 0.0], 0.8).unwrap();
    let h = 0.01;
    ctrl.step(0.0, h, &held(&[1.0, 0.0], 0.8)).unwrap();
    let before = ctrl.outputs();
    let (x, xd, y, yd) = ([0.9, -0.2], [-0.1, 1.0], 0.45, 0.3);
    let fired = ctrl
        .step(
            h,
            h,
            &Inputs {
                x: &x,
                y,
                x_dot: Some(&xd),
                y_dot: Some(yd),
            },
        )
        .unwrap();
    assert!(fired);
    let o = ctrl.outputs();
    let c = ctrl.constants().clone();
    // omega_k at t = h from the sample: e = y - yhat(h), shat from eq. (9).
    let e_k = y - before.yhat;
    let nu_k = p.rho * e_k / (e_k.abs() + p.epsilon);
    let dhat_k = p.beta * e_k / c.cb + nu_k;
    let shat_k = c.sx[0] * x[0] + c.sx[1] * x[1] + c.cb * (before.u + dhat_k);
    let omega_k = -(c.kx[0] * x[0] + c.kx[1] * x[1]) - c.ku * before.u - p.k * shat_k.signum();
    assert!(close(o.omega, omega_k, 1e-12), "{} vs {omega_k}", o.omega);
    assert!(close(o.u, before.u + h * omega_k / c.cb, 1e-12));
    // Outputs at t + h.
    let y1 = y + h * yd;
    assert!(close(o.e, y1 - o.yhat, 1e-15));
    let nu1 = p.rho * o.e / (o.e.abs() + p.epsilon);
    assert!(close(o.dhat, p.beta * o.e / c.cb + nu1, 1e-12));
    let x1 = [x[0] + h * xd[0], x[1] + h * xd[1]];
    let shat1 = c.sx[0] * x1[0] + c.sx[1] * x1[1] + c.cb * (o.u + o.dhat);
    assert!(close(o.shat, shat1, 1e-11), "{} vs {shat1}", o.shat);
    assert_eq!((o.event_count, o.inter_event_time), (2, h));
}

#[test]
fn output_and_estimate_sampling_thresholds() {
    let x = [1.0, 0.0];
    for trigger in [TriggerMode::OutputSampling, TriggerMode::EstimateSampling] {
        let mut ctrl = Controller::new(mode(trigger), 0.0, &x, 0.8).unwrap();
        let g = ctrl.constants().g;
        let h = 1e-3;
        ctrl.step(0.0, h, &held(&x, 0.8)).unwrap();
        // y_k = yhat_k = 0.8: a deviation of 0.99 gamma / g does not fire, 1.01 does.
        assert!(!ctrl.step(h, h, &held(&x, 0.8 + 0.99 / g)).unwrap());
        assert!(!ctrl.step(2.0 * h, h, &held(&x, 0.8 - 0.99 / g)).unwrap());
        assert_eq!(ctrl.outputs().event_count, 1);
        let yhat_3 = ctrl.outputs().yhat;
        assert!(ctrl.step(3.0 * h, h, &held(&x, 0.8 + 1.01 / g)).unwrap());
        assert_eq!(ctrl.outputs().event_count, 2);
        assert_eq!(ctrl.last_event_time(), 3.0 * h);
        assert_eq!(ctrl.outputs().inter_event_time, 3.0 * h);
        // New samples: y_k = 0.8 + 1.01/g, yhat_k = yhat(3h).
        let y_k = 0.8 + 1.01 / g;
        let probe = match trigger {
            TriggerMode::OutputSampling => y_k,
            _ => yhat_3,
        };
        assert!(
            !ctrl.step(4.0 * h, h, &held(&x, probe + 0.99 / g)).unwrap(),
            "{}",
            trigger.name()
        );
        assert!(
            ctrl.step(5.0 * h, h, &held(&x, probe - 1.01 / g)).unwrap(),
            "{}",
            trigger.name()
        );
    }
}

#[test]
fn periodic_with_period_zero_triggers_at_every_communication_point_once() {
    let x = [1.0, 0.0];
    let mut ctrl = Controller::new(mode(TriggerMode::Periodic), 0.0, &x, 0.8).unwrap();
    let h = 1e-3;
    // The first step at t0 reports the t0 event without taking a second sample.
    assert!(ctrl.step(0.0, h, &held(&x, 0.8)).unwrap());
    assert_eq!(ctrl.outputs().event_count, 1);
    let mut t = h;
    for k in 2..=100 {
        assert!(ctrl.step(t, h, &held(&x, 0.8)).unwrap());
        assert_eq!(ctrl.outputs().event_count, k);
        t += h;
    }
    // Re-doing a step from a restored copy at the same instant is the same single event;
    // a second step at the very instant of the last evaluation does not sample again.
    let mut twice = Controller::new(mode(TriggerMode::Periodic), 0.0, &x, 0.8).unwrap();
    twice.step(0.0, h, &held(&x, 0.8)).unwrap();
    assert!(twice.step(h, h, &held(&x, 0.8)).unwrap());
    assert!(twice.step(h, h, &held(&x, 0.8)).unwrap());
    assert_eq!(twice.outputs().event_count, 2);
}

#[test]
fn periodic_with_a_period_and_accumulated_time() {
    let x = [1.0, 0.0];
    let p = Parameters {
        trigger: TriggerMode::Periodic,
        sample_period: 0.003,
        ..Parameters::section_va(2)
    };
    let mut ctrl = Controller::new(p, 0.0, &x, 0.8).unwrap();
    let h = 0.001; // t accumulates rounding: 0.1 + 0.2 style
    let mut t = 0.0;
    for k in 0..3000 {
        let fired = ctrl.step(t, h, &held(&x, 0.8)).unwrap();
        assert_eq!(fired, k % 3 == 0, "step {k} at t = {t}");
        assert!(close(
            ctrl.outputs().next_event_time,
            ctrl.last_event_time() + 0.003,
            1e-15
        ));
        t += h;
    }
    assert_eq!(ctrl.outputs().event_count, 1000);
}

#[test]
fn tau_min_is_honoured_in_every_mode() {
    let x = [1.0, 0.0];
    for trigger in TriggerMode::ALL {
        let p = Parameters {
            trigger,
            tau_min: 0.005,
            ..Parameters::section_va(2)
        };
        let mut ctrl = Controller::new(p, 0.0, &x, 0.8).unwrap();
        let g = ctrl.constants().g;
        let h = 0.001;
        let mut t = 0.0;
        let mut last = 0.0;
        for k in 0..500 {
            // Alternate far from every sample, so that every rule wants to fire.
            let y = if k % 2 == 0 {
                0.8 + 100.0 / g
            } else {
                0.8 - 100.0 / g
            };
            if ctrl.step(t, h, &held(&x, y)).unwrap() && k > 0 {
                assert!(
                    t - last >= 0.005 - 1e-9,
                    "{}: {} after {}",
                    trigger.name(),
                    t,
                    last
                );
                last = t;
            }
            if trigger != TriggerMode::Intermittent {
                assert!(close(
                    ctrl.outputs().next_event_time,
                    ctrl.last_event_time() + 0.005,
                    1e-15
                ));
            }
            t += h;
        }
        if trigger != TriggerMode::Intermittent {
            // Every rule fires as soon as tauMin allows: every 5 steps.
            assert_eq!(ctrl.outputs().event_count, 100, "{}", trigger.name());
        }
    }
}

#[test]
fn intermittent_fires_at_the_first_point_at_or_after_its_schedule() {
    let p = mode(TriggerMode::Intermittent);
    let x = [0.4, -0.1];
    let mut ctrl = Controller::new(p.clone(), 0.0, &x, 0.8).unwrap();
    let c = ctrl.constants().clone();
    // c_k and t_{k+1} at t0, semantics [I-4]: y_0 = yhat_0 = 0.8.
    let c0 = p.gamma * c.norm_c / (c.norm_a + 20.0) + c.rho1_gain * 0.8 + c.beta1;
    let t1 = p.theta * 0.8 / c0;
    assert!(
        close(ctrl.outputs().next_event_time, t1, 1e-14),
        "{} vs {t1}",
        ctrl.outputs().next_event_time
    );
    let mut rng = 7u64;
    let mut t = 0.0;
    let mut events = 1;
    for k in 0..3000 {
        let h = 1e-4 + 2e-3 * lcg(&mut rng);
        let scheduled = ctrl.outputs().next_event_time;
        let y = 0.8 * (1.0 + 0.5 * (k as f64 * 0.01).sin());
        let yhat_t = ctrl.outputs().yhat;
        let fired = ctrl.step(t, h, &held(&x, y)).unwrap();
        if k > 0 {
            assert_eq!(
                fired,
                t >= scheduled - 1e-6 * h,
                "t = {t}, scheduled {scheduled}"
            );
        }
        if fired && k > 0 {
            events += 1;
            // t_{k+1} = t_k + theta |yhat_k| / c_k with c_k from y_k = y(t_k).
            let ck = p.gamma * c.norm_c / (c.norm_a + 20.0) + c.rho1_gain * y.abs() + c.beta1;
            let next = t + p.theta * yhat_t.abs() / ck;
            assert!(close(ctrl.outputs().next_event_time, next, 1e-13));
        }
        t += h;
    }
    assert_eq!(ctrl.outputs().event_count, events);
    assert!(events > 10);
}

#[test]
fn zeno_bound_and_inter_event_time_at_events() {
    let p = mode(TriggerMode::Periodic);
    let mut ctrl = Controller::new(p, 0.0, &[1.0, 0.0], 0.8).unwrap();
    let c = ctrl.constants().clone();
    let h = 0.002;
    ctrl.step(0.0, h, &held(&[1.0, 0.0], 0.8)).unwrap();
    let x = [3.0, 4.0]; // ||x|| = 5
    ctrl.step(h, h, &held(&x, 0.8)).unwrap();
    let tz = (1.0 + 1.0 / ((c.norm_a + 20.0) * (c.rho1_gain * 5.0 + c.beta1))).ln() / c.norm_a;
    assert!(close(ctrl.outputs().zeno_bound, tz, 1e-13));
    assert_eq!(ctrl.outputs().inter_event_time, h);
}

#[test]
fn mismatched_inputs_are_a_step_error_and_change_nothing() {
    let mut ctrl = Controller::new(Parameters::section_va(2), 0.0, &[1.0, 0.0], 0.8).unwrap();
    let before = ctrl.outputs();
    assert!(ctrl.step(0.0, 1e-3, &held(&[1.0], 0.8)).is_err());
    assert_eq!(ctrl.outputs(), before);
    assert!(Controller::new(Parameters::section_va(2), 0.0, &[1.0], 0.8).is_err());
    let err = Controller::new(
        Parameters {
            epsilon: -1.0,
            ..Parameters::section_va(2)
        },
        0.0,
        &[1.0, 0.0],
        0.8,
    )
    .unwrap_err();
    assert_eq!(err.parameter, "epsilon");
}

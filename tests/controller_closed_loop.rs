//! Closed loop of the paper's Section V-A example (semantics section 8) in every trigger mode, with the
//! reference master of semantics section 4 and an exactly integrated plant.

mod controller_common;

use controller_common::{Run, closed_loop};
use etsmc::controller::{Parameters, TriggerMode};

const H: f64 = 1e-3;
const T_END: f64 = 30.0;

fn section_va(mode: TriggerMode, tol: f64) -> Run {
    let p = Parameters {
        trigger: mode,
        estimator_tolerance: tol,
        ..Parameters::section_va(2)
    };
    closed_loop(&p, &[1.0, 0.0], 0.5, 10.0, H, T_END)
}

fn report(label: &str, r: &Run) {
    eprintln!(
        "{label:>28}: events {:6}  final |y| {:.3e}  tail max |y| {:.3e}  inter-event min {:.4e} \
         mean {:.4e}  T_k < Tzeno: {} (min T_k/Tzeno {:.3})  tail max |shat| {:.3e} |e| {:.3e}",
        r.events,
        r.final_abs_y,
        r.tail_max_abs_y,
        r.min_iet,
        r.mean_iet,
        r.zeno_violations,
        r.min_iet_over_zeno,
        r.tail_max_abs_shat,
        r.tail_max_abs_e,
    );
}

#[test]
fn section_va_every_mode_converges_with_fewer_events_than_steps() {
    let steps = (T_END / H).round() as i32;
    for mode in TriggerMode::ALL {
        let r = section_va(mode, 1e-10);
        report(mode.name(), &r);
        assert!(
            r.tail_max_abs_y < 0.05,
            "{}: |y| = {} over the last 10%",
            mode.name(),
            r.tail_max_abs_y
        );
        if mode == TriggerMode::Periodic {
            // samplePeriod 0: the t0 sample plus one event at every later communication point.
            assert_eq!(r.events, steps, "periodic");
        } else {
            assert!(r.events < steps, "{}: {} events", mode.name(), r.events);
        }
    }
}

#[test]
fn section_va_periodic_with_a_sample_period() {
    let p = Parameters {
        trigger: TriggerMode::Periodic,
        sample_period: 0.01,
        ..Parameters::section_va(2)
    };
    let r = closed_loop(&p, &[1.0, 0.0], 0.5, 10.0, H, T_END);
    report("periodic samplePeriod 0.01", &r);
    assert_eq!(r.events, 3000);
    assert!((r.min_iet - 0.01).abs() < 1e-9 && (r.mean_iet - 0.01).abs() < 1e-9);
}

#[test]
fn section_va_event_counts_are_stable_in_the_tolerance() {
    for mode in [
        TriggerMode::OutputSampling,
        TriggerMode::EstimateSampling,
        TriggerMode::Intermittent,
    ] {
        let coarse = section_va(mode, 1e-10);
        let fine = section_va(mode, 1e-12);
        let rel = f64::from((coarse.events - fine.events).abs()) / f64::from(fine.events);
        eprintln!(
            "{:>28}: events at tolerance 1e-10: {}, at 1e-12: {}, relative difference {:.2e}",
            mode.name(),
            coarse.events,
            fine.events,
            rel
        );
        assert!(
            rel <= 0.01,
            "{}: {} vs {}",
            mode.name(),
            coarse.events,
            fine.events
        );
    }
}

/// Section V-B with semantics section 8's completions (x0 = [0.1, 0], d = 0.8 sin t, T = 50 s, h = 1 ms):
/// reported beside the paper's Table I (1084 output, 647 estimate, 2390 intermittent).
#[test]
fn spring_mass_damper_every_mode() {
    for mode in TriggerMode::ALL {
        let mut counts = Vec::new();
        let tolerances: &[f64] = if mode == TriggerMode::Periodic {
            &[1e-10]
        } else {
            &[1e-10, 1e-12]
        };
        for &tol in tolerances {
            let p = Parameters {
                trigger: mode,
                estimator_tolerance: tol,
                ..Parameters::spring_mass_damper()
            };
            let r = closed_loop(&p, &[0.1, 0.0], 0.8, 1.0, H, 50.0);
            report(&format!("V-B {} tol {tol:e}", mode.name()), &r);
            assert!(r.tail_max_abs_y.is_finite() && r.tail_max_abs_y < 1.0);
            counts.push(r.events);
        }
        let (first, last) = (counts[0], counts[counts.len() - 1]);
        let rel = f64::from((first - last).abs()) / f64::from(last);
        assert!(rel <= 0.01, "{}: {counts:?}", mode.name());
    }
}

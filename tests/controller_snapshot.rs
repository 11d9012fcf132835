//! Encode/decode of the controller's state: decoding and continuing is bit-identical.

mod controller_common;

use controller_common::ExactPlant;
use etsmc::controller::{Controller, Inputs, Outputs, Parameters, StepError, TriggerMode};
use state_codec::{Reader, Writer};

fn bits(o: &Outputs) -> Vec<u64> {
    vec![
        o.u.to_bits(),
        o.omega.to_bits(),
        o.shat.to_bits(),
        o.dhat.to_bits(),
        o.yhat.to_bits(),
        o.e.to_bits(),
        u64::from(o.triggered),
        o.event_count as u64,
        o.inter_event_time.to_bits(),
        o.next_event_time.to_bits(),
        o.zeno_bound.to_bits(),
    ]
}

fn drive(
    ctrl: &mut Controller,
    plant: &mut ExactPlant,
    k0: usize,
    k1: usize,
    h: f64,
) -> Vec<Vec<u64>> {
    let mut trace = Vec::new();
    let mut xs = vec![0.0; plant.n];
    for k in k0..k1 {
        let t = k as f64 * h;
        xs.copy_from_slice(plant.x.as_slice());
        let u0 = ctrl.outputs().u;
        let inputs = Inputs {
            x: &xs,
            y: plant.y(),
            x_dot: None,
            y_dot: None,
        };
        ctrl.step(t, h, &inputs).unwrap();
        let u1 = ctrl.outputs().u;
        plant.step(t, u0, (u1 - u0) / h);
        trace.push(bits(&ctrl.outputs()));
    }
    trace
}

#[test]
fn round_trip_continues_bit_identically() {
    let h = 1e-3;
    for trigger in TriggerMode::ALL {
        for params in [
            Parameters {
                trigger,
                ..Parameters::section_va(2)
            },
            Parameters {
                trigger,
                ..Parameters::spring_mass_damper()
            },
        ] {
            let x0 = [1.0, 0.0];
            let y0 = params.model.c[0];
            let mut plant = ExactPlant::new(&params, &x0, 0.5, 10.0, h);
            let mut ctrl = Controller::new(params.clone(), 0.0, &x0, y0).unwrap();
            drive(&mut ctrl, &mut plant, 0, 700, h);
            let mut blob = Vec::new();
            ctrl.encode_state(&mut Writer::new(&mut blob));
            let x_saved = plant.x.clone();
            let reference = drive(&mut ctrl, &mut plant, 700, 1400, h);

            // A fresh instance (different initial values) restored from the blob.
            let mut restored = Controller::new(params.clone(), 0.0, &[0.3, 0.2], 0.0).unwrap();
            let mut r = Reader::new(&blob);
            restored.decode_state(&mut r).unwrap();
            assert_eq!(r.remaining(), 0);
            plant.x.copy_from(&x_saved);
            let again = drive(&mut restored, &mut plant, 700, 1400, h);
            assert_eq!(reference, again, "{}", trigger.name());
        }
    }
}

#[test]
fn truncated_or_foreign_blobs_are_rejected_and_change_nothing() {
    let params = Parameters::section_va(2);
    let ctrl = Controller::new(params.clone(), 0.0, &[1.0, 0.0], 0.8).unwrap();
    let mut blob = Vec::new();
    ctrl.encode_state(&mut Writer::new(&mut blob));
    let mut other = Controller::new(params, 0.0, &[0.5, 0.5], 1.15).unwrap();
    let before = other.outputs();
    for cut in [0, 3, 8, blob.len() / 2, blob.len() - 1] {
        assert!(
            other.decode_state(&mut Reader::new(&blob[..cut])).is_err(),
            "cut {cut}"
        );
        assert_eq!(other.outputs(), before);
    }
    let mut bad_magic = blob.clone();
    bad_magic[0] ^= 0xff;
    assert!(other.decode_state(&mut Reader::new(&bad_magic)).is_err());
    // A state of an n = 3 controller does not fit an n = 2 one.
    let three = Controller::new(Parameters::section_va(3), 0.0, &[1.0, 0.0, 0.0], 0.8).unwrap();
    let mut blob3 = Vec::new();
    three.encode_state(&mut Writer::new(&mut blob3));
    let err = other.decode_state(&mut Reader::new(&blob3)).unwrap_err();
    assert!(err.0.contains("n = 3"), "{err}");
    assert_eq!(other.outputs(), before);
}

/// The whole dynamic state, as serialized.
fn encoded(ctrl: &Controller) -> Vec<u8> {
    let mut blob = Vec::new();
    ctrl.encode_state(&mut Writer::new(&mut blob));
    blob
}

/// A step that fails changes nothing (the FMU's failed step relies on it: it takes no copy
/// of the core): over its work budget, and where no step can succeed. The two cases of the
/// adversarial search in reliability/tests/conformance.rs, at the core.
#[test]
fn a_failed_step_changes_nothing() {
    let cases = [
        // (epsilon, rho, tolerance, trigger, x, y - y0, [x', y'], h, over budget?)
        (
            1e-9,
            1e3,
            1e-6,
            TriggerMode::OutputSampling,
            [0.34211509281380525, -0.03006669364019348],
            7.739741704426706e-6,
            [5.006193671132478, 0.002186996253537033, 1.09454478413082e-3],
            4.496598806216698e-4,
            true,
        ),
        (
            1e-12,
            1e6,
            1e-15,
            TriggerMode::EstimateSampling, // the default
            [553.6646427284702, 0.002630425651535152],
            -3.808509063674137e-12,
            [-13.398175589796233, 4721.624399965216, 27.154724661754255],
            11.24903314615116,
            false,
        ),
    ];
    for (epsilon, rho, tolerance, trigger, x, dy, derivatives, h, over_budget) in cases {
        let mut params = Parameters::section_va(2);
        params.epsilon = epsilon;
        params.rho = rho;
        params.estimator_tolerance = tolerance;
        params.trigger = trigger;
        params.model.b[1] = 1.0;
        let y0 = 0.8 * x[0] + 1.5 * x[1];
        let mut ctrl = Controller::new(params, 0.0, &x, y0).unwrap();
        let before = encoded(&ctrl);
        let inputs = Inputs {
            x: &x,
            y: y0 + dy,
            x_dot: Some(&derivatives[..2]),
            y_dot: Some(derivatives[2]),
        };
        let err = ctrl.step(0.0, h, &inputs).unwrap_err();
        assert_eq!(
            matches!(err, StepError::OverBudget(_)),
            over_budget,
            "{err:?}"
        );
        assert_eq!(encoded(&ctrl), before, "{err}");
    }
}

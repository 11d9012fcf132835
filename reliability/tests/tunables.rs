//! Tunable parameters: settable at step complete, effective from the next step, validated
//! together with nothing changed on a refusal.

use reliability::sim::{init_ok, record};
use reliability::{ERROR, Inst, OK, Which, bits};

const H: f64 = 1e-3;
const BEFORE: usize = 300;
const AFTER: usize = 300;

/// A change of tunable parameters: Real and Integer values by name.
type Change<'a> = (&'a [(&'a str, f64)], &'a [(&'a str, i32)]);

fn apply(inst: &Inst, (reals, ints): Change) {
    for (name, v) in reals {
        assert_eq!(
            inst.set_real_by(name, *v),
            OK,
            "{name}: {}",
            inst.take_text()
        );
    }
    for (name, v) in ints {
        assert_eq!(
            inst.set_integer(&[inst.vr(name)], &[*v]),
            OK,
            "{name}: {}",
            inst.take_text()
        );
    }
}

/// The serialized state with the FMI state code and the checksum cut out (what the model
/// and the layer hold).
fn payload(inst: &Inst) -> Vec<u8> {
    let s = inst.get_state_ok();
    let (_, bytes) = inst.serialize_fmu_state(s);
    let guid_len = u32::from_le_bytes(bytes[12..16].try_into().unwrap()) as usize;
    let code = 16 + guid_len + 8;
    bytes[code + 4..bytes.len() - 4].to_vec()
}

/// Outputs after the change: (tuned mid-run, restarted from the saved FMU state in a fresh
/// instance with the new values, never tuned).
fn three_runs(which: Which, change: Change) -> [Vec<Vec<u64>>; 3] {
    let tuned = Inst::new(which, "tuned");
    init_ok(&tuned, None, None);
    record(&tuned, 0, H, BEFORE);
    apply(&tuned, change);
    let tuned = record(&tuned, BEFORE, H, AFTER);

    let first = Inst::new(which, "first-half");
    init_ok(&first, None, None);
    record(&first, 0, H, BEFORE);
    let saved = first.get_state_ok();
    let (_, bytes) = first.serialize_fmu_state(saved);
    let restarted = Inst::new(which, "restarted");
    let (s, state) = restarted.deserialize_fmu_state(&bytes);
    assert_eq!(s, OK);
    assert_eq!(restarted.set_fmu_state(state), OK);
    apply(&restarted, change);
    let restarted = record(&restarted, BEFORE, H, AFTER);

    let plain = Inst::new(which, "plain");
    init_ok(&plain, None, None);
    record(&plain, 0, H, BEFORE);
    [tuned, restarted, record(&plain, BEFORE, H, AFTER)]
}

#[test]
fn a_change_mid_run_equals_a_restart_from_the_saved_state() {
    let cases: [(Which, Change); 10] = [
        (Which::Etsmc, (&[("K", 20.0)], &[])),
        // limits that leave u outside them: u moves to the nearest at the next step
        (Which::Etsmc, (&[("uMin", -2.0), ("uMax", 2.0)], &[])),
        (Which::Etsmc, (&[("uMax", 50.0)], &[("trigger", 2)])),
        (Which::Etsmc, (&[("gamma", 0.3), ("tauMin", 2e-3)], &[])),
        (Which::Etsmc, (&[("samplePeriod", 5e-3)], &[("trigger", 1)])),
        (Which::Etsmc, (&[("theta", 0.2)], &[("trigger", 4)])),
        (
            Which::Etsmc,
            (&[("estimatorTolerance", 1e-6)], &[("trigger", 2)]),
        ),
        (
            Which::Plant,
            (&[("dAmplitude", 2.0), ("dOffset", 0.4)], &[]),
        ),
        (Which::Plant, (&[("dFrequency", 3.0)], &[])),
        (Which::Plant, (&[("dPhase", 1.0)], &[])),
    ];
    for (which, change) in cases {
        let [tuned, restarted, plain] = three_runs(which, change);
        assert_eq!(tuned, restarted, "{which:?} {change:?}");
        assert_ne!(tuned, plain, "{which:?} {change:?} had no effect");
    }
}

/// Independent of the FMU-state machinery: the plant tuned at t equals a fresh plant that
/// starts at t from x(t) with the new disturbance (its exact discretization makes the two
/// agree to rounding).
#[test]
fn a_tuned_plant_equals_a_fresh_plant_started_there() {
    let t1 = BEFORE as f64 * H;
    let tuned = Inst::new(Which::Plant, "tuned");
    init_ok(&tuned, None, None);
    record(&tuned, 0, H, BEFORE);
    let x = tuned.read_real(&[tuned.vr("x[1]"), tuned.vr("x[2]")]).1;
    let change: Change = (
        &[("dAmplitude", 1.5), ("dFrequency", 4.0), ("dPhase", 0.3)],
        &[],
    );
    apply(&tuned, change);
    // d follows at once: 1.5 sin(4 t + 0.3) + dIn (0.1 cos(0.5 t) as last set by `record`).
    let d = tuned.get_real_by("d");
    let t_last = (BEFORE - 1) as f64 * H;
    let expected = 1.5 * (4.0 * t1 + 0.3).sin() + 0.1 * (0.5 * t_last).cos();
    assert!((d - expected).abs() < 1e-12, "d = {d}, expected {expected}");
    let tuned = record(&tuned, BEFORE, H, AFTER);

    let fresh = Inst::new(Which::Plant, "fresh");
    assert_eq!(fresh.setup_experiment(t1, None, None), OK);
    assert_eq!(fresh.enter_initialization_mode(), OK);
    assert_eq!(fresh.set_real_by("x0[1]", x[0]), OK);
    assert_eq!(fresh.set_real_by("x0[2]", x[1]), OK);
    apply(&fresh, change);
    assert_eq!(fresh.exit_initialization_mode(), OK);
    let fresh = record(&fresh, BEFORE, H, AFTER);
    for (a, b) in tuned.iter().zip(&fresh) {
        for (p, q) in a.iter().zip(b) {
            let (p, q) = (f64::from_bits(*p), f64::from_bits(*q));
            assert!((p - q).abs() <= 1e-12 * q.abs().max(1.0), "{p} vs {q}");
        }
    }
}

#[test]
fn a_refused_value_changes_nothing() {
    /// (FMU, the values of one fmi2SetReal call, the parameter the refusal names)
    type Refused<'a> = (Which, &'a [(&'a str, f64)], &'a str);
    let cases: [Refused; 7] = [
        (Which::Etsmc, &[("gamma", 0.5), ("K", -1.0)], "K"),
        (Which::Etsmc, &[("uMin", 1.0), ("uMax", 1.0)], "uMin"),
        (Which::Etsmc, &[("uMax", f64::NAN)], "uMax"),
        (Which::Etsmc, &[("tauMin", f64::NAN)], "tauMin"),
        (
            Which::Etsmc,
            &[("estimatorTolerance", 0.0)],
            "estimatorTolerance",
        ),
        (
            Which::Plant,
            &[("dAmplitude", 3.0), ("dFrequency", f64::INFINITY)],
            "dFrequency",
        ),
        (Which::Plant, &[("dOffset", f64::NAN)], "dOffset"),
    ];
    for (which, values, culprit) in cases {
        let inst = Inst::new(which, "refused");
        init_ok(&inst, None, None);
        record(&inst, 0, H, 50);
        let saved = inst.get_state_ok();
        let before = payload(&inst);
        let vrs: Vec<u32> = values.iter().map(|(n, _)| inst.vr(n)).collect();
        let vals: Vec<f64> = values.iter().map(|(_, v)| *v).collect();
        assert_eq!(inst.set_real(&vrs, &vals), ERROR, "{values:?}");
        let text = inst.take_text();
        assert!(
            text.contains(culprit) && text.contains("nothing changed"),
            "{text}"
        );
        // The first value of the call was not applied either.
        assert_eq!(payload(&inst), before, "{values:?}");
        // Restoring the saved state continues exactly as an undisturbed run.
        assert_eq!(inst.set_fmu_state(saved), OK);
        let resumed = record(&inst, 50, H, 50);
        let plain = Inst::new(which, "plain");
        init_ok(&plain, None, None);
        record(&plain, 0, H, 50);
        assert_eq!(resumed, record(&plain, 50, H, 50));
    }
    let inst = Inst::new(Which::Etsmc, "trigger");
    init_ok(&inst, None, None);
    let before = payload(&inst);
    assert_eq!(inst.set_integer(&[inst.vr("trigger")], &[9]), ERROR);
    assert_eq!(payload(&inst), before);
}

#[test]
fn tunables_are_settable_only_where_the_standard_allows() {
    for (which, name) in [(Which::Etsmc, "K"), (Which::Plant, "dAmplitude")] {
        let inst = Inst::new(which, "where");
        init_ok(&inst, None, None);
        assert_eq!(inst.set_real_by(name, 0.7), OK);
        assert_eq!(inst.get_real_by(name), 0.7);
        assert_eq!(inst.terminate(), OK);
        assert_eq!(inst.set_real_by(name, 0.8), ERROR);
        assert!(bits(&[inst.get_real_by(name)]) == bits(&[0.7]));
    }
}

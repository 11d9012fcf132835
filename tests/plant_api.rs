//! Plant API behaviour: defaults, validation, derivatives, the discretization cache and
//! the serialized state.

use etsmc::linear_model::LinearModel;
use etsmc::plant::{Plant, PlantParameters};
use nalgebra::{DMatrix, DVector};
use state_codec::{Reader, Writer};

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn section_va_defaults() {
    let p = PlantParameters::section_va(2);
    assert_eq!(p.model, LinearModel::section_va(2));
    assert_eq!(p.x0, DVector::from_vec(vec![1.0, 0.0]));
    assert_eq!(
        (p.d_amplitude, p.d_frequency, p.d_phase, p.d_offset),
        (0.5, 10.0, 0.0, 0.0)
    );

    let p = PlantParameters::section_va(4);
    assert_eq!(p.model, LinearModel::section_va(4));
    assert_eq!(p.x0, DVector::from_vec(vec![1.0, 0.0, 0.0, 0.0]));

    let p = PlantParameters::section_va(1);
    assert_eq!(p.model, LinearModel::section_va(1));
    assert_eq!(p.x0, DVector::from_element(1, 1.0));
    for n in 1..6 {
        PlantParameters::section_va(n).validate().unwrap();
    }
}

#[test]
fn validation_names_the_parameter() {
    let broken = |change: fn(&mut PlantParameters)| {
        let mut p = PlantParameters::section_va(2);
        change(&mut p);
        p
    };
    let cases = [
        ("A", PlantParameters::section_va(0)),
        ("A", broken(|p| p.model.a = DMatrix::zeros(2, 3))),
        ("A", broken(|p| p.model.a[(1, 0)] = f64::NAN)),
        ("B", broken(|p| p.model.b = DVector::zeros(3))),
        ("B", broken(|p| p.model.b[1] = f64::INFINITY)),
        ("C", broken(|p| p.model.c = DVector::zeros(1))),
        ("C", broken(|p| p.model.c[0] = f64::NEG_INFINITY)),
        ("x0", broken(|p| p.x0 = DVector::zeros(4))),
        ("x0", broken(|p| p.x0[1] = f64::NAN)),
        ("dAmplitude", broken(|p| p.d_amplitude = f64::NAN)),
        ("dFrequency", broken(|p| p.d_frequency = f64::INFINITY)),
        ("dPhase", broken(|p| p.d_phase = f64::NAN)),
        ("dOffset", broken(|p| p.d_offset = -f64::INFINITY)),
    ];
    for (name, p) in cases {
        let err = p.validate().unwrap_err();
        assert_eq!(err.parameter, name, "{err}");
        let text = err.to_string();
        assert!(text.contains(name), "{text}");
        assert!(
            ["finite", "entries", "square", "empty"]
                .iter()
                .any(|rule| text.contains(rule)),
            "{text}"
        );
        assert_eq!(Plant::new(p, 0.0).unwrap_err(), err);
    }
    // The NaN entry is located: A[2,1] in 1-based (row, column).
    let p = broken(|p| p.model.a[(1, 0)] = f64::NAN);
    assert!(p.validate().unwrap_err().message.contains("A[2,1]"));
}

#[test]
fn derivatives_and_disturbance() {
    let mut p = PlantParameters::section_va(3);
    p.d_phase = 0.3;
    p.d_offset = -0.1;
    p.model.a[(2, 0)] = 0.25;
    p.model.b[2] = 0.5;
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.set_state(&[0.4, -1.2, 2.0]);
    let (t, u, d_in): (f64, f64, f64) = (1.7, 0.9, 0.05);
    let d = 0.5 * (10.0 * t + 0.3).sin() - 0.1 + d_in;
    assert_eq!(plant.disturbance(t, d_in), d);
    let x = DVector::from_vec(vec![0.4, -1.2, 2.0]);
    let expected = &p.model.a * &x + &p.model.b * (u + d);
    let mut out = [0.0; 3];
    plant.x_dot_into(t, u, d_in, &mut out);
    for i in 0..3 {
        assert!((out[i] - expected[i]).abs() <= 1e-15 * expected.amax());
    }
    let y_dot = p.model.c.dot(&expected);
    assert!((plant.y_dot(t, u, d_in) - y_dot).abs() <= 1e-14 * y_dot.abs());
    assert_eq!(plant.y(), p.model.c.dot(&x));
}

#[test]
fn step_moves_time_and_state() {
    let mut plant = Plant::new(PlantParameters::section_va(2), 2.0).unwrap();
    assert_eq!(plant.time(), 2.0);
    assert_eq!(plant.x(), &[1.0, 0.0]);
    assert_eq!(plant.y(), 0.8);
    plant.step(2.0, 0.5, 0.0, 0.0, 0.0).unwrap();
    assert_eq!(plant.time(), 2.5);
    assert_ne!(plant.x(), &[1.0, 0.0]);
}

/// Steps `plant` with the given step sizes, building a fresh plant (empty cache) for
/// every step as the reference, and requires bit-identical states.
fn same_as_uncached(params: &PlantParameters, hs: &[f64], steps: usize) {
    let mut cached = Plant::new(params.clone(), 0.0).unwrap();
    let mut fresh_x = params.x0.iter().copied().collect::<Vec<_>>();
    let mut t = 0.0;
    for k in 0..steps {
        let h = hs[k % hs.len()];
        let u0 = (0.3 * k as f64).cos();
        let u_dot = 0.1 * (k % 3) as f64;
        let d_in = 0.01 * k as f64;
        cached.step(t, h, u0, u_dot, d_in).unwrap();
        let mut fresh = Plant::new(params.clone(), t).unwrap();
        fresh.set_state(&fresh_x);
        fresh.step(t, h, u0, u_dot, d_in).unwrap();
        fresh_x.copy_from_slice(fresh.x());
        assert_eq!(bits(cached.x()), bits(&fresh_x), "step {k}, h = {h}");
        assert!(cached.cached_step_sizes() <= 4);
        t += h;
    }
}

#[test]
fn cache_does_not_change_results() {
    let p = PlantParameters::section_va(2);
    same_as_uncached(&p, &[1e-3, 0.1], 60); // alternating: both cached
    same_as_uncached(&p, &[0.01, 0.02, 0.03, 0.04, 0.05, 0.06], 60); // > 4: evictions
    same_as_uncached(&p, &[0.01, 0.02, 0.01, 0.03, 0.04, 0.05, 0.01], 70); // LRU reuse
    // Fixed step: one discretization.
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    for k in 0..10 {
        plant.step(k as f64 * 1e-3, 1e-3, 0.0, 0.0, 0.0).unwrap();
    }
    assert_eq!(plant.cached_step_sizes(), 1);
}

#[test]
fn changing_the_frequency_drops_the_cache() {
    let p = PlantParameters::section_va(2);
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    plant.step(0.0, 0.1, 1.0, 0.0, 0.0).unwrap();
    let x1 = plant.x().to_vec();
    plant.set_disturbance(0.7, 3.0, 0.2, 0.1).unwrap();
    plant.step(0.1, 0.1, 1.0, 0.0, 0.0).unwrap();

    let q = PlantParameters {
        d_amplitude: 0.7,
        d_frequency: 3.0,
        d_phase: 0.2,
        d_offset: 0.1,
        ..p.clone()
    };
    let mut reference = Plant::new(q, 0.1).unwrap();
    reference.set_state(&x1);
    reference.step(0.1, 0.1, 1.0, 0.0, 0.0).unwrap();
    assert_eq!(bits(plant.x()), bits(reference.x()));

    let before = plant.x().to_vec();
    let err = plant.set_disturbance(f64::NAN, 3.0, 0.0, 0.0).unwrap_err();
    assert_eq!(err.parameter, "dAmplitude");
    assert_eq!(plant.params().d_amplitude, 0.7);
    assert_eq!(plant.x(), &before[..]);
}

fn run(plant: &mut Plant, t0: f64, steps: usize) -> Vec<Vec<u64>> {
    let mut t = t0;
    let mut out = Vec::new();
    for k in 0..steps {
        let h = if k % 2 == 0 { 1e-3 } else { 0.02 };
        plant.step(t, h, (t * 3.0).sin(), 0.5, 0.01).unwrap();
        t += h;
        out.push(bits(plant.x()));
    }
    out
}

#[test]
fn encode_decode_continues_bit_identically() {
    let mut p = PlantParameters::section_va(3);
    p.d_phase = 0.4;
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    run(&mut plant, 0.0, 37);
    let t_saved = plant.time();
    let mut blob = Vec::new();
    plant.encode_state(&mut Writer::new(&mut blob));
    let expected = run(&mut plant.clone(), t_saved, 50);

    // Into the same plant after it moved on.
    run(&mut plant, t_saved, 11);
    let mut r = Reader::new(&blob);
    plant.decode_state(&mut r).unwrap();
    assert_eq!(r.remaining(), 0);
    assert_eq!(plant.time().to_bits(), t_saved.to_bits());
    assert_eq!(run(&mut plant, t_saved, 50), expected);

    // Into a fresh plant (empty cache).
    let mut other = Plant::new(p.clone(), 0.0).unwrap();
    other.decode_state(&mut Reader::new(&blob)).unwrap();
    assert_eq!(run(&mut other, t_saved, 50), expected);

    // Tuned disturbance parameters travel with the state.
    let mut tuned = Plant::new(p.clone(), 0.0).unwrap();
    tuned.set_disturbance(0.1, 2.0, 0.0, 0.3).unwrap();
    tuned.decode_state(&mut Reader::new(&blob)).unwrap();
    assert_eq!(tuned.params(), &p);
    assert_eq!(run(&mut tuned, t_saved, 50), expected);
}

#[test]
fn corrupted_state_is_rejected_and_leaves_the_plant_unchanged() {
    let p = PlantParameters::section_va(2);
    let mut plant = Plant::new(p.clone(), 0.0).unwrap();
    run(&mut plant, 0.0, 5);
    let mut blob = Vec::new();
    plant.encode_state(&mut Writer::new(&mut blob));

    let mut target = Plant::new(p.clone(), 0.0).unwrap();
    run(&mut target, 0.0, 9);
    let x_before = bits(target.x());
    let t_before = target.time();
    let check_unchanged = |t: &Plant| {
        assert_eq!(bits(t.x()), x_before);
        assert_eq!(t.time(), t_before);
        assert_eq!(t.params(), &p);
    };

    for len in 0..blob.len() {
        assert!(
            target.decode_state(&mut Reader::new(&blob[..len])).is_err(),
            "len {len}"
        );
        check_unchanged(&target);
    }
    let mut bad_tag = blob.clone();
    bad_tag[0] ^= 0xff;
    assert!(target.decode_state(&mut Reader::new(&bad_tag)).is_err());
    let mut bad_version = blob.clone();
    bad_version[4] = 9;
    assert!(target.decode_state(&mut Reader::new(&bad_version)).is_err());
    let mut nan_param = blob.clone();
    let at = blob.len() - 8 * 3; // dFrequency
    nan_param[at..at + 8].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
    let err = target
        .decode_state(&mut Reader::new(&nan_param))
        .unwrap_err();
    assert!(err.0.contains("dFrequency"), "{err}");
    check_unchanged(&target);

    // A state from a plant of another dimension.
    let mut big = Plant::new(PlantParameters::section_va(3), 0.0).unwrap();
    let mut big_blob = Vec::new();
    big.step(0.0, 0.1, 0.0, 0.0, 0.0).unwrap();
    big.encode_state(&mut Writer::new(&mut big_blob));
    assert!(target.decode_state(&mut Reader::new(&big_blob)).is_err());
    check_unchanged(&target);
}

/// A stiff A whose step norm ||A h|| (1e12) made nalgebra's scaling-and-squaring ask for an
/// unbounded number of squarings: the step never returned. Now the step is computed:
/// x1 = x1(0) e^(-1e15 h) = 0 and x2 = x2(0) e^(-h), the latter only to 1e-5 (7e-6 here):
/// the 2^40 scaling that the fast mode needs costs the slow one that many digits in the
/// squarings, a limit of scaling and squaring on so stiff a plant.
#[test]
fn a_very_stiff_plant_steps() {
    let mut p = PlantParameters::section_va(2);
    p.model.a = DMatrix::from_row_slice(2, 2, &[-1e15, 0.0, 0.0, -1.0]);
    p.model.b = DVector::from_vec(vec![0.0, 0.0]);
    p.x0 = DVector::from_vec(vec![1.0, 2.0]);
    let mut plant = Plant::new(p, 0.0).unwrap();
    plant.step(0.0, 1e-3, 0.0, 0.0, 0.0).unwrap();
    assert_eq!(plant.x()[0], 0.0);
    let want = 2.0 * (-1e-3f64).exp();
    assert!(
        (plant.x()[1] - want).abs() <= 1e-5 * want,
        "{}",
        plant.x()[1]
    );
}

/// Finite parameters whose exponential is not finite (A = [[0, f64::MAX], [1e-300, -0.5]],
/// found by the abuse harness: the step hung) give an error at once and change nothing.
#[test]
fn a_plant_whose_discretization_overflows_refuses_the_step() {
    let mut p = PlantParameters::section_va(2);
    p.model.a = DMatrix::from_row_slice(2, 2, &[0.0, f64::MAX, 1e-300, -0.5]);
    let mut plant = Plant::new(p, 0.0).unwrap();
    let before = bits(plant.x());
    let err = plant.step(0.0, 1e-3, 0.0, 0.0, 0.0).unwrap_err();
    assert!(
        err.contains("double precision") && err.contains("h = 0.001"),
        "{err}"
    );
    assert_eq!(bits(plant.x()), before);
    assert_eq!(plant.time(), 0.0);
}

//! Importer-side tests of the FMI 3.0 FMUs, where FMI 3.0 changes what the FMI 2.0 tests
//! check: configuration mode and the structural parameter n, refusals and their messages
//! (which name FMI 3.0 functions), the after-error rule, FMU-state round trips, freed
//! instances and states, pointers of the other version, and Model Exchange's modes against
//! the plant's equation x' = A x + B (u + d) (semantics section 1).
use fmu_host::fmi3::instance::{FmuState, InstanceOptions};
use fmu_host::library::Interface::{CoSimulation as CS, ModelExchange as ME};
use fmu_host::status::Status;
use reliability::fmi3::{Inst3, N_VR};
use reliability::{ERROR, Inst, OK, Which, bits};

/// The tests run one at a time: a freed instance or state must not be given to another test's
/// thread at the same address while a test checks that it is refused.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn turn() -> std::sync::MutexGuard<'static, ()> {
    ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner())
}

/// The controller's inputs of a closed loop at rest, and its outputs after each step.
fn init_and_step(c: &Inst3, n: usize, steps: usize, t0: f64) -> Vec<u64> {
    let mut out = Vec::new();
    for k in 0..steps {
        let t = t0 + k as f64 * 1e-3;
        let x: Vec<f64> = (0..n).map(|i| (i as f64 + 1.0) * (t + 0.1).cos()).collect();
        assert_eq!(c.set_float64(&[c.vr("x")], &x), OK, "{}", c.take_text());
        assert_eq!(c.do_step(t, 1e-3).0, OK, "{}", c.take_text());
        out.extend(bits(&c.f64s("u", 1)));
        out.extend(bits(&c.f64s("yhat", 1)));
    }
    out
}

/// A Co-Simulation controller of dimension n, initialized.
fn controller(name: &str, n: u64) -> Inst3 {
    let c = Inst3::new(Which::Etsmc, CS, name);
    assert_eq!(c.configure_n(n), OK, "{}", c.take_text());
    assert_eq!(c.enter_initialization_mode(None, 0.0, None), OK);
    // C B = 0.02 (relative degree one, semantics section 1)
    let mut b = vec![0.0; n as usize];
    b[n as usize - 1] = 0.02;
    assert_eq!(c.set_float64(&[c.vr("B")], &b), OK, "{}", c.take_text());
    let ones = vec![1.0; n as usize];
    assert_eq!(c.set_float64(&[c.vr("C")], &ones), OK, "{}", c.take_text());
    assert_eq!(c.exit_initialization_mode(), OK, "{}", c.take_text());
    c
}

#[test]
fn configuration_mode_sets_n_and_resizes_the_arrays() {
    let _turn = turn();
    let c = Inst3::new(Which::Etsmc, CS, "configure");
    assert_eq!(c.enter_configuration_mode(), OK);
    assert_eq!(c.set_uint64(&[N_VR], &[17]), ERROR);
    assert!(c.take_text().contains("n = 17 is outside 1..=16"));
    // the refusal is an error: only fmi3Reset leaves it
    assert_eq!(c.exit_configuration_mode(), ERROR);
    assert!(c.take_text().contains("fmi3ExitConfigurationMode"));
    assert_eq!(c.set_uint64(&[N_VR], &[3]), ERROR);
    assert_eq!(c.reset(), OK);
    assert_eq!(c.configure_n(3), OK, "{}", c.take_text());
    let mut n = [0u64];
    assert_eq!(c.get_uint64(&[N_VR], &mut n), OK);
    assert_eq!(n, [3]);
    assert_eq!(c.enter_initialization_mode(None, 0.0, None), OK);
    // C has n elements now
    let (s, _) = c.read_f64(&[c.vr("C")], 2);
    assert_eq!(s, ERROR);
    assert!(
        c.take_text()
            .contains("nValues = 2, but the value references hold 3 values")
    );
    assert_eq!(c.reset(), OK);
    assert_eq!(c.configure_n(3), OK);
    assert_eq!(c.enter_initialization_mode(None, 0.0, None), OK);
    assert_eq!(c.read_f64(&[c.vr("C")], 3).0, OK);
    assert_eq!(c.read_f64(&[c.vr("A")], 9).0, OK);
    // n is structural: refused from initialization on, and so is configuration mode
    assert_eq!(c.set_uint64(&[N_VR], &[4]), ERROR);
    assert!(c.take_text().contains("structural parameter"));
    assert_eq!(c.reset(), OK);
    assert_eq!(c.enter_initialization_mode(None, 0.0, None), OK);
    assert_eq!(c.enter_configuration_mode(), ERROR);
    assert!(c.take_text().contains("fmi3EnterConfigurationMode"));
    // after reset n is back at its start value 2
    assert_eq!(c.reset(), OK);
    assert_eq!(c.get_uint64(&[N_VR], &mut n), OK);
    assert_eq!(n, [2]);
}

/// A call on an instance, returning its status.
type Call = fn(&Inst3) -> Status;

#[test]
fn refusals_name_the_fmi3_function() {
    let _turn = turn();
    let c = Inst3::new(Which::Etsmc, CS, "refusals");
    let cases: [(&str, Call); 4] = [
        ("fmi3DoStep", |c| c.do_step(0.0, 1e-3).0),
        ("fmi3EnterEventMode", |c| c.enter_event_mode()),
        ("fmi3ExitInitializationMode", |c| {
            c.exit_initialization_mode()
        }),
        ("fmi3SetFloat64", |c| c.set_float64(&[c.vr("C")], &[1.0])),
    ];
    for (f, call) in &cases {
        assert_eq!(c.reset(), OK);
        assert_eq!(call(&c), ERROR, "{f}");
        let text = c.take_text();
        assert!(text.contains(f), "{f}: {text}");
        assert!(!text.contains("fmi2"), "{f}: {text}");
    }
    assert_eq!(c.reset(), OK);
    let unknown = c.lib.md.unknown_vr();
    assert_eq!(c.read_f64(&[unknown], 1).0, ERROR);
    assert!(
        c.take_text()
            .contains(&format!("unknown value reference {unknown}"))
    );
    assert_eq!(c.reset(), OK);
    let mut k = [0];
    assert_eq!(c.get_int32(&[N_VR], &mut k), ERROR);
    assert!(
        c.take_text()
            .contains("\"n\", a UInt64 variable, not Int32")
    );
    // a wrong token: no instance, and a message naming the function
    let msgs = Inst3::instantiate_with(
        Which::Etsmc,
        InstanceOptions {
            name: "token",
            token: Some("{not-this-one}"),
            ..Default::default()
        },
    )
    .err()
    .expect("a wrong instantiationToken is refused");
    assert!(
        msgs.iter()
            .any(|m| m.message.contains("fmi3InstantiateCoSimulation")),
        "{msgs:?}"
    );
}

#[test]
fn state_round_trips_continue_bit_identically() {
    let _turn = turn();
    for n in [2u64, 3] {
        let c = controller("round-trip", n);
        init_and_step(&c, n as usize, 30, 0.0);
        let (s, mut saved) = c.get_fmu_state();
        assert_eq!(s, OK);
        let (s, blob) = c.serialize_fmu_state(saved);
        assert_eq!(s, OK);
        let first = init_and_step(&c, n as usize, 40, 0.03);
        assert_eq!(c.set_fmu_state(saved), OK);
        assert_eq!(
            init_and_step(&c, n as usize, 40, 0.03),
            first,
            "n = {n}: set"
        );
        // deserialized into another instance of the same n
        let other = controller("deserialized", n);
        let (s, mut restored) = other.deserialize_fmu_state(&blob);
        assert_eq!(s, OK, "{}", other.take_text());
        assert_eq!(other.set_fmu_state(restored), OK);
        assert_eq!(
            init_and_step(&other, n as usize, 40, 0.03),
            first,
            "n = {n}: deserialized"
        );
        // broken blobs
        let mut flipped = blob.clone();
        flipped[blob.len() / 2] ^= 4;
        for bad in [&blob[..blob.len() - 1], &[][..], &flipped[..]] {
            assert_eq!(other.deserialize_fmu_state(bad).0, ERROR);
            assert!(other.take_text().contains("fmi3DeserializeFMUState"));
            assert_eq!(other.reset(), OK);
        }
        // an instance of another n refuses the state and the blob
        let m = controller("other-n", n + 1);
        assert_eq!(m.set_fmu_state(saved), ERROR);
        assert!(
            m.take_text()
                .contains(&format!("the state was taken with n = {n}"))
        );
        let m = controller("other-n-blob", n + 1);
        assert_eq!(m.deserialize_fmu_state(&blob).0, ERROR);
        assert!(m.take_text().contains("fmi3DeserializeFMUState"));
        assert_eq!(c.free_fmu_state(&mut saved), OK);
        assert_eq!(other.free_fmu_state(&mut restored), OK);
    }
}

#[test]
fn after_an_error_an_own_state_restores_the_instance() {
    let _turn = turn();
    let c = controller("after-error", 2);
    init_and_step(&c, 2, 10, 0.0);
    let (_, saved) = c.get_fmu_state();
    let expected = init_and_step(&c, 2, 20, 0.01);
    assert_eq!(c.set_fmu_state(saved), OK);
    // a wrong call: the instance is in the error state, where stepping is refused
    assert_eq!(c.do_step(5.0, 1e-3).0, ERROR);
    assert_eq!(c.do_step(0.01, 1e-3).0, ERROR);
    assert!(c.take_text().contains("fmi3DoStep"));
    assert_eq!(c.set_fmu_state(saved), OK, "{}", c.take_text());
    assert_eq!(init_and_step(&c, 2, 20, 0.01), expected);
}

#[test]
fn freed_instances_and_states_are_refused() {
    let _turn = turn();
    let c = Inst3::new(Which::Plant, ME, "freed");
    let lib = c.lib.clone();
    assert_eq!(c.enter_initialization_mode(None, 0.0, None), OK);
    let (s, mut state) = c.get_fmu_state();
    assert_eq!(s, OK);
    let freed_state: FmuState = state;
    assert_eq!(c.free_fmu_state(&mut state), OK);
    assert!(state.is_null(), "fmi3FreeFMUState sets the pointer to NULL");
    assert_eq!(c.set_fmu_state(freed_state), ERROR);
    assert!(c.take_text().contains("fmi3SetFMUState"));
    let p = c.c;
    drop(c);
    let t = &lib.table;
    let mut x = [0.0; 2];
    let vrs = [lib.md.variable("x").unwrap().vr];
    for round in 0..2 {
        // SAFETY: a freed instance, which the library must refuse without reading it.
        unsafe {
            assert_eq!(
                t.fmi3GetFloat64(p, vrs.as_ptr(), 1, x.as_mut_ptr(), 2),
                ERROR
            );
            assert_eq!(t.fmi3EnterEventMode(p), ERROR);
            assert_eq!(t.fmi3Reset(p), ERROR);
            assert_eq!(t.fmi3EnterConfigurationMode(p), ERROR);
            // freed again: nothing happens
            t.fmi3FreeInstance(p);
        }
        let _ = round;
    }
}

#[test]
fn pointers_of_the_other_version_are_refused() {
    let _turn = turn();
    for which in Which::BOTH {
        let v2 = Inst::new(which, "fmi2-side");
        let v3 = Inst3::new(which, CS, "fmi3-side");
        let (t2, t3) = (v2.table(), v3.table());
        let mut x = [0.0; 1];
        let vrs = [1u32];
        // SAFETY: components of the other version, refused without being dereferenced as
        // the library's own; the other arguments are valid.
        unsafe {
            assert_eq!(t3.fmi3EnterConfigurationMode(v2.c), ERROR);
            assert_eq!(
                t3.fmi3GetFloat64(v2.c, vrs.as_ptr(), 1, x.as_mut_ptr(), 1),
                ERROR
            );
            assert_eq!(
                t3.fmi3EnterInitializationMode(v2.c, false, 0.0, 0.0, false, 0.0),
                ERROR
            );
            assert_eq!(t2.fmi2SetupExperiment(v3.c, 0, 0.0, 0.0, 0, 0.0), ERROR);
            assert_eq!(t2.fmi2GetReal(v3.c, vrs.as_ptr(), 1, x.as_mut_ptr()), ERROR);
            // freeing through the other version frees nothing
            t3.fmi3FreeInstance(v2.c);
            t2.fmi2FreeInstance(v3.c);
        }
        assert_eq!(v2.setup_experiment(0.0, None, None), OK);
        assert_eq!(v2.enter_initialization_mode(), OK);
        assert_eq!(v3.enter_initialization_mode(None, 0.0, None), OK);
        // in-memory FMU states across versions
        let (s2, mut st2) = v2.get_fmu_state();
        let (s3, mut st3) = v3.get_fmu_state();
        assert_eq!((s2, s3), (OK, OK));
        assert_eq!(v3.set_fmu_state(st2 as FmuState), ERROR);
        assert!(v3.take_text().contains("fmi3SetFMUState"));
        assert_eq!(v2.set_fmu_state(st3 as _), ERROR);
        // A serialized state is bytes of the model (its variable table of n = 2), not of
        // the version: an FMI 2.0 blob deserializes into an FMI 3.0 state of n = 2, which
        // restores the instance; an instance of n = 3 refuses it.
        assert_eq!(v3.reset(), OK);
        assert_eq!(v3.enter_initialization_mode(None, 0.0, None), OK);
        let (s, blob2) = v2.serialize_fmu_state(st2);
        assert_eq!(s, OK);
        let (s, mut from2) = v3.deserialize_fmu_state(&blob2);
        assert_eq!(s, OK, "{}", v3.take_text());
        assert_eq!(v3.set_fmu_state(from2), OK);
        assert_eq!(v3.free_fmu_state(&mut from2), OK);
        let v3n3 = Inst3::new(which, CS, "fmi3-n3");
        assert_eq!(v3n3.configure_n(3), OK);
        assert_eq!(v3n3.enter_initialization_mode(None, 0.0, None), OK);
        assert_eq!(v3n3.deserialize_fmu_state(&blob2).0, ERROR);
        assert_eq!(v2.free_fmu_state(&mut st2), OK);
        assert_eq!(v3.reset(), OK);
        assert_eq!(v3.free_fmu_state(&mut st3), OK);
    }
}

#[test]
fn model_exchange_modes_and_the_plant_derivatives_for_n_3() {
    let _turn = turn();
    let p = Inst3::new(Which::Plant, ME, "me-plant");
    assert_eq!(p.configure_n(3), OK, "{}", p.take_text());
    assert_eq!(p.enter_initialization_mode(None, 0.0, None), OK);
    let a = [0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -6.0, -11.0, -6.0];
    let b = [0.0, 0.0, 1.0];
    for (name, v) in [("A", &a[..]), ("B", &b[..]), ("dAmplitude", &[0.0][..])] {
        assert_eq!(
            p.set_float64(&[p.vr(name)], v),
            OK,
            "{name}: {}",
            p.take_text()
        );
    }
    assert_eq!(p.exit_initialization_mode(), OK, "{}", p.take_text());
    let (s, nx) = p.number_of_continuous_states();
    assert_eq!((s, nx), (OK, 3));
    // event mode: the discrete-state update, then continuous-time mode
    let (s, info) = p.update_discrete_states();
    assert_eq!(s, OK);
    assert!(!info.discrete_states_need_update && !info.terminate_simulation);
    assert_eq!(
        p.set_continuous_states(&[1.0, 2.0, 3.0]),
        ERROR,
        "only in continuous-time mode"
    );
    assert_eq!(p.reset(), OK);
    assert_eq!(p.configure_n(3), OK);
    assert_eq!(p.enter_initialization_mode(None, 0.0, None), OK);
    for (name, v) in [("A", &a[..]), ("B", &b[..]), ("dAmplitude", &[0.0][..])] {
        assert_eq!(p.set_float64(&[p.vr(name)], v), OK);
    }
    assert_eq!(p.exit_initialization_mode(), OK);
    assert_eq!(p.update_discrete_states().0, OK);
    assert_eq!(p.enter_continuous_time_mode(), OK);
    let x = [1.0, -2.0, 0.5];
    let u = 0.25;
    assert_eq!(p.set_time(0.1), OK);
    assert_eq!(p.set_continuous_states(&x), OK);
    assert_eq!(p.set_float64(&[p.vr("u")], &[u]), OK);
    let mut dx = [0.0; 3];
    assert_eq!(p.get_derivatives(&mut dx), OK);
    // x' = A x + B u (d = 0), each row a short sum exact in binary
    let expected: Vec<f64> = (0..3)
        .map(|i| (0..3).map(|j| a[3 * i + j] * x[j]).sum::<f64>() + b[i] * u)
        .collect();
    assert_eq!(bits(&dx), bits(&expected));
    assert_eq!(p.completed_integrator_step().0, OK);
    assert_eq!(p.enter_event_mode(), OK);
    assert_eq!(p.enter_continuous_time_mode(), OK);
    assert_eq!(p.get_derivatives(&mut [0.0; 2]), ERROR, "nx = 3");
    assert!(p.take_text().contains("fmi3GetContinuousStateDerivatives"));
    assert_eq!(p.reset(), OK);
}

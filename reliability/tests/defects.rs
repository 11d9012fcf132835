//! Defects found by the abuse harness, as failing tests (each names the proposed fix).
use reliability::sim::{init_ok, set_ctrl_inputs};
use reliability::{ERROR, FATAL, Inst, OK, Which, status_name};

/// Controller: a DoStep with a tiny positive h (5e-324, found by the abuse harness) must
/// return fmi2Error, not panic into fmi2Fatal (`f64::clamp` with NaN bounds panicked in the
/// estimator's stage solver, src/controller/estimator.rs, when this was found).
#[test]
fn huge_inputs_or_step_are_an_error_not_a_panic() {
    let mut found = Vec::new();
    for (x, h) in [
        (0.0, 5e-324),
        (0.3, 5e-324),
        (0.0, 1e-320),
        (1e300, 1e-3),
        (1.0, 1e300),
    ] {
        let c = Inst::new(Which::Etsmc, "huge");
        init_ok(&c, None, None);
        assert_eq!(set_ctrl_inputs(&c, 0.0), OK);
        let s0 = c.set_real(&[c.vr("x[1]"), c.vr("x[2]"), c.vr("y")], &[x, -x, x]);
        assert_eq!(s0, OK);
        let s = c.do_step(0.0, h);
        if s == FATAL {
            found.push(format!(
                "x = {x:e}, h = {h:e}: {} [{}]",
                status_name(s),
                c.take_text()
            ));
        } else {
            assert!(s == OK || s == ERROR);
        }
    }
    assert!(found.is_empty(), "caught panics:\n{}", found.join("\n"));
}

/// Controller: finite but huge parameters (|A| ~ 1e300, found by the abuse harness) give
/// g = inf and omega = NaN; ExitInitializationMode accepts them and the first DoStep panics
/// (same `clamp` in the estimator). Expected: fmi2Error at exit (naming A) or at the step.
#[test]
fn huge_finite_parameters_are_an_error_not_a_panic() {
    let mut found = Vec::new();
    for (name, v) in [
        ("A[2,2]", 1e300),
        ("A[2,1]", -f64::MAX),
        ("A[1,2]", f64::MAX),
    ] {
        let c = Inst::new(Which::Etsmc, "huge-A");
        assert_eq!(c.enter_initialization_mode(), OK);
        assert_eq!(c.set_real_by(name, v), OK);
        assert_eq!(set_ctrl_inputs(&c, 0.0), OK);
        if c.exit_initialization_mode() != OK {
            continue; // refused at exit: fine
        }
        let s = c.do_step(0.0, 1e-3);
        if s == FATAL {
            found.push(format!("{name} = {v:e}: [{}]", c.take_text()));
        }
    }
    assert!(found.is_empty(), "caught panics:\n{}", found.join("\n"));
}

/// A serialized state with a recomputed CRC whose time is NaN is accepted by
/// fmi2DeSerializeFMUstate; after fmi2SetFMUstate any DoStep(t) passes the "starts where the
/// last step ended" check, because `(t - NaN).abs() > tol` is false (instance.rs do_step).
#[test]
fn restored_nan_time_does_not_disable_the_time_check() {
    for w in Which::BOTH {
        let inst = Inst::new(w, "nan-time");
        init_ok(&inst, None, None);
        let mut s = inst.get_state_ok();
        let (_, mut blob) = inst.serialize_fmu_state(s);
        inst.free_fmu_state(&mut s);
        let guid_len = u32::from_le_bytes(blob[12..16].try_into().unwrap()) as usize;
        let payload = 24 + guid_len;
        // payload: u32 state code, then f64 time
        blob[payload + 4..payload + 12].copy_from_slice(&f64::NAN.to_le_bytes());
        let end = blob.len() - 4;
        let crc = crc32fast::hash(&blob[..end]);
        blob[end..].copy_from_slice(&crc.to_le_bytes());
        let (st, mut d) = inst.deserialize_fmu_state(&blob);
        if st != OK {
            continue; // refused: fine
        }
        assert_eq!(inst.set_fmu_state(d), OK);
        let step = inst.do_step(123.0, 1e-3);
        inst.free_fmu_state(&mut d);
        assert_eq!(
            step, ERROR,
            "{w:?}: DoStep at t = 123 accepted after restoring time = NaN"
        );
    }
}

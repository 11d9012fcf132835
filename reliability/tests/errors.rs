//! semantics section 7 and 9 from the importer's side, for both FMUs: every error returns
//! fmi2Error (or NULL) and logs a sentence naming the cause.
use fmu_host::fmi2::instance::InstanceOptions;
use fmu_host::fmi2::model_description::Causality;
use fmu_host::log_capture::LogMsg;
use reliability::fmi2::*;
use reliability::sim::{drive, init_ok, outputs, record};
use reliability::{ERROR, Inst, OK, Which, bits};

fn assert_logged(inst: &Inst, what: &[&str]) {
    let text = inst.take_text();
    for w in what {
        assert!(
            text.contains(w),
            "expected a message containing {w:?}, got:\n{text}"
        );
    }
    assert!(
        text.contains("logStatusError"),
        "error not in category logStatusError:\n{text}"
    );
}

/// What fmi2Instantiate logged when it returned NULL (panics when it made an instance).
fn refused(w: Which, o: InstanceOptions) -> Vec<LogMsg> {
    Inst::instantiate_with(w, o).err().expect("NULL")
}

#[test]
fn wrong_guid_and_fmu_type_return_null_with_a_message() {
    for w in Which::BOTH {
        let msgs = refused(
            w,
            InstanceOptions {
                token: Some("{not-the-guid}"),
                ..Default::default()
            },
        );
        assert!(
            msgs.iter().any(|m| m.message.contains("GUID")
                && m.message.contains("{not-the-guid}")
                && m.status == ERROR),
            "{w:?}: {msgs:?}"
        );
        let other = reliability::lib(w.other()).md.guid.clone();
        refused(
            w,
            InstanceOptions {
                token: Some(&other),
                ..Default::default()
            },
        );
        let msgs = refused(
            w,
            InstanceOptions {
                interface: 7,
                ..Default::default()
            },
        );
        assert!(
            msgs.iter().any(|m| m.message.contains("fmuType 7")
                && m.message.contains("fmi2ModelExchange")
                && m.message.contains("fmi2CoSimulation")),
            "{w:?}: {msgs:?}"
        );
    }
}

#[test]
fn unknown_value_reference_is_an_error() {
    for w in Which::BOTH {
        let inst = Inst::new(w, "unknown-vr");
        init_ok(&inst, None, None);
        let bad = inst.lib.md.unknown_vr();
        let (s, _) = inst.read_real(&[bad]);
        assert_eq!(s, ERROR);
        assert_logged(&inst, &["unknown value reference", &bad.to_string()]);
        assert_eq!(inst.reset(), OK);
        init_ok(&inst, None, None);
        assert_eq!(inst.set_real(&[u32::MAX], &[1.0]), ERROR);
        assert_logged(&inst, &["unknown value reference"]);
    }
}

#[test]
fn non_finite_inputs_are_an_error_naming_the_variable() {
    for w in Which::BOTH {
        let names: &[&str] = match w {
            Which::Etsmc => &["x[1]", "x[2]", "y"],
            Which::Plant => &["u", "dIn"],
        };
        for name in names {
            for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let inst = Inst::new(w, "nan-input");
                init_ok(&inst, None, None);
                assert_eq!(inst.set_real_by(name, v), ERROR, "{w:?} {name} = {v}");
                assert_logged(&inst, &[&format!("\"{name}\""), "not finite"]);
            }
        }
    }
}

#[test]
fn bad_steps_are_errors() {
    for w in Which::BOTH {
        // h <= 0, NaN, inf
        for h in [0.0, -1e-3, -0.0, f64::NAN, f64::INFINITY] {
            let inst = Inst::new(w, "bad-h");
            init_ok(&inst, None, None);
            assert_eq!(inst.do_step(0.0, h), ERROR, "{w:?} h = {h}");
            assert_logged(&inst, &["communicationStepSize"]);
        }
        // a step that does not start where the last one ended (gap, overlap, NaN)
        for t in [1e-3, 2e-3, -1e-3, f64::NAN] {
            let inst = Inst::new(w, "bad-t");
            init_ok(&inst, None, None);
            assert_eq!(drive(&inst, 0.0, 1e-3), OK);
            let t = if t == 1e-3 { 0.0 } else { t }; // 0.0: overlaps the first step
            assert_eq!(inst.do_step(t, 1e-3), ERROR, "{w:?} t = {t}");
            assert_logged(&inst, &["currentCommunicationPoint", "last step ended"]);
        }
        // within a few ulps is accepted
        let inst = Inst::new(w, "ulps");
        init_ok(&inst, None, None);
        assert_eq!(drive(&inst, 0.0, 0.1), OK);
        assert_eq!(
            drive(&inst, 0.1 + 0.1 * f64::EPSILON, 0.1),
            OK,
            "{}",
            inst.take_text()
        );
        // past the stop time
        let inst = Inst::new(w, "stop");
        init_ok(&inst, Some(0.0105), None);
        for k in 0..10 {
            assert_eq!(drive(&inst, k as f64 * 1e-3, 1e-3), OK);
        }
        assert_eq!(inst.do_step(0.01, 1e-3), ERROR);
        assert_logged(&inst, &["stop time"]);
    }
}

#[test]
fn fixed_parameter_after_initialization_is_an_error() {
    for w in Which::BOTH {
        for name in ["A[1,2]", "B[2]", "C[1]"].iter().copied().chain(match w {
            Which::Etsmc => ["lambda", "epsilon", "rho"],
            Which::Plant => ["x0[1]", "x0[2]", "A[2,2]"],
        }) {
            let inst = Inst::new(w, "fixed");
            init_ok(&inst, None, None);
            assert_eq!(inst.set_real_by(name, 0.25), ERROR, "{w:?} {name}");
            assert_logged(
                &inst,
                &[
                    &format!("\"{name}\""),
                    "fixed parameter",
                    "after initialization",
                ],
            );
        }
    }
}

#[test]
fn calls_in_the_wrong_state_name_the_call_and_the_state() {
    for w in Which::BOTH {
        let inst = Inst::new(w, "wrong-state");
        assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
        assert_logged(&inst, &["fmi2DoStep", "instantiated"]);
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.exit_initialization_mode(), ERROR);
        assert_logged(&inst, &["fmi2ExitInitializationMode", "instantiated"]);
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.read_real(&[0]).0, ERROR);
        assert_logged(&inst, &["fmi2GetReal", "instantiated"]);
        assert_eq!(inst.reset(), OK);
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
        assert_logged(&inst, &["fmi2DoStep", "initialization mode"]);
        assert_eq!(inst.reset(), OK);
        init_ok(&inst, None, None);
        assert_eq!(inst.setup_experiment(0.0, None, None), ERROR);
        assert_logged(&inst, &["fmi2SetupExperiment", "step complete"]);
        assert_eq!(inst.reset(), OK);
        init_ok(&inst, None, None);
        assert_eq!(inst.terminate(), OK);
        assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
        assert_logged(&inst, &["fmi2DoStep", "terminated"]);
        assert_eq!(unsafe { inst.lib.table.fmi2CancelStep(inst.c) }, ERROR);
        // a null component: fmi2Error, no crash
        assert_eq!(
            unsafe {
                inst.lib
                    .table
                    .fmi2DoStep(std::ptr::null_mut(), 0.0, 1e-3, 0)
            },
            ERROR
        );
        // the other FMU's component: rejected by the tag check
        let other = Inst::new(w.other(), "other");
        assert_eq!(unsafe { inst.lib.table.fmi2Reset(other.c) }, ERROR);
        // null arrays with nvr > 0
        init_ok(&other, None, None);
        assert_eq!(
            unsafe {
                other
                    .lib
                    .table
                    .fmi2GetReal(other.c, std::ptr::null(), 2, std::ptr::null_mut())
            },
            ERROR
        );
    }
}

/// After any fmi2Error: setters and DoStep refuse, getters answer, until fmi2SetFMUstate
/// (a state saved before) or fmi2Reset; then the run continues bit-identically.
#[test]
fn recovery_after_error_is_bit_identical() {
    let h = 1e-3;
    for w in Which::BOTH {
        let reference = {
            let inst = Inst::new(w, "reference");
            init_ok(&inst, None, None);
            record(&inst, 0, h, 400)
        };
        type Provoke = fn(&Inst, f64) -> fmi2Status;
        let provocations: [(&str, Provoke); 5] = [
            ("nan input", |i, _| {
                i.set_real(
                    &[i.lib.md.filter(|v| v.causality == Causality::Input)[0].vr],
                    &[f64::NAN],
                )
            }),
            ("h = 0", |i, t| i.do_step(t, 0.0)),
            ("time gap", |i, t| i.do_step(t + 1.0, 1e-3)),
            ("fixed parameter", |i, _| i.set_real_by("C[1]", 3.0)),
            ("unknown vr", |i, _| i.read_real(&[i.lib.md.unknown_vr()]).0),
        ];
        for (what, provoke) in provocations {
            let inst = Inst::new(w, "recover");
            init_ok(&inst, None, None);
            let mut rec = record(&inst, 0, h, 200);
            let t = 200.0 * h;
            let saved = inst.get_state_ok();
            assert_eq!(provoke(&inst, t), ERROR, "{w:?}: {what}");
            inst.clear_messages();
            // the error state: setters and DoStep refuse, getters answer
            let input = inst.lib.md.filter(|v| v.causality == Causality::Input)[0].vr;
            assert_eq!(inst.set_real(&[input], &[0.5]), ERROR, "{what}");
            assert_eq!(inst.do_step(t, h), ERROR, "{what}");
            let _ = outputs(&inst); // asserts OK
            let after_error = bits(&outputs(&inst));
            assert_eq!(
                after_error,
                *rec.last().unwrap(),
                "{w:?} {what}: state changed by the error"
            );
            assert_eq!(inst.set_fmu_state(saved), OK);
            rec.extend(record(&inst, 200, h, 200));
            assert!(
                rec == reference,
                "{w:?} {what}: continuation after fmi2SetFMUstate differs"
            );
            let mut s = saved;
            assert_eq!(inst.free_fmu_state(&mut s), OK);
            // reset: a fresh run again
            assert_eq!(provoke(&inst, 400.0 * h), ERROR);
            assert_eq!(inst.reset(), OK);
            init_ok(&inst, None, None);
            assert!(
                record(&inst, 0, h, 400) == reference,
                "{w:?} {what}: run after fmi2Reset differs"
            );
        }
    }
}

/// (what is wrong, the start values that make it so, the name the message must contain)
type ParameterCase<'a> = (&'a str, &'a [(&'a str, f64)], &'a str);

#[test]
fn controller_parameter_errors_at_exit_name_the_parameter() {
    let cases: [ParameterCase; 8] = [
        ("CB = 0", &[("B[2]", 0.0)], "CB"),
        ("epsilon = 0", &[("epsilon", 0.0)], "epsilon"),
        ("epsilon < 0", &[("epsilon", -0.5)], "epsilon"),
        ("rho = 0", &[("rho", 0.0)], "rho"),
        ("rho < 0", &[("rho", -50.0)], "rho"),
        ("lambda NaN", &[("lambda", f64::NAN)], "lambda"),
        ("K inf", &[("K", f64::INFINITY)], "K"),
        ("A NaN", &[("A[2,1]", f64::NAN)], "A[2,1]"),
    ];
    for (what, sets, name) in cases {
        let inst = Inst::new(Which::Etsmc, "params");
        assert_eq!(inst.setup_experiment(0.0, None, None), OK);
        assert_eq!(inst.enter_initialization_mode(), OK);
        for (n, v) in sets {
            assert_eq!(
                inst.set_real_by(n, *v),
                OK,
                "{what}: setting {n} before exit is allowed"
            );
        }
        assert_eq!(inst.exit_initialization_mode(), ERROR, "{what}");
        assert_logged(&inst, &["fmi2ExitInitializationMode", name]);
        assert_eq!(inst.do_step(0.0, 1e-3), ERROR);
    }
    let inst = Inst::new(Which::Etsmc, "trigger");
    assert_eq!(inst.enter_initialization_mode(), OK);
    assert_eq!(inst.set_integer(&[inst.vr("trigger")], &[7]), ERROR);
    assert_logged(&inst, &["trigger", "7"]);
}

#[test]
fn plant_parameter_errors_at_exit_name_the_parameter() {
    for (name, v) in [
        ("x0[1]", f64::NAN),
        ("dAmplitude", f64::INFINITY),
        ("A[1,1]", f64::NAN),
    ] {
        let inst = Inst::new(Which::Plant, "plant-params");
        assert_eq!(inst.enter_initialization_mode(), OK);
        assert_eq!(inst.set_real_by(name, v), OK);
        assert_eq!(inst.exit_initialization_mode(), ERROR, "{name}");
        let text = inst.take_text();
        let base = name.split('[').next().unwrap();
        assert!(text.contains(base), "{name}: {text}");
    }
}

#[test]
fn only_fmi2_and_fmi3_symbols_are_exported() {
    for w in Which::BOTH {
        let path = reliability::lib_path(w);
        let out = std::process::Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(&path)
            .output()
            .expect("nm");
        assert!(out.status.success());
        let text = String::from_utf8_lossy(&out.stdout);
        let names: Vec<&str> = text
            .lines()
            .filter_map(|l| l.split_whitespace().nth(2))
            .collect();
        assert!(names.len() >= 34, "{w:?}: only {} symbols", names.len());
        let bad: Vec<&&str> = names
            .iter()
            .filter(|n| !n.starts_with("fmi2") && !n.starts_with("fmi3"))
            .collect();
        assert!(
            bad.is_empty(),
            "{}: symbols other than fmi2* and fmi3* {bad:?}",
            path.display()
        );
    }
}

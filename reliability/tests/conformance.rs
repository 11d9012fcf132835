//! Conformance of the export layer, through the C entry points: initial unknowns in
//! initialization mode, status calls through the state table, live components only,
//! recoverable (Discard) steps, and one rule for input derivatives in both FMUs.

use fmu_host::fmi2::model_description::Causality;
use reliability::fmi2::*;
use reliability::sim::{init_ok, outputs};
use reliability::{DISCARD, ERROR, Inst, OK, Which, bits};

/// Every output and calculated parameter, as f64, in table order.
fn initial_unknowns(inst: &Inst) -> Vec<(String, f64)> {
    let md = &inst.lib.md;
    let mut out = Vec::new();
    for v in md.filter(|v| {
        v.causality == Causality::Output || v.causality == Causality::CalculatedParameter
    }) {
        let value = if v.is_real() {
            let (s, r) = inst.read_real(&[v.vr]);
            assert_eq!(s, OK, "get {}: {}", v.name, inst.take_text());
            r[0]
        } else if v.is_integer_access() {
            let (s, r) = inst.read_integer(&[v.vr]);
            assert_eq!(s, OK, "get {}: {}", v.name, inst.take_text());
            r[0] as f64
        } else {
            let (s, r) = inst.read_boolean(&[v.vr]);
            assert_eq!(s, OK, "get {}: {}", v.name, inst.take_text());
            r[0] as f64
        };
        out.push((v.name.clone(), value));
    }
    out
}

/// Reads every initial unknown in initialization mode, leaves it, reads them again, and
/// checks both are the same (bit for bit).
fn check_initial_unknowns(inst: &Inst, case: &str) {
    let during = initial_unknowns(inst);
    assert_eq!(
        inst.exit_initialization_mode(),
        OK,
        "{case}: {}",
        inst.take_text()
    );
    let after = initial_unknowns(inst);
    let wrong: Vec<String> = during
        .iter()
        .zip(&after)
        .filter(|((_, a), (_, b))| a.to_bits() != b.to_bits())
        .map(|((name, a), (_, b))| format!("{name}: {a} in initialization mode, {b} after exit"))
        .collect();
    assert!(wrong.is_empty(), "{case}:\n{}", wrong.join("\n"));
}

#[test]
fn controller_initial_unknowns_in_initialization_mode() {
    // (parameters by name, startOnSurface, x, y, start time)
    type Case = (&'static [(&'static str, f64)], bool, [f64; 2], f64, f64);
    let cases: [Case; 5] = [
        (&[], true, [1.0, 0.0], 0.8, 0.0),
        (&[], false, [1.0, 0.0], 0.8, 0.0),
        (&[("uStart", 3.5), ("K", 7.0)], false, [-0.4, 2.0], 1.1, 2.5),
        (
            &[("lambda", 3.0), ("gamma", 0.2), ("A[2,1]", -4.0)],
            true,
            [0.3, -0.7],
            -0.2,
            -1.0,
        ),
        (&[("C[1]", 2.0), ("B[2]", 0.5)], true, [0.0, 0.0], 0.0, 10.0),
    ];
    for (i, (params, on_surface, x, y, t0)) in cases.iter().enumerate() {
        let c = Inst::new(Which::Etsmc, "init-unknowns");
        assert_eq!(c.setup_experiment(*t0, None, None), OK);
        assert_eq!(c.enter_initialization_mode(), OK);
        for (name, v) in *params {
            assert_eq!(c.set_real_by(name, *v), OK, "{name}");
        }
        assert_eq!(c.set_bools(&[c.vr("startOnSurface")], &[*on_surface]), OK);
        // Read once before the inputs are set, so that a stale value would show.
        let _ = initial_unknowns(&c);
        let vrs = [c.vr("x[1]"), c.vr("x[2]"), c.vr("y")];
        assert_eq!(c.set_real(&vrs, &[x[0], x[1], *y]), OK);
        check_initial_unknowns(&c, &format!("etsmc case {i}"));
    }
}

#[test]
fn controller_issue_probe_reads_true_values_in_initialization_mode() {
    let c = Inst::new(Which::Etsmc, "probe");
    assert_eq!(c.setup_experiment(0.0, None, None), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    assert_eq!(c.set_bools(&[c.vr("startOnSurface")], &[true]), OK);
    let vrs = [c.vr("x[1]"), c.vr("x[2]"), c.vr("y")];
    assert_eq!(c.set_real(&vrs, &[1.0, 0.0, 0.8]), OK);
    let u = c.get_real_by("u");
    let omega = c.get_real_by("omega");
    let (_, events) = c.read_integer(&[c.vr("eventCount")]);
    assert!((u - 216.67).abs() < 0.01, "u = {u}");
    assert!((omega - 316.27).abs() < 0.01, "omega = {omega}");
    assert_eq!(events[0], 1);
}

#[test]
fn plant_initial_unknowns_in_initialization_mode() {
    type Case = (&'static [(&'static str, f64)], f64, f64);
    let cases: [Case; 4] = [
        (&[], 0.3, 0.0),
        (&[("dOffset", 0.25), ("dPhase", 1.0)], 0.0, 0.5),
        (&[("x0[1]", -2.0), ("x0[2]", 3.0), ("C[2]", 4.0)], 7.0, -1.5),
        (&[("dAmplitude", 2.0), ("dFrequency", 3.0)], -0.5, 0.0),
    ];
    for (i, (params, t0, d_in)) in cases.iter().enumerate() {
        let p = Inst::new(Which::Plant, "init-unknowns");
        assert_eq!(p.setup_experiment(*t0, None, None), OK);
        assert_eq!(p.enter_initialization_mode(), OK);
        let _ = initial_unknowns(&p);
        for (name, v) in *params {
            assert_eq!(p.set_real_by(name, *v), OK, "{name}");
        }
        assert_eq!(p.set_real_by("dIn", *d_in), OK);
        check_initial_unknowns(&p, &format!("lti_plant case {i}"));
    }
    // The issue's probe: d at startTime = 0.3 is 0.5 sin(3).
    let p = Inst::new(Which::Plant, "probe");
    assert_eq!(p.setup_experiment(0.3, None, None), OK);
    assert_eq!(p.enter_initialization_mode(), OK);
    let d = p.get_real_by("d");
    assert!((d - 0.5 * 3.0f64.sin()).abs() < 1e-15, "d = {d}");
}

/// The status functions of the standard (and fmi2GetDirectionalDerivative, also in the
/// table), called through the raw binding: call number `k` of six.
fn status_call(inst: &Inst, k: usize) -> (&'static str, fmi2Status) {
    let b = &inst.lib.table;
    let c = inst.c;
    let mut s = fmi2Status_fmi2OK;
    let mut r = 0.0;
    let mut i = 0;
    let mut bo = 0;
    let mut st: fmi2String = std::ptr::null();
    unsafe {
        match k {
            0 => (
                "fmi2GetStatus",
                b.fmi2GetStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut s),
            ),
            1 => (
                "fmi2GetRealStatus",
                b.fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut r),
            ),
            2 => (
                "fmi2GetIntegerStatus",
                b.fmi2GetIntegerStatus(c, fmi2StatusKind_fmi2DoStepStatus, &mut i),
            ),
            3 => (
                "fmi2GetBooleanStatus",
                b.fmi2GetBooleanStatus(c, fmi2StatusKind_fmi2Terminated, &mut bo),
            ),
            4 => (
                "fmi2GetStringStatus",
                b.fmi2GetStringStatus(c, fmi2StatusKind_fmi2PendingStatus, &mut st),
            ),
            _ => (
                "fmi2GetDirectionalDerivative",
                b.fmi2GetDirectionalDerivative(
                    c,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    0,
                    std::ptr::null(),
                    std::ptr::null_mut(),
                ),
            ),
        }
    }
}

#[test]
fn status_calls_are_refused_outside_their_states() {
    for which in Which::BOTH {
        for state in ["instantiated", "initialization mode"] {
            for k in 0..6 {
                let inst = Inst::new(which, "status");
                if state == "initialization mode" {
                    assert_eq!(inst.enter_initialization_mode(), OK);
                }
                let (name, s) = status_call(&inst, k);
                if name == "fmi2GetDirectionalDerivative" && state == "initialization mode" {
                    continue; // allowed there by the table (and refused: provided from event mode on)
                }
                assert_eq!(s, ERROR, "{which:?}: {name} in {state}");
                let text = inst.take_text();
                assert!(
                    text.contains(&format!("{name} is not allowed in state {state}")),
                    "{which:?}: {name} in {state}: {text}"
                );
            }
        }
        // In step complete: LastSuccessfulTime and Terminated answer.
        let inst = Inst::new(which, "status");
        init_ok(&inst, None, None);
        assert_eq!(status_call(&inst, 1).1, OK);
        assert_eq!(status_call(&inst, 3).1, OK);
    }
}

#[test]
fn freed_and_double_freed_components_are_refused() {
    for which in Which::BOTH {
        let inst = Inst::new(which, "freed");
        init_ok(&inst, None, None);
        let b = &inst.lib.table;
        let c = inst.c;
        // A second, live instance whose memory the freed one's pointer must not reach.
        let other = Inst::new(which, "other");
        unsafe {
            b.fmi2FreeInstance(c);
            b.fmi2FreeInstance(c); // double free: ignored
            assert_eq!(b.fmi2DoStep(c, 0.0, 1e-3, 1), ERROR);
            assert_eq!(b.fmi2Reset(c), ERROR);
            let mut r = 0.0;
            assert_eq!(
                b.fmi2GetRealStatus(c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut r),
                ERROR
            );
            let vr = 0u32;
            assert_eq!(b.fmi2GetReal(c, &vr, 1, &mut r), ERROR);
        }
        init_ok(&other, None, None);
        // Inst's Drop would free `c` a third time: forget it (the library ignores it anyway).
        std::mem::forget(inst);
    }
}

/// The live-component check with many instances at once: more than the 64 slots of the
/// layer's lock-free cache, so that addresses share slots and evict one another. Every live
/// component keeps working, every freed one is refused (also after its slot was refilled by
/// others), and an address reused by a new instance works for it.
#[test]
fn many_live_components_and_frees_through_the_slot_cache() {
    for which in Which::BOTH {
        let mut live: Vec<Option<Inst>> = (0..300)
            .map(|k| Some(Inst::new(which, &format!("i{k}"))))
            .collect();
        let step_ok = |inst: &Inst| {
            let (s, _) = inst.read_real(&[0]);
            assert_eq!(s, OK, "{}", inst.take_text());
        };
        for inst in live.iter().flatten() {
            init_ok(inst, None, None);
        }
        // Round robin: each call may evict another address from its slot.
        for _ in 0..3 {
            live.iter().flatten().for_each(step_ok);
        }
        let mut freed = Vec::new();
        for (k, slot) in live.iter_mut().enumerate() {
            if k % 3 == 0 {
                let inst = slot.take().expect("live");
                let (lib, c) = (inst.lib.clone(), inst.c);
                drop(inst); // fmi2FreeInstance
                freed.push((lib, c));
            }
        }
        // New instances may land on freed addresses: they must work.
        let reused: Vec<Inst> = (0..50)
            .map(|k| Inst::new(which, &format!("r{k}")))
            .collect();
        for inst in &reused {
            init_ok(inst, None, None);
            step_ok(inst);
        }
        let reused_addresses: Vec<fmi2Component> = reused.iter().map(|i| i.c).collect();
        for (lib, c) in &freed {
            if reused_addresses.contains(c) {
                continue; // a live component again, of a new instance
            }
            let (vr, mut r) = (0u32, 0.0);
            // SAFETY of the test: the library must refuse the freed pointer without reading it.
            assert_eq!(unsafe { lib.table.fmi2GetReal(*c, &vr, 1, &mut r) }, ERROR);
            assert_eq!(unsafe { lib.table.fmi2DoStep(*c, 0.0, 1e-3, 1) }, ERROR);
        }
        live.iter().flatten().for_each(step_ok);
    }
}

/// A controller in initialization mode with a boundary layer `epsilon`, gain `rho`, the
/// estimator tolerance `tolerance` and B[2] = 1: the cases of the adversarial search.
fn adversarial(name: &str, epsilon: f64, rho: f64, tolerance: f64) -> Inst {
    let c = Inst::new(Which::Etsmc, name);
    assert_eq!(c.setup_experiment(0.0, None, None), OK);
    assert_eq!(c.enter_initialization_mode(), OK);
    let params = [
        ("epsilon", epsilon),
        ("rho", rho),
        ("estimatorTolerance", tolerance),
        ("B[2]", 1.0),
    ];
    for (name, v) in params {
        assert_eq!(c.set_real_by(name, v), OK);
    }
    c
}

/// A step whose work exceeds the budget of one fmi2DoStep (a case of the adversarial
/// search, `worst_step`: a boundary layer of 1e-9 that e keeps crossing) is discarded within
/// a fraction of a second, with the instance intact; the master restores its saved state.
#[test]
fn a_step_over_budget_is_discarded_and_recoverable() {
    let c = adversarial("budget", 1e-9, 1e3, 1e-6);
    assert_eq!(c.set_integer(&[c.vr("trigger")], &[2]), OK);
    let vrs = [c.vr("x[1]"), c.vr("x[2]"), c.vr("y")];
    let x = [0.34211509281380525, -0.03006669364019348];
    let y0 = 0.8 * x[0] + 1.5 * x[1];
    assert_eq!(c.set_real(&vrs, &[x[0], x[1], y0]), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
    assert_eq!(c.set_real(&[vrs[2]], &[y0 + 7.739741704426706e-6]), OK);
    assert_eq!(
        c.set_input_rates(
            &vrs,
            &[5.006193671132478, 0.002186996253537033, 1.09454478413082e-3]
        ),
        OK
    );
    let saved = c.get_state_ok();
    let (_, before) = c.serialize_fmu_state(saved);
    let start = std::time::Instant::now();
    let s = c.do_step(0.0, 4.496598806216698e-4);
    let took = start.elapsed();
    assert_eq!(s, DISCARD, "{}", c.take_text());
    assert!(took.as_secs_f64() < 1.0, "a discarded step took {took:?}");
    let text = c.take_text();
    assert!(
        text.contains("Discard") && text.contains("smaller step"),
        "{text}"
    );
    let mut t = f64::NAN;
    let st = unsafe {
        c.lib
            .table
            .fmi2GetRealStatus(c.c, fmi2StatusKind_fmi2LastSuccessfulTime, &mut t)
    };
    assert_eq!(st, OK);
    assert_eq!(t, 0.0);
    // Step failed: outputs answer, another step does not.
    let (st, _) = c.read_real(&[c.vr("u")]);
    assert_eq!(st, OK);
    assert_eq!(c.do_step(0.0, 1e-4), ERROR);
    c.take_text();
    // The model is as it was: its serialized state after the failure equals the one before
    // but for the FMI state code (step failed) and the checksum.
    let failed = c.get_state_ok();
    let (_, after) = c.serialize_fmu_state(failed);
    let guid_len = u32::from_le_bytes(before[12..16].try_into().unwrap()) as usize;
    let code = 16 + guid_len + 8; // magic, version, GUID length, GUID, payload length
    assert_eq!(before.len(), after.len());
    assert_ne!(before[code..code + 4], after[code..code + 4]);
    assert_eq!(
        before[code + 4..before.len() - 4],
        after[code + 4..after.len() - 4]
    );
    assert_eq!(c.set_fmu_state(saved), OK);
    // The master retries with smaller steps.
    let mut t = 0.0;
    for _ in 0..10 {
        assert_eq!(c.do_step(t, 4.5e-5), OK, "{}", c.take_text());
        t += 4.5e-5;
    }
}

/// Where no step can succeed, the step is an error (a case of the adversarial search:
/// the estimator's sub-step underflows).
#[test]
fn a_step_that_cannot_succeed_is_an_error() {
    let c = adversarial("tolerance", 1e-12, 1e6, 1e-15);
    let vrs = [c.vr("x[1]"), c.vr("x[2]"), c.vr("y")];
    let x = [553.6646427284702, 0.002630425651535152];
    let y0 = 0.8 * x[0] + 1.5 * x[1];
    assert_eq!(c.set_real(&vrs, &[x[0], x[1], y0]), OK);
    assert_eq!(c.exit_initialization_mode(), OK);
    assert_eq!(c.set_real(&[vrs[2]], &[y0 - 3.808509063674137e-12]), OK);
    assert_eq!(
        c.set_input_rates(
            &vrs,
            &[-13.398175589796233, 4721.624399965216, 27.154724661754255]
        ),
        OK
    );
    let s = c.do_step(0.0, 11.24903314615116);
    assert_eq!(s, ERROR, "{}", c.take_text());
}

/// One rule: a derivative belongs to the input it was set for; setting another input
/// leaves it alone, setting the same input clears it.
#[test]
fn input_derivatives_belong_to_their_input() {
    // Controller: der(y) survives a set of x[1].
    let run = |order_first: bool| {
        let c = Inst::new(Which::Etsmc, "der");
        init_ok(&c, None, None);
        let (y, x1) = (c.vr("y"), c.vr("x[1]"));
        if order_first {
            assert_eq!(c.set_input_rates(&[y], &[0.7]), OK);
            assert_eq!(c.set_real(&[x1], &[0.9]), OK);
        } else {
            assert_eq!(c.set_real(&[x1], &[0.9]), OK);
            assert_eq!(c.set_input_rates(&[y], &[0.7]), OK);
        }
        assert_eq!(c.do_step(0.0, 1e-2), OK);
        bits(&outputs(&c))
    };
    assert_eq!(
        run(true),
        run(false),
        "etsmc: der(y) was cleared by a set of x[1]"
    );
    // ... and setting y clears it.
    let cleared = {
        let c = Inst::new(Which::Etsmc, "der");
        init_ok(&c, None, None);
        let y = c.vr("y");
        let (_, y0) = c.read_real(&[y]);
        assert_eq!(c.set_input_rates(&[y], &[0.7]), OK);
        assert_eq!(c.set_real(&[y], &y0), OK);
        assert_eq!(c.do_step(0.0, 1e-2), OK);
        bits(&outputs(&c))
    };
    let held = {
        let c = Inst::new(Which::Etsmc, "der");
        init_ok(&c, None, None);
        assert_eq!(c.do_step(0.0, 1e-2), OK);
        bits(&outputs(&c))
    };
    assert_eq!(cleared, held, "etsmc: setting y did not clear der(y)");

    // Plant: der(u) survives a set of dIn, and dIn has its own derivative.
    let plant = |u_dot: f64, d_dot: f64, set_d_after: bool| {
        let p = Inst::new(Which::Plant, "der");
        init_ok(&p, None, None);
        let (u, d) = (p.vr("u"), p.vr("dIn"));
        assert_eq!(p.set_real(&[u, d], &[1.0, 0.5]), OK);
        assert_eq!(
            p.set_input_rates(&[u, d], &[u_dot, d_dot]),
            OK,
            "{}",
            p.take_text()
        );
        if set_d_after {
            assert_eq!(p.set_real(&[d], &[0.5]), OK);
        }
        assert_eq!(p.do_step(0.0, 0.1), OK);
        p.read_real(&[p.vr("x[1]"), p.vr("x[2]")]).1
    };
    let u_only = plant(3.0, 0.0, false);
    assert_eq!(
        bits(&plant(3.0, 2.0, true)),
        bits(&u_only),
        "lti_plant: der(u) lost or der(dIn) kept"
    );
    // A dIn ramp acts like the same ramp on u (both enter as B (u + d)).
    let both = plant(3.0, 2.0, false);
    let u_sum = plant(5.0, 0.0, false);
    for (a, b) in both.iter().zip(&u_sum) {
        assert!(
            (a - b).abs() <= 1e-12 * b.abs().max(1.0),
            "{both:?} vs {u_sum:?}"
        );
    }
}

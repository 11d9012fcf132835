//! The runner over this project's FMUs (dist/, built by scripts/build-fmus) and over a third
//! FMU that is not ours (tests/tank: C source, compiled here, with its own names and value
//! references): connections by name, refusals with a message, instance reuse through
//! fmi2Reset, an FMU failing mid-run reported as a result.

use std::path::{Path, PathBuf};
use std::process::Command;

use cosim::{Experiment, Runner};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn dist(n: usize) -> PathBuf {
    let d = std::env::var_os("ETSMC_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("dist"));
    let d = if n == 2 { d } else { d.join(format!("n{n}")) };
    assert!(
        d.join("etsmc.fmu").is_file(),
        "{} has no etsmc.fmu: build the FMUs first (scripts/build-fmus 1 2)",
        d.display()
    );
    d
}

/// Compiles tests/tank/tank.c and packs it with its modelDescription.xml into DIR/tank.fmu.
fn tank_fmu(dir: &Path) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/tank");
    let so = dir.join("tank.so");
    let st = Command::new("cc")
        .args(["-shared", "-fPIC", "-O2", "-o"])
        .arg(&so)
        .arg(src.join("tank.c"))
        .arg("-lm")
        .status()
        .expect("a C compiler (cc) is needed for the third-party test FMU");
    assert!(st.success(), "cc failed on tests/tank/tank.c");
    let fmu = dir.join("tank.fmu");
    let mut z = zip::ZipWriter::new(std::fs::File::create(&fmu).unwrap());
    let opts = zip::write::SimpleFileOptions::default();
    z.start_file("modelDescription.xml", opts).unwrap();
    std::io::copy(
        &mut std::fs::File::open(src.join("modelDescription.xml")).unwrap(),
        &mut z,
    )
    .unwrap();
    z.start_file("binaries/linux64/tank.so", opts).unwrap();
    std::io::copy(&mut std::fs::File::open(&so).unwrap(), &mut z).unwrap();
    z.finish().unwrap();
    fmu
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cosim-test-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn exp(json: &str) -> Experiment {
    Experiment::from_json(json).unwrap()
}

fn signal<'a>(out: &'a cosim::RunOutput, name: &str) -> &'a [f64] {
    &out.signals.iter().find(|(n, _)| n == name).unwrap().1
}

const VA: &str = r#"{"h": 0.001, "steps": 3000,
    "connections": [["plant.x[1]", "controller.x[1]"], ["plant.x[2]", "controller.x[2]"],
                    ["plant.y", "controller.y"], ["controller.u", "plant.u"]],
    "record": ["plant.y", "controller.u", "controller.eventCount", "controller.triggered"]}"#;

#[test]
fn reset_reuse_equals_fresh_instances() {
    let d = dist(2);
    let mut r = Runner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap();
    let a = r.run(&exp(VA)).unwrap();
    assert!(a.error.is_none(), "{:?}", a.error);
    assert_eq!(a.steps, 3000);
    assert_eq!(signal(&a, "plant.y").len(), 3001);
    // a different point in between, then the first again: bit-identical to the fresh run
    let other = VA.replace(
        r#""record""#,
        r#""start": [["controller.gamma", 2.5]], "record""#,
    );
    let b = r.run(&exp(&other)).unwrap();
    assert_ne!(signal(&a, "plant.y"), signal(&b, "plant.y"));
    let c = r.run(&exp(VA)).unwrap();
    for (name, v) in &a.signals {
        let w = signal(&c, name);
        assert!(
            v.iter().zip(w).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{name}"
        );
    }
    assert_eq!(r.stats.instantiations, 2);
    assert_eq!(r.stats.resets, 4);
    // Integer and Boolean outputs are recorded too: eventCount starts at 1 (the sample at
    // t0) and rises by one at a step with an event
    let ec = signal(&a, "controller.eventCount");
    assert_eq!(ec[0], 1.0);
    assert!(ec.windows(2).all(|w| w[1] == w[0] || w[1] == w[0] + 1.0));
    let tr = signal(&a, "controller.triggered");
    assert!(tr.iter().all(|&v| v == 0.0 || v == 1.0) && tr.contains(&1.0));
}

#[test]
fn refuses_connections_that_do_not_fit() {
    let d = dist(2);
    let r = Runner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap();
    const CONNECTION: &str = r#"["controller.u", "plant.u"]"#;
    const RECORD: &str = r#""record""#;
    // (the text of VA replaced, its replacement, what the refusal says)
    let cases = [
        (
            r#"["plant.y", "controller.y"]"#,
            r#"["plant.yy", "controller.y"]"#,
            "plant (lti_plant) has no variable \"yy\"",
        ),
        (
            CONNECTION,
            r#"["controller.eventCount", "plant.u"]"#,
            "types differ (Integer -> Real)",
        ),
        (
            CONNECTION,
            r#"["plant.u", "controller.u"]"#,
            "plant.u is not an output",
        ),
        (
            CONNECTION,
            r#"["controller.u", "controller.y"]"#,
            "both ends are in the same FMU",
        ),
        (
            CONNECTION,
            r#"["controller.u", "u"]"#,
            "write controller.NAME or plant.NAME",
        ),
        (
            RECORD,
            r#""start": [["controller.trigger", 2.5]], "record""#,
            "controller.trigger is Integer: cannot take 2.5",
        ),
        (
            RECORD,
            r#""changes": [[1.0, "controller.lambda", 10.0]], "record""#,
            "controller.lambda cannot change during a run",
        ),
        (
            RECORD,
            r#""start": [["controller.u", 1.0]], "record""#,
            "controller.u takes no start value",
        ),
    ];
    for (from, to, expect) in cases {
        let m = r.check(&exp(&VA.replace(from, to))).unwrap_err();
        assert!(m.contains(expect), "{m}");
    }
    assert!(
        Experiment::from_json(r#"{"h": 0.001, "steps": 1, "connections": [], "nope": 1}"#)
            .unwrap_err()
            .contains("unknown field")
    );
}

/// Our controller (n = 1) with a plant that is not ours, against the same loop with our
/// lti_plant (n = 1, no disturbance): two implementations of s' = a s + b u, exact for a
/// ramp, so the loops agree to rounding.
#[test]
fn third_party_plant_with_other_names() {
    let dir = tmpdir("tank");
    let tank = tank_fmu(&dir);
    let d = dist(1);
    let mut ours = Runner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap();
    let mut theirs = Runner::new(d.join("etsmc.fmu"), &tank).unwrap();
    for coupling in ["derivative", "hold"] {
        let a = ours
            .run(&exp(&format!(
                r#"{{"h": 0.001, "steps": 2000, "coupling": "{coupling}",
                "connections": [["plant.x[1]", "controller.x[1]"], ["plant.y", "controller.y"],
                                ["controller.u", "plant.u"]],
                "start": [["plant.dAmplitude", 0.0]],
                "record": ["plant.y", "controller.u", "controller.eventCount"]}}"#
            )))
            .unwrap();
        let b = theirs
            .run(&exp(&format!(
                r#"{{"h": 0.001, "steps": 2000, "coupling": "{coupling}",
                "connections": [["plant.state", "controller.x[1]"], ["plant.level", "controller.y"],
                                ["controller.u", "plant.inflow"]],
                "record": ["plant.level", "controller.u", "controller.eventCount", "plant.steps"]}}"#
            )))
            .unwrap();
        assert!(
            a.error.is_none() && b.error.is_none(),
            "{:?} {:?}",
            a.error,
            b.error
        );
        assert_eq!(
            signal(&a, "controller.eventCount"),
            signal(&b, "controller.eventCount"),
            "{coupling}"
        );
        for (p, q) in signal(&a, "plant.y").iter().zip(signal(&b, "plant.level")) {
            assert!(
                (p - q).abs() <= 1e-12 * (1.0 + p.abs()),
                "{coupling}: {p} vs {q}"
            );
        }
        for (p, q) in signal(&a, "controller.u")
            .iter()
            .zip(signal(&b, "controller.u"))
        {
            assert!(
                (p - q).abs() <= 1e-9 * (1.0 + p.abs()),
                "{coupling}: {p} vs {q}"
            );
        }
        // the plant's Integer output, recorded before each step: the steps done so far
        let steps = signal(&b, "plant.steps");
        assert!(steps.iter().enumerate().all(|(i, &s)| s == i as f64));
    }
    // it declares no output derivatives: the controller cannot get them
    let m = theirs
        .check(&exp(r#"{"h": 0.001, "steps": 10, "ctrl_derivatives": true,
            "connections": [["plant.state", "controller.x[1]"], ["plant.level", "controller.y"],
                            ["controller.u", "plant.inflow"]]}"#))
        .unwrap_err();
    assert!(m.contains("maxOutputDerivativeOrder = 0"), "{m}");
    std::fs::remove_dir_all(&dir).ok();
}

/// A plant that fails mid-run: the run is a result with the FMU's message and the signals
/// up to the failure; the next run on the same Runner (after fmi2Reset) is a clean run.
#[test]
fn failure_mid_run_is_a_result() {
    let dir = tmpdir("fail");
    let tank = tank_fmu(&dir);
    let d = dist(1);
    let mut r = Runner::new(d.join("etsmc.fmu"), &tank).unwrap();
    let run = |fail_at: f64| {
        format!(
            r#"{{"h": 0.001, "steps": 1000,
            "connections": [["plant.state", "controller.x[1]"], ["plant.level", "controller.y"],
                            ["controller.u", "plant.inflow"]],
            "start": [["plant.failAt", {fail_at}]],
            "record": ["plant.level", "controller.u"]}}"#
        )
    };
    let clean = r.run(&exp(&run(1e300))).unwrap();
    assert!(clean.error.is_none());
    let failed = r.run(&exp(&run(0.5))).unwrap();
    let msg = failed.error.clone().expect("the plant fails at t = 0.5");
    assert!(
        msg.contains("plant: fmi2DoStep(t = 0.5, h = 0.001) returned Error"),
        "{msg}"
    );
    assert!(msg.contains("failAt reached"), "{msg}");
    assert_eq!(failed.steps, 500);
    assert_eq!(signal(&failed, "plant.level").len(), 501);
    assert_eq!(
        signal(&failed, "plant.level"),
        &signal(&clean, "plant.level")[..501]
    );
    let again = r.run(&exp(&run(1e300))).unwrap();
    assert!(again.error.is_none());
    assert_eq!(
        signal(&again, "controller.u"),
        signal(&clean, "controller.u")
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A tunable parameter changed during the run acts from its communication point on: the
/// run equals the unchanged one up to that point and differs after it.
#[test]
fn tunable_change_applies_at_its_point() {
    let d = dist(2);
    let mut r = Runner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap();
    let base = r.run(&exp(VA)).unwrap();
    let changed = VA.replace(
        r#""record""#,
        r#""changes": [[1.0, "controller.K", 5.0]], "record""#,
    );
    let ch = r.run(&exp(&changed)).unwrap();
    assert!(base.error.is_none() && ch.error.is_none(), "{:?}", ch.error);
    let (a, b) = (signal(&base, "controller.u"), signal(&ch, "controller.u"));
    // u(t_i) is recorded before the step from t_i, where the new K first acts
    assert_eq!(a[..=1001], b[..=1001]);
    assert_ne!(a[1001..], b[1001..]);
}

#[test]
fn summaries_fold_the_signals_without_keeping_them() {
    let d = dist(2);
    let mut r = Runner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap();
    let summaries = r#""summaries": [
        {"name": "last", "signal": "controller.eventCount", "op": "last"},
        {"name": "iy2", "signal": "plant.y", "op": "integral_of_square"},
        {"name": "ymax", "signal": "plant.y", "op": "max_abs", "from": 2.5},
        {"name": "shat", "signal": "controller.shat", "op": "max_abs"},
        {"name": "mean", "signal": "controller.eventCount", "op": "change_interval_mean"},
        {"name": "min", "signal": "controller.eventCount", "op": "change_interval_min"}],
        "record""#;
    let recorded = VA.replace(
        r#""controller.triggered"]"#,
        r#""controller.triggered", "controller.shat"]"#,
    );
    let a = r
        .run(&exp(&recorded.replace(r#""record""#, summaries)))
        .unwrap();
    let only = VA.replace(
        r#""record": ["plant.y", "controller.u", "controller.eventCount", "controller.triggered"]"#,
        &format!("{}: []", summaries),
    );
    let b = r.run(&exp(&only)).unwrap();
    assert!(a.error.is_none() && b.error.is_none());
    assert!(b.signals.is_empty(), "summarized signals are not kept");
    // the expectations, from the recorded signals (t_i = i h)
    let (y, ec, shat) = (
        signal(&a, "plant.y"),
        signal(&a, "controller.eventCount"),
        signal(&a, "controller.shat"),
    );
    let t = |i: usize| 0.001 * i as f64;
    let mut iy2 = 0.0;
    for i in 1..y.len() {
        iy2 += 0.5 * (y[i - 1] * y[i - 1] + y[i] * y[i]) * (t(i) - t(i - 1));
    }
    let ymax = (0..y.len())
        .filter(|&i| t(i) >= 2.5)
        .map(|i| y[i].abs())
        .fold(0.0, f64::max);
    let shat_max = shat.iter().map(|v| v.abs()).fold(0.0, f64::max);
    let mut instants = vec![0.0];
    instants.extend((0..ec.len() - 1).filter(|&i| ec[i + 1] != ec[i]).map(t));
    let intervals: Vec<f64> = instants.windows(2).map(|w| w[1] - w[0]).collect();
    assert!(intervals.len() > 3);
    let mean = intervals.iter().sum::<f64>() / intervals.len() as f64;
    let min = intervals.iter().copied().fold(f64::INFINITY, f64::min);
    let want = [
        ("last", ec[ec.len() - 1]),
        ("iy2", iy2),
        ("ymax", ymax),
        ("shat", shat_max),
        ("mean", mean),
        ("min", min),
    ];
    for out in [&a, &b] {
        let got: Vec<(&str, f64)> = out
            .summaries
            .iter()
            .map(|(n, v)| (n.as_str(), *v))
            .collect();
        for ((name, v), (want_name, w)) in got.iter().zip(&want) {
            assert_eq!(name, want_name);
            assert_eq!(v.to_bits(), w.to_bits(), "{name}: {v} != {w}");
        }
    }
    assert_eq!(ec[ec.len() - 1] as usize, instants.len());
}

#[test]
fn plant_outputs_taken_from_the_connections_equal_fresh_reads() {
    // y and x[i] (no input feeds through, ModelStructure says) are taken from the values the
    // plant's step returned; a change to the plant anywhere in the plan (here one after the
    // horizon, which acts on nothing) makes the runner read every plant signal itself
    let d = dist(2);
    let mut r = Runner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap();
    let record = r#""record": ["plant.y", "plant.x[1]", "plant.x[2]", "plant.d", "controller.u",
        "controller.shat", "controller.eventCount"]"#;
    let linked = VA.replace(
        r#""record": ["plant.y", "controller.u", "controller.eventCount", "controller.triggered"]"#,
        record,
    );
    let fresh = linked.replace(
        r#""record""#,
        r#""changes": [[100.0, "plant.dOffset", 0.0]], "record""#,
    );
    let plan = r.check(&exp(&linked)).unwrap();
    assert_eq!(plan.wiring.plant_probe.linked.len(), 3, "y, x[1], x[2]");
    assert_eq!(
        plan.wiring.plant_probe.real.len(),
        1,
        "d depends on the input dIn"
    );
    assert_eq!(
        plan.wiring.ctrl_probe.linked.len(),
        2,
        "u (a connection) and shat (rides)"
    );
    assert_eq!(plan.ctrl_rides.len(), 1);
    assert!(
        r.check(&exp(&fresh))
            .unwrap()
            .wiring
            .plant_probe
            .linked
            .is_empty()
    );
    let (a, b) = (r.run(&exp(&linked)).unwrap(), r.run(&exp(&fresh)).unwrap());
    assert!(a.error.is_none() && b.error.is_none());
    for (name, v) in &a.signals {
        let w = signal(&b, name);
        assert_eq!(v.len(), 3001);
        assert!(
            v.iter().zip(w).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{name}"
        );
    }
}

//! The Model Exchange runner over this project's FMUs (dist/, built by scripts/build-fmus):
//! time events at the period, state events where the trigger function crosses its level
//! (checked against the FMU's own held samples), instance reuse through fmi2Reset bit-identical
//! to fresh instances, and refusals with a message (a file that is not an FMU, bad numbers).
//! The comparison with the fmpy reference is tests/python/test_native_me.py.

use std::path::{Path, PathBuf};

use cosim::{MeExperiment, MeRunner, RowKind};

fn dist() -> PathBuf {
    let d = std::env::var_os("ETSMC_DIST")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .parent()
                .unwrap()
                .join("dist")
        });
    assert!(
        d.join("etsmc.fmu").is_file(),
        "{} has no etsmc.fmu: build the FMUs first (scripts/build-fmus 2)",
        d.display()
    );
    d
}

fn runner() -> MeRunner {
    let d = dist();
    MeRunner::new(d.join("etsmc.fmu"), d.join("lti_plant.fmu")).unwrap()
}

/// Section V-A's loop (the FMUs' defaults) in Model Exchange, with `extra` start values.
fn va(extra: &str, stop: f64) -> MeExperiment {
    MeExperiment::from_json(&format!(
        r#"{{"stop_time": {stop}, "rtol": 1e-10, "output_interval": 0.01,
        "connections": [["plant.x[1]", "controller.x[1]"], ["plant.x[2]", "controller.x[2]"],
                        ["plant.y", "controller.y"], ["controller.u", "plant.u"]],
        "start": [["controller.tauMin", 0.001] {extra}],
        "record": ["plant.y", "controller.u", "controller.yhat", "controller.eventCount",
                   "controller.interEventTime", "controller.e", "controller.g",
                   "controller.gamma"]}}"#
    ))
    .unwrap()
}

fn signal<'a>(out: &'a cosim::MeRunOutput, name: &str) -> &'a [f64] {
    &out.signals.iter().find(|(n, _)| n == name).unwrap().1
}

/// The rows after which the controller's event count went up (and the first row).
fn event_rows(out: &cosim::MeRunOutput) -> Vec<usize> {
    let ec = signal(out, "controller.eventCount");
    (0..ec.len())
        .filter(|&i| i == 0 || (out.kind[i] != 0 && ec[i] > ec[i - 1]))
        .collect()
}

#[test]
fn periodic_sampling_fires_at_every_period() {
    let mut r = runner();
    let out = r
        .run(&va(
            r#", ["controller.trigger", 1], ["controller.samplePeriod", 0.05]"#,
            1.0,
        ))
        .unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    let ev = event_rows(&out);
    assert_eq!(ev.len(), 20);
    for (k, &i) in ev.iter().enumerate() {
        assert!(
            (out.time[i] - 0.05 * k as f64).abs() < 1e-12,
            "{k}: {}",
            out.time[i]
        );
    }
    assert_eq!(out.stats.time_events, 19);
    assert_eq!(out.stats.state_events, 0);
    // grid rows every 10 ms from 10 ms to 1 s
    let grid: Vec<f64> = (0..out.time.len())
        .filter(|&i| out.kind[i] == 0)
        .map(|i| out.time[i])
        .collect();
    assert_eq!(grid.len(), 100);
    assert!(
        grid.iter()
            .enumerate()
            .all(|(k, t)| (t - 0.01 * (k + 1) as f64).abs() < 1e-12)
    );
}

#[test]
fn output_sampling_fires_where_the_rule_first_holds() {
    // outputSampling: t_{k+1} = first t >= t_k + tauMin with g |y - y_k| >= gamma
    let mut r = runner();
    let out = r.run(&va(r#", ["controller.trigger", 2]"#, 2.0)).unwrap();
    assert!(out.error.is_none(), "{:?}", out.error);
    let ev = event_rows(&out);
    assert!(ev.len() > 50, "{}", ev.len());
    let (y, g, gamma) = (
        signal(&out, "plant.y"),
        signal(&out, "controller.g")[0],
        signal(&out, "controller.gamma")[0],
    );
    let mut on_level = 0;
    for w in ev.windows(2) {
        let (a, b) = (w[0], w[1]);
        let dt = out.time[b] - out.time[a];
        assert!(dt >= 1e-3 - 1e-12, "{dt}");
        let f = g * (y[b] - y[a]).abs() - gamma;
        if dt > 1e-3 + 1e-9 {
            // a state event: on the level to the solver's tolerance
            assert!(f.abs() < 1e-6 * gamma, "f = {f} at {}", out.time[b]);
            on_level += 1;
        } else {
            assert!(
                f >= -1e-6 * gamma,
                "f = {f} at the dwell end {}",
                out.time[b]
            );
        }
        // between the two events the rule did not hold at the grid rows
        for i in a + 1..b {
            if out.kind[i] == 0 && out.time[i] >= out.time[a] + 1e-3 {
                assert!(g * (y[i] - y[a]).abs() - gamma < 1e-6 * gamma);
            }
        }
    }
    assert!(on_level > 20, "{on_level}");
    assert_eq!(out.stats.max_iterations, 1);
}

#[test]
fn reset_reuse_equals_fresh_instances() {
    let mut r = runner();
    let a = r.run(&va("", 1.0)).unwrap();
    let b = r.run(&va(r#", ["controller.gamma", 2.5]"#, 1.0)).unwrap();
    assert_ne!(signal(&a, "plant.y"), signal(&b, "plant.y"));
    let c = r.run(&va("", 1.0)).unwrap();
    assert_eq!(a.time.len(), c.time.len());
    assert!(
        a.time
            .iter()
            .zip(&c.time)
            .all(|(p, q)| p.to_bits() == q.to_bits())
    );
    for (name, v) in &a.signals {
        let w = signal(&c, name);
        assert!(
            v.iter().zip(w).all(|(p, q)| p.to_bits() == q.to_bits()),
            "{name}"
        );
    }
    assert_eq!(a.stats, c.stats);
    assert_eq!(r.stats.instantiations, 2);
    assert_eq!(r.stats.resets, 4);
    assert_eq!(a.kind[0], RowKind::INITIAL);
}

#[test]
fn refusals_name_the_problem() {
    let d = dist();
    let not_an_fmu = MeRunner::new(d.join("etsmc.fmu"), d.join("closed_loop.ssp"));
    assert!(
        not_an_fmu
            .err()
            .unwrap()
            .starts_with("plant: cannot import")
    );
    let r = runner();
    let bad = |json_change: &str, expect: &str| {
        let mut e = va("", 1.0);
        match json_change {
            "stop" => e.stop_time = 0.0,
            "rtol" => e.rtol = f64::NAN,
            "atol" => e.atol = Some(0.0),
            "step" => e.max_step = Some(-1.0),
            "grid" => e.output_interval = Some(0.0),
            _ => unreachable!(),
        }
        let m = r.check(&e).unwrap_err();
        assert!(m.contains(expect), "{m}");
    };
    bad("stop", "stop time");
    bad("rtol", "rtol must be finite and > 0");
    bad("atol", "atol must be finite and > 0");
    bad("step", "max_step must be finite and > 0");
    bad("grid", "output_interval must be finite and > 0");
    let m = MeExperiment::from_json(r#"{"stop_time": 1, "connections": [], "h": 1}"#).unwrap_err();
    assert!(m.contains("unknown field `h`"), "{m}");
}

#[test]
fn an_fmu_error_ends_the_run_with_its_message() {
    let mut r = runner();
    // estimateSampling with tauMin = 0 is Zeno under continuous monitoring: refused
    let out = r.run(&va(r#", ["controller.tauMin", 0.0]"#, 1.0)).unwrap();
    let e = out.error.expect("the run must fail");
    assert!(
        e.contains("fmi2ExitInitializationMode") && e.contains("tauMin"),
        "{e}"
    );
    let ok = r.run(&va("", 1.0)).unwrap();
    assert!(ok.error.is_none(), "{:?}", ok.error);
}

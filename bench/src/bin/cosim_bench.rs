//! `cosim-bench CONTROLLER.fmu PLANT.fmu [--runs R] [--points P] [--point-steps S]`
//!
//! Benchmarks of the native runner, printed, not asserted:
//! - **throughput**: the closed loop at the FMUs' start values (for `etsmc` and `lti_plant`,
//!   Section V-A: estimate sampling, 30 s at h = 1 ms) with the reference master of semantics
//!   section 4 (nothing recorded, then recording a sweep point's signals x, y, u, yhat,
//!   eventCount) and with the hold-u master; R runs each on the same instances (fmi2Reset
//!   between runs), reported as coupled steps per second of the thread's CPU time and of
//!   the wall clock (median, min, max);
//! - **memory**: P points of S steps on one Runner, a different gamma each (as a sweep's
//!   worker runs them), with the resident memory (VmRSS) at the start, the middle and the end.
//!
//! The connections are by name: plant.x[i] -> controller.x[i] for every i the plant has,
//! plant.y -> controller.y, controller.u -> plant.u.

use std::process::ExitCode;
use std::time::Instant;

use bench::timing::thread_cpu_ns;
use cosim::{Coupling, Experiment, Runner};
use serde_json::Value;

struct Options {
    ctrl: String,
    plant: String,
    runs: usize,
    points: usize,
    point_steps: usize,
}

fn options() -> Result<Options, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut pos = Vec::new();
    let (mut runs, mut points, mut point_steps) = (7, 100_000, 50);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut number = |what: &str| -> Result<usize, String> {
            it.next()
                .and_then(|v| v.parse().ok())
                .ok_or_else(|| format!("{what} needs a whole number"))
        };
        match a.as_str() {
            "--runs" => runs = number("--runs")?.max(1),
            "--points" => points = number("--points")?,
            "--point-steps" => point_steps = number("--point-steps")?.max(1),
            _ if a.starts_with("--") => return Err(format!("unknown option {a}")),
            _ => pos.push(a.clone()),
        }
    }
    let [ctrl, plant] = pos.as_slice() else {
        return Err(
            "usage: cosim-bench CONTROLLER.fmu PLANT.fmu [--runs R] [--points P] [--point-steps S]"
                .into(),
        );
    };
    Ok(Options {
        ctrl: ctrl.clone(),
        plant: plant.clone(),
        runs,
        points,
        point_steps,
    })
}

/// The closed loop's experiment: the FMUs' start values, `steps` steps of 1 ms.
fn experiment(
    n: usize,
    steps: usize,
    coupling: Coupling,
    record: &[&str],
    start: Vec<(String, Value)>,
) -> Experiment {
    let mut connections: Vec<(String, String)> = (1..=n)
        .map(|i| (format!("plant.x[{i}]"), format!("controller.x[{i}]")))
        .collect();
    connections.push(("plant.y".into(), "controller.y".into()));
    connections.push(("controller.u".into(), "plant.u".into()));
    Experiment {
        t0: 0.0,
        h: 1e-3,
        steps,
        set_stop_time: true,
        coupling,
        ctrl_derivatives: false,
        connections,
        start,
        changes: Vec::new(),
        record: record.iter().map(|s| s.to_string()).collect(),
        summaries: Vec::new(),
    }
}

/// Resident memory in kB (VmRSS of /proc/self/status).
fn resident_kb() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// (min, median, max).
fn spread(mut v: Vec<f64>) -> (f64, f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[0], v[v.len() / 2], v[v.len() - 1])
}

fn throughput(r: &mut Runner, label: &str, exp: &Experiment, runs: usize) -> Result<(), String> {
    let (mut cpu, mut wall) = (Vec::new(), Vec::new());
    let mut events = 0.0;
    for _ in 0..runs {
        let (c0, w0) = (thread_cpu_ns() * 1e-9, Instant::now());
        let out = r.run(exp)?;
        let (c, w) = (thread_cpu_ns() * 1e-9 - c0, w0.elapsed().as_secs_f64());
        if let Some(e) = out.error {
            return Err(format!("{label}: {e}"));
        }
        cpu.push(out.steps as f64 / c);
        wall.push(out.steps as f64 / w);
        if let Some((_, v)) = out
            .signals
            .iter()
            .find(|(n, _)| n == "controller.eventCount")
        {
            events = v.last().copied().unwrap_or(0.0);
        }
    }
    let (cmin, cmed, cmax) = spread(cpu);
    let (wmin, wmed, wmax) = spread(wall);
    println!(
        "{label:<58} CPU {:.2} M steps/s (min {:.2}, max {:.2}; {:.0} ns/step)   wall {:.2} M steps/s (min {:.2}, max {:.2}){}",
        cmed / 1e6,
        cmin / 1e6,
        cmax / 1e6,
        1e9 / cmed,
        wmed / 1e6,
        wmin / 1e6,
        wmax / 1e6,
        if events > 0.0 {
            format!("   {events} events")
        } else {
            String::new()
        }
    );
    Ok(())
}

fn memory(r: &mut Runner, n: usize, points: usize, steps: usize) -> Result<(), String> {
    let start = Instant::now();
    let mut rss = Vec::new();
    let mut failed = 0;
    for k in 0..points {
        if k == 1 || k == points / 2 || k + 1 == points {
            rss.push((k, resident_kb()));
        }
        // gamma from 0.5 to 4.5, a different value at every point
        let gamma = 0.5 + 4.0 * (k as f64 / points.max(1) as f64);
        let start_values = vec![("controller.gamma".to_string(), Value::from(gamma))];
        let out = r.run(&experiment(
            n,
            steps,
            Coupling::Derivative,
            &[],
            start_values,
        ))?;
        failed += usize::from(out.error.is_some());
    }
    let at = |(k, kb): &(usize, Option<u64>)| match kb {
        Some(kb) => format!("{kb} kB before point {}", k + 1),
        None => "VmRSS unavailable".to_string(),
    };
    println!(
        "{points} points of {steps} steps on one Runner ({} instantiations, {} resets, {failed} failed): VmRSS {} ({:.1} s)",
        r.stats.instantiations,
        r.stats.resets,
        rss.iter().map(at).collect::<Vec<_>>().join(", "),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn run() -> Result<(), String> {
    let o = options()?;
    let mut r = Runner::new(&o.ctrl, &o.plant)?;
    let n = (1..)
        .take_while(|i| r.fmus().1.var(&format!("x[{i}]")).is_ok())
        .count();
    let steps = 30_000;
    println!(
        "closed loop at the FMUs' start values, n = {n}, {steps} steps of 1 ms, {} runs on the same instances",
        o.runs
    );
    let mut recorded: Vec<String> = (1..=n).map(|i| format!("plant.x[{i}]")).collect();
    recorded.extend(
        [
            "plant.y",
            "controller.u",
            "controller.yhat",
            "controller.eventCount",
        ]
        .map(String::from),
    );
    let recorded: Vec<&str> = recorded.iter().map(String::as_str).collect();
    let cases = [
        (
            "reference master (semantics section 4), nothing recorded",
            experiment(n, steps, Coupling::Derivative, &[], vec![]),
        ),
        (
            "the same, recording x, y, u, yhat, eventCount",
            experiment(n, steps, Coupling::Derivative, &recorded, vec![]),
        ),
        (
            "hold-u master, nothing recorded",
            experiment(n, steps, Coupling::Hold, &[], vec![]),
        ),
    ];
    for (label, exp) in &cases {
        throughput(&mut r, label, exp, o.runs)?;
    }
    if o.points > 0 {
        memory(&mut r, n, o.points, o.point_steps)?;
    }
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("cosim-bench: {e}");
            ExitCode::FAILURE
        }
    }
}

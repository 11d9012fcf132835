//! `cosim CONTROLLER.fmu PLANT.fmu RUN.json [--csv OUT.csv]`
//!
//! Runs the loop described by RUN.json (see `cosim::config::Experiment`: h, steps,
//! connections, start, changes, record, summaries, coupling, ctrl_derivatives) and prints
//! the outcome;
//! `--csv` writes the recorded signals with a time column. Exit status: 0 when the run
//! succeeded, 1 when an FMU failed during the run, 2 when the configuration was refused.

use std::io::Write;
use std::process::ExitCode;

use cosim::{Experiment, Runner};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (pos, csv) = match args.iter().position(|a| a == "--csv") {
        Some(k) if k + 1 < args.len() => {
            let mut pos = args.clone();
            let csv = pos.remove(k + 1);
            pos.remove(k);
            (pos, Some(csv))
        }
        _ => (args, None),
    };
    let [ctrl, plant, run] = pos.as_slice() else {
        eprintln!("usage: cosim CONTROLLER.fmu PLANT.fmu RUN.json [--csv OUT.csv]");
        return ExitCode::from(2);
    };
    let refused = |msg: String| {
        eprintln!("cosim: {msg}");
        ExitCode::from(2)
    };
    let text = match std::fs::read_to_string(run) {
        Ok(t) => t,
        Err(e) => return refused(format!("{run}: {e}")),
    };
    let exp = match Experiment::from_json(&text) {
        Ok(e) => e,
        Err(e) => return refused(format!("{run}: {e}")),
    };
    let mut runner = match Runner::new(ctrl, plant) {
        Ok(r) => r,
        Err(e) => return refused(e),
    };
    let start = std::time::Instant::now();
    let out = match runner.run(&exp) {
        Ok(o) => o,
        Err(e) => return refused(e),
    };
    let wall = start.elapsed().as_secs_f64();
    println!(
        "{} steps in {wall:.3} s ({:.0} steps/s)",
        out.steps,
        out.steps as f64 / wall
    );
    for (name, v) in &out.signals {
        if let Some(last) = v.last() {
            println!("{name} at the last point: {last}");
        }
    }
    for (name, v) in &out.summaries {
        println!("summary {name}: {v}");
    }
    if let Some(path) = csv
        && let Err(e) = write_csv(&path, &exp, &out)
    {
        return refused(format!("{path}: {e}"));
    }
    match out.error {
        None => ExitCode::SUCCESS,
        Some(e) => {
            eprintln!("cosim: the run failed after {} steps: {e}", out.steps);
            ExitCode::from(1)
        }
    }
}

fn write_csv(path: &str, exp: &Experiment, out: &cosim::RunOutput) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    let names: Vec<&str> = out.signals.iter().map(|(n, _)| n.as_str()).collect();
    writeln!(f, "time,{}", names.join(","))?;
    let len = out.signals.first().map_or(0, |(_, v)| v.len());
    for i in 0..len {
        write!(f, "{:?}", exp.t0 + exp.h * i as f64)?;
        for (_, v) in &out.signals {
            write!(f, ",{:?}", v[i])?;
        }
        writeln!(f)?;
    }
    f.flush()
}

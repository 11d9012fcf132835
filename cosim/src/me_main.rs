//! `cosim-me CONTROLLER.fmu PLANT.fmu RUN.json [--csv OUT.csv]`
//!
//! Runs the Model Exchange loop described by RUN.json (see `cosim::me_config::MeExperiment`:
//! stop_time, rtol, atol, max_step, output_interval, connections, start, record) and prints
//! the solver's counters and the recorded signals' last values; `--csv` writes the rows with
//! a time and a kind column (0: grid row; bits 1 initial, 2 time event, 4 state event, 8 step
//! event). Exit status: 0 when the run succeeded, 1 when an FMU or the solver failed during
//! the run, 2 when the configuration was refused.

use std::io::Write;
use std::process::ExitCode;

use cosim::{MeExperiment, MeRunOutput, MeRunner};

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
        eprintln!("usage: cosim-me CONTROLLER.fmu PLANT.fmu RUN.json [--csv OUT.csv]");
        return ExitCode::from(2);
    };
    let refused = |msg: String| {
        eprintln!("cosim-me: {msg}");
        ExitCode::from(2)
    };
    let text = match std::fs::read_to_string(run) {
        Ok(t) => t,
        Err(e) => return refused(format!("{run}: {e}")),
    };
    let exp = match MeExperiment::from_json(&text) {
        Ok(e) => e,
        Err(e) => return refused(format!("{run}: {e}")),
    };
    let mut runner = match MeRunner::new(ctrl, plant) {
        Ok(r) => r,
        Err(e) => return refused(e),
    };
    let start = std::time::Instant::now();
    let out = match runner.run(&exp) {
        Ok(o) => o,
        Err(e) => return refused(e),
    };
    let wall = start.elapsed().as_secs_f64();
    let s = &out.stats;
    println!(
        "{} rows in {wall:.3} s: {} steps, {} right-hand sides, {} time events, {} state events, \
         {} step events",
        out.time.len(),
        s.steps,
        s.rhs,
        s.time_events,
        s.state_events,
        s.step_events
    );
    for (name, v) in &out.signals {
        if let Some(last) = v.last() {
            println!("{name} at the last row: {last}");
        }
    }
    if let Some(path) = csv
        && let Err(e) = write_csv(&path, &out)
    {
        return refused(format!("{path}: {e}"));
    }
    if out.terminated {
        println!(
            "an FMU asked to terminate at t = {}",
            out.time.last().unwrap_or(&exp.t0)
        );
    }
    match out.error {
        None => ExitCode::SUCCESS,
        Some(e) => {
            eprintln!(
                "cosim-me: the run failed after {} rows: {e}",
                out.time.len()
            );
            ExitCode::from(1)
        }
    }
}

fn write_csv(path: &str, out: &MeRunOutput) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    let names: Vec<&str> = out.signals.iter().map(|(n, _)| n.as_str()).collect();
    writeln!(f, "time,kind,{}", names.join(","))?;
    for (i, (t, k)) in out.time.iter().zip(&out.kind).enumerate() {
        write!(f, "{t:?},{k}")?;
        for (_, v) in &out.signals {
            write!(f, ",{:?}", v[i])?;
        }
        writeln!(f)?;
    }
    f.flush()
}

//! `cosim [--model-exchange] CONTROLLER.fmu PLANT.fmu RUN.json [--csv OUT.csv]`
//!
//! Runs the loop described by RUN.json and prints the outcome. Co-Simulation (the default):
//! see `cosim::config::Experiment` (h, steps, connections, start, changes, record, summaries,
//! coupling, ctrl_derivatives); `--csv` writes the recorded signals with a time column.
//! `--model-exchange`: see `cosim::me_config::MeExperiment` (stop_time, rtol, atol, max_step,
//! output_interval, connections, start, record); it prints the solver's counters, and `--csv`
//! writes the rows with a time and a kind column (0: grid row; bits 1 initial, 2 time event,
//! 4 state event, 8 step event). Exit status: 0 when the run succeeded, 1 when an FMU or the
//! solver failed during the run, 2 when the configuration was refused.

use std::io::Write;
use std::process::ExitCode;
use std::time::Instant;

use cosim::config::Experiment;
use cosim::me_config::MeExperiment;
use cosim::me_runner::{MeRunOutput, MeRunner};
use cosim::runner::{RunOutput, Runner};

const USAGE: &str =
    "usage: cosim [--model-exchange] CONTROLLER.fmu PLANT.fmu RUN.json [--csv OUT.csv]";

/// What a run reports: its lines, the signals' last values, the CSV, and the failure.
struct Outcome {
    lines: Vec<String>,
    signals: Vec<(String, Vec<f64>)>,
    /// The rows of the CSV: the leading columns (time, and the kind in Model Exchange).
    header: &'static str,
    leading: Vec<String>,
    /// "steps" or "rows", with their count, for the failure message.
    progress: String,
    error: Option<String>,
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let model_exchange = take_flag(&mut args, "--model-exchange");
    let csv = match take_value(&mut args, "--csv") {
        Ok(v) => v,
        Err(e) => return refused(e),
    };
    let [ctrl, plant, run] = args.as_slice() else {
        eprintln!("{USAGE}");
        return ExitCode::from(2);
    };
    let text = match std::fs::read_to_string(run) {
        Ok(t) => t,
        Err(e) => return refused(format!("{run}: {e}")),
    };
    let outcome = if model_exchange {
        run_model_exchange(ctrl, plant, &text)
    } else {
        run_co_simulation(ctrl, plant, &text)
    };
    let out = match outcome {
        Ok(o) => o,
        Err(e) => return refused(format!("{run}: {e}")),
    };
    // a reader that closed its end early (`cosim ... | head`) wants no more lines: the CSV and
    // the exit status do not depend on them
    let _ = print_report(&out);
    if let Some(path) = csv
        && let Err(e) = write_csv(&path, &out)
    {
        return refused(format!("{path}: {e}"));
    }
    match out.error {
        None => ExitCode::SUCCESS,
        Some(e) => {
            eprintln!("cosim: the run failed after {}: {e}", out.progress);
            ExitCode::from(1)
        }
    }
}

/// The run's lines and each signal's last value, on standard output.
fn print_report(out: &Outcome) -> std::io::Result<()> {
    let mut stdout = std::io::stdout().lock();
    for line in &out.lines {
        writeln!(stdout, "{line}")?;
    }
    for (name, v) in &out.signals {
        if let Some(last) = v.last() {
            writeln!(stdout, "{name} at the last point: {last}")?;
        }
    }
    stdout.flush()
}

fn refused(msg: String) -> ExitCode {
    eprintln!("cosim: {msg}");
    ExitCode::from(2)
}

fn take_flag(args: &mut Vec<String>, flag: &str) -> bool {
    let before = args.len();
    args.retain(|a| a != flag);
    args.len() != before
}

fn take_value(args: &mut Vec<String>, option: &str) -> Result<Option<String>, String> {
    let Some(k) = args.iter().position(|a| a == option) else {
        return Ok(None);
    };
    if k + 1 == args.len() {
        return Err(format!("{option} needs a value ({USAGE})"));
    }
    let value = args.remove(k + 1);
    args.remove(k);
    Ok(Some(value))
}

/// `run()` and its wall-clock time [s].
fn timed<T>(run: impl FnOnce() -> Result<T, String>) -> Result<(T, f64), String> {
    let start = Instant::now();
    let out = run()?;
    Ok((out, start.elapsed().as_secs_f64()))
}

fn run_co_simulation(ctrl: &str, plant: &str, json: &str) -> Result<Outcome, String> {
    let exp = Experiment::from_json(json)?;
    let mut runner = Runner::new(ctrl, plant)?;
    let (out, wall): (RunOutput, f64) = timed(|| runner.run(&exp))?;
    let mut lines = vec![format!(
        "{} steps in {wall:.3} s ({:.0} steps/s)",
        out.steps,
        out.steps as f64 / wall
    )];
    lines.extend(
        out.summaries
            .iter()
            .map(|(n, v)| format!("summary {n}: {v}")),
    );
    let len = out.signals.first().map_or(0, |(_, v)| v.len());
    Ok(Outcome {
        lines,
        header: "time",
        leading: (0..len)
            .map(|i| format!("{:?}", exp.t0 + exp.h * i as f64))
            .collect(),
        progress: format!("{} steps", out.steps),
        signals: out.signals,
        error: out.error,
    })
}

fn run_model_exchange(ctrl: &str, plant: &str, json: &str) -> Result<Outcome, String> {
    let exp = MeExperiment::from_json(json)?;
    let mut runner = MeRunner::new(ctrl, plant)?;
    let (out, wall): (MeRunOutput, f64) = timed(|| runner.run(&exp))?;
    let s = &out.stats;
    let mut lines = vec![format!(
        "{} rows in {wall:.3} s: {} steps, {} right-hand sides, {} time events, {} state events, \
         {} step events",
        out.time.len(),
        s.steps,
        s.rhs,
        s.time_events,
        s.state_events,
        s.step_events
    )];
    if out.terminated {
        lines.push(format!(
            "an FMU asked to terminate at t = {}",
            out.time.last().unwrap_or(&exp.t0)
        ));
    }
    Ok(Outcome {
        lines,
        header: "time,kind",
        leading: out
            .time
            .iter()
            .zip(&out.kind)
            .map(|(t, k)| format!("{t:?},{k}"))
            .collect(),
        progress: format!("{} rows", out.time.len()),
        signals: out.signals,
        error: out.error,
    })
}

fn write_csv(path: &str, out: &Outcome) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    let names: Vec<&str> = out.signals.iter().map(|(n, _)| n.as_str()).collect();
    writeln!(f, "{},{}", out.header, names.join(","))?;
    for (i, leading) in out.leading.iter().enumerate() {
        write!(f, "{leading}")?;
        for (_, v) in &out.signals {
            write!(f, ",{:?}", v[i])?;
        }
        writeln!(f)?;
    }
    f.flush()
}

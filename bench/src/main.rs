//! `fmu-bench PATH.fmu [--steps N] [--repeats R] [--h H] [--warmup W] [--breakdown]`
//!
//! A native benchmark master for any FMI 2.0 Co-Simulation FMU. Reads the
//! modelDescription and instantiates through the `fmi` crate, writes every settable Real
//! parameter/input start value back (the defaults), initializes at the default
//! experiment's start time, then times exchange cycles
//!
//! ```text
//! fmi2SetReal(every Real input, start value or 0); fmi2DoStep(t, h); fmi2GetReal(every Real output)
//! ```
//!
//! after W warm-up cycles, R times N cycles, and prints min/median/max ns per cycle.
//! `--breakdown` also times the set+get part alone (no step) and fmi2DoStep alone.
//! When the LD_PRELOAD malloc counter (bench/shim/malloc_count.c) is loaded, it also
//! prints the heap allocations per cycle over all timed cycles (after initialization and
//! warm-up); the timed loop itself allocates nothing on the host side.

use std::hint::black_box;
use std::time::Instant;

use bench::{
    Error, cs_identifier, default_step, import, min_med_max, preloaded_malloc_counter, real_vars,
    settable_real_starts,
};
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::fmi2::schema::Causality;
use fmi::traits::FmiInstance;

struct Options {
    path: String,
    steps: usize,
    repeats: usize,
    h: Option<f64>,
    warmup: Option<usize>,
    breakdown: bool,
    quiet: bool,
}

fn parse() -> Result<Options, Error> {
    let mut o = Options {
        path: String::new(),
        steps: 200_000,
        repeats: 7,
        h: None,
        warmup: None,
        breakdown: false,
        quiet: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--steps" => o.steps = val()?.parse()?,
            "--repeats" => o.repeats = val()?.parse()?,
            "--h" => o.h = Some(val()?.parse()?),
            "--warmup" => o.warmup = Some(val()?.parse()?),
            "--breakdown" => o.breakdown = true,
            "--quiet" => o.quiet = true,
            "-h" | "--help" => {
                println!(
                    "usage: fmu-bench PATH.fmu [--steps N] [--repeats R] [--h H] [--warmup W] [--breakdown] [--quiet]"
                );
                std::process::exit(0);
            }
            p if o.path.is_empty() && !p.starts_with("--") => o.path = p.to_string(),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    if o.path.is_empty() {
        return Err("usage: fmu-bench PATH.fmu [--steps N] [--repeats R] [--h H]".into());
    }
    if o.steps == 0 || o.repeats == 0 {
        return Err("--steps and --repeats must be positive".into());
    }
    Ok(o)
}

fn fmt_ns(x: f64) -> String {
    format!("{x:.1}")
}

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-bench: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Error> {
    let o = parse()?;
    let imp = import(&o.path)?;
    let md = fmi::traits::FmiImport::model_description(&imp);
    let id = cs_identifier(&imp)?;
    let h = o.h.or_else(|| default_step(&imp)).unwrap_or(1e-3);
    let t0 = md
        .default_experiment
        .as_ref()
        .and_then(|d| d.start_time)
        .unwrap_or(0.0);
    let inputs = real_vars(&imp, Causality::Input);
    let outputs = real_vars(&imp, Causality::Output);
    let in_vr: Vec<u32> = inputs.iter().map(|v| v.vr).collect();
    let in_val: Vec<f64> = inputs.iter().map(|v| v.start.unwrap_or(0.0)).collect();
    let out_vr: Vec<u32> = outputs.iter().map(|v| v.vr).collect();
    let mut out_val = vec![0.0; out_vr.len()];
    let warmup = o.warmup.unwrap_or((o.steps / 10).max(1));

    let mut inst = imp.instantiate_cs("fmu-bench", false, false)?;
    let (svr, sval) = settable_real_starts(&imp);
    if !svr.is_empty() {
        Common::set_real(&mut inst, &svr, &sval)
            .map_err(|e| format!("setting start values: {e:?}"))?;
    }
    FmiInstance::enter_initialization_mode(&mut inst, None, t0, None)
        .map_err(|e| format!("enter initialization mode: {e:?}"))?;
    if !in_vr.is_empty() {
        Common::set_real(&mut inst, &in_vr, &in_val)
            .map_err(|e| format!("setting inputs: {e:?}"))?;
    }
    FmiInstance::exit_initialization_mode(&mut inst)
        .map_err(|e| format!("exit initialization mode: {e:?}"))?;

    let mut t = t0;
    let mut k: u64 = 0;
    // One exchange cycle. `t` advances as t += h, exactly as the FMU accumulates its time.
    macro_rules! cycle {
        () => {{
            if !in_vr.is_empty() {
                Common::set_real(&mut inst, &in_vr, black_box(&in_val))
                    .map_err(|e| format!("fmi2SetReal at t = {t}: {e:?}"))?;
            }
            CoSimulation::do_step(&inst, t, h, true)
                .map_err(|e| format!("fmi2DoStep at t = {t}: {e:?}"))?;
            if !out_vr.is_empty() {
                Common::get_real(&mut inst, &out_vr, &mut out_val)
                    .map_err(|e| format!("fmi2GetReal at t = {t}: {e:?}"))?;
            }
            black_box(&out_val);
            t += h;
            k += 1;
        }};
    }

    for _ in 0..warmup {
        cycle!();
    }
    let counter = preloaded_malloc_counter();
    // Touch the clock and the counter once first, so that lazy symbol binding on the host
    // side happens before the baseline.
    black_box(Instant::now());
    if let Some(c) = counter {
        black_box(c());
    }
    let mut per_cycle = Vec::with_capacity(o.repeats);
    let allocs_before = counter.map(|c| c());
    for _ in 0..o.repeats {
        let start = Instant::now();
        for _ in 0..o.steps {
            cycle!();
        }
        per_cycle.push(start.elapsed().as_nanos() as f64 / o.steps as f64);
    }
    let allocs = counter.map(|c| c() - allocs_before.unwrap_or(0));
    let timed_cycles = (o.steps * o.repeats) as f64;

    let (mn, med, mx) = min_med_max(&per_cycle);
    if o.quiet {
        println!(
            "{id} cycle_ns min {} median {} max {}",
            fmt_ns(mn),
            fmt_ns(med),
            fmt_ns(mx)
        );
    } else {
        println!("FMU            {} ({id}, {})", o.path, md.model_name);
        println!(
            "exchange cycle set {} Real inputs, fmi2DoStep(h = {h:e}), get {} Real outputs",
            in_vr.len(),
            out_vr.len()
        );
        println!(
            "runs           {} x {} cycles after {} warm-up cycles (t from {t0} to {:.3})",
            o.repeats, o.steps, warmup, t
        );
        println!(
            "ns per cycle   min {}  median {}  max {}",
            fmt_ns(mn),
            fmt_ns(med),
            fmt_ns(mx)
        );
    }
    match allocs {
        Some(a) => println!(
            "allocations    {a} in {timed_cycles} timed cycles = {:.4} per cycle (LD_PRELOAD malloc counter)",
            a as f64 / timed_cycles
        ),
        None if !o.quiet => {
            println!("allocations    not counted (run with LD_PRELOAD=.../libmalloc_count.so)")
        }
        None => {}
    }

    if o.breakdown {
        // set + get alone (allowed in stepComplete), then fmi2DoStep alone.
        let mut setget = Vec::with_capacity(o.repeats);
        let mut step = Vec::with_capacity(o.repeats);
        for _ in 0..o.repeats {
            let start = Instant::now();
            for _ in 0..o.steps {
                if !in_vr.is_empty() {
                    Common::set_real(&mut inst, &in_vr, black_box(&in_val))
                        .map_err(|e| format!("fmi2SetReal: {e:?}"))?;
                }
                if !out_vr.is_empty() {
                    Common::get_real(&mut inst, &out_vr, &mut out_val)
                        .map_err(|e| format!("fmi2GetReal: {e:?}"))?;
                }
                black_box(&out_val);
            }
            setget.push(start.elapsed().as_nanos() as f64 / o.steps as f64);
            let start = Instant::now();
            for _ in 0..o.steps {
                CoSimulation::do_step(&inst, t, h, true)
                    .map_err(|e| format!("fmi2DoStep at t = {t}: {e:?}"))?;
                t += h;
                k += 1;
            }
            step.push(start.elapsed().as_nanos() as f64 / o.steps as f64);
        }
        let (a, b, c) = min_med_max(&setget);
        let (d, e, f) = min_med_max(&step);
        println!(
            "  set+get only  min {}  median {}  max {} ns",
            fmt_ns(a),
            fmt_ns(b),
            fmt_ns(c)
        );
        println!(
            "  doStep only   min {}  median {}  max {} ns",
            fmt_ns(d),
            fmt_ns(e),
            fmt_ns(f)
        );
    }
    black_box(k);
    Ok(())
}

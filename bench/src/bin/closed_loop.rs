//! `closed-loop --dir DIR [--T 30] [--h 1e-3] [--repeats 5] [--hold]`
//!
//! The native closed loop of semantics section 4 over DIR/etsmc.fmu and DIR/lti_plant.fmu,
//! through their C APIs (Gauss-Seidel, controller first, u as a ramp through
//! fmi2SetRealInputDerivatives; `--hold` holds u instead):
//!
//! ```text
//! ctrl.set(x(t), y(t)); u0 = ctrl.get(u); ctrl.doStep(t, h); u1 = ctrl.get(u)
//! plant.set(u = u0); plant.setRealInputDerivatives(u, (u1 - u0) / h); plant.doStep(t, h); plant.get(x, y)
//! ```
//!
//! Defaults are the Section V-A example (the FMUs' defaults, x0 = [1, 0, ...]). Prints steps
//! per second (min/median/max over the repeats, each a fresh pair of instances), the time per
//! step split into controller calls and plant calls (a separate, instrumented pass), the
//! event count and, when the LD_PRELOAD malloc counter is loaded, heap allocations per step.

use std::hint::black_box;
use std::time::Instant;

use bench::{ClosedLoop, Error, import, min_med_max, preloaded_malloc_counter};
use fmu_host::fmi2::model_description::Causality;
use fmu_host::library::Interface;

fn main() {
    if let Err(e) = run() {
        eprintln!("closed-loop: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Error> {
    let mut dir = String::from("dist");
    let mut t_end: f64 = 30.0;
    let mut h: f64 = 1e-3;
    let mut repeats = 5usize;
    let mut derivative = true;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--dir" => dir = val()?,
            "--T" => t_end = val()?.parse()?,
            "--h" => h = val()?.parse()?,
            "--repeats" => repeats = val()?.parse()?,
            "--hold" => derivative = false,
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    let ci = import(format!("{dir}/etsmc.fmu"), Interface::CoSimulation)?;
    let pi = import(format!("{dir}/lti_plant.fmu"), Interface::CoSimulation)?;
    let n = bench::real_vars(&ci, Causality::Input).len() - 1;
    let steps = (t_end / h).round() as usize;

    let mut rates = Vec::new();
    let mut events = 0;
    let mut allocs = None;
    let counter = preloaded_malloc_counter();
    for r in 0..repeats {
        let mut lp = ClosedLoop::new(&ci, &pi, n)?;
        // A short warm-up outside the timing is not possible without changing the run;
        // the whole 30 s run is timed (caches are warm after the first repeat).
        // Allocations of the first step (the plant computes its discretization for this h)
        // and of every later step, counted on the first run.
        let c0 = counter.map(|c| c());
        let start = Instant::now();
        lp.step(0.0, h, derivative)?;
        let c1 = counter.map(|c| c());
        let mut t = h;
        for _ in 1..steps {
            lp.step(t, h, derivative)?;
            t += h;
        }
        let el = start.elapsed().as_secs_f64();
        if r == 0
            && let (Some(c), Some(a), Some(b)) = (counter, c0, c1)
        {
            allocs = Some((b - a, c() - b));
        }
        black_box(&lp.buf);
        rates.push(steps as f64 / el);
        events = lp.event_count();
    }
    // Instrumented pass: controller calls vs plant calls.
    let mut lp = ClosedLoop::new(&ci, &pi, n)?;
    let (mut tc, mut tp) = (0u64, 0u64);
    let mut t = 0.0;
    for _ in 0..steps {
        let (a, b) = lp.step_split(t, h, derivative)?;
        tc += a;
        tp += b;
        t += h;
    }
    let (mn, med, mx) = min_med_max(&rates);
    println!(
        "closed loop n = {n}, {} coupling, T = {t_end} s, h = {h:e} ({steps} steps), {repeats} runs",
        if derivative {
            "derivative (semantics section 4)"
        } else {
            "hold"
        }
    );
    println!(
        "  steps/s      min {mn:.0}  median {med:.0}  max {mx:.0}   ({:.1} ns/step median; 30 s simulated in {:.2} ms)",
        1e9 / med,
        steps as f64 / med * 1e3
    );
    println!(
        "  per step     controller calls {:.1} ns + plant calls {:.1} ns (instrumented pass, includes ~2 clock reads)",
        tc as f64 / steps as f64,
        tp as f64 / steps as f64
    );
    println!("  events       {events}");
    match allocs {
        Some((first, rest)) => println!(
            "  allocations  first step {first} (plant discretization for this h); steps 2..{steps}: {rest} = {:.4} per step (LD_PRELOAD malloc counter, both FMUs)",
            rest as f64 / (steps - 1) as f64
        ),
        None => println!("  allocations  not counted (no LD_PRELOAD malloc counter)"),
    }
    Ok(())
}

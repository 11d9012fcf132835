//! `cargo run --release -p reliability --bin worst_step -- --seed S --trials N`
//!
//! A seeded adversarial search for the longest single `fmi2DoStep` of the controller:
//! parameters at their limits (epsilon, rho, beta, estimatorTolerance, the size of C B),
//! step sizes from 1e-9 to 1e3 s, and inputs and input derivatives that drive y across
//! yhat (so that e crosses zero inside the step, where nu(e) switches). Prints the status
//! histogram, the longest step (thread CPU time) of each status and its setup.

use std::time::Instant;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use reliability::{DISCARD, ERROR, Inst, OK, Which, status_name};

fn pick(rng: &mut StdRng, values: &[f64]) -> f64 {
    values[rng.gen_range(0..values.len())]
}

/// log-uniform in [lo, hi].
fn log_uniform(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    (rng.gen_range(lo.ln()..hi.ln())).exp()
}

fn signed(rng: &mut StdRng, lo: f64, hi: f64) -> f64 {
    let v = log_uniform(rng, lo, hi);
    if rng.gen_bool(0.5) { v } else { -v }
}

/// CPU time of this thread: the step's own work, whatever else runs on the machine.
fn thread_cpu_seconds() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to fill.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

struct Worst {
    seconds: f64,
    setup: String,
}

fn main() {
    let mut seed = 1u64;
    let mut trials = 2000u64;
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--seed" => seed = it.next().and_then(|v| v.parse().ok()).expect("--seed N"),
            "--trials" => trials = it.next().and_then(|v| v.parse().ok()).expect("--trials N"),
            _ => {
                eprintln!("usage: worst_step [--seed S] [--trials N]");
                std::process::exit(2);
            }
        }
    }
    let mut rng = StdRng::seed_from_u64(seed);
    let mut worst: Vec<(u32, Worst)> = Vec::new();
    let mut counts: Vec<(u32, u64)> = Vec::new();
    let started = Instant::now();
    let mut steps = 0u64;
    for trial in 0..trials {
        let c = Inst::new(Which::Etsmc, "worst-step");
        assert_eq!(c.setup_experiment(0.0, None, None), OK);
        assert_eq!(c.enter_initialization_mode(), OK);
        let epsilon = pick(&mut rng, &[1e-12, 1e-9, 1e-6, 1e-3, 0.5, 10.0]);
        let rho = pick(&mut rng, &[1e-3, 1.0, 50.0, 1e3, 1e6]);
        let beta = pick(&mut rng, &[0.0, 0.1, 10.0, 1e3]);
        let tol = pick(&mut rng, &[1e-15, 1e-12, 1e-10, 1e-6, 1e-2]);
        let b2 = pick(&mut rng, &[1e-6, 0.02, 1.0, 1e3]);
        let trigger = rng.gen_range(1..=4);
        for (name, v) in [
            ("epsilon", epsilon),
            ("rho", rho),
            ("beta", beta),
            ("estimatorTolerance", tol),
            ("B[2]", b2),
        ] {
            assert_eq!(c.set_real_by(name, v), OK, "{name}");
        }
        assert_eq!(c.set_integer(&[c.vr("trigger")], &[trigger]), OK);
        let vrs = [c.vr("x[1]"), c.vr("x[2]"), c.vr("y")];
        let x = [signed(&mut rng, 1e-3, 1e3), signed(&mut rng, 1e-3, 1e3)];
        let y0 = 0.8 * x[0] + 1.5 * x[1];
        assert_eq!(c.set_real(&vrs, &[x[0], x[1], y0]), OK);
        if c.exit_initialization_mode() != OK {
            continue;
        }
        let mut t = 0.0;
        for _ in 0..5 {
            let h = log_uniform(&mut rng, 1e-9, 1e3);
            // y near yhat with a large slope of either sign: e crosses zero in the step.
            let (_, yhat) = c.read_real(&[c.vr("yhat")]);
            let y = yhat[0] + signed(&mut rng, 1e-12, 1.0);
            let dy = signed(&mut rng, 1e-3, 1e6);
            let dx = [signed(&mut rng, 1e-3, 1e6), signed(&mut rng, 1e-3, 1e6)];
            assert_eq!(c.set_real(&vrs, &[x[0], x[1], y]), OK);
            assert_eq!(c.set_input_rates(&vrs, &[dx[0], dx[1], dy]), OK);
            let t0 = thread_cpu_seconds();
            let s = c.do_step(t, h);
            let seconds = thread_cpu_seconds() - t0;
            steps += 1;
            match counts.iter_mut().find(|(k, _)| *k == s) {
                Some((_, n)) => *n += 1,
                None => counts.push((s, 1)),
            }
            let setup = format!(
                "trial {trial}: t = {t:e}, h = {h:e}, epsilon = {epsilon:e}, rho = {rho:e}, \
                 beta = {beta:e}, estimatorTolerance = {tol:e}, B[2] = {b2:e}, trigger = {trigger}, \
                 x = {x:?}, y - yhat = {:e}, der(x) = {dx:?}, der(y) = {dy:e}",
                y - yhat[0]
            );
            match worst.iter_mut().find(|(k, _)| *k == s) {
                Some((_, w)) if w.seconds >= seconds => {}
                Some((_, w)) => *w = Worst { seconds, setup },
                None => worst.push((s, Worst { seconds, setup })),
            }
            if s != OK {
                break;
            }
            t += h;
        }
    }
    println!(
        "worst-step search: seed {seed}, {trials} trials, {steps} steps in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    counts.sort();
    for (s, n) in &counts {
        println!("  {:<8} {n}", status_name(*s));
    }
    worst.sort_by(|a, b| b.1.seconds.total_cmp(&a.1.seconds));
    for (s, w) in &worst {
        println!(
            "  longest {} step: {:.3} ms ({})",
            status_name(*s),
            w.seconds * 1e3,
            w.setup
        );
    }
    let longest = worst.first().map_or(0.0, |(_, w)| w.seconds);
    println!("longest single step: {:.3} ms", longest * 1e3);
    let bad = counts
        .iter()
        .any(|(s, _)| ![OK, DISCARD, ERROR].contains(s));
    if bad || longest > 1.0 {
        std::process::exit(1);
    }
}

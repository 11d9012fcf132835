//! `closed-loop --dir DIR [--T 30] [--h 1e-3] [--repeats 5] [--hold]`
//!
//! The native closed loop of SPEC section 4 over DIR/etsmc.fmu and DIR/lti_plant.fmu,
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

use bench::{Error, RawSlave, import, min_med_max, preloaded_malloc_counter, vrs_by_name};
use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::schema::Causality;

struct Loop {
    ctrl: RawSlave,
    plant: RawSlave,
    c_in: Vec<u32>,
    c_u: [u32; 1],
    p_u: [u32; 1],
    p_out: Vec<u32>,
    c_ec: [u32; 1],
    buf: Vec<f64>,
}

fn setup(ci: &Fmi2Import, pi: &Fmi2Import, n: usize) -> Result<Loop, Error> {
    let xs: Vec<String> = (1..=n).map(|i| format!("x[{i}]")).collect();
    let mut c_in_names = xs.clone();
    c_in_names.push("y".into());
    let c_in = vrs_by_name(ci, &c_in_names)?;
    let c_u = [vrs_by_name(ci, &["u".into()])?[0]];
    let c_ec = [vrs_by_name(ci, &["eventCount".into()])?[0]];
    let p_u = [vrs_by_name(pi, &["u".into()])?[0]];
    let p_out = vrs_by_name(pi, &c_in_names)?;
    let mut plant = RawSlave::instantiate(pi, "plant")?;
    let mut ctrl = RawSlave::instantiate(ci, "controller")?;
    plant.setup_and_enter(0.0, None)?;
    plant.exit_init()?;
    let mut buf = vec![0.0; n + 1];
    plant.get_real(&p_out, &mut buf)?;
    ctrl.setup_and_enter(0.0, None)?;
    ctrl.set_real(&c_in, &buf)?;
    ctrl.exit_init()?;
    Ok(Loop {
        ctrl,
        plant,
        c_in,
        c_u,
        p_u,
        p_out,
        c_ec,
        buf,
    })
}

impl Loop {
    #[inline]
    fn step(&mut self, t: f64, h: f64, derivative: bool) -> Result<(), Error> {
        let mut u0 = [0.0];
        let mut u1 = [0.0];
        self.ctrl.set_real(&self.c_in, &self.buf)?;
        self.ctrl.get_real(&self.c_u, &mut u0)?;
        self.ctrl.do_step(t, h)?;
        self.ctrl.get_real(&self.c_u, &mut u1)?;
        self.plant.set_real(&self.p_u, &u0)?;
        if derivative {
            self.plant
                .set_input_derivatives(&self.p_u, &[1], &[(u1[0] - u0[0]) / h])?;
        }
        self.plant.do_step(t, h)?;
        self.plant.get_real(&self.p_out, &mut self.buf)?;
        Ok(())
    }

    /// The same step with the controller's and the plant's calls timed apart.
    fn step_split(&mut self, t: f64, h: f64, derivative: bool) -> Result<(u64, u64), Error> {
        let mut u0 = [0.0];
        let mut u1 = [0.0];
        let a = Instant::now();
        self.ctrl.set_real(&self.c_in, &self.buf)?;
        self.ctrl.get_real(&self.c_u, &mut u0)?;
        self.ctrl.do_step(t, h)?;
        self.ctrl.get_real(&self.c_u, &mut u1)?;
        let b = Instant::now();
        self.plant.set_real(&self.p_u, &u0)?;
        if derivative {
            self.plant
                .set_input_derivatives(&self.p_u, &[1], &[(u1[0] - u0[0]) / h])?;
        }
        self.plant.do_step(t, h)?;
        self.plant.get_real(&self.p_out, &mut self.buf)?;
        let c = Instant::now();
        Ok(((b - a).as_nanos() as u64, (c - b).as_nanos() as u64))
    }

    fn event_count(&mut self) -> i32 {
        let mut v = [0i32];
        // SAFETY: valid component, one value reference.
        unsafe {
            self.ctrl
                .lib
                .fmi2GetInteger(self.ctrl.c, self.c_ec.as_ptr(), 1, v.as_mut_ptr());
        }
        v[0]
    }
}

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
    let ci = import(format!("{dir}/etsmc.fmu"))?;
    let pi = import(format!("{dir}/lti_plant.fmu"))?;
    let n = bench::real_vars(&ci, Causality::Input).len() - 1;
    let steps = (t_end / h).round() as usize;

    let mut rates = Vec::new();
    let mut events = 0;
    let mut allocs = None;
    let counter = preloaded_malloc_counter();
    for r in 0..repeats {
        let mut lp = setup(&ci, &pi, n)?;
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
    let mut lp = setup(&ci, &pi, n)?;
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
            "derivative (SPEC 4)"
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

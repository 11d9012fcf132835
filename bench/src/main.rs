//! `fmu-bench PATH.fmu [--workload held|sine|steps|paper] [--plant PLANT.fmu] [--rounds Q]
//! [--repeats R] [--steps N] [--h H] [--warmup W] [--cpu C] [--breakdown] [--quiet]
//! [--model-exchange]`
//!
//! `--model-exchange` times the Model Exchange evaluation cycle instead (what a solver
//! calls per right-hand side): `fmi2SetTime(t); fmi2SetReal(every Real input);
//! fmi2SetContinuousStates(x); fmi2GetDerivatives; fmi2GetEventIndicators`, in
//! continuous-time mode after the initial event iteration.
//!
//! A native benchmark master for any FMI 2.0 Co-Simulation FMU. Reads the
//! modelDescription and instantiates through `fmu-host`, writes every settable Real
//! parameter/input start value back (the defaults), initializes at the default
//! experiment's start time, then times exchange cycles
//!
//! ```text
//! fmi2SetReal(every Real input, the workload's row k); fmi2DoStep(t_k, h); fmi2GetReal(every Real output)
//! ```
//!
//! after W warm-up cycles, in Q rounds of R batches of N cycles (module `bench::timing`): per
//! batch the wall-clock and the thread CPU time per cycle, per round the median batch, and
//! it prints the median of the Q round medians with their min and max (the spread), for both
//! times. `--cpu C` pins the timing thread to CPU C first. The
//! workload is what the master feeds the Real inputs at t_k = t0 + k h (row 0 also before
//! fmi2ExitInitializationMode), computed before the timing so that only the FMU is timed:
//!
//! - `held`: the start values (0 where none), every cycle (the default);
//! - `sine`: input i of m gets sin(2 pi t / 1 s + 2 pi i / m): amplitude 1, period 1 s,
//!   a different phase per input;
//! - `steps`: the sign of the same sines, a +-1 square wave per input (a jump every 0.5 s
//!   per input, staggered);
//! - `paper`: the plant's signals of the closed loop of semantics section 4 with the default start
//!   values (the Section V-A example for our FMUs): each input gets the output of the same
//!   name of `--plant` (default: lti_plant.fmu beside PATH), recorded before the timing.
//!   Replayed into a fresh instance, the controller repeats the closed loop's calculations.
//!
//! `--breakdown` also times the set+get part alone (no step) and fmi2DoStep alone (held
//! inputs). When the LD_PRELOAD malloc counter (bench/shim/malloc_count.c) is loaded, it also
//! prints the heap allocations per cycle over all timed cycles (after initialization and
//! warm-up); the timed loop itself allocates nothing on the host side.

use std::hint::black_box;
use std::time::Instant;

use bench::timing::{Plan, Spread, Timer, Timings, pin_to_cpu, thread_cpu_ns};
use std::sync::Arc;

use bench::{
    ClosedLoop, Error, RealVar, cs_identifier, import, instantiate, min_med_max,
    preloaded_malloc_counter, real_vars, settable_real_starts, setup_and_enter,
};
use fmu_host::fmi2::checked::CheckedInstance;
use fmu_host::fmi2::instance::Instance;
use fmu_host::fmi2::library::Library;
use fmu_host::fmi2::model_description::Causality;
use fmu_host::library::Interface;
use fmu_host::status::{Status, status_name, succeeded};

#[derive(Clone, Copy, PartialEq)]
enum Workload {
    Held,
    Sine,
    Steps,
    Paper,
}

impl Workload {
    fn parse(s: &str) -> Result<Self, Error> {
        Ok(match s {
            "held" => Self::Held,
            "sine" => Self::Sine,
            "steps" => Self::Steps,
            "paper" => Self::Paper,
            _ => return Err(format!("--workload {s}: one of held, sine, steps, paper").into()),
        })
    }

    fn name(self) -> &'static str {
        match self {
            Self::Held => "held",
            Self::Sine => "sine",
            Self::Steps => "steps",
            Self::Paper => "paper",
        }
    }
}

/// The Real inputs of every cycle: row k (of `m` values, modelDescription order) at t0 + k h.
struct InputTable {
    m: usize,
    rows: Vec<f64>,
    /// The number of rows (at least 1): the workload repeats after it.
    count: usize,
}

impl InputTable {
    fn new(m: usize, rows: Vec<f64>) -> Self {
        let count = (rows.len() / m.max(1)).max(1);
        Self { m, rows, count }
    }

    #[inline]
    fn row(&self, i: usize) -> &[f64] {
        &self.rows[i * self.m..(i + 1) * self.m]
    }

    /// The row after row `i`, wrapping (a compare, not the two integer divisions of
    /// `k % count`, which would add the master's own latency to every timed cycle).
    #[inline]
    fn next(&self, i: usize) -> usize {
        if i + 1 == self.count { 0 } else { i + 1 }
    }
}

/// Period of the sine and step workloads [s].
const PERIOD: f64 = 1.0;

fn input_table(
    w: Workload,
    inputs: &[RealVar],
    imp: &Arc<Library>,
    plant: &str,
    t0: f64,
    h: f64,
    cycles: usize,
) -> Result<InputTable, Error> {
    let m = inputs.len();
    let phase = |i: usize| 2.0 * std::f64::consts::PI * i as f64 / m as f64;
    let wave = |k: usize, i: usize| {
        (2.0 * std::f64::consts::PI * (t0 + k as f64 * h) / PERIOD + phase(i)).sin()
    };
    let rows = match w {
        Workload::Held => inputs.iter().map(|v| v.start.unwrap_or(0.0)).collect(),
        Workload::Sine => (0..cycles)
            .flat_map(|k| (0..m).map(move |i| (k, i)))
            .map(|(k, i)| wave(k, i))
            .collect(),
        Workload::Steps => (0..cycles)
            .flat_map(|k| (0..m).map(move |i| (k, i)))
            .map(|(k, i)| if wave(k, i) >= 0.0 { 1.0 } else { -1.0 })
            .collect(),
        Workload::Paper => {
            let n = m.saturating_sub(1);
            let mut names: Vec<String> = (1..=n).map(|i| format!("x[{i}]")).collect();
            names.push("y".into());
            if inputs.iter().map(|v| &v.name).ne(names.iter()) || t0 != 0.0 {
                return Err("--workload paper needs Real inputs x[1..n], y and t0 = 0".into());
            }
            let pi = import(plant, Interface::CoSimulation)?;
            let mut lp = ClosedLoop::new(imp, &pi, n)?;
            let mut rows = Vec::with_capacity(cycles * m);
            let mut t = t0;
            for _ in 0..cycles {
                rows.extend_from_slice(&lp.buf);
                lp.step(t, h, true)?;
                t += h;
            }
            rows
        }
    };
    Ok(InputTable::new(m, rows))
}

/// The state of the exchange cycles: value references, the workload, the outputs, the time.
struct Cycles {
    in_vr: Vec<u32>,
    table: InputTable,
    out_vr: Vec<u32>,
    out_val: Vec<f64>,
    t: f64,
    h: f64,
    /// The workload's row for the next cycle.
    row: usize,
}

/// `count` exchange cycles from the workload's row `cy.row` on. `t` advances as t += h, exactly as the FMU
/// accumulates its time. Never inlined, so that a profiler can count exactly these
/// instructions: `valgrind --tool=callgrind --collect-atstart=no
/// --toggle-collect='*exchange_cycles*' fmu-bench ...` (instructions per cycle = the total
/// over warm-up + rounds x repeats x steps). The calls are fmu-host's unchecked ones, each
/// status compared (the host adds no more than a master must).
#[inline(never)]
fn exchange_cycles(raw: &Instance, cy: &mut Cycles, count: usize) -> Result<(), Error> {
    let t = &mut cy.t;
    for _ in 0..count {
        if !cy.in_vr.is_empty() {
            let s = raw.set_real(&cy.in_vr, black_box(cy.table.row(cy.row)));
            checked(s, "fmi2SetReal", *t)?;
        }
        checked(raw.do_step(*t, cy.h), "fmi2DoStep", *t)?;
        if !cy.out_vr.is_empty() {
            let s = raw.get_real(&cy.out_vr, &mut cy.out_val);
            checked(s, "fmi2GetReal", *t)?;
        }
        black_box(&cy.out_val);
        *t += cy.h;
        cy.row = cy.table.next(cy.row);
    }
    Ok(())
}

/// The timed loop's status check: nothing on the host side but a compare unless the call
/// failed.
#[inline(always)]
fn checked(s: Status, call: &str, t: f64) -> Result<(), Error> {
    if succeeded(s) {
        Ok(())
    } else {
        Err(failed(s, call, t))
    }
}

#[cold]
#[inline(never)]
fn failed(s: Status, call: &str, t: f64) -> Error {
    format!("{call} at t = {t} returned {}", status_name(s)).into()
}

struct Options {
    path: String,
    workload: Workload,
    plant: Option<String>,
    /// Cycles per batch.
    steps: usize,
    /// Batches per round.
    repeats: usize,
    rounds: usize,
    h: Option<f64>,
    warmup: Option<usize>,
    cpu: Option<usize>,
    breakdown: bool,
    quiet: bool,
    model_exchange: bool,
}

fn parse() -> Result<Options, Error> {
    let mut o = Options {
        path: String::new(),
        workload: Workload::Held,
        plant: None,
        steps: 2_000,
        repeats: 50,
        rounds: 7,
        h: None,
        warmup: None,
        cpu: None,
        breakdown: false,
        quiet: false,
        model_exchange: false,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().ok_or_else(|| format!("{a} needs a value"));
        match a.as_str() {
            "--workload" => o.workload = Workload::parse(&val()?)?,
            "--plant" => o.plant = Some(val()?),
            "--steps" => o.steps = val()?.parse()?,
            "--repeats" => o.repeats = val()?.parse()?,
            "--rounds" => o.rounds = val()?.parse()?,
            "--cpu" => o.cpu = Some(val()?.parse()?),
            "--h" => o.h = Some(val()?.parse()?),
            "--warmup" => o.warmup = Some(val()?.parse()?),
            "--breakdown" => o.breakdown = true,
            "--quiet" => o.quiet = true,
            "--model-exchange" => o.model_exchange = true,
            "-h" | "--help" => {
                println!(
                    "usage: fmu-bench PATH.fmu [--workload held|sine|steps|paper] [--plant PLANT.fmu] [--rounds Q] [--repeats R] [--steps N] [--h H] [--warmup W] [--cpu C] [--breakdown] [--quiet] [--model-exchange]\n\
                     times Q rounds of R batches of N cycles (defaults 7, 50, 2000) after W warm-up cycles; --cpu pins the timing thread to CPU C"
                );
                std::process::exit(0);
            }
            p if o.path.is_empty() && !p.starts_with("--") => o.path = p.to_string(),
            other => return Err(format!("unknown argument {other}").into()),
        }
    }
    if o.path.is_empty() {
        return Err(
            "usage: fmu-bench PATH.fmu [--rounds Q] [--repeats R] [--steps N] [--h H]".into(),
        );
    }
    if o.steps == 0 || o.repeats == 0 || o.rounds == 0 {
        return Err("--steps, --repeats and --rounds must be positive".into());
    }
    Ok(o)
}

impl Options {
    fn plan(&self) -> Plan {
        Plan {
            rounds: self.rounds,
            batches: self.repeats,
            cycles: self.steps,
        }
    }

    /// Warm-up cycles: as given, else a fifth of one round.
    fn warmup(&self) -> usize {
        self.warmup
            .unwrap_or((self.steps * self.repeats / 5).max(1))
    }
}

fn fmt_ns(x: f64) -> String {
    format!("{x:.1}")
}

/// `median M min A max B` of a [`Spread`].
fn fmt_spread(s: &Spread) -> String {
    format!(
        "median {} min {} max {}",
        fmt_ns(s.median),
        fmt_ns(s.min),
        fmt_ns(s.max)
    )
}

/// The machine-readable line of `--quiet` (scripts/bench reads it by position):
/// `ID KIND median M min A max B cpu_ns median M min A max B ...`.
fn quiet_line(id: &str, kind: &str, t: &Timings, tail: &str) -> String {
    format!(
        "{id} {kind} {} cpu_ns {} {tail}",
        fmt_spread(&t.wall),
        fmt_spread(&t.cpu)
    )
}

/// The human-readable lines of a measurement.
fn print_timings(o: &Options, warmup: usize, t: &Timings) {
    let pinned = o
        .cpu
        .map_or("not pinned".to_string(), |c| format!("pinned to CPU {c}"));
    println!(
        "runs           {} rounds x {} batches x {} cycles after {warmup} warm-up cycles ({pinned})",
        o.rounds, o.repeats, o.steps
    );
    println!(
        "ns per cycle   {}   (median of the rounds' median batches; min/max: spread of the rounds)",
        fmt_spread(&t.wall)
    );
    println!(
        "CPU ns/cycle   {}   (this thread's CPU time: not inflated by descheduling)",
        fmt_spread(&t.cpu)
    );
}

/// Times `batch` with the plan of `o` and counts the heap allocations of the timed batches
/// (when the LD_PRELOAD malloc counter is loaded).
fn timed_counting_allocations(
    o: &Options,
    batch: impl FnMut() -> Result<(), Error>,
) -> Result<(Timings, Option<u64>), Error> {
    let counter = preloaded_malloc_counter();
    // Touch the clock and the counter once first, so that lazy symbol binding on the host
    // side happens before the baseline.
    black_box((Instant::now(), thread_cpu_ns()));
    if let Some(c) = counter {
        black_box(c());
    }
    let mut timer = Timer::new(o.plan());
    let before = counter.map(|c| c());
    let timings = timer.run(batch)?;
    Ok((timings, counter.map(|c| c() - before.unwrap_or(0))))
}

fn print_allocations(o: &Options, allocs: Option<u64>) {
    let timed_cycles = o.plan().total() as f64;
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
}

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-bench: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Error> {
    let o = parse()?;
    if let Some(cpu) = o.cpu {
        pin_to_cpu(cpu)?;
    }
    if o.model_exchange {
        return run_model_exchange(&o);
    }
    let imp = import(&o.path, Interface::CoSimulation)?;
    let md = &imp.md;
    let id = cs_identifier(&imp)?;
    let h = o.h.or(md.default_experiment.step_size).unwrap_or(1e-3);
    let t0 = md.default_experiment.start_time.unwrap_or(0.0);
    let inputs = real_vars(&imp, Causality::Input);
    let outputs = real_vars(&imp, Causality::Output);
    let in_vr: Vec<u32> = inputs.iter().map(|v| v.vr).collect();
    let in_val: Vec<f64> = inputs.iter().map(|v| v.start.unwrap_or(0.0)).collect();
    let out_vr: Vec<u32> = outputs.iter().map(|v| v.vr).collect();
    let out_val = vec![0.0; out_vr.len()];
    let warmup = o.warmup();
    let plant = o.plant.clone().unwrap_or_else(|| {
        let dir = std::path::Path::new(&o.path).parent();
        let p = dir.map_or("lti_plant.fmu".into(), |d| d.join("lti_plant.fmu"));
        p.to_string_lossy().into_owned()
    });
    let table = input_table(
        o.workload,
        &inputs,
        &imp,
        &plant,
        t0,
        h,
        warmup + o.plan().total(),
    )?;

    let mut inst = instantiate(&imp, "fmu-bench")?;
    let (svr, sval) = settable_real_starts(&imp);
    if !svr.is_empty() {
        inst.set_real(&svr, &sval)?;
    }
    setup_and_enter(&mut inst, t0, None)?;
    if !in_vr.is_empty() {
        inst.set_real(&in_vr, table.row(0))?;
    }
    inst.exit_initialization_mode()?;

    let mut cy = Cycles {
        in_vr,
        table,
        out_vr,
        out_val,
        t: t0,
        h,
        row: 0,
    };
    exchange_cycles(&inst.raw, &mut cy, warmup)?;
    let (timings, allocs) =
        timed_counting_allocations(&o, || exchange_cycles(&inst.raw, &mut cy, o.steps))?;

    if o.quiet {
        let tail = format!("workload {}", o.workload.name());
        println!("{}", quiet_line(&id, "cycle_ns", &timings, &tail));
    } else {
        println!("FMU            {} ({id}, {})", o.path, md.model_name);
        println!(
            "exchange cycle set {} Real inputs ({} workload), fmi2DoStep(h = {h:e}), get {} Real outputs (t from {t0} to {:.3})",
            cy.in_vr.len(),
            o.workload.name(),
            cy.out_vr.len(),
            cy.t
        );
        print_timings(&o, warmup, &timings);
    }
    print_allocations(&o, allocs);

    if o.breakdown {
        // set + get alone (allowed in stepComplete), then fmi2DoStep alone.
        let mut setget = Vec::with_capacity(o.repeats);
        let mut step = Vec::with_capacity(o.repeats);
        for _ in 0..o.repeats {
            let start = Instant::now();
            for _ in 0..o.steps {
                if !cy.in_vr.is_empty() {
                    inst.set_real(&cy.in_vr, black_box(&in_val))?;
                }
                if !cy.out_vr.is_empty() {
                    inst.get_real(&cy.out_vr, &mut cy.out_val)?;
                }
                black_box(&cy.out_val);
            }
            setget.push(start.elapsed().as_nanos() as f64 / o.steps as f64);
            let start = Instant::now();
            for _ in 0..o.steps {
                inst.do_step(cy.t, h)?;
                cy.t += h;
                cy.row = cy.table.next(cy.row);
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
    Ok(())
}

/// The Model Exchange evaluation cycle (see the module documentation).
fn run_model_exchange(o: &Options) -> Result<(), Error> {
    let imp = import(&o.path, Interface::ModelExchange)?;
    let md = &imp.md;
    let id = md
        .model_exchange
        .as_ref()
        .map(|m| m.model_identifier.clone())
        .ok_or("the FMU has no <ModelExchange>")?;
    let nx = md.number_of_states();
    let nz = md.number_of_event_indicators;
    let h = o.h.or(md.default_experiment.step_size).unwrap_or(1e-3);
    let inputs = real_vars(&imp, Causality::Input);
    let in_vr: Vec<u32> = inputs.iter().map(|v| v.vr).collect();
    let in_val: Vec<f64> = inputs.iter().map(|v| v.start.unwrap_or(0.0)).collect();
    let warmup = o.warmup();

    let mut inst = CheckedInstance::instantiate(
        imp.clone(),
        "fmu-bench",
        "fmu-bench",
        Interface::ModelExchange,
    )?;
    setup_and_enter(&mut inst, 0.0, None)?;
    if !in_vr.is_empty() {
        inst.set_real(&in_vr, &in_val)?;
    }
    inst.exit_initialization_mode()?;
    inst.new_discrete_states()?;
    inst.enter_continuous_time_mode()?;
    let mut x = vec![0.0; nx];
    inst.get_continuous_states(&mut x)?;
    let mut dx = vec![0.0; nx];
    let mut z = vec![0.0; nz];

    // Time moves by 1e-7 h per cycle: a few 1e-4 s in all, inside the default dwell of the
    // first event, so that no event is due.
    let dt = h * 1e-7;
    let mut t = 0.0;
    macro_rules! cycle {
        () => {{
            inst.set_time(t)?;
            if !in_vr.is_empty() {
                inst.set_real(&in_vr, black_box(&in_val))?;
            }
            inst.set_continuous_states(black_box(&x))?;
            inst.get_derivatives(&mut dx)?;
            inst.get_event_indicators(&mut z)?;
            black_box((&dx, &z));
            t += dt;
        }};
    }
    for _ in 0..warmup {
        cycle!();
    }
    let (timings, allocs) = timed_counting_allocations(o, || {
        for _ in 0..o.steps {
            cycle!();
        }
        Ok(())
    })?;
    if o.quiet {
        println!("{}", quiet_line(&id, "me_cycle_ns", &timings, ""));
    } else {
        println!(
            "FMU            {} ({id}, {}), Model Exchange",
            o.path, md.model_name
        );
        println!(
            "eval cycle     fmi2SetTime, set {} Real inputs, set {nx} states, get {nx} derivatives, get {nz} event indicators",
            in_vr.len()
        );
        print_timings(o, warmup, &timings);
    }
    print_allocations(o, allocs);
    Ok(())
}

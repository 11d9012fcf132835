//! `alloc-count [--n N] [--T 30] [--h 1e-3]`
//!
//! Heap allocations per step of both models, linked directly (the very code of the
//! shared libraries below the C shims: `fmi_export::Instance<ControllerFmu>` and
//! `Instance<PlantFmu>`) and counted by a counting `#[global_allocator]` around `System`.
//! Drives the semantics section 4 closed loop (Section V-A defaults), with logging off and, in a
//! second run, with logEvents on (one formatted message per event is expected then).
//! The C shims add only pointer checks and `catch_unwind` (no allocation); the LD_PRELOAD
//! counter of `fmu-bench`/`closed-loop` checks the real .so files.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use etsmc_model::ControllerFmu;
use fmi_export::logger::{Severity, Sink};
use fmi_export::{Instance, Model, ModelDescription, Status};
use lti_plant_model::PlantFmu;

struct Counting;
static ALLOCS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: forwarded unchanged.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocs() -> u64 {
    ALLOCS.load(Ordering::Relaxed)
}

/// Discards messages (what a master with a silent logger does).
struct Quiet;
impl Sink for Quiet {
    fn emit(&self, _: Severity, _: &str, _: &str) {}
}

fn vr<S>(d: &ModelDescription<S>, name: &str) -> u32 {
    d.variables
        .iter()
        .position(|v| v.name == name)
        .unwrap_or_else(|| panic!("{}: no variable {name}", d.model_name)) as u32
}

fn ok(s: Status, what: &str) {
    assert!(matches!(s, Status::Ok | Status::Warning), "{what}: {s:?}");
}

#[derive(Default)]
struct Counts {
    ctrl_first: u64,
    ctrl_rest: u64,
    plant_first: u64,
    plant_rest: u64,
    out_deriv: u64,
    events: i32,
}

fn run(n: usize, t_end: f64, h: f64, log_events: bool) -> Counts {
    let cd: &'static ModelDescription<_> = Box::leak(Box::new(ControllerFmu::describe(n)));
    let pd: &'static ModelDescription<_> = Box::leak(Box::new(PlantFmu::describe(n)));
    let mut ctrl = Instance::<ControllerFmu>::new(cd, Box::new(Quiet), log_events);
    let mut plant = Instance::<PlantFmu>::new(pd, Box::new(Quiet), false);
    let mut names: Vec<String> = (1..=n).map(|i| format!("x[{i}]")).collect();
    names.push("y".into());
    let c_in: Vec<u32> = names.iter().map(|s| vr(cd, s)).collect();
    let p_out: Vec<u32> = names.iter().map(|s| vr(pd, s)).collect();
    let c_u = [vr(cd, "u")];
    let p_u = [vr(pd, "u")];
    let p_x1 = [vr(pd, "x[1]"), vr(pd, "y")];
    let mut buf = vec![0.0; n + 1];
    ok(plant.setup_experiment(0.0, None), "plant setup");
    ok(plant.enter_initialization_mode(), "plant enter");
    ok(plant.exit_initialization_mode(), "plant exit");
    ok(plant.get_real(&p_out, &mut buf), "plant get");
    ok(ctrl.setup_experiment(0.0, None), "ctrl setup");
    ok(ctrl.enter_initialization_mode(), "ctrl enter");
    ok(ctrl.set_real(&c_in, &buf), "ctrl set");
    ok(ctrl.exit_initialization_mode(), "ctrl exit");

    let steps = (t_end / h).round() as usize;
    let mut c = Counts::default();
    let mut t = 0.0;
    let mut u0 = [0.0];
    let mut u1 = [0.0];
    let mut der = [0.0; 2];
    for k in 0..steps {
        let a = allocs();
        ok(ctrl.set_real(&c_in, &buf), "ctrl set");
        ok(ctrl.get_real(&c_u, &mut u0), "ctrl get");
        ok(ctrl.do_step(t, h), "ctrl step");
        ok(ctrl.get_real(&c_u, &mut u1), "ctrl get");
        let b = allocs();
        ok(plant.set_real(&p_u, &u0), "plant set");
        ok(
            plant.set_real_input_derivatives(&p_u, &[1], &[(u1[0] - u0[0]) / h]),
            "plant der",
        );
        ok(plant.do_step(t, h), "plant step");
        ok(plant.get_real(&p_out, &mut buf), "plant get");
        let d = allocs();
        ok(
            plant.get_real_output_derivatives(&p_x1, &[1, 1], &mut der),
            "plant output derivatives",
        );
        let e = allocs();
        if k == 0 {
            c.ctrl_first = b - a;
            c.plant_first = d - b;
        } else {
            c.ctrl_rest += b - a;
            c.plant_rest += d - b;
        }
        c.out_deriv += e - d;
        t += h;
    }
    let mut ec = [0];
    ok(ctrl.get_integer(&[vr(cd, "eventCount")], &mut ec), "events");
    c.events = ec[0];
    c
}

fn main() {
    let mut n = 2usize;
    let mut t_end: f64 = 30.0;
    let mut h: f64 = 1e-3;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let v = args.next().expect("option needs a value");
        match a.as_str() {
            "--n" => n = v.parse().expect("--n"),
            "--T" => t_end = v.parse().expect("--T"),
            "--h" => h = v.parse().expect("--h"),
            other => panic!("unknown argument {other}"),
        }
    }
    let steps = (t_end / h).round() as usize;
    for log_events in [false, true] {
        let c = run(n, t_end, h, log_events);
        println!(
            "n = {n}, {steps} closed-loop steps at h = {h:e}, logEvents {}:",
            if log_events { "on " } else { "off" }
        );
        println!(
            "  etsmc      first step {:>3}, steps 2..: {:>6} = {:.4} per step ({} events)",
            c.ctrl_first,
            c.ctrl_rest,
            c.ctrl_rest as f64 / (steps - 1) as f64,
            c.events
        );
        println!(
            "  lti_plant  first step {:>3}, steps 2..: {:>6} = {:.4} per step",
            c.plant_first,
            c.plant_rest,
            c.plant_rest as f64 / (steps - 1) as f64
        );
        println!(
            "  (not part of the exchange cycle) lti_plant fmi2GetRealOutputDerivatives(x[1], y): {:.2} allocations per call",
            c.out_deriv as f64 / steps as f64
        );
    }
}

//! Criterion micro-benchmarks of the pure cores and of the export layer.
//!
//! - `controller_step/n`: `Controller::step` (V-A defaults, h = 1e-3) replaying the inputs
//!   x(t), y(t) of the Section V-A closed loop (cores, semantics section 4 coupling, 30 s), so triggers and
//!   the estimator see a realistic trajectory;
//! - `controller_step_zero/n`: the same with constant zero inputs (what `fmu-bench` feeds: the
//!   inputs' start values), to compare with the exchange cycle through the .so;
//! - `estimator_integrate`: `estimator::integrate` alone, replaying the ODEs of the same
//!   closed loop (n = 2; the estimator is scalar, its cost does not depend on n);
//! - `plant_step/n`: `Plant::step` (V-A defaults, cached h = 1e-3, ramp input);
//! - `instance_cycle/{etsmc,lti_plant}`: an exchange cycle (set inputs, do_step, get outputs)
//!   through `fmi_export::Instance` from Rust, i.e. the export layer without the C shims.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use etsmc::controller::estimator::{self, ErrorOde, MAX_SUBSTEPS};
use etsmc::controller::{Controller, Inputs, Parameters};
use etsmc::plant::{Plant, PlantParameters};
use etsmc_model::ControllerFmu;
use fmi_export::logger::{Severity, Sink};
use fmi_export::{Instance, Model, ModelDescription};
use lti_plant_model::PlantFmu;

const H: f64 = 1e-3;
const T_END: f64 = 30.0;
const DIMS: [usize; 4] = [2, 8, 32, 128];

/// Inputs of each step of the Section V-A closed loop, and the estimator's problems.
struct Trajectory {
    n: usize,
    xs: Vec<f64>,
    ys: Vec<f64>,
    /// (ode, e0, dt0) of every step, as the controller integrated them.
    odes: Vec<(ErrorOde, f64, f64)>,
}

fn record(n: usize) -> Trajectory {
    let p = Parameters::section_va(n);
    let mut plant = Plant::new(PlantParameters::section_va(n), 0.0).unwrap();
    let mut ctrl = Controller::new(p.clone(), 0.0, plant.x(), plant.y()).unwrap();
    let steps = (T_END / H).round() as usize;
    let (mut xs, mut ys, mut odes) = (Vec::new(), Vec::new(), Vec::new());
    let c = ctrl.constants().clone();
    let mut dt0 = f64::INFINITY;
    let mut t = 0.0;
    for _ in 0..steps {
        let x = plant.x().to_vec();
        let y = plant.y();
        let u0 = ctrl.outputs().u;
        let yhat0 = ctrl.outputs().yhat;
        xs.extend_from_slice(&x);
        ys.push(y);
        let inputs = Inputs {
            x: &x,
            y,
            x_dot: None,
            y_dot: None,
        };
        ctrl.step(t, H, &inputs).unwrap();
        let omega = ctrl.outputs().omega;
        let ca_x: f64 = c.ca.iter().zip(&x).map(|(a, b)| a * b).sum();
        let ode = ErrorOde {
            p: -ca_x - c.cb * u0,
            q: -omega,
            cb_rho: c.cb * p.rho,
            epsilon: p.epsilon,
            beta: p.beta,
        };
        let e0 = y - yhat0;
        let run =
            estimator::integrate(&ode, e0, H, p.estimator_tolerance, dt0, MAX_SUBSTEPS).unwrap();
        odes.push((ode, e0, dt0));
        dt0 = run.next_dt;
        let u1 = ctrl.outputs().u;
        plant.step(t, H, u0, (u1 - u0) / H, 0.0).unwrap();
        t += H;
    }
    Trajectory { n, xs, ys, odes }
}

fn controller_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("controller_step");
    for n in DIMS {
        let tr = record(n);
        let steps = tr.ys.len();
        let fresh =
            || Controller::new(Parameters::section_va(n), 0.0, &tr.xs[..tr.n], tr.ys[0]).unwrap();
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                let mut left = iters as usize;
                while left > 0 {
                    let chunk = left.min(steps);
                    let mut ctrl = fresh();
                    let start = Instant::now();
                    let mut t = 0.0;
                    for k in 0..chunk {
                        let inputs = Inputs {
                            x: &tr.xs[k * n..(k + 1) * n],
                            y: tr.ys[k],
                            x_dot: None,
                            y_dot: None,
                        };
                        black_box(ctrl.step(t, H, black_box(&inputs)).unwrap());
                        t += H;
                    }
                    total += start.elapsed();
                    left -= chunk;
                }
                total
            })
        });
    }
    g.finish();

    let mut g = c.benchmark_group("controller_step_zero");
    for n in DIMS {
        let x = vec![0.0; n];
        let mut ctrl = Controller::new(Parameters::section_va(n), 0.0, &x, 0.0).unwrap();
        let mut t = 0.0;
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                let inputs = Inputs {
                    x: &x,
                    y: 0.0,
                    x_dot: None,
                    y_dot: None,
                };
                black_box(ctrl.step(t, H, black_box(&inputs)).unwrap());
                t += H;
            })
        });
    }
    g.finish();
}

fn estimator_alone(c: &mut Criterion) {
    let tr = record(2);
    let tol = Parameters::section_va(2).estimator_tolerance;
    let mut g = c.benchmark_group("estimator_integrate");
    g.bench_function("va_trajectory", |b| {
        let mut k = 0usize;
        b.iter(|| {
            let (ode, e0, dt0) = &tr.odes[k];
            k = (k + 1) % tr.odes.len();
            black_box(
                estimator::integrate(black_box(ode), *e0, H, tol, *dt0, MAX_SUBSTEPS).unwrap(),
            )
        })
    });
    // The quiet case of `controller_step_zero`: e = 0, no forcing.
    let zero = ErrorOde {
        p: 0.0,
        q: 0.0,
        cb_rho: tr.odes[0].0.cb_rho,
        epsilon: tr.odes[0].0.epsilon,
        beta: tr.odes[0].0.beta,
    };
    g.bench_function("zero_forcing", |b| {
        b.iter(|| {
            black_box(
                estimator::integrate(black_box(&zero), 0.0, H, tol, f64::INFINITY, MAX_SUBSTEPS)
                    .unwrap(),
            )
        })
    });
    g.finish();
    // Sub-step statistics of the replayed trajectory, for the report.
    let (mut acc, mut rej) = (0u64, 0u64);
    for (ode, e0, dt0) in &tr.odes {
        let r = estimator::integrate(ode, *e0, H, tol, *dt0, MAX_SUBSTEPS).unwrap();
        acc += u64::from(r.accepted);
        rej += u64::from(r.rejected);
    }
    eprintln!(
        "estimator on the V-A trajectory: {:.2} accepted + {:.3} rejected sub-steps per communication step",
        acc as f64 / tr.odes.len() as f64,
        rej as f64 / tr.odes.len() as f64
    );
}

fn plant_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("plant_step");
    for n in DIMS {
        let mut plant = Plant::new(PlantParameters::section_va(n), 0.0).unwrap();
        let mut t = 0.0;
        plant.step(t, H, 0.1, 0.2, 0.0).unwrap();
        t += H;
        g.bench_function(BenchmarkId::from_parameter(n), |b| {
            b.iter(|| {
                plant
                    .step(t, H, black_box(0.1), black_box(0.2), 0.0)
                    .unwrap();
                black_box(plant.x());
                t += H;
            })
        });
    }
    g.finish();
}

struct Quiet;
impl Sink for Quiet {
    fn emit(&self, _: Severity, _: &str, _: &str) {}
}

/// Real variables of a causality (value reference = index), as fmu-bench selects them.
fn reals<S>(d: &ModelDescription<S>, causality: fmi_export::Causality) -> Vec<u32> {
    d.variables
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == causality && v.ty == fmi_export::VarType::Real)
        .map(|(i, _)| i as u32)
        .collect()
}

/// The exchange cycle of one model through the safe Rust `Instance` (no C layer): set every
/// Real input, step, get every Real output.
fn bench_instance_cycle<M: Model>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
) {
    use fmi_export::Causality;
    let d: &'static ModelDescription<_> = Box::leak(Box::new(M::describe(2)));
    let mut i = Instance::<M>::new(d, Box::new(Quiet), false);
    let ins = reals(d, Causality::Input);
    let outs = reals(d, Causality::Output);
    let vin = vec![0.0; ins.len()];
    let mut vout = vec![0.0; outs.len()];
    i.setup_experiment(0.0, None);
    i.enter_initialization_mode();
    i.exit_initialization_mode();
    let mut t = 0.0;
    g.bench_function(name, |b| {
        b.iter(|| {
            i.set_real(&ins, black_box(&vin));
            i.do_step(t, H);
            i.get_real(&outs, &mut vout);
            black_box(&vout);
            t += H;
        })
    });
}

fn instance_cycle(c: &mut Criterion) {
    let mut g = c.benchmark_group("instance_cycle");
    bench_instance_cycle::<ControllerFmu>(&mut g, "etsmc_n2");
    bench_instance_cycle::<PlantFmu>(&mut g, "lti_plant_n2");
    g.finish();
}

fn config() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .sample_size(30)
        .without_plots()
}

criterion_group! {
    name = benches;
    config = config();
    targets = controller_step, estimator_alone, plant_step, instance_cycle
}
criterion_main!(benches);

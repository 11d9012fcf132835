//! Shared by the controller tests: an exactly integrated LTI plant, the reference master of
//! semantics section 4 (Gauss-Seidel, controller first, u passed to the plant as a ramp) and
//! deterministic pseudo-random numbers.
#![allow(dead_code)]

use etsmc::controller::{Controller, Inputs, Parameters};
use nalgebra::{DMatrix, DVector};

/// x' = A x + B (u + amp sin(w t)), integrated exactly for a control ramp over each step by
/// the matrix exponential of the augmented system [x, u, du/dt, sin(w t), cos(w t)].
pub struct ExactPlant {
    pub n: usize,
    pub c: DVector<f64>,
    pub x: DVector<f64>,
    pub w: f64,
    phi: DMatrix<f64>,
    z: DVector<f64>,
    z1: DVector<f64>,
}

impl ExactPlant {
    pub fn new(p: &Parameters, x0: &[f64], amp: f64, w: f64, h: f64) -> Self {
        let n = p.n();
        let m = n + 4;
        let mut aug = DMatrix::zeros(m, m);
        aug.view_mut((0, 0), (n, n)).copy_from(&p.model.a);
        for i in 0..n {
            aug[(i, n)] = p.model.b[i];
            aug[(i, n + 2)] = p.model.b[i] * amp;
        }
        aug[(n, n + 1)] = 1.0;
        aug[(n + 2, n + 3)] = w;
        aug[(n + 3, n + 2)] = -w;
        let phi = (aug * h).exp();
        Self {
            n,
            c: p.model.c.clone(),
            x: DVector::from_column_slice(x0),
            w,
            phi,
            z: DVector::zeros(m),
            z1: DVector::zeros(m),
        }
    }

    pub fn y(&self) -> f64 {
        self.c.dot(&self.x)
    }

    /// One step [t, t+h] with u(t + s) = u0 + s du.
    pub fn step(&mut self, t: f64, u0: f64, du: f64) {
        let n = self.n;
        self.z.rows_mut(0, n).copy_from(&self.x);
        self.z[n] = u0;
        self.z[n + 1] = du;
        self.z[n + 2] = (self.w * t).sin();
        self.z[n + 3] = (self.w * t).cos();
        self.phi.mul_to(&self.z, &mut self.z1);
        self.x.copy_from(&self.z1.rows(0, n));
    }
}

/// What a closed-loop run shows.
#[derive(Clone, Debug, Default)]
pub struct Run {
    pub events: i32,
    /// max |y| over the last 10% of the run.
    pub tail_max_abs_y: f64,
    pub final_abs_y: f64,
    /// min and mean inter-event time.
    pub min_iet: f64,
    pub mean_iet: f64,
    /// Inter-event times shorter than the Zeno bound (16) computed at their opening event.
    pub zeno_violations: usize,
    /// min over events of T_k / Tzeno_k.
    pub min_iet_over_zeno: f64,
    /// max |shat| and |e| over the second half.
    pub tail_max_abs_shat: f64,
    pub tail_max_abs_e: f64,
}

/// Runs the reference master of semantics section 4 for t_end / h steps of size h.
pub fn closed_loop(p: &Parameters, x0: &[f64], amp: f64, w: f64, h: f64, t_end: f64) -> Run {
    let steps = (t_end / h).round() as usize;
    let mut plant = ExactPlant::new(p, x0, amp, w, h);
    let mut ctrl = Controller::new(p.clone(), 0.0, x0, plant.y()).expect("valid parameters");
    let mut run = Run {
        min_iet: f64::INFINITY,
        min_iet_over_zeno: f64::INFINITY,
        ..Run::default()
    };
    let mut xs = vec![0.0; p.n()];
    let mut last_event = 0.0;
    let mut last_zeno = ctrl.outputs().zeno_bound;
    let mut iet_sum = 0.0;
    let mut iet_count = 0usize;
    for k in 0..steps {
        let t = k as f64 * h;
        xs.copy_from_slice(plant.x.as_slice());
        let y = plant.y();
        let u0 = ctrl.outputs().u;
        let fired = ctrl
            .step(
                t,
                h,
                &Inputs {
                    x: &xs,
                    y,
                    x_dot: None,
                    y_dot: None,
                },
            )
            .expect("controller step");
        if fired && k > 0 {
            let iet = t - last_event;
            run.min_iet = run.min_iet.min(iet);
            iet_sum += iet;
            iet_count += 1;
            if iet < last_zeno {
                run.zeno_violations += 1;
            }
            run.min_iet_over_zeno = run.min_iet_over_zeno.min(iet / last_zeno);
            last_event = t;
            last_zeno = ctrl.outputs().zeno_bound;
        }
        let u1 = ctrl.outputs().u;
        plant.step(t, u0, (u1 - u0) / h);
        let o = ctrl.outputs();
        if k >= steps / 2 {
            run.tail_max_abs_shat = run.tail_max_abs_shat.max(o.shat.abs());
            run.tail_max_abs_e = run.tail_max_abs_e.max(o.e.abs());
        }
        if k >= steps - steps / 10 {
            run.tail_max_abs_y = run.tail_max_abs_y.max(plant.y().abs());
        }
    }
    run.events = ctrl.outputs().event_count;
    run.final_abs_y = plant.y().abs();
    run.mean_iet = if iet_count > 0 {
        iet_sum / iet_count as f64
    } else {
        f64::NAN
    };
    run
}

/// Deterministic pseudo-random numbers in [0, 1).
pub fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    (*state >> 11) as f64 / (1u64 << 53) as f64
}

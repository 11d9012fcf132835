//! Standard runs: initialization, synthetic inputs, the reference master of semantics section 4.

use crate::{Inst, Which, fmi2::fmi2Status};
use fmu_host::fmi2::model_description::{Causality, VarType};
use fmu_host::status::OK;

/// Section V-A initial plant state.
pub const X0: [f64; 2] = [1.0, 0.0];
pub const C: [f64; 2] = [0.8, 1.5];

/// Names of the state inputs/outputs x[1..n] of the FMU.
pub fn x_names(inst: &Inst) -> Vec<String> {
    (1..)
        .map(|i| format!("x[{i}]"))
        .take_while(|n| inst.lib.md.variables.iter().any(|v| &v.name == n))
        .collect()
}

/// Sets up, enters and leaves initialization with default parameters. For the
/// controller, x(t0) = X0 and y(t0) = C X0 (`trigger` overrides the mode).
pub fn init(inst: &Inst, stop: Option<f64>, trigger: Option<i32>) -> fmi2Status {
    let s = inst.setup_experiment(0.0, stop, None);
    if s != OK {
        return s;
    }
    let s = inst.enter_initialization_mode();
    if s != OK {
        return s;
    }
    if inst.which() == Which::Etsmc {
        if let Some(m) = trigger {
            let s = inst.set_integer(&[inst.vr("trigger")], &[m]);
            if s != OK {
                return s;
            }
        }
        let s = set_ctrl_inputs(inst, 0.0);
        if s != OK {
            return s;
        }
    }
    inst.exit_initialization_mode()
}

pub fn init_ok(inst: &Inst, stop: Option<f64>, trigger: Option<i32>) {
    let s = init(inst, stop, trigger);
    assert_eq!(s, OK, "initialization failed: {}", inst.take_text());
}

/// Synthetic controller inputs at t: a decaying oscillation of the plant's shape.
pub fn ctrl_inputs(t: f64) -> ([f64; 2], f64) {
    let a = (-0.3 * t).exp();
    let x = [
        a * (3.0 * t).cos(),
        -a * 2.0 * (3.0 * t).sin() + 0.05 * (17.0 * t).sin(),
    ];
    (x, C[0] * x[0] + C[1] * x[1])
}

pub fn set_ctrl_inputs(inst: &Inst, t: f64) -> fmi2Status {
    let (x, y) = ctrl_inputs(t);
    let vrs = [inst.vr("x[1]"), inst.vr("x[2]"), inst.vr("y")];
    inst.set_real(&vrs, &[x[0], x[1], y])
}

/// Sets the FMU's inputs at t (synthetic signals) and steps to t + h.
pub fn drive(inst: &Inst, t: f64, h: f64) -> fmi2Status {
    let s = match inst.which() {
        Which::Etsmc => set_ctrl_inputs(inst, t),
        Which::Plant => inst.set_real(
            &[inst.vr("u"), inst.vr("dIn")],
            &[10.0 * (2.0 * t).sin(), 0.1 * (0.5 * t).cos()],
        ),
    };
    if s != OK {
        return s;
    }
    inst.do_step(t, h)
}

/// Every output, as f64 (Integer and Boolean converted), in table order.
pub fn outputs(inst: &Inst) -> Vec<f64> {
    let md = &inst.lib.md;
    let mut out = Vec::new();
    let real: Vec<u32> = md
        .filter(|v| v.causality == Causality::Output && v.is_real())
        .iter()
        .map(|v| v.vr)
        .collect();
    let int: Vec<u32> = md
        .filter(|v| v.causality == Causality::Output && v.is_integer_access())
        .iter()
        .map(|v| v.vr)
        .collect();
    let boo: Vec<u32> = md
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Boolean)
        .iter()
        .map(|v| v.vr)
        .collect();
    let (s, r) = inst.read_real(&real);
    assert_eq!(s, OK, "fmi2GetReal outputs: {}", inst.last_message());
    out.extend(r);
    let (s, i) = inst.read_integer(&int);
    assert_eq!(s, OK, "fmi2GetInteger outputs: {}", inst.last_message());
    out.extend(i.iter().map(|&v| v as f64));
    let (s, b) = inst.read_boolean(&boo);
    assert_eq!(s, OK, "fmi2GetBoolean outputs: {}", inst.last_message());
    out.extend(b.iter().map(|&v| v as f64));
    out
}

/// Drives `steps` steps of size h from t = k0 h (t = k h exactly, so that split runs use
/// the same communication points), recording the outputs' bits after each.
pub fn record(inst: &Inst, k0: usize, h: f64, steps: usize) -> Vec<Vec<u64>> {
    let mut rec = Vec::with_capacity(steps);
    for k in k0..k0 + steps {
        let t = k as f64 * h;
        let s = drive(inst, t, h);
        assert_eq!(s, OK, "step at t = {t}: {}", inst.take_text());
        rec.push(crate::bits(&outputs(inst)));
    }
    rec
}

/// The reference master of semantics section 4 (Gauss-Seidel, controller first, u's ramp passed
/// to the plant), over two instances.
pub struct Coupled {
    pub ctrl: Inst,
    pub plant: Inst,
    pub t: f64,
    pub derivative: bool,
    vr_cx: [u32; 3],
    vr_cu: u32,
    vr_px: [u32; 3],
    vr_pu: u32,
}

impl Coupled {
    pub fn new(name: &str, trigger: Option<i32>, derivative: bool) -> Coupled {
        let ctrl = Inst::new(Which::Etsmc, &format!("{name}-ctrl"));
        let plant = Inst::new(Which::Plant, &format!("{name}-plant"));
        init_ok(&plant, None, None);
        let vr_px = [plant.vr("x[1]"), plant.vr("x[2]"), plant.vr("y")];
        let vr_pu = plant.vr("u");
        // Controller x(t0), y(t0) from the plant's outputs.
        assert_eq!(ctrl.setup_experiment(0.0, None, None), OK);
        assert_eq!(ctrl.enter_initialization_mode(), OK);
        if let Some(m) = trigger {
            assert_eq!(ctrl.set_integer(&[ctrl.vr("trigger")], &[m]), OK);
        }
        let vr_cx = [ctrl.vr("x[1]"), ctrl.vr("x[2]"), ctrl.vr("y")];
        let (s, xy) = plant.read_real(&vr_px);
        assert_eq!(s, OK);
        assert_eq!(ctrl.set_real(&vr_cx, &xy), OK);
        assert_eq!(ctrl.exit_initialization_mode(), OK, "{}", ctrl.take_text());
        let vr_cu = ctrl.vr("u");
        Coupled {
            ctrl,
            plant,
            t: 0.0,
            derivative,
            vr_cx,
            vr_cu,
            vr_px,
            vr_pu,
        }
    }

    /// One step t -> t+h; returns [u, x1, x2, y] after it.
    pub fn step(&mut self, h: f64) -> Result<[f64; 4], String> {
        let (c, p) = (&self.ctrl, &self.plant);
        let (s, xy) = p.read_real(&self.vr_px);
        if s != OK {
            return Err(p.take_text());
        }
        if c.set_real(&self.vr_cx, &xy) != OK {
            return Err(c.take_text());
        }
        let (_, u0) = c.read_real(&[self.vr_cu]);
        if c.do_step(self.t, h) != OK {
            return Err(c.take_text());
        }
        let (_, u1) = c.read_real(&[self.vr_cu]);
        if p.set_real(&[self.vr_pu], &u0) != OK {
            return Err(p.take_text());
        }
        if self.derivative && p.set_input_rates(&[self.vr_pu], &[(u1[0] - u0[0]) / h]) != OK {
            return Err(p.take_text());
        }
        if p.do_step(self.t, h) != OK {
            return Err(p.take_text());
        }
        self.t += h;
        let (_, xy) = p.read_real(&self.vr_px);
        Ok([u1[0], xy[0], xy[1], xy[2]])
    }
}

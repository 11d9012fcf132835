//! A run's configuration checked against the two FMUs' modelDescriptions and resolved to
//! value references: every name exists, every connection joins an output to an input of the
//! same type, start values and changes go to variables that accept them. Anything else is
//! refused here, with a message, before an instance is touched.

use fmu_host::fmi2::model_description::{Causality, Variability};
use serde_json::Value;

use crate::config::{Coupling, Experiment};
use crate::fmu::{Fmu, Var, VarType};

/// Which FMU of the pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    Controller,
    Plant,
}

impl Role {
    /// `ctrl` for the controller, `plant` for the plant.
    pub(crate) fn pick<T>(self, ctrl: T, plant: T) -> T {
        match self {
            Role::Controller => ctrl,
            Role::Plant => plant,
        }
    }
}

/// A value for one variable, already of its type.
#[derive(Clone, Debug)]
pub enum Setting {
    Real(u32, f64),
    Integer(u32, i32),
    Boolean(u32, bool),
    String(u32, String),
}

/// Value references of connections of one direction, split by type (`src[k]` -> `dst[k]`).
#[derive(Default, Debug)]
pub struct Links {
    pub real_src: Vec<u32>,
    pub real_dst: Vec<u32>,
    pub int_src: Vec<u32>,
    pub int_dst: Vec<u32>,
    pub bool_src: Vec<u32>,
    pub bool_dst: Vec<u32>,
}

/// Variables of one FMU to record, by type, with their column in the recording.
#[derive(Default, Debug)]
pub struct Probe {
    pub real: Vec<u32>,
    pub real_col: Vec<usize>,
    /// Reals taken from the connection values read from the same FMU at the same instant
    /// (Co-Simulation): (position in those values, column).
    pub linked: Vec<(usize, usize)>,
    pub int: Vec<u32>,
    pub int_col: Vec<usize>,
    pub bool: Vec<u32>,
    pub bool_col: Vec<usize>,
}

impl Probe {
    /// Takes the Reals for which `shared(k)` holds (k their position in `real`) from the
    /// connection values read through `links` instead of a read of their own: the
    /// connections' sources where they are one, else, with `ride_along`, reals appended to
    /// those reads. Returns the reals to append.
    fn link(
        &mut self,
        links: &Links,
        ride_along: bool,
        shared: impl Fn(usize) -> bool,
    ) -> Vec<u32> {
        let mut rides = Vec::new();
        let (mut real, mut real_col) = (Vec::new(), Vec::new());
        for (k, (&vr, &col)) in self.real.iter().zip(&self.real_col).enumerate() {
            match links.real_src.iter().position(|&src| src == vr) {
                Some(at) if shared(k) => self.linked.push((at, col)),
                None if ride_along && shared(k) => {
                    self.linked.push((links.real_src.len() + rides.len(), col));
                    rides.push(vr);
                }
                _ => {
                    real.push(vr);
                    real_col.push(col);
                }
            }
        }
        (self.real, self.real_col) = (real, real_col);
        rides
    }
}

/// A change of a value during the run.
#[derive(Debug)]
pub struct Change {
    pub t: f64,
    pub role: Role,
    pub setting: Setting,
}

/// What a run of either interface wires up: the connections each way, each FMU's start
/// values and its recorded signals.
#[derive(Debug)]
pub struct Wiring {
    pub to_ctrl: Links,
    pub to_plant: Links,
    pub ctrl_start: Vec<Setting>,
    pub plant_start: Vec<Setting>,
    pub ctrl_probe: Probe,
    pub plant_probe: Probe,
}

impl Wiring {
    /// Resolves the connections, the start values and the recorded signals `columns`.
    pub fn new(
        ctrl: &Fmu,
        plant: &Fmu,
        connections: &[(String, String)],
        start: &[(String, Value)],
        columns: &[String],
    ) -> Result<Self, String> {
        let (to_ctrl, to_plant) = links(ctrl, plant, connections)?;
        let (ctrl_start, plant_start) = starts(ctrl, plant, start)?;
        let (ctrl_probe, plant_probe) = probes(ctrl, plant, columns)?;
        Ok(Self {
            to_ctrl,
            to_plant,
            ctrl_start,
            plant_start,
            ctrl_probe,
            plant_probe,
        })
    }
}

/// A checked run.
#[derive(Debug)]
pub struct Plan {
    pub wiring: Wiring,
    pub changes: Vec<Change>,
    /// The recorded signals (returned), then the signals only summarized (not kept).
    pub columns: Vec<String>,
    /// How many of `columns` are recorded.
    pub recorded: usize,
    /// The column each of `exp.summaries` folds.
    pub summary_columns: Vec<usize>,
    /// The controller's recorded Reals that are not its outputs to the plant: read in the
    /// same call as those, after them (the controller's probe is sampled right then).
    pub ctrl_rides: Vec<u32>,
}

fn role_of(name: &str) -> Result<(Role, &str), String> {
    match name.split_once('.') {
        Some(("controller", v)) => Ok((Role::Controller, v)),
        Some(("plant", v)) => Ok((Role::Plant, v)),
        _ => Err(format!(
            "{name:?}: write controller.NAME or plant.NAME (NAME as in the FMU's modelDescription)"
        )),
    }
}

fn type_name(t: VarType) -> &'static str {
    match t {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
    }
}

fn setting(full: &str, var: &Var, value: &Value) -> Result<Setting, String> {
    let bad = || format!("{full} is {}: cannot take {value}", type_name(var.ty));
    Ok(match var.ty {
        // JSON has no NaN or infinity: they come as the strings "nan", "inf", "-inf", so that
        // the FMU, not the master, decides whether it takes them
        VarType::Real => match value {
            Value::String(s) => match s.parse::<f64>() {
                Ok(v) if !v.is_finite() => Setting::Real(var.vr, v),
                _ => return Err(bad()),
            },
            _ => Setting::Real(var.vr, value.as_f64().ok_or_else(bad)?),
        },
        VarType::Integer => {
            let f = value.as_f64().ok_or_else(bad)?;
            if f.fract() != 0.0 || f < i32::MIN as f64 || f > i32::MAX as f64 {
                return Err(bad());
            }
            Setting::Integer(var.vr, f as i32)
        }
        VarType::Boolean => match value {
            Value::Bool(b) => Setting::Boolean(var.vr, *b),
            Value::Number(n) if n.as_f64() == Some(0.0) || n.as_f64() == Some(1.0) => {
                Setting::Boolean(var.vr, n.as_f64() == Some(1.0))
            }
            _ => return Err(bad()),
        },
        VarType::String => Setting::String(var.vr, value.as_str().ok_or_else(bad)?.to_owned()),
    })
}

/// The variable `full` (`controller.NAME` or `plant.NAME`) and its FMU's role.
fn lookup<'a>(ctrl: &'a Fmu, plant: &'a Fmu, full: &str) -> Result<(Role, &'a Var), String> {
    let (role, name) = role_of(full)?;
    let fmu = role.pick(ctrl, plant);
    Ok((role, fmu.var(name)?))
}

/// The connections resolved to value references: (plant -> controller, controller -> plant).
/// Each joins an output to an input of the other FMU, of the same type, every input at most once.
fn links(
    ctrl: &Fmu,
    plant: &Fmu,
    connections: &[(String, String)],
) -> Result<(Links, Links), String> {
    let mut to_ctrl = Links::default();
    let mut to_plant = Links::default();
    for (from, to) in connections {
        let (rf, vf) = lookup(ctrl, plant, from)?;
        let (rt, vt) = lookup(ctrl, plant, to)?;
        if rf == rt {
            return Err(format!(
                "connection {from} -> {to}: both ends are in the same FMU"
            ));
        }
        if vf.causality != Causality::Output {
            return Err(format!(
                "connection {from} -> {to}: {from} is not an output (causality {:?})",
                vf.causality
            ));
        }
        if vt.causality != Causality::Input {
            return Err(format!(
                "connection {from} -> {to}: {to} is not an input (causality {:?})",
                vt.causality
            ));
        }
        if vf.ty != vt.ty {
            return Err(format!(
                "connection {from} -> {to}: types differ ({} -> {})",
                type_name(vf.ty),
                type_name(vt.ty)
            ));
        }
        let links = rt.pick(&mut to_ctrl, &mut to_plant);
        let (src, dst) = match vf.ty {
            VarType::Real => (&mut links.real_src, &mut links.real_dst),
            VarType::Integer => (&mut links.int_src, &mut links.int_dst),
            VarType::Boolean => (&mut links.bool_src, &mut links.bool_dst),
            VarType::String => {
                return Err(format!(
                    "connection {from} -> {to}: String connections are not supported"
                ));
            }
        };
        if dst.contains(&vt.vr) {
            return Err(format!(
                "connection {from} -> {to}: {to} is already connected"
            ));
        }
        src.push(vf.vr);
        dst.push(vt.vr);
    }
    Ok((to_ctrl, to_plant))
}

/// Start values resolved to settings of their type: (controller's, plant's), in order. Only
/// parameters and inputs that are not constants take one.
fn starts(
    ctrl: &Fmu,
    plant: &Fmu,
    start: &[(String, Value)],
) -> Result<(Vec<Setting>, Vec<Setting>), String> {
    let mut ctrl_start = Vec::new();
    let mut plant_start = Vec::new();
    for (full, value) in start {
        let (role, var) = lookup(ctrl, plant, full)?;
        if !matches!(var.causality, Causality::Parameter | Causality::Input)
            || var.variability == Variability::Constant
        {
            return Err(format!(
                "{full} takes no start value: only parameters and inputs do (it is {}, {})",
                var.causality.as_str(),
                var.variability.as_str()
            ));
        }
        let s = setting(full, var, value)?;
        role.pick(&mut ctrl_start, &mut plant_start).push(s);
    }
    Ok((ctrl_start, plant_start))
}

/// The probes of the recorded signals: (controller's, plant's); column k is `record[k]`.
fn probes(ctrl: &Fmu, plant: &Fmu, record: &[String]) -> Result<(Probe, Probe), String> {
    let mut ctrl_probe = Probe::default();
    let mut plant_probe = Probe::default();
    for (col, full) in record.iter().enumerate() {
        let (role, var) = lookup(ctrl, plant, full)?;
        let probe = role.pick(&mut ctrl_probe, &mut plant_probe);
        let (vrs, cols) = match var.ty {
            VarType::Real => (&mut probe.real, &mut probe.real_col),
            VarType::Integer => (&mut probe.int, &mut probe.int_col),
            VarType::Boolean => (&mut probe.bool, &mut probe.bool_col),
            VarType::String => {
                return Err(format!("{full}: String variables are not recorded"));
            }
        };
        vrs.push(var.vr);
        cols.push(col);
    }
    Ok((ctrl_probe, plant_probe))
}

impl Plan {
    /// Checks `exp` against the controller and plant FMUs.
    pub fn new(ctrl: &Fmu, plant: &Fmu, exp: &Experiment) -> Result<Self, String> {
        if !(exp.h.is_finite() && exp.h > 0.0) {
            return Err(format!(
                "the communication step h must be finite and > 0, not {}",
                exp.h
            ));
        }
        if !exp.t0.is_finite() {
            return Err(format!("the start time must be finite, not {}", exp.t0));
        }
        if exp.steps == 0 {
            return Err("the run needs at least one communication step".into());
        }
        let mut columns = exp.record.clone();
        let mut summary_columns = Vec::new();
        for s in &exp.summaries {
            let col = match columns.iter().position(|c| *c == s.signal) {
                Some(col) => col,
                None => {
                    columns.push(s.signal.clone());
                    columns.len() - 1
                }
            };
            summary_columns.push(col);
        }
        let mut wiring = Wiring::new(ctrl, plant, &exp.connections, &exp.start, &columns)?;
        if exp.coupling == Coupling::Derivative
            && !wiring.to_plant.real_src.is_empty()
            && !plant.can_interpolate_inputs
        {
            return Err(format!(
                "coupling 'derivative' hands the plant input derivatives, but {} does not \
                 declare canInterpolateInputs: use coupling 'hold'",
                plant.model_name
            ));
        }
        if exp.ctrl_derivatives {
            if plant.max_output_derivative_order < 1 {
                return Err(format!(
                    "ctrl_derivatives needs the plant's output derivatives, but {} declares \
                     maxOutputDerivativeOrder = 0",
                    plant.model_name
                ));
            }
            if !ctrl.can_interpolate_inputs {
                return Err(format!(
                    "ctrl_derivatives hands the controller input derivatives, but {} does not \
                     declare canInterpolateInputs",
                    ctrl.model_name
                ));
            }
        }
        let mut changes = Vec::new();
        for (t, full, value) in &exp.changes {
            let (role, var) = lookup(ctrl, plant, full)?;
            let tunable =
                var.causality == Causality::Parameter && var.variability == Variability::Tunable;
            if !(var.causality == Causality::Input || tunable) {
                return Err(format!(
                    "{full} cannot change during a run: only inputs and tunable parameters can \
                     (it is {}, {})",
                    var.causality.as_str(),
                    var.variability.as_str()
                ));
            }
            if !t.is_finite() {
                return Err(format!("change of {full}: time {t} is not finite"));
            }
            changes.push(Change {
                t: *t,
                role,
                setting: setting(full, var, value)?,
            });
        }
        changes.sort_by(|a, b| a.t.total_cmp(&b.t));
        // The controller is sampled right after its outputs to the plant are read: its Reals
        // come with them. The plant is sampled after its inputs are set, at the instant its
        // outputs to the controller were read: an output that no input feeds through is the
        // value read then, unless a change to the plant came in between.
        let ctrl_rides = wiring.ctrl_probe.link(&wiring.to_plant, true, |_| true);
        let plant_changes = changes.iter().any(|ch| ch.role == Role::Plant);
        let fed: Vec<bool> = (wiring.plant_probe.real_col.iter())
            .map(|&col| lookup(ctrl, plant, &columns[col]).is_ok_and(|(_, v)| v.feeds_through))
            .collect();
        wiring
            .plant_probe
            .link(&wiring.to_ctrl, false, |k| !plant_changes && !fed[k]);
        Ok(Self {
            wiring,
            changes,
            recorded: exp.record.len(),
            columns,
            summary_columns,
            ctrl_rides,
        })
    }
}

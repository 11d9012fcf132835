//! The closed loop in Model Exchange: a controller and a plant FMU integrated together as one
//! ODE by CVODE with root finding on their event indicators, with instances kept across runs
//! (fmi2Reset), in the semantics of the fmpy reference `etsmc_tools.me_master`:
//!
//! * the state vector is [plant states, controller states], the root functions [controller
//!   indicators, plant indicators];
//! * every evaluation sets the time (when it changed) and the states of both FMUs, then
//!   exchanges the connections, controller to plant first, then plant to controller (one
//!   pass: a loop in which both directions feed through directly is not solved), and reads
//!   the derivatives or the event indicators; at the point the FMUs hold from the last
//!   exchange it only reads;
//! * initialization: both FMUs set up (start time, stop time, rtol) and given their start
//!   values; the plant leaves initialization mode first, the connections are exchanged, then
//!   the controller leaves it; then the event iteration at t0;
//! * CVODE takes one accepted step at a time, its stop time at the earlier of the FMUs' next
//!   time events and the end; after every accepted step both FMUs get
//!   fmi2CompletedIntegratorStep;
//! * at a time event, a state event (an indicator changed sign; CVODE locates the instant to
//!   its tolerance) or a step event both FMUs enter event mode and fmi2NewDiscreteStates is
//!   called on both until neither needs more (at most 100 rounds), then continuous-time mode,
//!   the states are read back and CVODE restarts there;
//! * the end time is not an event instant;
//! * rows: one per output-grid point passed (states from CVODE's dense output there, the
//!   recorded signals read from the FMUs after the exchange), and one after every event
//!   iteration (its kind in [`RowKind`] bits).
//!
//! An FMU that asks to terminate ends the run there (`terminated`); any call that fails ends
//! it with `error` set and the rows recorded so far kept.

use std::path::Path;

use crate::cvode::{Cvode, OdeSystem, Settings, StepEnd};
use crate::exchange::{Values, apply};
use fmu_host::fmi2::checked::{CheckedInstance as Instance, is_fatal};
use fmu_host::fmi2::me_calls::EventInfo;
use fmu_host::library::Interface;

use crate::me_config::MeExperiment;
use crate::me_plan::MePlan;
use crate::model::{Model, Stats};
use crate::plan::{Links, Role};
use crate::recording::Recording;

/// Bits of a row's kind: 0 is an output-grid row.
pub struct RowKind;

impl RowKind {
    /// The event iteration at the start time.
    pub const INITIAL: u8 = 1;
    pub const TIME_EVENT: u8 = 2;
    pub const STATE_EVENT: u8 = 4;
    pub const STEP_EVENT: u8 = 8;
}

/// Counters of one run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MeStats {
    /// Accepted CVODE steps.
    pub steps: u64,
    /// Right-hand-side evaluations (CVODE's count).
    pub rhs: u64,
    /// Steps that ended at a root CVODE located.
    pub roots: u64,
    pub time_events: u64,
    /// Root returns that were not also a time event.
    pub state_events: u64,
    pub step_events: u64,
    /// The most fmi2NewDiscreteStates rounds one event iteration took.
    pub max_iterations: u64,
}

/// The outcome of one Model Exchange run.
#[derive(Debug, Default)]
pub struct MeRunOutput {
    /// None when every call succeeded, else the first failure.
    pub error: Option<String>,
    /// An FMU asked to terminate (at the last row's time).
    pub terminated: bool,
    /// The rows' times, in order (an event row follows the grid rows up to its instant).
    pub time: Vec<f64>,
    /// The rows' kinds ([`RowKind`] bits; 0: a grid row).
    pub kind: Vec<u8>,
    /// The recorded signals, in the order asked for, one value per row.
    pub signals: Vec<(String, Vec<f64>)>,
    pub stats: MeStats,
}

/// A controller and a plant FMU imported for Model Exchange, run as often as asked.
pub struct MeRunner {
    ctrl: Model,
    plant: Model,
    pub stats: Stats,
}

/// The coupled evaluation of both FMUs.
struct Coupled<'a> {
    c: &'a mut Instance,
    p: &'a mut Instance,
    to_c: &'a Links,
    to_p: &'a Links,
    y: Values,
    u: Values,
    nxp: usize,
    nzc: usize,
    /// The point both FMUs hold, with its connections exchanged, while no other call has
    /// changed them since.
    held: HeldPoint,
    /// The time both FMUs were last given (fmi2SetTime with it again would change nothing).
    time: Option<f64>,
}

/// The time and states of the last exchange at a point.
struct HeldPoint {
    valid: bool,
    t: f64,
    z: Vec<f64>,
}

impl HeldPoint {
    /// Whether (t, z) is the held point, bit for bit.
    #[inline]
    fn is(&self, t: f64, z: &[f64]) -> bool {
        self.valid
            && self.t.to_bits() == t.to_bits()
            && self
                .z
                .iter()
                .zip(z)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

/// Which FMU's values come first in an array of both.
#[derive(Clone, Copy)]
enum First {
    Plant,
    Controller,
}

impl Coupled<'_> {
    /// The time (if given), the states (if given) and the connections.
    #[inline]
    fn exchange(&mut self, t: Option<f64>, z: Option<&[f64]>) -> Result<(), String> {
        self.held.valid = false;
        if let Some(t) = t
            && self.time.map(f64::to_bits) != Some(t.to_bits())
        {
            self.time = None;
            self.c.set_time(t)?;
            self.p.set_time(t)?;
            self.time = Some(t);
        }
        if let Some(z) = z {
            self.p.set_continuous_states(&z[..self.nxp])?;
            self.c.set_continuous_states(&z[self.nxp..])?;
        }
        self.u.get(self.c, self.to_p)?;
        self.u.set(self.p, self.to_p)?;
        self.y.get(self.p, self.to_c)?;
        self.y.set(self.c, self.to_c)
    }

    /// Both FMUs at the point (t, z) with its connections exchanged. The exchange is skipped
    /// when they hold that point already: it would set the same time, states and inputs
    /// again (CVODE evaluates the root functions at the end of every step with the state it
    /// returns, and the right-hand side and the root functions at a restart with its state).
    #[inline]
    fn at(&mut self, t: f64, z: &[f64]) -> Result<(), String> {
        if self.held.is(t, z) {
            return Ok(());
        }
        self.exchange(Some(t), Some(z))?;
        self.held.t = t;
        self.held.z.copy_from_slice(z);
        self.held.valid = true;
        Ok(())
    }

    /// At (t, z): `read` of both FMUs into `out`, `first`'s values first.
    #[inline]
    fn read_at(
        &mut self,
        t: f64,
        z: &[f64],
        out: &mut [f64],
        first: First,
        read: fn(&mut Instance, &mut [f64]) -> Result<(), String>,
    ) -> Result<(), String> {
        self.at(t, z)?;
        let (a, b, split) = match first {
            First::Plant => (&mut *self.p, &mut *self.c, self.nxp),
            First::Controller => (&mut *self.c, &mut *self.p, self.nzc),
        };
        let (out_a, out_b) = out.split_at_mut(split);
        read(a, out_a)?;
        read(b, out_b)
    }

    /// Before a call other than the exchange's that may change what the FMUs hold.
    fn forget_point(&mut self) {
        self.held.valid = false;
    }

    fn get_states(&mut self, z: &mut [f64]) -> Result<(), String> {
        let (zp, zc) = z.split_at_mut(self.nxp);
        self.p.get_continuous_states(zp)?;
        self.c.get_continuous_states(zc)
    }

    fn nominals(&mut self, z: &mut [f64]) -> Result<(), String> {
        let (zp, zc) = z.split_at_mut(self.nxp);
        self.p.get_nominals(zp)?;
        self.c.get_nominals(zc)
    }

    /// Both FMUs are in event mode at t: fmi2NewDiscreteStates until settled. Returns the
    /// rounds taken, whether an FMU asked to terminate, and the earliest next time event.
    fn event_iteration(&mut self, t: f64) -> Result<(u64, bool, f64), String> {
        let mut rounds = 0;
        loop {
            self.exchange(Some(t), None)?;
            rounds += 1;
            let ec = self.c.new_discrete_states()?;
            let ep = self.p.new_discrete_states()?;
            if ec.terminate_simulation || ep.terminate_simulation {
                return Ok((rounds, true, f64::INFINITY));
            }
            if !(ec.new_discrete_states_needed || ep.new_discrete_states_needed) {
                self.exchange(Some(t), None)?;
                let next = |e: &EventInfo| e.next_event_time.unwrap_or(f64::INFINITY);
                return Ok((rounds, false, next(&ec).min(next(&ep))));
            }
            if rounds >= 100 {
                return Err(format!(
                    "the event iteration at t = {t} did not settle in 100 rounds of fmi2NewDiscreteStates"
                ));
            }
        }
    }
}

impl OdeSystem for Coupled<'_> {
    #[inline]
    fn rhs(&mut self, t: f64, z: &[f64], dz: &mut [f64]) -> Result<(), String> {
        self.read_at(t, z, dz, First::Plant, Instance::get_derivatives)
    }

    #[inline]
    fn roots(&mut self, t: f64, z: &[f64], g: &mut [f64]) -> Result<(), String> {
        self.read_at(t, z, g, First::Controller, Instance::get_event_indicators)
    }
}

/// The rows of a run.
struct Rows<'a> {
    rec: Recording,
    plan: &'a MePlan,
    time: Vec<f64>,
    kind: Vec<u8>,
}

impl Rows<'_> {
    /// One row from the FMUs' current values (the exchange at t has been done).
    fn record(&mut self, x: &mut Coupled, t: f64, kind: u8) -> Result<(), String> {
        let wiring = &self.plan.wiring;
        self.rec
            .sample(x.c, Role::Controller, &wiring.ctrl_probe, t, &[])?;
        self.rec
            .sample(x.p, Role::Plant, &wiring.plant_probe, t, &[])?;
        self.time.push(t);
        self.kind.push(kind);
        Ok(())
    }
}

impl MeRunner {
    /// Imports (unzips and parses) both FMUs for Model Exchange. Instances are made on the
    /// first run.
    pub fn new(ctrl_fmu: impl AsRef<Path>, plant_fmu: impl AsRef<Path>) -> Result<Self, String> {
        let (ctrl, plant) = Model::pair(ctrl_fmu, plant_fmu, Interface::ModelExchange)?;
        Ok(Self {
            ctrl,
            plant,
            stats: Stats::default(),
        })
    }

    /// Checks a run against both modelDescriptions without running it.
    pub fn check(&self, exp: &MeExperiment) -> Result<MePlan, String> {
        MePlan::new(&self.ctrl.fmu, &self.plant.fmu, exp)
    }

    /// Runs `exp`. `Err` is a refused configuration (nothing was run); an FMU or solver error
    /// during the run is `Ok` with `error` set.
    pub fn run(&mut self, exp: &MeExperiment) -> Result<MeRunOutput, String> {
        let plan = self.check(exp)?;
        self.stats.runs += 1;
        let mut rows = Rows {
            rec: Recording::new(
                [&plan.wiring.ctrl_probe, &plan.wiring.plant_probe],
                plan.columns.len(),
                &[],
                &[],
                1024,
            ),
            plan: &plan,
            time: Vec::new(),
            kind: Vec::new(),
        };
        let mut out = MeRunOutput::default();
        let result = self.simulate(exp, &mut rows, &mut out);
        match result {
            Ok(terminated) => out.terminated = terminated,
            Err(msg) => {
                if is_fatal(&msg) {
                    // only fmi2FreeInstance is allowed after fmi2Fatal
                    self.ctrl.instance = None;
                    self.plant.instance = None;
                }
                out.error = Some(msg);
            }
        }
        out.signals = rows.rec.finish(&plan.columns);
        let len = out
            .signals
            .first()
            .map_or(rows.time.len(), |(_, v)| v.len());
        rows.time.truncate(len);
        rows.kind.truncate(len);
        out.time = rows.time;
        out.kind = rows.kind;
        Ok(out)
    }

    /// The loop; returns whether an FMU asked to terminate.
    fn simulate(
        &mut self,
        exp: &MeExperiment,
        rows: &mut Rows,
        out: &mut MeRunOutput,
    ) -> Result<bool, String> {
        let plan = rows.plan;
        let (nxc, nxp) = (self.ctrl.fmu.states, self.plant.fmu.states);
        let (nzc, nzp) = (
            self.ctrl.fmu.event_indicators,
            self.plant.fmu.event_indicators,
        );
        let c = self.ctrl.ready(&mut self.stats)?;
        let p = self.plant.ready(&mut self.stats)?;
        let (t0, t_end) = (exp.t0, exp.stop_time);
        for (m, start) in [
            (&mut *p, &plan.wiring.plant_start),
            (&mut *c, &plan.wiring.ctrl_start),
        ] {
            m.setup_experiment(t0, Some(t_end), Some(exp.rtol))?;
            apply(m, start)?;
            m.enter_initialization_mode()?;
        }
        let mut x = Coupled {
            c,
            p,
            to_c: &plan.wiring.to_ctrl,
            to_p: &plan.wiring.to_plant,
            y: Values::new(&plan.wiring.to_ctrl),
            u: Values::new(&plan.wiring.to_plant),
            nxp,
            nzc,
            held: HeldPoint {
                valid: false,
                t: t0,
                z: vec![0.0; nxp + nxc],
            },
            time: None,
        };
        x.p.exit_initialization_mode()?;
        x.exchange(None, None)?;
        x.c.exit_initialization_mode()?;
        let stats = &mut out.stats;
        let (rounds, terminate, mut t_event) = x.event_iteration(t0)?;
        stats.max_iterations = rounds;
        x.c.enter_continuous_time_mode()?;
        x.p.enter_continuous_time_mode()?;
        x.exchange(Some(t0), None)?;
        rows.record(&mut x, t0, RowKind::INITIAL)?;
        if terminate {
            return Ok(true);
        }

        let mut z = vec![0.0; nxp + nxc];
        x.get_states(&mut z)?;
        let atol = match exp.atol {
            Some(a) => vec![a; z.len()],
            None => {
                let mut nom = vec![0.0; z.len()];
                x.nominals(&mut nom)?;
                nom.iter().map(|v| v * exp.rtol).collect()
            }
        };
        let settings = Settings {
            rtol: exp.rtol,
            max_step: plan.max_step,
            max_steps: 100_000,
        };
        let mut cv = Cvode::new(t0, &z, &atol, nzc + nzp, settings)?;
        let (grid_h, grid_n) = match exp.output_interval {
            Some(h) => (h, ((t_end - t0) / h + 1e-9).floor() as u64),
            None => (0.0, 0),
        };
        let grid = |k: u64| t0 + grid_h * k as f64;
        let mut gi = 1;
        let eps_t = 1e-12 * t_end.abs().max(1.0);
        let mut t = t0;
        let mut events = 0;
        while t < t_end - eps_t && events < exp.max_events {
            let tstop = t_event.min(t_end);
            let t_prev = t;
            let (tn, end) = cv.step(&mut x, tstop)?;
            t = tn;
            stats.steps += 1;
            // grid rows passed by this step: CVODE's interpolant, the FMUs' values there
            let reach = t + if end == StepEnd::StopTime { eps_t } else { 0.0 };
            while gi <= grid_n && grid(gi) <= reach {
                let tg = grid(gi).min(t);
                if tg > t_prev || (tg == t_prev && gi == 1 && tg > t0) {
                    let zg = cv.interpolate(tg)?;
                    x.at(tg, zg)?;
                    rows.record(&mut x, tg, 0)?;
                }
                gi += 1;
            }
            z.copy_from_slice(cv.state());
            x.at(t, &z)?;
            x.forget_point();
            let mut step_event = false;
            for m in [&mut *x.c, &mut *x.p] {
                let (enter, terminate) = m.completed_integrator_step()?;
                if terminate {
                    return Ok(true);
                }
                step_event |= enter;
            }
            let state_event = end == StepEnd::Root;
            let time_event = end == StepEnd::StopTime && t >= t_event - eps_t && t < t_end - eps_t;
            stats.roots += state_event as u64;
            if !(state_event || time_event || step_event) {
                continue;
            }
            x.c.enter_event_mode()?;
            x.p.enter_event_mode()?;
            let (rounds, terminate, next) = x.event_iteration(t)?;
            stats.max_iterations = stats.max_iterations.max(rounds);
            x.c.enter_continuous_time_mode()?;
            x.p.enter_continuous_time_mode()?;
            events += 1;
            stats.time_events += time_event as u64;
            stats.state_events += (state_event && !time_event) as u64;
            stats.step_events += step_event as u64;
            x.get_states(&mut z)?;
            x.at(t, &z)?;
            let kind = if time_event { RowKind::TIME_EVENT } else { 0 }
                | if state_event { RowKind::STATE_EVENT } else { 0 }
                | if step_event { RowKind::STEP_EVENT } else { 0 };
            rows.record(&mut x, t, kind)?;
            if terminate {
                return Ok(true);
            }
            t_event = next;
            cv.reinit(t, &z)?;
        }
        stats.rhs = cv.rhs_count();
        Ok(false)
    }
}

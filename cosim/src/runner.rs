//! The coupling loop (Gauss-Seidel, controller first) over a controller and a plant FMU,
//! with instances kept across runs and returned to the instantiated state by fmi2Reset.
//!
//! One step t_i -> t_i + h, as the reference master of semantics section 4 and the Python
//! masters of `python/etsmc_tools/master.py` make it:
//!
//! ```text
//! ctrl.set(plant outputs at t_i); u0 = ctrl.get(outputs to the plant); [record controller]
//! [ctrl_derivatives: plant.set(u0); ctrl.setRealInputDerivatives(plant.getRealOutputDerivatives)]
//! ctrl.doStep(t_i, h); u1 = ctrl.get(outputs to the plant)
//! plant.set(u0); [derivative: plant.setRealInputDerivatives((u1 - u0) / h)]; [record plant]
//! plant.doStep(t_i, h); plant outputs at t_i + h = plant.get(...)
//! ```
//!
//! At the last point t_N the controller gets its inputs and the plant gets u(t_N) (no step),
//! so that both are recorded there too. Any call that returns neither fmi2OK nor
//! fmi2Warning ends the run with a result whose status is an error and whose message names
//! the call, its status and what the FMU logged; the signals recorded so far are kept.

use std::path::Path;

use crate::config::{Coupling, Experiment};
use crate::exchange::{Values, apply};
use fmu_host::fmi2::checked::is_fatal;
use fmu_host::library::Interface;

use crate::fmu::Fmu;
use crate::model::{Model, Stats};
use crate::plan::{Plan, Role};
use crate::recording::Recording;

/// The outcome of one run.
#[derive(Debug)]
pub struct RunOutput {
    /// None when every call succeeded, else the first failure.
    pub error: Option<String>,
    /// Communication steps completed.
    pub steps: usize,
    /// The recorded signals, in the order asked for, one value per communication point
    /// reached (all of the same length; Integer and Boolean values as f64).
    pub signals: Vec<(String, Vec<f64>)>,
    /// The summaries asked for, by name, over the points reached.
    pub summaries: Vec<(String, f64)>,
}

/// A controller and a plant FMU, loaded once, run as often as asked.
pub struct Runner {
    ctrl: Model,
    plant: Model,
    pub stats: Stats,
}

impl Runner {
    /// Imports (unzips and parses) both FMUs. Instances are made on the first run.
    pub fn new(ctrl_fmu: impl AsRef<Path>, plant_fmu: impl AsRef<Path>) -> Result<Self, String> {
        let (ctrl, plant) = Model::pair(
            ctrl_fmu.as_ref(),
            plant_fmu.as_ref(),
            Interface::CoSimulation,
        )?;
        let stats = Stats::default();
        Ok(Self { ctrl, plant, stats })
    }

    /// The controller and plant FMUs.
    pub fn fmus(&self) -> (&Fmu, &Fmu) {
        (&self.ctrl.fmu, &self.plant.fmu)
    }

    /// Checks a run against both modelDescriptions without running it.
    pub fn check(&self, exp: &Experiment) -> Result<Plan, String> {
        Plan::new(&self.ctrl.fmu, &self.plant.fmu, exp)
    }

    /// Runs `exp`. `Err` is a refused configuration (nothing was run); an FMU error during
    /// the run is `Ok` with `error` set.
    pub fn run(&mut self, exp: &Experiment) -> Result<RunOutput, String> {
        let plan = self.check(exp)?;
        self.stats.runs += 1;
        let probes = [&plan.wiring.ctrl_probe, &plan.wiring.plant_probe];
        let mut rec = Recording::new(
            probes,
            plan.recorded,
            &exp.summaries,
            &plan.summary_columns,
            exp.steps + 1,
        );
        let mut steps = 0;
        let error = self.simulate(&plan, exp, &mut rec, &mut steps).err();
        if let Some(msg) = &error
            && is_fatal(msg)
        {
            // only fmi2FreeInstance is allowed after fmi2Fatal
            self.ctrl.instance = None;
            self.plant.instance = None;
        }
        let summaries = exp
            .summaries
            .iter()
            .zip(rec.folds())
            .map(|(s, f)| (s.name.clone(), f.finish()))
            .collect();
        Ok(RunOutput {
            error,
            steps,
            signals: rec.finish(&plan.columns[..plan.recorded]),
            summaries,
        })
    }

    fn simulate(
        &mut self,
        plan: &Plan,
        exp: &Experiment,
        rec: &mut Recording,
        steps: &mut usize,
    ) -> Result<(), String> {
        let c = self.ctrl.ready(&mut self.stats)?;
        let p = self.plant.ready(&mut self.stats)?;
        let (t0, h, n) = (exp.t0, exp.h, exp.steps);
        let stop = exp.set_stop_time.then_some(t0 + h * n as f64);
        let (to_c, to_p) = (&plan.wiring.to_ctrl, &plan.wiring.to_plant);

        p.setup_experiment(t0, stop, None)?;
        apply(p, &plan.wiring.plant_start)?;
        p.enter_initialization_mode()?;
        p.exit_initialization_mode()?;
        c.setup_experiment(t0, stop, None)?;
        apply(c, &plan.wiring.ctrl_start)?;
        c.enter_initialization_mode()?;

        let mut y = Values::new(to_c); // plant -> controller
        let mut u0 = Values::with_rides(to_p, &plan.ctrl_rides); // controller -> plant at t_i
        let mut u1 = vec![0.0; to_p.real_src.len()];
        let mut du = vec![0.0; to_p.real_src.len()];
        let ones_p = vec![1; to_p.real_src.len()];
        let ones_c = vec![1; to_c.real_src.len()];
        let mut dy = vec![0.0; to_c.real_src.len()];
        let derivative = exp.coupling == Coupling::Derivative && !u1.is_empty();

        y.get(p, to_c)?;
        y.set(c, to_c)?;
        c.exit_initialization_mode()?;

        let mut change = plan.changes.iter().peekable();
        for i in 0..=n {
            let t = t0 + h * i as f64;
            while let Some(ch) = change.next_if(|ch| ch.t <= t + 1e-9 * h) {
                let s = ch.role.pick(&mut *c, &mut *p);
                apply(s, std::slice::from_ref(&ch.setting))?;
            }
            y.set(c, to_c)?;
            u0.get(c, to_p)?;
            rec.sample(c, Role::Controller, &plan.wiring.ctrl_probe, t, &u0.real)?;
            if i == n {
                u0.set(p, to_p)?;
                rec.sample(p, Role::Plant, &plan.wiring.plant_probe, t, &y.real)?;
                break;
            }
            if exp.ctrl_derivatives {
                u0.set(p, to_p)?;
                p.get_output_derivatives(&to_c.real_src, &ones_c, &mut dy)?;
                c.set_input_derivatives(&to_c.real_dst, &ones_c, &dy)?;
            }
            c.do_step(t, h)?;
            u0.set(p, to_p)?;
            if derivative {
                c.get_real(&to_p.real_src, &mut u1)?;
                for ((d, a), b) in du.iter_mut().zip(&u0.real).zip(&u1) {
                    *d = (b - a) / h;
                }
                p.set_input_derivatives(&to_p.real_dst, &ones_p, &du)?;
            }
            rec.sample(p, Role::Plant, &plan.wiring.plant_probe, t, &y.real)?;
            p.do_step(t, h)?;
            y.get(p, to_c)?;
            *steps = i + 1;
        }
        Ok(())
    }
}

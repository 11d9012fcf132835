//! A Model Exchange run checked against both FMUs' modelDescriptions: the numbers are
//! usable, the loop has continuous states, and the connections, start values and recorded
//! signals resolve (as for Co-Simulation, `plan`). Refused here, with a message, before an
//! instance is touched.

use crate::fmu::Fmu;
use crate::me_config::MeExperiment;
use crate::plan::Wiring;

/// A checked Model Exchange run.
#[derive(Debug)]
pub struct MePlan {
    pub wiring: Wiring,
    pub columns: Vec<String>,
    /// The largest step (infinity: none).
    pub max_step: f64,
}

fn positive(what: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{what} must be finite and > 0, not {v}"))
    }
}

impl MePlan {
    pub fn new(ctrl: &Fmu, plant: &Fmu, exp: &MeExperiment) -> Result<Self, String> {
        if !exp.t0.is_finite() {
            return Err(format!("the start time must be finite, not {}", exp.t0));
        }
        if !(exp.stop_time.is_finite() && exp.stop_time > exp.t0) {
            return Err(format!(
                "the stop time must be finite and after the start time {}, not {}",
                exp.t0, exp.stop_time
            ));
        }
        positive("rtol", exp.rtol)?;
        if let Some(a) = exp.atol {
            positive("atol", a)?;
        }
        if let Some(h) = exp.output_interval {
            positive("output_interval", h)?;
        }
        let max_step = match exp.max_step {
            Some(h) => positive("max_step", h)?,
            None => f64::INFINITY,
        };
        if ctrl.states + plant.states == 0 {
            return Err(format!(
                "neither {} nor {} has continuous states: there is nothing to integrate",
                ctrl.model_name, plant.model_name
            ));
        }
        Ok(Self {
            wiring: Wiring::new(ctrl, plant, &exp.connections, &exp.start, &exp.record)?,
            columns: exp.record.clone(),
            max_step,
        })
    }
}

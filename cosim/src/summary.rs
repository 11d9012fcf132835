//! Figures of a signal reduced while the run goes, so that a study that needs only them
//! records nothing: no per-point arrays are kept, copied or handed to the caller.
//!
//! A summary reads its signal at every communication point t_i = t0 + i h, where a
//! recorded signal is sampled (see `config::Experiment::record`), and folds it in the order
//! of the points with plain IEEE arithmetic (no reordering, no fused operations), so that
//! another implementation of the same folds gets the same bits.

use serde::Deserialize;

/// What a summary computes from the samples v_i at t_i.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum SummaryOp {
    /// v at the last point reached.
    Last,
    /// max |v_i| over the points with t_i >= from (NaN when there is none; a NaN sample
    /// makes it NaN).
    MaxAbs,
    /// The trapezoid sum of v^2: sum over i of 0.5 (v_{i-1}^2 + v_i^2) (t_i - t_{i-1}).
    IntegralOfSquare,
    /// The mean interval between the instants at which v changes, t0 counting as the first:
    /// a change between t_i and t_{i+1} is dated t_i (a counter sampled before the step
    /// from t_i that raised it). NaN with fewer than two instants.
    ChangeIntervalMean,
    /// The shortest such interval (NaN with fewer than two instants).
    ChangeIntervalMin,
}

/// One summary asked for: a name for the result, the signal (`controller.NAME` or
/// `plant.NAME`), the fold and, for `max_abs`, the first time that counts.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Summary {
    pub name: String,
    pub signal: String,
    pub op: SummaryOp,
    #[serde(default = "minus_infinity")]
    pub from: f64,
}

fn minus_infinity() -> f64 {
    f64::NEG_INFINITY
}

/// The running state of one summary.
#[derive(Debug)]
pub struct Fold {
    op: SummaryOp,
    from: f64,
    prev: Option<(f64, f64)>,
    value: f64,
    last_instant: f64,
    /// Samples counted (max_abs) or intervals found (change_interval_*).
    count: u64,
}

impl Fold {
    pub fn new(s: &Summary) -> Self {
        let value = match s.op {
            SummaryOp::IntegralOfSquare | SummaryOp::ChangeIntervalMean => 0.0,
            _ => f64::NAN,
        };
        Self {
            op: s.op,
            from: s.from,
            prev: None,
            value,
            last_instant: f64::NAN,
            count: 0,
        }
    }

    /// Folds the sample v at t (the points in increasing order).
    #[inline]
    pub fn add(&mut self, t: f64, v: f64) {
        match self.op {
            SummaryOp::Last => self.value = v,
            SummaryOp::MaxAbs => {
                if t >= self.from {
                    // the first sample counted sets it; a NaN sets it and stays (a > NaN
                    // is false)
                    let a = v.abs();
                    if self.count == 0 || a.is_nan() || a > self.value {
                        self.value = a;
                    }
                    self.count += 1;
                }
            }
            SummaryOp::IntegralOfSquare => {
                if let Some((tp, vp)) = self.prev {
                    self.value += 0.5 * (vp * vp + v * v) * (t - tp);
                }
            }
            SummaryOp::ChangeIntervalMean | SummaryOp::ChangeIntervalMin => match self.prev {
                None => self.last_instant = t,
                Some((tp, vp)) if v != vp => {
                    let interval = tp - self.last_instant;
                    self.last_instant = tp;
                    self.count += 1;
                    if self.op == SummaryOp::ChangeIntervalMean {
                        self.value += interval;
                    } else if self.count == 1 || interval < self.value {
                        self.value = interval;
                    }
                }
                Some(_) => {}
            },
        }
        self.prev = Some((t, v));
    }

    /// The result.
    pub fn finish(&self) -> f64 {
        match self.op {
            SummaryOp::ChangeIntervalMean if self.count == 0 => f64::NAN,
            SummaryOp::ChangeIntervalMean => self.value / self.count as f64,
            SummaryOp::ChangeIntervalMin if self.count == 0 => f64::NAN,
            _ => self.value,
        }
    }
}

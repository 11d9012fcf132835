//! Timing that holds on a shared, noisy machine: many short batches, the median batch of
//! each round, and the median and spread of the round medians, for wall-clock time and for
//! the thread's CPU time; optionally with the timing thread pinned to one CPU.
//!
//! A short batch (a few hundred microseconds) is mostly run without being descheduled or
//! interrupted, so the median batch of a round is the undisturbed cost; the rounds, spread
//! over the run, show how much that median itself moves with the machine's load.

use std::time::Instant;

use crate::Error;

/// CPU time of this thread [ns]: the time it actually ran (a loaded machine still slows it
/// down through shared caches, but not by descheduling it).
pub fn thread_cpu_ns() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to write into.
    unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    ts.tv_sec as f64 * 1e9 + ts.tv_nsec as f64
}

/// Pins the calling thread to `cpu` (`sched_setaffinity`): no migration between CPUs, and
/// so no cold caches after one, during the timing.
pub fn pin_to_cpu(cpu: usize) -> Result<(), Error> {
    // SAFETY: a zeroed cpu_set_t is a valid empty set; CPU_SET and sched_setaffinity only
    // read and write that set (pid 0: the calling thread).
    let rc = unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(cpu, &mut set);
        libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), &set)
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(format!(
            "--cpu {cpu}: sched_setaffinity: {}",
            std::io::Error::last_os_error()
        )
        .into())
    }
}

/// The median of a sample (the mean of the two middle values for an even count); sorts it
/// in place, so that timing allocates nothing between the malloc counter's readings.
pub fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The median of the round medians, and the smallest and largest round median [ns per cycle].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spread {
    pub median: f64,
    pub min: f64,
    pub max: f64,
}

impl Spread {
    fn of(round_medians: &mut [f64]) -> Self {
        let median = median(round_medians);
        Self {
            median,
            min: round_medians[0],
            max: round_medians[round_medians.len() - 1],
        }
    }
}

/// Wall-clock and thread CPU time per cycle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timings {
    pub wall: Spread,
    pub cpu: Spread,
}

/// How a measurement is split: `rounds` rounds of `batches` batches of `cycles` cycles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Plan {
    pub rounds: usize,
    pub batches: usize,
    pub cycles: usize,
}

impl Plan {
    /// Every timed cycle.
    pub fn total(&self) -> usize {
        self.rounds * self.batches * self.cycles
    }
}

/// Times a [`Plan`]. Its buffers are allocated by [`Timer::new`], so that [`Timer::run`]
/// allocates nothing (the malloc counter around it counts only the FMU's allocations).
pub struct Timer {
    plan: Plan,
    wall: Vec<f64>,
    cpu: Vec<f64>,
    wall_rounds: Vec<f64>,
    cpu_rounds: Vec<f64>,
}

impl Timer {
    pub fn new(plan: Plan) -> Self {
        Self {
            plan,
            wall: Vec::with_capacity(plan.batches),
            cpu: Vec::with_capacity(plan.batches),
            wall_rounds: Vec::with_capacity(plan.rounds),
            cpu_rounds: Vec::with_capacity(plan.rounds),
        }
    }

    /// `batch` runs `plan.cycles` cycles per call. Per batch, wall and CPU time per cycle;
    /// per round, the median batch; over the rounds, [`Spread`].
    pub fn run(&mut self, mut batch: impl FnMut() -> Result<(), Error>) -> Result<Timings, Error> {
        let cycles = self.plan.cycles as f64;
        self.wall_rounds.clear();
        self.cpu_rounds.clear();
        for _ in 0..self.plan.rounds {
            self.wall.clear();
            self.cpu.clear();
            for _ in 0..self.plan.batches {
                let start = Instant::now();
                let cpu_start = thread_cpu_ns();
                batch()?;
                let cpu_end = thread_cpu_ns();
                self.wall.push(start.elapsed().as_nanos() as f64 / cycles);
                self.cpu.push((cpu_end - cpu_start) / cycles);
            }
            self.wall_rounds.push(median(&mut self.wall));
            self.cpu_rounds.push(median(&mut self.cpu));
        }
        Ok(Timings {
            wall: Spread::of(&mut self.wall_rounds),
            cpu: Spread::of(&mut self.cpu_rounds),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_samples() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }

    #[test]
    fn spread_is_median_min_and_max_of_the_rounds() {
        let s = Spread::of(&mut [5.0, 1.0, 9.0, 2.0, 3.0]);
        assert_eq!(
            s,
            Spread {
                median: 3.0,
                min: 1.0,
                max: 9.0
            }
        );
    }

    #[test]
    fn every_batch_of_every_round_runs() {
        let plan = Plan {
            rounds: 3,
            batches: 4,
            cycles: 10,
        };
        let mut calls = 0;
        Timer::new(plan)
            .run(|| {
                calls += 1;
                Ok(())
            })
            .unwrap();
        assert_eq!(calls, 12);
        assert_eq!(plan.total(), 120);
    }
}

//! The ticks of a model's output clocks (FMI 3.0, semantics section 12): a clock is active
//! from the moment its count of ticks changes until the importer reads it with
//! `fmi3GetClock` or the event mode ends, as the standard's rules for output clocks say.
//! The count is the model's ([`crate::Clock::slot`]); the layer notes it where the model's
//! events happen (leaving initialization, the event update of Model Exchange, a step of
//! Co-Simulation with event mode).

use crate::model::Model;
use crate::variables::ModelDescription;

/// Per clock of a model: the count last noted and whether the clock is active.
#[derive(Clone, Debug, Default)]
pub struct ClockTicks {
    seen: Vec<i32>,
    active: Vec<bool>,
}

impl ClockTicks {
    /// The clocks of `d` with the counts of `model`, none active.
    pub fn settled<M: Model>(d: &ModelDescription<M::Slot>, model: &M) -> Self {
        Self {
            seen: d.clocks.iter().map(|c| model.get_integer(c.slot)).collect(),
            active: vec![false; d.clocks.len()],
        }
    }

    /// Activates each clock whose count changed since it was last noted; whether any did.
    pub fn note<M: Model>(&mut self, d: &ModelDescription<M::Slot>, model: &M) -> bool {
        let mut ticked = false;
        for ((clock, seen), active) in d.clocks.iter().zip(&mut self.seen).zip(&mut self.active) {
            let count = model.get_integer(clock.slot);
            if count != *seen {
                *seen = count;
                *active = true;
                ticked = true;
            }
        }
        ticked
    }

    /// After a step of Co-Simulation with event mode: the clocks that ticked in it are
    /// active, no others; whether any did (fmi3DoStep's eventHandlingNeeded).
    pub fn note_step<M: Model>(&mut self, d: &ModelDescription<M::Slot>, model: &M) -> bool {
        self.end_event_mode();
        self.note(d, model)
    }

    /// The event mode ends: no clock is active any more.
    pub fn end_event_mode(&mut self) {
        self.active.fill(false);
    }

    /// Whether clock `k` is active; reading it deactivates it.
    pub fn take(&mut self, k: usize) -> bool {
        std::mem::take(&mut self.active[k])
    }
}

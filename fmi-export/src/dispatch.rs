//! The value-reference dispatch of `fmi2Get*`/`fmi2Set*`: what the paths of every call need
//! of one variable, derived once per instance from the variable table. (A table row carries
//! names, descriptions and XML metadata, 152 bytes; an entry here is the few facts the
//! per-value loop tests, precomputed, so that a value costs a bounds check, two compares
//! and the model's own access.)

use crate::state_machine::FmiState;
use crate::variables::{Access, Causality, ModelDescription, Variability};

/// Marks a variable that is not a Real input in [`Entry::input`].
const NOT_AN_INPUT: u32 = u32::MAX;

/// When `fmi2Set*` may write a variable: one bit per phase of the instance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Phase(u8);

impl Phase {
    /// Instantiated and initialization mode.
    pub const BEFORE_INITIALIZATION: Phase = Phase(1);
    /// Model Exchange's continuous-time mode: only continuous inputs change between events.
    const CONTINUOUS_TIME: Phase = Phase(2);
    /// Every other state after initialization (stepping, event mode, step failed...).
    const AFTER_INITIALIZATION: Phase = Phase(4);

    /// The phase of an instance in `state`.
    #[inline]
    pub fn of(state: FmiState) -> Phase {
        match state {
            FmiState::Instantiated | FmiState::InitializationMode => Phase::BEFORE_INITIALIZATION,
            FmiState::ContinuousTimeMode => Phase::CONTINUOUS_TIME,
            _ => Phase::AFTER_INITIALIZATION,
        }
    }
}

/// One value reference's entry.
#[derive(Clone, Copy, Debug)]
pub struct Entry<S> {
    /// The model's handle.
    pub slot: S,
    /// The family of accessor functions that reaches it.
    pub access: Access,
    /// The phases in which `fmi2Set*` may write it (a union of [`Phase`] bits).
    settable: u8,
    /// A parameter: a set of it after initialization is a change of tunables.
    pub parameter: bool,
    /// Calculated by the model (`initial="calculated"`): stale in initialization mode
    /// until calculated.
    pub calculated: bool,
    /// The position among the Real inputs (where its derivative is kept), or
    /// [`NOT_AN_INPUT`].
    input: u32,
}

impl<S> Entry<S> {
    /// Whether `fmi2Set*` may write the variable in `phase`.
    #[inline]
    pub fn settable_in(&self, phase: Phase) -> bool {
        self.settable & phase.0 != 0
    }

    /// The position among the Real inputs, for a Real input.
    #[inline]
    pub fn input_position(&self) -> Option<usize> {
        (self.input != NOT_AN_INPUT).then_some(self.input as usize)
    }
}

/// The entries of a model's variables, by value reference, and the number of Real inputs.
pub fn entries<S: Copy>(description: &ModelDescription<S>) -> (Vec<Entry<S>>, usize) {
    let mut inputs = 0;
    let table = description
        .variables
        .iter()
        .map(|v| {
            let access = v.ty.access();
            let input = if v.causality == Causality::Input && access == Access::Real {
                inputs += 1;
                inputs - 1
            } else {
                NOT_AN_INPUT
            };
            // Model Exchange's continuous-time mode: only continuous inputs change.
            let settable = [
                (
                    Phase::BEFORE_INITIALIZATION,
                    v.settable_before_initialization(),
                ),
                (
                    Phase::CONTINUOUS_TIME,
                    v.causality == Causality::Input && v.variability == Variability::Continuous,
                ),
                (Phase::AFTER_INITIALIZATION, v.settable_while_stepping()),
            ]
            .into_iter()
            .fold(
                0,
                |bits, (phase, allowed)| if allowed { bits | phase.0 } else { bits },
            );
            Entry {
                slot: v.slot,
                access,
                settable,
                parameter: v.causality == Causality::Parameter,
                calculated: v.is_calculated(),
                input,
            }
        })
        .collect();
    (table, inputs as usize)
}

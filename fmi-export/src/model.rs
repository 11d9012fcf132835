//! The trait a model implements. It knows its variables, start values, calculations and
//! step; the layer owns the FMI state machine, value references, input derivatives, the
//! checkpoint and rollback of steps, the copy-and-commit of tunable changes, and the C ABI.

use crate::codec::{DecodeError, Reader, Writer};
use crate::logger::Log;
use crate::variables::ModelDescription;

/// A model's answer to a rejected request: the sentence that names the cause.
pub type ModelResult<T> = Result<T, String>;

/// Why a step failed. Either way the model is left as it was: the layer takes the model's
/// [`Model::Checkpoint`] before the step and rolls the model back to it on failure.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum StepFailure {
    /// A smaller communication step would succeed (the work budget of one step ran out):
    /// fmi2Discard, the instance goes to the step-failed state and stays at the step's start.
    Discard(String),
    /// No step can succeed from here (an equation is not finite, an input is malformed):
    /// fmi2Error.
    Error(String),
}

/// What [`Model::do_step`] returns: the model advanced, or why not.
pub type StepResult = Result<(), StepFailure>;

/// A model behind the FMI 2.0 layer.
///
/// The layer has already checked the call's state, the value reference, the variable's
/// type and whether it may be set now, so the model only sees valid slots.
///
/// A step is guarded by a checkpoint: the layer saves [`Model::checkpoint`] before every
/// step and calls [`Model::rollback`] when the step fails, so it costs only what the
/// model's step changes. `Clone` is used by a change of tunable parameters (the layer writes
/// them into a copy, `clone_from` into a scratch instance it keeps, and keeps the copy only
/// if the model accepts them), by saved FMU states and by initialization; implement
/// `clone_from` so that it reuses allocations (share what never changes, e.g. behind `Arc`).
pub trait Model: Clone + Send + 'static {
    /// The model's handle for one variable (an enum of its fields, say).
    type Slot: Copy + Send + Sync + 'static;

    /// What [`Model::do_step`] may have changed when it fails: enough to put the model back
    /// exactly as it was before the step. It is taken before every step, so hold only that
    /// (plain values, copied without allocating). A model whose step changes nothing when it
    /// fails (it fails before any change, or commits its changes only on success) declares
    /// `()`, and its steps cost nothing extra.
    type Checkpoint;

    /// Saves what the next [`Model::do_step`] may change.
    fn checkpoint(&self) -> Self::Checkpoint;

    /// Puts back what [`Model::checkpoint`] saved, after a failed step: the model is then
    /// exactly as it was when the checkpoint was taken.
    fn rollback(&mut self, checkpoint: Self::Checkpoint);

    /// The variable table and metadata for state dimension `n`.
    fn describe(n: usize) -> ModelDescription<Self::Slot>;

    /// A fresh instance holding the start values.
    fn new(n: usize) -> Self;

    fn get_real(&self, slot: Self::Slot) -> f64;
    /// Writes a parameter or an input. After initialization the layer only passes inputs and
    /// tunable parameters, and follows a call that set any tunable parameter with
    /// [`Model::update_tunables`].
    fn set_real(&mut self, slot: Self::Slot, value: f64) -> ModelResult<()>;

    fn get_integer(&self, _slot: Self::Slot) -> i32 {
        0
    }
    fn set_integer(&mut self, _slot: Self::Slot, _value: i32) -> ModelResult<()> {
        Err("the model has no settable Integer variables".into())
    }
    fn get_boolean(&self, _slot: Self::Slot) -> bool {
        false
    }
    fn set_boolean(&mut self, _slot: Self::Slot, _value: bool) -> ModelResult<()> {
        Err("the model has no settable Boolean variables".into())
    }

    /// Computes every calculated value (outputs, calculated parameters) at `start_time` from
    /// the parameters and inputs set so far, as [`Model::exit_initialization`] would. The
    /// layer calls it in initialization mode before a get of such a variable whenever
    /// something was set since the last calculation (values are stale until then). An error
    /// names the parameter that makes the calculation impossible.
    fn calculate_initial_values(&mut self, start_time: f64) -> ModelResult<()>;

    /// Leaves initialization mode at `start_time`: validate the parameters and calculate the
    /// initial values (the default), plus whatever the model reports once (e.g. an event log).
    fn exit_initialization(&mut self, start_time: f64, _log: &Log) -> ModelResult<()> {
        self.calculate_initial_values(start_time)
    }

    /// Tunable parameters were just written (after initialization, into the layer's copy of
    /// the model): validate them together and recompute what depends on them, effective
    /// from the next step. On an error the layer drops the copy, so nothing changes.
    fn update_tunables(&mut self) -> ModelResult<()> {
        Ok(())
    }

    /// Advances from `t` to `t + h` (the layer has checked `h` and `t`).
    /// `input_derivatives[k]` is the first time derivative of the k-th Real input (in
    /// value-reference order) as set by `fmi2SetRealInputDerivatives`, 0 when none was set
    /// or the input was set again since (a derivative belongs to its input). On failure the
    /// layer rolls the model back to the [`Model::checkpoint`] it took before the call.
    fn do_step(&mut self, t: f64, h: f64, input_derivatives: &[f64], log: &Log) -> StepResult;

    /// `fmi2GetRealOutputDerivatives` for one output.
    fn output_derivative(&self, slot: Self::Slot, order: i32) -> ModelResult<f64>;

    /// Writes everything that determines the model's future (parameters, inputs, state;
    /// the layer writes the input derivatives itself).
    fn encode(&self, w: &mut Writer);

    /// Reads what [`Model::encode`] wrote into a fresh instance (`self` is `new(n)`).
    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError>;
}

//! The trait a model implements. It knows its variables, start values, initialization
//! and step; the layer owns the FMI state machine, value references and the C ABI.

use crate::codec::{DecodeError, Reader, Writer};
use crate::logger::Log;
use crate::variables::ModelDescription;

/// A model's answer to a rejected request: the sentence that names the cause.
pub type ModelResult<T> = Result<T, String>;

/// A co-simulation model behind the FMI 2.0 layer.
///
/// The layer has already checked the call's state, the value reference, the variable's
/// type and whether it may be set now, so the model only sees valid slots.
pub trait Model: Clone + Send + 'static {
    /// The model's handle for one variable (an enum of its fields, say).
    type Slot: Copy + Send + Sync + 'static;

    /// The variable table and metadata for state dimension `n`.
    fn describe(n: usize) -> ModelDescription<Self::Slot>;

    /// A fresh instance holding the start values.
    fn new(n: usize) -> Self;

    fn get_real(&self, slot: Self::Slot) -> f64;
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

    /// Leaves initialization mode at `start_time`: validate parameters, compute the
    /// calculated parameters and the initial outputs.
    fn exit_initialization(&mut self, start_time: f64, log: &Log) -> ModelResult<()>;

    /// Advances from `t` to `t + h` (the layer has checked `h` and `t`).
    fn do_step(&mut self, t: f64, h: f64, log: &Log) -> ModelResult<()>;

    /// `fmi2SetRealInputDerivatives` for one input (`order` >= 1, checked by the layer
    /// to be at most 1 when the model declares canInterpolateInputs).
    fn set_input_derivative(&mut self, slot: Self::Slot, order: i32, value: f64)
    -> ModelResult<()>;

    /// `fmi2GetRealOutputDerivatives` for one output.
    fn output_derivative(&self, slot: Self::Slot, order: i32) -> ModelResult<f64>;

    /// Writes everything that determines the model's future (parameters, inputs, state).
    fn encode(&self, w: &mut Writer);

    /// Reads what [`Model::encode`] wrote into a fresh instance (`self` is `new(n)`).
    fn decode(&mut self, r: &mut Reader) -> Result<(), DecodeError>;
}

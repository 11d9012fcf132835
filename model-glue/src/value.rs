//! The value of one variable as the code [`variables!`](crate::variables) generates passes
//! it: of the row's FMI type, read from and written to a serialized state.

use fmi_export::Start;
use fmi_export::codec::{DecodeError, Reader, Writer};

/// The value of one variable, of its FMI type (the variants are named as the row types).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl Value {
    /// The value of a Real variable (the layer has checked the type).
    #[inline]
    pub fn real(self) -> f64 {
        match self {
            Value::Real(v) => v,
            _ => not_of_type("Real"),
        }
    }

    /// The value of an Integer variable (the layer has checked the type).
    #[inline]
    pub fn integer(self) -> i32 {
        match self {
            Value::Integer(v) => v,
            _ => not_of_type("Integer"),
        }
    }

    /// The value of a Boolean variable (the layer has checked the type).
    #[inline]
    pub fn boolean(self) -> bool {
        match self {
            Value::Boolean(v) => v,
            _ => not_of_type("Boolean"),
        }
    }

    /// The value as a start value.
    pub fn start(self) -> Start {
        match self {
            Value::Real(v) => Start::Real(v),
            Value::Integer(v) => Start::Integer(v),
            Value::Boolean(v) => Start::Boolean(v),
        }
    }

    /// Writes the value into a serialized state.
    pub fn encode(self, w: &mut Writer) {
        match self {
            Value::Real(v) => w.f64(v),
            Value::Integer(v) => w.i32(v),
            Value::Boolean(v) => w.bool(v),
        }
    }

    /// Reads a value of the same type as `self` from a serialized state.
    pub fn decode_like(self, r: &mut Reader) -> Result<Value, DecodeError> {
        Ok(match self {
            Value::Real(_) => Value::Real(r.f64()?),
            Value::Integer(_) => Value::Integer(r.i32()?),
            Value::Boolean(_) => Value::Boolean(r.bool()?),
        })
    }
}

#[cold]
#[inline(never)]
fn not_of_type(ty: &str) -> ! {
    unreachable!("the layer passes only {ty} variables here")
}

/// The Rust value of a row type (`Real`: f64, `Integer`: i32, `Boolean`: bool).
pub trait FromValue {
    fn from_value(value: Value) -> Self;
}

impl FromValue for f64 {
    #[inline]
    fn from_value(value: Value) -> Self {
        value.real()
    }
}

impl FromValue for i32 {
    #[inline]
    fn from_value(value: Value) -> Self {
        value.integer()
    }
}

impl FromValue for bool {
    #[inline]
    fn from_value(value: Value) -> Self {
        value.boolean()
    }
}

//! Declares the plant model `A[i,j]`, `B[i]`, `C[j]` shared by both FMUs, and the
//! structured names (1-based indices) of vector and matrix variables.

use fmi2_export::codec::{DecodeError, Reader, Writer};
use fmi2_export::{Start, Variable, VariableTable};
use nalgebra::{DMatrix, DVector};

/// A 0-based vector index held in a slot: 32 bits, so that a slot (and the layer's
/// dispatch entry around it) stays small enough to be passed in registers on the path of
/// every get and set. (n is far below 2^32: the table has n^2 + ... variables.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Index(u32);

impl Index {
    pub fn new(i: usize) -> Self {
        Self(u32::try_from(i).expect("a vector index below 2^32"))
    }

    #[inline]
    pub fn get(self) -> usize {
        self.0 as usize
    }
}

/// Which element of the plant model a slot refers to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MatrixElement {
    A(Index, Index),
    B(Index),
    C(Index),
}

/// Declares `A[i,j]` (row-major), `B[i]` and `C[j]` as fixed parameters with the given
/// start values.
pub fn declare_plant_model<S>(
    table: &mut VariableTable<S>,
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &DVector<f64>,
    slot: impl Fn(MatrixElement) -> S,
) {
    let n = b.len();
    for i in 0..n {
        for j in 0..n {
            table.add(Variable::parameter(
                format!("A[{},{}]", i + 1, j + 1),
                slot(MatrixElement::A(Index::new(i), Index::new(j))),
                Start::Real(a[(i, j)]),
                "system matrix of x' = A x + B (u + d)",
            ));
        }
    }
    for i in 0..n {
        table.add(Variable::parameter(
            format!("B[{}]", i + 1),
            slot(MatrixElement::B(Index::new(i))),
            Start::Real(b[i]),
            "input vector of x' = A x + B (u + d)",
        ));
    }
    for j in 0..n {
        table.add(Variable::parameter(
            format!("C[{}]", j + 1),
            slot(MatrixElement::C(Index::new(j))),
            Start::Real(c[j]),
            "output row of y = C x",
        ));
    }
}

/// Reads one element.
pub fn get_element(a: &DMatrix<f64>, b: &DVector<f64>, c: &DVector<f64>, e: MatrixElement) -> f64 {
    match e {
        MatrixElement::A(i, j) => a[(i.get(), j.get())],
        MatrixElement::B(i) => b[i.get()],
        MatrixElement::C(j) => c[j.get()],
    }
}

/// Writes one element.
pub fn set_element(
    a: &mut DMatrix<f64>,
    b: &mut DVector<f64>,
    c: &mut DVector<f64>,
    e: MatrixElement,
    v: f64,
) {
    match e {
        MatrixElement::A(i, j) => a[(i.get(), j.get())] = v,
        MatrixElement::B(i) => b[i.get()] = v,
        MatrixElement::C(j) => c[j.get()] = v,
    }
}

/// Rejects a non-finite input value (semantics section 7).
#[inline]
pub fn finite_input(value: f64) -> Result<f64, String> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(not_finite(value))
    }
}

/// The error of [`finite_input`], kept out of the hot path.
#[cold]
#[inline(never)]
fn not_finite(value: f64) -> String {
    format!("input value {value} is not finite")
}

/// Writes A, B and C into a serialized FMU state.
pub fn encode_plant_model(w: &mut Writer, a: &DMatrix<f64>, b: &DVector<f64>, c: &DVector<f64>) {
    w.f64s(a.as_slice());
    w.f64s(b.as_slice());
    w.f64s(c.as_slice());
}

/// Reads what [`encode_plant_model`] wrote (the dimensions must match).
pub fn decode_plant_model(
    r: &mut Reader,
    a: &mut DMatrix<f64>,
    b: &mut DVector<f64>,
    c: &mut DVector<f64>,
) -> Result<(), DecodeError> {
    r.f64s_into(a.as_mut_slice())?;
    r.f64s_into(b.as_mut_slice())?;
    r.f64s_into(c.as_mut_slice())
}

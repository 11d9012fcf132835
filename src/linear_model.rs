//! The linear model `x' = A x + B (u + d)`, `y = C x` of eq. (1): what the controller is
//! designed on (semantics section 1) and what the plant integrates (section 6).

use nalgebra::{DMatrix, DVector};

/// `A`, `B` and `C` of eq. (1).
#[derive(Clone, Debug, PartialEq)]
pub struct LinearModel {
    /// `A`, n x n.
    pub a: DMatrix<f64>,
    /// `B`, length n: the input (and matched disturbance) direction.
    pub b: DVector<f64>,
    /// `C`, 1 x n (stored as a column): the output row.
    pub c: DVector<f64>,
}

impl LinearModel {
    /// The paper's Section V-A model for state dimension n. For n == 2 exactly the paper's,
    /// eq. (24): `A = [[0, 0.5], [-15, -0.5]]`, `B = [0, 0.02]`, `C = [0.8, 1.5]`. For n > 2:
    /// that 2x2 block top-left, -1 on the rest of the diagonal, `B` and `C` padded with zeros.
    /// For n == 1: `A = [[-0.5]]`, `B = [0.02]`, `C = [1.5]`. n == 0 gives empty matrices
    /// (which the parameters' validation rejects).
    pub fn section_va(n: usize) -> Self {
        match n {
            0 => Self {
                a: DMatrix::zeros(0, 0),
                b: DVector::zeros(0),
                c: DVector::zeros(0),
            },
            1 => Self {
                a: DMatrix::from_element(1, 1, -0.5),
                b: DVector::from_element(1, 0.02),
                c: DVector::from_element(1, 1.5),
            },
            _ => {
                let mut a = DMatrix::zeros(n, n);
                a[(0, 1)] = 0.5;
                a[(1, 0)] = -15.0;
                a[(1, 1)] = -0.5;
                for i in 2..n {
                    a[(i, i)] = -1.0;
                }
                let mut b = DVector::zeros(n);
                b[1] = 0.02;
                let mut c = DVector::zeros(n);
                c[0] = 0.8;
                c[1] = 1.5;
                Self { a, b, c }
            }
        }
    }

    /// The state dimension n (the number of rows of `A`).
    pub fn n(&self) -> usize {
        self.a.nrows()
    }
}

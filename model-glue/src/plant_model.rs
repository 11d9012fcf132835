//! The plant model `A[i,j]` (row-major), `B[i]` and `C[j]`, fixed parameters of both the
//! controller and the plant, as the first rows of a [`variables!`](crate::variables) table.

/// A [`variables!`](crate::variables) table whose first rows are the plant model: the
/// model's parameters (`self.params`, written through `self.params_mut()`) have the
/// fields `a` (n x n), `b` and `c` (n).
#[macro_export]
macro_rules! with_plant_model {
    (
        $(#[$meta:meta])*
        $vis:vis enum $slot_ty:ident for $model:ident ($this:tt, $n:ident = $n_of:expr) {
            $( $rows:tt )*
        }
    ) => {
        $crate::variables! {
            $(#[$meta])*
            $vis enum $slot_ty for $model ($this, $n = $n_of) {
                A(i < $n, j < $n): parameter Real "A" in params.model.a[(i, j)];
                    "system matrix of x' = A x + B (u + d)";
                B(i < $n): parameter Real "B" in params.model.b[i];
                    "input vector of x' = A x + B (u + d)";
                C(j < $n): parameter Real "C" in params.model.c[j];
                    "output row of y = C x";
                $( $rows )*
            }
        }
    };
}

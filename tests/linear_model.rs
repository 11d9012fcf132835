//! The model of the paper's Section V-A example, eq. (24), and its padding to other state
//! dimensions (semantics sections 5 and 6): the defaults of both the controller and the plant.

use etsmc::linear_model::LinearModel;
use nalgebra::{DMatrix, DVector};

#[test]
fn section_va_is_the_papers_model() {
    let m = LinearModel::section_va(2);
    assert_eq!(m.a, DMatrix::from_row_slice(2, 2, &[0.0, 0.5, -15.0, -0.5]));
    assert_eq!(m.b, DVector::from_vec(vec![0.0, 0.02]));
    assert_eq!(m.c, DVector::from_vec(vec![0.8, 1.5]));
    assert_eq!(m.n(), 2);

    let m = LinearModel::section_va(4);
    #[rustfmt::skip]
    let a = DMatrix::from_row_slice(4, 4, &[
        0.0, 0.5, 0.0, 0.0,
        -15.0, -0.5, 0.0, 0.0,
        0.0, 0.0, -1.0, 0.0,
        0.0, 0.0, 0.0, -1.0,
    ]);
    assert_eq!(m.a, a);
    assert_eq!(m.b, DVector::from_vec(vec![0.0, 0.02, 0.0, 0.0]));
    assert_eq!(m.c, DVector::from_vec(vec![0.8, 1.5, 0.0, 0.0]));

    let m = LinearModel::section_va(1);
    assert_eq!(m.a, DMatrix::from_element(1, 1, -0.5));
    assert_eq!(m.b, DVector::from_element(1, 0.02));
    assert_eq!(m.c, DVector::from_element(1, 1.5));

    let m = LinearModel::section_va(0);
    assert_eq!((m.n(), m.b.len(), m.c.len()), (0, 0, 0));
}

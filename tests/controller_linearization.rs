//! The controller's directional derivatives under continuous monitoring (semantics section
//! 10) against central differences of its own derivatives (7), (13) and outputs (6), (8),
//! (9): every direction of the knowns (x, y, yhat, u) at points on both sides of e = 0,
//! near it and at it.

use etsmc::controller::linearization::Direction;
use etsmc::controller::{Controller, Parameters};

/// (yhat', u', e, dhat, shat) at the states (yhat, u) and inputs (x, y).
fn evaluate(c: &Controller, x: &[f64], y: f64, yhat: f64, u: f64) -> [f64; 5] {
    let mut c = c.clone();
    c.set_continuous_states(yhat, u);
    let [yhat_dot, u_dot] = c.derivatives(x, y);
    let (e, dhat, shat) = c.estimates_for(x, y);
    [yhat_dot, u_dot, e, dhat, shat]
}

fn check(params: Parameters) {
    let x0 = [1.0, -0.5];
    let c = Controller::new(params, 0.0, &x0, 0.8).expect("valid parameters");
    let points = [
        ([1.0, -0.5], 0.8, 0.3, 2.0),
        ([0.2, 0.7], -0.4, -0.1, -1.5),
        ([-0.3, 0.1], 0.25, 0.2501, 0.4), // e near 0: the slope of nu is steepest
        ([0.5, 0.5], 0.1, 0.1, 0.0),      // e = 0
    ];
    let directions: [([f64; 2], f64, f64, f64); 5] = [
        ([1.0, 0.0], 0.0, 0.0, 0.0),
        ([0.0, 1.0], 0.0, 0.0, 0.0),
        ([0.0, 0.0], 1.0, 0.0, 0.0),
        ([0.0, 0.0], 0.0, 1.0, 0.0),
        ([0.3, -0.7], 0.2, -0.4, 1.1),
    ];
    for (x, y, yhat, u) in points {
        let mut at = c.clone();
        at.set_continuous_states(yhat, u);
        for (dx, dy, dyhat, du) in directions {
            let t = at.tangent(
                y,
                &Direction {
                    x: &dx,
                    y: dy,
                    yhat: dyhat,
                    u: du,
                },
            );
            // a step well inside the region where e keeps its sign (|e| >= 1e-4 here, or
            // e = 0 with the same slope on both sides)
            let h = 1e-7;
            let moved = |s: f64| {
                let xs = [x[0] + s * dx[0], x[1] + s * dx[1]];
                evaluate(&c, &xs, y + s * dy, yhat + s * dyhat, u + s * du)
            };
            let (plus, minus) = (moved(h), moved(-h));
            let got = [t.yhat_dot, t.u_dot, t.e, t.dhat, t.shat];
            for k in 0..5 {
                let difference = (plus[k] - minus[k]) / (2.0 * h);
                let scale = difference.abs().max(got[k].abs()).max(1.0);
                assert!(
                    (difference - got[k]).abs() <= 1e-6 * scale,
                    "quantity {k} at {x:?}, {y}, {yhat}, {u} along {dx:?}, {dy}, {dyhat}, {du}: \
                     central difference {difference}, directional derivative {}",
                    got[k]
                );
            }
        }
    }
}

#[test]
fn directional_derivatives_are_central_differences() {
    check(Parameters::section_va(2));
}

//! The controller's linearization under continuous monitoring (semantics section 10): the
//! directional derivatives of its state derivatives (7), (13) and of its continuous outputs
//! (6), (8), (9) along a direction of its knowns, the states (yhat, u) and the inputs
//! (x, y). It is what a Model Exchange importer's implicit solver asks for
//! (fmi2GetDirectionalDerivative, fmi3GetDirectionalDerivative) instead of differencing.
//!
//! With e = y - yhat (6) and nu(e) = rho e / (|e| + epsilon) (7), whose slope is
//! nu'(e) = rho epsilon / (|e| + epsilon)^2 on both sides of e = 0:
//!
//! - yhat' = CA x + CB (u + nu(e)) + beta e: d yhat' = CA dx + CB du + (CB nu'(e) + beta) de;
//! - u' = omega_k / CB (13), or 0 while saturated: the rate is held between events, so
//!   d u' = 0;
//! - de = dy - dyhat; dhat = beta e / CB + nu(e) (8): d dhat = (beta / CB + nu'(e)) de;
//! - shat = sx x + CB (u + dhat) (9): d shat = sx dx + CB (du + d dhat).

use super::instance::Controller;
use super::law;

/// A direction in the controller's knowns: its inputs x, y and its states yhat, u.
#[derive(Clone, Copy, Debug)]
pub struct Direction<'a> {
    pub x: &'a [f64],
    pub y: f64,
    pub yhat: f64,
    pub u: f64,
}

/// The directional derivatives along a [`Direction`] of the state derivatives (yhat', u')
/// and of the continuous outputs e, dhat, shat (the outputs u and yhat are states: their
/// derivatives are the direction's own).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tangent {
    pub yhat_dot: f64,
    pub u_dot: f64,
    pub e: f64,
    pub dhat: f64,
    pub shat: f64,
}

impl Controller {
    /// The directional derivatives at the present states and the output `y` along
    /// `direction` (the module's equations).
    pub fn tangent(&self, y: f64, direction: &Direction) -> Tangent {
        let (p, c, s) = (&self.params, &self.consts, &self.state);
        let e = law::output_error(y, s.yhat);
        let de = direction.y - direction.yhat;
        let nu_slope = law::nu_slope(e, p.rho, p.epsilon);
        let dhat = (p.beta / c.cb + nu_slope) * de;
        Tangent {
            yhat_dot: law::dot(&c.ca, direction.x)
                + c.cb * direction.u
                + (c.cb * nu_slope + p.beta) * de,
            u_dot: 0.0,
            e: de,
            dhat,
            shat: law::dot(&c.sx, direction.x) + c.cb * (direction.u + dhat),
        }
    }
}

//! The pendulum's equations: angle phi, rate w,
//!
//! ```text
//! phi' = w
//! w'   = -gravity sin(phi) - damping w + gain sat(u),   sat(u) = min(max(u, -uLimit), uLimit)
//! y    = phi + rateWeight w
//! ```
//!
//! linearized at rest: A = [[0, 1], [-gravity, -damping]], B = [0, gain], C = [1, rateWeight].

/// The pendulum's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendulumParameters {
    /// g / l, 1/s^2.
    pub gravity: f64,
    /// Viscous damping, 1/s.
    pub damping: f64,
    /// Angular acceleration per unit of applied torque.
    pub gain: f64,
    /// The actuator's limit: the applied input is u clamped to [-uLimit, uLimit].
    pub u_limit: f64,
    /// The output's weight of the rate: y = phi + rateWeight w.
    pub rate_weight: f64,
    /// phi(t0), w(t0).
    pub x0: [f64; 2],
}

impl Default for PendulumParameters {
    fn default() -> Self {
        Self {
            gravity: 10.0,
            damping: 0.5,
            gain: 1.0,
            u_limit: 10.0,
            rate_weight: 0.2,
            x0: [0.0, 0.0],
        }
    }
}

/// The longest internal integration step, s: RK4's error over it is far below what the tests
/// resolve (the fastest time scale of the loop is about 0.1 s).
pub const MAX_SUBSTEP: f64 = 1e-4;

impl PendulumParameters {
    /// Every value finite, uLimit > 0; the first broken rule as a sentence.
    pub fn validate(&self) -> Result<(), String> {
        let values = [
            ("gravity", self.gravity),
            ("damping", self.damping),
            ("gain", self.gain),
            ("uLimit", self.u_limit),
            ("rateWeight", self.rate_weight),
            ("x0[1]", self.x0[0]),
            ("x0[2]", self.x0[1]),
        ];
        if let Some((name, v)) = values.iter().find(|(_, v)| !v.is_finite()) {
            return Err(format!("{name} = {v} must be finite"));
        }
        if self.u_limit <= 0.0 {
            return Err(format!("uLimit = {} must be > 0", self.u_limit));
        }
        Ok(())
    }

    /// The input the actuator applies: u clamped to [-uLimit, uLimit].
    pub fn applied(&self, u: f64) -> f64 {
        u.clamp(-self.u_limit, self.u_limit)
    }

    /// (phi', w') at the state x with the input u.
    pub fn derivatives(&self, x: [f64; 2], u: f64) -> [f64; 2] {
        [
            x[1],
            -self.gravity * x[0].sin() - self.damping * x[1] + self.gain * self.applied(u),
        ]
    }

    /// d with x' = A x + B (u + d) for the linearization at rest (A, B of the module doc):
    /// (gravity (phi - sin(phi))) / gain + sat(u) - u, the part of the dynamics the
    /// linearization misses, as a matched input.
    pub fn matched_mismatch(&self, x: [f64; 2], u: f64) -> f64 {
        self.gravity * (x[0] - x[0].sin()) / self.gain + self.applied(u) - u
    }

    /// y = phi + rateWeight w.
    pub fn output(&self, x: [f64; 2]) -> f64 {
        x[0] + self.rate_weight * x[1]
    }

    /// x(t + h) from x(t) with the input u(t + tau) = u + tau u_dot, by the classical
    /// Runge-Kutta method on equal sub-steps of at most [`MAX_SUBSTEP`].
    pub fn advance(&self, x: [f64; 2], u: f64, u_dot: f64, h: f64) -> [f64; 2] {
        let substeps = (h / MAX_SUBSTEP).ceil().max(1.0);
        let dt = h / substeps;
        let mut x = x;
        let add = |x: [f64; 2], k: [f64; 2], s: f64| [x[0] + s * k[0], x[1] + s * k[1]];
        for i in 0..substeps as u64 {
            let tau = i as f64 * dt;
            let input = |t: f64| u + t * u_dot;
            let k1 = self.derivatives(x, input(tau));
            let k2 = self.derivatives(add(x, k1, 0.5 * dt), input(tau + 0.5 * dt));
            let k3 = self.derivatives(add(x, k2, 0.5 * dt), input(tau + 0.5 * dt));
            let k4 = self.derivatives(add(x, k3, dt), input(tau + dt));
            x = [
                x[0] + dt / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
                x[1] + dt / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
            ];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Small swings without input: the linear damped oscillator's solution.
    #[test]
    fn small_swings_are_the_linear_oscillator() {
        let p = PendulumParameters::default();
        let phi0 = 1e-6;
        let x = p.advance([phi0, 0.0], 0.0, 0.0, 1.0);
        let (zeta_w, wd) = (
            0.5 * p.damping,
            (p.gravity - 0.25 * p.damping.powi(2)).sqrt(),
        );
        let phi = phi0 * (-zeta_w).exp() * (wd.cos() + zeta_w / wd * wd.sin());
        assert!((x[0] - phi).abs() < 1e-9 * phi0, "{} vs {phi}", x[0]);
    }

    /// Undamped, unforced: the energy w^2 / 2 - gravity cos(phi) is conserved.
    #[test]
    fn energy_is_conserved_without_damping() {
        let p = PendulumParameters {
            damping: 0.0,
            ..PendulumParameters::default()
        };
        let energy = |x: [f64; 2]| 0.5 * x[1] * x[1] - p.gravity * x[0].cos();
        let x0 = [2.5, 0.0];
        let x = p.advance(x0, 0.0, 0.0, 10.0);
        assert!((energy(x) - energy(x0)).abs() < 1e-9);
    }

    #[test]
    fn the_actuator_saturates() {
        let p = PendulumParameters::default();
        assert_eq!(p.applied(1e3), p.u_limit);
        assert_eq!(p.applied(-1e3), -p.u_limit);
        assert_eq!(p.applied(3.0), 3.0);
        assert_eq!(p.derivatives([0.0, 0.0], 1e3)[1], p.gain * p.u_limit);
    }
}

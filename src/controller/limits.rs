//! Actuator limits with anti-windup (semantics section 11): the control u stays in
//! [uMin, uMax], and the law's integrator u' = omega_k / CB (13) stops while u sits at a
//! limit and the held rate drives it outward (conditional integration). Under the level
//! rule (output and estimate sampling) reaching a limit is a triggering instant: the law
//! takes a new sample there, with u at the limit. With the default limits -inf, +inf
//! nothing here ever acts: the law is the paper's.
//!
//! The rule is one function for both interfaces: [`settle`] at every instant where the rate
//! may change or u may be outside (a step's start in Co-Simulation after its trigger check,
//! an event update in Model Exchange), [`rate`] for u' in between, and [`reached`] for the
//! sample at a limit.

/// Where u is with respect to its limits, as the law's integration sees it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Saturation {
    /// u moves with the law: u' = omega_k / CB.
    #[default]
    Free,
    /// u = uMax and the law drives it up: u' = 0.
    Upper,
    /// u = uMin and the law drives it down: u' = 0.
    Lower,
    /// A change of the limits left u outside them: u moves to the nearest limit at the next
    /// step or event ([`settle`]).
    Outside,
    /// u reached uMax inside the last Co-Simulation step and is held there (u' = 0); the
    /// next step's start takes the sample of the limit ([`Saturation::sample_due`]).
    ReachedUpper,
    /// u reached uMin inside the last Co-Simulation step, as [`Saturation::ReachedUpper`].
    ReachedLower,
}

impl Saturation {
    /// Whether u sits at a limit with its integration stopped (the output `saturated`).
    pub fn is_saturated(self) -> bool {
        matches!(
            self,
            Saturation::Upper
                | Saturation::Lower
                | Saturation::ReachedUpper
                | Saturation::ReachedLower
        )
    }

    /// Whether u reached a limit since the last monitoring instant without a sample there
    /// (Co-Simulation: the sample is due at the next step's start).
    pub fn sample_due(self) -> bool {
        matches!(self, Saturation::ReachedUpper | Saturation::ReachedLower)
    }

    /// The hold that `self` (held at a limit) becomes when u reached that limit since the
    /// last sample: the sample is then due.
    pub fn reached(self) -> Self {
        match self {
            Saturation::Upper => Saturation::ReachedUpper,
            Saturation::Lower => Saturation::ReachedLower,
            other => other,
        }
    }

    /// The serialization code (0 free, 1 upper, 2 lower, 3 outside, 4 and 5 upper and lower
    /// reached with the sample due).
    pub fn code(self) -> u8 {
        match self {
            Saturation::Free => 0,
            Saturation::Upper => 1,
            Saturation::Lower => 2,
            Saturation::Outside => 3,
            Saturation::ReachedUpper => 4,
            Saturation::ReachedLower => 5,
        }
    }

    /// Every saturation, in the order of their codes.
    pub const ALL: [Saturation; 6] = [
        Saturation::Free,
        Saturation::Upper,
        Saturation::Lower,
        Saturation::Outside,
        Saturation::ReachedUpper,
        Saturation::ReachedLower,
    ];

    /// The saturation of serialization code `code`, if it is one.
    pub fn from_code(code: u8) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.code() == code)
    }
}

/// u' under the limits: the law's rate `law_rate` = omega_k / CB of eq. (13), or 0 while
/// saturated.
#[inline]
pub fn rate(saturation: Saturation, law_rate: f64) -> f64 {
    if saturation.is_saturated() {
        0.0
    } else {
        law_rate
    }
}

/// The rule at an instant: u moved into [u_min, u_max] (the nearest limit if outside), then
/// held at a limit it is within `tol` of while the law's rate drives it outward (u' = 0),
/// free otherwise (at a limit with the rate pointing inward u leaves it at once).
/// Returns u and its saturation. Needs u_min < u_max (validated).
#[inline]
pub fn settle(u: f64, law_rate: f64, u_min: f64, u_max: f64, tol: f64) -> (f64, Saturation) {
    let u = u.clamp(u_min, u_max);
    if law_rate > 0.0 && u >= u_max - tol {
        (u_max, Saturation::Upper)
    } else if law_rate < 0.0 && u <= u_min + tol {
        (u_min, Saturation::Lower)
    } else {
        (u, Saturation::Free)
    }
}

/// Whether u reached a limit between `before` and `after`, the saturation before and after
/// [`settle`] at an instant without a sample: free before, held after. Reaching a limit is a
/// triggering instant (semantics section 11): the law samples there.
#[inline]
pub fn reached(before: Saturation, after: Saturation) -> bool {
    before == Saturation::Free && after.is_saturated()
}

/// The time after which u, moving freely at `law_rate` from inside the limits, reaches the
/// limit it moves toward (infinite if it never does), and that limit.
#[inline]
pub fn time_to_limit(u: f64, law_rate: f64, u_min: f64, u_max: f64) -> (f64, f64) {
    if law_rate > 0.0 {
        ((u_max - u) / law_rate, u_max)
    } else if law_rate < 0.0 {
        ((u_min - u) / law_rate, u_min)
    } else {
        (f64::INFINITY, u)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_holds_only_when_driven_outward() {
        assert_eq!(settle(2.0, 1.0, -1.0, 2.0, 0.0), (2.0, Saturation::Upper));
        assert_eq!(settle(2.0, -1.0, -1.0, 2.0, 0.0), (2.0, Saturation::Free));
        assert_eq!(
            settle(-1.0, -3.0, -1.0, 2.0, 0.0),
            (-1.0, Saturation::Lower)
        );
        assert_eq!(settle(-1.0, 0.0, -1.0, 2.0, 0.0), (-1.0, Saturation::Free));
        assert_eq!(settle(0.5, 7.0, -1.0, 2.0, 0.0), (0.5, Saturation::Free));
        // outside: the nearest limit, then the rule
        assert_eq!(settle(9.0, -1.0, -1.0, 2.0, 0.0), (2.0, Saturation::Free));
        assert_eq!(
            settle(-9.0, -1.0, -1.0, 2.0, 0.0),
            (-1.0, Saturation::Lower)
        );
        // within the tolerance of a limit: snapped to it
        assert_eq!(
            settle(2.0 - 1e-13, 1.0, -1.0, 2.0, 1e-12),
            (2.0, Saturation::Upper)
        );
        // no limits: the identity, bit for bit
        let u = 0.1 + 0.2;
        let (v, s) = settle(u, 1e300, f64::NEG_INFINITY, f64::INFINITY, 0.0);
        assert_eq!((v.to_bits(), s), (u.to_bits(), Saturation::Free));
    }

    #[test]
    fn a_limit_is_reached_when_a_free_u_is_held() {
        assert!(reached(Saturation::Free, Saturation::Upper));
        assert!(reached(Saturation::Free, Saturation::Lower));
        assert!(!reached(Saturation::Free, Saturation::Free));
        assert!(!reached(Saturation::Upper, Saturation::Upper));
        assert!(!reached(Saturation::Outside, Saturation::Lower));
        assert_eq!(Saturation::Upper.reached(), Saturation::ReachedUpper);
        assert_eq!(Saturation::Lower.reached(), Saturation::ReachedLower);
        assert_eq!(Saturation::Free.reached(), Saturation::Free);
        assert!(Saturation::ReachedUpper.is_saturated() && Saturation::ReachedUpper.sample_due());
        assert!(!Saturation::Upper.sample_due());
    }

    #[test]
    fn time_to_limit_is_where_the_ramp_meets_it() {
        assert_eq!(time_to_limit(0.0, 2.0, -1.0, 3.0), (1.5, 3.0));
        assert_eq!(time_to_limit(0.0, -4.0, -1.0, 3.0), (0.25, -1.0));
        assert_eq!(time_to_limit(0.0, 0.0, -1.0, 3.0).0, f64::INFINITY);
        assert_eq!(
            time_to_limit(0.0, 1.0, f64::NEG_INFINITY, f64::INFINITY).0,
            f64::INFINITY
        );
    }

    #[test]
    fn codes_round_trip() {
        for s in Saturation::ALL {
            assert_eq!(Saturation::from_code(s.code()), Some(s));
        }
        let codes: Vec<u8> = Saturation::ALL.iter().map(|s| s.code()).collect();
        assert_eq!(codes, [0, 1, 2, 3, 4, 5]);
        assert_eq!(Saturation::from_code(6), None);
    }
}

//! Serialized plant state (for FMU state get/set/serialize).
//!
//! Layout, little-endian (see the `state-codec` crate):
//! `u32 tag "LTIP"`, `u32 version`, `f64 t`, `f64s x` (length-prefixed, must equal n),
//! `f64 dAmplitude`, `f64 dFrequency`, `f64 dPhase`, `f64 dOffset`.
//! The fixed parameters (A, B, C, x0) are not stored: a state only fits the plant it
//! came from. The discretization cache is not state: results do not depend on it.

use super::Plant;
use super::params::DISTURBANCE_NAMES;
use crate::model_checks::finite_scalars;
use crate::state_header;
use state_codec::{DecodeError, Reader, Writer};

const TAG: u32 = u32::from_le_bytes(*b"LTIP");
const VERSION: u32 = 1;

impl Plant {
    /// Appends the dynamic state (time, x, and the tunable disturbance parameters).
    pub fn encode_state(&self, w: &mut Writer) {
        state_header::write(w, TAG, VERSION);
        w.f64(self.t);
        w.f64s(&self.x);
        for (_, v) in self.params.disturbance_parameters() {
            w.f64(v);
        }
    }

    /// Restores a state written by [`encode_state`](Self::encode_state). On error
    /// (truncated, wrong tag, version or dimension, non-finite parameter) the plant is
    /// unchanged. Continuing after a round trip is bit-identical.
    pub fn decode_state(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        state_header::read(r, TAG, VERSION, "plant")?;
        let t = r.f64()?;
        // Decode into the scratch buffer so a failure leaves x untouched.
        r.f64s_into(&mut self.x_next)?;
        let mut d = [0.0; 4];
        for v in &mut d {
            *v = r.f64()?;
        }
        finite_scalars(&std::array::from_fn::<_, 4, _>(|i| {
            (DISTURBANCE_NAMES[i], d[i])
        }))
        .map_err(|(_, message)| DecodeError(format!("serialized state is corrupted: {message}")))?;
        std::mem::swap(&mut self.x, &mut self.x_next);
        self.t = t;
        self.apply_disturbance(d[0], d[1], d[2], d[3]);
        Ok(())
    }
}

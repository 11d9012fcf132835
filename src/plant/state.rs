//! Serialized plant state (for FMU state get/set/serialize).
//!
//! Layout, little-endian (see the `state-codec` crate):
//! `u32 tag "LTIP"`, `u32 version`, `f64 t`, `f64s x` (length-prefixed, must equal n),
//! `f64 dAmplitude`, `f64 dFrequency`, `f64 dPhase`, `f64 dOffset`.
//! The fixed parameters (A, B, C, x0) are not stored: a state only fits the plant it
//! came from. The discretization cache is not state: results do not depend on it.

use super::Plant;
use state_codec::{DecodeError, Reader, Writer};

const TAG: u32 = u32::from_le_bytes(*b"LTIP");
const VERSION: u32 = 1;

impl Plant {
    /// Appends the dynamic state (time, x, and the tunable disturbance parameters).
    pub fn encode_state(&self, w: &mut Writer) {
        w.u32(TAG);
        w.u32(VERSION);
        w.f64(self.t);
        w.f64s(&self.x);
        let p = &self.params;
        for v in [p.d_amplitude, p.d_frequency, p.d_phase, p.d_offset] {
            w.f64(v);
        }
    }

    /// Restores a state written by [`encode_state`](Self::encode_state). On error
    /// (truncated, wrong tag, version or dimension, non-finite parameter) the plant is
    /// unchanged. Continuing after a round trip is bit-identical.
    pub fn decode_state(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        let tag = r.u32()?;
        if tag != TAG {
            return Err(DecodeError(format!(
                "serialized state is corrupted: plant tag {tag:#010x} is not {TAG:#010x}"
            )));
        }
        let version = r.u32()?;
        if version != VERSION {
            return Err(DecodeError(format!(
                "serialized state has plant version {version}, this plant reads version {VERSION}"
            )));
        }
        let t = r.f64()?;
        // Decode into the scratch buffer so a failure leaves x untouched.
        r.f64s_into(&mut self.x_next)?;
        let mut d = [0.0; 4];
        for v in &mut d {
            *v = r.f64()?;
        }
        const NAMES: [&str; 4] = ["dAmplitude", "dFrequency", "dPhase", "dOffset"];
        if let Some(i) = d.iter().position(|v| !v.is_finite()) {
            return Err(DecodeError(format!(
                "serialized state is corrupted: {} is {}",
                NAMES[i], d[i]
            )));
        }
        std::mem::swap(&mut self.x, &mut self.x_next);
        self.t = t;
        self.apply_disturbance(d[0], d[1], d[2], d[3]);
        Ok(())
    }
}

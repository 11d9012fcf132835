//! Serialization of the controller's dynamic state (semantics section 7: FMU state round trips
//! are exact). Layout (little-endian, via the `state-codec` crate): magic, version, n, the
//! state's scalars, then the last step's estimates (the outputs are derived from both).

use state_codec::{DecodeError, Reader, Writer};

use super::instance::{Controller, Estimates, State};
use super::limits::Saturation;
use crate::state_header;

const MAGIC: u32 = 0x4354_5345; // "ESTC"
const VERSION: u32 = 3;

impl Controller {
    /// Writes every dynamic field (estimator state and remembered sub-step, samples, times,
    /// counters, the last step's estimates) so that decode + continue is bit-identical.
    pub fn encode_state(&self, w: &mut Writer) {
        let s = &self.state;
        state_header::write(w, MAGIC, VERSION);
        w.u64(self.constants().n() as u64);
        for v in [
            s.yhat,
            s.u,
            s.omega,
            s.t_k,
            s.y_k,
            s.yhat_k,
            s.t_next,
            s.last_eval,
            s.dt_sub,
            s.inter_event_time,
            s.zeno_bound,
            s.shat_k,
        ] {
            w.f64(v);
        }
        w.i32(s.event_count);
        w.u32(u32::from(s.saturation.code()));
        let o = &self.estimates;
        for v in [o.e, o.dhat, o.shat] {
            w.f64(v);
        }
        w.bool(o.triggered);
    }

    /// Restores a state written by [`Controller::encode_state`] of an instance built with the
    /// same parameters. On error the instance is unchanged.
    pub fn decode_state(&mut self, r: &mut Reader) -> Result<(), DecodeError> {
        state_header::read(r, MAGIC, VERSION, "etsmc controller")?;
        let n = r.u64()?;
        if n != self.constants().n() as u64 {
            return Err(DecodeError(format!(
                "serialized state is for n = {n}, this controller has n = {}",
                self.constants().n()
            )));
        }
        let mut f = [0.0; 12];
        for v in f.iter_mut() {
            *v = r.f64()?;
        }
        let event_count = r.i32()?;
        let code = r.u32()?;
        let saturation = u8::try_from(code)
            .ok()
            .and_then(Saturation::from_code)
            .ok_or_else(|| {
                DecodeError(format!(
                    "serialized state is corrupted: saturation code {code}"
                ))
            })?;
        let mut g = [0.0; 3];
        for v in g.iter_mut() {
            *v = r.f64()?;
        }
        let triggered = r.bool()?;
        if event_count < 1 {
            return Err(DecodeError(format!(
                "serialized state is corrupted: event count {event_count}"
            )));
        }
        self.state = State {
            yhat: f[0],
            u: f[1],
            omega: f[2],
            t_k: f[3],
            y_k: f[4],
            yhat_k: f[5],
            t_next: f[6],
            last_eval: f[7],
            dt_sub: f[8],
            inter_event_time: f[9],
            zeno_bound: f[10],
            shat_k: f[11],
            event_count,
            saturation,
        };
        self.estimates = Estimates {
            e: g[0],
            dhat: g[1],
            shat: g[2],
            triggered,
        };
        Ok(())
    }
}

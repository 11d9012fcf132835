//! The values that cross the connections of one direction, and start values applied to an
//! instance: the calls both runners make between the two FMUs.

use crate::plan::{Links, Setting};
use fmu_host::fmi2::checked::CheckedInstance as Instance;

pub(crate) fn apply(s: &mut Instance, settings: &[Setting]) -> Result<(), String> {
    for set in settings {
        match set {
            Setting::Real(vr, v) => s.set_real(&[*vr], &[*v])?,
            Setting::Integer(vr, v) => s.set_integer(&[*vr], &[*v])?,
            Setting::Boolean(vr, v) => s.set_boolean(&[*vr], &[*v as i32])?,
            Setting::String(vr, v) => s.set_string(*vr, v)?,
        }
    }
    Ok(())
}

/// The values carried by the connections of one direction, read from their source FMU in
/// one call per type; `real` may go on with values of further Reals read in the same call.
pub(crate) struct Values {
    /// The Reals read: the connections' sources, then the ones that ride along.
    real_reads: Vec<u32>,
    pub(crate) real: Vec<f64>,
    int: Vec<i32>,
    boolean: Vec<i32>,
}

impl Values {
    pub(crate) fn new(l: &Links) -> Self {
        Self::with_rides(l, &[])
    }

    /// Also reads the Reals `rides` with the connections' (after them in `real`).
    pub(crate) fn with_rides(l: &Links, rides: &[u32]) -> Self {
        let real_reads: Vec<u32> = l.real_src.iter().chain(rides).copied().collect();
        Self {
            real: vec![0.0; real_reads.len()],
            real_reads,
            int: vec![0; l.int_src.len()],
            boolean: vec![0; l.bool_src.len()],
        }
    }

    #[inline]
    pub(crate) fn get(&mut self, from: &mut Instance, l: &Links) -> Result<(), String> {
        if !self.real.is_empty() {
            from.get_real(&self.real_reads, &mut self.real)?;
        }
        if !self.int.is_empty() {
            from.get_integer(&l.int_src, &mut self.int)?;
        }
        if !self.boolean.is_empty() {
            from.get_boolean(&l.bool_src, &mut self.boolean)?;
        }
        Ok(())
    }

    #[inline]
    pub(crate) fn set(&self, to: &mut Instance, l: &Links) -> Result<(), String> {
        if !l.real_dst.is_empty() {
            to.set_real(&l.real_dst, &self.real[..l.real_dst.len()])?;
        }
        if !self.int.is_empty() {
            to.set_integer(&l.int_dst, &self.int)?;
        }
        if !self.boolean.is_empty() {
            to.set_boolean(&l.bool_dst, &self.boolean)?;
        }
        Ok(())
    }
}

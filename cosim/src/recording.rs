//! The recorded signals of a run: columns filled from the probes of both FMUs.

use crate::plan::Probe;
use fmu_host::fmi2::checked::CheckedInstance as Instance;

/// The recorded columns and the read buffers of both probes.
pub(crate) struct Recording {
    columns: Vec<Vec<f64>>,
    real: Vec<f64>,
    int: Vec<i32>,
}

impl Recording {
    /// Buffers for `columns` signals of `points` values each, read through the two probes.
    pub(crate) fn new(ctrl: &Probe, plant: &Probe, columns: usize, points: usize) -> Self {
        let most = |f: fn(&Probe) -> usize| f(ctrl).max(f(plant));
        Self {
            columns: (0..columns).map(|_| Vec::with_capacity(points)).collect(),
            real: vec![0.0; most(|p| p.real.len())],
            int: vec![0; most(|p| p.int.len().max(p.bool.len()))],
        }
    }

    #[inline]
    pub(crate) fn sample(&mut self, s: &mut Instance, probe: &Probe) -> Result<(), String> {
        debug_assert!(
            probe.linked.is_empty(),
            "a Model Exchange probe reads every signal"
        );
        if probe.is_empty() {
            return Ok(());
        }
        if !probe.real.is_empty() {
            let buf = &mut self.real[..probe.real.len()];
            s.get_real(&probe.real, buf)?;
            for (v, &col) in buf.iter().zip(&probe.real_col) {
                self.columns[col].push(*v);
            }
        }
        for (vrs, cols, boolean) in [
            (&probe.int, &probe.int_col, false),
            (&probe.bool, &probe.bool_col, true),
        ] {
            if vrs.is_empty() {
                continue;
            }
            let buf = &mut self.int[..vrs.len()];
            if boolean {
                s.get_boolean(vrs, buf)?;
            } else {
                s.get_integer(vrs, buf)?;
            }
            for (v, &col) in buf.iter().zip(cols) {
                self.columns[col].push(*v as f64);
            }
        }
        Ok(())
    }

    /// The columns, cut to the points every column reached (a run that failed between the
    /// controller's and the plant's sample of a point loses that point).
    pub(crate) fn finish(self, names: &[String]) -> Vec<(String, Vec<f64>)> {
        let len = self.columns.iter().map(Vec::len).min().unwrap_or(0);
        names
            .iter()
            .cloned()
            .zip(self.columns)
            .map(|(n, mut v)| {
                v.truncate(len);
                (n, v)
            })
            .collect()
    }
}

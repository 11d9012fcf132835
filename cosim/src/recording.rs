//! The signals of a run sampled from the probes of both FMUs: the recorded columns and the
//! summaries' folds (both runners).

use crate::plan::{Probe, Role};
use crate::summary::{Fold, Summary};
use fmu_host::fmi2::checked::CheckedInstance as Instance;

/// Where a probe's sample of one column is, once the probe has read its FMU.
#[derive(Clone, Copy, Debug)]
enum Source {
    Real(usize),
    Int(usize),
    Bool(usize),
    /// A connection value read from the FMU at the same instant.
    Linked(usize),
}

/// What one probe's samples feed: the recorded columns and the folds, each with its source.
#[derive(Default, Debug)]
struct Feeds {
    records: Vec<(usize, Source)>,
    folds: Vec<(usize, Source)>,
}

/// The recorded columns, the summaries' folds and the read buffers of both probes.
pub(crate) struct Recording {
    /// The recorded columns (the first `recorded` of the plan's).
    columns: Vec<Vec<f64>>,
    folds: Vec<Fold>,
    /// Per probe: the controller's, the plant's.
    feeds: [Feeds; 2],
    real: Vec<f64>,
    int: Vec<i32>,
    boolean: Vec<i32>,
}

impl Recording {
    /// For the probes (the controller's, the plant's) of a plan whose first `recorded`
    /// columns are recorded, `points` values each, and whose `summaries` fold the columns
    /// `summary_columns`.
    pub(crate) fn new(
        probes: [&Probe; 2],
        recorded: usize,
        summaries: &[Summary],
        summary_columns: &[usize],
        points: usize,
    ) -> Self {
        let most = |f: fn(&Probe) -> usize| f(probes[0]).max(f(probes[1]));
        let feeds = probes.map(|probe| {
            let sources: Vec<(usize, Source)> = (probe.real_col.iter().enumerate())
                .map(|(k, &col)| (col, Source::Real(k)))
                .chain(
                    probe
                        .linked
                        .iter()
                        .map(|&(at, col)| (col, Source::Linked(at))),
                )
                .chain(
                    probe
                        .int_col
                        .iter()
                        .enumerate()
                        .map(|(k, &col)| (col, Source::Int(k))),
                )
                .chain(
                    probe
                        .bool_col
                        .iter()
                        .enumerate()
                        .map(|(k, &col)| (col, Source::Bool(k))),
                )
                .collect();
            let source = |col: usize| sources.iter().find(|(c, _)| *c == col).map(|&(_, s)| s);
            Feeds {
                records: (0..recorded)
                    .filter_map(|col| Some((col, source(col)?)))
                    .collect(),
                folds: (summary_columns.iter().enumerate())
                    .filter_map(|(k, &col)| Some((k, source(col)?)))
                    .collect(),
            }
        });
        Self {
            columns: (0..recorded).map(|_| Vec::with_capacity(points)).collect(),
            folds: summaries.iter().map(Fold::new).collect(),
            feeds,
            real: vec![0.0; most(|p| p.real.len())],
            int: vec![0; most(|p| p.int.len())],
            boolean: vec![0; most(|p| p.bool.len())],
        }
    }

    /// Samples the probe of `role`'s FMU s at t_i = t; `linked` are the connection values
    /// read from s at t (the probe's linked Reals; Model Exchange links none).
    #[inline]
    pub(crate) fn sample(
        &mut self,
        s: &mut Instance,
        role: Role,
        probe: &Probe,
        t: f64,
        linked: &[f64],
    ) -> Result<(), String> {
        let (real, int, boolean) = (
            &mut self.real[..probe.real.len()],
            &mut self.int[..probe.int.len()],
            &mut self.boolean[..probe.bool.len()],
        );
        if !real.is_empty() {
            s.get_real(&probe.real, real)?;
        }
        if !int.is_empty() {
            s.get_integer(&probe.int, int)?;
        }
        if !boolean.is_empty() {
            s.get_boolean(&probe.bool, boolean)?;
        }
        let value = |source: Source| match source {
            Source::Real(k) => real[k],
            Source::Int(k) => f64::from(int[k]),
            Source::Bool(k) => f64::from(boolean[k]),
            Source::Linked(at) => linked[at],
        };
        let feeds = &self.feeds[role as usize];
        for &(col, source) in &feeds.records {
            self.columns[col].push(value(source));
        }
        for &(k, source) in &feeds.folds {
            self.folds[k].add(t, value(source));
        }
        Ok(())
    }

    /// The summaries' folds, in the order asked for.
    pub(crate) fn folds(&self) -> &[Fold] {
        &self.folds
    }

    /// The recorded columns, cut to the points every one of them reached (a run that failed
    /// between the controller's and the plant's sample of a point loses that point).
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

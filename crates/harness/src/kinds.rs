//! A run of either kind of plan: its records ([`AnyRun`]) and what its export wrote
//! ([`Exported`]), above the runner, the stand trial and the shots trial.

use crate::error::Result;
use crate::plan::{Kind, Plan};
use crate::record::TrialRecord;
use crate::runner::{self, CellTiming, RunOptions, RunOutput, records_csv, run};
use crate::shots::{ShotsRecord, ShotsTrials};
use crate::sweep::{self, SweepReport};
use std::path::{Path, PathBuf};

/// Run a shots plan.
pub fn run_shots(plan: &Plan, opts: &RunOptions) -> Result<RunOutput<ShotsRecord>> {
    let trials = ShotsTrials::new(plan)?;
    runner::run_trials(plan, &trials, opts)
}

/// The records of a run of either kind.
pub enum AnyRun {
    /// A stand plan's.
    Stand(RunOutput),
    /// A shots plan's.
    Shots(RunOutput<ShotsRecord>),
}

impl AnyRun {
    /// Cells kept from an earlier run.
    pub fn resumed(&self) -> usize {
        match self {
            Self::Stand(r) => r.resumed,
            Self::Shots(r) => r.resumed,
        }
    }

    /// Cell files of an earlier run that did not match and were recomputed.
    pub fn damaged(&self) -> &[PathBuf] {
        match self {
            Self::Stand(r) => &r.damaged,
            Self::Shots(r) => &r.damaged,
        }
    }

    /// Per cell timings.
    pub fn timings(&self) -> &[CellTiming] {
        match self {
            Self::Stand(r) => &r.timings,
            Self::Shots(r) => &r.timings,
        }
    }

    /// Wall seconds of the Monte-Carlo loop and worker threads.
    pub fn loop_and_threads(&self) -> (f64, usize) {
        match self {
            Self::Stand(r) => (r.loop_s, r.threads),
            Self::Shots(r) => (r.loop_s, r.threads),
        }
    }

    /// The records as CSV (the runner's columns).
    pub fn records_csv(&self, what: &str) -> Result<Vec<u8>> {
        match self {
            Self::Stand(r) => records_csv::<_, TrialRecord>(&r.records, what),
            Self::Shots(r) => records_csv::<_, ShotsRecord>(&r.records, what),
        }
    }

    /// Records in all.
    pub fn len(&self) -> usize {
        match self {
            Self::Stand(r) => r.records.len(),
            Self::Shots(r) => r.records.len(),
        }
    }

    /// No records.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Run a plan of either kind.
pub fn run_any(plan: &Plan, opts: &RunOptions) -> Result<AnyRun> {
    Ok(match plan.kind {
        Kind::Stand => AnyRun::Stand(run(plan, opts)?),
        Kind::Shots(_) => AnyRun::Shots(run_shots(plan, opts)?),
    })
}

/// What `sweep` wrote, for either kind of plan.
pub enum Exported {
    /// A stand sweep's report.
    Stand(SweepReport),
    /// A shots experiment's headline figures.
    Shots(crate::shots::Headline),
}

impl Exported {
    /// Figures drawn.
    pub fn figures(&self) -> usize {
        match self {
            Self::Stand(r) => r.figures,
            Self::Shots(h) => h.files.iter().filter(|f| f.ends_with(".svg")).count(),
        }
    }
}

/// Write the files of a run of either kind into `out`: a stand plan's through
/// [`export`], a shots plan's through [`crate::shots::export`]; both with `timings.csv`.
pub fn export_any(plan: &Plan, out: &Path, run: &AnyRun) -> Result<Exported> {
    Ok(match run {
        AnyRun::Stand(r) => Exported::Stand(sweep::export(plan, out, r)?),
        AnyRun::Shots(r) => Exported::Shots(crate::shots::export(plan, r, out)?),
    })
}

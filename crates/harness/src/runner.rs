//! The one Monte-Carlo runner behind `reproduce` and `sweep`: every (cell, trial) on rayon,
//! simulate -> fit -> evaluate, typed records, resumable from per-cell files.
//!
//! Trial `t` is seeded by `(experiment seed, t)` in every cell (common random numbers), so
//! the records do not depend on the number of threads, on the order in which trials
//! finish, or on which other cells the plan has. With an output folder, each cell's records
//! go to `cells/cell-NNNN.csv` atomically when its last trial finishes, followed by a
//! manifest `cells/cell-NNNN.json` (plan fingerprint, trial count, record count, checksum);
//! `resume` keeps exactly the cells whose manifest and file agree with this plan.

use crate::error::{Error, Result};
use crate::plan::Plan;
use crate::progress::Progress;
use crate::record::TrialRecord;
use crate::stats::fnv1a;
pub use crate::trial::PhaseTimes;
use crate::trial::{self, Buffers, CellMethods, Fitted};
use formats::atomic;
use rayon::prelude::*;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use simulator::{Simulator, Trial};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

/// How to run a plan.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Folder for the per-cell files (the resume state); `None`: keep everything in memory.
    pub state_dir: Option<PathBuf>,
    /// Keep the cells an earlier run of the same plan finished.
    pub resume: bool,
    /// `(cell, trial)` pairs to run again in detail: every fit kept, with its
    /// identifiability report (what `reproduce` shows of trial 0).
    pub detail: Vec<(usize, usize)>,
    /// Progress on stderr.
    pub progress: bool,
    /// Run only this shard's (cell, trial range) pieces; the resume state is then scoped to
    /// the shard (its fingerprint includes the pieces).
    pub shard: Option<crate::shard::partition::Shard>,
}

/// A trial run in detail.
pub struct Detail {
    /// Cell index.
    pub cell: usize,
    /// Trial index.
    pub trial: usize,
    /// Its seed.
    pub seed: u64,
    /// The simulated stand.
    pub stand: Trial,
    /// Per method (plan order), the fit and its test errors, or the error.
    pub fits: Vec<std::result::Result<Fitted, String>>,
}

/// The runner's own account of where the time went, per cell (wall times: not
/// reproducible, so they go to `timings.csv` only).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CellTiming {
    /// Cell index.
    pub cell: usize,
    /// Trials run in this process (0 for a resumed cell's own timing, kept from its run).
    pub trials: usize,
    /// Thread seconds simulating.
    pub simulate_s: f64,
    /// Thread seconds fitting (all methods).
    pub fit_s: f64,
    /// Thread seconds evaluating.
    pub evaluate_s: f64,
    /// Thread seconds fitting, per method (plan order).
    pub fit_per_method_s: Vec<f64>,
    /// Wall seconds from the cell's first trial to its last.
    pub wall_s: f64,
}

/// One kind of trial, as the runner sees it: how to run trial `t` of cell `c` into its
/// records (one per row of [`Plan::rows`]), with per-worker buffers. The runner does the
/// rest the same way for every kind: seeds, rayon, per-cell files, resume, shards,
/// progress and timings.
pub trait Trials: Sync {
    /// One row of `trials.csv` (and of the per-cell resume files).
    type Record: Record;
    /// What a worker keeps between its trials.
    type Buffers: Default + Send;
    /// Run trial `trial` (seed `seed`) of cell `cell`: its records, in row order. `times`
    /// and `per_row` (one slot per row) get the worker's thread seconds.
    fn run_trial(
        &self,
        cell: usize,
        trial: usize,
        seed: u64,
        buf: &mut Self::Buffers,
        times: &mut PhaseTimes,
        per_row: &mut [f64],
    ) -> Vec<Self::Record>;
}

/// A record of the runner: one row of one trial, as the per-cell files, shards and the
/// merge keep it.
pub trait Record: Serialize + DeserializeOwned + Clone + Send + Sync {
    /// Its cell.
    fn cell(&self) -> usize;
    /// Its trial.
    fn trial(&self) -> usize;
    /// Whether it is row `index` of the plan, labelled `label`.
    fn is_row(&self, index: usize, label: &str) -> bool;
}

impl Record for TrialRecord {
    fn cell(&self) -> usize {
        self.cell
    }
    fn trial(&self) -> usize {
        self.trial
    }
    fn is_row(&self, _: usize, label: &str) -> bool {
        self.method == label
    }
}

/// The stand trials of a plan: every method fitted to the simulated stand and evaluated
/// on its test sets.
pub struct StandTrials<'a> {
    plan: &'a Plan,
    sims: Vec<Simulator>,
    built: Vec<CellMethods>,
    well: Option<crate::well::Well>,
}

impl<'a> StandTrials<'a> {
    /// Build the simulators and the methods of every cell.
    pub fn new(plan: &'a Plan) -> Result<Self> {
        Ok(Self {
            plan,
            sims: simulators(plan)?,
            built: plan
                .cells
                .iter()
                .map(|c| {
                    CellMethods::build(&plan.methods, c, false).map_err(|e| Error::Invalid {
                        file: plan.source.clone(),
                        message: format!("{}: {e}", c.describe()),
                    })
                })
                .collect::<Result<Vec<_>>>()?,
            well: plan
                .well
                .as_ref()
                .map(|w| crate::well::Well::load(w, &plan.source))
                .transpose()?,
        })
    }
}

impl Trials for StandTrials<'_> {
    type Record = TrialRecord;
    type Buffers = Buffers;

    fn run_trial(
        &self,
        c: usize,
        t: usize,
        seed: u64,
        buf: &mut Buffers,
        times: &mut PhaseTimes,
        per_row: &mut [f64],
    ) -> Vec<TrialRecord> {
        let t0 = Instant::now();
        buf.simulate(&self.sims[c], seed);
        times.simulate = t0.elapsed().as_secs_f64();
        let fits = buf.fit_all(&self.built[c], times, per_row);
        let t1 = Instant::now();
        let b = self.plan.cells[c].scenario.b;
        let records = fits
            .iter()
            .zip(&self.plan.methods)
            .map(|(f, m)| {
                let td = match (&self.well, f, buf.trial()) {
                    (Some(w), Ok(fit), Some(tr)) => w.td_error(&tr.truth, &fit.fit.calibration, b),
                    _ => None,
                };
                trial::record(c, t, seed, &m.label, f, td)
            })
            .collect();
        times.evaluate += t1.elapsed().as_secs_f64();
        records
    }
}

/// A simulator per cell.
pub(crate) fn simulators(plan: &Plan) -> Result<Vec<Simulator>> {
    plan.cells
        .iter()
        .map(|c| {
            Simulator::new(&c.scenario).map_err(|cause| Error::Simulator {
                context: format!("{}: {}", plan.source, c.describe()),
                cause,
            })
        })
        .collect()
}

/// What a run produced.
pub struct RunOutput<R = TrialRecord> {
    /// One record per (cell, trial, row), in that order.
    pub records: Vec<R>,
    /// The trials asked for in detail.
    pub details: Vec<Detail>,
    /// Per cell timings.
    pub timings: Vec<CellTiming>,
    /// Cells kept from an earlier run.
    pub resumed: usize,
    /// Cell files of an earlier run that did not match and were recomputed.
    pub damaged: Vec<PathBuf>,
    /// Wall seconds of the Monte-Carlo loop.
    pub loop_s: f64,
    /// Worker threads.
    pub threads: usize,
}

#[derive(Debug, Serialize, Deserialize, PartialEq)]
struct CellManifest {
    fingerprint: String,
    cell: usize,
    trials: usize,
    records: usize,
    checksum: String,
    timing: CellTiming,
}

#[derive(Debug, Serialize, Deserialize)]
struct PlanState {
    experiment: String,
    fingerprint: String,
    trials: usize,
    cells: usize,
}

fn cell_csv(dir: &Path, c: usize) -> PathBuf {
    dir.join(format!("cell-{c:04}.csv"))
}

fn cell_manifest(dir: &Path, c: usize) -> PathBuf {
    dir.join(format!("cell-{c:04}.json"))
}

/// Records per piece when [`records_csv`] writes in parallel: below two pieces' worth the
/// records are written in one piece (a sweep cell of 200 trials is a few hundred records).
const CSV_PIECE: usize = 2048;

/// Records as CSV text with a header (the columns are the record's fields). Large sets are
/// written in pieces in parallel and joined: the same bytes as one writer (each piece
/// but the first without the header), so the output does not depend on the thread count.
pub fn records_csv<R, T>(records: &[R], what: &str) -> Result<Vec<u8>>
where
    R: std::borrow::Borrow<T> + Sync,
    T: Serialize,
{
    let piece = |rows: &[R], header: bool| -> Result<Vec<u8>> {
        let err = |cause| Error::Csv {
            what: what.into(),
            cause,
        };
        let mut w = csv::WriterBuilder::new()
            .has_headers(header)
            .from_writer(Vec::new());
        for r in rows {
            w.serialize(r.borrow()).map_err(err)?;
        }
        w.into_inner().map_err(|e| err(e.into_error().into()))
    };
    if records.len() < 2 * CSV_PIECE {
        return piece(records, true);
    }
    let pieces = records
        .par_chunks(CSV_PIECE)
        .enumerate()
        .map(|(i, rows)| piece(rows, i == 0))
        .collect::<Result<Vec<_>>>()?;
    Ok(pieces.concat())
}

/// Parse records written by [`records_csv`].
pub fn parse_records<R: DeserializeOwned>(bytes: &[u8], what: &str) -> Result<Vec<R>> {
    csv::Reader::from_reader(bytes)
        .deserialize()
        .collect::<std::result::Result<Vec<R>, _>>()
        .map_err(|cause| Error::Csv {
            what: what.into(),
            cause,
        })
}

/// A cell kept from an earlier run, if its manifest and records agree with the plan.
fn load_cell<R: DeserializeOwned>(
    dir: &Path,
    rows: usize,
    c: usize,
    fp: &str,
    trials: usize,
) -> std::result::Result<Option<(Vec<R>, CellTiming)>, PathBuf> {
    let mpath = cell_manifest(dir, c);
    let Ok(text) = std::fs::read_to_string(&mpath) else {
        return Ok(None);
    };
    let m: CellManifest = serde_json::from_str(&text).map_err(|_| mpath.clone())?;
    let cpath = cell_csv(dir, c);
    let bytes = std::fs::read(&cpath).map_err(|_| cpath.clone())?;
    let expected = trials * rows;
    if m.fingerprint != fp
        || m.cell != c
        || m.trials != trials
        || m.records != expected
        || m.checksum != format!("{:016x}", fnv1a(&bytes))
    {
        return Err(cpath);
    }
    let recs = parse_records(&bytes, &cpath.display().to_string()).map_err(|_| cpath.clone())?;
    if recs.len() != expected {
        return Err(cpath);
    }
    Ok(Some((recs, m.timing)))
}

struct CellState<R> {
    rows: Mutex<Vec<Option<Vec<R>>>>,
    times: Mutex<(PhaseTimes, Vec<f64>)>,
    remaining: AtomicUsize,
    started: Mutex<Option<Instant>>,
}

/// Run a stand plan (its records are [`TrialRecord`]s; a shots plan runs through
/// [`run_shots`], either through [`run_any`]).
pub fn run(plan: &Plan, opts: &RunOptions) -> Result<RunOutput> {
    if plan.shots().is_some() {
        return Err(Error::Invalid {
            file: plan.source.clone(),
            message: "a shots experiment: its trials are scored by leave-one-out (run it with `incal sweep`)".into(),
        });
    }
    let trials = StandTrials::new(plan)?;
    let mut out = run_trials(plan, &trials, opts)?;
    let n_methods = plan.methods.len();
    for &(c, t) in &opts.detail {
        let Some(cell) = plan.cells.get(c) else {
            continue;
        };
        let methods =
            CellMethods::build(&plan.methods, cell, true).map_err(|e| Error::Invalid {
                file: plan.source.clone(),
                message: format!("{}: {e}", cell.describe()),
            })?;
        let seed = plan.trial_seed(t);
        let mut buf = Buffers::default();
        buf.simulate(&trials.sims[c], seed);
        let mut times = PhaseTimes::default();
        let fits = buf.fit_all(&methods, &mut times, &mut vec![0.0; n_methods]);
        let stand = buf.trial().cloned().ok_or_else(|| Error::Invalid {
            file: plan.source.clone(),
            message: "no trial was simulated".into(),
        })?;
        out.details.push(Detail {
            cell: c,
            trial: t,
            seed,
            stand,
            fits,
        });
    }
    Ok(out)
}

/// The one Monte-Carlo loop: every (cell, trial) of the plan (of the shard) through
/// `trials`, with the resume state of `opts`.
pub fn run_trials<T: Trials>(
    plan: &Plan,
    trials: &T,
    opts: &RunOptions,
) -> Result<RunOutput<T::Record>> {
    faer::set_global_parallelism(faer::Par::Seq);
    let n_cells = plan.cells.len();
    let n_methods = plan.rows().len();
    let fp = match &opts.shard {
        Some(s) => format!("{:016x}", s.fingerprint(plan.fingerprint())),
        None => format!("{:016x}", plan.fingerprint()),
    };
    // Trials of each cell this run computes (all of them without a shard).
    let counts: Vec<usize> = (0..n_cells)
        .map(|c| opts.shard.as_ref().map_or(plan.trials, |s| s.trials_in(c)))
        .collect();
    // The resume state: check the folder first, so a bad location fails before any work.
    let mut kept: Vec<Option<(Vec<T::Record>, CellTiming)>> = (0..n_cells).map(|_| None).collect();
    let mut damaged = Vec::new();
    if let Some(dir) = &opts.state_dir {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        let state_path = dir.join("plan.json");
        if opts.resume && state_path.exists() {
            let text =
                std::fs::read_to_string(&state_path).map_err(|e| Error::io(&state_path, e))?;
            let old: PlanState = serde_json::from_str(&text).map_err(|e| Error::Resume {
                path: state_path.clone(),
                message: format!("not a plan state file ({e}): run without --resume to start over"),
            })?;
            if old.fingerprint != fp {
                return Err(Error::Resume {
                    path: state_path,
                    message: format!(
                        "written for a different plan (fingerprint {}, this plan with {} trials per cell is {fp}): run without --resume to start over, or choose another output folder",
                        old.fingerprint, plan.trials
                    ),
                });
            }
            for (c, k) in kept.iter_mut().enumerate() {
                if counts[c] == 0 {
                    continue;
                }
                match load_cell(dir, n_methods, c, &fp, counts[c]) {
                    Ok(v) => *k = v,
                    Err(p) => damaged.push(p),
                }
            }
        } else {
            for c in 0..n_cells {
                for f in [cell_csv(dir, c), cell_manifest(dir, c)] {
                    if f.exists() {
                        std::fs::remove_file(&f).map_err(|e| Error::io(&f, e))?;
                    }
                }
            }
        }
        let state = PlanState {
            experiment: plan.name.clone(),
            fingerprint: fp.clone(),
            trials: plan.trials,
            cells: n_cells,
        };
        write_json(&state_path, &state)?;
    }
    let resumed = kept.iter().filter(|k| k.is_some()).count();

    let jobs: Vec<(usize, usize)> = (0..n_cells)
        .filter(|&c| kept[c].is_none())
        .flat_map(|c| (0..plan.trials).map(move |t| (c, t)))
        .filter(|&(c, t)| opts.shard.as_ref().is_none_or(|s| s.contains(c, t)))
        .collect();
    let state: Vec<CellState<T::Record>> = (0..n_cells)
        .map(|c| CellState {
            rows: Mutex::new(vec![None; plan.trials]),
            times: Mutex::new((PhaseTimes::default(), vec![0.0; n_methods])),
            remaining: AtomicUsize::new(counts[c]),
            started: Mutex::new(None),
        })
        .collect();
    let failure: Mutex<Option<Error>> = Mutex::new(None);
    let abort = AtomicBool::new(false);
    let progress = opts
        .progress
        .then(|| Progress::new(jobs.len() as u64, "trials"));
    let loop_start = Instant::now();
    let finished: Mutex<Vec<Option<CellTiming>>> = Mutex::new(vec![None; n_cells]);
    jobs.par_iter()
        .for_each_init(T::Buffers::default, |buf, &(c, t)| {
            if abort.load(Ordering::Relaxed) {
                return;
            }
            let st = &state[c];
            if let Ok(mut s) = st.started.lock() {
                s.get_or_insert_with(Instant::now);
            }
            let seed = plan.trial_seed(t);
            let mut times = PhaseTimes::default();
            let mut per_method = vec![0.0; n_methods];
            let rows = trials.run_trial(c, t, seed, buf, &mut times, &mut per_method);
            if let Ok(mut tm) = st.times.lock() {
                tm.0 += times;
                for (a, b) in tm.1.iter_mut().zip(&per_method) {
                    *a += b;
                }
            }
            if let Ok(mut r) = st.rows.lock() {
                r[t] = Some(rows);
            }
            if st.remaining.fetch_sub(1, Ordering::AcqRel) == 1 {
                let timing = cell_timing(c, st);
                if let Some(dir) = &opts.state_dir
                    && let Err(e) = write_cell(dir, c, st, &fp, counts[c], &timing)
                {
                    abort.store(true, Ordering::Relaxed);
                    if let Ok(mut f) = failure.lock() {
                        f.get_or_insert(e);
                    }
                }
                if let Ok(mut f) = finished.lock() {
                    f[c] = Some(timing);
                }
            }
            if let Some(p) = &progress {
                p.inc(1);
            }
        });
    if let Some(p) = &progress {
        p.finish();
    }
    if let Some(e) = failure.into_inner().ok().flatten() {
        return Err(e);
    }
    let loop_s = loop_start.elapsed().as_secs_f64();
    let finished = finished.into_inner().unwrap_or_default();

    let mut records = Vec::with_capacity(n_cells * plan.trials * n_methods);
    let mut timings = Vec::with_capacity(n_cells);
    for (c, k) in kept.into_iter().enumerate() {
        if counts[c] == 0 {
            continue;
        }
        match k {
            Some((recs, mut timing)) => {
                records.extend(recs);
                timing.trials = 0;
                timings.push(timing);
            }
            None => {
                let rows = state[c]
                    .rows
                    .lock()
                    .map(|mut r| std::mem::take(&mut *r))
                    .unwrap_or_default();
                records.extend(rows.into_iter().flatten().flatten());
                timings.push(finished[c].clone().unwrap_or_default());
            }
        }
    }

    Ok(RunOutput {
        records,
        details: Vec::new(),
        timings,
        resumed,
        damaged,
        loop_s,
        threads: rayon::current_num_threads(),
    })
}

fn cell_timing<R>(c: usize, st: &CellState<R>) -> CellTiming {
    let wall_s = st
        .started
        .lock()
        .ok()
        .and_then(|s| s.map(|t| t.elapsed().as_secs_f64()))
        .unwrap_or(0.0);
    let (pt, per) = st.times.lock().map(|t| t.clone()).unwrap_or_default();
    let trials = st
        .rows
        .lock()
        .map(|r| r.iter().flatten().count())
        .unwrap_or(0);
    CellTiming {
        cell: c,
        trials,
        simulate_s: pt.simulate,
        fit_s: pt.fit,
        evaluate_s: pt.evaluate,
        fit_per_method_s: per,
        wall_s,
    }
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|cause| Error::Json {
        what: path.display().to_string(),
        cause,
    })?;
    atomic::write(path, text.as_bytes()).map_err(|e| Error::io(path, e))
}

fn write_cell<R: Serialize + Sync>(
    dir: &Path,
    c: usize,
    st: &CellState<R>,
    fp: &str,
    trials: usize,
    timing: &CellTiming,
) -> Result<()> {
    let path = cell_csv(dir, c);
    let (bytes, n_records) = {
        let guard = st.rows.lock();
        let rows: Vec<&R> = match &guard {
            Ok(r) => r.iter().flatten().flatten().collect(),
            Err(_) => Vec::new(),
        };
        (
            records_csv::<_, R>(&rows, &path.display().to_string())?,
            rows.len(),
        )
    };
    atomic::write(&path, &bytes).map_err(|e| Error::io(&path, e))?;
    let manifest = CellManifest {
        fingerprint: fp.into(),
        cell: c,
        trials,
        records: n_records,
        checksum: format!("{:016x}", fnv1a(&bytes)),
        timing: timing.clone(),
    };
    // The manifest last: a cell counts as done once its manifest agrees with its file.
    write_json(&cell_manifest(dir, c), &manifest)
}

//! The split of a plan into shards: `K/N`, pieces, the cost model and the partition.

use super::error::{Error, Result, io};
pub use crate::cost::default_fit_cost;
use crate::plan::{Kind, Plan};
use crate::stats::fnv1a;
use calib::MethodSpec;
use calib::spec::RbfDesign;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;
use std::str::FromStr;

/// `K/N`: shard `K` (from 0, as Slurm's `SLURM_ARRAY_TASK_ID` and Kubernetes'
/// `JOB_COMPLETION_INDEX`) of `N`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct ShardId {
    /// The shard, `0 <= index < count`.
    pub index: usize,
    /// How many shards.
    pub count: usize,
}

impl fmt::Display for ShardId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for ShardId {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        let bad = |reason: &str| Error::ShardId {
            given: s.into(),
            reason: reason.into(),
        };
        let (k, n) = s.split_once('/').ok_or_else(|| bad("no `/`"))?;
        let index: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad("K must be less than N (shards count from 0)"));
        }
        Ok(Self { index, count })
    }
}

/// A cell and a contiguous range of its trials, `start..end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Piece {
    /// Cell index.
    pub cell: usize,
    /// First trial.
    pub start: usize,
    /// One past the last trial.
    pub end: usize,
}

impl Piece {
    /// Trials in the piece.
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.start)
    }

    /// Whether it holds no trial.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl fmt::Display for Piece {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.len() == 1 {
            write!(f, "cell {} trial {}", self.cell, self.start)
        } else {
            write!(f, "cell {} trials {}..{}", self.cell, self.start, self.end)
        }
    }
}

pub(crate) fn list(pieces: &[Piece]) -> String {
    const SHOWN: usize = 8;
    let mut s = pieces
        .iter()
        .take(SHOWN)
        .map(Piece::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    if pieces.len() > SHOWN {
        s.push_str(&format!(" and {} more pieces", pieces.len() - SHOWN));
    }
    s
}

/// One shard: its id and its pieces (in (cell, trial) order, disjoint).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// `K/N`.
    pub id: ShardId,
    /// Its pieces.
    pub pieces: Vec<Piece>,
}

impl Shard {
    /// Trials of `cell` in this shard.
    pub fn trials_in(&self, cell: usize) -> usize {
        self.pieces
            .iter()
            .filter(|p| p.cell == cell)
            .map(Piece::len)
            .sum()
    }

    /// Whether trial `t` of `cell` is in this shard.
    pub fn contains(&self, cell: usize, t: usize) -> bool {
        self.pieces
            .iter()
            .any(|p| p.cell == cell && (p.start..p.end).contains(&t))
    }

    /// Trials in the shard.
    pub fn trials(&self) -> usize {
        self.pieces.iter().map(Piece::len).sum()
    }

    /// The fingerprint of the shard's resume state: the plan's and the pieces', so a shard
    /// never resumes from another shard's files.
    pub fn fingerprint(&self, plan_fingerprint: u64) -> u64 {
        let json = serde_json::to_string(&(plan_fingerprint, &self.pieces)).unwrap_or_default();
        fnv1a(json.as_bytes())
    }

    /// Its expected cost under a model.
    pub fn cost(&self, model: &CostModel) -> u64 {
        self.pieces
            .iter()
            .map(|p| model.trial_cost(p.cell) * p.len() as u64)
            .sum()
    }
}

/// Expected cost of one trial, per cell and method, in microseconds of one core (the
/// default table's units are the same, for a reference core).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostModel {
    /// Per cell: simulating and evaluating one trial (shared by the methods).
    pub overhead: Vec<u64>,
    /// Per cell and method (plan order): fitting one trial.
    pub fit: Vec<Vec<u64>>,
    /// Where the costs come from, for the manifest.
    pub source: String,
}

impl CostModel {
    /// The default table ([`default_fit_cost`]), scaled per cell by its training positions
    /// (sensor-model fits linearly, dense RBF designs as `n^3`, OLS as `n^2`), plus the
    /// simulation and evaluation of the trial (linear in the positions).
    pub fn table(plan: &Plan) -> Self {
        let mut overhead = Vec::with_capacity(plan.cells.len());
        let mut fit = Vec::with_capacity(plan.cells.len());
        let rows = plan.rows().len();
        for cell in &plan.cells {
            let sc = &cell.scenario;
            let n = sc.train_positions as f64 / 100.0;
            let nt = sc.test_positions as f64 / 25.0;
            overhead.push((30.0 * n + 10.0 * nt * rows as f64).round().max(1.0) as u64);
            let costs: Vec<f64> = match &plan.kind {
                Kind::Stand => plan
                    .methods
                    .iter()
                    .map(|m| {
                        let scale = match &m.spec {
                            MethodSpec::Rbf(s) if s.rbf_design == RbfDesign::Ols => n * n,
                            MethodSpec::Rbf(_) => n * n * n,
                            _ => n,
                        };
                        default_fit_cost(&m.spec) * scale
                    })
                    .collect(),
                Kind::Shots(sp) => {
                    let pattern = cell.shots.as_ref().unwrap_or(&sp.pattern);
                    crate::cost::default_row_costs(sp, pattern, n)
                }
            };
            fit.push(costs.iter().map(|c| c.round().max(1.0) as u64).collect());
        }
        Self {
            overhead,
            fit,
            source: "default table".into(),
        }
    }

    /// Costs measured by an earlier run of the same cells and methods: its `timings.csv`
    /// (thread seconds fitting per cell and method, simulating and evaluating per cell). The
    /// earlier run may have had any number of trials per cell (only ratios matter for the
    /// split), the same in every cell.
    pub fn from_timings(plan: &Plan, path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(io(path))?;
        let bad = |message: String| Error::Costs {
            path: path.to_path_buf(),
            message,
        };
        let n_c = plan.cells.len();
        let rows = plan.rows();
        let n_m = rows.len();
        let mut fit: Vec<Vec<Option<f64>>> = vec![vec![None; n_m]; n_c];
        let mut overhead = vec![0.0; n_c];
        let mut rd = csv::Reader::from_reader(text.as_bytes());
        let headers = rd
            .headers()
            .map_err(|e| bad(format!("not a timings.csv ({e})")))?
            .clone();
        if headers.iter().collect::<Vec<_>>() != ["what", "method", "stage", "seconds"] {
            return Err(bad(
                "not an `incal sweep` timings.csv (expected the columns what,method,stage,seconds)"
                    .into(),
            ));
        }
        for (line, row) in rd.records().enumerate() {
            let row = row.map_err(|e| bad(format!("row {}: {e}", line + 2)))?;
            let (what, method, stage, secs) = (&row[0], &row[1], &row[2], &row[3]);
            let Some(c) = stage
                .strip_prefix("cell ")
                .and_then(|c| c.parse::<usize>().ok())
            else {
                continue;
            };
            if c >= n_c {
                return Err(bad(format!(
                    "row {}: cell {c}, but this plan has {n_c} cells: the timings are of another plan",
                    line + 2
                )));
            }
            let s: f64 = secs.parse().map_err(|_| {
                bad(format!(
                    "row {}: seconds `{secs}` is not a number",
                    line + 2
                ))
            })?;
            match (what, method.is_empty()) {
                ("fit (thread s)", false) => {
                    let m = rows.iter().position(|p| p == method).ok_or_else(|| {
                        bad(format!(
                            "row {}: method `{method}` is not a method of this plan",
                            line + 2
                        ))
                    })?;
                    fit[c][m] = Some(s);
                }
                ("simulate (thread s)" | "evaluate (thread s)", true) => overhead[c] += s,
                _ => {}
            }
        }
        let mut out = Vec::with_capacity(n_c);
        for (c, row) in fit.into_iter().enumerate() {
            let mut v = Vec::with_capacity(n_m);
            for (m, x) in row.into_iter().enumerate() {
                let x = x.ok_or_else(|| {
                    bad(format!(
                        "no fit time of cell {c}, method `{}`: the timings are of another plan",
                        rows[m]
                    ))
                })?;
                v.push(((x * 1e6).round() as u64).max(1));
            }
            out.push(v);
        }
        Ok(Self {
            overhead: overhead
                .iter()
                .map(|s| ((s * 1e6).round() as u64).max(1))
                .collect(),
            fit: out,
            source: format!("measured: {}", path.display()),
        })
    }

    /// Expected cost of one trial of `cell` (all methods).
    pub fn trial_cost(&self, cell: usize) -> u64 {
        self.overhead.get(cell).copied().unwrap_or(1)
            + self.fit.get(cell).map_or(0, |f| f.iter().sum::<u64>())
    }

    /// Expected cost of the whole plan.
    pub fn total(&self, plan: &Plan) -> u64 {
        (0..plan.cells.len())
            .map(|c| self.trial_cost(c) * plan.trials as u64)
            .sum()
    }
}

/// Split a plan into `count` shards of nearly equal expected cost. Deterministic (integer
/// costs): every process computes the same split.
pub fn partition(plan: &Plan, model: &CostModel, count: usize) -> Result<Vec<Shard>> {
    let pairs = plan.cells.len() * plan.trials;
    if count == 0 || count > pairs {
        return Err(Error::TooManyShards {
            shards: count,
            pairs,
        });
    }
    let total = u128::from(model.total(plan).max(1));
    let n = count as u128;
    let mut shards: Vec<Shard> = (0..count)
        .map(|index| Shard {
            id: ShardId { index, count },
            pieces: Vec::new(),
        })
        .collect();
    let mut before: u128 = 0;
    for c in 0..plan.cells.len() {
        let w = u128::from(model.trial_cost(c));
        for t in 0..plan.trials {
            // the shard whose interval [k W/N, (k+1) W/N) holds this trial's midpoint
            let k = (((2 * before + w) * n) / (2 * total)).min(n - 1) as usize;
            before += w;
            let pieces = &mut shards[k].pieces;
            match pieces.last_mut() {
                Some(p) if p.cell == c && p.end == t => p.end = t + 1,
                _ => pieces.push(Piece {
                    cell: c,
                    start: t,
                    end: t + 1,
                }),
            }
        }
    }
    if let Some(s) = shards.iter().find(|s| s.pieces.is_empty()) {
        return Err(Error::EmptyShard {
            index: s.id.index,
            count,
            share: (total / n) as u64,
        });
    }
    Ok(shards)
}

/// The longest shard's expected cost over the mean (1 = perfectly balanced).
pub fn imbalance(shards: &[Shard], model: &CostModel) -> f64 {
    let costs: Vec<f64> = shards.iter().map(|s| s.cost(model) as f64).collect();
    let mean = costs.iter().sum::<f64>() / costs.len().max(1) as f64;
    let max = costs.iter().copied().fold(0.0, f64::max);
    if mean > 0.0 { max / mean } else { 1.0 }
}

/// Shards needed so that none takes more than `target_s` seconds on `cores` cores, from
/// per-trial costs in microseconds (e.g. [`CostModel::measure`]), at most one per
/// (cell, trial) pair.
pub fn shards_needed(plan: &Plan, model: &CostModel, target_s: f64, cores: usize) -> usize {
    let core_s = model.total(plan) as f64 / 1e6;
    let per_shard = target_s.max(1e-9) * cores.max(1) as f64;
    let n = (core_s / per_shard).ceil().max(1.0) as usize;
    n.min(plan.cells.len() * plan.trials).max(1)
}

//! Sweeps beyond one machine: a plan split into shards that any scheduler can run (a Slurm
//! job array, a Kubernetes Indexed Job), and the merge of their outputs into exactly the
//! records one machine would have produced.
//!
//! A shard is a set of pieces, each a cell and a contiguous range of its trials. The
//! (cell, trial) pairs are laid out in the runner's order (cell by cell, trials in order),
//! each weighted by its expected cost under a [`CostModel`], and cut into `N` contiguous
//! runs of nearly equal total cost: trial `i` goes to the shard whose cost interval holds
//! the midpoint of its own. The longest shard is then at most the mean plus one trial's
//! cost. Costs are integers, so every process computes the same split.
//!
//! Trial `t` is seeded by `(experiment seed, t)` in every cell, so a shard's records do not
//! depend on `N` or on which other pieces run where; [`merge`] only has to check that the
//! shards come from one plan and cover every (cell, trial) exactly once.
//!
//! A shard's folder: `shard.json` (the [`ShardManifest`], written last: a folder without it
//! is not a finished shard), `records.csv` (its records, the runner's CSV), `experiment.toml`
//! (the experiment text, so the merge can rebuild the plan and check its fingerprint),
//! `timings.json` (the runner's account) and `cells/` (the runner's resume state, scoped to
//! the shard).

mod error;
pub mod partition;

use error::io;
pub use error::{Error, Result};
use partition::list;
pub use partition::*;

pub use crate::cost::default_fit_cost;
use crate::kinds::AnyRun;
use crate::plan::{Kind, Plan, PlanBuilder};
use crate::runner::{self, CellTiming, Record, RunOptions, RunOutput};
use crate::stats::fnv1a;
use formats::atomic;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

impl CostModel {
    /// Per-trial costs measured here: `trials` trials of every cell (each method), from the
    /// runner's thread times. Wall-clock dependent: use it to size a split (`--plan`), never
    /// to make one (every shard must compute the same split).
    pub fn measure(plan: &Plan, trials: usize) -> Result<Self> {
        let mut small = plan.clone();
        small.trials = trials.clamp(1, plan.trials);
        let run = crate::kinds::run_any(&small, &RunOptions::default())?;
        let per = |s: f64| ((s / small.trials as f64 * 1e6).round() as u64).max(1);
        let mut overhead = vec![1; plan.cells.len()];
        let mut fit = vec![vec![1; plan.rows().len()]; plan.cells.len()];
        for t in run.timings() {
            if t.cell < plan.cells.len() {
                overhead[t.cell] = per(t.simulate_s + t.evaluate_s);
                fit[t.cell] = t.fit_per_method_s.iter().map(|&s| per(s)).collect();
            }
        }
        Ok(Self {
            overhead,
            fit,
            source: format!(
                "measured here: {} trials per cell, {} threads",
                small.trials,
                run.loop_and_threads().1
            ),
        })
    }
}

/// A file of a shard folder and its checksum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileSum {
    /// Bytes.
    pub bytes: u64,
    /// FNV-1a 64 of the bytes, hex.
    pub fnv1a: String,
}

impl FileSum {
    fn of(bytes: &[u8]) -> Self {
        Self {
            bytes: bytes.len() as u64,
            fnv1a: format!("{:016x}", fnv1a(bytes)),
        }
    }
}

/// A piece of a finished shard: where its records are and their checksum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PieceRecord {
    /// The piece.
    #[serde(flatten)]
    pub piece: Piece,
    /// Records (trials x methods).
    pub records: usize,
    /// The runner's resume file of the piece's cell, relative to the shard folder.
    pub file: String,
    /// Its checksum.
    pub checksum: FileSum,
}

/// `shard.json`: what a finished shard holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShardManifest {
    /// `incal-shard/1`.
    pub format: String,
    /// Experiment name.
    pub experiment: String,
    /// Plan fingerprint, hex.
    pub fingerprint: String,
    /// `K/N`.
    pub shard: ShardId,
    /// Trials per cell of the plan (with `--trials`).
    pub trials: usize,
    /// Seed of the plan (with `--seed`).
    pub seed: u64,
    /// Cells of the plan.
    pub cells: usize,
    /// Method labels, plan order.
    pub methods: Vec<String>,
    /// The cost model of the split.
    pub cost_model: String,
    /// Expected cost of this shard under that model.
    pub expected_cost: u64,
    /// The pieces.
    pub pieces: Vec<PieceRecord>,
    /// Records in `records.csv`.
    pub records: usize,
    /// Checksums of `records.csv`, `experiment.toml` and `timings.json`.
    pub files: BTreeMap<String, FileSum>,
}

/// The format tag of [`ShardManifest`].
pub const FORMAT: &str = "incal-shard/1";

/// `timings.json`: the shard's run, as the runner accounts it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ShardTimings {
    /// Wall seconds of the Monte-Carlo loop.
    pub loop_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// Per cell of the shard.
    pub cells: Vec<CellTiming>,
}

/// How to run one shard.
#[derive(Debug, Clone)]
pub struct ShardRun<'a> {
    /// The experiment TOML text the plan was built from (stored for the merge).
    pub experiment_toml: &'a str,
    /// The shard.
    pub id: ShardId,
    /// The cost model of the split (the same for every shard of a split).
    pub model: &'a CostModel,
    /// Keep the pieces an earlier run of this shard finished.
    pub resume: bool,
    /// Progress on stderr.
    pub progress: bool,
}

/// What a shard run did.
pub struct ShardReport {
    /// The manifest written.
    pub manifest: ShardManifest,
    /// Pieces kept from an earlier run.
    pub resumed: usize,
    /// Resume files that did not verify and were recomputed.
    pub damaged: Vec<PathBuf>,
    /// Threads.
    pub threads: usize,
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic::write(path, bytes).map_err(io(path))
}

fn to_json<T: Serialize>(v: &T, what: &Path) -> Result<Vec<u8>> {
    serde_json::to_vec_pretty(v)
        .map_err(|cause| {
            Error::Harness(crate::Error::Json {
                what: what.display().to_string(),
                cause,
            })
        })
        .map(|mut v| {
            v.push(b'\n');
            v
        })
}

/// Run shard `id` of `plan` into `out`: its records, the experiment text, its timings and,
/// last, its manifest. With `resume`, pieces whose resume files verify are kept; a folder
/// of another shard or plan is refused.
pub fn run_shard(plan: &Plan, out: &Path, r: &ShardRun<'_>) -> Result<ShardReport> {
    let shards = partition(plan, r.model, r.id.count)?;
    let shard = shards
        .into_iter()
        .nth(r.id.index)
        .ok_or_else(|| Error::ShardId {
            given: r.id.to_string(),
            reason: "K must be less than N".into(),
        })?;
    std::fs::create_dir_all(out).map_err(io(out))?;
    let fp = format!("{:016x}", plan.fingerprint());
    let mpath = out.join("shard.json");
    if mpath.exists() {
        if r.resume {
            let old = read_manifest(out)?;
            let pieces: Vec<Piece> = old.pieces.iter().map(|p| p.piece).collect();
            if old.fingerprint != fp || old.shard != r.id || pieces != shard.pieces {
                return Err(Error::OtherShard {
                    dir: out.to_path_buf(),
                    found: format!(
                        "{} of `{}` (fingerprint {})",
                        old.shard, old.experiment, old.fingerprint
                    ),
                    wanted: format!("{} (fingerprint {fp})", r.id),
                });
            }
        }
        // not finished until the new manifest is written
        std::fs::remove_file(&mpath).map_err(io(&mpath))?;
    }
    let state = out.join("cells");
    let run = crate::kinds::run_any(
        plan,
        &RunOptions {
            state_dir: Some(state.clone()),
            resume: r.resume,
            progress: r.progress,
            shard: Some(shard.clone()),
            ..RunOptions::default()
        },
    )?;
    let rec_path = out.join("records.csv");
    let records = run.records_csv(&rec_path.display().to_string())?;
    write(&rec_path, &records)?;
    write(&out.join("experiment.toml"), r.experiment_toml.as_bytes())?;
    let (loop_s, threads) = run.loop_and_threads();
    let timings = ShardTimings {
        loop_s,
        threads,
        cells: run.timings().to_vec(),
    };
    let tpath = out.join("timings.json");
    let tbytes = to_json(&timings, &tpath)?;
    write(&tpath, &tbytes)?;
    let n_m = plan.rows().len();
    let mut pieces = Vec::with_capacity(shard.pieces.len());
    for p in &shard.pieces {
        let file = format!("cells/cell-{:04}.csv", p.cell);
        let path = out.join(&file);
        let bytes = std::fs::read(&path).map_err(io(&path))?;
        pieces.push(PieceRecord {
            piece: *p,
            records: p.len() * n_m,
            file,
            checksum: FileSum::of(&bytes),
        });
    }
    let mut files = BTreeMap::new();
    files.insert("records.csv".to_string(), FileSum::of(&records));
    files.insert(
        "experiment.toml".to_string(),
        FileSum::of(r.experiment_toml.as_bytes()),
    );
    files.insert("timings.json".to_string(), FileSum::of(&tbytes));
    let manifest = ShardManifest {
        format: FORMAT.into(),
        experiment: plan.name.clone(),
        fingerprint: fp,
        shard: r.id,
        trials: plan.trials,
        seed: plan.seed,
        cells: plan.cells.len(),
        methods: plan.rows(),
        cost_model: r.model.source.clone(),
        expected_cost: shard.cost(r.model),
        pieces,
        records: run.len(),
        files,
    };
    let mbytes = to_json(&manifest, &mpath)?;
    write(&mpath, &mbytes)?;
    Ok(ShardReport {
        manifest,
        resumed: run.resumed(),
        damaged: run.damaged().to_vec(),
        threads,
    })
}

/// Read a shard folder's manifest.
pub fn read_manifest(dir: &Path) -> Result<ShardManifest> {
    let path = dir.join("shard.json");
    if !path.exists() {
        return Err(Error::NotAShard {
            dir: dir.to_path_buf(),
        });
    }
    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
    let m: ShardManifest =
        serde_json::from_str(&text).map_err(|cause| Error::Manifest { path, cause })?;
    Ok(m)
}

fn verified(dir: &Path, m: &ShardManifest, file: &str) -> Result<Vec<u8>> {
    let path = dir.join(file);
    let bytes = std::fs::read(&path).map_err(io(&path))?;
    let found = FileSum::of(&bytes);
    let expected = m.files.get(file).cloned().unwrap_or(FileSum {
        bytes: 0,
        fnv1a: "(none)".into(),
    });
    if found != expected {
        return Err(Error::Checksum {
            dir: dir.to_path_buf(),
            file: file.into(),
            expected: expected.fnv1a,
            found: found.fnv1a,
        });
    }
    Ok(bytes)
}

/// Runs of consecutive trials of a cell as pieces.
fn runs(cell: usize, trials: impl Iterator<Item = usize>) -> Vec<Piece> {
    let mut v: Vec<Piece> = Vec::new();
    for t in trials {
        match v.last_mut() {
            Some(p) if p.end == t => p.end = t + 1,
            _ => v.push(Piece {
                cell,
                start: t,
                end: t + 1,
            }),
        }
    }
    v
}

/// A merged sweep: the plan (rebuilt from the shards' experiment text, fingerprint checked)
/// and a run output of every record in (cell, trial, method) order, as one machine's run
/// would have produced it; timings summed over the shards per cell (thread seconds; a
/// cell's wall seconds are the longest of its shards'), the loop's wall time the longest
/// shard's, threads the sum.
pub struct Merged {
    /// The plan.
    pub plan: Plan,
    /// The assembled run.
    pub run: AnyRun,
    /// The shards, in the order given.
    pub shards: Vec<(PathBuf, ShardId)>,
}

/// Merge finished shard folders: check that they belong to one plan, verify every file's
/// checksum, check that they cover every (cell, trial) exactly once, and assemble the
/// records. Errors name the folders and pieces at fault.
pub fn merge(dirs: &[PathBuf]) -> Result<Merged> {
    if dirs.is_empty() {
        return Err(Error::NoShards);
    }
    let manifests = dirs
        .iter()
        .map(|d| read_manifest(d))
        .collect::<Result<Vec<_>>>()?;
    // the plan: the fingerprint most shards have (the first on a tie)
    let mut votes: Vec<(&str, usize, usize)> = Vec::new();
    for (i, m) in manifests.iter().enumerate() {
        match votes.iter_mut().find(|v| v.0 == m.fingerprint) {
            Some(v) => v.1 += 1,
            None => votes.push((&m.fingerprint, 1, i)),
        }
    }
    let best = votes
        .iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.2.cmp(&a.2)))
        .map_or(0, |v| v.2);
    let reference = &manifests[best];
    for (d, m) in dirs.iter().zip(&manifests) {
        if m.fingerprint != reference.fingerprint {
            return Err(Error::ForeignShard {
                dir: d.clone(),
                shard: m.shard.to_string(),
                found: format!(
                    "experiment `{}`, fingerprint {}",
                    m.experiment, m.fingerprint
                ),
                expected: format!(
                    "`{}`, fingerprint {}, e.g. {}",
                    reference.experiment,
                    reference.fingerprint,
                    dirs[best].display()
                ),
            });
        }
    }
    let text_bytes = verified(&dirs[best], reference, "experiment.toml")?;
    // every shard's copy of the text: its checksum (damage), then the text itself (a copy
    // edited with its manifest: the checksums detect damage, not tampering)
    for (d, m) in dirs.iter().zip(&manifests) {
        if verified(d, m, "experiment.toml")? != text_bytes {
            return Err(Error::Records {
                dir: d.clone(),
                message: format!(
                    "experiment.toml differs from {}: the shards must run one experiment text",
                    dirs[best].join("experiment.toml").display()
                ),
            });
        }
    }
    let text = String::from_utf8_lossy(&text_bytes);
    let source = dirs[best].join("experiment.toml").display().to_string();
    let plan = PlanBuilder::from_toml(&text, &source)?
        .trials(Some(reference.trials))
        .seed(Some(reference.seed))
        .build()?;
    let fp = format!("{:016x}", plan.fingerprint());
    if fp != reference.fingerprint {
        return Err(Error::Records {
            dir: dirs[best].clone(),
            message: format!(
                "experiment.toml gives a plan of fingerprint {fp}, the manifest says {}: the experiment text was edited after the run",
                reference.fingerprint
            ),
        });
    }
    let n_c = plan.cells.len();
    let rows = plan.rows();
    let n_m = rows.len();
    let trials = plan.trials;

    // coverage: owner of every (cell, trial)
    let mut owner: Vec<Option<usize>> = vec![None; n_c * trials];
    for (i, (d, m)) in dirs.iter().zip(&manifests).enumerate() {
        let mut clash: BTreeMap<usize, Vec<(usize, usize)>> = BTreeMap::new();
        for pr in &m.pieces {
            let p = pr.piece;
            if p.cell >= n_c || p.end > trials || p.start >= p.end {
                return Err(Error::Records {
                    dir: d.clone(),
                    message: format!(
                        "piece {p} is outside the plan ({n_c} cells x {trials} trials)"
                    ),
                });
            }
            for t in p.start..p.end {
                let slot = &mut owner[p.cell * trials + t];
                match slot {
                    Some(j) => clash.entry(*j).or_default().push((p.cell, t)),
                    None => *slot = Some(i),
                }
            }
        }
        if let Some((&j, pairs)) = clash.iter().next() {
            let mut pieces = Vec::new();
            let mut by_cell: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
            for &(c, t) in pairs {
                by_cell.entry(c).or_default().push(t);
            }
            for (c, ts) in by_cell {
                pieces.extend(runs(c, ts.into_iter()));
            }
            return Err(Error::Duplicate {
                first: dirs[j].clone(),
                first_shard: manifests[j].shard.to_string(),
                second: d.clone(),
                second_shard: m.shard.to_string(),
                pieces: list(&pieces),
            });
        }
    }
    let mut missing = Vec::new();
    for c in 0..n_c {
        missing.extend(runs(
            c,
            (0..trials).filter(|&t| owner[c * trials + t].is_none()),
        ));
    }
    if !missing.is_empty() {
        let counts: Vec<usize> = manifests.iter().map(|m| m.shard.count).collect();
        let hint = if counts.iter().all(|&n| n == counts[0]) {
            let have: Vec<usize> = manifests.iter().map(|m| m.shard.index).collect();
            let absent: Vec<String> = (0..counts[0])
                .filter(|k| !have.contains(k))
                .map(|k| format!("{k}/{}", counts[0]))
                .collect();
            if absent.is_empty() {
                String::new()
            } else {
                format!(" (shard {} not given)", absent.join(", "))
            }
        } else {
            String::new()
        };
        return Err(Error::Missing {
            pieces: list(&missing),
            hint,
        });
    }

    let mut timings: Vec<CellTiming> = (0..n_c)
        .map(|cell| CellTiming {
            cell,
            fit_per_method_s: vec![0.0; n_m],
            ..CellTiming::default()
        })
        .collect();
    let mut loop_s: f64 = 0.0;
    let mut threads = 0;
    for (d, m) in dirs.iter().zip(&manifests) {
        let tbytes = verified(d, m, "timings.json")?;
        let st: ShardTimings =
            serde_json::from_slice(&tbytes).map_err(|cause| Error::Manifest {
                path: d.join("timings.json"),
                cause,
            })?;
        loop_s = loop_s.max(st.loop_s);
        threads += st.threads;
        for ct in st.cells {
            let Some(acc) = timings.get_mut(ct.cell) else {
                continue;
            };
            acc.trials += ct.trials;
            acc.simulate_s += ct.simulate_s;
            acc.fit_s += ct.fit_s;
            acc.evaluate_s += ct.evaluate_s;
            acc.wall_s = acc.wall_s.max(ct.wall_s);
            for (a, b) in acc.fit_per_method_s.iter_mut().zip(&ct.fit_per_method_s) {
                *a += b;
            }
        }
    }
    let slots = Slots {
        dirs,
        manifests: &manifests,
        owner: &owner,
        rows: &rows,
        cells: n_c,
        trials,
    };
    fn output<R>(
        records: Vec<R>,
        timings: Vec<CellTiming>,
        loop_s: f64,
        threads: usize,
    ) -> RunOutput<R> {
        RunOutput {
            records,
            details: Vec::new(),
            timings,
            resumed: 0,
            damaged: Vec::new(),
            loop_s,
            threads,
        }
    }
    let run = match plan.kind {
        Kind::Stand => AnyRun::Stand(output(slots.records()?, timings, loop_s, threads)),
        Kind::Shots(_) => AnyRun::Shots(output(slots.records()?, timings, loop_s, threads)),
    };
    let shards = dirs
        .iter()
        .cloned()
        .zip(manifests.iter().map(|m| m.shard))
        .collect();
    Ok(Merged { plan, run, shards })
}

/// Where the merge puts each shard's records: the owner of every (cell, trial).
struct Slots<'a> {
    dirs: &'a [PathBuf],
    manifests: &'a [ShardManifest],
    owner: &'a [Option<usize>],
    rows: &'a [String],
    cells: usize,
    trials: usize,
}

impl Slots<'_> {
    /// Every shard's records (checksum verified), placed by (cell, trial): one per row of
    /// the plan in row order, each trial from the shard that owns it, none missing.
    fn records<R: Record>(&self) -> Result<Vec<R>> {
        let (n_c, trials, n_m) = (self.cells, self.trials, self.rows.len());
        let mut slots: Vec<Option<Vec<R>>> = vec![None; n_c * trials];
        for (i, (d, m)) in self.dirs.iter().zip(self.manifests).enumerate() {
            let bytes = verified(d, m, "records.csv")?;
            let recs: Vec<R> =
                runner::parse_records(&bytes, &d.join("records.csv").display().to_string())?;
            if recs.len() != m.records {
                return Err(Error::Records {
                    dir: d.clone(),
                    message: format!(
                        "records.csv holds {} records, the manifest says {}",
                        recs.len(),
                        m.records
                    ),
                });
            }
            let mut it = recs.into_iter().peekable();
            while let Some(first) = it.next() {
                let (c, t) = (first.cell(), first.trial());
                let mut group = vec![first];
                while group.len() < n_m {
                    match it.next_if(|r| r.cell() == c && r.trial() == t) {
                        Some(r) => group.push(r),
                        None => break,
                    }
                }
                let rows_ok = group.len() == n_m
                    && group
                        .iter()
                        .zip(self.rows)
                        .enumerate()
                        .all(|(k, (r, label))| r.is_row(k, label));
                let owned = c < n_c && t < trials && self.owner[c * trials + t] == Some(i);
                if !rows_ok || !owned {
                    return Err(Error::Records {
                        dir: d.clone(),
                        message: format!(
                            "records.csv: the records of cell {c} trial {t} are not one per method of the plan in plan order within the shard's pieces"
                        ),
                    });
                }
                slots[c * trials + t] = Some(group);
            }
        }
        let mut records = Vec::with_capacity(n_c * trials * n_m);
        for (i, s) in slots.into_iter().enumerate() {
            match s {
                Some(g) => records.extend(g),
                None => {
                    let (c, t) = (i / trials, i % trials);
                    let j = self.owner[i].unwrap_or(0);
                    return Err(Error::Records {
                        dir: self.dirs[j].clone(),
                        message: format!(
                            "records.csv has no records of cell {c} trial {t}, a trial of its pieces"
                        ),
                    });
                }
            }
        }
        Ok(records)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shard_ids_parse_and_refuse_with_reasons() {
        assert_eq!(
            "3/8".parse::<ShardId>().ok(),
            Some(ShardId { index: 3, count: 8 })
        );
        for bad in ["8/8", "1/0", "a/2", "3", "-1/4"] {
            let e = bad.parse::<ShardId>().err().map(|e| e.to_string());
            assert!(
                e.as_deref().is_some_and(|m| m.contains(bad)),
                "{bad}: {e:?}"
            );
        }
    }

    #[test]
    fn runs_join_consecutive_trials() {
        let r = runs(2, [0, 1, 2, 5, 6, 9].into_iter());
        let s: Vec<String> = r.iter().map(Piece::to_string).collect();
        assert_eq!(
            s,
            ["cell 2 trials 0..3", "cell 2 trials 5..7", "cell 2 trial 9"]
        );
    }
}

//! The shots trial: reference-free calibration of a simulated device from its shots,
//! scored by leave-one-out, and its summary and tables. A shots experiment is a [`Plan`]
//! of kind [`Kind::Shots`]: the same document, cells, runner, resume state, shards and
//! merge as a stand experiment; this module holds only what differs, the trial and its
//! rows.
//!
//! An experiment file (`experiments/field.toml`) describes a simulated device (the
//! `[scenario]` table: true errors, noise), how its shots are taken (the `[shots]` table:
//! free shots, same-direction groups, the pointing axis and its misalignment) and the
//! calibrations compared (`[[methods]]`: a stage and optional non-linear terms).
//!
//! Per trial and method: the leave-one-out (LOO) accuracy over the grouped shots (each
//! grouped shot held out, the calibration refitted on the rest, the angle between its
//! pointing direction and the mean of the rest of its group), the in-sample group spread,
//! the magnitude uniformity and the dip std. Two references on the same noisy shots, with
//! the same statistic but nothing refitted (each grouped shot against the mean of the rest
//! of its group under one fixed calibration):
//!
//! - the **noise floor**: the device's true `(Kg, Og, Km, Om)` and true pointing axis (what
//!   a perfect calibration scores on these shots);
//! - the **stand**: the same seed's simulated stand (same device) calibrated by Method I
//!   joint (TRR on the inclination and azimuth errors against the stand's references) and
//!   by the vector calibration (all three components of every reading, toolface recorded),
//!   applied to the shots with the named body axis as pointing axis (a stand calibrates the
//!   sensors in the stand's frame and never sees the laser's misalignment), and once more
//!   with the device's true pointing axis (what the stand's sensor calibration alone is
//!   worth).

use crate::error::{Error, Result};
use crate::plan::{Cell, Plan, SweepMode};
use crate::plot::{self, BandFigure, BandPoint, BandSeries};
use crate::record::Outcome;
use crate::runner::{RunOutput, Trials};
pub use crate::shots_plan::{
    FLOOR, ShotsMethod, ShotsPlan, nonlinear_name, parse_nonlinear, parse_stage, stage_name,
    stand_specs,
};
use crate::stats::{self, Interval, Statistic, sig};
use crate::table::Table;
use crate::trial::PhaseTimes;
use calib::{Calibration, FitData, Site};
use field::{NonLinear, Stage};
use formats::atomic;
use model::{Observation, SensorErrors, Shot};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use simulator::{Shots, Simulator};
use std::path::Path;
use std::time::Instant;

/// What happened to one row (method or reference) in one trial: a row of the runner's
/// per-cell files (`trials.csv` adds the axis values, the seed and the row's label).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ShotsRecord {
    /// Cell index.
    pub cell: usize,
    /// Trial index.
    pub trial: usize,
    /// Row index into [`FieldPlan::rows`].
    pub row: usize,
    /// `ok`, `not_converged` (counted, never averaged in) or `failed`.
    pub outcome: crate::record::Outcome,
    /// Why it failed or did not converge (empty when ok).
    pub message: String,
    /// LOO accuracy: mean angle over the grouped shots, degrees.
    pub loo_mean_deg: Option<f64>,
    /// RMS of the same angles, degrees.
    pub loo_rms_deg: Option<f64>,
    /// Largest of them, degrees.
    pub loo_max_deg: Option<f64>,
    /// In-sample group spread, degrees (field methods only).
    pub spread_deg: Option<f64>,
    /// Magnitude uniformity, mean `||g| - 1| + ||m| - 1|` (field methods only).
    pub uniformity: Option<f64>,
    /// Dip std over the shots, degrees (field methods only).
    pub dip_std_deg: Option<f64>,
    /// Iterations of the full-data joint solve.
    pub iterations: Option<usize>,
    /// Non-linear order used.
    pub order: Option<usize>,
}

impl crate::runner::Record for ShotsRecord {
    fn cell(&self) -> usize {
        self.cell
    }
    fn trial(&self) -> usize {
        self.trial
    }
    fn is_row(&self, index: usize, _: &str) -> bool {
        self.row == index
    }
}

/// The LOO-style statistic of one fixed calibration, nothing refitted: each grouped shot's
/// world pointing direction against the mean direction of the rest of its group, degrees
/// (mean, rms, max). `None` when a shot's fields are parallel or no group has two shots.
pub fn fixed_loo(
    shots: &[Shot],
    acc: &SensorErrors,
    mag: &SensorErrors,
    pointing: &Vector3<f64>,
) -> Option<[f64; 3]> {
    let ai = acc.k.try_inverse()?;
    let mi = mag.k.try_inverse()?;
    let w: Vec<Vector3<f64>> = shots
        .iter()
        .map(|s| {
            let g = ai * (s.g - acc.o);
            let m = mi * (s.m - mag.o);
            field::World::new(&g, &m).map(|w| w.coords(pointing))
        })
        .collect::<Option<Vec<_>>>()?;
    loo_of_directions(shots, &w)
}

/// [`fixed_loo`] of the device's true calibration at each shot's own sensor temperature
/// (the noise floor of a drifting device): the true body vectors plus the shot's noise
/// seen through the true `K0^-1` (`K(T)^-1` differs from it by the scale drift, at most a
/// few percent of the noise), the earth field with the axial interference the
/// magnetometer sees. Without drift this equals [`fixed_loo`] of the true `(K, O)`.
pub fn floor_loo(s: &Shots, axial: f64) -> Option<[f64; 3]> {
    let ai = s.errors.acc.k.try_inverse()?;
    let mi = s.errors.mag.k.try_inverse()?;
    let a = s.pointing_axis.unit();
    let w: Vec<Vector3<f64>> = s
        .shots
        .iter()
        .zip(&s.truth)
        .map(|(sh, t)| {
            let g = t.g + ai * (sh.g - t.g_clean);
            let m = t.m + a * axial + mi * (sh.m - t.m_clean);
            field::World::new(&g, &m).map(|w| w.coords(&s.pointing))
        })
        .collect::<Option<Vec<_>>>()?;
    loo_of_directions(&s.shots, &w)
}

/// Each grouped shot's world direction `w[i]` against the mean of the rest of its group:
/// (mean, rms, max) of the angles, degrees.
fn loo_of_directions(shots: &[Shot], w: &[Vector3<f64>]) -> Option<[f64; 3]> {
    let mut errs = Vec::new();
    for (i, s) in shots.iter().enumerate() {
        let Some(k) = s.group else { continue };
        let rest: Vector3<f64> = shots
            .iter()
            .enumerate()
            .filter(|(j, o)| *j != i && o.group == Some(k))
            .map(|(j, _)| w[j])
            .sum();
        if rest.norm() == 0.0 {
            continue;
        }
        errs.push(field::frame::angle(&w[i], &rest).to_degrees());
    }
    if errs.is_empty() {
        return None;
    }
    let n = errs.len() as f64;
    Some([
        errs.iter().sum::<f64>() / n,
        (errs.iter().map(|e| e * e).sum::<f64>() / n).sqrt(),
        errs.iter().copied().fold(0.0, f64::max),
    ])
}

fn fixed_record(base: ShotsRecord, r: Option<[f64; 3]>, what: &str) -> ShotsRecord {
    match r {
        Some([mean, rms, max]) => ShotsRecord {
            outcome: Outcome::Ok,
            loo_mean_deg: Some(mean),
            loo_rms_deg: Some(rms),
            loo_max_deg: Some(max),
            ..base
        },
        None => ShotsRecord {
            outcome: Outcome::Failed,
            message: format!("{what}: a shot's calibrated fields are parallel or K is singular"),
            ..base
        },
    }
}

/// One field method on one trial's shots.
fn field_record(base: ShotsRecord, m: &ShotsMethod, shots: &Shots) -> ShotsRecord {
    let opts = m.options();
    let axis = shots.pointing_axis;
    let failed = |msg: String| ShotsRecord {
        outcome: Outcome::Failed,
        message: msg,
        ..base.clone()
    };
    let loo = match field::loo(&shots.shots, axis, &opts) {
        Ok(l) => l,
        Err(e) => return failed(e.to_string()),
    };
    // The full-data calibration (with `auto`, its own selection on all the shots; the
    // LOO above is nested: each fold selected on its own training shots).
    let cal = match field::calibrate(&shots.shots, axis, &opts) {
        Ok(c) => c,
        Err(e) => return failed(e.to_string()),
    };
    let ev = match field::evaluate(&cal, &shots.shots) {
        Ok(e) => e,
        Err(e) => return failed(e.to_string()),
    };
    let mut message = String::new();
    let mut outcome = Outcome::Ok;
    if let Some(s) = &cal.solve
        && !s.converged
    {
        outcome = Outcome::NotConverged;
        message = format!(
            "full-data joint solve stopped without converging ({})",
            s.status
        );
    } else if loo.unconverged > 0 {
        outcome = Outcome::NotConverged;
        message = format!(
            "{} leave-one-out refit(s) stopped by the evaluation budget",
            loo.unconverged
        );
    }
    ShotsRecord {
        outcome,
        message,
        loo_mean_deg: Some(loo.accuracy_deg),
        loo_rms_deg: Some(loo.rms_deg),
        loo_max_deg: Some(loo.max_deg),
        spread_deg: Some(ev.group_spread_deg),
        uniformity: Some(ev.magnitude_uniformity),
        dip_std_deg: Some(ev.dip_std_deg),
        iterations: cal.solve.as_ref().map(|s| s.iterations),
        // a fixed model's odd order; with `auto`, 1 when the full-data selection chose
        // non-linear terms, 0 when it kept the linear model
        order: Some(match opts.nonlinear {
            NonLinear::Auto { .. } => {
                usize::from(cal.nonlinear_acc.is_some() || cal.nonlinear_mag.is_some())
            }
            _ => loo.order,
        }),
        ..base
    }
}

/// Fit the stand of `seed` and return its `(acc, mag)` calibration.
fn stand_fit(
    sim: &Simulator,
    method: &(dyn calib::Method + Send + Sync),
    seed: u64,
) -> std::result::Result<(SensorErrors, SensorErrors, bool, String), String> {
    let t = sim.trial(seed);
    let mut tilt: Vec<Observation> = Vec::new();
    let mut az: Vec<Observation> = Vec::new();
    t.train_tilt.observations_into(&mut tilt);
    t.train_azimuth.observations_into(&mut az);
    let fit = method
        .fit(&FitData {
            tilt: &tilt,
            azimuth: &az,
        })
        .map_err(|e| format!("stand fit: {e}"))?;
    match &fit.calibration {
        Calibration::Sensor(s) => match s.mag {
            Some(mag) => Ok((s.acc, mag, fit.report.success(), fit.report.status_line())),
            None => Err("stand fit: no magnetometer calibration".into()),
        },
        Calibration::Rbf(_) => Err("stand fit: not a sensor calibration".into()),
    }
}

/// The shots trials of a plan: per cell its simulator and the stand methods of the
/// comparison.
pub struct ShotsTrials<'a> {
    plan: &'a Plan,
    shots: &'a ShotsPlan,
    sims: Vec<Simulator>,
    stand_methods: Vec<Vec<Box<dyn calib::Method + Send + Sync>>>,
}

impl<'a> ShotsTrials<'a> {
    /// Build the simulators and stand methods of every cell of a shots plan.
    pub fn new(plan: &'a Plan) -> Result<Self> {
        let shots = plan.shots().ok_or_else(|| Error::Invalid {
            file: plan.source.clone(),
            message: "not a shots experiment (it has no [shots])".into(),
        })?;
        let stand_methods = plan
            .cells
            .iter()
            .map(|c| {
                stand_specs()
                    .into_iter()
                    .map(|(name, spec)| {
                        spec.build(&Site {
                            b: c.scenario.b,
                            dip_deg: c.scenario.dip_deg,
                            identify: false,
                        })
                        .map_err(|e| Error::Invalid {
                            file: plan.source.clone(),
                            message: format!("{}: the stand method {name}: {e}", c.describe()),
                        })
                    })
                    .collect::<Result<Vec<_>>>()
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            plan,
            shots,
            sims: crate::runner::simulators(plan)?,
            stand_methods,
        })
    }
}

impl Trials for ShotsTrials<'_> {
    type Record = ShotsRecord;
    type Buffers = ();

    fn run_trial(
        &self,
        c: usize,
        t: usize,
        seed: u64,
        _: &mut (),
        times: &mut PhaseTimes,
        per_row: &mut [f64],
    ) -> Vec<ShotsRecord> {
        let cell = &self.plan.cells[c];
        let n_rows = per_row.len();
        let base = |row: usize| ShotsRecord {
            cell: c,
            trial: t,
            row,
            ..ShotsRecord::default()
        };
        let t0 = Instant::now();
        let pattern = cell.shots.as_ref().unwrap_or(&self.shots.pattern);
        let shots = match self.sims[c].shots(pattern, seed) {
            Ok(s) => s,
            Err(e) => {
                return (0..n_rows)
                    .map(|r| ShotsRecord {
                        outcome: Outcome::Failed,
                        message: format!("simulate shots: {e}"),
                        ..base(r)
                    })
                    .collect();
            }
        };
        times.simulate += t0.elapsed().as_secs_f64();
        let mut clock = Instant::now();
        let mut lap = |row: usize, times: &mut PhaseTimes| {
            let dt = clock.elapsed().as_secs_f64();
            clock = Instant::now();
            times.fit += dt;
            if let Some(p) = per_row.get_mut(row) {
                *p += dt;
            }
        };
        let mut out: Vec<ShotsRecord> = Vec::with_capacity(n_rows);
        for (i, m) in self.shots.methods.iter().enumerate() {
            out.push(field_record(base(i), m, &shots));
            lap(i, times);
        }
        let k = self.shots.methods.len();
        // With a temperature drift the true calibration differs per shot: the floor takes
        // each shot's own (drifted) truth.
        let floor = if cell.scenario.temperature.is_some() {
            floor_loo(&shots, cell.scenario.interference.map_or(0.0, |i| i.axial))
        } else {
            fixed_loo(
                &shots.shots,
                &shots.errors.acc,
                &shots.errors.mag,
                &shots.pointing,
            )
        };
        out.push(fixed_record(base(k), floor, "noise floor"));
        lap(k, times);
        if self.shots.stand {
            for (s, method) in self.stand_methods[c].iter().enumerate() {
                let (named_row, true_row) = (k + 1 + 2 * s, k + 2 + 2 * s);
                match stand_fit(&self.sims[c], method.as_ref(), seed) {
                    Ok((acc, mag, ok, status)) => {
                        let named = shots.pointing_axis.unit();
                        for (row, p) in [(named_row, named), (true_row, shots.pointing)] {
                            let mut r = fixed_record(
                                base(row),
                                fixed_loo(&shots.shots, &acc, &mag, &p),
                                "stand",
                            );
                            if !ok && r.outcome == Outcome::Ok {
                                r.outcome = Outcome::NotConverged;
                                r.message = format!("stand solve: {status}");
                            }
                            out.push(r);
                        }
                    }
                    Err(e) => {
                        for row in [named_row, true_row] {
                            out.push(ShotsRecord {
                                outcome: Outcome::Failed,
                                message: e.clone(),
                                ..base(row)
                            });
                        }
                    }
                }
                lap(named_row, times);
            }
        }
        out
    }
}

/// Per (cell, row): counts and intervals over the converged trials.
#[derive(Debug, Clone)]
pub struct RowSummary {
    /// Cell index.
    pub cell: usize,
    /// Row index.
    pub row: usize,
    /// Trials.
    pub trials: usize,
    /// Converged trials (the only ones averaged).
    pub ok: usize,
    /// Trials that did not converge.
    pub not_converged: usize,
    /// Trials that failed.
    pub failed: usize,
    /// Each distinct reason with its count.
    pub reasons: String,
    /// Mean LOO accuracy over ok trials, with a 95% bootstrap interval.
    pub loo: Option<Interval>,
    /// Median LOO accuracy over ok trials.
    pub loo_median: Option<f64>,
    /// Mean of the per-trial ratio LOO / noise floor (paired), with its interval.
    pub over_floor: Option<Interval>,
    /// Largest per-trial ratio to the floor.
    pub over_floor_max: Option<f64>,
    /// Mean of the per-trial ratio LOO / the plain joint method's LOO (paired).
    pub over_joint: Option<Interval>,
    /// Mean in-sample group spread.
    pub spread: Option<f64>,
    /// Mean magnitude uniformity.
    pub uniformity: Option<f64>,
    /// Mean dip std.
    pub dip_std: Option<f64>,
    /// Median iterations of the full-data joint solve.
    pub iterations: Option<f64>,
    /// How many trials chose each non-linear order (`0: 180; 1: 20`).
    pub orders: String,
}

/// Summaries per (cell, row), in that order.
pub fn summarise(plan: &Plan, run: &RunOutput<ShotsRecord>) -> Vec<RowSummary> {
    let Some(sp) = plan.shots() else {
        return Vec::new();
    };
    let rows = plan.rows();
    let n_rows = rows.len();
    let floor_row = sp.methods.len();
    let joint_row = sp.methods.iter().position(ShotsMethod::is_plain_joint);
    let pairs: Vec<(usize, usize)> = (0..plan.cells.len())
        .flat_map(|c| (0..n_rows).map(move |r| (c, r)))
        .collect();
    let per_cell = plan.trials * n_rows;
    pairs
        .par_iter()
        .map(|&(c, r)| {
            let cell = &run.records[c * per_cell..(c + 1) * per_cell];
            let at = |t: usize, row: usize| &cell[t * n_rows + row];
            let mine: Vec<&ShotsRecord> = (0..plan.trials).map(|t| at(t, r)).collect();
            let count = |k: Outcome| mine.iter().filter(|x| x.outcome == k).count();
            let reasons = crate::stats::tally(
                mine.iter()
                    .filter(|x| x.outcome != Outcome::Ok)
                    .map(|x| format!("{}: {}", x.outcome.name(), x.message)),
            )
            .iter()
            .map(|(k, n)| format!("{n} x {k}"))
            .collect::<Vec<_>>()
            .join("; ");
            let ok: Vec<usize> = (0..plan.trials)
                .filter(|&t| at(t, r).outcome == Outcome::Ok)
                .collect();
            let vals = |f: &dyn Fn(&ShotsRecord) -> Option<f64>| -> Vec<f64> {
                ok.iter().filter_map(|&t| f(at(t, r))).collect()
            };
            let seed =
                |k: u64| simulator::derive_seed(plan.seed, &[c as u64, r as u64, k, 0xf1e1d]);
            let loos = vals(&|x| x.loo_mean_deg);
            let ratio_to = |other: usize| -> Vec<f64> {
                ok.iter()
                    .filter_map(|&t| {
                        let o = at(t, other);
                        if o.outcome != Outcome::Ok {
                            return None;
                        }
                        Some(at(t, r).loo_mean_deg? / o.loo_mean_deg?)
                    })
                    .filter(|x| x.is_finite())
                    .collect()
            };
            let over_floor_v = if r == floor_row {
                Vec::new()
            } else {
                ratio_to(floor_row)
            };
            let over_joint_v = match joint_row {
                Some(j) if j != r => ratio_to(j),
                _ => Vec::new(),
            };
            let mean_of = |v: Vec<f64>| (!v.is_empty()).then(|| stats::mean(&v));
            let its: Vec<f64> = ok
                .iter()
                .filter_map(|&t| at(t, r).iterations.map(|i| i as f64))
                .collect();
            let mut orders: Vec<(usize, usize)> = Vec::new();
            if matches!(
                sp.methods.get(r).map(|m| m.nonlinear),
                Some(NonLinear::Auto { .. })
            ) {
                for &t in &ok {
                    if let Some(o) = at(t, r).order {
                        match orders.iter_mut().find(|x| x.0 == o) {
                            Some(x) => x.1 += 1,
                            None => orders.push((o, 1)),
                        }
                    }
                }
                orders.sort();
            }
            RowSummary {
                cell: c,
                row: r,
                trials: mine.len(),
                ok: count(Outcome::Ok),
                not_converged: count(Outcome::NotConverged),
                failed: count(Outcome::Failed),
                reasons,
                loo: stats::bootstrap(&loos, Statistic::Mean, seed(1)),
                loo_median: (!loos.is_empty()).then(|| stats::quantile(&loos, 0.5)),
                over_floor_max: over_floor_v.iter().copied().reduce(f64::max),
                over_floor: stats::bootstrap(&over_floor_v, Statistic::Mean, seed(2)),
                over_joint: stats::bootstrap(&over_joint_v, Statistic::Mean, seed(3)),
                spread: mean_of(vals(&|x| x.spread_deg)),
                uniformity: mean_of(vals(&|x| x.uniformity)),
                dip_std: mean_of(vals(&|x| x.dip_std_deg)),
                iterations: (!its.is_empty()).then(|| stats::quantile(&its, 0.5)),
                orders: orders
                    .iter()
                    .map(|(o, n)| format!("{o}: {n}"))
                    .collect::<Vec<_>>()
                    .join("; "),
            }
        })
        .collect()
}

/// The done-when figures of a run, for the command line.
#[derive(Debug, Clone, Default)]
pub struct Headline {
    /// Per cell: the plain joint method's LOO / floor ratio.
    pub joint_over_floor: Vec<Option<Interval>>,
    /// Per cell: ellipsoid-only LOO / joint LOO.
    pub ellipsoid_over_joint: Vec<Option<Interval>>,
    /// Joint trials converged, over all cells, and trials.
    pub joint_converged: (usize, usize),
    /// Files written.
    pub files: Vec<String>,
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic::write(path, bytes).map_err(|e| Error::io(path, e))
}

fn iv(i: &Option<Interval>) -> String {
    match i {
        Some(i) => format!("{} [{}, {}]", sig(i.value, 3), sig(i.lo, 3), sig(i.hi, 3)),
        None => "-".into(),
    }
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("-".into(), |v| sig(v, digits))
}

/// A cell's axis values: as written (CSV) or as tables show them (`shown`).
fn axis_values(plan: &Plan, c: usize, shown: bool) -> Vec<String> {
    let n = plan.sweep.as_ref().map_or(0, |s| s.axes.len());
    (0..n)
        .map(|a| {
            plan.cells[c]
                .values
                .iter()
                .find(|v| v.axis == a)
                .map_or("base".to_string(), |v| {
                    if shown {
                        v.shown.clone()
                    } else {
                        v.value.clone()
                    }
                })
        })
        .collect()
}

fn axis_labels(plan: &Plan) -> Vec<String> {
    plan.sweep
        .as_ref()
        .map(|s| s.axes.iter().map(|a| a.label()).collect())
        .unwrap_or_default()
}

/// Write `summary.md`, `summary.csv`, `trials.csv` (and the figures of a sweep) into `out`.
pub fn export(plan: &Plan, run: &RunOutput<ShotsRecord>, out: &Path) -> Result<Headline> {
    let sp = plan.shots().ok_or_else(|| Error::Invalid {
        file: plan.source.clone(),
        message: "not a shots experiment".into(),
    })?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let summary = summarise(plan, run);
    let rows = plan.rows();
    let labels = axis_labels(plan);
    let csv_err = |what: &'static str| {
        move |cause: csv::Error| Error::Csv {
            what: what.into(),
            cause,
        }
    };

    // trials.csv
    let mut cols: Vec<String> = vec!["cell".into()];
    cols.extend(labels.iter().cloned());
    for c in [
        "trial",
        "seed",
        "row",
        "outcome",
        "message",
        "loo_mean_deg",
        "loo_rms_deg",
        "loo_max_deg",
        "spread_deg",
        "uniformity",
        "dip_std_deg",
        "iterations",
        "order",
    ] {
        cols.push(c.into());
    }
    let mut t = Table::new(&cols);
    let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
    for r in &run.records {
        let mut row = vec![r.cell.to_string()];
        row.extend(axis_values(plan, r.cell, false));
        row.extend([
            r.trial.to_string(),
            plan.trial_seed(r.trial).to_string(),
            rows[r.row].clone(),
            r.outcome.name().into(),
            r.message.clone(),
            f(r.loo_mean_deg),
            f(r.loo_rms_deg),
            f(r.loo_max_deg),
            f(r.spread_deg),
            f(r.uniformity),
            f(r.dip_std_deg),
            r.iterations.map_or(String::new(), |i| i.to_string()),
            r.order.map_or(String::new(), |i| i.to_string()),
        ]);
        t.push(row);
    }
    write(
        &out.join("trials.csv"),
        t.to_csv().map_err(csv_err("trials.csv"))?.as_bytes(),
    )?;

    // summary.csv
    let mut cols: Vec<String> = vec!["cell".into()];
    cols.extend(labels.iter().cloned());
    for c in [
        "row",
        "trials",
        "ok",
        "not_converged",
        "failed",
        "reasons",
        "loo_mean_deg",
        "loo_mean_lo",
        "loo_mean_hi",
        "loo_median_deg",
        "over_floor",
        "over_floor_lo",
        "over_floor_hi",
        "over_floor_max",
        "over_joint",
        "over_joint_lo",
        "over_joint_hi",
        "spread_deg",
        "uniformity",
        "dip_std_deg",
        "iterations_median",
        "orders",
    ] {
        cols.push(c.into());
    }
    let mut t = Table::new(&cols);
    let ivc = |i: &Option<Interval>| match i {
        Some(i) => vec![
            format!("{}", i.value),
            format!("{}", i.lo),
            format!("{}", i.hi),
        ],
        None => vec![String::new(); 3],
    };
    for s in &summary {
        let mut row = vec![s.cell.to_string()];
        row.extend(axis_values(plan, s.cell, false));
        row.push(rows[s.row].clone());
        row.extend([s.trials, s.ok, s.not_converged, s.failed].map(|x| x.to_string()));
        row.push(s.reasons.clone());
        row.extend(ivc(&s.loo));
        row.push(f(s.loo_median));
        row.extend(ivc(&s.over_floor));
        row.push(f(s.over_floor_max));
        row.extend(ivc(&s.over_joint));
        row.extend([f(s.spread), f(s.uniformity), f(s.dip_std), f(s.iterations)]);
        row.push(s.orders.clone());
        t.push(row);
    }
    write(
        &out.join("summary.csv"),
        t.to_csv().map_err(csv_err("summary.csv"))?.as_bytes(),
    )?;

    // headline
    let joint_row = sp.methods.iter().position(ShotsMethod::is_plain_joint);
    let ell_row = sp.methods.iter().position(|m| m.stage == Stage::Ellipsoid);
    let mut head = Headline::default();
    for c in 0..plan.cells.len() {
        let find =
            |r: Option<usize>| r.and_then(|r| summary.iter().find(|s| s.cell == c && s.row == r));
        head.joint_over_floor
            .push(find(joint_row).and_then(|s| s.over_floor));
        head.ellipsoid_over_joint
            .push(find(ell_row).and_then(|s| s.over_joint));
        if let Some(s) = find(joint_row) {
            head.joint_converged.0 += s.ok;
            head.joint_converged.1 += s.trials;
        }
    }

    // summary.md
    let mut md = format!("# Field calibration `{}`\n\n", plan.name);
    if !plan.description.trim().is_empty() {
        md.push_str(plan.description.trim());
        md.push_str("\n\n");
    }
    let p = &sp.pattern;
    md.push_str(&format!(
        "{} cell(s) x {} trials, seed {} (trial t seeded by `derive_seed({}, [t])`: the same \
device in every cell). Shots per device: {} free + {} groups x {} rolled by {} deg about the \
pointing axis `{}` (misaligned by up to {} deg){}.\n\n",
        plan.cells.len(),
        plan.trials,
        plan.seed,
        plan.seed,
        p.free,
        p.groups,
        p.per_group,
        p.roll_deg,
        p.pointing_axis,
        p.pointing_misalignment_deg,
        if plan.sweep.is_some() {
            " in the base cell"
        } else {
            ""
        },
    ));
    md.push_str(&format!(
        "**What is compared.** Per trial and row, the *LOO accuracy*: the mean over the \
grouped shots of the angle between a shot's world pointing direction and the mean direction \
of the rest of its group, in degrees. For the field methods each shot is held out and the \
calibration refitted on the other shots (leave-one-out). The references use the same \
statistic on the same noisy shots with one fixed calibration, nothing refitted: `{FLOOR}` is \
the device's true (Kg, Og, Km, Om){} and true pointing axis (what a perfect calibration \
scores; the noise floor); the `stand` rows are the same seed's simulated stand (the same \
device, {} training positions per set) calibrated by Method I joint (TRR on inclination and \
azimuth errors, full K) and by the vector calibration (the efficient estimator of a stand \
that records the toolface, full K), each applied to the shots with the named body axis as the pointing axis \
(a stand calibrates the sensors in its own frame and does not see the laser's misalignment) \
and with the device's true pointing axis (what the stand's sensor calibration alone is \
worth).\n\n\
**Columns.** `LOO` is the mean over converged trials with a 95% percentile-bootstrap \
interval ({} resamples, fixed seed); `/ floor` the mean of the per-trial ratio to the noise \
floor of the same trial, `/ joint` the same against the `{}` row, both paired, with \
intervals; `worst / floor` the largest per-trial ratio; `spread` the in-sample group spread \
(deg), `uniformity` the mean `||g|-1| + ||m|-1|`, `dip std` (deg), `its` the median \
iterations of the full-data joint solve; `orders`, for a method with `nonlinear = \"auto\"`, \
how many trials' full-data selection kept the linear model (`0`) or chose non-linear terms \
(`1`) (its LOO is nested: every fold chose on its own training shots). `ok` counts trials whose full-data joint solve and \
every leave-one-out refit converged; failed and non-converged trials are counted and \
explained under the table, never averaged in.\n\n",
        if plan.cells.iter().any(|c| c.scenario.temperature.is_some()) {
            " at each shot's own temperature (its drift included)"
        } else {
            ""
        },
        plan.scenario.train_positions,
        stats::RESAMPLES,
        joint_row.map_or("joint", |j| sp.methods[j].label.as_str()),
    ));
    let mut cols: Vec<String> = labels.clone();
    for c in [
        "row",
        "ok",
        "failed",
        "LOO (deg)",
        "median",
        "/ floor",
        "worst / floor",
        "/ joint",
        "spread",
        "uniformity",
        "dip std",
        "its",
        "orders",
    ] {
        cols.push(c.into());
    }
    let mut t = Table::new(&cols);
    let mut notes: Vec<String> = Vec::new();
    for s in &summary {
        let mut row = axis_values(plan, s.cell, true);
        row.push(rows[s.row].clone());
        row.push(format!("{} of {}", s.ok, s.trials));
        row.push(format!("{}", s.failed + s.not_converged));
        row.push(iv(&s.loo));
        row.push(opt(s.loo_median, 3));
        row.push(iv(&s.over_floor));
        row.push(opt(s.over_floor_max, 3));
        row.push(iv(&s.over_joint));
        row.push(opt(s.spread, 3));
        row.push(opt(s.uniformity, 3));
        row.push(opt(s.dip_std, 3));
        row.push(opt(s.iterations, 2));
        row.push(s.orders.clone());
        t.push(row);
        if !s.reasons.is_empty() {
            notes.push(format!(
                "- {}, {}: {}",
                plan.cells[s.cell].describe(),
                rows[s.row],
                s.reasons
            ));
        }
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    md.push_str("## Failures and non-converged trials\n\n");
    if notes.is_empty() {
        md.push_str("None: every trial of every row converged.\n");
    } else {
        md.push_str(&notes.join("\n"));
        md.push('\n');
    }
    md.push_str(&format!(
        "\n## Done-when figures\n\n- joint converged on {} of {} trials ({:.2} %).\n",
        head.joint_converged.0,
        head.joint_converged.1,
        100.0 * head.joint_converged.0 as f64 / head.joint_converged.1.max(1) as f64
    ));
    for c in 0..plan.cells.len() {
        md.push_str(&format!(
            "- {}: joint / floor {}; ellipsoid-only / joint {}.\n",
            plan.cells[c].describe(),
            iv(&head.joint_over_floor[c]),
            iv(&head.ellipsoid_over_joint[c])
        ));
    }
    write(&out.join("summary.md"), md.as_bytes())?;
    crate::timings::write(out, &rows, run)?;
    head.files = vec![
        "summary.md".into(),
        "summary.csv".into(),
        "trials.csv".into(),
        "timings.csv".into(),
    ];
    head.files.extend(figures(plan, &summary, out)?);
    Ok(head)
}

/// One figure per sweep axis (per combination of the other axes in a grid): the mean LOO
/// accuracy of every row against the axis, with its 95% bootstrap band; the noise floor
/// dashed.
fn figures(plan: &Plan, summary: &[RowSummary], out: &Path) -> Result<Vec<String>> {
    let (Some(sweep), Some(sp)) = (&plan.sweep, plan.shots()) else {
        return Ok(Vec::new());
    };
    let rows = plan.rows();
    let floor_row = sp.methods.len();
    let mut files = Vec::new();
    for (a, axis) in sweep.axes.iter().enumerate() {
        let mut groups: Vec<(String, Vec<&Cell>)> = Vec::new();
        for c in &plan.cells {
            if !c.values.iter().any(|v| v.axis == a) {
                continue;
            }
            let key = match sweep.mode {
                SweepMode::OneAtATime => String::new(),
                SweepMode::Grid => c
                    .values
                    .iter()
                    .filter(|v| v.axis != a)
                    .map(|v| format!("{} = {}", v.label, v.value))
                    .collect::<Vec<_>>()
                    .join(", "),
            };
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1.push(c),
                None => groups.push((key, vec![c])),
            }
        }
        for (gi, (key, gcells)) in groups.iter().enumerate() {
            let mut series = Vec::new();
            for (r, label) in rows.iter().enumerate() {
                let mut points: Vec<BandPoint> = gcells
                    .iter()
                    .filter_map(|c| {
                        let x = c.values.iter().find(|v| v.axis == a)?.plot;
                        let s = summary.iter().find(|s| s.cell == c.index && s.row == r)?;
                        let l = s.loo?;
                        Some(BandPoint {
                            x,
                            y: l.value,
                            lo: l.lo,
                            hi: l.hi,
                        })
                    })
                    .collect();
                if points.is_empty() {
                    continue;
                }
                points.sort_by(|p, q| p.x.total_cmp(&q.x));
                series.push(BandSeries {
                    label: label.clone(),
                    points,
                    dashed: r == floor_row,
                    style: r,
                });
            }
            if series.is_empty() {
                continue;
            }
            let (ylo, yhi) = series
                .iter()
                .flat_map(|s| s.points.iter())
                .fold((f64::INFINITY, 0f64), |m, p| (m.0.min(p.lo), m.1.max(p.hi)));
            let (xlo, xhi) = series
                .iter()
                .flat_map(|s| s.points.iter())
                .fold((f64::INFINITY, 0f64), |m, p| (m.0.min(p.x), m.1.max(p.x)));
            let slug: String = axis
                .label()
                .chars()
                .map(|ch| {
                    if ch.is_ascii_alphanumeric() {
                        ch.to_ascii_lowercase()
                    } else {
                        '_'
                    }
                })
                .collect();
            let suffix = if groups.len() > 1 {
                format!("_g{gi}")
            } else {
                String::new()
            };
            let name = format!("loo_vs_{slug}{suffix}.svg");
            let title = if key.is_empty() {
                "leave-one-out accuracy".to_string()
            } else {
                format!("leave-one-out accuracy ({key})")
            };
            plot::bands(
                &out.join(&name),
                &BandFigure {
                    title,
                    x_label: axis.label(),
                    y_label: "mean LOO angle (deg)".into(),
                    x_log: axis.log.unwrap_or(xlo > 0.0 && xhi / xlo >= 100.0),
                    y_log: ylo > 0.0 && yhi / ylo >= 8.0,
                    categories: None,
                    series,
                },
            )?;
            files.push(name);
        }
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::TemperatureOrder;
    use simulator::{Scenario, ShotsPattern};

    /// The temperature experiment parses, and a short run of it fits both methods.
    #[test]
    fn temperature_experiment_runs() {
        let path =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/field_temperature.toml");
        let mut plan = Plan::load(&path).unwrap();
        assert_eq!(plan.cells.len(), 2);
        let m = &plan.shots().unwrap().methods;
        assert_eq!(m[0].temperature, TemperatureOrder::None);
        assert_eq!(m[1].temperature, TemperatureOrder::Linear);
        assert!(m[0].is_plain_joint() && !m[1].is_plain_joint());
        plan.trials = 2;
        let run = crate::kinds::run_shots(&plan, &Default::default()).unwrap();
        for r in &run.records {
            assert_eq!(r.outcome, Outcome::Ok, "{r:?}");
        }
    }

    #[test]
    fn temperature_key_errors() {
        let base = "name = \"t\"\nkind = \"shots\"\n[[methods]]\nstage = \"joint\"\ntemperature = \"linear\"\n";
        let e = Plan::from_toml(base, "t.toml").unwrap_err().to_string();
        assert!(e.contains("the shots have no temperatures"), "{e}");
        let with_t =
            format!("{base}[scenario.temperature]\nrange_c = [20.0, 150.0]\nreference_c = 20.0\n");
        let plan = Plan::from_toml(&with_t, "t.toml").unwrap();
        assert_eq!(
            plan.shots().unwrap().methods[0].label,
            "joint, temperature linear"
        );
        let e = Plan::from_toml(&with_t.replace("\"joint\"", "\"aligned\""), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("joint refinement only"), "{e}");
        let e = Plan::from_toml(&with_t.replace("\"linear\"", "\"cubic\""), "t.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cubic"), "{e}");
    }

    /// The drifting device's floor equals the fixed true calibration's when nothing
    /// drifts (the same noise seen through the same `K^-1`): 1e-9 deg is rounding of
    /// angles of ~0.1 deg computed two ways.
    #[test]
    fn floor_without_drift_is_the_true_calibration() {
        let sc = Scenario {
            temperature: Some(simulator::Temperature {
                range_c: [20.0, 150.0],
                reference_c: 20.0,
                ..Default::default()
            }),
            interference: Some(simulator::Interference { axial: 0.01 }),
            ..Scenario::field_mems()
        };
        let sim = Simulator::new(&sc).unwrap();
        for seed in 0..4 {
            let s = sim.shots(&ShotsPattern::field_mems(), seed).unwrap();
            let a = floor_loo(&s, 0.01).unwrap();
            let b = fixed_loo(&s.shots, &s.errors.acc, &s.errors.mag, &s.pointing).unwrap();
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() < 1e-9, "{a:?} vs {b:?}");
            }
        }
    }
}

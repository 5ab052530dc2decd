//! Evaluation: leave-one-out accuracy, in-sample group spread, magnitude and dip
//! uniformity.

use crate::calibration::{
    FieldCalibration, FitLoss, Options, Prepared, Stage, assemble, calibrate_prepared, prepare,
    refine,
};
use crate::error::{Error, Result};
use crate::terms::Candidate;
use model::{BodyAxis, Shot};
use nalgebra::Vector3;
use serde::Serialize;

/// How a fold of a leave-one-out ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Fold {
    /// Refitted and scored: its error counts in the statistics.
    Ok,
    /// The refit stopped without converging (its budget): failed, left out of the
    /// statistics (its error is reported but not used).
    NotConverged,
    /// Every other shot of the held-out shot's group is an exact copy of it: nothing to
    /// compare with, left out of the statistics (its error is NaN, `null` in JSON).
    NoReference,
}

/// One held-out shot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LooShot {
    /// Index of the shot in the input.
    pub index: usize,
    /// Its group id.
    pub group: u32,
    /// Angle between its pointing direction and the mean direction of the rest of its
    /// group, both with the calibration fitted without it (and without its exact
    /// duplicates), degrees.
    pub error_deg: f64,
    /// How the fold ended: only [`Fold::Ok`] folds count in the statistics.
    pub fold: Fold,
    /// The exact duplicates of the shot (identical readings) left out of its fold with
    /// it, as input indices.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub duplicates: Vec<usize>,
}

/// Leave-one-out accuracy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LooReport {
    /// Mean error over the scored folds ([`Fold::Ok`]), degrees: the accuracy.
    pub accuracy_deg: f64,
    /// Root mean square error over the scored folds, degrees.
    pub rms_deg: f64,
    /// Largest error over the scored folds, degrees.
    pub max_deg: f64,
    /// Every held-out shot, in input order.
    pub shots: Vec<LooShot>,
    /// Folds whose refit stopped on its budget rather than a convergence test: failed,
    /// out of the statistics.
    pub unconverged: usize,
    /// Folds without another distinct shot in the group ([`Fold::NoReference`]).
    pub no_reference: usize,
    /// Sets of shots with identical readings (g and m equal, every component), as input
    /// indices: each held-out shot's duplicates are left out of its fold, since they
    /// would otherwise make the leave-one-out optimistic.
    pub duplicates: Vec<Vec<usize>>,
    /// Solver iterations over all refits (joint stage).
    pub iterations: usize,
    /// The stage evaluated.
    pub stage: Stage,
    /// The odd non-linear order of a fixed model (`NonLinear::Order`); 0 for the linear
    /// model, another family, and `NonLinear::Auto` (whose choices, fold by fold, are in
    /// `nested`).
    pub order: usize,
    /// With `NonLinear::Auto`: the nested leave-one-out (each fold chooses its own terms
    /// from its training shots).
    pub nested: Option<NestedLoo>,
}

impl LooReport {
    /// Folds that were not scored (not converged, or no reference).
    pub fn failed(&self) -> usize {
        self.shots.iter().filter(|s| s.fold != Fold::Ok).count()
    }
}

/// Sets of shots whose readings are identical (every component of g and m equal), as
/// sorted input indices, in order of their first shot; shots without a copy are left out.
pub fn duplicates(shots: &[Shot]) -> Vec<Vec<usize>> {
    let mut by: std::collections::HashMap<[u64; 6], Vec<usize>> = Default::default();
    for (i, s) in shots.iter().enumerate() {
        // +0.0 and -0.0 are the same reading
        let k = |x: f64| (x + 0.0).to_bits();
        by.entry([k(s.g.x), k(s.g.y), k(s.g.z), k(s.m.x), k(s.m.y), k(s.m.z)])
            .or_default()
            .push(i);
    }
    let mut sets: Vec<Vec<usize>> = by.into_values().filter(|v| v.len() > 1).collect();
    sets.sort();
    sets
}

/// For each shot, the other shots with identical readings.
pub(crate) fn twins(shots: &[Shot]) -> Vec<Vec<usize>> {
    let mut t = vec![Vec::new(); shots.len()];
    for set in duplicates(shots) {
        for &i in &set {
            t[i] = set.iter().copied().filter(|&j| j != i).collect();
        }
    }
    t
}

/// Mean, rms and max of the scored folds' errors; an error when none was scored.
pub(crate) fn fold_stats(folds: &[(f64, Fold)]) -> Result<(f64, f64, f64)> {
    let ok: Vec<f64> = folds
        .iter()
        .filter(|(_, f)| *f == Fold::Ok)
        .map(|(e, _)| *e)
        .collect();
    if ok.is_empty() && !folds.is_empty() {
        return Err(Error::NoScoredFold {
            folds: folds.len(),
            unconverged: folds
                .iter()
                .filter(|(_, f)| *f == Fold::NotConverged)
                .count(),
            no_reference: folds
                .iter()
                .filter(|(_, f)| *f == Fold::NoReference)
                .count(),
        });
    }
    let n = ok.len().max(1) as f64;
    Ok((
        ok.iter().sum::<f64>() / n,
        (ok.iter().map(|e| e.powi(2)).sum::<f64>() / n).sqrt(),
        ok.iter().fold(0.0_f64, |a, e| a.max(*e)),
    ))
}

/// In-sample figures of a calibration on a set of shots.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Mean over shots of `||g| - 1| + ||m| - 1|` (calibrated, unit fields).
    pub magnitude_uniformity: f64,
    /// Mean dip, degrees (`asin(g^ . m^)`).
    pub dip_mean_deg: f64,
    /// Standard deviation of the dip over shots, degrees.
    pub dip_std_deg: f64,
    /// Mean over grouped shots of the angle between a shot's pointing direction and its
    /// group's mean direction, degrees.
    pub group_spread_deg: f64,
    /// The largest such angle, degrees.
    pub group_spread_max_deg: f64,
    /// Per group.
    pub groups: Vec<GroupSpread>,
}

/// One group's in-sample spread.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSpread {
    /// Group id.
    pub id: u32,
    /// Its shots.
    pub shots: usize,
    /// Mean angle from the group's mean direction, degrees.
    pub mean_deg: f64,
    /// Largest angle, degrees.
    pub max_deg: f64,
}

/// In-sample evaluation of `cal` on `shots`.
pub fn evaluate(cal: &FieldCalibration, shots: &[Shot]) -> Result<Evaluation> {
    if shots.is_empty() {
        return Err(Error::TooFewShots {
            found: 0,
            needed: 1,
            why: "an evaluation needs shots",
        });
    }
    let n = shots.len() as f64;
    let mut mag = 0.0;
    let mut dips = Vec::with_capacity(shots.len());
    for (i, s) in shots.iter().enumerate() {
        let (g, m) = cal.correct_at(&s.g, &s.m, s.temp_c, i)?;
        mag += (g.norm() - 1.0).abs() + (m.norm() - 1.0).abs();
        let c = (g.dot(&m) / (g.norm() * m.norm())).clamp(-1.0, 1.0);
        dips.push(c.asin().to_degrees());
    }
    let dip_mean = dips.iter().sum::<f64>() / n;
    let dip_var = dips.iter().map(|d| (d - dip_mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    let mut ids: Vec<u32> = shots.iter().filter_map(|s| s.group).collect();
    ids.sort_unstable();
    ids.dedup();
    let mut groups = Vec::new();
    let (mut total, mut count, mut worst) = (0.0, 0usize, 0.0_f64);
    for id in ids {
        let dirs: Vec<Vector3<f64>> = shots
            .iter()
            .enumerate()
            .filter(|(_, s)| s.group == Some(id))
            .map(|(i, s)| cal.direction_of(&s.g, &s.m, s.temp_c, i))
            .collect::<Result<_>>()?;
        let mean = dirs.iter().sum::<Vector3<f64>>().normalize();
        let angles: Vec<f64> = dirs
            .iter()
            .map(|d| crate::frame::angle(d, &mean).to_degrees())
            .collect();
        let gmax = angles.iter().fold(0.0_f64, |a, &b| a.max(b));
        total += angles.iter().sum::<f64>();
        count += angles.len();
        worst = worst.max(gmax);
        groups.push(GroupSpread {
            id,
            shots: angles.len(),
            mean_deg: angles.iter().sum::<f64>() / angles.len() as f64,
            max_deg: gmax,
        });
    }
    Ok(Evaluation {
        magnitude_uniformity: mag / n,
        dip_mean_deg: dip_mean,
        dip_std_deg: dip_var.sqrt(),
        group_spread_deg: if count > 0 { total / count as f64 } else { 0.0 },
        group_spread_max_deg: worst,
        groups,
    })
}

/// Leave-one-out accuracy of an existing calibration `cal` of `shots` (its stage and
/// non-linear order are used; joint refits start from it). Each held-out shot's exact
/// duplicates are left out of its fold with it; a fold whose refit does not converge is
/// failed ([`Fold::NotConverged`]) and left out of the statistics.
pub fn loo_of(
    shots: &[Shot],
    cal: &FieldCalibration,
    axis: BodyAxis,
    opts: &Options,
) -> Result<LooReport> {
    let prep = prepare(shots, true)?;
    let spec = cal.inner.layout.nl;
    let order = match spec.acc {
        Some(crate::terms::Basis::Odd { order }) => order,
        _ => 0,
    };
    let opts = Options {
        stage: cal.stage,
        ..opts.clone()
    };
    let twins = twins(shots);
    let mut out = Vec::new();
    let mut iterations = 0;
    for (i, dup) in twins.iter().enumerate() {
        let Some(k) = prep.group[i] else { continue };
        let skip: Vec<usize> = std::iter::once(i).chain(dup.iter().copied()).collect();
        if !(0..shots.len()).any(|j| prep.group[j] == Some(k) && !skip.contains(&j)) {
            // the group is copies of this shot: nothing to refit against or compare with
            out.push(LooShot {
                index: i,
                group: prep.group_ids[k],
                error_deg: f64::NAN,
                fold: Fold::NoReference,
                duplicates: dup.clone(),
            });
            continue;
        }
        let mut fold = Fold::Ok;
        let ci = if cal.stage == Stage::Joint {
            let mut inner = cal.inner.clone();
            let s = refine(&mut inner, &skip, &opts)?;
            if !s.converged {
                fold = Fold::NotConverged;
            }
            iterations += s.iterations;
            assemble(inner, axis, cal.stage, Some(s), &prep.counts)?
        } else {
            calibrate_prepared(&without(&prep, &skip), axis, &opts, spec)?
        };
        let error_deg = match held_out(&ci, shots, i, &skip, |j| prep.group[j] == Some(k))? {
            Some(e) => e,
            None => {
                fold = Fold::NoReference;
                f64::NAN
            }
        };
        out.push(LooShot {
            index: i,
            group: prep.group_ids[k],
            error_deg,
            fold,
            duplicates: dup.clone(),
        });
    }
    let folds: Vec<(f64, Fold)> = out.iter().map(|s| (s.error_deg, s.fold)).collect();
    let (accuracy_deg, rms_deg, max_deg) = fold_stats(&folds)?;
    let count = |f: Fold| out.iter().filter(|s| s.fold == f).count();
    Ok(LooReport {
        accuracy_deg,
        rms_deg,
        max_deg,
        unconverged: count(Fold::NotConverged),
        no_reference: count(Fold::NoReference),
        shots: out,
        duplicates: duplicates(shots),
        iterations,
        stage: cal.stage,
        order,
        nested: None,
    })
}

/// The angle between shot `i`'s pointing direction and the mean direction of the other
/// shots `j` of its group (`same_group(j)`) not in `skip`, with `ci`, degrees; `None`
/// when no such shot is left.
pub(crate) fn held_out(
    ci: &FieldCalibration,
    shots: &[Shot],
    i: usize,
    skip: &[usize],
    same_group: impl Fn(usize) -> bool,
) -> Result<Option<f64>> {
    let wi = ci.direction_of(&shots[i].g, &shots[i].m, shots[i].temp_c, i)?;
    let mut rest = Vector3::zeros();
    let mut n = 0;
    for (j, sj) in shots.iter().enumerate() {
        if j != i && !skip.contains(&j) && same_group(j) {
            rest += ci.direction_of(&sj.g, &sj.m, sj.temp_c, j)?;
            n += 1;
        }
    }
    Ok((n > 0).then(|| crate::frame::angle(&wi, &rest).to_degrees()))
}

/// `p` without the shots `skip`.
fn without(p: &Prepared, skip: &[usize]) -> Prepared {
    let keep = |v: &Vec<Vector3<f64>>| {
        v.iter()
            .enumerate()
            .filter(|(j, _)| !skip.contains(j))
            .map(|(_, x)| *x)
            .collect()
    };
    let mut counts = p.counts.clone();
    for &i in skip {
        if let Some(k) = p.group[i] {
            counts[k] -= 1;
        }
    }
    Prepared {
        g: keep(&p.g),
        m: keep(&p.m),
        group: p
            .group
            .iter()
            .enumerate()
            .filter(|(j, _)| !skip.contains(j))
            .map(|(_, g)| *g)
            .collect(),
        group_ids: p.group_ids.clone(),
        counts,
        temps: p
            .temps
            .iter()
            .enumerate()
            .filter(|(j, _)| !skip.contains(j))
            .map(|(_, t)| *t)
            .collect(),
    }
}

/// One outer fold of [`crate::nested_loo`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NestedFold {
    /// The held-out shot's index.
    pub index: usize,
    /// Its group id.
    pub group: u32,
    /// [`held_out_error`] with the calibration chosen and fitted without it, degrees.
    pub error_deg: f64,
    /// What the fold's selection chose.
    pub chosen: Candidate,
    /// The loss of the fold's fit.
    pub loss: FitLoss,
    /// How the fold ended: only [`Fold::Ok`] folds count in the statistics.
    pub fold: Fold,
    /// The held-out shot's exact duplicates, left out of the fold with it.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub duplicates: Vec<usize>,
}

/// The leave-one-out of a whole calibration procedure, selection included.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NestedLoo {
    /// One fold per grouped shot, in input order.
    pub per_fold: Vec<NestedFold>,
    /// Mean error, degrees: the accuracy.
    pub mean_deg: f64,
    /// Root mean square error, degrees.
    pub rms_deg: f64,
    /// Largest error, degrees.
    pub max_deg: f64,
    /// Folds whose selection chose non-linear terms.
    pub nonlinear_folds: usize,
}

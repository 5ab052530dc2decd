//! Honest choice of the non-linear terms: every choice made from the shots of the
//! calibration itself, and the nested leave-one-out that scores the whole procedure.
//!
//! [`select`] (what `NonLinear::Auto` runs) on a set of shots:
//! 1. the linear joint fit, and from its residuals the per-component noise `sigma` of a
//!    unit field;
//! 2. every candidate of [`crate::terms::candidates`] fitted from the linear solution, with
//!    one ridge row `(sigma / tau) c` per coefficient;
//! 3. each candidate scored by the leave-one-out of ITS OWN shots, each held-out shot's
//!    refit replaced by one Gauss-Newton step from the candidate's solution on the shots
//!    without it ([`one_step_loo`]);
//! 4. the one-standard-error rule: the best score plus its standard error is the bar, and
//!    the simplest candidate under it wins (the linear model first, then fewer
//!    coefficients, then the stronger shrinkage).
//!
//! [`nested_loo`] is the leave-one-out of that whole procedure: for each grouped shot, the
//! selection runs on the other shots only, and the shot is scored with what it chose.

pub use crate::calibration::{BaseScore, CandidateScore, SelectionReport};
use crate::calibration::{
    CAUCHY_C, FieldCalibration, FitLoss, NonLinear, Options, Prepared, Stage, assemble, build,
    calibrate_prepared, prepare, refine, write_back,
};
use crate::error::{Error, Result};
pub use crate::evaluate::{Fold, NestedFold, NestedLoo};
use crate::joint::{Joint, Layout};
use crate::terms::{Candidate, TermsSpec, candidates};
use model::{BodyAxis, Shot};
use nalgebra::{DMatrix, DVector, Vector3};

/// The per-component noise of a unit field from a joint fit's residuals: `sqrt(2 cost /
/// dof)` of the least-squares fit, `dof` the rows less every parameter (the eliminated dip
/// and group directions too). `None` before the joint stage.
pub fn noise_sigma(cal: &FieldCalibration) -> Option<f64> {
    cal.solve.as_ref()?;
    Some(cal.base().sigma)
}

/// The angle between shot `i`'s pointing direction and the mean direction of the other
/// shots of its group, both with `cal`, degrees: the leave-one-out statistic of shot `i`
/// when `cal` was fitted without it. Errors: shot `i` is free or out of range, or its group
/// has no other shot.
pub fn held_out_error(cal: &FieldCalibration, shots: &[Shot], i: usize) -> Result<f64> {
    let Some(k) = shots.get(i).and_then(|s| s.group) else {
        return Err(Error::NotGrouped {
            index: i,
            shots: shots.len(),
        });
    };
    let s = &shots[i];
    let wi = cal.direction_of(&s.g, &s.m, s.temp_c, i)?;
    let mut rest = Vector3::zeros();
    let mut n = 0;
    for (j, sj) in shots.iter().enumerate() {
        if j != i && sj.group == Some(k) {
            rest += cal.direction_of(&sj.g, &sj.m, sj.temp_c, j)?;
            n += 1;
        }
    }
    if n == 0 {
        return Err(Error::SmallGroup { group: k, found: 1 });
    }
    Ok(crate::frame::angle(&wi, &rest).to_degrees())
}

/// The joint-stage options of a fit of one fixed model.
fn fixed(opts: &Options) -> Options {
    Options {
        stage: Stage::Joint,
        nonlinear: NonLinear::Off,
        ..opts.clone()
    }
}

/// Fit `cand` on prepared shots from the linear fit `lin` (its noise `sigma`).
fn fit_candidate(
    prep: &Prepared,
    axis: BodyAxis,
    opts: &Options,
    lin: &FieldCalibration,
    sigma: f64,
    cand: &Candidate,
) -> Result<FieldCalibration> {
    if cand.is_linear() {
        return Ok(lin.clone());
    }
    if !(cand.tau.is_finite() && cand.tau > 0.0)
        || [cand.spec.acc, cand.spec.mag]
            .iter()
            .flatten()
            .any(|b| !b.valid())
    {
        return Err(Error::Candidate(cand.to_string()));
    }
    // A noiseless fit still shrinks: sigma floored at 1e-6 of the field.
    let ridge = sigma.max(1e-6) / cand.tau;
    let mut cal = build(
        prep,
        axis,
        &fixed(opts),
        cand.spec,
        ridge,
        &lin.start(),
        Some(lin.base()),
    )?;
    cal.candidate = *cand;
    Ok(cal)
}

/// The tolerance at which [`select`] screens the non-linear candidates.
pub const SCREEN_TOL: f64 = 1e-7;

/// The joint refinement of `cal` again from its solution, at `opts.tol`.
fn polish(cal: &FieldCalibration, opts: &Options) -> Result<FieldCalibration> {
    let mut inner = cal.inner.clone();
    let s = refine(&mut inner, &[], opts)?;
    let counts: Vec<usize> = cal.groups.iter().map(|g| g.shots).collect();
    let mut out = assemble(inner, cal.axis, Stage::Joint, Some(s), &counts)?;
    out.candidate = cal.candidate;
    Ok(out)
}

/// Calibrate with one fixed candidate: the linear joint fit, then (for a non-linear
/// candidate) the candidate's terms fitted from it with their ridge rows.
pub fn calibrate_candidate(
    shots: &[Shot],
    axis: BodyAxis,
    opts: &Options,
    cand: &Candidate,
) -> Result<FieldCalibration> {
    let o = fixed(opts);
    o.check()?;
    let prep = prepare(shots, true)?;
    let lin = calibrate_prepared(&prep, axis, &o, TermsSpec::NONE)?;
    let sigma = noise_sigma(&lin).unwrap_or(0.0);
    fit_candidate(&prep, axis, &o, &lin, sigma, cand)
}

/// Leave-one-out errors of a joint calibration on its own shots, each refit replaced by
/// one Gauss-Newton step: for grouped shot `i`, the residuals and Jacobian of the problem
/// without `i` at `cal`'s solution, the step `-J^+ r`, and [`held_out_error`] with the
/// stepped calibration. From a solution that already fits the other 23 shots closely the
/// step is the first, and by far the largest, iteration of the refit. One error per
/// grouped shot, in input order.
pub fn one_step_loo(cal: &FieldCalibration, shots: &[Shot], axis: BodyAxis) -> Result<Vec<f64>> {
    let inner = &cal.inner;
    if cal.stage != Stage::Joint || inner.data.g.len() != shots.len() {
        return Err(Error::NotJoint);
    }
    let l = inner.layout;
    let le = Layout {
        eliminate: true,
        ..l
    };
    let x0 = le.reduce(&inner.x);
    let counts: Vec<usize> = cal.groups.iter().map(|g| g.shots).collect();
    let twins = crate::evaluate::twins(shots);
    let mut out = Vec::new();
    for (i, s) in shots.iter().enumerate() {
        let Some(group) = s.group else {
            continue;
        };
        // the held-out shot and its exact duplicates, which would otherwise vouch for it
        let skip: Vec<usize> = std::iter::once(i).chain(twins[i].iter().copied()).collect();
        let prob = Joint::new(&inner.data, le, &skip, Vector3::z());
        let (m, n) = trr::Problem::dims(&prob);
        let mut r = vec![0.0; m];
        let mut jac = vec![0.0; m * n];
        prob.eval(&x0, &mut r, Some(&mut jac));
        let f = inner.data.loss_scale;
        if f > 0.0 {
            // The robust loss `ln(1 + z)`, `z = (r / f)^2`: the rows scaled as the solver
            // scales them (Triggs et al.'s correction, scipy's and trr's), `J` by
            // `sqrt(rho' + 2 rho'' z)` and `r` by `rho' / sqrt(..)`, so the step is the
            // Gauss-Newton step of the robust cost.
            for (q, rq) in r.iter_mut().enumerate() {
                let z = (*rq / f).powi(2);
                let r1 = 1.0 / (1.0 + z);
                let r2 = -r1 * r1;
                let js = (r1 + 2.0 * r2 * z).max(f64::EPSILON).sqrt();
                *rq *= r1 / js;
                for v in &mut jac[q * n..(q + 1) * n] {
                    *v *= js;
                }
            }
        }
        let step = gauss_newton_step(DMatrix::from_row_slice(m, n, &jac), DVector::from_vec(r))
            .ok_or(Error::SingularCalibration {
                sensor: "joint problem (one-step leave-one-out)",
            })?;
        let x1: Vec<f64> = x0.iter().zip(step.iter()).map(|(a, d)| a + d).collect();
        let (dip, groups) = prob.profile(&x1);
        let mut inn = inner.clone();
        write_back(&mut inn.x, l, &x1, dip, &groups);
        let ci = assemble(inn, axis, Stage::Joint, None, &counts)?;
        let same = |j: usize| shots[j].group == Some(group);
        out.push(
            crate::evaluate::held_out(&ci, shots, i, &skip, same)?
                .ok_or(Error::DuplicateGroup { group, index: i })?,
        );
    }
    Ok(out)
}

/// The effective degrees of freedom of a fit's non-linear coefficients: with `A` the
/// Jacobian at the solution including the ridge rows `rho I` of the `q` coefficients,
/// `edf = q - rho^2 tr_nl((A^T A)^-1)` (the trace of the hat matrix less the parameters
/// without shrinkage; Hastie, Tibshirani and Friedman, eq. 3.50). `q` without ridge, 0 for
/// the linear model.
pub fn effective_df(cal: &FieldCalibration) -> f64 {
    let inner = &cal.inner;
    let l = inner.layout;
    let q = l.nl.n();
    if q == 0 {
        return 0.0;
    }
    let rho = inner.data.ridge;
    if rho <= 0.0 {
        return q as f64;
    }
    let le = Layout {
        eliminate: true,
        ..l
    };
    let prob = Joint::new(&inner.data, le, &[], Vector3::z());
    let (m, n) = trr::Problem::dims(&prob);
    let mut r = vec![0.0; m];
    let mut jac = vec![0.0; m * n];
    prob.eval(&le.reduce(&inner.x), &mut r, Some(&mut jac));
    let a = DMatrix::from_row_slice(m, n, &jac);
    let rr = a.qr().r();
    let Some(rinv) = rr.solve_upper_triangular(&DMatrix::identity(n, n)) else {
        return q as f64;
    };
    // diag((A^T A)^-1) = row norms of R^-1, squared.
    let first = le.nlg();
    let tr: f64 = (first..first + q).map(|i| rinv.row(i).norm_squared()).sum();
    (q as f64 - rho * rho * tr).clamp(0.0, q as f64)
}

/// `-J^+ r` by a QR factorisation (full column rank), or an SVD when `R` is singular.
fn gauss_newton_step(j: DMatrix<f64>, r: DVector<f64>) -> Option<DVector<f64>> {
    if j.iter().chain(r.iter()).any(|v| !v.is_finite()) {
        return None;
    }
    let qr = j.clone().qr();
    let mut qtr = r.clone();
    qr.q_tr_mul(&mut qtr);
    let n = j.ncols();
    let qtr = qtr.rows(0, n).into_owned();
    let rr = qr.r();
    let tiny = rr.diagonal().iter().map(|d| d.abs()).fold(0.0, f64::max) * 1e-12;
    if rr.diagonal().iter().all(|d| d.abs() > tiny)
        && let Some(x) = rr.solve_upper_triangular(&qtr)
    {
        return Some(-x);
    }
    j.svd(true, true).solve(&r, 1e-12).ok().map(|x| -x)
}

/// The standard normal quantile of `p` in (0, 1) (bisection on the distribution function;
/// `erfc` by the Numerical Recipes Chebyshev fit, relative error below 1.2e-7).
pub fn normal_quantile(p: f64) -> f64 {
    let erfc = |x: f64| {
        let z = x.abs();
        let t = 1.0 / (1.0 + 0.5 * z);
        let r = t
            * (-z * z - 1.265_512_23
                + t * (1.000_023_68
                    + t * (0.374_091_96
                        + t * (0.096_784_18
                            + t * (-0.186_288_06
                                + t * (0.278_868_07
                                    + t * (-1.135_203_98
                                        + t * (1.488_515_87
                                            + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
                .exp();
        if x >= 0.0 { r } else { 2.0 - r }
    };
    let cdf = |x: f64| 0.5 * erfc(-x / std::f64::consts::SQRT_2);
    let p = p.clamp(1e-12, 1.0 - 1e-12);
    let (mut lo, mut hi) = (-10.0, 10.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if cdf(mid) < p {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The mean and its standard error of a list of errors.
fn mean_se(e: &[f64]) -> (f64, f64) {
    let n = e.len() as f64;
    let mean = e.iter().sum::<f64>() / n;
    let var = e.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, (var / n).sqrt())
}

/// Choose the non-linear terms from `shots` alone (see the module) and return the chosen
/// calibration, with the account in [`FieldCalibration::selection`]. The candidates are
/// those of `opts.families` with odd orders up to `max_order` of `opts.nonlinear` (2 when
/// it is not `Auto`); the linear model is always one.
pub fn select(shots: &[Shot], axis: BodyAxis, opts: &Options) -> Result<FieldCalibration> {
    let o = fixed(opts);
    o.check()?;
    let max_order = match opts.nonlinear {
        NonLinear::Auto { max_order } => max_order,
        _ => 2,
    };
    if max_order > 2 {
        return Err(Error::NonLinearOrder(max_order));
    }
    let prep = prepare(shots, true)?;
    // The base: least squares, or the Cauchy loss at the least-squares noise, fixed by
    // `opts.loss` or chosen by the lower leave-one-out score (least squares on a tie).
    let ls = calibrate_prepared(
        &prep,
        axis,
        &o.clone().loss(FitLoss::LeastSquares),
        TermsSpec::NONE,
    )?;
    let sigma = noise_sigma(&ls).unwrap_or(0.0);
    let robust_fit = || {
        let mut b = ls.base();
        b.loss_scale = CAUCHY_C * sigma.max(1e-9);
        build(&prep, axis, &o, TermsSpec::NONE, 0.0, &ls.start(), Some(b))
    };
    let mut base_scores = Vec::new();
    let (lin, loss) = match opts.loss {
        FitLoss::LeastSquares => (ls, FitLoss::LeastSquares),
        FitLoss::Cauchy => (robust_fit()?, FitLoss::Cauchy),
        FitLoss::Auto => {
            let rob = robust_fit()?;
            let (m_ls, se_ls) = mean_se(&one_step_loo(&ls, shots, axis)?);
            let (m_rob, se_rob) = mean_se(&one_step_loo(&rob, shots, axis)?);
            base_scores = vec![
                BaseScore {
                    loss: FitLoss::LeastSquares,
                    loo_deg: m_ls,
                    se_deg: se_ls,
                },
                BaseScore {
                    loss: FitLoss::Cauchy,
                    loo_deg: m_rob,
                    se_deg: se_rob,
                },
            ];
            // The two bases have the same parameters: no tie rule, the lower score wins.
            if m_ls <= m_rob {
                (ls, FitLoss::LeastSquares)
            } else {
                (rob, FitLoss::Cauchy)
            }
        }
    };

    let cands = candidates(&opts.families, max_order, axis);
    let mut fits: Vec<Option<FieldCalibration>> = Vec::with_capacity(cands.len());
    let mut scores = Vec::with_capacity(cands.len());
    let mut errors: Vec<Vec<f64>> = Vec::with_capacity(cands.len());
    // Candidates are screened at a looser tolerance (their held-out errors need 1e-4 deg,
    // not 1e-10 of the cost); the one chosen is then polished at `opts.tol`.
    let screen = Options {
        tol: o.tol.max(SCREEN_TOL),
        ..o.clone()
    };
    for c in &cands {
        let res = fit_candidate(&prep, axis, &screen, &lin, sigma, c)
            .and_then(|cal| one_step_loo(&cal, shots, axis).map(|e| (cal, e)));
        match res {
            Ok((cal, e)) => {
                let (mean, se) = mean_se(&e);
                scores.push(CandidateScore {
                    candidate: *c,
                    loo_deg: mean,
                    se_deg: se,
                    edf: effective_df(&cal),
                    gain_deg: 0.0,
                    gain_se_deg: 0.0,
                    significant: false,
                    failed: None,
                });
                errors.push(e);
                fits.push(Some(cal));
            }
            // The linear model must fit; a candidate that fails is out of the running.
            Err(e) if c.is_linear() => return Err(e),
            Err(e) => {
                scores.push(CandidateScore {
                    candidate: *c,
                    loo_deg: f64::NAN,
                    se_deg: f64::NAN,
                    edf: f64::NAN,
                    gain_deg: f64::NAN,
                    gain_se_deg: f64::NAN,
                    significant: false,
                    failed: Some(e.to_string()),
                });
                errors.push(Vec::new());
                fits.push(None);
            }
        }
    }
    // Terms must beat the linear model, shot by shot: the mean of the paired differences
    // of the held-out errors above `z` standard errors of it, `z` the one-sided 5 % point
    // shared by the candidates (Bonferroni).
    let k = scores
        .iter()
        .skip(1)
        .filter(|s| s.loo_deg.is_finite())
        .count();
    let z = normal_quantile(1.0 - 0.05 / k.max(1) as f64);
    for (c, e) in scores.iter_mut().zip(&errors).skip(1) {
        if e.len() == errors[0].len() && !e.is_empty() {
            let d: Vec<f64> = errors[0].iter().zip(e).map(|(a, b)| a - b).collect();
            let (gain, se) = mean_se(&d);
            c.gain_deg = gain;
            c.gain_se_deg = se;
            c.significant = gain > z * se;
        }
    }
    // Among the linear model and the significant candidates: the best, the bar of the
    // one-standard-error rule, and the simplest under it (the fewest effective degrees of
    // freedom; the linear model has none; ties by the candidates' order).
    let eligible =
        |i: usize, s: &CandidateScore| i == 0 || (s.significant && s.loo_deg.is_finite());
    let (ib, best) = scores
        .iter()
        .enumerate()
        .filter(|(i, s)| eligible(*i, s))
        .min_by(|a, b| a.1.loo_deg.total_cmp(&b.1.loo_deg))
        .map(|(i, s)| (i, s.clone()))
        .ok_or(Error::NotJoint)?;
    let bar = best.loo_deg + best.se_deg;
    let chosen = scores
        .iter()
        .enumerate()
        .filter(|(i, s)| eligible(*i, s) && s.loo_deg <= bar)
        .min_by(|a, b| a.1.edf.total_cmp(&b.1.edf).then(a.0.cmp(&b.0)))
        .map_or(ib, |(i, _)| i);
    let mut cal = fits[chosen].take().ok_or(Error::NotJoint)?;
    if chosen > 0 {
        cal = polish(&cal, &o)?;
    }
    cal.candidate = cands[chosen];
    cal.selection = Some(SelectionReport {
        loss,
        bases: base_scores,
        chosen: cands[chosen],
        sigma,
        best_deg: best.loo_deg,
        bar_deg: bar,
        z,
        scores,
    });
    Ok(cal)
}

/// Leave-one-out of [`crate::calibrate`] with `opts` (selection included when
/// `opts.nonlinear` is `Auto`): for each grouped shot, the calibration of the other shots
/// from scratch, and [`held_out_error`] of the shot with it. The same as an explicit loop
/// that calls `calibrate` on each fold's training shots.
pub fn nested_loo(shots: &[Shot], axis: BodyAxis, opts: &Options) -> Result<NestedLoo> {
    opts.check()?;
    prepare(shots, true)?;
    let twins = crate::evaluate::twins(shots);
    let mut per_fold = Vec::new();
    for (i, s) in shots.iter().enumerate() {
        let Some(group) = s.group else { continue };
        let skip: Vec<usize> = std::iter::once(i).chain(twins[i].iter().copied()).collect();
        let same = |j: usize| shots[j].group == Some(group);
        if !(0..shots.len()).any(|j| same(j) && !skip.contains(&j)) {
            per_fold.push(NestedFold {
                index: i,
                group,
                error_deg: f64::NAN,
                chosen: Candidate::LINEAR,
                loss: FitLoss::LeastSquares,
                fold: Fold::NoReference,
                duplicates: twins[i].clone(),
            });
            continue;
        }
        let train: Vec<Shot> = shots
            .iter()
            .enumerate()
            .filter(|(j, _)| !skip.contains(j))
            .map(|(_, s)| *s)
            .collect();
        let cal = crate::calibrate(&train, axis, opts)?;
        let converged = cal.solve.as_ref().is_none_or(|s| s.converged);
        per_fold.push(NestedFold {
            index: i,
            group,
            error_deg: crate::evaluate::held_out(&cal, shots, i, &skip, same)?.unwrap_or(f64::NAN),
            chosen: cal.candidate,
            loss: cal.loss(),
            fold: if converged {
                Fold::Ok
            } else {
                Fold::NotConverged
            },
            duplicates: twins[i].clone(),
        });
    }
    let folds: Vec<(f64, Fold)> = per_fold.iter().map(|f| (f.error_deg, f.fold)).collect();
    let (mean_deg, rms_deg, max_deg) = crate::evaluate::fold_stats(&folds)?;
    Ok(NestedLoo {
        mean_deg,
        rms_deg,
        max_deg,
        nonlinear_folds: per_fold.iter().filter(|f| !f.chosen.is_linear()).count(),
        per_fold,
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn normal_quantiles() {
        // Published values: 1.6449 (95 %), 2.5758 (99.5 %), 0 (50 %).
        assert!((super::normal_quantile(0.95) - 1.644_854).abs() < 1e-5);
        assert!((super::normal_quantile(0.995) - 2.575_829).abs() < 1e-5);
        assert!(super::normal_quantile(0.5).abs() < 1e-6);
    }
}

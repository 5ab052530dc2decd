//! Leave-one-out and k-fold cross-validation, and spread selection over a candidate grid.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::condition::ConditionMethod;
use crate::dataset::{Dataset, OwnedData};
use crate::error::{Error, Result};
use crate::fit::fit_inner;
use crate::options::{Design, Options};

/// Per-sample leave-one-out residuals `y_i - f_{-i}(x_i)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LooErrors {
    /// `n_samples x n_outputs`, row-major.
    pub residuals: Vec<f64>,
    /// Mean of the squared residuals over all samples and outputs.
    pub mse: f64,
}

/// Closed-form leave-one-out residuals `e_i / (1 - H_ii)` of a design that is linear in its
/// output weights, `H` the hat matrix of the output layer (for ridge,
/// `H = X (X'X + lambda D)^-1 X'` with `D` leaving the bias free). This is the exact
/// leave-one-out error *with the hidden layer held fixed* (centres, widths, z-score); only
/// the output layer is refit. Defined for [`Design::Ridge`] with `lambda > 0` and
/// [`Design::Ols`] while every leverage is below 1; the interpolating designs
/// ([`Design::Exact`], [`Design::ExactMinNorm`], `Ridge { lambda: 0 }`) have `H = I` and get
/// [`Error::LooInterpolating`] (use [`loo_errors_refit`] there); a leverage numerically equal
/// to 1 elsewhere gives [`Error::LooUndefined`].
pub fn loo_errors(data: &Dataset, options: &Options) -> Result<LooErrors> {
    let options = options.check()?;
    data.check()?;
    let fitted = fit_inner(data, &options)?;
    match fitted.loo {
        Some(Ok(e)) => {
            let (n, q) = (e.nrows(), e.ncols());
            let residuals: Vec<f64> = (0..n)
                .flat_map(|i| (0..q).map(move |o| (i, o)))
                .map(|(i, o)| e[(i, o)])
                .collect();
            let mse = residuals.iter().map(|r| r * r).sum::<f64>() / (n * q) as f64;
            Ok(LooErrors { residuals, mse })
        }
        Some(Err(e)) => Err(e),
        None => Err(Error::LooInterpolating {
            design: match options.design {
                Design::Exact => "exact (newrbe)",
                Design::ExactMinNorm => "exact minimum-norm",
                Design::Ridge { .. } => "ridge with lambda = 0",
                Design::Ols { .. } => "OLS with every sample as a centre",
            },
        }),
    }
}

/// Brute-force leave-one-out: for each sample, the whole network (hidden layer included:
/// centres, OLS selection, z-score) is trained again on the other `N - 1` samples and
/// evaluated at the left-out one. `N` fits: `O(N^4)` for the exact design.
pub fn loo_errors_refit(data: &Dataset, options: &Options) -> Result<LooErrors> {
    let options = options.check()?;
    data.check()?;
    let n = data.n_samples;
    if n < 2 {
        return Err(Error::TooFewSamplesForCv(n));
    }
    let folds: Vec<Vec<usize>> = (0..n).map(|i| vec![i]).collect();
    held_out_residuals(data, &options, &folds)
}

/// How to score a candidate spread.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CrossValidation {
    /// Leave-one-out: closed form where defined (ridge, OLS), full refits otherwise.
    LeaveOneOut,
    /// k-fold with a seeded shuffle (ChaCha8, Fisher-Yates); every fold refits the whole
    /// network.
    KFold {
        /// Number of folds, `2 <= k <= n_samples`.
        k: usize,
        /// Seed of the shuffle: the same seed gives the same folds and scores.
        seed: u64,
    },
}

/// How a score was obtained.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CvMethod {
    /// `e_i / (1 - H_ii)`, hidden layer fixed.
    ClosedFormLoo,
    /// Leave-one-out by `N` full refits.
    RefitLoo,
    /// k-fold by `k` full refits.
    KFold,
}

/// The score of one candidate spread.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpreadScore {
    /// The candidate.
    pub spread: f64,
    /// Cross-validated mean squared error over all samples and outputs.
    pub cv_mse: f64,
    /// How `cv_mse` was computed.
    pub method: CvMethod,
}

/// Result of [`select_spread`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpreadSelection {
    /// The candidate with the smallest cross-validated MSE (the first one on ties).
    pub best_spread: f64,
    /// Its index in the candidate list.
    pub best_index: usize,
    /// One score per candidate, in the order given.
    pub scores: Vec<SpreadScore>,
}

/// Scores every candidate spread by cross-validation of `base` (its `spread` is replaced
/// by each candidate) and returns the best.
pub fn select_spread(
    data: &Dataset,
    candidates: &[f64],
    cv: CrossValidation,
    base: &Options,
) -> Result<SpreadSelection> {
    data.check()?;
    base.check()?;
    if candidates.is_empty() {
        return Err(Error::NoCandidates);
    }
    if let Some(i) = candidates.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::CandidateSpread {
            index: i,
            value: candidates[i],
        });
    }
    let n = data.n_samples;
    if n < 2 {
        return Err(Error::TooFewSamplesForCv(n));
    }
    let folds = match cv {
        CrossValidation::KFold { k, seed } => Some(kfold_indices(n, k, seed)?),
        CrossValidation::LeaveOneOut => None,
    };
    let mut scores = Vec::with_capacity(candidates.len());
    for &spread in candidates {
        scores.push(score_candidate(
            data,
            &base.spread(spread),
            folds.as_deref(),
        )?);
    }
    if scores.iter().all(|s| s.cv_mse.is_infinite()) {
        return Err(Error::LinearAlgebra(
            "no candidate spread gives a numerically solvable design".into(),
        ));
    }
    let mut best_index = 0;
    for (i, s) in scores.iter().enumerate() {
        if s.cv_mse < scores[best_index].cv_mse {
            best_index = i;
        }
    }
    Ok(SpreadSelection {
        best_spread: scores[best_index].spread,
        best_index,
        scores,
    })
}

/// The cross-validated score of one candidate (`options.spread` is the candidate), as
/// [`select_spread`] computes it: k-fold refits when `folds` are given; otherwise the closed
/// form where the design has one ([`Design::Ridge`] with `lambda > 0`, [`Design::Ols`]) and
/// every leverage is below 1, else `N` full refits. A numerically singular design scores
/// `+inf` (it loses rather than aborting a selection).
pub(crate) fn score_candidate(
    data: &Dataset,
    options: &Options,
    folds: Option<&[Vec<usize>]>,
) -> Result<SpreadScore> {
    let spread = options.spread;
    let attempt = || -> Result<SpreadScore> {
        Ok(match folds {
            Some(f) => SpreadScore {
                spread,
                cv_mse: held_out_residuals(data, options, f)?.mse,
                method: CvMethod::KFold,
            },
            None => {
                let closed = match options.design {
                    Design::Ridge { lambda } if lambda > 0.0 => true,
                    Design::Ols { .. } => true,
                    _ => false,
                };
                let fast = if closed {
                    match loo_errors(data, options) {
                        Ok(e) => Some(e.mse),
                        Err(Error::LooUndefined { .. } | Error::LooInterpolating { .. }) => None,
                        Err(e) => return Err(e),
                    }
                } else {
                    None
                };
                match fast {
                    Some(mse) => SpreadScore {
                        spread,
                        cv_mse: mse,
                        method: CvMethod::ClosedFormLoo,
                    },
                    None => SpreadScore {
                        spread,
                        cv_mse: loo_errors_refit(data, options)?.mse,
                        method: CvMethod::RefitLoo,
                    },
                }
            }
        })
    };
    match attempt() {
        Ok(score) => Ok(score),
        // A candidate whose design is numerically singular (e.g. OLS with a spread so wide
        // that the neurons are dependent) cannot be scored: it loses, rather than aborting
        // the whole selection.
        Err(Error::LinearAlgebra(_)) => Ok(SpreadScore {
            spread,
            cv_mse: f64::INFINITY,
            method: if folds.is_some() {
                CvMethod::KFold
            } else {
                CvMethod::RefitLoo
            },
        }),
        Err(e) => Err(e),
    }
}

/// The k folds of `0..n` after a seeded Fisher-Yates shuffle; fold sizes differ by at most
/// one. Written out here (not `SliceRandom::shuffle`) so the folds depend only on the
/// ChaCha8 stream, not on how a rand version implements shuffling.
pub fn kfold_indices(n: usize, k: usize, seed: u64) -> Result<Vec<Vec<usize>>> {
    if k < 2 || k > n {
        return Err(Error::Folds { k, n_samples: n });
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = rng.random_range(0..=i);
        idx.swap(i, j);
    }
    let mut folds = vec![Vec::new(); k];
    for (pos, i) in idx.into_iter().enumerate() {
        folds[pos % k].push(i);
    }
    Ok(folds)
}

/// Trains on the complement of each fold and returns the held-out residuals.
fn held_out_residuals(
    data: &Dataset,
    options: &Options,
    folds: &[Vec<usize>],
) -> Result<LooErrors> {
    let n = data.n_samples;
    let q = data.n_outputs;
    let mut residuals = vec![0.0; n * q];
    let mut in_fold = vec![false; n];
    let mut pred = vec![0.0; q];
    for fold in folds {
        in_fold.iter_mut().for_each(|f| *f = false);
        for &i in fold {
            in_fold[i] = true;
        }
        let train: Vec<usize> = (0..n).filter(|&i| !in_fold[i]).collect();
        let sub = OwnedData::subset(data, &train);
        // the held-out score does not need the kernel's condition number
        let fitted = fit_inner(&sub.view(), &options.condition(ConditionMethod::Skip))?;
        for &i in fold {
            fitted.network.predict(data.input(i), &mut pred)?;
            for o in 0..q {
                residuals[i * q + o] = data.target(i)[o] - pred[o];
            }
        }
    }
    let mse = residuals.iter().map(|r| r * r).sum::<f64>() / (n * q) as f64;
    Ok(LooErrors { residuals, mse })
}

//! Leave-one-out (closed form vs brute force), k-fold reproducibility, spread selection.
// Index loops mirror the formulas (sum over j of w[o][j] a[j]) in these tests.
#![allow(clippy::needless_range_loop)]

mod common;

use common::{brute_force_fixed_hidden, smooth_data};
use rbf::{
    CrossValidation, CvMethod, Dataset, Design, Error, Options, fit, kfold_indices, loo_errors,
    loo_errors_refit, select_spread,
};

fn assert_close(closed: &[f64], brute: &[f64], what: &str) {
    // 1e-8 relative: both sides solve least-squares problems whose conditioning here is
    // <= 1e5, so each carries ~1e-11 relative error; the identity itself is exact.
    let scale = brute.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (k, (c, b)) in closed.iter().zip(brute).enumerate() {
        assert!(
            (c - b).abs() <= 1e-8 * scale,
            "{what}: residual {k}: closed {c} vs brute {b}"
        );
    }
}

#[test]
fn ridge_closed_form_loo_equals_brute_force() {
    let (x, t) = smooth_data(30, 2, 2, 3.0, 21);
    let data = Dataset::new(&x, &t, 30, 2, 2).unwrap();
    for (spread, lambda, standardise) in [(1.0, 1e-3, false), (0.5, 0.1, false), (0.8, 1e-2, true)]
    {
        let opts = Options::new()
            .spread(spread)
            .design(Design::Ridge { lambda })
            .standardise(standardise);
        let (net, rep) = fit(&data, &opts).unwrap();
        let loo = loo_errors(&data, &opts).unwrap();
        let brute = brute_force_fixed_hidden(&data, &net, spread, lambda);
        assert_close(
            &loo.residuals,
            &brute,
            &format!("ridge spread {spread} lambda {lambda}"),
        );
        let report_loo = rep.loo_mse.unwrap();
        assert!((report_loo - loo.mse).abs() <= 1e-12 * loo.mse);
        // leave-one-out is never better than the training fit
        assert!(loo.mse >= rep.train_mse);
    }
}

#[test]
fn ols_closed_form_loo_equals_brute_force() {
    let (x, t) = smooth_data(40, 3, 2, 2.0, 8);
    let data = Dataset::new(&x, &t, 40, 3, 2).unwrap();
    for (spread, budget) in [(1.0, 8), (0.6, 15)] {
        let opts = Options::new().spread(spread).design(Design::Ols {
            goal_mse: 0.0,
            max_neurons: budget,
        });
        let (net, _) = fit(&data, &opts).unwrap();
        assert_eq!(net.n_neurons(), budget);
        let loo = loo_errors(&data, &opts).unwrap();
        let brute = brute_force_fixed_hidden(&data, &net, spread, 0.0);
        assert_close(
            &loo.residuals,
            &brute,
            &format!("ols spread {spread} budget {budget}"),
        );
    }
}

#[test]
fn closed_form_loo_is_undefined_for_interpolating_designs() {
    let (x, t) = smooth_data(12, 2, 1, 3.0, 2);
    let data = Dataset::new(&x, &t, 12, 2, 1).unwrap();
    for design in [
        Design::Exact,
        Design::ExactMinNorm,
        Design::Ridge { lambda: 0.0 },
    ] {
        let err = loo_errors(&data, &Options::new().design(design)).unwrap_err();
        assert!(
            matches!(err, Error::LooInterpolating { .. }),
            "{design:?}: {err}"
        );
    }
    assert_eq!(
        loo_errors(&data, &Options::new()).unwrap_err().to_string(),
        "closed-form leave-one-out is undefined for the interpolating exact (newrbe) design (every leverage H_ii is 1); use loo_errors_refit or k-fold cross-validation"
    );
    // ... while a full-refit LOO is always available.
    let refit = loo_errors_refit(&data, &Options::new()).unwrap();
    assert_eq!(refit.residuals.len(), 12);
    assert!(refit.mse.is_finite() && refit.mse > 0.0);
}

#[test]
fn kfold_is_reproducible_and_partitions() {
    let folds = kfold_indices(23, 5, 42).unwrap();
    assert_eq!(folds, kfold_indices(23, 5, 42).unwrap());
    assert_ne!(folds, kfold_indices(23, 5, 43).unwrap());
    let mut all: Vec<usize> = folds.iter().flatten().copied().collect();
    all.sort_unstable();
    assert_eq!(all, (0..23).collect::<Vec<_>>());
    let sizes: Vec<usize> = folds.iter().map(Vec::len).collect();
    assert!(
        sizes.iter().max().unwrap() - sizes.iter().min().unwrap() <= 1,
        "{sizes:?}"
    );

    let (x, t) = smooth_data(40, 2, 2, 3.0, 4);
    let data = Dataset::new(&x, &t, 40, 2, 2).unwrap();
    let cands = [0.3, 0.6, 1.2];
    let base = Options::new().design(Design::Ridge { lambda: 1e-4 });
    let cv = CrossValidation::KFold { k: 5, seed: 9 };
    let a = select_spread(&data, &cands, cv, &base).unwrap();
    let b = select_spread(&data, &cands, cv, &base).unwrap();
    assert_eq!(a, b);
    assert!(a.scores.iter().all(|s| s.method == CvMethod::KFold));
    let c = select_spread(
        &data,
        &cands,
        CrossValidation::KFold { k: 5, seed: 10 },
        &base,
    )
    .unwrap();
    assert_ne!(a.scores, c.scores);
}

#[test]
fn n_fold_equals_refit_leave_one_out() {
    // k = N folds are the N leave-one-out splits; each training set is the same ordered
    // subset, so the scores are identical to the last bit.
    let (x, t) = smooth_data(15, 2, 1, 3.0, 6);
    let data = Dataset::new(&x, &t, 15, 2, 1).unwrap();
    let base = Options::new();
    let k = select_spread(
        &data,
        &[0.7],
        CrossValidation::KFold { k: 15, seed: 1 },
        &base,
    )
    .unwrap();
    let l = loo_errors_refit(&data, &base.spread(0.7)).unwrap();
    assert_eq!(k.scores[0].cv_mse, l.mse);
    let s = select_spread(&data, &[0.7], CrossValidation::LeaveOneOut, &base).unwrap();
    assert_eq!(s.scores[0].method, CvMethod::RefitLoo);
    assert_eq!(s.scores[0].cv_mse, l.mse);
}

#[test]
fn spread_selection_rejects_extremes() {
    // Smooth targets on points ~0.3 apart: spread 0.01 leaves held-out points in the dark
    // (prediction = bias), spread 50 makes the kernel hopelessly ill conditioned and the
    // weights huge; a spread near the point spacing must win in between.
    let (x, t) = smooth_data(60, 2, 1, 3.0, 13);
    let data = Dataset::new(&x, &t, 60, 2, 1).unwrap();
    let cands = [0.01, 0.1, 0.5, 1.0, 2.0, 50.0];
    for (base, method) in [
        (
            Options::new().design(Design::Ridge { lambda: 1e-6 }),
            CvMethod::ClosedFormLoo,
        ),
        (Options::new(), CvMethod::RefitLoo),
    ] {
        let sel = select_spread(&data, &cands, CrossValidation::LeaveOneOut, &base).unwrap();
        assert!(sel.scores.iter().all(|s| s.method == method));
        assert!(
            sel.best_index > 0 && sel.best_index < cands.len() - 1,
            "{:?}",
            sel.scores
        );
        let min = sel
            .scores
            .iter()
            .map(|s| s.cv_mse)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(sel.scores[sel.best_index].cv_mse, min);
        assert_eq!(sel.best_spread, cands[sel.best_index]);
    }
}

/// A candidate whose design is numerically singular (OLS with a spread so wide that the
/// neurons are linearly dependent) scores +inf and loses instead of aborting the selection.
#[test]
fn a_singular_candidate_loses_instead_of_aborting() {
    let (x, t) = smooth_data(40, 2, 1, 3.0, 5);
    let data = Dataset::new(&x, &t, 40, 2, 1).unwrap();
    let base = Options::new().design(Design::Ols {
        goal_mse: 0.0,
        max_neurons: 30,
    });
    // at spread 1e4 every Gaussian is ~1 over the data: 30 neurons cannot be independent
    let sel = select_spread(&data, &[0.5, 1e4], CrossValidation::LeaveOneOut, &base).unwrap();
    assert_eq!(sel.best_index, 0, "{:?}", sel.scores);
    assert!(sel.scores[0].cv_mse.is_finite());
    assert!(sel.scores[1].cv_mse.is_infinite(), "{:?}", sel.scores);
}

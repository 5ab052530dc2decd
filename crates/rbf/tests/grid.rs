//! The spread / lambda search from one kernel eigendecomposition per spread: its
//! leave-one-out errors against the QR path (`loo_errors`), brute-force refits and an
//! analytic case; its selection against `select_spread` once per lambda; ties, fallbacks,
//! errors.

mod common;

use common::{
    CV_LAMBDAS, CV_SPREADS, brute_force_fixed_hidden, grid, input_scale, paper_trial0, smooth_data,
};
use proptest::prelude::*;
use rbf::{
    CrossValidation, CvMethod, Dataset, Design, Error, Options, fit, loo_errors, loo_errors_refit,
    ridge_loo_errors, select_spread, select_spread_lambda,
};

const EPS: f64 = f64::EPSILON;

fn ridge(spread: f64, lambda: f64) -> Options {
    Options::new()
        .spread(spread)
        .design(Design::Ridge { lambda })
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

#[test]
fn eigen_loo_equals_the_qr_closed_form_and_brute_force() {
    for (n, q, seed) in [(30usize, 2usize, 21u64), (25, 1, 3), (35, 3, 8)] {
        let (x, t) = smooth_data(n, 2, q, 3.0, seed);
        let data = Dataset::new(&x, &t, n, 2, q).unwrap();
        for (spread, standardise) in [(1.0, false), (0.5, false), (0.8, true)] {
            let lambdas = [1e-3, 1e-2, 0.1];
            let base = ridge(spread, 1.0).standardise(standardise);
            let eig = ridge_loo_errors(&data, &base, &lambdas).unwrap();
            assert_eq!(eig.len(), lambdas.len());
            for (e, &lambda) in eig.iter().zip(&lambdas) {
                let opts = base.design(Design::Ridge { lambda });
                let qr = loo_errors(&data, &opts).unwrap();
                let (net, _) = fit(&data, &opts).unwrap();
                let brute = brute_force_fixed_hidden(&data, &net, spread, lambda);
                let scale = max_abs(&brute);
                // 1e-9 of the largest residual: here the ridge systems have conditioning
                // <= 1e5 (lambda >= 1e-3, kernel norm <= N), so each of the three
                // computations carries ~1e-11 relative error; the identities are exact.
                for (k, ((a, b), c)) in e
                    .residuals
                    .iter()
                    .zip(&qr.residuals)
                    .zip(&brute)
                    .enumerate()
                {
                    assert!(
                        (a - b).abs() <= 1e-9 * scale && (a - c).abs() <= 1e-9 * scale,
                        "n {n} spread {spread} lambda {lambda}: residual {k}: eigen {a} qr {b} brute {c}"
                    );
                }
                assert!((e.mse - qr.mse).abs() <= 1e-9 * qr.mse);
            }
        }
    }
}

/// Points 1 apart and spread 0.01: every off-diagonal activation is exactly 0 (the exponent
/// is below -708), so K = I and the leave-one-out prediction is the bias fitted on the
/// other N - 1 samples, their mean: LOO_i = y_i - mean_{j != i} y_j, whatever lambda.
#[test]
fn identity_kernel_gives_the_analytic_leave_one_out() {
    let x = grid(6, 1.0);
    let n = 36;
    let t: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).sin() + 2.0).collect();
    let data = Dataset::new(&x, &t, n, 2, 1).unwrap();
    let sum: f64 = t.iter().sum();
    let exact: Vec<f64> = t.iter().map(|y| y - (sum - y) / (n - 1) as f64).collect();
    let scale = max_abs(&exact);
    let eig = ridge_loo_errors(&data, &ridge(0.01, 1.0), &CV_LAMBDAS).unwrap();
    for (e, &lambda) in eig.iter().zip(&CV_LAMBDAS) {
        // 1e-13 of the largest: an exact eigendecomposition of I, then sums of N = 36
        // terms of equal sign (no cancellation: 1 - H_ii is summed from lambda / (l^2 +
        // lambda), not formed as 1 - H_ii)
        for (k, (a, b)) in e.residuals.iter().zip(&exact).enumerate() {
            assert!(
                (a - b).abs() <= 1e-13 * scale,
                "lambda {lambda}: residual {k}: eigen {a} exact {b}"
            );
        }
        // The QR path forms 1 - H_ii = 1 - |row of thin Q|^2 with ~N eps absolute error,
        // while 1 - H_ii = lambda / (1 + lambda) (N - 1) / N here: its relative error
        // can reach N eps / (1 - H_ii), 3.6e-7 at lambda = 1e-8. This is why the paths
        // differ at lambda = 1e-8 on nearly diagonal kernels, the QR path being the
        // inexact one.
        let qr = loo_errors(&data, &ridge(0.01, lambda)).unwrap();
        let one_minus_h = lambda / (1.0 + lambda) * (n - 1) as f64 / n as f64;
        let bound = 4.0 * n as f64 * EPS / one_minus_h;
        for (a, b) in qr.residuals.iter().zip(&exact) {
            assert!((a - b).abs() <= bound * scale + 1e-13 * scale);
        }
    }
}

/// The whole 9 x 4 grid of calib's cross-validated RBF on a paper trial (wide spreads make
/// the kernel numerically singular, lambda = 1e-8 barely regularises it). Tolerance on the
/// LOO MSE, relative: `2 N eps / min_i(1 - H_ii)` for the QR path's leverages (its thin Q is
/// orthonormal to ~N eps, and each residual is divided by 1 - H_ii), plus 1e-10 for its
/// residuals `y - [K 1] theta`, formed from weights up to `|y| / (2 sqrt(lambda))` = 5e3 |y|
/// at lambda = 1e-8 (`5e3 N eps` = 1.1e-10). The eigen path has neither loss.
#[test]
fn paper_trial_grid_matches_the_qr_closed_form() {
    let (x, t, n) = paper_trial0();
    let data = Dataset::new(&x, &t, n, 2, 2).unwrap();
    let scale = input_scale(&x, 2);
    let mut worst: f64 = 0.0;
    for c in CV_SPREADS {
        let spread = c * scale;
        let eig = ridge_loo_errors(&data, &ridge(spread, 1.0), &CV_LAMBDAS).unwrap();
        for (e, &lambda) in eig.iter().zip(&CV_LAMBDAS) {
            let opts = ridge(spread, lambda);
            let qr = loo_errors(&data, &opts).unwrap();
            // 1 - H_ii = training residual / LOO residual
            let (net, _) = fit(&data, &opts).unwrap();
            let fitted = net.predict_vec(&x).unwrap();
            let min_one_minus_h = (0..n * 2)
                .map(|k| (t[k] - fitted[k]) / e.residuals[k])
                .fold(1.0f64, f64::min);
            let tol = 2.0 * n as f64 * EPS / min_one_minus_h + 1e-10;
            let rel = (e.mse - qr.mse).abs() / qr.mse;
            worst = worst.max(rel / tol);
            assert!(
                rel <= tol,
                "spread {c} x scale, lambda {lambda}: eigen {:e} qr {:e} (rel {rel:e} > {tol:e})",
                e.mse,
                qr.mse
            );
        }
    }
    eprintln!("largest difference / tolerance: {worst:.3}");
    // Where the two closed forms differ most (the smallest spread, lambda = 1e-8: a nearly
    // diagonal kernel, 1 - H_ii ~ 1e-8), N refits of the output layer, which divide by
    // nothing, side with the eigen path: to 1e-11 of the largest residual (near-identity
    // ridge systems, condition ~1, whose solutions carry ~1e-14; the margin covers the
    // activations of the refits, computed afresh).
    let (spread, lambda) = (CV_SPREADS[0] * scale, CV_LAMBDAS[0]);
    let eig = ridge_loo_errors(&data, &ridge(spread, 1.0), &[lambda]).unwrap();
    let (net, _) = fit(&data, &ridge(spread, lambda)).unwrap();
    let brute = brute_force_fixed_hidden(&data, &net, spread, lambda);
    let big = max_abs(&brute);
    for (k, (a, b)) in eig[0].residuals.iter().zip(&brute).enumerate() {
        assert!(
            (a - b).abs() <= 1e-11 * big,
            "residual {k}: eigen {a} brute {b}"
        );
    }
}

/// What calib did before: `select_spread` per lambda, strict comparison across lambdas.
fn per_lambda_search(data: &Dataset, spreads: &[f64], lambdas: &[f64]) -> (usize, usize) {
    let mut best: Option<(usize, usize, f64)> = None;
    for (li, &lambda) in lambdas.iter().enumerate() {
        let sel = select_spread(
            data,
            spreads,
            CrossValidation::LeaveOneOut,
            &Options::new().design(Design::Ridge { lambda }),
        )
        .unwrap();
        let score = sel.scores[sel.best_index].cv_mse;
        if best.is_none_or(|b| score < b.2) {
            best = Some((sel.best_index, li, score));
        }
    }
    let (s, l, _) = best.unwrap();
    (s, l)
}

#[test]
fn selection_equals_select_spread_per_lambda() {
    let (x, t, n) = paper_trial0();
    let paper = Dataset::new(&x, &t, n, 2, 2).unwrap();
    let scale = input_scale(&x, 2);
    let paper_spreads: Vec<f64> = CV_SPREADS.iter().map(|c| c * scale).collect();
    let (xs, ts) = smooth_data(40, 2, 2, 3.0, 4);
    let smooth = Dataset::new(&xs, &ts, 40, 2, 2).unwrap();
    let smooth_spreads = [0.05, 0.2, 0.5, 1.0, 2.0, 8.0];
    for (data, spreads) in [(&paper, &paper_spreads[..]), (&smooth, &smooth_spreads[..])] {
        let base = Options::new().design(Design::Ridge { lambda: 0.5 });
        let sel = select_spread_lambda(data, spreads, &CV_LAMBDAS, &base).unwrap();
        assert_eq!(
            (sel.best_spread_index, sel.best_lambda_index),
            per_lambda_search(data, spreads, &CV_LAMBDAS),
            "{:?}",
            sel.scores
        );
        assert_eq!(sel.best_spread, spreads[sel.best_spread_index]);
        assert_eq!(sel.best_lambda, CV_LAMBDAS[sel.best_lambda_index]);
        assert_eq!(sel.scores.len(), spreads.len() * CV_LAMBDAS.len());
        let ns = spreads.len();
        let best = sel.scores[sel.best_lambda_index * ns + sel.best_spread_index];
        assert_eq!(best.cv_mse, sel.best_cv_mse);
        // lambda-major layout, every score the closed form of ridge_loo_errors to the bit
        for (si, &spread) in spreads.iter().enumerate() {
            let path = ridge_loo_errors(data, &base.spread(spread), &CV_LAMBDAS).unwrap();
            for (li, p) in path.iter().enumerate() {
                let s = sel.scores[li * ns + si];
                assert_eq!((s.spread, s.lambda), (spread, CV_LAMBDAS[li]));
                assert_eq!(s.method, CvMethod::ClosedFormLoo);
                assert_eq!(s.cv_mse, p.mse);
            }
        }
        // the final fit's options
        let o = sel.options(&base);
        assert_eq!(o.spread, sel.best_spread);
        assert_eq!(
            o.design,
            Design::Ridge {
                lambda: sel.best_lambda
            }
        );
    }
}

/// Ties go to the first candidate in lambda-major order: duplicated candidates compute
/// the same numbers, so the winner is always the first copy.
#[test]
fn ties_go_to_the_first_lambda_then_the_first_spread() {
    let (x, t) = smooth_data(30, 2, 1, 3.0, 9);
    let data = Dataset::new(&x, &t, 30, 2, 1).unwrap();
    let base = Options::new().design(Design::Ridge { lambda: 1.0 });
    let sel = select_spread_lambda(&data, &[0.7, 0.7], &[1e-3, 1e-3], &base).unwrap();
    assert!(sel.scores.iter().all(|s| s.cv_mse == sel.scores[0].cv_mse));
    assert_eq!((sel.best_spread_index, sel.best_lambda_index), (0, 0));
    let single = select_spread_lambda(&data, &[0.3, 0.7, 2.0], &[1e-4, 1e-2], &base).unwrap();
    let doubled = select_spread_lambda(
        &data,
        &[0.3, 0.7, 2.0, 0.3, 0.7, 2.0],
        &[1e-4, 1e-2, 1e-4, 1e-2],
        &base,
    )
    .unwrap();
    assert_eq!(
        (single.best_spread_index, single.best_lambda_index),
        (doubled.best_spread_index, doubled.best_lambda_index)
    );
}

/// With K = I (isolated points) and lambda = 1e-14 every 1 - H_ii is ~1e-14, below the
/// 1e-10 at which `e_i / (1 - H_ii)` is not trusted: the candidate is scored by N refits,
/// exactly as `select_spread` scores it, while ridge_loo_errors reports the leverage.
#[test]
fn a_leverage_of_one_falls_back_to_refits() {
    let x = grid(4, 1.0);
    let t: Vec<f64> = (0..16).map(|i| (i as f64).cos()).collect();
    let data = Dataset::new(&x, &t, 16, 2, 1).unwrap();
    let base = ridge(0.01, 1.0);
    let err = ridge_loo_errors(&data, &base, &[1e-14]).unwrap_err();
    assert!(matches!(err, Error::LooUndefined { .. }), "{err}");
    let sel = select_spread_lambda(&data, &[0.01], &[1e-14, 1e-2], &base).unwrap();
    assert_eq!(sel.scores[0].method, CvMethod::RefitLoo);
    let refit = loo_errors_refit(&data, &ridge(0.01, 1e-14)).unwrap();
    assert_eq!(sel.scores[0].cv_mse, refit.mse);
    let old = select_spread(
        &data,
        &[0.01],
        CrossValidation::LeaveOneOut,
        &ridge(1.0, 1e-14),
    )
    .unwrap();
    assert_eq!(old.scores[0].method, CvMethod::RefitLoo);
    assert_eq!(old.scores[0].cv_mse, sel.scores[0].cv_mse);
    assert_eq!(sel.scores[1].method, CvMethod::ClosedFormLoo);
}

#[test]
fn bad_grids_and_designs_are_refused_with_the_reason() {
    let (x, t) = smooth_data(10, 2, 1, 3.0, 1);
    let data = Dataset::new(&x, &t, 10, 2, 1).unwrap();
    let base = ridge(1.0, 1e-3);
    let msg = |r: Result<rbf::GridSelection, Error>| r.unwrap_err().to_string();
    assert_eq!(
        msg(select_spread_lambda(&data, &[1.0], &[], &base)),
        "the spread / lambda search needs at least one candidate ridge parameter lambda"
    );
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = select_spread_lambda(&data, &[1.0], &[1e-3, bad], &base).unwrap_err();
        assert!(
            matches!(e, Error::CandidateLambda { index: 1, .. }),
            "{bad}: {e}"
        );
    }
    assert_eq!(
        msg(select_spread_lambda(&data, &[1.0], &[0.0], &base)),
        "candidate ridge parameter #0 must be finite and > 0, got 0 (lambda = 0 interpolates and has no closed-form leave-one-out: use select_spread with a refit)"
    );
    assert_eq!(
        msg(select_spread_lambda(&data, &[], &[1e-3], &base)),
        "spread selection needs at least one candidate spread"
    );
    assert!(matches!(
        select_spread_lambda(&data, &[1.0, -2.0], &[1e-3], &base).unwrap_err(),
        Error::CandidateSpread { index: 1, .. }
    ));
    assert_eq!(
        msg(select_spread_lambda(
            &data,
            &[1.0],
            &[1e-3],
            &Options::new()
        )),
        "the closed-form spread / lambda search is for the ridge design (Design::Ridge), got exact (newrbe)"
    );
    let ols = Options::new().design(Design::Ols {
        goal_mse: 0.0,
        max_neurons: 3,
    });
    assert!(matches!(
        ridge_loo_errors(&data, &ols, &[1e-3]).unwrap_err(),
        Error::NotRidge { .. }
    ));
    let one = Dataset::new(&[0.0, 0.0], &[1.0], 1, 2, 1).unwrap();
    assert_eq!(
        msg(select_spread_lambda(&one, &[1.0], &[1e-3], &base)),
        "cross-validation needs at least 2 samples, got 1"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Random small problems: the eigen path equals the QR closed form to 1e-8 of the
    /// largest residual (lambda >= 1e-3 and |K| <= 25 keep the ridge systems' conditioning
    /// below ~1e6, so each side carries < 1e-10 relative error).
    #[test]
    fn eigen_and_qr_closed_forms_agree(
        n in 5usize..25,
        q in 1usize..4,
        seed in 0u64..1000,
        spread in 0.2f64..2.0,
        log_lambda in -3.0f64..0.0,
        standardise in any::<bool>(),
    ) {
        let (x, t) = smooth_data(n, 2, q, 3.0, seed);
        let data = Dataset::new(&x, &t, n, 2, q).unwrap();
        let lambda = 10f64.powf(log_lambda);
        let opts = ridge(spread, lambda).standardise(standardise);
        let eig = ridge_loo_errors(&data, &opts, &[lambda]).unwrap();
        let qr = loo_errors(&data, &opts).unwrap();
        let scale = max_abs(&qr.residuals);
        for (a, b) in eig[0].residuals.iter().zip(&qr.residuals) {
            prop_assert!((a - b).abs() <= 1e-8 * scale, "eigen {} qr {}", a, b);
        }
    }
}

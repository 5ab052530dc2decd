//! RBF compensation (paper section 3) on crates/rbf.
//!
//! Two input variants, both in the paper's text:
//! - (a) `angles`: input the uncorrected `[INC, AZ]` (degrees) computed from the raw
//!   outputs by eqs (19), (20); target the errors `[INC0 - INC, wrap(AZ0 - AZ)]`. The
//!   azimuth target is the *wrapped* error, so the 0/360 seam creates no false errors; the
//!   compensated azimuth is wrapped back to [0, 360).
//! - (b) `sensors`: input the six raw outputs; target the true `[INC, sin AZ, cos AZ]`: the
//!   azimuth is learnt as a point on the circle and read back with `atan2`, which has no
//!   seam at all.
//!
//! The network is trained on the azimuth training set (it has both references) and is
//! evaluated like any other calibration.

use crate::calibration::{Calibration, Fit};
use crate::error::{Error, Result};
use crate::method::{FitData, Method};
pub use crate::rbf_calibration::{RbfCalibration, RbfDesign, RbfInput};
use crate::report::{FitReport, SolverReport};
use model::{Observation, wrap_180_deg};

use std::time::Instant;

/// The RBF compensation method.
#[derive(Debug, Clone, PartialEq)]
pub struct RbfMethod {
    /// Input variant.
    pub input: RbfInput,
    /// Design.
    pub design: RbfDesign,
    /// Spread (newrbe's default 1).
    pub spread: f64,
    /// Choose the spread by leave-one-out cross-validation over [`CV_SPREADS`] (times
    /// the inputs' typical scale).
    pub cv: bool,
    /// Ridge parameter (ridge design; also used by the cross-validated exact design, whose
    /// leave-one-out error needs a non-interpolating fit).
    pub lambda: f64,
    /// Neuron budget (ols).
    pub max_neurons: usize,
    /// Standardise inputs.
    pub standardise: bool,
}

/// Candidate spreads for cross-validation, relative to the RMS distance of the inputs from
/// their mean: from a hundredth to a hundred times it, two steps per decade.
pub const CV_SPREADS: [f64; 9] = [0.01, 0.0316, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0];

/// Candidate ridge parameters searched together with the spread: a wide Gaussian kernel is
/// numerically singular, so a fixed tiny lambda would rule out every smooth fit.
pub const CV_LAMBDAS: [f64; 4] = [1e-8, 1e-6, 1e-4, 1e-2];

impl Default for RbfMethod {
    fn default() -> Self {
        Self {
            input: RbfInput::Angles,
            design: RbfDesign::Exact,
            spread: 1.0,
            cv: false,
            lambda: 1e-8,
            max_neurons: 50,
            standardise: false,
        }
    }
}

impl RbfMethod {
    fn options(&self, spread: f64) -> rbf::Options {
        let design = match self.design {
            RbfDesign::Exact if self.cv => rbf::Design::Ridge {
                lambda: self.lambda,
            },
            RbfDesign::Exact => rbf::Design::Exact,
            RbfDesign::Ridge => rbf::Design::Ridge {
                lambda: self.lambda,
            },
            RbfDesign::Ols => rbf::Design::Ols {
                goal_mse: 0.0,
                max_neurons: self.max_neurons,
            },
        };
        rbf::Options::new()
            .spread(spread)
            .design(design)
            .standardise(self.standardise)
    }

    /// Inputs and targets of the training set, row-major.
    fn dataset(&self, obs: &[Observation]) -> (Vec<f64>, Vec<f64>, usize, usize) {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        match self.input {
            RbfInput::Angles => {
                for o in obs {
                    let inc = model::inclination(&o.g).to_degrees();
                    let az = model::azimuth(&o.g, &o.m).to_degrees();
                    x.extend([inc, az]);
                    y.extend([
                        o.inc.to_degrees() - inc,
                        wrap_180_deg(o.az.to_degrees() - az),
                    ]);
                }
                (x, y, 2, 2)
            }
            RbfInput::Sensors => {
                for o in obs {
                    x.extend([o.g.x, o.g.y, o.g.z, o.m.x, o.m.y, o.m.z]);
                    y.extend([o.inc.to_degrees(), o.az.sin(), o.az.cos()]);
                }
                (x, y, 6, 3)
            }
        }
    }
}

impl Method for RbfMethod {
    fn label(&self) -> String {
        format!(
            "rbf {:?} {:?}{}",
            self.input,
            self.design,
            if self.cv { " cv" } else { "" }
        )
        .to_lowercase()
    }

    fn fit(&self, data: &FitData<'_>) -> Result<Fit> {
        let t0 = Instant::now();
        let obs = data.azimuth;
        if obs.is_empty() {
            return Err(Error::MissingData {
                objective: "rbf".into(),
                what: "azimuth training positions (the RBF learns INC and AZ)".into(),
            });
        }
        crate::method::check_data(
            &FitData {
                tilt: &[],
                azimuth: obs,
            },
            crate::Objective::Azimuth,
            1,
            "rbf",
        )?;
        let (x, y, d, q) = self.dataset(obs);
        let set = rbf::Dataset::new(&x, &y, obs.len(), d, q)?;
        let mut warnings = Vec::new();
        let mut spread = self.spread;
        let mut start = format!("spread {spread} (newrbe's default is 1)");
        let mut chosen_lambda = self.lambda;
        if self.cv {
            let scale = input_scale(&x, d);
            let candidates: Vec<f64> = CV_SPREADS.iter().map(|c| c * scale).collect();
            // OLS: the spread alone (its output layer has no ridge parameter); otherwise the
            // spread and lambda together, one kernel eigendecomposition per spread.
            let (s_best, l_best, idx, score, n_lambdas) = if self.design == RbfDesign::Ols {
                let sel = rbf::select_spread(
                    &set,
                    &candidates,
                    rbf::CrossValidation::LeaveOneOut,
                    &self.options(1.0),
                )?;
                let score = sel.scores[sel.best_index].cv_mse;
                (sel.best_spread, 0.0, sel.best_index, score, 1)
            } else {
                let sel =
                    rbf::select_spread_lambda(&set, &candidates, &CV_LAMBDAS, &self.options(1.0))?;
                (
                    sel.best_spread,
                    sel.best_lambda,
                    sel.best_spread_index,
                    sel.best_cv_mse,
                    CV_LAMBDAS.len(),
                )
            };
            spread = s_best;
            chosen_lambda = l_best;
            start = format!(
                "spread {spread:.4} and lambda {l_best:e} chosen by leave-one-out over {} spreads ({}..{} x the input scale {scale:.3}) x {} lambdas (LOO MSE {score:.3e})",
                candidates.len(),
                CV_SPREADS[0],
                CV_SPREADS[CV_SPREADS.len() - 1],
                n_lambdas
            );
            if idx == 0 || idx + 1 == candidates.len() {
                warnings.push(format!(
                    "the cross-validated spread {spread:.4} is at the end of the candidate grid"
                ));
            }
        }
        let final_method = RbfMethod {
            lambda: chosen_lambda,
            ..self.clone()
        };
        let (network, rep) = rbf::fit(&set, &final_method.options(spread))?;
        if rep.ill_conditioned {
            warnings.push(format!(
                "kernel matrix is ill-conditioned (condition {:.3e}): the output weights are dominated by rounding",
                rep.condition.unwrap_or(f64::INFINITY)
            ));
        }
        let calibration = Calibration::Rbf(RbfCalibration {
            input: self.input,
            network,
        });
        let ev = calibration.evaluate(data.tilt, data.azimuth)?;
        let stage = SolverReport {
            stage: "output layer".into(),
            solver: "rbf".into(),
            iterations: rep.neurons,
            nfev: 0,
            njev: 0,
            initial_cost: 0.0,
            final_cost: rep.train_mse,
            optimality: rep.train_max_abs,
            status: format!(
                "{} ({} neurons, rank {}, kernel condition {})",
                rep.status,
                rep.neurons,
                rep.rank,
                rep.condition
                    .map_or("not computed".to_string(), |c| format!("{c:.3e}"))
            ),
            termination: crate::report::Termination::Solved,
            // an exactly singular kernel (duplicated training rows): the output layer is
            // one of infinitely many, so the fit is not trusted
            success: rep.condition.is_none_or(|c| c.is_finite()),
            time_s: t0.elapsed().as_secs_f64(),
        };
        Ok(Fit {
            calibration,
            report: FitReport {
                method: "rbf".into(),
                objective: match self.input {
                    RbfInput::Angles => "angles".into(),
                    RbfInput::Sensors => "sensors".into(),
                },
                parameterisation: format!("{:?}", self.design).to_lowercase(),
                start,
                stages: vec![stage],
                parameters: Vec::new(),
                identifiability: None,
                train_inclination: ev.inclination,
                train_azimuth: ev.azimuth,
                equioscillation: None,
                covariance: None,
                warnings,
            },
        })
    }
}

/// RMS distance of the inputs from their mean: the natural unit of a spread.
fn input_scale(x: &[f64], d: usize) -> f64 {
    let n = x.len() / d;
    let mut s = 0.0;
    for k in 0..d {
        let mean = (0..n).map(|i| x[i * d + k]).sum::<f64>() / n as f64;
        s += (0..n).map(|i| (x[i * d + k] - mean).powi(2)).sum::<f64>() / n as f64;
    }
    s.sqrt().max(f64::MIN_POSITIVE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use simulator::{Scenario, derive_seed};

    /// The search as it was before the eigendecomposition path: `select_spread` (ridge
    /// LOO from a QR fit per candidate) once per lambda, a strict comparison across lambdas.
    /// Returns (spread index, lambda index, every score lambda-major).
    fn per_candidate_search(set: &rbf::Dataset, candidates: &[f64]) -> (usize, usize, Vec<f64>) {
        let mut best: Option<(usize, usize, f64)> = None;
        let mut all = Vec::new();
        for (li, &lambda) in CV_LAMBDAS.iter().enumerate() {
            let me = RbfMethod {
                lambda,
                cv: true,
                ..RbfMethod::default()
            };
            let sel = rbf::select_spread(
                set,
                candidates,
                rbf::CrossValidation::LeaveOneOut,
                &me.options(1.0),
            )
            .unwrap();
            all.extend(sel.scores.iter().map(|s| s.cv_mse));
            let score = sel.scores[sel.best_index].cv_mse;
            if best.is_none_or(|b| score < b.2) {
                best = Some((sel.best_index, li, score));
            }
        }
        let (s, l, _) = best.unwrap();
        (s, l, all)
    }

    /// Leave-one-out MSE of the ridge design with the hidden layer fixed, by `N` refits of
    /// the output layer (no division by `1 - H_ii`, so accurate where the closed forms are
    /// not): the arbiter of a tie.
    fn brute_force_loo_mse(set: &rbf::Dataset, spread: f64, lambda: f64) -> f64 {
        let (n, d, q) = (set.n_samples, set.n_inputs, set.n_outputs);
        let mut sse = 0.0;
        let mut pred = vec![0.0; q];
        for i in 0..n {
            let keep: Vec<usize> = (0..n).filter(|&j| j != i).collect();
            let x: Vec<f64> = keep.iter().flat_map(|&j| set.input(j).to_vec()).collect();
            let y: Vec<f64> = keep.iter().flat_map(|&j| set.target(j).to_vec()).collect();
            let sub = rbf::Dataset::new(&x, &y, n - 1, d, q).unwrap();
            let net = rbf::fit_output_layer(&sub, set.inputs, spread, lambda, None).unwrap();
            net.predict(set.input(i), &mut pred).unwrap();
            sse += set
                .target(i)
                .iter()
                .zip(&pred)
                .map(|(t, p)| (t - p) * (t - p))
                .sum::<f64>();
        }
        sse / (n * q) as f64
    }

    /// On the paper reproduction's trials (experiments/paper.toml: seed 7, trial seed
    /// `derive_seed(7, [t])`), the cross-validated RBF picks the same (spread, lambda) as the
    /// per-candidate search, or one whose score by that search is equal within 1e-7
    /// relative: a tie within that search's rounding. (Where they differ it is at the
    /// smallest spread, a nearly diagonal kernel, lambda 1e-8 against 1e-6: there
    /// 1 - H_ii is ~1e-8 and the QR path's leverages, exact to ~N eps = 2e-14, leave its
    /// scores uncertain by up to ~4e-6 relative.) A tie is then settled by brute force:
    /// the eigen path's pick must be the better one by `N` refits, or equal to 1e-12.
    fn same_selection_on_paper_trials(trials: std::ops::Range<u64>) {
        let method = RbfMethod {
            cv: true,
            ..RbfMethod::default()
        };
        let mut ties = 0;
        for t in trials.clone() {
            let trial = Scenario::paper().trial(derive_seed(7, &[t])).unwrap();
            let obs = trial.train_azimuth.observations();
            let (x, y, d, q) = method.dataset(&obs);
            let set = rbf::Dataset::new(&x, &y, obs.len(), d, q).unwrap();
            let candidates: Vec<f64> = CV_SPREADS.iter().map(|c| c * input_scale(&x, d)).collect();
            let (s_old, l_old, old_scores) = per_candidate_search(&set, &candidates);
            let sel =
                rbf::select_spread_lambda(&set, &candidates, &CV_LAMBDAS, &method.options(1.0))
                    .unwrap();
            let ns = candidates.len();
            let (s_new, l_new) = (sel.best_spread_index, sel.best_lambda_index);
            if (s_new, l_new) != (s_old, l_old) {
                let (a, b) = (
                    old_scores[l_old * ns + s_old],
                    old_scores[l_new * ns + s_new],
                );
                assert!(
                    (a - b).abs() <= 1e-7 * a,
                    "trial {t}: eigen path picks spread #{s_new} lambda #{l_new} (QR score {b:e}), the QR path spread #{s_old} lambda #{l_old} ({a:e})"
                );
                let eig = |s: usize, l: usize| sel.scores[l * ns + s].cv_mse;
                eprintln!(
                    "trial {t}: tie: eigen path spread #{s_new} lambda #{l_new} (eigen {:.15e}, QR {b:.15e}), QR path spread #{s_old} lambda #{l_old} (eigen {:.15e}, QR {a:.15e})",
                    eig(s_new, l_new),
                    eig(s_old, l_old)
                );
                let (bf_new, bf_old) = (
                    brute_force_loo_mse(&set, candidates[s_new], CV_LAMBDAS[l_new]),
                    brute_force_loo_mse(&set, candidates[s_old], CV_LAMBDAS[l_old]),
                );
                eprintln!("  brute force: eigen pick {bf_new:.15e}, QR pick {bf_old:.15e}");
                // 1e-12: the refits solve near-identity ridge systems (condition ~1), a
                // hundred sums of 100 terms each
                assert!(
                    bf_new <= bf_old * (1.0 + 1e-12),
                    "trial {t}: by brute force the QR path's pick is better"
                );
                ties += 1;
            }
            // the fit reports the chosen pair
            let fit = method
                .fit(&FitData {
                    tilt: &[],
                    azimuth: &obs,
                })
                .unwrap();
            assert!(
                fit.report.start.starts_with(&format!(
                    "spread {:.4} and lambda {:e}",
                    sel.best_spread, sel.best_lambda
                )),
                "{}",
                fit.report.start
            );
        }
        eprintln!(
            "{} trials, {ties} ties resolved differently",
            trials.end - trials.start
        );
    }

    #[test]
    fn cv_selection_matches_the_per_candidate_search_on_paper_trials() {
        // three trials in the default (debug) run: the per-candidate search takes seconds
        // per trial there
        same_selection_on_paper_trials(0..3);
    }

    /// All 200 trials of `incal reproduce`; run with
    /// `cargo test --release -p calib --lib -- --ignored rbf_comp`.
    #[test]
    #[ignore = "200 trials of the slow per-candidate search: minutes in a debug build"]
    fn cv_selection_matches_the_per_candidate_search_on_200_paper_trials() {
        same_selection_on_paper_trials(0..200);
    }
}

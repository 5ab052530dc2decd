//! The typed records the runner produces: one [`TrialRecord`] per trial and method,
//! deterministic (no wall times), serialised with serde (the CSV columns are the fields).

use calib::{ErrorStats, Termination};
use serde::{Deserialize, Serialize};

/// What happened to one method in one trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Fitted, every solver stage converged, evaluated.
    Ok,
    /// Fitted and evaluated, but a solver stage stopped without converging.
    NotConverged,
    /// The fit or the evaluation returned an error (in `message`).
    #[default]
    Failed,
}

impl Outcome {
    /// Its name in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::NotConverged => "not_converged",
            Self::Failed => "failed",
        }
    }
}

/// One of the six error sets of a trial.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TestSet {
    /// |inclination error| on the noisy test set.
    IncNoisy,
    /// |inclination error| on the clean test set.
    IncClean,
    /// |azimuth error| (wrapped) on the noisy test set.
    AzNoisy,
    /// |azimuth error| (wrapped) on the clean test set.
    AzClean,
    /// |A - A0| without wrapping, noisy test set.
    AzUnwrappedNoisy,
    /// |A - A0| without wrapping, clean test set.
    AzUnwrappedClean,
}

impl TestSet {
    /// All six, in column order.
    pub const ALL: [TestSet; 6] = [
        TestSet::IncNoisy,
        TestSet::IncClean,
        TestSet::AzNoisy,
        TestSet::AzClean,
        TestSet::AzUnwrappedNoisy,
        TestSet::AzUnwrappedClean,
    ];

    /// Its column prefix.
    pub fn name(self) -> &'static str {
        match self {
            TestSet::IncNoisy => "inc_noisy",
            TestSet::IncClean => "inc_clean",
            TestSet::AzNoisy => "az_noisy",
            TestSet::AzClean => "az_clean",
            TestSet::AzUnwrappedNoisy => "az_unwrapped_noisy",
            TestSet::AzUnwrappedClean => "az_unwrapped_clean",
        }
    }

    /// Whether it is an azimuth set.
    pub fn is_azimuth(self) -> bool {
        !matches!(self, TestSet::IncNoisy | TestSet::IncClean)
    }

    /// Whether it is a clean (noise-free) test set.
    pub fn is_clean(self) -> bool {
        matches!(
            self,
            TestSet::IncClean | TestSet::AzClean | TestSet::AzUnwrappedClean
        )
    }
}

/// The six statistics of an error set, in column order.
pub const STATS: [&str; 6] = ["mean", "std", "min", "max", "rms", "p95"];

/// One trial of one method.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrialRecord {
    /// Cell index.
    pub cell: usize,
    /// Trial index (the same trial index is the same stand in every cell).
    pub trial: usize,
    /// The trial's seed, `derive_seed(experiment seed, [trial])`.
    pub seed: u64,
    /// Method label.
    pub method: String,
    /// What happened.
    pub outcome: Outcome,
    /// Why the solver stopped (of the first stage that did not converge, else the last).
    pub termination: Option<Termination>,
    /// The solver's status in words, or the error.
    pub message: String,
    /// Iterations over the stages.
    pub iterations: Option<usize>,
    /// Function evaluations over the stages.
    pub nfev: Option<usize>,
    /// Jacobian evaluations over the stages.
    pub njev: Option<usize>,
    /// Mean |inclination error| on the training tilt set, degrees.
    pub train_inc_mean: Option<f64>,
    /// Max |inclination error| on the training tilt set, degrees.
    pub train_inc_max: Option<f64>,
    /// Mean |azimuth error| on the training azimuth set, degrees.
    pub train_az_mean: Option<f64>,
    /// Max |azimuth error| on the training azimuth set, degrees.
    pub train_az_max: Option<f64>,
    /// mean of |inclination error| on the noisy test set, degrees.
    pub inc_noisy_mean: Option<f64>,
    /// std of |inclination error| on the noisy test set, degrees.
    pub inc_noisy_std: Option<f64>,
    /// min of |inclination error| on the noisy test set, degrees.
    pub inc_noisy_min: Option<f64>,
    /// max of |inclination error| on the noisy test set, degrees.
    pub inc_noisy_max: Option<f64>,
    /// rms of |inclination error| on the noisy test set, degrees.
    pub inc_noisy_rms: Option<f64>,
    /// p95 of |inclination error| on the noisy test set, degrees.
    pub inc_noisy_p95: Option<f64>,
    /// mean of |inclination error| on the clean test set, degrees.
    pub inc_clean_mean: Option<f64>,
    /// std of |inclination error| on the clean test set, degrees.
    pub inc_clean_std: Option<f64>,
    /// min of |inclination error| on the clean test set, degrees.
    pub inc_clean_min: Option<f64>,
    /// max of |inclination error| on the clean test set, degrees.
    pub inc_clean_max: Option<f64>,
    /// rms of |inclination error| on the clean test set, degrees.
    pub inc_clean_rms: Option<f64>,
    /// p95 of |inclination error| on the clean test set, degrees.
    pub inc_clean_p95: Option<f64>,
    /// mean of |azimuth error| (wrapped) on the noisy test set, degrees.
    pub az_noisy_mean: Option<f64>,
    /// std of |azimuth error| (wrapped) on the noisy test set, degrees.
    pub az_noisy_std: Option<f64>,
    /// min of |azimuth error| (wrapped) on the noisy test set, degrees.
    pub az_noisy_min: Option<f64>,
    /// max of |azimuth error| (wrapped) on the noisy test set, degrees.
    pub az_noisy_max: Option<f64>,
    /// rms of |azimuth error| (wrapped) on the noisy test set, degrees.
    pub az_noisy_rms: Option<f64>,
    /// p95 of |azimuth error| (wrapped) on the noisy test set, degrees.
    pub az_noisy_p95: Option<f64>,
    /// mean of |azimuth error| (wrapped) on the clean test set, degrees.
    pub az_clean_mean: Option<f64>,
    /// std of |azimuth error| (wrapped) on the clean test set, degrees.
    pub az_clean_std: Option<f64>,
    /// min of |azimuth error| (wrapped) on the clean test set, degrees.
    pub az_clean_min: Option<f64>,
    /// max of |azimuth error| (wrapped) on the clean test set, degrees.
    pub az_clean_max: Option<f64>,
    /// rms of |azimuth error| (wrapped) on the clean test set, degrees.
    pub az_clean_rms: Option<f64>,
    /// p95 of |azimuth error| (wrapped) on the clean test set, degrees.
    pub az_clean_p95: Option<f64>,
    /// mean of |A - A0| without wrapping, noisy test set, degrees.
    pub az_unwrapped_noisy_mean: Option<f64>,
    /// std of |A - A0| without wrapping, noisy test set, degrees.
    pub az_unwrapped_noisy_std: Option<f64>,
    /// min of |A - A0| without wrapping, noisy test set, degrees.
    pub az_unwrapped_noisy_min: Option<f64>,
    /// max of |A - A0| without wrapping, noisy test set, degrees.
    pub az_unwrapped_noisy_max: Option<f64>,
    /// rms of |A - A0| without wrapping, noisy test set, degrees.
    pub az_unwrapped_noisy_rms: Option<f64>,
    /// p95 of |A - A0| without wrapping, noisy test set, degrees.
    pub az_unwrapped_noisy_p95: Option<f64>,
    /// mean of |A - A0| without wrapping, clean test set, degrees.
    pub az_unwrapped_clean_mean: Option<f64>,
    /// std of |A - A0| without wrapping, clean test set, degrees.
    pub az_unwrapped_clean_std: Option<f64>,
    /// min of |A - A0| without wrapping, clean test set, degrees.
    pub az_unwrapped_clean_min: Option<f64>,
    /// max of |A - A0| without wrapping, clean test set, degrees.
    pub az_unwrapped_clean_max: Option<f64>,
    /// rms of |A - A0| without wrapping, clean test set, degrees.
    pub az_unwrapped_clean_rms: Option<f64>,
    /// p95 of |A - A0| without wrapping, clean test set, degrees.
    pub az_unwrapped_clean_p95: Option<f64>,
    /// Position error at TD of the plan's well, high side, metres (crate::well).
    pub td_hs_m: Option<f64>,
    /// Position error at TD, lateral, metres.
    pub td_lat_m: Option<f64>,
    /// Position error at TD, along hole, metres.
    pub td_ah_m: Option<f64>,
    /// Position error at TD, 3-D distance, metres.
    pub td_3d_m: Option<f64>,
}

impl TrialRecord {
    /// The statistics of one error set (`None` where the set has none).
    pub fn stats(&self, set: TestSet) -> Option<[f64; 6]> {
        let v = match set {
            TestSet::IncNoisy => [
                self.inc_noisy_mean,
                self.inc_noisy_std,
                self.inc_noisy_min,
                self.inc_noisy_max,
                self.inc_noisy_rms,
                self.inc_noisy_p95,
            ],
            TestSet::IncClean => [
                self.inc_clean_mean,
                self.inc_clean_std,
                self.inc_clean_min,
                self.inc_clean_max,
                self.inc_clean_rms,
                self.inc_clean_p95,
            ],
            TestSet::AzNoisy => [
                self.az_noisy_mean,
                self.az_noisy_std,
                self.az_noisy_min,
                self.az_noisy_max,
                self.az_noisy_rms,
                self.az_noisy_p95,
            ],
            TestSet::AzClean => [
                self.az_clean_mean,
                self.az_clean_std,
                self.az_clean_min,
                self.az_clean_max,
                self.az_clean_rms,
                self.az_clean_p95,
            ],
            TestSet::AzUnwrappedNoisy => [
                self.az_unwrapped_noisy_mean,
                self.az_unwrapped_noisy_std,
                self.az_unwrapped_noisy_min,
                self.az_unwrapped_noisy_max,
                self.az_unwrapped_noisy_rms,
                self.az_unwrapped_noisy_p95,
            ],
            TestSet::AzUnwrappedClean => [
                self.az_unwrapped_clean_mean,
                self.az_unwrapped_clean_std,
                self.az_unwrapped_clean_min,
                self.az_unwrapped_clean_max,
                self.az_unwrapped_clean_rms,
                self.az_unwrapped_clean_p95,
            ],
        };
        v[0].map(|_| v.map(|x| x.unwrap_or(f64::NAN)))
    }

    /// Set the statistics of one error set.
    pub fn set_stats(&mut self, set: TestSet, s: Option<&ErrorStats>) {
        let slots = match set {
            TestSet::IncNoisy => [
                &mut self.inc_noisy_mean,
                &mut self.inc_noisy_std,
                &mut self.inc_noisy_min,
                &mut self.inc_noisy_max,
                &mut self.inc_noisy_rms,
                &mut self.inc_noisy_p95,
            ],
            TestSet::IncClean => [
                &mut self.inc_clean_mean,
                &mut self.inc_clean_std,
                &mut self.inc_clean_min,
                &mut self.inc_clean_max,
                &mut self.inc_clean_rms,
                &mut self.inc_clean_p95,
            ],
            TestSet::AzNoisy => [
                &mut self.az_noisy_mean,
                &mut self.az_noisy_std,
                &mut self.az_noisy_min,
                &mut self.az_noisy_max,
                &mut self.az_noisy_rms,
                &mut self.az_noisy_p95,
            ],
            TestSet::AzClean => [
                &mut self.az_clean_mean,
                &mut self.az_clean_std,
                &mut self.az_clean_min,
                &mut self.az_clean_max,
                &mut self.az_clean_rms,
                &mut self.az_clean_p95,
            ],
            TestSet::AzUnwrappedNoisy => [
                &mut self.az_unwrapped_noisy_mean,
                &mut self.az_unwrapped_noisy_std,
                &mut self.az_unwrapped_noisy_min,
                &mut self.az_unwrapped_noisy_max,
                &mut self.az_unwrapped_noisy_rms,
                &mut self.az_unwrapped_noisy_p95,
            ],
            TestSet::AzUnwrappedClean => [
                &mut self.az_unwrapped_clean_mean,
                &mut self.az_unwrapped_clean_std,
                &mut self.az_unwrapped_clean_min,
                &mut self.az_unwrapped_clean_max,
                &mut self.az_unwrapped_clean_rms,
                &mut self.az_unwrapped_clean_p95,
            ],
        };
        let vals = s.map(|s| [s.mean, s.std, s.min, s.max, s.rms, s.p95]);
        for (k, slot) in slots.into_iter().enumerate() {
            *slot = vals.map(|v| v[k]);
        }
    }

    /// Whether this record counts in the averages (fitted and converged).
    pub fn is_ok(&self) -> bool {
        self.outcome == Outcome::Ok
    }
}

/// One row of `summary.csv`: a method in a cell, over the trials (the CSV columns are the
/// fields, after the cell's axis values).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SummaryRecord {
    /// Cell index.
    pub cell: usize,
    /// Method label.
    pub method: String,
    /// Trials.
    pub trials: usize,
    /// Converged and evaluated.
    pub ok: usize,
    /// Fitted but not converged.
    pub not_converged: usize,
    /// Failed.
    pub failed: usize,
    /// Count of each termination reason, `reason: count; ...`.
    pub terminations: String,
    /// mean of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_mean: Option<f64>,
    /// mean lo of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_mean_lo: Option<f64>,
    /// mean hi of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_mean_hi: Option<f64>,
    /// median of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_median: Option<f64>,
    /// median lo of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_median_lo: Option<f64>,
    /// median hi of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_median_hi: Option<f64>,
    /// p95 of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_p95: Option<f64>,
    /// p95 lo of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_p95_lo: Option<f64>,
    /// p95 hi of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_p95_hi: Option<f64>,
    /// q025 of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_q025: Option<f64>,
    /// q975 of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_q975: Option<f64>,
    /// max mean of the per-trial mean |error| (inc, noisy test set), degrees.
    pub inc_noisy_max_mean: Option<f64>,
    /// mean of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_mean: Option<f64>,
    /// mean lo of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_mean_lo: Option<f64>,
    /// mean hi of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_mean_hi: Option<f64>,
    /// median of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_median: Option<f64>,
    /// median lo of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_median_lo: Option<f64>,
    /// median hi of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_median_hi: Option<f64>,
    /// p95 of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_p95: Option<f64>,
    /// p95 lo of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_p95_lo: Option<f64>,
    /// p95 hi of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_p95_hi: Option<f64>,
    /// q025 of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_q025: Option<f64>,
    /// q975 of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_q975: Option<f64>,
    /// max mean of the per-trial mean |error| (inc, clean test set), degrees.
    pub inc_clean_max_mean: Option<f64>,
    /// mean of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_mean: Option<f64>,
    /// mean lo of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_mean_lo: Option<f64>,
    /// mean hi of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_mean_hi: Option<f64>,
    /// median of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_median: Option<f64>,
    /// median lo of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_median_lo: Option<f64>,
    /// median hi of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_median_hi: Option<f64>,
    /// p95 of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_p95: Option<f64>,
    /// p95 lo of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_p95_lo: Option<f64>,
    /// p95 hi of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_p95_hi: Option<f64>,
    /// q025 of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_q025: Option<f64>,
    /// q975 of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_q975: Option<f64>,
    /// max mean of the per-trial mean |error| (az, noisy test set), degrees.
    pub az_noisy_max_mean: Option<f64>,
    /// mean of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_mean: Option<f64>,
    /// mean lo of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_mean_lo: Option<f64>,
    /// mean hi of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_mean_hi: Option<f64>,
    /// median of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_median: Option<f64>,
    /// median lo of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_median_lo: Option<f64>,
    /// median hi of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_median_hi: Option<f64>,
    /// p95 of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_p95: Option<f64>,
    /// p95 lo of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_p95_lo: Option<f64>,
    /// p95 hi of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_p95_hi: Option<f64>,
    /// q025 of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_q025: Option<f64>,
    /// q975 of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_q975: Option<f64>,
    /// max mean of the per-trial mean |error| (az, clean test set), degrees.
    pub az_clean_max_mean: Option<f64>,
    /// RMS position error at TD of the plan's well over the converged trials, high side, m.
    pub td_hs_rms_m: Option<f64>,
    /// The same, lateral, m.
    pub td_lat_rms_m: Option<f64>,
    /// The same, along hole, m.
    pub td_ah_rms_m: Option<f64>,
    /// Mean 3-D position error at TD, m.
    pub td_3d_mean_m: Option<f64>,
}

impl SummaryRecord {
    /// Set the twelve summary values of test set `k` (0 inc noisy, 1 inc clean, 2 az noisy,
    /// 3 az clean), in the order of the columns; `None` empties them.
    pub fn set_summary(&mut self, k: usize, v: Option<[f64; 12]>) {
        let slots: [&mut Option<f64>; 12] = match k {
            0 => [
                &mut self.inc_noisy_mean,
                &mut self.inc_noisy_mean_lo,
                &mut self.inc_noisy_mean_hi,
                &mut self.inc_noisy_median,
                &mut self.inc_noisy_median_lo,
                &mut self.inc_noisy_median_hi,
                &mut self.inc_noisy_p95,
                &mut self.inc_noisy_p95_lo,
                &mut self.inc_noisy_p95_hi,
                &mut self.inc_noisy_q025,
                &mut self.inc_noisy_q975,
                &mut self.inc_noisy_max_mean,
            ],
            1 => [
                &mut self.inc_clean_mean,
                &mut self.inc_clean_mean_lo,
                &mut self.inc_clean_mean_hi,
                &mut self.inc_clean_median,
                &mut self.inc_clean_median_lo,
                &mut self.inc_clean_median_hi,
                &mut self.inc_clean_p95,
                &mut self.inc_clean_p95_lo,
                &mut self.inc_clean_p95_hi,
                &mut self.inc_clean_q025,
                &mut self.inc_clean_q975,
                &mut self.inc_clean_max_mean,
            ],
            2 => [
                &mut self.az_noisy_mean,
                &mut self.az_noisy_mean_lo,
                &mut self.az_noisy_mean_hi,
                &mut self.az_noisy_median,
                &mut self.az_noisy_median_lo,
                &mut self.az_noisy_median_hi,
                &mut self.az_noisy_p95,
                &mut self.az_noisy_p95_lo,
                &mut self.az_noisy_p95_hi,
                &mut self.az_noisy_q025,
                &mut self.az_noisy_q975,
                &mut self.az_noisy_max_mean,
            ],
            3 => [
                &mut self.az_clean_mean,
                &mut self.az_clean_mean_lo,
                &mut self.az_clean_mean_hi,
                &mut self.az_clean_median,
                &mut self.az_clean_median_lo,
                &mut self.az_clean_median_hi,
                &mut self.az_clean_p95,
                &mut self.az_clean_p95_lo,
                &mut self.az_clean_p95_hi,
                &mut self.az_clean_q025,
                &mut self.az_clean_q975,
                &mut self.az_clean_max_mean,
            ],
            _ => return,
        };
        for (i, slot) in slots.into_iter().enumerate() {
            *slot = v.map(|a| a[i]);
        }
    }
}

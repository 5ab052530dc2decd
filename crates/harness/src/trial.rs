//! One Monte-Carlo trial: simulate the stand, fit every method, evaluate it on the noisy
//! and the clean test sets, and turn the outcome into a record.

use crate::plan::{Cell, MethodPlan};
use crate::record::{Outcome, TestSet, TrialRecord};
use calib::{Evaluation, Fit, FitData, Method, MethodSpec};
use model::Observation;
use simulator::{Simulator, Trial};
use std::time::Instant;

/// The methods of one cell, built for its stand, with the start each one reuses.
pub struct CellMethods {
    /// Built methods, in plan order.
    pub methods: Vec<Box<dyn Method + Send + Sync>>,
    /// For each method, the index of an earlier method whose fit it starts from (Method II
    /// from an equal Method I), so that fit is not solved twice.
    pub start_from: Vec<Option<usize>>,
}

impl CellMethods {
    /// Build every method for `cell`; `identify` sets whether the fits compute the
    /// identifiability report (an SVD per fit: on for single trials shown in detail, off
    /// in Monte-Carlo loops).
    pub fn build(methods: &[MethodPlan], cell: &Cell, identify: bool) -> calib::Result<Self> {
        let site = cell.site(identify);
        let built = methods
            .iter()
            .map(|m| m.spec.build(&site))
            .collect::<calib::Result<Vec<_>>>()?;
        let start_from = methods
            .iter()
            .enumerate()
            .map(|(j, m)| {
                let MethodSpec::Sqp(s) = &m.spec else {
                    return None;
                };
                let want = MethodSpec::Trr(s.start_spec()?);
                methods[..j].iter().position(|o| o.spec == want)
            })
            .collect();
        Ok(Self {
            methods: built,
            start_from,
        })
    }
}

/// A method's fit and its test errors.
#[derive(Debug, Clone)]
pub struct Fitted {
    /// The fit (calibration + report).
    pub fit: Fit,
    /// Errors on the noisy test sets.
    pub noisy: Evaluation,
    /// Errors on the clean test sets (the same positions without noise).
    pub clean: Evaluation,
}

/// Time spent in each phase of a trial, seconds of the worker thread.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Simulating the stand.
    pub simulate: f64,
    /// Fitting, per method summed.
    pub fit: f64,
    /// Evaluating on the test sets.
    pub evaluate: f64,
}

impl std::ops::AddAssign for PhaseTimes {
    fn add_assign(&mut self, o: Self) {
        self.simulate += o.simulate;
        self.fit += o.fit;
        self.evaluate += o.evaluate;
    }
}

/// Reused buffers of one worker: the trial and its observations.
#[derive(Default)]
pub struct Buffers {
    trial: Option<Trial>,
    train_tilt: Vec<Observation>,
    train_az: Vec<Observation>,
    test_tilt: Vec<Observation>,
    test_az: Vec<Observation>,
    clean_tilt: Vec<Observation>,
    clean_az: Vec<Observation>,
}

impl Buffers {
    /// Simulate the trial of `seed` into the buffers.
    pub fn simulate(&mut self, sim: &Simulator, seed: u64) {
        let t = match &mut self.trial {
            Some(t) => {
                sim.trial_into(seed, t);
                t
            }
            None => self.trial.insert(sim.trial(seed)),
        };
        t.train_tilt.observations_into(&mut self.train_tilt);
        t.train_azimuth.observations_into(&mut self.train_az);
        t.test_tilt.observations_into(&mut self.test_tilt);
        t.test_azimuth.observations_into(&mut self.test_az);
        t.test_tilt_clean.observations_into(&mut self.clean_tilt);
        t.test_azimuth_clean.observations_into(&mut self.clean_az);
    }

    /// The simulated trial (after [`Buffers::simulate`]).
    pub fn trial(&self) -> Option<&Trial> {
        self.trial.as_ref()
    }

    /// Fit and evaluate every method on the simulated sets, in plan order.
    pub fn fit_all(
        &self,
        methods: &CellMethods,
        times: &mut PhaseTimes,
        per_method: &mut [f64],
    ) -> Vec<Result<Fitted, String>> {
        let data = FitData {
            tilt: &self.train_tilt,
            azimuth: &self.train_az,
        };
        let mut out: Vec<Result<Fitted, String>> = Vec::with_capacity(methods.methods.len());
        for (j, m) in methods.methods.iter().enumerate() {
            let t0 = Instant::now();
            let start = methods.start_from[j]
                .and_then(|i| out.get(i))
                .and_then(|r| r.as_ref().ok())
                .map(|f| &f.fit);
            let fit = m.fit_from(&data, start);
            let t1 = Instant::now();
            times.fit += (t1 - t0).as_secs_f64();
            if let Some(p) = per_method.get_mut(j) {
                *p += (t1 - t0).as_secs_f64();
            }
            let r = match fit {
                Err(e) => Err(format!("fit: {e}")),
                Ok(fit) => {
                    let noisy = fit.calibration.evaluate(&self.test_tilt, &self.test_az);
                    let clean = fit.calibration.evaluate(&self.clean_tilt, &self.clean_az);
                    match (noisy, clean) {
                        (Ok(noisy), Ok(clean)) => Ok(Fitted { fit, noisy, clean }),
                        (Err(e), _) => Err(format!("evaluate (noisy test): {e}")),
                        (_, Err(e)) => Err(format!("evaluate (clean test): {e}")),
                    }
                }
            };
            times.evaluate += t1.elapsed().as_secs_f64();
            out.push(r);
        }
        out
    }
}

/// The record of one method's outcome in one trial; `td` its position error at the TD of
/// the plan's well (`[high side, lateral, along hole, 3-D]`, metres; crate::well).
pub fn record(
    cell: usize,
    trial: usize,
    seed: u64,
    label: &str,
    r: &Result<Fitted, String>,
    td: Option<[f64; 4]>,
) -> TrialRecord {
    let mut rec = TrialRecord {
        cell,
        trial,
        seed,
        method: label.into(),
        ..TrialRecord::default()
    };
    match r {
        Err(e) => {
            rec.outcome = Outcome::Failed;
            rec.message = e.clone();
        }
        Ok(f) => {
            let rep = &f.fit.report;
            rec.outcome = if rep.success() {
                Outcome::Ok
            } else {
                Outcome::NotConverged
            };
            rec.termination = rep.termination();
            rec.message = rep.status_line();
            let (it, nf, nj) = rep.totals();
            (rec.iterations, rec.nfev, rec.njev) = (Some(it), Some(nf), Some(nj));
            rec.train_inc_mean = rep.train_inclination.map(|s| s.mean);
            rec.train_inc_max = rep.train_inclination.map(|s| s.max);
            rec.train_az_mean = rep.train_azimuth.map(|s| s.mean);
            rec.train_az_max = rep.train_azimuth.map(|s| s.max);
            for set in TestSet::ALL {
                let e = if set.is_clean() { &f.clean } else { &f.noisy };
                let s = match set {
                    TestSet::IncNoisy | TestSet::IncClean => e.inclination.as_ref(),
                    TestSet::AzNoisy | TestSet::AzClean => e.azimuth.as_ref(),
                    TestSet::AzUnwrappedNoisy | TestSet::AzUnwrappedClean => {
                        e.azimuth_unwrapped.as_ref()
                    }
                };
                rec.set_stats(set, s);
            }
            if let Some([hs, lat, ah, d3]) = td {
                (rec.td_hs_m, rec.td_lat_m, rec.td_ah_m, rec.td_3d_m) =
                    (Some(hs), Some(lat), Some(ah), Some(d3));
            }
        }
    }
    rec
}

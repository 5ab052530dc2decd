//! Method II (paper section 4.2): minimax of angle errors, eqs (23) and (26), solved by SQP
//! (crates/sqp) on the epigraph form `min t  s.t.  -t <= e_i(p) <= t`.
//!
//! Scaling. The raw problem mixes units badly (K entries ~10, offsets ~0.01, errors ~1e-3
//! rad), which a quasi-Newton SQP started from the identity feels. The solver works in
//! scaled variables: errors are divided by the largest starting error `e0`, so `t` starts
//! at 1, and each parameter is measured in units that move the scaled errors by O(1):
//! `p_j = p0_j + z_j / D_j` with `D_j` the RMS of Jacobian column j at the start over `e0`,
//! then rotated onto the singular directions of that scaled Jacobian and half-whitened
//! (see [`identified_basis`]). Results are mapped back before anything is reported.
//!
//! On P_m the minimax lies far along the weakest identified direction (the matched axial
//! offset of docs/MODEL.md section 2, about 1/1800 of the strongest singular value on the
//! paper scenario): a curved, narrow valley of the constraints. The SQP follows it with
//! repeated second-order corrections (sqp's `max_second_order_corrections`), and a run
//! that still ends short of a KKT point is restarted once from its end, scaled afresh.

use crate::calibration::Fit;
use crate::error::Result;
use crate::method::{FitData, Method, Objective};
use crate::method_i::MethodI;
use crate::report::{Equioscillation, SolverReport};
use crate::sensor_fit::{self, SensorFitSettings, Stage, StageSolver};
use model::{AngleResiduals, Parameterisation};
use std::time::Instant;

/// Where Method II starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartFrom {
    /// From Method I's solution of the same objective (default).
    MethodI,
    /// From docs/MODEL.md section 4's initial guess.
    Naive,
}

/// Method II: minimax of the objective's errors, by SQP.
#[derive(Debug, Clone)]
pub struct MethodII {
    /// Objective, parameterisation, initial guess.
    pub settings: SensorFitSettings,
    /// SQP options.
    pub options: sqp::Options,
    /// Where it starts.
    pub start: StartFrom,
    /// Options of the Method I solve it starts from.
    pub trr_options: trr::Options,
}

/// Relative tolerance for counting a constraint active: `|e_i| >= (1 - tol) t`. The SQP
/// converges to a feasibility of 1e-8 in the scaled problem where `t ~ 1`; 1e-5 is well
/// above that and well below the spacing of the inactive errors.
pub const ACTIVE_RTOL: f64 = 1e-5;

impl MethodII {
    /// Method II with default SQP options, started from Method I.
    pub fn new(objective: Objective, param: Parameterisation) -> Self {
        Self {
            settings: SensorFitSettings::new(objective, param),
            options: sqp::Options::default(),
            start: StartFrom::MethodI,
            trr_options: trr::Options::default(),
        }
    }
}

impl Method for MethodII {
    fn label(&self) -> String {
        format!("sqp {} {}", self.settings.objective, self.settings.param)
    }

    fn fit(&self, data: &FitData<'_>) -> Result<Fit> {
        self.fit_from(data, None)
    }

    fn fit_from(&self, data: &FitData<'_>, given: Option<&Fit>) -> Result<Fit> {
        let settings = self.settings;
        // Method I's temperature coefficients, when it has them (a naive start: zero)
        let mut start_temperature = None;
        let (start, label) = match self.start {
            StartFrom::Naive => (
                settings.initial_probe(),
                format!(
                    "initial guess Kg = {} I, Km = {} I, O = 0 (docs/MODEL.md section 4; --start naive)",
                    settings.initial.kg, settings.initial.km
                ),
            ),
            StartFrom::MethodI => {
                let mut s = settings;
                s.identify = false;
                s.covariance = false;
                let m1 = MethodI {
                    settings: s,
                    options: self.trr_options.clone(),
                };
                let solved;
                let f1 = match given {
                    Some(f) => f,
                    None => {
                        solved = m1.fit(data)?;
                        &solved
                    }
                };
                let probe = match &f1.calibration {
                    crate::Calibration::Sensor(c) => {
                        start_temperature = c.temperature.map(|t| t.coefficients);
                        model::ProbeErrors {
                            acc: c.acc,
                            mag: c.mag.unwrap_or(settings.initial_probe().mag),
                        }
                    }
                    crate::Calibration::Rbf(_) => {
                        return Err(crate::Error::Invalid(
                            "Method II starts from a sensor-model fit, not an RBF network".into(),
                        ));
                    }
                };
                (
                    probe,
                    format!(
                        "Method I's solution (trr {} {}: {})",
                        settings.objective,
                        settings.param,
                        f1.report.status_line()
                    ),
                )
            }
        };
        let mut fit = sensor_fit::run_from(
            "sqp",
            &settings,
            data,
            start,
            start_temperature,
            label,
            self,
        )?;
        if settings.objective != Objective::TwoStage
            && let Some(id) = &fit.report.identifiability
        {
            let mut errs: Vec<f64> = Vec::new();
            let ev = fit.calibration.evaluate(
                if settings.objective == Objective::Azimuth {
                    &[]
                } else {
                    data.tilt
                },
                if settings.objective == Objective::Tilt {
                    &[]
                } else {
                    data.azimuth
                },
            )?;
            let (wt, wa) = if settings.objective == Objective::Joint {
                settings.joint_weights
            } else {
                (1.0, 1.0)
            };
            errs.extend(ev.inc_errors_deg.iter().map(|e| (e * wt).abs()));
            errs.extend(ev.az_errors_deg.iter().map(|e| (e * wa).abs()));
            let t = errs.iter().fold(0.0_f64, |a, &b| a.max(b));
            let active = errs
                .iter()
                .filter(|&&e| e >= (1.0 - ACTIVE_RTOL) * t)
                .count();
            let eq = Equioscillation {
                active,
                required: id.rank + 1,
                tolerance: ACTIVE_RTOL,
            };
            if eq.active < eq.required {
                fit.report.warnings.push(format!(
                    "only {} errors reach the maximum (within {:e}), fewer than rank + 1 = {}: the minimax may not be fully converged",
                    eq.active, ACTIVE_RTOL, eq.required
                ));
            }
            fit.report.equioscillation = Some(eq);
        }
        Ok(fit)
    }
}

impl StageSolver for MethodII {
    fn solve(&self, stage: &Stage<'_>) -> Result<(Vec<f64>, SolverReport)> {
        solve_minimax(&stage.residuals, &stage.x0, &self.options, stage.name)
    }

    fn minimax(&self) -> bool {
        true
    }
}

/// The epigraph problem in scaled, gauge-fixed variables `x = [z (k), t]`:
/// `p = p0 + D^-1 V z`, with `V` (n x k, row-major) a basis of the directions the data
/// determine at the start (the right singular vectors of the scaled Jacobian above the
/// rank threshold, each divided by the square root of its RMS singular value). The exactly unidentified directions (the scales of Kg and Km,
/// docs/MODEL.md section 2) are held fixed: they change no error, and leaving them free only gives
/// the quasi-Newton Hessian flat directions to wander in.
struct Epigraph<'a> {
    residuals: AngleResiduals<'a>,
    p0: Vec<f64>,
    d: Vec<f64>,
    basis: Vec<f64>,
    /// `basis` row j divided by `e0 d_j`: the map from `z` to the scaled errors' Jacobian.
    jbasis: Vec<f64>,
    k: usize,
    e0: f64,
    p: Vec<f64>,
    r: Vec<f64>,
    jac: Vec<f64>,
    /// The `z` (x without t) at which `r` and `jac` were last evaluated together
    /// (constraints then Jacobian at the same point, as the SQP asks, evaluate the model
    /// once).
    cached_x: Vec<f64>,
}

impl Epigraph<'_> {
    /// Residuals and Jacobian at `x` into `r`, `jac` (reusing the last evaluation when `x`
    /// is the same point); false when the model rejects the parameters.
    fn evaluate(&mut self, x: &[f64]) -> bool {
        // r and jac do not depend on t (the last entry)
        let x = &x[..self.k];
        if self.cached_x == x {
            return true;
        }
        self.params(x);
        let ok = self
            .residuals
            .residuals_jacobian(&self.p, &mut self.r, &mut self.jac)
            .is_ok();
        if ok {
            self.cached_x.clear();
            self.cached_x.extend_from_slice(x);
        } else {
            self.cached_x.clear();
        }
        ok
    }

    fn params(&mut self, x: &[f64]) {
        let k = self.k;
        for (j, p) in self.p.iter_mut().enumerate() {
            let row = &self.basis[j * k..(j + 1) * k];
            let step: f64 = row.iter().zip(x).map(|(v, z)| v * z).sum();
            *p = self.p0[j] + step / self.d[j];
        }
    }
}

impl sqp::Problem for Epigraph<'_> {
    fn dims(&self) -> sqp::Dims {
        sqp::Dims {
            n: self.k + 1,
            n_eq: 0,
            n_ineq: 2 * self.residuals.n_residuals(),
        }
    }
    fn objective(&mut self, x: &[f64]) -> f64 {
        x[self.k]
    }
    fn gradient(&mut self, x: &[f64], g: &mut [f64]) -> bool {
        g.fill(0.0);
        g[x.len() - 1] = 1.0;
        true
    }
    fn constraints(&mut self, x: &[f64], _ceq: &mut [f64], cin: &mut [f64]) {
        let t = x[self.k];
        if !self.evaluate(x) {
            cin.fill(f64::NAN);
            return;
        }
        for (i, r) in self.r.iter().enumerate() {
            let e = r / self.e0;
            cin[2 * i] = t - e;
            cin[2 * i + 1] = t + e;
        }
    }
    fn constraint_jacobian(&mut self, x: &[f64], _jeq: &mut [f64], jin: &mut [f64]) -> bool {
        let (n, k) = (self.p0.len(), self.k);
        if !self.evaluate(x) {
            jin.fill(f64::NAN);
            return true;
        }
        // d c_lo,i / dz = -(J_i / e0) D^-1 V: one row of J against the precomputed
        // `jbasis = D^-1 V / e0`, then its negative for c_hi,i
        for (i, jrow) in self.jac.chunks_exact(n).enumerate() {
            let (lo_row, hi) = jin[2 * i * (k + 1)..(2 * i + 2) * (k + 1)].split_at_mut(k + 1);
            let (lo, lo_t) = lo_row.split_at_mut(k);
            lo.fill(0.0);
            for (&jv, prow) in jrow.iter().zip(self.jbasis.chunks_exact(k)) {
                if jv != 0.0 {
                    for (o, v) in lo.iter_mut().zip(prow) {
                        *o -= jv * v;
                    }
                }
            }
            for (h, l) in hi[..k].iter_mut().zip(lo.iter()) {
                *h = -l;
            }
            lo_t[0] = 1.0;
            hi[k] = 1.0;
        }
        true
    }
}

/// A basis (n x k, row-major) of the directions of the scaled Jacobian `js` (m x n,
/// row-major) with singular values above `RANK_RTOL` times the largest: the right singular
/// vectors, half-whitened.
fn identified_basis(js: &[f64], m: usize, n: usize) -> Result<(Vec<f64>, usize)> {
    let (sv, v) = crate::identify::singular_values_and_vectors(js, m, n)?;
    let k = sv
        .iter()
        .filter(|&&s| s > crate::identify::RANK_RTOL * sv[0])
        .count();
    let mut basis = vec![0.0; n * k];
    for (l, vl) in v.iter().take(k).enumerate() {
        for (j, x) in vl.iter().enumerate() {
            basis[j * k + l] = *x;
        }
    }
    // Half whitening: direction l is measured in units of (s_l / sqrt(m))^(-1/2), so a
    // unit step moves the scaled errors by about sqrt(s_l / sqrt(m)) (RMS), not s_l: the
    // weakest identified direction (about 1/1800 of the strongest on P_m, the matched axial
    // offset) is stretched by ~40 against the strongest, not ~1800. Measured on the 200
    // paper trials of P_m (3 corrections, no restart): full whitening (exponent 1) lets
    // the identity-started BFGS take long steps along that curved valley and ends 5
    // trials in other local minima, 0.003-0.24 % higher; none (exponent 0) needs about
    // 30 % more iterations.
    let rms = (m as f64).sqrt();
    for (l, s) in sv.iter().take(k).enumerate() {
        let w = (s / rms).sqrt();
        for j in 0..n {
            basis[j * k + l] /= w;
        }
    }
    Ok((basis, k))
}

/// One scaled SQP run from `x0`: the report, the parameters it ends at, the number of
/// directions held fixed and the error scale `e0` of the run.
struct Run {
    rep: sqp::Report,
    p: Vec<f64>,
    fixed: usize,
    e0: f64,
}

fn run_scaled(residuals: &AngleResiduals<'_>, x0: &[f64], options: &sqp::Options) -> Result<Run> {
    let (m, n) = (residuals.n_residuals(), residuals.n_params());
    let mut r = vec![0.0; m];
    let mut jac = vec![0.0; m * n];
    residuals.residuals_jacobian(x0, &mut r, &mut jac)?;
    let e0 = r.iter().fold(0.0_f64, |a, &b| a.max(b.abs())).max(1e-12);
    let d: Vec<f64> = (0..n)
        .map(|j| {
            let rms = ((0..m).map(|i| jac[i * n + j].powi(2)).sum::<f64>() / m as f64).sqrt();
            // a column the data do not see at all keeps unit scale
            if rms > 0.0 { rms / e0 } else { 1.0 }
        })
        .collect();
    let js: Vec<f64> = (0..m * n).map(|i| jac[i] / (e0 * d[i % n])).collect();
    let (basis, k) = identified_basis(&js, m, n)?;
    let jbasis: Vec<f64> = (0..n * k).map(|i| basis[i] / (e0 * d[i / k])).collect();
    let mut prob = Epigraph {
        residuals: *residuals,
        p0: x0.to_vec(),
        d,
        basis,
        jbasis,
        k,
        e0,
        p: vec![0.0; n],
        r,
        jac,
        cached_x: Vec::new(),
    };
    let mut z0 = vec![0.0; k + 1];
    // start feasible: t0 slightly above the largest scaled error (= 1)
    z0[k] = 1.0 + 1e-9;
    let rep = sqp::minimize(&mut prob, &z0, None, options)?;
    prob.params(&rep.x);
    Ok(Run {
        p: prob.p.clone(),
        rep,
        fixed: n - k,
        e0,
    })
}

/// One minimax solve of angle residuals from `x0` (the epigraph form, scaled).
///
/// A run that ends without success at a feasible point better than its start (a failed
/// line search or the iteration cap, typically near an ill-conditioned vertex) is run
/// once more from that point, scaled afresh there: the column scales and the reduced
/// basis of the first run were those of the start, which may be far along a weak
/// direction from the end.
pub fn solve_minimax(
    residuals: &AngleResiduals<'_>,
    x0: &[f64],
    options: &sqp::Options,
    stage: &str,
) -> Result<(Vec<f64>, SolverReport)> {
    let t0 = Instant::now();
    let first = run_scaled(residuals, x0, options)?;
    let (f0, mut iterations, mut nfev, mut njev) = (
        first.rep.f0 * first.e0,
        first.rep.iterations,
        first.rep.nfev,
        first.rep.ngev,
    );
    let restart = !first.rep.status.is_success()
        && !matches!(first.rep.status, sqp::Status::WorseThanStart { .. })
        && first.rep.max_violation <= options.tol_feasibility
        && first.rep.f * first.e0 < f0;
    let mut run = first;
    let mut restarted = false;
    if restart {
        let second = run_scaled(residuals, &run.p, options)?;
        iterations += second.rep.iterations;
        nfev += second.rep.nfev;
        njev += second.rep.ngev;
        if second.rep.f * second.e0 <= run.rep.f * run.e0 || second.rep.status.is_success() {
            run = second;
            restarted = true;
        }
    }
    let rep = &run.rep;
    let mut status = rep.status.to_string();
    if run.fixed > 0 {
        status = format!(
            "{status} ({} unidentified direction(s) held fixed)",
            run.fixed
        );
    }
    if restarted {
        status = format!("{status}; after a rescaled restart");
    }
    let report = SolverReport {
        stage: stage.into(),
        solver: "sqp".into(),
        iterations,
        nfev,
        njev,
        initial_cost: f0,
        final_cost: rep.f * run.e0,
        optimality: rep.kkt_residual,
        status,
        termination: (&rep.status).into(),
        success: rep.status.is_success(),
        time_s: t0.elapsed().as_secs_f64(),
    };
    // Never worse than the start: keep the starting point if the solver ended above it.
    if rep.f.is_nan() || rep.f * run.e0 > f0 || rep.max_violation > 1e-6 {
        let mut report = report;
        report.success = false;
        report.termination = crate::report::Termination::WorseThanStart;
        report.status = format!(
            "{}; kept the starting point (final max error {:.3e} rad, violation {:.1e}, start {:.3e} rad)",
            report.status,
            rep.f * run.e0,
            rep.max_violation,
            f0
        );
        report.final_cost = report.initial_cost;
        return Ok((x0.to_vec(), report));
    }
    Ok((run.p, report))
}

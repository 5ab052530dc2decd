//! Method I (paper section 4.2): least squares on angle errors, eqs (22) and (25), solved
//! by Trust-Region-Reflective (crates/trr).

use crate::calibration::Fit;
use crate::error::Result;
use crate::method::{FitData, Method, Objective};
use crate::report::SolverReport;
use crate::sensor_fit::{self, SensorFitSettings, Stage, StageSolver};
use model::{AngleResiduals, Parameterisation};
use std::time::Instant;

/// The variable scaling of Method I's solves: Moré's, from the Jacobian's column norms
/// (MINPACK's `mode = 1`, scipy's `x_scale = 'jac'`). The parameters differ in kind (gains
/// near 9.8 or 0.65, offsets near 0, cross terms near 0) and in how strongly the angles see
/// them; in their raw units the trust region is a poor shape, and on stands that see the
/// gains only weakly (gravity along the probe axes: the `six` and `twenty_four` patterns)
/// Levenberg-Marquardt then creeps along the weak valley with a constant tiny step until
/// its evaluation budget is spent (a `six` stand of 24 positions: 876 iterations and not
/// converged, against 23 iterations to the minimum with this scaling; on the paper's
/// stands the same 3 iterations and cost).
pub const METHOD_I_X_SCALE: trr::XScale = trr::XScale::Jacobian;

/// Method I: `min sum e_i^2` over the objective's residuals, by TRR.
#[derive(Debug, Clone)]
pub struct MethodI {
    /// Objective, parameterisation, initial guess.
    pub settings: SensorFitSettings,
    /// Solver options (tolerances, loss, x_scale, max_nfev).
    pub options: trr::Options,
}

impl MethodI {
    /// Method I with scipy's default tolerances (1e-8) and the linear loss.
    pub fn new(objective: Objective, param: Parameterisation) -> Self {
        Self {
            settings: SensorFitSettings::new(objective, param),
            options: trr::Options::default()
                .method(trr::Method::Auto)
                .x_scale(METHOD_I_X_SCALE),
        }
    }
}

impl Method for MethodI {
    fn label(&self) -> String {
        format!("trr {} {}", self.settings.objective, self.settings.param)
    }

    fn fit(&self, data: &FitData<'_>) -> Result<Fit> {
        let start = self.settings.initial_probe();
        let label = format!(
            "initial guess Kg = {} I, Km = {} I, O = 0 (docs/MODEL.md section 4)",
            self.settings.initial.kg, self.settings.initial.km
        );
        sensor_fit::run("trr", &self.settings, data, start, label, self)
    }
}

impl StageSolver for MethodI {
    fn solve(&self, stage: &Stage<'_>) -> Result<(Vec<f64>, SolverReport)> {
        solve_trr(&stage.residuals, &stage.x0, &self.options, stage.name)
    }
}

/// The residuals of crates/model as a TRR problem.
///
/// The model computes residuals and Jacobian in one pass for little more than the
/// residuals alone, and TRR asks for the Jacobian at the point whose residuals it has just
/// accepted. So every residual call also fills a cached Jacobian, and `jacobian` at the same
/// point copies it instead of evaluating the model again.
pub struct TrrProblem<'a> {
    residuals: AngleResiduals<'a>,
    scratch: Vec<f64>,
    cache_x: Vec<f64>,
    cache_jac: Vec<f64>,
    cache_ok: bool,
}

impl<'a> TrrProblem<'a> {
    /// Wrap residuals.
    pub fn new(residuals: AngleResiduals<'a>) -> Self {
        let (m, n) = (residuals.n_residuals(), residuals.n_params());
        Self {
            residuals,
            scratch: vec![0.0; m],
            cache_x: vec![f64::NAN; n],
            cache_jac: vec![0.0; m * n],
            cache_ok: false,
        }
    }
}

impl trr::Problem for TrrProblem<'_> {
    fn dims(&self) -> (usize, usize) {
        (self.residuals.n_residuals(), self.residuals.n_params())
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        // A singular K or a non-finite angle at a trial point: report NaN, which the
        // solver treats as a rejected step (and as an error at x0).
        self.cache_ok = self
            .residuals
            .residuals_jacobian(x, out, &mut self.cache_jac)
            .is_ok();
        if self.cache_ok {
            self.cache_x.copy_from_slice(x);
        } else {
            out.fill(f64::NAN);
        }
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> bool {
        if self.cache_ok && self.cache_x == x {
            jac.copy_from_slice(&self.cache_jac);
        } else if self
            .residuals
            .residuals_jacobian(x, &mut self.scratch, jac)
            .is_err()
        {
            jac.fill(f64::NAN);
        }
        true
    }
}

/// One TRR solve of angle residuals from `x0`.
pub fn solve_trr(
    residuals: &AngleResiduals<'_>,
    x0: &[f64],
    options: &trr::Options,
    stage: &str,
) -> Result<(Vec<f64>, SolverReport)> {
    let t0 = Instant::now();
    let mut problem = TrrProblem::new(*residuals);
    let rep = trr::least_squares(&mut problem, x0, None, options)?;
    let report = SolverReport::from_trr(stage, &rep, t0.elapsed().as_secs_f64());
    Ok((rep.x, report))
}

//! What every fit reports: the solver's account, identifiability, training errors.

use crate::covariance::ParameterCovariance;
use crate::identify::Identifiability;
use crate::stats::ErrorStats;
use serde::{Deserialize, Serialize};

/// One solver run (a fit may have several stages).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolverReport {
    /// Which stage (`tilt`, `azimuth`, `joint`, `stage 1: tilt`, ...).
    pub stage: String,
    /// Which solver ran: `lm` (Levenberg-Marquardt) or `trf` (Trust-Region-Reflective) for
    /// the trr crate's least squares (Method I's `algorithm = "auto"` runs `lm` when nothing
    /// is bounded), `sqp`, `rbf`, or the closed form's name.
    pub solver: String,
    /// Outer iterations.
    pub iterations: usize,
    /// Function (residual / objective) evaluations.
    pub nfev: usize,
    /// Jacobian / gradient evaluations.
    pub njev: usize,
    /// Cost at the start (TRR: `0.5 sum r^2`; SQP: the max error t, radians).
    pub initial_cost: f64,
    /// Cost at the end, same unit.
    pub final_cost: f64,
    /// Final first-order optimality / KKT residual.
    pub optimality: f64,
    /// Why the solver stopped, in words.
    pub status: String,
    /// Why the solver stopped, as data (carried through from `trr::Status` / `sqp::Status`).
    pub termination: Termination,
    /// Whether a convergence test stopped it.
    pub success: bool,
    /// Wall time, seconds (not reproducible; kept out of deterministic outputs).
    pub time_s: f64,
}

impl SolverReport {
    /// The account of a closed-form stage (no iterations): one evaluation, solved, from
    /// `positions` positions, in `time_s` seconds.
    pub fn closed_form(stage: &str, solver: &str, positions: usize, time_s: f64) -> Self {
        Self {
            stage: stage.into(),
            solver: solver.into(),
            iterations: 0,
            nfev: 1,
            njev: 0,
            initial_cost: 0.0,
            final_cost: 0.0,
            optimality: 0.0,
            status: format!("solved in closed form from {positions} positions"),
            termination: Termination::Solved,
            success: true,
            time_s,
        }
    }

    /// The account of one trr solve that took `time_s` seconds.
    pub fn from_trr(stage: &str, rep: &trr::Report, time_s: f64) -> Self {
        Self {
            stage: stage.into(),
            solver: solver_name(rep.method).into(),
            iterations: rep.iterations,
            nfev: rep.nfev + rep.nfev_jac,
            njev: rep.njev,
            initial_cost: rep.initial_cost,
            final_cost: rep.cost,
            optimality: rep.optimality,
            status: rep.status.to_string(),
            termination: (&rep.status).into(),
            success: rep.status.is_success(),
            time_s,
        }
    }
}

/// The name a report gives trr's algorithm: `lm` (Levenberg-Marquardt) or `trf`
/// (Trust-Region-Reflective), scipy's names.
pub fn solver_name(method: trr::Method) -> &'static str {
    match method {
        trr::Method::Lm => "lm",
        trr::Method::Trf | trr::Method::Auto => "trf",
    }
}

/// Why a solver stage ended, as data: the termination reasons of `trr` and `sqp`, and the
/// outcomes of the direct (closed-form) fits. Counted per reason in the summaries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// TRR / LM: first-order optimality below gtol.
    Gtol,
    /// TRR / LM: relative cost reduction below ftol.
    Ftol,
    /// TRR / LM: step below xtol.
    Xtol,
    /// TRR / LM: both ftol and xtol.
    FtolXtol,
    /// TRR / LM: the evaluation budget was used up.
    MaxNfev,
    /// TRR: the trust region collapsed to a zero step.
    ZeroStep,
    /// SQP: KKT residual and violation within tolerance.
    Converged,
    /// SQP: negligible step at a feasible point.
    SmallStep,
    /// SQP: the linearised constraints are inconsistent.
    Infeasible,
    /// SQP: iteration limit.
    MaxIterations,
    /// SQP: evaluation limit.
    MaxEvaluations,
    /// SQP: the line search found no acceptable step.
    LineSearchFailed,
    /// SQP: a non-finite value.
    NotFinite,
    /// SQP: the QP subproblem failed.
    QpFailed,
    /// SQP ended above its start; the start was kept.
    WorseThanStart,
    /// A direct solve (linear least squares, an RBF output layer): no iterations.
    Solved,
}

impl Termination {
    /// Every reason, in the order the summaries list them.
    pub const ALL: [Termination; 16] = [
        Self::Gtol,
        Self::Ftol,
        Self::Xtol,
        Self::FtolXtol,
        Self::MaxNfev,
        Self::ZeroStep,
        Self::Converged,
        Self::SmallStep,
        Self::Infeasible,
        Self::MaxIterations,
        Self::MaxEvaluations,
        Self::LineSearchFailed,
        Self::NotFinite,
        Self::QpFailed,
        Self::WorseThanStart,
        Self::Solved,
    ];

    /// Its name in files (`gtol`, `line_search_failed`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Self::Gtol => "gtol",
            Self::Ftol => "ftol",
            Self::Xtol => "xtol",
            Self::FtolXtol => "ftol_xtol",
            Self::MaxNfev => "max_nfev",
            Self::ZeroStep => "zero_step",
            Self::Converged => "converged",
            Self::SmallStep => "small_step",
            Self::Infeasible => "infeasible",
            Self::MaxIterations => "max_iterations",
            Self::MaxEvaluations => "max_evaluations",
            Self::LineSearchFailed => "line_search_failed",
            Self::NotFinite => "not_finite",
            Self::QpFailed => "qp_failed",
            Self::WorseThanStart => "worse_than_start",
            Self::Solved => "solved",
        }
    }

    /// Whether the reason is a convergence test (the stage's result can be trusted).
    pub fn is_success(self) -> bool {
        matches!(
            self,
            Self::Gtol
                | Self::Ftol
                | Self::Xtol
                | Self::FtolXtol
                | Self::Converged
                | Self::SmallStep
                | Self::Solved
        )
    }
}

impl std::fmt::Display for Termination {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl From<&trr::Status> for Termination {
    fn from(s: &trr::Status) -> Self {
        match s {
            trr::Status::MaxNfev { .. } => Self::MaxNfev,
            trr::Status::Gtol { .. } => Self::Gtol,
            trr::Status::Ftol { .. } => Self::Ftol,
            trr::Status::Xtol { .. } => Self::Xtol,
            trr::Status::FtolXtol { .. } => Self::FtolXtol,
            trr::Status::ZeroStep => Self::ZeroStep,
        }
    }
}

impl From<&sqp::Status> for Termination {
    fn from(s: &sqp::Status) -> Self {
        match s {
            sqp::Status::Converged { .. } => Self::Converged,
            sqp::Status::SmallStep { .. } => Self::SmallStep,
            sqp::Status::Infeasible { .. } => Self::Infeasible,
            sqp::Status::MaxIterations { .. } => Self::MaxIterations,
            sqp::Status::MaxEvaluations { .. } => Self::MaxEvaluations,
            sqp::Status::LineSearchFailed { .. } => Self::LineSearchFailed,
            sqp::Status::NotFinite { .. } => Self::NotFinite,
            sqp::Status::QpFailed { .. } => Self::QpFailed,
            sqp::Status::WorseThanStart { .. } => Self::WorseThanStart,
        }
    }
}

/// The report of a calibration fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// Method (`trr`, `sqp`, `rbf`, ...).
    pub method: String,
    /// Objective (`tilt`, `azimuth`, `joint`, `two-stage`, ...).
    pub objective: String,
    /// Parameterisation, or the RBF design.
    pub parameterisation: String,
    /// Where the solver started, in words.
    pub start: String,
    /// Solver runs, in order.
    pub stages: Vec<SolverReport>,
    /// Fitted parameters by name (empty for RBF).
    pub parameters: Vec<(String, f64)>,
    /// Identifiability at the solution (sensor-model methods).
    pub identifiability: Option<Identifiability>,
    /// |inclination error| on the training tilt set, degrees.
    pub train_inclination: Option<ErrorStats>,
    /// |azimuth error| on the training azimuth set, degrees.
    pub train_azimuth: Option<ErrorStats>,
    /// For minimax fits: the number of active constraints at the solution, and the number
    /// equioscillation asks for (identifiable parameters + 1).
    pub equioscillation: Option<Equioscillation>,
    /// The covariance of the fitted parameters at the optimum, in the gauge the parameter
    /// file fixes (crate::covariance); `None` for RBF compensation (no sensor parameters)
    /// and when the data do not determine the parameters (the warnings say why).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<ParameterCovariance>,
    /// Things a user should know (dropped positions, weak directions, solver limits).
    pub warnings: Vec<String>,
}

impl FitReport {
    /// Whether every stage converged.
    pub fn success(&self) -> bool {
        self.stages.iter().all(|s| s.success)
    }

    /// Total iterations, function and Jacobian evaluations over the stages.
    pub fn totals(&self) -> (usize, usize, usize) {
        self.stages.iter().fold((0, 0, 0), |a, s| {
            (a.0 + s.iterations, a.1 + s.nfev, a.2 + s.njev)
        })
    }

    /// The termination of the first stage that did not converge, else of the last stage.
    pub fn termination(&self) -> Option<Termination> {
        self.stages
            .iter()
            .find(|s| !s.success)
            .or(self.stages.last())
            .map(|s| s.termination)
    }

    /// The status of every stage joined into one line.
    pub fn status_line(&self) -> String {
        self.stages
            .iter()
            .map(|s| format!("{}: {}", s.stage, s.status))
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// The equioscillation check of a minimax optimum.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Equioscillation {
    /// Constraints `|e_i| = t` active at the solution (within the tolerance).
    pub active: usize,
    /// Identifiable parameters (numerical rank) + 1: the least a minimax optimum has.
    pub required: usize,
    /// The relative tolerance used to count `|e_i| >= (1 - tol) t`.
    pub tolerance: f64,
}

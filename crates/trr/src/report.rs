//! What a solve returns: the solution, diagnostics and why it stopped.

use serde::Serialize;
use std::fmt;

/// Why the solver stopped. `Display` says it in words.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "reason", rename_all = "snake_case")]
pub enum Status {
    /// The residual-evaluation budget was used up.
    MaxNfev { max_nfev: usize },
    /// First-order optimality `||v * g||_inf < gtol` (scipy status 1).
    Gtol { optimality: f64, gtol: f64 },
    /// Relative cost reduction of a good step `dF / F < ftol` (scipy status 2).
    Ftol { reduction: f64, ftol: f64 },
    /// Step norm `||dx|| < xtol * (xtol + ||x||)` (scipy status 3).
    Xtol { step_norm: f64, threshold: f64 },
    /// Both the ftol and the xtol tests held at once (scipy status 4).
    FtolXtol {
        reduction: f64,
        ftol: f64,
        step_norm: f64,
        threshold: f64,
    },
    /// The trust region collapsed to a zero step (only possible with `xtol = 0`): no
    /// further progress can be made in floating point.
    ZeroStep,
}

impl Status {
    /// Whether a convergence test stopped the solver (everything except `MaxNfev` and
    /// `ZeroStep`).
    pub fn is_success(&self) -> bool {
        !matches!(self, Status::MaxNfev { .. } | Status::ZeroStep)
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Status::MaxNfev { max_nfev } => {
                write!(f, "max_nfev reached: {max_nfev} residual evaluations")
            }
            Status::Gtol { optimality, gtol } => write!(
                f,
                "gtol satisfied: first-order optimality {optimality:.3e} < {gtol:e}"
            ),
            Status::Ftol { reduction, ftol } => write!(
                f,
                "ftol satisfied: relative cost reduction {reduction:.3e} < {ftol:e}"
            ),
            Status::Xtol {
                step_norm,
                threshold,
            } => write!(
                f,
                "xtol satisfied: step norm {step_norm:.3e} < xtol * (xtol + ||x||) = {threshold:.3e}"
            ),
            Status::FtolXtol {
                reduction,
                ftol,
                step_norm,
                threshold,
            } => write!(
                f,
                "ftol and xtol satisfied: relative cost reduction {reduction:.3e} < {ftol:e}, \
                 step norm {step_norm:.3e} < {threshold:.3e}"
            ),
            Status::ZeroStep => write!(f, "trust region collapsed: the step is zero"),
        }
    }
}

/// Result of [`crate::least_squares`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// Solution (strictly inside the bounds, within rounding).
    pub x: Vec<f64>,
    /// Cost at `x`: `0.5 * sum rho(r_i^2)` (`0.5 * ||r||^2` for the linear loss).
    pub cost: f64,
    /// Residuals at `x` (not loss-scaled).
    pub residuals: Vec<f64>,
    /// Jacobian of the residuals at `x`, row-major `m * n` (not loss-scaled). Not serialized.
    #[serde(skip)]
    pub jacobian: Vec<f64>,
    /// First-order optimality `||v * g||_inf` at `x` (`||g||_inf` without bounds), with `g`
    /// the gradient of the (loss-scaled) cost and `v` the Coleman-Li scaling vector.
    pub optimality: f64,
    /// Per parameter: `-1` on the lower bound, `+1` on the upper bound, `0` free (within
    /// a relative `xtol` of the bound, as scipy).
    pub active_mask: Vec<i8>,
    /// Residual evaluations by the solver (x0 and trial points).
    pub nfev: usize,
    /// Residual evaluations spent on finite-difference Jacobians (0 with an analytic one).
    pub nfev_jac: usize,
    /// Jacobian evaluations (analytic or finite-difference).
    pub njev: usize,
    /// Outer iterations (one Jacobian and one trust-region model each).
    pub iterations: usize,
    /// Why the solve stopped.
    pub status: Status,
    /// Cost at the starting point.
    pub initial_cost: f64,
    /// The algorithm that ran: [`crate::Method::Trf`] or [`crate::Method::Lm`], never
    /// `Auto` (resolved before the first step).
    pub method: crate::Method,
}

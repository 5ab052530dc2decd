//! Solver settings: a builder plus [`Options::check`], one error variant per field.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Settings of [`crate::minimize`]. Build with the setters, validate with [`Options::check`]
/// (`minimize` calls it).
///
/// ```
/// let opts = sqp::Options::default().tol_optimality(1e-10).max_iter(50);
/// assert!(opts.check().is_ok());
/// assert_eq!(sqp::Options::default().max_iter(0).check().unwrap_err().to_string(),
///            "max_iter must be >= 1, got 0");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Converged when the KKT residual (max of the infinity norm of the Lagrangian gradient
    /// and the largest complementarity product `|lambda_i c_i|`) is at most
    /// `tol_optimality * max(1, |f|)`. Default `1e-8`.
    pub tol_optimality: f64,
    /// Largest constraint violation (absolute, infinity norm) accepted as feasible.
    /// Default `1e-8`.
    pub tol_feasibility: f64,
    /// Stop when the QP step satisfies `|d|_inf <= tol_step (1 + |x|_inf)`. Default `1e-12`.
    pub tol_step: f64,
    /// Most SQP iterations (QP solves with a step). Default `200`.
    pub max_iter: usize,
    /// Most points at which the problem is evaluated (finite-difference points included).
    /// Default `100_000`.
    pub max_nfev: usize,
    /// Relative central finite-difference step `h_i = fd_step max(1, |x_i|)` (one-sided
    /// three-point next to a bound), used when derivatives are not provided. Default `eps^(1/3) ~ 6.06e-6` (balances truncation
    /// `O(h^2)` against rounding `O(eps/h)`).
    pub fd_step: f64,
    /// Armijo constant of the merit line search, in (0, 0.5). Default `1e-4`.
    pub armijo: f64,
    /// Most merit evaluations in one line search. Default `40`.
    pub max_backtracks: usize,
    /// Weight `rho` of the relaxation variable in the elastic QP (times
    /// `max(1, |f|, |grad f|_inf)`). Default `1e6`.
    pub relaxation_weight: f64,
    /// Try a second-order correction when the full step is rejected (counters the
    /// Maratos effect of the l1 merit). Default `true`.
    pub second_order_correction: bool,
    /// Most second-order corrections per line search: the first from the full step, each
    /// further one from the previous corrected step while the merit keeps falling (a
    /// corrected step along a curved valley of the constraints has curvature of its own
    /// to correct). `0` is the same as `second_order_correction = false`. Default `5`.
    #[serde(default = "default_corrections")]
    pub max_second_order_corrections: usize,
}

fn default_corrections() -> usize {
    5
}

impl Default for Options {
    fn default() -> Self {
        Self {
            tol_optimality: 1e-8,
            tol_feasibility: 1e-8,
            tol_step: 1e-12,
            max_iter: 200,
            max_nfev: 100_000,
            fd_step: f64::EPSILON.cbrt(),
            armijo: 1e-4,
            max_backtracks: 40,
            relaxation_weight: 1e6,
            second_order_correction: true,
            max_second_order_corrections: default_corrections(),
        }
    }
}

macro_rules! setter {
    ($name:ident, $ty:ty) => {
        #[doc = concat!("Set `", stringify!($name), "`.")]
        #[must_use]
        pub fn $name(mut self, v: $ty) -> Self {
            self.$name = v;
            self
        }
    };
}

impl Options {
    setter!(tol_optimality, f64);
    setter!(tol_feasibility, f64);
    setter!(tol_step, f64);
    setter!(max_iter, usize);
    setter!(max_nfev, usize);
    setter!(fd_step, f64);
    setter!(armijo, f64);
    setter!(max_backtracks, usize);
    setter!(relaxation_weight, f64);
    setter!(second_order_correction, bool);
    setter!(max_second_order_corrections, usize);

    /// Validate every field; returns the options unchanged when valid.
    ///
    /// # Errors
    /// The first invalid field, one [`Error`] variant per field.
    pub fn check(&self) -> Result<Options> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.tol_optimality) {
            return Err(Error::TolOptimality(self.tol_optimality));
        }
        if !pos(self.tol_feasibility) {
            return Err(Error::TolFeasibility(self.tol_feasibility));
        }
        if !(self.tol_step.is_finite() && self.tol_step >= 0.0) {
            return Err(Error::TolStep(self.tol_step));
        }
        if self.max_iter == 0 {
            return Err(Error::MaxIter(self.max_iter));
        }
        if self.max_nfev == 0 {
            return Err(Error::MaxNfev(self.max_nfev));
        }
        if !pos(self.fd_step) {
            return Err(Error::FdStep(self.fd_step));
        }
        if !(self.armijo > 0.0 && self.armijo < 0.5) {
            return Err(Error::Armijo(self.armijo));
        }
        if self.max_backtracks == 0 {
            return Err(Error::MaxBacktracks(self.max_backtracks));
        }
        if !pos(self.relaxation_weight) {
            return Err(Error::RelaxationWeight(self.relaxation_weight));
        }
        Ok(self.clone())
    }
}

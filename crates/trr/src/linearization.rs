//! What both engines (TRF and LM) keep of the problem at the current point: the residuals
//! and Jacobian as evaluated and as scaled by a robust loss, and how the Jacobian is
//! obtained (analytic or by finite differences).

use crate::core::check_jacobian;
use crate::error::Result;
use crate::fd::{self, FdWork};
use crate::loss;
use crate::options::{FiniteDiff, Loss, Options};
use crate::problem::Problem;

#[derive(Debug, Clone)]
pub(crate) struct Linearization {
    n: usize,
    loss: Loss,
    f_scale: f64,
    scheme: FiniteDiff,
    analytic: bool,
    fd: FdWork,
    /// Residuals at x, loss-scaled (equal to `f_true` for the linear loss).
    pub(crate) f: Vec<f64>,
    pub(crate) f_true: Vec<f64>,
    /// Jacobian at x, row-major, loss-scaled.
    pub(crate) jac: Vec<f64>,
    /// Unscaled Jacobian at x (robust losses only; else empty).
    pub(crate) jac_true: Vec<f64>,
    pub(crate) njev: usize,
    pub(crate) nfev_jac: usize,
}

impl Linearization {
    pub(crate) fn new(m: usize, n: usize, options: &Options) -> Self {
        let robust = options.loss != Loss::Linear;
        Self {
            n,
            loss: options.loss,
            f_scale: options.f_scale,
            scheme: options.jac,
            analytic: false,
            fd: FdWork::new(m, n),
            f: vec![0.0; m],
            f_true: vec![0.0; m],
            jac: vec![0.0; m * n],
            jac_true: if robust { vec![0.0; m * n] } else { Vec::new() },
            njev: 0,
            nfev_jac: 0,
        }
    }

    fn robust(&self) -> bool {
        self.loss != Loss::Linear
    }

    /// At the start: the residuals at `x` (a non-finite one is an error naming it), then
    /// the problem's Jacobian (whether it has one decides analytic or finite differences
    /// from then on). One residual evaluation.
    pub(crate) fn start<P: Problem + ?Sized>(&mut self, problem: &mut P, x: &[f64]) -> Result<()> {
        problem.residuals(x, &mut self.f_true);
        if let Some(index) = self.f_true.iter().position(|v| !v.is_finite()) {
            return Err(crate::Error::NonFiniteResidual {
                index,
                value: self.f_true[index],
            });
        }
        let target = if self.robust() {
            &mut self.jac_true
        } else {
            &mut self.jac
        };
        self.analytic = problem.jacobian(x, target);
        Ok(())
    }

    /// The Jacobian at `x` (unless `first`, when [`Self::start`] has just evaluated it),
    /// checked for non-finite entries, then the loss scaling of residuals and Jacobian.
    /// Returns the cost.
    pub(crate) fn update<P: Problem + ?Sized>(
        &mut self,
        problem: &mut P,
        x: &[f64],
        bounds: (&[f64], &[f64]),
        first: bool,
        iteration: usize,
    ) -> Result<f64> {
        let robust = self.robust();
        let target = if robust {
            &mut self.jac_true
        } else {
            &mut self.jac
        };
        if self.analytic {
            if !first {
                problem.jacobian(x, target);
            }
        } else {
            self.nfev_jac += fd::jacobian(
                problem,
                self.scheme,
                x,
                &self.f_true,
                bounds.0,
                bounds.1,
                &mut self.fd,
                target,
            );
        }
        self.njev += 1;
        check_jacobian(target, self.n, iteration)?;
        self.f.copy_from_slice(&self.f_true);
        Ok(if robust {
            self.jac.copy_from_slice(&self.jac_true);
            loss::scale_for_robust_loss(self.loss, self.f_scale, &mut self.f, &mut self.jac, self.n)
        } else {
            loss::cost(Loss::Linear, 1.0, &self.f)
        })
    }

    /// The residuals and the unscaled Jacobian, for the report.
    pub(crate) fn into_parts(self) -> (Vec<f64>, Vec<f64>) {
        let robust = self.robust();
        (self.f_true, if robust { self.jac_true } else { self.jac })
    }
}

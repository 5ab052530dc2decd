//! What both engines (Trust-Region-Reflective in `solver`, Levenberg-Marquardt in `lm`)
//! share around their own step: the input checks before a solve, the tolerance tests
//! after a trial step and at a new iterate, and the Jacobian's finiteness check. Below
//! both engines and `linearization`, so no engine imports another.

use crate::error::{Error, Result};
use crate::options::{Options, XScale};
use crate::problem::Bounds;
use crate::report::Status;

/// The problem's sizes, the start, the bounds and the options, checked before a solve.
pub(crate) fn validate_inputs(
    m: usize,
    n: usize,
    x0: &[f64],
    bounds: Option<&Bounds>,
    options: &Options,
) -> Result<()> {
    if m == 0 {
        return Err(Error::NoResiduals);
    }
    if n == 0 {
        return Err(Error::NoParameters);
    }
    if x0.len() != n {
        return Err(Error::X0Length {
            expected: n,
            got: x0.len(),
        });
    }
    for (index, &value) in x0.iter().enumerate() {
        if !value.is_finite() {
            return Err(Error::X0NonFinite { index, value });
        }
    }
    if let Some(b) = bounds {
        for (which, v) in [("lower", &b.lower), ("upper", &b.upper)] {
            if v.len() != n {
                return Err(Error::BoundsLength {
                    which,
                    expected: n,
                    got: v.len(),
                });
            }
            if let Some(index) = v.iter().position(|x| x.is_nan()) {
                return Err(Error::BoundNaN { which, index });
            }
        }
        for i in 0..n {
            let (lower, upper) = (b.lower[i], b.upper[i]);
            if lower >= upper {
                return Err(Error::BoundsOrder {
                    index: i,
                    lower,
                    upper,
                });
            }
        }
        for (index, &value) in x0.iter().enumerate() {
            let (lower, upper) = (b.lower[index], b.upper[index]);
            if value < lower || value > upper {
                return Err(Error::X0Infeasible {
                    index,
                    value,
                    lower,
                    upper,
                });
            }
        }
    }
    options.validate()?;
    if let XScale::Fixed(s) = &options.x_scale
        && !s.is_empty()
        && s.len() != n
    {
        return Err(Error::XScaleLength {
            expected: n,
            got: s.len(),
        });
    }
    Ok(())
}

/// The tests at a new iterate (both engines): `gtol` on the first-order optimality
/// `g_norm` (a zero gradient always stops), else the evaluation budget, unless a step test
/// already set `status`.
pub(crate) fn optimality_status(
    g_norm: f64,
    gtol: f64,
    nfev: usize,
    max_nfev: usize,
    status: Option<Status>,
) -> Option<Status> {
    if g_norm < gtol || g_norm == 0.0 {
        Some(Status::Gtol {
            optimality: g_norm,
            gtol,
        })
    } else if status.is_none() && nfev >= max_nfev {
        Some(Status::MaxNfev { max_nfev })
    } else {
        status
    }
}

/// The tolerance tests after a trial step (both engines): `ftol` on the cost reduction
/// `actual_reduction` relative to `cost` of a good step (ratio of actual to predicted
/// reduction above 0.25), `xtol` on the step length against
/// `threshold = xtol (xtol + ||x||)`.
pub(crate) fn step_status(
    actual_reduction: f64,
    cost: f64,
    ratio: f64,
    ftol: f64,
    step_norm: f64,
    threshold: f64,
) -> Option<Status> {
    let ftol_ok = actual_reduction < ftol * cost && ratio > 0.25;
    let xtol_ok = step_norm < threshold;
    let reduction = actual_reduction / cost;
    match (ftol_ok, xtol_ok) {
        (true, true) => Some(Status::FtolXtol {
            reduction,
            ftol,
            step_norm,
            threshold,
        }),
        (true, false) => Some(Status::Ftol { reduction, ftol }),
        (false, true) => Some(Status::Xtol {
            step_norm,
            threshold,
        }),
        (false, false) => None,
    }
}

/// A non-finite Jacobian entry is an error naming its position.
pub(crate) fn check_jacobian(jac: &[f64], n: usize, iteration: usize) -> Result<()> {
    // A NaN or an infinity makes the sum of squares non-finite, and the sum is a few
    // vectorised operations per entry; only then (or when finite entries beyond 1e154
    // overflow it) the entries are scanned for the first non-finite one.
    if numeric::dot(jac, jac).is_finite() {
        return Ok(());
    }
    match jac.iter().position(|v| !v.is_finite()) {
        Some(k) => Err(Error::NonFiniteJacobian {
            row: k / n,
            col: k % n,
            value: jac[k],
            iteration,
        }),
        None => Ok(()),
    }
}

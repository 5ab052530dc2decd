//! The Trust-Region-Reflective iteration (Branch, Coleman & Li 1999; scipy's
//! `least_squares(method='trf')` with the exact, SVD-based subproblem solver).

use crate::core::{optimality_status, step_status, validate_inputs};
use crate::error::{Error, Result};
use crate::linearization::Linearization;
use crate::lm::LmEngine;
use crate::loss;
use crate::options::{Loss, Method, Options, XScale};
use crate::problem::{Bounds, Problem};
use crate::report::{Report, Status};
use crate::subproblem::{
    cl_scaling, evaluate_quadratic, find_active, intersect_trust_region, make_strictly_feasible,
    minimize_quadratic_1d, norm, quadratic_1d, solve_lsq_trust_region, step_size_to_bound,
};
use crate::svd::Svd;

/// Solve `min_x 0.5 * sum_i rho(r_i(x)^2)` subject to `lower <= x <= upper` from `x0`.
///
/// [`Options::method`] picks the algorithm: Trust-Region-Reflective (the default, any
/// bounds), Levenberg-Marquardt (no finite bound allowed), or `Auto` (LM when no bound is
/// finite, else TRF). `bounds = None` (or all-infinite bounds) runs TRF's unbounded variant,
/// a trust-region Levenberg-Marquardt method on an SVD. `x0` must lie within the bounds (on
/// a bound is allowed: TRF moves it inside by a relative `1e-10`, as scipy does).
pub fn least_squares<P: Problem + ?Sized>(
    problem: &mut P,
    x0: &[f64],
    bounds: Option<&Bounds>,
    options: &Options,
) -> Result<Report> {
    let mut driver = Driver::new(problem, x0, bounds, options)?;
    while driver.status().is_none() {
        driver.iterate(problem)?;
    }
    Ok(driver.into_report())
}

/// The algorithm a solve runs, after resolving [`Method::Auto`].
#[derive(Debug, Clone)]
pub(crate) enum Driver {
    Trf(Box<Engine>),
    Lm(Box<LmEngine>),
}

impl Driver {
    pub(crate) fn new<P: Problem + ?Sized>(
        problem: &mut P,
        x0: &[f64],
        bounds: Option<&Bounds>,
        options: &Options,
    ) -> Result<Self> {
        let finite_bound = bounds.and_then(Bounds::first_finite);
        let lm = match options.method {
            Method::Trf => false,
            Method::Auto => finite_bound.is_none(),
            Method::Lm => {
                if let Some(index) = finite_bound {
                    // Report malformed bounds first, as TRF would.
                    let (m, n) = problem.dims();
                    validate_inputs(m, n, x0, bounds, options)?;
                    return Err(Error::LmWithBounds { index });
                }
                true
            }
        };
        Ok(if lm {
            if let Some(b) = bounds {
                let (m, n) = problem.dims();
                validate_inputs(m, n, x0, Some(b), options)?;
            }
            Driver::Lm(Box::new(LmEngine::new(problem, x0, options)?))
        } else {
            Driver::Trf(Box::new(Engine::new(problem, x0, bounds, options)?))
        })
    }

    pub(crate) fn iterate<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Result<()> {
        match self {
            Driver::Trf(e) => e.iterate(problem),
            Driver::Lm(e) => e.iterate(problem),
        }
    }

    pub(crate) fn status(&self) -> Option<Status> {
        match self {
            Driver::Trf(e) => e.status,
            Driver::Lm(e) => e.status,
        }
    }

    /// `(x, cost, raw residuals)` at the current iterate.
    pub(crate) fn state(&self) -> (&[f64], f64, &[f64]) {
        match self {
            Driver::Trf(e) => (&e.x, e.cost, &e.lin.f_true),
            Driver::Lm(e) => (&e.x, e.cost, &e.lin.f_true),
        }
    }

    /// `(nfev, njev, optimality)`.
    pub(crate) fn counts(&self) -> (usize, usize, f64) {
        match self {
            Driver::Trf(e) => (e.nfev, e.lin.njev, e.g_norm),
            Driver::Lm(e) => (e.nfev, e.lin.njev, e.g_norm),
        }
    }

    pub(crate) fn into_report(self) -> Report {
        match self {
            Driver::Trf(e) => e.into_report(),
            Driver::Lm(e) => e.into_report(),
        }
    }
}

/// Scratch vectors for the reflective step selection.
#[derive(Debug, Clone)]
struct Scratch {
    r_h: Vec<f64>,
    r: Vec<f64>,
    ag_h: Vec<f64>,
    ag: Vec<f64>,
    xb: Vec<f64>,
    hits: Vec<i8>,
}

/// The solver state between iterations. `least_squares` drives it to the end; the argmin
/// adapter drives it one outer iteration per `next_iter`.
#[derive(Debug, Clone)]
pub(crate) struct Engine {
    m: usize,
    n: usize,
    bounded: bool,
    lb: Vec<f64>,
    ub: Vec<f64>,
    ftol: f64,
    xtol: f64,
    gtol: f64,
    max_nfev: usize,
    loss: Loss,
    f_scale: f64,
    jac_scale: bool,

    pub(crate) x: Vec<f64>,
    x_new: Vec<f64>,
    /// Residuals and Jacobian at x.
    pub(crate) lin: Linearization,
    f_new: Vec<f64>,
    g: Vec<f64>,
    scale: Vec<f64>,
    scale_inv: Vec<f64>,
    v: Vec<f64>,
    dv: Vec<f64>,
    d: Vec<f64>,
    g_h: Vec<f64>,
    p: Vec<f64>,
    p_h: Vec<f64>,
    step: Vec<f64>,
    step_h: Vec<f64>,
    scratch: Scratch,
    svd: Svd,

    delta: f64,
    alpha: f64,
    pub(crate) cost: f64,
    pub(crate) initial_cost: f64,
    pub(crate) g_norm: f64,
    pub(crate) nfev: usize,
    pub(crate) iteration: usize,
    pub(crate) status: Option<Status>,
}

impl Engine {
    pub(crate) fn new<P: Problem + ?Sized>(
        problem: &mut P,
        x0: &[f64],
        bounds: Option<&Bounds>,
        options: &Options,
    ) -> Result<Self> {
        let (m, n) = problem.dims();
        validate_inputs(m, n, x0, bounds, options)?;
        let bounded = bounds.is_some_and(|b| !b.is_unbounded());
        let (lb, ub) = match bounds {
            Some(b) => (b.lower.clone(), b.upper.clone()),
            None => (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]),
        };
        let mut x = x0.to_vec();
        if bounded {
            make_strictly_feasible(&mut x, &lb, &ub, 1e-10);
        }
        let rows = if bounded { m + n } else { m.max(n) };
        let (scale, jac_scale) = match &options.x_scale {
            XScale::Fixed(s) if s.is_empty() => (vec![1.0; n], false),
            XScale::Fixed(s) => (s.clone(), false),
            XScale::Jacobian => (vec![1.0; n], true),
        };
        let scale_inv = scale.iter().map(|s| 1.0 / s).collect();
        let mut e = Engine {
            m,
            n,
            bounded,
            lb,
            ub,
            ftol: options.ftol,
            xtol: options.xtol,
            gtol: options.gtol,
            max_nfev: options.max_nfev.unwrap_or(100 * n),
            loss: options.loss,
            f_scale: options.f_scale,
            jac_scale,
            x_new: vec![0.0; n],
            lin: Linearization::new(m, n, options),
            f_new: vec![0.0; m],
            g: vec![0.0; n],
            scale,
            scale_inv,
            v: vec![1.0; n],
            dv: vec![0.0; n],
            d: vec![1.0; n],
            g_h: vec![0.0; n],
            p: vec![0.0; n],
            p_h: vec![0.0; n],
            step: vec![0.0; n],
            step_h: vec![0.0; n],
            scratch: Scratch {
                r_h: vec![0.0; n],
                r: vec![0.0; n],
                ag_h: vec![0.0; n],
                ag: vec![0.0; n],
                xb: vec![0.0; n],
                hits: vec![0; n],
            },
            svd: Svd::new(rows, n),
            delta: 1.0,
            alpha: 0.0,
            cost: 0.0,
            initial_cost: 0.0,
            g_norm: f64::INFINITY,
            nfev: 0,
            iteration: 0,
            status: None,
            x,
        };
        e.lin.start(problem, &e.x)?;
        e.nfev = 1;
        e.update_jacobian(problem, true)?;
        e.initial_cost = e.cost;

        // Initial radius: the norm of x0 in the scaled (and, with bounds, Coleman-Li
        // scaled) variables, or 1 at the origin.
        let mut delta2 = 0.0;
        if bounded {
            cl_scaling(&e.x, &e.g, &e.lb, &e.ub, &mut e.v, &mut e.dv);
            for i in 0..n {
                let mut vi = e.v[i];
                if e.dv[i] != 0.0 {
                    vi *= e.scale_inv[i];
                }
                let t = e.x[i] * e.scale_inv[i] / vi.sqrt();
                delta2 += t * t;
            }
        } else {
            for i in 0..n {
                let t = e.x[i] * e.scale_inv[i];
                delta2 += t * t;
            }
        }
        e.delta = delta2.sqrt();
        if e.delta == 0.0 || !e.delta.is_finite() {
            e.delta = 1.0;
        }
        e.check_optimality();
        Ok(e)
    }

    /// Evaluate the Jacobian at `x` (unless `first`, when `problem.jacobian` was already
    /// called), apply the loss scaling, and update cost, gradient and Jacobian scaling.
    fn update_jacobian<P: Problem + ?Sized>(&mut self, problem: &mut P, first: bool) -> Result<()> {
        let (m, n) = (self.m, self.n);
        self.cost = self.lin.update(
            problem,
            &self.x,
            (&self.lb, &self.ub),
            first,
            self.iteration,
        )?;
        // g = J^T f
        self.g.iter_mut().for_each(|v| *v = 0.0);
        for i in 0..m {
            let fi = self.lin.f[i];
            for (gj, jij) in self.g.iter_mut().zip(&self.lin.jac[i * n..(i + 1) * n]) {
                *gj += jij * fi;
            }
        }
        if !self.cost.is_finite() {
            // Only possible at x0: accepted trial points have a finite, smaller cost.
            return Err(Error::NonFiniteCost(self.cost));
        }
        if !self.g.iter().all(|v| v.is_finite()) {
            return Err(Error::NonFiniteGradient {
                iteration: self.iteration,
            });
        }
        if self.jac_scale {
            // Column norms of J; the running maximum keeps the scaling from shrinking
            // (scipy's compute_jac_scale).
            self.step.iter_mut().for_each(|v| *v = 0.0);
            for i in 0..m {
                for (c, jij) in self.step.iter_mut().zip(&self.lin.jac[i * n..(i + 1) * n]) {
                    *c += jij * jij;
                }
            }
            for j in 0..n {
                let c = self.step[j].sqrt();
                let si = if first {
                    if c == 0.0 { 1.0 } else { c }
                } else {
                    c.max(self.scale_inv[j])
                };
                self.scale_inv[j] = si;
                self.scale[j] = 1.0 / si;
            }
        }
        Ok(())
    }

    /// First-order optimality at `x`, and the gtol / max_nfev tests.
    fn check_optimality(&mut self) {
        self.g_norm = if self.bounded {
            cl_scaling(
                &self.x,
                &self.g,
                &self.lb,
                &self.ub,
                &mut self.v,
                &mut self.dv,
            );
            self.g
                .iter()
                .zip(&self.v)
                .map(|(g, v)| (g * v).abs())
                .fold(0.0, f64::max)
        } else {
            self.g.iter().map(|g| g.abs()).fold(0.0, f64::max)
        };
        self.status = optimality_status(
            self.g_norm,
            self.gtol,
            self.nfev,
            self.max_nfev,
            self.status.take(),
        );
    }

    /// One outer iteration: build the model at `x`, then try steps (shrinking the radius)
    /// until one reduces the cost, a tolerance is met, or the budget is spent.
    pub(crate) fn iterate<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Result<()> {
        if self.status.is_some() {
            return Ok(());
        }
        let (m, n) = (self.m, self.n);
        // Hat-space scaling d (x = d * x_hat) and the diagonal term C of the model.
        let rows = self.svd.rows();
        for j in 0..n {
            let (dj, diag_h) = if self.bounded {
                let mut vj = self.v[j];
                if self.dv[j] != 0.0 {
                    vj *= self.scale_inv[j];
                }
                (
                    vj.sqrt() * self.scale[j],
                    self.g[j] * self.dv[j] * self.scale[j],
                )
            } else {
                (self.scale[j], 0.0)
            };
            self.d[j] = dj;
            self.g_h[j] = dj * self.g[j];
            let col = &mut self.svd.a[j * rows..(j + 1) * rows];
            col[m..].iter_mut().for_each(|v| *v = 0.0);
            if self.bounded {
                col[m + j] = diag_h.max(0.0).sqrt();
            }
        }
        for i in 0..m {
            let row = &self.lin.jac[i * n..(i + 1) * n];
            for j in 0..n {
                self.svd.a[j * rows + i] = row[j] * self.d[j];
            }
        }
        self.svd.f[..m].copy_from_slice(&self.lin.f);
        self.svd.f[m..].iter_mut().for_each(|v| *v = 0.0);
        self.svd.factor();

        // Step-back ratio from the bounds.
        let theta = (1.0 - self.g_norm).max(0.995);
        let x_norm = norm(&self.x);
        let mut actual_reduction = -1.0;
        let mut cost_new = self.cost;
        while actual_reduction <= 0.0 && self.nfev < self.max_nfev {
            self.alpha =
                solve_lsq_trust_region(m, &self.svd, self.delta, self.alpha, &mut self.p_h);
            let predicted = if self.bounded {
                for j in 0..n {
                    self.p[j] = self.d[j] * self.p_h[j];
                }
                let pred = select_step(
                    &self.x,
                    &self.lb,
                    &self.ub,
                    &self.d,
                    &self.g_h,
                    &self.svd,
                    self.delta,
                    theta,
                    &mut self.p,
                    &mut self.p_h,
                    &mut self.scratch,
                    &mut self.step,
                    &mut self.step_h,
                );
                for j in 0..n {
                    self.x_new[j] = self.x[j] + self.step[j];
                }
                make_strictly_feasible(&mut self.x_new, &self.lb, &self.ub, 0.0);
                pred
            } else {
                self.step_h.copy_from_slice(&self.p_h);
                for j in 0..n {
                    self.step[j] = self.d[j] * self.step_h[j];
                    self.x_new[j] = self.x[j] + self.step[j];
                }
                -evaluate_quadratic(&self.svd, &self.g_h, &self.step_h)
            };
            let step_h_norm = norm(&self.step_h);
            if step_h_norm == 0.0 {
                // Nothing left to try: x + 0 = x. With xtol > 0 this is scipy's xtol exit.
                self.status = Some(if self.xtol > 0.0 {
                    Status::Xtol {
                        step_norm: 0.0,
                        threshold: self.xtol * (self.xtol + x_norm),
                    }
                } else {
                    Status::ZeroStep
                });
                break;
            }
            problem.residuals(&self.x_new, &mut self.f_new);
            self.nfev += 1;
            if !self.f_new.iter().all(|v| v.is_finite()) {
                self.delta = 0.25 * step_h_norm;
                continue;
            }
            cost_new = loss::cost(self.loss, self.f_scale, &self.f_new);
            actual_reduction = self.cost - cost_new;
            // Radius update (Moré 1978; scipy's update_tr_radius).
            let ratio = if predicted > 0.0 {
                actual_reduction / predicted
            } else {
                0.0
            };
            let mut delta_new = self.delta;
            if ratio < 0.25 {
                delta_new = 0.25 * step_h_norm;
            } else if ratio > 0.75 && step_h_norm > 0.95 * self.delta {
                delta_new *= 2.0;
            }
            let step_norm = norm(&self.step);
            let threshold = self.xtol * (self.xtol + x_norm);
            self.status = step_status(
                actual_reduction,
                self.cost,
                ratio,
                self.ftol,
                step_norm,
                threshold,
            );
            if self.status.is_some() {
                break;
            }
            if delta_new > 0.0 {
                self.alpha *= self.delta / delta_new;
            }
            self.delta = delta_new;
        }
        if actual_reduction > 0.0 {
            std::mem::swap(&mut self.x, &mut self.x_new);
            std::mem::swap(&mut self.lin.f_true, &mut self.f_new);
            self.cost = cost_new;
            self.update_jacobian(problem, false)?;
        }
        self.iteration += 1;
        self.check_optimality();
        Ok(())
    }

    pub(crate) fn into_report(self) -> Report {
        let n = self.n;
        let mut active_mask = vec![0i8; n];
        if self.bounded {
            find_active(&self.x, &self.lb, &self.ub, self.xtol, &mut active_mask);
        }
        let (nfev_jac, njev) = (self.lin.nfev_jac, self.lin.njev);
        let (residuals, jacobian) = self.lin.into_parts();
        Report {
            x: self.x,
            cost: self.cost,
            residuals,
            jacobian,
            optimality: self.g_norm,
            active_mask,
            nfev: self.nfev,
            nfev_jac,
            njev,
            iterations: self.iteration,
            status: self.status.unwrap_or(Status::MaxNfev {
                max_nfev: self.max_nfev,
            }),
            initial_cost: self.initial_cost,
            method: crate::Method::Trf,
        }
    }
}

/// Choose among the trust-region step cut back into the box, its reflection off the first
/// bound hit, and the constrained Cauchy step, whichever gives the lowest model value
/// (Branch, Coleman & Li 1999, sec. 3; scipy's `select_step`). All in hat space with
/// `x = d * x_hat`; writes the winner to `step` (original space) and `step_h`, returns the
/// predicted reduction.
#[allow(clippy::too_many_arguments)]
fn select_step(
    x: &[f64],
    lb: &[f64],
    ub: &[f64],
    d: &[f64],
    g_h: &[f64],
    svd: &Svd,
    delta: f64,
    theta: f64,
    p: &mut [f64],
    p_h: &mut [f64],
    sc: &mut Scratch,
    step: &mut [f64],
    step_h: &mut [f64],
) -> f64 {
    let n = x.len();
    let inside = (0..n).all(|i| {
        let xi = x[i] + p[i];
        xi >= lb[i] && xi <= ub[i]
    });
    if inside {
        step.copy_from_slice(p);
        step_h.copy_from_slice(p_h);
        return -evaluate_quadratic(svd, g_h, p_h);
    }
    let p_stride = step_size_to_bound(x, p, lb, ub, Some(&mut sc.hits));

    // Reflected direction: flip the components that hit a bound.
    for i in 0..n {
        sc.r_h[i] = if sc.hits[i] != 0 { -p_h[i] } else { p_h[i] };
        sc.r[i] = d[i] * sc.r_h[i];
    }
    // Cut the trust-region step back to the bound.
    for i in 0..n {
        p[i] *= p_stride;
        p_h[i] *= p_stride;
        sc.xb[i] = x[i] + p[i];
    }
    // The reflected ray leaves either the box or the trust region first.
    let to_tr = intersect_trust_region(p_h, &sc.r_h, delta);
    let to_bound = step_size_to_bound(&sc.xb, &sc.r, lb, ub, None);
    let r_stride = to_bound.min(to_tr);
    let (r_lo, r_hi) = if r_stride > 0.0 {
        let lo = (1.0 - theta) * p_stride / r_stride;
        let hi = if r_stride == to_bound {
            theta * to_bound
        } else {
            to_tr
        };
        (lo, hi)
    } else {
        (0.0, -1.0)
    };
    let r_value = if r_lo <= r_hi && r_hi.is_finite() {
        let (a, b, c) = quadratic_1d(svd, g_h, &sc.r_h, Some(p_h));
        let (t, val) = minimize_quadratic_1d(a, b, r_lo, r_hi, c);
        for i in 0..n {
            sc.r_h[i] = p_h[i] + t * sc.r_h[i];
            sc.r[i] = d[i] * sc.r_h[i];
        }
        val
    } else {
        f64::INFINITY
    };

    // Step back from the bound to stay strictly inside.
    for i in 0..n {
        p[i] *= theta;
        p_h[i] *= theta;
    }
    let p_value = evaluate_quadratic(svd, g_h, p_h);

    // Cauchy step: along -g_h, to the trust-region boundary or (theta times) the box.
    for i in 0..n {
        sc.ag_h[i] = -g_h[i];
        sc.ag[i] = d[i] * sc.ag_h[i];
    }
    let ag_norm = norm(&sc.ag_h);
    let to_tr = if ag_norm > 0.0 { delta / ag_norm } else { 0.0 };
    let to_bound = step_size_to_bound(x, &sc.ag, lb, ub, None);
    let ag_stride = if to_bound < to_tr {
        theta * to_bound
    } else {
        to_tr
    };
    let (a, b, _) = quadratic_1d(svd, g_h, &sc.ag_h, None);
    let (t, ag_value) = minimize_quadratic_1d(a, b, 0.0, ag_stride, 0.0);
    for i in 0..n {
        sc.ag_h[i] *= t;
        sc.ag[i] *= t;
    }

    if p_value < r_value && p_value < ag_value {
        step.copy_from_slice(p);
        step_h.copy_from_slice(p_h);
        -p_value
    } else if r_value < p_value && r_value < ag_value {
        step.copy_from_slice(&sc.r);
        step_h.copy_from_slice(&sc.r_h);
        -r_value
    } else {
        step.copy_from_slice(&sc.ag);
        step_h.copy_from_slice(&sc.ag_h);
        -ag_value
    }
}

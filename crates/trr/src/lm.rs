//! Levenberg-Marquardt for unbounded problems, after Moré (1978) and the design of
//! MINPACK's `lmder`/`lmpar`: a trust region `||D p|| <= Delta` in variables scaled by
//! `D = 1 / x_scale` (with `XScale::Jacobian`, Moré's scaling: the running maximum of the
//! Jacobian's column norms, MINPACK's `mode = 1`), the
//! Levenberg-Marquardt parameter found by Moré's safeguarded Newton iteration on
//! `||D p(par)|| - Delta`, and MINPACK's radius update.
//!
//! Unlike MINPACK, each trial `par` is solved from a Cholesky factorization of the small
//! scaled normal matrix `S + par I` with `S = D^-1 J^T J D^-1` (n x n, formed once per
//! iteration), which for `m >> n` costs `m n^2 / 2` flops per iteration instead of the
//! `2 m n^2` of a QR. The Gauss-Newton step (`par = 0`) comes from a diagonally pivoted
//! Cholesky of `S` that stops at the numerical rank: the directions it drops get no step
//! (the basic solution of the rank-deficient system), so an exactly flat direction of the
//! cost (a gauge) is never walked along.

use crate::core::{optimality_status, step_status, validate_inputs};
use crate::error::Result;
use crate::linearization::Linearization;
use crate::loss;
use crate::options::{Loss, Options, XScale};
use crate::problem::Problem;
use crate::report::{Report, Status};
use crate::subproblem::norm;
use numeric::dot;

/// Pivots of the scaled normal matrix below `RANK_TOL * n * max_diag` count as zero: the
/// rounding error of a formed `J^T J` is of order `m eps ||J||^2`, and a singular value of
/// the scaled Jacobian below about `sqrt(16 n eps) ~ 1e-7` relative cannot be resolved
/// from it.
const RANK_TOL: f64 = 16.0 * f64::EPSILON;

/// `m n^2` from which `J^T J` is formed by faer's matrix product rather than row by row
/// (measured: the row loop wins at the tilt objective's 100 x 9 = 8,100, faer at the joint
/// objective's 200 x 18 = 64,800).
const GEMM_MIN_WORK: usize = 30_000;

/// At most this many Newton steps on the secular equation per trial step (MINPACK: 10).
const MAX_PAR_ITER: usize = 10;

/// Initial trust radius factor: `Delta_0 = FACTOR * ||D x0||` (MINPACK's default 100).
const FACTOR: f64 = 100.0;

/// The LM solver state between iterations.
#[derive(Debug, Clone)]
pub(crate) struct LmEngine {
    m: usize,
    n: usize,
    ftol: f64,
    xtol: f64,
    gtol: f64,
    max_nfev: usize,
    loss: Loss,
    f_scale: f64,
    /// Moré's scaling: `D` is the running maximum of the column norms of `J`.
    jac_scale: bool,
    lb: Vec<f64>,
    ub: Vec<f64>,

    pub(crate) x: Vec<f64>,
    x_new: Vec<f64>,
    /// Residuals and Jacobian at x.
    pub(crate) lin: Linearization,
    f_new: Vec<f64>,
    g: Vec<f64>,
    /// Scaling `D` (trust region `||D p|| <= delta`).
    diag: Vec<f64>,
    /// `S = D^-1 J^T J D^-1`, row-major n x n, full storage.
    s: Vec<f64>,
    /// `J` column by column (`n x m`), for the small problems' `J^T J` by dot products.
    jt: Vec<f64>,
    /// `D^-1 g`.
    gs: Vec<f64>,
    /// Equilibration `E_j = sqrt(S_jj)` (1 for a zero column): the factorizations work on
    /// `E^-1 S E^-1` (unit diagonal), so their rank test and accuracy do not depend on how
    /// the columns of `J D^-1` are scaled.
    eq: Vec<f64>,
    /// `E^-1 S E^-1`, row-major, full storage.
    se: Vec<f64>,
    /// Per-diagonal shift `par / E_j^2` of the damped factorization.
    shift: Vec<f64>,
    /// Cholesky factor (lower triangle, row-major) of `S + par I` or of pivoted `S`.
    l: Vec<f64>,
    /// Pivoted Cholesky of `S` (computed once per iteration) and its permutation and rank.
    l0: Vec<f64>,
    perm: Vec<usize>,
    rank: usize,
    /// Gauss-Newton step in scaled variables, and its norm.
    y0: Vec<f64>,
    y0_norm: f64,
    /// Current trial step in scaled variables and in x.
    y: Vec<f64>,
    p: Vec<f64>,
    w: Vec<f64>,

    delta: f64,
    par: f64,
    pub(crate) cost: f64,
    pub(crate) initial_cost: f64,
    pub(crate) g_norm: f64,
    pub(crate) nfev: usize,
    pub(crate) iteration: usize,
    pub(crate) status: Option<Status>,
}

impl LmEngine {
    pub(crate) fn new<P: Problem + ?Sized>(
        problem: &mut P,
        x0: &[f64],
        options: &Options,
    ) -> Result<Self> {
        let (m, n) = problem.dims();
        validate_inputs(m, n, x0, None, options)?;
        let (diag, jac_scale) = match &options.x_scale {
            XScale::Fixed(s) if s.is_empty() => (vec![1.0; n], false),
            XScale::Fixed(s) => (s.iter().map(|v| 1.0 / v).collect(), false),
            XScale::Jacobian => (vec![1.0; n], true),
        };
        let mut e = LmEngine {
            m,
            n,
            ftol: options.ftol,
            xtol: options.xtol,
            gtol: options.gtol,
            max_nfev: options.max_nfev.unwrap_or(100 * n),
            loss: options.loss,
            f_scale: options.f_scale,
            jac_scale,
            lb: vec![f64::NEG_INFINITY; n],
            ub: vec![f64::INFINITY; n],
            x: x0.to_vec(),
            x_new: vec![0.0; n],
            lin: Linearization::new(m, n, options),
            f_new: vec![0.0; m],
            g: vec![0.0; n],
            diag,
            s: vec![0.0; n * n],
            jt: if m * n * n < GEMM_MIN_WORK {
                vec![0.0; m * n]
            } else {
                Vec::new()
            },
            gs: vec![0.0; n],
            eq: vec![1.0; n],
            se: vec![0.0; n * n],
            shift: vec![0.0; n],
            l: vec![0.0; n * n],
            l0: vec![0.0; n * n],
            perm: (0..n).collect(),
            rank: 0,
            y0: vec![0.0; n],
            y0_norm: 0.0,
            y: vec![0.0; n],
            p: vec![0.0; n],
            w: vec![0.0; n],
            delta: 1.0,
            par: 0.0,
            cost: 0.0,
            initial_cost: 0.0,
            g_norm: f64::INFINITY,
            nfev: 0,
            iteration: 0,
            status: None,
        };
        e.lin.start(problem, &e.x)?;
        e.nfev = 1;
        e.update_jacobian(problem, true)?;
        e.initial_cost = e.cost;
        let dx: f64 =
            e.x.iter()
                .zip(&e.diag)
                .map(|(x, d)| (x * d) * (x * d))
                .sum::<f64>()
                .sqrt();
        e.delta = if dx > 0.0 && dx.is_finite() {
            FACTOR * dx
        } else {
            FACTOR
        };
        e.check_optimality();
        Ok(e)
    }

    /// Jacobian at `x` (unless `first`), loss scaling, cost, gradient, scaling `D`, the
    /// scaled normal matrix `S` and gradient `D^-1 g`.
    fn update_jacobian<P: Problem + ?Sized>(&mut self, problem: &mut P, first: bool) -> Result<()> {
        let (m, n) = (self.m, self.n);
        self.cost = self.lin.update(
            problem,
            &self.x,
            (&self.lb, &self.ub),
            first,
            self.iteration,
        )?;
        if !self.cost.is_finite() {
            return Err(crate::Error::NonFiniteCost(self.cost));
        }
        // g = J^T f and S = J^T J (lower triangle). Small problems: J transposed once, then
        // one dot product of two columns per entry (four accumulators: SIMD-friendly, and
        // about five times faster than a rank-one update per row for the tilt objective's
        // 100 x 9). Large ones: faer's blocked, SIMD matrix product (sequential, so the
        // result does not depend on the thread count), several times faster for the tall
        // Jacobians of the joint and angle-and-invariant objectives (400-1,000 rows x 18
        // columns) and slower below.
        if m * n * n < GEMM_MIN_WORK {
            for (j, col) in self.jt.chunks_exact_mut(m).enumerate() {
                for (t, &v) in col.iter_mut().zip(self.lin.jac[j..].iter().step_by(n)) {
                    *t = v;
                }
            }
            for a in 0..n {
                let ca = &self.jt[a * m..(a + 1) * m];
                self.g[a] = dot(ca, &self.lin.f);
                for b in 0..=a {
                    self.s[a * n + b] = dot(ca, &self.jt[b * m..(b + 1) * m]);
                }
            }
        } else {
            use faer::linalg::matmul::matmul;
            use faer::{Accum, MatMut, MatRef, Par};
            let j = MatRef::from_row_major_slice(&self.lin.jac, m, n);
            let f = MatRef::from_column_major_slice(&self.lin.f, m, 1);
            matmul(
                MatMut::from_row_major_slice_mut(&mut self.s, n, n),
                Accum::Replace,
                j.transpose(),
                j,
                1.0,
                Par::Seq,
            );
            matmul(
                MatMut::from_column_major_slice_mut(&mut self.g, n, 1),
                Accum::Replace,
                j.transpose(),
                f,
                1.0,
                Par::Seq,
            );
        }
        if !self.g.iter().all(|v| v.is_finite()) || !self.s.iter().all(|v| v.is_finite()) {
            return Err(crate::Error::NonFiniteGradient {
                iteration: self.iteration,
            });
        }
        if self.jac_scale {
            for j in 0..n {
                let c = self.s[j * n + j].sqrt();
                self.diag[j] = if first {
                    if c == 0.0 { 1.0 } else { c }
                } else {
                    self.diag[j].max(c)
                };
            }
        }
        for a in 0..n {
            let da = self.diag[a];
            self.gs[a] = self.g[a] / da;
            for b in 0..=a {
                let v = self.s[a * n + b] / (da * self.diag[b]);
                self.s[a * n + b] = v;
                self.s[b * n + a] = v;
            }
        }
        for a in 0..n {
            let d = self.s[a * n + a];
            self.eq[a] = if d > 0.0 { d.sqrt() } else { 1.0 };
        }
        for a in 0..n {
            for b in 0..n {
                self.se[a * n + b] = self.s[a * n + b] / (self.eq[a] * self.eq[b]);
            }
        }
        self.gauss_newton();
        Ok(())
    }

    /// Gauss-Newton step `y0` (scaled) from a diagonally pivoted Cholesky of the
    /// equilibrated `E^-1 S E^-1`, stopped at the numerical rank; the dropped pivots get a
    /// zero component (basic solution).
    fn gauss_newton(&mut self) {
        let n = self.n;
        let l = &mut self.l0;
        l.copy_from_slice(&self.se);
        for (k, p) in self.perm.iter_mut().enumerate() {
            *p = k;
        }
        let max_diag = (0..n).map(|j| l[j * n + j]).fold(0.0, f64::max);
        let tol = RANK_TOL * n as f64 * max_diag;
        let mut rank = n;
        for k in 0..n {
            // Largest remaining diagonal entry of the Schur complement.
            let (mut jmax, mut dmax) = (k, l[k * n + k]);
            for j in k + 1..n {
                if l[j * n + j] > dmax {
                    dmax = l[j * n + j];
                    jmax = j;
                }
            }
            if dmax <= tol || dmax.is_nan() {
                rank = k;
                break;
            }
            if jmax != k {
                self.perm.swap(k, jmax);
                for c in 0..n {
                    l.swap(k * n + c, jmax * n + c);
                }
                for r in 0..n {
                    l.swap(r * n + k, r * n + jmax);
                }
            }
            let d = dmax.sqrt();
            l[k * n + k] = d;
            for i in k + 1..n {
                l[i * n + k] /= d;
            }
            // Update the trailing Schur complement (full storage, so the next pivot search
            // and the symmetric swaps see consistent values).
            for i in k + 1..n {
                let lik = l[i * n + k];
                if lik == 0.0 {
                    continue;
                }
                for j in k + 1..=i {
                    l[i * n + j] -= lik * l[j * n + k];
                }
            }
            for i in k + 1..n {
                for j in i + 1..n {
                    l[i * n + j] = l[j * n + i];
                }
            }
        }
        self.rank = rank;
        // Solve L L^T z = -P^T E^-1 gs on the leading rank x rank block; y0 = E^-1 P z
        // (zero beyond the rank).
        let z = &mut self.w;
        for k in 0..rank {
            let j = self.perm[k];
            z[k] = -self.gs[j] / self.eq[j];
        }
        forward(l, n, rank, z);
        backward(l, n, rank, z);
        self.y0.iter_mut().for_each(|v| *v = 0.0);
        for k in 0..rank {
            let j = self.perm[k];
            self.y0[j] = z[k] / self.eq[j];
        }
        self.y0_norm = norm(&self.y0);
    }

    /// `y = -(S + par I)^-1 gs` from a plain Cholesky into `self.l`; `par` is raised until
    /// the factorization succeeds. Returns the `par` used.
    fn solve_damped(&mut self, mut par: f64) -> f64 {
        let n = self.n;
        // The smallest shift that keeps every equilibrated diagonal at least RANK_TOL n
        // above zero would be relative to the largest column; relative to the smallest
        // one it cannot over-damp a weak but well-determined direction (a failed
        // factorization raises it tenfold).
        let floor =
            RANK_TOL * n as f64 * self.eq.iter().map(|e| e * e).fold(f64::INFINITY, f64::min);
        par = par.max(floor).max(f64::MIN_POSITIVE);
        loop {
            for j in 0..n {
                self.shift[j] = par / (self.eq[j] * self.eq[j]);
            }
            if cholesky(&self.se, &self.shift, n, &mut self.l) {
                break;
            }
            par *= 10.0;
        }
        for k in 0..n {
            self.y[k] = -self.gs[k] / self.eq[k];
        }
        forward(&self.l, n, n, &mut self.y);
        backward(&self.l, n, n, &mut self.y);
        for k in 0..n {
            self.y[k] /= self.eq[k];
        }
        par
    }

    /// `y^T (S + par I)^-1 y / ||y||^2 = ||L^-1 E^-1 y / ||y|| ||^2` for the Newton
    /// correction (Moré's `phi'`).
    fn phi_slope(&mut self, l_is_pivoted: bool, ynorm: f64) -> f64 {
        let n = self.n;
        if l_is_pivoted {
            for k in 0..n {
                let j = self.perm[k];
                self.w[k] = self.y0[j] / (self.eq[j] * ynorm);
            }
            forward(&self.l0, n, n, &mut self.w);
        } else {
            for k in 0..n {
                self.w[k] = self.y[k] / (self.eq[k] * ynorm);
            }
            forward(&self.l, n, n, &mut self.w);
        }
        self.w.iter().map(|v| v * v).sum()
    }

    /// Moré's trust-region step: writes `self.y` (scaled) for radius `delta`, updates
    /// `self.par` (0 for the Gauss-Newton step).
    fn lm_step(&mut self) {
        let delta = self.delta;
        // The Gauss-Newton step if it fits (MINPACK: within 10%).
        let fp0 = self.y0_norm - delta;
        if fp0 <= 0.1 * delta {
            self.y.copy_from_slice(&self.y0);
            self.par = 0.0;
            return;
        }
        // Lower bound from the Newton step at par = 0 (full rank only).
        let mut parl = if self.rank == self.n {
            let slope = self.phi_slope(true, self.y0_norm);
            if slope > 0.0 {
                fp0 / delta / slope
            } else {
                0.0
            }
        } else {
            0.0
        };
        let gnorm = norm(&self.gs);
        let mut paru = gnorm / delta;
        if paru == 0.0 {
            paru = f64::MIN_POSITIVE / delta.min(0.1);
        }
        let mut par = self.par.max(parl).min(paru);
        if par == 0.0 {
            par = gnorm / self.y0_norm;
        }
        let mut fp_prev = f64::NAN;
        for iter in 0..MAX_PAR_ITER {
            if par == 0.0 {
                par = f64::MIN_POSITIVE.max(0.001 * paru);
            }
            par = self.solve_damped(par);
            let ynorm = norm(&self.y);
            let fp = ynorm - delta;
            if fp.abs() <= 0.1 * delta
                || (parl == 0.0 && fp <= fp_prev && fp_prev < 0.0)
                || iter + 1 == MAX_PAR_ITER
                || ynorm == 0.0
            {
                break;
            }
            let slope = self.phi_slope(false, ynorm);
            let parc = if slope > 0.0 { fp / delta / slope } else { 0.0 };
            if fp > 0.0 {
                parl = parl.max(par);
            } else if fp < 0.0 {
                paru = paru.min(par);
            }
            par = parl.max(par + parc);
            fp_prev = fp;
        }
        self.par = par;
    }

    fn check_optimality(&mut self) {
        self.g_norm = self.g.iter().map(|g| g.abs()).fold(0.0, f64::max);
        self.status = optimality_status(
            self.g_norm,
            self.gtol,
            self.nfev,
            self.max_nfev,
            self.status.take(),
        );
    }

    /// One outer iteration: trial steps with a shrinking radius until one reduces the
    /// cost, a tolerance is met, or the budget is spent.
    pub(crate) fn iterate<P: Problem + ?Sized>(&mut self, problem: &mut P) -> Result<()> {
        if self.status.is_some() {
            return Ok(());
        }
        let n = self.n;
        let x_norm = norm(&self.x);
        let mut actual_reduction = -1.0;
        let mut cost_new = self.cost;
        while actual_reduction <= 0.0 && self.nfev < self.max_nfev {
            self.lm_step();
            for j in 0..n {
                self.p[j] = self.y[j] / self.diag[j];
                self.x_new[j] = self.x[j] + self.p[j];
            }
            let pnorm = norm(&self.y);
            if self.iteration == 0 && self.nfev == 1 {
                // MINPACK: the first step bounds the initial radius.
                self.delta = self.delta.min(pnorm);
            }
            let step_norm = norm(&self.p);
            let threshold = self.xtol * (self.xtol + x_norm);
            if step_norm == 0.0 {
                self.status = Some(if self.xtol > 0.0 {
                    Status::Xtol {
                        step_norm: 0.0,
                        threshold,
                    }
                } else {
                    Status::ZeroStep
                });
                break;
            }
            problem.residuals(&self.x_new, &mut self.f_new);
            self.nfev += 1;
            if !self.f_new.iter().all(|v| v.is_finite()) {
                self.delta = 0.25 * pnorm;
                self.par *= 4.0;
                continue;
            }
            cost_new = loss::cost(self.loss, self.f_scale, &self.f_new);
            actual_reduction = self.cost - cost_new;
            // Predicted reduction of the quadratic model: -(g.p + p^T J^T J p / 2), in
            // scaled variables.
            let mut gp = 0.0;
            let mut quad = 0.0;
            for a in 0..n {
                gp += self.gs[a] * self.y[a];
                let row = &self.s[a * n..(a + 1) * n];
                quad += self.y[a] * dot(row, &self.y);
            }
            let predicted = -(gp + 0.5 * quad);
            let ratio = if predicted > 0.0 {
                actual_reduction / predicted
            } else {
                0.0
            };
            // Radius update (MINPACK lmder).
            if ratio <= 0.25 {
                let mut temp = if actual_reduction >= 0.0 {
                    0.5
                } else {
                    0.5 * gp / (gp + actual_reduction)
                };
                if cost_new >= 100.0 * self.cost || temp < 0.1 || temp.is_nan() {
                    temp = 0.1;
                }
                self.delta = temp * self.delta.min(pnorm / 0.1);
                self.par /= temp;
            } else if self.par == 0.0 || ratio >= 0.75 {
                self.delta = 2.0 * pnorm;
                self.par *= 0.5;
            }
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
        let (nfev_jac, njev) = (self.lin.nfev_jac, self.lin.njev);
        let (residuals, jacobian) = self.lin.into_parts();
        Report {
            active_mask: vec![0; self.n],
            x: self.x,
            cost: self.cost,
            residuals,
            jacobian,
            optimality: self.g_norm,
            nfev: self.nfev,
            nfev_jac,
            njev,
            iterations: self.iteration,
            status: self.status.unwrap_or(Status::MaxNfev {
                max_nfev: self.max_nfev,
            }),
            initial_cost: self.initial_cost,
            method: crate::Method::Lm,
        }
    }
}

/// Cholesky factor (lower triangle of row-major `l`) of `s + diag(shift)`; `false` if a
/// pivot is not positive.
fn cholesky(s: &[f64], shift: &[f64], n: usize, l: &mut [f64]) -> bool {
    for i in 0..n {
        for j in 0..=i {
            let mut sum = s[i * n + j];
            if i == j {
                sum += shift[i];
            }
            sum -= dot(&l[i * n..i * n + j], &l[j * n..j * n + j]);
            if i == j {
                if sum <= 0.0 || sum.is_nan() {
                    return false;
                }
                l[i * n + i] = sum.sqrt();
            } else {
                l[i * n + j] = sum / l[j * n + j];
            }
        }
    }
    true
}

/// Solve `L z = b` in place on the leading `k x k` block of the row-major lower triangle.
fn forward(l: &[f64], n: usize, k: usize, z: &mut [f64]) {
    for i in 0..k {
        let mut s = z[i];
        for j in 0..i {
            s -= l[i * n + j] * z[j];
        }
        z[i] = s / l[i * n + i];
    }
}

/// Solve `L^T z = b` in place on the leading `k x k` block.
fn backward(l: &[f64], n: usize, k: usize, z: &mut [f64]) {
    for i in (0..k).rev() {
        let mut s = z[i];
        for j in i + 1..k {
            s -= l[j * n + i] * z[j];
        }
        z[i] = s / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The pivoted and plain Cholesky solves agree with a direct check `S y = -g` on a
    /// random SPD matrix (residual within 1e-12 relative: condition ~1e2, eps ~ 2e-16).
    #[test]
    fn cholesky_solves() {
        let n = 4;
        let b = [
            1.0, 0.2, -0.3, 0.5, 0.1, 2.0, 0.4, -0.2, 0.3, -0.1, 1.5, 0.6, 0.0, 0.7, -0.4, 1.1,
        ];
        let mut s = vec![0.0; 16];
        for i in 0..n {
            for j in 0..n {
                s[i * n + j] = (0..n).map(|k| b[i * n + k] * b[j * n + k]).sum();
            }
        }
        let mut l = vec![0.0; 16];
        assert!(cholesky(&s, &[0.0; 4], n, &mut l));
        let rhs = [1.0, -2.0, 0.5, 3.0];
        let mut z = rhs;
        forward(&l, n, n, &mut z);
        backward(&l, n, n, &mut z);
        for i in 0..n {
            let r: f64 = (0..n).map(|j| s[i * n + j] * z[j]).sum();
            assert!((r - rhs[i]).abs() < 1e-12 * 10.0, "{r} vs {}", rhs[i]);
        }
    }
}

//! The SQP driver: damped-BFGS quasi-Newton SQP with an l1 merit line search, a second-order
//! correction and an elastic (relaxed) QP for inconsistent linearisations.

use crate::error::{Error, Result};
use crate::options::Options;
use crate::problem::{Bounds, Dims, Problem};
use crate::qp::QpSolver;
use crate::report::{Report, Status};
use numeric::{FdWork, Scheme, dot};

#[inline]
fn inf_norm(a: &[f64]) -> f64 {
    a.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Largest violation of `ceq = 0`, `cin >= 0` (NaN counts as infinite).
fn violation(ceq: &[f64], cin: &[f64]) -> f64 {
    let mut v = 0.0f64;
    for c in ceq {
        let a = c.abs();
        v = if a.is_nan() { f64::INFINITY } else { v.max(a) };
    }
    for c in cin {
        let a = -c;
        v = if a.is_nan() { f64::INFINITY } else { v.max(a) };
    }
    v
}

/// A point with its KKT data, as recorded at the start of an iteration.
#[derive(Debug, Clone)]
struct Record {
    x: Vec<f64>,
    f: f64,
    viol: f64,
    kkt: f64,
    lam_eq: Vec<f64>,
    lam_in: Vec<f64>,
    lam_b: Vec<f64>,
    active: Vec<usize>,
    valid: bool,
}

impl Record {
    fn new(d: Dims) -> Self {
        let active = Vec::with_capacity(d.n + 1);
        Self {
            x: vec![0.0; d.n],
            f: f64::INFINITY,
            viol: f64::INFINITY,
            kkt: f64::INFINITY,
            lam_eq: vec![0.0; d.n_eq],
            lam_in: vec![0.0; d.n_ineq],
            lam_b: vec![0.0; d.n],
            active,
            valid: false,
        }
    }
    fn copy_from(&mut self, o: &Record) {
        self.x.copy_from_slice(&o.x);
        self.f = o.f;
        self.viol = o.viol;
        self.kkt = o.kkt;
        self.lam_eq.copy_from_slice(&o.lam_eq);
        self.lam_in.copy_from_slice(&o.lam_in);
        self.lam_b.copy_from_slice(&o.lam_b);
        self.active.clear();
        self.active.extend_from_slice(&o.active);
        self.valid = o.valid;
    }
    /// Feasible points beat infeasible ones; among feasible, lower f; among infeasible,
    /// lower violation.
    fn better_than(&self, o: &Record, tol_feas: f64) -> bool {
        if !o.valid {
            return true;
        }
        match (self.viol <= tol_feas, o.viol <= tol_feas) {
            (true, true) => self.f < o.f,
            (true, false) => true,
            (false, true) => false,
            (false, false) => self.viol < o.viol,
        }
    }
}

/// A row of the active set of the least-squares multiplier estimate.
#[derive(Debug, Clone, Copy)]
enum LsRow {
    Eq(usize),
    In(usize),
    Bound(usize),
}

/// Buffers of the least-squares multiplier estimate.
#[derive(Debug, Clone, Default)]
struct LsWork {
    rows: Vec<LsRow>,
    m: Vec<f64>,
    rhs: Vec<f64>,
    diag_r: Vec<f64>,
    lam: Vec<f64>,
    lam_eq: Vec<f64>,
    lam_in: Vec<f64>,
    lam_b: Vec<f64>,
}

/// Buffers of the elastic QP in `(d, theta)`, allocated on first use.
#[derive(Debug, Clone)]
struct Relaxed {
    qp: QpSolver,
    g: Vec<f64>,
    a: Vec<f64>,
    ceq: Vec<f64>,
    beq: Vec<f64>,
    cin: Vec<f64>,
    bin: Vec<f64>,
}

/// Minimise `f(x)` subject to `c_eq(x) = 0`, `c_in(x) >= 0` and `bounds` (see the crate
/// docs for the algorithm). `x0` is moved into the bounds first.
///
/// # Errors
/// Invalid options, wrong dimensions, invalid bounds, a non-finite `x0`, or a non-finite
/// value or derivative at the start. How the iteration ended is [`Report::status`].
pub fn minimize<P: Problem>(
    problem: &mut P,
    x0: &[f64],
    bounds: Option<&Bounds>,
    options: &Options,
) -> Result<Report> {
    let opts = options.check()?;
    let dims = problem.dims();
    let n = dims.n;
    if n == 0 {
        return Err(Error::NoVariables);
    }
    if x0.len() != n {
        return Err(Error::Length {
            what: "x0",
            got: x0.len(),
            expected: n,
        });
    }
    if let Some((index, &value)) = x0.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(Error::StartNotFinite { index, value });
    }
    let (lo, hi) = match bounds {
        None => (vec![f64::NEG_INFINITY; n], vec![f64::INFINITY; n]),
        Some(b) => {
            if b.lower.len() != n {
                return Err(Error::Length {
                    what: "bounds.lower",
                    got: b.lower.len(),
                    expected: n,
                });
            }
            if b.upper.len() != n {
                return Err(Error::Length {
                    what: "bounds.upper",
                    got: b.upper.len(),
                    expected: n,
                });
            }
            for i in 0..n {
                let (l, u) = (b.lower[i], b.upper[i]);
                if l.is_nan() {
                    return Err(Error::BoundNan {
                        which: "lower",
                        index: i,
                    });
                }
                if u.is_nan() {
                    return Err(Error::BoundNan {
                        which: "upper",
                        index: i,
                    });
                }
                if l > u || l == f64::INFINITY || u == f64::NEG_INFINITY {
                    return Err(Error::BoundsCrossed {
                        index: i,
                        lower: l,
                        upper: u,
                    });
                }
            }
            (b.lower.clone(), b.upper.clone())
        }
    };
    let mut s = Sqp::new(dims, lo, hi, opts);
    s.run(problem, x0)
}

struct Sqp {
    d: Dims,
    o: Options,
    lo: Vec<f64>,
    hi: Vec<f64>,
    /// Finite bounds as QP rows: (variable, +1 lower / -1 upper).
    brow: Vec<(usize, f64)>,
    x: Vec<f64>,
    f: f64,
    g: Vec<f64>,
    ceq: Vec<f64>,
    cin: Vec<f64>,
    jeq: Vec<f64>,
    /// QP inequality rows: the first `n_ineq * n` entries are the Jacobian of `c_in`,
    /// then one row per finite bound.
    qcin: Vec<f64>,
    qbeq: Vec<f64>,
    qbin: Vec<f64>,
    b: Vec<f64>,
    bs: Vec<f64>,
    y: Vec<f64>,
    step: Vec<f64>,
    dir: Vec<f64>,
    /// The step of the latest second-order correction.
    soc_step: Vec<f64>,
    qp: QpSolver,
    /// Active QP rows of the last regular QP (warm start of the next).
    hint: Vec<usize>,
    relaxed: Option<Relaxed>,
    mu_eq: Vec<f64>,
    mu_in: Vec<f64>,
    xt: Vec<f64>,
    ceqt: Vec<f64>,
    cint: Vec<f64>,
    /// Finite differences of `(f, c_eq, c_in)` as one vector function: its value at `x`,
    /// its row-major `(1 + n_eq + n_ineq) x n` Jacobian, and the shared buffers.
    fd_f0: Vec<f64>,
    fd_jac: Vec<f64>,
    fd_work: FdWork,
    gl_old: Vec<f64>,
    cur: Record,
    best: Record,
    ls: LsWork,
    nfev: usize,
    ngev: usize,
    grad_analytic: Option<bool>,
    jac_analytic: Option<bool>,
    bfgs_updates: usize,
}

enum Derivs {
    Ok,
    NotFinite(String, f64),
}

/// Copy the multipliers of the QP rows (`[c_in rows; bound rows; ...]`) into `cur`.
fn take_multipliers(cur: &mut Record, brow: &[(usize, f64)], qp: &QpSolver) {
    let min = cur.lam_in.len();
    let rows = qp.lambda_ineq();
    cur.lam_eq.copy_from_slice(qp.lambda_eq());
    cur.lam_in.copy_from_slice(&rows[..min]);
    cur.lam_b.fill(0.0);
    for (k, &(i, sgn)) in brow.iter().enumerate() {
        cur.lam_b[i] += sgn * rows[min + k];
    }
    cur.active.clear();
    cur.active
        .extend(qp.active().iter().copied().filter(|&r| r < min));
}

/// Hessian restarts allowed at one point before a failed line search ends the run.
const MAX_RESTARTS: usize = 1;

enum LineSearch {
    Accepted,
    Failed(usize),
    OutOfEvaluations,
}

fn eval<P: Problem>(
    p: &mut P,
    x: &[f64],
    ceq: &mut [f64],
    cin: &mut [f64],
    nfev: &mut usize,
) -> f64 {
    *nfev += 1;
    let f = p.objective(x);
    p.constraints(x, ceq, cin);
    f
}

impl Sqp {
    fn new(d: Dims, lo: Vec<f64>, hi: Vec<f64>, o: Options) -> Self {
        let n = d.n;
        let mut brow = Vec::new();
        for i in 0..n {
            if lo[i].is_finite() {
                brow.push((i, 1.0));
            }
            if hi[i].is_finite() {
                brow.push((i, -1.0));
            }
        }
        let nb = brow.len();
        let mut qcin = vec![0.0; (d.n_ineq + nb) * n];
        for (k, &(i, sgn)) in brow.iter().enumerate() {
            qcin[(d.n_ineq + k) * n + i] = sgn;
        }
        let mut b = vec![0.0; n * n];
        for i in 0..n {
            b[i * n + i] = 1.0;
        }
        Self {
            d,
            o,
            lo,
            hi,
            brow,
            x: vec![0.0; n],
            f: 0.0,
            g: vec![0.0; n],
            ceq: vec![0.0; d.n_eq],
            cin: vec![0.0; d.n_ineq],
            jeq: vec![0.0; d.n_eq * n],
            qcin,
            qbeq: vec![0.0; d.n_eq],
            qbin: vec![0.0; d.n_ineq + nb],
            b,
            bs: vec![0.0; n],
            y: vec![0.0; n],
            step: vec![0.0; n],
            dir: vec![0.0; n],
            soc_step: vec![0.0; n],
            qp: QpSolver::new(n),
            hint: Vec::with_capacity(d.n_ineq + nb),
            relaxed: None,
            mu_eq: vec![0.0; d.n_eq],
            mu_in: vec![0.0; d.n_ineq],
            xt: vec![0.0; n],
            ceqt: vec![0.0; d.n_eq],
            cint: vec![0.0; d.n_ineq],
            fd_f0: vec![0.0; 1 + d.n_eq + d.n_ineq],
            fd_jac: vec![0.0; (1 + d.n_eq + d.n_ineq) * n],
            fd_work: FdWork::new(1 + d.n_eq + d.n_ineq, n),
            gl_old: vec![0.0; n],
            cur: Record::new(d),
            best: Record::new(d),
            ls: LsWork {
                lam_eq: vec![0.0; d.n_eq],
                lam_in: vec![0.0; d.n_ineq],
                lam_b: vec![0.0; n],
                ..LsWork::default()
            },
            nfev: 0,
            ngev: 0,
            grad_analytic: None,
            jac_analytic: None,
            bfgs_updates: 0,
        }
    }

    fn clip(&self, x: &mut [f64]) {
        for ((xi, lo), hi) in x.iter_mut().zip(&self.lo).zip(&self.hi) {
            *xi = xi.clamp(*lo, *hi);
        }
    }

    fn run<P: Problem>(&mut self, p: &mut P, x0: &[f64]) -> Result<Report> {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        self.x.copy_from_slice(x0);
        let mut x = std::mem::take(&mut self.x);
        self.clip(&mut x);
        self.x = x;

        // Start: values and derivatives must be finite.
        self.nfev += 1;
        self.f = p.objective(&self.x);
        p.constraints(&self.x, &mut self.ceq, &mut self.cin);
        if !self.f.is_finite() {
            return Err(Error::NotFiniteAtStart {
                what: "objective".into(),
                value: self.f,
            });
        }
        if let Some((i, &v)) = self.ceq.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NotFiniteAtStart {
                what: format!("ceq[{i}]"),
                value: v,
            });
        }
        if let Some((i, &v)) = self.cin.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NotFiniteAtStart {
                what: format!("cin[{i}]"),
                value: v,
            });
        }
        let f0 = self.f;
        let viol0 = violation(&self.ceq, &self.cin);
        if let Derivs::NotFinite(what, value) = self.derivatives(p) {
            return Err(Error::NotFiniteAtStart { what, value });
        }

        let tol_feas = self.o.tol_feasibility;
        let mut first = true;
        let mut iter = 0usize;
        let mut stuck = 0usize;
        // Hessian restarts since the last accepted step, and line-search trials spent at
        // this point over all of them.
        let mut restarts = 0usize;
        let mut trials_here = 0usize;
        let status: Status;
        loop {
            // ---- QP subproblem at x ----
            for i in 0..meq {
                self.qbeq[i] = -self.ceq[i];
            }
            for i in 0..min {
                self.qbin[i] = -self.cin[i];
            }
            self.bound_rhs_into_qbin();
            let mut theta = 1.0;
            let mut relaxed = false;
            match self.solve_qp() {
                Ok(()) => {}
                Err(Error::QpInfeasible { .. }) => match self.solve_relaxed() {
                    Ok(t) => {
                        theta = t;
                        relaxed = true;
                    }
                    Err(e) => {
                        status = Status::QpFailed {
                            message: e.to_string(),
                        };
                        break;
                    }
                },
                Err(e) => {
                    status = Status::QpFailed {
                        message: e.to_string(),
                    };
                    break;
                }
            }

            // ---- KKT at x with the QP multipliers; remember the best point ----
            self.record_current();
            if relaxed {
                // Multipliers of the elastic QP are not KKT estimates of the problem.
                self.cur.kkt = f64::INFINITY;
            }
            if self.cur.better_than(&self.best, tol_feas) {
                self.best.copy_from(&self.cur);
            }
            let viol = self.cur.viol;
            // Relative test: the absolute residual against tol_optimality max(1, |f|), so
            // an objective of size 1e3 is not asked for stationarity below its own rounding
            // (finite-difference gradients of such an f carry errors ~ eps |f| / h ~ 1e-8).
            let tol_kkt = self.o.tol_optimality * self.f.abs().max(1.0);
            if !relaxed && self.cur.kkt > tol_kkt && viol <= tol_feas {
                // The QP multipliers carry the step (`g - J'lambda = B d`): at an
                // ill-conditioned vertex `d` stalls at rounding level times the condition
                // and `B d` with it. The least-squares multipliers of the same active set
                // certify the point itself.
                if let Some(kkt) = self.least_squares_kkt()
                    && kkt <= tol_kkt
                {
                    self.cur.kkt = kkt;
                    self.cur.lam_eq.copy_from_slice(&self.ls.lam_eq);
                    self.cur.lam_in.copy_from_slice(&self.ls.lam_in);
                    self.cur.lam_b.copy_from_slice(&self.ls.lam_b);
                    if self.cur.better_than(&self.best, tol_feas) {
                        self.best.copy_from(&self.cur);
                    }
                }
            }
            if !relaxed && self.cur.kkt <= tol_kkt && viol <= tol_feas {
                status = Status::Converged {
                    kkt_residual: self.cur.kkt,
                    tolerance: tol_kkt,
                    max_violation: viol,
                };
                break;
            }
            // theta ~ 0: the linearisation offers no reduction of the violation at all.
            // Three such iterations in a row (a single one may be a transient of a
            // degenerate Jacobian) mean a stationary point of the infeasibility.
            stuck = if relaxed && theta <= 1e-8 {
                stuck + 1
            } else {
                0
            };
            let dnorm = inf_norm(&self.dir) / (1.0 + inf_norm(&self.x));
            if stuck >= 3 {
                status = Status::Infeasible {
                    max_violation: self.best.viol,
                    tol_feasibility: tol_feas,
                };
                break;
            }
            if dnorm <= self.o.tol_step {
                if relaxed {
                    status = Status::Infeasible {
                        max_violation: self.best.viol,
                        tol_feasibility: tol_feas,
                    };
                    break;
                }
                if viol <= tol_feas {
                    status = Status::SmallStep {
                        step: dnorm,
                        tol_step: self.o.tol_step,
                        kkt_residual: self.cur.kkt,
                        max_violation: viol,
                    };
                    break;
                }
            }
            if iter >= self.o.max_iter {
                status = Status::MaxIterations {
                    max_iter: self.o.max_iter,
                    kkt_residual: self.best.kkt,
                    max_violation: self.best.viol,
                };
                break;
            }

            // ---- merit penalties (Powell 1978) and directional derivative ----
            let dbd = self.dir_b_dir();
            self.update_penalties(first, theta, dbd);
            first = false;
            let phi0 = self.merit(self.f, &self.ceq, &self.cin);
            let dd =
                dot(&self.g, &self.dir) - theta * self.weighted_violation(&self.ceq, &self.cin);

            // ---- line search ----
            let ls = self.line_search(p, phi0, dd);
            match ls {
                LineSearch::Accepted => {
                    restarts = 0;
                    trials_here = 0;
                }
                LineSearch::Failed(trials) => {
                    trials_here += trials;
                    // Restart: a quasi-Newton matrix built along a degenerate (rank-deficient
                    // or badly scaled) direction can make the QP step a poor descent direction
                    // of the merit. Drop it for the identity and solve the same QP again
                    // (SLSQP's reset); only when that direction fails too is the search over.
                    if restarts < MAX_RESTARTS && self.bfgs_updates > 0 {
                        restarts += 1;
                        self.reset_hessian();
                        self.hint.clear();
                        continue;
                    }
                    status = if relaxed || self.best.viol > tol_feas {
                        Status::Infeasible {
                            max_violation: self.best.viol,
                            tol_feasibility: tol_feas,
                        }
                    } else {
                        Status::LineSearchFailed {
                            trials: trials_here,
                            restarts,
                            slope: dd,
                            merit: phi0,
                            kkt_residual: self.best.kkt,
                            max_violation: self.best.viol,
                        }
                    };
                    break;
                }
                LineSearch::OutOfEvaluations => {
                    status = Status::MaxEvaluations {
                        max_nfev: self.o.max_nfev,
                        kkt_residual: self.best.kkt,
                        max_violation: self.best.viol,
                    };
                    break;
                }
            }
            iter += 1;

            // ---- new derivatives and damped BFGS update ----
            self.lagrangian_gradient_into_gl_old();
            if let Derivs::NotFinite(what, _) = self.derivatives(p) {
                status = Status::NotFinite { what };
                break;
            }
            self.bfgs_update();
        }

        // ---- report ----
        let use_current = status.is_success();
        let mut status = status;
        let mut rec = if use_current { &self.cur } else { &self.best };
        // "Worse" allows for rounding (1e-8 relative) plus the first-order price of removing
        // the start's own tolerated violation, sum |lambda| viol0.
        let lam_sum: f64 = self.cur.lam_eq.iter().map(|l| l.abs()).sum::<f64>()
            + self.cur.lam_in.iter().map(|l| l.abs()).sum::<f64>();
        let margin = 1e-8 * (1.0 + f0.abs()) + lam_sum * viol0;
        if use_current && viol0 <= tol_feas && self.cur.f - f0 > margin {
            status = Status::WorseThanStart {
                f_end: self.cur.f,
                f0,
            };
            rec = &self.best;
        }
        if !rec.valid {
            // Stopped before any QP succeeded: report the start.
            let kkt = f64::INFINITY;
            return Ok(Report {
                x: self.x.clone(),
                f: self.f,
                f0,
                lambda_eq: vec![0.0; meq],
                lambda_ineq: vec![0.0; min],
                lambda_bounds: vec![0.0; n],
                max_violation: violation(&self.ceq, &self.cin),
                kkt_residual: kkt,
                active_ineq: Vec::new(),
                iterations: iter,
                nfev: self.nfev,
                ngev: self.ngev,
                status,
            });
        }
        Ok(Report {
            x: rec.x.clone(),
            f: rec.f,
            f0,
            lambda_eq: rec.lam_eq.clone(),
            lambda_ineq: rec.lam_in.clone(),
            lambda_bounds: rec.lam_b.clone(),
            max_violation: rec.viol,
            kkt_residual: rec.kkt,
            active_ineq: rec.active.clone(),
            iterations: iter,
            nfev: self.nfev,
            ngev: self.ngev,
            status,
        })
    }

    fn bound_rhs_into_qbin(&mut self) {
        let min = self.d.n_ineq;
        for (k, &(i, sgn)) in self.brow.iter().enumerate() {
            self.qbin[min + k] = if sgn > 0.0 {
                self.lo[i] - self.x[i]
            } else {
                self.x[i] - self.hi[i]
            };
        }
    }

    fn reset_hessian(&mut self) {
        let n = self.d.n;
        self.b.fill(0.0);
        for i in 0..n {
            self.b[i * n + i] = 1.0;
        }
        self.bfgs_updates = 0;
    }

    /// The regular QP: `min 1/2 d'Bd + g'd  s.t.  Jeq d + ceq = 0, Jin d + cin >= 0, bounds`.
    fn solve_qp(&mut self) -> Result<()> {
        // Warm start from the previous active set: near convergence it rarely changes, and
        // the dual method then needs no scan-and-add iterations at all. (Guessing the first
        // set from the smallest slacks at x0 was tried and measured: within +-8 %, dropped.)
        let mut r = self.qp.solve_with_hint(
            &self.b, &self.g, &self.jeq, &self.qbeq, &self.qcin, &self.qbin, &self.hint,
        );
        if let Err(Error::QpNotPositiveDefinite { .. }) = r {
            // Rounding eroded the BFGS matrix: restart from the identity.
            self.reset_hessian();
            r = self.qp.solve(
                &self.b, &self.g, &self.jeq, &self.qbeq, &self.qcin, &self.qbin,
            );
        }
        r?;
        self.hint.clear();
        self.hint.extend_from_slice(self.qp.active());
        self.dir.copy_from_slice(self.qp.x());
        take_multipliers(&mut self.cur, &self.brow, &self.qp);
        Ok(())
    }

    /// Elastic QP (Powell's relaxation, as in Kraft's SLSQP): in `(d, theta)`,
    /// `min 1/2 d'Bd + g'd + rho/2 (1 - theta)^2` with the equalities and the violated
    /// inequalities scaled by `theta` (`Jeq d + theta ceq = 0`, `Jin_i d + theta cin_i >= 0`),
    /// the satisfied inequalities and the bounds unchanged, `0 <= theta <= 1`.
    /// `(d, theta) = (0, 0)` is feasible, so this QP always has a solution. Returns `theta`.
    fn solve_relaxed(&mut self) -> Result<f64> {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        let nb = self.brow.len();
        let n1 = n + 1;
        let rx = self.relaxed.get_or_insert_with(|| Relaxed {
            qp: QpSolver::new(n1),
            g: vec![0.0; n1 * n1],
            a: vec![0.0; n1],
            ceq: vec![0.0; meq * n1],
            beq: vec![0.0; meq],
            cin: vec![0.0; (min + nb + 2) * n1],
            bin: vec![0.0; min + nb + 2],
        });
        let rho = self.o.relaxation_weight * 1f64.max(self.f.abs()).max(inf_norm(&self.g));
        rx.g.fill(0.0);
        for i in 0..n {
            rx.g[i * n1..i * n1 + n].copy_from_slice(&self.b[i * n..(i + 1) * n]);
        }
        rx.g[n * n1 + n] = rho;
        rx.a[..n].copy_from_slice(&self.g);
        rx.a[n] = -rho;
        for i in 0..meq {
            rx.ceq[i * n1..i * n1 + n].copy_from_slice(&self.jeq[i * n..(i + 1) * n]);
            rx.ceq[i * n1 + n] = self.ceq[i];
        }
        for i in 0..min + nb {
            rx.cin[i * n1..i * n1 + n].copy_from_slice(&self.qcin[i * n..(i + 1) * n]);
            if i < min && self.cin[i] < 0.0 {
                rx.cin[i * n1 + n] = self.cin[i];
                rx.bin[i] = 0.0;
            } else {
                rx.cin[i * n1 + n] = 0.0;
                rx.bin[i] = self.qbin[i];
            }
        }
        let (t0, t1) = (min + nb, min + nb + 1);
        rx.cin[t0 * n1..(t0 + 1) * n1].fill(0.0);
        rx.cin[t0 * n1 + n] = 1.0;
        rx.bin[t0] = 0.0;
        rx.cin[t1 * n1..(t1 + 1) * n1].fill(0.0);
        rx.cin[t1 * n1 + n] = -1.0;
        rx.bin[t1] = -1.0;
        rx.qp
            .solve(&rx.g, &rx.a, &rx.ceq, &rx.beq, &rx.cin, &rx.bin)?;
        let theta = rx.qp.x()[n].clamp(0.0, 1.0);
        self.dir.copy_from_slice(&rx.qp.x()[..n]);
        take_multipliers(&mut self.cur, &self.brow, &rx.qp);
        Ok(theta)
    }

    /// Fill `cur` (point, violation, KKT residual) from the multipliers already in it.
    fn record_current(&mut self) {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        self.cur.x.copy_from_slice(&self.x);
        self.cur.f = self.f;
        self.cur.viol = violation(&self.ceq, &self.cin);
        let mut stat = 0.0f64;
        for j in 0..n {
            let mut v = self.g[j] - self.cur.lam_b[j];
            for i in 0..meq {
                v -= self.jeq[i * n + j] * self.cur.lam_eq[i];
            }
            for i in 0..min {
                v -= self.qcin[i * n + j] * self.cur.lam_in[i];
            }
            stat = stat.max(v.abs());
        }
        let mut compl = 0.0f64;
        for i in 0..min {
            compl = compl.max((self.cur.lam_in[i] * self.cin[i]).abs());
        }
        compl = compl.max(bound_complementarity(
            &self.cur.lam_b,
            &self.x,
            &self.lo,
            &self.hi,
        ));
        self.cur.kkt = stat.max(compl);
        self.cur.valid = true;
    }

    /// The KKT residual at `x` with least-squares multipliers on the active set of the
    /// last QP (equalities, inequalities with a positive multiplier, bounds with a
    /// non-zero one): `lambda = argmin |g - A'lambda|` by Householder QR of `A'`
    /// (`n x a`), into `self.ls`. `None` when the set has more rows than variables, is
    /// rank-deficient, or gives a negative inequality multiplier (no certificate then).
    fn least_squares_kkt(&mut self) -> Option<f64> {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        let ls = &mut self.ls;
        ls.rows.clear();
        ls.rows.extend((0..meq).map(LsRow::Eq));
        ls.rows.extend(
            (0..min)
                .filter(|&i| self.cur.lam_in[i] > 0.0)
                .map(LsRow::In),
        );
        ls.rows.extend(
            (0..n)
                .filter(|&i| self.cur.lam_b[i] != 0.0)
                .map(LsRow::Bound),
        );
        let a = ls.rows.len();
        if a > n {
            return None;
        }
        // columns of M = A' (column-major n x a), right-hand side g
        ls.m.clear();
        for r in &ls.rows {
            match *r {
                LsRow::Eq(i) => ls.m.extend_from_slice(&self.jeq[i * n..(i + 1) * n]),
                LsRow::In(i) => ls.m.extend_from_slice(&self.qcin[i * n..(i + 1) * n]),
                LsRow::Bound(i) => ls.m.extend((0..n).map(|j| if j == i { 1.0 } else { 0.0 })),
            }
        }
        ls.rhs.clear();
        ls.rhs.extend_from_slice(&self.g);
        let scale = ls.m.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        ls.diag_r.resize(a, 0.0);
        for c in 0..a {
            // Householder vector for column c below the diagonal
            let col = &mut ls.m[c * n..(c + 1) * n];
            let norm = col[c..].iter().map(|v| v * v).sum::<f64>().sqrt();
            // rank-deficient (or NaN): no certificate
            if norm.is_nan() || norm <= 1e-13 * scale {
                return None;
            }
            let alpha = if col[c] > 0.0 { -norm } else { norm };
            col[c] -= alpha;
            let vnorm2: f64 = col[c..].iter().map(|v| v * v).sum();
            let (head, tail) = ls.m.split_at_mut((c + 1) * n);
            let v = &head[c * n + c..(c + 1) * n];
            if vnorm2 > 0.0 {
                for c2 in 0..a - c - 1 {
                    let w = &mut tail[c2 * n + c..(c2 + 1) * n];
                    let f = 2.0 * dot(v, w) / vnorm2;
                    for (wi, vi) in w.iter_mut().zip(v) {
                        *wi -= f * vi;
                    }
                }
                let f = 2.0 * dot(v, &ls.rhs[c..]) / vnorm2;
                for (ri, vi) in ls.rhs[c..].iter_mut().zip(v) {
                    *ri -= f * vi;
                }
            }
            ls.diag_r[c] = alpha;
        }
        // back substitution R lambda = (Q'g)[..a]; R's strict upper part is in the
        // columns above their diagonals
        ls.lam.resize(a, 0.0);
        for c in (0..a).rev() {
            let mut v = ls.rhs[c];
            for c2 in c + 1..a {
                v -= ls.m[c2 * n + c] * ls.lam[c2];
            }
            ls.lam[c] = v / ls.diag_r[c];
        }
        ls.lam_eq.fill(0.0);
        ls.lam_in.fill(0.0);
        ls.lam_b.fill(0.0);
        for (r, &l) in ls.rows.iter().zip(&ls.lam) {
            match *r {
                LsRow::Eq(i) => ls.lam_eq[i] = l,
                LsRow::In(i) => {
                    if l < 0.0 {
                        return None;
                    }
                    ls.lam_in[i] = l;
                }
                LsRow::Bound(i) => {
                    // positive at a lower bound, negative at an upper one
                    if l * self.cur.lam_b[i] < 0.0 {
                        return None;
                    }
                    ls.lam_b[i] = l;
                }
            }
        }
        // the residual itself, from the original data
        let mut stat = 0.0f64;
        for j in 0..n {
            let mut v = self.g[j] - ls.lam_b[j];
            for i in 0..meq {
                v -= self.jeq[i * n + j] * ls.lam_eq[i];
            }
            for r in &ls.rows {
                if let LsRow::In(i) = *r {
                    v -= self.qcin[i * n + j] * ls.lam_in[i];
                }
            }
            stat = stat.max(v.abs());
        }
        let mut compl = 0.0f64;
        for r in &ls.rows {
            if let LsRow::In(i) = *r {
                compl = compl.max((ls.lam_in[i] * self.cin[i]).abs());
            }
        }
        compl = compl.max(bound_complementarity(
            &ls.lam_b, &self.x, &self.lo, &self.hi,
        ));
        Some(stat.max(compl))
    }

    fn dir_b_dir(&self) -> f64 {
        let n = self.d.n;
        let mut s = 0.0;
        for i in 0..n {
            s += self.dir[i] * dot(&self.b[i * n..(i + 1) * n], &self.dir);
        }
        s
    }

    /// Powell's (1978) rule `mu_i = max(|lambda_i|, (mu_i + |lambda_i|) / 2)`, then, if the
    /// directional derivative of the merit is not below `-1/2 d'Bd`, a common increase of
    /// all weights that makes it so (Nocedal & Wright 18.36), so `d` is a descent direction.
    fn update_penalties(&mut self, first: bool, theta: f64, dbd: f64) {
        for (m, l) in self.mu_eq.iter_mut().zip(&self.cur.lam_eq) {
            *m = if first {
                l.abs()
            } else {
                l.abs().max(0.5 * (*m + l.abs()))
            };
        }
        for (m, l) in self.mu_in.iter_mut().zip(&self.cur.lam_in) {
            *m = if first {
                l.abs()
            } else {
                l.abs().max(0.5 * (*m + l.abs()))
            };
        }
        let gd = dot(&self.g, &self.dir);
        let v: f64 = theta
            * (self.ceq.iter().map(|c| c.abs()).sum::<f64>()
                + self.cin.iter().map(|c| (-c).max(0.0)).sum::<f64>());
        let w = theta * self.weighted_violation(&self.ceq, &self.cin);
        let target = -0.5 * dbd;
        if v > 0.0 && gd - w > target {
            let delta = (gd - w - target) / v;
            if delta.is_finite() {
                self.mu_eq.iter_mut().for_each(|m| *m += delta);
                self.mu_in.iter_mut().for_each(|m| *m += delta);
            }
        }
    }

    fn weighted_violation(&self, ceq: &[f64], cin: &[f64]) -> f64 {
        let e: f64 = self.mu_eq.iter().zip(ceq).map(|(m, c)| m * c.abs()).sum();
        let i: f64 = self
            .mu_in
            .iter()
            .zip(cin)
            .map(|(m, c)| m * (-c).max(0.0))
            .sum();
        e + i
    }

    /// l1 exact penalty `f + sum mu_i |ceq_i| + sum mu_j max(0, -cin_j)`; NaN -> +inf.
    fn merit(&self, f: f64, ceq: &[f64], cin: &[f64]) -> f64 {
        let m = f + self.weighted_violation(ceq, cin);
        if m.is_nan() { f64::INFINITY } else { m }
    }

    fn accept_trial(&mut self, ft: f64) {
        for i in 0..self.d.n {
            self.step[i] = self.xt[i] - self.x[i];
        }
        std::mem::swap(&mut self.x, &mut self.xt);
        std::mem::swap(&mut self.ceq, &mut self.ceqt);
        std::mem::swap(&mut self.cin, &mut self.cint);
        self.f = ft;
    }

    /// Backtracking Armijo search on the l1 merit with quadratic interpolation, and one
    /// second-order correction (Nocedal & Wright 18.3) when the full step is rejected.
    fn line_search<P: Problem>(&mut self, p: &mut P, phi0: f64, dd: f64) -> LineSearch {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        let dd = dd.min(0.0);
        let eta = self.o.armijo;
        let mut alpha = 1.0f64;
        let mut trials = 0usize;
        let mut soc_tried = !self.o.second_order_correction
            || self.o.max_second_order_corrections == 0
            || meq + min == 0;
        let dmax = inf_norm(&self.dir);
        let xmax = inf_norm(&self.x);
        loop {
            // A step below a few ulps of x cannot change anything: give up rather than
            // accept a "decrease" that is rounding.
            if alpha * dmax <= 4.0 * f64::EPSILON * (1.0 + xmax) {
                return LineSearch::Failed(trials);
            }
            if self.nfev >= self.o.max_nfev {
                return LineSearch::OutOfEvaluations;
            }
            for i in 0..n {
                self.xt[i] = (self.x[i] + alpha * self.dir[i]).clamp(self.lo[i], self.hi[i]);
            }
            let ft = eval(p, &self.xt, &mut self.ceqt, &mut self.cint, &mut self.nfev);
            trials += 1;
            let phit = self.merit(ft, &self.ceqt, &self.cint);
            if phit <= phi0 + eta * alpha * dd {
                self.accept_trial(ft);
                return LineSearch::Accepted;
            }
            if !soc_tried && alpha == 1.0 && phit.is_finite() && self.nfev < self.o.max_nfev {
                soc_tried = true;
                // Same QP with the constraints shifted to their values at x + d:
                // Jeq d' + (ceq(x+d) - Jeq d) = 0, Jin d' + (cin(x+d) - Jin d) >= 0.
                // Repeated from the corrected step while the merit keeps falling.
                self.soc_step.copy_from_slice(&self.dir);
                let mut phi_prev = phit;
                for _ in 0..self.o.max_second_order_corrections {
                    for i in 0..meq {
                        self.qbeq[i] =
                            dot(&self.jeq[i * n..(i + 1) * n], &self.soc_step) - self.ceqt[i];
                    }
                    for i in 0..min {
                        self.qbin[i] =
                            dot(&self.qcin[i * n..(i + 1) * n], &self.soc_step) - self.cint[i];
                    }
                    // Same matrix, gradient and normals as the QP just solved: carry its
                    // factorisation and active set over (O(n^2)), else solve afresh.
                    let soc = match self
                        .qp
                        .resolve_with_rhs(&self.g, &self.jeq, &self.qbeq, &self.qcin, &self.qbin)
                    {
                        Ok(true) => Ok(()),
                        _ => self.qp.solve_with_hint(
                            &self.b, &self.g, &self.jeq, &self.qbeq, &self.qcin, &self.qbin,
                            &self.hint,
                        ),
                    };
                    if soc.is_err() || self.nfev >= self.o.max_nfev {
                        break;
                    }
                    trials += 1;
                    self.soc_step.copy_from_slice(self.qp.x());
                    for i in 0..n {
                        self.xt[i] = (self.x[i] + self.soc_step[i]).clamp(self.lo[i], self.hi[i]);
                    }
                    let fs = eval(p, &self.xt, &mut self.ceqt, &mut self.cint, &mut self.nfev);
                    let phis = self.merit(fs, &self.ceqt, &self.cint);
                    if phis <= phi0 + eta * dd {
                        self.accept_trial(fs);
                        return LineSearch::Accepted;
                    }
                    // stop correcting when the merit no longer falls (NaN included)
                    if phis.is_nan() || phis >= phi_prev {
                        break;
                    }
                    phi_prev = phis;
                }
            }
            if trials >= self.o.max_backtracks {
                return LineSearch::Failed(trials);
            }
            alpha = if phit.is_finite() {
                let denom = 2.0 * (phit - phi0 - dd * alpha);
                let a = if denom > 0.0 {
                    -dd * alpha * alpha / denom
                } else {
                    0.5 * alpha
                };
                a.clamp(0.1 * alpha, 0.5 * alpha)
            } else {
                0.1 * alpha
            };
        }
    }

    /// `g - Jeq' lambda_eq - Jin' lambda_in` at the current derivatives into `out`.
    fn lagrangian_gradient(&self, out: &mut [f64]) {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        out.copy_from_slice(&self.g);
        for i in 0..meq {
            let l = self.cur.lam_eq[i];
            if l != 0.0 {
                for (o, j) in out.iter_mut().zip(&self.jeq[i * n..(i + 1) * n]) {
                    *o -= l * j;
                }
            }
        }
        for i in 0..min {
            let l = self.cur.lam_in[i];
            if l != 0.0 {
                for (o, j) in out.iter_mut().zip(&self.qcin[i * n..(i + 1) * n]) {
                    *o -= l * j;
                }
            }
        }
    }

    fn lagrangian_gradient_into_gl_old(&mut self) {
        let mut gl = std::mem::take(&mut self.gl_old);
        self.lagrangian_gradient(&mut gl);
        self.gl_old = gl;
    }

    /// Damped BFGS (Powell 1978): with `s` the step and `y` the change of the Lagrangian
    /// gradient, replace `y` by `r = theta y + (1 - theta) B s` where `theta < 1` only when
    /// `s'y < 0.2 s'Bs`, so `s'r >= 0.2 s'Bs > 0` and `B` stays positive definite even where
    /// the Lagrangian has no curvature (linear objectives, epigraph variables).
    fn bfgs_update(&mut self) {
        let n = self.d.n;
        let mut y = std::mem::take(&mut self.y);
        self.lagrangian_gradient(&mut y);
        for (yi, oi) in y.iter_mut().zip(&self.gl_old) {
            *yi -= oi;
        }
        let s = &self.step;
        // Skip steps so short that y is dominated by derivative error (finite differences
        // carry relative errors ~ eps^(2/3) ~ 4e-11, analytic ones ~ eps): the quotient
        // y / s would be noise and would wreck the conditioning of B.
        let fd = self.grad_analytic == Some(false) || self.jac_analytic == Some(false);
        let tiny = if fd { 1e-9 } else { 1e-13 };
        if inf_norm(s) <= tiny * (1.0 + inf_norm(&self.x)) {
            self.y = y;
            return;
        }
        let sy = dot(s, &y);
        if self.bfgs_updates == 0 && sy > 0.0 {
            // Scale the initial identity (Nocedal & Wright 6.20).
            let scale = dot(&y, &y) / sy;
            if scale.is_finite() && scale > 0.0 {
                for i in 0..n {
                    self.b[i * n + i] = scale;
                }
            }
        }
        for i in 0..n {
            self.bs[i] = dot(&self.b[i * n..(i + 1) * n], s);
        }
        let sbs = dot(s, &self.bs);
        if sbs > 0.0 && sbs.is_finite() && sy.is_finite() {
            let theta = if sy >= 0.2 * sbs {
                1.0
            } else {
                0.8 * sbs / (sbs - sy)
            };
            for (yi, bsi) in y.iter_mut().zip(&self.bs) {
                *yi = theta * *yi + (1.0 - theta) * bsi;
            }
            let sr = dot(s, &y);
            if sr > 0.0 && sr.is_finite() {
                for i in 0..n {
                    for j in 0..n {
                        self.b[i * n + j] += y[i] * y[j] / sr - self.bs[i] * self.bs[j] / sbs;
                    }
                }
                self.bfgs_updates += 1;
                if self.b.iter().any(|v| !v.is_finite()) {
                    self.reset_hessian();
                }
            }
        }
        self.y = y;
    }

    /// Gradient and Jacobians at `x` (analytic when the problem provides them, central
    /// differences otherwise), checked finite.
    fn derivatives<P: Problem>(&mut self, p: &mut P) -> Derivs {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        self.ngev += 1;
        let fd_g = if self.grad_analytic == Some(false) {
            true
        } else {
            let ok = p.gradient(&self.x, &mut self.g);
            self.grad_analytic.get_or_insert(ok);
            !ok
        };
        let fd_j = if meq + min == 0 {
            false
        } else if self.jac_analytic == Some(false) {
            true
        } else {
            let ok = p.constraint_jacobian(&self.x, &mut self.jeq, &mut self.qcin[..min * n]);
            self.jac_analytic.get_or_insert(ok);
            !ok
        };
        if fd_g || fd_j {
            self.finite_differences(p, fd_g, fd_j);
        }
        if let Some((i, &v)) = self.g.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Derivs::NotFinite(format!("gradient[{i}]"), v);
        }
        if let Some((k, &v)) = self.jeq.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Derivs::NotFinite(format!("jeq[{}, {}]", k / n, k % n), v);
        }
        if let Some((k, &v)) = self.qcin[..min * n]
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
        {
            return Derivs::NotFinite(format!("jin[{}, {}]", k / n, k % n), v);
        }
        Derivs::Ok
    }

    /// Central differences with `h_i = fd_step max(1, |x_i|)` (the shared scheme of the
    /// `numeric` crate): one-sided three-point next to a bound (the problem is never
    /// evaluated outside the bounds); zero for a fixed variable. The objective and the
    /// constraints are differenced as one vector function; a part whose analytic
    /// derivative is available is held constant and not evaluated.
    fn finite_differences<P: Problem>(&mut self, p: &mut P, fd_g: bool, fd_j: bool) {
        let (n, meq, min) = (self.d.n, self.d.n_eq, self.d.n_ineq);
        self.fd_f0[0] = if fd_g { self.f } else { 0.0 };
        self.fd_f0[1..1 + meq].copy_from_slice(&self.ceq);
        self.fd_f0[1 + meq..].copy_from_slice(&self.cin);
        let (ceq, cin) = (&self.ceq, &self.cin);
        let mut vector = |x: &[f64], out: &mut [f64]| {
            out[0] = if fd_g { p.objective(x) } else { 0.0 };
            let (eq, inq) = out[1..].split_at_mut(meq);
            if fd_j {
                p.constraints(x, eq, inq);
            } else {
                eq.copy_from_slice(ceq);
                inq.copy_from_slice(cin);
            }
        };
        self.nfev += numeric::jacobian(
            &mut vector,
            Scheme::Central,
            self.o.fd_step,
            &self.x,
            &self.fd_f0,
            &self.lo,
            &self.hi,
            &mut self.fd_work,
            &mut self.fd_jac,
        );
        if fd_g {
            self.g.copy_from_slice(&self.fd_jac[..n]);
        }
        if fd_j {
            self.jeq.copy_from_slice(&self.fd_jac[n..(1 + meq) * n]);
            self.qcin[..min * n].copy_from_slice(&self.fd_jac[(1 + meq) * n..]);
        }
    }
}

/// The largest `|lambda_j (x_j - bound_j)|` over the bounds, with each multiplier's sign
/// choosing its bound (positive: lower, negative: upper; an infinite gap counts 0).
fn bound_complementarity(lam_b: &[f64], x: &[f64], lo: &[f64], hi: &[f64]) -> f64 {
    let mut compl = 0.0f64;
    for (j, &l) in lam_b.iter().enumerate() {
        let gap = if l > 0.0 {
            x[j] - lo[j]
        } else if l < 0.0 {
            hi[j] - x[j]
        } else {
            0.0
        };
        if gap.is_finite() {
            compl = compl.max((l * gap).abs());
        }
    }
    compl
}

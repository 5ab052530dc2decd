//! Goldfarb-Idnani dual active-set method (Goldfarb & Idnani 1983, Math. Prog. 27, 1-33).
//!
//! Notation follows the paper. With `G = L L'` and the active normals `N` (columns), keep a
//! QR factorisation `L^{-1} N = Q [R; 0]` through `J = L^{-T} Q` (so `J J' = G^{-1}`):
//! `J = [J1 J2]`, `J1` has `q` columns (q active constraints), `R` is `q x q` upper
//! triangular. For a violated constraint `n_p`, with `d = J' n_p`,
//!
//! * primal step direction `z = J2 d2` (the projection of the Newton step onto the null
//!   space of the active normals, in the `G` metric),
//! * dual step direction `r = R^{-1} d1` (how the active multipliers change per unit of
//!   the new multiplier).
//!
//! The full step `t2 = -s_p / z'n_p` makes `n_p` active; the partial step `t1 = min u_j/r_j`
//! (over active inequalities with `r_j > 0`) drops the constraint whose multiplier reaches
//! zero first. Both infinite: the QP is infeasible. Adding and dropping update `J` and `R`
//! by Givens rotations in `O(n^2)`, so each iteration costs `O(n^2 + m n)`.

use crate::dense::{axpy, dot, hypot};
use crate::error::{Error, Result};
use crate::qp::QpSolution;

/// A constraint is violated when its normalised residual `(n'x - b) / |n|` is below
/// `-VIOLATION_TOL * (1 + |x|_inf + |b|/|n|)`: a relative tolerance a few hundred ulps above
/// the rounding error of the dot product, so a constraint just made active is not re-added.
const VIOLATION_TOL: f64 = 1e-12;
/// `n_p` counts as linearly dependent on the active normals when the part of `J'n_p` outside
/// the active block is below this fraction of the whole: an angle of 1e-10 rad in the `G`
/// metric, beyond which `R` would have a condition number above 1e10.
const DEPENDENCE_TOL: f64 = 1e-10;
/// Entries of the dual direction `r` below this fraction of `max |r|` are rounding noise and
/// do not limit the partial step.
const DUAL_DIR_TOL: f64 = 1e-12;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// An equality: normal oriented towards the violation, never dropped.
    Equality,
    /// A violated inequality: the GI step proper.
    Inequality,
    /// A warm-start guess: made active with a step of either sign, nothing dropped.
    Hint,
}

/// Reusable Goldfarb-Idnani solver with preallocated buffers.
///
/// ```
/// use sqp::qp::QpSolver;
/// // min 1/2 (x0^2 + x1^2) - x0 - x1  s.t. x0 + x1 <= 1  ->  x = (1/2, 1/2)
/// let mut qp = QpSolver::new(2);
/// qp.solve(&[1.0, 0.0, 0.0, 1.0], &[-1.0, -1.0], &[], &[], &[-1.0, -1.0], &[-1.0]).unwrap();
/// assert!((qp.x()[0] - 0.5).abs() < 1e-14 && (qp.lambda_ineq()[0] - 0.5).abs() < 1e-14);
/// ```
#[derive(Debug, Clone)]
pub struct QpSolver {
    n: usize,
    /// Cholesky factor of G, row-major lower.
    l: Vec<f64>,
    /// J, column-major (column k at `k*n..k*n+n`).
    j: Vec<f64>,
    /// R, column-major upper triangular.
    r: Vec<f64>,
    x: Vec<f64>,
    z: Vec<f64>,
    d: Vec<f64>,
    rv: Vec<f64>,
    np: Vec<f64>,
    /// Multipliers of the active set (len q), in the order of `working`.
    u: Vec<f64>,
    /// Active constraint ids: `< m_eq` equality, else `m_eq + row` of Cin.
    working: Vec<usize>,
    eq_sign: Vec<f64>,
    norms: Vec<f64>,
    /// `|b_i| / |n_i|` per inequality row (scale of the violation tolerance).
    bscale: Vec<f64>,
    inv_norms: Vec<f64>,
    /// Cin transposed (column-major), so that `Cin x` is `n` contiguous axpys over `m`.
    ct: Vec<f64>,
    /// `Cin x - bin`.
    slack: Vec<f64>,
    is_active: Vec<bool>,
    lambda_eq: Vec<f64>,
    lambda_ineq: Vec<f64>,
    active: Vec<usize>,
    obj: f64,
    iterations: usize,
    max_iterations: Option<usize>,
    warm: bool,
    hint_work: Vec<usize>,
    /// The factorisation, active set and multipliers are those of a successful solve
    /// (what [`QpSolver::resolve_with_rhs`] starts from).
    state_valid: bool,
}

fn check_len(what: &'static str, got: usize, expected: usize) -> Result<()> {
    if got == expected {
        Ok(())
    } else {
        Err(Error::QpLength {
            what,
            got,
            expected,
        })
    }
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<()> {
    match v.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::QpNotFinite { what, index }),
    }
}

/// Givens rotation taking `(a, b)` to `(h, 0)`: returns `(c, s, h)`.
#[inline]
fn givens(a: f64, b: f64) -> (f64, f64, f64) {
    let h = hypot(a, b);
    if h == 0.0 {
        (1.0, 0.0, 0.0)
    } else {
        (a / h, b / h, h)
    }
}

impl QpSolver {
    /// A solver for `n` variables; buffers for the constraints grow on first use.
    pub fn new(n: usize) -> Self {
        let mut s = Self {
            n: 0,
            l: Vec::new(),
            j: Vec::new(),
            r: Vec::new(),
            x: Vec::new(),
            z: Vec::new(),
            d: Vec::new(),
            rv: Vec::new(),
            np: Vec::new(),
            u: Vec::new(),
            working: Vec::new(),
            eq_sign: Vec::new(),
            norms: Vec::new(),
            bscale: Vec::new(),
            inv_norms: Vec::new(),
            ct: Vec::new(),
            slack: Vec::new(),
            is_active: Vec::new(),
            lambda_eq: Vec::new(),
            lambda_ineq: Vec::new(),
            active: Vec::new(),
            obj: 0.0,
            iterations: 0,
            max_iterations: None,
            warm: false,
            hint_work: Vec::new(),
            state_valid: false,
        };
        s.resize(n);
        s
    }

    fn resize(&mut self, n: usize) {
        if self.n == n && self.l.len() == n * n {
            return;
        }
        self.n = n;
        self.l.resize(n * n, 0.0);
        self.j.resize(n * n, 0.0);
        self.r.resize(n * n, 0.0);
        for v in [
            &mut self.x,
            &mut self.z,
            &mut self.d,
            &mut self.rv,
            &mut self.np,
        ] {
            v.resize(n, 0.0);
        }
        self.u.reserve(n + 1);
        self.working.reserve(n + 1);
    }

    /// Cap on active-set changes (default `10 (n + m) + 100`; GI is finite in exact
    /// arithmetic, the cap only stops cycling caused by rounding).
    pub fn set_max_iterations(&mut self, cap: Option<usize>) {
        self.max_iterations = cap;
    }

    /// Minimiser of the last successful solve.
    pub fn x(&self) -> &[f64] {
        &self.x
    }
    /// Objective of the last successful solve.
    pub fn objective(&self) -> f64 {
        self.obj
    }
    /// Equality multipliers of the last successful solve.
    pub fn lambda_eq(&self) -> &[f64] {
        &self.lambda_eq
    }
    /// Inequality multipliers of the last successful solve (zero when inactive).
    pub fn lambda_ineq(&self) -> &[f64] {
        &self.lambda_ineq
    }
    /// Active inequality rows of the last successful solve.
    pub fn active(&self) -> &[usize] {
        &self.active
    }
    /// Iterations of the last solve.
    pub fn iterations(&self) -> usize {
        self.iterations
    }
    /// Copy of the last solution.
    pub fn solution(&self) -> QpSolution {
        QpSolution {
            x: self.x.clone(),
            obj: self.obj,
            lambda_eq: self.lambda_eq.clone(),
            lambda_ineq: self.lambda_ineq.clone(),
            active: self.active.clone(),
            iterations: self.iterations,
        }
    }

    /// Solve `min 1/2 x'Gx + a'x  s.t.  Ceq x = beq, Cin x >= bin` (see [`crate::qp`]).
    /// `n` is taken from `a.len()` (the buffers adapt).
    ///
    /// # Errors
    /// As [`crate::qp::solve`].
    pub fn solve(
        &mut self,
        g: &[f64],
        a: &[f64],
        ceq: &[f64],
        beq: &[f64],
        cin: &[f64],
        bin: &[f64],
    ) -> Result<()> {
        self.solve_with_hint(g, a, ceq, beq, cin, bin, &[])
    }

    /// As [`QpSolver::solve`], warm-started from a guess of the active inequality rows
    /// (typically the previous solution's [`QpSolver::active`] in an SQP loop).
    ///
    /// The hinted rows are first made active as if they were equalities; if all their
    /// multipliers come out non-negative this is a valid starting point of the dual method
    /// (the minimiser on a set of active constraints with dual-feasible multipliers) and the
    /// usual iteration continues from there, usually with nothing left to add. Otherwise
    /// the solver silently restarts cold. The result is the same QP solution either way.
    ///
    /// # Errors
    /// As [`crate::qp::solve`].
    #[allow(clippy::too_many_arguments)]
    pub fn solve_with_hint(
        &mut self,
        g: &[f64],
        a: &[f64],
        ceq: &[f64],
        beq: &[f64],
        cin: &[f64],
        bin: &[f64],
        hint: &[usize],
    ) -> Result<()> {
        let n = a.len();
        let meq = beq.len();
        let min = bin.len();
        check_len("G", g.len(), n * n)?;
        check_len("Ceq", ceq.len(), meq * n)?;
        check_len("Cin", cin.len(), min * n)?;
        check_finite("G", g)?;
        check_finite("a", a)?;
        check_finite("Ceq", ceq)?;
        check_finite("beq", beq)?;
        check_finite("Cin", cin)?;
        check_finite("bin", bin)?;
        self.state_valid = false;
        self.resize(n);
        self.factor(g)?;
        self.run(a, ceq, beq, cin, bin, hint)
    }

    /// Re-solve the QP of the last successful solve with new right-hand sides `beq`, `bin`
    /// (`g`, `a`, `Ceq` and `Cin` must be those of that solve): the minimiser on the same
    /// active set moves by `J1 R^-T delta` and its multipliers by `R^-1 R^-T delta`, where
    /// `delta` is the change of the active right-hand sides; if the multipliers stay
    /// non-negative, that is a dual-feasible start and the dual iteration continues from it
    /// (usually with nothing to add). `O(n^2)` instead of re-adding every active row, which
    /// is what a second-order correction of an SQP needs. Returns `false`, with the state
    /// unusable until the next [`QpSolver::solve`], when the active set does not carry
    /// over (a multiplier would turn negative, or there is no valid last solve); the caller
    /// then solves afresh.
    ///
    /// # Errors
    /// Wrong lengths, non-finite right-hand sides, or the errors of the dual iteration.
    #[allow(clippy::needless_range_loop)] // the active set, its multipliers and R by position
    pub fn resolve_with_rhs(
        &mut self,
        a: &[f64],
        ceq: &[f64],
        beq: &[f64],
        cin: &[f64],
        bin: &[f64],
    ) -> Result<bool> {
        let n = self.n;
        let (meq, min) = (beq.len(), bin.len());
        if !self.state_valid || meq != self.eq_sign.len() || min != self.is_active.len() {
            return Ok(false);
        }
        check_len("a", a.len(), n)?;
        check_len("Ceq", ceq.len(), meq * n)?;
        check_len("Cin", cin.len(), min * n)?;
        check_finite("beq", beq)?;
        check_finite("bin", bin)?;
        self.state_valid = false;
        self.warm = true;
        self.iterations = 0;
        let cap = self.max_iterations.unwrap_or(10 * (n + meq + min) + 100);
        let q = self.working.len();
        // w = R^-T delta by forward substitution (R column-major upper: R[k][i] at
        // r[i n + k]), with delta_i = b_i - n_i'x the residual of active row i at the
        // current x under the new right-hand side (an equality's normal and rhs carry the
        // sign it was added with).
        for i in 0..q {
            let id = self.working[i];
            let mut v = if id < meq {
                let sign = self.eq_sign[id];
                sign * (beq[id] - dot(&ceq[id * n..(id + 1) * n], &self.x))
            } else {
                let row = id - meq;
                bin[row] - dot(&cin[row * n..(row + 1) * n], &self.x)
            };
            for k in 0..i {
                v -= self.r[i * n + k] * self.rv[k];
            }
            self.rv[i] = v / self.r[i * n + i];
        }
        // dx = J1 w
        self.z.fill(0.0);
        for i in 0..q {
            axpy(self.rv[i], &self.j[i * n..(i + 1) * n], &mut self.z);
        }
        // du = R^-1 w (back substitution, in place)
        for i in (0..q).rev() {
            let mut v = self.rv[i];
            for k in i + 1..q {
                v -= self.r[k * n + i] * self.rv[k];
            }
            self.rv[i] = v / self.r[i * n + i];
        }
        let umax = self
            .u
            .iter()
            .zip(&self.rv)
            .fold(0.0f64, |m, (u, du)| m.max((u + du).abs()));
        let floor = -DUAL_DIR_TOL * (1.0 + umax);
        let working = &self.working;
        if (0..q).any(|i| working[i] >= meq && self.u[i] + self.rv[i] < floor) {
            return Ok(false);
        }
        for i in 0..q {
            let u = self.u[i] + self.rv[i];
            self.u[i] = if working[i] >= meq { u.max(0.0) } else { u };
        }
        for (x, dx) in self.x.iter_mut().zip(&self.z) {
            *x += dx;
        }
        self.bscale.clear();
        self.bscale.extend(
            self.norms
                .iter()
                .zip(bin)
                .map(|(nr, b)| if *nr > 0.0 { b.abs() / nr } else { 0.0 }),
        );
        self.add_until_feasible(cin, bin, meq, cap)?;
        self.finish(a, meq, min);
        self.state_valid = true;
        Ok(true)
    }

    /// Whether the last solve used its hint (`false` after a cold start or fallback).
    pub fn warm_started(&self) -> bool {
        self.warm
    }

    /// Cholesky `G = L L'` and `J = L^{-T}`.
    fn factor(&mut self, g: &[f64]) -> Result<()> {
        let n = self.n;
        let l = &mut self.l;
        for i in 0..n {
            for k in 0..=i {
                let mut s = g[i * n + k];
                for p in 0..k {
                    s -= l[i * n + p] * l[k * n + p];
                }
                if i == k {
                    // Relative pivot test: a pivot that lost all but ~1e-14 of the
                    // diagonal is rounding noise, G is numerically singular.
                    // (NaN cannot occur: G was checked finite.)
                    if s <= 1e-14 * g[i * n + i].abs() || s <= 0.0 {
                        return Err(Error::QpNotPositiveDefinite { pivot: i, value: s });
                    }
                    l[i * n + i] = s.sqrt();
                } else {
                    l[i * n + k] = s / l[k * n + k];
                }
            }
            for k in i + 1..n {
                l[i * n + k] = 0.0;
            }
        }
        self.compute_j();
        Ok(())
    }

    /// `J = L^{-T}` (the GI starting basis, no constraint active).
    fn compute_j(&mut self) {
        let n = self.n;
        let l = &self.l;
        // Row-major L^{-1} equals column-major J = L^{-T}.
        let j = &mut self.j;
        j.fill(0.0);
        for c in 0..n {
            j[c * n + c] = 1.0 / l[c * n + c];
            for k in c + 1..n {
                let mut s = 0.0;
                for p in c..k {
                    s += l[k * n + p] * j[p * n + c];
                }
                j[k * n + c] = -s / l[k * n + k];
            }
        }
    }

    #[allow(clippy::needless_range_loop)] // several parallel arrays indexed by row
    fn run(
        &mut self,
        a: &[f64],
        ceq: &[f64],
        beq: &[f64],
        cin: &[f64],
        bin: &[f64],
        hint: &[usize],
    ) -> Result<()> {
        let n = self.n;
        let meq = beq.len();
        let min = bin.len();
        let cap = self.max_iterations.unwrap_or(10 * (n + meq + min) + 100);
        self.iterations = 0;
        self.state_valid = false;
        self.working.clear();
        self.u.clear();
        self.eq_sign.clear();
        self.eq_sign.resize(meq, 1.0);
        self.is_active.clear();
        self.is_active.resize(min, false);
        self.norms.clear();
        self.norms.extend((0..min).map(|i| {
            let row = &cin[i * n..(i + 1) * n];
            dot(row, row).sqrt()
        }));
        self.bscale.clear();
        self.bscale.extend(
            self.norms
                .iter()
                .zip(bin)
                .map(|(nr, b)| if *nr > 0.0 { b.abs() / nr } else { 0.0 }),
        );
        self.inv_norms.clear();
        self.inv_norms.extend(
            self.norms
                .iter()
                .map(|nr| if *nr > 0.0 { 1.0 / nr } else { 0.0 }),
        );
        self.ct.clear();
        self.ct.resize(n * min, 0.0);
        for i in 0..min {
            for j in 0..n {
                self.ct[j * min + i] = cin[i * n + j];
            }
        }
        self.slack.clear();
        self.slack.resize(min, 0.0);

        self.start(a, ceq, beq, cap)?;
        self.warm = false;
        if !hint.is_empty() {
            // Up to three passes: rows whose multiplier comes out negative are removed from
            // the guess and the rest is tried again; then a cold start.
            self.hint_work.clear();
            self.hint_work
                .extend(hint.iter().copied().filter(|&r| r < min));
            for pass in 0..3 {
                for h in 0..self.hint_work.len() {
                    let r = self.hint_work[h];
                    if !self.is_active[r] && self.norms[r] > 0.0 && self.working.len() < n {
                        self.np.copy_from_slice(&cin[r * n..(r + 1) * n]);
                        self.add_violated(meq + r, bin[r], self.norms[r], Mode::Hint, cap)?;
                    }
                }
                // Multipliers of weakly active constraints come out as +-1e-17: accept
                // rounding.
                let umax = self.u.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                let floor = -DUAL_DIR_TOL * (1.0 + umax);
                if self
                    .working
                    .iter()
                    .zip(&self.u)
                    .all(|(&id, &u)| id < meq || u >= floor)
                {
                    self.warm = true;
                    break;
                }
                let (working, u) = (&self.working, &self.u);
                self.hint_work.retain(|&r| {
                    working
                        .iter()
                        .zip(u)
                        .all(|(&id, &uk)| id != meq + r || uk >= floor)
                });
                self.compute_j();
                self.start(a, ceq, beq, cap)?;
                if self.hint_work.is_empty() || pass == 2 {
                    break;
                }
            }
        }

        self.add_until_feasible(cin, bin, meq, cap)?;
        self.finish(a, meq, min);
        self.state_valid = true;
        Ok(())
    }

    /// The dual iteration from a dual-feasible state: add the most violated inequality
    /// until none is.
    #[allow(clippy::needless_range_loop)] // several parallel arrays indexed by row
    fn add_until_feasible(
        &mut self,
        cin: &[f64],
        bin: &[f64],
        meq: usize,
        cap: usize,
    ) -> Result<()> {
        let n = self.n;
        let min = bin.len();
        loop {
            let xnorm = self.x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            // slack = Cin x - bin, column by column (vectorises over the rows).
            for (sl, b) in self.slack.iter_mut().zip(bin) {
                *sl = -b;
            }
            for j in 0..n {
                axpy(self.x[j], &self.ct[j * min..(j + 1) * min], &mut self.slack);
            }
            let mut worst = 0.0;
            let mut p = usize::MAX;
            for i in 0..min {
                if self.is_active[i] {
                    continue;
                }
                let nrm = self.norms[i];
                let s = self.slack[i];
                if nrm == 0.0 {
                    if bin[i] > VIOLATION_TOL {
                        return Err(Error::QpInfeasible {
                            kind: "inequality",
                            index: i,
                        });
                    }
                    continue;
                }
                // Multiply by the precomputed inverse: a division here dominated the scan.
                let v = s * self.inv_norms[i];
                if v < worst && v < -VIOLATION_TOL * (1.0 + xnorm + self.bscale[i]) {
                    worst = v;
                    p = i;
                }
            }
            if p == usize::MAX {
                break;
            }
            self.np.copy_from_slice(&cin[p * n..(p + 1) * n]);
            let nrm = self.norms[p];
            self.add_violated(meq + p, bin[p], nrm, Mode::Inequality, cap)?;
        }

        Ok(())
    }

    /// Multipliers, active rows and objective of the current state.
    fn finish(&mut self, a: &[f64], meq: usize, min: usize) {
        // Multipliers and objective.
        self.lambda_eq.clear();
        self.lambda_eq.resize(meq, 0.0);
        self.lambda_ineq.clear();
        self.lambda_ineq.resize(min, 0.0);
        self.active.clear();
        for (&id, &u) in self.working.iter().zip(&self.u) {
            if id < meq {
                self.lambda_eq[id] = self.eq_sign[id] * u;
            } else {
                self.lambda_ineq[id - meq] = u;
                self.active.push(id - meq);
            }
        }
        self.obj = self.objective_at(a);
    }

    /// Unconstrained minimiser, then all equalities (always active, never dropped).
    fn start(&mut self, a: &[f64], ceq: &[f64], beq: &[f64], cap: usize) -> Result<()> {
        let n = self.n;
        let meq = beq.len();
        self.working.clear();
        self.u.clear();
        self.is_active.fill(false);
        // Unconstrained minimiser x = -J J' a.
        for k in 0..n {
            self.d[k] = dot(&self.j[k * n..(k + 1) * n], a);
        }
        self.x.fill(0.0);
        for k in 0..n {
            axpy(-self.d[k], &self.j[k * n..(k + 1) * n], &mut self.x);
        }

        // Equalities first: always added, never dropped.
        for i in 0..meq {
            let row = &ceq[i * n..(i + 1) * n];
            let s = dot(row, &self.x) - beq[i];
            let sign = if s > 0.0 { -1.0 } else { 1.0 };
            self.eq_sign[i] = sign;
            for (p, v) in self.np.iter_mut().zip(row) {
                *p = sign * v;
            }
            let rhs = sign * beq[i];
            let nrm = dot(row, row).sqrt();
            if nrm == 0.0 {
                if beq[i].abs() > VIOLATION_TOL {
                    return Err(Error::QpInfeasible {
                        kind: "equality",
                        index: i,
                    });
                }
                continue;
            }
            self.add_violated(i, rhs, nrm, Mode::Equality, cap)?;
        }
        Ok(())
    }

    fn objective_at(&self, a: &[f64]) -> f64 {
        // 1/2 x'Gx = 1/2 |L'x|^2
        let n = self.n;
        let mut quad = 0.0;
        for k in 0..n {
            let mut s = 0.0;
            for i in k..n {
                s += self.l[i * n + k] * self.x[i];
            }
            quad += s * s;
        }
        0.5 * quad + dot(a, &self.x)
    }

    /// Steps 2-3 of GI for the violated constraint `np' x >= rhs` (`self.np` holds it).
    fn add_violated(
        &mut self,
        id: usize,
        rhs: f64,
        nrm: f64,
        mode: Mode,
        cap: usize,
    ) -> Result<()> {
        let n = self.n;
        let meq = self.eq_sign.len();
        let mut up = 0.0;
        loop {
            self.iterations += 1;
            if self.iterations > cap {
                return Err(Error::QpMaxIterations(cap));
            }
            let q = self.working.len();
            // d = J' n_p
            let mut dnorm2 = 0.0;
            for k in 0..n {
                let v = dot(&self.j[k * n..(k + 1) * n], &self.np);
                self.d[k] = v;
                dnorm2 += v * v;
            }
            // z = J2 d2
            self.z.fill(0.0);
            let mut d2norm2 = 0.0;
            for k in q..n {
                let dk = self.d[k];
                d2norm2 += dk * dk;
                axpy(dk, &self.j[k * n..(k + 1) * n], &mut self.z);
            }
            // r = R^{-1} d1
            let mut rmax = 0.0f64;
            for i in (0..q).rev() {
                let mut s = self.d[i];
                for k in i + 1..q {
                    s -= self.r[k * n + i] * self.rv[k];
                }
                let v = s / self.r[i * n + i];
                self.rv[i] = v;
                rmax = rmax.max(v.abs());
            }
            // Partial (dual) step length.
            let mut t1 = f64::INFINITY;
            let mut drop = usize::MAX;
            for k in 0..q {
                if self.working[k] < meq || mode == Mode::Hint {
                    continue;
                }
                let rk = self.rv[k];
                if rk > DUAL_DIR_TOL * rmax {
                    let t = self.u[k] / rk;
                    if t < t1 {
                        t1 = t;
                        drop = k;
                    }
                }
            }
            // Full (primal) step length.
            let s = dot(&self.np, &self.x) - rhs;
            let dependent = d2norm2 <= DEPENDENCE_TOL * DEPENDENCE_TOL * dnorm2;
            if dependent && mode == Mode::Hint {
                return Ok(());
            }
            let t2 = if dependent {
                f64::INFINITY
            } else {
                let zn = dot(&self.z, &self.np);
                // A hinted constraint is made active whatever the sign of the step.
                if mode == Mode::Hint {
                    -s / zn
                } else {
                    (-s / zn).max(0.0)
                }
            };
            let t = t1.min(t2);
            if t == f64::INFINITY {
                if dependent && s.abs() <= VIOLATION_TOL * (nrm * (1.0 + self.xnorm()) + rhs.abs())
                {
                    // Redundant constraint already satisfied (e.g. a duplicate equality).
                    return Ok(());
                }
                let (kind, index) = if mode == Mode::Equality {
                    ("equality", id)
                } else {
                    ("inequality", id - meq)
                };
                return Err(Error::QpInfeasible { kind, index });
            }
            for k in 0..q {
                self.u[k] -= t * self.rv[k];
            }
            up += t;
            if t2.is_finite() {
                for (xi, zi) in self.x.iter_mut().zip(&self.z) {
                    *xi += t * zi;
                }
            }
            if t2 <= t1 || mode == Mode::Hint {
                self.add_active(id, up);
                return Ok(());
            }
            // Numerical clean-up: the dropped multiplier is zero by construction.
            self.u[drop] = 0.0;
            self.drop_active(drop);
        }
    }

    fn xnorm(&self) -> f64 {
        self.x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
    }

    /// Append `id` to the active set; `self.d` holds `J' n_p`.
    fn add_active(&mut self, id: usize, up: f64) {
        let n = self.n;
        let q = self.working.len();
        // Zero d[q+1..n] from the bottom up, rotating the matching columns of J.
        for k in (q + 1..n).rev() {
            let (c, s, h) = givens(self.d[k - 1], self.d[k]);
            if s == 0.0 {
                continue;
            }
            self.d[k - 1] = h;
            self.d[k] = 0.0;
            let (lo, hi) = self.j.split_at_mut(k * n);
            let ja = &mut lo[(k - 1) * n..k * n];
            let jb = &mut hi[..n];
            for (x, y) in ja.iter_mut().zip(jb.iter_mut()) {
                let (a, b) = (*x, *y);
                *x = c * a + s * b;
                *y = -s * a + c * b;
            }
        }
        for i in 0..=q {
            self.r[q * n + i] = self.d[i];
        }
        self.working.push(id);
        self.u.push(up);
        if id >= self.eq_sign.len() {
            self.is_active[id - self.eq_sign.len()] = true;
        }
    }

    /// Remove the constraint at position `k` of the active set and restore R triangular.
    fn drop_active(&mut self, k: usize) {
        let n = self.n;
        let q = self.working.len();
        let id = self.working.remove(k);
        self.u.remove(k);
        if id >= self.eq_sign.len() {
            self.is_active[id - self.eq_sign.len()] = false;
        }
        // Shift columns k+1..q of R left by one.
        for c in k..q - 1 {
            for i in 0..=c + 1 {
                self.r[c * n + i] = self.r[(c + 1) * n + i];
            }
        }
        // R is now upper Hessenberg from column k: rotate rows c, c+1.
        for c in k..q - 1 {
            let (cs, sn, h) = givens(self.r[c * n + c], self.r[c * n + c + 1]);
            self.r[c * n + c] = h;
            self.r[c * n + c + 1] = 0.0;
            for col in c + 1..q - 1 {
                let a = self.r[col * n + c];
                let b = self.r[col * n + c + 1];
                self.r[col * n + c] = cs * a + sn * b;
                self.r[col * n + c + 1] = -sn * a + cs * b;
            }
            let (lo, hi) = self.j.split_at_mut((c + 1) * n);
            let ja = &mut lo[c * n..(c + 1) * n];
            let jb = &mut hi[..n];
            for (x, y) in ja.iter_mut().zip(jb.iter_mut()) {
                let (a, b) = (*x, *y);
                *x = cs * a + sn * b;
                *y = -sn * a + cs * b;
            }
        }
    }
}

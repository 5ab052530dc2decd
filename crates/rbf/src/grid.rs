//! Leave-one-out over a grid of spreads and ridge parameters: one symmetric
//! eigendecomposition of the kernel per spread serves every ridge parameter.
//!
//! The ridge design with one neuron per sample solves
//! `min |Y - K W - 1 b'|^2 + lambda |W|^2` (bias free), `K` the symmetric `N x N` kernel.
//! With `K = Q diag(l) Q'`, the hat matrix of the penalised part alone is
//! `H0 = K (K^2 + lambda I)^-1 K = Q diag(f) Q'`, `f_j = l_j^2 / (l_j^2 + lambda)`. The free
//! bias adds one unpenalised column `1`; profiling it out (the fitted values are
//! `H0 (Y - 1 b') + 1 b'`, and `b` minimises `(Y - 1 b')' (I - H0) (Y - 1 b')`) gives exactly
//!
//! ```text
//! H = H0 + u u' / s,   u = (I - H0) 1,   s = 1' (I - H0) 1.
//! ```
//!
//! Everything is then read off `Q`, with `r_j = 1 - f_j = lambda / (l_j^2 + lambda)` computed
//! without cancellation, `c = Q' 1` and `G = Q' Y`:
//!
//! ```text
//! u        = Q (r * c)                           s = sum_j r_j c_j^2
//! E = (I - H) Y = Q (r * G) - u (c' (r * G)) / s
//! 1 - H_ii = sum_j Q_ij^2 r_j - u_i^2 / s
//! LOO_i    = E_i / (1 - H_ii)
//! ```
//!
//! `O(N^2 (q + 2))` per ridge parameter after the `O(N^3)` eigendecomposition.

use std::borrow::Cow;

use faer::diag::Diag;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::evd::{self, ComputeEigenvectors, SelfAdjointEvdParams};
use faer::{Mat, Par, Spec};
use numeric::dot;
use serde::{Deserialize, Serialize};

use crate::cv::{CvMethod, LooErrors, score_candidate};
use crate::dataset::Dataset;
use crate::error::{Error, Result};
use crate::fit::LEVERAGE_ONE;
use crate::kernel::{bias_from_spread, dist2, exp_nonpos};
use crate::network::Standardisation;
use crate::options::{Design, Options};

/// The leave-one-out score of one (spread, lambda) candidate.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridScore {
    /// The candidate spread.
    pub spread: f64,
    /// The candidate ridge parameter.
    pub lambda: f64,
    /// Leave-one-out mean squared error over all samples and outputs.
    pub cv_mse: f64,
    /// How `cv_mse` was computed: [`CvMethod::ClosedFormLoo`] normally (from the kernel's
    /// eigendecomposition, or from the QR of the ridge fit if the eigendecomposition did not
    /// converge), [`CvMethod::RefitLoo`] where a leverage is numerically 1.
    pub method: CvMethod,
}

/// Result of [`select_spread_lambda`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridSelection {
    /// The spread of the best candidate.
    pub best_spread: f64,
    /// The ridge parameter of the best candidate.
    pub best_lambda: f64,
    /// Index of `best_spread` in the spread list.
    pub best_spread_index: usize,
    /// Index of `best_lambda` in the lambda list.
    pub best_lambda_index: usize,
    /// The best candidate's leave-one-out MSE.
    pub best_cv_mse: f64,
    /// Every score, lambda-major: `scores[l * n_spreads + s]` is spread `s` with lambda `l`.
    pub scores: Vec<GridScore>,
}

impl GridSelection {
    /// `base` with the selected spread and `Design::Ridge { lambda: best_lambda }`: the
    /// options of the final fit.
    pub fn options(&self, base: &Options) -> Options {
        base.spread(self.best_spread).design(Design::Ridge {
            lambda: self.best_lambda,
        })
    }
}

/// Closed-form leave-one-out residuals of the ridge design at `options.spread` (and
/// `options.standardise`) for every ridge parameter in `lambdas`, from one symmetric
/// eigendecomposition of the kernel. `options.design` must be [`Design::Ridge`] (its
/// `lambda` is replaced by each of `lambdas`). The result is the same quantity as
/// [`crate::loo_errors`] with `Design::Ridge { lambda }` (hidden layer held fixed, bias
/// unpenalised), to rounding; a leverage numerically equal to 1 gives
/// [`Error::LooUndefined`], an eigendecomposition that does not converge
/// [`Error::LinearAlgebra`].
pub fn ridge_loo_errors(
    data: &Dataset,
    options: &Options,
    lambdas: &[f64],
) -> Result<Vec<LooErrors>> {
    let options = options.check()?;
    data.check()?;
    check_ridge(&options)?;
    check_lambdas(lambdas)?;
    let mut eig = KernelEigen::new(data, options.standardise);
    eig.factor(options.spread)?;
    lambdas
        .iter()
        .map(|&l| {
            let mut residuals = Vec::new();
            let mse = eig.loo(l, Some(&mut residuals))?;
            Ok(LooErrors { residuals, mse })
        })
        .collect()
}

/// Chooses a spread and a ridge parameter together by leave-one-out: every pair of
/// `spreads x lambdas` is scored with the ridge design (`base` gives the standardisation;
/// its design must be [`Design::Ridge`], whose `lambda` and whose spread are replaced), and
/// the pair with the smallest leave-one-out MSE wins; on ties the first in lambda-major
/// order (the first lambda, then the first spread), which is what [`crate::select_spread`]
/// once per lambda followed by a strict comparison across lambdas gives.
///
/// One eigendecomposition of the kernel per spread gives the closed-form leave-one-out
/// error for all lambdas at `O(N^2)` each (module documentation of the formula). Where a
/// leverage is numerically 1 the candidate is scored by `N` refits instead, and where the
/// eigendecomposition does not converge the spread's candidates are scored by the ridge
/// fit's own QR, exactly as [`crate::select_spread`] would.
pub fn select_spread_lambda(
    data: &Dataset,
    spreads: &[f64],
    lambdas: &[f64],
    base: &Options,
) -> Result<GridSelection> {
    data.check()?;
    let base = base.check()?;
    check_ridge(&base)?;
    if spreads.is_empty() {
        return Err(Error::NoCandidates);
    }
    if let Some(i) = spreads.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
        return Err(Error::CandidateSpread {
            index: i,
            value: spreads[i],
        });
    }
    check_lambdas(lambdas)?;
    let n = data.n_samples;
    if n < 2 {
        return Err(Error::TooFewSamplesForCv(n));
    }
    let ns = spreads.len();
    let mut scores = vec![
        GridScore {
            spread: 0.0,
            lambda: 0.0,
            cv_mse: f64::INFINITY,
            method: CvMethod::ClosedFormLoo,
        };
        ns * lambdas.len()
    ];
    let mut eig = KernelEigen::new(data, base.standardise);
    for (si, &spread) in spreads.iter().enumerate() {
        let factored = eig.factor(spread);
        for (li, &lambda) in lambdas.iter().enumerate() {
            let closed = match &factored {
                Ok(()) => match eig.loo(lambda, None) {
                    Ok(mse) => Some(mse),
                    Err(Error::LooUndefined { .. }) => None,
                    Err(err) => return Err(err),
                },
                Err(Error::LinearAlgebra(_)) => None,
                Err(err) => return Err(err.clone()),
            };
            let (cv_mse, method) = match closed {
                Some(mse) => (mse, CvMethod::ClosedFormLoo),
                None => {
                    let s = score_candidate(
                        data,
                        &base.spread(spread).design(Design::Ridge { lambda }),
                        None,
                    )?;
                    (s.cv_mse, s.method)
                }
            };
            scores[li * ns + si] = GridScore {
                spread,
                lambda,
                cv_mse,
                method,
            };
        }
    }
    if scores.iter().all(|s| s.cv_mse.is_infinite()) {
        return Err(Error::LinearAlgebra(
            "no (spread, lambda) candidate gives a numerically solvable design".into(),
        ));
    }
    let mut best = 0;
    for (k, s) in scores.iter().enumerate() {
        if s.cv_mse < scores[best].cv_mse {
            best = k;
        }
    }
    Ok(GridSelection {
        best_spread: scores[best].spread,
        best_lambda: scores[best].lambda,
        best_spread_index: best % ns,
        best_lambda_index: best / ns,
        best_cv_mse: scores[best].cv_mse,
        scores,
    })
}

fn check_ridge(options: &Options) -> Result<()> {
    match options.design {
        Design::Ridge { .. } => Ok(()),
        Design::Exact => Err(Error::NotRidge {
            design: "exact (newrbe)",
        }),
        Design::ExactMinNorm => Err(Error::NotRidge {
            design: "exact minimum-norm",
        }),
        Design::Ols { .. } => Err(Error::NotRidge {
            design: "OLS forward selection",
        }),
    }
}

fn check_lambdas(lambdas: &[f64]) -> Result<()> {
    if lambdas.is_empty() {
        return Err(Error::NoLambdaCandidates);
    }
    if let Some(i) = lambdas.iter().position(|l| !(l.is_finite() && *l > 0.0)) {
        return Err(Error::CandidateLambda {
            index: i,
            value: lambdas[i],
        });
    }
    Ok(())
}

/// The eigendecomposition of one spread's kernel and the projections every lambda needs,
/// with the buffers reused from one spread to the next.
struct KernelEigen<'a> {
    data: &'a Dataset<'a>,
    /// The (standardised) inputs the kernel is built on.
    z: Cow<'a, [f64]>,
    /// The targets, column-major `n x q` (`y[o * n + i]`).
    y: Vec<f64>,
    /// Kernel, lower triangle (all that the eigensolver reads).
    k: Mat<f64>,
    /// Eigenvectors `Q` (column-major, as faer stores them).
    q: Mat<f64>,
    s: Diag<f64>,
    params: Spec<SelfAdjointEvdParams, f64>,
    buf: MemBuffer,
    /// `Q_ij^2`, column-major `n x n`.
    q2: Vec<f64>,
    /// Squared eigenvalues `l_j^2`.
    l2: Vec<f64>,
    /// `c = Q' 1`.
    c: Vec<f64>,
    /// `G = Q' Y`, column-major `n x q` (`g[o * n + j]`).
    g: Vec<f64>,
    /// Per-lambda scratch: `r`, `u = Q (r c)`, `d = (Q o Q) r`, `E0 = Q (r G)`.
    r: Vec<f64>,
    u: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
}

impl<'a> KernelEigen<'a> {
    /// Buffers for `data` (inputs z-scored as [`crate::fit`] does when `standardise`).
    fn new(data: &'a Dataset<'a>, standardise: bool) -> Self {
        let (n, q) = (data.n_samples, data.n_outputs);
        let z: Cow<[f64]> = if standardise {
            Cow::Owned(Standardisation::fit(data.inputs, data.n_inputs).apply(data.inputs))
        } else {
            Cow::Borrowed(data.inputs)
        };
        let mut params: Spec<SelfAdjointEvdParams, f64> = Default::default();
        params.recursion_threshold = DIVIDE_AND_CONQUER_FROM;
        let buf = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
            n,
            ComputeEigenvectors::Yes,
            Par::Seq,
            params,
        ));
        let y = (0..q)
            .flat_map(|o| data.targets.iter().skip(o).step_by(q).copied())
            .collect();
        Self {
            data,
            z,
            y,
            k: Mat::zeros(n, n),
            q: Mat::zeros(n, n),
            s: Diag::zeros(n),
            params,
            buf,
            q2: vec![0.0; n * n],
            l2: vec![0.0; n],
            c: vec![0.0; n],
            g: vec![0.0; n * q],
            r: vec![0.0; n],
            u: vec![0.0; n],
            d: vec![0.0; n],
            e: vec![0.0; n * q],
        }
    }

    /// The kernel of [`crate::fit`] at `spread` (the same activations, to the bit) and its
    /// eigendecomposition, sequential (the callers' parallelism is over trials, and a
    /// 100 x 100 problem is too small to split).
    fn factor(&mut self, spread: f64) -> Result<()> {
        let data = self.data;
        let (n, d, q) = (data.n_samples, data.n_inputs, data.n_outputs);
        let b = bias_from_spread(spread);
        for j in 0..n {
            let zj = &self.z[j * d..(j + 1) * d];
            let col = col_mut(&mut self.k, j);
            for (i, kij) in col.iter_mut().enumerate().skip(j) {
                let r2 = dist2(&self.z[i * d..(i + 1) * d], zj);
                *kij = exp_nonpos(-r2 * b * b);
            }
        }
        evd::self_adjoint_evd(
            self.k.as_ref(),
            self.s.as_mut(),
            Some(self.q.as_mut()),
            Par::Seq,
            MemStack::new(&mut self.buf),
            self.params,
        )
        .map_err(|e| Error::LinearAlgebra(format!("kernel eigendecomposition: {e:?}")))?;
        for j in 0..n {
            self.l2[j] = self.s[j] * self.s[j];
            let col = col_ref(&self.q, j);
            for (v2, v) in self.q2[j * n..(j + 1) * n].iter_mut().zip(col) {
                *v2 = v * v;
            }
            self.c[j] = col.iter().sum();
            for o in 0..q {
                self.g[o * n + j] = dot(col, &self.y[o * n..(o + 1) * n]);
            }
        }
        Ok(())
    }

    /// Closed-form leave-one-out MSE for ridge parameter `lambda > 0` on the last factored
    /// kernel; the residuals (row-major `n x q`) go to `residuals` when given.
    fn loo(&mut self, lambda: f64, mut residuals: Option<&mut Vec<f64>>) -> Result<f64> {
        let (n, q) = (self.data.n_samples, self.data.n_outputs);
        for (r, l2) in self.r.iter_mut().zip(&self.l2) {
            *r = lambda / (l2 + lambda);
        }
        let s: f64 = (0..n).map(|j| self.r[j] * self.c[j] * self.c[j]).sum();
        self.u.fill(0.0);
        self.d.fill(0.0);
        self.e.fill(0.0);
        // c' (r G), one entry per output, at most 8 outputs on the stack
        let mut cg = [0.0; 8];
        let mut cg_heap = vec![0.0; q.saturating_sub(8)];
        for j in 0..n {
            let col = col_ref(&self.q, j);
            let rj = self.r[j];
            axpy(rj * self.c[j], col, &mut self.u);
            axpy(rj, &self.q2[j * n..(j + 1) * n], &mut self.d);
            for o in 0..q {
                let w = rj * self.g[o * n + j];
                let t = self.c[j] * w;
                if o < 8 {
                    cg[o] += t;
                } else {
                    cg_heap[o - 8] += t;
                }
                axpy(w, col, &mut self.e[o * n..(o + 1) * n]);
            }
        }
        if let Some(res) = residuals.as_deref_mut() {
            res.clear();
            res.resize(n * q, 0.0);
        }
        let mut sse = 0.0;
        for i in 0..n {
            let one_minus_h = self.d[i] - self.u[i] * self.u[i] / s;
            if one_minus_h.is_nan() || one_minus_h <= LEVERAGE_ONE {
                return Err(Error::LooUndefined {
                    sample: i,
                    leverage: 1.0 - one_minus_h,
                });
            }
            for o in 0..q {
                let cgo = if o < 8 { cg[o] } else { cg_heap[o - 8] };
                let loo = (self.e[o * n + i] - self.u[i] * (cgo / s)) / one_minus_h;
                sse += loo * loo;
                if let Some(res) = residuals.as_deref_mut() {
                    res[i * q + o] = loo;
                }
            }
        }
        Ok(sse / (n * q) as f64)
    }
}

fn col_ref(m: &Mat<f64>, j: usize) -> &[f64] {
    m.col(j)
        .try_as_col_major()
        .expect("an owned faer matrix is column-major")
        .as_slice()
}

fn col_mut(m: &mut Mat<f64>, j: usize) -> &mut [f64] {
    m.col_mut(j)
        .try_as_col_major_mut()
        .expect("an owned faer matrix is column-major")
        .as_slice_mut()
}

#[inline]
fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
    for (yi, xi) in y.iter_mut().zip(x) {
        *yi += a * xi;
    }
}

/// Below this order faer's tridiagonal eigensolver uses the implicit QR algorithm, above it
/// divide and conquer. faer's default (128) puts N = 100 on QR; divide and conquer is
/// 10-40% faster there (measured on the paper's kernels, `examples/grid_cpu.rs`) and gives
/// eigenvectors as orthonormal (`|Q'Q - I| <= 5e-15` against up to 1.4e-14).
const DIVIDE_AND_CONQUER_FROM: usize = 32;

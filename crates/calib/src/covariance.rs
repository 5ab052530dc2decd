//! The covariance of a fit's parameters at its optimum, in the parameter file's order and
//! units, and in the gauge the file's convention fixes (docs/MODEL.md section 2).
//!
//! Two estimators, chosen per method by what its rows are:
//!
//! - **Gauss-Newton** (`gauss-newton`) where every row is weighted by the inverse of its
//!   noise deviation (the vector fit's raw-reading rows, noise-weighted Method I, the
//!   angle-and-invariant fit): the rows then share one variance, estimated from the
//!   residuals as `s^2 = |r|^2 / (m - rank)`, and `Cov = s^2 (J^T J)^+`.
//! - **Sandwich** (`sandwich`) where the rows are not weighted by their noise (the
//!   paper's Method I objectives: an inclination row and an azimuth row have different
//!   variances, and the azimuth row's grows as `1 / sin INC`): `Cov = H^+ (sum_c g_c
//!   g_c^T / (1 - h_c)) H^+` with `H = J^T J`, `g_c = sum_{i in c} J_i^T r_i` the score of
//!   position `c` (the rows of one position, its inclination and azimuth, are correlated
//!   through the same readings, so they are summed before the outer product: the
//!   cluster-robust form) and `h_c = sum_{i in c} J_i H^+ J_i^T` its leverage (the HC2
//!   correction of MacKinnon and White, 1985, which makes the estimate unbiased for
//!   homoscedastic rows; with the plain `m / (m - rank)` factor instead, the Monte-Carlo
//!   test of the joint objective found a cross-axis variance 38 % above the reported one,
//!   from the azimuth rows near INC = 9 deg that carry high leverage). Method II (minimax)
//!   has no likelihood: it reports the sandwich of the least-squares linearisation of its
//!   own residuals at its optimum,
//!   a first-order statement of how the estimate moves with the data, not the minimax
//!   estimator's own sampling distribution (which has no closed form).
//!
//! `(J^T J)^+` is never formed by inversion: the column-scaled Jacobian `J D` is
//! decomposed by an SVD, its numerical rank taken at [`crate::identify::RANK_RTOL`], and the
//! pseudo-inverse applied through its singular vectors.
//!
//! **Gauges.** A direction the residuals do not see at all (the scale of Kg on an
//! inclination fit, a rotation about the probe axis with `full`) has no variance of its
//! own: it is fixed by a convention. The conventions the file states are constraints
//! `c(theta) = 0` (mean |G| = 1 and mean |M| = B over the training readings; a temperature
//! model's common scale slope zero); the covariance is carried into that gauge by the
//! oblique projection `T = I - N (C N)^-1 C` (N: the null directions, C: the constraints'
//! gradients), which moves every estimate along the null directions back onto the
//! constraint surface: `Cov = T Cov^+ T^T`. A null direction no convention fixes (the
//! rotation about the probe axis of a `full` or `axes` fit) keeps the minimum-norm choice
//! (zero variance along it) and is named in the report. More null directions than the
//! parameterisation's known gauges (a degenerate stand) is an error: no covariance is
//! reported, never the inverse of a singular matrix.

use crate::error::{Error, Result};
use crate::identify::{RANK_RTOL, singular_values_and_vectors};
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::fmt;

/// How a covariance was estimated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Estimator {
    /// `s^2 (J^T J)^+` with `s^2` from the residuals: rows weighted by their noise.
    GaussNewton,
    /// `H^+ (sum_c g_c g_c^T) H^+`: rows not weighted by their noise.
    Sandwich,
}

impl Estimator {
    /// Both, in file-name order.
    pub const ALL: [Estimator; 2] = [Self::GaussNewton, Self::Sandwich];

    /// Its name in files (`gauss-newton`, `sandwich`).
    pub fn name(self) -> &'static str {
        match self {
            Self::GaussNewton => "gauss-newton",
            Self::Sandwich => "sandwich",
        }
    }
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The covariance of a fit's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterCovariance {
    /// How it was estimated.
    pub estimator: Estimator,
    /// The parameters, in the order of the rows (the report's `parameters`; the `axes`
    /// angles in radians here, in degrees in the file).
    pub names: Vec<String>,
    /// The matrix, one row per parameter, in the parameters' units squared.
    pub matrix: Vec<Vec<f64>>,
    /// The field magnitude B that `Km` is normalised to (the calibrated field has mean
    /// norm B; the calibrated gravity mean norm 1): what a survey needs to turn a
    /// magnetometer offset into an angle.
    pub field_norm: f64,
}

impl ParameterCovariance {
    /// The matrix as nalgebra's.
    pub fn to_matrix(&self) -> DMatrix<f64> {
        let n = self.names.len();
        DMatrix::from_fn(n, n, |i, j| self.matrix[i][j])
    }

    /// From a matrix.
    pub fn new(
        estimator: Estimator,
        names: Vec<String>,
        m: &DMatrix<f64>,
        field_norm: f64,
    ) -> Self {
        Self {
            estimator,
            names,
            matrix: m.row_iter().map(|r| r.iter().copied().collect()).collect(),
            field_norm,
        }
    }

    /// The standard deviation of every parameter.
    pub fn std_devs(&self) -> Vec<f64> {
        (0..self.names.len())
            .map(|i| self.matrix[i][i].max(0.0).sqrt())
            .collect()
    }
}

/// One least-squares problem at its optimum: the Jacobian of its rows (as fitted: weighted)
/// and the residuals, with the columns' scales for the rank decision.
#[derive(Debug, Clone, Copy)]
pub struct Linearised<'a> {
    /// Row-major `m x n`.
    pub jac: &'a [f64],
    /// The residuals, `m`.
    pub r: &'a [f64],
    /// Columns.
    pub n: usize,
    /// The column scales `D` (a relative change of the sensor per unit, see
    /// crate::identify): the rank is judged on `J D`.
    pub scales: &'a [f64],
    /// The position each row belongs to (the sandwich sums a position's rows); `None`:
    /// every row its own.
    pub clusters: Option<&'a [usize]>,
}

impl Linearised<'_> {
    fn m(&self) -> usize {
        self.r.len()
    }

    fn check(&self) -> Result<()> {
        let (m, n) = (self.m(), self.n);
        if self.jac.len() != m * n || self.scales.len() != n {
            return Err(Error::Linalg(format!(
                "covariance: Jacobian of {} entries, {} scales, for {m} rows x {n} columns",
                self.jac.len(),
                self.scales.len()
            )));
        }
        if let Some(c) = self.clusters
            && c.len() != m
        {
            return Err(Error::Linalg(format!(
                "covariance: {} cluster ids for {m} rows",
                c.len()
            )));
        }
        if let Some(v) = self.jac.iter().chain(self.r).find(|v| !v.is_finite()) {
            return Err(Error::Linalg(format!(
                "covariance: a non-finite Jacobian entry or residual ({v})"
            )));
        }
        Ok(())
    }
}

/// The pseudo-inverse of `H = (J D)^T (J D)` by the SVD of `J D`.
struct Pinv {
    /// Right singular vectors of the determined directions, `n x k` (scaled coordinates).
    v: DMatrix<f64>,
    /// Their singular values.
    s: Vec<f64>,
    /// The undetermined directions, `n x (n - k)` (scaled coordinates).
    null: DMatrix<f64>,
}

impl Pinv {
    fn new(js: &[f64], m: usize, n: usize) -> Result<Self> {
        let (sv, vecs) = singular_values_and_vectors(js, m, n)?;
        let top = sv.first().copied().unwrap_or(0.0);
        if top.is_nan() || top <= 0.0 {
            return Err(Error::Linalg(
                "covariance: the Jacobian is zero: the residuals see no parameter".into(),
            ));
        }
        let k = sv.iter().filter(|&&s| s > RANK_RTOL * top).count();
        let col = |i: usize| DVector::from_column_slice(&vecs[i]);
        let v = DMatrix::from_columns(&(0..k).map(col).collect::<Vec<_>>());
        let null = if k < n {
            DMatrix::from_columns(&(k..n).map(col).collect::<Vec<_>>())
        } else {
            DMatrix::zeros(n, 0)
        };
        Ok(Self {
            v,
            s: sv[..k].to_vec(),
            null,
        })
    }

    fn rank(&self) -> usize {
        self.s.len()
    }

    /// `H^+ g`.
    fn apply(&self, g: &DVector<f64>) -> DVector<f64> {
        // (two-stage path)
        let mut c = self.v.tr_mul(g);
        for (x, s) in c.iter_mut().zip(&self.s) {
            *x /= s * s;
        }
        &self.v * c
    }

    /// `H^+` itself (`V S^-2 V^T`).
    fn matrix(&self) -> DMatrix<f64> {
        let mut vs = self.v.clone();
        for (mut c, s) in vs.column_iter_mut().zip(&self.s) {
            c /= s * s;
        }
        vs * self.v.transpose()
    }
}

fn scaled(lin: &Linearised<'_>) -> Vec<f64> {
    let n = lin.n;
    lin.jac
        .iter()
        .enumerate()
        .map(|(i, x)| x * lin.scales[i % n])
        .collect()
}

/// Dense cluster ids (0, 1, ... in order of first appearance) of the rows of `lin`.
fn cluster_ids(lin: &Linearised<'_>) -> Vec<usize> {
    let m = lin.m();
    match lin.clusters {
        None => (0..m).collect(),
        Some(c) => {
            let mut map = std::collections::HashMap::new();
            c.iter()
                .map(|&x| {
                    let next = map.len();
                    *map.entry(x).or_insert(next)
                })
                .collect()
        }
    }
}

/// The degrees-of-freedom factor of the cluster-robust sandwich (CR1):
/// `G / (G - 1) (m - 1) / (m - k)` for G clusters, m rows, rank k (one row per cluster:
/// `m / (m - k)`, HC1). The single-stage sandwich uses the leverage correction instead and
/// calls this for its check that degrees of freedom remain; the two-stage one uses it.
fn cr1(g: usize, m: usize, k: usize) -> Result<f64> {
    if g < 2 || m <= k {
        return Err(Error::Linalg(format!(
            "covariance: {m} rows in {g} positions leave no degrees of freedom for {k} determined parameters"
        )));
    }
    let (g, m, k) = (g as f64, m as f64, k as f64);
    Ok(g / (g - 1.0) * (m - 1.0) / (m - k))
}

/// The result before the gauge is fixed: the covariance in raw units (min-norm gauge) and
/// the null directions in raw units.
#[derive(Debug, Clone)]
pub struct Unfixed {
    /// `D Cov_z D`.
    pub cov: DMatrix<f64>,
    /// `D N_z`: the undetermined directions, `n x q`.
    pub null: DMatrix<f64>,
}

fn unscale(cov_z: &DMatrix<f64>, null_z: &DMatrix<f64>, d: &[f64]) -> Unfixed {
    let n = d.len();
    // symmetric to the bit (the products above are symmetric only to rounding)
    let cov = DMatrix::from_fn(n, n, |i, j| {
        let (a, b) = (cov_z[(i, j)], cov_z[(j, i)]);
        (d[i] * d[j]) * (0.5 * (a + b))
    });
    let null = DMatrix::from_fn(n, null_z.ncols(), |i, j| d[i] * null_z[(i, j)]);
    Unfixed { cov, null }
}

/// The covariance of one least-squares problem (min-norm gauge).
pub fn single(lin: &Linearised<'_>, estimator: Estimator) -> Result<Unfixed> {
    lin.check()?;
    let (m, n) = (lin.m(), lin.n);
    let js = scaled(lin);
    let p = Pinv::new(&js, m, n)?;
    let k = p.rank();
    let cov_z = match estimator {
        Estimator::GaussNewton => {
            if m <= k {
                return Err(Error::Linalg(format!(
                    "covariance: {m} rows leave no degrees of freedom for {k} determined parameters"
                )));
            }
            let s2 = lin.r.iter().map(|r| r * r).sum::<f64>() / (m - k) as f64;
            p.matrix() * s2
        }
        Estimator::Sandwich => {
            // In the determined directions' coordinates: A = (J D) V S^-1 (m x k), whose
            // row i gives the leverage |A_i|^2 of row i and the score A_i^T r_i; per
            // cluster u_c = sum A_i r_i, h_c = sum |A_i|^2, and
            // Cov_z = V S^-1 (sum_c u_c u_c^T / (1 - h_c)) S^-1 V^T.
            let jm = DMatrix::from_row_slice(m, n, &js);
            let mut a = jm * &p.v;
            for (mut c, s) in a.column_iter_mut().zip(&p.s) {
                c /= *s;
            }
            let ids = cluster_ids(lin);
            let g = ids.iter().copied().max().map_or(0, |x| x + 1);
            cr1(g, m, k)?;
            let mut u = DMatrix::zeros(k, g);
            let mut h = vec![0.0; g];
            for (i, &c) in ids.iter().enumerate() {
                let row = a.row(i);
                h[c] += row.norm_squared();
                let mut col = u.column_mut(c);
                col.axpy(lin.r[i], &row.transpose(), 1.0);
            }
            // a leverage of 1 (a position that alone determines a direction) would divide
            // by zero: capped at 0.99
            for (mut col, hc) in u.column_iter_mut().zip(&h) {
                col /= (1.0 - hc.min(0.99)).sqrt();
            }
            let mut vs = p.v.clone();
            for (mut c, s) in vs.column_iter_mut().zip(&p.s) {
                c /= *s;
            }
            let w = &vs * u; // n x g
            &w * w.transpose()
        }
    };
    Ok(unscale(&cov_z, &p.null, lin.scales))
}

/// The sandwich covariance of a two-stage estimator: stage 1 fits `theta_1` on its rows,
/// stage 2 fits `theta_2` on its rows with `theta_1` fixed. `cross` is stage 2's Jacobian
/// with respect to `theta_1` (`m_2 x n_1`, row-major, unscaled). Each position's influence
/// is `psi_1 = H_1^+ g_1` and `psi_2 = H_2^+ (g_2 - J_2^T J_21 psi_1)` (the delta method
/// for the plug-in estimate of stage 1), and `Cov = f sum_c psi_c psi_c^T`, with the CR1
/// factor of the two stages' rows together.
pub fn two_stage(s1: &Linearised<'_>, s2: &Linearised<'_>, cross: &[f64]) -> Result<Unfixed> {
    s1.check()?;
    s2.check()?;
    let (m1, n1, m2, n2) = (s1.m(), s1.n, s2.m(), s2.n);
    if cross.len() != m2 * n1 {
        return Err(Error::Linalg(format!(
            "covariance: cross Jacobian of {} entries for {m2} x {n1}",
            cross.len()
        )));
    }
    let (j1, j2) = (scaled(s1), scaled(s2));
    let (p1, p2) = (Pinv::new(&j1, m1, n1)?, Pinv::new(&j2, m2, n2)?);
    // stage 2's rows against stage 1's scaled parameters: J_21 D_1
    let j21 = DMatrix::from_fn(m2, n1, |i, j| cross[i * n1 + j] * s1.scales[j]);
    let j2m = DMatrix::from_row_slice(m2, n2, &j2);
    let coupling = j2m.tr_mul(&j21); // n2 x n1
    // clusters over both stages: a position's rows in either stage go together
    let ids = |lin: &Linearised<'_>, i: usize| lin.clusters.map_or(usize::MAX - i, |c| c[i]);
    let mut keys: Vec<usize> = Vec::new();
    let mut g1: Vec<DVector<f64>> = Vec::new();
    let mut g2: Vec<DVector<f64>> = Vec::new();
    let mut slot = |key: usize, g1: &mut Vec<DVector<f64>>, g2: &mut Vec<DVector<f64>>| match keys
        .iter()
        .position(|&k| k == key)
    {
        Some(a) => a,
        None => {
            keys.push(key);
            g1.push(DVector::zeros(n1));
            g2.push(DVector::zeros(n2));
            keys.len() - 1
        }
    };
    for (i, r) in s1.r.iter().enumerate() {
        let a = slot(ids(s1, i), &mut g1, &mut g2);
        for (o, j) in g1[a].iter_mut().zip(&j1[i * n1..(i + 1) * n1]) {
            *o += j * r;
        }
    }
    for (i, r) in s2.r.iter().enumerate() {
        // stage 2's rows without cluster ids are their own (keys far from stage 1's)
        let key = s2.clusters.map_or(usize::MAX / 2 - i, |c| c[i]);
        let a = slot(key, &mut g1, &mut g2);
        for (o, j) in g2[a].iter_mut().zip(&j2[i * n2..(i + 1) * n2]) {
            *o += j * r;
        }
    }
    let k = p1.rank() + p2.rank();
    let f = cr1(keys.len(), m1 + m2, k)?;
    let n = n1 + n2;
    let mut acc = DMatrix::zeros(n, n);
    for (a, b) in g1.iter().zip(&g2) {
        let psi1 = p1.apply(a);
        let psi2 = p2.apply(&(b - &coupling * &psi1));
        let mut psi = DVector::zeros(n);
        psi.rows_mut(0, n1).copy_from(&psi1);
        psi.rows_mut(n1, n2).copy_from(&psi2);
        acc.ger(1.0, &psi, &psi, 1.0);
    }
    let cov_z = acc * f;
    let (q1, q2) = (p1.null.ncols(), p2.null.ncols());
    let mut null_z = DMatrix::zeros(n, q1 + q2);
    null_z.view_mut((0, 0), (n1, q1)).copy_from(&p1.null);
    null_z.view_mut((n1, q1), (n2, q2)).copy_from(&p2.null);
    let d: Vec<f64> = s1.scales.iter().chain(s2.scales).copied().collect();
    Ok(unscale(&cov_z, &null_z, &d))
}

/// What fixing the gauge did.
#[derive(Debug, Clone, PartialEq)]
pub struct Gauge {
    /// Null directions fixed by a convention's constraint.
    pub fixed: usize,
    /// Null directions no convention fixes (minimum-norm: zero variance along them).
    pub unfixed: usize,
}

/// Carry an [`Unfixed`] covariance into the gauge of the constraints `c_i(theta) = 0`
/// (their gradients, each of length n): `T Cov T^T`, `T = I - N_c (C N_c)^-1 C` with `N_c`
/// the null directions the constraints see. More null directions than `known` (the
/// gauges the parameterisation has by construction, constraints included) is an error
/// naming the count: the data do not determine the parameters, and no covariance exists.
pub fn fix_gauge(
    u: &Unfixed,
    constraints: &[Vec<f64>],
    known: usize,
) -> Result<(DMatrix<f64>, Gauge)> {
    let n = u.cov.nrows();
    let q = u.null.ncols();
    if q > known {
        return Err(Error::Invalid(format!(
            "no covariance: the data leave {q} parameter direction(s) undetermined where the parameterisation has {known} gauge(s) (see the identifiability report)"
        )));
    }
    if q == 0 || constraints.is_empty() {
        return Ok((
            u.cov.clone(),
            Gauge {
                fixed: 0,
                unfixed: q,
            },
        ));
    }
    let kc = constraints.len();
    let c = DMatrix::from_fn(kc, n, |i, j| constraints[i][j]);
    if c.iter().any(|x| !x.is_finite()) {
        return Err(Error::Linalg(
            "covariance: a gauge constraint's gradient is not finite".into(),
        ));
    }
    // C N = P L W^T: the constraints see the null directions N W_k (k = rank of C N)
    let cn = &c * &u.null; // kc x q
    let svd = cn.clone().svd(true, true);
    let (pu, wt) = (
        svd.u
            .ok_or_else(|| Error::Linalg("SVD did not return U".into()))?,
        svd.v_t
            .ok_or_else(|| Error::Linalg("SVD did not return V".into()))?,
    );
    let top = svd.singular_values.max();
    let seen: Vec<usize> = (0..svd.singular_values.len())
        .filter(|&i| svd.singular_values[i] > 1e-9 * top && top > 0.0)
        .collect();
    if seen.len() < kc {
        return Err(Error::Linalg(format!(
            "covariance: {} of the {kc} gauge constraints do not fix an undetermined direction",
            kc - seen.len()
        )));
    }
    // T = I - sum_l (N w_l) (p_l^T C) / lambda_l
    let mut t = DMatrix::identity(n, n);
    for &l in &seen {
        let nw = &u.null * wt.row(l).transpose();
        let pc = (pu.column(l).transpose() * &c) / svd.singular_values[l];
        t -= nw * pc;
    }
    let cov = &t * &u.cov * t.transpose();
    // symmetric to rounding
    let cov = (&cov + cov.transpose()) * 0.5;
    Ok((
        cov,
        Gauge {
            fixed: seen.len(),
            unfixed: q - seen.len(),
        },
    ))
}

/// The central-difference gradient of a scalar function of the parameters, with the step
/// `h_j = 1e-6 max(|x_j|, scale_j)` (round-off and truncation balanced for a smooth
/// function of order one: relative error about 1e-8).
pub fn gradient(
    x: &[f64],
    scales: &[f64],
    mut f: impl FnMut(&[f64]) -> Result<f64>,
) -> Result<Vec<f64>> {
    let mut p = x.to_vec();
    let mut g = Vec::with_capacity(x.len());
    for j in 0..x.len() {
        let h = 1e-6 * x[j].abs().max(scales[j]).max(1e-12);
        p[j] = x[j] + h;
        let up = f(&p)?;
        p[j] = x[j] - h;
        let down = f(&p)?;
        p[j] = x[j];
        g.push((up - down) / (2.0 * h));
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight line fitted to five points: the Gauss-Newton covariance equals the
    /// textbook `s^2 (X^T X)^-1` (ordinary least squares), to rounding.
    #[test]
    fn gauss_newton_is_the_textbook_ols_covariance() {
        let xs = [0.0, 1.0, 2.0, 3.0, 4.0];
        let ys = [0.1, 0.9, 2.2, 2.8, 4.1];
        // y = a + b x: residuals a + b x - y at the least-squares solution
        let (n, sx, sy, sxx, sxy) = xs
            .iter()
            .zip(&ys)
            .fold((0.0, 0.0, 0.0, 0.0, 0.0), |a, (x, y)| {
                (a.0 + 1.0, a.1 + x, a.2 + y, a.3 + x * x, a.4 + x * y)
            });
        let b = (n * sxy - sx * sy) / (n * sxx - sx * sx);
        let a = (sy - b * sx) / n;
        let jac: Vec<f64> = xs.iter().flat_map(|x| [1.0, *x]).collect();
        let r: Vec<f64> = xs.iter().zip(&ys).map(|(x, y)| a + b * x - y).collect();
        let lin = Linearised {
            jac: &jac,
            r: &r,
            n: 2,
            scales: &[1.0, 1.0],
            clusters: None,
        };
        let u = single(&lin, Estimator::GaussNewton).unwrap();
        let s2 = r.iter().map(|v| v * v).sum::<f64>() / 3.0;
        let det = n * sxx - sx * sx;
        let want = [[sxx / det, -sx / det], [-sx / det, n / det]];
        for (i, row) in want.iter().enumerate() {
            for (j, w) in row.iter().enumerate() {
                assert!((u.cov[(i, j)] - s2 * w).abs() < 1e-14, "{i} {j}");
            }
        }
        assert_eq!(u.null.ncols(), 0);
    }

    /// A column the rows do not see is a null direction; with a constraint on it the
    /// projection leaves the determined block unchanged (the constraint `x_1 = 0` is along
    /// the null direction itself) and zero variance on the constrained parameter.
    #[test]
    fn a_gauge_is_fixed_by_its_constraint_and_an_excess_is_refused() {
        let jac = vec![1.0, 0.0, 2.0, 0.0, 3.0, 0.0];
        let r = vec![0.1, -0.2, 0.1];
        let lin = Linearised {
            jac: &jac,
            r: &r,
            n: 2,
            scales: &[1.0, 1.0],
            clusters: None,
        };
        let u = single(&lin, Estimator::GaussNewton).unwrap();
        assert_eq!(u.null.ncols(), 1);
        let (cov, g) = fix_gauge(&u, &[vec![0.5, 1.0]], 1).unwrap();
        assert_eq!(
            g,
            Gauge {
                fixed: 1,
                unfixed: 0
            }
        );
        // x_1 = -0.5 x_0 on the constraint: Var(x_1) = 0.25 Var(x_0), Cov = -0.5 Var(x_0)
        let v0 = cov[(0, 0)];
        assert!((cov[(1, 1)] - 0.25 * v0).abs() < 1e-15 * v0.max(1.0));
        assert!((cov[(0, 1)] + 0.5 * v0).abs() < 1e-15 * v0.max(1.0));
        let e = fix_gauge(&u, &[], 0).unwrap_err().to_string();
        assert!(e.contains("1 parameter direction(s) undetermined"), "{e}");
    }
}

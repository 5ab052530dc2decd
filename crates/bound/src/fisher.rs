//! The Fisher information of the sensor parameters for one stand, with the nuisances
//! (free toolfaces, reference-angle errors, a free dip) eliminated, and its generalised
//! inverse on the identifiable subspace.

use crate::error::{Error, Result};
use crate::param::{N_FULL, full_index, full_jacobian};
use crate::stand::{Readings, Stand};
use model::attitude::{ry, rz};
use model::{Attitude, EarthField, Parameterisation, ProbeErrors};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};

/// Whether the stand records the toolface of each position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Toolface {
    /// INC, AZ and TF recorded: the attitudes are known.
    Known,
    /// Only INC and AZ recorded: one free toolface per position, shared by both sensors'
    /// readings of that position.
    Free,
}

/// Relative eigenvalue (of the Jacobi-scaled information, whose diagonal is 1) at or below
/// which a direction counts as not identified. The eigenvalues are computed to an absolute
/// accuracy of about `n eps lambda_max` (~1e-14 lambda_max for n = 25), so 1e-9 leaves a
/// margin of 1e5 over round-off; a direction this weak has a variance 1e9 times that of
/// the best-determined one, i.e. the stand does not determine it.
pub const RANK_TOL: f64 = 1e-9;

/// Relative size, `|w_s . z| / |w_s|` in Jacobi-scaled coordinates, below which an angle
/// gradient counts as orthogonal to a null direction `z`. Exact gauges give ~1e-12 (the
/// error of a computed eigenvector, ~eps / relative gap); a genuinely unidentified
/// direction that moves the angle gives a projection of order one.
pub const GAUGE_TOL: f64 = 1e-6;

/// One diagonal block of the information, Jacobi-scaled and factored.
#[derive(Debug, Clone)]
struct Block {
    start: usize,
    /// `D_j = 1 / sqrt(F_jj)` (1 where `F_jj = 0`).
    scale: DVector<f64>,
    kind: Factor,
}

/// How a block's scaled information `D F D` is factored.
#[derive(Debug, Clone)]
enum Factor {
    /// Proven to have full rank (see [`factor`]): the inverse of its Cholesky factor,
    /// `(D F D)^-1 = L^-T L^-1`.
    Cholesky {
        l_inv: DMatrix<f64>,
        /// `L^-1` row by row, lower triangle only (row i at offset i (i + 1) / 2).
        packed: Vec<f64>,
    },
    /// Eigen-decomposed, with the null directions marked.
    Eigen {
        vectors: DMatrix<f64>,
        values: DVector<f64>,
        null: Vec<bool>,
    },
}

/// The Fisher information of one stand's sensor parameters `(Kg, Og, Km, Om)` in a
/// parameterisation, at the truth, with the nuisances eliminated by Schur complements.
#[derive(Debug, Clone)]
pub struct Fisher {
    /// The parameterisation of each sensor.
    pub param: Parameterisation,
    /// Whether the toolfaces were known or free.
    pub toolface: Toolface,
    /// Whether the dip was a free nuisance parameter.
    pub dip_free: bool,
    /// The information matrix (nuisances eliminated), in the parameterisation's units.
    pub information: DMatrix<f64>,
    /// Numerical rank of the information (see [`RANK_TOL`]).
    pub rank: usize,
    /// Unit basis of its null space (columns, parameter coordinates): the combinations the
    /// stand does not determine (gauges and genuinely unidentified directions).
    pub null_space: DMatrix<f64>,
    pub(crate) truth: ProbeErrors,
    pub(crate) field: EarthField,
    pub(crate) sigma_g: f64,
    pub(crate) sigma_m: f64,
    /// `d(full)/dp` per sensor, by columns: the non-zero `(full index, value)` pairs.
    pub(crate) p_g: Vec<Vec<(usize, f64)>>,
    pub(crate) p_m: Vec<Vec<(usize, f64)>>,
    blocks: Vec<Block>,
}

/// A parameter gradient that has a component along a null direction: the angle it belongs
/// to has no finite bound on this stand.
#[derive(Debug, Clone, PartialEq)]
pub struct NotOrthogonal {
    /// The null direction it sees, described by its parameters.
    pub combination: String,
}

/// `u = C [0, 0, 1]` and `v = C f` for the attitude's `C = Rz(TF) Ry(INC) Rz(AZ)`, in closed
/// form (three sin_cos, no matrix products).
pub(crate) fn probe_vectors(a: &Attitude, f: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let (u, v, _) = probe_vectors2(a, f, None);
    (u, v)
}

/// As [`probe_vectors`], and `C f2` from the same sines and cosines when asked.
pub(crate) fn probe_vectors2(
    a: &Attitude,
    f: &Vector3<f64>,
    f2: Option<&Vector3<f64>>,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
    let (si, ci) = numeric::sin_cos(a.inc);
    let (sa, ca) = numeric::sin_cos(a.az);
    let (st, ct) = numeric::sin_cos(a.tf);
    let u = Vector3::new(-ct * si, st * si, ci);
    // Rz(AZ) f, then Ry(INC), then Rz(TF)
    let apply = |f: &Vector3<f64>| {
        let (x1, y1, z1) = (ca * f.x + sa * f.y, -sa * f.x + ca * f.y, f.z);
        let (x2, z2) = (ci * x1 - si * z1, si * x1 + ci * z1);
        Vector3::new(ct * x2 + st * y1, -st * x2 + ct * y1, z2)
    };
    let v2 = f2.map_or_else(Vector3::zeros, apply);
    (u, apply(f), v2)
}

/// `dRz(a)/da`.
fn drz(a: f64) -> Matrix3<f64> {
    let (s, c) = a.sin_cos();
    Matrix3::new(-s, c, 0.0, -c, -s, 0.0, 0.0, 0.0, 0.0)
}

/// `dRy(i)/di`.
fn dry(i: f64) -> Matrix3<f64> {
    let (s, c) = i.sin_cos();
    Matrix3::new(-s, 0.0, -c, 0.0, 0.0, 0.0, c, 0.0, -s)
}

/// Per position: the derivatives of `u = C e_z` and `v = C f` with respect to the
/// attitude angles `[INC, AZ, TF]`.
fn attitude_derivatives(a: &Attitude, f: &Vector3<f64>) -> [(Vector3<f64>, Vector3<f64>); 3] {
    let ez = Vector3::new(0.0, 0.0, 1.0);
    let (rtf, riy, raz) = (rz(a.tf), ry(a.inc), rz(a.az));
    let d_inc = rtf * dry(a.inc);
    let d_az = rtf * riy * drz(a.az);
    let d_tf = drz(a.tf) * riy;
    [
        (d_inc * ez, d_inc * raz * f),
        (d_az * ez, d_az * f),
        (d_tf * raz * ez, d_tf * raz * f),
    ]
}

/// The Fisher information of the sensor parameters for `stand`, at the true errors
/// `truth`, in parameterisation `param`.
///
/// The model is `G'_i = Kg u_i + Og + n`, `M''_i = Km v_i + Om + n` with iid Gaussian
/// noise of standard deviation `sigma_g`, `sigma_m` per component. With
/// [`Toolface::Free`] each position's toolface is a nuisance shared by both readings;
/// with `dip_free` the dip is one more nuisance; a non-zero `stand.reference_sigma` makes
/// the recorded angles nuisances with a Gaussian prior. All are eliminated by Schur
/// complements, position by position (O(N)).
pub fn fisher(
    stand: &Stand,
    truth: &ProbeErrors,
    param: Parameterisation,
    toolface: Toolface,
    dip_free: bool,
) -> Result<Fisher> {
    stand.validate()?;
    // linearisation point and parameterisation Jacobians
    let pg = param
        .pack(&truth.acc)
        .map_err(|source| Error::NotRepresentable {
            sensor: "Kg",
            param: param.name(),
            source,
        })?;
    let pm = param
        .pack(&truth.mag)
        .map_err(|source| Error::NotRepresentable {
            sensor: "Km",
            param: param.name(),
            source,
        })?;
    truth.acc.corrector("Kg")?;
    truth.mag.corrector("Km")?;
    let p_g = sparse_columns(&full_jacobian(param, &pg));
    let p_m = sparse_columns(&full_jacobian(param, &pm));

    let wg = 1.0 / (stand.sigma_g * stand.sigma_g);
    let wm = match stand.readings {
        Readings::Both => 1.0 / (stand.sigma_m * stand.sigma_m),
        Readings::AccelerometerOnly => 0.0,
    };
    let (kg, km) = (truth.acc.k, truth.mag.k);
    let fref = stand.field.in_reference();
    let (sd, cd) = stand.field.dip.sin_cos();
    let fdip = Vector3::new(-sd, 0.0, cd) * stand.field.b;

    // nuisances per position: (angle index in [INC, AZ, TF], prior precision)
    let mut nuisances: Vec<(usize, f64)> = Vec::with_capacity(3);
    for (k, &s) in stand.reference_sigma.iter().enumerate() {
        if k == 2 && toolface == Toolface::Free {
            nuisances.push((2, 0.0));
        } else if s > 0.0 {
            nuisances.push((k, 1.0 / (s * s)));
        }
    }

    let ne = 2 * N_FULL + usize::from(dip_free);
    let dip = 2 * N_FULL;
    let mut f = DMatrix::<f64>::zeros(ne, ne);
    let mut sg = Matrix4::<f64>::zeros();
    let mut sm = Matrix4::<f64>::zeros();
    let mut qv = nalgebra::Matrix3x4::<f64>::zeros();
    let mut qq = 0.0;
    let mut cross = [
        DVector::<f64>::zeros(ne),
        DVector::zeros(ne),
        DVector::zeros(ne),
    ];

    // P = blockdiag(P_g, P_m, [1]) by sparse columns (1-2 entries a column for symmetric,
    // 1-3 for axes): F_p = P^T F P and the eliminated rows e_p = P^T e
    let ns = param.n_sensor();
    let np = 2 * ns;
    let mut cols: Vec<Vec<(usize, f64)>> = Vec::with_capacity(np + 1);
    cols.extend(p_g.iter().cloned());
    cols.extend(
        p_m.iter()
            .map(|c| c.iter().map(|&(i, v)| (N_FULL + i, v)).collect()),
    );
    if dip_free {
        cols.push(vec![(dip, 1.0)]);
    }
    let npe = cols.len();
    // the rows e_p of every position's update F_p -= sum e_p e_p^T, stored by parameter
    // (column), so that the sum is a set of long dot products formed once after the loop
    let rows = stand.positions.len() * nuisances.len();
    let mut ecols = vec![0.0; npe * rows];
    for (pos, a) in stand.positions.iter().enumerate() {
        let (u, v, vdip) = probe_vectors2(a, &fref, dip_free.then_some(&fdip));
        let ut = Vector4::new(u.x, u.y, u.z, 1.0);
        let vt = Vector4::new(v.x, v.y, v.z, 1.0);
        sg.ger(1.0, &ut, &ut, 1.0);
        sm.ger(1.0, &vt, &vt, 1.0);
        let q = if dip_free {
            let q = km * vdip;
            qv.ger(1.0, &q, &vt, 1.0);
            qq += q.norm_squared();
            q
        } else {
            Vector3::zeros()
        };
        if nuisances.is_empty() {
            continue;
        }
        // observation-space columns of the nuisances and their information block; the
        // toolface turns u and v about the probe z axis: du/dTF = (u_y, -u_x, 0)
        let d = if nuisances.iter().any(|&(angle, _)| angle != 2) {
            attitude_derivatives(a, &fref)
        } else {
            let z = Vector3::zeros();
            [
                (z, z),
                (z, z),
                (Vector3::new(u.y, -u.x, 0.0), Vector3::new(v.y, -v.x, 0.0)),
            ]
        };
        let k = nuisances.len();
        let mut bg = [Vector3::zeros(); 3];
        let mut bm = [Vector3::zeros(); 3];
        for (j, &(angle, _)) in nuisances.iter().enumerate() {
            bg[j] = kg * d[angle].0;
            bm[j] = km * d[angle].1;
        }
        let mut n = [[0.0; 3]; 3];
        for i in 0..k {
            for j in 0..=i {
                n[i][j] = wg * bg[i].dot(&bg[j]) + wm * bm[i].dot(&bm[j]);
            }
            n[i][i] += nuisances[i].1;
        }
        // cross information with the (full) parameters
        for j in 0..k {
            let col = &mut cross[j];
            let (xg, xm) = (bg[j] * wg, bm[j] * wm);
            for r in 0..3 {
                for cc in 0..4 {
                    col[full_index(r, cc)] = xg[r] * ut[cc];
                    col[N_FULL + full_index(r, cc)] = xm[r] * vt[cc];
                }
            }
            if dip_free {
                col[dip] = wm * q.dot(&bm[j]);
            }
        }
        // guarded Cholesky of the k x k block: E = C L^-T, F -= E E^T
        let mut l = [[0.0; 3]; 3];
        let mut keep = [false; 3];
        for j in 0..k {
            let s = n[j][j] - l[j][..j].iter().map(|x| x * x).sum::<f64>();
            // a nuisance the readings do not see (e.g. the toolface of a vertical
            // position with the accelerometer alone) carries no cross information either
            if s <= 1e-14 * n[j][j].max(f64::MIN_POSITIVE) {
                continue;
            }
            let ljj = s.sqrt();
            l[j][j] = ljj;
            keep[j] = true;
            for i in (j + 1)..k {
                let t = n[i][j]
                    - l[i][..j]
                        .iter()
                        .zip(&l[j][..j])
                        .map(|(a, b)| a * b)
                        .sum::<f64>();
                l[i][j] = t / ljj;
            }
        }
        for j in 0..k {
            if !keep[j] {
                continue;
            }
            let (done, rest) = cross.split_at_mut(j);
            let e = &mut rest[0];
            for (a, ea) in done.iter().enumerate() {
                if keep[a] {
                    e.axpy(-l[j][a], ea, 1.0);
                }
            }
            *e /= l[j][j];
            let row = pos * k + j;
            for (c, col) in cols.iter().enumerate() {
                ecols[c * rows + row] = col.iter().map(|&(i, v)| v * e[i]).sum();
            }
        }
    }

    // the known part: I3 (x) S per sensor, and the dip's row
    for r in 0..3 {
        for a in 0..4 {
            for b in 0..4 {
                let (i, j) = (full_index(r, a), full_index(r, b));
                if i <= j {
                    f[(i, j)] += wg * sg[(a, b)];
                    f[(N_FULL + i, N_FULL + j)] += wm * sm[(a, b)];
                }
            }
        }
    }
    if dip_free {
        for r in 0..3 {
            for cc in 0..4 {
                f[(N_FULL + full_index(r, cc), dip)] += wm * qv[(r, cc)];
            }
        }
        f[(dip, dip)] += wm * qq;
    }
    f.fill_lower_triangle_with_upper_triangle();

    // to the parameterisation: F_p = P^T F P
    let mut fp = if param == Parameterisation::Full {
        f
    } else {
        let mut out = DMatrix::<f64>::zeros(npe, npe);
        for b in 0..npe {
            for a in 0..=b {
                let mut x = 0.0;
                for &(i, pi) in &cols[a] {
                    for &(j, pj) in &cols[b] {
                        x += pi * pj * f[(i, j)];
                    }
                }
                out[(a, b)] = x;
                out[(b, a)] = x;
            }
        }
        out
    };
    // the nuisances' Schur complement: F_p -= E_p^T E_p
    if rows > 0 {
        for b in 0..npe {
            let eb = &ecols[b * rows..(b + 1) * rows];
            for a in 0..=b {
                let x = crate::dot(&ecols[a * rows..(a + 1) * rows], eb);
                fp[(a, b)] -= x;
                if a != b {
                    fp[(b, a)] -= x;
                }
            }
        }
    }
    if dip_free {
        let fdd = fp[(np, np)];
        if fdd > 0.0 {
            let col: DVector<f64> = fp.view((0, np), (np, 1)).column(0).into_owned();
            let mut top = fp.view_mut((0, 0), (np, np));
            top.ger(-1.0 / fdd, &col, &col, 1.0);
        }
        fp = fp.view((0, 0), (np, np)).into_owned();
    }

    // the accelerometer and magnetometer blocks separate when nothing couples them
    let separable = toolface == Toolface::Known && stand.reference_sigma.iter().all(|&s| s == 0.0);
    let ranges: Vec<(usize, usize)> = if separable {
        vec![(0, ns), (ns, ns)]
    } else {
        vec![(0, np)]
    };
    let blocks: Vec<Block> = ranges
        .into_iter()
        .map(|(start, len)| factor(&fp, start, len))
        .collect();
    let mut null_cols = Vec::new();
    for b in &blocks {
        if let Factor::Eigen { vectors, null, .. } = &b.kind {
            for (k, &is_null) in null.iter().enumerate() {
                if is_null {
                    let mut z = DVector::zeros(np);
                    for j in 0..b.scale.len() {
                        z[b.start + j] = b.scale[j] * vectors[(j, k)];
                    }
                    let nz = z.norm();
                    null_cols.push(z / nz);
                }
            }
        }
    }
    let null_space = if null_cols.is_empty() {
        DMatrix::zeros(np, 0)
    } else {
        DMatrix::from_columns(&null_cols)
    };
    Ok(Fisher {
        param,
        toolface,
        dip_free,
        information: fp,
        rank: np - null_cols.len(),
        null_space,
        truth: *truth,
        field: stand.field,
        sigma_g: stand.sigma_g,
        sigma_m: stand.sigma_m,
        p_g,
        p_m,
        blocks,
    })
}

/// The non-zero entries of each column of a (dense) matrix.
fn sparse_columns(p: &DMatrix<f64>) -> Vec<Vec<(usize, f64)>> {
    p.column_iter()
        .map(|c| {
            c.iter()
                .enumerate()
                .filter(|(_, v)| **v != 0.0)
                .map(|(i, &v)| (i, v))
                .collect()
        })
        .collect()
}

/// Jacobi-scale and factor one diagonal block of `f`.
///
/// Fast path: a Cholesky factorisation of the scaled block `A = D F D`; it proves full
/// rank in the sense of [`RANK_TOL`] when `trace(A^-1) = |L^-1|_F^2 <= 1 / RANK_TOL`,
/// since `1 / lambda_min = |A^-1|_2 <= trace(A^-1)`. Otherwise (a gauge, a weak
/// direction, or a failed factorisation) the symmetric eigen-decomposition decides.
fn factor(f: &DMatrix<f64>, start: usize, len: usize) -> Block {
    let scale = DVector::from_fn(len, |j, _| {
        let d = f[(start + j, start + j)];
        if d > 0.0 { 1.0 / d.sqrt() } else { 1.0 }
    });
    let fs = DMatrix::from_fn(len, len, |i, j| {
        scale[i] * f[(start + i, start + j)] * scale[j]
    });
    if let Some(ch) = fs.clone().cholesky() {
        let l = ch.l();
        if let Some(l_inv) = l.solve_lower_triangular(&DMatrix::identity(len, len)) {
            let trace_inv = l_inv.norm_squared();
            if trace_inv.is_finite() && trace_inv * RANK_TOL <= 1.0 {
                return Block {
                    start,
                    scale,
                    kind: Factor::Cholesky {
                        packed: (0..len)
                            .flat_map(|i| (0..=i).map(move |j| (i, j)))
                            .map(|(i, j)| l_inv[(i, j)])
                            .collect(),
                        l_inv,
                    },
                };
            }
        }
    }
    let eig = fs.symmetric_eigen();
    let max = eig.eigenvalues.iter().fold(0.0_f64, |m, &v| m.max(v));
    let null = eig
        .eigenvalues
        .iter()
        .map(|&v| max <= 0.0 || v <= RANK_TOL * max)
        .collect();
    Block {
        start,
        scale,
        kind: Factor::Eigen {
            vectors: eig.eigenvectors,
            values: eig.eigenvalues,
            null,
        },
    }
}

impl Fisher {
    /// Number of parameters.
    pub fn n_params(&self) -> usize {
        2 * self.param.n_sensor()
    }

    /// Parameter names, accelerometer first (`Kg_..`, `Og_..`, `Km_..`, `Om_..`).
    pub fn names(&self) -> Vec<String> {
        let mut names = self.param.sensor_names("Kg", "Og");
        names.extend(self.param.sensor_names("Km", "Om"));
        names
    }

    /// The generalised inverse on the identifiable subspace, `D (D F D)^+ D` with the
    /// Jacobi scaling `D = diag(F)^-1/2`: for every gradient `w` orthogonal to the null
    /// space, `w Sigma w^T` is the same for every generalised inverse of F, and it is the
    /// Cramer-Rao bound of `w . p`. Equal to `F^-1` when F has full rank.
    pub fn covariance(&self) -> DMatrix<f64> {
        let n = self.n_params();
        let mut s = DMatrix::zeros(n, n);
        for b in &self.blocks {
            let m = b.scale.len();
            let inner = match &b.kind {
                Factor::Cholesky { l_inv, .. } => l_inv.tr_mul(l_inv),
                Factor::Eigen {
                    vectors,
                    values,
                    null,
                } => {
                    let mut a = DMatrix::zeros(m, m);
                    for (k, &is_null) in null.iter().enumerate() {
                        if !is_null {
                            let z = vectors.column(k);
                            a.ger(1.0 / values[k], &z, &z, 1.0);
                        }
                    }
                    a
                }
            };
            for i in 0..m {
                for j in 0..m {
                    s[(b.start + i, b.start + j)] = b.scale[i] * inner[(i, j)] * b.scale[j];
                }
            }
        }
        s
    }

    /// `w1 Sigma w2^T` for parameter gradients (length [`Self::n_params`]), or the null
    /// direction one of them sees.
    pub fn bilinear(&self, w1: &[f64], w2: &[f64]) -> std::result::Result<f64, NotOrthogonal> {
        let mut n1 = 0.0;
        let mut n2 = 0.0;
        for b in &self.blocks {
            for j in 0..b.scale.len() {
                n1 += (b.scale[j] * w1[b.start + j]).powi(2);
                n2 += (b.scale[j] * w2[b.start + j]).powi(2);
            }
        }
        let (n1, n2) = (n1.sqrt(), n2.sqrt());
        let mut total = 0.0;
        let mut ws1 = [0.0; 2 * N_FULL];
        let mut ws2 = [0.0; 2 * N_FULL];
        for b in &self.blocks {
            let m = b.scale.len();
            let mut any = false;
            for j in 0..m {
                ws1[j] = b.scale[j] * w1[b.start + j];
                ws2[j] = b.scale[j] * w2[b.start + j];
                any |= ws1[j] != 0.0 || ws2[j] != 0.0;
            }
            if !any {
                // e.g. the inclination's gradient on the magnetometer block
                continue;
            }
            match &b.kind {
                Factor::Cholesky { packed, .. } => {
                    // (L^-1 ws1) . (L^-1 ws2), L^-1 lower triangular, packed by rows
                    let mut off = 0;
                    for i in 0..m {
                        let row = &packed[off..off + i + 1];
                        off += i + 1;
                        let (mut y1, mut y2) = (0.0, 0.0);
                        for (l, (a, c)) in row.iter().zip(ws1.iter().zip(&ws2)) {
                            y1 += l * a;
                            y2 += l * c;
                        }
                        total += y1 * y2;
                    }
                }
                Factor::Eigen {
                    vectors,
                    values,
                    null,
                } => {
                    for (k, &is_null) in null.iter().enumerate() {
                        let z = vectors.column(k);
                        let (mut y1, mut y2) = (0.0, 0.0);
                        for j in 0..m {
                            y1 += z[j] * ws1[j];
                            y2 += z[j] * ws2[j];
                        }
                        if is_null {
                            if y1.abs() > GAUGE_TOL * n1 || y2.abs() > GAUGE_TOL * n2 {
                                return Err(NotOrthogonal {
                                    combination: self.describe(b.start, &z.into_owned()),
                                });
                            }
                        } else {
                            total += y1 * y2 / values[k];
                        }
                    }
                }
            }
        }
        Ok(total)
    }

    /// `w_t Sigma w_t^T` for `count` gradients stored one after the other in `grads`
    /// (gradient t at `t * n_params`), or the first null direction one of them sees.
    /// Batched: the triangular (or eigenvector) products run over all gradients at once,
    /// which vectorises where one gradient at a time is a chain of dependent additions.
    pub fn variances(
        &self,
        grads: &[f64],
        count: usize,
    ) -> std::result::Result<Vec<f64>, NotOrthogonal> {
        let n = self.n_params();
        let mut var = vec![0.0; count];
        if count == 0 {
            return Ok(var);
        }
        // scaled gradients, parameter-major: ws[j * count + t]
        let mut ws = vec![0.0; n * count];
        let mut norms = vec![0.0; count];
        for b in &self.blocks {
            for j in 0..b.scale.len() {
                let (s, g) = (b.scale[j], b.start + j);
                for t in 0..count {
                    let x = s * grads[t * n + g];
                    ws[g * count + t] = x;
                    norms[t] += x * x;
                }
            }
        }
        for x in &mut norms {
            *x = x.sqrt();
        }
        let mut y = vec![0.0; count];
        for b in &self.blocks {
            let m = b.scale.len();
            let rows = |j: usize| &ws[(b.start + j) * count..(b.start + j + 1) * count];
            if ws[b.start * count..(b.start + m) * count]
                .iter()
                .all(|&x| x == 0.0)
            {
                continue;
            }
            match &b.kind {
                Factor::Cholesky { packed, .. } => {
                    let mut off = 0;
                    for i in 0..m {
                        y.fill(0.0);
                        for (j, &l) in packed[off..off + i + 1].iter().enumerate() {
                            for (yt, &x) in y.iter_mut().zip(rows(j)) {
                                *yt += l * x;
                            }
                        }
                        off += i + 1;
                        for (v, &yt) in var.iter_mut().zip(&y) {
                            *v += yt * yt;
                        }
                    }
                }
                Factor::Eigen {
                    vectors,
                    values,
                    null,
                } => {
                    for (k, &is_null) in null.iter().enumerate() {
                        y.fill(0.0);
                        for j in 0..m {
                            let z = vectors[(j, k)];
                            for (yt, &x) in y.iter_mut().zip(rows(j)) {
                                *yt += z * x;
                            }
                        }
                        if is_null {
                            if y.iter()
                                .zip(&norms)
                                .any(|(yt, nt)| yt.abs() > GAUGE_TOL * nt)
                            {
                                return Err(NotOrthogonal {
                                    combination: self
                                        .describe(b.start, &vectors.column(k).into_owned()),
                                });
                            }
                        } else {
                            let inv = 1.0 / values[k];
                            for (v, &yt) in var.iter_mut().zip(&y) {
                                *v += yt * yt * inv;
                            }
                        }
                    }
                }
            }
        }
        Ok(var)
    }

    /// `w Sigma w^T`, or the null direction `w` sees.
    pub fn variance(&self, w: &[f64]) -> std::result::Result<f64, NotOrthogonal> {
        self.bilinear(w, w)
    }

    /// The null directions, each described by its largest parameter loadings.
    pub fn unidentified(&self) -> Vec<String> {
        let mut v = Vec::new();
        for b in &self.blocks {
            if let Factor::Eigen { vectors, null, .. } = &b.kind {
                for (k, &is_null) in null.iter().enumerate() {
                    if is_null {
                        v.push(self.describe(b.start, &vectors.column(k).into_owned()));
                    }
                }
            }
        }
        v
    }

    /// A null direction (a block's scaled eigenvector `z`, from parameter `start` on) as
    /// `0.50 Kg_xy - 0.50 Kg_yx + ...` (Jacobi-scaled loadings, the largest first, those
    /// within a tenth of the largest).
    fn describe(&self, start: usize, z: &DVector<f64>) -> String {
        let m = z.len();
        let names = self.names();
        let max = z.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let mut idx: Vec<usize> = (0..m).filter(|&j| z[j].abs() >= 0.1 * max).collect();
        idx.sort_by(|&a, &c| z[c].abs().total_cmp(&z[a].abs()));
        let sign = if z[idx[0]] < 0.0 { -1.0 } else { 1.0 };
        let mut s = String::new();
        for (n, &j) in idx.iter().take(8).enumerate() {
            let c = sign * z[j];
            if n == 0 {
                s.push_str(&format!("{c:.2} {}", names[start + j]));
            } else {
                let op = if c < 0.0 { '-' } else { '+' };
                s.push_str(&format!(" {op} {:.2} {}", c.abs(), names[start + j]));
            }
        }
        if idx.len() > 8 {
            s.push_str(" + ...");
        }
        s.push_str(" (Jacobi-scaled loadings)");
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use model::{field_probe, gravity_probe};

    #[test]
    fn closed_form_probe_vectors_match_the_rotation() {
        let f = EarthField::from_degrees(1.3, 57.0);
        for k in 0..50 {
            let x = k as f64;
            let a = Attitude::from_degrees(3.7 * x, 7.3 * x + 1.0, 11.9 * x + 2.0);
            let (u, v) = probe_vectors(&a, &f.in_reference());
            // the same products in another order: round-off only
            assert!((u - gravity_probe(&a)).norm() < 1e-15);
            assert!((v - field_probe(&a, &f)).norm() < 1e-15);
        }
    }
}

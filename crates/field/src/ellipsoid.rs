//! Ellipsoid fit of one sensor: the direct algebraic fit of Li and Griffiths (2004), then a
//! nonlinear refinement of `|A (v - O)| = 1` by TRR. `A = K^-1` comes out symmetric: the
//! sensor's calibration up to a rotation (any `Q A` fits as well).

use crate::error::{Error, Result};
use nalgebra::{Matrix3, SMatrix, SVector, SymmetricEigen, Vector3};

/// Li and Griffiths' constraint parameter: `k J - I^2 = 1` guarantees an ellipsoid whose
/// shortest semi-axis is at least half the longest (k = 4, their recommended value).
const LG_K: f64 = 4.0;

/// Smallest accepted ratio of the smallest to the largest principal standard deviation of
/// one sensor's readings. Below it the shots lie within ~3 deg of one plane (0.05 rad), and
/// the ellipsoid's extent across the plane is set by the noise alone.
pub const PLANAR_MIN_RATIO: f64 = 0.05;

/// Smallest accepted second-smallest relative singular value of the normalised design
/// matrix `[x^2 .. 1]`. One singular value is ~0 (the fit); a second one near zero means a
/// second quadric fits too. Spread layouts give ~1e-2..1e-1; 1e-4 is below any usable one.
pub const DESIGN_MIN_RATIO: f64 = 1e-4;

/// A symmetric matrix from its 6 entries `[xx, yy, zz, xy, xz, yz]`.
pub fn sym_from(p: &[f64]) -> Matrix3<f64> {
    Matrix3::new(p[0], p[3], p[4], p[3], p[1], p[5], p[4], p[5], p[2])
}

/// The 6 entries `[xx, yy, zz, xy, xz, yz]` of a (symmetric) matrix.
pub fn sym_to(a: &Matrix3<f64>) -> [f64; 6] {
    [
        a[(0, 0)],
        a[(1, 1)],
        a[(2, 2)],
        0.5 * (a[(0, 1)] + a[(1, 0)]),
        0.5 * (a[(0, 2)] + a[(2, 0)]),
        0.5 * (a[(1, 2)] + a[(2, 1)]),
    ]
}

/// One sensor's ellipsoid: `|a (v - o)| = 1` on the readings, `a` symmetric positive
/// definite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ellipsoid {
    /// `K^-1` in the sensor's own symmetric gauge.
    pub a: Matrix3<f64>,
    /// The centre (offset), raw units.
    pub o: Vector3<f64>,
}

/// Check that the readings span 3-D space (not one plane).
pub fn check_spread(v: &[Vector3<f64>], sensor: &'static str) -> Result<()> {
    let n = v.len() as f64;
    let c = v.iter().sum::<Vector3<f64>>() / n;
    let cov = v
        .iter()
        .map(|x| (x - c) * (x - c).transpose())
        .sum::<Matrix3<f64>>()
        / n;
    let ev = SymmetricEigen::new(cov).eigenvalues;
    let (lo, hi) = ev
        .iter()
        .fold((f64::INFINITY, 0.0_f64), |(l, h), &e| (l.min(e), h.max(e)));
    let ratio = (lo.max(0.0) / hi).sqrt();
    if ratio.is_nan() || ratio < PLANAR_MIN_RATIO {
        return Err(Error::Planar {
            sensor,
            ratio: if ratio.is_finite() { ratio } else { 0.0 },
            needed: PLANAR_MIN_RATIO,
        });
    }
    Ok(())
}

/// The direct algebraic fit (Li and Griffiths 2004, with `k = 4`).
///
/// Readings are centred and scaled first (mean, rms radius), so the design matrix is well
/// conditioned whatever the units; the result is mapped back to raw units.
pub fn algebraic(v: &[Vector3<f64>], sensor: &'static str) -> Result<Ellipsoid> {
    if v.len() < 9 {
        return Err(Error::TooFewShots {
            found: v.len(),
            needed: 9,
            why: "an ellipsoid has 9 parameters",
        });
    }
    check_spread(v, sensor)?;
    let n = v.len() as f64;
    let c = v.iter().sum::<Vector3<f64>>() / n;
    let s = (v.iter().map(|x| (x - c).norm_squared()).sum::<f64>() / n).sqrt();
    // S = D D^T with D's columns [x^2, y^2, z^2, 2yz, 2xz, 2xy, 2x, 2y, 2z, 1].
    let mut sm = SMatrix::<f64, 10, 10>::zeros();
    for x in v {
        let u = (x - c) / s;
        let d = SVector::<f64, 10>::from([
            u.x * u.x,
            u.y * u.y,
            u.z * u.z,
            2.0 * u.y * u.z,
            2.0 * u.x * u.z,
            2.0 * u.x * u.y,
            2.0 * u.x,
            2.0 * u.y,
            2.0 * u.z,
            1.0,
        ]);
        sm += d * d.transpose();
    }
    // Degeneracy: singular values of D are the square roots of S's eigenvalues.
    let mut ev: Vec<f64> = SymmetricEigen::new(sm)
        .eigenvalues
        .iter()
        .copied()
        .collect();
    ev.sort_by(f64::total_cmp);
    let ratio = (ev[1].max(0.0) / ev[9]).sqrt();
    if ratio.is_nan() || ratio < DESIGN_MIN_RATIO {
        return Err(Error::EllipsoidUndetermined {
            sensor,
            ratio: if ratio.is_finite() { ratio } else { 0.0 },
            needed: DESIGN_MIN_RATIO,
        });
    }
    let s11: SMatrix<f64, 6, 6> = sm.fixed_view::<6, 6>(0, 0).into();
    let s12: SMatrix<f64, 6, 4> = sm.fixed_view::<6, 4>(0, 6).into();
    let s22: SMatrix<f64, 4, 4> = sm.fixed_view::<4, 4>(6, 6).into();
    let s22_inv = s22.try_inverse().ok_or(Error::EllipsoidUndetermined {
        sensor,
        ratio: 0.0,
        needed: DESIGN_MIN_RATIO,
    })?;
    let mut m = s11 - s12 * s22_inv * s12.transpose();
    m = (m + m.transpose()) * 0.5;
    // Noiseless readings make M singular (an exact fit): a ridge far below any noise keeps
    // the Cholesky factor finite; the nonlinear refinement removes its effect.
    let ridge = 1e-12 * m.trace().abs().max(f64::MIN_POSITIVE);
    for i in 0..6 {
        m[(i, i)] += ridge;
    }
    let l = m.cholesky().ok_or(Error::EllipsoidUndetermined {
        sensor,
        ratio,
        needed: DESIGN_MIN_RATIO,
    })?;
    let kk = LG_K / 2.0 - 1.0;
    let mut c1 = SMatrix::<f64, 6, 6>::zeros();
    for i in 0..3 {
        for j in 0..3 {
            c1[(i, j)] = if i == j { -1.0 } else { kk };
        }
        c1[(i + 3, i + 3)] = -LG_K;
    }
    // M v = lambda C1 v  <=>  L^-1 C1 L^-T y = (1/lambda) y with y = L^T v; the wanted
    // solution is the one positive eigenvalue (C1 has exactly one).
    let lmat = l.l();
    let linv = lmat.try_inverse().ok_or(Error::EllipsoidUndetermined {
        sensor,
        ratio,
        needed: DESIGN_MIN_RATIO,
    })?;
    let mut b = linv * c1 * linv.transpose();
    b = (b + b.transpose()) * 0.5;
    let eig = SymmetricEigen::new(b);
    let (imax, _) =
        eig.eigenvalues
            .iter()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |(bi, bv), (i, &e)| {
                if e > bv { (i, e) } else { (bi, bv) }
            });
    let y = eig.eigenvectors.column(imax).into_owned();
    let v1 = linv.transpose() * y;
    let v2 = -(s22_inv * s12.transpose() * v1);
    let a3 = Matrix3::new(
        v1[0], v1[5], v1[4], v1[5], v1[1], v1[3], v1[4], v1[3], v1[2],
    );
    let bl = Vector3::new(v2[0], v2[1], v2[2]);
    let d = v2[3];
    let a3_inv = a3.try_inverse().ok_or(Error::NotAnEllipsoid {
        sensor,
        eigenvalues: [0.0; 3],
    })?;
    let o_n = -(a3_inv * bl);
    let rho = (o_n.transpose() * a3 * o_n)[(0, 0)] - d;
    let q = a3 / rho;
    let qe = SymmetricEigen::new((q + q.transpose()) * 0.5);
    let lam = qe.eigenvalues;
    if !lam.iter().all(|&e| e > 0.0 && e.is_finite()) {
        let big = lam
            .iter()
            .fold(0.0_f64, |a, &e| a.max(e.abs()))
            .max(f64::MIN_POSITIVE);
        return Err(Error::NotAnEllipsoid {
            sensor,
            eigenvalues: [lam[0] / big, lam[1] / big, lam[2] / big],
        });
    }
    // A = sqrt(Q) in raw units: Q_raw = Q / s^2, so A_raw = sqrt(Q) / s.
    let sq = Matrix3::from_diagonal(&lam.map(f64::sqrt));
    let a = qe.eigenvectors * sq * qe.eigenvectors.transpose() / s;
    let o = c + o_n * s;
    Ok(normalise(
        Ellipsoid {
            a: (a + a.transpose()) * 0.5,
            o,
        },
        v,
    ))
}

/// Scale `a` so that the calibrated readings have mean norm 1.
pub fn normalise(e: Ellipsoid, v: &[Vector3<f64>]) -> Ellipsoid {
    let mean = v.iter().map(|x| (e.a * (x - e.o)).norm()).sum::<f64>() / v.len() as f64;
    if mean > 0.0 && mean.is_finite() {
        Ellipsoid {
            a: e.a / mean,
            o: e.o,
        }
    } else {
        e
    }
}

/// `|A (v_i - O)| - 1` over `(A sym, O)`, in coordinates centred and scaled like the
/// algebraic fit.
struct Refine<'a> {
    u: &'a [Vector3<f64>],
}

impl trr::Problem for Refine<'_> {
    fn dims(&self) -> (usize, usize) {
        (self.u.len(), 9)
    }
    fn residuals(&mut self, x: &[f64], out: &mut [f64]) {
        let a = sym_from(x);
        let o = Vector3::new(x[6], x[7], x[8]);
        for (r, u) in out.iter_mut().zip(self.u) {
            *r = (a * (u - o)).norm() - 1.0;
        }
    }
    fn jacobian(&mut self, x: &[f64], jac: &mut [f64]) -> bool {
        let a = sym_from(x);
        let o = Vector3::new(x[6], x[7], x[8]);
        for (row, u) in jac.chunks_mut(9).zip(self.u) {
            let d = u - o;
            let y = a * d;
            let yn = y.norm();
            let h = if yn > 0.0 { y / yn } else { Vector3::zeros() };
            row[0] = h.x * d.x;
            row[1] = h.y * d.y;
            row[2] = h.z * d.z;
            row[3] = h.x * d.y + h.y * d.x;
            row[4] = h.x * d.z + h.z * d.x;
            row[5] = h.y * d.z + h.z * d.y;
            let g = -(a.transpose() * h);
            row[6] = g.x;
            row[7] = g.y;
            row[8] = g.z;
        }
        true
    }
}

/// Nonlinear refinement of an ellipsoid by TRR: `min sum (|A (v_i - O)| - 1)^2` over the
/// symmetric `A` and `O`, normalised to mean norm 1 after.
pub fn refine(start: &Ellipsoid, v: &[Vector3<f64>]) -> Result<(Ellipsoid, trr::Report)> {
    let n = v.len() as f64;
    let c = v.iter().sum::<Vector3<f64>>() / n;
    let s = (v.iter().map(|x| (x - c).norm_squared()).sum::<f64>() / n).sqrt();
    let u: Vec<Vector3<f64>> = v.iter().map(|x| (x - c) / s).collect();
    // In scaled coordinates: A_s = A s, O_s = (O - c) / s.
    let a_s = start.a * s;
    let o_s = (start.o - c) / s;
    let sym = sym_to(&a_s);
    let x0 = [
        sym[0], sym[1], sym[2], sym[3], sym[4], sym[5], o_s.x, o_s.y, o_s.z,
    ];
    let opts = trr::Options::default().tol(1e-10).max_nfev(200);
    let report =
        trr::least_squares(&mut Refine { u: &u }, &x0, None, &opts).map_err(|e| Error::Solver {
            stage: "ellipsoid refinement",
            cause: e,
        })?;
    let x = &report.x;
    let e = Ellipsoid {
        a: sym_from(x) / s,
        o: Vector3::new(x[6], x[7], x[8]) * s + c,
    };
    Ok((normalise(e, v), report))
}

/// Algebraic fit then refinement.
pub fn fit(v: &[Vector3<f64>], sensor: &'static str) -> Result<Ellipsoid> {
    let start = algebraic(v, sensor)?;
    Ok(refine(&start, v)?.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Points `K u + O` for unit `u` spread over the sphere (and their true K, O).
    fn points(seed: u64, n: usize, noise: f64) -> (Vec<Vector3<f64>>, Matrix3<f64>, Vector3<f64>) {
        let mut r = ChaCha8Rng::seed_from_u64(seed);
        let k = Matrix3::new(48.0, 1.0, -0.5, 0.7, 50.0, 0.9, -1.2, 0.4, 46.0);
        let o = Vector3::new(12.0, -7.0, 4.0);
        let v = (0..n)
            .map(|_| {
                let u = Vector3::new(
                    r.random_range(-1.0..1.0),
                    r.random_range(-1.0..1.0),
                    r.random_range(-1.0..1.0),
                )
                .normalize();
                let e = Vector3::new(
                    r.random_range(-1.0..1.0),
                    r.random_range(-1.0..1.0),
                    r.random_range(-1.0..1.0),
                );
                k * u + o + e * noise
            })
            .collect();
        (v, k, o)
    }

    #[test]
    fn algebraic_fit_is_exact_on_noiseless_points() {
        let (v, k, o) = points(1, 12, 0.0);
        let e = algebraic(&v, "magnetometer").unwrap();
        // Up to a rotation A = Q K^-1: compare the metric A^T A. The ridge (1e-12 of the
        // trace) perturbs the solution by ~1e-12 relative; 1e-8 leaves margin for the
        // conditioning of the 10-column design.
        let ki = k.try_inverse().unwrap();
        let m_true = ki.transpose() * ki;
        let m_fit = e.a.transpose() * e.a;
        assert!((m_fit - m_true).norm() / m_true.norm() < 1e-8);
        assert!((e.o - o).norm() / 48.0 < 1e-8);
        // Symmetric and normalised.
        assert!((e.a - e.a.transpose()).norm() < 1e-14 * e.a.norm());
        let mean: f64 = v.iter().map(|x| (e.a * (x - e.o)).norm()).sum::<f64>() / 12.0;
        assert!((mean - 1.0).abs() < 1e-12);
    }

    #[test]
    fn refinement_does_not_increase_the_geometric_cost() {
        let (v, ..) = points(2, 24, 0.5);
        let start = algebraic(&v, "magnetometer").unwrap();
        let cost = |e: &Ellipsoid| -> f64 {
            v.iter()
                .map(|x| ((e.a * (x - e.o)).norm() - 1.0).powi(2))
                .sum()
        };
        let (fine, rep) = refine(&start, &v).unwrap();
        assert!(rep.status.is_success(), "{}", rep.status);
        // The normalisation to mean norm 1 moves the cost by second order only; allow 1e-9.
        assert!(
            cost(&fine) <= cost(&start) + 1e-9,
            "{} vs {}",
            cost(&fine),
            cost(&start)
        );
    }

    #[test]
    fn refine_jacobian_matches_central_differences() {
        let (v, ..) = points(3, 15, 0.3);
        let u: Vec<Vector3<f64>> = v.iter().map(|x| x / 48.0).collect();
        let mut p = Refine { u: &u };
        let x = [1.02, 0.97, 1.05, 0.02, -0.01, 0.03, 0.2, -0.1, 0.05];
        let mut jac = vec![0.0; 15 * 9];
        assert!(trr::Problem::jacobian(&mut p, &x, &mut jac));
        let (mut rp, mut rm) = (vec![0.0; 15], vec![0.0; 15]);
        // Central step 1e-6 on O(1) parameters: error ~1e-10; tolerance 1e-7.
        for c in 0..9 {
            let (mut xp, mut xm) = (x, x);
            xp[c] += 1e-6;
            xm[c] -= 1e-6;
            trr::Problem::residuals(&mut p, &xp, &mut rp);
            trr::Problem::residuals(&mut p, &xm, &mut rm);
            for i in 0..15 {
                let fd = (rp[i] - rm[i]) / 2e-6;
                assert!((fd - jac[i * 9 + c]).abs() < 1e-7, "row {i} col {c}");
            }
        }
    }

    #[test]
    fn planar_points_are_refused() {
        let v: Vec<Vector3<f64>> = (0..20)
            .map(|i| {
                let a = 0.3 * i as f64;
                Vector3::new(a.cos(), a.sin(), 1e-4 * (i % 3) as f64)
            })
            .collect();
        let e = algebraic(&v, "accelerometer").unwrap_err();
        assert!(matches!(e, Error::Planar { .. }), "{e}");
    }
}

//! The linear vector least-squares fit that attains the bound when the attitudes are
//! known: per sensor, `reading_i = K x_i + O + n` regressed on `[x_i^T, 1]`, solved by a
//! Householder QR (never through the normal equations).

use crate::dot;
use crate::error::{Error, Result};
use crate::stand::reference_vectors;
use model::{EarthField, Observation, Parameterisation, ProbeErrors, SensorErrors};
use nalgebra::{Matrix3, Vector3};

/// `|R_jj|` relative to the norm of design column j at or below which column j counts as a
/// combination of the previous ones: the solution would amplify the noise by more than
/// 1e10, i.e. the positions do not determine that direction.
const RANK_RATIO: f64 = 1e-10;

fn check_inputs(
    sensor: &'static str,
    param: Parameterisation,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
    needed: usize,
) -> Result<()> {
    if x.len() != readings.len() {
        return Err(Error::LengthMismatch {
            readings: readings.len(),
            vectors: x.len(),
        });
    }
    if x.len() < needed {
        return Err(Error::TooFewPositions {
            sensor,
            param: param.name(),
            needed,
            got: x.len(),
        });
    }
    for (i, (a, b)) in x.iter().zip(readings).enumerate() {
        if let Some(v) = a.iter().chain(b.iter()).find(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: format!(
                    "the reference vector or reading of position {} (1-based)",
                    i + 1
                ),
                value: *v,
            });
        }
    }
    Ok(())
}

/// Householder QR, in place, of the `n x c` column-major matrix `a` whose first `k`
/// columns are the design and the others right-hand sides (`n >= k`). Afterwards the
/// upper triangle of the first `k` columns, rows `0..k`, is R, and rows `0..k` of the other
/// columns are the leading part of `Q^T b`. Reflections are applied to the columns to the
/// right only (Q is never formed).
fn householder(a: &mut [f64], n: usize, k: usize, c: usize) {
    for j in 0..k {
        let (head, tail) = a.split_at_mut((j + 1) * n);
        let v = &mut head[j * n + j..(j + 1) * n];
        let norm = dot(v, v).sqrt();
        if norm == 0.0 {
            continue;
        }
        // reflect x onto alpha e_1 with the sign that avoids cancellation
        let alpha = if v[0] > 0.0 { -norm } else { norm };
        v[0] -= alpha;
        let vtv = dot(v, v);
        for jj in 0..(c - j - 1) {
            let col = &mut tail[jj * n + j..(jj + 1) * n];
            let s = dot(v, col);
            let f = 2.0 * s / vtv;
            for (x, &vi) in col.iter_mut().zip(v.iter()) {
                *x -= f * vi;
            }
        }
        v[0] = alpha;
    }
}

/// The first column j of the triangular factor (`r(i, j)`, `k` columns) that is a
/// combination of the previous ones, judged against the design's column norms, with a
/// null vector `z` (`design z ~ 0`, `z_j = 1`).
fn rank_defect(r: impl Fn(usize, usize) -> f64, norms: &[f64]) -> Option<Vec<f64>> {
    let k = norms.len();
    for j in 0..k {
        if r(j, j).abs() <= RANK_RATIO * norms[j].max(f64::MIN_POSITIVE) {
            let mut z = vec![0.0; k];
            z[j] = 1.0;
            for i in (0..j).rev() {
                let s: f64 = (i + 1..=j).map(|m| r(i, m) * z[m]).sum();
                z[i] = -s / r(i, i);
            }
            return Some(z);
        }
    }
    None
}

/// Solve `R x = z` (R upper triangular `k x k`, non-singular).
fn back_substitute(r: impl Fn(usize, usize) -> f64, z: &mut [f64]) {
    let k = z.len();
    for i in (0..k).rev() {
        let s: f64 = (i + 1..k).map(|m| r(i, m) * z[m]).sum();
        z[i] = (z[i] - s) / r(i, i);
    }
}

/// Column norms of the first `k` columns of an `n`-row column-major matrix.
fn column_norms(a: &[f64], n: usize, k: usize) -> Vec<f64> {
    (0..k)
        .map(|j| {
            a[j * n..(j + 1) * n]
                .iter()
                .map(|x| x * x)
                .sum::<f64>()
                .sqrt()
        })
        .collect()
}

/// `[x_i^T, 1 | reading_i^T]` as a column-major `rows x 7` matrix (rows beyond the
/// positions are zero: they add nothing to a least-squares problem).
fn augmented(x: &[Vector3<f64>], readings: &[Vector3<f64>], rows: usize) -> Vec<f64> {
    let mut a = vec![0.0; rows * 7];
    for (i, (xi, yi)) in x.iter().zip(readings).enumerate() {
        for c in 0..3 {
            a[c * rows + i] = xi[c];
            a[(4 + c) * rows + i] = yi[c];
        }
        a[3 * rows + i] = 1.0;
    }
    a
}

fn combination(z: &[f64], names: &[String]) -> String {
    let max = z.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let mut s = String::new();
    for (c, name) in z.iter().zip(names) {
        let c = c / max;
        if c.abs() < 1e-3 {
            continue;
        }
        if s.is_empty() {
            s.push_str(&format!("{c:.3} {name}"));
        } else {
            let op = if c < 0.0 { '-' } else { '+' };
            s.push_str(&format!(" {op} {:.3} {name}", c.abs()));
        }
    }
    s
}

/// The `full` vector fit of one sensor: `K` (general) and `O` from the readings
/// `readings_i = K x_i + O + n`, where `x_i` is the true probe-frame vector of position i (`u_i` for the
/// accelerometer, `v_i` for the magnetometer). Needs 4 positions whose vectors do not lie
/// on one plane. The `axes` parameterisation describes the same K (each row in polar
/// coordinates), so this is also its least-squares (and, for Gaussian noise, maximum
/// likelihood) fit.
pub fn vector_fit(x: &[Vector3<f64>], readings: &[Vector3<f64>]) -> Result<SensorErrors> {
    fit_full("the sensor", x, readings)
}

fn fit_full(
    sensor: &'static str,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
) -> Result<SensorErrors> {
    check_inputs(sensor, Parameterisation::Full, x, readings, 4)?;
    let n = x.len();
    let mut a = augmented(x, readings, n);
    let norms = column_norms(&a, n, 4);
    householder(&mut a, n, 4, 7);
    let r = |i: usize, j: usize| a[j * n + i];
    if let Some(z) = rank_defect(r, &norms) {
        return Err(Error::RankDeficient {
            sensor,
            detail: format!(
                "every position's reference vector x satisfies {} = 0 (they lie on one plane), so K and O cannot be separated along it: use at least 4 positions whose vectors are not coplanar",
                combination(&z, &["x_x".into(), "x_y".into(), "x_z".into(), "1".into()])
            ),
        });
    }
    // reading_r = sum_c K_rc x_c + O_r: solve R (K_r0, K_r1, K_r2, O_r) = (Q^T y_r)[0..4]
    let mut k = Matrix3::zeros();
    let mut o = Vector3::zeros();
    for row in 0..3 {
        let mut z = [0.0; 4];
        for (i, zi) in z.iter_mut().enumerate() {
            *zi = a[(4 + row) * n + i];
        }
        back_substitute(r, &mut z);
        k[(row, 0)] = z[0];
        k[(row, 1)] = z[1];
        k[(row, 2)] = z[2];
        o[row] = z[3];
    }
    Ok(SensorErrors::new(k, o))
}

/// The `symmetric` vector fit of one sensor (K symmetric, 6 + 3 unknowns): the model is
/// still linear, so the least-squares solution is closed form, by the QR of the 3N x 9
/// design. `sensor` names the sensor in errors (`Kg` or `Km`).
pub fn vector_fit_symmetric(
    sensor: &'static str,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
) -> Result<SensorErrors> {
    let param = Parameterisation::Symmetric;
    check_inputs(sensor, param, x, readings, 3)?;
    // With the QR of the N x 4 design X = [x^T, 1], |Y - X B|^2 = |Z - R B|^2 + const
    // (Z = the first four rows of Q^T Y): the symmetric problem reduces exactly to 12
    // equations in 9 unknowns, B's column r being (K_r0, K_r1, K_r2, O_r) = M_r p.
    let n = x.len().max(4);
    let mut a = augmented(x, readings, n);
    householder(&mut a, n, 4, 7);
    // K_rc -> index among (xx, yy, zz, xy, xz, yz)
    const SYM: [[usize; 3]; 3] = [[0, 3, 4], [3, 1, 5], [4, 5, 2]];
    let rows = 12;
    let mut small = vec![0.0; rows * 10];
    for out in 0..3 {
        for i in 0..4 {
            let row = 4 * out + i;
            for c in i..4 {
                let rij = a[c * n + i];
                let col = if c < 3 { SYM[out][c] } else { 6 + out };
                small[col * rows + row] += rij;
            }
            small[9 * rows + row] = a[(4 + out) * n + i];
        }
    }
    let norms = column_norms(&small, rows, 9);
    householder(&mut small, rows, 9, 10);
    let r = |i: usize, j: usize| small[j * rows + i];
    if let Some(z) = rank_defect(r, &norms) {
        let (k, o) = if sensor == "Km" {
            ("Km", "Om")
        } else {
            ("Kg", "Og")
        };
        return Err(Error::RankDeficient {
            sensor,
            detail: format!(
                "the positions do not determine the combination {} (add positions that excite it)",
                combination(&z, &param.sensor_names(k, o))
            ),
        });
    }
    let mut p = [0.0; 9];
    for (i, pi) in p.iter_mut().enumerate() {
        *pi = small[9 * rows + i];
    }
    back_substitute(r, &mut p);
    Ok(param.unpack(&p))
}

/// One sensor's vector fit in a parameterisation: `symmetric` by its own linear fit,
/// `full` and `axes` by the general one (they describe the same K).
pub fn fit_sensor(
    param: Parameterisation,
    sensor: &'static str,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
) -> Result<SensorErrors> {
    match param {
        Parameterisation::Symmetric => vector_fit_symmetric(sensor, x, readings),
        Parameterisation::Full | Parameterisation::Axes => fit_full(sensor, x, readings),
    }
}

/// The vector calibration of both sensors from observations with recorded INC, AZ and TF:
/// `Kg, Og` from the accelerometer readings on `u_i`, `Km, Om` from the magnetometer
/// readings on `v_i` (the sensors separate: their noises are independent). An error names
/// the first position without a toolface.
pub fn fit_probe(
    param: Parameterisation,
    obs: &[Observation],
    field: &EarthField,
) -> Result<ProbeErrors> {
    let (u, v) = reference_vectors(obs, field)?;
    let g: Vec<Vector3<f64>> = obs.iter().map(|o| o.g).collect();
    let m: Vec<Vector3<f64>> = obs.iter().map(|o| o.m).collect();
    Ok(ProbeErrors {
        acc: fit_sensor(param, "Kg", &u, &g)?,
        mag: fit_sensor(param, "Km", &v, &m)?,
    })
}

/// The noise of one sensor estimated from the residuals of its vector fit:
/// `sigma_hat = sqrt(sum_i |reading_i - K x_i - O|^2 / (3 N - n))` with `n` the fit's
/// parameters (12 for `full` and `axes`, 9 for `symmetric`): for a linear least-squares
/// fit, `sigma_hat^2` is unbiased. So weights and bounds need not be given a sigma.
pub fn residual_sigma(
    fit: &SensorErrors,
    param: Parameterisation,
    sensor: &'static str,
    x: &[Vector3<f64>],
    readings: &[Vector3<f64>],
) -> Result<f64> {
    let n = param.n_sensor();
    // 3 N > n residual degrees of freedom: N > n / 3 positions
    check_inputs(sensor, param, x, readings, n / 3 + 1)?;
    let rss: f64 = x
        .iter()
        .zip(readings)
        .map(|(xi, yi)| (yi - fit.apply(xi)).norm_squared())
        .sum();
    Ok((rss / (3 * x.len() - n) as f64).sqrt())
}

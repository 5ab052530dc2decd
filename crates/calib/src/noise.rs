//! What the sensor noise does to each residual row: the standard deviation of every row of
//! an [`AngleResiduals`] (inclination, azimuth, |G|, |M|, dip), the per-row weights that
//! make them one, the covariance of the five toolface-free quantities of one position (for
//! whitening), and an estimate of the noise from the residuals of a fit.
//!
//! Propagation (docs/MODEL.md section 7). A raw reading carries white noise `sigma_g`
//! (accelerometer) or `sigma_m` (magnetometer) per component; the corrected vector
//! `G = Kg^-1 (G' - Og)` then carries `C_g = sigma_g^2 Kg^-1 Kg^-T` (likewise `C_m`). A row
//! `q(G, M)` has, to first order, the variance `w_g^T C_g w_g + w_m^T C_m w_m` with
//! `(w_g, w_m)` its gradient, evaluated at the noise-free vectors of the position: the
//! body-frame gravity and field of its recorded INC and AZ, and its recorded toolface or
//! (when the stand does not record one) the toolface of its raw accelerometer reading. The
//! five quantities do not change with the toolface, and neither does their covariance under
//! isotropic noise, so the estimated toolface only matters through K's anisotropy.

use crate::error::{Error, Result};
use model::residual::{azimuth_gradient, inclination_gradient};
use model::{AngleResiduals, Attitude, EarthField, Observation, ProbeErrors, RowKind};
use nalgebra::{Matrix3, SMatrix, Vector3};
use serde::{Deserialize, Serialize};

/// White noise of the raw readings: standard deviation per output component, in the
/// readings' own units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SensorNoise {
    /// Accelerometer (e.g. m/s^2).
    pub sigma_g: f64,
    /// Magnetometer.
    pub sigma_m: f64,
}

/// The five quantities of a position the toolface does not change, in this order.
pub const INVARIANTS: [RowKind; 5] = [
    RowKind::Inclination,
    RowKind::Azimuth,
    RowKind::GravityMagnitude,
    RowKind::FieldMagnitude,
    RowKind::Dip,
];

/// The noise of both sensors carried through a calibration `(K, O)` to corrected vectors.
#[derive(Debug, Clone, Copy)]
pub struct NoiseModel {
    /// Raw noise.
    pub noise: SensorNoise,
    /// `Kg^-1 Kg^-T` (the corrected accelerometer covariance per unit `sigma_g^2`).
    acc: Matrix3<f64>,
    /// `Km^-1 Km^-T`.
    mag: Matrix3<f64>,
    /// The earth field (B, DIP) of the stand.
    field: EarthField,
}

/// The gradient of one quantity with respect to the corrected `G` and `M`.
type Gradient = (Vector3<f64>, Vector3<f64>);

impl NoiseModel {
    /// The noise `noise` through the calibration `probe` (its gains; offsets do not
    /// matter) at a stand with earth field `field`. A singular gain is an error.
    pub fn new(noise: SensorNoise, probe: &ProbeErrors, field: EarthField) -> Result<Self> {
        let inv = |k: &Matrix3<f64>, name: &str| {
            k.try_inverse()
                .map(|i| i * i.transpose())
                .ok_or_else(|| Error::Invalid(format!("{name} is singular: no noise model")))
        };
        for (name, s) in [("sigma_g", noise.sigma_g), ("sigma_m", noise.sigma_m)] {
            if !(s.is_finite() && s > 0.0) {
                return Err(Error::Invalid(format!(
                    "{name} must be a positive number (raw units per component), got {s}"
                )));
            }
        }
        Ok(Self {
            noise,
            acc: inv(&probe.acc.k, "Kg")?,
            mag: inv(&probe.mag.k, "Km")?,
            field,
        })
    }

    /// The noise-free corrected vectors `(G, M)` of a position (`|G| = 1`, `|M| = B`).
    pub fn reference(&self, o: &Observation) -> (Vector3<f64>, Vector3<f64>) {
        let att = Attitude {
            inc: o.inc,
            az: o.az,
            tf: o.tf.unwrap_or_else(|| model::toolface(&o.g)),
        };
        let c = att.rotation();
        (c.column(2).into_owned(), c * self.field.in_reference())
    }

    fn gradient(&self, kind: RowKind, g: &Vector3<f64>, m: &Vector3<f64>) -> Gradient {
        let z = Vector3::zeros();
        let b = self.field.b;
        match kind {
            RowKind::Inclination => (inclination_gradient(g), z),
            RowKind::Azimuth => azimuth_gradient(g, m),
            RowKind::GravityMagnitude => (g / g.norm(), z),
            RowKind::FieldMagnitude => (z, m / (m.norm() * b)),
            RowKind::Dip => {
                let (gn, mn) = (g.norm(), m.norm());
                let s = (g.dot(m) / (gn * mn)).clamp(-1.0, 1.0);
                let c = 1.0 / (1.0 - s * s).sqrt().max(1e-12);
                (
                    (m / (gn * mn) - g * (s / (gn * gn))) * c,
                    (g / (gn * mn) - m * (s / (mn * mn))) * c,
                )
            }
            RowKind::TemperatureGauge => (z, z),
        }
    }

    /// The variance of quantity `kind` at position `o`, split into the accelerometer's and
    /// the magnetometer's part per unit raw variance: `var = a sigma_g^2 + b sigma_m^2`.
    pub fn variance_parts(&self, kind: RowKind, o: &Observation) -> (f64, f64) {
        let (g, m) = self.reference(o);
        self.parts_at(kind, &g, &m)
    }

    fn parts_at(&self, kind: RowKind, g: &Vector3<f64>, m: &Vector3<f64>) -> (f64, f64) {
        let (wg, wm) = self.gradient(kind, g, m);
        (
            (wg.transpose() * self.acc * wg)[0],
            (wm.transpose() * self.mag * wm)[0],
        )
    }

    /// `(a, b)` of [`Self::variance_parts`] for every row of `res`, each row's own weight
    /// squared included (`None` for gauge rows). The reference vectors are computed once
    /// per position, not per row.
    fn row_parts(&self, res: &AngleResiduals<'_>) -> Vec<Option<(f64, f64)>> {
        let refs =
            |obs: &[Observation]| -> Vec<_> { obs.iter().map(|o| self.reference(o)).collect() };
        let tilt = refs(res.tilt);
        let same = std::ptr::eq(res.tilt, res.azimuth);
        let azimuth = if same { Vec::new() } else { refs(res.azimuth) };
        res.rows()
            .iter()
            .map(|row| {
                if row.kind == RowKind::TemperatureGauge {
                    return None;
                }
                let (g, m) = match row.set {
                    model::RowSet::Tilt => tilt.get(row.index)?,
                    model::RowSet::Azimuth if same => tilt.get(row.index)?,
                    model::RowSet::Azimuth => azimuth.get(row.index)?,
                };
                let (a, b) = self.parts_at(row.kind, g, m);
                let w2 = row.weight * row.weight;
                Some((a * w2, b * w2))
            })
            .collect()
    }

    /// The covariance of the five [`INVARIANTS`] of position `o`.
    pub fn invariant_covariance(&self, o: &Observation) -> SMatrix<f64, 5, 5> {
        let (g, m) = self.reference(o);
        let grads = INVARIANTS.map(|k| self.gradient(k, &g, &m));
        let (sg2, sm2) = (self.noise.sigma_g.powi(2), self.noise.sigma_m.powi(2));
        SMatrix::<f64, 5, 5>::from_fn(|i, j| {
            let (gi, mi) = &grads[i];
            let (gj, mj) = &grads[j];
            sg2 * (gi.transpose() * self.acc * gj)[0] + sm2 * (mi.transpose() * self.mag * mj)[0]
        })
    }

    /// The standard deviation of every row of `res` (row weights excluded, each row's own
    /// weight included); 1 for temperature gauge rows. An error names a row whose
    /// deviation is not a positive finite number (a position exactly vertical in an
    /// azimuth row).
    pub fn row_sigmas(&self, res: &AngleResiduals<'_>) -> Result<Vec<f64>> {
        let (sg2, sm2) = (self.noise.sigma_g.powi(2), self.noise.sigma_m.powi(2));
        self.row_parts(res)
            .iter()
            .enumerate()
            .map(|(i, parts)| {
                let Some((a, b)) = parts else {
                    return Ok(1.0);
                };
                let s = (a * sg2 + b * sm2).sqrt();
                if s.is_finite() && s > 0.0 {
                    Ok(s)
                } else {
                    // the row map only for the message (the usual path needs it once)
                    let row = res.rows()[i];
                    Err(Error::Invalid(format!(
                        "row {i} ({:?} of {:?} position {}) has no finite noise deviation ({s})",
                        row.kind, row.set, row.index
                    )))
                }
            })
            .collect()
    }

    /// Per-row weights `1 / sigma_row` (temperature gauge rows 1): every weighted row then
    /// has unit standard deviation.
    pub fn row_weights(&self, res: &AngleResiduals<'_>) -> Result<Vec<f64>> {
        // gauge rows have sigma 1, so 1 / sigma is their weight 1 as well
        let mut w = self.row_sigmas(res)?;
        w.iter_mut().for_each(|x| *x = 1.0 / *x);
        Ok(w)
    }
}

/// Estimate the raw noise from the residuals `r` of `res` at a fit of `n_params`
/// parameters (row weights not applied to `r`), by the method of moments: each measured
/// row has `E[r_i^2] = a_i sigma_g^2 + b_i sigma_m^2` ([`NoiseModel::variance_parts`] times
/// the row's weight squared); the two variances are the weighted least-squares solution of
/// those equations (weights `1 / (a_i s_g + b_i s_m)^2` at the current estimate `prior`,
/// since `var(r_i^2) = 2 E[r_i^2]^2`), scaled by `m / (m - n_params)` for the degrees of
/// freedom the fit took. A sensor no row sees keeps its `prior`. `None` when too few rows.
pub fn estimate(
    model: &NoiseModel,
    res: &AngleResiduals<'_>,
    r: &[f64],
    n_params: usize,
) -> Option<SensorNoise> {
    let prior = model.noise;
    let (pg, pm) = (prior.sigma_g.powi(2), prior.sigma_m.powi(2));
    // normal equations of the 2-variable weighted least squares
    let (mut aa, mut ab, mut bb, mut ay, mut by) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut m = 0usize;
    for (parts, ri) in model.row_parts(res).iter().zip(r) {
        let Some((a, b)) = *parts else {
            continue;
        };
        let v = a * pg + b * pm;
        if !(v.is_finite() && v > 0.0 && ri.is_finite()) {
            continue;
        }
        let w = 1.0 / (v * v);
        let y = ri * ri;
        aa += w * a * a;
        ab += w * a * b;
        bb += w * b * b;
        ay += w * a * y;
        by += w * b * y;
        m += 1;
    }
    if m <= n_params + 1 {
        return None;
    }
    let dof = m as f64 / (m - n_params) as f64;
    let det = aa * bb - ab * ab;
    // both sensors seen independently: solve the 2 x 2 system; otherwise (or when one
    // variance comes out negative) the one sensor the rows see, the other at its prior
    let (vg, vm) = if det > 1e-12 * aa * bb && aa > 0.0 && bb > 0.0 {
        let vg = (bb * ay - ab * by) / det;
        let vm = (aa * by - ab * ay) / det;
        if vg > 0.0 && vm > 0.0 {
            (vg, vm)
        } else if aa > 0.0 && (ay - ab * pm) / aa > 0.0 {
            ((ay - ab * pm) / aa, pm / dof)
        } else {
            (pg / dof, (by - ab * pg) / bb)
        }
    } else if aa > 0.0 {
        ((ay - ab * pm) / aa, pm / dof)
    } else if bb > 0.0 {
        (pg / dof, (by - ab * pg) / bb)
    } else {
        return None;
    };
    let (vg, vm) = (vg * dof, vm * dof);
    (vg > 0.0 && vm > 0.0 && vg.is_finite() && vm.is_finite()).then(|| SensorNoise {
        sigma_g: vg.sqrt(),
        sigma_m: vm.sqrt(),
    })
}

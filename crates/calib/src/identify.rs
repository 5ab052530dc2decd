//! Identifiability at a solution (docs/MODEL.md section 2): what the data determine, found
//! numerically from the Jacobian, never from a list.
//!
//! The Jacobian columns are first scaled to a common unit: every parameter of a sensor is
//! multiplied by that sensor's scale (the mean row norm of its K), so a unit step in the
//! scaled parameters is a relative change of the sensor of order one, whatever the raw
//! units. The singular values of the scaled Jacobian `J D` then say which combinations are
//! determined. A combination is reported as *unidentified* when its singular value is below
//! `RANK_RTOL` of the largest (numerical rank), and as *weakly identified* when below
//! `WEAK_RTOL`.

use crate::error::{Error, Result};
use model::{AngleResiduals, Free, Observation, ProbeErrors};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// Relative singular value under which a direction counts as not determined at all:
/// the numerical rank. 1e-8 sits far above the round-off floor of a Jacobian evaluated in
/// double precision (~1e-14 relative) and far below any physically determined combination
/// (the weakest determined ones on the paper's stand are ~1e-2).
pub const RANK_RTOL: f64 = 1e-8;

/// Relative singular value under which a direction counts as weakly identified: a unit of
/// noise in the residuals moves the parameters along it by a thousand times more than along
/// the best determined direction.
pub const WEAK_RTOL: f64 = 1e-3;

/// The identifiability report of a fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Identifiability {
    /// Singular values of the column-scaled Jacobian, largest first.
    pub singular_values: Vec<f64>,
    /// Numerical rank (singular values above `RANK_RTOL` times the largest).
    pub rank: usize,
    /// Number of free parameters.
    pub n_params: usize,
    /// Condition number `s_max / s_min` of the scaled Jacobian (`None` when exactly
    /// singular: JSON has no infinity).
    pub condition: Option<f64>,
    /// The weakly or not identified combinations, weakest first.
    pub directions: Vec<Direction>,
}

/// One poorly determined parameter combination.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Direction {
    /// Its singular value relative to the largest.
    pub relative_singular_value: f64,
    /// `true`: below the rank threshold (not determined at all, to first order).
    pub unidentified: bool,
    /// The combination in raw parameter units, scaled so its largest component is 1,
    /// as (parameter name, coefficient), largest first; components under 1e-3 omitted.
    /// With a temperature model, "largest" and the omission are judged in the scaled
    /// parameters (a relative change of the sensor), as the raw units differ per term.
    pub components: Vec<(String, f64)>,
    /// RMS change of the inclination over the evaluation positions, degrees, for a step of
    /// one raw unit along the combination (first order).
    pub inclination_rms_deg_per_unit: f64,
    /// RMS change of the azimuth, degrees per unit step, when the magnetometer is in the
    /// model (None for a tilt-only fit).
    pub azimuth_rms_deg_per_unit: Option<f64>,
    /// Human-readable summary.
    pub summary: String,
}

/// Analyse the Jacobian `jac` (row-major, `m x n`) of `residuals` at parameters `p`.
///
/// `probe` is the full fitted probe (used to evaluate the effect of each direction on the
/// inclination and azimuth at the positions `eval`, typically the training positions).
pub fn analyse(
    residuals: &AngleResiduals<'_>,
    p: &[f64],
    jac: &[f64],
    eval: &[Observation],
) -> Result<Identifiability> {
    let (m, n) = (residuals.n_residuals(), residuals.n_params());
    if jac.len() != m * n {
        return Err(Error::Linalg(format!(
            "Jacobian has {} entries, expected {m} x {n}",
            jac.len()
        )));
    }
    let probe = residuals.unpack(p)?;
    let scales = column_scales(residuals, &probe);
    let mut js = jac.to_vec();
    for row in js.chunks_mut(n) {
        for (x, &sc) in row.iter_mut().zip(&scales) {
            *x *= sc;
        }
    }
    let (sv, v) = singular_values_and_vectors(&js, m, n)?;
    let smax = sv[0];
    let rank = sv.iter().filter(|&&s| s > RANK_RTOL * smax).count();
    let smin = *sv.last().unwrap_or(&0.0);
    let condition = (smin > 0.0).then(|| smax / smin);

    // Effect of a direction on inclination and azimuth at the evaluation positions.
    let full = AngleResiduals {
        param: residuals.param,
        free: Free::Both,
        fixed: probe,
        tilt: eval,
        azimuth: if has_mag(residuals) { eval } else { &[] },
        w_tilt: 1.0,
        w_azimuth: 1.0,
        physics: None,
        temperature: residuals.temperature,
        physics_on: model::residual::PhysicsOn::Azimuth,
        row_weights: None,
    };
    let p_full = full.pack(&probe)?;
    let (mf, nf) = (full.n_residuals(), full.n_params());
    let mut rf = vec![0.0; mf];
    let mut jf = vec![0.0; mf * nf];
    full.residuals_jacobian(&p_full, &mut rf, &mut jf)?;
    let names = residuals.names();
    let offset = if residuals.free == Free::Mag {
        residuals.sensor_width()
    } else {
        0
    };

    let thermal = residuals.temperature.is_some_and(|t| t.order.is_some());
    let mut directions = Vec::new();
    for k in (0..n).rev() {
        let rel = sv[k] / smax;
        if rel >= WEAK_RTOL {
            break;
        }
        // raw direction = D v
        let mut d: Vec<f64> = v[k].iter().zip(&scales).map(|(x, s)| x * s).collect();
        let big = d.iter().fold(0.0_f64, |a, &b| a.max(b.abs()));
        let sign = d
            .iter()
            .find(|x| x.abs() == big)
            .map_or(1.0, |x| x.signum());
        for x in &mut d {
            *x *= sign / big;
        }
        let comps: Vec<(String, f64)> = if thermal {
            // Temperature terms have units of their own (per degC, per degC^2), so a raw
            // coefficient says nothing of its weight: with a temperature model the
            // components are chosen and ordered by the scaled direction (relative changes
            // of the sensor), and shown in raw units.
            let vmax = v[k].iter().fold(0.0_f64, |a, &b| a.max(b.abs()));
            let mut idx: Vec<usize> = (0..n).filter(|&j| v[k][j].abs() >= 1e-3 * vmax).collect();
            idx.sort_by(|&a, &b| v[k][b].abs().total_cmp(&v[k][a].abs()));
            idx.into_iter().map(|j| (names[j].clone(), d[j])).collect()
        } else {
            let mut c: Vec<(String, f64)> = names
                .iter()
                .zip(&d)
                .filter(|(_, c)| c.abs() >= 1e-3)
                .map(|(nm, &c)| (nm.clone(), c))
                .collect();
            c.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            c
        };
        // first-order change of each angle residual
        let mut dt = 0.0;
        let mut da = 0.0;
        // the angle rows only (a temperature model's gauge rows follow them)
        for i in 0..full.tilt.len() + full.azimuth.len() {
            let row = &jf[i * nf..(i + 1) * nf];
            let ch: f64 = (0..n).map(|j| row[offset + j] * d[j]).sum();
            if i < eval.len() {
                dt += ch * ch;
            } else {
                da += ch * ch;
            }
        }
        let ne = eval.len().max(1) as f64;
        let inc_rms = (dt / ne).sqrt().to_degrees();
        let az_rms = has_mag(residuals).then(|| (da / ne).sqrt().to_degrees());
        let lead: Vec<String> = comps
            .iter()
            .take(6)
            .map(|(nm, c)| format!("{c:+.3} {nm}"))
            .collect();
        let summary = format!(
            "{} (s/s_max = {rel:.1e}): {}{}; moves inclination {inc_rms:.3e} deg rms{} per unit",
            if rel < RANK_RTOL {
                "unidentified"
            } else {
                "weakly identified"
            },
            lead.join(" "),
            if comps.len() > 6 { " ..." } else { "" },
            az_rms.map_or(String::new(), |a| format!(", azimuth {a:.3e} deg rms")),
        );
        directions.push(Direction {
            relative_singular_value: rel,
            unidentified: rel < RANK_RTOL,
            components: comps,
            inclination_rms_deg_per_unit: inc_rms,
            azimuth_rms_deg_per_unit: az_rms,
            summary,
        });
    }
    Ok(Identifiability {
        singular_values: sv,
        rank,
        n_params: n,
        condition,
        directions,
    })
}

/// Singular values of a row-major `m x n` matrix, largest first, with the matching right
/// singular vectors (each of length `n`); all `n` of them, also when `m < n`.
pub fn singular_values_and_vectors(
    a: &[f64],
    m: usize,
    n: usize,
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let mut mat = DMatrix::from_row_slice(m, n, a);
    // Pad to at least n rows so the thin SVD yields all n right singular vectors.
    if m < n {
        mat = mat.insert_rows(m, n - m, 0.0);
    }
    let svd = mat.svd(false, true);
    let v_t = svd
        .v_t
        .ok_or_else(|| Error::Linalg("SVD did not return V".into()))?;
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&x, &y| svd.singular_values[y].total_cmp(&svd.singular_values[x]));
    let sv = order.iter().map(|&i| svd.singular_values[i]).collect();
    let v = order
        .iter()
        .map(|&i| (0..n).map(|j| v_t[(i, j)]).collect())
        .collect();
    Ok((sv, v))
}

fn has_mag(r: &AngleResiduals<'_>) -> bool {
    r.free != Free::Acc
}

/// Per-parameter scale: the mean row norm of the sensor's K, for all its parameters
/// (angles of the `axes` parameterisation are already relative: scale 1). Temperature
/// terms are measured in the unit that changes the sensor by a relative 1 at the stand's
/// RMS temperature spread `s` about T0: a scale slope per `1 / s`, an offset slope per
/// `|K| / s`, second-order terms per `1 / s^2` and `|K| / s^2`. Without any spread (all
/// positions at T0) they keep unit scale: their columns are zero and the singular values
/// say so.
pub(crate) fn column_scales(r: &AngleResiduals<'_>, probe: &ProbeErrors) -> Vec<f64> {
    let ks = |k: &nalgebra::Matrix3<f64>| (0..3).map(|i| k.row(i).norm()).sum::<f64>() / 3.0;
    let order = r.temperature.map(|t| t.order).unwrap_or_default();
    let spread = r.temperature_spread().filter(|s| *s > 0.0).unwrap_or(1.0);
    let per = |k: &nalgebra::Matrix3<f64>| -> Vec<f64> {
        let s = ks(k);
        let mut v = vec![s; r.param.n_sensor()];
        if r.param == model::Parameterisation::Axes {
            for x in &mut v[3..9] {
                *x = 1.0;
            }
        }
        for n in 1..=order.n_terms() / 6 {
            let unit = spread.powi(-(n as i32));
            v.extend([unit; 3]);
            v.extend([unit * s; 3]);
        }
        v
    };
    let mut v = Vec::new();
    if r.free != Free::Mag {
        v.extend(per(&probe.acc.k));
    }
    if r.free != Free::Acc {
        v.extend(per(&probe.mag.k));
    }
    v
}

/// Singular values below this fraction of the largest are null: the exact gauges of the
/// reference-free problem come out at ~1e-15 relative (rounding), a weak but determined
/// direction of a poor layout at 1e-6 or more.
pub const FIELD_NULL_REL: f64 = 1e-9;

/// One singular direction named by its largest components.
#[derive(Debug, Clone, Serialize)]
pub struct NullDirection {
    /// Its singular value (relative to the largest).
    pub relative_singular_value: f64,
    /// `(parameter, component)` of the largest components, largest first.
    pub components: Vec<(String, f64)>,
}

/// The identifiability report of a reference-free calibration's Jacobian
/// (`field::FieldCalibration::jacobian_physical`).
#[derive(Debug, Clone, Serialize)]
pub struct FieldIdentifiability {
    /// Singular values, largest first.
    pub singular_values: Vec<f64>,
    /// Numerical rank (singular values above [`FIELD_NULL_REL`] of the largest).
    pub rank: usize,
    /// Parameters (columns).
    pub params: usize,
    /// Ratio of the largest to the smallest non-null singular value.
    pub condition: f64,
    /// The null directions, named.
    pub null_directions: Vec<NullDirection>,
}

/// The identifiability of a named Jacobian: singular values, rank and null directions by
/// name (each by its components of at least a third of its largest, at most 6).
pub fn field_identifiability(j: &field::NamedJacobian) -> Result<FieldIdentifiability> {
    let (sv, vecs) = singular_values_and_vectors(&j.values, j.rows, j.cols)?;
    let top = sv.first().copied().unwrap_or(0.0);
    let rank = sv.iter().filter(|s| **s > FIELD_NULL_REL * top).count();
    let condition = if rank > 0 {
        top / sv[rank - 1]
    } else {
        f64::INFINITY
    };
    let null_directions = sv
        .iter()
        .zip(&vecs)
        .skip(rank)
        .map(|(s, v)| {
            let big = v.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let mut c: Vec<(String, f64)> = v
                .iter()
                .enumerate()
                .filter(|(_, x)| x.abs() >= big / 3.0)
                .map(|(i, x)| {
                    (
                        j.names.get(i).cloned().unwrap_or_else(|| format!("p{i}")),
                        *x,
                    )
                })
                .collect();
            c.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            c.truncate(6);
            NullDirection {
                relative_singular_value: if top > 0.0 { s / top } else { 0.0 },
                components: c,
            }
        })
        .collect();
    Ok(FieldIdentifiability {
        singular_values: sv,
        rank,
        params: j.cols,
        condition,
        null_directions,
    })
}

//! The reference-free (field) calibration on stand data: the `field` crate's ellipsoid fit,
//! alignment and joint refinement, fitted to a stand's readings without its reference
//! angles, and expressed as a sensor calibration of the probe frame so that it is judged
//! like every other method (`method = "field"`).
//!
//! What the stand contributes is only which positions point the same way: positions whose
//! reference directions (INC, AZ) agree within [`FieldMethod::group_tol_deg`] form a
//! same-direction group (at least three; a stand that rolls the tool at fixed INC and AZ
//! has them), every other position is a free shot. The readings' physics does the rest:
//! constant field magnitudes, a constant angle between the fields, and one direction per
//! group. With no groups (the paper's random stand) the probe axis is the z axis of the
//! accelerometer's symmetric frame (the `field` crate's convention), which is the true one
//! when the true `Kg` is symmetric.
//!
//! The result in the probe frame: the field calibration gives `g = K_g^-1 (G' - O_g)` and
//! `m = K_m^-1 (M'' - O_m)` as unit vectors in the accelerometer's frame, with the pointing
//! axis `p` in it. The rotation `R` that takes `p` to the probe z axis along the shortest
//! arc gives `Kg = K_g R^T` and `Km = K_m R^T / B` (the model's magnetometer sees a field of
//! magnitude B). The rotation about the probe axis (the toolface's zero) is not determined
//! by reference-free data: the shortest arc keeps the accelerometer's own frame.

use crate::calibration::{Calibration, Fit, SensorCalibration};
use crate::error::{Error, Result};
use crate::method::{FitData, Method, drop_near_vertical};
use crate::report::{FitReport, SolverReport};
use model::{BodyAxis, Observation, Parameterisation, SensorErrors, Shot};
use nalgebra::{Matrix3, Rotation3, Vector3};
use std::time::Instant;

/// The reference-free calibration as a [`Method`] on stand data.
#[derive(Debug, Clone)]
pub struct FieldMethod {
    /// How far the calibration goes.
    pub stage: field::Stage,
    /// Use the site's dip (`true`) or estimate it (`false`, the reference-free default).
    pub known_dip: bool,
    /// The site's dip, degrees (used when `known_dip`).
    pub dip_deg: f64,
    /// The site's field magnitude B (the scale of `Km`).
    pub b: f64,
    /// Reference directions within this angle form one group, degrees.
    pub group_tol_deg: f64,
    /// Tolerance of the joint refinement (`None`: the `field` crate's default).
    pub tol: Option<f64>,
    /// Evaluation budget of the joint refinement (`None`: the `field` crate's default).
    pub max_nfev: Option<usize>,
    /// Temperature terms of the joint refinement (every position needs its `temp_c`).
    pub temperature: model::TemperatureOrder,
    /// Name what the readings do not determine (an SVD of the joint refinement's
    /// Jacobian, in the report's notes; off in Monte-Carlo loops).
    pub identify: bool,
}

/// The stand's positions as shots: positions whose reference directions agree within
/// `tol_deg` form a group when there are at least three of them, the others are free.
/// Groups are numbered in the order of their first position.
pub fn stand_shots(obs: &[Observation], tol_deg: f64) -> Vec<Shot> {
    let cos_tol = tol_deg.to_radians().cos();
    // each position's reference direction of the probe axis (north, east, down)
    let dirs: Vec<Vector3<f64>> = obs
        .iter()
        .map(|o| field::frame::from_inc_az(o.inc, o.az))
        .collect();
    // greedy clustering on the first member of each cluster: O(N x clusters)
    let mut heads: Vec<usize> = Vec::new();
    let mut cluster = Vec::with_capacity(obs.len());
    for (i, d) in dirs.iter().enumerate() {
        match heads.iter().position(|&h| dirs[h].dot(d) >= cos_tol) {
            Some(k) => cluster.push(k),
            None => {
                cluster.push(heads.len());
                heads.push(i);
            }
        }
    }
    let mut size = vec![0usize; heads.len()];
    for &k in &cluster {
        size[k] += 1;
    }
    // dense ids for the clusters big enough to be groups
    let mut id = vec![None; heads.len()];
    let mut next = 0u32;
    for (k, &n) in size.iter().enumerate() {
        if n >= 3 {
            id[k] = Some(next);
            next += 1;
        }
    }
    obs.iter()
        .zip(&cluster)
        .map(|(o, &k)| Shot {
            g: o.g,
            m: o.m,
            group: id[k],
            temp_c: o.temp_c,
        })
        .collect()
}

/// The shortest-arc rotation that takes the unit vector `p` to the probe z axis (for `p`
/// opposite to z, where every half turn about a horizontal axis is shortest: the one about
/// x).
fn to_probe_axis(p: &Vector3<f64>) -> Matrix3<f64> {
    let r = Rotation3::rotation_between(p, &Vector3::z())
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    *r.matrix()
}

impl FieldMethod {
    fn options(&self) -> field::Options {
        let mut o = field::Options::default()
            .stage(self.stage)
            .dip_deg(self.known_dip.then_some(self.dip_deg))
            .temperature(self.temperature);
        if let Some(t) = self.tol {
            o.tol = t;
        }
        if let Some(n) = self.max_nfev {
            o.max_nfev = n;
        }
        o
    }
}

impl Method for FieldMethod {
    fn label(&self) -> String {
        format!("field {}", self.stage.name())
    }

    fn fit(&self, data: &FitData<'_>) -> Result<Fit> {
        let t0 = Instant::now();
        if !(self.b.is_finite() && self.b > 0.0) {
            return Err(Error::Invalid(format!(
                "the field method needs the site's field magnitude B > 0 (the scale of Km), got {}",
                self.b
            )));
        }
        let obs = data.positions();
        let shots = stand_shots(&obs, self.group_tol_deg);
        let groups = shots
            .iter()
            .filter_map(|s| s.group)
            .max()
            .map_or(0, |g| g as usize + 1);
        let grouped = shots.iter().filter(|s| s.group.is_some()).count();
        let opts = self.options();
        let cal = field::calibrate_ungrouped(&shots, BodyAxis::Z, &opts)
            .map_err(|e| Error::Field(e.to_string()))?;
        let r = to_probe_axis(&cal.pointing_axis);
        let acc = SensorErrors::new(cal.acc.k * r.transpose(), cal.acc.o);
        let mag = SensorErrors::new(cal.mag.k * r.transpose() / self.b, cal.mag.o);
        let mut warnings = Vec::new();
        let temperature = cal.temperature.map(|mut t| {
            // The field's terms act on the accelerometer frame's axes, `K(T) = K0 D(T)`; in
            // the probe frame `K0 D R^T = (K0 R^T)(R D R^T)`. The model keeps a diagonal
            // D: its diagonal is kept, the rest (the slopes times the small turn R) is
            // dropped and its size reported. Without groups R = I and nothing is dropped.
            let mut dropped = 0.0_f64;
            for c in [&mut t.coefficients.acc, &mut t.coefficients.mag] {
                for v in [&mut c.s1, &mut c.s2] {
                    let d = r * Matrix3::from_diagonal(v) * r.transpose();
                    for i in 0..3 {
                        for j in 0..3 {
                            if i != j {
                                dropped = dropped.max(d[(i, j)].abs());
                            }
                        }
                    }
                    *v = d.diagonal();
                }
            }
            if dropped > 0.0 {
                warnings.push(format!(
                    "temperature scale slopes turned into the probe frame: off-diagonal \
                     parts up to {dropped:.2e} per degC (or degC^2) dropped"
                ));
            }
            t
        });
        let calibration = Calibration::Sensor(SensorCalibration {
            parameterisation: Parameterisation::Full,
            acc,
            mag: Some(mag),
            temperature,
        });
        let (az, _) = drop_near_vertical(data.azimuth);
        let ev = calibration.evaluate(data.tilt, &az)?;
        let mut stages = Vec::new();
        let time_s = t0.elapsed().as_secs_f64();
        match &cal.solve {
            Some(s) => stages.push(SolverReport {
                stage: if groups > 0 {
                    "joint refinement (magnitudes, dip, groups)".into()
                } else {
                    "joint refinement (magnitudes, dip)".into()
                },
                solver: crate::report::solver_name(s.method).into(),
                iterations: s.iterations,
                nfev: s.nfev,
                njev: s.iterations,
                initial_cost: s.initial_cost,
                final_cost: s.cost,
                optimality: s.optimality,
                status: s.status.to_string(),
                termination: (&s.status).into(),
                success: s.converged,
                time_s,
            }),
            None => stages.push(SolverReport::closed_form(
                self.stage.name(),
                "ellipsoid fit (closed form)",
                obs.len(),
                time_s,
            )),
        }
        warnings.insert(
            0,
            format!(
                "reference-free: the stand's INC and AZ only grouped its positions ({groups} \
             same-direction group(s) of {grouped} positions, {} free); the toolface's zero \
             is the accelerometer frame's (not determined without references)",
                shots.len() - grouped
            ),
        );
        if groups == 0 {
            warnings.push(
                "no same-direction groups: the probe axis is the z axis of the accelerometer's \
                 symmetric frame (right when the true Kg is symmetric)"
                    .into(),
            );
        }
        warnings.push(format!(
            "dip {} {:.4} deg; probe axis {:.4} deg from the accelerometer's z axis",
            if self.known_dip { "given" } else { "estimated" },
            cal.dip_deg,
            cal.axis_misalignment_deg()
        ));
        let full = Parameterisation::Full;
        if self.identify && cal.solve.is_some() {
            let id = crate::identify::field_identifiability(&cal.jacobian_physical())?;
            let nulls: Vec<String> = id
                .null_directions
                .iter()
                .map(|d| {
                    let c: Vec<String> = d
                        .components
                        .iter()
                        .map(|(n, x)| format!("{x:+.2} {n}"))
                        .collect();
                    format!("[{}]", c.join(" "))
                })
                .collect();
            warnings.push(format!(
                "identifiability of the joint refinement (physical parameters, over-complete): rank {} of {}; not determined by the readings: {}",
                id.rank,
                id.params,
                if nulls.is_empty() {
                    "nothing".to_string()
                } else {
                    nulls.join(", ")
                }
            ));
        }
        // The reference-free fit's parameters are crates/field's (its sensor model, the
        // pointing axis, the dip, the group directions), carried to the probe frame through
        // the pointing axis' rotation: its covariance needs the delta method through that
        // map, which is not implemented yet.
        let covariance = None;
        warnings.push(
            "no parameter covariance: not computed for the reference-free method yet (its parameters are mapped into the probe frame through the fitted pointing axis; the delta method through that map is not implemented)".into(),
        );
        let mut parameters = Vec::with_capacity(2 * full.n_sensor() + 1);
        for (k, o, s) in [("Kg", "Og", &acc), ("Km", "Om", &mag)] {
            let values = full.pack(s)?;
            parameters.extend(full.sensor_names(k, o).into_iter().zip(values));
        }
        parameters.push(("dip_deg".into(), cal.dip_deg));
        Ok(Fit {
            calibration,
            report: FitReport {
                method: "field".into(),
                objective: "reference-free".into(),
                parameterisation: Parameterisation::Full.name().into(),
                start: format!(
                    "ellipsoid fit per sensor, the rotation between the sensors from the dip{}",
                    if groups > 0 && self.stage != field::Stage::Ellipsoid {
                        ", the probe axis from the groups"
                    } else {
                        ""
                    }
                ),
                stages,
                parameters,
                identifiability: None,
                train_inclination: ev.inclination,
                train_azimuth: ev.azimuth,
                equioscillation: None,
                covariance,
                warnings,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every unit axis, the opposite of z included (where no shortest arc is unique), is
    /// turned onto z by a rotation. Tolerance 1e-7: next to the opposite of z the arc's
    /// angle comes from an arccosine of a dot product within rounding of -1, good to about
    /// sqrt(2 eps) = 2e-8; elsewhere the error is a few ulp.
    #[test]
    fn to_probe_axis_turns_every_axis_onto_z() {
        for p in [
            Vector3::z(),
            -Vector3::z(),
            Vector3::x(),
            Vector3::new(0.01, -0.02, 1.0).normalize(),
            Vector3::new(1e-9, 0.0, -1.0).normalize(),
        ] {
            let r = to_probe_axis(&p);
            assert!((r * p - Vector3::z()).norm() < 1e-7, "{p:?}");
            assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-12);
            assert!((r.determinant() - 1.0).abs() < 1e-12);
        }
    }
}

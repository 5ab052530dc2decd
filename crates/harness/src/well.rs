//! A calibration's error as a position error along a well: the `[well]` table of an
//! experiment names a trajectory and its site, and every trial's calibration is judged by
//! where it puts the well's last station (TD).
//!
//! **The resurvey.** At each station of the trajectory the tool sits at the station's
//! inclination and azimuth (the site's declination and convergence turn the trajectory's
//! azimuth into the magnetic one the sensors see) and a toolface that turns with the drill
//! string: station `k` has `TF = k x 137.508 deg` (the golden angle, so consecutive
//! stations are far apart on the circle and all toolfaces are visited evenly). The true
//! sensors of the trial read unit gravity and the site's field direction (its dip, at the
//! cell's field magnitude B, the unit the calibration was fitted in), without noise; the
//! calibration corrects the readings into an inclination and azimuth, and minimum
//! curvature over the corrected stations gives the surveyed well. Its TD minus the true
//! TD, in the high side / lateral / along-hole axes at TD and as a 3-D distance, in
//! metres, is the calibration's position error: exact, no linearisation, for any method
//! (an RBF network corrects angles, a sensor model vectors: both resurvey the same way).
//!
//! **The bound.** The Cramer-Rao bound's parameter covariance (crates/bound) propagated to
//! TD with the same toolfaces (first order, crates/survey): the expected squared position
//! error of an efficient calibration of the same stand, per axis.

use crate::error::{Error, Result};
use calib::Calibration;
use model::{Attitude, EarthField, Parameterisation, ProbeErrors};
use nalgebra::{DMatrix, Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use survey::{Geometry, Site, Station, Trajectory};

/// The golden angle, radians: the toolface step between consecutive stations.
const GOLDEN: f64 = 2.399_963_229_728_653;

/// The `[well]` table of an experiment, as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WellSpec {
    /// Name in tables (default: the trajectory's file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Trajectory CSV (`md,inc_deg,az_deg`, ...), relative to the experiment file.
    pub trajectory: PathBuf,
    /// Site TOML, relative to the experiment file.
    pub site: PathBuf,
}

/// A loaded well: its trajectory, site and the true positions and toolfaces.
#[derive(Debug, Clone)]
pub struct Well {
    /// Name in tables.
    pub name: String,
    /// The trajectory.
    pub trajectory: Trajectory,
    /// Its site.
    pub site: Site,
    /// The toolface at each station, radians.
    pub toolface: Vec<f64>,
    geometry: Geometry,
    /// Metres per unit of the trajectory's depth.
    metres: f64,
    /// The true position of TD (trajectory's unit).
    true_td: Vector3<f64>,
}

impl Well {
    /// Read the trajectory and site of `spec`, relative to the folder of `source` (the
    /// experiment file).
    pub fn load(spec: &WellSpec, source: &str) -> Result<Self> {
        let base = Path::new(source).parent().unwrap_or(Path::new(""));
        let at = |p: &Path| {
            if p.is_absolute() {
                p.to_path_buf()
            } else {
                base.join(p)
            }
        };
        let invalid = |e: survey::Error| Error::Invalid {
            file: source.into(),
            message: format!("well: {e}"),
        };
        let site = Site::from_path(&at(&spec.site)).map_err(invalid)?;
        let trajectory =
            Trajectory::from_path(&at(&spec.trajectory), site.depth_unit).map_err(invalid)?;
        let name = spec.name.clone().unwrap_or_else(|| {
            spec.trajectory
                .file_stem()
                .map_or("well".into(), |s| s.to_string_lossy().into_owned())
        });
        Ok(Self::new(name, trajectory, site))
    }

    /// A well from a trajectory and its site.
    pub fn new(name: String, trajectory: Trajectory, site: Site) -> Self {
        let n = trajectory.len();
        let toolface = (0..n)
            .map(|k| (k as f64 * GOLDEN).rem_euclid(std::f64::consts::TAU))
            .collect();
        let geometry = Geometry::new(&trajectory, &site);
        let true_td = geometry.points.last().map_or(Vector3::zeros(), |p| p.pos);
        Self {
            name,
            metres: site.depth_unit.to_metres(),
            trajectory,
            site,
            toolface,
            geometry,
            true_td,
        }
    }

    /// The high side / lateral / along-hole axes at TD (rows).
    pub fn hla_at_td(&self) -> Matrix3<f64> {
        self.geometry
            .hla
            .last()
            .copied()
            .unwrap_or_else(Matrix3::identity)
    }

    /// The position error at TD of `cal` on a tool whose true sensors are `truth`, in a
    /// field of magnitude `b` (the unit the calibration was fitted in): `[high side,
    /// lateral, along hole, 3-D]`, metres. `None` for a calibration without azimuth or one
    /// that cannot correct a reading.
    pub fn td_error(&self, truth: &ProbeErrors, cal: &Calibration, b: f64) -> Option<[f64; 4]> {
        if !cal.has_azimuth() {
            return None;
        }
        let field = EarthField {
            b,
            dip: self.site.dip,
        };
        let mut surveyed = Vec::with_capacity(self.trajectory.len());
        for (s, &tf) in self.trajectory.stations().iter().zip(&self.toolface) {
            let azm = self.site.magnetic_azimuth(s.az);
            let att = Attitude {
                inc: s.inc,
                az: azm,
                tf,
            };
            let g = truth.acc.k * model::attitude::gravity_probe(&att) + truth.acc.o;
            let m = truth.mag.k * model::attitude::field_probe(&att, &field) + truth.mag.o;
            let a = cal.angles(&g, &m).ok()?;
            // the azimuth error, wrapped, carried onto the trajectory's reference; at
            // vertical the azimuth is undefined and carries no position
            let daz = a.az.map_or(0.0, |z| wrap(z - azm));
            surveyed.push(Station {
                md: s.md,
                inc: a.inc,
                az: (s.az + daz).rem_euclid(std::f64::consts::TAU),
                tvd: None,
                toolface: None,
            });
        }
        let origin = self
            .geometry
            .points
            .first()
            .map_or(Vector3::zeros(), |p| p.pos);
        let td = survey::mincurve::positions_from(&surveyed, origin)
            .last()?
            .pos;
        let e = (td - self.true_td) * self.metres;
        if !e.iter().all(|x| x.is_finite()) {
            return None;
        }
        let hla = self.hla_at_td() * e;
        Some([hla.x, hla.y, hla.z, e.norm()])
    }

    /// The expected squared position error at TD (high side, lateral, along hole, m^2) of
    /// a calibration with parameter covariance `sigma` (the `param` layout of both sensors,
    /// accelerometer first, as crates/bound orders it) about the true sensors `truth`, in a
    /// field of magnitude `b`; first order, the same toolfaces as [`Well::td_error`]. The
    /// covariance may be singular (a bound's gauge directions): it is factored by its
    /// eigenvectors.
    pub fn td_variance(
        &self,
        truth: &ProbeErrors,
        param: Parameterisation,
        sigma: &DMatrix<f64>,
        b: f64,
    ) -> Option<[f64; 3]> {
        let mut theta = param.pack(&truth.acc).ok()?;
        theta.extend(param.pack(&truth.mag).ok()?);
        let p = theta.len();
        if sigma.nrows() != p || sigma.ncols() != p {
            return None;
        }
        let sym = (sigma + sigma.transpose()) * 0.5;
        let eig = sym.symmetric_eigen();
        let mut factor = eig.eigenvectors.clone();
        for (j, &v) in eig.eigenvalues.iter().enumerate() {
            let s = v.max(0.0).sqrt();
            factor.column_mut(j).scale_mut(s);
        }
        let cal = survey::Calibration {
            param,
            free: model::Free::Both,
            theta,
            covariance: DMatrix::zeros(p, p),
            g_norm: 1.0,
            b_norm: b,
        };
        // the sensitivities are taken at the site's dip
        let cov = survey::calibration::calibration_covariance_factored(
            &self.geometry,
            &self.trajectory,
            &self.site,
            &cal,
            &factor,
            &survey::Toolface::PerStation(self.toolface.clone()),
        )
        .ok()?;
        let k = cov.len().checked_sub(1)?;
        let h = cov.hla(k);
        Some([h[(0, 0)], h[(1, 1)], h[(2, 2)]])
    }
}

/// An angle wrapped to (-pi, pi].
fn wrap(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use calib::SensorCalibration;
    use model::SensorErrors;

    fn well1() -> Well {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/wells");
        let spec = WellSpec {
            name: None,
            trajectory: "well1.csv".into(),
            site: "well1_site.toml".into(),
        };
        Well::load(&spec, &root.join("x.toml").display().to_string()).unwrap()
    }

    fn truth() -> ProbeErrors {
        ProbeErrors {
            acc: SensorErrors::new(
                Matrix3::new(
                    9.8031, 0.0314, -0.0016, 0.0314, 9.7955, -0.0445, -0.0016, -0.0445, 9.804,
                ),
                Vector3::new(0.0098, 0.0053, 0.0021),
            ),
            mag: SensorErrors::new(
                Matrix3::new(
                    0.6484, 0.0016, -0.0006, 0.0016, 0.6485, -0.0023, -0.0006, -0.0023, 0.6552,
                ),
                Vector3::new(0.1542, 0.0771, 0.0308),
            ),
        }
    }

    fn sensor(acc: SensorErrors, mag: SensorErrors) -> Calibration {
        Calibration::Sensor(SensorCalibration {
            parameterisation: Parameterisation::Symmetric,
            acc,
            mag: Some(mag),
            temperature: None,
        })
    }

    /// The true calibration surveys the true well: no error at TD (1e-6 m is the
    /// round-off of 8 km of minimum curvature through corrected vectors).
    #[test]
    fn the_true_calibration_puts_td_where_it_is() {
        let w = well1();
        let t = truth();
        let e = w.td_error(&t, &sensor(t.acc, t.mag), 1.0).unwrap();
        assert!(e[3] < 1e-6, "{e:?}");
    }

    /// A small error propagates as the first-order covariance says: the resurveyed lateral
    /// error of an offset `d` on Om_z equals the square root of the propagated variance of
    /// a covariance `d^2` on that one parameter (to 2%: second-order terms of a 0.1%
    /// offset, and minimum curvature against the balanced-tangential derivative).
    #[test]
    fn a_single_offset_error_matches_its_first_order_variance() {
        let w = well1();
        let t = truth();
        let d = 0.6552e-3; // 0.1% of the field on the magnetometer's z axis
        let mut mag = t.mag;
        mag.o.z += d;
        let e = w.td_error(&t, &sensor(t.acc, mag), 1.0).unwrap();
        let p = Parameterisation::Symmetric;
        let n = 2 * p.n_sensor();
        let names: Vec<String> = {
            let mut v = p.sensor_names("Kg", "Og");
            v.extend(p.sensor_names("Km", "Om"));
            v
        };
        let j = names.iter().position(|s| s == "Om_z").unwrap();
        let mut sigma = DMatrix::zeros(n, n);
        sigma[(j, j)] = d * d;
        let v = w.td_variance(&t, p, &sigma, 1.0).unwrap();
        // lateral: first order, to 2%; high side: a magnetometer offset does not move
        // the inclination; along hole: second order in the lateral deflection
        let (lat, s_lat) = (e[1].abs(), v[1].max(0.0).sqrt());
        assert!(
            (lat - s_lat).abs() <= 0.02 * s_lat,
            "lateral: resurvey {lat} m, first order {s_lat} m"
        );
        assert!(
            e[0].abs() < 1e-4 && v[0].max(0.0).sqrt() < 1e-4,
            "{e:?} {v:?}"
        );
        assert!(e[2].abs() < 0.01 * lat, "{e:?}");
        assert!(
            e[1].abs() > 1.0,
            "a 0.1% axial offset moves TD laterally: {e:?}"
        );
    }
}

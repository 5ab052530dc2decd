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
    fn hla_at_td(&self) -> Matrix3<f64> {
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

/// The position errors at TD of a method's converged trials: the RMS per axis (about
/// zero, so comparable with the 1-sigma semi-axes of an error model, the square roots of
/// its covariance's diagonal) and the mean and 95th percentile of the 3-D distance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdSummary {
    /// Trials with a position error.
    pub n: usize,
    /// RMS high side error, metres.
    pub hs_rms: f64,
    /// RMS lateral error, metres.
    pub lat_rms: f64,
    /// RMS along-hole error, metres.
    pub ah_rms: f64,
    /// Mean 3-D distance, metres.
    pub d3_mean: f64,
    /// 95th percentile of the 3-D distance, metres.
    pub d3_p95: f64,
}

impl TdSummary {
    /// Over the converged records that have a position error (`None` without any).
    pub fn of<'a>(records: impl IntoIterator<Item = &'a crate::TrialRecord>) -> Option<Self> {
        let v: Vec<[f64; 4]> = records
            .into_iter()
            .filter(|r| r.is_ok())
            .filter_map(|r| Some([r.td_hs_m?, r.td_lat_m?, r.td_ah_m?, r.td_3d_m?]))
            .collect();
        if v.is_empty() {
            return None;
        }
        let n = v.len() as f64;
        let rms = |i: usize| (v.iter().map(|x| x[i] * x[i]).sum::<f64>() / n).sqrt();
        let d3: Vec<f64> = v.iter().map(|x| x[3]).collect();
        Some(Self {
            n: v.len(),
            hs_rms: rms(0),
            lat_rms: rms(1),
            ah_rms: rms(2),
            d3_mean: d3.iter().sum::<f64>() / n,
            d3_p95: calib::stats::quantile_sorted(&crate::stats::sorted(&d3), 0.95),
        })
    }
}

/// One row of the position table (`position.csv`, and the Markdown section beside it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PositionRow {
    /// Cell index.
    pub cell: usize,
    /// Method label, or the bound's row name.
    pub row: String,
    /// Trials with a position error (empty for a bound).
    pub trials: Option<usize>,
    /// RMS high side error at TD, m (for a bound: its expected RMS).
    pub hs_rms_m: Option<f64>,
    /// RMS lateral error at TD, m.
    pub lat_rms_m: Option<f64>,
    /// RMS along-hole error at TD, m.
    pub ah_rms_m: Option<f64>,
    /// Mean 3-D error at TD, m (empty for a bound).
    pub d3_mean_m: Option<f64>,
    /// 95th percentile of the 3-D error at TD, m (empty for a bound).
    pub d3_p95_m: Option<f64>,
}

impl PositionRow {
    /// A method's row.
    pub fn method(cell: usize, label: &str, td: Option<TdSummary>) -> Self {
        Self {
            cell,
            row: label.into(),
            trials: Some(td.map_or(0, |t| t.n)),
            hs_rms_m: td.map(|t| t.hs_rms),
            lat_rms_m: td.map(|t| t.lat_rms),
            ah_rms_m: td.map(|t| t.ah_rms),
            d3_mean_m: td.map(|t| t.d3_mean),
            d3_p95_m: td.map(|t| t.d3_p95),
        }
    }

    /// A bound's row (`rms`: expected RMS per axis).
    pub fn bound(cell: usize, label: &str, rms: Option<[f64; 3]>) -> Self {
        Self {
            cell,
            row: label.into(),
            trials: None,
            hs_rms_m: rms.map(|r| r[0]),
            lat_rms_m: rms.map(|r| r[1]),
            ah_rms_m: rms.map(|r| r[2]),
            d3_mean_m: None,
            d3_p95_m: None,
        }
    }
}

/// The 1-sigma semi-axes at TD (high side, lateral, along hole, m) of the ISCWSA MWD Rev5
/// model with its default magnitudes: every source, and its sensor terms alone (the
/// accelerometer and magnetometer bias and scale terms, the part a calibration is about).
pub fn iscwsa_td(well: &Well) -> Result<([f64; 3], [f64; 3])> {
    let model = survey::ToolModel::mwd_rev5();
    let cov = survey::position_covariances(&well.trajectory, &well.site, &model);
    let k = cov.len().saturating_sub(1);
    let total = cov.hla_sigmas(k);
    let mut sensors = Matrix3::zeros();
    for (src, s) in model.sources.iter().zip(&cov.sources) {
        if survey::run::is_sensor_weighting(src.weighting) {
            sensors += s.nev[k];
        }
    }
    let r = &well.geometry.hla[k];
    let h = r * sensors * r.transpose();
    Ok((total, [0, 1, 2].map(|a| h[(a, a)].max(0.0).sqrt())))
}

/// The Markdown section of a plan's position errors: the method and bound rows, then the
/// ISCWSA model's ellipse at TD for scale.
pub fn position_markdown(
    well: &Well,
    rows: &[PositionRow],
    cell_label: &dyn Fn(usize) -> String,
) -> String {
    let f = |x: Option<f64>| x.map_or("-".into(), |v| crate::stats::sig(v, 3));
    let mut t = crate::table::Table::new(&[
        "cell",
        "method",
        "trials",
        "high side RMS (m)",
        "lateral RMS (m)",
        "along hole RMS (m)",
        "3-D mean (m)",
        "3-D p95 (m)",
    ]);
    // a method without an azimuth (tilt only) has no position: in the CSV, not here
    for r in rows.iter().filter(|r| r.trials != Some(0)) {
        t.push(vec![
            cell_label(r.cell),
            r.row.clone(),
            r.trials.map_or("-".into(), |n| n.to_string()),
            f(r.hs_rms_m),
            f(r.lat_rms_m),
            f(r.ah_rms_m),
            f(r.d3_mean_m),
            f(r.d3_p95_m),
        ]);
    }
    let n = well.trajectory.len();
    let td = well.trajectory.stations().last().map_or(0.0, |s| s.md);
    let mut md = format!(
        "## Position error at TD on well `{}`

Each trial's calibration resurveys the well ({n} stations to MD {td} {}; the toolface turns by the golden angle from station to station; site dip {:.1} deg): the TD it gives minus the true TD, in the high side, lateral and along-hole axes at TD. Per method the RMS over the converged trials (comparable with 1-sigma semi-axes) and the mean and 95th percentile of the 3-D distance. `CRLB` rows: the Cramer-Rao bound's parameter covariance of the same stands propagated to TD (first order), expected RMS.\n\n",
        well.name,
        well.trajectory.unit().name(),
        well.site.dip.to_degrees()
    );
    md.push_str(&t.to_markdown());
    if let Ok((total, sensors)) = iscwsa_td(well) {
        md.push_str(&format!(
            "\nFor scale, the ISCWSA MWD Rev5 model with its default magnitudes at TD: 1-sigma semi-axes {} / {} / {} m (high side / lateral / along hole) from all 35 sources, {} / {} / {} m from its accelerometer and magnetometer bias and scale terms alone (what a calibration is about).\n",
            crate::stats::sig(total[0], 4),
            crate::stats::sig(total[1], 4),
            crate::stats::sig(total[2], 4),
            crate::stats::sig(sensors[0], 3),
            crate::stats::sig(sensors[1], 3),
            crate::stats::sig(sensors[2], 3),
        ));
    }
    md
}

/// What [`export`] wrote: the rows of `position.csv` and its Markdown section.
pub struct Exported {
    /// The rows, per cell the methods then the bounds.
    pub rows: Vec<PositionRow>,
    /// The section for `summary.md` / `table.md`.
    pub markdown: String,
}

/// A stand run's position table: per cell, each method's [`TdSummary`] and the bound's
/// rows; written to `out/position.csv` (`None` when the plan has no well).
pub fn export(
    plan: &crate::Plan,
    records: &[crate::TrialRecord],
    out: &Path,
) -> Result<Option<Exported>> {
    let Some(spec) = &plan.well else {
        return Ok(None);
    };
    let well = Well::load(spec, &plan.source)?;
    let n_m = plan.methods.len().max(1);
    let per_cell = plan.trials * n_m;
    let mut rows = Vec::new();
    for (c, cell) in plan.cells.iter().enumerate() {
        let recs = records.get(c * per_cell..(c + 1) * per_cell).unwrap_or(&[]);
        for (m, mp) in plan.methods.iter().enumerate() {
            let td = TdSummary::of(recs.iter().skip(m).step_by(n_m));
            rows.push(PositionRow::method(c, &mp.label, td));
        }
        let stands = plan.trials.min(crate::crlb::MAX_STANDS);
        for (d, rms) in crate::crlb::td_bounds(plan, cell, stands, &well)? {
            rows.push(PositionRow::bound(c, d.label(), rms));
        }
    }
    let path = out.join("position.csv");
    let mut wr = csv::Writer::from_writer(Vec::new());
    for r in &rows {
        wr.serialize(r).map_err(|cause| Error::Csv {
            what: "position.csv".into(),
            cause,
        })?;
    }
    let bytes = wr.into_inner().map_err(|e| Error::Csv {
        what: "position.csv".into(),
        cause: e.into_error().into(),
    })?;
    formats::atomic::write(&path, &bytes).map_err(|e| Error::io(&path, e))?;
    let label = |c: usize| plan.cells[c].describe();
    let markdown = position_markdown(&well, &rows, &label);
    Ok(Some(Exported { rows, markdown }))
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

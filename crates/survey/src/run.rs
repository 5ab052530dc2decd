//! What `incal survey` does, as a library function: read the files, compute, write
//! `stations.csv`, `sources.csv` and `summary.json` into the output folder, and return the
//! summary (its `Display` is the text to print).

use crate::calibration::{Toolface, eigen_terms, iscwsa_summary};
use crate::covariance::PositionCovariances;
use crate::error::{Error, Result};
use crate::error_model::propagate;
use crate::geometry::Geometry;
use crate::output::{write_atomic, write_tables};
use crate::site::Site;
use crate::tool_model::ToolModel;
use crate::trajectory::Trajectory;
use crate::weighting::Weighting;
use serde::Serialize;
use std::fmt;
use std::path::PathBuf;

/// The inputs of `incal survey`.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyOptions {
    /// `--trajectory FILE`: stations CSV.
    pub trajectory: PathBuf,
    /// `--site SITE.toml`.
    pub site: PathBuf,
    /// `--tool-model FILE` (TOML or JSON); default the shipped ISCWSA MWD Rev5.
    pub tool_model: Option<PathBuf>,
    /// `--params P.json`: a calibration's parameter file (`incal-params/2` with
    /// `report.covariance`); its covariance's terms replace the tool model's sensor terms.
    pub params: Option<PathBuf>,
    /// `--sigma N`: the summary's semi-axes and ellipse at N standard deviations.
    pub sigma: f64,
    /// `--out DIR`.
    pub out: PathBuf,
}

/// One contributor to the total at TD.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Contributor {
    /// Source code.
    pub source: String,
    /// Its share of the trace of the total NEV covariance at TD.
    pub share: f64,
}

/// The summary at TD.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Tool model name.
    pub tool_model: String,
    /// Number of stations.
    pub stations: usize,
    /// MD at TD, in `depth_unit`.
    pub md_td: f64,
    /// The trajectory's depth unit.
    pub depth_unit: String,
    /// The number of standard deviations of the semi-axes and ellipse.
    pub sigma: f64,
    /// `sigma * sqrt(hh, ll, aa)` at TD, m.
    pub semi_axes_hla_m: [f64; 3],
    /// `sigma *` the principal semi-axes of the 3-D ellipsoid at TD, m, largest first.
    pub principal_semi_axes_m: [f64; 3],
    /// Horizontal ellipse at TD: `sigma *` semi-major, semi-minor (m) and the major
    /// axis' azimuth (degrees, [0, 180)).
    pub horizontal_ellipse: [f64; 3],
    /// The largest contributors at TD (at most 8).
    pub contributors: Vec<Contributor>,
    /// How the calibration's toolface was treated (`None` without `--params`).
    pub calibration_toolface: Option<String>,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} along {} stations to MD {} {}",
            self.tool_model, self.stations, self.md_td, self.depth_unit
        )?;
        let [h, l, a] = self.semi_axes_hla_m;
        writeln!(
            f,
            "at TD, {} sigma: high side {h:.2} m, lateral {l:.2} m, along hole {a:.2} m",
            self.sigma
        )?;
        let [p1, p2, p3] = self.principal_semi_axes_m;
        writeln!(f, "principal semi-axes {p1:.2} / {p2:.2} / {p3:.2} m")?;
        let [ma, mi, az] = self.horizontal_ellipse;
        writeln!(
            f,
            "horizontal ellipse {ma:.2} x {mi:.2} m, major axis at azimuth {az:.1} deg"
        )?;
        if let Some(t) = &self.calibration_toolface {
            writeln!(f, "calibration toolface: {t}")?;
        }
        write!(f, "largest contributors at TD (share of the trace):")?;
        for (i, c) in self.contributors.iter().enumerate() {
            let sep = if i == 0 { " " } else { ", " };
            write!(f, "{sep}{} {:.1}%", c.source, 100.0 * c.share)?;
        }
        Ok(())
    }
}

/// The weighting functions a calibration's terms replace.
pub fn is_sensor_weighting(w: Weighting) -> bool {
    use Weighting::*;
    matches!(
        w,
        AbxyTi1
            | AbxyTi2
            | Abz
            | AsxyTi1
            | AsxyTi2
            | AsxyTi3
            | Asz
            | MbxyTi1
            | MbxyTi2
            | Mbz
            | MsxyTi1
            | MsxyTi2
            | MsxyTi3
            | Msz
    )
}

/// Compute and write everything for `incal survey`.
///
/// Without `--params`: the tool model's sources. With it: the tool model's sources other
/// than the sensor terms, plus one systematic term per eigenvector of the calibration's
/// covariance (`CAL-E1`, ...), with the toolface of every station if the trajectory has a
/// `toolface_deg` for every station after the first, else averaged over a common
/// toolface. Also writes `calibration_terms.json` (export (a): each term's code, sigma and
/// unit direction by parameter name) and `calibration_summary.toml` (export (b): the
/// ISCWSA summary of the calibration's magnitudes).
pub fn run(opts: &SurveyOptions) -> Result<Summary> {
    if !(opts.sigma.is_finite() && opts.sigma > 0.0) {
        return Err(Error::Invalid(format!(
            "--sigma {} must be a positive number",
            opts.sigma
        )));
    }
    let site = Site::from_path(&opts.site)?;
    let traj = Trajectory::from_path(&opts.trajectory, site.depth_unit)?;
    let mut model = match &opts.tool_model {
        Some(p) => ToolModel::from_path(p)?,
        None => ToolModel::mwd_rev5(),
    };
    let mut toolface_note = None;
    let cal = match &opts.params {
        Some(p) => Some(crate::calibration_file::from_path(p)?),
        None => None,
    };
    if cal.is_some() {
        model.sources.retain(|s| !is_sensor_weighting(s.weighting));
        model.name = format!("{} (sensor terms from the calibration)", model.name);
    }
    let geom = Geometry::new(&traj, &site);
    let mut cov = propagate(&geom, &model);
    if let Some(cal) = &cal {
        let all_tf = traj.stations().iter().skip(1).all(|s| s.toolface.is_some());
        let tf = if all_tf {
            toolface_note = Some("per station (the trajectory's toolface_deg)".to_string());
            Toolface::FromTrajectory
        } else {
            toolface_note = Some(
                "averaged over a uniform toolface common to all stations (no toolface_deg on every station)"
                    .to_string(),
            );
            Toolface::Averaged
        };
        let (eig, terms) = eigen_terms(&traj, &site, cal, &tf)?;
        merge(&mut cov, terms);
        let summary = iscwsa_summary(cal, &site)?;
        std::fs::create_dir_all(&opts.out).map_err(|source| Error::Io {
            path: opts.out.clone(),
            source,
        })?;
        let p = opts.out.join("calibration_summary.toml");
        write_atomic(&p, summary.to_toml_string().as_bytes())?;
        // export (a): the eigenvector terms, with the parameter names
        let names = cal.names();
        let rows: Vec<serde_json::Value> = eig
            .iter()
            .map(|t| {
                let dir: serde_json::Map<String, serde_json::Value> = names
                    .iter()
                    .zip(&t.direction)
                    .map(|(n, v)| (n.clone(), serde_json::Value::from(*v)))
                    .collect();
                serde_json::json!({"code": t.code, "sigma": t.sigma, "propagation": "systematic", "direction": dir})
            })
            .collect();
        let p = opts.out.join("calibration_terms.json");
        let json = serde_json::to_string_pretty(&rows).map_err(|e| Error::Io {
            path: p.clone(),
            source: e.into(),
        })?;
        write_atomic(&p, json.as_bytes())?;
    }
    write_tables(&cov, &opts.out)?;
    let k = cov.len() - 1;
    let s = opts.sigma;
    let hla = cov.hla_sigmas(k).map(|v| v * s);
    let pr = cov.principal_sigmas(k).map(|v| v * s);
    let c = cov.total[k].fixed_view::<2, 2>(0, 0).into_owned();
    let e = crate::covariance::ellipse2(&c, s);
    let summary = Summary {
        tool_model: model.name.clone(),
        stations: cov.len(),
        md_td: cov.points[k].md,
        depth_unit: traj.unit().name().to_string(),
        sigma: s,
        semi_axes_hla_m: hla,
        principal_semi_axes_m: pr,
        horizontal_ellipse: [e.major, e.minor, e.orientation.to_degrees()],
        contributors: cov
            .contributors(k)
            .into_iter()
            .take(8)
            .map(|(source, share)| Contributor { source, share })
            .collect(),
        calibration_toolface: toolface_note,
    };
    let p = opts.out.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).map_err(|e| Error::Io {
        path: p.clone(),
        source: e.into(),
    })?;
    write_atomic(&p, json.as_bytes())?;
    Ok(summary)
}

/// Add another set of sources (same well) to a result.
pub fn merge(into: &mut PositionCovariances, other: PositionCovariances) {
    for (t, o) in into.total.iter_mut().zip(&other.total) {
        *t += o;
    }
    into.sources.extend(other.sources);
}

//! `incal survey`: the position uncertainty of a well (the ellipse of uncertainty), by
//! the ISCWSA MWD Rev5 tool model or a calibration's own covariance, over `survey::run`,
//! with its figures (`harness::survey_figures`).

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use harness::survey_figures::{self, SourceSet, SurveyFigures};
use std::collections::HashSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use survey::run::is_sensor_weighting;
use survey::{Site, SurveyOptions, ToolModel, Toolface, Trajectory};

/// The confidence of the ellipses of the plan and section views.
pub const CONFIDENCE: f64 = 0.95;
/// How many ellipses along the well in the plan and section views.
pub const ELLIPSES: usize = 5;

/// What `incal survey` writes into `--out` (the calibration files only with `--params`).
pub const OUTPUTS: [&str; 5] = [
    "stations.csv",
    "sources.csv",
    "summary.json",
    "calibration_terms.json",
    "calibration_summary.toml",
];

/// Files that mark a folder as another command's output (`sweep`, `field`, `reproduce`).
const FOREIGN: [&str; 6] = [
    "summary.md",
    "summary.csv",
    "trials.csv",
    "table.md",
    "fits.json",
    "cells",
];

/// Arguments of `incal survey`.
#[derive(Args, Debug)]
pub struct SurveyArgs {
    /// (required) Trajectory CSV: `md,inc_deg,az_deg` (+ optional `tvd`, `toolface_deg`),
    /// MD in the site's depth unit, INC from vertical, AZ clockwise from the site's azimuth
    /// reference.
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// (required) Site TOML: latitude_deg, g_m_s2, b_nt, dip_deg, declination_deg,
    /// convergence_deg, depth_unit (m or ft), azimuth_reference (true, grid or magnetic);
    /// every key required.
    #[arg(long, value_name = "SITE.toml")]
    pub site: Option<PathBuf>,
    /// Tool model (TOML, or JSON with .json): the error sources; default the shipped
    /// ISCWSA MWD Rev5 (35 sources).
    #[arg(long, value_name = "FILE")]
    pub tool_model: Option<PathBuf>,
    /// A calibration's parameter file (`incal-params/2`, as `incal calibrate --out` writes
    /// it, with its parameter covariance): the covariance's terms replace the tool model's
    /// sensor terms (ABXY ... MSZ); the figures show both.
    #[arg(long, value_name = "P.json")]
    pub params: Option<PathBuf>,
    /// Standard deviations of the printed semi-axes and horizontal ellipse, of
    /// summary.json and of the semi-axes figure (the plan and section ellipses are 95%).
    #[arg(long, value_name = "N", default_value_t = 1.0)]
    pub sigma: f64,
    /// (required) Output folder: stations.csv, sources.csv, summary.json, the SVG figures.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Refuse an `--out` that is an input, a file, or a folder of another command's outputs,
/// and any output file that is an input.
fn check_out(out: &Path, inputs: &[&Path]) -> Result<()> {
    if out.exists() && !out.is_dir() {
        formats::atomic::check_distinct(out, inputs)?;
        bail!(
            "--out {}: is a file, expected a folder (stations.csv, sources.csv, summary.json and the figures go into it)",
            out.display()
        );
    }
    if let Some(f) = FOREIGN.iter().find(|f| out.join(f).exists()) {
        bail!(
            "--out {}: holds another command's outputs ({f}); survey would mix its files with them: choose another --out",
            out.display()
        );
    }
    for name in OUTPUTS.iter().chain(&survey_figures::FILES) {
        formats::atomic::check_distinct(&out.join(name), inputs)
            .with_context(|| format!("--out {}", out.display()))?;
    }
    Ok(())
}

/// A flag `incal survey` cannot do without: its absence is bad input (exit 1, as every
/// other error of the command), not a usage error.
fn required<'a>(v: &'a Option<PathBuf>, flag: &str, what: &str) -> Result<&'a Path> {
    v.as_deref()
        .ok_or_else(|| anyhow!("missing {flag}: {what} (see `incal survey --help`)"))
}

/// `incal survey`.
pub fn survey(a: &SurveyArgs) -> Result<()> {
    let trajectory = required(
        &a.trajectory,
        "--trajectory FILE",
        "the stations CSV (md,inc_deg,az_deg)",
    )?;
    let site_path = required(
        &a.site,
        "--site SITE.toml",
        "the site file (latitude_deg, g_m_s2, b_nt, dip_deg, declination_deg, convergence_deg, depth_unit, azimuth_reference)",
    )?;
    let out_dir = required(&a.out, "--out DIR", "the output folder")?;
    let mut inputs: Vec<&Path> = vec![trajectory, site_path];
    inputs.extend(a.tool_model.as_deref());
    inputs.extend(a.params.as_deref());
    check_out(out_dir, &inputs)?;
    let opts = SurveyOptions {
        trajectory: trajectory.to_path_buf(),
        site: site_path.to_path_buf(),
        tool_model: a.tool_model.clone(),
        params: a.params.clone(),
        sigma: a.sigma,
        out: out_dir.to_path_buf(),
    };
    // a singular covariance names its parameter, not its file
    let name_params = |e: survey::Error| match (&e, &a.params) {
        (
            survey::Error::SingularCovariance { .. } | survey::Error::NotSemiDefinite { .. },
            Some(p),
        ) => anyhow!("{}: {e}", p.display()),
        _ => anyhow::Error::new(e),
    };
    let summary = survey::run(&opts).map_err(name_params)?;

    // the figures: the same inputs, the sets of sources apart
    let site = Site::from_path(site_path)?;
    let traj = Trajectory::from_path(trajectory, site.depth_unit)?;
    let model = match &a.tool_model {
        Some(p) => ToolModel::from_path(p)?,
        None => ToolModel::mwd_rev5(),
    };
    let sensor: HashSet<String> = model
        .sources
        .iter()
        .filter(|s| is_sensor_weighting(s.weighting))
        .map(|s| s.code.clone())
        .collect();
    let base = survey::propagate(&survey::Geometry::new(&traj, &site), &model);
    let cal = match &a.params {
        Some(p) => {
            let cal = survey::calibration_file::from_path(p)?;
            let all_tf = traj.stations().iter().skip(1).all(|s| s.toolface.is_some());
            let tf = if all_tf {
                Toolface::FromTrajectory
            } else {
                Toolface::Averaged
            };
            Some(
                survey::eigen_terms(&traj, &site, &cal, &tf)
                    .map_err(name_params)?
                    .1,
            )
        }
        None => None,
    };
    // the total with the calibration: the tool model's other terms plus the calibration's,
    // as `survey::run` computes it
    let with = cal.as_ref().map(|cal| {
        let mut w = base.clone();
        w.sources.retain(|s| !sensor.contains(&s.code));
        w.sources.extend(cal.sources.iter().cloned());
        w
    });
    let name = model.name.clone();
    // solid: the tool model's; dashed: with the calibration's terms
    let mut sets = vec![
        SourceSet {
            label: format!("total, {name}"),
            colour: 0,
            dashed: false,
            cov: &base,
            keep: Box::new(|_| true),
            ellipses: true,
        },
        SourceSet {
            label: format!("sensor terms of {name}"),
            colour: 1,
            dashed: false,
            cov: &base,
            keep: Box::new(|c| sensor.contains(c)),
            ellipses: false,
        },
    ];
    if let (Some(cal), Some(with)) = (&cal, &with) {
        sets.push(SourceSet {
            label: "calibration terms (--params)".into(),
            colour: 2,
            dashed: true,
            cov: cal,
            keep: Box::new(|_| true),
            ellipses: false,
        });
        sets.push(SourceSet {
            label: "total with the calibration".into(),
            colour: 3,
            dashed: true,
            cov: with,
            keep: Box::new(|_| true),
            ellipses: true,
        });
    }
    let unit = traj.unit();
    let figs = SurveyFigures::new(
        &name,
        unit.name(),
        1.0 / unit.to_metres(),
        &sets,
        a.sigma,
        CONFIDENCE,
        ELLIPSES,
    )?;
    survey_figures::write_all(out_dir, &figs)?;

    let mut out = std::io::stdout().lock();
    writeln!(out, "{summary}")?;
    let cal_files = if a.params.is_some() {
        ", calibration_terms.json, calibration_summary.toml"
    } else {
        ""
    };
    writeln!(
        out,
        "wrote {}/{{stations.csv, sources.csv, summary.json{cal_files}}} and {} figures ({})",
        out_dir.display(),
        survey_figures::FILES.len(),
        survey_figures::FILES.join(", ")
    )?;
    Ok(())
}

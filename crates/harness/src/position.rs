//! The position table of a stand run on a well: per cell, each method's position error
//! at TD over its trials ([`TdSummary`]), the Cramer-Rao bound's rows, and the ISCWSA
//! model's ellipse for scale; `position.csv` and its Markdown section. Above the well
//! (crate::well), the bound (crate::crlb) and the plan.

use crate::error::{Error, Result};
use crate::well::Well;
use nalgebra::Matrix3;
use serde::Serialize;
use std::path::Path;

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
    let r = well.hla_at_td();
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

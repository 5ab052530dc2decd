//! `incal sweep`'s exporter: `trials.csv` (the records), `summary.csv` and `summary.md`
//! (per cell and method: bootstrap intervals over the converged trials and the count of
//! each termination reason), `timings.csv` (the runner's own account) and the figures.

use crate::crlb;
use crate::error::{Error, Result};
use crate::plan::{Cell, Plan, SweepMode};
use crate::plot::{self, BandFigure, BandPoint, BandSeries};
use crate::record::{Outcome, SummaryRecord, TestSet, TrialRecord};
use crate::runner::RunOutput;
use crate::stats::{self, Statistic, sig};
use crate::table::Table;
use formats::atomic;
use rayon::prelude::*;
use std::path::Path;

/// The four test sets of the summaries: inclination and azimuth, noisy and clean.
pub const SETS: [TestSet; 4] = [
    TestSet::IncNoisy,
    TestSet::IncClean,
    TestSet::AzNoisy,
    TestSet::AzClean,
];

/// What `sweep` wrote.
pub struct SweepReport {
    /// Figures drawn.
    pub figures: usize,
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic::write(path, bytes).map_err(|e| Error::io(path, e))
}

fn csv_err(what: &str) -> impl Fn(csv::Error) -> Error + '_ {
    move |cause| Error::Csv {
        what: what.into(),
        cause,
    }
}

/// Write a sweep's files from its run into `out`.
pub fn export(plan: &Plan, out: &Path, run: &RunOutput) -> Result<SweepReport> {
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let axes = AxisColumns {
        labels: plan.axis_labels(),
        values: (0..plan.cells.len()).map(|c| plan.axis_values(c)).collect(),
    };
    write(&out.join("trials.csv"), &trials_csv(&axes, &run.records)?)?;
    let summary = summarise(plan, &run.records);
    let bounds = plan
        .cells
        .iter()
        .map(|c| crlb::cell_bounds(plan, c, plan.trials.min(crlb::MAX_STANDS)))
        .collect::<Result<Vec<_>>>()?;
    let labels: Vec<String> = plan.methods.iter().map(|m| m.label.clone()).collect();
    write(
        &out.join("summary.csv"),
        &summary_csv(&axes, &labels, &summary)?,
    )?;
    let mut md = summary_md(plan, &axes, &summary, &bounds);
    let position = crate::position::export(plan, &run.records, out)?;
    if let Some(p) = &position {
        md.push('\n');
        md.push_str(&p.markdown);
    }
    write(&out.join("summary.md"), md.as_bytes())?;
    crate::timings::write(out, &labels, run)?;
    let mut figures = figures(out, plan, &plan.cells, &labels, &summary, &bounds)?;
    if let Some(p) = &position {
        figures += position_figures(out, plan, &labels, &p.rows)?;
    }
    Ok(SweepReport { figures })
}

/// Axis labels and, per cell, the value of each axis (`base` for an axis a one-at-a-time
/// cell does not move).
struct AxisColumns {
    labels: Vec<String>,
    values: Vec<Vec<String>>,
}

/// `trials.csv`: the axis values of each record's cell, then the record's own columns (from
/// its serde fields).
fn trials_csv(axes: &AxisColumns, records: &[TrialRecord]) -> Result<Vec<u8>> {
    with_axes(axes, records, |r| r.cell, "trials.csv")
}

/// Serde records as CSV, each row preceded by the axis values of its cell.
fn with_axes<T: serde::Serialize>(
    axes: &AxisColumns,
    records: &[T],
    cell: impl Fn(&T) -> usize,
    what: &str,
) -> Result<Vec<u8>> {
    let mut body = csv::Writer::from_writer(Vec::new());
    for r in records {
        body.serialize(r).map_err(csv_err(what))?;
    }
    let body = body.into_inner().map_err(|e| Error::Csv {
        what: what.into(),
        cause: e.into_error().into(),
    })?;
    if axes.labels.is_empty() {
        return Ok(body);
    }
    let mut rd = csv::Reader::from_reader(body.as_slice());
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut h: Vec<String> = axes.labels.clone();
    h.extend(
        rd.headers()
            .map_err(csv_err(what))?
            .iter()
            .map(String::from),
    );
    w.write_record(&h).map_err(csv_err(what))?;
    for (rec, r) in rd.records().zip(records) {
        let rec = rec.map_err(csv_err(what))?;
        let mut row = axes.values[cell(r)].clone();
        row.extend(rec.iter().map(String::from));
        w.write_record(&row).map_err(csv_err(what))?;
    }
    w.into_inner().map_err(|e| Error::Csv {
        what: what.into(),
        cause: e.into_error().into(),
    })
}

/// The summary of one test set over the converged trials of a cell and method.
#[derive(Debug, Clone, Copy)]
struct SetSummary {
    mean: stats::Interval,
    median: stats::Interval,
    p95: stats::Interval,
    q025: f64,
    q975: f64,
    max_mean: f64,
}

struct SummaryRow {
    cell: usize,
    method: usize,
    trials: usize,
    ok: usize,
    not_converged: usize,
    failed: usize,
    terminations: String,
    sets: [Option<SetSummary>; 4],
    td: Option<crate::position::TdSummary>,
}

/// Per (cell, method) summaries. The bootstrap dominates the serial tail of a sweep, so the
/// pairs run in parallel; each interval has its own seed and the rows are collected in
/// (cell, method) order, so the output does not depend on the thread count.
fn summarise(plan: &Plan, records: &[TrialRecord]) -> Vec<SummaryRow> {
    let n_m = plan.methods.len();
    let per_cell = plan.trials * n_m;
    let pairs: Vec<(usize, usize)> = (0..plan.cells.len())
        .flat_map(|c| (0..n_m).map(move |m| (c, m)))
        .collect();
    pairs
        .par_iter()
        .map(|&(c, m)| {
            let cell = records.get(c * per_cell..(c + 1) * per_cell).unwrap_or(&[]);
            let mine: Vec<&TrialRecord> = cell.iter().skip(m).step_by(n_m.max(1)).collect();
            let count = |k: Outcome| mine.iter().filter(|r| r.outcome == k).count();
            let terminations = stats::tally(mine.iter().filter_map(|r| r.termination))
                .iter()
                .map(|(t, n)| format!("{t}: {n}"))
                .collect::<Vec<_>>()
                .join("; ");
            // the four test sets and, within each, the three statistics run in parallel as
            // well (a sweep of one cell and one method would otherwise be serial here)
            let per_set: Vec<Option<SetSummary>> = (0..4)
                .into_par_iter()
                .map(|s| {
                    let ok: Vec<[f64; 6]> = mine
                        .iter()
                        .filter(|r| r.is_ok())
                        .filter_map(|r| r.stats(SETS[s]))
                        .collect();
                    if ok.is_empty() {
                        return None;
                    }
                    let means: Vec<f64> = ok.iter().map(|a| a[0]).collect();
                    let maxes: Vec<f64> = ok.iter().map(|a| a[3]).collect();
                    let seed =
                        simulator::derive_seed(plan.seed, &[c as u64, m as u64, s as u64, 0xb007]);
                    let b = |st| stats::bootstrap(&means, st, seed);
                    let (mean, (median, p95)) = rayon::join(
                        || b(Statistic::Mean),
                        || rayon::join(|| b(Statistic::Median), || b(Statistic::P95)),
                    );
                    let sorted = stats::sorted(&means);
                    Some(SetSummary {
                        mean: mean?,
                        median: median?,
                        p95: p95?,
                        q025: calib::stats::quantile_sorted(&sorted, 0.025),
                        q975: calib::stats::quantile_sorted(&sorted, 0.975),
                        max_mean: stats::mean(&maxes),
                    })
                })
                .collect();
            let mut sets = [None; 4];
            for (slot, v) in sets.iter_mut().zip(per_set) {
                *slot = v;
            }
            SummaryRow {
                cell: c,
                method: m,
                trials: mine.len(),
                ok: count(Outcome::Ok),
                not_converged: count(Outcome::NotConverged),
                failed: count(Outcome::Failed),
                terminations,
                sets,
                td: crate::position::TdSummary::of(mine.iter().copied()),
            }
        })
        .collect()
}

fn summary_csv(axes: &AxisColumns, methods: &[String], summary: &[SummaryRow]) -> Result<Vec<u8>> {
    let records: Vec<SummaryRecord> = summary
        .iter()
        .map(|r| {
            let mut rec = SummaryRecord {
                cell: r.cell,
                method: methods.get(r.method).cloned().unwrap_or_default(),
                trials: r.trials,
                ok: r.ok,
                not_converged: r.not_converged,
                failed: r.failed,
                terminations: r.terminations.clone(),
                td_hs_rms_m: r.td.map(|t| t.hs_rms),
                td_lat_rms_m: r.td.map(|t| t.lat_rms),
                td_ah_rms_m: r.td.map(|t| t.ah_rms),
                td_3d_mean_m: r.td.map(|t| t.d3_mean),
                ..SummaryRecord::default()
            };
            for (k, s) in r.sets.iter().enumerate() {
                rec.set_summary(
                    k,
                    s.map(|s| {
                        [
                            s.mean.value,
                            s.mean.lo,
                            s.mean.hi,
                            s.median.value,
                            s.median.lo,
                            s.median.hi,
                            s.p95.value,
                            s.p95.lo,
                            s.p95.hi,
                            s.q025,
                            s.q975,
                            s.max_mean,
                        ]
                    }),
                );
            }
            rec
        })
        .collect();
    with_axes(axes, &records, |r| r.cell, "summary.csv")
}

fn summary_md(
    exp: &Plan,
    axes: &AxisColumns,
    summary: &[SummaryRow],
    bounds: &[crlb::CellBounds],
) -> String {
    let trials = exp.trials;
    let labels: Vec<String> = exp.methods.iter().map(|m| m.label.clone()).collect();
    let values: Vec<Vec<String>> = (0..axes.values.len())
        .map(|c| table_values(exp, c, &axes.values[c]))
        .collect();
    let mut md = format!(
        "# Sweep `{}`\n\n{}{} cells x {trials} trials per cell, seed {} (trial seed \
`derive_seed({}, [trial])`, the same stands in every cell: common random numbers). Per trial, the statistic is the mean |error| over the test \
positions, in degrees (azimuth wrapped). Per cell and method: the mean, median and 95th \
percentile of that statistic over the converged trials, each with a 95% percentile-bootstrap \
interval in brackets ({} resamples, fixed seed). `ok` counts converged trials; failed fits \
and non-converged solves are counted and left out of every average; `terminations` counts \
each solver's reason for stopping. `CRLB` rows: the Cramer-Rao bound of each training data set \
(vector model, stand attitudes known; for both sets also with the toolface free; averaged over the first 200 of the same stands); `efficiency` = bound / \
mean error of the method's own data set (1 = efficient).\n\n",
        exp.name,
        if exp.description.trim().is_empty() {
            String::new()
        } else {
            format!("{}\n\n", exp.description.trim())
        },
        axes.values.len(),
        exp.seed,
        exp.seed,
        stats::RESAMPLES
    );
    let iv =
        |i: &stats::Interval| format!("{} [{}, {}]", sig(i.value, 3), sig(i.lo, 3), sig(i.hi, 3));
    for (set_name, inc, az) in [("noisy", 0, 2), ("clean", 1, 3)] {
        md.push_str(&format!("## {set_name} test set\n\n"));
        let mut cols: Vec<String> = axes.labels.clone();
        for c in [
            "method",
            "ok",
            "failed",
            "inc mean",
            "inc median",
            "inc p95",
            "az mean",
            "az median",
            "az p95",
            "inc efficiency",
            "az efficiency",
            "terminations",
        ] {
            cols.push(c.into());
        }
        let mut t = Table::new(&cols);
        let n_m = exp.methods.len();
        for r in summary {
            let b = &bounds[r.cell];
            let mut row = values[r.cell].clone();
            row.push(labels.get(r.method).cloned().unwrap_or_default());
            row.push(format!("{} of {}", r.ok, r.trials));
            row.push(format!("{}", r.failed + r.not_converged));
            for s in [inc, az] {
                match &r.sets[s] {
                    Some(x) => row.extend([iv(&x.mean), iv(&x.median), iv(&x.p95)]),
                    None => row.extend(vec!["-".to_string(); 3]),
                }
            }
            // efficiency: the bound of the method's own data over its mean error
            let data = crlb::DataSet::of(&exp.methods[r.method].spec);
            let sb = b.iter().find(|x| x.data == data);
            for s in [inc, az] {
                let e = match (&r.sets[s], sb.and_then(|x| x.of(SETS[s]))) {
                    (Some(x), Some(bv)) if x.mean.value > 0.0 => sig(bv / x.mean.value, 3),
                    _ => "-".to_string(),
                };
                row.push(e);
            }
            row.push(r.terminations.clone());
            t.push(row);
            if r.method + 1 == n_m {
                for sb in b {
                    let mut row = values[r.cell].clone();
                    row.push(sb.data.label().into());
                    row.extend(["-".to_string(), "-".to_string()]);
                    for s in [inc, az] {
                        row.push(
                            sb.of(SETS[s])
                                .map_or("no finite bound".to_string(), |v| sig(v, 3)),
                        );
                        row.extend(["".to_string(), "".to_string()]);
                    }
                    t.push(row);
                }
            }
        }
        md.push_str(&t.to_markdown());
        md.push('\n');
    }
    md
}

/// One figure per numeric sweep axis (one-at-a-time slices, or the whole grid axis): the
/// RMS lateral position error at the TD of the plan's well against the axis, per method,
/// with the Cramer-Rao bound dashed. Lateral: on a well drilled at an azimuth, the
/// largest axis of every calibration's error.
fn position_figures(
    out: &Path,
    exp: &Plan,
    methods: &[String],
    rows: &[crate::position::PositionRow],
) -> Result<usize> {
    let Some(sweep) = &exp.sweep else {
        return Ok(0);
    };
    let well = exp.well.as_ref().map_or("well".to_string(), |w| {
        w.name.clone().unwrap_or_else(|| {
            w.trajectory
                .file_stem()
                .map_or("well".into(), |s| s.to_string_lossy().into_owned())
        })
    });
    let mut n = 0;
    for (a, axis) in sweep.axes.iter().enumerate() {
        let cells: Vec<&Cell> = exp
            .cells
            .iter()
            .filter(|c| c.values.iter().any(|v| v.axis == a))
            .collect();
        if sweep.mode == SweepMode::Grid && sweep.axes.len() > 1 {
            // a grid's slices would need one figure per combination of the other axes
            continue;
        }
        let x_of = |c: &Cell| c.values.iter().find(|v| v.axis == a).map(|v| v.plot);
        let bound_labels = [
            crlb::DataSet::Both.label(),
            crlb::DataSet::BothToolfaceFree.label(),
        ];
        let mut series = Vec::new();
        for (m, label) in methods
            .iter()
            .chain(
                bound_labels
                    .iter()
                    .map(|s| s.to_string())
                    .collect::<Vec<_>>()
                    .iter(),
            )
            .enumerate()
        {
            let mut points: Vec<BandPoint> = cells
                .iter()
                .filter_map(|c| {
                    let r = rows.iter().find(|r| r.cell == c.index && &r.row == label)?;
                    let y = r.lat_rms_m?;
                    Some(BandPoint {
                        x: x_of(c)?,
                        y,
                        lo: y,
                        hi: y,
                    })
                })
                .collect();
            if points.is_empty() {
                continue;
            }
            points.sort_by(|p, q| p.x.total_cmp(&q.x));
            let bound = m >= methods.len();
            series.push(BandSeries {
                label: label.clone(),
                points,
                dashed: bound,
                style: if bound {
                    [plot::BOUND_STYLE, plot::BOUND2_STYLE][m - methods.len()]
                } else {
                    m
                },
            });
        }
        if series.is_empty() {
            continue;
        }
        let pts = || series.iter().flat_map(|s| s.points.iter());
        let (ylo, yhi) = pts().fold((f64::INFINITY, 0f64), |m, p| (m.0.min(p.y), m.1.max(p.y)));
        let (xlo, xhi) = pts().fold((f64::INFINITY, 0f64), |m, p| (m.0.min(p.x), m.1.max(p.x)));
        let file = out.join(format!("{}_td_lateral.svg", slug(&axis.label())));
        plot::bands(
            &file,
            &BandFigure {
                title: format!("position error at TD of {well}, lateral (RMS over trials)"),
                x_label: axis.label(),
                y_label: "RMS lateral error at TD (m)".into(),
                x_log: axis.log.unwrap_or(xlo > 0.0 && xhi / xlo >= 100.0),
                y_log: ylo > 0.0 && yhi / ylo >= 30.0,
                categories: None,
                series,
            },
        )?;
        n += 1;
    }
    Ok(n)
}

fn slug(s: &str) -> String {
    let s: String = s
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    s.split('_')
        .filter(|p| !p.is_empty())
        .collect::<Vec<_>>()
        .join("_")
}

fn figures(
    out: &Path,
    exp: &Plan,
    cells: &[Cell],
    methods: &[String],
    summary: &[SummaryRow],
    bounds: &[crlb::CellBounds],
) -> Result<usize> {
    let Some(sweep) = &exp.sweep else {
        return Ok(0);
    };
    let mut n = 0;
    for (a, axis) in sweep.axes.iter().enumerate() {
        // numeric: plain numbers, or arrays of keys moved together whose first entry is a
        // number (plotted at that number, e.g. sigma_g of a (sigma_g, sigma_m) pair)
        let is_num = |v: &toml::Value| v.is_integer() || v.is_float();
        let numeric = axis.plot_values.is_some()
            || axis
                .values
                .iter()
                .all(|v| is_num(v) || v.as_array().and_then(|a| a.first()).is_some_and(is_num));
        let categories: Option<Vec<String>> =
            (!numeric).then(|| axis.values.iter().map(crate::plan::short).collect());
        // Slices: the cells that move this axis, grouped by the values of the others.
        let mut groups: Vec<(String, Vec<&Cell>)> = Vec::new();
        for c in cells {
            let Some(_) = c.values.iter().find(|v| v.axis == a) else {
                continue;
            };
            let key: Vec<String> = match sweep.mode {
                SweepMode::OneAtATime => Vec::new(),
                SweepMode::Grid => c
                    .values
                    .iter()
                    .filter(|v| v.axis != a)
                    .map(|v| format!("{} = {}", v.label, v.shown))
                    .collect(),
            };
            let key = key.join(", ");
            match groups.iter_mut().find(|g| g.0 == key) {
                Some(g) => g.1.push(c),
                None => groups.push((key, vec![c])),
            }
        }
        let xs: Vec<f64> = groups
            .first()
            .map(|g| {
                g.1.iter()
                    .filter_map(|c| c.values.iter().find(|v| v.axis == a))
                    .map(|v| v.plot)
                    .collect()
            })
            .unwrap_or_default();
        let (lo, hi) = xs
            .iter()
            .fold((f64::INFINITY, 0f64), |m, x| (m.0.min(*x), m.1.max(*x)));
        let x_log = numeric && axis.log.unwrap_or(lo > 0.0 && hi / lo >= 100.0);
        for (gi, (key, gcells)) in groups.iter().enumerate() {
            for (s, set) in SETS.iter().map(|x| x.name()).enumerate() {
                let mut series = Vec::new();
                for (m, label) in methods.iter().enumerate() {
                    let mut points = Vec::new();
                    for c in gcells {
                        let Some(av) = c.values.iter().find(|v| v.axis == a) else {
                            continue;
                        };
                        let Some(r) = summary.iter().find(|r| r.cell == c.index && r.method == m)
                        else {
                            continue;
                        };
                        let Some(x) = r.sets[s] else { continue };
                        let xv = if numeric {
                            av.plot
                        } else {
                            axis.values
                                .iter()
                                .position(|v| v.to_string() == av.value)
                                .unwrap_or(0) as f64
                        };
                        points.push(BandPoint {
                            x: xv,
                            y: x.median.value,
                            lo: x.q025,
                            hi: x.q975,
                        });
                    }
                    if !points.is_empty() {
                        points.sort_by(|p, q| p.x.total_cmp(&q.x));
                        series.push(BandSeries {
                            label: label.clone(),
                            points,
                            dashed: false,
                            style: m,
                        });
                    }
                }
                // the bound of both training sets, dashed (black); with the toolface free
                // too (grey) when a method is judged against it
                let free = exp
                    .methods
                    .iter()
                    .any(|m| crlb::DataSet::of(&m.spec) == crlb::DataSet::BothToolfaceFree);
                let mut shown = vec![(crlb::DataSet::Both, 2usize, plot::BOUND_STYLE)];
                if free {
                    shown.push((crlb::DataSet::BothToolfaceFree, 3, plot::BOUND2_STYLE));
                }
                for (data, k, style) in shown {
                    let mut bpts: Vec<BandPoint> = gcells
                        .iter()
                        .filter_map(|c| {
                            let av = c.values.iter().find(|v| v.axis == a)?;
                            let y = bounds[c.index][k].of(SETS[s])?;
                            let x = if numeric {
                                av.plot
                            } else {
                                axis.values.iter().position(|v| v.to_string() == av.value)? as f64
                            };
                            Some(BandPoint { x, y, lo: y, hi: y })
                        })
                        .collect();
                    if !series.is_empty() && !bpts.is_empty() {
                        bpts.sort_by(|p, q| p.x.total_cmp(&q.x));
                        series.push(BandSeries {
                            // the legend is narrower than a table row
                            label: match data {
                                crlb::DataSet::BothToolfaceFree => "CRLB (toolface free)".into(),
                                _ => data.label().into(),
                            },
                            points: bpts,
                            dashed: true,
                            style,
                        });
                    }
                }
                if series.is_empty() {
                    continue;
                }
                let (ylo, yhi) = series
                    .iter()
                    .flat_map(|s| s.points.iter())
                    .fold((f64::INFINITY, 0f64), |m, p| (m.0.min(p.lo), m.1.max(p.hi)));
                let y_log = ylo > 0.0 && yhi / ylo >= 30.0;
                let angle = if set.contains("inc") {
                    "inclination"
                } else {
                    "azimuth"
                };
                let test = if set.ends_with("noisy") {
                    "noisy"
                } else {
                    "clean"
                };
                let suffix = if groups.len() > 1 {
                    format!("_g{gi}")
                } else {
                    String::new()
                };
                let file = out.join(format!("{}_{}{suffix}.svg", slug(&axis.label()), set));
                let title = if key.is_empty() {
                    format!("{angle}, {test} test")
                } else {
                    format!("{angle}, {test} test ({key})")
                };
                plot::bands(
                    &file,
                    &BandFigure {
                        title,
                        x_label: axis.label(),
                        y_label: format!("mean |{angle} error| (deg)"),
                        x_log,
                        y_log,
                        categories: categories.clone(),
                        series,
                    },
                )?;
                n += 1;
            }
        }
    }
    Ok(n)
}

/// A cell's axis values as the Markdown tables show them (`AxisValue::shown`; `base` for
/// an axis a one-at-a-time cell does not move); the CSV files keep the values as written.
fn table_values(exp: &Plan, cell: usize, written: &[String]) -> Vec<String> {
    (0..written.len())
        .map(|a| {
            exp.cells[cell]
                .values
                .iter()
                .find(|v| v.axis == a)
                .map_or_else(|| written[a].clone(), |v| v.shown.clone())
        })
        .collect()
}

//! The figures of `incal survey`: one function per figure, `fn(path, &data) -> Result<()>`
//! over plotters' SVG backend, errors returned.
//!
//! - [`semi_axes`]: the semi-axes (high side, lateral, along hole) against MD, one panel
//!   each, one line per set of sources (the tool model's total, its sensor terms only, a
//!   calibration's own terms, the total with them);
//! - [`plan_view`]: east against north, the well path and the horizontal ellipses at a few
//!   MDs;
//! - [`section_view`]: the vertical section along the azimuth of TD against TVD (down),
//!   with the ellipses in that vertical plane.
//!
//! [`SurveyFigures::new`] builds the data of all three from the `survey` crate's
//! covariances. Positions and MD are in the trajectory's depth unit; the semi-axes are in
//! metres whatever that unit (as the covariances are m^2), and the ellipses drawn on the
//! path are converted to its unit. The plan and section views have equal scales on both
//! axes, so an ellipse's shape is its true shape.

use crate::error::Error;
use nalgebra::{Matrix2, Matrix3, RowVector3};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use survey::PositionCovariances;
use survey::covariance::{ellipse_scale, ellipse2};

type Result<T> = std::result::Result<T, Error>;
type Drawn = std::result::Result<(), Box<dyn std::error::Error>>;

fn drawn(path: &Path, r: Drawn) -> Result<()> {
    r.map_err(|e| Error::Plot {
        path: path.into(),
        message: e.to_string(),
    })
}

// The house style of `plot.rs`: sans-serif, plotters' SVG backend writes `font-size = size /
// 1.24`, so these give 17, 15.3 and 14.5 px in the file.
const FONT: &str = "sans-serif";
const CAPTION: u32 = 21;
const DESC: u32 = 19;
const TICKS: u32 = 18;

/// Size of the semi-axes figure (three panels and the legend below), pixels.
pub const SEMI_AXES_SIZE: (u32, u32) = (1200, 470);
/// Width of the plan and section views, pixels; the height follows the data's
/// aspect (equal scales) within limits.
pub const VIEW_WIDTH: u32 = 760;

/// The figures' file names, in the order [`write_all`] writes them.
pub const FILES: [&str; 3] = ["semi_axes.svg", "plan_view.svg", "section_view.svg"];

/// One line of the semi-axes figure: a set of sources.
#[derive(Debug, Clone, PartialEq)]
pub struct AxisSeries {
    /// Legend label.
    pub label: String,
    /// Palette index ([`crate::plot::colour`]).
    pub colour: usize,
    /// Drawn dashed.
    pub dashed: bool,
    /// MD of every station, in the depth unit.
    pub md: Vec<f64>,
    /// Semi-axes high side, lateral, along hole at every station, m.
    pub hla: Vec<[f64; 3]>,
}

/// The semi-axes against MD.
#[derive(Debug, Clone, PartialEq)]
pub struct SemiAxesFigure {
    /// Caption.
    pub title: String,
    /// The depth unit of MD (`m` or `ft`).
    pub depth_unit: String,
    /// How many standard deviations the semi-axes are (1 for 1-sigma).
    pub sigma: f64,
    /// The lines.
    pub series: Vec<AxisSeries>,
}

/// One ellipse: its centre and its two semi-axis vectors, in the view's coordinates and
/// the depth unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EllipseAt {
    /// MD of the station, in the depth unit.
    pub md: f64,
    /// Centre (x, y).
    pub centre: (f64, f64),
    /// Semi-major axis vector (x, y).
    pub major: (f64, f64),
    /// Semi-minor axis vector (x, y).
    pub minor: (f64, f64),
}

impl EllipseAt {
    /// Points on the ellipse (closed).
    pub fn outline(&self, n: usize) -> Vec<(f64, f64)> {
        (0..=n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let (s, c) = t.sin_cos();
                (
                    self.centre.0 + c * self.major.0 + s * self.minor.0,
                    self.centre.1 + c * self.major.1 + s * self.minor.1,
                )
            })
            .collect()
    }
}

/// The ellipses of one set of sources.
#[derive(Debug, Clone, PartialEq)]
pub struct EllipseSet {
    /// Legend label.
    pub label: String,
    /// Palette index.
    pub colour: usize,
    /// Drawn dashed.
    pub dashed: bool,
    /// The ellipses.
    pub ellipses: Vec<EllipseAt>,
}

/// A view of the well path with ellipses (plan or section).
#[derive(Debug, Clone, PartialEq)]
pub struct ViewFigure {
    /// Caption.
    pub title: String,
    /// X axis description, with unit.
    pub x_label: String,
    /// Y axis description, with unit.
    pub y_label: String,
    /// The y axis points down (TVD): larger y drawn lower.
    pub y_down: bool,
    /// The well path (x, y) at every station.
    pub path: Vec<(f64, f64)>,
    /// The ellipse sets (their axes already magnified).
    pub sets: Vec<EllipseSet>,
    /// How many times the ellipses' axes are magnified (1: true scale).
    pub magnified: f64,
}

/// The data of the three figures.
#[derive(Debug, Clone, PartialEq)]
pub struct SurveyFigures {
    /// Semi-axes against MD.
    pub semi_axes: SemiAxesFigure,
    /// Plan view.
    pub plan: ViewFigure,
    /// Section view.
    pub section: ViewFigure,
}

/// The HLA semi-axes (`sigma` standard deviations) at every station of the sum of the
/// sources `keep` selects, m.
fn hla_of(
    cov: &PositionCovariances,
    keep: &dyn Fn(&str) -> bool,
    sigma: f64,
) -> (Vec<[f64; 3]>, Vec<Matrix3<f64>>) {
    let mut hla = Vec::with_capacity(cov.len());
    let mut nev = Vec::with_capacity(cov.len());
    for k in 0..cov.len() {
        let c: Matrix3<f64> = cov
            .sources
            .iter()
            .filter(|s| keep(&s.code))
            .map(|s| s.nev[k])
            .sum();
        let r = &cov.hla_rotation[k];
        let h = r * c * r.transpose();
        hla.push([0, 1, 2].map(|i| sigma * h[(i, i)].max(0.0).sqrt()));
        nev.push(c);
    }
    (hla, nev)
}

/// The stations at which ellipses are drawn: the one nearest to each of `n` equally spaced
/// MDs after the tie-on, TD included, without repeats.
pub fn ellipse_stations(md: &[f64], n: usize) -> Vec<usize> {
    let (Some(&first), Some(&last)) = (md.first(), md.last()) else {
        return Vec::new();
    };
    let mut v: Vec<usize> = (1..=n)
        .map(|i| {
            let target = first + (last - first) * i as f64 / n as f64;
            let mut best = 0;
            for (k, m) in md.iter().enumerate() {
                if (m - target).abs() < (md[best] - target).abs() {
                    best = k;
                }
            }
            best
        })
        .filter(|&k| k > 0)
        .collect();
    v.dedup();
    v
}

/// An ellipse from a 2x2 covariance (m^2) in the view's axes, at `scale` times the 1-sigma
/// axes, converted to the depth unit (`per_m` units per metre).
fn ellipse_at(md: f64, centre: (f64, f64), c: &Matrix2<f64>, scale: f64, per_m: f64) -> EllipseAt {
    let e = ellipse2(c, scale);
    // orientation: from the first axis toward the second
    let (s, co) = e.orientation.sin_cos();
    let (a, b) = (e.major * per_m, e.minor * per_m);
    EllipseAt {
        md,
        centre,
        major: (a * co, a * s),
        minor: (-b * s, b * co),
    }
}

/// One set of sources for the figures.
pub struct SourceSet<'a> {
    /// Legend label.
    pub label: String,
    /// Palette index.
    pub colour: usize,
    /// Drawn dashed.
    pub dashed: bool,
    /// The covariances whose sources are summed.
    pub cov: &'a PositionCovariances,
    /// Which of its sources (by code) are summed.
    pub keep: Box<dyn Fn(&str) -> bool + 'a>,
    /// Also drawn as ellipses on the plan and section views.
    pub ellipses: bool,
}

impl SurveyFigures {
    /// The figures' data. `sets` are the lines of the semi-axes figure (at `sigma` standard
    /// deviations) and, where `ellipses` is set, the ellipse sets of the views (at
    /// `confidence`, e.g. 0.95, at `n_ellipses` stations); `per_m` converts metres to the
    /// depth unit (1 for m, 1 / 0.3048 for ft). The path is the first set's points. Fails
    /// only for a confidence outside (0, 1) or no set.
    pub fn new(
        tool_name: &str,
        depth_unit: &str,
        per_m: f64,
        sets: &[SourceSet<'_>],
        sigma: f64,
        confidence: f64,
        n_ellipses: usize,
    ) -> Result<Self> {
        let bad = |m: String| Error::Invalid {
            file: "survey figures".into(),
            message: m,
        };
        let Some(first) = sets.first() else {
            return Err(bad("no source set to draw".into()));
        };
        let scale = ellipse_scale(confidence).map_err(|e| bad(e.to_string()))?;
        let pts = &first.cov.points;
        let md: Vec<f64> = pts.iter().map(|p| p.md).collect();
        let td = pts.len() - 1;
        let (n_td, e_td) = (pts[td].pos.x, pts[td].pos.y);
        let phi = if n_td.hypot(e_td) > 0.0 {
            e_td.atan2(n_td)
        } else {
            0.0
        };
        let (sp, cp) = phi.sin_cos();
        let vs = |k: usize| pts[k].pos.x * cp + pts[k].pos.y * sp;
        let at = ellipse_stations(&md, n_ellipses);
        let pct = 100.0 * confidence;
        let mut series = Vec::new();
        let mut plan_sets = Vec::new();
        let mut section_sets = Vec::new();
        // (east, north) from NEV: rows east, north
        let en = nalgebra::Matrix2x3::from_rows(&[
            RowVector3::new(0.0, 1.0, 0.0),
            RowVector3::new(1.0, 0.0, 0.0),
        ]);
        // (vertical section, TVD)
        let st = nalgebra::Matrix2x3::from_rows(&[
            RowVector3::new(cp, sp, 0.0),
            RowVector3::new(0.0, 0.0, 1.0),
        ]);
        for s in sets {
            let (hla, nev) = hla_of(s.cov, &*s.keep, sigma);
            series.push(AxisSeries {
                label: s.label.clone(),
                colour: s.colour,
                dashed: s.dashed,
                md: md.clone(),
                hla,
            });
            if s.ellipses {
                let mut plan = Vec::new();
                let mut sec = Vec::new();
                for &k in &at {
                    let p = &pts[k];
                    let c = en * nev[k] * en.transpose();
                    plan.push(ellipse_at(p.md, (p.pos.y, p.pos.x), &c, scale, per_m));
                    let c = st * nev[k] * st.transpose();
                    sec.push(ellipse_at(p.md, (vs(k), p.pos.z), &c, scale, per_m));
                }
                let label = format!("{}, {pct:.0}%", s.label);
                plan_sets.push(EllipseSet {
                    label: label.clone(),
                    colour: s.colour,
                    dashed: s.dashed,
                    ellipses: plan,
                });
                section_sets.push(EllipseSet {
                    label,
                    colour: s.colour,
                    dashed: s.dashed,
                    ellipses: sec,
                });
            }
        }
        // at true scale the ellipses of a long well are specks: magnify them (1, 2 or 5
        // times a power of ten) so the largest is about 10% of the path's extent, and say so
        let magnify = |view: &mut Vec<EllipseSet>, path: &[(f64, f64)]| -> f64 {
            let ext = |f: fn(&(f64, f64)) -> f64| {
                let (lo, hi) = path
                    .iter()
                    .map(f)
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                        (a.min(v), b.max(v))
                    });
                hi - lo
            };
            let span = ext(|p| p.0).max(ext(|p| p.1));
            let biggest = view
                .iter()
                .flat_map(|s| &s.ellipses)
                .map(|e| e.major.0.hypot(e.major.1))
                .fold(0.0f64, f64::max);
            let f = nice_floor(0.1 * span / biggest);
            for e in view.iter_mut().flat_map(|s| s.ellipses.iter_mut()) {
                e.major = (e.major.0 * f, e.major.1 * f);
                e.minor = (e.minor.0 * f, e.minor.1 * f);
            }
            f
        };
        let plan_path: Vec<(f64, f64)> = pts.iter().map(|p| (p.pos.y, p.pos.x)).collect();
        let section_path: Vec<(f64, f64)> = (0..pts.len()).map(|k| (vs(k), pts[k].pos.z)).collect();
        let f_plan = magnify(&mut plan_sets, &plan_path);
        let f_section = magnify(&mut section_sets, &section_path);
        let drawn_at = |f: f64| {
            if f > 1.0 {
                format!(", axes drawn x{f}")
            } else {
                String::new()
            }
        };
        let s_name = if (sigma - 1.0).abs() < 1e-12 {
            "1-sigma".to_string()
        } else {
            format!("{sigma}-sigma")
        };
        Ok(Self {
            semi_axes: SemiAxesFigure {
                title: format!("{s_name} position uncertainty along the well ({tool_name})"),
                depth_unit: depth_unit.into(),
                sigma,
                series,
            },
            plan: ViewFigure {
                title: format!(
                    "Plan view, {pct:.0}% horizontal ellipses{}",
                    drawn_at(f_plan)
                ),
                x_label: format!("east ({depth_unit})"),
                y_label: format!("north ({depth_unit})"),
                y_down: false,
                path: plan_path,
                sets: plan_sets,
                magnified: f_plan,
            },
            section: ViewFigure {
                title: format!(
                    "Section at azimuth {:.1} deg, {pct:.0}% ellipses{}",
                    phi.to_degrees().rem_euclid(360.0),
                    drawn_at(f_section)
                ),
                x_label: format!("vertical section ({depth_unit})"),
                y_label: format!("TVD ({depth_unit})"),
                y_down: true,
                path: section_path,
                sets: section_sets,
                magnified: f_section,
            },
        })
    }
}

/// The largest of 1, 2, 5 times a power of ten not above `v`, at least 1 (1 for a `v`
/// that is not a positive finite number).
pub fn nice_floor(v: f64) -> f64 {
    if !(v.is_finite() && v > 1.0) {
        return 1.0;
    }
    let p = 10f64.powi(v.log10().floor() as i32);
    let m = v / p;
    let d = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    d * p
}

/// Write the three figures into `dir` ([`FILES`]).
pub fn write_all(dir: &Path, figs: &SurveyFigures) -> Result<()> {
    semi_axes(&dir.join(FILES[0]), &figs.semi_axes)?;
    plan_view(&dir.join(FILES[1]), &figs.plan)?;
    section_view(&dir.join(FILES[2]), &figs.section)
}

/// A tick label: at most 4 significant digits, no trailing zeros.
fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = (3 - mag).clamp(0, 6) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The legend: one row per entry (label, colour, dashed) from (x, y) down, in pixels.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    entries: &[(String, usize, bool)],
    x: i32,
    y: i32,
    row: i32,
    columns: usize,
    col_w: i32,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    for (i, (label, ci, dashed)) in entries.iter().enumerate() {
        let c = crate::plot::colour(*ci);
        let (cx, cy) = (
            x + col_w * (i % columns) as i32,
            y + row * (i / columns) as i32,
        );
        if *dashed {
            area.draw(&PathElement::new(
                vec![(cx, cy), (cx + 12, cy)],
                c.stroke_width(3),
            ))?;
            area.draw(&PathElement::new(
                vec![(cx + 18, cy), (cx + 30, cy)],
                c.stroke_width(3),
            ))?;
        } else {
            area.draw(&PathElement::new(
                vec![(cx, cy), (cx + 30, cy)],
                c.stroke_width(3),
            ))?;
        }
        area.draw(&Text::new(
            label.clone(),
            (cx + 38, cy - 8),
            (FONT, TICKS).into_font().color(&BLACK),
        ))?;
    }
    Ok(())
}

/// The semi-axes (high side, lateral, along hole) against MD, one panel each, the legend
/// below.
pub fn semi_axes(path: &Path, fig: &SemiAxesFigure) -> Result<()> {
    drawn(path, draw_semi_axes(path, fig))
}

fn draw_semi_axes(path: &Path, fig: &SemiAxesFigure) -> Drawn {
    let full = SVGBackend::new(path, SEMI_AXES_SIZE).into_drawing_area();
    full.fill(&WHITE)?;
    let rows = fig.series.len().div_ceil(2) as u32;
    let legend_h = 20 + 28 * rows;
    let (top, bottom) = full.split_vertically(SEMI_AXES_SIZE.1 - legend_h);
    let top = top.titled(&fig.title, (FONT, CAPTION))?;
    let panels = top.split_evenly((1, 3));
    let names = ["high side", "lateral", "along hole"];
    let s = if (fig.sigma - 1.0).abs() < 1e-12 {
        "1-sigma".to_string()
    } else {
        format!("{}-sigma", fig.sigma)
    };
    let x1 = fig
        .series
        .iter()
        .flat_map(|s| s.md.iter().copied())
        .fold(0.0f64, f64::max);
    let x0 = fig
        .series
        .iter()
        .flat_map(|s| s.md.iter().copied())
        .fold(x1, f64::min);
    for (i, panel) in panels.iter().enumerate() {
        let y1 = fig
            .series
            .iter()
            .flat_map(|s| s.hla.iter().map(|v| v[i]))
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let y1 = if y1 > 0.0 { y1 * 1.06 } else { 1.0 };
        let mut chart = ChartBuilder::on(panel)
            .caption(names[i], (FONT, DESC))
            .margin(10)
            .margin_right(28)
            .x_label_area_size(48)
            .y_label_area_size(64)
            .build_cartesian_2d(x0..x1.max(x0 + 1.0), 0.0..y1)?;
        let y_desc = if i == 0 {
            format!("{s} semi-axis (m)")
        } else {
            String::new()
        };
        chart
            .configure_mesh()
            .x_desc(format!("MD ({})", fig.depth_unit))
            .y_desc(y_desc)
            .label_style((FONT, TICKS))
            .axis_desc_style((FONT, DESC))
            .x_labels(5)
            .y_labels(6)
            .x_label_formatter(&|x| tick(*x))
            .y_label_formatter(&|y| tick(*y))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        for s in &fig.series {
            let c = crate::plot::colour(s.colour);
            let pts: Vec<(f64, f64)> = s.md.iter().zip(&s.hla).map(|(m, v)| (*m, v[i])).collect();
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 9, 6, c.stroke_width(3)))?;
            } else {
                chart.draw_series(LineSeries::new(pts, c.stroke_width(3)))?;
            }
        }
    }
    let entries: Vec<(String, usize, bool)> = fig
        .series
        .iter()
        .map(|s| (s.label.clone(), s.colour, s.dashed))
        .collect();
    legend(&bottom, &entries, 80, 16, 28, 2, 560)?;
    full.present()?;
    Ok(())
}

/// Plan view: east against north, the path and the horizontal ellipses.
pub fn plan_view(path: &Path, fig: &ViewFigure) -> Result<()> {
    drawn(path, draw_view(path, fig))
}

/// Section view: the vertical section along the azimuth of TD against TVD (down), with the
/// ellipses in that plane.
pub fn section_view(path: &Path, fig: &ViewFigure) -> Result<()> {
    drawn(path, draw_view(path, fig))
}

fn draw_view(path: &Path, fig: &ViewFigure) -> Drawn {
    let n_entries = 1 + fig.sets.len();
    let legend_h = 16 + 26 * n_entries as u32;
    // y is drawn negated when it points down; tick labels show it positive
    let sy = if fig.y_down { -1.0 } else { 1.0 };
    let mut xs = Vec::new();
    let mut ys = Vec::new();
    for &(x, y) in &fig.path {
        xs.push(x);
        ys.push(sy * y);
    }
    for s in &fig.sets {
        for e in &s.ellipses {
            for (x, y) in e.outline(48) {
                xs.push(x);
                ys.push(sy * y);
            }
        }
    }
    let lim = |v: &[f64]| {
        let lo = v
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::INFINITY, f64::min);
        let hi = v
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) }
    };
    let (mut x0, mut x1) = lim(&xs);
    let (mut y0, mut y1) = lim(&ys);
    // equal scales: the plotting area is w pixels wide (the figure's width less the label
    // area and margins) and as high as the data's aspect asks, within limits
    let (mx, my) = (75.0 + 30.0 + 20.0, 50.0 + 45.0 + 30.0);
    let w = f64::from(VIEW_WIDTH) - mx;
    let (xr, yr) = ((x1 - x0).max(1e-9), (y1 - y0).max(1e-9));
    let h = (w * yr / xr).clamp(0.45 * w, 1.1 * w);
    let height = (h + my) as u32 + legend_h;
    let span = (xr / w).max(yr / h) * 1.1;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    (x0, x1) = (cx - 0.5 * span * w, cx + 0.5 * span * w);
    (y0, y1) = (cy - 0.5 * span * h, cy + 0.5 * span * h);
    let full = SVGBackend::new(path, (VIEW_WIDTH, height)).into_drawing_area();
    full.fill(&WHITE)?;
    let (area, bottom) = full.split_vertically(height - legend_h);
    let mut chart = ChartBuilder::on(&area)
        .caption(&fig.title, (FONT, CAPTION))
        .margin(15)
        .margin_right(30)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style((FONT, TICKS))
        .axis_desc_style((FONT, DESC))
        .x_labels(6)
        .y_labels(8)
        .x_label_formatter(&|x| tick(*x))
        .y_label_formatter(&|y| tick(sy * *y))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()?;
    let path_colour = RGBColor(60, 60, 60);
    chart.draw_series(LineSeries::new(
        fig.path.iter().map(|&(x, y)| (x, sy * y)),
        path_colour.stroke_width(2),
    ))?;
    for s in &fig.sets {
        let c = crate::plot::colour(s.colour);
        for e in &s.ellipses {
            let pts: Vec<(f64, f64)> = e
                .outline(96)
                .into_iter()
                .map(|(x, y)| (x, sy * y))
                .collect();
            if s.dashed {
                chart.draw_series(DashedLineSeries::new(pts, 7, 5, c.stroke_width(2)))?;
            } else {
                chart.draw_series(LineSeries::new(pts, c.stroke_width(2)))?;
            }
        }
    }
    // the stations of the ellipses, labelled by MD once (from the first set): beside the
    // ellipse (right, then left; level with it, above or below), else above or below it,
    // where the label crosses neither the path nor another label and stays inside
    if let Some(s) = fig.sets.first() {
        let path_px: Vec<(i32, i32)> = fig
            .path
            .iter()
            .map(|&(x, y)| chart.backend_coord(&(x, sy * y)))
            .collect();
        // inside the plotting area (right of the y labels), or into the right margin
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
        for e in &s.ellipses {
            let p = (e.centre.0, sy * e.centre.1);
            chart.draw_series(std::iter::once(Circle::new(p, 3, path_colour.filled())))?;
            let px: Vec<(i32, i32)> = e
                .outline(48)
                .into_iter()
                .map(|(x, y)| chart.backend_coord(&(x, sy * y)))
                .collect();
            let (l, r) = (
                px.iter().map(|q| q.0).min().unwrap_or(0),
                px.iter().map(|q| q.0).max().unwrap_or(0),
            );
            let (t, b) = (
                px.iter().map(|q| q.1).min().unwrap_or(0),
                px.iter().map(|q| q.1).max().unwrap_or(0),
            );
            let (cx, cy) = chart.backend_coord(&p);
            let label = format!("MD {}", tick(e.md));
            let (w, h) = (9 * label.chars().count() as i32, 16);
            let (right, left) = (r.max(cx + 4) + 6, l.min(cx - 4) - 6 - w);
            let candidates = [
                (right, cy - h / 2),
                (right, cy - h - 4),
                (right, cy + 4),
                (left, cy - h / 2),
                (left, cy - h - 4),
                (left, cy + 4),
                (cx - w / 2, t - 4 - h),
                (cx - w / 2, b + 4),
            ];
            let fits = |&(x, y): &(i32, i32)| {
                let clear = |&(a, b2, c, d): &(i32, i32, i32, i32)| {
                    x >= c || a >= x + w || y >= d || b2 >= y + h
                };
                x >= xr.start
                    && x + w <= VIEW_WIDTH as i32
                    && y >= yr.start
                    && y + h <= yr.end
                    && placed.iter().all(clear)
                    && path_px.iter().all(|&(px, py)| {
                        px < x - 2 || px > x + w + 2 || py < y - 2 || py > y + h + 2
                    })
            };
            let (x, y) = candidates
                .iter()
                .copied()
                .find(fits)
                .unwrap_or(candidates[0]);
            placed.push((x, y, x + w, y + h));
            full.draw(&Text::new(
                label,
                (x, y),
                (FONT, TICKS).into_font().color(&path_colour),
            ))?;
        }
    }
    let mut entries = vec![("well path".to_string(), usize::MAX, false)];
    entries.extend(
        fig.sets
            .iter()
            .map(|s| (s.label.clone(), s.colour, s.dashed)),
    );
    // the path's grey is not a palette colour: draw its legend line separately
    let (first, rest) = entries.split_at(1);
    bottom.draw(&PathElement::new(
        vec![(80, 16), (110, 16)],
        path_colour.stroke_width(2),
    ))?;
    bottom.draw(&Text::new(
        first[0].0.clone(),
        (118, 8),
        (FONT, TICKS).into_font().color(&BLACK),
    ))?;
    legend(&bottom, rest, 80, 42, 26, 1, 0)?;
    full.present()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(0.0), "0");
        assert_eq!(tick(2000.0), "2000");
        assert_eq!(tick(12.5), "12.5");
        assert_eq!(tick(-1500.0), "-1500");
        assert_eq!(tick(0.25), "0.25");
    }

    #[test]
    fn ellipse_axes_follow_the_covariance() {
        // 3 m along the first axis, 1 m along the second
        let e = ellipse_at(1.0, (0.0, 0.0), &Matrix2::new(9.0, 0.0, 0.0, 1.0), 1.0, 1.0);
        assert!((e.major.0 - 3.0).abs() < 1e-12 && e.major.1.abs() < 1e-12);
        assert!((e.minor.1 - 1.0).abs() < 1e-12 && e.minor.0.abs() < 1e-12);
        assert_eq!(
            ellipse_stations(&[0.0, 10.0, 20.0, 30.0, 40.0], 2),
            vec![2, 4]
        );
    }
}

//! SVG figures with plotters: one function per kind of figure, `fn(path, &data) ->
//! Result<()>`, errors returned (never unwrapped). Per-sample and box figures are sized for
//! a paper's column (500 x 350 px); sweep figures are 900 x 560 px with the legend outside
//! the data, a distinct colour and marker per method; fonts of at least 14 px.
//!
//! Log axes are drawn by plotting `log10` of the data on a linear axis whose tick labels
//! show `10^tick`, so one chart type serves linear and log axes alike.

use crate::error::Error;
use crate::stats::sig;
use plotters::prelude::*;
use std::path::Path;

type Result<T> = std::result::Result<T, Error>;
type Drawn = std::result::Result<(), Box<dyn std::error::Error>>;

fn drawn(path: &Path, r: Drawn) -> Result<()> {
    r.map_err(|e| Error::Plot {
        path: path.into(),
        message: e.to_string(),
    })
}

/// Sweep figure size, pixels: room for the data and a legend beside it.
pub const BAND_SIZE: (u32, u32) = (900, 560);
/// Least width of the legend column of a sweep figure, pixels.
const LEGEND_W: u32 = 250;

/// Figure size, pixels.
pub const SIZE: (u32, u32) = (500, 350);
const FONT: &str = "sans-serif";
// plotters' SVG backend writes `font-size = size / 1.24` (points to pixels), so these
// give 17, 15.3 and 14.5 px in the file.
const CAPTION: u32 = 21;
const DESC: u32 = 19;
const TICKS: u32 = 18;

/// Okabe-Ito colours (distinguishable with the common colour-vision deficiencies).
const PALETTE: [RGBColor; 10] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(136, 34, 85),
    RGBColor(153, 153, 51),
    RGBColor(117, 112, 179),
    RGBColor(140, 81, 10),
];

/// The style of a bound line (black), never a method's.
pub const BOUND_STYLE: usize = 1000;
/// The style of a second bound line (grey), never a method's.
pub const BOUND2_STYLE: usize = 1001;

/// Colour `i` of the palette (cycled over ten colours for methods; black and grey are kept
/// for the bound lines, [`BOUND_STYLE`] and [`BOUND2_STYLE`]).
pub fn colour(i: usize) -> RGBColor {
    match i {
        BOUND_STYLE => RGBColor(0, 0, 0),
        BOUND2_STYLE => RGBColor(128, 128, 128),
        _ => PALETTE[i % PALETTE.len()],
    }
}

/// One series of per-sample errors.
#[derive(Debug, Clone)]
pub struct SampleSeries {
    /// Legend label.
    pub label: String,
    /// Signed error per test sample, degrees.
    pub values: Vec<f64>,
    /// Drawn as markers only (e.g. the clean twin), not as a line with markers.
    pub markers_only: bool,
    /// Palette index.
    pub colour: usize,
}

/// Errors per test sample (the paper's Figs 5 and 8-11).
#[derive(Debug, Clone)]
pub struct SampleFigure {
    /// Caption.
    pub title: String,
    /// Y axis description (with unit).
    pub y_label: String,
    /// The series.
    pub series: Vec<SampleSeries>,
}

/// A box per group: the distribution of one quantity over the trials.
#[derive(Debug, Clone)]
pub struct BoxFigure {
    /// Caption.
    pub title: String,
    /// Value axis description (with unit).
    pub x_label: String,
    /// (group label, values).
    pub groups: Vec<(String, Vec<f64>)>,
    /// Log value axis.
    pub log: bool,
}

/// One point of a band series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// Axis value.
    pub x: f64,
    /// Line value.
    pub y: f64,
    /// Band lower end.
    pub lo: f64,
    /// Band upper end.
    pub hi: f64,
}

/// A line with its band.
#[derive(Debug, Clone)]
pub struct BandSeries {
    /// Legend label.
    pub label: String,
    /// Points in axis order.
    pub points: Vec<BandPoint>,
    /// Drawn dashed without band or markers (a bound, not a measurement).
    pub dashed: bool,
    /// Colour and marker index: the method's index in the plan, so a method looks the same
    /// in every figure.
    pub style: usize,
}

/// Error against a sweep axis: one line per method with its band.
#[derive(Debug, Clone)]
pub struct BandFigure {
    /// Caption.
    pub title: String,
    /// X axis description.
    pub x_label: String,
    /// Y axis description (with unit).
    pub y_label: String,
    /// Log x axis.
    pub x_log: bool,
    /// Log y axis.
    pub y_log: bool,
    /// Tick labels of a categorical x axis (x = 0, 1, ...); `None` for a numeric axis.
    pub categories: Option<Vec<String>>,
    /// The series.
    pub series: Vec<BandSeries>,
}

fn tr(log: bool, v: f64) -> f64 {
    if log { v.max(1e-300).log10() } else { v }
}

fn tick(log: bool, v: f64) -> String {
    if log {
        sig(10f64.powf(v), 2)
    } else {
        let s = sig(v, 3);
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    }
}

/// A padded range around finite values.
fn range(vals: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        let d = if lo.abs() > 0.0 { lo.abs() * 0.1 } else { 1.0 };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * pad;
    (lo - d, hi + d)
}

/// Errors per test sample (x: sample number).
pub fn per_sample(path: &Path, fig: &SampleFigure) -> Result<()> {
    drawn(path, draw_per_sample(path, fig))
}

fn draw_per_sample(path: &Path, fig: &SampleFigure) -> Drawn {
    let root = SVGBackend::new(path, SIZE).into_drawing_area();
    root.fill(&WHITE)?;
    let n = fig.series.iter().map(|s| s.values.len()).max().unwrap_or(1);
    let (y0, y1) = range(
        fig.series.iter().flat_map(|s| s.values.iter().copied()),
        0.08,
    );
    // Leave room at the top for the legend.
    let y1 = y1 + (y1 - y0) * 0.25 * fig.series.len() as f64 / 2.0;
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, (FONT, CAPTION))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(74)
        .build_cartesian_2d(0.5..n as f64 + 0.5, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc("test sample")
        .y_desc(&fig.y_label)
        .label_style((FONT, TICKS))
        .axis_desc_style((FONT, DESC))
        .x_label_formatter(&|x| tick(false, *x))
        .y_label_formatter(&|y| tick(false, *y))
        .light_line_style(WHITE)
        .draw()?;
    chart.draw_series(LineSeries::new(
        [(0.5, 0.0), (n as f64 + 0.5, 0.0)],
        BLACK.mix(0.4),
    ))?;
    for s in &fig.series {
        let c = colour(s.colour);
        let pts: Vec<(f64, f64)> = s
            .values
            .iter()
            .enumerate()
            .map(|(i, v)| ((i + 1) as f64, *v))
            .collect();
        if s.markers_only {
            chart
                .draw_series(
                    pts.iter()
                        .map(|p| Cross::new(*p, 4, c.stroke_width(2)).into_dyn()),
                )?
                .label(&s.label)
                .legend(move |(x, y)| Cross::new((x + 10, y), 4, c.stroke_width(2)));
        } else {
            chart.draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))?;
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled())))?
                .label(&s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font((FONT, TICKS))
        .draw()?;
    root.present()?;
    Ok(())
}

/// Horizontal box plots: box from the 25th to the 75th percentile, a bar at the median,
/// whiskers to the 2.5th and 97.5th percentiles, and the extreme values as crosses.
pub fn boxes(path: &Path, fig: &BoxFigure) -> Result<()> {
    drawn(path, draw_boxes(path, fig))
}

fn draw_boxes(path: &Path, fig: &BoxFigure) -> Drawn {
    use super::stats::{quantile, sorted};
    let labels: Vec<String> = fig.groups.iter().map(|g| g.0.clone()).collect();
    let width = 200 + SIZE.0 * 3 / 4;
    let height = (90 + 42 * fig.groups.len() as u32).max(SIZE.1 / 2);
    let root = SVGBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE)?;
    let log = fig.log;
    let (x0, x1) = range(
        fig.groups
            .iter()
            .flat_map(|g| g.1.iter().map(move |v| tr(log, *v))),
        0.05,
    );
    let ng = fig.groups.len().max(1);
    // About 8 px per character at 14.5 px sans-serif.
    let label_px = labels.iter().map(|l| l.len()).max().unwrap_or(4) as u32 * 8 + 16;
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, (FONT, CAPTION))
        .margin(8)
        .x_label_area_size(42)
        .y_label_area_size(label_px)
        .build_cartesian_2d(x0..x1, -0.5..ng as f64 - 0.5)?;
    let lab = labels.clone();
    chart
        .configure_mesh()
        .x_desc(&fig.x_label)
        .label_style((FONT, TICKS))
        .axis_desc_style((FONT, DESC))
        .x_label_formatter(&|x| tick(log, *x))
        .y_labels(ng)
        .y_label_formatter(&move |y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < lab.len() {
                // Group 0 at the top.
                lab[lab.len() - 1 - i as usize].clone()
            } else {
                String::new()
            }
        })
        .light_line_style(WHITE)
        .draw()?;
    for (gi, (_, vals)) in fig.groups.iter().enumerate() {
        if vals.is_empty() {
            continue;
        }
        let y = (ng - 1 - gi) as f64;
        let c = colour(gi);
        let s = sorted(vals);
        let q = |p: f64| tr(log, quantile(&s, p));
        let (w0, q1, med, q3, w1) = (q(0.025), q(0.25), q(0.5), q(0.75), q(0.975));
        let h = 0.3;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(q1, y - h), (q3, y + h)],
            c.mix(0.25).filled(),
        )))?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(q1, y - h), (q3, y + h)],
            c.stroke_width(2),
        )))?;
        for seg in [
            vec![(med, y - h), (med, y + h)],
            vec![(w0, y), (q1, y)],
            vec![(q3, y), (w1, y)],
            vec![(w0, y - h / 2.0), (w0, y + h / 2.0)],
            vec![(w1, y - h / 2.0), (w1, y + h / 2.0)],
        ] {
            chart.draw_series(std::iter::once(PathElement::new(seg, c.stroke_width(2))))?;
        }
        let (lo, hi) = (tr(log, s[0]), tr(log, s[s.len() - 1]));
        chart.draw_series(
            [lo, hi]
                .into_iter()
                .map(|x| Cross::new((x, y), 4, c.stroke_width(1))),
        )?;
    }
    root.present()?;
    Ok(())
}

/// Lines with bands against a sweep axis.
pub fn bands(path: &Path, fig: &BandFigure) -> Result<()> {
    drawn(path, draw_bands(path, fig))
}

fn draw_bands(path: &Path, fig: &BandFigure) -> Drawn {
    let full = SVGBackend::new(path, BAND_SIZE).into_drawing_area();
    full.fill(&WHITE)?;
    // the legend column fits the longest label (about 8 px per character at the tick
    // font), at least LEGEND_W, at most half the figure
    let longest = fig
        .series
        .iter()
        .map(|s| s.label.chars().count())
        .max()
        .unwrap_or(0);
    let legend_w = ((longest as f64 * 8.2) as u32 + 56).clamp(LEGEND_W, BAND_SIZE.0 / 2);
    let (root, legend) = full.split_horizontally(BAND_SIZE.0 - legend_w);
    let (xl, yl) = (fig.x_log, fig.y_log);
    let pts = || fig.series.iter().flat_map(|s| s.points.iter());
    let (x0, x1) = match &fig.categories {
        Some(c) => (-0.3, c.len() as f64 - 0.7),
        None => range(pts().map(|p| tr(xl, p.x)), 0.04),
    };
    let (y0, y1) = range(
        pts().flat_map(|p| [tr(yl, p.lo), tr(yl, p.hi), tr(yl, p.y)]),
        0.06,
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, (FONT, CAPTION))
        .margin(8)
        .x_label_area_size(48)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    let cats = fig.categories.clone();
    let xfmt = move |x: &f64| match &cats {
        Some(c) => {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < c.len() {
                c[i as usize].clone()
            } else {
                String::new()
            }
        }
        None => tick(xl, *x),
    };
    let yfmt = |y: &f64| tick(yl, *y);
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style((FONT, TICKS))
        .axis_desc_style((FONT, DESC))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .light_line_style(WHITE);
    match &fig.categories {
        Some(c) => mesh.x_labels(c.len() * 2 + 1),
        // few enough ticks that their labels never overlap at this width
        None => mesh.x_labels(6),
    };
    mesh.draw()?;
    for s in &fig.series {
        let si = s.style;
        let c = colour(si);
        let xs = |p: &BandPoint| match &fig.categories {
            Some(_) => p.x,
            None => tr(xl, p.x),
        };
        let mut poly: Vec<(f64, f64)> = s.points.iter().map(|p| (xs(p), tr(yl, p.hi))).collect();
        poly.extend(s.points.iter().rev().map(|p| (xs(p), tr(yl, p.lo))));
        if poly.len() >= 3 && !s.dashed {
            chart.draw_series(std::iter::once(Polygon::new(poly, c.mix(0.12))))?;
        }
        let line: Vec<(f64, f64)> = s.points.iter().map(|p| (xs(p), tr(yl, p.y))).collect();
        if s.dashed {
            chart.draw_series(DashedLineSeries::new(
                line.iter().copied(),
                8,
                5,
                c.stroke_width(2),
            ))?;
        } else {
            chart.draw_series(LineSeries::new(line.iter().copied(), c.stroke_width(2)))?;
            draw_markers(&mut chart, &line, si, c)?;
        }
    }
    // The legend beside the data: colour, marker and dash as in the chart.
    let row = 26i32;
    let top = 60i32;
    for (row_i, s) in fig.series.iter().enumerate() {
        let si = s.style;
        let c = colour(si);
        let y = top + row * row_i as i32;
        if s.dashed {
            legend.draw(&PathElement::new(vec![(8, y), (20, y)], c.stroke_width(2)))?;
            legend.draw(&PathElement::new(vec![(26, y), (38, y)], c.stroke_width(2)))?;
        } else {
            legend.draw(&PathElement::new(vec![(8, y), (38, y)], c.stroke_width(2)))?;
            draw_marker(&legend, (23, y), si, c)?;
        }
        legend.draw(&Text::new(
            s.label.clone(),
            (46, y - 8),
            (FONT, TICKS).into_font().color(&BLACK),
        ))?;
    }
    root.present()?;
    Ok(())
}

/// Marker `i` (circle, triangle, square, diamond, cross, cycled) at the chart's points.
fn draw_markers<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    pts: &[(f64, f64)],
    i: usize,
    c: RGBColor,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let style = c.filled();
    // later series get smaller markers, drawn on top: equal values stay visible
    let r = 7 - (i as i32 % 5).min(3);
    match i % 5 {
        0 => chart.draw_series(pts.iter().map(|p| Circle::new(*p, r, style)))?,
        1 => chart.draw_series(pts.iter().map(|p| TriangleMarker::new(*p, r + 1, style)))?,
        2 => chart.draw_series(
            pts.iter()
                .map(|p| EmptyElement::at(*p) + Rectangle::new([(-r, -r), (r, r)], style)),
        )?,
        3 => chart.draw_series(pts.iter().map(|p| {
            EmptyElement::at(*p)
                + Polygon::new(
                    vec![(0, -r - 1), (r + 1, 0), (0, r + 1), (-r - 1, 0)],
                    style,
                )
        }))?,
        _ => chart.draw_series(pts.iter().map(|p| Cross::new(*p, r, c.stroke_width(2))))?,
    };
    Ok(())
}

/// The same marker at one pixel position of the legend.
fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: (i32, i32),
    i: usize,
    c: RGBColor,
) -> Drawn
where
    DB::ErrorType: 'static,
{
    let style = c.filled();
    match i % 5 {
        0 => area.draw(&Circle::new(p, 5, style))?,
        1 => area.draw(&TriangleMarker::new(p, 6, style))?,
        2 => area.draw(&Rectangle::new(
            [(p.0 - 5, p.1 - 5), (p.0 + 5, p.1 + 5)],
            style,
        ))?,
        3 => area.draw(&Polygon::new(
            vec![
                (p.0, p.1 - 6),
                (p.0 + 6, p.1),
                (p.0, p.1 + 6),
                (p.0 - 6, p.1),
            ],
            style,
        ))?,
        _ => area.draw(&Cross::new(p, 5, c.stroke_width(2)))?,
    };
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figures_are_written_with_their_labels() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("s.svg");
        per_sample(
            &p,
            &SampleFigure {
                title: "Fig 8".into(),
                y_label: "inclination error (deg)".into(),
                series: vec![SampleSeries {
                    label: "noisy test".into(),
                    values: vec![0.01, -0.02, 0.03],
                    markers_only: false,
                    colour: 0,
                }],
            },
        )
        .unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        assert!(svg.contains("inclination error (deg)") && svg.contains("noisy test"));
        let b = dir.path().join("b.svg");
        boxes(
            &b,
            &BoxFigure {
                title: "max".into(),
                x_label: "max |error| (deg)".into(),
                groups: vec![
                    ("A".into(), vec![0.1, 0.2, 0.3]),
                    ("B".into(), vec![1.0, 3.0]),
                ],
                log: true,
            },
        )
        .unwrap();
        let svg = std::fs::read_to_string(&b).unwrap();
        assert!(
            svg.contains("\nA\n</text>") && svg.contains("\nB\n</text>"),
            "group labels drawn"
        );
        let l = dir.path().join("l.svg");
        bands(
            &l,
            &BandFigure {
                title: "noise".into(),
                x_label: "sigma".into(),
                y_label: "deg".into(),
                x_log: true,
                y_log: true,
                categories: None,
                series: vec![BandSeries {
                    dashed: false,
                    style: 0,
                    label: "m".into(),
                    points: vec![
                        BandPoint {
                            x: 1e-3,
                            y: 0.01,
                            lo: 0.005,
                            hi: 0.02,
                        },
                        BandPoint {
                            x: 1e-1,
                            y: 1.0,
                            lo: 0.5,
                            hi: 2.0,
                        },
                    ],
                }],
            },
        )
        .unwrap();
        assert!(std::fs::read_to_string(&l).unwrap().contains("sigma"));
    }
}

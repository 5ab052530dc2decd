//! The field calibration on the real SAP compasses of `data/real_shots/`: per device and
//! mean, the leave-one-out accuracy of each variant beside mag_cal's figures (from
//! `data/real_shots/README.md`), the time per calibration, and a figure of LOO per device.
//!
//! ```sh
//! cargo run --release -p field --example real_shots -- data/real_shots results/real_shots
//! ```
//!
//! Writes `summary.csv`, `summary.md` and `loo_per_device.svg` into the output folder.
//! Every figure is a leave-one-out over the 16 grouped shots; every variant that chooses
//! something (terms, shrinkage, loss) chooses it inside each fold from its 23 training
//! shots (the nested leave-one-out of `field::nested_loo`).

use field::{Family, FitLoss, NonLinear, Options, Stage, calibrate, loo, nested_loo};
use model::{BodyAxis, Shot};
use nalgebra::Vector3;
use plotters::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

type Res<T> = Result<T, Box<dyn std::error::Error>>;

/// The devices, in the order of the data's README.
const DEVICES: [&str; 7] = ["ab", "bh", "ee", "hj", "hj2", "BB", "FG"];

/// mag_cal 1.4.1 on the same shots, folds and definition (data/real_shots/README.md):
/// ELLIPSOID, AXIS_CORRECTION (linear), FAST_NON_LINEAR, NON_LINEAR; mean LOO, degrees.
const MAG_CAL: [[f64; 4]; 7] = [
    [3.834, 0.762, 0.387, 0.359],
    [1.579, 0.398, 0.177, 0.171],
    [2.694, 0.396, 0.487, 0.699],
    [2.953, 0.432, 0.367, 0.410],
    [2.879, 0.472, 0.375, 0.433],
    [2.953, 0.599, 0.631, 0.940],
    [2.312, 1.037, 1.113, 1.431],
];
const MAG_CAL_NAMES: [&str; 4] = [
    "mag_cal ellipsoid",
    "mag_cal linear",
    "mag_cal fast non-linear",
    "mag_cal non-linear",
];

/// One variant of incal's field calibration.
struct Variant {
    /// Column key.
    key: &'static str,
    /// What it is.
    what: &'static str,
    /// Whether its figure is a nested leave-one-out (a choice inside each fold).
    nested: bool,
    opts: Options,
}

fn variants() -> Vec<Variant> {
    let auto = |f: &[Family], loss| {
        Options::default()
            .nonlinear(NonLinear::Auto { max_order: 2 })
            .families(f)
            .loss(loss)
    };
    vec![
        Variant {
            key: "ellipsoid",
            what: "ellipsoid per sensor and the rotation between them (no groups in the fit)",
            nested: false,
            opts: Options::default().stage(Stage::Ellipsoid),
        },
        Variant {
            key: "linear",
            what: "linear joint refinement, least squares",
            nested: false,
            opts: Options::default(),
        },
        Variant {
            key: "linear_cauchy",
            what: "linear joint refinement, Cauchy loss at 2.385 sigma (fixed, not chosen)",
            nested: false,
            opts: Options::default().loss(FitLoss::Cauchy),
        },
        Variant {
            key: "linear_loss_chosen",
            what: "linear; least squares or Cauchy, the lower one-step LOO of each fold's shots",
            nested: true,
            opts: auto(&[], FitLoss::Auto),
        },
        Variant {
            key: "odd",
            what: "odd polynomials (orders 1-2) or none, chosen in each fold",
            nested: true,
            opts: auto(&[Family::Odd], FitLoss::LeastSquares),
        },
        Variant {
            key: "gaussian",
            what: "Gaussian radial-basis terms on the magnetometer (3 or 5 centres) or none",
            nested: true,
            opts: auto(&[Family::Gaussian], FitLoss::LeastSquares),
        },
        Variant {
            key: "quadratic",
            what: "a quadratic accelerometer term or none, chosen in each fold",
            nested: true,
            opts: auto(&[Family::Quadratic], FitLoss::LeastSquares),
        },
        Variant {
            key: "auto_least_squares",
            what: "any family or none, chosen in each fold, on the least-squares base",
            nested: true,
            opts: auto(&Family::ALL, FitLoss::LeastSquares),
        },
        Variant {
            key: "auto",
            what: "--nonlinear auto (the default): any family or none, and least squares or \
                   Cauchy, chosen in each fold",
            nested: true,
            opts: auto(&Family::ALL, FitLoss::Auto),
        },
        Variant {
            key: "auto_cauchy",
            what: "any family or none chosen in each fold, on the Cauchy base (fixed)",
            nested: true,
            opts: auto(&Family::ALL, FitLoss::Cauchy),
        },
    ]
}

/// Shots from a `gx,gy,gz,mx,my,mz,group` CSV (group -1: a free shot).
fn read_shots(path: &Path) -> Res<Vec<Shot>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        if line.trim().is_empty() {
            continue;
        }
        let v = line
            .split(',')
            .enumerate()
            .map(|(c, x)| {
                x.trim().parse::<f64>().map_err(|_| {
                    format!(
                        "{} line {} column {}: `{x}` is not a number",
                        path.display(),
                        n + 1,
                        c + 1
                    )
                })
            })
            .collect::<Result<Vec<f64>, String>>()?;
        if v.len() != 7 {
            return Err(format!(
                "{} line {}: {} columns, expected 7 (gx,gy,gz,mx,my,mz,group)",
                path.display(),
                n + 1,
                v.len()
            )
            .into());
        }
        out.push(Shot {
            g: Vector3::new(v[0], v[1], v[2]),
            m: Vector3::new(v[3], v[4], v[5]),
            group: (v[6] >= 0.0).then_some(v[6] as u32),
            temp_c: None,
        });
    }
    Ok(out)
}

/// CPU time of this thread, ns (Linux), when available.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Wall and CPU time of `f`, milliseconds per run, over `reps` runs.
fn time_ms(reps: usize, mut f: impl FnMut()) -> (f64, f64) {
    let (c0, w0) = (cpu_ns(), Instant::now());
    for _ in 0..reps {
        f();
    }
    let wall = w0.elapsed().as_secs_f64() * 1e3 / reps as f64;
    let cpu = match (c0, cpu_ns()) {
        (Some(a), Some(b)) => (b - a) as f64 / 1e6 / reps as f64,
        _ => f64::NAN,
    };
    (wall, cpu)
}

struct Row {
    device: String,
    loo: Vec<f64>,
    nonlinear_folds: Vec<Option<usize>>,
    /// Linear calibration, calibration with selection (ms), nested LOO of `auto` (s): CPU.
    times: [f64; 3],
}

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let data = PathBuf::from(args.first().map_or("data/real_shots", String::as_str));
    let out = PathBuf::from(args.get(1).map_or("results/real_shots", String::as_str));
    std::fs::create_dir_all(&out)?;
    let vars = variants();
    let axis = BodyAxis::Y;
    let mut rows = Vec::new();
    for d in DEVICES {
        let shots = read_shots(&data.join(format!("{d}.csv")))?;
        let mut loo_v = Vec::new();
        let mut nl = Vec::new();
        for v in &vars {
            if v.nested {
                let n = nested_loo(&shots, axis, &v.opts)
                    .map_err(|e| format!("{d}, {}: {e}", v.key))?;
                loo_v.push(n.mean_deg);
                nl.push(Some(n.nonlinear_folds));
            } else {
                let l = loo(&shots, axis, &v.opts).map_err(|e| format!("{d}, {}: {e}", v.key))?;
                loo_v.push(l.accuracy_deg);
                nl.push(None);
            }
        }
        let lin = Options::default();
        let auto = Options::default().nonlinear(NonLinear::Auto { max_order: 2 });
        let (_, t_lin) = time_ms(200, || {
            std::hint::black_box(calibrate(&shots, axis, &lin).ok());
        });
        let (_, t_auto) = time_ms(10, || {
            std::hint::black_box(calibrate(&shots, axis, &auto).ok());
        });
        let (_, t_nested) = time_ms(3, || {
            std::hint::black_box(nested_loo(&shots, axis, &auto).ok());
        });
        println!(
            "{d}: {}",
            vars.iter()
                .zip(&loo_v)
                .map(|(v, x)| format!("{} {x:.3}", v.key))
                .collect::<Vec<_>>()
                .join(", ")
        );
        rows.push(Row {
            device: d.into(),
            loo: loo_v,
            nonlinear_folds: nl,
            times: [t_lin, t_auto, t_nested / 1e3],
        });
    }
    write_csv(&out.join("summary.csv"), &vars, &rows)?;
    write_md(&out.join("summary.md"), &vars, &rows)?;
    figure(&out.join("loo_per_device.svg"), &vars, &rows)?;
    println!("wrote {}", out.display());
    Ok(())
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

fn write_csv(path: &Path, vars: &[Variant], rows: &[Row]) -> Res<()> {
    let mut o = String::from("device");
    for v in vars {
        write!(o, ",{}_deg", v.key)?;
    }
    for n in ["ellipsoid", "linear", "fast_non_linear", "non_linear"] {
        write!(o, ",mag_cal_{n}_deg")?;
    }
    o += ",auto_nonlinear_folds,linear_calibration_cpu_ms,auto_calibration_cpu_ms,auto_nested_loo_cpu_s\n";
    let auto_i = vars.iter().position(|v| v.key == "auto").unwrap_or(0);
    for (r, mc) in rows.iter().zip(MAG_CAL) {
        write!(o, "{}", r.device)?;
        for x in &r.loo {
            write!(o, ",{x:.4}")?;
        }
        for x in mc {
            write!(o, ",{x:.3}")?;
        }
        writeln!(
            o,
            ",{},{:.2},{:.1},{:.3}",
            r.nonlinear_folds[auto_i].unwrap_or(0),
            r.times[0],
            r.times[1],
            r.times[2]
        )?;
    }
    write!(o, "mean")?;
    for i in 0..vars.len() {
        write!(o, ",{:.4}", mean(rows.iter().map(|r| r.loo[i])))?;
    }
    for k in 0..4 {
        write!(o, ",{:.3}", mean(MAG_CAL.iter().map(|m| m[k])))?;
    }
    writeln!(
        o,
        ",,{:.2},{:.1},{:.3}",
        mean(rows.iter().map(|r| r.times[0])),
        mean(rows.iter().map(|r| r.times[1])),
        mean(rows.iter().map(|r| r.times[2]))
    )?;
    std::fs::write(path, o)?;
    Ok(())
}

fn write_md(path: &Path, vars: &[Variant], rows: &[Row]) -> Res<()> {
    let mut o = String::from(
        "# Real SAP compasses: leave-one-out accuracy (degrees)\n\n\
         Written by `cargo run --release -p field --example real_shots -- data/real_shots \
         results/real_shots`. Mean over the 16 grouped shots of the angle between a held-out \
         shot and the mean of the rest of its group; `*`: a nested leave-one-out (every \
         choice made inside each fold from its 23 training shots); in brackets, the folds \
         (of 16) whose choice had non-linear terms.\n\n",
    );
    let show: Vec<usize> = (0..vars.len()).collect();
    o += "| device |";
    for &i in &show {
        let v = &vars[i];
        write!(o, " {}{} |", v.key, if v.nested { "*" } else { "" })?;
    }
    for n in MAG_CAL_NAMES {
        write!(o, " {n} |")?;
    }
    o += "\n|---|";
    for _ in 0..show.len() + 4 {
        o += "---|";
    }
    o += "\n";
    for (r, mc) in rows.iter().zip(MAG_CAL) {
        write!(o, "| {} |", r.device)?;
        for &i in &show {
            match r.nonlinear_folds[i] {
                Some(k) if vars[i].key != "linear_loss_chosen" => {
                    write!(o, " {:.3} ({k}) |", r.loo[i])?
                }
                _ => write!(o, " {:.3} |", r.loo[i])?,
            }
        }
        for x in mc {
            write!(o, " {x:.3} |")?;
        }
        o += "\n";
    }
    o += "| **mean** |";
    for &i in &show {
        write!(o, " **{:.3}** |", mean(rows.iter().map(|r| r.loo[i])))?;
    }
    for k in 0..4 {
        write!(o, " **{:.3}** |", mean(MAG_CAL.iter().map(|m| m[k])))?;
    }
    o += "\n\nVariants:\n\n";
    for v in vars {
        writeln!(
            o,
            "- `{}`{}: {}",
            v.key,
            if v.nested { "*" } else { "" },
            v.what
        )?;
    }
    o += "\n## Time (CPU of one thread per call, mean of repeated calls)\n\n\
          | device | linear calibration, ms | calibration with selection (auto), ms | nested LOO of auto (16 folds), s |\n\
          |---|---|---|---|\n";
    for r in rows {
        writeln!(
            o,
            "| {} | {:.2} | {:.1} | {:.3} |",
            r.device, r.times[0], r.times[1], r.times[2]
        )?;
    }
    writeln!(
        o,
        "| **mean** | {:.2} | {:.1} | {:.3} |",
        mean(rows.iter().map(|r| r.times[0])),
        mean(rows.iter().map(|r| r.times[1])),
        mean(rows.iter().map(|r| r.times[2]))
    )?;
    std::fs::write(path, o)?;
    Ok(())
}

/// Okabe-Ito colours.
const COLOURS: [RGBColor; 8] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
    RGBColor(128, 128, 128),
];

/// LOO per device: incal's linear and nested variants (filled markers) beside mag_cal's
/// (open markers).
fn figure(path: &Path, vars: &[Variant], rows: &[Row]) -> Res<()> {
    let pick = [
        "linear",
        "linear_cauchy",
        "gaussian",
        "auto_least_squares",
        "auto",
    ];
    let labels = [
        "incal linear (least squares)",
        "incal linear (Cauchy loss)",
        "incal Gaussian terms or none*",
        "incal any terms or none, LS*",
        "incal auto: terms and loss*",
    ];
    let idx: Vec<usize> = pick
        .iter()
        .filter_map(|k| vars.iter().position(|v| v.key == *k))
        .collect();
    let n_series = idx.len() + 2;
    // (The ellipsoid-only figures, 2-4 deg, are in the tables, off this scale.)
    let ymax = rows
        .iter()
        .flat_map(|r| idx.iter().map(|&i| r.loo[i]))
        .chain(MAG_CAL.iter().flat_map(|m| [m[1], m[2]]))
        .fold(0.0_f64, f64::max)
        * 1.1;
    let root = SVGBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot, legend) = root.split_horizontally(610);
    let mut chart = ChartBuilder::on(&plot)
        .caption(
            "Leave-one-out accuracy on 7 real SAP compasses",
            ("sans-serif", 21),
        )
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.5f64..(rows.len() as f64 - 0.5), 0.0..ymax)?;
    let names: Vec<String> = rows.iter().map(|r| r.device.clone()).collect();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .max_light_lines(1)
        .x_labels(rows.len())
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                names.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .x_desc("device (SAP5: ab, bh, ee, hj, hj2; SAP6: BB, FG)")
        .y_desc("mean LOO error, degrees")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 19))
        .draw()?;
    let offset = |s: usize| (s as f64 - (n_series as f64 - 1.0) / 2.0) * 0.1;
    for (s, &i) in idx.iter().enumerate() {
        let c = COLOURS[s];
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .enumerate()
            .map(|(d, r)| (d as f64 + offset(s), r.loo[i]))
            .collect();
        chart.draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 5, c.filled())))?;
    }
    for (k, mc) in [1usize, 2].iter().enumerate() {
        let s = idx.len() + k;
        let c = COLOURS[6 + k];
        let pts: Vec<(f64, f64)> = MAG_CAL
            .iter()
            .enumerate()
            .map(|(d, m)| (d as f64 + offset(s), m[*mc]))
            .collect();
        chart.draw_series(
            pts.iter()
                .map(|&(x, y)| TriangleMarker::new((x, y), 6, c.stroke_width(2))),
        )?;
    }
    // Legend, beside the data.
    let mut y = 70;
    let text = ("sans-serif", 17).into_font();
    legend.draw(&Text::new(
        "* chosen in each fold",
        (10, y - 40),
        text.clone(),
    ))?;
    for (s, l) in labels.iter().enumerate().take(idx.len()) {
        legend.draw(&Circle::new((18, y), 5, COLOURS[s].filled()))?;
        legend.draw(&Text::new(*l, (32, y - 9), text.clone()))?;
        y += 30;
    }
    for (k, l) in ["mag_cal linear", "mag_cal fast non-linear"]
        .iter()
        .enumerate()
    {
        legend.draw(&TriangleMarker::new(
            (18, y),
            6,
            COLOURS[6 + k].stroke_width(2),
        ))?;
        legend.draw(&Text::new(*l, (32, y - 9), text.clone()))?;
        y += 30;
    }
    root.present()?;
    Ok(())
}

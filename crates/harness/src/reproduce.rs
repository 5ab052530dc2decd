//! `incal reproduce`: the paper's comparison, one trial in the paper's format and a
//! Monte-Carlo table across trials, with the paper's figures as SVG.

use crate::error::{Error, Result};
use crate::paper::{self, PaperRow};
use crate::plan::{MethodPlan, Plan};
use crate::plot::{self, BoxFigure, SampleFigure, SampleSeries};
use crate::record::{TestSet, TrialRecord};
use crate::runner::RunOutput;
use crate::stats::{self, sig};
use crate::table::Table;
use crate::trial::Fitted;
use calib::{ErrorStats, MethodKind, Objective};
use formats::atomic;
use std::path::Path;

type Outcome = std::result::Result<Fitted, String>;
type PreparedMethod = MethodPlan;

/// Test-set statistics of one method in one trial: (inclination, azimuth wrapped,
/// azimuth unwrapped) for the noisy and the clean test sets.
#[derive(Debug, Clone, Copy)]
struct TrialStats {
    ok: bool,
    noisy: [Option<ErrorStats>; 3],
    clean: [Option<ErrorStats>; 3],
}

/// The bound per data set, and each method's efficiency (bound / its mean error over the
/// converged trials, clean and noisy test sets).
fn bound_section(
    methods: &[PreparedMethod],
    mc: &[Vec<TrialStats>],
    bounds: &crate::crlb::CellBounds,
) -> String {
    let mut md = String::from(
        "\n## The Cramer-Rao bound and each method's efficiency\n\nThe bound: the expected mean |error| of an efficient calibration from each training data set \
(vector observation model, dip known, symmetric parameterisation; stand attitudes known, and for both sets also with the toolface free, as a stand that records only INC and AZ; \
averaged over the first 200 of the same simulated stands as the methods). \
Efficiency = bound / the method's mean error (mean over the converged trials) on its own data set: tilt-only methods against the tilt set, azimuth-only and RBF \
against the azimuth set, joint, two-stage and vector calibration against both, the angle-and-invariant calibration against both with the toolface free; 1 = efficient. \
The reference-free (field) calibration uses no reference angle at all: it is shown against the toolface-free bound, the nearest one computed, which assumes INC and AZ known, so its efficiency measures what those references are worth. \
In brackets: the 95% percentile-bootstrap interval of the efficiency over the trials (of their mean error; 2,000 resamples, fixed seed).\n\n",
    );
    let mut t = Table::new(&[
        "data set",
        "tilt clean",
        "tilt noisy",
        "az clean",
        "az noisy",
    ]);
    let f = |v: Option<f64>| v.map_or("no finite bound".to_string(), |x| sig(x, 3));
    for b in bounds {
        t.push(vec![
            b.data.label().into(),
            f(b.inc_clean),
            f(b.inc_noisy),
            f(b.az_clean),
            f(b.az_noisy),
        ]);
    }
    md.push_str(&t.to_markdown());
    md.push('\n');
    let mut e = Table::new(&[
        "method",
        "data set",
        "tilt eff. clean",
        "tilt eff. noisy",
        "az eff. clean",
        "az eff. noisy",
    ]);
    for (i, m) in methods.iter().enumerate() {
        let d = crate::crlb::DataSet::of(&m.spec);
        let Some(b) = bounds.iter().find(|b| b.data == d) else {
            continue;
        };
        // the efficiency with a 95% bootstrap interval of the mean error over the trials
        // (fixed seed per method and column, so reruns are identical)
        let eff = |clean: bool, angle: usize, bv: Option<f64>| {
            let v = mc_values(mc, i, clean, angle, 0);
            let seed = 0x5eed_0000 + (i as u64) * 4 + 2 * u64::from(clean) + angle as u64;
            match (stats::bootstrap(&v, stats::Statistic::Mean, seed), bv) {
                (Some(iv), Some(bv)) if iv.lo > 0.0 => format!(
                    "{} [{}, {}]",
                    sig(bv / iv.value, 3),
                    sig(bv / iv.hi, 3),
                    sig(bv / iv.lo, 3)
                ),
                _ => "-".to_string(),
            }
        };
        let has_az = m.spec.has_azimuth();
        e.push(vec![
            m.label.clone(),
            d.label().trim_start_matches("CRLB ").into(),
            eff(true, 0, b.inc_clean),
            eff(false, 0, b.inc_noisy),
            if has_az {
                eff(true, 1, b.az_clean)
            } else {
                "-".into()
            },
            if has_az {
                eff(false, 1, b.az_noisy)
            } else {
                "-".into()
            },
        ]);
    }
    md.push('\n');
    md.push_str(&e.to_markdown());
    md
}

fn three(e: &calib::Evaluation) -> [Option<ErrorStats>; 3] {
    [e.inclination, e.azimuth, e.azimuth_unwrapped]
}

const STATS: [&str; 4] = ["mean", "std", "min", "max"];

fn four(s: &ErrorStats) -> [f64; 4] {
    [s.mean, s.std, s.min, s.max]
}

/// What `reproduce` wrote.
pub struct ReproduceReport {
    /// Trial 0's table in the paper's format (Markdown), for the terminal.
    pub one_trial_md: String,
    /// Method I P_g's noisy-test tilt error mean over the converged trials, with the count.
    pub method_i_pg: Option<(f64, usize)>,
    /// Files written, relative to the output folder.
    pub files: Vec<String>,
}

fn trial_stats(plan: &Plan, records: &[TrialRecord]) -> Vec<Vec<TrialStats>> {
    let n = plan.methods.len();
    let st = |r: &TrialRecord, set: TestSet| {
        r.stats(set).map(|a| ErrorStats {
            mean: a[0],
            std: a[1],
            min: a[2],
            max: a[3],
            rms: a[4],
            p95: a[5],
            n: 0,
        })
    };
    records
        .chunks(n.max(1))
        .filter(|c| c.first().is_some_and(|r| r.cell == 0))
        .map(|chunk| {
            chunk
                .iter()
                .map(|r| TrialStats {
                    ok: r.is_ok(),
                    noisy: [
                        st(r, TestSet::IncNoisy),
                        st(r, TestSet::AzNoisy),
                        st(r, TestSet::AzUnwrappedNoisy),
                    ],
                    clean: [
                        st(r, TestSet::IncClean),
                        st(r, TestSet::AzClean),
                        st(r, TestSet::AzUnwrappedClean),
                    ],
                })
                .collect()
        })
        .collect()
}

/// Write the paper's comparison from a run of the paper plan with trial 0 in detail:
/// `table.md`, `table.csv`, `fits.json`, `timings.csv` and the figures, into `out`.
pub fn export(plan: &Plan, out: &Path, run: &RunOutput) -> Result<ReproduceReport> {
    let detail = run.details.first().ok_or_else(|| Error::Invalid {
        file: plan.source.clone(),
        message: "reproduce needs trial 0 run in detail".into(),
    })?;
    let single = &plan.methods;
    let one = &detail.fits;
    let mc = trial_stats(plan, &run.records);
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let bounds = crate::crlb::cell_bounds(
        plan,
        &plan.cells[0],
        plan.trials.min(crate::crlb::MAX_STANDS),
    )?;
    let mut md = markdown(plan, single, one, &mc);
    md.push_str(&bound_section(single, &mc, &bounds));
    let position = crate::position::export(plan, &run.records, out)?;
    if let Some(p) = &position {
        md.push('\n');
        md.push_str(&p.markdown);
    }
    write(&out.join("table.md"), md.as_bytes())?;
    let csv = long_table(single, one, &mc)
        .to_csv()
        .map_err(|cause| Error::Csv {
            what: "table.csv".into(),
            cause,
        })?;
    write(&out.join("table.csv"), csv.as_bytes())?;
    let fits = fits_json(plan, single, one, detail.seed);
    let text = serde_json::to_string_pretty(&fits).map_err(|cause| Error::Json {
        what: "fits.json".into(),
        cause,
    })?;
    write(&out.join("fits.json"), text.as_bytes())?;
    write(
        &out.join("timings.csv"),
        fit_timings(single, one, run)?.as_bytes(),
    )?;
    let n_fig = figures(out, single, one, &mc)?;
    let method_i_pg = single
        .iter()
        .position(|m| {
            m.spec.kind() == MethodKind::Trr
                && paper::reference(&m.spec).is_some_and(|r| r.figure == 8)
        })
        .and_then(|i| {
            let v: Vec<f64> = mc
                .iter()
                .filter(|t| t[i].ok)
                .filter_map(|t| t[i].noisy[0])
                .map(|s| s.mean)
                .collect();
            stats::across(&v).map(|a| (a.value, v.len()))
        });
    Ok(ReproduceReport {
        one_trial_md: md_one_trial(single, one).to_markdown(),
        method_i_pg,
        files: [
            "table.md",
            "table.csv",
            if position.is_some() {
                "position.csv"
            } else {
                ""
            },
            "fits.json",
            "timings.csv",
        ]
        .into_iter()
        .filter(|f| !f.is_empty())
        .map(String::from)
        .chain([format!("{n_fig} figures")])
        .collect(),
    })
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic::write(path, bytes).map_err(|e| Error::io(path, e))
}

fn kind(o: &Outcome) -> &'static str {
    match o {
        Ok(f) if f.fit.report.success() => "ok",
        Ok(_) => "not_converged",
        Err(_) => "failed",
    }
}

/// `(kind word, note)` of an outcome for the tables.
fn note(o: &Outcome) -> String {
    match o {
        Ok(f) if f.fit.report.success() => String::new(),
        Ok(f) => format!("not converged: {}", f.fit.report.status_line()),
        Err(e) => format!("FAILED: {e}"),
    }
}

fn cells4(s: Option<&ErrorStats>) -> Vec<String> {
    match s {
        Some(s) => four(s).iter().map(|v| format!("{v:.5}")).collect(),
        None => vec![String::new(); 4],
    }
}

fn md_one_trial(methods: &[PreparedMethod], one: &[Outcome]) -> Table {
    let mut t = Table::new(&[
        "method",
        "objective",
        "source",
        "test set",
        "tilt mean",
        "tilt std",
        "tilt min",
        "tilt max",
        "az mean",
        "az std",
        "az min",
        "az max",
        "note",
    ]);
    for (m, o) in methods.iter().zip(one) {
        let obj = paper::objective_label(&m.spec);
        if let Some(p) = paper::reference(&m.spec) {
            let mut r = vec![m.label.clone(), obj.clone(), "paper".into(), "-".into()];
            r.extend(p.tilt.iter().map(|v| format!("{v}")));
            match p.azimuth {
                Some(a) => r.extend(a.iter().map(|v| format!("{v}"))),
                None => r.extend(vec![String::new(); 4]),
            }
            r.push(if m.spec.kind() == MethodKind::Rbf {
                "paper's azimuth max 295 deg: an unwrapped difference (docs/MODEL.md section 1)"
                    .into()
            } else {
                String::new()
            });
            t.push(r);
        }
        match o {
            Ok(f) => {
                for (set, e) in [("noisy", &f.noisy), ("clean", &f.clean)] {
                    let mut r = vec![m.label.clone(), obj.clone(), "ours".into(), set.into()];
                    r.extend(cells4(e.inclination.as_ref()));
                    r.extend(cells4(e.azimuth.as_ref()));
                    r.push(note(o));
                    t.push(r);
                    if m.spec.kind() == MethodKind::Rbf {
                        let mut r = vec![
                            m.label.clone(),
                            obj.clone(),
                            "ours".into(),
                            format!("{set}, azimuth unwrapped"),
                        ];
                        r.extend(cells4(None));
                        r.extend(cells4(e.azimuth_unwrapped.as_ref()));
                        r.push("|A - A0| without wrapping, as the paper's RBF row".into());
                        t.push(r);
                    }
                }
            }
            _ => {
                let word = kind(o).to_uppercase();
                let mut r = vec![m.label.clone(), obj, "ours".into(), "-".into()];
                r.extend(vec![word; 8]);
                r.push(note(o));
                t.push(r);
            }
        }
    }
    t
}

/// Per method and test set: the across-trial interval of each statistic.
fn mc_interval(
    mc: &[Vec<TrialStats>],
    i: usize,
    clean: bool,
    angle: usize,
    stat: usize,
) -> Option<stats::Interval> {
    stats::across(&mc_values(mc, i, clean, angle, stat))
}

/// One statistic of one method's test errors, per converged trial.
fn mc_values(mc: &[Vec<TrialStats>], i: usize, clean: bool, angle: usize, stat: usize) -> Vec<f64> {
    mc.iter()
        .filter(|t| t[i].ok)
        .filter_map(|t| {
            if clean {
                t[i].clean[angle]
            } else {
                t[i].noisy[angle]
            }
        })
        .map(|s| four(&s)[stat])
        .collect()
}

fn counts(mc: &[Vec<TrialStats>], i: usize) -> usize {
    mc.iter().filter(|t| t[i].ok).count()
}

fn md_monte_carlo(methods: &[PreparedMethod], mc: &[Vec<TrialStats>]) -> Table {
    let mut t = Table::new(&[
        "method",
        "test set",
        "trials ok",
        "tilt mean",
        "tilt std",
        "tilt min",
        "tilt max",
        "az mean",
        "az std",
        "az min",
        "az max",
    ]);
    let fmt = |iv: Option<stats::Interval>| match iv {
        Some(iv) => format!(
            "{} [{}, {}]",
            sig(iv.value, 3),
            sig(iv.lo, 3),
            sig(iv.hi, 3)
        ),
        None => String::new(),
    };
    for (i, m) in methods.iter().enumerate() {
        let n = counts(mc, i);
        let angles: &[usize] = if m.spec.kind() == MethodKind::Rbf {
            &[1, 2]
        } else {
            &[1]
        };
        for clean in [false, true] {
            for &az in angles {
                let set = match (clean, az) {
                    (false, 1) => "noisy".to_string(),
                    (true, 1) => "clean".to_string(),
                    (c, _) => format!("{}, azimuth unwrapped", if c { "clean" } else { "noisy" }),
                };
                let mut r = vec![m.label.clone(), set, format!("{n} of {}", mc.len())];
                for s in 0..4 {
                    r.push(if az == 1 {
                        fmt(mc_interval(mc, i, clean, 0, s))
                    } else {
                        String::new()
                    });
                }
                for s in 0..4 {
                    r.push(fmt(mc_interval(mc, i, clean, az, s)));
                }
                t.push(r);
            }
        }
    }
    t
}

fn markdown(
    exp: &Plan,
    methods: &[PreparedMethod],
    one: &[Outcome],
    mc: &[Vec<TrialStats>],
) -> String {
    let s = &exp.scenario;
    let mut md = String::new();
    md.push_str("# Reproduction of Xue & Zhang's comparison\n\n");
    md.push_str(&format!(
        "Written by `incal reproduce` from `{}` (seed {}, trial seeds `derive_seed({}, [trial])`). \
Scenario: {} training + {} test positions per set, DIP {} deg, B {}, noise sigma_g = {} m/s^2, \
sigma_m = {} B (the paper scenario of docs/MODEL.md). All figures are |error| in degrees on the test positions; std \
uses n - 1 (MATLAB); azimuth errors are wrapped to (-180, 180] unless labelled unwrapped. Every \
test set is evaluated twice: `noisy` (fresh positions with sensor noise) and `clean` (the same \
positions without noise: the calibration error alone). Rows labelled `paper` are the paper's \
published numbers (reference values, not ours).\n\n",
        exp.source,
        exp.seed,
        exp.seed,
        s.train_positions,
        s.test_positions,
        s.dip_deg,
        s.b,
        s.noise.sigma_g,
        s.noise.sigma_m
    ));
    md.push_str("## One trial (trial 0), in the paper's format\n\n");
    md.push_str(&md_one_trial(methods, one).to_markdown());
    md.push_str(&format!(
        "\n## Across {} Monte-Carlo trials\n\nFor each statistic of a trial: its mean over the trials \
and, in brackets, the 2.5th and 97.5th percentiles over the trials (how much one trial can vary). \
Trials whose fit failed or did not converge are counted in `trials ok` and left out.\n\n",
        mc.len()
    ));
    md.push_str(&md_monte_carlo(methods, mc).to_markdown());
    md.push_str("\n## Figures\n\n");
    for (m, o) in methods.iter().zip(one) {
        if let Some(p) = paper::reference(&m.spec) {
            let f = fig_name(p.figure, &m.spec);
            match o {
                Ok(_) => md.push_str(&format!(
                    "- Fig {}: {} — {}\n",
                    p.figure,
                    m.label,
                    f.join(", ")
                )),
                _ => md.push_str(&format!(
                    "- Fig {}: {} — not drawn ({})\n",
                    p.figure,
                    m.label,
                    kind(o)
                )),
            }
        }
    }
    md.push_str("- max |error| per trial over the Monte-Carlo trials: max_errors_inclination.svg, max_errors_azimuth.svg\n");
    md
}

/// The long table: one row per (table, method, source, test set, angle, statistic).
fn long_table(methods: &[PreparedMethod], one: &[Outcome], mc: &[Vec<TrialStats>]) -> Table {
    let mut t = Table::new(&[
        "table",
        "method",
        "objective",
        "source",
        "test_set",
        "angle",
        "statistic",
        "value",
        "lo",
        "hi",
        "trials",
        "status",
    ]);
    let angles = ["inclination", "azimuth", "azimuth_unwrapped"];
    for (i, m) in methods.iter().enumerate() {
        let obj = paper::objective_label(&m.spec);
        let row = |table: &str,
                   source: &str,
                   set: &str,
                   angle: &str,
                   stat: &str,
                   v: String,
                   lo: String,
                   hi: String,
                   n: String,
                   status: &str| {
            vec![
                table.into(),
                m.label.clone(),
                obj.clone(),
                source.into(),
                set.into(),
                angle.into(),
                stat.into(),
                v,
                lo,
                hi,
                n,
                status.into(),
            ]
        };
        if let Some(PaperRow { tilt, azimuth, .. }) = paper::reference(&m.spec) {
            for (s, v) in STATS.iter().zip(tilt) {
                t.push(row(
                    "one_trial",
                    "paper",
                    "",
                    "inclination",
                    s,
                    format!("{v}"),
                    String::new(),
                    String::new(),
                    String::new(),
                    "",
                ));
            }
            if let Some(a) = azimuth {
                for (s, v) in STATS.iter().zip(a) {
                    t.push(row(
                        "one_trial",
                        "paper",
                        "",
                        "azimuth",
                        s,
                        format!("{v}"),
                        String::new(),
                        String::new(),
                        String::new(),
                        "",
                    ));
                }
            }
        }
        let status = kind(&one[i]);
        let fitted: Option<&Fitted> = one[i].as_ref().ok();
        let Some(f) = fitted else {
            t.push(row(
                "one_trial",
                "ours",
                "",
                "",
                "",
                String::new(),
                String::new(),
                String::new(),
                String::new(),
                status,
            ));
            continue;
        };
        for (set, e) in [("noisy", &f.noisy), ("clean", &f.clean)] {
            for (a, s) in angles.iter().zip(three(e)) {
                if let Some(s) = s {
                    for (name, v) in STATS.iter().zip(four(&s)) {
                        t.push(row(
                            "one_trial",
                            "ours",
                            set,
                            a,
                            name,
                            format!("{v}"),
                            String::new(),
                            String::new(),
                            "1".into(),
                            status,
                        ));
                    }
                }
            }
        }
        let n = counts(mc, i).to_string();
        for clean in [false, true] {
            let set = if clean { "clean" } else { "noisy" };
            for (a, angle) in angles.iter().enumerate() {
                for (s, name) in STATS.iter().enumerate() {
                    if let Some(iv) = mc_interval(mc, i, clean, a, s) {
                        t.push(row(
                            "monte_carlo",
                            "ours",
                            set,
                            angle,
                            name,
                            format!("{}", iv.value),
                            format!("{}", iv.lo),
                            format!("{}", iv.hi),
                            n.clone(),
                            status,
                        ));
                    }
                }
            }
        }
    }
    t
}

fn fits_json(
    exp: &Plan,
    methods: &[PreparedMethod],
    one: &[Outcome],
    trial_seed: u64,
) -> serde_json::Value {
    let rows: Vec<serde_json::Value> = methods
        .iter()
        .zip(one)
        .map(|(m, o)| {
            let mut v = serde_json::json!({
                "label": m.label,
                "spec": m.spec,
                "outcome": kind(o),
            });
            match o {
                Ok(f) => {
                    v["calibration"] = serde_json::to_value(&f.fit.calibration).unwrap_or_default();
                    // wall times are not reproducible: they go to timings.csv, not here
                    let mut report = f.fit.report.clone();
                    for st in &mut report.stages {
                        st.time_s = 0.0;
                    }
                    v["report"] = serde_json::to_value(&report).unwrap_or_default();
                    v["test_noisy"] = serde_json::to_value(&f.noisy).unwrap_or_default();
                    v["test_clean"] = serde_json::to_value(&f.clean).unwrap_or_default();
                }
                Err(e) => v["message"] = e.clone().into(),
            }
            v
        })
        .collect();
    serde_json::json!({
        "experiment": exp.source,
        "name": exp.name,
        "seed": exp.seed,
        "trial": 0,
        "trial_seed": trial_seed,
        "note": "angles in degrees; the solvers' wall times (time_s, zeroed here so the file is reproducible) are in timings.csv",
        "methods": rows,
    })
}

/// Trial 0's solver wall times per method and stage, and the runner's own account of the
/// Monte-Carlo loop (not reproducible, hence their own file).
fn fit_timings(methods: &[PreparedMethod], one: &[Outcome], run: &RunOutput) -> Result<String> {
    let mut t = Table::new(&["what", "method", "stage", "seconds"]);
    for (m, o) in methods.iter().zip(one) {
        if let Ok(f) = o {
            for st in &f.fit.report.stages {
                t.push(vec![
                    "trial 0 solve".into(),
                    m.label.clone(),
                    st.stage.clone(),
                    format!("{}", st.time_s),
                ]);
            }
        }
    }
    let labels: Vec<String> = methods.iter().map(|m| m.label.clone()).collect();
    crate::timings::rows(&mut t, &labels, run);
    t.to_csv().map_err(|cause| Error::Csv {
        what: "timings.csv".into(),
        cause,
    })
}

fn fig_name(figure: u32, spec: &calib::MethodSpec) -> Vec<String> {
    let has_az = spec.objective().is_none_or(|o| o != Objective::Tilt);
    if has_az {
        vec![
            format!("fig{figure}a_inclination.svg"),
            format!("fig{figure}b_azimuth.svg"),
        ]
    } else {
        vec![format!("fig{figure}_inclination.svg")]
    }
}

fn figures(
    out: &Path,
    methods: &[PreparedMethod],
    one: &[Outcome],
    mc: &[Vec<TrialStats>],
) -> Result<usize> {
    let mut n = 0;
    for (m, o) in methods.iter().zip(one) {
        let (Some(p), Ok(f)) = (paper::reference(&m.spec), o) else {
            continue;
        };
        let names = fig_name(p.figure, &m.spec);
        let series = |noisy: &[f64], clean: &[f64]| {
            vec![
                SampleSeries {
                    label: "noisy test".into(),
                    values: noisy.to_vec(),
                    markers_only: false,
                    colour: 0,
                },
                SampleSeries {
                    label: "clean test".into(),
                    values: clean.to_vec(),
                    markers_only: true,
                    colour: 1,
                },
            ]
        };
        plot::per_sample(
            &out.join(&names[0]),
            &SampleFigure {
                title: format!("Fig {}: {}, inclination", p.figure, m.label),
                y_label: "inclination error (deg)".into(),
                series: series(&f.noisy.inc_errors_deg, &f.clean.inc_errors_deg),
            },
        )?;
        n += 1;
        if names.len() > 1 {
            plot::per_sample(
                &out.join(&names[1]),
                &SampleFigure {
                    title: format!("Fig {}: {}, azimuth", p.figure, m.label),
                    y_label: "azimuth error (deg)".into(),
                    series: series(&f.noisy.az_errors_deg, &f.clean.az_errors_deg),
                },
            )?;
            n += 1;
        }
    }
    for (angle, name, file) in [
        (0, "inclination", "max_errors_inclination.svg"),
        (1, "azimuth", "max_errors_azimuth.svg"),
    ] {
        let groups: Vec<(String, Vec<f64>)> = methods
            .iter()
            .enumerate()
            .filter_map(|(i, m)| {
                let v: Vec<f64> = mc
                    .iter()
                    .filter(|t| t[i].ok)
                    .filter_map(|t| t[i].noisy[angle])
                    .map(|s| s.max)
                    .collect();
                (!v.is_empty()).then(|| (m.label.clone(), v))
            })
            .collect();
        if groups.is_empty() {
            continue;
        }
        plot::boxes(
            &out.join(file),
            &BoxFigure {
                title: format!(
                    "max |{name} error| per trial, {} trials, noisy test",
                    mc.len()
                ),
                x_label: format!("max |{name} error| (deg, log scale)"),
                groups,
                log: true,
            },
        )?;
        n += 1;
    }
    Ok(n)
}

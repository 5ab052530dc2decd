//! The commands of the `incal` binary, each parse -> plan -> run -> export over the
//! libraries (`formats` for the files, `harness` for the plans, runs and exporters).

use anyhow::{Context, Result, bail};
use calib::ParamsFile;
use calib::{Calibration, FitData, Site};
use clap::Args;
use formats::stand::{self, StandRow};
use harness::{MethodFlags, MethodPlan, Plan, PlanBuilder, RunOptions};
use simulator::{Role, Set, Simulator};
use std::io::Write;
use std::path::{Path, PathBuf};

pub use crate::common::{FitRejected, check_output_folder, note, print, report_error, run_sweep};

/// The most positions `simulate` writes, and an experiment's sets may have: each position
/// takes about 200 bytes in memory, so a million is 200 MB, far beyond any stand, and a
/// typo cannot exhaust the machine's memory.
pub const MAX_POSITIONS: usize = harness::plan::MAX_POSITIONS;

/// Arguments of `incal simulate`.
#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Experiment file whose [scenario] describes the stand and the true errors.
    #[arg(long, default_value = "experiments/paper.toml")]
    pub experiment: PathBuf,
    /// Number of positions (default: the scenario's train_positions, or test_positions
    /// with --role test).
    #[arg(long)]
    pub positions: Option<usize>,
    /// Seed: the same seed gives the same stand.
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// Which set: tilt (INC in the tilt range) or azimuth (INC > 9 deg).
    #[arg(long, default_value = "tilt", value_parser = parse_set)]
    pub set: Set,
    /// Training or test positions (drawn from independent streams).
    #[arg(long, default_value = "train", value_parser = parse_role)]
    pub role: Role,
    /// No sensor noise: the clean twin of the same seed.
    #[arg(long)]
    pub noiseless: bool,
    /// Output file (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

fn parse_set(s: &str) -> std::result::Result<Set, String> {
    match s {
        "tilt" => Ok(Set::Tilt),
        "azimuth" => Ok(Set::Azimuth),
        _ => Err(format!("unknown set `{s}`: expected tilt or azimuth")),
    }
}

fn parse_axis(s: &str) -> std::result::Result<model::BodyAxis, String> {
    s.parse::<model::BodyAxis>().map_err(|e| e.to_string())
}

fn parse_role(s: &str) -> std::result::Result<Role, String> {
    match s {
        "train" => Ok(Role::Train),
        "test" => Ok(Role::Test),
        _ => Err(format!("unknown role `{s}`: expected train or test")),
    }
}

/// Arguments of `incal angles`.
#[derive(Args, Debug)]
pub struct AnglesArgs {
    /// Stand CSV file, or a shots CSV (a `group` column; then --params is a field
    /// parameter file from `incal calibrate-field`).
    #[arg(long)]
    pub data: PathBuf,
    /// Parameter file (JSON) from `incal calibrate`; without it the raw outputs are used.
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Print only the summary statistics, not one line per position.
    #[arg(long)]
    pub summary: bool,
    /// Print a JSON array instead: one record per input row, in input order, with
    /// `inc_deg` (from vertical down), `az_deg` and `tf_deg` (null where undefined).
    #[arg(long, conflicts_with = "summary")]
    pub json: bool,
}

/// Whether `path` is a shots CSV (its header has a `group` column and no `inc_deg`), as
/// opposed to a stand CSV. Unreadable files are left to the readers' errors.
fn is_shots_file(path: &std::path::Path) -> bool {
    use std::io::BufRead;
    let Ok(f) = std::fs::File::open(path) else {
        return false;
    };
    let mut first = String::new();
    if std::io::BufReader::new(f).read_line(&mut first).is_err() {
        return false;
    }
    let cols: Vec<String> = first
        .trim_start_matches('\u{feff}')
        .split(',')
        .map(|c| c.trim().trim_matches('"').to_ascii_lowercase())
        .collect();
    cols.iter().any(|c| c == "group") && !cols.iter().any(|c| c == "inc_deg")
}

/// One row of `angles --json`.
#[derive(serde::Serialize)]
struct AngleRecord {
    row: usize,
    inc_deg: f64,
    az_deg: Option<f64>,
    tf_deg: Option<f64>,
}

/// Arguments of `incal calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// The method and its settings (the `[[methods]]` keys of an experiment file).
    #[command(flatten)]
    pub method: MethodFlags,
    /// Stand CSV with the training positions (used for tilt and azimuth residuals), or,
    /// with `--method field`, a shots CSV (a `group` column, no references; then --axis).
    #[arg(long)]
    pub data: PathBuf,
    /// The body axis a shots file's device points along (z, y or x): `--method field` on
    /// a shots CSV only (a stand's probe axis is z).
    #[arg(long, value_parser = parse_axis)]
    pub axis: Option<model::BodyAxis>,
    /// A separate stand CSV for the azimuth residuals (default: --data).
    #[arg(long)]
    pub azimuth_data: Option<PathBuf>,
    /// Drop azimuth positions with INC < 9 deg instead of refusing them.
    #[arg(long)]
    pub drop_near_vertical: bool,
    /// Earth field magnitude B of the stand, for --magnitude-weight.
    #[arg(long, default_value_t = 1.0)]
    pub field_b: f64,
    /// Magnetic dip of the stand, degrees (negative in the southern hemisphere), for
    /// --dip-weight.
    #[arg(long, default_value_t = 60.0, allow_negative_numbers = true)]
    pub dip_deg: f64,
    /// Output parameter file (JSON).
    #[arg(long)]
    pub out: PathBuf,
    /// Exit 0 even when the fit did not converge or the data leave more undetermined than
    /// the known gauges (by default such a fit is written and the exit status is 2).
    #[arg(long)]
    pub accept_degenerate: bool,
}

/// Arguments of `incal evaluate`.
#[derive(Args, Debug)]
pub struct EvaluateArgs {
    /// Parameter file from `incal calibrate`.
    #[arg(long)]
    pub params: PathBuf,
    /// Stand CSV with the test positions.
    #[arg(long)]
    pub data: PathBuf,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `incal reproduce`.
#[derive(Args, Debug, Clone)]
pub struct ReproduceArgs {
    /// Output folder.
    #[arg(long, default_value = "results/paper")]
    pub out: PathBuf,
    /// Monte-Carlo trials (default: the experiment file's `trials`).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Seed (default: the experiment file's `seed`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Experiment file of the paper scenario.
    #[arg(long, default_value = "experiments/paper.toml")]
    pub experiment: PathBuf,
}

/// Arguments of `incal sweep`.
#[derive(Args, Debug, Clone)]
pub struct SweepArgs {
    /// Experiment file.
    pub experiment: PathBuf,
    /// Output folder (default: results/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Trials per cell (default: the experiment's).
    #[arg(long)]
    pub trials: Option<usize>,
    /// Seed (default: the experiment's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Keep the cells an earlier run of the same plan finished.
    #[arg(long)]
    pub resume: bool,
    /// Run only shard K of N (K from 0; e.g. `--shard 3/8`): pieces of (cell, trial range)
    /// of nearly equal expected cost; `incal merge` joins the shards' folders.
    #[arg(long, value_parser = parse_shard_id)]
    pub shard: Option<harness::shard::ShardId>,
    /// Split by the costs an earlier run measured (its timings.csv) instead of the default
    /// table; give the same file to every shard.
    #[arg(long, requires = "shard")]
    pub costs: Option<PathBuf>,
    /// Print how many shards a target shard duration needs (measured here on a few trials
    /// of every cell) instead of running the sweep.
    #[arg(long, conflicts_with = "shard")]
    pub plan: bool,
    /// With --plan: the longest a shard should take, minutes.
    #[arg(long, default_value_t = 30.0, requires = "plan")]
    pub target_minutes: f64,
    /// With --plan: cores each shard's task gets.
    #[arg(long, default_value_t = 1, requires = "plan", value_parser = clap::value_parser!(u32).range(1..=4096))]
    pub cores_per_shard: u32,
}

/// Arguments of `incal bound`.
#[derive(Args, Debug, Clone)]
pub struct BoundArgs {
    /// Experiment file (its scenario, and each cell of its sweep).
    #[arg(long, default_value = "experiments/paper.toml")]
    pub experiment: PathBuf,
    /// Simulated stands to average over.
    #[arg(long, default_value_t = 50)]
    pub trials: usize,
}

/// `incal bound`: the Cramer-Rao bound per cell and training data set, as a table.
pub fn bound(a: &BoundArgs) -> Result<()> {
    let plan = PlanBuilder::load(&a.experiment)?
        .trials(Some(a.trials))
        .build()?;
    let mut t = harness::table::Table::new(&[
        "cell",
        "data set",
        "tilt clean",
        "tilt noisy",
        "az clean",
        "az noisy",
    ]);
    let f = |v: Option<f64>| v.map_or("no finite bound".to_string(), |x| harness::stats::sig(x, 4));
    for c in &plan.cells {
        for b in harness::crlb::cell_bounds(&plan, c, plan.trials)? {
            t.push(vec![
                c.describe(),
                b.data.label().into(),
                f(b.inc_clean),
                f(b.inc_noisy),
                f(b.az_clean),
                f(b.az_noisy),
            ]);
        }
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "Expected mean |error| (deg) of an efficient calibration, averaged over {} simulated stands of {} (vector model, dip known, symmetric parameterisation; stand attitudes known, or the toolface free where the row says so):\n",
        plan.trials,
        a.experiment.display()
    )?;
    write!(out, "{}", t.to_markdown())?;
    Ok(())
}

/// `incal reproduce`: run the paper plan with trial 0 in detail, export the paper's tables.
pub fn reproduce(a: &ReproduceArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let plan = PlanBuilder::load(&a.experiment)?
        .trials(a.trials)
        .seed(a.seed)
        .build()?;
    if plan.cells.len() != 1 {
        bail!(
            "{}: reproduce runs a single scenario, this experiment has a [sweep] of {} cells: use `incal sweep`",
            a.experiment.display(),
            plan.cells.len()
        );
    }
    if a.out.join("cells").join("plan.json").exists() || a.out.join("summary.md").exists() {
        bail!(
            "{}: holds the output of `incal sweep`; reproduce would mix its files with it: choose another --out",
            a.out.display()
        );
    }
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let run = harness::run(
        &plan,
        &RunOptions {
            detail: vec![(0, 0)],
            progress: true,
            ..RunOptions::default()
        },
    )?;
    let rep = harness::reproduce::export(&plan, &a.out, &run)?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}", rep.one_trial_md)?;
    if let Some((m, n)) = rep.method_i_pg {
        writeln!(
            out,
            "Method I P_g, noisy-test tilt error mean over {n} trials: {} deg (paper 0.03927, ratio {:.2})",
            harness::stats::sig(m, 4),
            m / 0.03927
        )?;
    }
    writeln!(
        out,
        "wrote {}/{{{}}} ({} trials, {} threads) in {:.1} s",
        a.out.display(),
        rep.files.join(", "),
        plan.trials,
        run.threads,
        start.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// `incal sweep`: run the plan, resumable, and export its summaries and figures.
pub fn sweep(a: &SweepArgs) -> Result<()> {
    if a.plan || a.shard.is_some() {
        return sweep_sharded(a);
    }
    let start = std::time::Instant::now();
    let plan = PlanBuilder::load(&a.experiment)?
        .trials(a.trials)
        .seed(a.seed)
        .build()?;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&plan.name));
    let (run, exported) = run_sweep(&plan, &out, a.resume)?;
    let mut o = std::io::stdout().lock();
    writeln!(
        o,
        "wrote {}/{{trials.csv, summary.csv, summary.md, timings.csv}} and {} figures: {} cells x {} trials x {} rows ({} cells resumed), {} threads, {:.1} s",
        out.display(),
        exported.figures(),
        plan.cells.len(),
        plan.trials,
        plan.rows().len(),
        run.resumed(),
        run.loop_and_threads().1,
        start.elapsed().as_secs_f64()
    )?;
    if let harness::Exported::Shots(head) = &exported {
        o.write_all(crate::field_cmd::headline(&plan, head).as_bytes())?;
    }
    Ok(())
}

/// `incal simulate`.
pub fn simulate(a: &SimulateArgs) -> Result<()> {
    if let Some(out) = &a.out {
        formats::atomic::check_distinct(out, &[&a.experiment])?;
    }
    let exp = Plan::load(&a.experiment)?;
    let sim = Simulator::new(&exp.scenario)
        .with_context(|| format!("{}: [scenario]", a.experiment.display()))?;
    let (role, set) = (a.role, a.set);
    let n = a.positions.unwrap_or(match role {
        Role::Train => exp.scenario.train_positions,
        Role::Test => exp.scenario.test_positions,
    });
    if n == 0 {
        bail!("--positions must be at least 1");
    }
    if n > MAX_POSITIONS {
        bail!(
            "--positions {n} is more than the limit of {MAX_POSITIONS} (about 200 bytes per position in memory; a calibration stand has tens to hundreds)"
        );
    }
    let stand_ = sim.stand(set, role, n, a.seed, !a.noiseless)?;
    let rows: Vec<StandRow> = stand_
        .positions
        .iter()
        .map(|p| StandRow {
            g: p.g_raw,
            m: p.m_raw,
            temp_c: p.temp_c,
            inc_deg: p.inc_ref_deg,
            az_deg: p.az_ref_deg,
            tf_deg: Some(p.tf_ref_deg),
        })
        .collect();
    if let Some((pos, what)) = stand::check_rows(&rows) {
        bail!(
            "{}: the simulated position {pos} has {what}, which no stand file may hold: check the scenario's noise and error magnitudes (noise.sigma_g, noise.sigma_m, ...)",
            a.experiment.display()
        );
    }
    match &a.out {
        Some(path) => {
            stand::write(path, &rows).with_context(|| format!("writing {}", path.display()))?;
            note(&format!(
                "wrote {} {} {} positions (seed {}{}) to {}",
                rows.len(),
                set,
                role,
                a.seed,
                if a.noiseless { ", noiseless" } else { "" },
                path.display()
            ));
        }
        None => {
            let mut out = std::io::stdout().lock();
            out.write_all(stand::to_csv(&rows).as_bytes())?;
        }
    }
    Ok(())
}

fn load_calibration(path: &Path) -> Result<ParamsFile> {
    Ok(ParamsFile::load(path)?)
}

/// `incal angles`.
pub fn angles(a: &AnglesArgs) -> Result<()> {
    if is_shots_file(&a.data) {
        let Some(params) = &a.params else {
            anyhow::bail!(
                "{} is a shots file (it has a group column): give --params, a field parameter file from `incal calibrate-field`",
                a.data.display()
            );
        };
        return crate::field_cmd::angles_field(&crate::field_cmd::AnglesFieldArgs {
            shots: a.data.clone(),
            params: params.clone(),
            json: a.json,
        });
    }
    let rows = stand::read(&a.data)?;
    let mut records = Vec::new();
    let cal = match &a.params {
        Some(p) => Some(load_calibration(p)?.calibration),
        None => None,
    };
    let mut out = std::io::stdout().lock();
    let (mut e_inc, mut e_az, mut e_tf) = (Vec::new(), Vec::new(), Vec::new());
    let mut az_left_out = 0usize;
    if !a.summary && !a.json {
        writeln!(
            out,
            "{:>5} {:>10} {:>10} {:>10} {:>10} {:>10} {:>10}",
            "pos", "INC", "AZ", "TF", "dINC", "dAZ", "dTF"
        )?;
    }
    for (i, r) in rows.iter().enumerate() {
        let (inc, az, tf) = match &cal {
            None => {
                let inc = model::inclination(&r.g);
                let az = model::azimuth(&r.g, &r.m);
                (inc, Some(az), Some(model::toolface(&r.g)))
            }
            Some(c) => {
                let ang = c
                    .angles_at(&r.g, &r.m, r.temp_c)
                    .with_context(|| format!("{}: line {}", a.data.display(), i + 2))?;
                let tf = match c {
                    Calibration::Sensor(s) => {
                        let (acc, _) = s.sensors_at(r.temp_c, || format!("row {}", i + 1))?;
                        Some(model::toolface(&acc.correct(&r.g, "Kg")?))
                    }
                    Calibration::Rbf(_) => None,
                };
                (ang.inc, ang.az, tf)
            }
        };
        let inc_d = inc.to_degrees();
        let d_inc = inc_d - r.inc_deg;
        e_inc.push(d_inc);
        let az_d = az.map(f64::to_degrees);
        let d_az = az_d.map(|x| model::wrap_180_deg(x - r.az_deg));
        // one definition of the azimuth statistics everywhere: positions with a reference
        // INC below 9 deg (where the azimuth is undefined) are left out and counted
        if r.inc_deg < calib::method::AZIMUTH_MIN_INC_DEG {
            az_left_out += 1;
        } else if let Some(d) = d_az {
            e_az.push(d);
        }
        let tf_d = tf.map(|t| model::wrap_360_deg(t.to_degrees()));
        let d_tf = match (tf_d, r.tf_deg) {
            (Some(t), Some(t0)) => Some(model::wrap_180_deg(t - t0)),
            _ => None,
        };
        if let Some(d) = d_tf {
            e_tf.push(d);
        }
        if a.json {
            records.push(AngleRecord {
                row: i + 1,
                inc_deg: inc_d,
                az_deg: az_d.map(model::wrap_360_deg),
                tf_deg: tf_d,
            });
        } else if !a.summary {
            let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.5}"));
            writeln!(
                out,
                "{:>5} {:>10.5} {:>10} {:>10} {:>10.5} {:>10} {:>10}",
                i + 1,
                inc_d,
                f(az_d),
                f(tf_d),
                d_inc,
                f(d_az),
                f(d_tf)
            )?;
        }
    }
    if a.json {
        writeln!(out, "{}", serde_json::to_string_pretty(&records)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "\n{} positions from {}{}; errors against the recorded references, degrees (|error|; std with n - 1; azimuth and toolface wrapped to (-180, 180]){}",
        rows.len(),
        a.data.display(),
        a.params
            .as_ref()
            .map_or(" (raw outputs, uncorrected)".to_string(), |p| format!(
                ", corrected by {}",
                p.display()
            )),
        if az_left_out > 0 {
            format!("; {az_left_out} positions with INC < 9 deg left out of the azimuth")
        } else {
            String::new()
        }
    )?;
    print_stats_header(&mut out)?;
    for (name, v) in [
        ("inclination", &e_inc),
        ("azimuth", &e_az),
        ("toolface", &e_tf),
    ] {
        if let Some(s) = calib::ErrorStats::of_abs(v) {
            print_stats_row(&mut out, name, &s)?;
        }
    }
    Ok(())
}

fn print_stats_header(out: &mut impl Write) -> std::io::Result<()> {
    writeln!(
        out,
        "{:<12} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "", "mean", "std", "min", "max", "rms", "p95"
    )
}

fn print_stats_row(out: &mut impl Write, name: &str, s: &calib::ErrorStats) -> std::io::Result<()> {
    // the standard deviation (n - 1) of fewer than two values is undefined
    let std = if s.n < 2 {
        "-".to_string()
    } else {
        format!("{:.6}", s.std)
    };
    writeln!(
        out,
        "{:<12} {:>11.6} {:>11} {:>11.6} {:>11.6} {:>11.6} {:>11.6}  (n = {})",
        name, s.mean, std, s.min, s.max, s.rms, s.p95, s.n
    )
}

/// `incal calibrate --method field` on a shots file: the reference-free calibration of
/// `incal calibrate-field`, with the same flags.
fn calibrate_shots(a: &CalibrateArgs) -> Result<()> {
    let f = &a.method;
    if f.method != Some(calib::MethodKind::Field) {
        bail!(
            "{} is a shots file (a group column, no reference angles): only --method field calibrates without references (or use a stand CSV)",
            a.data.display()
        );
    }
    let Some(axis) = a.axis else {
        bail!(
            "{} is a shots file: give the body axis the device points along with --axis z|y|x",
            a.data.display()
        );
    };
    // the same key checks as on a stand (a setting of another method is an error)
    MethodPlan::from_flags(f).map_err(anyhow::Error::msg)?;
    if f.tol.is_some() || f.max_nfev.is_some() {
        bail!(
            "--tol and --max-nfev apply to the field method on stand files; on a shots file ({}) the refinement uses calibrate-field's settings",
            a.data.display()
        );
    }
    if f.group_tol_deg.is_some() || a.azimuth_data.is_some() {
        bail!(
            "--group-tol-deg and --azimuth-data apply to stand files; {} is a shots file (its groups are in its group column)",
            a.data.display()
        );
    }
    let args = crate::field_cmd::CalibrateFieldArgs {
        field: crate::field_cmd::FieldFlags {
            shots: a.data.clone(),
            axis,
            stage: f.stage.unwrap_or_default().into(),
            nonlinear: field::NonLinear::Off,
            dip_deg: f.known_dip.then_some(a.dip_deg),
            temperature: crate::field_cmd::TemperatureFlags {
                order: f.temperature.unwrap_or_default(),
                t0_c: None,
            },
        },
        out: a.out.clone(),
        accept_degenerate: a.accept_degenerate,
    };
    crate::field_cmd::calibrate_field(&args)
}

/// `incal calibrate`.
pub fn calibrate(a: &CalibrateArgs) -> Result<()> {
    if is_shots_file(&a.data) {
        return calibrate_shots(a);
    }
    if a.axis.is_some() {
        bail!(
            "--axis applies to shots files; {} is a stand CSV, whose probe axis is z",
            a.data.display()
        );
    }
    let mut inputs: Vec<&Path> = vec![&a.data];
    if let Some(p) = &a.azimuth_data {
        inputs.push(p);
    }
    formats::atomic::check_distinct(&a.out, &inputs)?;
    let rows = stand::read(&a.data)?;
    let tilt: Vec<model::Observation> = rows.iter().map(StandRow::observation).collect();
    let mut azimuth: Vec<model::Observation> = match &a.azimuth_data {
        Some(p) => stand::read(p)?.iter().map(StandRow::observation).collect(),
        None => tilt.clone(),
    };
    let plan = MethodPlan::from_flags(&a.method).map_err(anyhow::Error::msg)?;
    // the vector and field methods fit readings, not azimuths: near-vertical positions
    // are fine
    let uses_azimuth = plan.spec.fits_reference_azimuths();
    let mut notes = Vec::new();
    if uses_azimuth {
        let (kept, dropped) = calib::method::drop_near_vertical(&azimuth);
        if dropped > 0 {
            let src = a.azimuth_data.as_ref().unwrap_or(&a.data);
            if a.drop_near_vertical {
                notes.push(format!(
                    "dropped {dropped} of {} azimuth positions of {} with INC < 9 deg (--drop-near-vertical)",
                    azimuth.len(),
                    src.display()
                ));
                azimuth = kept;
            } else {
                bail!(
                    "{}: {dropped} of {} positions have INC < 9 deg, where the azimuth is ill-defined (paper 4.2 keeps INC > 9 deg): pass --drop-near-vertical to leave them out of the azimuth residuals, or give a separate --azimuth-data",
                    src.display(),
                    azimuth.len()
                );
            }
        }
    }
    let m = plan.spec.build(&Site {
        b: a.field_b,
        dip_deg: a.dip_deg,
        identify: true,
    })?;
    let data = FitData {
        tilt: &tilt,
        azimuth: &azimuth,
    };
    let mut fit = m
        .fit(&data)
        .with_context(|| format!("calibrating on {}", a.data.display()))?;
    fit.report.warnings.splice(0..0, notes);
    let file = ParamsFile::new(fit.calibration.clone(), fit.report.clone());
    file.save(&a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;
    let r = &fit.report;
    let (it, nfev, njev) = r.totals();
    let mut out = std::io::stdout().lock();
    // the positions the method used: one set for a tilt or azimuth objective
    let positions = match (plan.spec.objective(), &a.azimuth_data) {
        (Some(calib::Objective::Tilt), _) => format!("{} tilt positions", tilt.len()),
        (Some(calib::Objective::Azimuth), _) => format!("{} azimuth positions", azimuth.len()),
        (_, None) if azimuth.len() == tilt.len() => {
            format!("{} positions (tilt and azimuth)", tilt.len())
        }
        _ => format!("{} tilt + {} azimuth positions", tilt.len(), azimuth.len()),
    };
    writeln!(
        out,
        "{} ({}), {positions}",
        plan.label,
        if r.method == "rbf" {
            format!("input {}, design {}", r.objective, r.parameterisation)
        } else {
            format!(
                "{} objective, {} parameterisation",
                r.objective, r.parameterisation
            )
        },
    )?;
    writeln!(out, "start: {}", r.start)?;
    for s in &r.stages {
        if s.solver == "rbf" {
            // a linear solve of the output layer: no iterations or evaluations to count
            writeln!(
                out,
                "{}: {} (training mean square error {:.3e}, {:.2} ms)",
                s.stage,
                s.status,
                s.final_cost,
                s.time_s * 1e3
            )?;
        } else if s.iterations == 0 && s.njev == 0 {
            writeln!(out, "{}: {} ({:.2} ms)", s.stage, s.status, s.time_s * 1e3)?;
        } else {
            writeln!(
                out,
                "{}: {} ({} iterations, {} evaluations, {} Jacobians, cost {:.6e} -> {:.6e}, {:.2} ms)",
                s.stage,
                s.status,
                s.iterations,
                s.nfev,
                s.njev,
                s.initial_cost,
                s.final_cost,
                s.time_s * 1e3
            )?;
        }
    }
    let _ = (it, nfev, njev);
    if let Some(id) = &r.identifiability {
        writeln!(
            out,
            "identifiability: rank {} of {} parameters, condition {} (column-scaled Jacobian)",
            id.rank,
            id.n_params,
            id.condition
                .map_or("infinite".to_string(), |c| format!("{c:.3e}"))
        )?;
    }
    if let Some(e) = &r.equioscillation {
        writeln!(
            out,
            "equioscillation: {} active constraints, at least {} needed",
            e.active, e.required
        )?;
    }
    writeln!(out, "training errors, degrees:")?;
    print_stats_header(&mut out)?;
    if let Some(s) = &r.train_inclination {
        print_stats_row(&mut out, "inclination", s)?;
    }
    if let Some(s) = &r.train_azimuth {
        print_stats_row(&mut out, "azimuth", s)?;
    }
    for w in &r.warnings {
        writeln!(out, "note: {w}")?;
    }
    writeln!(out, "wrote {}", a.out.display())?;
    if a.accept_degenerate {
        return Ok(());
    }
    if !r.success() {
        return Err(FitRejected(format!(
            "the fit did not converge or is not determined ({}); {} was written: pass --accept-degenerate to accept it with exit status 0",
            r.status_line(),
            a.out.display()
        ))
        .into());
    }
    if let Some(id) = &r.identifiability {
        let objective = plan
            .spec
            .objective()
            .map_or_else(|| plan.spec.kind().to_string(), |o| o.to_string());
        if let Some(g) = plan.spec.known_gauges()
            && id.rank + g < id.n_params
        {
            return Err(FitRejected(format!(
                "the data determine only {} of the {} parameters, {} short of the {g} direction(s) the {objective} objective never sees: the stand does not determine this calibration (see the identifiability report above); {} was written: pass --accept-degenerate to accept it with exit status 0",
                id.rank,
                id.n_params,
                id.n_params - id.rank - g,
                a.out.display()
            ))
            .into());
        }
    }
    Ok(())
}

/// `incal evaluate`.
pub fn evaluate(a: &EvaluateArgs) -> Result<()> {
    let file = load_calibration(&a.params)?;
    let rows = stand::read(&a.data)?;
    let obs: Vec<model::Observation> = rows.iter().map(StandRow::observation).collect();
    let (az_obs, dropped) = calib::method::drop_near_vertical(&obs);
    let ev = file
        .calibration
        .evaluate(&obs, &az_obs)
        .with_context(|| format!("evaluating on {}", a.data.display()))?;
    for (what, errs, set) in [
        ("inclination", &ev.inc_errors_deg, &obs),
        ("azimuth", &ev.az_errors_deg, &az_obs),
    ] {
        if let Some(i) = errs.iter().position(|e| !e.is_finite()) {
            let line = obs.iter().position(|o| *o == set[i]).map_or(0, |k| k + 2);
            bail!(
                "{}: line {line}: the corrected {what} is not a finite number (the reading is outside what {} can correct)",
                a.data.display(),
                a.params.display()
            );
        }
    }
    let mut out = std::io::stdout().lock();
    if a.json {
        // one JSON shape for error statistics everywhere: calib's ErrorStats, as in fits.json
        let stats = |s: &Option<calib::ErrorStats>| {
            serde_json::to_value(s).unwrap_or(serde_json::Value::Null)
        };
        let v = serde_json::json!({
            "inclination": stats(&ev.inclination),
            "azimuth": stats(&ev.azimuth),
            "azimuth_unwrapped": stats(&ev.azimuth_unwrapped),
            "positions": rows.len(),
            "azimuth_positions": if file.calibration.has_azimuth() { az_obs.len() } else { 0 },
        });
        writeln!(out, "{}", serde_json::to_string_pretty(&v)?)?;
        return Ok(());
    }
    writeln!(
        out,
        "{} on {} ({} positions{}), |error| in degrees (std with n - 1; azimuth wrapped to (-180, 180])",
        a.params.display(),
        a.data.display(),
        rows.len(),
        if dropped > 0 && file.calibration.has_azimuth() {
            format!("; {dropped} with INC < 9 deg left out of the azimuth")
        } else {
            String::new()
        }
    )?;
    print_stats_header(&mut out)?;
    if let Some(s) = &ev.inclination {
        print_stats_row(&mut out, "inclination", s)?;
    }
    if let Some(s) = &ev.azimuth {
        print_stats_row(&mut out, "azimuth", s)?;
    }
    if !file.calibration.has_azimuth() {
        writeln!(out, "(a tilt-only calibration gives no azimuth)")?;
    }
    Ok(())
}

fn parse_shard_id(s: &str) -> std::result::Result<harness::shard::ShardId, String> {
    s.parse().map_err(|e: harness::shard::Error| e.to_string())
}

/// `incal sweep --shard K/N` (one shard into its folder) and `incal sweep --plan` (how many
/// shards a target duration needs).
pub fn sweep_sharded(a: &SweepArgs) -> Result<()> {
    use harness::shard::{self, CostModel};
    let start = std::time::Instant::now();
    let text = std::fs::read_to_string(&a.experiment)
        .with_context(|| format!("reading {}", a.experiment.display()))?;
    let plan = PlanBuilder::from_toml(&text, &a.experiment.display().to_string())?
        .trials(a.trials)
        .seed(a.seed)
        .build()?;
    let mut out = std::io::stdout().lock();
    let Some(id) = a.shard else {
        if !(a.target_minutes.is_finite() && a.target_minutes > 0.0) {
            bail!(
                "--target-minutes {}: expected a positive number of minutes",
                a.target_minutes
            );
        }
        let measured = CostModel::measure(&plan, 3)?;
        let n = shard::shards_needed(
            &plan,
            &measured,
            a.target_minutes * 60.0,
            a.cores_per_shard as usize,
        );
        let mut t = harness::table::Table::new(&["method", "ms per trial (mean over cells)"]);
        let n_c = plan.cells.len().max(1) as f64;
        for (m, label) in plan.rows().iter().enumerate() {
            let us: u64 = measured.fit.iter().map(|f| f[m]).sum();
            t.push(vec![
                label.clone(),
                harness::stats::sig(us as f64 / n_c / 1e3, 3),
            ]);
        }
        let over: u64 = measured.overhead.iter().sum();
        t.push(vec![
            "simulate + evaluate".into(),
            harness::stats::sig(over as f64 / n_c / 1e3, 3),
        ]);
        let core_s = measured.total(&plan) as f64 / 1e6;
        let split = shard::partition(&plan, &CostModel::table(&plan), n)?;
        writeln!(
            out,
            "Per-trial cost ({}):\n\n{}\n{} cells x {} trials: {} core-seconds in all; {} shard(s) of at most {} min on {} core(s) each (the default split's longest shard is {:.3}x the mean under these costs).\nshards: {n}",
            measured.source,
            t.to_markdown(),
            plan.cells.len(),
            plan.trials,
            harness::stats::sig(core_s, 3),
            n,
            a.target_minutes,
            a.cores_per_shard,
            shard::imbalance(&split, &measured),
        )?;
        return Ok(());
    };
    let model = match &a.costs {
        Some(p) => CostModel::from_timings(&plan, p)?,
        None => CostModel::table(&plan),
    };
    let dir = a.out.clone().unwrap_or_else(|| {
        PathBuf::from("results").join(format!(
            "sweep-{}.shard-{}-of-{}",
            plan.name, id.index, id.count
        ))
    });
    let rep = shard::run_shard(
        &plan,
        &dir,
        &shard::ShardRun {
            experiment_toml: &text,
            id,
            model: &model,
            resume: a.resume,
            progress: true,
        },
    )?;
    for p in &rep.damaged {
        note(&format!(
            "note: {} did not match this shard or its checksum: recomputed",
            p.display()
        ));
    }
    let pieces: Vec<String> = rep
        .manifest
        .pieces
        .iter()
        .map(|p| p.piece.to_string())
        .collect();
    writeln!(
        out,
        "wrote {}/{{records.csv, shard.json}}: shard {id} of `{}` ({}; {} records, {} pieces resumed), {} threads, {:.1} s",
        dir.display(),
        plan.name,
        pieces.join(", "),
        rep.manifest.records,
        rep.resumed,
        rep.threads,
        start.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// Arguments of `incal merge`.
#[derive(Args, Debug, Clone)]
pub struct MergeArgs {
    /// The shard folders (`incal sweep EXP --shard K/N --out DIR`), in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder (default: results/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// `incal merge`: check that the shards are one plan's and cover every trial once, then
/// write what `incal sweep` of the whole plan writes.
pub fn merge(a: &MergeArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let merged = harness::shard::merge(&a.shards)?;
    let plan = &merged.plan;
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&plan.name));
    check_output_folder(&out, &plan.name)?;
    let rep = harness::export_any(plan, &out, &merged.run)?;
    writeln!(
        std::io::stdout().lock(),
        "merged {} shards into {}/{{trials.csv, summary.csv, summary.md, timings.csv}} and {} figures: {} cells x {} trials x {} rows, {:.1} s",
        merged.shards.len(),
        out.display(),
        rep.figures(),
        plan.cells.len(),
        plan.trials,
        plan.rows().len(),
        start.elapsed().as_secs_f64()
    )?;
    Ok(())
}

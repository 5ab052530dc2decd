//! The reference-free field calibration commands: `simulate-shots`, `calibrate-field`,
//! `loo`, `angles-field` and the Monte-Carlo experiment `field`.

use anyhow::{Context, Result, bail};
use calib::identify::{
    FieldIdentifiability as Identifiability, field_identifiability as identifiability,
};
use clap::Args;
use field::{FieldCalibration, NonLinear, Options, Stage};
use harness::Plan;
use harness::shots as hf;
use model::{BodyAxis, Shot, TemperatureModel, TemperatureOrder};
use nalgebra::Vector3;
use std::path::{Path, PathBuf};

/// The format tag of a field parameter file.
pub const FORMAT: &str = formats::field_params::FORMAT;

fn parse_axis(s: &str) -> std::result::Result<BodyAxis, String> {
    s.parse::<BodyAxis>().map_err(|e| e.to_string())
}

fn parse_temperature(s: &str) -> std::result::Result<TemperatureOrder, String> {
    s.parse::<TemperatureOrder>().map_err(|e| e.to_string())
}

/// The temperature terms of a field calibration.
#[derive(Args, Debug, Clone, Default)]
pub struct TemperatureFlags {
    /// Temperature terms of each sensor, fitted in the joint refinement: none, linear
    /// (per axis a scale and an offset slope) or quadratic (and their curvatures). Every
    /// shot needs its temp_c.
    #[arg(long = "temperature", default_value = "none", value_parser = parse_temperature)]
    pub order: TemperatureOrder,
    /// The reference temperature T0 of the terms, degC (default: the mean of the shots').
    #[arg(long = "t0-c", allow_negative_numbers = true)]
    pub t0_c: Option<f64>,
}

/// Arguments of `incal simulate-shots`.
#[derive(Args, Debug)]
pub struct SimulateShotsArgs {
    /// Field experiment file: its [scenario] is the device, its [shots] the layout.
    #[arg(long, default_value = "experiments/field.toml")]
    pub experiment: PathBuf,
    /// Seed: the same seed gives the same device and shots (the device of the same seed's
    /// stand in `incal simulate`).
    #[arg(long, default_value_t = 7)]
    pub seed: u64,
    /// No sensor noise: the clean twin of the same seed (same device, same attitudes).
    #[arg(long)]
    pub noiseless: bool,
    /// Output shots CSV (default: standard output).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments shared by the commands that calibrate.
#[derive(Args, Debug, Clone)]
pub struct FieldFlags {
    /// Shots CSV: gx,gy,gz,mx,my,mz,group (-1 = free shot), optional temp_c.
    #[arg(long)]
    pub shots: PathBuf,
    /// The body axis the device points along: z (probe), y (DistoX, SAP) or x.
    #[arg(long, value_parser = parse_axis)]
    pub axis: BodyAxis,
    /// How far to go: ellipsoid, aligned or joint.
    #[arg(long, default_value = "joint", value_parser = hf::parse_stage)]
    pub stage: Stage,
    /// Non-linear terms (joint stage): off, 1 or 2 (odd orders), or auto: no terms or
    /// one family (odd, Gaussian radial-basis, quadratic accelerometer) with its
    /// shrinkage, and the loss (least squares or Cauchy), chosen from the shots alone.
    #[arg(long, default_value = "off", value_parser = hf::parse_nonlinear)]
    pub nonlinear: NonLinear,
    /// The dip, degrees, when known (default: estimated).
    #[arg(long, allow_negative_numbers = true)]
    pub dip_deg: Option<f64>,
    /// Temperature terms.
    #[command(flatten)]
    pub temperature: TemperatureFlags,
}

impl FieldFlags {
    fn options(&self) -> Result<Options> {
        if self.nonlinear != NonLinear::Off && self.stage != Stage::Joint {
            bail!(
                "--nonlinear {} needs --stage joint (non-linear terms are fitted in the joint refinement)",
                hf::nonlinear_name(self.nonlinear)
            );
        }
        let t = &self.temperature;
        if t.order.is_some() && self.stage != Stage::Joint {
            bail!(
                "--temperature {} needs --stage joint (temperature terms are fitted in the joint refinement)",
                t.order
            );
        }
        if t.t0_c.is_some() && !t.order.is_some() {
            bail!(
                "--t0-c is the reference of temperature terms: give --temperature linear|quadratic too"
            );
        }
        let mut o = Options::default()
            .stage(self.stage)
            .nonlinear(self.nonlinear)
            .temperature(t.order)
            .t0_c(t.t0_c);
        o.dip_deg = self.dip_deg;
        Ok(o)
    }
}

/// Arguments of `incal calibrate-field`.
#[derive(Args, Debug)]
pub struct CalibrateFieldArgs {
    /// Shots and settings.
    #[command(flatten)]
    pub field: FieldFlags,
    /// Output parameter file (JSON, `incal-field/1`).
    #[arg(long)]
    pub out: PathBuf,
    /// Exit 0 even when the joint refinement did not converge (by default such a
    /// calibration is written and the exit status is 2).
    #[arg(long)]
    pub accept_degenerate: bool,
}

/// Arguments of `incal loo`.
#[derive(Args, Debug)]
pub struct LooArgs {
    /// Shots and settings.
    #[command(flatten)]
    pub field: FieldFlags,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Exit 0 even when the full-data calibration or a fold's refit did not converge (by
    /// default the figures are printed and the exit status is 2).
    #[arg(long)]
    pub accept_degenerate: bool,
}

/// Arguments of `incal angles-field`.
#[derive(Args, Debug)]
pub struct AnglesFieldArgs {
    /// Shots CSV.
    #[arg(long)]
    pub shots: PathBuf,
    /// Field parameter file from `incal calibrate-field`.
    #[arg(long)]
    pub params: PathBuf,
    /// Print a JSON array (one record per input row, input order); default: a table.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `incal field`.
#[derive(Args, Debug)]
pub struct FieldArgs {
    /// Field experiment file.
    #[arg(long, default_value = "experiments/field.toml")]
    pub experiment: PathBuf,
    /// Output folder (default: results/NAME).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Keep the cells an earlier run of the same plan finished.
    #[arg(long)]
    pub resume: bool,
}

fn read_shots(path: &Path) -> Result<Vec<Shot>> {
    formats::shots::read(path).with_context(|| "reading the shots")
}

fn write_out(out: Option<&Path>, text: &str) -> Result<()> {
    match out {
        Some(p) => formats::atomic::write(p, text.as_bytes())
            .with_context(|| format!("writing {}", p.display())),
        None => crate::common::print(text),
    }
}

/// `incal simulate-shots`.
pub fn simulate_shots(a: &SimulateShotsArgs) -> Result<()> {
    if let Some(out) = &a.out {
        formats::atomic::check_distinct(out, &[&a.experiment])?;
    }
    let plan = Plan::load(&a.experiment)?;
    let Some(sp) = plan.shots() else {
        anyhow::bail!(
            "{}: not a shots experiment (it has no [shots] table)",
            a.experiment.display()
        );
    };
    let mut scenario = plan.scenario.clone();
    if a.noiseless {
        scenario.noise.sigma_g = 0.0;
        scenario.noise.sigma_m = 0.0;
        scenario.quantisation = None;
    }
    let shots = scenario
        .shots(&sp.pattern, a.seed)
        .with_context(|| format!("{}: simulating the shots", a.experiment.display()))?;
    write_out(a.out.as_deref(), &formats::shots::to_csv(&shots.shots))?;
    if a.out.is_some() {
        let mis = shots
            .pointing
            .angle(&shots.pointing_axis.unit())
            .to_degrees();
        crate::common::print(&format!(
            "{} shots ({} free, {} groups x {}), pointing axis {} (truly {:.3} deg off it), seed {}{}\n",
            shots.len(),
            sp.pattern.free,
            sp.pattern.groups,
            sp.pattern.per_group,
            shots.pointing_axis,
            mis,
            a.seed,
            if a.noiseless { ", noiseless" } else { "" }
        ))?;
    }
    Ok(())
}

/// `linear terms, T0 = 84.6 degC (mean of the shots)` and the coefficients, for the text
/// outputs.
fn temperature_text(t: &TemperatureModel, t0_given: bool) -> String {
    let v = |x: &Vector3<f64>| format!("[{:+.3e}, {:+.3e}, {:+.3e}]", x.x, x.y, x.z);
    let mut o = format!(
        "temperature: {} terms, T0 = {:.2} degC ({})\n",
        t.order,
        t.t0_c,
        if t0_given {
            "given"
        } else {
            "mean of the shots"
        }
    );
    for (name, c) in [("acc", &t.coefficients.acc), ("mag", &t.coefficients.mag)] {
        o += &format!(
            "  {name}: scale s1 {} 1/degC, offset o1 {} raw/degC\n",
            v(&c.s1),
            v(&c.o1)
        );
        if t.order == TemperatureOrder::Quadratic {
            o += &format!(
                "  {name}: scale s2 {} 1/degC^2, offset o2 {} raw/degC^2\n",
                v(&c.s2),
                v(&c.o2)
            );
        }
    }
    o
}

/// `incal calibrate-field`.
pub fn calibrate_field(a: &CalibrateFieldArgs) -> Result<()> {
    let f = &a.field;
    formats::atomic::check_distinct(&a.out, &[&f.shots])?;
    let opts = f.options()?;
    let shots = read_shots(&f.shots)?;
    warn_duplicates(&f.shots, &field::duplicates(&shots));
    let cal = field::calibrate(&shots, f.axis, &opts)
        .with_context(|| format!("{}: field calibration", f.shots.display()))?;
    let ev = field::evaluate(&cal, &shots)?;
    let id = identifiability(&cal.jacobian_physical())?;
    calib::field_file::save(&cal, &shots, f.dip_deg.is_some(), &a.out)
        .with_context(|| format!("writing {}", a.out.display()))?;

    let mut o = String::new();
    o += &format!(
        "{} shots ({} grouped), axis {}, stage {}\n",
        shots.len(),
        shots.iter().filter(|s| s.group.is_some()).count(),
        f.axis,
        hf::stage_name(cal.stage)
    );
    o += &selection_text(&cal);
    match &cal.solve {
        Some(s) => {
            o += &format!(
                "solve: {} ({}) after {} iterations, {} evaluations; cost {:.3e} -> {:.3e}, optimality {:.1e}; {} residuals, {} parameters\n",
                if s.converged {
                    "converged"
                } else {
                    "NOT converged"
                },
                s.status,
                s.iterations,
                s.nfev,
                s.initial_cost,
                s.cost,
                s.optimality,
                s.rows,
                s.params
            )
        }
        None => o += "solve: none (closed-form stages only)\n",
    }
    o += &format!(
        "dip {:.3} deg ({}), pointing axis {:.3} deg off {}, sensors rotated {:.3} deg against each other\n",
        cal.dip_deg,
        if f.dip_deg.is_some() {
            "given"
        } else {
            "estimated"
        },
        cal.axis_misalignment_deg(),
        f.axis,
        cal.inter_sensor_rotation().1
    );
    if let Some(t) = &cal.temperature {
        o += &temperature_text(t, f.temperature.t0_c.is_some());
    }
    o += &format!(
        "uniformity: magnitude {:.2e} (mean ||g|-1| + ||m|-1|), dip std {:.4} deg\n",
        ev.magnitude_uniformity, ev.dip_std_deg
    );
    o += &format!(
        "group spread (in-sample): mean {:.4} deg, max {:.4} deg\n",
        ev.group_spread_deg, ev.group_spread_max_deg
    );
    for g in &ev.groups {
        o += &format!("  {}\n", serde_json::to_string(g)?);
    }
    o += &identifiability_text(&id, cal.temperature.is_some());
    o += &format!("wrote {}\n", a.out.display());
    crate::common::print(&o)?;
    if let Some(s) = &cal.solve
        && !s.converged
        && !a.accept_degenerate
    {
        return Err(crate::common::FitRejected(format!(
            "the joint refinement did not converge ({}); {} was written: pass --accept-degenerate to accept it with exit status 0",
            s.status,
            a.out.display()
        ))
        .into());
    }
    Ok(())
}

/// The model and, with `--nonlinear auto`, how it was chosen from the shots.
fn selection_text(cal: &FieldCalibration) -> String {
    let loss = match cal.loss() {
        field::FitLoss::Cauchy => "Cauchy loss",
        _ => "least squares",
    };
    let Some(s) = &cal.selection else {
        return format!("model: {} ({loss})\n", cal.candidate);
    };
    let mut o = format!(
        "model chosen from these shots alone: {} ({loss}); noise {:.2e} per component of a unit field\n",
        s.chosen, s.sigma
    );
    for b in &s.bases {
        o += &format!(
            "  base {}: one-step LOO {:.4} +- {:.4} deg\n",
            b.loss, b.loo_deg, b.se_deg
        );
    }
    o += &format!(
        "  terms must beat the linear model by {:.2} standard errors of the paired differences; then the simplest within one standard error of the best ({:.4} + {:.4} deg)\n",
        s.z,
        s.best_deg,
        s.bar_deg - s.best_deg
    );
    for c in &s.scores {
        match &c.failed {
            Some(e) => o += &format!("  {}: fit failed: {e}\n", c.candidate),
            None => {
                o += &format!(
                    "  {}: one-step LOO {:.4} +- {:.4} deg, edf {:.1}",
                    c.candidate, c.loo_deg, c.se_deg, c.edf
                );
                if !c.candidate.is_linear() {
                    o += &format!(
                        ", gain {:+.4} +- {:.4}{}",
                        c.gain_deg,
                        c.gain_se_deg,
                        if c.significant { " (significant)" } else { "" }
                    );
                }
                o += "\n";
            }
        }
    }
    o
}

fn identifiability_text(id: &Identifiability, temperature: bool) -> String {
    let sv: Vec<String> = id
        .singular_values
        .iter()
        .map(|s| format!("{s:.3e}"))
        .collect();
    let mut o = format!(
        "identifiability (physical parameters, over-complete): rank {} of {}, condition {:.3e}\n  singular values: {}\n",
        id.rank,
        id.params,
        id.condition,
        sv.join(" ")
    );
    if id.null_directions.is_empty() {
        o += "  no null directions\n";
    } else {
        o += &format!(
            "  {} null direction(s) (not determined by these shots; on the usual layout 4: a common rotation of the body frame (3) and the roll about the pointing axis (1)):\n",
            id.null_directions.len()
        );
        if temperature {
            o += "  with temperature terms the scale terms are diagonal in the body frame, which ties the common rotation weakly: expect 1 null direction (the roll) and 3 small singular values\n";
        }
        for (i, d) in id.null_directions.iter().enumerate() {
            let c: Vec<String> = d
                .components
                .iter()
                .map(|(n, x)| format!("{x:+.2} {n}"))
                .collect();
            o += &format!(
                "  null {}: {} (relative singular value {:.1e})\n",
                i + 1,
                c.join(", "),
                d.relative_singular_value
            );
        }
    }
    o
}

/// `incal loo`.
pub fn loo(a: &LooArgs) -> Result<()> {
    let f = &a.field;
    let opts = f.options()?;
    let shots = read_shots(&f.shots)?;
    let l = match field::loo(&shots, f.axis, &opts) {
        Ok(l) => l,
        // every fold failed: a result, like a fit that did not converge, not bad input
        Err(e @ field::Error::NoScoredFold { .. }) if !a.accept_degenerate => {
            return Err(crate::common::FitRejected(format!(
                "{}: leave-one-out: {e}",
                f.shots.display()
            ))
            .into());
        }
        Err(e) => {
            return Err(
                anyhow::Error::new(e).context(format!("{}: leave-one-out", f.shots.display()))
            );
        }
    };
    warn_duplicates(&f.shots, &l.duplicates);
    // The full-data calibration with the same options (with `auto`, its own selection).
    let cal = field::calibrate(&shots, f.axis, &opts)
        .with_context(|| format!("{}: field calibration", f.shots.display()))?;
    let ev = field::evaluate(&cal, &shots)?;
    if a.json {
        let v = serde_json::json!({
            "shots": shots.len(),
            "grouped": l.shots.len(),
            "axis": f.axis.to_string(),
            "stage": hf::stage_name(f.stage),
            "order": l.order,
            "nested": l.nested.is_some(),
            "model": cal.candidate.to_string(),
            "per_fold_model": l.nested.as_ref().map(|n| n.per_fold.iter().map(|p| format!("{} ({})", p.chosen, p.loss)).collect::<Vec<_>>()),
            "temperature": f.temperature.order.name(),
            "t0_c": cal.temperature.as_ref().map(|t| t.t0_c),
            "loo_mean_deg": l.accuracy_deg,
            "loo_rms_deg": l.rms_deg,
            "loo_max_deg": l.max_deg,
            "unconverged_refits": l.unconverged,
            "failed_folds": l.failed(),
            "no_reference_folds": l.no_reference,
            "duplicates": &l.duplicates,
            "group_spread_deg": ev.group_spread_deg,
            "group_spread_max_deg": ev.group_spread_max_deg,
            "magnitude_uniformity": ev.magnitude_uniformity,
            "dip_mean_deg": ev.dip_mean_deg,
            "dip_std_deg": ev.dip_std_deg,
            "per_shot": &l.shots,
        });
        crate::common::print(&(serde_json::to_string_pretty(&v)? + "\n"))?;
        return loo_status(a, &cal, &l);
    }
    let mut o = match &l.nested {
        Some(n) => format!(
            "nested leave-one-out over {} grouped shots (axis {}): each fold chooses its terms and loss from its {} training shots alone, as calibrate-field --nonlinear auto does; {} of {} folds chose non-linear terms\n",
            l.shots.len(),
            f.axis,
            shots.len() - 1,
            n.nonlinear_folds,
            n.per_fold.len()
        ),
        None => format!(
            "leave-one-out over {} grouped shots (axis {}, stage {}{}):\n",
            l.shots.len(),
            f.axis,
            hf::stage_name(f.stage),
            if l.order > 0 {
                format!(", non-linear order {}", l.order)
            } else {
                String::new()
            }
        ),
    } + &cal.temperature.as_ref().map_or(String::new(), |t| {
        format!(
            "  refitted with {} temperature terms at T0 = {:.2} degC\n",
            t.order, t.t0_c
        )
    });
    o += &format!(
        "  accuracy: mean {:.4} deg, rms {:.4} deg, max {:.4} deg\n",
        l.accuracy_deg, l.rms_deg, l.max_deg
    );
    if l.unconverged > 0 {
        o += &format!(
            "  failed: {} fold(s) whose refit stopped by the evaluation budget, left out of the statistics\n",
            l.unconverged
        );
    }
    if l.no_reference > 0 {
        o += &format!(
            "  failed: {} fold(s) whose group holds only copies of the held-out shot, left out of the statistics\n",
            l.no_reference
        );
    }
    if let Some(n) = &l.nested {
        for p in &n.per_fold {
            o += &format!(
                "  fold {:2} (group {}): {:.4} deg, {} ({})\n",
                p.index, p.group, p.error_deg, p.chosen, p.loss
            );
        }
    }
    o += &format!("full data: {}", selection_text(&cal));
    o += &format!(
        "in-sample: group spread mean {:.4} deg (max {:.4}), magnitude uniformity {:.2e}, dip {:.3} deg (std {:.4})\n",
        ev.group_spread_deg,
        ev.group_spread_max_deg,
        ev.magnitude_uniformity,
        ev.dip_mean_deg,
        ev.dip_std_deg
    );
    crate::common::print(&o)?;
    loo_status(a, &cal, &l)
}

/// A warning on stderr for shots with identical readings (a shot written twice, a logger
/// that repeated a sample): they weigh double in a fit and would vouch for each other in a
/// leave-one-out (which leaves a held-out shot's duplicates out of its fold).
fn warn_duplicates(file: &Path, sets: &[Vec<usize>]) {
    if sets.is_empty() {
        return;
    }
    let lines: Vec<String> = sets
        .iter()
        .take(5)
        .map(|s| {
            let l: Vec<String> = s.iter().map(|i| (i + 1).to_string()).collect();
            format!("shots {}", l.join(", "))
        })
        .collect();
    crate::common::note(&format!(
        "warning: {}: {} set(s) of shots with identical readings ({}{}; numbered from 1 in file order): each counts as separate evidence in the fit; the leave-one-out leaves a held-out shot's duplicates out of its fold",
        file.display(),
        sets.len(),
        lines.join("; "),
        if sets.len() > 5 { "; ..." } else { "" }
    ));
}

/// Exit status 2 ([`crate::common::FitRejected`]) for a leave-one-out whose full-data
/// calibration or any fold's refit did not converge, unless accepted.
fn loo_status(a: &LooArgs, cal: &FieldCalibration, l: &field::LooReport) -> Result<()> {
    if a.accept_degenerate {
        return Ok(());
    }
    if let Some(s) = &cal.solve
        && !s.converged
    {
        return Err(crate::common::FitRejected(format!(
            "the full-data joint refinement did not converge ({}): the figures above are not those of a calibration; pass --accept-degenerate to accept them with exit status 0",
            s.status
        ))
        .into());
    }
    if l.unconverged > 0 {
        return Err(crate::common::FitRejected(format!(
            "{} of {} leave-one-out refits did not converge (failed folds, left out of the statistics); pass --accept-degenerate to accept the figures with exit status 0",
            l.unconverged,
            l.shots.len()
        ))
        .into());
    }
    Ok(())
}

/// `incal angles-field`.
pub fn angles_field(a: &AnglesFieldArgs) -> Result<()> {
    let shots = read_shots(&a.shots)?;
    let ptr = calib::field_file::FieldPointer::load(&a.params)?;
    let rows = shots
        .iter()
        .enumerate()
        .map(|(i, s)| ptr.pointing(i, s))
        .collect::<std::result::Result<Vec<_>, _>>()
        .with_context(|| a.shots.display().to_string())?;
    let mut o = String::new();
    if a.json {
        o = serde_json::to_string_pretty(&rows)? + "\n";
    } else {
        o += "row,group,inc_deg,az_deg,tf_deg\n";
        for (i, (p, s)) in rows.iter().zip(&shots).enumerate() {
            o += &format!(
                "{},{},{:.4},{:.4},{:.4}\n",
                i + 1,
                s.group.map_or(-1, i64::from),
                p.inc_deg,
                p.az_deg,
                p.tf_deg
            );
        }
    }
    crate::common::print(&o)?;
    Ok(())
}

/// `incal field`: a shots experiment run as `incal sweep` runs it (the same resume state,
/// files and timings), with its headline figures.
pub fn field(a: &FieldArgs) -> Result<()> {
    let start = std::time::Instant::now();
    let plan = Plan::load(&a.experiment)?;
    if plan.shots().is_none() {
        anyhow::bail!(
            "{}: not a shots experiment (it has no [shots] table): run it with `incal sweep`",
            a.experiment.display()
        );
    }
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&plan.name));
    let (run, exported) = crate::common::run_sweep(&plan, &out, a.resume)?;
    let harness::Exported::Shots(head) = &exported else {
        anyhow::bail!("internal: a shots plan exported as a stand sweep");
    };
    let (_, threads) = run.loop_and_threads();
    let mut o = format!(
        "{}: {} cell(s) x {} trials in {:.1} s on {} threads\n",
        plan.name,
        plan.cells.len(),
        plan.trials,
        start.elapsed().as_secs_f64(),
        threads
    );
    o += &headline(&plan, head);
    for f in &head.files {
        o += &format!("wrote {}\n", out.join(f).display());
    }
    crate::common::print(&o)?;
    Ok(())
}

/// The headline figures of a shots experiment, one line per cell.
pub fn headline(plan: &Plan, head: &hf::Headline) -> String {
    let iv = |i: &Option<harness::stats::Interval>| {
        i.map_or("-".to_string(), |i| {
            format!("{:.3} [{:.3}, {:.3}]", i.value, i.lo, i.hi)
        })
    };
    let mut o = format!(
        "joint converged: {} of {} trials\n",
        head.joint_converged.0, head.joint_converged.1
    );
    for (c, cell) in plan.cells.iter().enumerate() {
        o += &format!(
            "{}: joint / floor {}, ellipsoid-only / joint {}\n",
            cell.describe(),
            iv(&head.joint_over_floor[c]),
            iv(&head.ellipsoid_over_joint[c])
        );
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;
    use simulator::{Drift, Scenario, ShotsPattern, Temperature};

    /// Shots of the field experiment's device with a large drift over 20-150 degC.
    fn drifting_shots(seed: u64) -> Vec<Shot> {
        let d = Drift {
            bias_per_c: [3e-5, -3e-5, 1.5e-5],
            scale_ppm_per_c: [300.0, -240.0, 180.0],
        };
        let sc = Scenario {
            temperature: Some(Temperature {
                range_c: [20.0, 150.0],
                reference_c: 20.0,
                acc: d,
                mag: d,
                ..Temperature::default()
            }),
            ..Scenario::field_mems()
        };
        sc.shots(&ShotsPattern::field_mems(), seed).unwrap().shots
    }

    #[test]
    fn temperature_terms_round_trip_through_the_parameter_file() {
        let shots = drifting_shots(5);
        for order in [TemperatureOrder::Linear, TemperatureOrder::Quadratic] {
            let opts = Options::default().temperature(order);
            let cal = field::calibrate(&shots, BodyAxis::Z, &opts).unwrap();
            let doc = calib::field_file::document(&cal, &shots, false).unwrap();
            let path = Path::new("p.json");
            let text = formats::field_params::to_json(&doc, path).unwrap();
            // T0 and the coefficients with their units in the keys.
            let v: serde_json::Value = serde_json::from_str(&text).unwrap();
            let t = &v["temperature"];
            let want = cal.temperature.unwrap();
            assert_eq!(t["t0_c"].as_f64().unwrap(), want.t0_c);
            for (s, c) in [
                ("acc", &want.coefficients.acc),
                ("mag", &want.coefficients.mag),
            ] {
                let k1: Vec<f64> = serde_json::from_value(t[s]["k1_per_c"].clone()).unwrap();
                let o1: Vec<f64> = serde_json::from_value(t[s]["o1_per_c"].clone()).unwrap();
                // serde_json writes the shortest round-trip form of each float.
                assert_eq!(k1, c.s1.as_slice());
                assert_eq!(o1, c.o1.as_slice());
                let quad = order == TemperatureOrder::Quadratic;
                assert_eq!(t[s]["k2_per_c2"].is_array(), quad);
                assert_eq!(t[s]["o2_per_c2"].is_array(), quad);
            }
            // Read back, the angles are the library's at each shot's temperature (1e-9 deg:
            // the same arithmetic in a different order).
            let back = formats::field_params::parse(text.as_bytes(), path).unwrap();
            assert_eq!(back, doc);
            let ptr = calib::field_file::FieldPointer::new(&back).unwrap();
            for (i, (s, w)) in shots.iter().zip(cal.angles(&shots).unwrap()).enumerate() {
                let p = ptr.pointing(i, s).unwrap();
                assert!((p.inc_deg - w.inc_deg).abs() < 1e-9, "{p:?} vs {w:?}");
                assert!(model::wrap_180_deg(p.az_deg - w.az_deg).abs() < 1e-9);
                assert!(model::wrap_180_deg(p.tf_deg - w.tf_deg).abs() < 1e-9);
            }
            // A shot without a temperature is an error naming its row.
            let mut s = shots[4];
            s.temp_c = None;
            let e = ptr.pointing(4, &s).unwrap_err().to_string();
            assert!(e.contains("row 5: no temperature (temp_c)"), "{e}");
        }
        // Without temperature terms the file has no temperature object and needs none.
        let cal = field::calibrate(&shots, BodyAxis::Z, &Options::default()).unwrap();
        let doc = calib::field_file::document(&cal, &shots, false).unwrap();
        let text = formats::field_params::to_json(&doc, Path::new("p.json")).unwrap();
        assert!(!text.contains("temperature"));
        let back = formats::field_params::parse(text.as_bytes(), Path::new("p.json")).unwrap();
        let mut s = shots[0];
        s.temp_c = None;
        assert!(
            calib::field_file::FieldPointer::new(&back)
                .unwrap()
                .pointing(0, &s)
                .is_ok()
        );
    }

    #[test]
    fn temperature_flags_need_the_joint_stage() {
        let flags = |stage, order, t0_c| FieldFlags {
            shots: PathBuf::from("s.csv"),
            axis: BodyAxis::Z,
            stage,
            nonlinear: NonLinear::Off,
            dip_deg: None,
            temperature: TemperatureFlags { order, t0_c },
        };
        let e = flags(Stage::Aligned, TemperatureOrder::Linear, None)
            .options()
            .unwrap_err();
        assert!(e.to_string().contains("needs --stage joint"), "{e}");
        let e = flags(Stage::Joint, TemperatureOrder::None, Some(25.0))
            .options()
            .unwrap_err();
        assert!(e.to_string().contains("--t0-c"), "{e}");
        let o = flags(Stage::Joint, TemperatureOrder::Quadratic, Some(25.0))
            .options()
            .unwrap();
        assert_eq!(
            (o.temperature, o.t0_c),
            (TemperatureOrder::Quadratic, Some(25.0))
        );
    }
}

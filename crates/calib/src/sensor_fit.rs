//! What the sensor-model methods (Method I, Method II) share: the stages of an objective,
//! the residual problems, and the report at the end.

use crate::calibration::{Calibration, Fit, SensorCalibration};
use crate::covariance::{self, Estimator, Linearised, ParameterCovariance};
use crate::error::Result;
use crate::identify;
use crate::method::{FitData, InitialGuess, Objective, check_data};
use crate::noise::{NoiseModel, SensorNoise};
use crate::report::{FitReport, SolverReport};
use model::{
    AngleResiduals, EarthField, Free, Parameterisation, PhysicsOn, ProbeErrors, ProbeTemperature,
    SensorErrors, TemperatureModel, TemperatureOrder,
};

/// One solver stage: the residuals it works on and where it starts.
pub struct Stage<'a> {
    /// Name for the report.
    pub name: &'static str,
    /// The residual problem.
    pub residuals: AngleResiduals<'a>,
    /// Starting parameters.
    pub x0: Vec<f64>,
}

/// A solver the stages run through: returns the solution and its report.
pub trait StageSolver {
    /// Solve one stage.
    fn solve(&self, stage: &Stage<'_>) -> Result<(Vec<f64>, SolverReport)>;

    /// Whether the stages minimise the largest error (Method II) rather than the sum of
    /// squares: the covariance is then the least-squares linearisation's sandwich.
    fn minimax(&self) -> bool {
        false
    }
}

/// Settings shared by the sensor-model methods.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorFitSettings {
    /// Objective.
    pub objective: Objective,
    /// Parameterisation.
    pub param: Parameterisation,
    /// Initial guess (scales of Kg, Km).
    pub initial: InitialGuess,
    /// Weights of the tilt and azimuth rows in the joint objective.
    pub joint_weights: (f64, f64),
    /// Compute the identifiability report (an SVD; off in large sweeps).
    pub identify: bool,
    /// Compute the parameter covariance at the optimum (crate::covariance; off in large
    /// sweeps, with the identifiability report).
    pub covariance: bool,
    /// Physical constraints added as residual rows (magnitude, dip); `None`: angles only.
    pub physics: Option<model::Physics>,
    /// Temperature terms to fit (`none`: the readings' temperatures are ignored). With
    /// `linear` or `quadratic`, every training position needs its `temp_c`, and the
    /// reference temperature T0 of the fitted model is the mean over the positions fitted.
    pub temperature: TemperatureOrder,
    /// Which positions carry the physics rows (default: the azimuth set).
    pub physics_on: PhysicsOn,
    /// How the rows are weighted beyond the objective's own weights.
    pub weighting: Weighting,
    /// The stand's earth field: the field direction per position that the noise weights
    /// are computed at (B = 1, DIP = 60 deg by default, the paper scenario's).
    pub field: EarthField,
}

/// How the residual rows of a sensor-model fit are weighted.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Weighting {
    /// Every row as it is (the paper's objectives): the default.
    #[default]
    Unit,
    /// Each row by the inverse of its standard deviation under the sensor noise
    /// (crate::noise), so that rows of different kinds and geometries count by what they
    /// know. `None`: the noise is estimated from the residuals of a first pass with equal
    /// relative noise on both sensors, then the fit is repeated with the estimate.
    Noise(Option<SensorNoise>),
}

/// The relative change of the gains below which a noise-weighted fit keeps the weights of
/// its start (one pass instead of two, with [`RATIO_SETTLED`]).
pub const GAIN_SETTLED: f64 = 1e-2;

/// The relative change of the noise ratio `sigma_g / sigma_m` below which a noise-weighted
/// fit keeps the weights of its first pass.
pub const RATIO_SETTLED: f64 = 0.05;

/// The larger relative change of the two sensors' gains (Frobenius norms) between `a` and
/// `b`.
fn gain_change(a: &ProbeErrors, b: &ProbeErrors) -> f64 {
    let rel = |x: &nalgebra::Matrix3<f64>, y: &nalgebra::Matrix3<f64>| (x - y).norm() / x.norm();
    rel(&a.acc.k, &b.acc.k).max(rel(&a.mag.k, &b.mag.k))
}

/// The relative noise (raw sigma over the sensor's gain) assumed for both sensors before a
/// noise estimate exists. Only the ratio of the two sensors' noises moves the minimiser, so
/// its value matters only through that ratio, here 1.
pub const PRIOR_RELATIVE_NOISE: f64 = 1e-3;

impl SensorFitSettings {
    /// Defaults: docs/MODEL.md section 4's initial guess, equal joint weights, identifiability on.
    pub fn new(objective: Objective, param: Parameterisation) -> Self {
        Self {
            objective,
            param,
            initial: InitialGuess::default(),
            joint_weights: (1.0, 1.0),
            identify: true,
            covariance: true,
            physics: None,
            temperature: TemperatureOrder::None,
            physics_on: PhysicsOn::Azimuth,
            weighting: Weighting::Unit,
            field: EarthField::from_degrees(1.0, 60.0),
        }
    }

    /// The initial probe (docs/MODEL.md section 4).
    pub fn initial_probe(&self) -> ProbeErrors {
        ProbeErrors {
            acc: SensorErrors::ideal(self.initial.kg),
            mag: SensorErrors::ideal(self.initial.km),
        }
    }

    /// Free parameters of the whole fit (temperature terms included).
    pub fn n_params(&self) -> usize {
        let per = self.param.n_sensor() + self.temperature.n_terms();
        match self.objective {
            Objective::Tilt => per,
            _ => 2 * per,
        }
    }

    /// The reference temperature T0 of a temperature fit on `data`: the mean recorded
    /// temperature of the positions the objective fits (`None` without temperature terms).
    /// A position without a temperature is an error naming its set and index.
    pub fn reference_temperature(&self, data: &FitData<'_>) -> Result<Option<f64>> {
        if !self.temperature.is_some() {
            return Ok(None);
        }
        let sets: Vec<(&'static str, &[model::Observation])> = match self.objective {
            Objective::Tilt => vec![("tilt", data.tilt)],
            Objective::Azimuth => vec![("azimuth", data.azimuth)],
            Objective::Joint | Objective::TwoStage => {
                vec![("tilt", data.tilt), ("azimuth", data.azimuth)]
            }
        };
        Ok(Some(model::temperature::mean_temperature(sets)?))
    }
}

/// Run the stages of `settings.objective` with `solver`, starting from `start` (the initial
/// probe or an earlier solution), and assemble the fit. A temperature fit starts with all
/// temperature coefficients zero.
pub fn run(
    method: &str,
    settings: &SensorFitSettings,
    data: &FitData<'_>,
    start: ProbeErrors,
    start_label: String,
    solver: &dyn StageSolver,
) -> Result<Fit> {
    run_from(method, settings, data, start, None, start_label, solver)
}

/// [`run`], starting a temperature fit from the coefficients `start_temperature` (an
/// earlier solution's; `None`: zero). Ignored by fits without temperature terms.
pub fn run_from<'a>(
    method: &str,
    settings: &SensorFitSettings,
    data: &FitData<'a>,
    start: ProbeErrors,
    start_temperature: Option<ProbeTemperature>,
    start_label: String,
    solver: &dyn StageSolver,
) -> Result<Fit> {
    check_data(
        data,
        settings.objective,
        settings.n_params(),
        settings.param.name(),
    )?;
    let param = settings.param;
    let mut probe = start;
    let mut stages = Vec::new();
    let physics = settings.physics;
    // the temperature model, updated stage by stage (None: the plain problem)
    let mut temperature = settings
        .reference_temperature(data)?
        .map(|t0_c| TemperatureModel {
            order: settings.temperature,
            t0_c,
            coefficients: start_temperature.unwrap_or_default(),
        });
    // The solution vectors of the stages, concatenated: for two-stage (Kg, Og) then
    // (Km, Om), which is the layout of the whole fit's parameter vector.
    let mut solution: Vec<f64> = Vec::new();
    let mut noise_notes: Vec<String> = Vec::new();
    // each stage's residuals (unweighted) and the row weights of its last pass: the
    // problem whose optimum the covariance is taken at
    let mut solved: Vec<(AngleResiduals<'a>, Option<Vec<f64>>)> = Vec::new();
    let mut run_stage = |name: &'static str,
                         mut residuals: AngleResiduals<'a>,
                         probe: &mut ProbeErrors| {
        residuals.fixed = *probe;
        residuals.physics = physics;
        residuals.physics_on = settings.physics_on;
        residuals.temperature = temperature;
        let mut x = residuals.pack(probe)?;
        // Unit weights: one pass. Noise weights: a pass with weights at the starting
        // calibration (and the prior noise when none is given), the noise estimated from
        // its residuals when not given, and a second pass with the weights at the first
        // pass's calibration.
        let passes: &[&'static str] = match settings.weighting {
            Weighting::Unit => &[""],
            Weighting::Noise(_) => &[" (noise weights, pass 1)", " (noise weights, pass 2)"],
        };
        let mut noise = match settings.weighting {
            Weighting::Noise(Some(n)) => Some(n),
            Weighting::Noise(None) => Some(SensorNoise {
                sigma_g: PRIOR_RELATIVE_NOISE * mean_gain(&probe.acc.k),
                sigma_m: PRIOR_RELATIVE_NOISE * mean_gain(&probe.mag.k),
            }),
            Weighting::Unit => None,
        };
        let first_noise = noise;
        let mut last_weights: Option<Vec<f64>> = None;
        for (pass, suffix) in passes.iter().enumerate() {
            let current = if pass == 0 {
                *probe
            } else {
                let fitted = residuals.unpack(&x)?;
                // The gains moved by less than GAIN_SETTLED from where the weights were
                // computed, and the noise ratio (all that moves the minimiser: a common
                // scale of both sigmas scales every weight alike) by less than
                // RATIO_SETTLED: the weights would change by about that much, a
                // second-order change of the estimate, so the first pass stands.
                let ratio = |n: &SensorNoise| n.sigma_g / n.sigma_m;
                let ratio_moved = match (first_noise, noise) {
                    (Some(a), Some(b)) => (ratio(&b) / ratio(&a) - 1.0).abs(),
                    _ => 0.0,
                };
                if gain_change(probe, &fitted) < GAIN_SETTLED && ratio_moved < RATIO_SETTLED {
                    break;
                }
                fitted
            };
            let weights = match noise {
                Some(n) => {
                    Some(NoiseModel::new(n, &current, settings.field)?.row_weights(&residuals)?)
                }
                None => None,
            };
            let mut weighted = residuals;
            weighted.row_weights = weights.as_deref();
            let stage = Stage {
                name,
                residuals: weighted,
                x0: x.clone(),
            };
            let (xs, mut report) = solver.solve(&stage)?;
            last_weights = weights.clone();
            report.stage = format!("{name}{suffix}");
            stages.push(report);
            x = xs;
            if pass == 0
                && let (Weighting::Noise(None), Some(n)) = (settings.weighting, noise)
            {
                let fitted = residuals.unpack(&x)?;
                let model = NoiseModel::new(n, &fitted, settings.field)?;
                let mut r = vec![0.0; residuals.n_residuals()];
                residuals.residuals(&x, &mut r)?;
                match crate::noise::estimate(&model, &residuals, &r, residuals.n_params()) {
                    Some(est) => {
                        noise_notes.push(format!(
                            "{name}: noise estimated from the residuals: sigma_g = {:.3e}, sigma_m = {:.3e} (raw units per component)",
                            est.sigma_g, est.sigma_m
                        ));
                        noise = Some(est);
                    }
                    None => noise_notes.push(format!(
                        "{name}: too few rows to estimate the noise: the weights assume equal relative noise"
                    )),
                }
            }
        }
        *probe = residuals.unpack(&x)?;
        temperature = residuals.unpack_temperature(&x)?;
        solved.push((residuals, last_weights));
        // the solution vector itself: re-packing the probe is not always possible (an
        // `axes` fit may rotate a sensitive axis past 90 degrees along a gauge direction)
        solution.extend_from_slice(&x);
        Result::Ok(())
    };
    let (wt, wa) = settings.joint_weights;
    match settings.objective {
        Objective::Tilt => run_stage("tilt", AngleResiduals::tilt(param, data.tilt), &mut probe)?,
        Objective::Azimuth => run_stage(
            "azimuth",
            AngleResiduals::azimuth(param, data.azimuth),
            &mut probe,
        )?,
        Objective::Joint => {
            let mut r = AngleResiduals::joint(param, data.tilt, data.azimuth);
            r.w_tilt = wt;
            r.w_azimuth = wa;
            run_stage("joint", r, &mut probe)?
        }
        Objective::TwoStage => {
            run_stage(
                "stage 1: tilt",
                AngleResiduals::tilt(param, data.tilt),
                &mut probe,
            )?;
            let mut r = AngleResiduals::azimuth(param, data.azimuth);
            r.free = Free::Mag;
            run_stage("stage 2: azimuth", r, &mut probe)?;
        }
    }

    // The residuals of the whole fit at the solution, for the names, parameters and the
    // identifiability analysis (two-stage: tilt and azimuth rows together).
    let whole = match settings.objective {
        Objective::Tilt => AngleResiduals::tilt(param, data.tilt),
        Objective::Azimuth => AngleResiduals::azimuth(param, data.azimuth),
        Objective::Joint | Objective::TwoStage => {
            AngleResiduals::joint(param, data.tilt, data.azimuth)
        }
    };
    let mut whole = AngleResiduals {
        fixed: probe,
        physics,
        physics_on: settings.physics_on,
        temperature,
        ..whole
    };
    let mut scale_note = None;
    let mut scaled_gauges = (false, false);
    if let Some((sg, sm)) = scale_gauges(settings, data, &probe, temperature)? {
        let mut scaled = probe;
        scaled.acc.k *= sg;
        if let Some(sm) = sm {
            scaled.mag.k *= sm;
        }
        whole.fixed = scaled;
        // the parameter vector of the scaled solution (an `axes` fit whose sensitive axis
        // passed 90 degrees cannot be re-packed: it keeps its unscaled gains)
        if let Ok(p) = whole.pack(&scaled) {
            probe = scaled;
            solution = p;
            scaled_gauges = (true, sm.is_some());
            scale_note = Some(format!(
                "the scales the angles do not determine are set by convention: Kg x {sg:.6}{} so that the training readings have mean |G| = 1{} (docs/MODEL.md section 2; the angles do not change)",
                sm.map_or(String::new(), |s| format!(", Km x {s:.6}")),
                if sm.is_some() {
                    " and mean |M| = B"
                } else {
                    ""
                }
            ));
        } else {
            whole.fixed = probe;
        }
    }
    let calibration = Calibration::Sensor(SensorCalibration {
        parameterisation: param,
        acc: probe.acc,
        mag: settings.objective.has_mag().then_some(probe.mag),
        temperature,
    });
    let p = solution;
    let parameters: Vec<(String, f64)> = whole.names().into_iter().zip(p.iter().copied()).collect();
    let mut warnings = Vec::new();
    let identifiability = if settings.identify {
        let (m, n) = (whole.n_residuals(), whole.n_params());
        let mut r = vec![0.0; m];
        let mut j = vec![0.0; m * n];
        whole.residuals_jacobian(&p, &mut r, &mut j)?;
        let eval = if settings.objective == Objective::Tilt {
            data.tilt
        } else {
            data.azimuth
        };
        let id = identify::analyse(&whole, &p, &j, eval)?;
        for d in &id.directions {
            warnings.push(d.summary.clone());
        }
        Some(id)
    } else {
        None
    };
    let estimator = if solver.minimax() {
        Estimator::Sandwich
    } else {
        match settings.weighting {
            Weighting::Unit => Estimator::Sandwich,
            Weighting::Noise(_) => Estimator::GaussNewton,
        }
    };
    let covariance = if !settings.covariance {
        None
    } else {
        match parameter_covariance(
            settings,
            data,
            &solved,
            &whole,
            &p,
            scaled_gauges,
            estimator,
        ) {
            Ok((cov, note)) => {
                warnings.extend(note);
                Some(cov)
            }
            Err(e) => {
                warnings.push(format!("no parameter covariance: {e}"));
                None
            }
        }
    };
    if solver.minimax() && covariance.is_some() {
        warnings.push(
            "parameter covariance: the minimax estimate has no likelihood; the covariance is the sandwich of the least-squares linearisation of its residuals at the minimax optimum (a first-order estimate)".into(),
        );
    }
    warnings.extend(noise_notes);
    warnings.extend(scale_note);
    for s in &stages {
        if !s.success {
            warnings.push(format!("{} did not converge: {}", s.stage, s.status));
        }
    }
    let eval = calibration.evaluate(data.tilt, data.azimuth)?;
    Ok(Fit {
        calibration,
        report: FitReport {
            method: method.into(),
            objective: settings.objective.name().into(),
            parameterisation: param.name().into(),
            start: start_label,
            stages,
            parameters,
            identifiability,
            train_inclination: eval.inclination,
            train_azimuth: if settings.objective.has_mag() {
                eval.azimuth
            } else {
                None
            },
            equioscillation: None,
            covariance,
            warnings,
        },
    })
}

/// The mean of a gain matrix's diagonal (the sensor's scale).
fn mean_gain(k: &nalgebra::Matrix3<f64>) -> f64 {
    k.trace().abs() / 3.0
}

/// The factors that set the scales an angle fit leaves free (docs/MODEL.md section 2) to the
/// physical convention: Kg times the training readings' mean corrected |G| (so it becomes
/// 1), and, for a fit with a magnetometer, Km times mean |M| / B. `None` when magnitude
/// rows already determine the scales. The accelerometer's positions are those the
/// objective fits; the magnetometer's the azimuth set.
fn scale_gauges(
    settings: &SensorFitSettings,
    data: &FitData<'_>,
    probe: &ProbeErrors,
    temperature: Option<TemperatureModel>,
) -> Result<Option<(f64, Option<f64>)>> {
    if settings.physics.is_some_and(|ph| ph.w_magnitude != 0.0) {
        return Ok(None);
    }
    let cal = SensorCalibration {
        parameterisation: settings.param,
        acc: probe.acc,
        mag: Some(probe.mag),
        temperature,
    };
    let acc_sets: &[&[model::Observation]] = match settings.objective {
        Objective::Tilt => &[data.tilt],
        Objective::Azimuth => &[data.azimuth],
        Objective::Joint | Objective::TwoStage => &[data.tilt, data.azimuth],
    };
    // without temperature terms the sensors are the same at every reading: invert K once
    let fixed = if temperature.is_none() {
        Some((probe.acc.corrector("Kg")?, probe.mag.corrector("Km")?))
    } else {
        None
    };
    let mean_norm = |sets: &[&[model::Observation]], mag: bool| -> Result<Option<f64>> {
        let (mut sum, mut n) = (0.0, 0usize);
        for set in sets {
            for (i, o) in set.iter().enumerate() {
                let v = match (&fixed, mag) {
                    (Some((_, cm)), true) => cm.correct(&o.m),
                    (Some((ca, _)), false) => ca.correct(&o.g),
                    (None, _) => {
                        let (acc, m) = cal.sensors_at(o.temp_c, || format!("position {i}"))?;
                        match (mag, m) {
                            (true, Some(m)) => m.correct(&o.m, "Km")?,
                            (true, None) => continue,
                            (false, _) => acc.correct(&o.g, "Kg")?,
                        }
                    }
                };
                sum += v.norm();
                n += 1;
            }
        }
        Ok((n > 0 && sum.is_finite() && sum > 0.0).then(|| sum / n as f64))
    };
    let Some(sg) = mean_norm(acc_sets, false)? else {
        return Ok(None);
    };
    let sm = if settings.objective.has_mag() && !data.azimuth.is_empty() {
        mean_norm(&[data.azimuth], true)?.map(|m| m / settings.field.b)
    } else {
        None
    };
    Ok(Some((sg, sm)))
}

/// One stage's rows at the solution: the measurement rows (weighted as fitted), the
/// temperature gauge rows apart (they are constraints of the convention, not data), the
/// position of every row and the column scales.
struct StageRows {
    jac: Vec<f64>,
    r: Vec<f64>,
    n: usize,
    scales: Vec<f64>,
    clusters: Vec<usize>,
    gauge_rows: Vec<Vec<f64>>,
}

impl StageRows {
    fn lin(&self) -> Linearised<'_> {
        Linearised {
            jac: &self.jac,
            r: &self.r,
            n: self.n,
            scales: &self.scales,
            clusters: Some(&self.clusters),
        }
    }
}

/// Positions told apart by value (the bits of their readings and references), so that a
/// position in both training sets is one position: each gets a dense id.
#[derive(Default)]
struct Positions(std::collections::HashMap<[u64; 8], usize>);

impl Positions {
    fn id(&mut self, o: &model::Observation) -> usize {
        let key = [o.g.x, o.g.y, o.g.z, o.m.x, o.m.y, o.m.z, o.inc, o.az].map(f64::to_bits);
        let next = self.0.len();
        *self.0.entry(key).or_insert(next)
    }
}

/// The rows of `res` at `x` (its `fixed` and `temperature` already the solution's).
fn stage_rows(
    res: &AngleResiduals<'_>,
    x: &[f64],
    probe: &ProbeErrors,
    seen: &mut Positions,
) -> Result<StageRows> {
    let (m, n) = (res.n_residuals(), res.n_params());
    let mut r = vec![0.0; m];
    let mut j = vec![0.0; m * n];
    res.residuals_jacobian(x, &mut r, &mut j)?;
    let mut out = StageRows {
        jac: Vec::with_capacity(m * n),
        r: Vec::with_capacity(m),
        n,
        scales: identify::column_scales(res, probe),
        clusters: Vec::with_capacity(m),
        gauge_rows: Vec::new(),
    };
    for (i, row) in res.rows().iter().enumerate() {
        let jr = &j[i * n..(i + 1) * n];
        match res.row_position(row) {
            None => out.gauge_rows.push(jr.to_vec()),
            Some(o) => {
                out.jac.extend_from_slice(jr);
                out.r.push(r[i]);
                out.clusters.push(seen.id(o));
            }
        }
    }
    Ok(out)
}

/// `def` at the solution: its fixed sensors and temperature model the solution's, its rows
/// weighted by `w`.
fn at_solution<'b>(
    def: &AngleResiduals<'b>,
    probe: &ProbeErrors,
    temperature: Option<TemperatureModel>,
    w: Option<&'b [f64]>,
) -> AngleResiduals<'b> {
    let mut r = *def;
    r.fixed = *probe;
    r.temperature = temperature;
    r.row_weights = w;
    r
}

/// The measurement residuals of `res` at `x` (gauge rows left out).
fn measured_residuals(res: &AngleResiduals<'_>, x: &[f64]) -> Result<Vec<f64>> {
    let mut r = vec![0.0; res.n_residuals()];
    res.residuals(x, &mut r)?;
    Ok(res
        .rows()
        .iter()
        .zip(r)
        .filter(|(row, _)| row.kind != model::RowKind::TemperatureGauge)
        .map(|(_, v)| v)
        .collect())
}

/// The parameter covariance of a sensor-model fit at its solution `p` (the layout of
/// `whole`), from the stages it solved (crate::covariance): one least-squares problem, or
/// the two stages of the two-stage objective with stage 1's uncertainty carried into
/// stage 2. `scaled` says which scale conventions (mean |G| = 1, mean |M| = B) set the
/// solution's scales: their constraints fix those gauges. Returns the covariance and a
/// note when a gauge is left at the minimum-norm choice.
fn parameter_covariance(
    settings: &SensorFitSettings,
    data: &FitData<'_>,
    solved: &[(AngleResiduals<'_>, Option<Vec<f64>>)],
    whole: &AngleResiduals<'_>,
    p: &[f64],
    scaled: (bool, bool),
    estimator: Estimator,
) -> Result<(ParameterCovariance, Option<String>)> {
    let probe = whole.unpack(p)?;
    let temperature = whole.unpack_temperature(p)?;
    let n = p.len();
    let mut seen = Positions::default();
    let free_scales = !settings.physics.is_some_and(|ph| ph.w_magnitude != 0.0);
    let rotation = usize::from(settings.param != Parameterisation::Symmetric);
    let scale = usize::from(free_scales);
    let (unfixed, mut constraints, known, estimator) = match solved {
        [(def, w)] => {
            let res = at_solution(def, &probe, temperature, w.as_deref());
            let rows = stage_rows(&res, p, &probe, &mut seen)?;
            let known = match settings.objective {
                Objective::Tilt => scale + rotation,
                _ => 2 * scale + rotation,
            } + rows.gauge_rows.len();
            (
                covariance::single(&rows.lin(), estimator)?,
                rows.gauge_rows.clone(),
                known,
                estimator,
            )
        }
        [(d1, w1), (d2, w2)] => {
            let n1 = d1.n_params();
            let (p1, p2) = p.split_at(n1);
            let s1 = at_solution(d1, &probe, temperature, w1.as_deref());
            let s2 = at_solution(d2, &probe, temperature, w2.as_deref());
            let r1 = stage_rows(&s1, p1, &probe, &mut seen)?;
            let r2 = stage_rows(&s2, p2, &probe, &mut seen)?;
            // stage 2's rows against stage 1's parameters, by central differences (the
            // accelerometer enters stage 2 as its fixed sensor)
            let m2 = r2.r.len();
            let mut cross = vec![0.0; m2 * n1];
            let mut x = p1.to_vec();
            for j in 0..n1 {
                let h = 1e-6 * p1[j].abs().max(r1.scales[j]).max(1e-12);
                let mut eval = |v: f64| -> Result<Vec<f64>> {
                    x[j] = v;
                    let mut s = s2;
                    s.fixed = s1.unpack(&x)?;
                    s.temperature = s1.unpack_temperature(&x)?;
                    measured_residuals(&s, p2)
                };
                let up = eval(p1[j] + h)?;
                let down = eval(p1[j] - h)?;
                x[j] = p1[j];
                for i in 0..m2 {
                    cross[i * n1 + j] = (up[i] - down[i]) / (2.0 * h);
                }
            }
            let pad = |row: &[f64], first: bool| -> Vec<f64> {
                let mut v = vec![0.0; n];
                if first {
                    v[..n1].copy_from_slice(row);
                } else {
                    v[n1..].copy_from_slice(row);
                }
                v
            };
            let mut gauges: Vec<Vec<f64>> = r1.gauge_rows.iter().map(|g| pad(g, true)).collect();
            gauges.extend(r2.gauge_rows.iter().map(|g| pad(g, false)));
            let known = scale + rotation + scale + gauges.len();
            (
                covariance::two_stage(&r1.lin(), &r2.lin(), &cross)?,
                gauges,
                known,
                Estimator::Sandwich,
            )
        }
        _ => {
            return Err(crate::Error::Linalg(format!(
                "covariance: {} stages, expected one or two",
                solved.len()
            )));
        }
    };
    // the scale conventions as constraints on the whole parameter vector
    let scales = identify::column_scales(whole, &probe);
    for (on, which) in [(scaled.0, 0usize), (scaled.1, 1usize)] {
        if !on {
            continue;
        }
        let g = covariance::gradient(p, &scales, |x| {
            let pr = whole.unpack(x)?;
            let t = whole.unpack_temperature(x)?;
            let norms = scale_gauges(settings, data, &pr, t)?.ok_or_else(|| {
                crate::Error::Linalg("covariance: the scale convention has no readings".into())
            })?;
            match which {
                0 => Ok(norms.0),
                _ => norms.1.ok_or_else(|| {
                    crate::Error::Linalg(
                        "covariance: the field scale convention has no readings".into(),
                    )
                }),
            }
        })?;
        constraints.push(g);
    }
    let (cov, gauge) = covariance::fix_gauge(&unfixed, &constraints, known)?;
    let note = (gauge.unfixed > 0).then(|| {
        format!(
            "parameter covariance: {} undetermined direction(s) that no convention of the file fixes (a rotation about the probe z axis, with the {} parameterisation) are at zero variance (the minimum-norm choice); they change no angle",
            gauge.unfixed, settings.param
        )
    });
    Ok((
        ParameterCovariance::new(estimator, whole.names(), &cov, settings.field.b),
        note,
    ))
}

//! The calibration pipeline and its result.

use crate::align::{dip_rotation, pointing_axis};
use crate::ellipsoid::{self, sym_to};
use crate::error::{Error, Result};
use crate::frame::{World, inc_az, partner_axes, pointing_frame};
use crate::joint::{Data, DipParam, Joint, Layout};
use crate::terms::{Basis, Candidate, Family, SensorTerms, TermsSpec};
use crate::{NamedJacobian, Pointing};
use model::{
    BodyAxis, ProbeTemperature, SensorErrors, SensorTemperature, Shot, TemperatureModel,
    TemperatureOrder,
};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use std::collections::BTreeMap;

/// Smallest accepted angle between the calibrated fields, degrees: below it the horizontal
/// field is under 9 % of the total and the heading is at the mercy of the noise.
pub const MIN_FIELD_ANGLE_DEG: f64 = 5.0;

/// How far the calibration goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Ellipsoid per sensor and the rotation between them from the dip; the pointing axis
    /// is the named body axis of the accelerometer's own (symmetric) frame.
    Ellipsoid,
    /// As `Ellipsoid`, plus the pointing axis from the same-direction groups.
    Aligned,
    /// As `Aligned`, then everything refined at once (the default).
    #[default]
    Joint,
}

impl Stage {
    /// Its name in files and flags: `ellipsoid`, `aligned` or `joint`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Ellipsoid => "ellipsoid",
            Self::Aligned => "aligned",
            Self::Joint => "joint",
        }
    }
}

/// Optional non-linear terms per raw axis of each sensor (see [`crate::terms`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NonLinear {
    /// Linear model (the default).
    #[default]
    Off,
    /// `order` odd terms per axis of both sensors (1 = cubic, 2 = cubic + quintic), on
    /// the two raw axes across the pointing axis, without shrinkage.
    Order(usize),
    /// Chosen from the shots by [`crate::select`]: the linear model or one candidate of
    /// [`Options::families`] (odd orders up to `max_order`), by a leave-one-out of the
    /// calibration's own shots (one Gauss-Newton step per held-out shot) and the
    /// one-standard-error rule.
    Auto {
        /// Highest odd order among the candidates (at most 2).
        max_order: usize,
    },
}

/// Settings of [`calibrate`] and [`crate::loo`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Options {
    /// How far to go.
    pub stage: Stage,
    /// The dip, degrees, when known (then not estimated).
    pub dip_deg: Option<f64>,
    /// Optional non-linear terms (joint stage only).
    pub nonlinear: NonLinear,
    /// Tolerance of the joint refinement (trr's ftol, xtol and gtol).
    pub tol: f64,
    /// Residual evaluations allowed to the joint refinement.
    pub max_nfev: usize,
    /// `true`: all residuals of the joint refinement weigh 1 (for comparison); `false`
    /// (default): weighted by their noise at the dip (see the README).
    pub unweighted: bool,
    /// Temperature terms of each sensor fitted in the joint refinement (default none):
    /// `K(T) = K0 (I + S1 dT + S2 dT^2)`, `O(T) = O0 + O1 dT + O2 dT^2`, `dT = T - T0`,
    /// diagonal per axis. Needs every shot's `temp_c` and the joint stage.
    pub temperature: TemperatureOrder,
    /// The reference temperature T0, degC, of the temperature terms (default: the mean of
    /// the shots' temperatures).
    pub t0_c: Option<f64>,
    /// The candidate families of [`NonLinear::Auto`] (default all three).
    pub families: Vec<Family>,
    /// The noise of the sensors in the residual weights (default `Equal`).
    pub sensor_noise: SensorNoise,
    /// The loss of the joint refinement (default `Auto`: least squares for a fixed model,
    /// chosen with the terms by [`NonLinear::Auto`]).
    pub loss: FitLoss,
}

/// The sensors' noise the joint refinement's weights assume.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorNoise {
    /// Equal noise on both unit fields.
    #[default]
    Equal,
    /// Their ratio estimated from the magnitude residuals of a first fit, then the fit
    /// again with the weights of that ratio.
    Estimated,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            stage: Stage::Joint,
            dip_deg: None,
            nonlinear: NonLinear::Off,
            // Parameters are of order one; 1e-10 is far below any noise and costs one or
            // two iterations more than trr's default.
            tol: 1e-10,
            max_nfev: 200,
            unweighted: false,
            temperature: TemperatureOrder::None,
            t0_c: None,
            families: Family::ALL.to_vec(),
            sensor_noise: SensorNoise::Equal,
            loss: FitLoss::Auto,
        }
    }
}

impl Options {
    /// Set the stage.
    pub fn stage(mut self, s: Stage) -> Self {
        self.stage = s;
        self
    }
    /// Set a known dip, degrees.
    pub fn dip_deg(mut self, d: Option<f64>) -> Self {
        self.dip_deg = d;
        self
    }
    /// Set the non-linear terms.
    pub fn nonlinear(mut self, n: NonLinear) -> Self {
        self.nonlinear = n;
        self
    }
    /// Set the temperature terms.
    pub fn temperature(mut self, t: TemperatureOrder) -> Self {
        self.temperature = t;
        self
    }
    /// Set the reference temperature T0, degC (`None`: the mean of the shots').
    pub fn t0_c(mut self, t0: Option<f64>) -> Self {
        self.t0_c = t0;
        self
    }
    /// Set the sensors' noise of the weights.
    pub fn sensor_noise(mut self, n: SensorNoise) -> Self {
        self.sensor_noise = n;
        self
    }
    /// Set the loss of the joint refinement.
    pub fn loss(mut self, l: FitLoss) -> Self {
        self.loss = l;
        self
    }
    /// Set the candidate families of [`NonLinear::Auto`].
    pub fn families(mut self, f: &[Family]) -> Self {
        self.families = f.to_vec();
        self
    }
    pub(crate) fn check(&self) -> Result<()> {
        if let Some(d) = self.dip_deg
            && !(d.is_finite() && d.abs() < 90.0)
        {
            return Err(Error::Dip(d));
        }
        if self.temperature.is_some() && self.stage != Stage::Joint {
            return Err(Error::TemperatureStage {
                order: self.temperature,
            });
        }
        if let Some(t0) = self.t0_c
            && !(-273.15..=1000.0).contains(&t0)
        {
            return Err(Error::ReferenceTemperature(t0));
        }
        match self.nonlinear {
            NonLinear::Order(k) | NonLinear::Auto { max_order: k } if k > 2 => {
                Err(Error::NonLinearOrder(k))
            }
            _ => Ok(()),
        }
    }
}

/// One same-direction group's fitted direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupDirection {
    /// The group id of the shots file.
    pub id: u32,
    /// Its number of shots.
    pub shots: usize,
    /// Inclination from vertical down, degrees.
    pub inc_deg: f64,
    /// Azimuth, degrees in [0, 360).
    pub az_deg: f64,
}

/// How the joint refinement ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SolveSummary {
    /// trr's status.
    pub status: trr::Status,
    /// The algorithm trr ran (`Trf` or `Lm`).
    pub method: trr::Method,
    /// Whether a convergence test stopped it.
    pub converged: bool,
    /// Outer iterations.
    pub iterations: usize,
    /// Residual evaluations.
    pub nfev: usize,
    /// `0.5 * sum r^2` at the start.
    pub initial_cost: f64,
    /// `0.5 * sum r^2` at the solution.
    pub cost: f64,
    /// First-order optimality `||J^T r||_inf` at the solution.
    pub optimality: f64,
    /// Residual rows and parameters.
    pub rows: usize,
    /// Parameters.
    pub params: usize,
}

/// The solver state, kept for warm starts and the Jacobian.
#[derive(Debug, Clone)]
pub(crate) struct Inner {
    pub data: Data,
    pub layout: Layout,
    pub x: Vec<f64>,
    /// Centre and scale of the raw readings (accelerometer, magnetometer).
    pub norm: [(Vector3<f64>, f64); 2],
    /// Reference temperature T0 (degC) and the scale of `T - T0` (degC per unit of the
    /// solver's temperature); `(0, 1)` without temperature terms.
    pub temp_norm: (f64, f64),
    pub group_ids: Vec<u32>,
    /// The base this fit was made on (weights' noise ratio, loss scale, noise estimate).
    pub base: Base,
}

/// What a fit's linear base settled, kept so that fits built on it (the non-linear
/// candidates, leave-one-out refits) minimise the same kind of objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Base {
    /// The magnetometer's noise over the accelerometer's in the weights.
    pub rho: f64,
    /// The Cauchy loss scale in weighted residual units (0: least squares).
    pub loss_scale: f64,
    /// The per-component noise of a unit field of the least-squares fit, `sqrt(2 cost /
    /// dof)` (0 before the joint stage).
    pub sigma: f64,
}

/// The Cauchy loss scale in units of the noise: 2.385, the constant of 95 % asymptotic
/// efficiency at Gaussian noise (Holland and Welsch 1977).
pub const CAUCHY_C: f64 = 2.385;

/// The loss of the joint refinement.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FitLoss {
    /// Least squares.
    LeastSquares,
    /// A Cauchy loss `ln(1 + (r / f)^2)` per residual, `f` = [`CAUCHY_C`] times the noise
    /// of the least-squares fit: a shot far off its group weighs less.
    Cauchy,
    /// With [`NonLinear::Auto`]: least squares or Cauchy, whichever has the lower
    /// leave-one-out score on the shots (the same one-step statistic as the terms'); a
    /// fixed model fits least squares.
    #[default]
    Auto,
}

impl std::fmt::Display for FitLoss {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::LeastSquares => "least squares",
            Self::Cauchy => "Cauchy loss",
            Self::Auto => "least squares or Cauchy loss, chosen",
        })
    }
}

/// A calibrated device: both sensors in one body frame (the accelerometer's), the pointing
/// axis in it, the dip and the groups' directions.
#[derive(Debug, Clone, Serialize)]
pub struct FieldCalibration {
    /// The named body axis the device points along.
    pub axis: BodyAxis,
    /// Accelerometer `K_g`, `O_g` (raw units; calibrated gravity has mean norm 1).
    pub acc: SensorErrors,
    /// Magnetometer `K_m`, `O_m` in the same body frame (calibrated field: mean norm 1).
    pub mag: SensorErrors,
    /// Non-linear terms of the accelerometer, per raw axis, applied to `G' - O_g` before
    /// `K_g^-1` (`None`: linear).
    pub nonlinear_acc: Option<SensorTerms>,
    /// The same for the magnetometer.
    pub nonlinear_mag: Option<SensorTerms>,
    /// The candidate model fitted (linear, or a family with its shrinkage).
    pub candidate: Candidate,
    /// With [`NonLinear::Auto`]: how the candidate was chosen.
    pub selection: Option<SelectionReport>,
    /// The pointing axis, a unit body-frame vector.
    pub pointing_axis: Vector3<f64>,
    /// The dip (known or estimated), degrees.
    pub dip_deg: f64,
    /// The groups' directions.
    pub groups: Vec<GroupDirection>,
    /// The stage reached.
    pub stage: Stage,
    /// The joint refinement's summary (`None` for the earlier stages).
    pub solve: Option<SolveSummary>,
    /// The temperature terms (`None` without): order, T0 (degC) and per sensor `s1` (1 /
    /// degC), `o1` (raw units / degC) and, quadratic, `s2`, `o2` (per degC^2), with `acc`
    /// and `mag` as `(K0, O0)` at T0.
    pub temperature: Option<TemperatureModel>,
    #[serde(skip)]
    a_g: Matrix3<f64>,
    #[serde(skip)]
    a_m: Matrix3<f64>,
    #[serde(skip)]
    pub(crate) inner: Inner,
}

/// Shots checked and split.
pub(crate) struct Prepared {
    pub g: Vec<Vector3<f64>>,
    pub m: Vec<Vector3<f64>>,
    pub group: Vec<Option<usize>>,
    pub group_ids: Vec<u32>,
    pub counts: Vec<usize>,
    /// Recorded temperatures, degC.
    pub temps: Vec<Option<f64>>,
}

pub(crate) fn prepare(shots: &[Shot], need_groups: bool) -> Result<Prepared> {
    if shots.len() < 9 {
        return Err(Error::TooFewShots {
            found: shots.len(),
            needed: 9,
            why: "each sensor's ellipsoid has 9 parameters",
        });
    }
    for (index, s) in shots.iter().enumerate() {
        for (sensor, v) in [("accelerometer", &s.g), ("magnetometer", &s.m)] {
            if let Some(&value) = v.iter().find(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    index,
                    sensor,
                    value,
                });
            }
        }
    }
    let mut counts: BTreeMap<u32, usize> = BTreeMap::new();
    for s in shots {
        if let Some(k) = s.group {
            *counts.entry(k).or_default() += 1;
        }
    }
    if need_groups && counts.is_empty() {
        return Err(Error::NoGroups { shots: shots.len() });
    }
    if let Some((&group, &found)) = counts.iter().find(|(_, c)| **c < 3) {
        return Err(Error::SmallGroup { group, found });
    }
    let group_ids: Vec<u32> = counts.keys().copied().collect();
    let dense = |id: u32| group_ids.binary_search(&id).ok();
    Ok(Prepared {
        g: shots.iter().map(|s| s.g).collect(),
        m: shots.iter().map(|s| s.m).collect(),
        group: shots.iter().map(|s| s.group.and_then(dense)).collect(),
        counts: counts.values().copied().collect(),
        group_ids,
        temps: shots.iter().map(|s| s.temp_c).collect(),
    })
}

/// Temperatures closer than this count as one when the distinct temperatures of a
/// temperature fit are counted, degC (a thermometer's resolution; the same rule as the
/// stand methods').
pub const SAME_TEMPERATURE_C: f64 = 0.01;

/// The reference temperature and each shot's `T - T0` for a temperature fit of `order`:
/// every shot needs a finite temperature, and the shots need at least `order + 1`
/// distinct temperatures (two for a slope, three for a curvature).
fn temperatures(
    temps: &[Option<f64>],
    order: TemperatureOrder,
    t0: Option<f64>,
) -> Result<(f64, Vec<f64>)> {
    let mut t = Vec::with_capacity(temps.len());
    for (index, v) in temps.iter().enumerate() {
        match v {
            None => return Err(Error::MissingTemperature { index, order }),
            Some(x) if !x.is_finite() => {
                return Err(Error::NonFiniteTemperature { index, value: *x });
            }
            Some(x) => t.push(*x),
        }
    }
    let needed = match order {
        TemperatureOrder::Quadratic => 3,
        _ => 2,
    };
    let mut distinct = t.clone();
    distinct.sort_by(f64::total_cmp);
    distinct.dedup_by(|a, b| (*a - *b).abs() < SAME_TEMPERATURE_C);
    if distinct.len() < needed {
        return Err(Error::TooFewTemperatures {
            order,
            needed,
            found: distinct,
        });
    }
    let t0 = t0.unwrap_or_else(|| t.iter().sum::<f64>() / t.len() as f64);
    Ok((t0, t.iter().map(|x| x - t0).collect()))
}

/// Odd terms of `order` on both sensors, across the pointing axis.
pub(crate) fn odd_spec(order: usize, axis: BodyAxis) -> TermsSpec {
    if order == 0 {
        return TermsSpec::NONE;
    }
    let b = Some(Basis::Odd { order });
    TermsSpec {
        acc: b,
        mag: b,
        axes: crate::terms::across_axes(axis),
    }
}

pub(crate) fn calibrate_prepared(
    prep: &Prepared,
    axis: BodyAxis,
    opts: &Options,
    nl: TermsSpec,
) -> Result<FieldCalibration> {
    let eg = ellipsoid::fit(&prep.g, "accelerometer")?;
    let em = ellipsoid::fit(&prep.m, "magnetometer")?;
    let gh: Vec<Vector3<f64>> = prep
        .g
        .iter()
        .map(|v| (eg.a * (v - eg.o)).normalize())
        .collect();
    let mh: Vec<Vector3<f64>> = prep
        .m
        .iter()
        .map(|v| (em.a * (v - em.o)).normalize())
        .collect();
    let known = opts.dip_deg.map(f64::to_radians);
    let (r, dip) = dip_rotation(&gh, &mh, known)?;
    let angle_deg = 90.0 - dip.to_degrees().abs();
    if angle_deg < MIN_FIELD_ANGLE_DEG {
        return Err(Error::FieldsParallel {
            angle_deg,
            needed_deg: MIN_FIELD_ANGLE_DEG,
        });
    }
    let mb: Vec<Vector3<f64>> = mh.iter().map(|v| r * v).collect();
    let worlds: Vec<Option<World>> = gh.iter().zip(&mb).map(|(g, m)| World::new(g, m)).collect();
    let n_groups = prep.group_ids.len();
    let p = if opts.stage == Stage::Ellipsoid || n_groups == 0 {
        axis.unit()
    } else {
        pointing_axis(&worlds, &prep.group, n_groups, axis)?
    };
    let start = Start {
        acc: SensorErrors::new(eg.a, eg.o),
        mag: SensorErrors::new(r * em.a, em.o),
        pointing_axis: p,
        dip_deg: dip.to_degrees(),
    };
    build(prep, axis, opts, nl, 0.0, &start, None)
}

/// A starting point of the joint refinement, in raw units. Unlike
/// [`FieldCalibration::acc`], `acc.k` and `mag.k` here are the INVERSE sensitivities
/// `K^-1` (the matrices that map raw readings to calibrated vectors).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Start {
    /// Accelerometer: `K_g^-1` and `O_g`.
    pub acc: SensorErrors,
    /// Magnetometer: `K_m^-1` (in the same body frame) and `O_m`.
    pub mag: SensorErrors,
    /// Pointing axis, a body-frame vector within 45 deg of the named axis.
    pub pointing_axis: Vector3<f64>,
    /// Dip, degrees (ignored when `Options::dip_deg` is set). It also sets the residual
    /// weights, which stay fixed during the solve (so two starts with the same dip minimise
    /// the same objective).
    pub dip_deg: f64,
}

impl FieldCalibration {
    /// The magnetometer's noise over the accelerometer's in this fit's weights (1 unless
    /// [`SensorNoise::Estimated`]).
    pub fn noise_ratio(&self) -> f64 {
        self.inner.base.rho
    }

    /// The loss this fit minimised.
    pub fn loss(&self) -> FitLoss {
        if self.inner.data.loss_scale > 0.0 {
            FitLoss::Cauchy
        } else {
            FitLoss::LeastSquares
        }
    }

    /// The base of this fit (for fits built on it).
    pub(crate) fn base(&self) -> Base {
        self.inner.base
    }

    /// This calibration as a start for [`refine_from`].
    pub fn start(&self) -> Start {
        Start {
            acc: SensorErrors::new(self.a_g, self.acc.o),
            mag: SensorErrors::new(self.a_m, self.mag.o),
            pointing_axis: self.pointing_axis,
            dip_deg: self.dip_deg,
        }
    }
}

/// The joint refinement from a given start (a previous calibration, a stand calibration,
/// a known device) instead of the ellipsoid and alignment stages. `opts.stage` is ignored.
pub fn refine_from(
    shots: &[Shot],
    axis: BodyAxis,
    start: &Start,
    opts: &Options,
) -> Result<FieldCalibration> {
    let order = match opts.nonlinear {
        NonLinear::Order(k) => k,
        _ => 0,
    };
    let opts = Options {
        stage: Stage::Joint,
        ..opts.clone()
    };
    opts.check()?;
    let prep = prepare(shots, true)?;
    build(&prep, axis, &opts, odd_spec(order, axis), 0.0, start, None)
}

/// Set up the joint problem at `start` (gauge-fixed: the body frame is turned so that
/// `A_g` is symmetric) and, at the joint stage, solve it.
pub(crate) fn build(
    prep: &Prepared,
    axis: BodyAxis,
    opts: &Options,
    nl: TermsSpec,
    ridge: f64,
    start: &Start,
    base: Option<Base>,
) -> Result<FieldCalibration> {
    let known = opts.dip_deg.map(f64::to_radians);
    let dip = known.unwrap_or(start.dip_deg.to_radians());
    let q = crate::align::nearest_rotation(&start.acc.k);
    let ag = q.transpose() * start.acc.k;
    let am = q.transpose() * start.mag.k;
    let p = (q.transpose() * start.pointing_axis).normalize();
    let (og, om) = (start.acc.o, start.mag.o);
    let pa = p.dot(&axis.unit());
    if pa.is_nan() || pa <= std::f64::consts::FRAC_1_SQRT_2 {
        return Err(Error::AxisFar {
            axis,
            angle_deg: pa.clamp(-1.0, 1.0).acos().to_degrees(),
        });
    }
    let n_groups = prep.group_ids.len();
    // Each group's starting direction and a basis across it.
    let mut sum = vec![Vector3::zeros(); n_groups];
    for ((g, m), k) in prep.g.iter().zip(&prep.m).zip(&prep.group) {
        if let (Some(w), Some(k)) = (World::new(&(ag * (g - og)), &(am * (m - om))), k) {
            sum[*k] += w.coords(&p);
        }
    }
    let basis: Vec<[Vector3<f64>; 3]> = sum.iter().map(|s| across(&s.normalize())).collect();
    let scale = |v: &[Vector3<f64>], c: &Vector3<f64>| {
        (v.iter().map(|x| (x - c).norm_squared()).sum::<f64>() / v.len() as f64).sqrt()
    };
    let (sg, sm) = (scale(&prep.g, &og), scale(&prep.m, &om));
    // Temperatures centred on T0 and scaled by their rms, so the temperature terms are of
    // the order of the relative change they make (the rms is > 0: two distinct values).
    let (temp_norm, dt) = if opts.temperature.is_some() {
        let (t0, dt) = temperatures(&prep.temps, opts.temperature, opts.t0_c)?;
        let ts = (dt.iter().map(|x| x * x).sum::<f64>() / dt.len() as f64).sqrt();
        ((t0, ts), dt.iter().map(|x| x / ts).collect())
    } else {
        ((0.0, 1.0), Vec::new())
    };
    let data = Data {
        g: prep.g.iter().map(|v| (v - og) / sg).collect(),
        m: prep.m.iter().map(|v| (v - om) / sm).collect(),
        group: prep.group.clone(),
        basis,
        weights: if opts.unweighted {
            [1.0; 4]
        } else {
            crate::joint::weights(dip, base.map_or(1.0, |b| b.rho))
        },
        dt,
        ridge,
        loss_scale: base.map_or(0.0, |b| b.loss_scale),
    };
    let layout = Layout {
        n_groups,
        dip: match known {
            Some(d) => DipParam::Known(d),
            None => DipParam::Estimated,
        },
        nl,
        temp: opts.temperature,
        axis,
        full: false,
        eliminate: false,
    };
    // The temperature terms start at zero (the ellipsoid stages ignore temperature).
    let mut x = vec![0.0; layout.n()];
    x[..6].copy_from_slice(&sym_to(&(ag * sg)));
    x[layout.am()..layout.am() + 9].copy_from_slice(&row_major(&(am * sm)));
    let (u, v) = partner_axes(axis);
    x[layout.ax()] = p.dot(&u) / pa;
    x[layout.ax() + 1] = p.dot(&v) / pa;
    if layout.dip == DipParam::Estimated {
        x[layout.dip()] = dip;
    }
    let mut inner = Inner {
        data,
        layout,
        x,
        norm: [(og, sg), (om, sm)],
        temp_norm,
        group_ids: prep.group_ids.clone(),
        base: base.unwrap_or(Base {
            rho: 1.0,
            loss_scale: 0.0,
            sigma: 0.0,
        }),
    };
    let mut solve = if opts.stage == Stage::Joint {
        Some(refine(&mut inner, &[], opts)?)
    } else {
        None
    };
    if base.is_none()
        && let Some(s) = &solve
    {
        inner.base.sigma = sigma_of(s, n_groups);
        if opts.sensor_noise == SensorNoise::Estimated && !opts.unweighted {
            // The noise ratio of the sensors from the magnitude residuals of the first
            // fit, then the fit again with the weights of that ratio (from its solution).
            let le = Layout {
                eliminate: true,
                ..inner.layout
            };
            let prob = Joint::new(&inner.data, le, &[], Vector3::z());
            let (rg, rm) = prob.magnitude_rms(&le.reduce(&inner.x));
            if rg > 0.0 && rm > 0.0 {
                let rho = (rm / rg).clamp(0.1, 10.0);
                inner.data.weights = crate::joint::weights(dip, rho);
                inner.base.rho = rho;
                let s = refine(&mut inner, &[], opts)?;
                inner.base.sigma = sigma_of(&s, n_groups);
                solve = Some(s);
            }
        }
        if opts.loss == FitLoss::Cauchy {
            // (`Auto` is least squares here: the selection chooses, not a fixed fit.)
            // From the least-squares solution, the robust fit at its noise.
            let f = CAUCHY_C * inner.base.sigma.max(1e-9);
            inner.data.loss_scale = f;
            inner.base.loss_scale = f;
            solve = Some(refine(&mut inner, &[], opts)?);
        }
    }
    assemble(inner, axis, opts.stage, solve, &prep.counts)
}

/// `sqrt(2 cost / dof)` of a least-squares joint solve, `dof` the rows less every
/// parameter (the eliminated dip and group directions too).
fn sigma_of(s: &SolveSummary, n_groups: usize) -> f64 {
    let dof = s.rows.saturating_sub(s.params + 1 + 2 * n_groups).max(1);
    (2.0 * s.cost / dof as f64).sqrt()
}

/// Run the joint refinement from `inner.x` (leaving out the shots `skip`), updating
/// `inner.x`.
pub(crate) fn refine(inner: &mut Inner, skip: &[usize], opts: &Options) -> Result<SolveSummary> {
    let l = inner.layout;
    let le = Layout {
        eliminate: true,
        ..l
    };
    let mut prob = Joint::new(&inner.data, le, skip, Vector3::z());
    let mut o = trr::Options::default()
        .tol(opts.tol)
        .max_nfev(opts.max_nfev);
    if inner.data.loss_scale > 0.0 {
        o = o.loss(trr::Loss::Cauchy).f_scale(inner.data.loss_scale);
    }
    let rep = trr::least_squares(&mut prob, &le.reduce(&inner.x), None, &o).map_err(|e| {
        Error::Solver {
            stage: "joint refinement",
            cause: e,
        }
    })?;
    let (rows, params) = trr::Problem::dims(&prob);
    let (dip, groups) = prob.profile(&rep.x);
    write_back(&mut inner.x, l, &rep.x, dip, &groups);
    Ok(SolveSummary {
        converged: rep.status.is_success(),
        status: rep.status,
        method: rep.method,
        iterations: rep.iterations,
        nfev: rep.nfev,
        initial_cost: rep.initial_cost,
        cost: rep.cost,
        optimality: rep.optimality,
        rows,
        params,
    })
}

/// Back to the explicit parameters `x` (layout `l`) from the reduced solution `xr`: the
/// eliminated ones (`dip`, the groups' `(a, b)`) are their residuals' means.
pub(crate) fn write_back(
    x: &mut [f64],
    l: Layout,
    xr: &[f64],
    dip: Option<f64>,
    groups: &[[f64; 2]],
) {
    x[..l.dip()].copy_from_slice(&xr[..l.dip()]);
    if let Some(d) = dip {
        x[l.dip()] = d;
    }
    x[l.nlg()..l.grp()].copy_from_slice(&xr[l.dip()..]);
    for (k, ab) in groups.iter().enumerate() {
        x[l.grp() + 2 * k..l.grp() + 2 * k + 2].copy_from_slice(ab);
    }
}

/// A unit vector `d` and two unit vectors across it, `[d, t1, t2]`, right-handed.
fn across(d: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let e = [Vector3::x(), Vector3::y(), Vector3::z()][d.iamin()];
    let t1 = (e - d * d.dot(&e)).normalize();
    [*d, t1, d.cross(&t1)]
}

fn row_major(a: &Matrix3<f64>) -> [f64; 9] {
    let mut o = [0.0; 9];
    for r in 0..3 {
        for c in 0..3 {
            o[3 * r + c] = a[(r, c)];
        }
    }
    o
}

pub(crate) fn assemble(
    inner: Inner,
    axis: BodyAxis,
    stage: Stage,
    solve: Option<SolveSummary>,
    counts: &[usize],
) -> Result<FieldCalibration> {
    let l = inner.layout;
    let pr = l.decode(&inner.x, &Vector3::z());
    let [(cg, sg), (cm, sm)] = inner.norm;
    // Raw units: A_raw = A_n / s, O_raw = c + s O_n.
    let mut a_g = pr.ag / sg;
    let mut a_m = pr.am / sm;
    let og = cg + pr.og * sg;
    let om = cm + pr.om * sm;
    // Temperature terms in degC: `t = dT / ts`, so a term of degree k divides by ts^k, and
    // the offsets' terms are in raw units (times the sensor's scale).
    let (t0_c, ts) = inner.temp_norm;
    let raw_temp = |t: &SensorTemperature, s: f64| SensorTemperature {
        s1: t.s1 / ts,
        o1: t.o1 * (s / ts),
        s2: t.s2 / (ts * ts),
        o2: t.o2 * (s / (ts * ts)),
    };
    let (tg, tm) = (raw_temp(&pr.tg, sg), raw_temp(&pr.tm, sm));
    // Non-linear terms in raw units: evaluated at `u / s`, scaled by `s`.
    let sensor_terms = |b: Option<Basis>, c: &[[f64; 3]], s: f64| {
        b.map(|basis| SensorTerms {
            basis,
            axes: l.nl.axes,
            scale: s,
            coefficients: c.to_vec(),
        })
    };
    let terms_g = sensor_terms(l.nl.acc, &pr.cg, sg);
    let terms_m = sensor_terms(l.nl.mag, &pr.cm, sm);
    {
        // Normalise: mean calibrated norm 1 (the magnitude residuals already make it so
        // within the noise; this makes it exact). The terms act before `A`, so scaling
        // `A` scales the calibrated vectors, terms or not.
        let dt = |i: usize| inner.data.dt.get(i).map_or(0.0, |t| t * ts);
        let mean = |a: &Matrix3<f64>,
                    o: &Vector3<f64>,
                    tr: Option<&SensorTerms>,
                    t: &SensorTemperature,
                    d: &[Vector3<f64>],
                    c: &Vector3<f64>,
                    s: f64| {
            d.iter()
                .enumerate()
                .map(|(i, v)| crate::terms::correct_sensor(a, o, tr, t, &(v * s + c), dt(i)).norm())
                .sum::<f64>()
                / d.len() as f64
        };
        let kg = mean(&a_g, &og, terms_g.as_ref(), &tg, &inner.data.g, &cg, sg);
        let km = mean(&a_m, &om, terms_m.as_ref(), &tm, &inner.data.m, &cm, sm);
        if kg > 0.0 && km > 0.0 {
            a_g /= kg;
            a_m /= km;
        }
    }
    let inv = |a: &Matrix3<f64>, sensor: &'static str| {
        a.try_inverse()
            .filter(|k| k.iter().all(|v| v.is_finite()))
            .ok_or(Error::SingularCalibration { sensor })
    };
    let groups = (0..l.n_groups)
        .map(|k| {
            let [d0, t1, t2] = inner.data.basis[k];
            let ab = &inner.x[l.grp() + 2 * k..];
            let z = (1.0 - ab[0] * ab[0] - ab[1] * ab[1]).max(0.0).sqrt();
            let d = t1 * ab[0] + t2 * ab[1] + d0 * z;
            let (inc, az) = inc_az(&d);
            GroupDirection {
                id: inner.group_ids[k],
                shots: counts.get(k).copied().unwrap_or(0),
                inc_deg: inc.to_degrees(),
                az_deg: az.to_degrees(),
            }
        })
        .collect();
    Ok(FieldCalibration {
        axis,
        acc: SensorErrors::new(inv(&a_g, "accelerometer")?, og),
        mag: SensorErrors::new(inv(&a_m, "magnetometer")?, om),
        nonlinear_acc: terms_g,
        nonlinear_mag: terms_m,
        candidate: Candidate {
            spec: l.nl,
            tau: 0.0,
        },
        selection: None,
        pointing_axis: pr.p,
        dip_deg: pr.dip.to_degrees(),
        groups,
        stage,
        solve,
        temperature: l.temp.is_some().then_some(TemperatureModel {
            order: l.temp,
            t0_c,
            coefficients: ProbeTemperature { acc: tg, mag: tm },
        }),
        a_g,
        a_m,
        inner,
    })
}

impl FieldCalibration {
    /// Calibrated body-frame gravity and field of one raw reading pair recorded at
    /// `temp_c` (degC; needed when the calibration has temperature terms, ignored when
    /// not).
    pub fn correct(
        &self,
        g: &Vector3<f64>,
        m: &Vector3<f64>,
        temp_c: Option<f64>,
    ) -> Result<(Vector3<f64>, Vector3<f64>)> {
        self.correct_at(g, m, temp_c, 0)
    }

    /// [`FieldCalibration::correct`]; `index` names the shot in the error.
    pub(crate) fn correct_at(
        &self,
        g: &Vector3<f64>,
        m: &Vector3<f64>,
        temp_c: Option<f64>,
        index: usize,
    ) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let zero = SensorTemperature::default();
        let (tg, tm, dt) = match &self.temperature {
            None => (&zero, &zero, 0.0),
            Some(t) => {
                let dt = match temp_c {
                    None => {
                        return Err(Error::MissingTemperature {
                            index,
                            order: t.order,
                        });
                    }
                    Some(x) if !x.is_finite() => {
                        return Err(Error::NonFiniteTemperature { index, value: x });
                    }
                    Some(x) => x - t.t0_c,
                };
                (&t.coefficients.acc, &t.coefficients.mag, dt)
            }
        };
        let gc = crate::terms::correct_sensor(
            &self.a_g,
            &self.acc.o,
            self.nonlinear_acc.as_ref(),
            tg,
            g,
            dt,
        );
        let mc = crate::terms::correct_sensor(
            &self.a_m,
            &self.mag.o,
            self.nonlinear_mag.as_ref(),
            tm,
            m,
            dt,
        );
        Ok((gc, mc))
    }

    /// The world direction (north, east, down) of the pointing axis for one raw reading
    /// pair recorded at `temp_c`; `index` names the shot in the error.
    pub fn direction_of(
        &self,
        g: &Vector3<f64>,
        m: &Vector3<f64>,
        temp_c: Option<f64>,
        index: usize,
    ) -> Result<Vector3<f64>> {
        let (gc, mc) = self.correct_at(g, m, temp_c, index)?;
        let w = World::new(&gc, &mc).ok_or_else(|| Error::ShotFieldsParallel {
            index,
            angle_deg: crate::frame::angle(&gc, &mc).to_degrees(),
        })?;
        Ok(w.coords(&self.pointing_axis))
    }

    /// Inclination, azimuth and toolface of the pointing axis for one raw reading pair
    /// recorded at `temp_c` (degC; needed when the calibration has temperature terms).
    pub fn pointing(
        &self,
        g: &Vector3<f64>,
        m: &Vector3<f64>,
        temp_c: Option<f64>,
    ) -> Result<Pointing> {
        self.pointing_at(g, m, temp_c, 0)
    }

    fn pointing_at(
        &self,
        g: &Vector3<f64>,
        m: &Vector3<f64>,
        temp_c: Option<f64>,
        index: usize,
    ) -> Result<Pointing> {
        let w = self.direction_of(g, m, temp_c, index)?;
        let (inc, az) = inc_az(&w);
        let (gc, _) = self.correct_at(g, m, temp_c, index)?;
        let (xp, yp) = pointing_frame(self.axis, &self.pointing_axis);
        let tf = gc.dot(&yp).atan2(-gc.dot(&xp));
        Ok(Pointing {
            inc_deg: inc.to_degrees(),
            az_deg: model::wrap_360_deg(az.to_degrees()),
            tf_deg: tf.to_degrees(),
        })
    }

    /// [`FieldCalibration::pointing`] for every shot (at its `temp_c`), in input order.
    pub fn angles(&self, shots: &[Shot]) -> Result<Vec<Pointing>> {
        shots
            .iter()
            .enumerate()
            .map(|(i, s)| self.pointing_at(&s.g, &s.m, s.temp_c, i))
            .collect()
    }

    /// The rotation taking the magnetometer's own symmetric frame to the body frame (the
    /// orthogonal polar factor of `K_m^-1`) and its angle, degrees.
    pub fn inter_sensor_rotation(&self) -> (Matrix3<f64>, f64) {
        let r = crate::align::nearest_rotation(&self.a_m);
        let c = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
        (r, c.acos().to_degrees())
    }

    /// The angle between the pointing axis and the named body axis, degrees.
    pub fn axis_misalignment_deg(&self) -> f64 {
        crate::frame::angle(&self.pointing_axis, &self.axis.unit()).to_degrees()
    }

    /// The joint problem's Jacobian at this solution, in the gauge-fixed parameters the
    /// solver uses (symmetric `A_g`: full rank when the shots determine everything).
    pub fn jacobian(&self) -> NamedJacobian {
        self.named_jacobian(false)
    }

    /// The Jacobian in over-complete physical parameters: a general `A_g` (9) and a
    /// 3-component rotation of the pointing axis, so that the parameter combinations the
    /// data cannot determine (a common rotation of the body frame, the roll about the
    /// pointing axis) appear as null directions, by name.
    pub fn jacobian_physical(&self) -> NamedJacobian {
        self.named_jacobian(true)
    }

    fn named_jacobian(&self, full: bool) -> NamedJacobian {
        let inn = &self.inner;
        let l = inn.layout;
        let pr = l.decode(&inn.x, &Vector3::z());
        let (x, layout) = if full {
            let lf = Layout { full: true, ..l };
            let mut xf = vec![0.0; lf.n()];
            xf[..9].copy_from_slice(&row_major(&pr.ag));
            // Everything after A_g up to the axis is identical; the axis rotation is 0.
            xf[lf.og()..lf.ax()].copy_from_slice(&inn.x[l.og()..l.ax()]);
            xf[lf.dip()..].copy_from_slice(&inn.x[l.dip()..]);
            (xf, lf)
        } else {
            (inn.x.clone(), l)
        };
        let prob = Joint::new(&inn.data, layout, &[], pr.p);
        let (m, n) = trr::Problem::dims(&prob);
        let mut r = vec![0.0; m];
        let mut jac = vec![0.0; m * n];
        prob.eval(&x, &mut r, Some(&mut jac));
        let names = layout.names(&inn.group_ids);
        let [(_, sg), (_, sm)] = inn.norm;
        NamedJacobian {
            rows: m,
            cols: n,
            values: jac,
            residuals: r,
            names,
            x,
            raw_scale: [sg, sm],
        }
    }
}

/// One candidate's score in a selection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CandidateScore {
    /// The candidate.
    pub candidate: Candidate,
    /// Its leave-one-out accuracy on the selection's shots (one-step refits), degrees;
    /// `NaN` when its fit failed.
    pub loo_deg: f64,
    /// The standard error of that mean, degrees.
    pub se_deg: f64,
    /// The effective degrees of freedom of its non-linear terms (0 for the linear model):
    /// its complexity in the tie rule.
    pub edf: f64,
    /// The mean over held-out shots of the linear model's error less this one's, degrees.
    pub gain_deg: f64,
    /// The standard error of that mean, degrees.
    pub gain_se_deg: f64,
    /// Whether the gain is above `z` standard errors (the linear model: false).
    pub significant: bool,
    /// Why its fit failed, when it did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub failed: Option<String>,
}

/// One linear base's score in a selection.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaseScore {
    /// The loss.
    pub loss: FitLoss,
    /// Its leave-one-out accuracy (one-step refits), degrees.
    pub loo_deg: f64,
    /// The standard error of that mean, degrees.
    pub se_deg: f64,
}

/// How [`select`] chose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SelectionReport {
    /// The linear base chosen (the non-linear candidates are fitted on it).
    pub loss: FitLoss,
    /// The two bases' scores (empty when `Options::loss` fixed the base).
    pub bases: Vec<BaseScore>,
    /// The candidate chosen.
    pub chosen: Candidate,
    /// The per-component noise of a unit field estimated from the linear fit (sets the
    /// ridge rows `sigma / tau`).
    pub sigma: f64,
    /// The best score.
    pub best_deg: f64,
    /// The bar of the one-standard-error rule: the best score plus its standard error.
    pub bar_deg: f64,
    /// The number of standard errors by which terms must beat the linear model.
    pub z: f64,
    /// Every candidate, in order of simplicity.
    pub scores: Vec<CandidateScore>,
}

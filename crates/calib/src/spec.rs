//! A method as written in an experiment file (`[[methods]]`) or on the command line: one
//! enum variant per method, each with only the settings that method has, so a setting of
//! one method given to another is an error naming the key, never ignored.
//!
//! Units and defaults are defined here once, for both front doors: angles in degrees
//! (`f_scale_deg`, the robust-loss scale, defaults to 0.1 deg); the field magnitude and dip
//! of the magnitude / dip constraint rows are not settings of a method but of the stand
//! ([`Site`]), so a sweep over the dip constrains each cell to its own.

use crate::error::{Error, Result, setting};
use crate::method::{InitialGuess, Method, Objective};
use crate::method_i::MethodI;
use crate::noise::SensorNoise;
pub use crate::rbf_comp::{RbfDesign, RbfInput};
use crate::sensor_fit::{SensorFitSettings, Weighting};
use model::{Parameterisation, PhysicsOn, TemperatureOrder};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Which family of method.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MethodKind {
    /// Method I: least squares by Trust-Region-Reflective.
    Trr,
    /// Method II: minimax by SQP.
    Sqp,
    /// RBF network compensation.
    Rbf,
    /// Vector calibration (stand attitudes known): linear least squares on the readings.
    Vector,
    /// Angle-and-invariant calibration (INC and AZ recorded, no toolface).
    Invariant,
    /// Reference-free (field) calibration: the readings' physics alone.
    Field,
}

impl MethodKind {
    /// All kinds.
    pub const ALL: [MethodKind; 6] = [
        Self::Trr,
        Self::Sqp,
        Self::Rbf,
        Self::Vector,
        Self::Invariant,
        Self::Field,
    ];

    /// Its name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Trr => "trr",
            Self::Sqp => "sqp",
            Self::Rbf => "rbf",
            Self::Vector => "vector",
            Self::Invariant => "invariant",
            Self::Field => "field",
        }
    }
}

impl fmt::Display for MethodKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for MethodKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "unknown method `{s}`: expected one of trr, sqp, rbf, vector, invariant, field"
                ))
            })
    }
}

/// Where Method II starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// From Method I's solution of the same objective (the default).
    #[default]
    Trr,
    /// From the initial guess `Kg = 9.8 I`, `Km = 0.65 I`, `O = 0`.
    Naive,
}

/// Robust loss for Method I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LossName {
    /// Plain least squares.
    #[default]
    Linear,
    /// `2 (sqrt(1 + z) - 1)`.
    SoftL1,
    /// Huber.
    Huber,
    /// Cauchy.
    Cauchy,
}

macro_rules! named_enum {
    ($t:ty, $what:literal, [$($v:path => $n:literal),+ $(,)?]) => {
        impl $t {
            /// Its name in files and on the command line.
            pub fn name(self) -> &'static str {
                match self { $($v => $n),+ }
            }
        }
        impl fmt::Display for $t {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
        impl FromStr for $t {
            type Err = Error;
            fn from_str(s: &str) -> Result<Self> {
                match s {
                    $($n => Ok($v),)+
                    _ => Err(Error::Invalid(format!(
                        concat!("unknown ", $what, " `{}`: expected one of {}"),
                        s,
                        [$($n),+].join(", ")
                    ))),
                }
            }
        }
    };
}

/// How Method I weights its residual rows.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RowWeights {
    /// As the objective writes them (the paper's): the default.
    #[default]
    Unit,
    /// Each row by the inverse of its standard deviation under the sensor noise
    /// (`sigma_g`, `sigma_m`, or estimated from the residuals).
    Noise,
}

/// Which training set carries the magnitude and dip rows of Method I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ConstraintsOn {
    /// The azimuth set (the tilt set when the objective has no azimuth set): the default.
    #[default]
    Azimuth,
    /// The tilt set.
    Tilt,
    /// Both.
    Both,
}

impl From<ConstraintsOn> for PhysicsOn {
    fn from(c: ConstraintsOn) -> Self {
        match c {
            ConstraintsOn::Azimuth => PhysicsOn::Azimuth,
            ConstraintsOn::Tilt => PhysicsOn::Tilt,
            ConstraintsOn::Both => PhysicsOn::Both,
        }
    }
}

/// The least-squares algorithm of Method I.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algorithm {
    /// Levenberg-Marquardt when nothing is bounded (every calibration objective), else
    /// Trust-Region-Reflective: the default.
    #[default]
    Auto,
    /// Trust-Region-Reflective (Coleman-Li), as the paper's `lsqnonlin` and scipy's `trf`.
    Trf,
    /// Levenberg-Marquardt (More, MINPACK `lmder`).
    Lm,
}

named_enum!(Algorithm, "algorithm", [Algorithm::Auto => "auto", Algorithm::Trf => "trf", Algorithm::Lm => "lm"]);

/// How Method I scales its variables (`x_scale`): the trust region is a ball in the scaled
/// variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum XScaleName {
    /// By the Jacobian's column norms, updated to their running maximum (Moré's scaling,
    /// MINPACK `mode = 1`, scipy's `x_scale = 'jac'`): the default
    /// (crate::method_i::METHOD_I_X_SCALE says why).
    #[default]
    Jacobian,
    /// The parameters' raw units (scipy's `x_scale = 1`, MATLAB's default).
    Unit,
}

named_enum!(XScaleName, "x_scale", [XScaleName::Jacobian => "jacobian", XScaleName::Unit => "unit"]);
named_enum!(Start, "start", [Start::Trr => "trr", Start::Naive => "naive"]);
named_enum!(FieldStage, "stage", [
    FieldStage::Ellipsoid => "ellipsoid",
    FieldStage::Aligned => "aligned",
    FieldStage::Joint => "joint"
]);
named_enum!(RowWeights, "row weighting", [RowWeights::Unit => "unit", RowWeights::Noise => "noise"]);
named_enum!(ConstraintsOn, "training set", [
    ConstraintsOn::Azimuth => "azimuth",
    ConstraintsOn::Tilt => "tilt",
    ConstraintsOn::Both => "both",
]);
named_enum!(LossName, "loss", [
    LossName::Linear => "linear",
    LossName::SoftL1 => "soft-l1",
    LossName::Huber => "huber",
    LossName::Cauchy => "cauchy",
]);
named_enum!(RbfInput, "RBF input", [RbfInput::Angles => "angles", RbfInput::Sensors => "sensors"]);
named_enum!(RbfDesign, "RBF design", [
    RbfDesign::Exact => "exact",
    RbfDesign::Ridge => "ridge",
    RbfDesign::Ols => "ols",
]);

/// What a method needs to know about the stand it calibrates, beyond the data: the earth
/// field of the magnitude and dip constraint rows, and whether to compute the
/// identifiability report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Earth field magnitude B (raw magnetometer units of the true field).
    pub b: f64,
    /// Magnetic dip, degrees (positive down).
    pub dip_deg: f64,
    /// Compute the identifiability report (an SVD per fit: off in Monte-Carlo loops).
    pub identify: bool,
}

impl Site {
    /// The earth field (B, DIP) of the site.
    pub fn field(&self) -> model::EarthField {
        model::EarthField::from_degrees(self.b, self.dip_deg)
    }
}

impl Default for Site {
    /// B = 1, DIP = 60 deg (the paper scenario's assumptions), identifiability on.
    fn default() -> Self {
        Self {
            b: 1.0,
            dip_deg: 60.0,
            identify: true,
        }
    }
}

/// Method I settings (`method = "trr"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrrSpec {
    /// Objective.
    #[serde(default = "default_objective")]
    pub objective: Objective,
    /// Parameterisation.
    #[serde(default = "default_param")]
    pub param: Parameterisation,
    /// Least-squares algorithm.
    #[serde(default)]
    pub algorithm: Algorithm,
    /// Variable scaling of the solver.
    #[serde(default)]
    pub x_scale: XScaleName,
    /// Robust loss.
    #[serde(default)]
    pub loss: LossName,
    /// Soft margin of a robust loss, degrees of angle error.
    #[serde(default = "default_f_scale_deg")]
    pub f_scale_deg: f64,
    /// Tolerance (ftol = xtol = gtol).
    #[serde(default)]
    pub tol: Option<f64>,
    /// Evaluation budget.
    #[serde(default)]
    pub max_nfev: Option<usize>,
    /// Weights of the tilt and azimuth rows of the joint objective.
    #[serde(default = "unit_weights")]
    pub joint_weights: (f64, f64),
    /// Weight of the magnitude rows `|G| - 1`, `(|M| - B) / B` (0: off).
    #[serde(default)]
    pub magnitude_weight: f64,
    /// Weight of the dip rows `asin(G.M / |G||M|) - DIP` (0: off).
    #[serde(default)]
    pub dip_weight: f64,
    /// Initial guess.
    #[serde(default)]
    pub initial: InitialGuess,
    /// Temperature terms to fit: `none` (default), `linear`, `quadratic`.
    #[serde(default)]
    pub temperature: TemperatureOrder,
    /// Row weighting: `unit` (default) or `noise`.
    #[serde(default)]
    pub row_weights: RowWeights,
    /// Accelerometer noise, raw units per component, for `row_weights = "noise"` (absent:
    /// estimated from the residuals).
    #[serde(default)]
    pub sigma_g: Option<f64>,
    /// Magnetometer noise, raw units per component (see `sigma_g`).
    #[serde(default)]
    pub sigma_m: Option<f64>,
    /// Which training set carries the magnitude and dip rows: `azimuth` (default), `tilt`
    /// or `both`.
    #[serde(default)]
    pub constraints_on: ConstraintsOn,
}

/// Method II settings (`method = "sqp"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SqpSpec {
    /// Objective.
    #[serde(default = "default_objective")]
    pub objective: Objective,
    /// Parameterisation.
    #[serde(default = "default_param")]
    pub param: Parameterisation,
    /// Optimality tolerance.
    #[serde(default)]
    pub tol: Option<f64>,
    /// Evaluation budget.
    #[serde(default)]
    pub max_nfev: Option<usize>,
    /// Where it starts.
    #[serde(default)]
    pub start: Start,
    /// Weights of the tilt and azimuth errors of the joint objective.
    #[serde(default = "unit_weights")]
    pub joint_weights: (f64, f64),
    /// Weight of the magnitude constraint rows (0: off).
    #[serde(default)]
    pub magnitude_weight: f64,
    /// Weight of the dip constraint rows (0: off).
    #[serde(default)]
    pub dip_weight: f64,
    /// Initial guess.
    #[serde(default)]
    pub initial: InitialGuess,
    /// Temperature terms to fit: `none` (default), `linear`, `quadratic`.
    #[serde(default)]
    pub temperature: TemperatureOrder,
}

/// RBF compensation settings (`method = "rbf"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RbfSpec {
    /// Input variant.
    #[serde(default)]
    pub rbf_input: RbfInput,
    /// Design.
    #[serde(default)]
    pub rbf_design: RbfDesign,
    /// Spread (default 1, newrbe's, unless `cv` picks it).
    #[serde(default)]
    pub spread: Option<f64>,
    /// Choose the spread by leave-one-out cross-validation.
    #[serde(default)]
    pub cv: bool,
    /// Ridge parameter.
    #[serde(default)]
    pub lambda: Option<f64>,
    /// OLS neuron budget.
    #[serde(default)]
    pub max_neurons: Option<usize>,
    /// Standardise the inputs (off by default, as the paper).
    #[serde(default)]
    pub standardise: bool,
}

/// Vector calibration settings (`method = "vector"`): the stand records INC, AZ and TF.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VectorSpec {
    /// Parameterisation.
    #[serde(default = "default_param")]
    pub param: Parameterisation,
    /// Temperature terms to fit: `none` (default), `linear`, `quadratic`.
    #[serde(default)]
    pub temperature: TemperatureOrder,
}

/// Angle-and-invariant calibration settings (`method = "invariant"`): the stand records
/// INC and AZ, not the toolface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InvariantSpec {
    /// Parameterisation.
    #[serde(default = "default_param")]
    pub param: Parameterisation,
    /// Accelerometer noise, raw units per component (absent: estimated from the residuals).
    #[serde(default)]
    pub sigma_g: Option<f64>,
    /// Magnetometer noise, raw units per component (absent: estimated).
    #[serde(default)]
    pub sigma_m: Option<f64>,
    /// Tolerance (ftol = xtol = gtol).
    #[serde(default)]
    pub tol: Option<f64>,
    /// Evaluation budget.
    #[serde(default)]
    pub max_nfev: Option<usize>,
    /// Initial guess.
    #[serde(default)]
    pub initial: InitialGuess,
    /// Temperature terms to fit: `none` (default), `linear`, `quadratic`.
    #[serde(default)]
    pub temperature: TemperatureOrder,
}

/// How far the reference-free calibration goes (`stage` of `method = "field"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FieldStage {
    /// Ellipsoid fit per sensor and the rotation between them from the dip.
    Ellipsoid,
    /// As `ellipsoid`, plus the probe axis from the same-direction groups.
    Aligned,
    /// As `aligned`, then everything refined at once by TRR (the default).
    #[default]
    Joint,
}

impl From<FieldStage> for field::Stage {
    fn from(s: FieldStage) -> Self {
        match s {
            FieldStage::Ellipsoid => Self::Ellipsoid,
            FieldStage::Aligned => Self::Aligned,
            FieldStage::Joint => Self::Joint,
        }
    }
}

impl From<field::Stage> for FieldStage {
    fn from(s: field::Stage) -> Self {
        match s {
            field::Stage::Ellipsoid => Self::Ellipsoid,
            field::Stage::Aligned => Self::Aligned,
            field::Stage::Joint => Self::Joint,
        }
    }
}

/// Default angle within which two stand positions' reference directions count as one
/// target, degrees: a stand repeats a setting to about 0.01 deg, so 0.05 deg joins repeats
/// and keeps any two distinct settings of a stand (steps of a degree or more) apart.
pub const DEFAULT_GROUP_TOL_DEG: f64 = 0.05;

fn default_group_tol_deg() -> f64 {
    DEFAULT_GROUP_TOL_DEG
}

/// Reference-free calibration settings (`method = "field"`): the stand's readings fitted
/// without its reference angles (the `field` crate's calibration), its INC and AZ used only
/// to group the positions that point the same way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSpec {
    /// How far it goes.
    #[serde(default)]
    pub stage: FieldStage,
    /// Use the site's dip instead of estimating it.
    #[serde(default)]
    pub known_dip: bool,
    /// Positions whose reference directions agree within this angle form a group, degrees.
    #[serde(default = "default_group_tol_deg")]
    pub group_tol_deg: f64,
    /// Tolerance of the joint refinement.
    #[serde(default)]
    pub tol: Option<f64>,
    /// Evaluation budget of the joint refinement.
    #[serde(default)]
    pub max_nfev: Option<usize>,
    /// Temperature terms of the joint refinement: `none` (default), `linear`, `quadratic`.
    #[serde(default)]
    pub temperature: TemperatureOrder,
}

impl Default for FieldSpec {
    fn default() -> Self {
        Self {
            stage: FieldStage::Joint,
            known_dip: false,
            group_tol_deg: default_group_tol_deg(),
            tol: None,
            max_nfev: None,
            temperature: TemperatureOrder::None,
        }
    }
}

/// A fully specified method: one variant per method, tagged by `method`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase")]
pub enum MethodSpec {
    /// Method I.
    Trr(TrrSpec),
    /// Method II.
    Sqp(SqpSpec),
    /// RBF compensation.
    Rbf(RbfSpec),
    /// Vector calibration.
    Vector(VectorSpec),
    /// Angle-and-invariant calibration.
    Invariant(InvariantSpec),
    /// Reference-free (field) calibration.
    Field(FieldSpec),
}

fn default_objective() -> Objective {
    Objective::Tilt
}
fn default_param() -> Parameterisation {
    Parameterisation::Symmetric
}
fn default_f_scale_deg() -> f64 {
    DEFAULT_F_SCALE_DEG
}
fn unit_weights() -> (f64, f64) {
    (1.0, 1.0)
}

/// The default soft margin of a robust loss, degrees.
pub const DEFAULT_F_SCALE_DEG: f64 = 0.1;

impl TrrSpec {
    /// Defaults for everything but the objective and parameterisation.
    pub fn new(objective: Objective, param: Parameterisation) -> Self {
        Self {
            objective,
            param,
            algorithm: Algorithm::Auto,
            x_scale: XScaleName::Jacobian,
            loss: LossName::Linear,
            f_scale_deg: DEFAULT_F_SCALE_DEG,
            tol: None,
            max_nfev: None,
            joint_weights: (1.0, 1.0),
            magnitude_weight: 0.0,
            dip_weight: 0.0,
            initial: InitialGuess::default(),
            temperature: TemperatureOrder::None,
            row_weights: RowWeights::Unit,
            sigma_g: None,
            sigma_m: None,
            constraints_on: ConstraintsOn::Azimuth,
        }
    }

    /// The trr options this spec asks for.
    pub fn options(&self) -> Result<trr::Options> {
        let mut o = trr::Options::default().x_scale(match self.x_scale {
            XScaleName::Jacobian => crate::method_i::METHOD_I_X_SCALE,
            XScaleName::Unit => trr::XScale::default(),
        });
        if let Some(t) = self.tol {
            o = o.tol(t);
        }
        if let Some(n) = self.max_nfev {
            o = o.max_nfev(n);
        }
        o = o
            .method(match self.algorithm {
                Algorithm::Auto => trr::Method::Auto,
                Algorithm::Trf => trr::Method::Trf,
                Algorithm::Lm => trr::Method::Lm,
            })
            .loss(match self.loss {
                LossName::Linear => trr::Loss::Linear,
                LossName::SoftL1 => trr::Loss::SoftL1,
                LossName::Huber => trr::Loss::Huber,
                LossName::Cauchy => trr::Loss::Cauchy,
            })
            .f_scale(self.f_scale_deg.to_radians());
        Ok(o.check()?)
    }
}

impl SqpSpec {
    /// Defaults for everything but the objective and parameterisation.
    pub fn new(objective: Objective, param: Parameterisation) -> Self {
        Self {
            objective,
            param,
            tol: None,
            max_nfev: None,
            start: Start::Trr,
            joint_weights: (1.0, 1.0),
            magnitude_weight: 0.0,
            dip_weight: 0.0,
            initial: InitialGuess::default(),
            temperature: TemperatureOrder::None,
        }
    }

    /// The Method I fit this method starts from (`start = "trr"`): the same objective,
    /// parameterisation, weights and initial guess, scipy's default tolerances. A runner
    /// that has already fitted an equal spec can hand its fit over instead of solving it
    /// again.
    pub fn start_spec(&self) -> Option<TrrSpec> {
        (self.start == Start::Trr).then(|| TrrSpec {
            joint_weights: self.joint_weights,
            magnitude_weight: self.magnitude_weight,
            dip_weight: self.dip_weight,
            initial: self.initial,
            temperature: self.temperature,
            ..TrrSpec::new(self.objective, self.param)
        })
    }
}

impl Default for RbfSpec {
    fn default() -> Self {
        Self {
            rbf_input: RbfInput::Angles,
            rbf_design: RbfDesign::Exact,
            spread: None,
            cv: false,
            lambda: None,
            max_neurons: None,
            standardise: false,
        }
    }
}

fn check_positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(setting(name, format!("must be a positive number, got {v}")))
    }
}

fn check_max_nfev(max_nfev: Option<usize>) -> Result<()> {
    match max_nfev {
        Some(0) => Err(setting("max_nfev", "must be at least 1, got 0")),
        _ => Ok(()),
    }
}

fn check_sensor_model(
    tol: Option<f64>,
    joint_weights: (f64, f64),
    magnitude_weight: f64,
    dip_weight: f64,
    initial: &InitialGuess,
) -> Result<()> {
    if let Some(t) = tol {
        check_positive("tol", t)?;
    }
    let (a, b) = joint_weights;
    if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0 && a + b > 0.0) {
        return Err(setting(
            "joint_weights",
            format!("must be two non-negative numbers, not both zero, got ({a}, {b})"),
        ));
    }
    for (name, w) in [
        ("magnitude_weight", magnitude_weight),
        ("dip_weight", dip_weight),
    ] {
        if !(w.is_finite() && w >= 0.0) {
            return Err(setting(name, format!("must be >= 0, got {w}")));
        }
    }
    check_positive("initial.kg", initial.kg)?;
    check_positive("initial.km", initial.km)
}

/// The noise of `sigma_g`, `sigma_m`: both given (positive), or neither (estimated).
fn check_noise(sigma_g: Option<f64>, sigma_m: Option<f64>) -> Result<Option<SensorNoise>> {
    match (sigma_g, sigma_m) {
        (None, None) => Ok(None),
        (Some(g), Some(m)) => {
            check_positive("sigma_g", g)?;
            check_positive("sigma_m", m)?;
            Ok(Some(SensorNoise {
                sigma_g: g,
                sigma_m: m,
            }))
        }
        (g, _) => Err(setting(
            if g.is_some() { "sigma_m" } else { "sigma_g" },
            "missing: sigma_g and sigma_m go together: give both (the raw noise of each sensor) or neither (estimated from the residuals)",
        )),
    }
}

fn physics(site: &Site, magnitude_weight: f64, dip_weight: f64) -> Option<model::Physics> {
    (magnitude_weight > 0.0 || dip_weight > 0.0).then_some(model::Physics {
        b: site.b,
        dip: site.dip_deg.to_radians(),
        w_magnitude: magnitude_weight,
        w_dip: dip_weight,
    })
}

impl MethodSpec {
    /// The temperature terms it fits (`none` for RBF compensation, which has none).
    pub fn temperature(&self) -> TemperatureOrder {
        match self {
            Self::Trr(s) => s.temperature,
            Self::Sqp(s) => s.temperature,
            Self::Rbf(_) => TemperatureOrder::None,
            Self::Vector(s) => s.temperature,
            Self::Invariant(s) => s.temperature,
            Self::Field(s) => s.temperature,
        }
    }

    /// Its kind.
    pub fn kind(&self) -> MethodKind {
        match self {
            Self::Trr(_) => MethodKind::Trr,
            Self::Sqp(_) => MethodKind::Sqp,
            Self::Rbf(_) => MethodKind::Rbf,
            Self::Vector(_) => MethodKind::Vector,
            Self::Invariant(_) => MethodKind::Invariant,
            Self::Field(_) => MethodKind::Field,
        }
    }

    /// The objective of an angle-residual method (`None` for RBF and vector; the vector
    /// method is judged against both training sets, as the joint objective).
    pub fn objective(&self) -> Option<Objective> {
        match self {
            Self::Trr(s) => Some(s.objective),
            Self::Sqp(s) => Some(s.objective),
            Self::Rbf(_) | Self::Vector(_) | Self::Invariant(_) | Self::Field(_) => None,
        }
    }

    /// The parameterisation of a sensor-model method (`None` for RBF).
    pub fn param(&self) -> Option<Parameterisation> {
        match self {
            Self::Trr(s) => Some(s.param),
            Self::Sqp(s) => Some(s.param),
            Self::Vector(s) => Some(s.param),
            Self::Invariant(s) => Some(s.param),
            Self::Field(_) => Some(Parameterisation::Full),
            Self::Rbf(_) => None,
        }
    }

    /// The parameter directions its fit never determines by construction (the gauges of
    /// docs/MODEL.md section 2), for the methods that report identifiability (`None`:
    /// RBF, vector, two-stage).
    pub fn known_gauges(&self) -> Option<usize> {
        use crate::method::known_gauges;
        match self {
            Self::Trr(t) => known_gauges(t.objective, t.param, t.magnitude_weight > 0.0),
            Self::Sqp(q) => known_gauges(q.objective, q.param, q.magnitude_weight > 0.0),
            Self::Invariant(s) => known_gauges(Objective::Joint, s.param, true),
            Self::Rbf(_) | Self::Vector(_) | Self::Field(_) => None,
        }
    }

    /// Whether its calibration gives azimuths.
    pub fn has_azimuth(&self) -> bool {
        self.objective().is_none_or(Objective::has_mag)
    }

    /// Whether its fit uses the reference azimuths of the azimuth set (so a near-vertical
    /// position there, whose azimuth is ill-defined, must be refused or dropped): the
    /// vector and reference-free methods fit readings and take any position.
    pub fn fits_reference_azimuths(&self) -> bool {
        self.has_azimuth() && !matches!(self, Self::Vector(_) | Self::Field(_))
    }

    /// Training positions needed at the least (one per free parameter of a stage).
    pub fn min_positions(&self) -> usize {
        if let Self::Field(_) = self {
            // each sensor's ellipsoid has 9 parameters, one equation per reading
            return 9;
        }
        match (self.param(), self.objective()) {
            (Some(p), Some(Objective::Azimuth)) => 2 * p.n_sensor(),
            (Some(p), Some(_)) => p.n_sensor(),
            // 12 parameters per sensor from 3 components per reading
            (Some(p), None) => p.n_sensor().div_ceil(3) + 1,
            _ => 1,
        }
    }

    /// A description for tables when no label is given (`trr tilt symmetric`).
    pub fn describe(&self) -> String {
        match self {
            Self::Trr(s) => format!("trr {} {}", s.objective, s.param),
            Self::Sqp(s) => format!("sqp {} {}", s.objective, s.param),
            Self::Rbf(s) => format!(
                "rbf {} {}{}",
                s.rbf_input,
                s.rbf_design,
                if s.cv { " cv" } else { "" }
            ),
            Self::Vector(s) => format!("vector {}", s.param),
            Self::Invariant(s) => format!("invariant {}", s.param),
            Self::Field(s) => format!("field {}", s.stage.name()),
        }
    }

    /// Check the values; one message per field, naming it.
    pub fn validate(&self) -> Result<()> {
        match self {
            Self::Trr(s) => {
                check_positive("f_scale_deg", s.f_scale_deg)?;
                check_max_nfev(s.max_nfev)?;
                let noise = check_noise(s.sigma_g, s.sigma_m)?;
                if noise.is_some() && s.row_weights == RowWeights::Unit {
                    return Err(setting(
                        "row_weights",
                        "sigma_g and sigma_m are the noise of row_weights = \"noise\": with unit weights (the default) they would be ignored; give row_weights = \"noise\"",
                    ));
                }
                check_sensor_model(
                    s.tol,
                    s.joint_weights,
                    s.magnitude_weight,
                    s.dip_weight,
                    &s.initial,
                )
            }
            Self::Sqp(s) => {
                check_max_nfev(s.max_nfev)?;
                check_sensor_model(
                    s.tol,
                    s.joint_weights,
                    s.magnitude_weight,
                    s.dip_weight,
                    &s.initial,
                )
            }
            Self::Rbf(s) => {
                if let Some(v) = s.spread {
                    check_positive("spread", v)?;
                }
                if let Some(l) = s.lambda
                    && !(l.is_finite() && l >= 0.0)
                {
                    return Err(setting("lambda", format!("must be >= 0, got {l}")));
                }
                if s.max_neurons == Some(0) {
                    return Err(setting("max_neurons", "must be at least 1, got 0"));
                }
                Ok(())
            }
            Self::Vector(_) => Ok(()),
            Self::Field(s) => {
                check_positive("group_tol_deg", s.group_tol_deg)?;
                if let Some(t) = s.tol {
                    check_positive("tol", t)?;
                }
                check_max_nfev(s.max_nfev)?;
                if s.temperature.is_some() && s.stage != FieldStage::Joint {
                    return Err(setting(
                        "temperature",
                        format!(
                            "\"{}\" is fitted in the joint refinement: it needs stage = \"joint\", not \"{}\"",
                            s.temperature.name(),
                            s.stage.name()
                        ),
                    ));
                }
                Ok(())
            }
            Self::Invariant(s) => {
                if let Some(t) = s.tol {
                    check_positive("tol", t)?;
                }
                check_noise(s.sigma_g, s.sigma_m)?;
                check_positive("initial.kg", s.initial.kg)?;
                check_positive("initial.km", s.initial.km)
            }
        }
    }

    /// Build the method for a stand with the given earth field.
    pub fn build(&self, site: &Site) -> Result<Box<dyn Method + Send + Sync>> {
        self.validate()?;
        match self {
            Self::Trr(s) => Ok(Box::new(MethodI {
                settings: SensorFitSettings {
                    objective: s.objective,
                    param: s.param,
                    initial: s.initial,
                    joint_weights: s.joint_weights,
                    identify: site.identify,
                    covariance: site.identify,
                    physics: physics(site, s.magnitude_weight, s.dip_weight),
                    temperature: s.temperature,
                    physics_on: s.constraints_on.into(),
                    weighting: match s.row_weights {
                        RowWeights::Unit => Weighting::Unit,
                        RowWeights::Noise => Weighting::Noise(check_noise(s.sigma_g, s.sigma_m)?),
                    },
                    field: site.field(),
                },
                options: s.options()?,
            })),
            Self::Sqp(s) => {
                let mut options = sqp::Options::default();
                if let Some(t) = s.tol {
                    options = options.tol_optimality(t);
                }
                if let Some(n) = s.max_nfev {
                    options = options.max_nfev(n);
                }
                let trr_options = match s.start_spec() {
                    Some(t) => t.options()?,
                    None => trr::Options::default(),
                };
                Ok(Box::new(crate::method_ii::MethodII {
                    settings: SensorFitSettings {
                        objective: s.objective,
                        param: s.param,
                        initial: s.initial,
                        joint_weights: s.joint_weights,
                        identify: site.identify,
                        covariance: site.identify,
                        physics: physics(site, s.magnitude_weight, s.dip_weight),
                        temperature: s.temperature,
                        physics_on: PhysicsOn::Azimuth,
                        weighting: Weighting::Unit,
                        field: site.field(),
                    },
                    options: options.check()?,
                    start: match s.start {
                        Start::Trr => crate::method_ii::StartFrom::MethodI,
                        Start::Naive => crate::method_ii::StartFrom::Naive,
                    },
                    trr_options,
                }))
            }
            Self::Invariant(s) => {
                let mut options = trr::Options::default().method(trr::Method::Auto);
                if let Some(t) = s.tol {
                    options = options.tol(t);
                }
                if let Some(n) = s.max_nfev {
                    options = options.max_nfev(n);
                }
                Ok(Box::new(crate::invariant::InvariantMethod {
                    param: s.param,
                    field: site.field(),
                    noise: check_noise(s.sigma_g, s.sigma_m)?,
                    initial: s.initial,
                    temperature: s.temperature,
                    identify: site.identify,
                    options: options.check()?,
                }))
            }
            Self::Field(s) => Ok(Box::new(crate::field_method::FieldMethod {
                stage: s.stage.into(),
                known_dip: s.known_dip,
                dip_deg: site.dip_deg,
                b: site.b,
                group_tol_deg: s.group_tol_deg,
                tol: s.tol,
                max_nfev: s.max_nfev,
                temperature: s.temperature,
                identify: site.identify,
            })),
            Self::Vector(s) => Ok(Box::new(crate::vector::VectorMethod {
                param: s.param,
                field: model::EarthField::from_degrees(site.b, site.dip_deg),
                temperature: s.temperature,
            })),
            Self::Rbf(s) => {
                let d = crate::rbf_comp::RbfMethod::default();
                Ok(Box::new(crate::rbf_comp::RbfMethod {
                    input: s.rbf_input,
                    design: s.rbf_design,
                    spread: s.spread.unwrap_or(d.spread),
                    cv: s.cv,
                    lambda: s.lambda.unwrap_or(d.lambda),
                    max_neurons: s.max_neurons.unwrap_or(d.max_neurons),
                    standardise: s.standardise,
                }))
            }
        }
    }
}

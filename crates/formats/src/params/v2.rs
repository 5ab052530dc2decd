//! The version-2 document (`incal-params/2`): its serde shape. The conversions from and to
//! the calibration types are calib's (`calib::file`), so this crate needs no solver.
//!
//! Every matrix is an array of rows and says so in its key (`Kg_row_major`,
//! `centres_row_major`); angles are degrees and costs degrees or degrees squared, the unit in
//! the key (`Kg_mis_xy_deg`, `final_cost_deg2`); unknown keys are errors. The calibration
//! is a plain object with a `kind` and the keys of that kind (not a serde-tagged enum, which
//! would buffer the object and report a wrong value at its end rather than at its key).

use super::temperature::TemperatureV2;
use model::Parameterisation;
use serde::de::{MapAccess, Visitor};
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A whole version-2 parameter file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DocumentV2 {
    /// `incal-params/2`.
    pub format: String,
    /// What it takes to turn raw outputs into angles.
    pub calibration: CalibrationV2,
    /// How the calibration was obtained.
    pub report: ReportV2,
}

/// Which kind of calibration.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum KindV2 {
    /// Sensor model: `K`, `O` per sensor.
    Sensor,
    /// RBF network compensation.
    Rbf,
}

/// The input variant of an RBF compensation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RbfInputV2 {
    /// Input the uncorrected `[INC, AZ]` in degrees, output their errors.
    Angles,
    /// Input the six raw readings, output `[INC, sin AZ, cos AZ]`.
    Sensors,
}

/// The `calibration` object. A `sensor` calibration has `parameterisation`, `acc` and
/// optionally `mag` and `temperature`; an `rbf` one has `input` and `network`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationV2 {
    /// `sensor` or `rbf`.
    pub kind: KindV2,
    /// How the fit parameterised K (sensor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parameterisation: Option<Parameterisation>,
    /// Accelerometer (sensor).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub acc: Option<AccV2>,
    /// Magnetometer (sensor; absent for a tilt-only calibration).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mag: Option<MagV2>,
    /// Temperature coefficients (sensor; absent without a temperature model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<TemperatureV2>,
    /// RBF input variant (rbf).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub input: Option<RbfInputV2>,
    /// The network (rbf).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub network: Option<NetworkV2>,
}

/// The accelerometer: `G' = Kg G + Og`, raw units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccV2 {
    /// `Kg`, rows `[[Kxx, Kxy, Kxz], [Kyx, ...], ...]`.
    #[serde(rename = "Kg_row_major")]
    pub k_row_major: [[f64; 3]; 3],
    /// `Og = [x, y, z]`.
    #[serde(rename = "Og")]
    pub o: [f64; 3],
}

/// The magnetometer: `M'' = Km M + Om`, raw units.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MagV2 {
    /// `Km`, rows.
    #[serde(rename = "Km_row_major")]
    pub k_row_major: [[f64; 3]; 3],
    /// `Om = [x, y, z]`.
    #[serde(rename = "Om")]
    pub o: [f64; 3],
}

/// An RBF network: `y_o = bias_o + sum_j weights[o][j] exp(-(|z(x) - c_j| b_j)^2)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NetworkV2 {
    /// Input dimension.
    pub n_inputs: usize,
    /// Output dimension.
    pub n_outputs: usize,
    /// One row per neuron, `n_inputs` values each (in the standardised space).
    pub centres_row_major: Vec<Vec<f64>>,
    /// First-layer bias per neuron (`sqrt(ln 2) / spread`).
    pub b: Vec<f64>,
    /// One row per output, one value per neuron.
    pub weights_row_major: Vec<Vec<f64>>,
    /// Output bias, one per output.
    pub bias: Vec<f64>,
    /// Input z-score, if the network standardises its inputs.
    pub standardisation: Option<StandardisationV2>,
}

/// Input z-score `(x - mean) / scale`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandardisationV2 {
    /// Per-input mean.
    pub mean: Vec<f64>,
    /// Per-input scale.
    pub scale: Vec<f64>,
}

/// The `report` object.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportV2 {
    /// Method (`trr`, `sqp`, `rbf`, ...).
    pub method: String,
    /// Objective.
    pub objective: String,
    /// Parameterisation, or the RBF design.
    pub parameterisation: String,
    /// Where the solver started, in words.
    pub start: String,
    /// Solver runs, in order.
    pub stages: Vec<StageV2>,
    /// Fitted parameters by name, in the fit's order; the `axes` angles in degrees
    /// (`Kg_mis_xy_deg`).
    pub parameters: NamedValues,
    /// Identifiability at the solution.
    pub identifiability: Option<IdentifiabilityV2>,
    /// |inclination error| on the training set, degrees.
    pub train_inclination_deg: Option<StatsV2>,
    /// |azimuth error| on the training set, degrees.
    pub train_azimuth_deg: Option<StatsV2>,
    /// Equioscillation check of a minimax fit.
    pub equioscillation: Option<EquioscillationV2>,
    /// The covariance of the fitted parameters at the optimum (absent: not computed, an
    /// RBF compensation, or a file written before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<CovarianceV2>,
    /// Things a user should know.
    pub warnings: Vec<String>,
}

/// How a covariance was estimated (calib's `covariance::Estimator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EstimatorV2 {
    /// `s^2 (J^T J)^+` with `s^2` estimated from the residuals (rows weighted by their
    /// noise).
    GaussNewton,
    /// `H^+ (sum_c g_c g_c^T / (1 - h_c)) H^+` (rows not weighted by their noise; Method
    /// II's least-squares linearisation).
    Sandwich,
}

/// The `report.covariance` object: the covariance of the calibration's parameters, in the
/// layout of [`covariance_names`] (each sensor's K part and O in the parameterisation's
/// order, then its temperature terms; the `axes` angles in degrees, so their rows and
/// columns in degrees), in the gauge the file's conventions fix (mean |G| = 1, mean |M| =
/// `field_norm` over the training readings; a `symmetric` K has no rotation gauge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CovarianceV2 {
    /// `gauss-newton` or `sandwich`.
    pub estimator: EstimatorV2,
    /// The parameters of the rows and columns, in order.
    pub names: Vec<String>,
    /// One row per parameter.
    pub matrix_row_major: Vec<Vec<f64>>,
    /// The field magnitude B that `Km` is normalised to (the calibrated field's mean norm).
    pub field_norm: f64,
}

/// Relative asymmetry a covariance may have: `|C_ij - C_ji| <= 1e-9 sqrt(C_ii C_jj)`. The
/// writer prints the shortest decimals that read back exactly, so a matrix written
/// symmetric reads back symmetric to the bit; 1e-9 admits another writer's rounding to
/// about nine digits and nothing that could change a derived ellipse.
pub const COVARIANCE_SYMMETRY_RTOL: f64 = 1e-9;

/// The parameter names a sensor calibration's covariance has, in order (`None` for an RBF
/// calibration or one without `parameterisation`): per sensor (`Kg`/`Og`, then `Km`/`Om`
/// when the calibration has a magnetometer) the parameterisation's names, the `axes`
/// angles with `_deg`, then that sensor's temperature terms when `calibration.temperature`
/// has them (`Kg_s1_x`, ..., `Og_o1_z`, and the second order's).
pub fn covariance_names(c: &CalibrationV2) -> Option<Vec<String>> {
    let param = c.parameterisation.filter(|_| c.kind == KindV2::Sensor)?;
    let order = |t: Option<&super::temperature::SensorTemperatureV2>| match t {
        None => model::TemperatureOrder::None,
        Some(t) if t.k2_per_c2.is_some() || t.o2_per_c2.is_some() => {
            model::TemperatureOrder::Quadratic
        }
        Some(_) => model::TemperatureOrder::Linear,
    };
    let mut v = Vec::new();
    let mut sensor = |k: &str, o: &str, t: model::TemperatureOrder| {
        for n in param.sensor_names(k, o) {
            v.push(if super::units::is_axes_angle(&n) {
                format!("{n}_deg")
            } else {
                n
            });
        }
        v.extend(t.names(k, o));
    };
    sensor("Kg", "Og", order(c.temperature.as_ref().map(|t| &t.acc)));
    if c.mag.is_some() {
        sensor(
            "Km",
            "Om",
            order(c.temperature.as_ref().and_then(|t| t.mag.as_ref())),
        );
    }
    Some(v)
}

impl CovarianceV2 {
    /// Check it against the calibration it belongs to: a sensor calibration; the names
    /// those of [`covariance_names`] in order; the matrix square of that size, finite,
    /// symmetric within [`COVARIANCE_SYMMETRY_RTOL`], with a non-negative diagonal;
    /// `field_norm` a positive number. Keys from the document root
    /// (`report.covariance.matrix_row_major[2][5]`).
    pub fn validate(&self, c: &CalibrationV2) -> Result<(), crate::error::DocError> {
        use crate::error::{DocError, excerpt};
        let key = "report.covariance";
        let Some(want) = covariance_names(c) else {
            return Err(DocError::new(
                key,
                "an `rbf` calibration has no sensor parameters and so no covariance: remove it",
            ));
        };
        let n = want.len();
        if self.names.len() != n {
            return Err(DocError::new(
                format!("{key}.names"),
                format!(
                    "{} names, the calibration has {n} parameters ({} ... {})",
                    self.names.len(),
                    want[0],
                    want[n - 1]
                ),
            ));
        }
        if let Some(i) = (0..n).find(|&i| self.names[i] != want[i]) {
            return Err(DocError::new(
                format!("{key}.names[{i}]"),
                format!(
                    "`{}`, expected `{}` (the calibration's parameters in order)",
                    excerpt(&self.names[i], 60),
                    want[i]
                ),
            ));
        }
        let m = &self.matrix_row_major;
        if m.len() != n {
            return Err(DocError::new(
                format!("{key}.matrix_row_major"),
                format!("{} rows, expected {n} (one per parameter)", m.len()),
            ));
        }
        if let Some(i) = (0..n).find(|&i| m[i].len() != n) {
            return Err(DocError::new(
                format!("{key}.matrix_row_major[{i}]"),
                format!("{} entries, expected {n} (a square matrix)", m[i].len()),
            ));
        }
        for (i, row) in m.iter().enumerate() {
            if let Some(j) = row.iter().position(|v| !v.is_finite()) {
                return Err(DocError::new(
                    format!("{key}.matrix_row_major[{i}][{j}]"),
                    format!("{} is not a finite number", row[j]),
                ));
            }
        }
        if let Some(i) = (0..n).find(|&i| m[i][i] < 0.0) {
            return Err(DocError::new(
                format!("{key}.matrix_row_major[{i}][{i}]"),
                format!(
                    "the variance of `{}` is negative ({}): a covariance has a non-negative diagonal",
                    want[i],
                    crate::fmt_f64(m[i][i])
                ),
            ));
        }
        for i in 0..n {
            for j in i + 1..n {
                let tol = COVARIANCE_SYMMETRY_RTOL * (m[i][i] * m[j][j]).sqrt();
                if (m[i][j] - m[j][i]).abs() > tol {
                    return Err(DocError::new(
                        format!("{key}.matrix_row_major[{i}][{j}]"),
                        format!(
                            "{} against {} at [{j}][{i}] ({} and {}): a covariance is symmetric (within {COVARIANCE_SYMMETRY_RTOL:e} of sqrt(C_ii C_jj))",
                            crate::fmt_f64(m[i][j]),
                            crate::fmt_f64(m[j][i]),
                            want[i],
                            want[j]
                        ),
                    ));
                }
            }
        }
        if !(self.field_norm.is_finite() && self.field_norm > 0.0) {
            return Err(DocError::new(
                format!("{key}.field_norm"),
                format!(
                    "{}: expected the positive field magnitude B that Km is normalised to",
                    self.field_norm
                ),
            ));
        }
        Ok(())
    }
}

/// One solver run. Exactly one pair of cost keys is present, chosen by the unit of the
/// costs ([`CostUnit::of`]): `initial_cost_deg2` / `final_cost_deg2` (least squares on angle
/// errors, `0.5 sum r^2` with r in degrees; an RBF's training MSE in deg^2),
/// `initial_cost_deg` / `final_cost_deg` (minimax: the largest |error|, degrees), or
/// `initial_cost` / `final_cost` (a solver whose cost is not an angle).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StageV2 {
    /// Which stage.
    pub stage: String,
    /// Which solver.
    pub solver: String,
    /// Outer iterations.
    pub iterations: usize,
    /// Function evaluations.
    pub nfev: usize,
    /// Jacobian / gradient evaluations.
    pub njev: usize,
    /// Cost at the start, deg^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_cost_deg2: Option<f64>,
    /// Cost at the end, deg^2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_cost_deg2: Option<f64>,
    /// Largest |error| at the start, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_cost_deg: Option<f64>,
    /// Largest |error| at the end, degrees.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_cost_deg: Option<f64>,
    /// Cost at the start, the solver's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_cost: Option<f64>,
    /// Cost at the end, the solver's unit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub final_cost: Option<f64>,
    /// First-order optimality / KKT residual, as the solver measures it (radian residuals).
    pub optimality: f64,
    /// Why the solver stopped, in words.
    pub status: String,
    /// Why the solver stopped, as data (`gtol`, `max_nfev`, ...).
    pub termination: TerminationV2,
    /// Whether a convergence test stopped it.
    pub success: bool,
    /// Wall time, seconds.
    pub time_s: f64,
}

/// Statistics of absolute errors, degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StatsV2 {
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// Minimum.
    pub min: f64,
    /// Maximum.
    pub max: f64,
    /// Root mean square.
    pub rms: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Number of values.
    pub n: usize,
}

/// The equioscillation check.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EquioscillationV2 {
    /// Active constraints.
    pub active: usize,
    /// The least a minimax optimum has.
    pub required: usize,
    /// Relative tolerance of the count.
    pub tolerance: f64,
}

/// Identifiability at the solution.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IdentifiabilityV2 {
    /// Singular values of the column-scaled Jacobian, largest first.
    pub singular_values: Vec<f64>,
    /// Numerical rank.
    pub rank: usize,
    /// Free parameters.
    pub n_params: usize,
    /// Condition number (`null` when exactly singular).
    pub condition: Option<f64>,
    /// Weakly or not identified combinations.
    pub directions: Vec<DirectionV2>,
}

/// One poorly determined combination of parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirectionV2 {
    /// Singular value relative to the largest.
    pub relative_singular_value: f64,
    /// Below the rank threshold.
    pub unidentified: bool,
    /// The combination in the solver's parameter units, by name: the `axes` angles are in
    /// radians there and named so (`Kg_mis_xy_rad`).
    pub components: NamedValues,
    /// RMS inclination change per unit step, degrees.
    pub inclination_rms_deg_per_unit: f64,
    /// RMS azimuth change per unit step, degrees.
    pub azimuth_rms_deg_per_unit: Option<f64>,
    /// Human-readable summary.
    pub summary: String,
}

/// Named numbers written as one JSON object (`{"Kg_xx": 9.8, ...}`), in their order; a
/// name given twice is an error.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NamedValues(pub Vec<(String, f64)>);

impl Serialize for NamedValues {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl<'de> Deserialize<'de> for NamedValues {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = NamedValues;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object of names and numbers")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<NamedValues, A::Error> {
                let mut v: Vec<(String, f64)> = Vec::new();
                while let Some((k, x)) = a.next_entry::<String, f64>()? {
                    if v.iter().any(|(n, _)| *n == k) {
                        return Err(serde::de::Error::custom(format!(
                            "`{}` appears twice: expected each name once",
                            crate::error::excerpt(&k, 60)
                        )));
                    }
                    v.push((k, x));
                }
                Ok(NamedValues(v))
            }
        }
        d.deserialize_map(V)
    }
}

/// Why a solver stage ended, as the file names it (calib's `Termination`, one name per
/// reason).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TerminationV2 {
    /// First-order optimality below gtol.
    Gtol,
    /// Relative cost reduction below ftol.
    Ftol,
    /// Step below xtol.
    Xtol,
    /// Both ftol and xtol.
    FtolXtol,
    /// The evaluation budget was used up.
    MaxNfev,
    /// The trust region collapsed to a zero step.
    ZeroStep,
    /// KKT residual and violation within tolerance.
    Converged,
    /// Negligible step at a feasible point.
    SmallStep,
    /// The linearised constraints are inconsistent.
    Infeasible,
    /// Iteration limit.
    MaxIterations,
    /// Evaluation limit.
    MaxEvaluations,
    /// The line search found no acceptable step.
    LineSearchFailed,
    /// A non-finite value.
    NotFinite,
    /// The QP subproblem failed.
    QpFailed,
    /// Ended above its start; the start was kept.
    WorseThanStart,
    /// A direct solve: no iterations.
    Solved,
}

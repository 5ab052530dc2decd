//! The parameter file of a calibration (`incal-params/2`, and version 1 still read): the
//! conversions between calib's types and the file's documents of `formats::params`, which
//! is plain data and needs no solver. [`ParamsFile`] is what `calibrate` writes and
//! `angles` / `evaluate` read.

use crate::covariance::{Estimator, ParameterCovariance};
use crate::report::{Equioscillation, Termination};
use crate::{Calibration, ErrorStats, FitReport, RbfCalibration, SensorCalibration, SolverReport};
use formats::error::{DocError, ParamsError, excerpt};
use formats::params::units::{CostUnit, DEG, DEG2, is_axes_angle};
use formats::params::v1::{CalibrationV1, KindV1, ReportV1, termination_from_status};
use formats::params::v2::{
    AccV2, CalibrationV2, CovarianceV2, DirectionV2, DocumentV2, EquioscillationV2, EstimatorV2,
    IdentifiabilityV2, KindV2, MagV2, NamedValues, NetworkV2, RbfInputV2, ReportV2, StageV2,
    StandardisationV2, StatsV2, TerminationV2,
};
use formats::params::{Document, FORMAT, FORMAT_V1, Temperature};
use model::{Parameterisation, SensorErrors};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

/// A parameter file: what a calibration run writes and `angles` / `evaluate` read.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(try_from = "DocumentV2", into = "DocumentV2")]
pub struct ParamsFile {
    /// The format tag the file was read with ([`FORMAT`] or [`FORMAT_V1`]); [`Self::new`]
    /// sets [`FORMAT`], and [`Self::save`] always writes [`FORMAT`].
    pub format: String,
    /// The calibration (sensor matrices and offsets, or an RBF network).
    pub calibration: Calibration,
    /// How it was obtained.
    pub report: FitReport,
    /// Temperature coefficients of a sensor calibration (version 2 only).
    pub temperature: Option<Temperature>,
}

impl ParamsFile {
    /// A parameter file for a fit.
    pub fn new(calibration: Calibration, report: FitReport) -> Self {
        let temperature = match &calibration {
            Calibration::Sensor(s) => s
                .temperature
                .as_ref()
                .map(|t| Temperature::from_model(t, s.mag.is_some())),
            Calibration::Rbf(_) => None,
        };
        Self {
            format: FORMAT.into(),
            calibration,
            report,
            temperature,
        }
    }

    /// The same with temperature coefficients.
    pub fn with_temperature(mut self, temperature: Temperature) -> Self {
        if let Calibration::Sensor(s) = &mut self.calibration {
            s.temperature = Some(temperature.to_model());
        }
        Self {
            temperature: Some(temperature),
            ..self
        }
    }

    /// The version the file was read with (1 or 2).
    pub fn version(&self) -> u32 {
        if self.format == FORMAT_V1 { 1 } else { 2 }
    }

    /// Read a parameter file (version 2 or 1).
    pub fn load(path: &Path) -> Result<Self, ParamsError> {
        let bytes = std::fs::read(path).map_err(|cause| ParamsError::Io {
            file: path.into(),
            cause,
        })?;
        Self::parse(&bytes, path)
    }

    /// Parse parameter-file bytes; `path` names the file in errors.
    pub fn parse(bytes: &[u8], path: &Path) -> Result<Self, ParamsError> {
        Self::from_document(formats::params::parse(bytes, path)?, path)
    }

    /// A calibration from a parameter file's document: the symmetry of a `symmetric` K,
    /// every K invertible, the network's sizes and the report's values checked, each error
    /// naming its key. `path` names the file in errors.
    pub fn from_document(doc: Document, path: &Path) -> Result<Self, ParamsError> {
        let invalid = |e: DocError| ParamsError::Invalid {
            file: path.into(),
            key: e.key,
            problem: e.problem,
        };
        match doc {
            Document::V2(doc) => Self::try_from(doc.as_ref()).map_err(invalid),
            Document::V1(doc) => Ok(Self {
                format: FORMAT_V1.into(),
                calibration: calibration_v1(&doc.calibration).map_err(invalid)?,
                report: report_v1(&doc.report).map_err(invalid)?,
                temperature: None,
            }),
        }
    }

    /// The version-2 document of this file.
    pub fn to_document(&self) -> DocumentV2 {
        DocumentV2::from(self)
    }

    /// The version-2 JSON text (pretty-printed, with a final newline), checked to read back:
    /// a non-finite number or a calibration the reader would refuse is an error naming its
    /// key. `path` names the file in errors.
    pub fn to_json(&self, path: &Path) -> Result<String, ParamsError> {
        let unwritable = |e: DocError| ParamsError::Unwritable {
            file: path.into(),
            key: e.key,
            problem: e.problem,
        };
        for (i, s) in self.report.stages.iter().enumerate() {
            for (which, v) in [("initial", s.initial_cost), ("final", s.final_cost)] {
                if !v.is_finite() {
                    return Err(unwritable(DocError::new(
                        format!("report.stages[{i}].{which}_cost"),
                        format!("{v} is not a finite number"),
                    )));
                }
            }
        }
        let doc = self.to_document();
        let text = formats::params::to_json(&doc, path)?;
        Self::try_from(&doc).map_err(unwritable)?;
        Ok(text)
    }

    /// Write it as version 2, atomically (see [`formats::atomic::write`]).
    pub fn save(&self, path: &Path) -> Result<(), ParamsError> {
        let s = self.to_json(path)?;
        formats::atomic::write(path, s.as_bytes()).map_err(|cause| ParamsError::Write {
            file: path.into(),
            cause,
        })
    }
}

impl From<&ParamsFile> for DocumentV2 {
    fn from(p: &ParamsFile) -> Self {
        let mut calibration = CalibrationV2::from(&p.calibration);
        calibration.temperature = p.temperature.as_ref().map(Into::into);
        Self {
            format: FORMAT.into(),
            calibration,
            report: (&p.report).into(),
        }
    }
}

impl From<ParamsFile> for DocumentV2 {
    fn from(p: ParamsFile) -> Self {
        (&p).into()
    }
}

impl TryFrom<&DocumentV2> for ParamsFile {
    type Error = DocError;
    fn try_from(d: &DocumentV2) -> Result<Self, DocError> {
        if d.format != FORMAT {
            return Err(DocError::new(
                "format",
                format!("`{}`, expected `{FORMAT}`", excerpt(&d.format, 60)),
            ));
        }
        let mut calibration = Calibration::try_from(&d.calibration)?;
        if let Some(c) = &d.report.covariance {
            c.validate(&d.calibration)?;
        }
        let temperature = match &d.calibration.temperature {
            Some(t) => Some(Temperature::try_from(t)?),
            None => None,
        };
        if let (Calibration::Sensor(s), Some(t)) = (&mut calibration, &temperature) {
            s.temperature = Some(t.to_model());
        }
        Ok(Self {
            format: FORMAT.into(),
            calibration,
            report: FitReport::try_from(&d.report)?,
            temperature,
        })
    }
}

impl TryFrom<DocumentV2> for ParamsFile {
    type Error = DocError;
    fn try_from(d: DocumentV2) -> Result<Self, DocError> {
        Self::try_from(&d)
    }
}

// ---------------------------------------------------------------- calibration <-> document

fn rows(k: &Matrix3<f64>) -> [[f64; 3]; 3] {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, x) in row.iter_mut().enumerate() {
            *x = k[(i, j)];
        }
    }
    r
}

fn matrix(r: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|i, j| r[i][j])
}

impl From<&Calibration> for CalibrationV2 {
    fn from(c: &Calibration) -> Self {
        match c {
            Calibration::Sensor(s) => Self {
                kind: KindV2::Sensor,
                parameterisation: Some(s.parameterisation),
                acc: Some(AccV2 {
                    k_row_major: rows(&s.acc.k),
                    o: s.acc.o.into(),
                }),
                mag: s.mag.as_ref().map(|m| MagV2 {
                    k_row_major: rows(&m.k),
                    o: m.o.into(),
                }),
                temperature: None,
                input: None,
                network: None,
            },
            Calibration::Rbf(r) => {
                let n = &r.network;
                let (d, q, k) = (n.n_inputs(), n.n_outputs(), n.n_neurons());
                Self {
                    kind: KindV2::Rbf,
                    parameterisation: None,
                    acc: None,
                    mag: None,
                    temperature: None,
                    input: Some(match r.input {
                        crate::rbf_comp::RbfInput::Angles => RbfInputV2::Angles,
                        crate::rbf_comp::RbfInput::Sensors => RbfInputV2::Sensors,
                    }),
                    network: Some(NetworkV2 {
                        n_inputs: d,
                        n_outputs: q,
                        centres_row_major: n.centres().chunks(d).map(<[f64]>::to_vec).collect(),
                        b: n.b().to_vec(),
                        weights_row_major: if k == 0 {
                            vec![Vec::new(); q]
                        } else {
                            n.weights().chunks(k).map(<[f64]>::to_vec).collect()
                        },
                        bias: n.bias().to_vec(),
                        standardisation: n.standardisation().map(|s| StandardisationV2 {
                            mean: s.mean.clone(),
                            scale: s.scale.clone(),
                        }),
                    }),
                }
            }
        }
    }
}

/// Relative asymmetry under which a `symmetric` K counts as symmetric: the tolerance the
/// `symmetric` parameterisation itself packs with (1e-9 of the largest entry), far above
/// the round-off of a K that was fitted symmetric and far below any real cross-axis term.
const SYMMETRY_RTOL: f64 = 1e-9;

/// Check one sensor's K and O against its parameterisation and turn them into
/// `SensorErrors`. `key` is the K key's path, `name` the sensor's K (`Kg`, `Km`).
fn sensor_errors(
    param: Parameterisation,
    k: Matrix3<f64>,
    o: [f64; 3],
    key: &str,
    name: &'static str,
) -> Result<SensorErrors, DocError> {
    let errors = SensorErrors::new(k, Vector3::from(o));
    if param == Parameterisation::Symmetric {
        let (mut worst, mut at) = (0.0, (0, 0));
        for i in 0..3 {
            for j in i + 1..3 {
                let d = (k[(i, j)] - k[(j, i)]).abs();
                if d > worst {
                    (worst, at) = (d, (i, j));
                }
            }
        }
        if worst > SYMMETRY_RTOL * k.amax().max(f64::MIN_POSITIVE) {
            let (i, j) = at;
            return Err(DocError::new(
                key,
                format!(
                    "the parameterisation is `symmetric` but {name} is not symmetric: \
                     {name}[{i}][{j}] = {} and {name}[{j}][{i}] = {} (row-major indices); \
                     expected K_ij = K_ji, or `\"parameterisation\": \"full\"` for a general K",
                    formats::fmt_f64(k[(i, j)]),
                    formats::fmt_f64(k[(j, i)])
                ),
            ));
        }
    }
    if param == Parameterisation::Axes
        && let Some(r) = (0..3).find(|&r| k.row(r).norm() == 0.0)
    {
        return Err(DocError::new(
            key,
            format!(
                "row {r} of {name} is zero: the `axes` parameterisation needs a non-zero scale per axis"
            ),
        ));
    }
    errors
        .corrector(name)
        .map_err(|e| DocError::new(key, format!("{e}: expected an invertible {name}")))?;
    Ok(errors)
}

impl TryFrom<&CalibrationV2> for Calibration {
    type Error = DocError;
    /// Checks the keys of the kind, the symmetry of a `symmetric` K, that every K is
    /// invertible, and the network's sizes; keys are reported from the document root.
    fn try_from(c: &CalibrationV2) -> Result<Self, DocError> {
        let absent = |present: bool, key: &str, kind: &str| {
            if present {
                Err(DocError::new(
                    format!("calibration.{key}"),
                    format!("a `{kind}` calibration has no `{key}`: remove it, or change `kind`"),
                ))
            } else {
                Ok(())
            }
        };
        let missing = |key: &str, what: &str| {
            DocError::new(
                format!("calibration.{key}"),
                format!(
                    "missing: a `{}` calibration needs {what}",
                    kind_name(c.kind)
                ),
            )
        };
        match c.kind {
            KindV2::Sensor => {
                absent(c.input.is_some(), "input", "sensor")?;
                absent(c.network.is_some(), "network", "sensor")?;
                let param = c
                    .parameterisation
                    .ok_or_else(|| missing("parameterisation", "`symmetric`, `full` or `axes`"))?;
                let acc = c
                    .acc
                    .as_ref()
                    .ok_or_else(|| missing("acc", "`Kg_row_major` and `Og`"))?;
                let acc = sensor_errors(
                    param,
                    matrix(&acc.k_row_major),
                    acc.o,
                    "calibration.acc.Kg_row_major",
                    "Kg",
                )?;
                let mag = match &c.mag {
                    Some(m) => Some(sensor_errors(
                        param,
                        matrix(&m.k_row_major),
                        m.o,
                        "calibration.mag.Km_row_major",
                        "Km",
                    )?),
                    None => None,
                };
                if let Some(t) = &c.temperature
                    && t.mag.is_some()
                    && mag.is_none()
                {
                    return Err(DocError::new(
                        "calibration.temperature.mag",
                        "magnetometer temperature coefficients without a magnetometer calibration (`calibration.mag`)",
                    ));
                }
                Ok(Calibration::Sensor(SensorCalibration {
                    parameterisation: param,
                    acc,
                    mag,
                    temperature: None,
                }))
            }
            KindV2::Rbf => {
                absent(c.parameterisation.is_some(), "parameterisation", "rbf")?;
                absent(c.acc.is_some(), "acc", "rbf")?;
                absent(c.mag.is_some(), "mag", "rbf")?;
                absent(c.temperature.is_some(), "temperature", "rbf")?;
                let input = c
                    .input
                    .ok_or_else(|| missing("input", "`angles` or `sensors`"))?;
                let n = c
                    .network
                    .as_ref()
                    .ok_or_else(|| missing("network", "the trained network"))?;
                let network = network(n)?;
                let want = match input {
                    RbfInputV2::Angles => (2, 2),
                    RbfInputV2::Sensors => (6, 3),
                };
                if (network.n_inputs(), network.n_outputs()) != want {
                    return Err(DocError::new(
                        "calibration.network",
                        format!(
                            "input `{}` needs a network of {} inputs and {} outputs, found {} and {}",
                            match input {
                                RbfInputV2::Angles => "angles",
                                RbfInputV2::Sensors => "sensors",
                            },
                            want.0,
                            want.1,
                            network.n_inputs(),
                            network.n_outputs()
                        ),
                    ));
                }
                Ok(Calibration::Rbf(RbfCalibration {
                    input: match input {
                        RbfInputV2::Angles => crate::rbf_comp::RbfInput::Angles,
                        RbfInputV2::Sensors => crate::rbf_comp::RbfInput::Sensors,
                    },
                    network,
                }))
            }
        }
    }
}

fn kind_name(k: KindV2) -> &'static str {
    match k {
        KindV2::Sensor => "sensor",
        KindV2::Rbf => "rbf",
    }
}

fn network(n: &NetworkV2) -> Result<rbf::Network, DocError> {
    let key = "calibration.network";
    for (i, row) in n.centres_row_major.iter().enumerate() {
        if row.len() != n.n_inputs {
            return Err(DocError::new(
                format!("{key}.centres_row_major[{i}]"),
                format!("{} values, expected n_inputs = {}", row.len(), n.n_inputs),
            ));
        }
    }
    if n.weights_row_major.len() != n.n_outputs {
        return Err(DocError::new(
            format!("{key}.weights_row_major"),
            format!(
                "{} rows, expected one per output (n_outputs = {})",
                n.weights_row_major.len(),
                n.n_outputs
            ),
        ));
    }
    for (i, row) in n.weights_row_major.iter().enumerate() {
        if row.len() != n.b.len() {
            return Err(DocError::new(
                format!("{key}.weights_row_major[{i}]"),
                format!(
                    "{} values, expected one per neuron ({} neurons in `b`)",
                    row.len(),
                    n.b.len()
                ),
            ));
        }
    }
    rbf::Network::new(
        n.n_inputs,
        n.n_outputs,
        n.centres_row_major.concat(),
        n.b.clone(),
        n.weights_row_major.concat(),
        n.bias.clone(),
        n.standardisation.as_ref().map(|s| rbf::Standardisation {
            mean: s.mean.clone(),
            scale: s.scale.clone(),
        }),
    )
    .map_err(|e| DocError::new(key, e.to_string()))
}

// --------------------------------------------------------------------- report <-> document

impl From<&ErrorStats> for StatsV2 {
    fn from(s: &ErrorStats) -> Self {
        Self {
            mean: s.mean,
            std: s.std,
            min: s.min,
            max: s.max,
            rms: s.rms,
            p95: s.p95,
            n: s.n,
        }
    }
}

impl From<&StatsV2> for ErrorStats {
    fn from(s: &StatsV2) -> Self {
        Self {
            mean: s.mean,
            std: s.std,
            min: s.min,
            max: s.max,
            rms: s.rms,
            p95: s.p95,
            n: s.n,
        }
    }
}

impl From<&Equioscillation> for EquioscillationV2 {
    fn from(e: &Equioscillation) -> Self {
        Self {
            active: e.active,
            required: e.required,
            tolerance: e.tolerance,
        }
    }
}

impl From<&EquioscillationV2> for Equioscillation {
    fn from(e: &EquioscillationV2) -> Self {
        Self {
            active: e.active,
            required: e.required,
            tolerance: e.tolerance,
        }
    }
}

/// A stage in memory -> the document, its costs converted by `unit`.
fn stage_v2(s: &SolverReport, unit: CostUnit) -> StageV2 {
    let (i, f) = (
        Some(unit.write(s.initial_cost)),
        Some(unit.write(s.final_cost)),
    );
    let mut v = StageV2 {
        stage: s.stage.clone(),
        solver: s.solver.clone(),
        iterations: s.iterations,
        nfev: s.nfev,
        njev: s.njev,
        initial_cost_deg2: None,
        final_cost_deg2: None,
        initial_cost_deg: None,
        final_cost_deg: None,
        initial_cost: None,
        final_cost: None,
        optimality: s.optimality,
        status: s.status.clone(),
        termination: termination_v2(s.termination),
        success: s.success,
        time_s: s.time_s,
    };
    match unit {
        CostUnit::RadSquared | CostUnit::DegSquared => {
            (v.initial_cost_deg2, v.final_cost_deg2) = (i, f)
        }
        CostUnit::Rad => (v.initial_cost_deg, v.final_cost_deg) = (i, f),
        CostUnit::Native => (v.initial_cost, v.final_cost) = (i, f),
    }
    v
}

fn stage_from_v2(s: &StageV2, unit: CostUnit, key: &str) -> Result<SolverReport, DocError> {
    let pairs = [
        ("_deg2", s.initial_cost_deg2, s.final_cost_deg2),
        ("_deg", s.initial_cost_deg, s.final_cost_deg),
        ("", s.initial_cost, s.final_cost),
    ];
    let want = unit.suffix();
    let mut costs = None;
    for (suffix, i, f) in pairs {
        if suffix == want {
            match (i, f) {
                (Some(i), Some(f)) => costs = Some((unit.read(i), unit.read(f))),
                (None, _) => {
                    return Err(DocError::new(
                        format!("{key}.initial_cost{want}"),
                        format!(
                            "missing: solver `{}` reports its costs as `initial_cost{want}` and `final_cost{want}`",
                            excerpt(&s.solver, 40)
                        ),
                    ));
                }
                (_, None) => {
                    return Err(DocError::new(
                        format!("{key}.final_cost{want}"),
                        format!(
                            "missing: solver `{}` reports its costs as `initial_cost{want}` and `final_cost{want}`",
                            excerpt(&s.solver, 40)
                        ),
                    ));
                }
            }
        } else if i.is_some() || f.is_some() {
            let which = if i.is_some() { "initial" } else { "final" };
            return Err(DocError::new(
                format!("{key}.{which}_cost{suffix}"),
                format!(
                    "this stage's costs are `initial_cost{want}` and `final_cost{want}` (solver `{}`), not `{which}_cost{suffix}`",
                    excerpt(&s.solver, 40)
                ),
            ));
        }
    }
    let (initial_cost, final_cost) = costs.unwrap_or_default();
    Ok(SolverReport {
        stage: s.stage.clone(),
        solver: s.solver.clone(),
        iterations: s.iterations,
        nfev: s.nfev,
        njev: s.njev,
        initial_cost,
        final_cost,
        optimality: s.optimality,
        status: s.status.clone(),
        termination: termination_from(s.termination),
        success: s.success,
        time_s: s.time_s,
    })
}

impl From<&FitReport> for ReportV2 {
    fn from(r: &FitReport) -> Self {
        Self {
            method: r.method.clone(),
            objective: r.objective.clone(),
            parameterisation: r.parameterisation.clone(),
            start: r.start.clone(),
            stages: r
                .stages
                .iter()
                .map(|s| stage_v2(s, CostUnit::of(&r.method, &r.objective, &s.solver)))
                .collect(),
            parameters: NamedValues(
                r.parameters
                    .iter()
                    .map(|(n, v)| {
                        if is_axes_angle(n) {
                            (format!("{n}_deg"), v * DEG)
                        } else {
                            (n.clone(), *v)
                        }
                    })
                    .collect(),
            ),
            identifiability: r.identifiability.as_ref().map(|id| IdentifiabilityV2 {
                singular_values: id.singular_values.clone(),
                rank: id.rank,
                n_params: id.n_params,
                condition: id.condition,
                directions: id
                    .directions
                    .iter()
                    .map(|d| DirectionV2 {
                        relative_singular_value: d.relative_singular_value,
                        unidentified: d.unidentified,
                        components: NamedValues(
                            d.components
                                .iter()
                                .map(|(n, v)| {
                                    if is_axes_angle(n) {
                                        (format!("{n}_rad"), *v)
                                    } else {
                                        (n.clone(), *v)
                                    }
                                })
                                .collect(),
                        ),
                        inclination_rms_deg_per_unit: d.inclination_rms_deg_per_unit,
                        azimuth_rms_deg_per_unit: d.azimuth_rms_deg_per_unit,
                        summary: d.summary.clone(),
                    })
                    .collect(),
            }),
            train_inclination_deg: r.train_inclination.as_ref().map(Into::into),
            train_azimuth_deg: r.train_azimuth.as_ref().map(Into::into),
            equioscillation: r.equioscillation.as_ref().map(Into::into),
            covariance: r.covariance.as_ref().map(covariance_v2),
            warnings: r.warnings.clone(),
        }
    }
}

/// The file's covariance: the `axes` angles' rows and columns from radians to degrees,
/// their names with `_deg`.
fn covariance_v2(c: &ParameterCovariance) -> CovarianceV2 {
    let angle: Vec<bool> = c.names.iter().map(|n| is_axes_angle(n)).collect();
    CovarianceV2 {
        estimator: match c.estimator {
            Estimator::GaussNewton => EstimatorV2::GaussNewton,
            Estimator::Sandwich => EstimatorV2::Sandwich,
        },
        names: c
            .names
            .iter()
            .map(|n| {
                if is_axes_angle(n) {
                    format!("{n}_deg")
                } else {
                    n.clone()
                }
            })
            .collect(),
        matrix_row_major: c
            .matrix
            .iter()
            .zip(&angle)
            .map(|(row, &ai)| {
                row.iter()
                    .zip(&angle)
                    .map(|(v, &aj)| v * entry_unit(ai, aj))
                    .collect()
            })
            .collect(),
        field_norm: c.field_norm,
    }
}

/// The factor from an entry's units in memory to the file's: deg^2 per rad^2 between two
/// `axes` angles, deg per rad between an angle and another parameter. One constant per
/// entry each way (written `x * u`, read `x / u`), so a file reads back and writes again to
/// the same bytes (formats::params::units::DEG).
fn entry_unit(a: bool, b: bool) -> f64 {
    match (a, b) {
        (true, true) => DEG2,
        (true, false) | (false, true) => DEG,
        (false, false) => 1.0,
    }
}

/// The covariance in memory from the file's (already validated against its calibration):
/// the `axes` angles back to radians.
fn covariance_from_v2(c: &CovarianceV2) -> ParameterCovariance {
    let (names, angle): (Vec<String>, Vec<bool>) = c
        .names
        .iter()
        .map(|n| match strip_angle(n, "_deg") {
            Some(stem) => (stem.to_string(), true),
            None => (n.clone(), false),
        })
        .unzip();
    ParameterCovariance {
        estimator: match c.estimator {
            EstimatorV2::GaussNewton => Estimator::GaussNewton,
            EstimatorV2::Sandwich => Estimator::Sandwich,
        },
        names,
        matrix: c
            .matrix_row_major
            .iter()
            .zip(&angle)
            .map(|(row, &ai)| {
                row.iter()
                    .zip(&angle)
                    .map(|(v, &aj)| v / entry_unit(ai, aj))
                    .collect()
            })
            .collect(),
        field_norm: c.field_norm,
    }
}

/// `name` without `suffix` when that leaves an `axes` angle name.
fn strip_angle<'a>(name: &'a str, suffix: &str) -> Option<&'a str> {
    name.strip_suffix(suffix).filter(|s| is_axes_angle(s))
}

impl TryFrom<&ReportV2> for FitReport {
    type Error = DocError;
    /// Converts degrees back to the solvers' radians; checks that each stage has the cost
    /// keys of its unit. Keys are reported from the document root.
    fn try_from(r: &ReportV2) -> Result<Self, DocError> {
        let mut stages = Vec::with_capacity(r.stages.len());
        for (i, s) in r.stages.iter().enumerate() {
            let unit = CostUnit::of(&r.method, &r.objective, &s.solver);
            stages.push(stage_from_v2(s, unit, &format!("report.stages[{i}]"))?);
        }
        let mut parameters = Vec::with_capacity(r.parameters.0.len());
        for (n, v) in &r.parameters.0 {
            if is_axes_angle(n) {
                return Err(DocError::new(
                    format!("report.parameters.{n}"),
                    format!("an `axes` angle is written in degrees as `{n}_deg`"),
                ));
            }
            parameters.push(match strip_angle(n, "_deg") {
                Some(stem) => (stem.to_string(), v / DEG),
                None => (n.clone(), *v),
            });
        }
        let identifiability = match &r.identifiability {
            None => None,
            Some(id) => {
                let mut directions = Vec::with_capacity(id.directions.len());
                for d in &id.directions {
                    let components = d
                        .components
                        .0
                        .iter()
                        .map(|(n, v)| match strip_angle(n, "_rad") {
                            Some(stem) => (stem.to_string(), *v),
                            None => (n.clone(), *v),
                        })
                        .collect();
                    directions.push(crate::identify::Direction {
                        relative_singular_value: d.relative_singular_value,
                        unidentified: d.unidentified,
                        components,
                        inclination_rms_deg_per_unit: d.inclination_rms_deg_per_unit,
                        azimuth_rms_deg_per_unit: d.azimuth_rms_deg_per_unit,
                        summary: d.summary.clone(),
                    });
                }
                Some(crate::identify::Identifiability {
                    singular_values: id.singular_values.clone(),
                    rank: id.rank,
                    n_params: id.n_params,
                    condition: id.condition,
                    directions,
                })
            }
        };
        Ok(FitReport {
            method: r.method.clone(),
            objective: r.objective.clone(),
            parameterisation: r.parameterisation.clone(),
            start: r.start.clone(),
            stages,
            parameters,
            identifiability,
            train_inclination: r.train_inclination_deg.as_ref().map(Into::into),
            train_azimuth: r.train_azimuth_deg.as_ref().map(Into::into),
            equioscillation: r.equioscillation.as_ref().map(Into::into),
            covariance: r.covariance.as_ref().map(covariance_from_v2),
            warnings: r.warnings.clone(),
        })
    }
}

fn termination_v2(t: Termination) -> TerminationV2 {
    use Termination as T;
    use TerminationV2 as F;
    match t {
        T::Gtol => F::Gtol,
        T::Ftol => F::Ftol,
        T::Xtol => F::Xtol,
        T::FtolXtol => F::FtolXtol,
        T::MaxNfev => F::MaxNfev,
        T::ZeroStep => F::ZeroStep,
        T::Converged => F::Converged,
        T::SmallStep => F::SmallStep,
        T::Infeasible => F::Infeasible,
        T::MaxIterations => F::MaxIterations,
        T::MaxEvaluations => F::MaxEvaluations,
        T::LineSearchFailed => F::LineSearchFailed,
        T::NotFinite => F::NotFinite,
        T::QpFailed => F::QpFailed,
        T::WorseThanStart => F::WorseThanStart,
        T::Solved => F::Solved,
    }
}

fn termination_from(t: TerminationV2) -> Termination {
    use Termination as T;
    use TerminationV2 as F;
    match t {
        F::Gtol => T::Gtol,
        F::Ftol => T::Ftol,
        F::Xtol => T::Xtol,
        F::FtolXtol => T::FtolXtol,
        F::MaxNfev => T::MaxNfev,
        F::ZeroStep => T::ZeroStep,
        F::Converged => T::Converged,
        F::SmallStep => T::SmallStep,
        F::Infeasible => T::Infeasible,
        F::MaxIterations => T::MaxIterations,
        F::MaxEvaluations => T::MaxEvaluations,
        F::LineSearchFailed => T::LineSearchFailed,
        F::NotFinite => T::NotFinite,
        F::QpFailed => T::QpFailed,
        F::WorseThanStart => T::WorseThanStart,
        F::Solved => T::Solved,
    }
}

// ---------------------------------------------------------------- version 1

/// A version-1 calibration (K column-major) as a calibration.
fn calibration_v1(c: &CalibrationV1) -> Result<Calibration, DocError> {
    {
        let absent = |present: bool, key: &str| {
            if present {
                Err(DocError::new(
                    format!("calibration.{key}"),
                    "does not belong to this kind of calibration",
                ))
            } else {
                Ok(())
            }
        };
        match c.kind {
            KindV1::Sensor => {
                absent(c.input.is_some(), "input")?;
                absent(c.network.is_some(), "network")?;
                let param = c
                    .parameterisation
                    .ok_or_else(|| DocError::new("calibration.parameterisation", "missing"))?;
                let acc = c
                    .acc
                    .as_ref()
                    .ok_or_else(|| DocError::new("calibration.acc", "missing"))?;
                let acc = sensor_errors(
                    param,
                    Matrix3::from_column_slice(&acc.k),
                    acc.o,
                    "calibration.acc.k",
                    "Kg",
                )?;
                let mag = match &c.mag {
                    Some(m) => Some(sensor_errors(
                        param,
                        Matrix3::from_column_slice(&m.k),
                        m.o,
                        "calibration.mag.k",
                        "Km",
                    )?),
                    None => None,
                };
                Ok(Calibration::Sensor(SensorCalibration {
                    parameterisation: param,
                    acc,
                    mag,
                    temperature: None,
                }))
            }
            KindV1::Rbf => {
                absent(c.parameterisation.is_some(), "parameterisation")?;
                absent(c.acc.is_some(), "acc")?;
                absent(c.mag.is_some(), "mag")?;
                let input = c
                    .input
                    .ok_or_else(|| DocError::new("calibration.input", "missing"))?;
                let n = c
                    .network
                    .as_ref()
                    .ok_or_else(|| DocError::new("calibration.network", "missing"))?;
                let network = rbf::Network::new(
                    n.n_inputs,
                    n.n_outputs,
                    n.centres.clone(),
                    n.b.clone(),
                    n.weights.clone(),
                    n.bias.clone(),
                    n.standardisation.as_ref().map(|s| rbf::Standardisation {
                        mean: s.mean.clone(),
                        scale: s.scale.clone(),
                    }),
                )
                .map_err(|e| DocError::new("calibration.network", e.to_string()))?;
                Ok(Calibration::Rbf(RbfCalibration {
                    input: match input {
                        RbfInputV2::Angles => crate::rbf_comp::RbfInput::Angles,
                        RbfInputV2::Sensors => crate::rbf_comp::RbfInput::Sensors,
                    },
                    network,
                }))
            }
        }
    }
}

/// A version-1 report (costs in the solvers' units) as a fit report.
fn report_v1(r: &ReportV1) -> Result<FitReport, DocError> {
    {
        let mut stages = Vec::with_capacity(r.stages.len());
        for (i, s) in r.stages.iter().enumerate() {
            let termination = match s.termination {
                Some(t) => termination_from(t),
                None => termination_from_status(&s.solver, &s.status)
                    .map(termination_from)
                    .ok_or_else(|| {
                        DocError::new(
                            format!("report.stages[{i}].status"),
                            format!(
                                "cannot tell why solver `{}` stopped from `{}`",
                                excerpt(&s.solver, 40),
                                excerpt(&s.status, 80)
                            ),
                        )
                    })?,
            };
            stages.push(SolverReport {
                stage: s.stage.clone(),
                solver: s.solver.clone(),
                iterations: s.iterations,
                nfev: s.nfev,
                njev: s.njev,
                initial_cost: s.initial_cost,
                final_cost: s.final_cost,
                optimality: s.optimality,
                status: s.status.clone(),
                termination,
                success: s.success,
                time_s: s.time_s,
            });
        }
        Ok(FitReport {
            method: r.method.clone(),
            objective: r.objective.clone(),
            parameterisation: r.parameterisation.clone(),
            start: r.start.clone(),
            stages,
            parameters: r.parameters.clone(),
            identifiability: r.identifiability.as_ref().map(|id| {
                crate::identify::Identifiability {
                    singular_values: id.singular_values.clone(),
                    rank: id.rank,
                    n_params: id.n_params,
                    condition: id.condition,
                    directions: id
                        .directions
                        .iter()
                        .map(|d| crate::identify::Direction {
                            relative_singular_value: d.relative_singular_value,
                            unidentified: d.unidentified,
                            components: d.components.clone(),
                            inclination_rms_deg_per_unit: d.inclination_rms_deg_per_unit,
                            azimuth_rms_deg_per_unit: d.azimuth_rms_deg_per_unit,
                            summary: d.summary.clone(),
                        })
                        .collect(),
                }
            }),
            train_inclination: r.train_inclination.as_ref().map(Into::into),
            train_azimuth: r.train_azimuth.as_ref().map(Into::into),
            equioscillation: r.equioscillation.as_ref().map(Into::into),
            covariance: None,
            warnings: r.warnings.clone(),
        })
    }
}

//! The experiment plan: one validated, typed description of what to run, built from an
//! experiment TOML or from command-line flags through the same code, so both front doors
//! agree on every key, unit and default.

use crate::error::{Error, Result};
pub use crate::shots_plan::ShotsPlan;
use crate::well::WellSpec;
use calib::{MethodSpec, Site};
use serde::{Deserialize, Serialize};
use simulator::{Scenario, ShotsPattern};
use std::path::Path;

pub use crate::limits::{MAX_POSITIONS, MAX_TRIALS};

/// A method of a plan: its label in tables and its settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodPlan {
    /// Label in tables (unique within a plan).
    pub label: String,
    /// The method and its settings.
    pub spec: MethodSpec,
}

/// A `[[methods]]` table (or the flags that make one) that does not give a method: where,
/// which key, and what is wrong with it, rendered as the user wrote it (`methods[2].tol` in
/// a file, `--tol` on the command line: [`SettingError::for_flags`]).
#[derive(Debug, Clone, PartialEq)]
pub struct SettingError {
    /// Where the table is (`methods[2]`, `command line`, `calibrate()`).
    pub at: String,
    /// The key at fault, when one is (`tol`, `initial.kg`).
    pub key: Option<String>,
    /// What is wrong with it.
    pub problem: String,
    /// The key is not a setting of the method.
    pub unknown: bool,
    /// For an unknown key: the method's settings.
    pub expected: Vec<String>,
}

impl SettingError {
    fn new(at: &str, key: Option<&str>, problem: impl Into<String>) -> Self {
        Self {
            at: at.into(),
            key: key.map(Into::into),
            problem: problem.into(),
            unknown: false,
            expected: Vec::new(),
        }
    }

    /// The message with the key as its command-line flag (`initial.kg` is `--initial`,
    /// `max_nfev` is `--max-nfev`).
    pub fn for_flags(&self) -> String {
        match &self.key {
            Some(k) => {
                let flag = k.split('.').next().unwrap_or(k).replace('_', "-");
                if self.unknown {
                    let flags: Vec<String> = self
                        .expected
                        .iter()
                        .map(|k| format!("--{}", k.replace('_', "-")))
                        .collect();
                    format!(
                        "unknown flag `--{flag}` {}; its flags: {}",
                        self.problem,
                        flags.join(" ")
                    )
                } else {
                    format!("--{flag}: {}", self.problem)
                }
            }
            None => format!("{}: {}", self.at, self.problem),
        }
    }
}

impl std::fmt::Display for SettingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.key {
            Some(k) if self.unknown => write!(
                f,
                "{}: unknown key `{k}` {}; its keys: {}",
                self.at,
                self.problem,
                self.expected.join(", ")
            ),
            Some(k) => write!(f, "{}.{k}: {}", self.at, self.problem),
            None => write!(f, "{}: {}", self.at, self.problem),
        }
    }
}

impl std::error::Error for SettingError {}

impl From<SettingError> for String {
    fn from(e: SettingError) -> Self {
        e.to_string()
    }
}

/// The key whose value a deserialisation error is about (the settings are an internally
/// tagged enum, so serde's error has no position): the one key without which the table
/// reads. Nested tables (`initial = { kg = .. }`) are searched a level down.
fn key_of_error(table: &toml::Table) -> Option<String> {
    let reads = |t: &toml::Table| {
        toml::Value::Table(t.clone())
            .try_into::<MethodSpec>()
            .is_ok()
    };
    for (k, v) in table {
        if k == "method" {
            continue;
        }
        let mut t = table.clone();
        t.remove(k);
        if !reads(&t) {
            continue;
        }
        if let toml::Value::Table(inner) = v {
            for k2 in inner.keys() {
                let mut t = table.clone();
                if let Some(toml::Value::Table(i)) = t.get_mut(k) {
                    i.remove(k2);
                }
                if reads(&t) {
                    return Some(format!("{k}.{k2}"));
                }
            }
        }
        return Some(k.clone());
    }
    None
}

impl MethodPlan {
    /// A method from the keys of one `[[methods]]` table (or the command line's flags,
    /// turned into the same keys): `method` picks the variant, `label` is optional, every
    /// other key must be a setting of that method. `at` names the table in errors.
    pub fn from_table(mut table: toml::Table, at: &str) -> std::result::Result<Self, SettingError> {
        let label = match table.remove("label") {
            None => None,
            Some(toml::Value::String(s)) => Some(s),
            Some(v) => {
                return Err(SettingError::new(
                    at,
                    Some("label"),
                    format!("must be a string, got {v}"),
                ));
            }
        };
        let kind = match table.get("method") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(v) => {
                return Err(SettingError::new(
                    at,
                    Some("method"),
                    format!("must be a string, got {v}"),
                ));
            }
            None => {
                return Err(SettingError::new(
                    at,
                    None,
                    "`method` is missing: expected one of trr, sqp, rbf, vector, invariant, field",
                ));
            }
        };
        let value = toml::Value::Table(table.clone());
        let spec: MethodSpec = value.try_into().map_err(|e: toml::de::Error| {
            let msg = e.message().trim_end().to_string();
            match msg.strip_prefix("unknown field ") {
                Some(rest) => {
                    let key = rest
                        .split('`')
                        .nth(1)
                        .map_or_else(|| rest.to_string(), str::to_string);
                    let expected =
                        rest.split_once("expected one of ")
                            .map_or_else(Vec::new, |(_, x)| {
                                x.split(", ")
                                    .map(|k| k.trim_matches('`').to_string())
                                    .collect()
                            });
                    SettingError {
                        unknown: true,
                        expected,
                        ..SettingError::new(
                            at,
                            Some(&key),
                            format!("for method `{kind}` (it is not a setting of this method)"),
                        )
                    }
                }
                None => match key_of_error(&table) {
                    Some(key) => {
                        SettingError::new(at, Some(&key), format!("{msg} (method `{kind}`)"))
                    }
                    None => SettingError::new(at, None, format!("method `{kind}`: {msg}")),
                },
            }
        })?;
        spec.validate().map_err(|e| match e {
            calib::Error::Setting { key, problem } => SettingError::new(at, Some(&key), problem),
            e => SettingError::new(at, None, e.to_string()),
        })?;
        let label = label.unwrap_or_else(|| spec.describe());
        if label.trim().is_empty() {
            return Err(SettingError::new(at, Some("label"), "is empty"));
        }
        Ok(Self { label, spec })
    }

    /// A method from command-line flags: the same keys, the same checks; errors name the
    /// flags.
    pub fn from_flags(flags: &MethodFlags) -> std::result::Result<Self, String> {
        Self::from_table(flags.to_table(), "command line").map_err(|e| e.for_flags())
    }
}

/// The settings of one method as command-line flags. Each flag is the `[[methods]]` key of
/// the same name with `-` for `_`; a flag that is not a setting of `--method` is an error
/// naming it.
#[derive(Debug, Clone, Default, PartialEq)]
#[cfg_attr(feature = "cli", derive(clap::Args))]
pub struct MethodFlags {
    /// The method: trr (Method I, least squares), sqp (Method II, minimax), rbf, vector
    /// (stand attitudes known, toolface recorded), invariant (INC and AZ recorded, no
    /// toolface: angles, magnitudes and dip, noise-weighted) or field (no references:
    /// ellipsoid, alignment and joint refinement; also on a shots file).
    #[cfg_attr(feature = "cli", arg(long, default_value = "trr", value_parser = parse::<calib::MethodKind>))]
    pub method: Option<calib::MethodKind>,
    /// Label in tables.
    #[cfg_attr(feature = "cli", arg(long))]
    pub label: Option<String>,
    /// What to minimise: tilt (eq 22/23), azimuth (eq 25/26), joint, two-stage.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::Objective>))]
    pub objective: Option<calib::Objective>,
    /// How K and O are parameterised: symmetric, full, axes.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<model::Parameterisation>))]
    pub param: Option<model::Parameterisation>,
    /// Least-squares algorithm of Method I: auto (Levenberg-Marquardt, nothing being
    /// bounded), trf (Trust-Region-Reflective, the paper's), lm.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::Algorithm>))]
    pub algorithm: Option<calib::spec::Algorithm>,
    /// Variable scaling of Method I's solver: jacobian (Moré's, the default) or unit (the
    /// parameters' raw units).
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::XScaleName>))]
    pub x_scale: Option<calib::spec::XScaleName>,
    /// Robust loss of Method I: linear, soft-l1, huber, cauchy.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::LossName>))]
    pub loss: Option<calib::spec::LossName>,
    /// Soft margin of a robust loss, degrees of angle error (default 0.1).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub f_scale_deg: Option<f64>,
    /// Solver tolerance (TRR: ftol = xtol = gtol; SQP: optimality).
    #[cfg_attr(feature = "cli", arg(long))]
    pub tol: Option<f64>,
    /// Evaluation budget of the solver.
    #[cfg_attr(feature = "cli", arg(long))]
    pub max_nfev: Option<usize>,
    /// Where Method II starts: trr (Method I's solution) or naive (the initial guess).
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::Start>))]
    pub start: Option<calib::spec::Start>,
    /// Weight of the magnitude rows |G| - 1 and (|M| - B) / B (fixes the scales angles ignore).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub magnitude_weight: Option<f64>,
    /// Weights of the tilt and azimuth rows of the joint objective, `TILT,AZ` (default 1,1).
    #[cfg_attr(feature = "cli", arg(long, value_name = "TILT,AZ", value_parser = parse_pair))]
    pub joint_weights: Option<[f64; 2]>,
    /// Initial guess of the sensor-model fits, `KG,KM`: `Kg = KG I`, `Km = KM I`
    /// (default 9.8,0.65: readings in m/s^2 and a field of B = 1 read as 0.65).
    #[cfg_attr(feature = "cli", arg(long, value_name = "KG,KM", value_parser = parse_pair))]
    pub initial: Option<[f64; 2]>,
    /// Weight of the dip rows asin(G.M / |G||M|) - DIP (fixes the axial-offset valley).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub dip_weight: Option<f64>,
    /// Temperature terms of a sensor-model fit: none, linear, quadratic (needs temp_c).
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<model::TemperatureOrder>))]
    pub temperature: Option<model::TemperatureOrder>,
    /// Row weighting of Method I: unit (the paper's) or noise (each row by the inverse of
    /// its standard deviation under the sensor noise).
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::RowWeights>))]
    pub row_weights: Option<calib::spec::RowWeights>,
    /// Accelerometer noise, raw units per component, for noise weights and the invariant
    /// method (with --sigma-m; absent: estimated from the residuals).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub sigma_g: Option<f64>,
    /// Magnetometer noise, raw units per component (see --sigma-g).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub sigma_m: Option<f64>,
    /// Which training set carries Method I's magnitude and dip rows: azimuth, tilt, both.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::ConstraintsOn>))]
    pub constraints_on: Option<calib::spec::ConstraintsOn>,
    /// RBF input variant: angles (a) or sensors (b).
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::RbfInput>))]
    pub rbf_input: Option<calib::spec::RbfInput>,
    /// RBF design: exact (newrbe), ridge, ols.
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::spec::RbfDesign>))]
    pub rbf_design: Option<calib::spec::RbfDesign>,
    /// RBF spread of the Gaussian neurons (newrbe's default 1).
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub spread: Option<f64>,
    /// RBF: choose the spread by leave-one-out cross-validation.
    #[cfg_attr(feature = "cli", arg(long))]
    pub cv: bool,
    /// RBF ridge parameter.
    #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true))]
    pub lambda: Option<f64>,
    /// RBF OLS neuron budget.
    #[cfg_attr(feature = "cli", arg(long))]
    pub max_neurons: Option<usize>,
    /// RBF: standardise each input to zero mean and unit spread before the network.
    #[cfg_attr(feature = "cli", arg(long))]
    pub standardise: bool,
    /// How far the field method goes: ellipsoid, aligned, joint (the default).
    #[cfg_attr(feature = "cli", arg(long, value_parser = parse::<calib::FieldStage>))]
    pub stage: Option<calib::FieldStage>,
    /// Field method: use the site's dip (--dip-deg) instead of estimating it.
    #[cfg_attr(feature = "cli", arg(long))]
    pub known_dip: bool,
    /// Field method on a stand: positions whose reference INC and AZ agree within this
    /// angle form a same-direction group, degrees (default 0.05).
    #[cfg_attr(feature = "cli", arg(long))]
    pub group_tol_deg: Option<f64>,
}

/// A value parser over a library type's `FromStr` (no mirror enums in the binary).
#[cfg(feature = "cli")]
fn parse<T: std::str::FromStr>(s: &str) -> std::result::Result<T, String>
where
    T::Err: std::fmt::Display,
{
    s.parse::<T>().map_err(|e| e.to_string())
}

/// Two numbers `A,B` (a flag's pair of values).
#[cfg(feature = "cli")]
fn parse_pair(s: &str) -> std::result::Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    let num = |t: &str| {
        t.parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| format!("`{t}` is not a finite number"))
    };
    match parts.as_slice() {
        [a, b] => Ok([num(a)?, num(b)?]),
        _ => Err(format!(
            "`{s}`: expected two numbers separated by a comma, e.g. 1,0.5"
        )),
    }
}

impl MethodFlags {
    /// The flags that were given, as the keys of a `[[methods]]` table.
    pub fn to_table(&self) -> toml::Table {
        let mut t = toml::Table::new();
        let mut put = |k: &str, v: Option<toml::Value>| {
            if let Some(v) = v {
                t.insert(k.into(), v);
            }
        };
        let s = |x: Option<String>| x.map(toml::Value::String);
        put(
            "method",
            s(Some(
                self.method.unwrap_or(calib::MethodKind::Trr).name().into(),
            )),
        );
        put("label", s(self.label.clone()));
        put("objective", s(self.objective.map(|o| o.name().into())));
        put("param", s(self.param.map(|p| p.name().into())));
        put("algorithm", s(self.algorithm.map(|l| l.name().into())));
        put("x_scale", s(self.x_scale.map(|l| l.name().into())));
        put("loss", s(self.loss.map(|l| l.name().into())));
        put("f_scale_deg", self.f_scale_deg.map(toml::Value::Float));
        put("tol", self.tol.map(toml::Value::Float));
        put(
            "max_nfev",
            self.max_nfev.map(|n| toml::Value::Integer(n as i64)),
        );
        put("start", s(self.start.map(|x| x.name().into())));
        put(
            "magnitude_weight",
            self.magnitude_weight.map(toml::Value::Float),
        );
        put("dip_weight", self.dip_weight.map(toml::Value::Float));
        put(
            "joint_weights",
            self.joint_weights
                .map(|[a, b]| toml::Value::Array(vec![a.into(), b.into()])),
        );
        put(
            "initial",
            self.initial.map(|[kg, km]| {
                let mut t = toml::Table::new();
                t.insert("kg".into(), kg.into());
                t.insert("km".into(), km.into());
                toml::Value::Table(t)
            }),
        );
        put("temperature", s(self.temperature.map(|x| x.name().into())));
        put("row_weights", s(self.row_weights.map(|x| x.name().into())));
        put("sigma_g", self.sigma_g.map(toml::Value::Float));
        put("sigma_m", self.sigma_m.map(toml::Value::Float));
        put(
            "constraints_on",
            s(self.constraints_on.map(|x| x.name().into())),
        );
        put("rbf_input", s(self.rbf_input.map(|x| x.name().into())));
        put("rbf_design", s(self.rbf_design.map(|x| x.name().into())));
        put("spread", self.spread.map(toml::Value::Float));
        put("cv", self.cv.then_some(toml::Value::Boolean(true)));
        put("lambda", self.lambda.map(toml::Value::Float));
        put(
            "max_neurons",
            self.max_neurons.map(|n| toml::Value::Integer(n as i64)),
        );
        put(
            "standardise",
            self.standardise.then_some(toml::Value::Boolean(true)),
        );
        put("stage", s(self.stage.map(|x| x.name().into())));
        put(
            "known_dip",
            self.known_dip.then_some(toml::Value::Boolean(true)),
        );
        put("group_tol_deg", self.group_tol_deg.map(toml::Value::Float));
        t
    }
}

/// An experiment as written in `experiments/NAME.toml`, before validation. One document
/// for both kinds of trial: a `[shots]` table (or `kind = "shots"`) makes it a shots
/// experiment, otherwise it is a stand experiment.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct Document {
    name: String,
    #[serde(default)]
    description: String,
    #[serde(default)]
    kind: Option<KindName>,
    #[serde(default = "default_seed")]
    seed: u64,
    #[serde(default = "default_trials")]
    trials: usize,
    #[serde(default)]
    scenario: Option<Scenario>,
    #[serde(default)]
    shots: Option<ShotsPattern>,
    #[serde(default)]
    stand: Option<bool>,
    #[serde(default)]
    methods: Vec<toml::Table>,
    #[serde(default)]
    sweep: Option<Sweep>,
    #[serde(default)]
    well: Option<WellSpec>,
}

/// The kind of trial an experiment runs, as the `kind` key names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
enum KindName {
    Stand,
    Shots,
}

impl Document {
    /// The kind: `kind` when given, else shots when there is a `[shots]` table.
    fn kind(&self) -> KindName {
        self.kind.unwrap_or(if self.shots.is_some() {
            KindName::Shots
        } else {
            KindName::Stand
        })
    }
}

fn default_seed() -> u64 {
    7
}
fn default_trials() -> usize {
    200
}

/// A validated plan: what `reproduce`, `sweep` and a library user run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// Short name (the default results folder is `results/NAME`).
    pub name: String,
    /// What it is for.
    pub description: String,
    /// Experiment seed: trial `t` of every cell is seeded by `(seed, t)`.
    pub seed: u64,
    /// Monte-Carlo trials per cell.
    pub trials: usize,
    /// The base scenario.
    pub scenario: Scenario,
    /// The methods compared, labels unique.
    pub methods: Vec<MethodPlan>,
    /// The sweep axes (absent: one cell, the base scenario).
    pub sweep: Option<Sweep>,
    /// What a trial simulates and scores: a stand (the `methods` above) or a device's
    /// shots (its own methods and references).
    pub kind: Kind,
    /// The well along which each calibration's position error at TD is measured
    /// (`[well]`, stand experiments; crate::well).
    pub well: Option<WellSpec>,
    /// The cells (derived from the scenario and the sweep).
    #[serde(skip)]
    pub cells: Vec<Cell>,
    /// Where the plan came from (a file, or `command line`), for messages.
    #[serde(skip)]
    pub source: String,
}

/// What one trial of a plan simulates and scores.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub enum Kind {
    /// A calibration stand: the plan's methods fitted to simulated stand data, their
    /// errors on noisy and clean test sets ([`crate::TrialRecord`]).
    Stand,
    /// A device's reference-free shots: the shots methods scored by leave-one-out against
    /// the noise floor and the same device calibrated on a stand ([`crate::ShotsRecord`]).
    Shots(ShotsPlan),
}

/// Builds a [`Plan`] from an experiment TOML, with the command line's overrides.
#[derive(Debug, Clone)]
pub struct PlanBuilder {
    doc: Document,
    source: String,
}

impl PlanBuilder {
    /// Parse experiment TOML text; `source` names the file in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<Self> {
        let doc: Document = toml::from_str(text).map_err(|e| Error::Parse {
            file: source.into(),
            message: formats::error::source_message(text, e.span().map(|s| s.start), e.message()),
        })?;
        Ok(Self {
            doc,
            source: source.into(),
        })
    }

    /// Read an experiment file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// A plan of the default (paper) scenario and no methods, named `name`: the start of a
    /// plan built from flags alone.
    pub fn new(name: &str) -> Self {
        Self {
            doc: Document {
                name: name.into(),
                description: String::new(),
                seed: default_seed(),
                trials: default_trials(),
                kind: None,
                scenario: None,
                shots: None,
                stand: None,
                methods: Vec::new(),
                sweep: None,
                well: None,
            },
            source: "command line".into(),
        }
    }

    /// Override the trials per cell (a flag beats the file).
    pub fn trials(mut self, trials: Option<usize>) -> Self {
        if let Some(t) = trials {
            self.doc.trials = t;
        }
        self
    }

    /// Override the seed (a flag beats the file).
    pub fn seed(mut self, seed: Option<u64>) -> Self {
        if let Some(s) = seed {
            self.doc.seed = s;
        }
        self
    }

    /// Add a method given by flags.
    pub fn method(mut self, flags: &MethodFlags) -> Self {
        self.doc.methods.push(flags.to_table());
        self
    }

    /// Validate everything before any work starts: the methods (each key a setting of its
    /// method, labels unique), the counts, the scenario of every cell, and that every
    /// method can be built for every cell.
    pub fn build(self) -> Result<Plan> {
        let invalid = |message: String| Error::Invalid {
            file: self.source.clone(),
            message,
        };
        let d = &self.doc;
        if d.trials == 0 {
            return Err(invalid("trials must be at least 1".into()));
        }
        if d.trials > MAX_TRIALS {
            return Err(invalid(format!(
                "trials = {} is more than the limit of {MAX_TRIALS} per cell (each trial is kept in memory until its cell is written)",
                d.trials
            )));
        }
        check_name(&d.name).map_err(&invalid)?;
        let kind = d.kind();
        if kind == KindName::Stand {
            for (key, given) in [("[shots]", d.shots.is_some()), ("stand", d.stand.is_some())] {
                if given {
                    return Err(invalid(format!(
                        "`{key}` belongs to a shots experiment, but this one has kind = \"stand\": remove it or set kind = \"shots\""
                    )));
                }
            }
        }
        let scenario = d.scenario.clone().unwrap_or_else(|| match kind {
            KindName::Stand => Scenario::default(),
            KindName::Shots => Scenario::field_mems(),
        });
        let pattern = match kind {
            KindName::Stand => None,
            KindName::Shots => Some(d.shots.clone().unwrap_or_else(ShotsPattern::field_mems)),
        };
        let cells = cells(&scenario, pattern.as_ref(), d.sweep.as_ref()).map_err(&invalid)?;
        for cell in &cells {
            cell.scenario
                .validate()
                .map_err(|e| invalid(format!("{}: {e}", cell.describe())))?;
            for (key, n) in [
                ("train_positions", cell.scenario.train_positions),
                ("test_positions", cell.scenario.test_positions),
            ] {
                if n > MAX_POSITIONS {
                    return Err(invalid(format!(
                        "{}: scenario.{key} = {n} is more than the limit of {MAX_POSITIONS} positions per set (about 200 bytes each in memory)",
                        cell.describe()
                    )));
                }
            }
        }
        let (methods, kind) = match pattern {
            None => (
                stand_methods(&d.methods, &cells).map_err(&invalid)?,
                Kind::Stand,
            ),
            Some(pattern) => {
                let methods = crate::shots_plan::methods(&d.methods).map_err(&invalid)?;
                for c in &cells {
                    let shots = c.shots.as_ref().unwrap_or(&pattern);
                    crate::shots_plan::check_cell(&c.describe(), &c.scenario, shots, &methods)
                        .map_err(&invalid)?;
                }
                (
                    Vec::new(),
                    Kind::Shots(ShotsPlan {
                        pattern,
                        methods,
                        stand: d.stand.unwrap_or(true),
                    }),
                )
            }
        };
        if let Some(w) = &d.well {
            if !matches!(kind, Kind::Stand) {
                return Err(invalid(
                    "[well] belongs to a stand experiment: a shots experiment scores directions, not a well".into(),
                ));
            }
            crate::well::Well::load(w, &self.source)?;
        }
        Ok(Plan {
            name: d.name.clone(),
            description: d.description.clone(),
            seed: d.seed,
            trials: d.trials,
            scenario,
            methods,
            sweep: d.sweep.clone(),
            kind,
            well: d.well.clone(),
            cells,
            source: self.source,
        })
    }
}

/// An experiment's `name` names its results folder (`results/NAME`): one path component
/// of letters, digits, `_`, `-` and `.`, not `.` or `..`.
pub fn check_name(name: &str) -> std::result::Result<(), String> {
    let ok = !name.is_empty()
        && name != "."
        && name != ".."
        && name.len() <= 100
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(format!(
            "name = {:?}: expected one folder name of letters, digits, `_`, `-` and `.` (it names the results folder results/NAME), at most 100 characters",
            name.chars().take(60).collect::<String>()
        ))
    }
}

/// The stand methods of a plan: each table through [`MethodPlan::from_table`], labels
/// unique, and every method built for every cell.
fn stand_methods(
    tables: &[toml::Table],
    cells: &[Cell],
) -> std::result::Result<Vec<MethodPlan>, String> {
    let mut methods: Vec<MethodPlan> = Vec::with_capacity(tables.len());
    for (i, t) in tables.iter().enumerate() {
        let m = MethodPlan::from_table(t.clone(), &format!("methods[{i}]"))?;
        if let Some(j) = methods.iter().position(|o| o.label == m.label) {
            return Err(format!(
                "methods[{i}]: label `{}` is also the label of methods[{j}]: labels must be unique (they key the tables); give one a `label`",
                m.label
            ));
        }
        methods.push(m);
    }
    for cell in cells {
        for (i, m) in methods.iter().enumerate() {
            let order = m.spec.temperature();
            let needed_t = match order {
                model::TemperatureOrder::None => 0,
                model::TemperatureOrder::Linear => 2,
                model::TemperatureOrder::Quadratic => 3,
            };
            let distinct = cell.scenario.temperature.as_ref().map_or(0, |t| {
                if t.range_c[0] == t.range_c[1] {
                    1
                } else {
                    t.steps.unwrap_or(usize::MAX)
                }
            });
            if distinct < needed_t {
                return Err(format!(
                    "{}: methods[{i}] ({}) fits {order} temperature terms, which need at least {needed_t} distinct temperatures, but the scenario gives {}: set scenario.temperature (range_c, steps) or temperature = \"none\"",
                    cell.describe(),
                    m.label,
                    match distinct {
                        0 => "none (no [scenario.temperature])".to_string(),
                        n => n.to_string(),
                    }
                ));
            }
            let needed = m.spec.min_positions();
            if cell.scenario.train_positions < needed {
                return Err(format!(
                    "{}: scenario.train_positions = {} is fewer than the {needed} parameters of methods[{i}] ({})",
                    cell.describe(),
                    cell.scenario.train_positions,
                    m.label
                ));
            }
            m.spec
                .build(&cell.site(false))
                .map_err(|e| format!("{}: methods[{i}] ({}): {e}", cell.describe(), m.label))?;
        }
    }
    Ok(methods)
}

impl Plan {
    /// Parse and validate experiment TOML text.
    pub fn from_toml(text: &str, source: &str) -> Result<Self> {
        PlanBuilder::from_toml(text, source)?.build()
    }

    /// Read and validate an experiment file.
    pub fn load(path: &Path) -> Result<Self> {
        PlanBuilder::load(path)?.build()
    }

    /// The plan's fingerprint: everything that determines the records (not comments,
    /// layout or the description). Guards `--resume` against another plan's files.
    pub fn fingerprint(&self) -> u64 {
        let key = (
            &self.name,
            self.seed,
            self.trials,
            &self.scenario,
            &self.methods,
            &self.sweep,
        );
        // a stand plan's key is unchanged from before there were two kinds, so its resume
        // states stay valid
        let json = match (&self.kind, &self.well) {
            (Kind::Stand, None) => serde_json::to_string(&key),
            (Kind::Stand, Some(w)) => serde_json::to_string(&(key, w)),
            (Kind::Shots(s), _) => serde_json::to_string(&(key, s)),
        }
        .unwrap_or_default();
        crate::stats::fnv1a(json.as_bytes())
    }

    /// The seed of trial `t`: the same in every cell (common random numbers), so cells see
    /// the same stands scaled by their own settings and comparisons between cells are
    /// paired.
    pub fn trial_seed(&self, t: usize) -> u64 {
        simulator::derive_seed(self.seed, &[t as u64])
    }

    /// The rows of one trial, in record order: the stand methods' labels, or the shots
    /// methods' followed by the references (noise floor, stand).
    pub fn rows(&self) -> Vec<String> {
        match &self.kind {
            Kind::Stand => self.methods.iter().map(|m| m.label.clone()).collect(),
            Kind::Shots(s) => s.rows(),
        }
    }

    /// The shots part of a shots plan.
    pub fn shots(&self) -> Option<&ShotsPlan> {
        match &self.kind {
            Kind::Shots(s) => Some(s),
            Kind::Stand => None,
        }
    }

    /// The axis labels of the sweep (empty without one).
    pub fn axis_labels(&self) -> Vec<String> {
        self.sweep
            .as_ref()
            .map(|s| s.axes.iter().map(Axis::label).collect())
            .unwrap_or_default()
    }

    /// Per cell, the value of each axis (`base` for an axis a one-at-a-time cell does not
    /// move).
    pub fn axis_values(&self, cell: usize) -> Vec<String> {
        let n = self.sweep.as_ref().map_or(0, |s| s.axes.len());
        let c = &self.cells[cell];
        (0..n)
            .map(|a| {
                c.values
                    .iter()
                    .find(|v| v.axis == a)
                    .map_or("base".to_string(), |v| v.value.clone())
            })
            .collect()
    }
}

/// How the axes combine.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SweepMode {
    /// Every combination of the axes' values.
    #[default]
    Grid,
    /// One axis at a time, the others at the base scenario.
    OneAtATime,
}

/// The sweep axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    /// Grid or one at a time.
    #[serde(default)]
    pub mode: SweepMode,
    /// The axes.
    pub axes: Vec<Axis>,
}

/// One sweep axis: a scenario field (dotted path under `[scenario]`) and its values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// Dotted key under `[scenario]`, e.g. `noise.sigma_g` or `train_positions`.
    /// Several keys may move together: `keys = ["noise.sigma_g", "noise.sigma_m"]` with
    /// values that are arrays of the same length.
    #[serde(default)]
    pub key: Option<String>,
    /// Several keys set together (each value is then an array, one entry per key).
    #[serde(default)]
    pub keys: Vec<String>,
    /// The values.
    pub values: Vec<toml::Value>,
    /// Axis label for tables and plots (defaults to the key).
    #[serde(default)]
    pub label: Option<String>,
    /// A numeric value to plot per axis value (defaults to the value itself when numeric,
    /// or its first element).
    #[serde(default)]
    pub plot_values: Option<Vec<f64>>,
    /// Plot this axis on a log scale (defaults to true when the values span 2 decades).
    #[serde(default)]
    pub log: Option<bool>,
}

impl Axis {
    /// The keys this axis sets.
    pub fn key_list(&self) -> Vec<String> {
        let mut k = self.keys.clone();
        if let Some(s) = &self.key {
            k.insert(0, s.clone());
        }
        k
    }

    /// Its label.
    pub fn label(&self) -> String {
        self.label
            .clone()
            .unwrap_or_else(|| self.key_list().join("+"))
    }
}

/// The cells of a sweep (one cell, the base, when there is no sweep).
///
/// One rule for axis keys, whatever the kind: a key that starts with `scenario.` or
/// `shots.` moves that table; any other key is under `[scenario]` (`noise.sigma_g` is
/// `scenario.noise.sigma_g`). A stand experiment has no `[shots]` to move.
fn cells(
    base_scenario: &Scenario,
    base_shots: Option<&ShotsPattern>,
    sweep: Option<&Sweep>,
) -> std::result::Result<Vec<Cell>, String> {
    let Some(sweep) = sweep else {
        return Ok(vec![Cell {
            index: 0,
            values: Vec::new(),
            scenario: base_scenario.clone(),
            shots: base_shots.cloned(),
        }]);
    };
    if sweep.axes.is_empty() {
        return Err("sweep.axes is empty: give at least one axis or remove [sweep]".into());
    }
    for (a, axis) in sweep.axes.iter().enumerate() {
        let keys = axis.key_list();
        if keys.is_empty() {
            return Err(format!("sweep.axes[{a}] needs `key` or `keys`"));
        }
        if axis.values.is_empty() {
            return Err(format!("sweep.axes[{a}] ({}) has no values", axis.label()));
        }
        if let Some(p) = &axis.plot_values
            && p.len() != axis.values.len()
        {
            return Err(format!(
                "sweep.axes[{a}] ({}): plot_values has {} entries, values has {}: give one plotted number per value",
                axis.label(),
                p.len(),
                axis.values.len()
            ));
        }
        if base_shots.is_none()
            && let Some(k) = keys.iter().find(|k| k.starts_with("shots."))
        {
            return Err(format!(
                "sweep.axes[{a}]: key `{k}` moves [shots], but a stand experiment has no shots (keys move `scenario.` or, in a shots experiment, `shots.`)"
            ));
        }
    }
    let to_value = |what: &str, v: std::result::Result<toml::Value, toml::ser::Error>| {
        v.map_err(|e| format!("cannot represent the {what}: {e}"))
    };
    let base_scenario = to_value("scenario", toml::Value::try_from(base_scenario))?;
    let base_shots = base_shots
        .map(|s| to_value("shots", toml::Value::try_from(s)))
        .transpose()?;
    let mut cells = Vec::new();
    for (index, combo) in sweep.combinations().into_iter().enumerate() {
        let mut scenario = base_scenario.clone();
        let mut shots = base_shots.clone();
        let mut values = Vec::new();
        for (a, choice) in combo.iter().enumerate() {
            let axis = &sweep.axes[a];
            let Some(v) = choice else { continue };
            let val = &axis.values[*v];
            let keys = axis.key_list();
            let pairs: Vec<(&String, &toml::Value)> = if keys.len() == 1 {
                vec![(&keys[0], val)]
            } else {
                let arr = val.as_array().filter(|a| a.len() == keys.len()).ok_or_else(|| {
                    format!(
                        "sweep.axes[{a}]: with {} keys each value must be an array of {} entries, got {val}",
                        keys.len(),
                        keys.len()
                    )
                })?;
                keys.iter().zip(arr).collect()
            };
            for (k, x) in pairs {
                let (root, path, prefix) = match (k.strip_prefix("shots."), shots.as_mut()) {
                    (Some(rest), Some(sh)) => (sh, rest, "shots."),
                    _ => (
                        &mut scenario,
                        k.strip_prefix("scenario.").unwrap_or(k),
                        "scenario.",
                    ),
                };
                set_path(root, path, x.clone(), prefix)
                    .map_err(|e| format!("sweep.axes[{a}]: {e}"))?;
            }
            values.push(AxisValue::of(a, axis, *v));
        }
        let context = || {
            values
                .iter()
                .map(|v| format!("{} = {}", v.label, v.value))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let scenario: Scenario = scenario.try_into().map_err(|e: toml::de::Error| {
            format!(
                "cell {index} ({}): scenario: {}",
                context(),
                e.to_string().trim_end()
            )
        })?;
        let shots: Option<ShotsPattern> = shots
            .map(|s| {
                s.try_into().map_err(|e: toml::de::Error| {
                    format!(
                        "cell {index} ({}): shots: {}",
                        context(),
                        e.to_string().trim_end()
                    )
                })
            })
            .transpose()?;
        cells.push(Cell {
            index,
            values,
            scenario,
            shots,
        });
    }
    Ok(cells)
}

/// Set `path` (dotted) inside a TOML table, creating intermediate tables; the last key
/// must already exist in the scenario or be a known optional field (checked when the
/// scenario is deserialised again, which names unknown keys).
/// `prefix` (`scenario.` or empty) names the root in errors.
pub(crate) fn set_path(
    root: &mut toml::Value,
    path: &str,
    v: toml::Value,
    prefix: &str,
) -> std::result::Result<(), String> {
    let mut cur = root;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, p) in parts.iter().enumerate() {
        let table = cur
            .as_table_mut()
            .ok_or_else(|| format!("`{prefix}{}` is not a table", parts[..i].join(".")))?;
        if i + 1 == parts.len() {
            table.insert(p.to_string(), v);
            return Ok(());
        }
        cur = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Ok(())
}

impl Sweep {
    /// The cells as value indices per axis: every combination (grid), or one axis at a
    /// time with the others at the base (`None`).
    pub fn combinations(&self) -> Vec<Vec<Option<usize>>> {
        let n = self.axes.len();
        match self.mode {
            SweepMode::Grid => self.axes.iter().fold(vec![vec![]], |c, axis| {
                c.into_iter()
                    .flat_map(|prefix: Vec<Option<usize>>| {
                        (0..axis.values.len()).map(move |v| {
                            let mut p = prefix.clone();
                            p.push(Some(v));
                            p
                        })
                    })
                    .collect()
            }),
            SweepMode::OneAtATime => (0..n)
                .flat_map(|a| {
                    (0..self.axes[a].values.len()).map(move |v| {
                        let mut p = vec![None; n];
                        p[a] = Some(v);
                        p
                    })
                })
                .collect(),
        }
    }
}

/// One cell of a sweep: the values of the axes and the scenario they give.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Cell {
    /// Cell index (part of every trial's seed).
    pub index: usize,
    /// The axis values of this cell (in one-at-a-time mode, only the moved axis).
    pub values: Vec<AxisValue>,
    /// The scenario.
    pub scenario: Scenario,
    /// How the device's shots are taken (shots experiments only).
    pub shots: Option<ShotsPattern>,
}

/// An axis value of a cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisValue {
    /// Axis index.
    pub axis: usize,
    /// Axis label.
    pub label: String,
    /// Value as written.
    pub value: String,
    /// Numeric value for plots.
    pub plot: f64,
    /// How tables and messages show it: the plotted number when the axis gives
    /// `plot_values` (a multi-key axis's value is every key's array), else its short label
    /// (a stand pattern by its `kind`, an array by its distinct entries).
    pub shown: String,
}

impl AxisValue {
    /// Value `v` of axis `a`.
    pub fn of(a: usize, axis: &Axis, v: usize) -> Self {
        let val = &axis.values[v];
        let given = axis.plot_values.as_ref().and_then(|p| p.get(v)).copied();
        let num = |x: &toml::Value| x.as_float().or_else(|| x.as_integer().map(|i| i as f64));
        let plot = given
            .or_else(|| num(val))
            .or_else(|| val.as_array().and_then(|a| a.first()).and_then(num))
            .unwrap_or(v as f64);
        Self {
            axis: a,
            label: axis.label(),
            value: val.to_string(),
            plot,
            shown: given.map_or_else(|| short(val), |x| format!("{x}")),
        }
    }
}

/// A short label of an axis value: a pattern table shows its `kind`, an array its
/// entries' short labels (once when they agree).
pub(crate) fn short(v: &toml::Value) -> String {
    match v {
        toml::Value::Table(t) => t
            .get("kind")
            .and_then(|k| k.as_str())
            .map_or_else(|| v.to_string(), String::from),
        toml::Value::Array(a) => {
            let parts: Vec<String> = a.iter().map(short).collect();
            let mut uniq = parts.clone();
            uniq.dedup();
            if uniq.len() == 1 {
                uniq.remove(0)
            } else {
                parts.join("/")
            }
        }
        toml::Value::String(s) => s.clone(),
        _ => v.to_string(),
    }
}

impl Cell {
    /// `cell 3 (noise.sigma_g = 0.01)`.
    pub fn describe(&self) -> String {
        if self.values.is_empty() {
            return format!("cell {} (base)", self.index);
        }
        format!(
            "cell {} ({})",
            self.index,
            self.values
                .iter()
                .map(|v| format!("{} = {}", v.label, v.shown))
                .collect::<Vec<_>>()
                .join(", ")
        )
    }
}

impl Cell {
    /// What the methods need to know of this cell's stand (its earth field).
    pub fn site(&self, identify: bool) -> Site {
        Site {
            b: self.scenario.b,
            dip_deg: self.scenario.dip_deg,
            identify,
        }
    }
}

//! The shots part of a plan: its calibrations (the `[[methods]]` of a shots experiment:
//! a stage, non-linear and temperature terms), its rows (the methods, the noise floor, the
//! stand comparison) and the checks of its layout. Below the plan, which holds it in
//! [`crate::plan::Kind::Shots`]; the trial that runs it is [`crate::shots`].

use calib::{MethodSpec, Objective, TrrSpec};
use field::{NonLinear, Options, Stage};
use model::{Parameterisation, TemperatureOrder};
use serde::{Deserialize, Serialize};
use simulator::{Scenario, ShotsPattern};

/// One shots calibration of a plan: its label and settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShotsMethod {
    /// Label in tables (unique within a plan).
    pub label: String,
    /// How far the calibration goes.
    pub stage: Stage,
    /// Optional non-linear terms (joint stage only).
    pub nonlinear: NonLinear,
    /// Temperature terms (joint stage only; the shots need temperatures).
    pub temperature: TemperatureOrder,
}

impl ShotsMethod {
    /// The calibration options.
    pub fn options(&self) -> Options {
        Options::default()
            .stage(self.stage)
            .nonlinear(self.nonlinear)
            .temperature(self.temperature)
    }

    /// The first joint, linear method without temperature terms is the one the others are
    /// compared with.
    pub fn is_plain_joint(&self) -> bool {
        self.stage == Stage::Joint
            && self.nonlinear == NonLinear::Off
            && self.temperature == TemperatureOrder::None
    }
}

/// Parse a stage name: `ellipsoid`, `aligned` or `joint`.
pub fn parse_stage(s: &str) -> std::result::Result<Stage, String> {
    // the names are calib's (`method = "field"` takes the same ones)
    s.parse::<calib::FieldStage>()
        .map(Stage::from)
        .map_err(|e| e.to_string())
}

/// The name of a stage.
pub fn stage_name(s: Stage) -> &'static str {
    calib::FieldStage::from(s).name()
}

/// Parse non-linear terms: `off`, `auto` (orders 0..=2 chosen by leave-one-out), `1`
/// (cubic) or `2` (cubic + quintic).
pub fn parse_nonlinear(s: &str) -> std::result::Result<NonLinear, String> {
    match s {
        "off" | "0" => Ok(NonLinear::Off),
        "auto" => Ok(NonLinear::Auto { max_order: 2 }),
        "1" => Ok(NonLinear::Order(1)),
        "2" => Ok(NonLinear::Order(2)),
        _ => Err(format!(
            "unknown non-linear setting `{s}`: expected off, auto, 1 (cubic) or 2 (cubic + quintic)"
        )),
    }
}

/// The name of a non-linear setting (as [`parse_nonlinear`] reads it).
pub fn nonlinear_name(n: NonLinear) -> String {
    match n {
        NonLinear::Off => "off".into(),
        NonLinear::Order(k) => k.to_string(),
        NonLinear::Auto { max_order } => format!("auto (orders 0..={max_order})"),
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct MethodDoc {
    #[serde(default)]
    label: Option<String>,
    #[serde(default = "default_stage")]
    stage: String,
    #[serde(default)]
    nonlinear: Option<String>,
    /// `none` (default), `linear` or `quadratic`, as the stand methods' key.
    #[serde(default)]
    temperature: TemperatureOrder,
}

fn default_stage() -> String {
    "joint".into()
}

impl ShotsMethod {
    /// A method from the keys of one `[[methods]]` table of a shots experiment; `at`
    /// names the table in errors.
    pub fn from_table(table: toml::Table, at: &str) -> std::result::Result<Self, String> {
        let m: MethodDoc = toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| format!("{at}: {}", e.message().trim_end()))?;
        let stage = parse_stage(&m.stage).map_err(|e| format!("{at}.stage: {e}"))?;
        let nonlinear = match &m.nonlinear {
            None => NonLinear::Off,
            Some(s) => parse_nonlinear(s).map_err(|e| format!("{at}.nonlinear: {e}"))?,
        };
        if nonlinear != NonLinear::Off && stage != Stage::Joint {
            return Err(format!(
                "{at}: non-linear terms are fitted in the joint refinement only: set stage = \"joint\" or nonlinear = \"off\""
            ));
        }
        let temperature = m.temperature;
        if temperature.is_some() && stage != Stage::Joint {
            return Err(format!(
                "{at}: temperature terms are fitted in the joint refinement only: set stage = \"joint\" or temperature = \"none\""
            ));
        }
        let mut label = m.label.clone().unwrap_or_else(|| match nonlinear {
            NonLinear::Off => stage_name(stage).to_string(),
            n => format!("{} + non-linear {}", stage_name(stage), nonlinear_name(n)),
        });
        if m.label.is_none() && temperature.is_some() {
            label = format!("{label}, temperature {temperature}");
        }
        Ok(Self {
            label,
            stage,
            nonlinear,
            temperature,
        })
    }
}

/// The methods of a shots plan from its `[[methods]]` tables, labels unique.
pub(crate) fn methods(tables: &[toml::Table]) -> std::result::Result<Vec<ShotsMethod>, String> {
    if tables.is_empty() {
        return Err(
            "no [[methods]]: give at least one field calibration (stage = \"joint\")".into(),
        );
    }
    let mut methods: Vec<ShotsMethod> = Vec::new();
    for (i, t) in tables.iter().enumerate() {
        let at = format!("methods[{i}]");
        let m = ShotsMethod::from_table(t.clone(), &at)?;
        if let Some(j) = methods.iter().position(|o| o.label == m.label) {
            return Err(format!(
                "{at}: label `{}` is also the label of methods[{j}]: labels must be unique",
                m.label
            ));
        }
        methods.push(m);
    }
    Ok(methods)
}

/// Check one cell of a shots plan (`describe` names it in errors): its layout is one a
/// field calibration can work with, and its shots have temperatures where a method fits
/// temperature terms.
pub(crate) fn check_cell(
    describe: &str,
    scenario: &Scenario,
    shots: &ShotsPattern,
    methods: &[ShotsMethod],
) -> std::result::Result<(), String> {
    check_size(shots).map_err(|e| format!("{describe}: {e}"))?;
    shots.validate().map_err(|e| format!("{describe}: {e}"))?;
    check_layout(shots).map_err(|e| format!("{describe}: {e}"))?;
    if scenario.temperature.is_none()
        && let Some(i) = methods.iter().position(|m| m.temperature.is_some())
    {
        return Err(format!(
            "{describe}: methods[{i}] fits temperature terms, but the shots have no temperatures: add a [scenario.temperature] table (range_c, reference_c, drift)"
        ));
    }
    Ok(())
}

/// The part of a shots experiment a stand experiment does not have.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShotsPlan {
    /// How the base cell's shots are taken (`[shots]`).
    pub pattern: ShotsPattern,
    /// The shots calibrations compared (`[[methods]]`).
    pub methods: Vec<ShotsMethod>,
    /// Whether the stand comparison runs (the same seed's stand, Method I joint and the
    /// vector calibration, applied to the shots).
    pub stand: bool,
}

impl ShotsPlan {
    /// The row labels of the tables: the methods, then the references.
    pub fn rows(&self) -> Vec<String> {
        let mut r: Vec<String> = self.methods.iter().map(|m| m.label.clone()).collect();
        r.push(FLOOR.into());
        if self.stand {
            for (name, _) in stand_specs() {
                r.push(format!("stand ({name}), named axis"));
                r.push(format!("stand ({name}), true axis"));
            }
        }
        r
    }
}

/// The label of the noise-floor rows.
pub const FLOOR: &str = "noise floor (true calibration)";

/// The stand experiments' limit on a set's positions ([`crate::plan::MAX_POSITIONS`]),
/// applied to each count of a shots layout and to their total, before anything is
/// allocated: a shot takes about as much memory as a position, and a typo must not exhaust
/// the machine.
fn check_size(p: &ShotsPattern) -> std::result::Result<(), String> {
    use crate::limits::MAX_POSITIONS;
    for (key, n) in [
        ("free", p.free),
        ("groups", p.groups),
        ("per_group", p.per_group),
    ] {
        if n > MAX_POSITIONS {
            return Err(format!(
                "shots.{key} = {n} is more than the limit of {MAX_POSITIONS} shots (about 200 bytes each in memory)"
            ));
        }
    }
    if p.len() > MAX_POSITIONS {
        return Err(format!(
            "shots.free + shots.groups x shots.per_group = {} + {} x {} is more than the limit of {MAX_POSITIONS} shots (about 200 bytes each in memory)",
            p.free, p.groups, p.per_group
        ));
    }
    Ok(())
}

/// A layout a field calibration can work with (the same limits as the field crate's
/// errors, checked before any trial runs).
fn check_layout(p: &ShotsPattern) -> std::result::Result<(), String> {
    if p.groups == 0 {
        return Err("shots.groups = 0: a field calibration needs at least one same-direction group (its accuracy is measured on them)".into());
    }
    if p.per_group < 3 {
        return Err(format!(
            "shots.per_group = {}: a same-direction group needs at least 3 shots (2 to leave one out and compare)",
            p.per_group
        ));
    }
    if p.len() < 9 {
        return Err(format!(
            "{} shots: a field calibration needs at least 9 (each ellipsoid has 9 parameters)",
            p.len()
        ));
    }
    Ok(())
}

/// The stand methods of the comparison, with their row names: Method I joint (TRR on
/// inclination and azimuth errors) and the vector calibration (the efficient estimator of
/// a stand that records the toolface), full K per sensor (the device's misalignments and
/// the rotation between the sensors are not symmetric).
pub fn stand_specs() -> [(&'static str, MethodSpec); 2] {
    [
        (
            "Method I joint",
            MethodSpec::Trr(TrrSpec::new(Objective::Joint, Parameterisation::Full)),
        ),
        (
            "vector calibration",
            MethodSpec::Vector(calib::VectorSpec {
                param: Parameterisation::Full,
                temperature: model::TemperatureOrder::None,
            }),
        ),
    ]
}

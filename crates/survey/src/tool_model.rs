//! A tool model: the error sources of a survey tool, as data.
//!
//! TOML (or JSON of the same shape):
//!
//! ```toml
//! name = "ISCWSA MWD Rev5"
//! [[source]]
//! code = "ABZ"                 # any unique name; reported as is
//! weighting = "ABZ"            # one of the weighting functions (crate README)
//! magnitude = 0.004            # 1-sigma, in `unit`
//! unit = "m/s2"                # must be the weighting function's unit
//! propagation = "systematic"   # random | systematic | global
//! description = "MWD: Z-Accelerometer Bias"   # optional
//! ```

use crate::error::{Error, Result};
use crate::weighting::Weighting;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// How a source's errors correlate between stations (SPE 67616 appendix A).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Propagation {
    /// Independent at every station: covariances add leg by leg.
    Random,
    /// The same at every station of a survey leg: error vectors add, then square.
    Systematic,
    /// The same in every well (within one well computed as systematic).
    Global,
}

impl Propagation {
    /// `random`, `systematic` or `global`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Random => "random",
            Self::Systematic => "systematic",
            Self::Global => "global",
        }
    }
}

/// One error source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Source {
    /// Its code, e.g. `ABZ`, `DEC-U`.
    pub code: String,
    /// Its weighting function.
    pub weighting: Weighting,
    /// 1-sigma magnitude in `unit`.
    pub magnitude: f64,
    /// The magnitude's unit: the weighting function's ([`Weighting::unit`]).
    pub unit: String,
    /// Propagation.
    pub propagation: Propagation,
    /// Free text.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
}

impl Source {
    /// The magnitude in internal units (radians for angles).
    pub fn magnitude_internal(&self) -> f64 {
        self.magnitude * self.weighting.unit_factor()
    }
}

/// A tool's error sources.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ToolModel {
    /// Its name.
    pub name: String,
    /// The sources, in report order.
    #[serde(rename = "source")]
    pub sources: Vec<Source>,
}

/// The ISCWSA MWD Rev5 model as shipped (`data/iscwsa_mwd_rev5.toml`).
pub const MWD_REV5_TOML: &str = include_str!("../data/iscwsa_mwd_rev5.toml");

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSource {
    code: String,
    weighting: String,
    magnitude: f64,
    unit: String,
    propagation: String,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    name: String,
    source: Vec<RawSource>,
}

impl ToolModel {
    /// The ISCWSA MWD Rev5 model (35 sources, Rev 5.04 magnitudes), with the propagation
    /// the example workbook computes (XYM2 systematic, XYM4E random; see the README).
    pub fn mwd_rev5() -> Self {
        Self::from_toml_str(MWD_REV5_TOML, "iscwsa_mwd_rev5.toml")
            .expect("the shipped tool model parses")
    }

    /// Parse TOML; `file` names the source in errors.
    pub fn from_toml_str(s: &str, file: &str) -> Result<Self> {
        let raw: RawModel = toml::from_str(s).map_err(|e| Error::ToolModel {
            file: file.to_string(),
            message: crate::site::toml_message(&e, s),
        })?;
        Self::check(raw, file)
    }

    /// Parse JSON of the same shape (`{"name": .., "source": [{"code": .., ..}]}`).
    pub fn from_json_str(s: &str, file: &str) -> Result<Self> {
        let raw: RawModel = serde_json::from_str(s).map_err(|e| Error::ToolModel {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        Self::check(raw, file)
    }

    /// Read a tool model file (`.json` as JSON, anything else as TOML).
    pub fn from_path(path: &Path) -> Result<Self> {
        let s = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let f = path.display().to_string();
        if path.extension().is_some_and(|e| e == "json") {
            Self::from_json_str(&s, &f)
        } else {
            Self::from_toml_str(&s, &f)
        }
    }

    /// The model as TOML, in the format [`Self::from_toml_str`] reads.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }

    /// The source of the given code.
    pub fn source(&self, code: &str) -> Option<&Source> {
        self.sources.iter().find(|s| s.code == code)
    }

    /// A mutable source of the given code (to change a magnitude).
    pub fn source_mut(&mut self, code: &str) -> Option<&mut Source> {
        self.sources.iter_mut().find(|s| s.code == code)
    }

    fn check(raw: RawModel, file: &str) -> Result<Self> {
        let err = |i: usize, code: &str, msg: String| Error::ToolModel {
            file: file.to_string(),
            message: format!("source {} (`{code}`): {msg}", i + 1),
        };
        let mut sources: Vec<Source> = Vec::with_capacity(raw.source.len());
        for (i, r) in raw.source.into_iter().enumerate() {
            let weighting: Weighting = r
                .weighting
                .parse()
                .map_err(|m| err(i, &r.code, format!("key `weighting`: {m}")))?;
            let propagation = match r.propagation.as_str() {
                "random" | "R" => Propagation::Random,
                "systematic" | "S" => Propagation::Systematic,
                "global" | "G" => Propagation::Global,
                other => {
                    return Err(err(
                        i,
                        &r.code,
                        format!(
                            "key `propagation`: unknown propagation `{other}` (random, systematic or global)"
                        ),
                    ));
                }
            };
            if r.unit != weighting.unit() {
                return Err(err(
                    i,
                    &r.code,
                    format!(
                        "key `unit`: `{}` is not the unit of weighting function {} (`{}`)",
                        r.unit,
                        weighting,
                        weighting.unit()
                    ),
                ));
            }
            if !(r.magnitude.is_finite() && r.magnitude >= 0.0) {
                return Err(err(
                    i,
                    &r.code,
                    format!("key `magnitude`: {} must be finite and >= 0", r.magnitude),
                ));
            }
            if sources.iter().any(|s| s.code == r.code) {
                return Err(err(i, &r.code, "duplicate code".to_string()));
            }
            sources.push(Source {
                code: r.code,
                weighting,
                magnitude: r.magnitude,
                unit: r.unit,
                propagation,
                description: r.description,
            });
        }
        Ok(Self {
            name: raw.name,
            sources,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_model_has_35_sources_and_round_trips() {
        let m = ToolModel::mwd_rev5();
        assert_eq!(m.sources.len(), 35);
        let again = ToolModel::from_toml_str(&m.to_toml_string(), "x").unwrap();
        assert_eq!(again, m);
        let json = serde_json::to_string(&m).unwrap();
        assert_eq!(ToolModel::from_json_str(&json, "x.json").unwrap(), m);
    }

    #[test]
    fn unknown_names_are_errors_naming_them() {
        let bad = MWD_REV5_TOML.replacen("weighting = \"ABZ\"", "weighting = \"ABQ\"", 1);
        let e = ToolModel::from_toml_str(&bad, "tool.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("tool.toml") && e.contains("`ABQ`") && e.contains("`ABZ`"),
            "{e}"
        );
        let bad = MWD_REV5_TOML.replacen("propagation = \"random\"", "propagation = \"often\"", 1);
        let e = ToolModel::from_toml_str(&bad, "tool.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`often`") && e.contains("DRFR"), "{e}");
        let bad = MWD_REV5_TOML.replacen("unit = \"m/s2\"", "unit = \"mg\"", 1);
        let e = ToolModel::from_toml_str(&bad, "tool.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`mg`"), "{e}");
        let bad = MWD_REV5_TOML.replacen("magnitude = 0.35", "magnitude = 0.35\nmagnitudo = 1", 1);
        let e = ToolModel::from_toml_str(&bad, "tool.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("magnitudo"), "{e}");
    }
}

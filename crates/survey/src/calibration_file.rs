//! The calibration covariance file (`--params`): JSON.
//!
//! ```json
//! {
//!   "format": "incal-calibration-covariance/1",
//!   "parameterisation": "symmetric",
//!   "free": "both",
//!   "names": ["Kg_xx", "...", "Om_z"],
//!   "theta": [9.80665, "..."],
//!   "covariance": [[1e-6, "..."], ["..."]],
//!   "g_norm": 1.0,
//!   "b_norm": 1.0
//! }
//! ```
//!
//! `names` is optional; when present it must be the layout's names in order (a guard
//! against a covariance from another layout). `g_norm` and `b_norm` default to 1.

use crate::calibration::Calibration;
use crate::error::{Error, Result};
use model::{Free, Parameterisation};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format tag.
pub const FORMAT: &str = "incal-calibration-covariance/1";

/// The file's serde shape.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// [`FORMAT`].
    pub format: String,
    /// `symmetric`, `full` or `axes`.
    pub parameterisation: Parameterisation,
    /// `acc`, `mag` or `both`.
    pub free: Free,
    /// Parameter names (optional check).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub names: Option<Vec<String>>,
    /// Nominal parameters.
    pub theta: Vec<f64>,
    /// Covariance, one row per parameter.
    pub covariance: Vec<Vec<f64>>,
    /// Norm of the corrected gravity.
    #[serde(default = "one")]
    pub g_norm: f64,
    /// Norm of the corrected field.
    #[serde(default = "one")]
    pub b_norm: f64,
}

fn one() -> f64 {
    1.0
}

impl CalibrationFile {
    /// The file of a calibration.
    pub fn from_calibration(cal: &Calibration) -> Self {
        Self {
            format: FORMAT.into(),
            parameterisation: cal.param,
            free: cal.free,
            names: Some(cal.names()),
            theta: cal.theta.clone(),
            covariance: cal
                .covariance
                .row_iter()
                .map(|r| r.iter().copied().collect())
                .collect(),
            g_norm: cal.g_norm,
            b_norm: cal.b_norm,
        }
    }

    /// Validate into a [`Calibration`]; `file` names the source in errors.
    pub fn into_calibration(self, file: &str) -> Result<Calibration> {
        let bad = |m: String| Error::Calibration(format!("{file}: {m}"));
        if self.format != FORMAT {
            return Err(bad(format!(
                "key `format`: `{}`, expected `{FORMAT}`",
                self.format
            )));
        }
        let p = self.theta.len();
        if self.covariance.len() != p {
            return Err(bad(format!(
                "key `covariance`: {} rows for {p} parameters",
                self.covariance.len()
            )));
        }
        if let Some(i) = self.covariance.iter().position(|r| r.len() != p) {
            return Err(bad(format!(
                "key `covariance`: row {} has {} entries, expected {p}",
                i + 1,
                self.covariance[i].len()
            )));
        }
        let cal = Calibration {
            param: self.parameterisation,
            free: self.free,
            theta: self.theta,
            covariance: DMatrix::from_fn(p, p, |i, j| self.covariance[i][j]),
            g_norm: self.g_norm,
            b_norm: self.b_norm,
        };
        if cal.n_params() != p {
            return Err(bad(format!(
                "key `theta`: {p} entries, the {} parameterisation of {:?} has {}",
                cal.param,
                cal.free,
                cal.n_params()
            )));
        }
        if let Some(names) = &self.names {
            let want = cal.names();
            if names != &want {
                let i = names
                    .iter()
                    .zip(&want)
                    .position(|(a, b)| a != b)
                    .unwrap_or(names.len().min(want.len()));
                return Err(bad(format!(
                    "key `names`: entry {} is `{}`, the layout's is `{}`",
                    i + 1,
                    names.get(i).map_or("(none)", |s| s.as_str()),
                    want.get(i).map_or("(none)", |s| s.as_str())
                )));
            }
        }
        Ok(cal)
    }

    /// Parse JSON.
    pub fn from_json_str(s: &str, file: &str) -> Result<Calibration> {
        let raw: Self =
            serde_json::from_str(s).map_err(|e| Error::Calibration(format!("{file}: {e}")))?;
        raw.into_calibration(file)
    }

    /// Read a file.
    pub fn from_path(path: &Path) -> Result<Calibration> {
        let s = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_json_str(&s, &path.display().to_string())
    }
}

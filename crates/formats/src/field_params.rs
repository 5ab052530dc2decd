//! Field parameter files (`incal-field/1`): the JSON that `incal calibrate-field` (and
//! Python's `FieldResult.save`) writes, a calibration from shots without a stand.
//!
//! [`FieldDocument`] is its serde shape; [`load`] and [`parse`] read it, every key checked
//! for its type and unknown keys refused by their path, then [`FieldDocument::check`] checks
//! its values (each error naming its key): the format tag, the axis and stage names, a dip
//! within [-90, 90] deg, a unit pointing axis, finite entries of a sane size, each K
//! well-conditioned, non-linear terms of a supported basis. [`to_json`] refuses to write a
//! document that would not read back. The conversions from and to the field calibration
//! are calib's (`calib::field_file`), so this crate needs no solver.
//!
//! The `model`, `groups`, `solve` and `evaluation` keys are the calibration's report (how
//! it was chosen, the groups' directions, the solver's account, the in-sample figures):
//! free-form JSON written for the reader, never used to compute an angle.

use crate::error::{DocError, ParamsError, excerpt};
use crate::params::temperature::TemperatureV2;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format tag of a field parameter file.
pub const FORMAT: &str = "incal-field/1";

/// The largest magnitude accepted for a K entry, an offset or a terms' scale: raw units
/// per unit field. A 32-bit converter counts to 2.1e9 and magnetometers in pT read about
/// 5e7, so 1e12 is beyond any sensor while keeping a reading's square (1e24) far from a
/// double's overflow; 1e308 is a typing or writing error.
pub const MAX_ABS: f64 = 1e12;

/// The largest condition number (largest over smallest singular value) of a K. A
/// tri-axial sensor's axes agree in sensitivity to within a few percent, and soft iron
/// moves a magnetometer's by tens of percent: a condition number of 1000 is three orders
/// of magnitude beyond any calibrated sensor, and below it `K^-1` amplifies a reading's
/// rounding by at most 1000 (about 1e-13 relative in double precision). A K of
/// `diag(1, 1, 1e-17)` (every angle wrong, the shots blamed) is refused by its key.
pub const MAX_CONDITION: f64 = 1e3;

/// The largest magnitude of a non-linear coefficient (in units of the sensor's scale): a
/// term ten times the reading itself at full field is no distortion a calibration fits
/// (the fitted ones are shrunk towards zero, typically below 1e-2).
pub const MAX_TERM: f64 = 10.0;

/// How far the pointing axis's length may be from 1: a vector written to 17 digits has
/// length 1 to 1e-16; 1e-3 admits one rounded by hand to four digits.
pub const UNIT_TOL: f64 = 1e-3;

/// The stage a field calibration reached.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FieldStage {
    /// An ellipsoid per sensor and the rotation between them from the dip.
    Ellipsoid,
    /// And the pointing axis from the same-direction groups.
    Aligned,
    /// And everything refined at once.
    Joint,
}

/// A family of per-axis basis functions of the non-linear terms (see the field crate's
/// `terms` module): `odd` (`x^3`, `x^5`), `gaussian` (radial-basis functions), `quadratic`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", deny_unknown_fields)]
pub enum FieldBasis {
    /// `x^3` (order 1), `x^3, x^5` (order 2).
    Odd {
        /// 1 or 2.
        order: usize,
    },
    /// Gaussians with `centres` centres evenly over [-1, 1].
    Gaussian {
        /// 1 to 9.
        centres: usize,
    },
    /// `x^2`.
    Quadratic,
}

impl FieldBasis {
    /// Number of functions, when the basis is one incal fits (odd order 1-2, 1-9 centres).
    pub fn len_if_valid(&self) -> Option<usize> {
        match *self {
            FieldBasis::Odd { order } => (1..=2).contains(&order).then_some(order),
            FieldBasis::Gaussian { centres } => (1..=9).contains(&centres).then_some(centres),
            FieldBasis::Quadratic => Some(1),
        }
    }
}

/// The non-linear terms of one sensor: `h_j(u) = u_j + s sum_k c_kj phi_k(u_j / s)` per
/// raw axis `j` carrying terms, applied to the offset-free reading before `K^-1`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldTerms {
    /// The basis.
    pub basis: FieldBasis,
    /// The raw axes that carry terms.
    pub axes: [bool; 3],
    /// The scale `s`, raw units.
    pub scale: f64,
    /// `coefficients[k][j]`: basis function `k`, raw axis `j` (in units of the scale).
    pub coefficients: Vec<[f64; 3]>,
}

/// One sensor: `v = K h^-1(...) + O` as `K^-1 h(v - O)` corrects it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldSensor {
    /// `K`, row-major `[Kxx, Kxy, Kxz, Kyx, ...]`, raw units per unit field.
    pub k_row_major: [f64; 9],
    /// `O`, raw units.
    pub o: [f64; 3],
    /// Non-linear terms (absent: linear).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub terms: Option<FieldTerms>,
    /// The odd polynomial after `K^-1` of files before the per-axis terms: read only to
    /// be refused (recalibrate).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub nonlinear: Vec<[f64; 3]>,
}

/// A whole field parameter file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FieldDocument {
    /// [`FORMAT`].
    pub format: String,
    /// The model fitted and, with `--nonlinear auto`, how it was chosen (report).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<serde_json::Value>,
    /// The named pointing axis: `x`, `y` or `z`.
    pub axis: String,
    /// The stage reached.
    pub stage: FieldStage,
    /// The dip, degrees, within [-90, 90] (given or estimated).
    pub dip_deg: f64,
    /// Whether the dip was given.
    pub dip_known: bool,
    /// The fitted pointing axis, a unit body-frame vector.
    pub pointing_axis: [f64; 3],
    /// Its angle from the named axis, degrees, [0, 180].
    pub axis_misalignment_deg: f64,
    /// The rotation between the sensors' own frames, degrees, [0, 180].
    pub inter_sensor_rotation_deg: f64,
    /// Accelerometer.
    pub acc: FieldSensor,
    /// Magnetometer, in the accelerometer's body frame.
    pub mag: FieldSensor,
    /// The groups' directions (report).
    #[serde(default)]
    pub groups: Vec<serde_json::Value>,
    /// Temperature terms (absent without): the stand files' `calibration.temperature`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<TemperatureV2>,
    /// The joint refinement's account (report; null before the joint stage).
    #[serde(default)]
    pub solve: Option<serde_json::Value>,
    /// In-sample figures and identifiability (report).
    #[serde(default)]
    pub evaluation: Option<serde_json::Value>,
}

fn finite_sane(key: &str, v: f64) -> Result<(), DocError> {
    if !v.is_finite() || v.abs() > MAX_ABS {
        return Err(DocError::new(
            key,
            format!(
                "{} is not a finite number of at most {MAX_ABS:e} in magnitude (raw units)",
                crate::fmt_f64(v)
            ),
        ));
    }
    Ok(())
}

impl FieldSensor {
    fn check(&self, name: &str) -> Result<(), DocError> {
        let kk = format!("{name}.k_row_major");
        for (i, &v) in self.k_row_major.iter().enumerate() {
            finite_sane(&format!("{kk}[{i}]"), v)?;
        }
        for (i, &v) in self.o.iter().enumerate() {
            finite_sane(&format!("{name}.o[{i}]"), v)?;
        }
        let k = nalgebra::Matrix3::from_row_slice(&self.k_row_major);
        let sv = k.singular_values();
        let (hi, lo) = (sv.max(), sv.min());
        if !(lo > 0.0 && hi / lo <= MAX_CONDITION) {
            return Err(DocError::new(
                kk,
                format!(
                    "K is singular or nearly so (singular values {:.3e} to {:.3e}, condition number {}): expected a K whose condition number is at most {MAX_CONDITION:e}, as every calibrated sensor's is",
                    hi,
                    lo,
                    if lo > 0.0 {
                        format!("{:.3e}", hi / lo)
                    } else {
                        "infinite".into()
                    }
                ),
            ));
        }
        if !self.nonlinear.is_empty() {
            return Err(DocError::new(
                format!("{name}.nonlinear"),
                "the non-linear terms of an older incal (an odd polynomial after K^-1), which this version no longer applies: recalibrate with calibrate-field",
            ));
        }
        if let Some(t) = &self.terms {
            let tk = format!("{name}.terms");
            let Some(n) = t.basis.len_if_valid() else {
                return Err(DocError::new(
                    format!("{tk}.basis"),
                    "a basis incal does not fit: expected odd of order 1 or 2, gaussian of 1 to 9 centres, or quadratic",
                ));
            };
            if t.coefficients.len() != n {
                return Err(DocError::new(
                    format!("{tk}.coefficients"),
                    format!(
                        "{} rows for a basis of {n} function(s): expected one row of 3 per function",
                        t.coefficients.len()
                    ),
                ));
            }
            if !(t.scale > 0.0 && t.scale <= MAX_ABS) {
                return Err(DocError::new(
                    format!("{tk}.scale"),
                    format!(
                        "{}: expected a positive scale of at most {MAX_ABS:e} raw units",
                        crate::fmt_f64(t.scale)
                    ),
                ));
            }
            for (r, row) in t.coefficients.iter().enumerate() {
                for (j, &c) in row.iter().enumerate() {
                    if !(c.is_finite() && c.abs() <= MAX_TERM) {
                        return Err(DocError::new(
                            format!("{tk}.coefficients[{r}][{j}]"),
                            format!(
                                "{}: expected a coefficient of at most {MAX_TERM} in magnitude (units of the scale)",
                                crate::fmt_f64(c)
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

impl FieldDocument {
    /// Check the values (the types were checked when read), each error naming its key
    /// from the document's root.
    pub fn check(&self) -> Result<(), DocError> {
        if self.format != FORMAT {
            return Err(DocError::new(
                "format",
                format!(
                    "`{}`: expected `{FORMAT}` (a field parameter file, from incal calibrate-field)",
                    excerpt(&self.format, 60)
                ),
            ));
        }
        if self.axis.parse::<model::BodyAxis>().is_err() {
            return Err(DocError::new(
                "axis",
                format!(
                    "`{}`: expected the body axis the device points along, x, y or z",
                    excerpt(&self.axis, 60)
                ),
            ));
        }
        if !(-90.0..=90.0).contains(&self.dip_deg) {
            return Err(DocError::new(
                "dip_deg",
                format!(
                    "{} deg: expected a dip within [-90, 90] deg",
                    crate::fmt_f64(self.dip_deg)
                ),
            ));
        }
        for (key, v) in [
            ("axis_misalignment_deg", self.axis_misalignment_deg),
            ("inter_sensor_rotation_deg", self.inter_sensor_rotation_deg),
        ] {
            if !(0.0..=180.0).contains(&v) {
                return Err(DocError::new(
                    key,
                    format!(
                        "{} deg: expected an angle within [0, 180] deg",
                        crate::fmt_f64(v)
                    ),
                ));
            }
        }
        let p = nalgebra::Vector3::from(self.pointing_axis);
        // written so that a NaN length is refused too
        let unit = (p.norm() - 1.0).abs() <= UNIT_TOL;
        if !unit {
            return Err(DocError::new(
                "pointing_axis",
                format!(
                    "[{}, {}, {}] has length {}: expected a unit vector (to {UNIT_TOL:e})",
                    crate::fmt_f64(p.x),
                    crate::fmt_f64(p.y),
                    crate::fmt_f64(p.z),
                    crate::fmt_f64(p.norm())
                ),
            ));
        }
        self.acc.check("acc")?;
        self.mag.check("mag")?;
        if let Some(t) = &self.temperature {
            if !(-273.15..=1000.0).contains(&t.t0_c) {
                return Err(DocError::new(
                    "temperature.t0_c",
                    format!(
                        "{} degC is out of range: expected a reference temperature within [-273.15, 1000] degC",
                        crate::fmt_f64(t.t0_c)
                    ),
                ));
            }
            let mut sensors = vec![("acc", &t.acc)];
            if let Some(m) = &t.mag {
                sensors.push(("mag", m));
            }
            for (s, c) in sensors {
                for (name, v) in [
                    ("k1_per_c", Some(c.k1_per_c)),
                    ("o1_per_c", Some(c.o1_per_c)),
                    ("k2_per_c2", c.k2_per_c2),
                    ("o2_per_c2", c.o2_per_c2),
                ] {
                    for (i, &x) in v.iter().flatten().enumerate() {
                        finite_sane(&format!("temperature.{s}.{name}[{i}]"), x)?;
                    }
                }
            }
        }
        Ok(())
    }
}

/// Read a field parameter file: keys and types, then [`FieldDocument::check`].
pub fn load(path: &Path) -> Result<FieldDocument, ParamsError> {
    let bytes = std::fs::read(path).map_err(|cause| ParamsError::Io {
        file: path.into(),
        cause,
    })?;
    parse(&bytes, path)
}

/// Parse field parameter-file bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<FieldDocument, ParamsError> {
    let file = || path.to_path_buf();
    // the format first, so that a stand parameter file is told apart from a damaged field
    // file
    let expected = format!("expected a JSON object with `\"format\": \"{FORMAT}\"`");
    let (text, format) = crate::params::probe(bytes, path, &expected)?;
    let invalid = |key: &str, problem: String| ParamsError::Invalid {
        file: file(),
        key: key.into(),
        problem,
    };
    match format {
        Some(serde_json::Value::String(s)) if s == FORMAT => {}
        Some(serde_json::Value::String(s))
            if s == crate::params::FORMAT || s == crate::params::FORMAT_V1 =>
        {
            return Err(invalid(
                "format",
                format!(
                    "`{s}` is a stand parameter file (from incal calibrate), not a field parameter file: expected `{FORMAT}` (from incal calibrate-field)"
                ),
            ));
        }
        Some(serde_json::Value::String(s)) => {
            return Err(invalid(
                "format",
                format!(
                    "`{}`: expected `{FORMAT}` (a field parameter file, from incal calibrate-field)",
                    excerpt(&s, 60)
                ),
            ));
        }
        Some(_) => {
            return Err(invalid("format", format!("expected the string `{FORMAT}`")));
        }
        None => {
            return Err(invalid(
                "format",
                format!("missing: expected `\"format\": \"{FORMAT}\"` at the top level"),
            ));
        }
    }
    let doc: FieldDocument = crate::params::deserialize_at_path(text, path)?;
    doc.check().map_err(|e| invalid(&e.key, e.problem))?;
    Ok(doc)
}

/// The JSON text of a document (pretty-printed, arrays of numbers on one line, a final
/// newline), checked to read back: a value [`FieldDocument::check`] refuses, or a
/// non-finite number, is an error naming its key. `path` names the file in errors.
pub fn to_json(doc: &FieldDocument, path: &Path) -> Result<String, ParamsError> {
    let unwritable = |e: DocError| ParamsError::Unwritable {
        file: path.into(),
        key: e.key,
        problem: e.problem,
    };
    doc.check().map_err(unwritable)?;
    // serde_json writes NaN and infinity as `null`: reading the value back finds them.
    let value = serde_json::to_value(doc)
        .map_err(|e| unwritable(DocError::new("(top level)", e.to_string())))?;
    let _: FieldDocument = serde_path_to_error::deserialize(value).map_err(|e| {
        unwritable(DocError::new(
            e.path().to_string(),
            format!("not a finite number ({})", e.inner()),
        ))
    })?;
    let s = serde_json::to_string_pretty(doc)
        .map_err(|e| unwritable(DocError::new("(top level)", e.to_string())))?;
    let mut s = crate::params::compact_number_arrays(&s);
    s.push('\n');
    Ok(s)
}

/// Write a document atomically ([`crate::atomic::write`]) after [`to_json`]'s checks.
pub fn save(doc: &FieldDocument, path: &Path) -> Result<(), ParamsError> {
    let text = to_json(doc, path)?;
    crate::atomic::write(path, text.as_bytes()).map_err(|cause| ParamsError::Write {
        file: path.into(),
        cause,
    })
}

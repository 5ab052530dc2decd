//! A calibration's covariance from its parameter file (`--params P.json`): the
//! `incal-params/2` file `incal calibrate` writes, with its `report.covariance`
//! (crates/formats, `params::v2::CovarianceV2`). One format for a calibration and its
//! uncertainty: the sensor model (`calibration.parameterisation`, `acc`, `mag`) gives the
//! nominal parameters, the covariance member their covariance, in the gauge the file's
//! conventions fix, and `field_norm` the field magnitude the magnetometer's K is normalised
//! to. Temperature terms, when the calibration has them, are left out: a survey sees the
//! sensors at their reference temperature (the marginal covariance of the sensor
//! parameters is the block of their rows and columns).

use crate::calibration::Calibration;
use crate::error::{Error, Result};
use formats::params::Document;
use formats::params::units::{DEG, DEG2};
use formats::params::v2::{CalibrationV2, DocumentV2, KindV2};
use model::{Free, SensorErrors};
use nalgebra::{DMatrix, Matrix3, Vector3};
use std::path::Path;

/// How to get a parameter file with a covariance, for the error messages.
pub const HOW: &str = "calibrate with a sensor-model method (`incal calibrate --method trr|sqp|vector|invariant|field ... --out P.json` writes `report.covariance`)";

/// The calibration of a parameter file's document; `file` names it in errors.
pub fn from_document(doc: &DocumentV2, file: &str) -> Result<Calibration> {
    let bad = |key: &str, m: String| Error::Calibration(format!("{file}: at `{key}`: {m}"));
    let c: &CalibrationV2 = &doc.calibration;
    if c.kind != KindV2::Sensor {
        return Err(Error::Calibration(format!(
            "{file}: an `rbf` calibration has no sensor parameters and so no covariance: {HOW}"
        )));
    }
    let Some(cov) = &doc.report.covariance else {
        return Err(Error::Calibration(format!(
            "{file}: the parameter file has no parameter covariance (`report.covariance`): {HOW}"
        )));
    };
    cov.validate(c).map_err(|e| bad(&e.key, e.problem))?;
    let param = c.parameterisation.ok_or_else(|| {
        bad(
            "calibration.parameterisation",
            "missing: `symmetric`, `full` or `axes`".into(),
        )
    })?;
    let acc = c
        .acc
        .as_ref()
        .ok_or_else(|| bad("calibration.acc", "missing".into()))?;
    let sensor = |k: &[[f64; 3]; 3], o: [f64; 3], key: &str| -> Result<Vec<f64>> {
        let e = SensorErrors::new(Matrix3::from_fn(|i, j| k[i][j]), Vector3::from(o));
        param.pack(&e).map_err(|e| bad(key, e.to_string()))
    };
    let mut theta = sensor(&acc.k_row_major, acc.o, "calibration.acc.Kg_row_major")?;
    if let Some(m) = &c.mag {
        theta.extend(sensor(&m.k_row_major, m.o, "calibration.mag.Km_row_major")?);
    }
    let free = if c.mag.is_some() {
        Free::Both
    } else {
        Free::Acc
    };
    // the sensor parameters' rows and columns (temperature terms left out), the `axes`
    // angles from degrees to the model's radians
    let mut names = param.sensor_names("Kg", "Og");
    if c.mag.is_some() {
        names.extend(param.sensor_names("Km", "Om"));
    }
    let (mut idx, mut angle) = (Vec::new(), Vec::new());
    for n in &names {
        let (file_name, a) = if formats::params::units::is_axes_angle(n) {
            (format!("{n}_deg"), true)
        } else {
            (n.clone(), false)
        };
        let i = cov
            .names
            .iter()
            .position(|x| *x == file_name)
            .ok_or_else(|| {
                bad(
                    "report.covariance.names",
                    format!("no `{file_name}`: expected the calibration's parameters"),
                )
            })?;
        idx.push(i);
        angle.push(a);
    }
    let p = idx.len();
    let m = &cov.matrix_row_major;
    // deg^2 between two angles, deg between an angle and another parameter
    let unit = |a: usize, b: usize| match (angle[a], angle[b]) {
        (true, true) => DEG2,
        (true, false) | (false, true) => DEG,
        (false, false) => 1.0,
    };
    let covariance = DMatrix::from_fn(p, p, |a, b| m[idx[a]][idx[b]] / unit(a, b));
    let cal = Calibration {
        param,
        free,
        theta,
        covariance,
        g_norm: 1.0,
        b_norm: cov.field_norm,
    };
    cal.factor()
        .map_err(|e| Error::Calibration(format!("{file}: {e}")))?;
    Ok(cal)
}

/// Read a parameter file's calibration and covariance.
pub fn from_path(path: &Path) -> Result<Calibration> {
    let file = path.display().to_string();
    let doc = formats::params::load(path).map_err(|e| Error::Calibration(e.to_string()))?;
    match doc {
        Document::V2(d) => from_document(&d, &file),
        Document::V1(_) => Err(Error::Calibration(format!(
            "{file}: an `incal-params/1` file has no parameter covariance: {HOW}"
        ))),
    }
}

//! Field parameter files (`incal-field/1`, [`formats::field_params`]) from a field
//! calibration, and back to the pointing angles of raw shots: what `incal calibrate-field`
//! and `incal angles-field` write and read, and Python's `FieldResult.save` and
//! `incal.field.load`, so that both write the same file.

use crate::error::{Error, Result};
use crate::identify::field_identifiability;
use field::{FieldCalibration, Stage};
use formats::field_params::{
    FORMAT, FieldBasis, FieldDocument, FieldSensor, FieldStage, FieldTerms,
};
use formats::params::temperature::{Temperature as FileTemperature, TemperatureV2};
use model::{BodyAxis, SensorTemperature, Shot, TemperatureModel};
use nalgebra::{Matrix3, Vector3};
use std::path::Path;

fn json<T: serde::Serialize>(v: &T) -> Result<serde_json::Value> {
    serde_json::to_value(v).map_err(|e| Error::Invalid(format!("field parameter file: {e}")))
}

fn stage(s: Stage) -> FieldStage {
    match s {
        Stage::Ellipsoid => FieldStage::Ellipsoid,
        Stage::Aligned => FieldStage::Aligned,
        Stage::Joint => FieldStage::Joint,
    }
}

fn basis(b: field::Basis) -> FieldBasis {
    match b {
        field::Basis::Odd { order } => FieldBasis::Odd { order },
        field::Basis::Gaussian { centres } => FieldBasis::Gaussian { centres },
        field::Basis::Quadratic => FieldBasis::Quadratic,
    }
}

fn basis_back(b: FieldBasis) -> field::Basis {
    match b {
        FieldBasis::Odd { order } => field::Basis::Odd { order },
        FieldBasis::Gaussian { centres } => field::Basis::Gaussian { centres },
        FieldBasis::Quadratic => field::Basis::Quadratic,
    }
}

fn sensor(e: &model::SensorErrors, terms: Option<&field::SensorTerms>) -> FieldSensor {
    let k = e.k;
    FieldSensor {
        k_row_major: [
            k[(0, 0)],
            k[(0, 1)],
            k[(0, 2)],
            k[(1, 0)],
            k[(1, 1)],
            k[(1, 2)],
            k[(2, 0)],
            k[(2, 1)],
            k[(2, 2)],
        ],
        o: [e.o.x, e.o.y, e.o.z],
        terms: terms.map(|t| FieldTerms {
            basis: basis(t.basis),
            axes: t.axes,
            scale: t.scale,
            coefficients: t.coefficients.clone(),
        }),
        nonlinear: Vec::new(),
    }
}

/// The parameter file of `cal`, fitted on `shots` (`dip_known`: the dip was given): the
/// calibration, its report, and the in-sample figures and identifiability on `shots`.
pub fn document(cal: &FieldCalibration, shots: &[Shot], dip_known: bool) -> Result<FieldDocument> {
    let ev = field::evaluate(cal, shots).map_err(|e| Error::Field(e.to_string()))?;
    let id = field_identifiability(&cal.jacobian_physical())?;
    Ok(FieldDocument {
        format: FORMAT.into(),
        model: Some(serde_json::json!({
            "candidate": cal.candidate.to_string(),
            "loss": cal.loss(),
            "selection": cal.selection,
        })),
        axis: cal.axis.to_string(),
        stage: stage(cal.stage),
        dip_deg: cal.dip_deg,
        dip_known,
        pointing_axis: [
            cal.pointing_axis.x,
            cal.pointing_axis.y,
            cal.pointing_axis.z,
        ],
        axis_misalignment_deg: cal.axis_misalignment_deg(),
        inter_sensor_rotation_deg: cal.inter_sensor_rotation().1,
        acc: sensor(&cal.acc, cal.nonlinear_acc.as_ref()),
        mag: sensor(&cal.mag, cal.nonlinear_mag.as_ref()),
        groups: cal.groups.iter().map(json).collect::<Result<_>>()?,
        temperature: cal
            .temperature
            .as_ref()
            .map(|t| TemperatureV2::from(&FileTemperature::from_model(t, true))),
        solve: cal.solve.as_ref().map(json).transpose()?,
        evaluation: Some(serde_json::json!({
            "magnitude_uniformity": ev.magnitude_uniformity,
            "dip_mean_deg": ev.dip_mean_deg,
            "dip_std_deg": ev.dip_std_deg,
            "group_spread_deg": ev.group_spread_deg,
            "group_spread_max_deg": ev.group_spread_max_deg,
            "identifiability": &id,
        })),
    })
}

/// Write the parameter file of `cal` (see [`document`]) atomically; a calibration that
/// would not read back (a near-singular K, a non-finite value) is an error naming its key.
pub fn save(cal: &FieldCalibration, shots: &[Shot], dip_known: bool, path: &Path) -> Result<()> {
    let doc = document(cal, shots, dip_known)?;
    formats::field_params::save(&doc, path).map_err(|e| Error::Invalid(e.to_string()))
}

/// One sensor of a parameter file, ready to correct readings.
#[derive(Debug, Clone)]
struct Sensor {
    k_inv: Matrix3<f64>,
    o: Vector3<f64>,
    terms: Option<field::SensorTerms>,
}

impl Sensor {
    fn of(s: &FieldSensor) -> Self {
        // `FieldDocument::check` bounds K's condition number: it inverts
        let k = Matrix3::from_row_slice(&s.k_row_major);
        Self {
            k_inv: k.try_inverse().unwrap_or_else(Matrix3::zeros),
            o: Vector3::from(s.o),
            terms: s.terms.as_ref().map(|t| field::SensorTerms {
                basis: basis_back(t.basis),
                axes: t.axes,
                scale: t.scale,
                coefficients: t.coefficients.clone(),
            }),
        }
    }

    /// `D^-1 K^-1 h(v - O - O1 dT - O2 dT^2)`: the field crate's correction.
    fn correct(&self, v: &Vector3<f64>, t: &SensorTemperature, dt: f64) -> Vector3<f64> {
        field::terms::correct_sensor(&self.k_inv, &self.o, self.terms.as_ref(), t, v, dt)
    }
}

/// The pointing angles of raw shots by a field parameter file.
#[derive(Debug, Clone)]
pub struct FieldPointer {
    axis: BodyAxis,
    p: Vector3<f64>,
    acc: Sensor,
    mag: Sensor,
    temperature: Option<TemperatureModel>,
}

impl FieldPointer {
    /// From a document (checked again here: a document built in memory may be anything).
    pub fn new(doc: &FieldDocument) -> std::result::Result<Self, formats::DocError> {
        doc.check()?;
        let axis = doc
            .axis
            .parse::<BodyAxis>()
            .map_err(|e| formats::DocError::new("axis", e.to_string()))?;
        let temperature = doc
            .temperature
            .as_ref()
            .map(|t| {
                FileTemperature::try_from(t)
                    .map(|t| t.to_model())
                    .map_err(|e| formats::DocError::new("temperature", e.problem))
            })
            .transpose()?;
        Ok(Self {
            axis,
            p: Vector3::from(doc.pointing_axis).normalize(),
            acc: Sensor::of(&doc.acc),
            mag: Sensor::of(&doc.mag),
            temperature,
        })
    }

    /// Read and check a parameter file.
    pub fn load(path: &Path) -> std::result::Result<Self, formats::ParamsError> {
        let doc = formats::field_params::load(path)?;
        Self::new(&doc).map_err(|e| formats::ParamsError::Invalid {
            file: path.into(),
            key: e.key,
            problem: e.problem,
        })
    }

    /// The named pointing axis.
    pub fn axis(&self) -> BodyAxis {
        self.axis
    }

    /// Inclination, azimuth and toolface of the pointing axis for shot `i` (at its
    /// `temp_c` when the parameters have temperature terms); errors name the row (`i + 1`).
    pub fn pointing(&self, i: usize, s: &Shot) -> Result<field::Pointing> {
        let zero = SensorTemperature::default();
        let (tg, tm, dt) = match &self.temperature {
            None => (&zero, &zero, 0.0),
            Some(t) => {
                let dt = match s.temp_c {
                    Some(x) if x.is_finite() => x - t.t0_c,
                    Some(x) => {
                        return Err(Error::Invalid(format!(
                            "row {}: temperature {x} degC is not finite",
                            i + 1
                        )));
                    }
                    None => {
                        return Err(Error::Invalid(format!(
                            "row {}: no temperature (temp_c), but the parameters have {} temperature terms (T0 = {} degC): every shot needs its temperature",
                            i + 1,
                            t.order,
                            t.t0_c
                        )));
                    }
                };
                (&t.coefficients.acc, &t.coefficients.mag, dt)
            }
        };
        let g = self.acc.correct(&s.g, tg, dt);
        let m = self.mag.correct(&s.m, tm, dt);
        let not_finite = || {
            Error::Invalid(format!(
                "row {}: the corrected reading is not finite (the reading is outside what the parameters can correct)",
                i + 1
            ))
        };
        if !(g.iter().chain(m.iter()).all(|v| v.is_finite())) {
            return Err(not_finite());
        }
        let w = field::World::new(&g, &m).ok_or_else(|| {
            Error::Invalid(format!(
                "row {}: calibrated gravity and field are parallel (no heading)",
                i + 1
            ))
        })?;
        let (inc, az) = field::frame::inc_az(&w.coords(&self.p));
        let (xp, yp) = field::frame::pointing_frame(self.axis, &self.p);
        let tf = g.dot(&yp).atan2(-g.dot(&xp));
        let out = field::Pointing {
            inc_deg: inc.to_degrees(),
            az_deg: model::wrap_360_deg(az.to_degrees()),
            tf_deg: tf.to_degrees(),
        };
        if !(out.inc_deg.is_finite() && out.az_deg.is_finite() && out.tf_deg.is_finite()) {
            return Err(not_finite());
        }
        Ok(out)
    }
}

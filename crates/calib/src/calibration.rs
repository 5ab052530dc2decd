//! A fitted calibration, how it corrects readings, and how it is evaluated.

pub use crate::angles::Angles;
use crate::error::Result;
use crate::report::FitReport;
use crate::stats::ErrorStats;
use model::{Observation, Parameterisation, SensorErrors, TemperatureModel, wrap_pi};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The result of a calibration: what it takes to turn raw outputs into angles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
// A calibration is held once per fit, never in bulk: the sensor variant's inline temperature
// model (about 400 bytes) costs nothing, and boxing it would change the field's type for
// every reader of `SensorCalibration::temperature`.
#[allow(clippy::large_enum_variant)]
pub enum Calibration {
    /// A sensor-model calibration (Method I, Method II, baselines): eqs (17), (18).
    Sensor(SensorCalibration),
    /// An RBF network compensation (paper section 3).
    Rbf(crate::rbf_calibration::RbfCalibration),
}

/// Fitted `(Kg, Og)` and, when the objective reached the magnetometer, `(Km, Om)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SensorCalibration {
    /// The parameterisation the fit used.
    pub parameterisation: Parameterisation,
    /// Accelerometer `Kg`, `Og`.
    pub acc: SensorErrors,
    /// Magnetometer `Km`, `Om` (absent for a tilt-only fit).
    pub mag: Option<SensorErrors>,
    /// Temperature model (absent: the calibration ignores temperature). With it, `acc` and
    /// `mag` are `(K0, O0)` at its reference `t0_c`, and a reading at `T` is corrected with
    /// `K(T) = K0 (I + diag(s1) dT + diag(s2) dT^2)`, `O(T) = O0 + o1 dT + o2 dT^2`,
    /// `dT = T - t0_c`; the magnetometer's coefficients are zero for a tilt-only fit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature: Option<TemperatureModel>,
}

impl SensorCalibration {
    /// `(K, O)` of the accelerometer and the magnetometer for a reading at `temp_c`
    /// (`(K0, O0)` when the calibration has no temperature model, whatever `temp_c`).
    /// `position` names the reading in the error when a temperature model meets a reading
    /// without a temperature.
    pub fn sensors_at(
        &self,
        temp_c: Option<f64>,
        position: impl FnOnce() -> String,
    ) -> Result<(SensorErrors, Option<SensorErrors>)> {
        match &self.temperature {
            None => Ok((self.acc, self.mag)),
            Some(t) => {
                let dt = t.dt(temp_c, position)?;
                let c = &t.coefficients;
                Ok((
                    c.acc.errors_at(&self.acc, dt),
                    self.mag.map(|m| c.mag.errors_at(&m, dt)),
                ))
            }
        }
    }
}

impl Calibration {
    /// Corrected angles of one raw reading without a temperature (an error for a
    /// temperature calibration: use [`Self::angles_at`]).
    pub fn angles(&self, g_raw: &Vector3<f64>, m_raw: &Vector3<f64>) -> Result<Angles> {
        self.angles_at(g_raw, m_raw, None)
    }

    /// Corrected angles of one raw reading taken at `temp_c` (degC; ignored by a
    /// calibration without a temperature model, required by one with).
    pub fn angles_at(
        &self,
        g_raw: &Vector3<f64>,
        m_raw: &Vector3<f64>,
        temp_c: Option<f64>,
    ) -> Result<Angles> {
        self.angles_named(g_raw, m_raw, temp_c, || "the reading".into())
    }

    /// Corrected angles of a stand position (its raw outputs at its `temp_c`).
    pub fn angles_of(&self, o: &Observation) -> Result<Angles> {
        self.angles_at(&o.g, &o.m, o.temp_c)
    }

    fn angles_named(
        &self,
        g_raw: &Vector3<f64>,
        m_raw: &Vector3<f64>,
        temp_c: Option<f64>,
        position: impl FnOnce() -> String,
    ) -> Result<Angles> {
        self.angles_with(None, g_raw, m_raw, temp_c, position)
    }

    /// The correctors of a sensor calibration without temperature terms (the same for
    /// every reading, so a set of readings inverts K once, not per reading).
    fn fixed_correctors(&self) -> Result<Option<(model::Corrector, Option<model::Corrector>)>> {
        match self {
            Calibration::Sensor(s) if s.temperature.is_none() => Ok(Some((
                s.acc.corrector("Kg")?,
                s.mag.map(|m| m.corrector("Km")).transpose()?,
            ))),
            _ => Ok(None),
        }
    }

    fn angles_with(
        &self,
        fixed: Option<&(model::Corrector, Option<model::Corrector>)>,
        g_raw: &Vector3<f64>,
        m_raw: &Vector3<f64>,
        temp_c: Option<f64>,
        position: impl FnOnce() -> String,
    ) -> Result<Angles> {
        if let Some((ca, cm)) = fixed {
            let g = ca.correct(g_raw);
            return Ok(Angles {
                inc: model::inclination(&g),
                az: cm.as_ref().map(|cm| model::azimuth(&g, &cm.correct(m_raw))),
            });
        }
        match self {
            Calibration::Sensor(s) => {
                let (acc, mag) = s.sensors_at(temp_c, position)?;
                let g = acc.correct(g_raw, "Kg")?;
                let inc = model::inclination(&g);
                let az = match &mag {
                    Some(mag) => Some(model::azimuth(&g, &mag.correct(m_raw, "Km")?)),
                    None => None,
                };
                Ok(Angles { inc, az })
            }
            Calibration::Rbf(r) => r.angles(g_raw, m_raw),
        }
    }

    /// The temperature model of a sensor calibration, when it has one.
    pub fn temperature(&self) -> Option<&TemperatureModel> {
        match self {
            Calibration::Sensor(s) => s.temperature.as_ref(),
            Calibration::Rbf(_) => None,
        }
    }

    /// Whether it gives azimuths.
    pub fn has_azimuth(&self) -> bool {
        match self {
            Calibration::Sensor(s) => s.mag.is_some(),
            Calibration::Rbf(_) => true,
        }
    }

    /// Errors on a tilt set and an azimuth set (typically the test sets).
    pub fn evaluate(&self, tilt: &[Observation], azimuth: &[Observation]) -> Result<Evaluation> {
        let fixed = self.fixed_correctors()?;
        let mut inc_err = Vec::with_capacity(tilt.len());
        for (i, o) in tilt.iter().enumerate() {
            let a = self.angles_with(fixed.as_ref(), &o.g, &o.m, o.temp_c, || {
                format!("tilt position {i}")
            })?;
            inc_err.push((a.inc - o.inc).to_degrees());
        }
        let (mut az_err, mut az_unwrapped) = (Vec::new(), Vec::new());
        if self.has_azimuth() {
            for (i, o) in azimuth.iter().enumerate() {
                let a = self.angles_with(fixed.as_ref(), &o.g, &o.m, o.temp_c, || {
                    format!("azimuth position {i}")
                })?;
                if let Some(az) = a.az {
                    az_err.push(wrap_pi(az - o.az).to_degrees());
                    az_unwrapped.push((az - o.az).to_degrees());
                }
            }
        }
        Ok(Evaluation {
            inclination: ErrorStats::of_abs(&inc_err),
            azimuth: ErrorStats::of_abs(&az_err),
            azimuth_unwrapped: ErrorStats::of_abs(&az_unwrapped),
            inc_errors_deg: inc_err,
            az_errors_deg: az_err,
        })
    }
}

/// Errors of a calibration on a set of positions, degrees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Statistics of |inclination error|.
    pub inclination: Option<ErrorStats>,
    /// Statistics of |wrapped azimuth error|, `wrap(A - A0)` in (-180, 180].
    pub azimuth: Option<ErrorStats>,
    /// Statistics of |A - A0| without wrapping (only to show what an unwrapped difference
    /// gives, as the paper's RBF row seems to report).
    pub azimuth_unwrapped: Option<ErrorStats>,
    /// Signed inclination errors per position.
    pub inc_errors_deg: Vec<f64>,
    /// Signed wrapped azimuth errors per position.
    pub az_errors_deg: Vec<f64>,
}

/// A calibration together with how it was obtained.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Fit {
    /// The calibration.
    pub calibration: Calibration,
    /// The fit's report: solver, identifiability, training errors.
    pub report: FitReport,
}

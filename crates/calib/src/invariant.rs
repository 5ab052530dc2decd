//! Angle-and-invariant calibration: the stand records INC and AZ but not the toolface.
//!
//! Each position then gives five numbers the unknown toolface does not change: the
//! inclination and azimuth (against the stand's references), the magnitudes |G| and |M|
//! (against 1 and B) and the dip angle between the two fields (against DIP). Six reading
//! components less one unknown toolface leave exactly five, so this estimator uses all the
//! information the data hold (docs/MODEL.md section 7), where Method I's angle residuals use
//! one or two of the six. The rows are weighted by the inverse of their standard deviation
//! under the sensor noise (crate::noise), given or estimated from the residuals, and fitted
//! by Levenberg-Marquardt on `P_m`, both training sets together.
//!
//! Positions with a reference INC below 9 deg (crate::method::AZIMUTH_MIN_INC_DEG, the
//! paper's rule for azimuth rows) give no azimuth row, only the other four: the azimuth is
//! ill-defined near vertical and its rows there would carry little weight.

use crate::calibration::Fit;
use crate::error::{Error, Result};
use crate::method::{FitData, InitialGuess, Method, Objective};
use crate::method_i::MethodI;
use crate::noise::SensorNoise;
use crate::sensor_fit::{self, SensorFitSettings, Weighting};
use model::{EarthField, Observation, Parameterisation, Physics, PhysicsOn, TemperatureOrder};

/// The angle-and-invariant method.
#[derive(Debug, Clone)]
pub struct InvariantMethod {
    /// Parameterisation of each sensor.
    pub param: Parameterisation,
    /// The stand's earth field (B, DIP): the magnitude and dip references.
    pub field: EarthField,
    /// The raw sensor noise, when known (`None`: estimated from the residuals).
    pub noise: Option<SensorNoise>,
    /// Initial guess.
    pub initial: InitialGuess,
    /// Temperature terms.
    pub temperature: TemperatureOrder,
    /// Compute the identifiability report.
    pub identify: bool,
    /// Solver options.
    pub options: trr::Options,
}

impl InvariantMethod {
    /// The method at a stand with field `field`, noise estimated, defaults elsewhere.
    pub fn new(param: Parameterisation, field: EarthField) -> Self {
        Self {
            param,
            field,
            noise: None,
            initial: InitialGuess::default(),
            temperature: TemperatureOrder::None,
            identify: true,
            options: trr::Options::default().method(trr::Method::Auto),
        }
    }

    /// The Method I configuration it runs: the joint objective on every position's five
    /// rows, noise weights.
    fn method_i(&self) -> MethodI {
        MethodI {
            settings: SensorFitSettings {
                objective: Objective::Joint,
                param: self.param,
                initial: self.initial,
                joint_weights: (1.0, 1.0),
                identify: self.identify,
                covariance: self.identify,
                physics: Some(Physics {
                    b: self.field.b,
                    dip: self.field.dip,
                    w_magnitude: 1.0,
                    w_dip: 1.0,
                }),
                temperature: self.temperature,
                physics_on: PhysicsOn::Tilt,
                weighting: Weighting::Noise(self.noise),
                field: self.field,
            },
            options: self.options.clone(),
        }
    }
}

impl InvariantMethod {
    /// A start near the solution: the vector calibration (closed form) with each
    /// position's unknown toolface replaced by the toolface of its raw accelerometer reading,
    /// which errs by about the accelerometer's misalignment (a few mrad) away from vertical.
    /// `None` when that fit is not possible (too few positions, a degenerate stand): the
    /// fit then starts from the initial guess.
    fn start(&self, tilted: &[Observation]) -> Option<model::ProbeErrors> {
        let obs: Vec<Observation> = tilted
            .iter()
            .map(|o| Observation {
                tf: Some(o.tf.unwrap_or_else(|| model::toolface(&o.g))),
                ..*o
            })
            .collect();
        let p = bound::fit_probe(self.param, &obs, &self.field).ok()?;
        let finite = |k: &nalgebra::Matrix3<f64>, o: &nalgebra::Vector3<f64>| {
            k.iter().chain(o.iter()).all(|v| v.is_finite()) && k.determinant().abs() > 0.0
        };
        (finite(&p.acc.k, &p.acc.o) && finite(&p.mag.k, &p.mag.o)).then_some(model::ProbeErrors {
            acc: p.acc,
            mag: p.mag,
        })
    }
}

impl Method for InvariantMethod {
    fn label(&self) -> String {
        format!("invariant {}", self.param)
    }

    fn fit(&self, data: &FitData<'_>) -> Result<Fit> {
        let all = data.positions();
        if all.is_empty() {
            return Err(Error::MissingData {
                objective: "invariant".into(),
                what: "training positions".into(),
            });
        }
        let (tilted, dropped) = crate::method::drop_near_vertical(&all);
        let method = self.method_i();
        let data = FitData {
            tilt: &all,
            azimuth: &tilted,
        };
        let mut fit = match self.start(&tilted) {
            Some(start) => sensor_fit::run(
                "trr",
                &method.settings,
                &data,
                start,
                "vector least squares with each position's toolface taken from its raw accelerometer reading (INC >= 9 deg)".into(),
                &method,
            )?,
            None => method.fit(&data)?,
        };
        fit.report.method = "invariant".into();
        fit.report.objective = "angles and invariants".into();
        // its stages are Method I's joint machinery: name them by what they fit
        for s in &mut fit.report.stages {
            s.stage = s.stage.replacen("joint", "angles and invariants", 1);
        }
        for w in &mut fit.report.warnings {
            if let Some(rest) = w.strip_prefix("joint: ") {
                *w = format!("angles and invariants: {rest}");
            }
        }
        if dropped > 0 {
            fit.report.warnings.push(format!(
                "{dropped} of {} positions with INC < {} deg give no azimuth row",
                all.len(),
                crate::method::AZIMUTH_MIN_INC_DEG
            ));
        }
        Ok(fit)
    }
}

//! The stand a bound is computed for: true attitudes, noise levels, the earth field, which
//! readings are used, and optional errors of the recorded reference angles.

use crate::error::{Error, Result};
use model::{Attitude, EarthField, Observation};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Which sensors' readings of the stand the bound (and a fit) uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Readings {
    /// Both the accelerometer and the magnetometer reading of every position (default).
    #[default]
    Both,
    /// Only the accelerometer: the magnetometer is then undetermined and the azimuth has
    /// no finite bound.
    AccelerometerOnly,
}

/// One calibration stand as the bound sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stand {
    /// The true attitude of each position, radians.
    pub positions: Vec<Attitude>,
    /// Accelerometer white noise, raw units per output component.
    pub sigma_g: f64,
    /// Magnetometer white noise, raw units per output component.
    pub sigma_m: f64,
    /// The earth field at the stand.
    pub field: EarthField,
    /// Which readings are used.
    pub readings: Readings,
    /// Standard deviations of the errors of the recorded `[INC, AZ, TF]`, radians (zero:
    /// the attitudes are known exactly, the default). A non-zero entry makes that angle of
    /// every position a Gaussian nuisance with this prior, eliminated like a free toolface.
    pub reference_sigma: [f64; 3],
}

impl Stand {
    /// A stand with both readings used and exact reference angles.
    pub fn new(positions: Vec<Attitude>, sigma_g: f64, sigma_m: f64, field: EarthField) -> Self {
        Self {
            positions,
            sigma_g,
            sigma_m,
            field,
            readings: Readings::Both,
            reference_sigma: [0.0; 3],
        }
    }

    /// The attitudes of observations (recorded INC, AZ and TF). A position without a
    /// recorded toolface takes the toolface of its raw accelerometer reading (eq 5): the
    /// point at which the free-toolface information is evaluated.
    pub fn from_observations(
        obs: &[Observation],
        sigma_g: f64,
        sigma_m: f64,
        field: EarthField,
    ) -> Self {
        let positions = obs
            .iter()
            .map(|o| Attitude {
                inc: o.inc,
                az: o.az,
                tf: o.tf.unwrap_or_else(|| model::toolface(&o.g)),
            })
            .collect();
        Self::new(positions, sigma_g, sigma_m, field)
    }

    /// This stand with errors of the recorded reference angles, standard deviations in
    /// degrees (`[0, 0, 0]` = exact).
    pub fn with_reference_errors_deg(mut self, inc_deg: f64, az_deg: f64, tf_deg: f64) -> Self {
        self.reference_sigma = [
            inc_deg.to_radians(),
            az_deg.to_radians(),
            tf_deg.to_radians(),
        ];
        self
    }

    /// This stand using only the given readings.
    pub fn with_readings(mut self, readings: Readings) -> Self {
        self.readings = readings;
        self
    }

    /// The positions of both stands (e.g. the tilt set and the azimuth set), with this
    /// stand's noise, field and readings.
    pub fn concat(&self, other: &Stand) -> Stand {
        let mut s = self.clone();
        s.positions.extend_from_slice(&other.positions);
        s
    }

    /// Check what the bound needs: positions, positive finite sigmas, finite angles.
    pub fn validate(&self) -> Result<()> {
        if self.positions.is_empty() {
            return Err(Error::NoPositions);
        }
        for (what, value) in [("sigma_g", self.sigma_g), ("sigma_m", self.sigma_m)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::BadSigma { what, value });
            }
        }
        for (what, value) in [
            "reference sigma of INC",
            "reference sigma of AZ",
            "reference sigma of TF",
        ]
        .into_iter()
        .zip(self.reference_sigma)
        {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::BadSigma { what, value });
            }
        }
        for v in [self.field.b, self.field.dip] {
            if !v.is_finite() {
                return Err(Error::NonFinite {
                    what: "the earth field".into(),
                    value: v,
                });
            }
        }
        for (i, p) in self.positions.iter().enumerate() {
            for v in [p.inc, p.az, p.tf] {
                if !v.is_finite() {
                    return Err(Error::NonFinite {
                        what: format!("an angle of stand position {} (1-based)", i + 1),
                        value: v,
                    });
                }
            }
        }
        Ok(())
    }
}

/// The reference vectors `(u_i, v_i)` of a set of positions.
pub type ReferenceVectors = (Vec<Vector3<f64>>, Vec<Vector3<f64>>);

/// The full attitude of observation `index`, from its recorded INC, AZ and TF; an error
/// naming the position when the toolface was not recorded.
pub fn attitude_of(obs: &Observation, index: usize) -> Result<Attitude> {
    let tf = obs.tf.ok_or(Error::ToolfaceMissing { position: index })?;
    Ok(Attitude {
        inc: obs.inc,
        az: obs.az,
        tf,
    })
}

/// The reference vectors of the vector model for each observation: `u_i = C_i [0, 0, 1]`
/// and `v_i = C_i B [cos DIP, 0, sin DIP]` from the recorded INC, AZ and TF (an error
/// naming the first position without a toolface).
pub fn reference_vectors(obs: &[Observation], field: &EarthField) -> Result<ReferenceVectors> {
    let f = field.in_reference();
    let mut u = Vec::with_capacity(obs.len());
    let mut v = Vec::with_capacity(obs.len());
    for (i, o) in obs.iter().enumerate() {
        // one direction cosine matrix per position (gravity_probe and field_probe would
        // each build it: the three sin_cos are most of the cost)
        let c = attitude_of(o, i)?.rotation();
        u.push(c.column(2).into_owned());
        v.push(c * f);
    }
    Ok((u, v))
}

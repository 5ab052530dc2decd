//! One trait for every calibration method, and what they share.

use crate::calibration::Fit;
use crate::error::{Error, Result};
use model::Observation;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// Training data: the tilt set (INC reference) and the azimuth set (INC and AZ reference).
/// A single stand file may serve as both.
#[derive(Debug, Clone, Copy)]
pub struct FitData<'a> {
    /// Positions whose inclination residuals are fitted.
    pub tilt: &'a [Observation],
    /// Positions whose azimuth residuals are fitted (INC > 9 deg, paper 4.2).
    pub azimuth: &'a [Observation],
}

impl FitData<'_> {
    /// The positions of both training sets, once each (a stand file used as both sets
    /// counts once).
    pub fn positions(&self) -> Vec<Observation> {
        let same = std::ptr::eq(self.tilt, self.azimuth) || self.tilt == self.azimuth;
        if same {
            self.tilt.to_vec()
        } else {
            self.tilt.iter().chain(self.azimuth).copied().collect()
        }
    }
}

/// Every calibration method: fit on stand data, return a calibration and a report.
pub trait Method {
    /// A short name for tables (`trr tilt symmetric`).
    fn label(&self) -> String;
    /// Fit.
    fn fit(&self, data: &FitData<'_>) -> Result<Fit>;

    /// Fit, given the fit of the method this one starts from when the caller already has
    /// it (Method II started from Method I reuses that fit instead of solving it again).
    /// Methods that start from nothing ignore it.
    fn fit_from(&self, data: &FitData<'_>, start: Option<&Fit>) -> Result<Fit> {
        let _ = start;
        self.fit(data)
    }
}

/// What a sensor-model fit minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// Inclination errors on `P_g = (Kg, Og)`: eq (22) / (23).
    Tilt,
    /// Azimuth errors on `P_m = (Kg, Og, Km, Om)`: eq (25) / (26).
    Azimuth,
    /// Inclination and azimuth errors together on `P_m`.
    Joint,
    /// `(Kg, Og)` from tilt, then `(Km, Om)` from azimuth with `(Kg, Og)` fixed.
    TwoStage,
}

impl Objective {
    /// All objectives.
    pub const ALL: [Objective; 4] = [Self::Tilt, Self::Azimuth, Self::Joint, Self::TwoStage];

    /// Its name in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Self::Tilt => "tilt",
            Self::Azimuth => "azimuth",
            Self::Joint => "joint",
            Self::TwoStage => "two-stage",
        }
    }

    /// Whether the fit reaches the magnetometer.
    pub fn has_mag(self) -> bool {
        self != Self::Tilt
    }
}

impl fmt::Display for Objective {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Objective {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|o| o.name() == s)
            .ok_or_else(|| {
                Error::Invalid(format!(
                    "unknown objective `{s}`: expected one of tilt, azimuth, joint, two-stage"
                ))
            })
    }
}

/// The default initial guess of docs/MODEL.md section 4: `Kg = 9.8 I`, `Km = 0.65 I`, `O = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InitialGuess {
    /// Accelerometer scale (`Kg = kg I`).
    pub kg: f64,
    /// Magnetometer scale (`Km = km I`).
    pub km: f64,
}

impl Default for InitialGuess {
    fn default() -> Self {
        Self { kg: 9.8, km: 0.65 }
    }
}

/// How many parameter directions of a fit the data cannot determine by construction (the
/// gauges of docs/MODEL.md section 2), for an objective and parameterisation, with or
/// without magnitude rows: the inclination ignores the scale of Kg (and, with `full`, a
/// rotation about the probe z axis), the azimuth the scales of Kg and Km and a common
/// rotation about z. A fit whose rank falls further short is degenerate: the stand does
/// not determine what the method needs. `None` for the two-stage objective (its stages are
/// judged separately).
pub fn known_gauges(
    objective: Objective,
    param: model::Parameterisation,
    magnitude_rows: bool,
) -> Option<usize> {
    let rotation = usize::from(param == model::Parameterisation::Full);
    let scales = |n: usize| if magnitude_rows { 0 } else { n };
    match objective {
        Objective::Tilt => Some(scales(1) + rotation),
        Objective::Azimuth | Objective::Joint => Some(scales(2) + rotation),
        Objective::TwoStage => None,
    }
}

/// INC below which azimuth is ill-defined (paper section 4.2 keeps INC > 9 deg).
pub const AZIMUTH_MIN_INC_DEG: f64 = 9.0;

/// Check the data a fit needs before any solving: finite numbers, enough positions,
/// no near-vertical azimuth positions.
pub fn check_data(
    data: &FitData<'_>,
    objective: Objective,
    n_params: usize,
    param: &str,
) -> Result<()> {
    for (set, obs) in [("tilt", data.tilt), ("azimuth", data.azimuth)] {
        for (i, o) in obs.iter().enumerate() {
            let vals = [o.g.x, o.g.y, o.g.z, o.m.x, o.m.y, o.m.z, o.inc, o.az];
            if vals.iter().any(|v| !v.is_finite()) {
                return Err(Error::NonFiniteData {
                    index: i,
                    what: format!("a reading or reference angle of the {set} set"),
                });
            }
        }
    }
    let needs_tilt = matches!(
        objective,
        Objective::Tilt | Objective::Joint | Objective::TwoStage
    );
    if needs_tilt && data.tilt.is_empty() {
        return Err(Error::MissingData {
            objective: objective.name().into(),
            what: "tilt positions".into(),
        });
    }
    if objective.has_mag() {
        if data.azimuth.is_empty() {
            return Err(Error::MissingData {
                objective: objective.name().into(),
                what: "azimuth positions".into(),
            });
        }
        let lim = AZIMUTH_MIN_INC_DEG.to_radians();
        let bad: Vec<usize> = (0..data.azimuth.len())
            .filter(|&i| data.azimuth[i].inc < lim)
            .collect();
        if let Some(&first) = bad.first() {
            return Err(Error::NearVertical {
                count: bad.len(),
                limit_deg: AZIMUTH_MIN_INC_DEG,
                first,
                first_inc_deg: data.azimuth[first].inc.to_degrees(),
            });
        }
    }
    let (residuals, detail) = match objective {
        Objective::Tilt => (data.tilt.len(), format!("{} tilt", data.tilt.len())),
        Objective::Azimuth => (
            data.azimuth.len(),
            format!("{} azimuth", data.azimuth.len()),
        ),
        Objective::Joint => (
            data.tilt.len() + data.azimuth.len(),
            format!("{} tilt + {} azimuth", data.tilt.len(), data.azimuth.len()),
        ),
        // each stage must be determined on its own: n_params is per sensor here
        Objective::TwoStage => (
            data.tilt.len().min(data.azimuth.len()),
            format!(
                "{} tilt for stage 1, {} azimuth for stage 2",
                data.tilt.len(),
                data.azimuth.len()
            ),
        ),
    };
    let needed = if objective == Objective::TwoStage {
        n_params / 2
    } else {
        n_params
    };
    if residuals < needed {
        return Err(Error::TooFewPositions {
            objective: objective.name().into(),
            param: param.into(),
            params: needed,
            residuals,
            detail,
        });
    }
    Ok(())
}

/// Drop the azimuth positions with reference INC below [`AZIMUTH_MIN_INC_DEG`]; returns the
/// kept positions and how many were dropped.
pub fn drop_near_vertical(obs: &[Observation]) -> (Vec<Observation>, usize) {
    let lim = AZIMUTH_MIN_INC_DEG.to_radians();
    let kept: Vec<Observation> = obs.iter().copied().filter(|o| o.inc >= lim).collect();
    let dropped = obs.len() - kept.len();
    (kept, dropped)
}

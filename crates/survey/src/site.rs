//! The site of a well: the earth's fields, the azimuth reference and the depth unit.
//!
//! Read from TOML with exactly these keys (all required, degrees at the boundary):
//! `latitude_deg`, `g_m_s2`, `b_nt`, `dip_deg`, `declination_deg`, `convergence_deg`,
//! `depth_unit` (`m` or `ft`), `azimuth_reference` (`true`, `grid` or `magnetic`).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Metres per foot (international foot), as the ISCWSA workbooks convert.
pub const FT: f64 = 0.3048;

/// The unit of measured depths and positions in a trajectory file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum DepthUnit {
    /// Metres.
    #[serde(rename = "m")]
    Metre,
    /// International feet (0.3048 m).
    #[serde(rename = "ft")]
    Foot,
}

impl DepthUnit {
    /// Metres per unit.
    pub fn to_metres(self) -> f64 {
        match self {
            Self::Metre => 1.0,
            Self::Foot => FT,
        }
    }

    /// The unit's name in files.
    pub fn name(self) -> &'static str {
        match self {
            Self::Metre => "m",
            Self::Foot => "ft",
        }
    }
}

/// What the trajectory's azimuths are measured from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AzimuthReference {
    /// True north: `AZ_true = AZ`.
    True,
    /// Grid north: `AZ_true = AZ + convergence`.
    Grid,
    /// Magnetic north: `AZ_true = AZ + declination`.
    Magnetic,
}

/// The site, radians inside.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Site {
    /// Latitude, radians (recorded; no term of the MWD model uses it).
    pub latitude: f64,
    /// Gravity, m/s^2.
    pub g: f64,
    /// Total field, nT.
    pub b_nt: f64,
    /// Dip, radians, positive down.
    pub dip: f64,
    /// Declination, radians, east positive (`AZ_true = AZ_magnetic + declination`).
    pub declination: f64,
    /// Grid convergence, radians (`AZ_grid = AZ_true - convergence`).
    pub convergence: f64,
    /// Depth unit of the trajectory.
    pub depth_unit: DepthUnit,
    /// Azimuth reference of the trajectory.
    pub azimuth_reference: AzimuthReference,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SiteFile {
    latitude_deg: f64,
    g_m_s2: f64,
    b_nt: f64,
    dip_deg: f64,
    declination_deg: f64,
    convergence_deg: f64,
    depth_unit: DepthUnit,
    azimuth_reference: AzimuthReference,
}

impl Site {
    /// The site of ISCWSA example well #1: latitude 60, G 9.80665 m/s^2, B 50000 nT, dip
    /// 72, declination -4, convergence 0 degrees, true north, metres.
    pub fn iscwsa_well1() -> Self {
        Self {
            latitude: 60f64.to_radians(),
            g: 9.80665,
            b_nt: 50000.0,
            dip: 72f64.to_radians(),
            declination: (-4f64).to_radians(),
            convergence: 0.0,
            depth_unit: DepthUnit::Metre,
            azimuth_reference: AzimuthReference::True,
        }
    }

    /// Parse a site from TOML; `file` names the source in errors.
    pub fn from_toml_str(s: &str, file: &str) -> Result<Self> {
        let raw: SiteFile = toml::from_str(s).map_err(|e| Error::Site {
            file: file.to_string(),
            message: toml_message(&e, s),
        })?;
        let bad = |key: &str, why: &str| Error::Site {
            file: file.to_string(),
            message: format!("key `{key}`: {why}"),
        };
        let finite = |key: &str, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(key, "must be a finite number"))
            }
        };
        let lat = finite("latitude_deg", raw.latitude_deg)?;
        if lat.abs() > 90.0 {
            return Err(bad("latitude_deg", "must be in [-90, 90]"));
        }
        if finite("g_m_s2", raw.g_m_s2)? <= 0.0 {
            return Err(bad("g_m_s2", "must be positive"));
        }
        if finite("b_nt", raw.b_nt)? <= 0.0 {
            return Err(bad("b_nt", "must be positive"));
        }
        let dip = finite("dip_deg", raw.dip_deg)?;
        if dip.abs() >= 90.0 {
            return Err(bad(
                "dip_deg",
                "must be in (-90, 90): at +-90 the horizontal field is zero",
            ));
        }
        finite("declination_deg", raw.declination_deg)?;
        finite("convergence_deg", raw.convergence_deg)?;
        Ok(Self {
            latitude: lat.to_radians(),
            g: raw.g_m_s2,
            b_nt: raw.b_nt,
            dip: dip.to_radians(),
            declination: raw.declination_deg.to_radians(),
            convergence: raw.convergence_deg.to_radians(),
            depth_unit: raw.depth_unit,
            azimuth_reference: raw.azimuth_reference,
        })
    }

    /// Read a site TOML file.
    pub fn from_path(path: &Path) -> Result<Self> {
        let s = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_toml_str(&s, &path.display().to_string())
    }

    /// True azimuth of a trajectory azimuth (radians).
    pub fn true_azimuth(&self, az: f64) -> f64 {
        match self.azimuth_reference {
            AzimuthReference::True => az,
            AzimuthReference::Grid => az + self.convergence,
            AzimuthReference::Magnetic => az + self.declination,
        }
    }

    /// Magnetic azimuth of a trajectory azimuth (radians): true azimuth minus declination.
    pub fn magnetic_azimuth(&self, az: f64) -> f64 {
        self.true_azimuth(az) - self.declination
    }
}

/// A TOML error's message with the line it points at (`line 3, column 8 (`b_nt = "x"`):
/// ...`), so a bad value names its key.
pub(crate) fn toml_message(e: &toml::de::Error, text: &str) -> String {
    formats::error::source_message(text, e.span().map(|s| s.start), e.message())
}

#[cfg(test)]
mod tests {
    use super::*;

    const WELL1: &str = "latitude_deg = 60\ng_m_s2 = 9.80665\nb_nt = 50000\ndip_deg = 72\n\
declination_deg = -4\nconvergence_deg = 0\ndepth_unit = \"m\"\nazimuth_reference = \"true\"\n";

    #[test]
    fn parses_well1() {
        let s = Site::from_toml_str(WELL1, "site.toml").unwrap();
        assert_eq!(s, Site::iscwsa_well1());
    }

    #[test]
    fn missing_and_unknown_keys_are_named() {
        let e = Site::from_toml_str(&WELL1.replace("b_nt = 50000\n", ""), "site.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("site.toml") && e.contains("b_nt"), "{e}");
        let e = Site::from_toml_str(&format!("{WELL1}bogus = 1\n"), "site.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bogus"), "{e}");
        let e = Site::from_toml_str(&WELL1.replace("\"m\"", "\"yd\""), "site.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("yd"), "{e}");
        let e = Site::from_toml_str(&WELL1.replace("b_nt = 50000", "b_nt = \"x\""), "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("b_nt"), "{e}");
        let e = Site::from_toml_str(&WELL1.replace("dip_deg = 72", "dip_deg = 90"), "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("dip_deg"), "{e}");
    }
}

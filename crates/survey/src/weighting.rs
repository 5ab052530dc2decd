//! The weighting functions of the ISCWSA MWD Rev5 model, by the names a tool model file
//! uses.
//!
//! A weighting function gives, at a station, the error's effect on the measured depth,
//! inclination and azimuth per unit of the source's magnitude: `(w_D, w_I, w_A)`. Here the
//! azimuth weight is returned multiplied by `sin(Inc)` (`w_A sin I`), which the
//! propagation pairs with `(dr/dAz) / sin I = dMD/2 (-sin Az, cos Az, 0)`: the terms that
//! divide by `sin I` (ABXY-TI2, XYM3L, XYM4L) then have their singularity formulas as exact
//! limits at vertical, with no special case.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A named weighting function.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[allow(missing_docs)]
pub enum Weighting {
    #[serde(rename = "DREF")]
    Dref,
    #[serde(rename = "DSF")]
    Dsf,
    #[serde(rename = "DST")]
    Dst,
    #[serde(rename = "ABXY-TI1")]
    AbxyTi1,
    #[serde(rename = "ABXY-TI2")]
    AbxyTi2,
    #[serde(rename = "ABZ")]
    Abz,
    #[serde(rename = "ASXY-TI1")]
    AsxyTi1,
    #[serde(rename = "ASXY-TI2")]
    AsxyTi2,
    #[serde(rename = "ASXY-TI3")]
    AsxyTi3,
    #[serde(rename = "ASZ")]
    Asz,
    #[serde(rename = "MBXY-TI1")]
    MbxyTi1,
    #[serde(rename = "MBXY-TI2")]
    MbxyTi2,
    #[serde(rename = "MBZ")]
    Mbz,
    #[serde(rename = "MSXY-TI1")]
    MsxyTi1,
    #[serde(rename = "MSXY-TI2")]
    MsxyTi2,
    #[serde(rename = "MSXY-TI3")]
    MsxyTi3,
    #[serde(rename = "MSZ")]
    Msz,
    #[serde(rename = "AZ")]
    Az,
    #[serde(rename = "DBH")]
    Dbh,
    #[serde(rename = "AMIL")]
    Amil,
    #[serde(rename = "SAGE")]
    Sage,
    #[serde(rename = "XYM1")]
    Xym1,
    #[serde(rename = "XYM2")]
    Xym2,
    #[serde(rename = "XYM3L")]
    Xym3l,
    #[serde(rename = "XYM4L")]
    Xym4l,
    #[serde(rename = "XCLH")]
    Xclh,
    #[serde(rename = "XCLL")]
    Xcll,
}

/// Every weighting function.
pub const ALL: [Weighting; 27] = {
    use Weighting::*;
    [
        Dref, Dsf, Dst, AbxyTi1, AbxyTi2, Abz, AsxyTi1, AsxyTi2, AsxyTi3, Asz, MbxyTi1, MbxyTi2,
        Mbz, MsxyTi1, MsxyTi2, MsxyTi3, Msz, Az, Dbh, Amil, Sage, Xym1, Xym2, Xym3l, Xym4l, Xclh,
        Xcll,
    ]
};

/// The course-length (XCL) rate limit of the workbook, radians per metre.
pub const XCL_TAU: f64 = 0.000572615;

/// What a weighting function needs at one station (metres, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StationTerms {
    /// MD, m.
    pub md: f64,
    /// TVD, m.
    pub tvd: f64,
    /// Length of the leg ending at the station, m (0 at the first station).
    pub dmd: f64,
    /// sin, cos of the inclination.
    pub si: f64,
    /// cos of the inclination.
    pub ci: f64,
    /// sin of the magnetic azimuth.
    pub sam: f64,
    /// cos of the magnetic azimuth.
    pub cam: f64,
    /// sin of the true azimuth.
    pub sat: f64,
    /// cos of the true azimuth.
    pub cat: f64,
}

/// The site constants the weighting functions use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FieldTerms {
    /// Gravity, m/s^2.
    pub g: f64,
    /// `B cos(Dip)`, nT.
    pub bh: f64,
    /// `tan(Dip)`.
    pub tan_dip: f64,
}

impl Weighting {
    /// The name in tool model files.
    pub fn name(self) -> &'static str {
        use Weighting::*;
        match self {
            Dref => "DREF",
            Dsf => "DSF",
            Dst => "DST",
            AbxyTi1 => "ABXY-TI1",
            AbxyTi2 => "ABXY-TI2",
            Abz => "ABZ",
            AsxyTi1 => "ASXY-TI1",
            AsxyTi2 => "ASXY-TI2",
            AsxyTi3 => "ASXY-TI3",
            Asz => "ASZ",
            MbxyTi1 => "MBXY-TI1",
            MbxyTi2 => "MBXY-TI2",
            Mbz => "MBZ",
            MsxyTi1 => "MSXY-TI1",
            MsxyTi2 => "MSXY-TI2",
            MsxyTi3 => "MSXY-TI3",
            Msz => "MSZ",
            Az => "AZ",
            Dbh => "DBH",
            Amil => "AMIL",
            Sage => "SAGE",
            Xym1 => "XYM1",
            Xym2 => "XYM2",
            Xym3l => "XYM3L",
            Xym4l => "XYM4L",
            Xclh => "XCLH",
            Xcll => "XCLL",
        }
    }

    /// The unit a source's magnitude must be given in for this function.
    pub fn unit(self) -> &'static str {
        use Weighting::*;
        match self {
            Dref => "m",
            Dsf => "-",
            Dst => "1/m",
            AbxyTi1 | AbxyTi2 | Abz => "m/s2",
            AsxyTi1 | AsxyTi2 | AsxyTi3 | Asz | MsxyTi1 | MsxyTi2 | MsxyTi3 | Msz => "-",
            MbxyTi1 | MbxyTi2 | Mbz | Amil => "nT",
            Az | Sage | Xym1 | Xym2 | Xym3l | Xym4l => "deg",
            Dbh => "deg.nT",
            Xclh | Xcll => "-",
        }
    }

    /// Factor from the file's unit to the internal one (degrees to radians).
    pub fn unit_factor(self) -> f64 {
        match self.unit() {
            "deg" | "deg.nT" => std::f64::consts::PI / 180.0,
            _ => 1.0,
        }
    }

    /// True for the course-length terms, which are not of the `(w_D, w_I, w_A)` form.
    pub fn is_course_length(self) -> bool {
        matches!(self, Self::Xclh | Self::Xcll)
    }

    /// `(w_D, w_I, w_A sin I)` at a station. For XYM3L and XYM4L this includes the
    /// workbook's short-leg factor `max(1, sqrt(10 m / dMD))`. The course-length terms
    /// return zeros (see [`Self::is_course_length`]).
    #[inline]
    pub fn weights(self, s: &StationTerms, f: &FieldTerms) -> [f64; 3] {
        use Weighting::*;
        let (si, ci, sam, cam) = (s.si, s.ci, s.sam, s.cam);
        let (g, bh, td) = (f.g, f.bh, f.tan_dip);
        const R2: f64 = std::f64::consts::SQRT_2;
        match self {
            Dref => [1.0, 0.0, 0.0],
            Dsf => [s.md, 0.0, 0.0],
            Dst => [s.md * s.tvd, 0.0, 0.0],
            AbxyTi1 => [0.0, -ci / g, td * ci * sam / g * si],
            // (cot I - tan Dip cos AzM) / G, times sin I
            AbxyTi2 => [0.0, 0.0, (ci - td * cam * si) / g],
            Abz => [0.0, -si / g, td * si * sam / g * si],
            AsxyTi1 => [0.0, si * ci / R2, -td * si * ci * sam / R2 * si],
            AsxyTi2 => [0.0, si * ci / 2.0, -td * si * ci * sam / 2.0 * si],
            AsxyTi3 => [0.0, 0.0, (td * si * cam - ci) / 2.0 * si],
            Asz => [0.0, -si * ci, td * si * ci * sam * si],
            MbxyTi1 => [0.0, 0.0, -ci * sam / bh * si],
            MbxyTi2 => [0.0, 0.0, cam / bh * si],
            Mbz => [0.0, 0.0, -si * sam / bh * si],
            MsxyTi1 => [0.0, 0.0, si * sam * (td * ci + si * cam) / R2 * si],
            MsxyTi2 => [
                0.0,
                0.0,
                sam * (td * si * ci - ci * ci * cam - cam) / 2.0 * si,
            ],
            MsxyTi3 => [
                0.0,
                0.0,
                (ci * cam * cam - ci * sam * sam - td * si * cam) / 2.0 * si,
            ],
            Msz => [0.0, 0.0, -(si * cam + td * ci) * si * sam * si],
            Az => [0.0, 0.0, si],
            Dbh => [0.0, 0.0, si / bh],
            Amil => [0.0, 0.0, si * sam / bh * si],
            Sage => [0.0, si.max(0.0).powf(0.25), 0.0],
            Xym1 => [0.0, si.abs(), 0.0],
            Xym2 => [0.0, 0.0, -si],
            Xym3l => {
                let w = short_leg(s.dmd);
                [0.0, ci.abs() * s.cat * w, -ci.abs() * s.sat * w]
            }
            Xym4l => {
                let w = short_leg(s.dmd);
                [0.0, ci.abs() * s.sat * w, ci.abs() * s.cat * w]
            }
            Xclh | Xcll => [0.0; 3],
        }
    }
}

/// The workbook's factor on XYM3 / XYM4 for legs shorter than 10 m.
#[inline]
fn short_leg(dmd: f64) -> f64 {
    if dmd > 0.0 {
        (10.0 / dmd).sqrt().max(1.0)
    } else {
        1.0
    }
}

impl fmt::Display for Weighting {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Weighting {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        ALL.iter().copied().find(|w| w.name() == s).ok_or_else(|| {
            let names: Vec<&str> = ALL.iter().map(|w| w.name()).collect();
            format!(
                "unknown weighting function `{s}` (known: {})",
                names.join(", ")
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for w in ALL {
            assert_eq!(w.name().parse::<Weighting>().unwrap(), w);
        }
        assert!("ABQ".parse::<Weighting>().unwrap_err().contains("`ABQ`"));
    }
}

//! Stand data files: CSV with a header, one static position per row, degrees and raw units:
//! `gx,gy,gz,mx,my,mz,temp_c,inc_deg,az_deg,tf_deg`. `temp_c` and `tf_deg` may be empty or
//! absent; extra columns are ignored; the order of the columns is free.
//!
//! Ranges: `inc_deg` in [0, 180]; `az_deg` and `tf_deg` in (-360, 720), wrapped into
//! [0, 360) on reading (so `-10` reads as `350` and `360` as `0`); `temp_c` in
//! [-273.15, 1000]; raw readings finite with |value| <= 1e15.

use crate::table::{self, fmt_f64, fmt_opt};
use model::Observation;
use nalgebra::Vector3;
use std::path::Path;

pub use crate::error::CsvError as StandError;
pub use crate::table::MAX_READING;

/// The columns a stand file must have.
pub const REQUIRED: [&str; 8] = ["gx", "gy", "gz", "mx", "my", "mz", "inc_deg", "az_deg"];
/// The columns it may have (values may be empty).
pub const OPTIONAL: [&str; 2] = ["temp_c", "tf_deg"];
/// The header written by [`write()`].
pub const HEADER: [&str; 10] = [
    "gx", "gy", "gz", "mx", "my", "mz", "temp_c", "inc_deg", "az_deg", "tf_deg",
];

/// One stand position as recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandRow {
    /// Raw accelerometer output.
    pub g: Vector3<f64>,
    /// Raw magnetometer output.
    pub m: Vector3<f64>,
    /// Temperature, degC, if recorded.
    pub temp_c: Option<f64>,
    /// Reference inclination, degrees, in [0, 180].
    pub inc_deg: f64,
    /// Reference azimuth, degrees, in [0, 360).
    pub az_deg: f64,
    /// Reference toolface, degrees, in [0, 360), if recorded.
    pub tf_deg: Option<f64>,
}

impl StandRow {
    /// The observation the calibration methods use (radians inside).
    pub fn observation(&self) -> Observation {
        Observation {
            g: self.g,
            m: self.m,
            inc: self.inc_deg.to_radians(),
            az: self.az_deg.to_radians(),
            tf: self.tf_deg.map(f64::to_radians),
            temp_c: self.temp_c,
        }
    }
}

/// Read a stand file.
pub fn read(path: &Path) -> Result<Vec<StandRow>, StandError> {
    let bytes = std::fs::read(path).map_err(|cause| StandError::Io {
        file: path.into(),
        cause,
    })?;
    parse(&bytes, path)
}

/// The accepted range of `az_deg` and `tf_deg`, in words.
const ANGLE_RANGE: &str = "degrees within (-360, 720) (wrapped into [0, 360))";

/// Wrap an angle in (-360, 720) into [0, 360); `None` outside.
fn wrap_angle(a: f64) -> Option<f64> {
    if a > -360.0 && a < 720.0 {
        // Exact for a in [0, 360): rem_euclid returns it unchanged.
        let w = a.rem_euclid(360.0);
        // -1e-20 + 360 rounds to 360: keep the result in [0, 360).
        Some(if w >= 360.0 { 0.0 } else { w })
    } else {
        None
    }
}

/// Parse stand CSV bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Vec<StandRow>, StandError> {
    let mut t = table::open(bytes, path, &REQUIRED, &OPTIONAL)?;
    let (req, opt) = (t.required.clone(), t.optional.clone());
    let mut rows = Vec::new();
    t.for_each_row(|row| {
        let mut v = [0.0; 6];
        for (k, x) in v.iter_mut().enumerate() {
            *x = row.reading(req[k])?;
        }
        let inc_deg = row.number(req[6], "the reference inclination, degrees")?;
        if !(0.0..=180.0).contains(&inc_deg) {
            return Err(row.out_of_range(req[6], "degrees within [0, 180] (from vertical down)"));
        }
        let az = row.number(req[7], "the reference azimuth, degrees")?;
        let az_deg = wrap_angle(az).ok_or_else(|| row.out_of_range(req[7], ANGLE_RANGE))?;
        let temp_c = row.temperature(opt[0])?;
        let tf_deg = match opt[1] {
            Some(c) => match row.number_opt(c)? {
                Some(tf) => Some(wrap_angle(tf).ok_or_else(|| row.out_of_range(c, ANGLE_RANGE))?),
                None => None,
            },
            None => None,
        };
        rows.push(StandRow {
            g: Vector3::new(v[0], v[1], v[2]),
            m: Vector3::new(v[3], v[4], v[5]),
            temp_c,
            inc_deg,
            az_deg,
            tf_deg,
        });
        Ok(())
    })?;
    if rows.is_empty() {
        return Err(StandError::NoRows {
            file: path.into(),
            what: "positions",
        });
    }
    Ok(rows)
}

/// The first row [`read`] would refuse, as (1-based position, what is wrong): raw
/// readings finite with |value| <= [`MAX_READING`], a finite temperature, finite angles. A
/// writer checks its rows with it, so incal never writes a stand file it cannot read back.
pub fn check_rows(rows: &[StandRow]) -> Option<(usize, String)> {
    for (i, r) in rows.iter().enumerate() {
        for (name, v) in HEADER[..6].iter().zip(r.g.iter().chain(r.m.iter())) {
            if !(v.is_finite() && v.abs() <= MAX_READING) {
                return Some((
                    i + 1,
                    format!("{name} = {v:e} is beyond |value| <= {MAX_READING:e}"),
                ));
            }
        }
        for (name, v) in [
            ("temp_c", r.temp_c),
            ("inc_deg", Some(r.inc_deg)),
            ("az_deg", Some(r.az_deg)),
            ("tf_deg", r.tf_deg),
        ] {
            if let Some(v) = v
                && !v.is_finite()
            {
                return Some((i + 1, format!("{name} = {v} is not finite")));
            }
        }
    }
    None
}

/// Stand rows as CSV text (round-trip exact floats, so the same seed gives the same bytes).
pub fn to_csv(rows: &[StandRow]) -> String {
    let mut s = HEADER.join(",");
    s.push('\n');
    for r in rows {
        let f = [
            fmt_f64(r.g.x),
            fmt_f64(r.g.y),
            fmt_f64(r.g.z),
            fmt_f64(r.m.x),
            fmt_f64(r.m.y),
            fmt_f64(r.m.z),
            fmt_opt(r.temp_c),
            fmt_f64(r.inc_deg),
            fmt_f64(r.az_deg),
            fmt_opt(r.tf_deg),
        ];
        s.push_str(&f.join(","));
        s.push('\n');
    }
    s
}

/// Write stand rows to `path` atomically.
pub fn write(path: &Path, rows: &[StandRow]) -> std::io::Result<()> {
    crate::atomic::write(path, to_csv(rows).as_bytes())
}

/// The units of a stand file's readings, detected from the mean field magnitudes.
pub fn units(rows: &[StandRow]) -> crate::units::Units {
    crate::units::Units::detect(rows.iter().map(|r| (&r.g, &r.m)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_keeps_range_values_exactly() {
        for a in [0.0, 1e-300, 123.456, 359.999_999_999_999_9] {
            assert_eq!(wrap_angle(a), Some(a));
        }
        assert_eq!(wrap_angle(360.0), Some(0.0));
        assert_eq!(wrap_angle(-10.0), Some(350.0));
        assert_eq!(wrap_angle(-1e-20), Some(0.0));
        assert_eq!(wrap_angle(-360.0), None);
        assert_eq!(wrap_angle(720.0), None);
    }
}

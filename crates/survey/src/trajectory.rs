//! Survey stations and the trajectory they define.
//!
//! A trajectory file is CSV with a header: `md,inc_deg,az_deg` required, `tvd` and
//! `toolface_deg` optional (empty cells allowed in the optional columns). MD is in the
//! site's depth unit and strictly increasing; INC in [0, 180] degrees; AZ finite (any
//! value, wrapped to [0, 360)).

use crate::error::{Error, Result};
use crate::site::DepthUnit;
use std::f64::consts::PI;
use std::path::Path;

/// One survey station, radians inside, MD in the trajectory's depth unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    /// Measured depth.
    pub md: f64,
    /// Inclination, radians, [0, pi].
    pub inc: f64,
    /// Azimuth in the trajectory's reference, radians, [0, 2 pi).
    pub az: f64,
    /// TVD as given in the file (the ISCWSA depth-stretch term uses it when present).
    pub tvd: Option<f64>,
    /// Gravity toolface of the survey, radians, when recorded.
    pub toolface: Option<f64>,
}

impl Station {
    /// A station from MD and angles in degrees.
    pub fn from_degrees(md: f64, inc_deg: f64, az_deg: f64) -> Self {
        Self {
            md,
            inc: inc_deg.to_radians(),
            az: model::wrap_2pi(az_deg.to_radians()),
            tvd: None,
            toolface: None,
        }
    }
}

/// A validated sequence of stations.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    stations: Vec<Station>,
    unit: DepthUnit,
}

impl Trajectory {
    /// Validate stations: at least two, MD finite and strictly increasing, INC in
    /// [0, pi], AZ finite (wrapped to [0, 2 pi)), TVD and toolface finite when given.
    pub fn new(mut stations: Vec<Station>, unit: DepthUnit) -> Result<Self> {
        if stations.len() < 2 {
            return Err(Error::TooFewStations(stations.len()));
        }
        for (i, s) in stations.iter_mut().enumerate() {
            check_station(s, i).map_err(|message| Error::Station { index: i, message })?;
        }
        for i in 1..stations.len() {
            if stations[i].md <= stations[i - 1].md {
                return Err(Error::Station {
                    index: i,
                    message: format!(
                        "MD {} is not greater than the previous station's {}",
                        stations[i].md,
                        stations[i - 1].md
                    ),
                });
            }
        }
        Ok(Self { stations, unit })
    }

    /// Parse a trajectory CSV; `file` names the source in errors.
    pub fn from_csv_str(s: &str, file: &str, unit: DepthUnit) -> Result<Self> {
        let err = |line: usize, message: String| Error::Trajectory {
            file: file.to_string(),
            line,
            message,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(s.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| err(1, format!("cannot read the header: {e}")))?
            .clone();
        let col = |name: &str| headers.iter().position(|h| h == name);
        let need = |name: &str| {
            col(name).ok_or_else(|| {
                err(
                    1,
                    format!("missing column `{name}` (need md, inc_deg, az_deg; optional tvd, toolface_deg)"),
                )
            })
        };
        let (c_md, c_inc, c_az) = (need("md")?, need("inc_deg")?, need("az_deg")?);
        let (c_tvd, c_tf) = (col("tvd"), col("toolface_deg"));
        for h in headers.iter() {
            if !["md", "inc_deg", "az_deg", "tvd", "toolface_deg"].contains(&h) {
                return Err(err(1, format!("unknown column `{h}`")));
            }
        }
        // line numbers from byte offsets: on CRLF input the csv crate starts a record at
        // the previous line's '\n' (and its own line count is one short), so the byte at
        // the offset is counted too
        let line_of = |byte: u64| {
            1 + s.as_bytes()[..(byte as usize + 1).min(s.len())]
                .iter()
                .filter(|&&b| b == b'\n')
                .count()
        };
        let mut stations = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| line_of(p.byte()));
                err(line, e.to_string())
            })?;
            let line = rec.position().map_or(0, |p| line_of(p.byte()));
            let num = |c: usize, name: &str| -> Result<f64> {
                let cell = rec.get(c).unwrap_or("");
                let v: f64 = cell
                    .parse()
                    .map_err(|_| err(line, format!("column `{name}`: `{cell}` is not a number")))?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(err(line, format!("column `{name}`: {v} is not finite")))
                }
            };
            let opt = |c: Option<usize>, name: &str| -> Result<Option<f64>> {
                match c {
                    Some(c) if !rec.get(c).unwrap_or("").is_empty() => num(c, name).map(Some),
                    _ => Ok(None),
                }
            };
            let md = num(c_md, "md")?;
            let inc = num(c_inc, "inc_deg")?;
            if !(0.0..=180.0).contains(&inc) {
                return Err(err(
                    line,
                    format!("column `inc_deg`: {inc} is outside [0, 180]"),
                ));
            }
            let az = num(c_az, "az_deg")?;
            if let Some(prev) = stations.last().map(|s: &Station| s.md)
                && md <= prev
            {
                return Err(err(
                    line,
                    format!("column `md`: {md} is not greater than the previous station's {prev}"),
                ));
            }
            let mut st = Station::from_degrees(md, inc, az);
            st.tvd = opt(c_tvd, "tvd")?;
            st.toolface = opt(c_tf, "toolface_deg")?.map(f64::to_radians);
            stations.push(st);
        }
        Self::new(stations, unit).map_err(|e| match e {
            Error::TooFewStations(n) => err(
                1,
                format!("a trajectory needs at least two stations, got {n}"),
            ),
            other => other,
        })
    }

    /// Read a trajectory CSV file.
    pub fn from_path(path: &Path, unit: DepthUnit) -> Result<Self> {
        let s = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_csv_str(&s, &path.display().to_string(), unit)
    }

    /// The stations.
    pub fn stations(&self) -> &[Station] {
        &self.stations
    }

    /// The depth unit of MD (and of positions computed from it).
    pub fn unit(&self) -> DepthUnit {
        self.unit
    }

    /// Number of stations.
    pub fn len(&self) -> usize {
        self.stations.len()
    }

    /// Never true: a trajectory has at least two stations.
    pub fn is_empty(&self) -> bool {
        self.stations.is_empty()
    }
}

fn check_station(s: &mut Station, _i: usize) -> std::result::Result<(), String> {
    if !s.md.is_finite() {
        return Err(format!("MD {} is not finite", s.md));
    }
    if !(s.inc.is_finite() && (0.0..=PI).contains(&s.inc)) {
        return Err(format!(
            "INC {} degrees is outside [0, 180]",
            s.inc.to_degrees()
        ));
    }
    if !s.az.is_finite() {
        return Err(format!("AZ {} is not finite", s.az));
    }
    s.az = model::wrap_2pi(s.az);
    if let Some(t) = s.tvd
        && !t.is_finite()
    {
        return Err(format!("TVD {t} is not finite"));
    }
    if let Some(t) = s.toolface
        && !t.is_finite()
    {
        return Err(format!("toolface {t} is not finite"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_rows_name_file_line_and_column() {
        let u = DepthUnit::Metre;
        let e = |s: &str| {
            Trajectory::from_csv_str(s, "w.csv", u)
                .unwrap_err()
                .to_string()
        };
        let m = e("md,inc_deg,az_deg\n0,0,0\n10,5,0\n10,6,0\n");
        assert!(m.starts_with("w.csv, line 4") && m.contains("md"), "{m}");
        let m = e("md,inc_deg,az_deg\r\n0,0,0\r\n10,5,0\r\n10,6,0\r\n");
        assert!(m.starts_with("w.csv, line 4") && m.contains("md"), "{m}");
        let m = e("md,inc_deg,az_deg\n0,0,0\n10,181,0\n");
        assert!(
            m.starts_with("w.csv, line 3") && m.contains("inc_deg"),
            "{m}"
        );
        let m = e("md,inc_deg,az_deg\n0,0,0\n10,1,NaN\n");
        assert!(
            m.starts_with("w.csv, line 3") && m.contains("az_deg"),
            "{m}"
        );
        let m = e("md,inc_deg,az_deg\n0,0,0\n10,1,x\n");
        assert!(m.contains("`x` is not a number"), "{m}");
        let m = e("md,inc_deg\n0,0\n");
        assert!(m.contains("missing column `az_deg`"), "{m}");
        let m = e("md,inc_deg,az_deg,foo\n0,0,0,1\n");
        assert!(m.contains("unknown column `foo`"), "{m}");
        let m = e("md,inc_deg,az_deg\n0,0,0\n");
        assert!(m.contains("at least two"), "{m}");
    }

    #[test]
    fn code_built_trajectory_is_checked() {
        let e = Trajectory::new(
            vec![
                Station::from_degrees(0.0, 0.0, 0.0),
                Station::from_degrees(0.0, 1.0, 0.0),
            ],
            DepthUnit::Metre,
        )
        .unwrap_err();
        assert!(e.to_string().contains("station 1"), "{e}");
        let mut s = Station::from_degrees(10.0, 1.0, 0.0);
        s.az = f64::INFINITY;
        let e = Trajectory::new(
            vec![Station::from_degrees(0.0, 0.0, 0.0), s],
            DepthUnit::Metre,
        )
        .unwrap_err();
        assert!(e.to_string().contains("AZ"), "{e}");
    }
}

//! Stand data and shots: built from numpy arrays (checked here, once) or read from the
//! CSV files of the CLI (`formats`), held as the Rust types the methods take.

use crate::convert;
use crate::errors;
use formats::stand::StandRow;
use model::{Observation, Shot};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

/// Stand data: one static position per row, raw readings and reference angles.
///
/// ``StandData(g, m, inc_deg, az_deg, tf_deg=None, temp_c=None)``: ``g`` and ``m`` are the
/// raw accelerometer and magnetometer readings, arrays of shape (N, 3); ``inc_deg`` (in
/// [0, 180], from vertical down) and ``az_deg`` (wrapped into [0, 360)) the reference
/// angles, shape (N,); ``tf_deg`` (the reference toolface, needed by the vector method) and
/// ``temp_c`` (degC, needed by temperature fits) optional, NaN marking a position where it
/// was not recorded. Checked when built (``incal.InputError`` naming the argument); the
/// same ranges as a stand CSV file. Immutable: the attributes return copies.
#[pyclass(frozen, module = "incal._incal")]
pub struct StandData {
    pub rows: Vec<StandRow>,
    pub obs: Vec<Observation>,
}

/// Wrap an angle in (-360, 720) into [0, 360), as the stand reader does.
fn wrap_angle(a: f64) -> Option<f64> {
    if a > -360.0 && a < 720.0 {
        let w = a.rem_euclid(360.0);
        Some(if w >= 360.0 { 0.0 } else { w })
    } else {
        None
    }
}

impl StandData {
    pub fn from_rows(rows: Vec<StandRow>) -> Self {
        let obs = rows.iter().map(StandRow::observation).collect();
        Self { rows, obs }
    }
}

#[pymethods]
impl StandData {
    #[new]
    #[pyo3(signature = (g, m, inc_deg, az_deg, tf_deg = None, temp_c = None))]
    fn new(
        g: &Bound<'_, PyAny>,
        m: &Bound<'_, PyAny>,
        inc_deg: &Bound<'_, PyAny>,
        az_deg: &Bound<'_, PyAny>,
        tf_deg: Option<&Bound<'_, PyAny>>,
        temp_c: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let g = convert::readings(g, "g")?;
        let n = g.len();
        let m = convert::readings(m, "m")?;
        if m.len() != n {
            return Err(errors::input(format!(
                "m: {} readings, but g has {n}: one row per position in both",
                m.len()
            )));
        }
        let inc = convert::column(inc_deg, "inc_deg", n, false)?;
        let az = convert::column(az_deg, "az_deg", n, false)?;
        let tf = match tf_deg {
            Some(t) => convert::column(t, "tf_deg", n, true)?,
            None => vec![None; n],
        };
        let temp = match temp_c {
            Some(t) => convert::column(t, "temp_c", n, true)?,
            None => vec![None; n],
        };
        let mut rows = Vec::with_capacity(n);
        for i in 0..n {
            let inc = inc[i].unwrap_or(f64::NAN);
            if !(0.0..=180.0).contains(&inc) {
                return Err(errors::input(format!(
                    "inc_deg[{i}] is {inc}: expected degrees within [0, 180] (from vertical down)"
                )));
            }
            let a = az[i].unwrap_or(f64::NAN);
            let az = wrap_angle(a).ok_or_else(|| {
                errors::input(format!(
                    "az_deg[{i}] is {a}: expected degrees within (-360, 720) (wrapped into [0, 360))"
                ))
            })?;
            let tf = match tf[i] {
                None => None,
                Some(t) => Some(wrap_angle(t).ok_or_else(|| {
                    errors::input(format!(
                        "tf_deg[{i}] is {t}: expected degrees within (-360, 720) (wrapped into [0, 360))"
                    ))
                })?),
            };
            if let Some(t) = temp[i]
                && !(-273.15..=1000.0).contains(&t)
            {
                return Err(errors::input(format!(
                    "temp_c[{i}] is {t}: expected degC within [-273.15, 1000]"
                )));
            }
            rows.push(StandRow {
                g: g[i],
                m: m[i],
                temp_c: temp[i],
                inc_deg: inc,
                az_deg: az,
                tf_deg: tf,
            });
        }
        Ok(Self::from_rows(rows))
    }

    /// Raw accelerometer readings, shape (N, 3).
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::vec3_array(py, self.rows.iter().map(|r| r.g))
    }

    /// Raw magnetometer readings, shape (N, 3).
    #[getter]
    fn m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::vec3_array(py, self.rows.iter().map(|r| r.m))
    }

    /// Reference inclination, degrees, shape (N,).
    #[getter]
    fn inc_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.rows.iter().map(|r| r.inc_deg).collect())
    }

    /// Reference azimuth, degrees in [0, 360), shape (N,).
    #[getter]
    fn az_deg<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.rows.iter().map(|r| r.az_deg).collect())
    }

    /// Reference toolface, degrees (NaN where not recorded), or None when no position has one.
    #[getter]
    fn tf_deg<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.rows
            .iter()
            .any(|r| r.tf_deg.is_some())
            .then(|| convert::opt_array(py, self.rows.iter().map(|r| r.tf_deg)))
    }

    /// Temperature, degC (NaN where not recorded), or None when no position has one.
    #[getter]
    fn temp_c<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.rows
            .iter()
            .any(|r| r.temp_c.is_some())
            .then(|| convert::opt_array(py, self.rows.iter().map(|r| r.temp_c)))
    }

    /// Write the positions as a stand CSV file (the format ``incal calibrate --data``
    /// reads), atomically.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = convert::path(path, "path")?;
        formats::stand::write(&p, &self.rows)
            .map_err(|e| errors::input(format!("writing {}: {e}", p.display())))
    }

    fn __len__(&self) -> usize {
        self.rows.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "StandData({} positions{}{})",
            self.rows.len(),
            if self.rows.iter().any(|r| r.tf_deg.is_some()) {
                ", with toolface"
            } else {
                ""
            },
            if self.rows.iter().any(|r| r.temp_c.is_some()) {
                ", with temperature"
            } else {
                ""
            }
        )
    }
}

/// Shots of a reference-free (field) calibration: raw readings and the target group of
/// each shot.
///
/// ``Shots(g, m, group, temp_c=None)``: ``g``, ``m`` of shape (N, 3); ``group`` integers of
/// shape (N,), ``-1`` for a free shot, ``k >= 0`` for a shot aimed at target ``k``;
/// ``temp_c`` optional (NaN where not recorded). Checked when built.
#[pyclass(frozen, module = "incal._incal")]
pub struct Shots {
    pub shots: Vec<Shot>,
}

#[pymethods]
impl Shots {
    #[new]
    #[pyo3(signature = (g, m, group, temp_c = None))]
    fn new(
        g: &Bound<'_, PyAny>,
        m: &Bound<'_, PyAny>,
        group: &Bound<'_, PyAny>,
        temp_c: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let g = convert::readings(g, "g")?;
        let n = g.len();
        let m = convert::readings(m, "m")?;
        if m.len() != n {
            return Err(errors::input(format!(
                "m: {} readings, but g has {n}: one row per shot in both",
                m.len()
            )));
        }
        let grp = convert::column(group, "group", n, false)?;
        let temp = match temp_c {
            Some(t) => convert::column(t, "temp_c", n, true)?,
            None => vec![None; n],
        };
        let mut shots = Vec::with_capacity(n);
        for i in 0..n {
            let k = grp[i].unwrap_or(f64::NAN);
            let group = if k == -1.0 {
                None
            } else if k >= 0.0 && k.fract() == 0.0 && k <= f64::from(u32::MAX) {
                Some(k as u32)
            } else {
                return Err(errors::input(format!(
                    "group[{i}] is {k}: expected -1 (a free shot) or a target number >= 0"
                )));
            };
            shots.push(Shot {
                g: g[i],
                m: m[i],
                group,
                temp_c: temp[i],
            });
        }
        Ok(Self { shots })
    }

    /// Raw accelerometer readings, shape (N, 3).
    #[getter]
    fn g<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::vec3_array(py, self.shots.iter().map(|s| s.g))
    }

    /// Raw magnetometer readings, shape (N, 3).
    #[getter]
    fn m<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::vec3_array(py, self.shots.iter().map(|s| s.m))
    }

    /// Target group of each shot, -1 for a free shot, shape (N,), int64.
    #[getter]
    fn group<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        PyArray1::from_vec(
            py,
            self.shots
                .iter()
                .map(|s| s.group.map_or(-1, i64::from))
                .collect(),
        )
    }

    /// Temperature, degC (NaN where not recorded), or None when no shot has one.
    #[getter]
    fn temp_c<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.shots
            .iter()
            .any(|s| s.temp_c.is_some())
            .then(|| convert::opt_array(py, self.shots.iter().map(|s| s.temp_c)))
    }

    /// Write the shots as a shots CSV file (what ``incal calibrate-field --shots`` reads).
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = convert::path(path, "path")?;
        formats::shots::write(&p, &self.shots)
            .map_err(|e| errors::input(format!("writing {}: {e}", p.display())))
    }

    fn __len__(&self) -> usize {
        self.shots.len()
    }

    fn __repr__(&self) -> String {
        let grouped = self.shots.iter().filter(|s| s.group.is_some()).count();
        format!(
            "Shots({} shots, {} free, {} grouped)",
            self.shots.len(),
            self.shots.len() - grouped,
            grouped
        )
    }
}

/// Read a stand CSV file (``gx,gy,gz,mx,my,mz,temp_c,inc_deg,az_deg,tf_deg``; ``temp_c``
/// and ``tf_deg`` may be empty) into a :class:`StandData`. Errors name the file, line and
/// column (``incal.InputError``).
#[pyfunction]
pub fn read_stand(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<StandData> {
    let p = convert::path(path, "path")?;
    let rows = py
        .detach(|| formats::stand::read(&p))
        .map_err(|e| errors::input(errors::chain(&e)))?;
    Ok(StandData::from_rows(rows))
}

/// Read a shots CSV file (``gx,gy,gz,mx,my,mz,group[,temp_c]``, group -1 for a free
/// shot) into :class:`Shots`. Errors name the file, line and column.
#[pyfunction]
pub fn read_shots(py: Python<'_>, path: &Bound<'_, PyAny>) -> PyResult<Shots> {
    let p = convert::path(path, "path")?;
    let shots = py
        .detach(|| formats::shots::read(&p))
        .map_err(|e| errors::input(errors::chain(&e)))?;
    Ok(Shots { shots })
}

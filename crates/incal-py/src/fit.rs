//! `incal.calibrate`: the CLI's `calibrate` on arrays. The settings are the keys of an
//! experiment's `[[methods]]` table, read by the same `harness::MethodPlan::from_table`,
//! the fit the same `MethodSpec::build(&Site).fit`, the file the same `calib::ParamsFile`:
//! for the same data and settings the parameter file is the CLI's.

use crate::convert;
use crate::data::{Shots, StandData};
use crate::errors;
use calib::{Calibration, FitData, ParamsFile, Site};
use harness::MethodPlan;
use model::Observation;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::path::Path;

/// Why a fit could not run: its input, or the method.
pub enum Failure {
    Input(String),
    Calib(calib::Error),
}

impl Failure {
    pub fn into_py(self) -> PyErr {
        match self {
            Self::Input(m) => errors::input(m),
            Self::Calib(e) => errors::from_calib(&e),
        }
    }
}

/// A finished fit: the parameter file (calibration and report), its label, and why a
/// script must not take it for a good fit (`("not_converged" | "not_determined", text)`),
/// as the CLI's exit status 2.
pub struct Fitted {
    pub file: ParamsFile,
    pub label: String,
    pub rejection: Option<(&'static str, String)>,
}

/// The settings of one calibration, as the CLI's flags give them.
pub struct Request<'a> {
    pub table: toml::Table,
    pub tilt: &'a [Observation],
    pub azimuth: Option<&'a [Observation]>,
    pub site: Site,
    pub drop_near_vertical: bool,
}

/// The method of a `[[methods]]` table (errors name it `calibrate()`, as the CLI names
/// its flags).
pub fn plan_of(table: toml::Table) -> Result<MethodPlan, Failure> {
    MethodPlan::from_table(table, "calibrate()").map_err(|e| Failure::Input(e.to_string()))
}

/// `incal calibrate` without the files: the same plan, checks, fit, notes and verdict.
pub fn fit_stand(r: &Request<'_>, plan: &MethodPlan) -> Result<Fitted, Failure> {
    let tilt = r.tilt;
    let mut azimuth: std::borrow::Cow<'_, [Observation]> = r.azimuth.unwrap_or(tilt).into();
    let mut notes = Vec::new();
    if plan.spec.fits_reference_azimuths() {
        let (kept, dropped) = calib::method::drop_near_vertical(&azimuth);
        if dropped > 0 {
            let src = if r.azimuth.is_some() {
                "azimuth_data"
            } else {
                "data"
            };
            if r.drop_near_vertical {
                notes.push(format!(
                    "dropped {dropped} of {} azimuth positions of {src} with INC < 9 deg (drop_near_vertical=True)",
                    azimuth.len()
                ));
                azimuth = kept.into();
            } else {
                return Err(Failure::Input(format!(
                    "{src}: {dropped} of {} positions have INC < 9 deg, where the azimuth is ill-defined (paper 4.2 keeps INC > 9 deg): pass drop_near_vertical=True to leave them out of the azimuth residuals, or give a separate azimuth_data",
                    azimuth.len()
                )));
            }
        }
    }
    let m = plan.spec.build(&r.site).map_err(Failure::Calib)?;
    let data = FitData {
        tilt,
        azimuth: &azimuth,
    };
    let mut fit = m.fit(&data).map_err(Failure::Calib)?;
    fit.report.warnings.splice(0..0, notes);
    let file = ParamsFile::new(fit.calibration, fit.report);
    let rejection = verdict(plan, &file.report);
    Ok(Fitted {
        file,
        label: plan.label.clone(),
        rejection,
    })
}

/// The CLI's exit status 2, as data: not converged, or fewer parameters determined than
/// the known gauges allow.
fn verdict(plan: &MethodPlan, r: &calib::FitReport) -> Option<(&'static str, String)> {
    const ACCEPT: &str =
        "pass accept_degenerate=True to accept it (the exception's `result` holds the fit)";
    if !r.success() {
        return Some((
            "not_converged",
            format!(
                "the fit did not converge or is not determined ({}): {ACCEPT}",
                r.status_line()
            ),
        ));
    }
    let id = r.identifiability.as_ref()?;
    let objective = plan
        .spec
        .objective()
        .map_or_else(|| plan.spec.kind().to_string(), |o| o.to_string());
    let g = plan.spec.known_gauges()?;
    (id.rank + g < id.n_params).then(|| {
        (
            "not_determined",
            format!(
                "the data determine only {} of the {} parameters, {} short of the {g} direction(s) the {objective} objective never sees: the stand does not determine this calibration (see the result's identifiability report): {ACCEPT}",
                id.rank,
                id.n_params,
                id.n_params - id.rank - g,
            ),
        )
    })
}

/// The `[[methods]]` table of `method` and `**settings`.
pub fn table_of(method: &str, settings: Option<&Bound<'_, PyDict>>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    t.insert("method".into(), toml::Value::String(method.into()));
    if let Some(s) = settings {
        for (k, v) in s.iter() {
            let k: String = k.extract()?;
            if k == "method" {
                return Err(errors::input(
                    "settings: `method` is the second argument of calibrate(), not a setting",
                ));
            }
            let v = convert::toml_value(&v, &k)?;
            t.insert(k, v);
        }
    }
    Ok(t)
}

/// A fitted calibration as the native module holds it (``incal.CalibrationResult`` wraps
/// it): the parameter file, its label and verdict.
#[pyclass(frozen, module = "incal._incal", name = "Fit")]
pub struct Fit {
    pub inner: Fitted,
}

/// Calibrate (the native call behind ``incal.calibrate``); the GIL is released during the
/// fit.
#[pyfunction]
#[pyo3(signature = (data, method, settings, azimuth_data = None, field_b = 1.0, dip_deg = 60.0, drop_near_vertical = false, identify = true))]
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    method: &str,
    settings: Option<&Bound<'_, PyDict>>,
    azimuth_data: Option<&Bound<'_, PyAny>>,
    field_b: f64,
    dip_deg: f64,
    drop_near_vertical: bool,
    identify: bool,
) -> PyResult<Fit> {
    let data = stand_arg(data, "data")?;
    let az = azimuth_data
        .map(|a| stand_arg(a, "azimuth_data"))
        .transpose()?;
    let table = table_of(method, settings)?;
    let req = Request {
        table,
        tilt: &data.get().obs,
        azimuth: az.as_ref().map(|a| a.get().obs.as_slice()),
        site: Site {
            b: field_b,
            dip_deg,
            identify,
        },
        drop_near_vertical,
    };
    let plan = plan_of(req.table.clone()).map_err(Failure::into_py)?;
    let fitted = py
        .detach(|| fit_stand(&req, &plan))
        .map_err(Failure::into_py)?;
    Ok(Fit { inner: fitted })
}

/// The same fit `repeat` times in Rust (no Python between them): seconds per fit, the
/// reference of the Python call's overhead (python/bench/).
#[pyfunction]
#[pyo3(signature = (data, method, settings, repeat, identify = true))]
pub fn bench_fit(
    py: Python<'_>,
    data: &Bound<'_, PyAny>,
    method: &str,
    settings: Option<&Bound<'_, PyDict>>,
    repeat: usize,
    identify: bool,
) -> PyResult<f64> {
    let data = stand_arg(data, "data")?;
    let table = table_of(method, settings)?;
    let obs = &data.get().obs;
    let site = Site {
        b: 1.0,
        dip_deg: 60.0,
        identify,
    };
    py.detach(|| {
        let t = std::time::Instant::now();
        for _ in 0..repeat.max(1) {
            let req = Request {
                table: table.clone(),
                tilt: obs,
                azimuth: None,
                site,
                drop_near_vertical: false,
            };
            let plan = plan_of(req.table.clone())?;
            std::hint::black_box(fit_stand(&req, &plan)?);
        }
        Ok(t.elapsed().as_secs_f64() / repeat.max(1) as f64)
    })
    .map_err(Failure::into_py)
}

fn stand_arg<'py>(obj: &Bound<'py, PyAny>, name: &str) -> PyResult<Bound<'py, StandData>> {
    obj.cast::<StandData>().cloned().map_err(|_| {
        let what = if obj.cast::<Shots>().is_ok() {
            " (shots have no reference angles: calibrate them with incal.field.calibrate)"
        } else {
            ""
        };
        errors::input(format!(
            "{name}: expected incal.StandData (from incal.read_stand, incal.simulate or StandData(g=..., m=..., inc_deg=..., az_deg=...)){what}"
        ))
    })
}

/// Read a parameter file (``incal-params/2`` or 1): the native call behind ``incal.load``.
#[pyfunction]
pub fn load(path: &Bound<'_, PyAny>) -> PyResult<Fit> {
    let p = convert::path(path, "path")?;
    let file = ParamsFile::load(&p).map_err(|e| errors::input(errors::chain(&e)))?;
    Ok(Fit {
        inner: Fitted {
            file,
            label: String::new(),
            rejection: None,
        },
    })
}

fn stats<'py>(py: Python<'py>, s: &Option<calib::ErrorStats>) -> PyResult<Bound<'py, PyAny>> {
    convert::serde(py, s)
}

#[pymethods]
impl Fit {
    /// Whether every solver stage stopped on a convergence test.
    #[getter]
    fn success(&self) -> bool {
        self.inner.file.report.success()
    }

    /// Why the solver stopped, as a name (``gtol``, ``max_nfev``, ...).
    #[getter]
    fn status(&self) -> String {
        self.inner
            .file
            .report
            .termination()
            .map_or_else(String::new, |t| t.name().to_string())
    }

    /// Why the solver stopped, in words (every stage).
    #[getter]
    fn message(&self) -> String {
        self.inner.file.report.status_line()
    }

    /// (iterations, function evaluations, Jacobian evaluations) over the stages.
    #[getter]
    fn totals(&self) -> (usize, usize, usize) {
        self.inner.file.report.totals()
    }

    /// The last stage's final cost (least squares: 0.5 sum r^2 of the residuals in
    /// radians; minimax: the largest error, radians); NaN without a stage.
    #[getter]
    fn cost(&self) -> f64 {
        self.inner
            .file
            .report
            .stages
            .last()
            .map_or(f64::NAN, |s| s.final_cost)
    }

    /// The label of the method (``trr tilt symmetric``); empty for a loaded file.
    #[getter]
    fn label(&self) -> &str {
        &self.inner.label
    }

    /// ``None``, or ``(kind, text)`` with kind ``not_converged`` or ``not_determined``.
    #[getter]
    fn rejection(&self) -> Option<(&'static str, String)> {
        self.inner.rejection.clone()
    }

    /// The fitted parameters: (names, values).
    fn parameters<'py>(&self, py: Python<'py>) -> (Vec<String>, Bound<'py, PyArray1<f64>>) {
        let p = &self.inner.file.report.parameters;
        (
            p.iter().map(|(n, _)| n.clone()).collect(),
            PyArray1::from_vec(py, p.iter().map(|(_, v)| *v).collect()),
        )
    }

    /// The sensor matrices: a dict with ``kind``, ``parameterisation``, ``Kg``, ``Og``,
    /// ``Km``, ``Om`` (None for a tilt-only fit), ``temperature`` (the file's block or
    /// None); for an RBF network only ``kind``.
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        match &self.inner.file.calibration {
            Calibration::Sensor(s) => {
                d.set_item("kind", "sensor")?;
                d.set_item("parameterisation", s.parameterisation.name())?;
                d.set_item("Kg", convert::mat3_array(py, &s.acc.k)?)?;
                d.set_item("Og", convert::vec3(py, &s.acc.o))?;
                match &s.mag {
                    Some(m) => {
                        d.set_item("Km", convert::mat3_array(py, &m.k)?)?;
                        d.set_item("Om", convert::vec3(py, &m.o))?;
                    }
                    None => {
                        d.set_item("Km", py.None())?;
                        d.set_item("Om", py.None())?;
                    }
                }
                let doc = self.inner.file.to_document();
                d.set_item(
                    "temperature",
                    convert::serde(py, &doc.calibration.temperature)?,
                )?;
            }
            Calibration::Rbf(_) => d.set_item("kind", "rbf")?,
        }
        Ok(d)
    }

    /// The identifiability report as a dict (singular values, rank, condition, directions),
    /// or None.
    fn identifiability<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::serde(py, &self.inner.file.report.identifiability)
    }

    /// The parameter covariance at the optimum: ``(estimator, names, matrix, field_norm)``
    /// (``matrix`` an (n, n) array in the units of the parameters, the ``axes`` angles in
    /// radians), or None (RBF, or no covariance: the warnings say why).
    #[allow(clippy::type_complexity)]
    fn covariance<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<Option<(String, Vec<String>, Bound<'py, PyArray2<f64>>, f64)>> {
        let Some(c) = &self.inner.file.report.covariance else {
            return Ok(None);
        };
        let m = PyArray2::from_vec2(py, &c.matrix)
            .map_err(|e| errors::calibration(format!("covariance: {e}")))?;
        Ok(Some((
            c.estimator.name().into(),
            c.names.clone(),
            m,
            c.field_norm,
        )))
    }

    /// The fit report (calib's, costs in the solver's units) as a dict.
    fn report<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::serde(py, &self.inner.file.report)
    }

    /// The parameter file's text (``incal-params/2`` JSON), as ``save`` writes it.
    fn to_json(&self) -> PyResult<String> {
        self.inner
            .file
            .to_json(Path::new("<result>"))
            .map_err(|e| errors::calibration(errors::chain(&e)))
    }

    /// Write the parameter file, atomically.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = convert::path(path, "path")?;
        self.inner
            .file
            .save(&p)
            .map_err(|e| errors::input(errors::chain(&e)))
    }

    /// Corrected angles of readings: (inc_deg, az_deg or None, tf_deg or None), degrees;
    /// azimuth and toolface in [0, 360).
    fn angles<'py>(
        &self,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let readings: Vec<(nalgebra::Vector3<f64>, nalgebra::Vector3<f64>, Option<f64>)> =
            if let Ok(s) = data.cast::<StandData>() {
                s.get().rows.iter().map(|r| (r.g, r.m, r.temp_c)).collect()
            } else if let Ok(s) = data.cast::<Shots>() {
                s.get().shots.iter().map(|r| (r.g, r.m, r.temp_c)).collect()
            } else {
                return Err(errors::input(
                    "data: expected incal.StandData or incal.Shots",
                ));
            };
        let cal = &self.inner.file.calibration;
        let n = readings.len();
        let (mut inc, mut az, mut tf) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for (i, (g, m, t)) in readings.iter().enumerate() {
            let a = cal
                .angles_at(g, m, *t)
                .map_err(|e| errors::input(format!("data row {i}: {e}")))?;
            inc.push(a.inc.to_degrees());
            az.push(a.az.map_or(f64::NAN, |x| model::wrap_360_deg(x.to_degrees())));
            if let Calibration::Sensor(s) = cal {
                let (acc, _) = s
                    .sensors_at(*t, || format!("row {i}"))
                    .map_err(|e| errors::input(e.to_string()))?;
                let gc = acc
                    .correct(g, "Kg")
                    .map_err(|e| errors::calibration(e.to_string()))?;
                tf.push(model::wrap_360_deg(model::toolface(&gc).to_degrees()));
            }
        }
        let inc = PyArray1::from_vec(py, inc).into_any();
        let az = if cal.has_azimuth() {
            PyArray1::from_vec(py, az).into_any()
        } else {
            py.None().into_bound(py)
        };
        let tf = if matches!(cal, Calibration::Sensor(_)) {
            PyArray1::from_vec(py, tf).into_any()
        } else {
            py.None().into_bound(py)
        };
        PyTuple::new(py, [inc, az, tf])
    }

    /// The error statistics on stand data, as ``incal evaluate --json``: a dict with
    /// ``inclination``, ``azimuth``, ``azimuth_unwrapped`` (dicts or None), ``positions``,
    /// ``azimuth_positions``, and the signed errors ``inc_errors_deg``, ``az_errors_deg``.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        data: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let data = stand_arg(data, "data")?;
        let obs = &data.get().obs;
        let cal = &self.inner.file.calibration;
        let (az_obs, _) = calib::method::drop_near_vertical(obs);
        let ev = py
            .detach(|| cal.evaluate(obs, &az_obs))
            .map_err(|e| errors::from_calib(&e))?;
        for (what, errs, set) in [
            ("inclination", &ev.inc_errors_deg, obs),
            ("azimuth", &ev.az_errors_deg, &az_obs),
        ] {
            if let Some(i) = errs.iter().position(|e| !e.is_finite()) {
                let row = obs.iter().position(|o| *o == set[i]).unwrap_or(0);
                return Err(errors::input(format!(
                    "data row {row}: the corrected {what} is not a finite number (the reading is outside what the calibration can correct)"
                )));
            }
        }
        let d = PyDict::new(py);
        d.set_item("inclination", stats(py, &ev.inclination)?)?;
        d.set_item("azimuth", stats(py, &ev.azimuth)?)?;
        d.set_item("azimuth_unwrapped", stats(py, &ev.azimuth_unwrapped)?)?;
        d.set_item("positions", obs.len())?;
        d.set_item(
            "azimuth_positions",
            if cal.has_azimuth() { az_obs.len() } else { 0 },
        )?;
        d.set_item("inc_errors_deg", PyArray1::from_vec(py, ev.inc_errors_deg))?;
        d.set_item("az_errors_deg", PyArray1::from_vec(py, ev.az_errors_deg))?;
        Ok(d)
    }
}

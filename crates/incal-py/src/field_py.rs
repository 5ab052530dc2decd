//! Reference-free (field) calibration from shots: `incal calibrate-field` and `incal loo`
//! on arrays, with the same settings and checks.

use crate::convert;
use crate::data::Shots;
use crate::engine::interruptible;
use crate::errors;
use field::{FieldCalibration, NonLinear, Options, Stage};
use model::{BodyAxis, TemperatureOrder};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple};
use std::sync::atomic::AtomicBool;

/// The options of `incal calibrate-field` / `incal loo`, with the CLI's checks.
#[allow(clippy::too_many_arguments)]
fn options(
    stage: &str,
    nonlinear: &str,
    dip_deg: Option<f64>,
    temperature: &str,
    t0_c: Option<f64>,
    tol: Option<f64>,
    max_nfev: Option<usize>,
) -> PyResult<Options> {
    let stage: Stage = harness::shots_plan::parse_stage(stage)
        .map_err(|e| errors::input(format!("stage: {e}")))?;
    let nl = harness::shots_plan::parse_nonlinear(nonlinear)
        .map_err(|e| errors::input(format!("nonlinear: {e}")))?;
    let order: TemperatureOrder = temperature
        .parse()
        .map_err(|e| errors::input(format!("temperature: {e}")))?;
    if nl != NonLinear::Off && stage != Stage::Joint {
        return Err(errors::input(format!(
            "nonlinear={nonlinear:?} needs stage=\"joint\" (non-linear terms are fitted in the joint refinement)"
        )));
    }
    if order.is_some() && stage != Stage::Joint {
        return Err(errors::input(format!(
            "temperature={temperature:?} needs stage=\"joint\" (temperature terms are fitted in the joint refinement)"
        )));
    }
    if t0_c.is_some() && !order.is_some() {
        return Err(errors::input(
            "t0_c is the reference of temperature terms: give temperature=\"linear\" or \"quadratic\" too",
        ));
    }
    if let Some(d) = dip_deg
        && !(d.is_finite() && (-90.0..=90.0).contains(&d))
    {
        return Err(errors::input(format!(
            "dip_deg is {d}: expected degrees within [-90, 90]"
        )));
    }
    let mut o = Options::default()
        .stage(stage)
        .nonlinear(nl)
        .temperature(order)
        .t0_c(t0_c);
    o.dip_deg = dip_deg;
    if let Some(t) = tol {
        if !(t.is_finite() && t > 0.0) {
            return Err(errors::input(format!(
                "tol is {t}: expected a positive number"
            )));
        }
        o.tol = t;
    }
    if let Some(n) = max_nfev {
        if n == 0 {
            return Err(errors::input("max_nfev: must be at least 1"));
        }
        o.max_nfev = n;
    }
    Ok(o)
}

fn axis_of(s: &str) -> PyResult<BodyAxis> {
    s.parse::<BodyAxis>()
        .map_err(|e| errors::input(format!("axis: {e}")))
}

fn shots_arg<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, Shots>> {
    obj.cast::<Shots>().cloned().map_err(|_| {
        errors::input(
            "shots: expected incal.Shots (from incal.read_shots, incal.simulate_shots or Shots(g=..., m=..., group=...))",
        )
    })
}

fn field_err(e: field::Error) -> PyErr {
    // the field crate refuses data it cannot calibrate (too few shots, no spread, a group
    // of one): input errors, with its text
    errors::input(format!("field calibration: {}", errors::chain(&e)))
}

/// A field calibration (``incal.field.FieldResult`` wraps it).
#[pyclass(frozen, module = "incal._incal")]
pub struct FieldFit {
    pub cal: FieldCalibration,
    pub opts: Options,
    /// The shots it was fitted on (the parameter file's in-sample figures are theirs).
    pub shots: Vec<model::Shot>,
}

/// Calibrate shots (the native call behind ``incal.field.calibrate``); the GIL is released.
#[pyfunction]
#[pyo3(signature = (shots, axis, stage, nonlinear, dip_deg, temperature, t0_c, tol, max_nfev))]
#[allow(clippy::too_many_arguments)]
pub fn field_calibrate(
    py: Python<'_>,
    shots: &Bound<'_, PyAny>,
    axis: &str,
    stage: &str,
    nonlinear: &str,
    dip_deg: Option<f64>,
    temperature: &str,
    t0_c: Option<f64>,
    tol: Option<f64>,
    max_nfev: Option<usize>,
) -> PyResult<FieldFit> {
    let shots = shots_arg(shots)?;
    let axis = axis_of(axis)?;
    let opts = options(stage, nonlinear, dip_deg, temperature, t0_c, tol, max_nfev)?;
    let s = &shots.get().shots;
    let stop = AtomicBool::new(false);
    // `auto` is chosen inside the calibration (field::select)
    let cal = interruptible(py, &stop, || field::calibrate(s, axis, &opts))?.map_err(field_err)?;
    Ok(FieldFit {
        cal,
        opts,
        shots: s.clone(),
    })
}

fn loo_dict<'py>(py: Python<'py>, l: &field::LooReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("accuracy_deg", l.accuracy_deg)?;
    d.set_item("rms_deg", l.rms_deg)?;
    d.set_item("max_deg", l.max_deg)?;
    d.set_item(
        "index",
        PyArray1::from_vec(py, l.shots.iter().map(|s| s.index as i64).collect()),
    )?;
    d.set_item(
        "group",
        PyArray1::from_vec(py, l.shots.iter().map(|s| i64::from(s.group)).collect()),
    )?;
    d.set_item(
        "error_deg",
        PyArray1::from_vec(py, l.shots.iter().map(|s| s.error_deg).collect()),
    )?;
    d.set_item(
        "fold",
        l.shots
            .iter()
            .map(|s| match s.fold {
                field::Fold::Ok => "ok",
                field::Fold::NotConverged => "not_converged",
                field::Fold::NoReference => "no_reference",
            })
            .collect::<Vec<_>>(),
    )?;
    d.set_item("unconverged", l.unconverged)?;
    d.set_item("no_reference", l.no_reference)?;
    d.set_item("duplicates", l.duplicates.clone())?;
    d.set_item("iterations", l.iterations)?;
    d.set_item("stage", harness::shots_plan::stage_name(l.stage))?;
    d.set_item("order", l.order)?;
    d.set_item("nested", convert::serde(py, &l.nested)?)?;
    Ok(d)
}

/// Leave-one-out accuracy of shots (the native call behind ``incal.field.loo``):
/// ``incal loo``.
#[pyfunction]
#[pyo3(signature = (shots, axis, stage, nonlinear, dip_deg, temperature, t0_c, tol, max_nfev))]
#[allow(clippy::too_many_arguments)]
pub fn field_loo<'py>(
    py: Python<'py>,
    shots: &Bound<'py, PyAny>,
    axis: &str,
    stage: &str,
    nonlinear: &str,
    dip_deg: Option<f64>,
    temperature: &str,
    t0_c: Option<f64>,
    tol: Option<f64>,
    max_nfev: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let shots = shots_arg(shots)?;
    let axis = axis_of(axis)?;
    let opts = options(stage, nonlinear, dip_deg, temperature, t0_c, tol, max_nfev)?;
    let s = &shots.get().shots;
    let stop = AtomicBool::new(false);
    let l = interruptible(py, &stop, || field::loo(s, axis, &opts))?.map_err(field_err)?;
    loo_dict(py, &l)
}

#[pymethods]
impl FieldFit {
    /// The body axis the device points along (``x``, ``y`` or ``z``).
    #[getter]
    fn axis(&self) -> String {
        self.cal.axis.to_string()
    }

    /// Accelerometer K (row-major, (3, 3)), raw units per unit field.
    #[getter]
    #[allow(non_snake_case)]
    fn Kg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::mat3_array(py, &self.cal.acc.k)
    }

    /// Accelerometer offset, raw units, (3,).
    #[getter]
    #[allow(non_snake_case)]
    fn Og<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.cal.acc.o)
    }

    /// Magnetometer K in the accelerometer's body frame, (3, 3).
    #[getter]
    #[allow(non_snake_case)]
    fn Km<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::mat3_array(py, &self.cal.mag.k)
    }

    /// Magnetometer offset, raw units, (3,).
    #[getter]
    #[allow(non_snake_case)]
    fn Om<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.cal.mag.o)
    }

    /// The fitted pointing axis, a unit body-frame vector (3,).
    #[getter]
    fn pointing_axis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &self.cal.pointing_axis)
    }

    /// Angle between the fitted pointing axis and the named body axis, degrees.
    #[getter]
    fn axis_misalignment_deg(&self) -> f64 {
        self.cal.axis_misalignment_deg()
    }

    /// The dip, degrees (given or estimated).
    #[getter]
    fn dip_deg(&self) -> f64 {
        self.cal.dip_deg
    }

    /// The stage reached (``ellipsoid``, ``aligned``, ``joint``).
    #[getter]
    fn stage(&self) -> &'static str {
        harness::shots_plan::stage_name(self.cal.stage)
    }

    /// How ``nonlinear="auto"`` chose the non-linear terms (the field crate's selection
    /// report as a dict), else None.
    fn selection<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::serde(py, &self.cal.selection)
    }

    /// The groups' fitted directions: a list of (id, shots, inc_deg, az_deg).
    #[getter]
    fn groups(&self) -> Vec<(u32, usize, f64, f64)> {
        self.cal
            .groups
            .iter()
            .map(|g| (g.id, g.shots, g.inc_deg, g.az_deg))
            .collect()
    }

    /// The joint refinement's account as a dict (status, converged, iterations, nfev,
    /// initial_cost, cost, optimality, rows, params), or None before the joint stage.
    fn solve<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.cal.solve {
            None => Ok(py.None().into_bound(py)),
            Some(s) => {
                let d = PyDict::new(py);
                d.set_item("status", s.status.to_string())?;
                d.set_item("converged", s.converged)?;
                d.set_item("iterations", s.iterations)?;
                d.set_item("nfev", s.nfev)?;
                d.set_item("initial_cost", s.initial_cost)?;
                d.set_item("cost", s.cost)?;
                d.set_item("optimality", s.optimality)?;
                d.set_item("rows", s.rows)?;
                d.set_item("params", s.params)?;
                Ok(d.into_any())
            }
        }
    }

    /// Write the field parameter file (``incal-field/1``) that ``incal calibrate-field``
    /// writes for the same shots and settings, atomically.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = convert::path(path, "path")?;
        calib::field_file::save(&self.cal, &self.shots, self.opts.dip_deg.is_some(), &p)
            .map_err(|e| errors::input(errors::chain(&e)))
    }

    /// The whole calibration as a dict (serde's view of the field crate's type).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::serde(py, &self.cal)
    }

    /// Pointing angles of shots: (inc_deg, az_deg, tf_deg) arrays.
    fn angles<'py>(
        &self,
        py: Python<'py>,
        shots: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let shots = shots_arg(shots)?;
        let p = self.cal.angles(&shots.get().shots).map_err(field_err)?;
        let col =
            |f: fn(&field::Pointing) -> f64| PyArray1::from_vec(py, p.iter().map(f).collect());
        PyTuple::new(
            py,
            [col(|x| x.inc_deg), col(|x| x.az_deg), col(|x| x.tf_deg)],
        )
    }

    /// In-sample figures on shots: a dict with ``magnitude_uniformity``, ``dip_mean_deg``,
    /// ``dip_std_deg``, ``group_spread_deg``, ``group_spread_max_deg``, ``groups``.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        shots: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let shots = shots_arg(shots)?;
        let ev = field::evaluate(&self.cal, &shots.get().shots).map_err(field_err)?;
        convert::serde(py, &ev)
    }

    /// Leave-one-out accuracy of this calibration on shots (each refit starts here).
    fn loo<'py>(&self, py: Python<'py>, shots: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let shots = shots_arg(shots)?;
        let s = &shots.get().shots;
        let stop = AtomicBool::new(false);
        let l = interruptible(py, &stop, || {
            field::loo_of(s, &self.cal, self.cal.axis, &self.opts)
        })?
        .map_err(field_err)?;
        loo_dict(py, &l)
    }
}

/// A field parameter file as read (``incal.field.load``): its values, and the pointing
/// angles of raw shots by it (``incal angles-field``).
#[pyclass(frozen, module = "incal._incal")]
pub struct FieldParams {
    doc: formats::field_params::FieldDocument,
    pointer: calib::field_file::FieldPointer,
}

/// Read and check a field parameter file (``incal-field/1``).
#[pyfunction]
pub fn field_load(path: &Bound<'_, PyAny>) -> PyResult<FieldParams> {
    let p = convert::path(path, "path")?;
    let doc = formats::field_params::load(&p).map_err(|e| errors::input(errors::chain(&e)))?;
    let pointer = calib::field_file::FieldPointer::new(&doc)
        .map_err(|e| errors::input(format!("{}: {e}", p.display())))?;
    Ok(FieldParams { doc, pointer })
}

#[pymethods]
impl FieldParams {
    /// The body axis the device points along.
    #[getter]
    fn axis(&self) -> String {
        self.doc.axis.clone()
    }

    /// The stage reached.
    #[getter]
    fn stage(&self) -> String {
        serde_json::to_value(self.doc.stage)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }

    /// The dip, degrees.
    #[getter]
    fn dip_deg(&self) -> f64 {
        self.doc.dip_deg
    }

    /// Accelerometer K, (3, 3) row-major.
    #[getter]
    #[allow(non_snake_case)]
    fn Kg<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::mat3_array(
            py,
            &nalgebra::Matrix3::from_row_slice(&self.doc.acc.k_row_major),
        )
    }

    /// Accelerometer offset, (3,).
    #[getter]
    #[allow(non_snake_case)]
    fn Og<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &nalgebra::Vector3::from(self.doc.acc.o))
    }

    /// Magnetometer K, (3, 3) row-major.
    #[getter]
    #[allow(non_snake_case)]
    fn Km<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        convert::mat3_array(
            py,
            &nalgebra::Matrix3::from_row_slice(&self.doc.mag.k_row_major),
        )
    }

    /// Magnetometer offset, (3,).
    #[getter]
    #[allow(non_snake_case)]
    fn Om<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &nalgebra::Vector3::from(self.doc.mag.o))
    }

    /// The fitted pointing axis, a unit body-frame vector (3,).
    #[getter]
    fn pointing_axis<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        convert::vec3(py, &nalgebra::Vector3::from(self.doc.pointing_axis))
    }

    /// Pointing angles of shots: (inc_deg, az_deg, tf_deg) arrays.
    fn angles<'py>(
        &self,
        py: Python<'py>,
        shots: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyTuple>> {
        let shots = shots_arg(shots)?;
        let p = shots
            .get()
            .shots
            .iter()
            .enumerate()
            .map(|(i, s)| self.pointer.pointing(i, s))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| errors::input(errors::chain(&e)))?;
        let col =
            |f: fn(&field::Pointing) -> f64| PyArray1::from_vec(py, p.iter().map(f).collect());
        PyTuple::new(
            py,
            [col(|x| x.inc_deg), col(|x| x.az_deg), col(|x| x.tf_deg)],
        )
    }

    /// The whole file as a dict (its JSON).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        convert::serde(py, &self.doc)
    }
}

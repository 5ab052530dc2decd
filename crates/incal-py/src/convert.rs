//! numpy arrays in and out: every input checked (shape, dtype float64 after conversion,
//! finite), each message naming the argument and the first offending element.

use crate::errors;
use nalgebra::Vector3;
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString};

/// `obj` as a C-contiguous float64 array (numpy's conversion: lists, ints and float32 are
/// accepted), with its shape; `name` names the argument in errors.
fn float_array(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<(Vec<f64>, Vec<usize>)> {
    let py = obj.py();
    let np = py.import("numpy")?;
    let arr = np
        .call_method1("ascontiguousarray", (obj, "float64"))
        .map_err(|e| {
            errors::input(format!(
                "{name}: cannot be read as an array of float64 numbers ({e})"
            ))
        })?;
    let arr = arr
        .cast_into::<PyArrayDyn<f64>>()
        .map_err(|_| errors::input(format!("{name}: not a numpy float64 array")))?;
    let shape = arr.shape().to_vec();
    let data = arr
        .to_vec()
        .map_err(|e| errors::input(format!("{name}: {e}")))?;
    Ok((data, shape))
}

fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Readings: an array of shape (N, 3), every value finite.
pub fn readings(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<Vector3<f64>>> {
    let (data, shape) = float_array(obj, name)?;
    if shape.len() != 2 || shape[1] != 3 {
        return Err(errors::input(format!(
            "{name}: expected an array of shape (N, 3), got shape {}",
            shape_text(&shape)
        )));
    }
    if let Some(i) = data
        .iter()
        .position(|v| !v.is_finite() || v.abs() > formats::stand::MAX_READING)
    {
        return Err(errors::input(format!(
            "{name}[{}, {}] is {}: readings must be finite numbers with |value| <= 1e15",
            i / 3,
            i % 3,
            data[i]
        )));
    }
    Ok(data
        .chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect())
}

/// A column of N values (shape (N,)); with `missing`, NaN means "not recorded" (`None`),
/// otherwise every value must be finite.
pub fn column(
    obj: &Bound<'_, PyAny>,
    name: &str,
    n: usize,
    missing: bool,
) -> PyResult<Vec<Option<f64>>> {
    let (data, shape) = float_array(obj, name)?;
    if shape.len() != 1 || shape[0] != n {
        return Err(errors::input(format!(
            "{name}: expected an array of shape ({n},) (one value per reading), got shape {}",
            shape_text(&shape)
        )));
    }
    let mut out = Vec::with_capacity(n);
    for (i, &v) in data.iter().enumerate() {
        if v.is_nan() && missing {
            out.push(None);
        } else if v.is_finite() {
            out.push(Some(v));
        } else {
            return Err(errors::input(format!(
                "{name}[{i}] is {v}: {}",
                if missing {
                    "values must be finite (NaN marks a missing value)"
                } else {
                    "values must be finite"
                }
            )));
        }
    }
    Ok(out)
}

/// Readings as an (N, 3) array.
pub fn vec3_array<'py>(
    py: Python<'py>,
    v: impl ExactSizeIterator<Item = Vector3<f64>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let n = v.len();
    let mut flat = Vec::with_capacity(3 * n);
    for x in v {
        flat.extend_from_slice(&[x.x, x.y, x.z]);
    }
    PyArray1::from_vec(py, flat).reshape([n, 3])
}

/// A 3x3 matrix as a row-major (3, 3) array.
pub fn mat3_array<'py>(
    py: Python<'py>,
    k: &nalgebra::Matrix3<f64>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let mut flat = Vec::with_capacity(9);
    for i in 0..3 {
        for j in 0..3 {
            flat.push(k[(i, j)]);
        }
    }
    PyArray1::from_vec(py, flat).reshape([3, 3])
}

/// A 3-vector as a (3,) array.
pub fn vec3<'py>(py: Python<'py>, v: &Vector3<f64>) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, vec![v.x, v.y, v.z])
}

/// A column with missing values as NaN.
pub fn opt_array<'py>(
    py: Python<'py>,
    v: impl Iterator<Item = Option<f64>>,
) -> Bound<'py, PyArray1<f64>> {
    PyArray1::from_vec(py, v.map(|x| x.unwrap_or(f64::NAN)).collect())
}

/// A JSON value as Python objects (dicts, lists, floats, ints, str, None).
pub fn json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => match (n.as_i64(), n.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => PyFloat::new(py, n.as_f64().unwrap_or(f64::NAN)).into_any(),
        },
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(json(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A serde value as Python objects, through JSON.
pub fn serde<'py>(py: Python<'py>, v: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let j = serde_json::to_value(v).map_err(|e| errors::calibration(e.to_string()))?;
    json(py, &j)
}

/// Python settings (`**settings`) as the keys of a `[[methods]]` table: bool, int, float,
/// str, lists and dicts of them.
pub fn toml_value(obj: &Bound<'_, PyAny>, key: &str) -> PyResult<toml::Value> {
    // casts first: a failed cast costs nothing, a failed extract builds an exception
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_cow()?.into_owned()));
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(toml::Value::Boolean(b.is_true()));
    }
    if let Ok(i) = obj.cast::<PyInt>() {
        return Ok(toml::Value::Integer(i.extract::<i64>()?));
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return Ok(toml::Value::Float(f.value()));
    }
    if obj.hasattr("__index__")? && !obj.hasattr("__len__")? {
        // numpy integers
        return Ok(toml::Value::Integer(obj.extract::<i64>()?));
    }
    if let Ok(f) = obj.extract::<f64>() {
        // numpy floats and other numbers
        return Ok(toml::Value::Float(f));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, v) in d.iter() {
            let k: String = k.extract()?;
            let sub = format!("{key}.{k}");
            t.insert(k, toml_value(&v, &sub)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(it) = obj.try_iter() {
        let mut a = Vec::new();
        for x in it {
            a.push(toml_value(&x?, key)?);
        }
        return Ok(toml::Value::Array(a));
    }
    Err(errors::input(format!(
        "setting `{key}`: {} is not a number, string, bool, list or dict",
        obj.repr().map_or_else(|_| "?".into(), |r| r.to_string())
    )))
}

/// `None` or a path-like object as a path (`os.fspath`).
pub fn path(obj: &Bound<'_, PyAny>, name: &str) -> PyResult<std::path::PathBuf> {
    let os = obj.py().import("os")?;
    let p = os
        .call_method1("fspath", (obj,))
        .map_err(|_| errors::input(format!("{name}: expected a path (str or os.PathLike)")))?;
    let s: String = p
        .extract()
        .map_err(|_| errors::input(format!("{name}: expected a str path")))?;
    Ok(s.into())
}

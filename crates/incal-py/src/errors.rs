//! incal's errors as the Python exceptions of `incal._errors` (defined in Python, so they
//! can subclass both `incal.IncalError` and `ValueError` / `RuntimeError`), carrying the
//! same text as the CLI.

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyType;

/// The exception class `name` of `incal._errors`, or `None` when the package is not
/// importable (the extension loaded on its own).
fn class<'py>(py: Python<'py>, name: &str) -> Option<Bound<'py, PyType>> {
    let module = py.import("incal._errors").ok()?;
    module.getattr(name).ok()?.cast_into::<PyType>().ok()
}

fn raise(name: &str, msg: String, fallback_input: bool) -> PyErr {
    Python::attach(|py| match class(py, name) {
        Some(t) => PyErr::from_type(t, msg),
        None if fallback_input => PyValueError::new_err(msg),
        None => PyRuntimeError::new_err(msg),
    })
}

/// `incal.InputError` (a `ValueError`): bad arguments, arrays, settings or files.
pub fn input(msg: impl Into<String>) -> PyErr {
    raise("InputError", msg.into(), true)
}

/// `incal.CalibrationError` (a `RuntimeError`): a computation that failed on valid input.
pub fn calibration(msg: impl Into<String>) -> PyErr {
    raise("CalibrationError", msg.into(), false)
}

/// A calib error: problems of the data or settings are input errors, solver and linear
/// algebra failures are calibration errors. The text is the error chain the CLI prints.
pub fn from_calib(e: &calib::Error) -> PyErr {
    use calib::Error as E;
    match e {
        E::TooFewPositions { .. }
        | E::MissingData { .. }
        | E::NonFiniteData { .. }
        | E::NearVertical { .. }
        | E::Invalid(_) => input(e.to_string()),
        _ => calibration(e.to_string()),
    }
}

/// A harness error: a plan that does not validate, a file that does not read or a
/// simulator setting out of range are input errors; the rest (writing, plotting) are
/// calibration errors.
pub fn from_harness(e: &harness::Error) -> PyErr {
    use harness::Error as E;
    match e {
        E::Io { .. }
        | E::Parse { .. }
        | E::Invalid { .. }
        | E::Simulator { .. }
        | E::Resume { .. } => input(chain(e)),
        _ => calibration(chain(e)),
    }
}

/// `{:#}` of anyhow: the error and its sources, joined by `: `.
pub fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut src = e.source();
    while let Some(c) = src {
        let t = c.to_string();
        if !s.contains(&t) {
            s.push_str(": ");
            s.push_str(&t);
        }
        src = c.source();
    }
    s
}

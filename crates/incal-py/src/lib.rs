#![doc = include_str!("../README.md")]

mod convert;
mod data;
mod engine;
mod errors;
mod field_py;
mod fit;

use pyo3::prelude::*;

/// The native part of the `incal` Python package (import `incal`, not this).
#[pymodule]
fn _incal(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<data::StandData>()?;
    m.add_class::<data::Shots>()?;
    m.add_class::<fit::Fit>()?;
    m.add_class::<field_py::FieldFit>()?;
    m.add_class::<field_py::FieldParams>()?;
    m.add_function(wrap_pyfunction!(data::read_stand, m)?)?;
    m.add_function(wrap_pyfunction!(data::read_shots, m)?)?;
    m.add_function(wrap_pyfunction!(fit::calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(fit::bench_fit, m)?)?;
    m.add_function(wrap_pyfunction!(fit::load, m)?)?;
    m.add_function(wrap_pyfunction!(engine::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(engine::simulate_shots, m)?)?;
    m.add_function(wrap_pyfunction!(engine::run, m)?)?;
    m.add_function(wrap_pyfunction!(engine::bound, m)?)?;
    m.add_function(wrap_pyfunction!(engine::survey, m)?)?;
    m.add_function(wrap_pyfunction!(field_py::field_calibrate, m)?)?;
    m.add_function(wrap_pyfunction!(field_py::field_loo, m)?)?;
    m.add_function(wrap_pyfunction!(field_py::field_load, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}

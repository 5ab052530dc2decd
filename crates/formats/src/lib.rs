#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod atomic;
pub mod error;
pub mod field_params;
pub mod params;
pub mod shots;
pub mod stand;
mod table;
pub mod tags;
pub mod units;

pub use error::{CsvError, DocError, Error, OutputError, ParamsError, Result};
pub use params::Temperature;
pub use table::fmt_f64;
pub use units::{AccUnit, Units};

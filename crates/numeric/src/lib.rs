#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod bounds;
mod dense;
mod fd;
mod trig;

pub use bounds::Bounds;
pub use dense::{axpy, dot};
pub use fd::{FdWork, Scheme, jacobian};
pub use trig::sin_cos;

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod angles;
pub mod error;
pub mod fisher;
pub mod fit;
pub mod param;
pub mod stand;

pub use angles::{AngleBound, Expected, Unbounded, elliptic_e, mean_norm_2d};
pub use error::{Error, Result};
pub use fisher::{Fisher, NotOrthogonal, Toolface, fisher};
pub use fit::{fit_probe, fit_sensor, residual_sigma, vector_fit, vector_fit_symmetric};
pub use stand::{Readings, Stand, attitude_of, reference_vectors};

use model::{Attitude, Parameterisation, ProbeErrors};

/// The workspace's dot product (fixed summation order, so results are reproducible).
pub(crate) use numeric::dot;

/// The bound of one stand propagated to the angles of the test attitudes:
/// [`fisher()`] then [`Fisher::angle_bound`].
pub fn bound(
    stand: &Stand,
    truth: &ProbeErrors,
    param: Parameterisation,
    toolface: Toolface,
    dip_free: bool,
    test: &[Attitude],
) -> Result<AngleBound> {
    fisher(stand, truth, param, toolface, dip_free)?.angle_bound(test)
}

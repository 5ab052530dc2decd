#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod align;
mod calibration;
pub mod ellipsoid;
pub mod error;
mod evaluate;
pub mod frame;
mod joint;
pub mod select;
pub mod terms;

pub use calibration::{
    CAUCHY_C, FieldCalibration, FitLoss, GroupDirection, MIN_FIELD_ANGLE_DEG, NonLinear, Options,
    SensorNoise, SolveSummary, Stage, Start, refine_from,
};
pub use error::{Error, Result};
pub use evaluate::{
    Evaluation, Fold, GroupSpread, LooReport, LooShot, duplicates, evaluate, loo, loo_of,
};
pub use frame::{Pointing, World};
use model::{BodyAxis, Shot};
pub use select::{
    CandidateScore, NestedFold, NestedLoo, SelectionReport, calibrate_candidate, effective_df,
    held_out_error, nested_loo, noise_sigma, one_step_loo, select,
};
pub use terms::{Basis, Candidate, Family, SensorTerms, TermsSpec};

/// The joint problem's Jacobian at a solution, with named columns, for an identifiability
/// analysis (singular values, null directions by name).
///
/// The parameters act on raw readings centred and scaled per sensor (`raw_scale`): every
/// parameter is of order one, so the columns are comparable as they are.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NamedJacobian {
    /// Residual rows `m`.
    pub rows: usize,
    /// Parameter columns `n`.
    pub cols: usize,
    /// Row-major `m x n`.
    pub values: Vec<f64>,
    /// The residuals at the solution, weighted as in the fit (per shot `|g| - 1`, `|m| - 1`,
    /// the dip residual; per grouped shot the three components of the chord `w - d_k`).
    pub residuals: Vec<f64>,
    /// One name per column (e.g. `Ag_xy`, `Om_z`, `axis_rot_z`, `dip`, `group0_t1`).
    pub names: Vec<String>,
    /// The parameter vector.
    pub x: Vec<f64>,
    /// The scale of the raw readings of each sensor (accelerometer, magnetometer): an offset
    /// parameter of 1 is this many raw units.
    pub raw_scale: [f64; 2],
}

/// Calibrate a device from reference-free shots: free shots in spread-out directions and
/// same-direction groups rolled about the pointing axis `axis`.
pub fn calibrate(shots: &[Shot], axis: BodyAxis, opts: &Options) -> Result<FieldCalibration> {
    opts.check()?;
    let order = match opts.nonlinear {
        NonLinear::Off => 0,
        NonLinear::Order(k) => k,
        NonLinear::Auto { .. } => return select::select(shots, axis, opts),
    };
    let prep = calibration::prepare(shots, opts.stage != Stage::Ellipsoid)?;
    let order = if opts.stage == Stage::Joint { order } else { 0 };
    calibration::calibrate_prepared(&prep, axis, opts, calibration::odd_spec(order, axis))
}

/// As [`calibrate`], for shots that may have no same-direction groups, e.g. the positions
/// of a calibration stand that never repeats a direction. Groups present are used as by
/// [`calibrate`]; without any, the pointing axis is the named axis of the accelerometer's
/// symmetric frame at every stage (its two tilts have no information: the joint refinement
/// leaves them at their start, and the identifiability report names them), and the joint
/// refinement fits the magnitudes and the dip alone. Non-linear terms chosen by
/// leave-one-out need groups (the choice is scored on them).
pub fn calibrate_ungrouped(
    shots: &[Shot],
    axis: BodyAxis,
    opts: &Options,
) -> Result<FieldCalibration> {
    if shots.iter().any(|s| s.group.is_some()) {
        return calibrate(shots, axis, opts);
    }
    opts.check()?;
    let order = match opts.nonlinear {
        NonLinear::Off => 0,
        NonLinear::Order(k) => k,
        NonLinear::Auto { .. } => return Err(Error::NoGroups { shots: shots.len() }),
    };
    let prep = calibration::prepare(shots, false)?;
    let order = if opts.stage == Stage::Joint { order } else { 0 };
    calibration::calibrate_prepared(&prep, axis, opts, calibration::odd_spec(order, axis))
}

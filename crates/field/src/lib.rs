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
    Evaluation, Fold, GroupSpread, LooReport, LooShot, duplicates, evaluate, loo_of,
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

/// Leave-one-out accuracy: for each grouped shot, calibrate on all the other shots, and
/// take the angle between the held-out shot's pointing direction and the mean direction of
/// the rest of its group (same calibration); the accuracy is the mean over grouped shots.
///
/// At the joint stage each refit starts from the full-data solution (the same estimator
/// on the reduced data, found from a start inside its basin); the earlier stages are
/// closed-form and are recomputed from scratch. With `NonLinear::Auto` it is the nested
/// leave-one-out ([`crate::nested_loo`]): each fold calibrates its training shots from
/// scratch, choosing its terms from them alone.
pub fn loo(shots: &[Shot], axis: BodyAxis, opts: &Options) -> Result<LooReport> {
    if let NonLinear::Auto { .. } = opts.nonlinear {
        let n = select::nested_loo(shots, axis, opts)?;
        let count = |f: evaluate::Fold| n.per_fold.iter().filter(|p| p.fold == f).count();
        return Ok(LooReport {
            accuracy_deg: n.mean_deg,
            rms_deg: n.rms_deg,
            max_deg: n.max_deg,
            shots: n
                .per_fold
                .iter()
                .map(|f| LooShot {
                    index: f.index,
                    group: f.group,
                    error_deg: f.error_deg,
                    fold: f.fold,
                    duplicates: f.duplicates.clone(),
                })
                .collect(),
            unconverged: count(evaluate::Fold::NotConverged),
            no_reference: count(evaluate::Fold::NoReference),
            duplicates: evaluate::duplicates(shots),
            iterations: 0,
            stage: Stage::Joint,
            order: 0,
            nested: Some(n),
        });
    }
    let cal = calibrate(shots, axis, opts)?;
    loo_of(shots, &cal, axis, opts)
}

//! Errors of the field calibration: one variant per cause, each saying what was found and
//! what is needed.

use thiserror::Error;

/// Result of this crate.
pub type Result<T> = std::result::Result<T, Error>;

/// What can go wrong in a field calibration.
#[derive(Debug, Error)]
pub enum Error {
    /// Fewer shots than the calibration has to determine.
    #[error("too few shots: found {found}, need at least {needed} ({why})")]
    TooFewShots {
        /// Shots given.
        found: usize,
        /// Shots needed.
        needed: usize,
        /// What needs them.
        why: &'static str,
    },
    /// No shot belongs to a same-direction group.
    #[error(
        "no same-direction groups: all {shots} shots are free (group -1); the pointing axis \
         needs at least one group of 3 or more shots aimed at one target while the device is \
         rolled about its pointing axis"
    )]
    NoGroups {
        /// Shots given.
        shots: usize,
    },
    /// A group with fewer than 3 shots.
    #[error(
        "group {group} has {found} shot(s), need at least 3 (a held-out shot is compared \
         with the mean of at least 2 others)"
    )]
    SmallGroup {
        /// The group id.
        group: u32,
        /// Its number of shots.
        found: usize,
    },
    /// A shot with a non-finite reading.
    #[error("shot {} (1-based, in the order given): {sensor} reading {value} is not finite", .index + 1)]
    NonFinite {
        /// Index of the shot in the input.
        index: usize,
        /// `accelerometer` or `magnetometer`.
        sensor: &'static str,
        /// The offending component.
        value: f64,
    },
    /// The shots of one sensor lie (nearly) in one plane: the ellipsoid is undetermined
    /// across it.
    #[error(
        "all shots lie in one plane for the {sensor}: the spread across the plane is {ratio:.3} \
         of the spread along it, need at least {needed:.3}; take shots in directions spread \
         over the sphere (pointing up, down and level, rolled)"
    )]
    Planar {
        /// `accelerometer` or `magnetometer`.
        sensor: &'static str,
        /// Smallest over largest principal standard deviation of the readings.
        ratio: f64,
        /// The smallest accepted ratio.
        needed: f64,
    },
    /// The readings of one sensor do not determine an ellipsoid (several quadrics fit).
    #[error(
        "the {sensor} readings do not determine an ellipsoid: two quadrics fit them almost \
         equally well (second-smallest relative singular value {ratio:.2e}, need above \
         {needed:.0e}); take shots in directions spread over the sphere"
    )]
    EllipsoidUndetermined {
        /// `accelerometer` or `magnetometer`.
        sensor: &'static str,
        /// Second-smallest over largest singular value of the normalised design matrix.
        ratio: f64,
        /// The smallest accepted ratio.
        needed: f64,
    },
    /// The best-fitting quadric is not an ellipsoid.
    #[error(
        "the {sensor} readings fit no ellipsoid (the best quadric has eigenvalues {eigenvalues:?}, \
         all must be positive): the readings are not those of a fixed field seen in many \
         directions"
    )]
    NotAnEllipsoid {
        /// `accelerometer` or `magnetometer`.
        sensor: &'static str,
        /// Eigenvalues of the quadric's matrix, normalised.
        eigenvalues: [f64; 3],
    },
    /// The calibrated gravity and magnetic field are nearly parallel: no heading.
    #[error(
        "the fields are nearly parallel: the angle between calibrated gravity and magnetic \
         field is {angle_deg:.2} deg, need at least {needed_deg:.0} deg (no horizontal field, \
         no heading; near a magnetic pole or a strong interference)"
    )]
    FieldsParallel {
        /// The angle found (median over shots), degrees.
        angle_deg: f64,
        /// The smallest accepted angle, degrees.
        needed_deg: f64,
    },
    /// One shot's calibrated fields are parallel: its azimuth is undefined.
    #[error(
        "shot {} (1-based): calibrated gravity and magnetic field are parallel (angle \
         {angle_deg:.3} deg): its azimuth is undefined",
        .index + 1
    )]
    ShotFieldsParallel {
        /// Index of the shot (0 for a single reading).
        index: usize,
        /// The angle, degrees.
        angle_deg: f64,
    },
    /// The dip constraint does not determine the rotation between the sensors.
    #[error(
        "the shots do not determine the rotation between accelerometer and magnetometer \
         (relative singular value {ratio:.2e}, need above {needed:.0e}): take shots in more \
         varied attitudes"
    )]
    AlignmentUndetermined {
        /// Second-smallest over largest singular value of the dip design matrix.
        ratio: f64,
        /// The smallest accepted ratio.
        needed: f64,
    },
    /// The groups do not determine the pointing axis (the shots of a group are not rolled
    /// about it).
    #[error(
        "the groups do not determine the pointing axis (relative eigenvalue {ratio:.2e}, need \
         above {needed:.0e}): roll the device about its pointing axis between the shots of a \
         group (e.g. 8 shots 45 deg apart)"
    )]
    AxisUndetermined {
        /// Second-smallest over largest eigenvalue of the group-spread matrix.
        ratio: f64,
        /// The smallest accepted ratio.
        needed: f64,
    },
    /// The pointing axis found is more than 45 deg from the named body axis.
    #[error(
        "the pointing axis found is {angle_deg:.1} deg from the body {axis} axis (at most 45 deg \
         expected): is the pointing axis the right one?"
    )]
    AxisFar {
        /// The named body axis.
        axis: model::BodyAxis,
        /// The angle found, degrees.
        angle_deg: f64,
    },
    /// The fitted correction matrix of a sensor is singular (the fit diverged).
    #[error(
        "the fitted {sensor} correction is singular: the shots do not determine its \
         calibration (take shots in directions spread over the sphere)"
    )]
    SingularCalibration {
        /// `accelerometer` or `magnetometer`.
        sensor: &'static str,
    },
    /// A known dip outside (-90, 90) degrees.
    #[error("known dip {0} deg is outside (-90, 90) deg")]
    Dip(f64),
    /// A non-linear order above 2.
    #[error("non-linear order {0} is not supported: use 0 (off), 1 (cubic) or 2 (cubic + quintic)")]
    NonLinearOrder(usize),
    /// A held-out shot that is not a grouped shot of the set.
    #[error(
        "shot {index} of {shots} is not a grouped shot: a held-out error compares a shot of a \
         same-direction group with the rest of its group"
    )]
    NotGrouped {
        /// The index asked for.
        index: usize,
        /// Shots in the set.
        shots: usize,
    },
    /// A one-step leave-one-out or a selection asked of a calibration without the joint
    /// refinement (or of other shots than its own).
    #[error(
        "a one-step leave-one-out needs a joint-stage calibration and the shots it was \
         fitted on"
    )]
    NotJoint,
    /// Every shot of a group is an exact copy of the held-out one: the leave-one-out has
    /// nothing to compare it with.
    #[error(
        "group {group}: shot {index} and every other shot of its group are identical readings (exact duplicates): the leave-one-out has no other shot of the group to compare it with; remove the duplicates or take the group's shots again, rolled"
    )]
    DuplicateGroup {
        /// The group id.
        group: u32,
        /// The held-out shot.
        index: usize,
    },
    /// No fold of a leave-one-out could be scored (every refit failed to converge, or
    /// every held-out shot's group is copies of it).
    #[error(
        "none of the {folds} leave-one-out folds could be scored ({unconverged} refit(s) did not converge, {no_reference} held-out shot(s) had only copies of themselves in their group): no accuracy can be given"
    )]
    NoScoredFold {
        /// Folds (grouped shots).
        folds: usize,
        /// Folds whose refit did not converge.
        unconverged: usize,
        /// Folds without another distinct shot in the group.
        no_reference: usize,
    },
    /// A non-linear candidate that cannot be fitted (a prior size that is not positive, a
    /// basis outside the supported sizes).
    #[error(
        "non-linear candidate {0} cannot be fitted: tau must be positive and finite, odd \
         orders 1-2, Gaussian centres 1-9"
    )]
    Candidate(String),
    /// A temperature fit, or a calibration with temperature terms, given a shot without a
    /// temperature.
    #[error(
        "shot {} (1-based) has no temperature (temp_c): a calibration with {order} temperature \
         terms needs the temperature of every shot",
        .index + 1
    )]
    MissingTemperature {
        /// Index of the shot in the input.
        index: usize,
        /// The calibration's temperature order.
        order: model::TemperatureOrder,
    },
    /// A shot with a non-finite temperature.
    #[error("shot {} (1-based): temperature {value} degC is not finite", .index + 1)]
    NonFiniteTemperature {
        /// Index of the shot in the input.
        index: usize,
        /// The temperature.
        value: f64,
    },
    /// A temperature fit whose shots have too few distinct temperatures.
    #[error(
        "a {order} temperature fit needs shots at {needed} or more distinct temperatures, \
         found {}: {}; the temperature terms are not determined (take shots across the \
         temperature range, or fit without temperature terms)",
        found.len(), temperature_list(found)
    )]
    TooFewTemperatures {
        /// The order asked for.
        order: model::TemperatureOrder,
        /// Distinct temperatures it needs.
        needed: usize,
        /// The distinct temperatures found, degC, ascending.
        found: Vec<f64>,
    },
    /// Temperature terms asked for at a stage that has no joint refinement.
    #[error(
        "{order} temperature terms are fitted in the joint refinement only: use the joint stage \
         or no temperature terms"
    )]
    TemperatureStage {
        /// The order asked for.
        order: model::TemperatureOrder,
    },
    /// A reference temperature outside [-273.15, 1000] degC.
    #[error("reference temperature T0 = {0} degC is outside [-273.15, 1000] degC")]
    ReferenceTemperature(f64),
    /// The solver failed.
    #[error("{stage}: {cause}")]
    Solver {
        /// Which stage.
        stage: &'static str,
        /// The solver's error (in the message, not a separate source: printed once).
        cause: trr::Error,
    },
    /// The error model failed (a singular sensitivity matrix).
    #[error(transparent)]
    Model(#[from] model::Error),
}

/// `25 degC, 80 degC`, the first 8 of a list.
fn temperature_list(t: &[f64]) -> String {
    let mut v: Vec<String> = t.iter().take(8).map(|x| format!("{x} degC")).collect();
    if t.len() > 8 {
        v.push(format!("... ({} more)", t.len() - 8));
    }
    v.join(", ")
}

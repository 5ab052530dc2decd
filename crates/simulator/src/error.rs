//! Errors of the simulator: every one names the configuration key it is about.

/// What can go wrong when validating a [`Scenario`](crate::Scenario) or simulating a stand.
///
/// `key` is the full TOML path of the offending setting, e.g. `scenario.noise.sigma_g`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A number that must be finite is NaN or infinite.
    #[error("{key} must be finite, got {value}")]
    NonFinite {
        /// Setting.
        key: String,
        /// Offending value.
        value: f64,
    },
    /// A number that must be non-negative is negative.
    #[error("{key} must be >= 0, got {value}")]
    Negative {
        /// Setting.
        key: String,
        /// Offending value.
        value: f64,
    },
    /// A number that must be strictly positive is not.
    #[error("{key} must be > 0, got {value}")]
    NotPositive {
        /// Setting.
        key: String,
        /// Offending value.
        value: f64,
    },
    /// A number outside its admissible interval.
    #[error("{key} must lie within [{lo}, {hi}], got {value}")]
    OutOfRange {
        /// Setting.
        key: String,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
        /// Offending value.
        value: f64,
    },
    /// An interval `[lo, hi]` not inside its admissible interval.
    #[error("{key} must lie within [{lo}, {hi}]{why}, got [{got_lo}, {got_hi}]")]
    RangeOutside {
        /// Setting.
        key: String,
        /// Lower admissible bound.
        lo: f64,
        /// Upper admissible bound.
        hi: f64,
        /// Why these bounds (empty or starting with a space).
        why: &'static str,
        /// Given lower end.
        got_lo: f64,
        /// Given upper end.
        got_hi: f64,
    },
    /// An interval with `lo > hi`.
    #[error("{key} must have lo <= hi, got [{got_lo}, {got_hi}]")]
    Reversed {
        /// Setting.
        key: String,
        /// Given lower end.
        got_lo: f64,
        /// Given upper end.
        got_hi: f64,
    },
    /// A count that must be at least one.
    #[error("{key} must be >= 1, got {value}")]
    ZeroCount {
        /// Setting.
        key: String,
        /// Offending value.
        value: usize,
    },
    /// ADC resolution outside what double precision can represent.
    #[error("{key} must lie within [{lo}, {hi}], got {value}")]
    Bits {
        /// Setting.
        key: String,
        /// Smallest admissible.
        lo: u32,
        /// Largest admissible.
        hi: u32,
        /// Offending value.
        value: u32,
    },
    /// A true sensitivity matrix that cannot be inverted (the correction eqs 17/18 need it).
    #[error("{key} must be invertible: {cause}")]
    Singular {
        /// Setting.
        key: String,
        /// The model's diagnosis (in the message, not a separate source: printed once).
        cause: model::Error,
    },
    /// A temperature scale drift that makes a sensor's scale non-positive inside the range.
    #[error(
        "{key} = {value} ppm/degC makes the scale factor 1 + s (T - Tref) = {factor:.4} <= 0 at T = {temp_c} degC inside scenario.temperature.range_c"
    )]
    ScaleDriftSign {
        /// Setting.
        key: String,
        /// Offending drift, ppm/degC.
        value: f64,
        /// The resulting factor.
        factor: f64,
        /// Where.
        temp_c: f64,
    },
    /// A fixed stand scheme with vertical positions used for the azimuth set.
    #[error(
        "{key} = \"{scheme}\" has vertical positions (INC 0 or 180 deg) where the azimuth is undefined (azimuth positions keep INC > 9 deg); use \"twelve\" or \"random\""
    )]
    VerticalAzimuthScheme {
        /// Setting.
        key: String,
        /// Scheme name.
        scheme: &'static str,
    },
    /// A dip of +-90 deg: the field is vertical, so it has no horizontal part and no
    /// azimuth exists.
    #[error(
        "{key} = {value}: a vertical field (|dip| = 90 deg) has no horizontal component, so there is no azimuth to calibrate or measure; expected |dip| < 90"
    )]
    VerticalField {
        /// Setting.
        key: String,
        /// Offending dip, degrees.
        value: f64,
    },
    /// A shots pattern without a single shot.
    #[error(
        "shots must contain at least one shot: free + groups * per_group = 0 (the default is 8 free shots and 2 groups of 8)"
    )]
    NoShots,
    /// Sensor errors handed to the simulator directly (not from a scenario) are unusable.
    #[error("true sensor errors: {0}")]
    TrueErrors(model::Error),
}

/// Result with the simulator's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

//! Errors of the bound and of the vector fit.

/// What can go wrong computing a bound or a vector fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// A stand without positions.
    #[error("the stand has no positions: the bound needs at least one")]
    NoPositions,
    /// No test positions to propagate the bound to.
    #[error("no test positions: the angle bound is a mean over at least one test attitude")]
    NoTestPositions,
    /// A noise level that is not a positive finite number.
    #[error(
        "{what} must be a positive finite noise standard deviation, got {value} (zero noise would make the information infinite)"
    )]
    BadSigma {
        /// `sigma_g`, `sigma_m` or a reference-angle sigma.
        what: &'static str,
        /// The value given.
        value: f64,
    },
    /// A non-finite number in an input.
    #[error("{what} is not finite ({value})")]
    NonFinite {
        /// What it is.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// The vector fit needs the toolface of every position.
    #[error(
        "position {} (1-based) has no recorded toolface: the vector calibration needs the full attitude (INC, AZ and TF) of every stand position (record `tf_deg`, or use an angle method)",
        .position + 1
    )]
    ToolfaceMissing {
        /// Index of the position (0-based).
        position: usize,
    },
    /// Readings and reference vectors of different lengths.
    #[error("{readings} readings for {vectors} reference vectors: they must pair up one to one")]
    LengthMismatch {
        /// Number of readings.
        readings: usize,
        /// Number of reference vectors.
        vectors: usize,
    },
    /// Fewer positions than the fit has unknowns per output.
    #[error("the {param} vector fit of {sensor} needs at least {needed} positions, got {got}")]
    TooFewPositions {
        /// Sensor (`Kg` or `Km`).
        sensor: &'static str,
        /// Parameterisation name.
        param: &'static str,
        /// Minimum number of positions.
        needed: usize,
        /// Positions given.
        got: usize,
    },
    /// The positions do not determine every parameter.
    #[error("the vector fit of {sensor} is rank deficient: {detail}")]
    RankDeficient {
        /// Sensor (`Kg` or `Km`).
        sensor: &'static str,
        /// Which combination the positions leave undetermined.
        detail: String,
    },
    /// The true errors cannot be written in the requested parameterisation.
    #[error(
        "the true {sensor} errors are not representable in the {param} parameterisation: {source}"
    )]
    NotRepresentable {
        /// `Kg` or `Km`.
        sensor: &'static str,
        /// Parameterisation name.
        param: &'static str,
        /// The model's reason.
        source: model::Error,
    },
    /// An error of the sensor model (e.g. a singular K).
    #[error(transparent)]
    Model(#[from] model::Error),
}

/// Result with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

//! Errors of the survey crate: every message names the file, line or key at fault.

use std::path::PathBuf;

/// What can go wrong reading a well, a site, a tool model or a calibration, or computing
/// position uncertainty.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A trajectory file is malformed (bad header, non-number, out-of-range value).
    #[error("{file}, line {line}: {message}")]
    Trajectory {
        /// The file (or `<string>`).
        file: String,
        /// 1-based line number (the header is line 1).
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A trajectory given in code is invalid (MD not increasing, angle out of range).
    #[error("station {index}: {message}")]
    Station {
        /// 0-based station index.
        index: usize,
        /// What is wrong.
        message: String,
    },
    /// A trajectory needs at least two stations.
    #[error("a trajectory needs at least two stations, got {0}")]
    TooFewStations(usize),
    /// A site file is malformed: missing or unknown key, bad value.
    #[error("{file}: {message}")]
    Site {
        /// The file (or `<string>`).
        file: String,
        /// What is wrong, naming the key.
        message: String,
    },
    /// A tool model file is malformed: unknown weighting function, propagation or unit.
    #[error("{file}: {message}")]
    ToolModel {
        /// The file (or `<string>`).
        file: String,
        /// What is wrong, naming the source and key.
        message: String,
    },
    /// A calibration (parameter layout, nominal values, covariance) is invalid.
    #[error("calibration: {0}")]
    Calibration(String),
    /// The calibration covariance is singular or not positive definite.
    #[error(
        "calibration: the parameter covariance is singular or not positive definite (Cholesky pivot {pivot} = {value:.3e} at parameter {name})"
    )]
    SingularCovariance {
        /// 0-based pivot index.
        pivot: usize,
        /// Its parameter name.
        name: String,
        /// The pivot value.
        value: f64,
    },
    /// The calibration covariance has a negative eigenvalue: not a covariance.
    #[error(
        "calibration: the parameter covariance is not positive semi-definite (eigenvalue {value:.3e} along {direction})"
    )]
    NotSemiDefinite {
        /// The eigenvalue.
        value: f64,
        /// The two largest components of its eigenvector, by parameter name.
        direction: String,
    },
    /// An MD outside the trajectory.
    #[error("MD {md} is outside the trajectory ({first} to {last})")]
    MdOutOfRange {
        /// The requested MD.
        md: f64,
        /// First MD.
        first: f64,
        /// Last MD.
        last: f64,
    },
    /// An invalid option value (e.g. `--sigma`).
    #[error("{0}")]
    Invalid(String),
    /// A confidence level outside (0, 1).
    #[error("confidence {0} is not in (0, 1)")]
    Confidence(f64),
    /// The sensor model refused the calibration's parameters.
    #[error("calibration: {0}")]
    Model(#[from] model::Error),
    /// A CSV write failed.
    #[error("{path}: {source}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The CSV error.
        source: csv::Error,
    },
}

/// Result with the survey crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

//! Errors of the calibration methods.

/// What can go wrong before, during or after a fit.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Fewer residuals than free parameters: the fit is underdetermined.
    #[error(
        "{objective} fit with the {param} parameterisation has {params} free parameters but only {residuals} residuals ({detail}): add positions"
    )]
    TooFewPositions {
        /// Objective name.
        objective: String,
        /// Parameterisation name.
        param: String,
        /// Free parameters.
        params: usize,
        /// Residual count.
        residuals: usize,
        /// Which sets contributed.
        detail: String,
    },
    /// A required set of positions is empty.
    #[error("the {objective} objective needs {what}, but there are none")]
    MissingData {
        /// Objective name.
        objective: String,
        /// What is missing.
        what: String,
    },
    /// A non-finite number in the data.
    #[error("position {} (1-based, in the order given): {what} is not finite", .index + 1)]
    NonFiniteData {
        /// Position index (0-based).
        index: usize,
        /// What.
        what: String,
    },
    /// Positions too close to vertical for azimuth.
    #[error(
        "{count} azimuth position(s) have INC < {limit_deg} deg, where azimuth is ill-defined (first: position {} of the set, 1-based, INC {first_inc_deg:.3} deg); drop them (--drop-near-vertical) or use positions with INC > {limit_deg} deg", .first + 1
    )]
    NearVertical {
        /// How many.
        count: usize,
        /// The INC limit, degrees.
        limit_deg: f64,
        /// First offending position.
        first: usize,
        /// Its inclination, degrees.
        first_inc_deg: f64,
    },
    /// The sensor model rejected something.
    #[error(transparent)]
    Model(#[from] model::Error),
    /// The least-squares solver failed.
    #[error("TRR solver: {0}")]
    Trr(trr::Error),
    /// The SQP solver failed.
    #[error("SQP solver: {0}")]
    Sqp(sqp::Error),
    /// The RBF design failed.
    #[error("RBF network: {0}")]
    Rbf(rbf::Error),
    /// The reference-free (field) calibration failed.
    #[error("reference-free calibration: {0}")]
    Field(String),
    /// A linear-algebra failure in the identifiability analysis.
    #[error("identifiability analysis: {0}")]
    Linalg(String),
    /// An invalid option.
    #[error("{0}")]
    Invalid(String),
    /// A method setting with a value its method cannot use: the key as in an experiment's
    /// `[[methods]]` table, and what is wrong with the value (callers render the key as
    /// they show it: `methods[0].tol` in a file, `--tol` on the command line).
    #[error("{key}: {problem}")]
    Setting {
        /// The `[[methods]]` key (`tol`, `initial.kg`, ...).
        key: String,
        /// What is wrong, with the value given.
        problem: String,
    },
}

/// A [`Error::Setting`].
pub(crate) fn setting(key: &str, problem: impl Into<String>) -> Error {
    Error::Setting {
        key: key.into(),
        problem: problem.into(),
    }
}

/// Result with the calibration [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

// The solvers' errors are part of the message ("TRR solver: ..."), not separate sources, so
// an error chain prints them once (`#[from]` would make them sources and `{:#}` would
// repeat them).
impl From<trr::Error> for Error {
    fn from(e: trr::Error) -> Self {
        Self::Trr(e)
    }
}
impl From<sqp::Error> for Error {
    fn from(e: sqp::Error) -> Self {
        Self::Sqp(e)
    }
}
impl From<rbf::Error> for Error {
    fn from(e: rbf::Error) -> Self {
        Self::Rbf(e)
    }
}

//! The one error type of the crate.

/// Everything that can go wrong when building, validating or using a network.
///
/// Every variant names the offending field and value, so the message alone tells a user what
/// to fix.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The dataset has no samples.
    #[error("dataset has no samples (n_samples = 0)")]
    NoSamples,
    /// The dataset has zero input dimensions.
    #[error("dataset has no inputs (n_inputs = 0)")]
    NoInputs,
    /// The dataset has zero output dimensions.
    #[error("dataset has no outputs (n_outputs = 0)")]
    NoOutputs,
    /// The input slice does not hold `n_samples * n_inputs` values.
    #[error(
        "inputs has {got} values, expected n_samples * n_inputs = {n_samples} * {n_inputs} = {expected}"
    )]
    InputsLength {
        /// `n_samples * n_inputs`
        expected: usize,
        /// `inputs.len()`
        got: usize,
        /// declared samples
        n_samples: usize,
        /// declared input dimension
        n_inputs: usize,
    },
    /// The target slice does not hold `n_samples * n_outputs` values.
    #[error(
        "targets has {got} values, expected n_samples * n_outputs = {n_samples} * {n_outputs} = {expected}"
    )]
    TargetsLength {
        /// `n_samples * n_outputs`
        expected: usize,
        /// `targets.len()`
        got: usize,
        /// declared samples
        n_samples: usize,
        /// declared output dimension
        n_outputs: usize,
    },
    /// An input value is NaN or infinite.
    #[error("input of sample {sample}, column {column} is not finite ({value})")]
    NonFiniteInput {
        /// row (sample) index
        sample: usize,
        /// column (input dimension) index
        column: usize,
        /// the offending value
        value: f64,
    },
    /// A target value is NaN or infinite.
    #[error("target of sample {sample}, column {column} is not finite ({value})")]
    NonFiniteTarget {
        /// row (sample) index
        sample: usize,
        /// column (output dimension) index
        column: usize,
        /// the offending value
        value: f64,
    },
    /// `spread` is not a finite positive number.
    #[error("spread must be finite and > 0, got {0}")]
    Spread(f64),
    /// The ridge parameter is negative or not finite.
    #[error("ridge lambda must be finite and >= 0, got {0}")]
    Lambda(f64),
    /// The OLS goal is negative or not finite.
    #[error("OLS goal_mse must be finite and >= 0, got {0}")]
    GoalMse(f64),
    /// The OLS neuron budget is zero.
    #[error("OLS max_neurons must be >= 1, got 0")]
    MaxNeurons,
    /// The candidate list for spread selection is empty.
    #[error("spread selection needs at least one candidate spread")]
    NoCandidates,
    /// A candidate spread is not a finite positive number.
    #[error("candidate spread #{index} must be finite and > 0, got {value}")]
    CandidateSpread {
        /// index in the candidate list
        index: usize,
        /// the offending value
        value: f64,
    },
    /// The candidate list of ridge parameters for a joint spread / lambda search is empty.
    #[error("the spread / lambda search needs at least one candidate ridge parameter lambda")]
    NoLambdaCandidates,
    /// A candidate ridge parameter is not a finite positive number.
    #[error(
        "candidate ridge parameter #{index} must be finite and > 0, got {value} (lambda = 0 interpolates and has no closed-form leave-one-out: use select_spread with a refit)"
    )]
    CandidateLambda {
        /// index in the candidate list
        index: usize,
        /// the offending value
        value: f64,
    },
    /// The closed-form ridge path was asked for a design that is not ridge.
    #[error(
        "the closed-form spread / lambda search is for the ridge design (Design::Ridge), got {design}"
    )]
    NotRidge {
        /// the design given, in words
        design: &'static str,
    },
    /// The number of folds does not fit the dataset.
    #[error("k-fold needs 2 <= k <= n_samples = {n_samples}, got k = {k}")]
    Folds {
        /// requested folds
        k: usize,
        /// samples available
        n_samples: usize,
    },
    /// Cross-validation needs at least two samples.
    #[error("cross-validation needs at least 2 samples, got {0}")]
    TooFewSamplesForCv(usize),
    /// The closed-form leave-one-out error does not exist for this design.
    #[error(
        "closed-form leave-one-out is undefined for sample {sample}: its leverage H_ii = {leverage} is 1 (the design interpolates it); use ridge (lambda > 0), OLS with fewer neurons than samples, or brute-force / k-fold cross-validation"
    )]
    LooUndefined {
        /// sample whose leverage is (numerically) one
        sample: usize,
        /// the leverage
        leverage: f64,
    },
    /// The design interpolates its training set, so every leverage is 1.
    #[error(
        "closed-form leave-one-out is undefined for the interpolating {design} design (every leverage H_ii is 1); use loo_errors_refit or k-fold cross-validation"
    )]
    LooInterpolating {
        /// the design, in words
        design: &'static str,
    },
    /// A point given to `predict` has the wrong dimension.
    #[error("predict: point has {got} inputs, the network expects {expected}")]
    PointDimension {
        /// network input dimension
        expected: usize,
        /// given length
        got: usize,
    },
    /// The points given to `predict_many` are not whole rows.
    #[error("predict_many: points has {got} values, not a multiple of n_inputs = {n_inputs}")]
    PointsLength {
        /// given length
        got: usize,
        /// network input dimension
        n_inputs: usize,
    },
    /// An output buffer given to `predict` has the wrong length.
    #[error("predict: output buffer has {got} values, expected {expected}")]
    OutputDimension {
        /// required length
        expected: usize,
        /// given length
        got: usize,
    },
    /// A network read from storage (or assembled by hand) is inconsistent.
    #[error("invalid network: {0}")]
    InvalidNetwork(String),
    /// A dense factorisation failed to converge (faer SVD / eigenvalue solver).
    #[error("linear algebra failure: {0}")]
    LinearAlgebra(String),
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, Error>;

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

mod condition;
mod cv;
mod dataset;
mod error;
mod fit;
mod grid;
mod kernel;
mod network;
mod ols;
mod options;
mod qr;
mod solve;

pub use condition::ConditionMethod;
pub use cv::{
    CrossValidation, CvMethod, LooErrors, SpreadScore, SpreadSelection, kfold_indices, loo_errors,
    loo_errors_refit, select_spread,
};
pub use dataset::Dataset;
pub use error::{Error, Result};
pub use fit::{FitReport, ILL_CONDITIONED, Status, fit, fit_output_layer, newrbe};
pub use grid::{GridScore, GridSelection, ridge_loo_errors, select_spread_lambda};
pub use kernel::{bias_from_spread, radbas};
pub use network::{Network, Standardisation};
pub use options::{Design, Options};

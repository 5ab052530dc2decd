#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod crlb;
pub mod error;
pub mod paper;
pub mod plan;
pub mod plot;
pub mod progress;
pub mod record;
pub mod reproduce;
pub mod runner;
pub mod shard;
pub mod shots;
pub mod stats;
pub mod sweep;
pub mod table;
pub mod trial;

pub use error::{Error, Result};
pub use plan::{Kind, MethodFlags, MethodPlan, Plan, PlanBuilder, ShotsPlan};
pub use record::{Outcome, TestSet, TrialRecord};
pub use runner::{AnyRun, RunOptions, RunOutput, run, run_any, run_shots};
pub use shots::ShotsRecord;

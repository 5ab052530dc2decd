#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod cost;
pub mod crlb;
pub mod error;
pub mod kinds;
pub mod limits;
pub mod paper;
pub mod plan;
pub mod plot;
pub mod position;
pub mod progress;
pub mod record;
pub mod reproduce;
pub mod runner;
pub mod shard;
pub mod shots;
pub mod shots_plan;
pub mod stats;
pub mod survey_figures;
pub mod sweep;
pub mod table;
pub mod timings;
pub mod trial;
pub mod well;

pub use error::{Error, Result};
pub use kinds::{AnyRun, Exported, export_any, run_any, run_shots};
pub use plan::{Kind, MethodFlags, MethodPlan, Plan, PlanBuilder, ShotsPlan};
pub use record::{Outcome, TestSet, TrialRecord};
pub use runner::{RunOptions, RunOutput, run};
pub use shots::ShotsRecord;

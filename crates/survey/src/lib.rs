#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod calibration;
pub mod calibration_file;
pub mod covariance;
pub mod error;
pub mod error_model;
pub mod geometry;
pub mod mincurve;
pub mod output;
pub mod run;
pub mod site;
pub mod tool_model;
pub mod trajectory;
pub mod weighting;

pub use calibration::{
    Calibration, EigenTerm, Toolface, calibration_covariance, eigen_terms, iscwsa_summary,
};
pub use covariance::{Ellipse, PositionCovariances, SourceCovariance};
pub use error::{Error, Result};
pub use error_model::{position_covariances, propagate};
pub use geometry::Geometry;
pub use mincurve::Point;
pub use run::{Summary, SurveyOptions, run};
pub use site::{AzimuthReference, DepthUnit, Site};
pub use tool_model::{Propagation, Source, ToolModel};
pub use trajectory::{Station, Trajectory};
pub use weighting::Weighting;

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod angles;
pub mod calibration;
pub mod covariance;
pub mod error;
pub mod field_file;
pub mod field_method;
pub mod file;
pub mod identify;
pub mod invariant;
pub mod method;
pub mod method_i;
pub mod method_ii;
pub mod noise;
pub mod rbf_calibration;
pub mod rbf_comp;
pub mod report;
pub mod sensor_fit;
pub mod spec;
pub mod stats;
pub mod vector;

pub use calibration::{Angles, Calibration, Evaluation, Fit, SensorCalibration};
pub use covariance::{Estimator, ParameterCovariance};
pub use error::{Error, Result};
pub use field_method::FieldMethod;
pub use file::ParamsFile;
pub use invariant::InvariantMethod;
pub use method::{FitData, InitialGuess, Method, Objective};
pub use method_i::MethodI;
pub use method_ii::MethodII;
pub use model::{ProbeTemperature, SensorTemperature, TemperatureModel, TemperatureOrder};
pub use noise::{NoiseModel, SensorNoise};
pub use rbf_comp::{RbfCalibration, RbfMethod};
pub use report::{FitReport, SolverReport, Termination};
pub use spec::{
    FieldSpec, FieldStage, InvariantSpec, MethodKind, MethodSpec, RbfSpec, Site, SqpSpec, TrrSpec,
    VectorSpec,
};
pub use stats::ErrorStats;
pub use vector::VectorMethod;

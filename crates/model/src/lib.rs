#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod attitude;
pub mod error;
pub mod param;
pub mod residual;
pub mod sensor;
pub mod shot;
pub mod temperature;

pub use attitude::{
    Attitude, EarthField, azimuth, azimuth_eq6, azimuth_error, field_probe, gravity_probe,
    inclination, toolface, wrap_2pi, wrap_180_deg, wrap_360_deg, wrap_pi,
};
pub use error::{Error, Result};
pub use param::{Parameterisation, PreparedSensor};
pub use residual::{AngleResiduals, Free, Observation, Physics, PhysicsOn, Row, RowKind, RowSet};
pub use sensor::{Corrector, ProbeErrors, SensorErrors};
pub use shot::{BodyAxis, Shot};
pub use temperature::{
    ProbeTemperature, SensorTemperature, TemperatureModel, TemperatureOrder, ThermalSensor,
};

#![doc = include_str!("../README.md")]
#![warn(missing_docs)]

pub mod commands;
pub mod common;
pub mod field_cmd;
pub mod survey_cmd;

//! The format tags of incal's files: the value of each file's `format` key.

/// The stand parameter file [`crate::params::to_json`] writes.
pub const PARAMS: &str = "incal-params/2";
/// Version 1 of the stand parameter file, still read.
pub const PARAMS_V1: &str = "incal-params/1";

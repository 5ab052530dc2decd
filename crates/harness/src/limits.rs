//! The size limits of a plan, checked before anything is allocated.

/// The most Monte-Carlo trials per cell a plan may ask for. Every trial keeps a record per
/// method in memory until its cell is written; ten million is far beyond any study on one
/// machine and keeps a typo from exhausting memory.
pub const MAX_TRIALS: usize = 10_000_000;

/// The most positions a stand set may have: about 200 bytes each in memory, so a million
/// is 200 MB per set, far beyond any calibration stand, and a typo cannot exhaust memory.
pub const MAX_POSITIONS: usize = 1_000_000;

//! What can go wrong splitting, running or merging shards.

use std::path::{Path, PathBuf};

/// What can go wrong splitting, running or merging shards.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// `--shard` is not `K/N` with `0 <= K < N`.
    #[error("--shard {given}: {reason} (expected K/N with 0 <= K < N, e.g. 0/8)")]
    ShardId {
        /// What was given.
        given: String,
        /// What is wrong with it.
        reason: String,
    },
    /// More shards than (cell, trial) pairs.
    #[error(
        "{shards} shards for {pairs} (cell, trial) pairs: every shard needs at least one trial, use at most {pairs} shards"
    )]
    TooManyShards {
        /// Shards asked for.
        shards: usize,
        /// (cell, trial) pairs of the plan.
        pairs: usize,
    },
    /// A shard came out empty (one trial costs more than a shard's share).
    #[error(
        "shard {index}/{count} would be empty: a single trial costs more than a shard's share of {share} cost units; use fewer shards"
    )]
    EmptyShard {
        /// The shard.
        index: usize,
        /// Shards.
        count: usize,
        /// Cost per shard.
        share: u64,
    },
    /// A timings file given as the cost model cannot be used.
    #[error("{path}: {message}")]
    Costs {
        /// The timings file.
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// A folder given to the merge holds no finished shard.
    #[error(
        "{dir}: not a finished shard (no shard.json): run `incal sweep EXP --shard K/N --out {dir}` to completion first"
    )]
    NotAShard {
        /// The folder.
        dir: PathBuf,
    },
    /// A shard manifest cannot be read.
    #[error("{path}: not a shard manifest ({cause})")]
    Manifest {
        /// The manifest.
        path: PathBuf,
        /// The JSON error.
        cause: serde_json::Error,
    },
    /// A shard's file does not match the checksum its manifest recorded.
    #[error(
        "{dir}: {file} does not match its manifest (checksum {found}, manifest {expected}): the shard is damaged; run it again with --resume"
    )]
    Checksum {
        /// The shard folder.
        dir: PathBuf,
        /// The file.
        file: String,
        /// Recorded checksum.
        expected: String,
        /// Checksum of the file now.
        found: String,
    },
    /// A shard of another plan among the merge's folders.
    #[error(
        "{dir}: shard {shard} of another plan ({found}; the other shards are of {expected}): leave it out or rerun it with the same experiment, --trials and --seed"
    )]
    ForeignShard {
        /// The foreign shard's folder.
        dir: PathBuf,
        /// Its `K/N`.
        shard: String,
        /// Its experiment and fingerprint.
        found: String,
        /// The plan's experiment and fingerprint, and a folder of it.
        expected: String,
    },
    /// Trials no shard holds.
    #[error(
        "the shards do not cover every trial: missing {pieces}{hint}: add the missing shard folders (or run those shards) and merge again"
    )]
    Missing {
        /// The missing (cell, trial range) pieces.
        pieces: String,
        /// Which shards would hold them, when known.
        hint: String,
    },
    /// Trials two shards hold.
    #[error(
        "{first} (shard {first_shard}) and {second} (shard {second_shard}) both hold {pieces}: give each shard once, from one split"
    )]
    Duplicate {
        /// One folder.
        first: PathBuf,
        /// Its `K/N`.
        first_shard: String,
        /// The other folder.
        second: PathBuf,
        /// Its `K/N`.
        second_shard: String,
        /// The pieces both hold.
        pieces: String,
    },
    /// A shard's records disagree with its manifest.
    #[error("{dir}: {message}")]
    Records {
        /// The shard folder.
        dir: PathBuf,
        /// What does not match.
        message: String,
    },
    /// `--resume` into the folder of another shard.
    #[error(
        "{dir}: holds shard {found}, not shard {wanted} of this plan: run without --resume to start over, or choose another output folder"
    )]
    OtherShard {
        /// The folder.
        dir: PathBuf,
        /// What it holds.
        found: String,
        /// What this run is.
        wanted: String,
    },
    /// No shard folders given to the merge.
    #[error("no shard folders given: `incal merge DIR... --out DIR`")]
    NoShards,
    /// A file cannot be read or written.
    #[error("{path}: {cause}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause.
        cause: std::io::Error,
    },
    /// The engine's own errors (plan, runner, CSV, JSON).
    #[error(transparent)]
    Harness(#[from] crate::Error),
}

/// Result with the shard [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

pub(crate) fn io(path: &Path) -> impl Fn(std::io::Error) -> Error + '_ {
    move |cause| Error::Io {
        path: path.to_path_buf(),
        cause,
    }
}

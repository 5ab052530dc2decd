//! The `incal` command line: parse -> plan -> run -> export, over the workspace's libraries.

use clap::{Parser, Subcommand};
use incal::commands::{
    self, AnglesArgs, BoundArgs, CalibrateArgs, EvaluateArgs, MergeArgs, ReproduceArgs,
    SimulateArgs, SweepArgs,
};

/// incal: calibrate the accelerometer and magnetometer of a downhole inclinometer, and
/// benchmark the methods of Xue & Zhang (RBF compensation; Method I, least squares by
/// Trust-Region-Reflective; Method II, minimax by SQP).
///
/// Angles are degrees on the command line and in every file.
#[derive(Parser, Debug)]
#[command(name = "incal", version, about, long_about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate a calibration stand and write its data as stand CSV.
    ///
    /// The same seed gives the same file, byte for byte; --noiseless gives its clean twin
    /// (same positions and errors, no sensor noise), so calibration error and noise can be
    /// told apart.
    Simulate(SimulateArgs),
    /// Print the INC, AZ and TF computed from a stand file's raw outputs (corrected by a
    /// calibration when --params is given) and their errors against the recorded references.
    Angles(AnglesArgs),
    /// Fit a calibration to stand data and write it as a parameter file (JSON).
    Calibrate(Box<CalibrateArgs>),
    /// Evaluate a calibration on stand data: statistics of |inclination error| and
    /// |azimuth error| in degrees.
    Evaluate(EvaluateArgs),
    /// Reproduce the paper's comparison: tables (Markdown, CSV) and SVG figures.
    Reproduce(ReproduceArgs),
    /// Run a Monte-Carlo sweep described by an experiment file.
    Sweep(SweepArgs),
    /// The Cramer-Rao bound of an experiment's stands, per training data set.
    Bound(BoundArgs),
    /// Merge the folders of `incal sweep EXP --shard K/N` into what `incal sweep EXP`
    /// writes, after checking they are one plan's and cover every trial exactly once.
    Merge(MergeArgs),
    /// Simulate a device's reference-free shots (free shots and same-direction groups) as
    /// a shots CSV, from a field experiment's [scenario] and [shots].
    SimulateShots(incal::field_cmd::SimulateShotsArgs),
    /// Calibrate from shots alone (no stand): ellipsoid, alignment, joint refinement; write
    /// an `incal-field/1` parameter file and print the solve, the uniformity, the group
    /// spread and what the shots do not determine.
    CalibrateField(incal::field_cmd::CalibrateFieldArgs),
    /// Leave-one-out accuracy of a field calibration on a shots file (degrees).
    Loo(incal::field_cmd::LooArgs),
    /// Inclination, azimuth and toolface of the pointing axis per shot, from a field
    /// parameter file.
    AnglesField(incal::field_cmd::AnglesFieldArgs),
    /// Run a field-calibration Monte-Carlo experiment (and its sweep): tables and figures.
    Field(incal::field_cmd::FieldArgs),
    /// Where is my well? The position uncertainty (ellipse of uncertainty) along a well, by
    /// the ISCWSA MWD Rev5 tool model or a calibration's covariance: tables and figures.
    Survey(incal::survey_cmd::SurveyArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(a) => commands::simulate(&a),
        Command::Angles(a) => commands::angles(&a),
        Command::Calibrate(a) => commands::calibrate(&a),
        Command::Evaluate(a) => commands::evaluate(&a),
        Command::Reproduce(a) => commands::reproduce(&a),
        Command::Sweep(a) => commands::sweep(&a),
        Command::Bound(a) => commands::bound(&a),
        Command::Merge(a) => commands::merge(&a),
        Command::SimulateShots(a) => incal::field_cmd::simulate_shots(&a),
        Command::CalibrateField(a) => incal::field_cmd::calibrate_field(&a),
        Command::Loo(a) => incal::field_cmd::loo(&a),
        Command::AnglesField(a) => incal::field_cmd::angles_field(&a),
        Command::Field(a) => incal::field_cmd::field(&a),
        Command::Survey(a) => incal::survey_cmd::survey(&a),
    };
    if let Err(e) = result {
        std::process::exit(commands::report_error(&e));
    }
}

//! What the commands share: the exit status of a rejected fit, the output folder's guard
//! and the sweep runner of `incal sweep` and `incal field`.

use anyhow::{Result, bail};
use harness::{Plan, RunOptions};
use std::io::Write;
use std::path::Path;

/// A fit that ended, and was written, but that a script must not mistake for a good one:
/// not converged, or rank-deficient beyond the known gauges. Exit status 2.
#[derive(Debug)]
pub struct FitRejected(pub String);

impl std::fmt::Display for FitRejected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for FitRejected {}

/// Print an error chain on stderr and return the exit status: 2 for a fit that was
/// written but rejected ([`FitRejected`]), 1 otherwise. A closed output pipe (as with
/// `| head`) ends the program quietly with status 0; a stderr that cannot be written is not
/// a reason to panic.
pub fn report_error(e: &anyhow::Error) -> i32 {
    if e.downcast_ref::<FitRejected>().is_some() {
        let _ = writeln!(std::io::stderr().lock(), "Error: {e:#}");
        return 2;
    }
    let broken_pipe = e.chain().any(|c| {
        c.downcast_ref::<std::io::Error>()
            .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
    });
    if broken_pipe {
        return 0;
    }
    let _ = writeln!(std::io::stderr().lock(), "Error: {e:#}");
    1
}

/// Write `text` to standard output and flush it, so that a closed pipe or a full device is
/// an error returned here (a closed pipe then ends the program quietly, see
/// [`report_error`]), never a panic of `println!` nor a write lost at exit.
pub fn print(text: &str) -> Result<()> {
    let mut out = std::io::stdout().lock();
    out.write_all(text.as_bytes())?;
    out.flush()?;
    Ok(())
}

/// A note on standard error (a line). A standard error that cannot be written is no reason
/// to fail or to panic, as `eprintln!` would.
pub fn note(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// Commands keep their outputs apart: a folder that holds `incal reproduce`'s output
/// (`table.md`) or another experiment's run (its `cells/plan.json` names the experiment)
/// is refused, so a sweep, a merge or a field run never mixes its files with them.
pub fn check_output_folder(out: &Path, experiment: &str) -> Result<()> {
    let state = out.join("cells").join("plan.json");
    if out.join("table.md").exists() && !state.exists() {
        bail!(
            "{}: holds the output of `incal reproduce` (table.md); this run's files would mix with it: choose another --out",
            out.display()
        );
    }
    if let Ok(text) = std::fs::read_to_string(&state) {
        #[derive(serde::Deserialize)]
        struct State {
            experiment: String,
        }
        if let Ok(s) = serde_json::from_str::<State>(&text)
            && s.experiment != experiment
        {
            bail!(
                "{}: holds the results of experiment `{}` ({}), not `{experiment}`: choose another --out",
                out.display(),
                formats::error::excerpt(&s.experiment, 60),
                state.display()
            );
        }
    }
    Ok(())
}

/// Run a plan of either kind with its resume state in `out/cells` and write its files
/// into `out` (what `sweep` and `field` do).
pub fn run_sweep(
    plan: &Plan,
    out: &Path,
    resume: bool,
) -> Result<(harness::AnyRun, harness::Exported)> {
    check_output_folder(out, &plan.name)?;
    if plan.shots().is_none() && plan.methods.is_empty() {
        bail!(
            "{}: no [[methods]]: a sweep compares calibration methods; give at least one (method = \"trr\", ...)",
            plan.source
        );
    }
    let run = harness::run_any(
        plan,
        &RunOptions {
            state_dir: Some(out.join("cells")),
            resume,
            progress: true,
            ..RunOptions::default()
        },
    )?;
    for p in run.damaged() {
        note(&format!(
            "note: {} did not match this plan or its checksum: recomputed",
            p.display()
        ));
    }
    if run.resumed() > 0 {
        note(&format!(
            "resumed: {} of {} cells already done",
            run.resumed(),
            plan.cells.len()
        ));
    }
    let exported = harness::export_any(plan, out, &run)?;
    Ok((run, exported))
}

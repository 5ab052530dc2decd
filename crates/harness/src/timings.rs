//! `timings.csv`: the runner's own account of a run (wall times: never in the reproducible
//! files), the same for every kind of plan.

use crate::error::{Error, Result};
use crate::runner::RunOutput;
use crate::table::Table;
use std::path::Path;

/// `timings.csv` of a run in `out` (rows labelled by `rows`, the plan's).
pub fn write<R>(out: &Path, rows: &[String], run: &RunOutput<R>) -> Result<()> {
    let mut t = Table::new(&["what", "method", "stage", "seconds"]);
    self::rows(&mut t, rows, run);
    let path = out.join("timings.csv");
    let text = t.to_csv().map_err(|cause| Error::Csv {
        what: "timings.csv".into(),
        cause,
    })?;
    formats::atomic::write(&path, text.as_bytes()).map_err(|e| Error::io(&path, e))
}

/// The runner's own account, one row per (cell, phase) and per (cell, row): thread
/// seconds simulating, fitting and evaluating, wall seconds per cell, and trials per second
/// per core over the loop.
pub fn rows<R>(t: &mut Table, labels: &[String], run: &RunOutput<R>) {
    let mut trials = 0;
    let mut thread_s = 0.0;
    for c in &run.timings {
        let cell = format!("cell {}", c.cell);
        for (what, v) in [
            ("simulate (thread s)", c.simulate_s),
            ("fit (thread s)", c.fit_s),
            ("evaluate (thread s)", c.evaluate_s),
            ("cell wall s", c.wall_s),
        ] {
            t.push(vec![
                what.into(),
                String::new(),
                cell.clone(),
                format!("{v:.6}"),
            ]);
        }
        for (m, v) in labels.iter().zip(&c.fit_per_method_s) {
            t.push(vec![
                "fit (thread s)".into(),
                m.clone(),
                cell.clone(),
                format!("{v:.6}"),
            ]);
        }
        trials += c.trials;
        thread_s += c.simulate_s + c.fit_s + c.evaluate_s;
    }
    t.push(vec![
        "loop wall s".into(),
        format!("{} threads", run.threads),
        format!("{trials} trials"),
        format!("{:.6}", run.loop_s),
    ]);
    if thread_s > 0.0 {
        t.push(vec![
            "trials per second per core (thread time)".into(),
            String::new(),
            String::new(),
            format!("{:.1}", trials as f64 / thread_s),
        ]);
    }
}

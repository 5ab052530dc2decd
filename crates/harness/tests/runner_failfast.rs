//! A sweep whose cell file cannot be written stops: the error names the file, the
//! remaining cells are not computed, and no temporary file of the runner is left behind.

use harness::{PlanBuilder, RunOptions, run};
use std::path::Path;

#[test]
fn a_cell_write_error_stops_the_sweep() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    // sweep_noise: 5 cells; 30 trials each keeps the test short and leaves cell 0 finishing
    // long before the last cells start
    let plan = PlanBuilder::load(&repo.join("experiments/sweep_noise.toml"))
        .unwrap()
        .trials(Some(30))
        .build()
        .unwrap();
    assert_eq!(plan.cells.len(), 5);
    let dir = std::env::temp_dir().join(format!("incal-failfast-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    // Every temporary name the atomic write of cell 0's file may take is a folder: the
    // write fails as a full disk or a permission error would (the tests run as root, so
    // permissions cannot be used).
    for n in 0..100 {
        std::fs::create_dir_all(dir.join(format!(".cell-0000.csv.{}.{n}.tmp", std::process::id())))
            .unwrap();
    }
    let opts = RunOptions {
        state_dir: Some(dir.clone()),
        resume: false,
        detail: Vec::new(),
        progress: false,
        shard: None,
    };
    let err = run(&plan, &opts).err().expect("the write error");
    let msg = err.to_string();
    assert!(msg.contains("cell-0000.csv"), "{msg}");
    // Cell 0 finishes first on one thread; the other thread works from the middle of the
    // job list (cell 2). After the failure no further cell is finished: at most cell 2 can
    // complete in the same moment, never all four others.
    let manifests: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("cell-") && n.ends_with(".json"))
        .collect();
    assert!(
        manifests.len() <= 1 && !manifests.iter().any(|m| m == "cell-0000.json"),
        "cells finished after the failure: {manifests:?}"
    );
    // only the 100 obstacle folders are temporary entries: the runner left no file
    let stray: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_type().map(|t| t.is_file()).unwrap_or(false))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".tmp"))
        .collect();
    assert!(stray.is_empty(), "{stray:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

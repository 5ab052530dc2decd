//! A shots experiment on the one engine, through the real binary: `incal sweep` runs it
//! (as `incal field` does), three shards merge to the bytes of one run, and a run killed
//! with SIGKILL after its first cell resumes to the same bytes.

use assert_cmd::Command;
use std::path::Path;
use std::time::{Duration, Instant};

/// A small shots sweep: three cells (the shots per group), two calibrations, the noise
/// floor and the stand comparison on a 30-position stand.
const SHOTS: &str = r#"
name = "tiny_shots"
seed = 5
trials = 3
[scenario]
dip_deg = 60.0
b = 1.0
train_positions = 30
test_positions = 10
[scenario.noise]
sigma_g = 1.745e-3
sigma_m = 1.745e-3
[shots]
free = 8
groups = 2
per_group = 6
roll_deg = 45.0
target_inc_deg = [60.0, 120.0]
target_az_step_deg = 90.0
pointing_axis = "z"
pointing_misalignment_deg = 1.0
[[methods]]
label = "ellipsoid only"
stage = "ellipsoid"
[[methods]]
stage = "joint"
[sweep]
[[sweep.axes]]
key = "shots.per_group"
label = "shots per group"
values = [4, 6, 8]
"#;

fn incal(dir: &Path, args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("incal")
        .unwrap()
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", "2")
        .args(args)
        .assert()
}

fn stdout(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stdout).into_owned()
}

/// Every file a run writes but `timings.csv` (wall times), by name.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "timings.csv")
        .map(|n| {
            let b = std::fs::read(dir.join(&n)).unwrap();
            (n, b)
        })
        .collect();
    v.sort();
    v
}

fn same_outputs(a: &Path, b: &Path, what: &str) {
    let (x, y) = (outputs(a), outputs(b));
    assert_eq!(
        x.iter().map(|f| &f.0).collect::<Vec<_>>(),
        y.iter().map(|f| &f.0).collect::<Vec<_>>(),
        "{what}: the same files"
    );
    for ((name, p), (_, q)) in x.iter().zip(&y) {
        assert!(p == q, "{what}: {name} differs");
    }
}

#[test]
fn a_shots_sweep_runs_shards_three_ways_and_merges_to_the_bytes_of_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("s.toml"), SHOTS).unwrap();
    let a = incal(d, &["sweep", "s.toml", "--out", "plain"]).success();
    let text = stdout(&a);
    assert!(text.contains("3 cells x 3 trials"), "{text}");
    assert!(text.contains("joint / floor"), "{text}");
    let names: Vec<String> = outputs(&d.join("plain")).into_iter().map(|f| f.0).collect();
    for f in [
        "trials.csv",
        "summary.csv",
        "summary.md",
        "loo_vs_shots_per_group.svg",
    ] {
        assert!(names.iter().any(|n| n == f), "{f} missing from {names:?}");
    }
    assert!(d.join("plain/timings.csv").exists());
    // every (cell, trial, row) once: 3 cells x 3 trials x (2 methods + floor + 4 stand rows)
    let trials = std::fs::read_to_string(d.join("plain/trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 1 + 3 * 3 * 7);

    // `incal field` is the same run
    incal(d, &["field", "--experiment", "s.toml", "--out", "field"]).success();
    same_outputs(&d.join("field"), &d.join("plain"), "incal field");

    let mut args = vec!["merge".to_string()];
    for k in 0..3 {
        let out = format!("shard{k}");
        incal(
            d,
            &[
                "sweep",
                "s.toml",
                "--shard",
                &format!("{k}/3"),
                "--out",
                &out,
            ],
        )
        .success();
        args.push(out);
    }
    args.extend(["--out".into(), "merged".into()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    incal(d, &args).success();
    same_outputs(&d.join("merged"), &d.join("plain"), "3 shards merged");
}

#[test]
fn a_shots_sweep_killed_after_its_first_cell_resumes_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // more trials, one thread: the cells finish in order and the run lasts long enough
    // to be killed between its first cell and its last (no stand comparison: the shots
    // rows are what this checks)
    let exp = SHOTS
        .replace("trials = 3", "trials = 12")
        .replace("seed = 5\n", "seed = 5\nstand = false\n");
    std::fs::write(d.join("s.toml"), &exp).unwrap();
    incal(d, &["sweep", "s.toml", "--out", "plain"]).success();

    let bin = assert_cmd::cargo::cargo_bin("incal");
    let mut child = std::process::Command::new(bin)
        .current_dir(d)
        .env("RAYON_NUM_THREADS", "1")
        .args(["sweep", "s.toml", "--out", "killed"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let first = d.join("killed/cells/cell-0000.json");
    let start = Instant::now();
    while !first.exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before its first cell's manifest was seen"
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no cell finished"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let running = child.try_wait().unwrap().is_none();
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    assert!(running, "the run finished before it could be killed");
    assert!(!d.join("killed/summary.md").exists());

    let a = incal(d, &["sweep", "s.toml", "--out", "killed", "--resume"]).success();
    let err = String::from_utf8_lossy(&a.get_output().stderr).into_owned();
    assert!(
        err.contains("resumed: 1 of 3 cells") || err.contains("resumed: 2 of 3 cells"),
        "{err}"
    );
    same_outputs(&d.join("killed"), &d.join("plain"), "killed, then resumed");
}

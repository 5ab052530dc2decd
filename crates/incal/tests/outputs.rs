//! Where results may be written: an experiment's name is one safe folder name, and no run
//! writes into a folder that holds `reproduce`'s output or another experiment's results.

use assert_cmd::Command;
use std::path::Path;

const TINY: &str = "name = \"tiny\"\ntrials = 2\n[scenario]\ntrain_positions = 20\ntest_positions = 8\n[[methods]]\nmethod = \"trr\"\nobjective = \"tilt\"\n";

fn incal(dir: &Path, args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("incal")
        .unwrap()
        .current_dir(dir)
        .args(args)
        .assert()
}

fn stderr(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

#[test]
fn an_experiment_name_is_one_safe_folder_name() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    for bad in ["../../x", "/tmp/abs", "", "a/b", "..", "sp ace"] {
        std::fs::write(
            d.join("e.toml"),
            TINY.replace("name = \"tiny\"", &format!("name = {bad:?}")),
        )
        .unwrap();
        let a = incal(d, &["sweep", "e.toml"]).failure();
        let e = stderr(&a);
        assert!(
            e.contains("name = ") && e.contains("one folder name"),
            "{bad}: {e}"
        );
    }
    // nothing was written above the folder or into results/ itself
    assert!(!d.join("results").exists());
    assert!(!d.parent().unwrap().join("x").exists());
}

#[test]
fn no_run_writes_into_another_experiments_results() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("tiny.toml"), TINY).unwrap();
    std::fs::write(
        d.join("other.toml"),
        TINY.replace("name = \"tiny\"", "name = \"other\""),
    )
    .unwrap();
    incal(d, &["sweep", "tiny.toml", "--out", "a"]).success();
    let before = std::fs::read(d.join("a/summary.md")).unwrap();
    let e = stderr(&incal(d, &["sweep", "other.toml", "--out", "a"]).failure());
    assert!(e.contains("holds the results of experiment `tiny`"), "{e}");
    assert_eq!(std::fs::read(d.join("a/summary.md")).unwrap(), before);
    // the same experiment again is fine
    incal(d, &["sweep", "tiny.toml", "--out", "a"]).success();

    // a merge's default folder results/NAME, when `reproduce` wrote there
    std::fs::create_dir_all(d.join("results/tiny")).unwrap();
    std::fs::write(d.join("results/tiny/table.md"), "reproduce's table\n").unwrap();
    incal(d, &["sweep", "tiny.toml", "--shard", "0/1", "--out", "s0"]).success();
    let e = stderr(&incal(d, &["merge", "s0"]).failure());
    assert!(e.contains("holds the output of `incal reproduce`"), "{e}");
    assert_eq!(
        std::fs::read_to_string(d.join("results/tiny/table.md")).unwrap(),
        "reproduce's table\n"
    );
    assert!(!d.join("results/tiny/summary.md").exists());
}

#[test]
fn a_stand_sweep_without_methods_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let text = TINY.replace("[[methods]]\nmethod = \"trr\"\nobjective = \"tilt\"\n", "");
    std::fs::write(d.join("e.toml"), text).unwrap();
    let e = stderr(&incal(d, &["sweep", "e.toml", "--out", "o"]).failure());
    assert!(e.contains("no [[methods]]"), "{e}");
    assert!(!d.join("o/summary.md").exists());
}

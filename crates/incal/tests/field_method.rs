//! `incal calibrate --method field`: on a shots file it is `calibrate-field` through the
//! common door (the same parameter file), on a stand file the reference-free calibration of
//! the stand's readings; the wrong combinations are clear errors.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn incal(args: &[&str]) -> std::process::Output {
    Command::cargo_bin("incal")
        .unwrap()
        .current_dir(root())
        .args(args)
        .output()
        .unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = incal(args);
    assert!(
        out.status.success(),
        "incal {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn fails(args: &[&str]) -> String {
    let out = incal(args);
    assert!(!out.status.success(), "incal {args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

#[test]
fn field_method_through_calibrate_on_shots_and_on_a_stand() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let f = |n: &str| d.join(n).display().to_string();
    ok(&[
        "simulate-shots",
        "--experiment",
        "experiments/field.toml",
        "--seed",
        "3",
        "--out",
        &f("shots.csv"),
    ]);
    ok(&[
        "calibrate-field",
        "--shots",
        &f("shots.csv"),
        "--axis",
        "z",
        "--out",
        &f("a.json"),
    ]);
    ok(&[
        "calibrate",
        "--method",
        "field",
        "--axis",
        "z",
        "--data",
        &f("shots.csv"),
        "--out",
        &f("b.json"),
    ]);
    // one fit, two doors: the same parameter file byte for byte
    let (a, b) = (
        std::fs::read(d.join("a.json")).unwrap(),
        std::fs::read(d.join("b.json")).unwrap(),
    );
    assert!(
        a == b,
        "calibrate --method field differs from calibrate-field"
    );

    // shots need the field method and an axis; a stand needs no axis
    let e = fails(&[
        "calibrate",
        "--method",
        "trr",
        "--data",
        &f("shots.csv"),
        "--out",
        &f("c.json"),
    ]);
    assert!(
        e.contains("shots file") && e.contains("--method field"),
        "{e}"
    );
    let e = fails(&[
        "calibrate",
        "--method",
        "field",
        "--data",
        &f("shots.csv"),
        "--out",
        &f("c.json"),
    ]);
    assert!(e.contains("--axis"), "{e}");

    ok(&[
        "simulate",
        "--experiment",
        "experiments/paper.toml",
        "--seed",
        "5",
        "--out",
        &f("stand.csv"),
    ]);
    let e = fails(&[
        "calibrate",
        "--method",
        "field",
        "--axis",
        "y",
        "--data",
        &f("stand.csv"),
        "--out",
        &f("c.json"),
    ]);
    assert!(e.contains("--axis") && e.contains("stand"), "{e}");
    let out = ok(&[
        "calibrate",
        "--method",
        "field",
        "--data",
        &f("stand.csv"),
        "--out",
        &f("s.json"),
    ]);
    assert!(out.contains("reference-free"), "{out}");
    // the stand parameter file evaluates like any other
    let ev = ok(&[
        "evaluate",
        "--params",
        &f("s.json"),
        "--data",
        &f("stand.csv"),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_str(&ev).unwrap();
    let inc = v["inclination"]["mean"].as_f64().unwrap();
    // training errors of a 100-position stand: the noise level of the paper scenario
    // (about 0.04 deg for every method), far under the raw readings' 0.1 deg
    assert!(inc < 0.06, "{inc}");
}

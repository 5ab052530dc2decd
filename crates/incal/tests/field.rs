//! The field-calibration commands on real files: simulate-shots, calibrate-field, loo,
//! angles-field, field; and each degenerate input as a clear error.

use assert_cmd::Command;
use model::{BodyAxis, Shot};
use nalgebra::{Rotation3, Vector3};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn incal() -> Command {
    let mut c = Command::cargo_bin("incal").unwrap();
    c.current_dir(root());
    c
}

/// Run and require success; stdout.
fn ok(args: &[&str]) -> String {
    let out = incal().args(args).output().unwrap();
    assert!(
        out.status.success(),
        "incal {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

/// Run and require failure; stderr.
fn fails(args: &[&str]) -> String {
    let out = incal().args(args).output().unwrap();
    assert!(!out.status.success(), "incal {args:?} should fail");
    String::from_utf8(out.stderr).unwrap()
}

fn p(d: &Path, name: &str) -> String {
    d.join(name).display().to_string()
}

fn simulate(dir: &Path, name: &str, seed: u64, noiseless: bool) -> String {
    let f = p(dir, name);
    let s = seed.to_string();
    let mut a = vec!["simulate-shots", "--experiment", "experiments/field.toml"];
    a.extend(["--seed", &s, "--out", &f]);
    if noiseless {
        a.push("--noiseless");
    }
    ok(&a);
    f
}

#[test]
fn simulate_shots_is_reproducible_and_the_clean_twin_keeps_the_layout() {
    let d = tempfile::tempdir().unwrap();
    let a = simulate(d.path(), "a.csv", 5, false);
    let b = simulate(d.path(), "b.csv", 5, false);
    let c = simulate(d.path(), "c.csv", 6, false);
    let clean = simulate(d.path(), "clean.csv", 5, true);
    let read = |f: &str| std::fs::read(f).unwrap();
    assert_eq!(read(&a), read(&b), "same seed, same bytes");
    assert_ne!(read(&a), read(&c));
    let sa = formats::shots::read(Path::new(&a)).unwrap();
    let sc = formats::shots::read(Path::new(&clean)).unwrap();
    // The usual layout: 8 free + 2 x 8.
    assert_eq!(sa.len(), 24);
    assert_eq!(sa.iter().filter(|s| s.group.is_none()).count(), 8);
    let groups: Vec<Option<u32>> = sa.iter().map(|s| s.group).collect();
    assert_eq!(groups, sc.iter().map(|s| s.group).collect::<Vec<_>>());
    // Noise of 0.1 deg per component: the twin differs by ~1.7e-3 per reading, never by
    // more than 10 sigma.
    for (x, y) in sa.iter().zip(&sc) {
        let d = (x.g - y.g).amax().max((x.m - y.m).amax());
        assert!(d > 0.0 && d < 10.0 * 1.745e-3, "{d}");
    }
}

#[test]
fn calibrate_field_writes_its_file_and_reports_the_null_directions() {
    let d = tempfile::tempdir().unwrap();
    let shots = simulate(d.path(), "s.csv", 11, false);
    let out = p(d.path(), "field.json");
    let text = ok(&[
        "calibrate-field",
        "--shots",
        &shots,
        "--axis",
        "z",
        "--out",
        &out,
    ]);
    for want in [
        "solve: converged",
        "dip std",
        "group spread",
        "rank 28 of 32",
        "4 null direction(s)",
        "axis_rot_z",
    ] {
        assert!(text.contains(want), "missing `{want}` in:\n{text}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["format"], "incal-field/1");
    assert_eq!(v["axis"], "z");
    assert_eq!(v["acc"]["k_row_major"].as_array().unwrap().len(), 9);
    assert_eq!(v["mag"]["o"].as_array().unwrap().len(), 3);
    assert!(v["dip_deg"].as_f64().unwrap() > 50.0);
    assert!(v["solve"]["converged"].as_bool().unwrap());

    // angles-field: one record per row, input order, the library's angles exactly (the
    // file keeps round-trip floats; 1e-9 deg allows the different order of operations).
    let json = ok(&[
        "angles-field",
        "--shots",
        &shots,
        "--params",
        &out,
        "--json",
    ]);
    let recs: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    let raw: Vec<Shot> = formats::shots::read(Path::new(&shots)).unwrap();
    assert_eq!(recs.len(), raw.len());
    let cal = field::calibrate(&raw, BodyAxis::Z, &field::Options::default()).unwrap();
    for (r, want) in recs.iter().zip(cal.angles(&raw).unwrap()) {
        for (k, w) in [
            ("inc_deg", want.inc_deg),
            ("az_deg", want.az_deg),
            ("tf_deg", want.tf_deg),
        ] {
            let got = r[k].as_f64().unwrap();
            assert!((got - w).abs() < 1e-9, "{k}: {got} vs {w}");
        }
    }
    // `angles --data SHOTS --params P --json` is the same command on a shots file
    let same = ok(&["angles", "--data", &shots, "--params", &out, "--json"]);
    assert_eq!(same, json);
    // and a shots file without field parameters is a clear error
    let e = fails(&["angles", "--data", &shots]);
    assert!(
        e.contains("is a shots file") && e.contains("calibrate-field"),
        "{e}"
    );
}

/// `angles --json` on a stand file: one record per row in input order, with the raw
/// outputs' inclination, azimuth and toolface (degrees) when no parameters are given.
#[test]
fn angles_json_on_a_stand_file() {
    let d = tempfile::tempdir().unwrap();
    let stand = p(d.path(), "stand.csv");
    ok(&["simulate", "--positions", "12", "--out", &stand]);
    let recs: Vec<serde_json::Value> =
        serde_json::from_str(&ok(&["angles", "--data", &stand, "--json"])).unwrap();
    let rows = formats::stand::read(Path::new(&stand)).unwrap();
    assert_eq!(recs.len(), rows.len());
    for (i, (r, row)) in recs.iter().zip(&rows).enumerate() {
        assert_eq!(r["row"], i + 1);
        let inc = model::inclination(&row.g).to_degrees();
        assert!((r["inc_deg"].as_f64().unwrap() - inc).abs() < 1e-12);
        let az = model::wrap_360_deg(model::azimuth(&row.g, &row.m).to_degrees());
        assert!((r["az_deg"].as_f64().unwrap() - az).abs() < 1e-12);
        assert!(r["tf_deg"].as_f64().is_some());
    }
}

#[test]
fn on_noiseless_shots_the_angles_are_the_truth() {
    // The joint refinement recovers the device exactly on noiseless shots (to the gauges,
    // which do not move the pointing direction): inc and az of every shot within 1e-5 deg
    // of the simulator's truth (the fit stops at tol 1e-10 in order-one parameters).
    let d = tempfile::tempdir().unwrap();
    let shots = simulate(d.path(), "s.csv", 4, true);
    let out = p(d.path(), "f.json");
    ok(&[
        "calibrate-field",
        "--shots",
        &shots,
        "--axis",
        "z",
        "--out",
        &out,
    ]);
    let json = ok(&[
        "angles-field",
        "--shots",
        &shots,
        "--params",
        &out,
        "--json",
    ]);
    let recs: Vec<serde_json::Value> = serde_json::from_str(&json).unwrap();
    let plan = harness::Plan::load(&root().join("experiments/field.toml")).unwrap();
    let mut sc = plan.scenario.clone();
    sc.noise.sigma_g = 0.0;
    sc.noise.sigma_m = 0.0;
    let truth = sc.shots(&plan.shots().unwrap().pattern, 4).unwrap().truth;
    assert_eq!(truth.len(), recs.len());
    for (r, t) in recs.iter().zip(&truth) {
        let inc = r["inc_deg"].as_f64().unwrap();
        let az = r["az_deg"].as_f64().unwrap();
        assert!((inc - t.inc_deg).abs() < 1e-5, "inc {inc} vs {}", t.inc_deg);
        let daz = (az - t.az_deg + 540.0).rem_euclid(360.0) - 180.0;
        assert!(daz.abs() < 1e-5, "az {az} vs {}", t.az_deg);
    }
}

#[test]
fn loo_prints_the_accuracy_and_joint_beats_the_ellipsoid() {
    let d = tempfile::tempdir().unwrap();
    let shots = simulate(d.path(), "s.csv", 12, false);
    let text = ok(&["loo", "--shots", &shots, "--axis", "z"]);
    assert!(text.contains("accuracy: mean"), "{text}");
    assert!(text.contains("group spread"), "{text}");
    let j = |stage: &str| -> serde_json::Value {
        serde_json::from_str(&ok(&[
            "loo", "--shots", &shots, "--axis", "z", "--stage", stage, "--json",
        ]))
        .unwrap()
    };
    let joint = j("joint");
    let ell = j("ellipsoid");
    assert_eq!(joint["grouped"], 16);
    assert_eq!(joint["per_shot"].as_array().unwrap().len(), 16);
    let (a, b) = (
        joint["loo_mean_deg"].as_f64().unwrap(),
        ell["loo_mean_deg"].as_f64().unwrap(),
    );
    // The ellipsoid-only calibration points along the nominal axis of an arbitrary frame:
    // off by the laser misalignment (up to 1 deg) and more; the joint fit is near the
    // 0.1 deg noise. A factor 1.5 is far inside the factor 2.7 measured over devices.
    assert!(a > 0.0 && b > 1.5 * a, "joint {a} ellipsoid {b}");
    assert!(joint["rms_deg"].is_null() && joint["loo_rms_deg"].as_f64().unwrap() >= a);
}

#[test]
fn bad_settings_are_named() {
    let d = tempfile::tempdir().unwrap();
    let shots = simulate(d.path(), "s.csv", 1, false);
    let e = fails(&[
        "loo",
        "--shots",
        &shots,
        "--axis",
        "z",
        "--stage",
        "aligned",
        "--nonlinear",
        "auto",
    ]);
    assert!(e.contains("needs --stage joint"), "{e}");
    let e = fails(&["loo", "--shots", &shots, "--axis", "w"]);
    assert!(e.contains("--axis"), "{e}");
    let e = fails(&["loo", "--shots", &shots, "--axis", "z", "--stage", "full"]);
    assert!(
        e.contains("expected one of ellipsoid, aligned, joint"),
        "{e}"
    );
    // A stand parameter file is not a field parameter file.
    let bogus = p(d.path(), "bogus.json");
    std::fs::write(&bogus, "{\"format\": \"incal-params/2\"}").unwrap();
    let e = fails(&["angles-field", "--shots", &shots, "--params", &bogus]);
    assert!(e.contains("not a field parameter file"), "{e}");
}

/// Write shots and run calibrate-field on them: its stderr.
fn calibrate_fails(dir: &Path, shots: &[Shot]) -> String {
    let f = p(dir, "bad.csv");
    formats::shots::write(Path::new(&f), shots).unwrap();
    fails(&[
        "calibrate-field",
        "--shots",
        &f,
        "--axis",
        "z",
        "--out",
        &p(dir, "x.json"),
    ])
}

fn usual(dir: &Path) -> Vec<Shot> {
    let f = simulate(dir, "u.csv", 2, false);
    formats::shots::read(Path::new(&f)).unwrap()
}

#[test]
fn degenerate_no_groups() {
    let d = tempfile::tempdir().unwrap();
    let mut s = usual(d.path());
    for x in &mut s {
        x.group = None;
    }
    let e = calibrate_fails(d.path(), &s);
    assert!(e.contains("no same-direction groups"), "{e}");
}

#[test]
fn degenerate_a_group_of_two() {
    let d = tempfile::tempdir().unwrap();
    let mut s = usual(d.path());
    // Keep 2 shots of group 1, the others become free shots.
    let mut kept = 0;
    for x in &mut s {
        if x.group == Some(1) {
            kept += 1;
            if kept > 2 {
                x.group = None;
            }
        }
    }
    let e = calibrate_fails(d.path(), &s);
    assert!(e.contains("group 1 has 2 shot(s), need at least 3"), "{e}");
}

/// 24 directions on a Fibonacci sphere.
fn sphere(i: usize, n: usize) -> Vector3<f64> {
    let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
    let r = (1.0 - z * z).sqrt();
    let t = i as f64 * std::f64::consts::PI * (3.0 - 5f64.sqrt());
    Vector3::new(r * t.cos(), r * t.sin(), z)
}

#[test]
fn degenerate_all_shots_in_one_plane() {
    // The device only ever turned about its body z axis: gravity stays in one plane of the
    // accelerometer.
    let d = tempfile::tempdir().unwrap();
    let n = 24;
    let s: Vec<Shot> = (0..n)
        .map(|i| {
            let t = i as f64 * 2.0 * std::f64::consts::PI / n as f64;
            let g = Vector3::new(t.cos(), t.sin(), 0.0);
            Shot {
                g,
                m: sphere(i, n),
                group: (i >= 16).then_some(0),
                temp_c: None,
            }
        })
        .collect();
    let e = calibrate_fails(d.path(), &s);
    assert!(e.contains("one plane"), "{e}");
}

#[test]
fn degenerate_fields_nearly_parallel() {
    // A dip of 88 deg (near a magnetic pole): the field 2 deg from gravity in every shot,
    // the device in spread-out attitudes (golden-ratio sequences of Euler angles): no
    // heading.
    let d = tempfile::tempdir().unwrap();
    let n = 24;
    let dip = 88f64.to_radians();
    let down = Vector3::new(0.0, 0.0, 1.0);
    let f = Vector3::new(dip.cos(), 0.0, dip.sin());
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    let s: Vec<Shot> = (0..n)
        .map(|i| {
            let u = |k: f64| ((i as f64 + 1.0) * golden * k).fract() * std::f64::consts::TAU;
            let c = Rotation3::from_euler_angles(u(1.0), u(2.0) / 2.0, u(3.0));
            Shot {
                g: c.inverse() * down,
                m: c.inverse() * f,
                group: (i >= 16).then_some(0),
                temp_c: None,
            }
        })
        .collect();
    let e = calibrate_fails(d.path(), &s);
    assert!(e.contains("nearly parallel"), "{e}");
}

const SMALL: &str = r#"
name = "small"
seed = 3
trials = 3
[shots]
pointing_misalignment_deg = 1.0
[[methods]]
stage = "ellipsoid"
[[methods]]
stage = "joint"
[sweep]
[[sweep.axes]]
key = "shots.per_group"
values = [4, 8]
"#;

#[test]
fn field_experiment_writes_tables_and_figures_independent_of_threads() {
    let d = tempfile::tempdir().unwrap();
    let exp = p(d.path(), "small.toml");
    std::fs::write(&exp, SMALL).unwrap();
    let run = |threads: &str, out: &str| {
        let o = incal()
            .env("RAYON_NUM_THREADS", threads)
            .args(["field", "--experiment", &exp, "--out", out])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8(o.stdout).unwrap()
    };
    let (a, b) = (p(d.path(), "one"), p(d.path(), "two"));
    let text = run("1", &a);
    run("2", &b);
    assert!(text.contains("joint / floor"), "{text}");
    for f in [
        "summary.md",
        "summary.csv",
        "trials.csv",
        "loo_vs_shots_per_group.svg",
    ] {
        let x = std::fs::read(Path::new(&a).join(f)).unwrap();
        let y = std::fs::read(Path::new(&b).join(f)).unwrap();
        assert_eq!(x, y, "{f} differs between 1 and 2 threads");
    }
    let md = std::fs::read_to_string(Path::new(&a).join("summary.md")).unwrap();
    for want in [
        "noise floor (true calibration)",
        "stand (Method I joint), named axis",
        "stand (Method I joint), true axis",
        "stand (vector calibration), named axis",
        "stand (vector calibration), true axis",
        "/ floor",
    ] {
        assert!(md.contains(want), "missing `{want}`");
    }
    // 2 cells x 3 trials x (2 methods + floor + 2 stand methods x 2 axes) records.
    let trials = std::fs::read_to_string(Path::new(&a).join("trials.csv")).unwrap();
    assert_eq!(trials.lines().count(), 1 + 2 * 3 * 7);
}

#[test]
fn field_experiment_refuses_a_layout_without_groups() {
    let d = tempfile::tempdir().unwrap();
    let exp = p(d.path(), "bad.toml");
    std::fs::write(
        &exp,
        "name = \"bad\"\n[shots]\nfree = 12\ngroups = 0\n[[methods]]\nstage = \"joint\"\n",
    )
    .unwrap();
    let e = fails(&["field", "--experiment", &exp, "--out", &p(d.path(), "o")]);
    assert!(e.contains("shots.groups = 0"), "{e}");
}

/// `incal calibrate --method field`: on a shots file it is `calibrate-field` through the
/// common door (the same parameter file), on a stand file the reference-free calibration of
/// the stand's readings; the wrong combinations are clear errors.
#[test]
fn field_method_through_calibrate_on_shots_and_on_a_stand() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let f = |n: &str| d.join(n).display().to_string();
    // `calibrate ARGS --data DATA --out c.json`, which must fail: its stderr
    let refused = |args: &[&str], data: &str| {
        let out = f("c.json");
        let mut v = vec!["calibrate"];
        v.extend_from_slice(args);
        v.extend(["--data", data, "--out", &out]);
        fails(&v)
    };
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
    let e = refused(&["--method", "trr"], &f("shots.csv"));
    assert!(
        e.contains("shots file") && e.contains("--method field"),
        "{e}"
    );
    let e = refused(&["--method", "field"], &f("shots.csv"));
    assert!(e.contains("--axis"), "{e}");
    // a setting of another method is refused as on a stand
    let e = refused(
        &["--method", "field", "--axis", "z", "--objective", "tilt"],
        &f("shots.csv"),
    );
    assert!(
        e.contains("--objective") && e.contains("method `field`"),
        "{e}"
    );

    ok(&[
        "simulate",
        "--experiment",
        "experiments/paper.toml",
        "--seed",
        "5",
        "--out",
        &f("stand.csv"),
    ]);
    let e = refused(&["--method", "field", "--axis", "y"], &f("stand.csv"));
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

/// Shots of the groups only (no free shots): the joint refinement runs out of its budget
/// (issue 21 item 6). Written to `name` in `dir`.
fn groups_only(dir: &Path, name: &str) -> String {
    let all = simulate(dir, "all.csv", 7, false);
    let text = std::fs::read_to_string(&all).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let gcol = header.split(',').position(|c| c == "group").unwrap();
    let mut o = format!("{header}\n");
    for l in lines.filter(|l| l.split(',').nth(gcol) != Some("-1")) {
        o += l;
        o.push('\n');
    }
    let f = p(dir, name);
    std::fs::write(&f, o).unwrap();
    f
}

/// A field calibration that did not converge is written, but exits 2 (as the stand
/// `calibrate` does) unless accepted; `loo` on such shots exits 2 and counts every fold
/// whose refit did not converge as failed, out of the mean.
#[test]
fn an_unconverged_field_calibration_exits_2() {
    let d = tempfile::tempdir().unwrap();
    let g = groups_only(d.path(), "g.csv");
    let out = p(d.path(), "p.json");
    let run = |args: &[&str]| incal().args(args).output().unwrap();
    let r = run(&[
        "calibrate-field",
        "--shots",
        &g,
        "--axis",
        "z",
        "--out",
        &out,
    ]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("did not converge"), "{err}");
    assert!(Path::new(&out).exists(), "the file is written");
    let r = run(&[
        "calibrate-field",
        "--shots",
        &g,
        "--axis",
        "z",
        "--out",
        &out,
        "--accept-degenerate",
    ]);
    assert_eq!(r.status.code(), Some(0));
    let r = run(&[
        "calibrate",
        "--method",
        "field",
        "--data",
        &g,
        "--axis",
        "z",
        "--out",
        &out,
    ]);
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    // every fold's refit starts at the unconverged solution and fails too: no accuracy
    let r = run(&["loo", "--shots", &g, "--axis", "z", "--json"]);
    let err = String::from_utf8_lossy(&r.stderr);
    assert_eq!(r.status.code(), Some(2), "{err}");
    assert!(err.contains("folds could be scored"), "{err}");
}

/// No command writes over one of its inputs: the input is untouched and the error names it.
#[test]
fn no_command_writes_over_its_input() {
    let d = tempfile::tempdir().unwrap();
    let s = simulate(d.path(), "m.csv", 3, false);
    let exp = p(d.path(), "e.toml");
    std::fs::copy(root().join("experiments/field.toml"), &exp).unwrap();
    let stand_exp = p(d.path(), "paper.toml");
    std::fs::copy(root().join("experiments/paper.toml"), &stand_exp).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["calibrate-field", "--shots", &s, "--axis", "z", "--out", &s],
            &s,
        ),
        (
            vec![
                "calibrate",
                "--method",
                "field",
                "--data",
                &s,
                "--axis",
                "z",
                "--out",
                &s,
            ],
            &s,
        ),
        (
            vec!["simulate", "--experiment", &stand_exp, "--out", &stand_exp],
            &stand_exp,
        ),
        (
            vec!["simulate-shots", "--experiment", &exp, "--out", &exp],
            &exp,
        ),
    ];
    for (args, input) in cases {
        let before = std::fs::read(input).unwrap();
        let r = incal().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.contains("the output is the input file"),
            "{args:?}: {err}"
        );
        assert_eq!(std::fs::read(input).unwrap(), before, "{args:?}");
    }
}

/// The field commands end quietly on a closed output pipe (exit 0, nothing on stderr) and
/// report a full device as an error (exit 1), never a panic (101).
#[test]
fn field_commands_on_closed_pipes_and_full_devices() {
    use std::process::{Command as Std, Stdio};
    let d = tempfile::tempdir().unwrap();
    let s = simulate(d.path(), "s.csv", 3, false);
    let params = p(d.path(), "p.json");
    ok(&[
        "calibrate-field",
        "--shots",
        &s,
        "--axis",
        "z",
        "--out",
        &params,
    ]);
    let out = p(d.path(), "o.csv");
    let pf = p(d.path(), "p2.json");
    let cases: Vec<Vec<&str>> = vec![
        vec!["simulate-shots", "--out", &out],
        vec!["simulate-shots"],
        vec!["loo", "--shots", &s, "--axis", "z", "--json"],
        vec!["loo", "--shots", &s, "--axis", "z"],
        vec![
            "calibrate-field",
            "--shots",
            &s,
            "--axis",
            "z",
            "--out",
            &pf,
        ],
        vec!["angles-field", "--shots", &s, "--params", &params],
    ];
    let bin = assert_cmd::cargo::cargo_bin("incal");
    for args in &cases {
        let mut child = Std::new(&bin)
            .current_dir(root())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let r = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(0), "{args:?} | true: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        if let Ok(full) = std::fs::OpenOptions::new().write(true).open("/dev/full") {
            let r = Std::new(&bin)
                .current_dir(root())
                .args(args)
                .stdout(full)
                .stderr(Stdio::piped())
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&r.stderr);
            assert_eq!(r.status.code(), Some(1), "{args:?} >/dev/full: {err}");
            assert!(err.contains("No space left"), "{args:?}: {err}");
        }
    }
}

/// A field parameter file is validated as a stand one is: a near-singular K, an absurd
/// entry, an unknown key, an unknown stage, a dip outside [-90, 90] are each an error naming
/// the file and the key (issue 21 item 7), never angles computed from them.
#[test]
fn bad_field_parameter_files_are_errors_naming_the_key() {
    let d = tempfile::tempdir().unwrap();
    let fixtures = root().join("crates/formats/tests/fixtures");
    let good = std::fs::read_to_string(fixtures.join("field.json")).unwrap();
    let shots = fixtures.join("field_shots.csv").display().to_string();
    let k33 = "0.037782196603881095, 1.0275917504809844]";
    let cases = [
        (k33, "0.037782196603881095, 1e-17]", "mag.k_row_major"),
        (
            "\"o\": [-0.15868016519491326,",
            "\"o\": [1e308,",
            "mag.o[0]",
        ),
        (
            "\"dip_known\": false,",
            "\"dip_known\": false, \"bogus\": 1,",
            "bogus",
        ),
        ("\"stage\": \"joint\"", "\"stage\": \"bogus\"", "stage"),
        (
            "\"dip_deg\": 59.95092395917706",
            "\"dip_deg\": 500",
            "dip_deg",
        ),
        ("\"axis\": \"z\"", "\"axis\": \"w\"", "axis"),
        (
            "\"format\": \"incal-field/1\"",
            "\"format\": \"incal-field/9\"",
            "format",
        ),
    ];
    for (from, to, key) in cases {
        assert!(good.contains(from), "{from}");
        let f = d.path().join("p.json");
        std::fs::write(&f, good.replacen(from, to, 1)).unwrap();
        let f = f.display().to_string();
        let err = fails(&["angles-field", "--shots", &shots, "--params", &f]);
        assert!(err.contains(&f), "{to}: {err}");
        assert!(err.contains(&format!("`{key}")), "{to}: {err}");
        assert!(!err.contains("panicked"), "{to}: {err}");
    }
    // the file itself reads
    let f = d.path().join("good.json");
    std::fs::write(&f, &good).unwrap();
    ok(&[
        "angles-field",
        "--shots",
        &shots,
        "--params",
        f.to_str().unwrap(),
    ]);
}

/// Every shot written twice: a warning naming the shots on stderr, the sets as data, and
/// the leave-one-out of the shots once (the same fit: to 1e-9 deg, far above the solver's
/// stopping differences, measured 1e-15, and far below the accuracy, about 0.2 deg).
#[test]
fn duplicated_shots_are_warned_about_and_leave_their_fold() {
    let d = tempfile::tempdir().unwrap();
    let s = simulate(d.path(), "s.csv", 7, false);
    let text = std::fs::read_to_string(&s).unwrap();
    let mut lines = text.lines();
    let mut twice = format!("{}\n", lines.next().unwrap());
    for l in lines {
        twice += &format!("{l}\n{l}\n");
    }
    let s2 = p(d.path(), "s2.csv");
    std::fs::write(&s2, twice).unwrap();
    let loo = |f: &str| {
        let r = incal()
            .args(["loo", "--shots", f, "--axis", "z", "--json"])
            .output()
            .unwrap();
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        let v: serde_json::Value = serde_json::from_slice(&r.stdout).unwrap();
        (v, String::from_utf8(r.stderr).unwrap())
    };
    let (once, e1) = loo(&s);
    let (two, e2) = loo(&s2);
    assert!(!e1.contains("identical readings"), "{e1}");
    assert!(
        e2.contains("24 set(s) of shots with identical readings (shots 1, 2;"),
        "{e2}"
    );
    assert_eq!(two["duplicates"].as_array().unwrap().len(), 24);
    let (a, b) = (
        once["loo_mean_deg"].as_f64().unwrap(),
        two["loo_mean_deg"].as_f64().unwrap(),
    );
    assert!((a - b).abs() < 1e-9, "{a} vs {b}");
}

//! The real binary on real files: simulate, angles, calibrate, evaluate, and bad input.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn incal() -> Command {
    let mut c = Command::cargo_bin("incal").unwrap();
    c.current_dir(root());
    c
}

fn simulate(args: &[&str]) -> Vec<u8> {
    let out = incal().arg("simulate").args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn simulate_is_reproducible_and_the_clean_twin_keeps_positions() {
    let a = simulate(&["--positions", "50", "--seed", "7"]);
    let b = simulate(&["--positions", "50", "--seed", "7"]);
    let c = simulate(&["--positions", "50", "--seed", "8"]);
    let clean = simulate(&["--positions", "50", "--seed", "7", "--noiseless"]);
    assert_eq!(a, b, "same seed, same bytes");
    assert_ne!(a, c, "another seed differs");
    // the references (inc_deg, az_deg, tf_deg: last three columns) are identical in the
    // clean twin; the raw outputs differ
    let tail = |s: &[u8]| -> Vec<String> {
        String::from_utf8_lossy(s)
            .lines()
            .map(|l| l.split(',').skip(7).collect::<Vec<_>>().join(","))
            .collect()
    };
    assert_eq!(tail(&a), tail(&clean));
    assert_ne!(a, clean);
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn fails_with(args: &[&str], needle: &str) {
    let out = incal().args(args).output().unwrap();
    assert!(!out.status.success(), "expected failure for {args:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains(needle), "stderr {err:?} lacks {needle:?}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_stand_files_are_clear_errors() {
    let d = tempfile::tempdir().unwrap();
    let head = "gx,gy,gz,mx,my,mz,temp_c,inc_deg,az_deg,tf_deg\n";
    let good = "0.1,0.2,9.8,0.3,0.1,0.5,,10,20,30\n";
    let cases = [
        ("empty.csv", String::new(), "the file is empty".to_string()),
        (
            "missing.csv",
            "gx,gy,gz,mx,my,inc_deg,az_deg\n1,2,3,4,5,6,7\n".into(),
            "line 1: missing required column `mz`".into(),
        ),
        (
            "word.csv",
            format!("{head}{good}0.1,abc,9.8,0.3,0.1,0.5,,10,20,30\n"),
            "line 3, column 2 (`gy`): `abc` is not a number".into(),
        ),
        (
            "nan.csv",
            format!("{head}{good}0.1,0.2,NaN,0.3,0.1,0.5,,10,20,30\n"),
            "line 3, column 3 (`gz`): `NaN` is not finite".into(),
        ),
        (
            "inf.csv",
            format!("{head}0.1,0.2,9.8,0.3,0.1,inf,,10,20,30\n"),
            "line 2, column 6 (`mz`): `inf` is not finite".into(),
        ),
        (
            "fields.csv",
            format!("{head}{good}0.1,0.2,9.8,0.3\n"),
            "line 3: expected 10 fields (as in the header), found 4".into(),
        ),
        (
            "header.csv",
            head.to_string(),
            "the file has a header but no positions".into(),
        ),
    ];
    for (name, text, needle) in cases {
        let p = write(d.path(), name, &text);
        let ps = p.to_str().unwrap();
        fails_with(&["angles", "--data", ps], &format!("{ps}: {needle}"));
        fails_with(
            &[
                "calibrate",
                "--data",
                ps,
                "--out",
                d.path().join("o.json").to_str().unwrap(),
            ],
            &needle,
        );
    }
}

#[test]
fn calibrate_then_evaluate_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let train = d.path().join("train.csv");
    let test = d.path().join("test.csv");
    let clean = d.path().join("clean.csv");
    let params = d.path().join("p.json");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    simulate(&["--seed", "7", "--out", &s(&train)]);
    simulate(&["--seed", "7", "--role", "test", "--out", &s(&test)]);
    simulate(&[
        "--seed",
        "7",
        "--role",
        "test",
        "--noiseless",
        "--out",
        &s(&clean),
    ]);
    incal()
        .args([
            "calibrate",
            "--objective",
            "tilt",
            "--data",
            &s(&train),
            "--out",
            &s(&params),
        ])
        .assert()
        .success();
    let eval = |data: &Path| -> serde_json::Value {
        let out = incal()
            .args([
                "evaluate",
                "--params",
                &s(&params),
                "--data",
                &s(data),
                "--json",
            ])
            .output()
            .unwrap();
        assert!(out.status.success());
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let noisy = eval(&test);
    let cl = eval(&clean);
    let m = |v: &serde_json::Value| v["inclination"]["mean"].as_f64().unwrap();
    assert_eq!(noisy["positions"], 25);
    for k in ["mean", "std", "min", "max", "rms", "p95"] {
        assert!(noisy["inclination"][k].is_f64(), "{k}");
    }
    assert!(noisy["azimuth"].is_null(), "a tilt-only fit has no azimuth");
    assert!(m(&cl) < m(&noisy), "clean {} < noisy {}", m(&cl), m(&noisy));
    // angles with the parameters runs and reports the corrected errors
    incal()
        .args([
            "angles",
            "--data",
            &s(&test),
            "--params",
            &s(&params),
            "--summary",
        ])
        .assert()
        .success();
    // the azimuth objective refuses the tilt set's near-vertical positions...
    fails_with(
        &[
            "calibrate",
            "--objective",
            "azimuth",
            "--data",
            &s(&train),
            "--out",
            &s(&params),
        ],
        "have INC < 9 deg",
    );
    // ... and drops them on request
    incal()
        .args([
            "calibrate",
            "--objective",
            "joint",
            "--data",
            &s(&train),
            "--drop-near-vertical",
            "--out",
            &s(&params),
        ])
        .assert()
        .success();
    // a broken parameter file names its line and column
    let bad = write(
        d.path(),
        "bad.json",
        "{\"format\": \"incal-params/1\",\n \"calibration\": 3}",
    );
    fails_with(
        &["evaluate", "--params", &s(&bad), "--data", &s(&test)],
        "bad.json: line 2, column",
    );
}

/// A solve that hits its evaluation budget still writes its parameters, and says so.
#[test]
fn a_solve_cut_short_still_writes_its_parameters() {
    let d = tempfile::tempdir().unwrap();
    let train = d.path().join("train.csv");
    let params = d.path().join("p.json");
    let s = |p: &Path| p.to_str().unwrap().to_string();
    simulate(&["--seed", "3", "--out", &s(&train)]);
    let out = incal()
        .args([
            "calibrate",
            "--objective",
            "tilt",
            "--data",
            &s(&train),
            "--max-nfev",
            "2",
            "--out",
            &s(&params),
        ])
        .output()
        .unwrap();
    // written, but a script must be able to tell it from a good fit: exit status 2
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--accept-degenerate"));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("max_nfev reached"), "{text}");
    assert!(text.contains("did not converge"), "{text}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&params).unwrap()).unwrap();
    assert_eq!(json["report"]["stages"][0]["success"], false);
    assert!(json["calibration"]["acc"]["Kg_row_major"][2].is_array());
}

/// Degenerate stands are written but rejected (exit 2) unless accepted: 100 copies of one
/// position leave all but one direction of P_g undetermined.
#[test]
fn a_degenerate_stand_exits_2_unless_accepted() {
    let d = tempfile::tempdir().unwrap();
    let row =
        "gx,gy,gz,mx,my,mz,temp_c,inc_deg,az_deg,tf_deg\n1.0,2.0,9.5,0.3,0.1,0.6,,12.0,40.0,30.0\n";
    let mut text = String::from(row);
    for _ in 0..99 {
        text.push_str(row.lines().nth(1).unwrap());
        text.push('\n');
    }
    let data = write(d.path(), "same.csv", &text);
    let params = d.path().join("p.json");
    let run = |extra: &[&str]| {
        incal()
            .args([
                "calibrate",
                "--data",
                data.to_str().unwrap(),
                "--out",
                params.to_str().unwrap(),
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(params.exists());
    let out = run(&["--accept-degenerate"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // an RBF network on duplicated rows has an exactly singular kernel: rejected too
    let out = run(&["--method", "rbf"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The output may not be one of the inputs: the stand data would be overwritten.
#[test]
fn an_output_that_is_an_input_is_refused() {
    let d = tempfile::tempdir().unwrap();
    let train = d.path().join("train.csv");
    simulate(&["--seed", "3", "--out", train.to_str().unwrap()]);
    let before = std::fs::read(&train).unwrap();
    let out = incal()
        .args([
            "calibrate",
            "--data",
            train.to_str().unwrap(),
            "--out",
            train.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert_eq!(
        std::fs::read(&train).unwrap(),
        before,
        "the stand file is untouched"
    );
}

/// Sizes are checked before anything is allocated.
#[test]
fn absurd_sizes_are_clear_errors() {
    let out = incal()
        .args(["simulate", "--positions", "18446744073709551615"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("limit"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A closed output pipe (`| head`) ends the program quietly with status 0, and an
/// unwritable stderr is no reason to panic (status 1, not 101).
#[test]
fn closed_pipes_and_full_devices_do_not_panic() {
    use std::process::{Command as Std, Stdio};
    let bin = assert_cmd::cargo::cargo_bin("incal");
    // 200,000 positions are ~30 MB of CSV, far beyond a pipe's buffer: the writes after
    // the reader is gone fail with EPIPE
    let mut child = Std::new(&bin)
        .current_dir(root())
        .args(["simulate", "--positions", "200000"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    if let (Ok(o), Ok(e)) = (
        std::fs::OpenOptions::new().write(true).open("/dev/full"),
        std::fs::OpenOptions::new().write(true).open("/dev/full"),
    ) {
        let status = Std::new(&bin)
            .args(["angles", "--data", "/nonexistent/stand.csv"])
            .stdout(o)
            .stderr(e)
            .status()
            .unwrap();
        assert_eq!(status.code(), Some(1));
    }
}

/// Commands keep their outputs apart: a sweep refuses a folder `reproduce` wrote, and
/// `reproduce` a sweep's, before any work.
#[test]
fn sweep_and_reproduce_refuse_each_others_folders() {
    let d = tempfile::tempdir().unwrap();
    let paper = root().join("experiments/paper.toml");
    let rep = d.path().join("rep");
    std::fs::create_dir_all(&rep).unwrap();
    std::fs::write(rep.join("table.md"), "x").unwrap();
    let out = incal()
        .args([
            "sweep",
            paper.to_str().unwrap(),
            "--out",
            rep.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("incal reproduce"));
    let sw = d.path().join("sw");
    std::fs::create_dir_all(&sw).unwrap();
    std::fs::write(sw.join("summary.md"), "x").unwrap();
    let out = incal()
        .args([
            "reproduce",
            "--experiment",
            paper.to_str().unwrap(),
            "--out",
            sw.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("incal sweep"));
}

/// An error wrapped by another layer is printed once: the chain does not repeat the
/// solver's message ("TRR solver: X: X" before), and the exit status is 1.
#[test]
fn error_chains_do_not_repeat_their_text() {
    let d = tempfile::tempdir().unwrap();
    let stand = d.path().join("s.csv");
    let out = incal()
        .args(["simulate", "--positions", "30", "--out"])
        .arg(&stand)
        .output()
        .unwrap();
    assert!(out.status.success());
    // the solver's own check (its message prefixed once), and a setting refused before any
    // solver runs, naming the flag
    for (flags, needle, solver) in [
        (vec!["--tol", "1e-30"], "must be >= machine epsilon", 1),
        (
            vec!["--max-nfev", "0"],
            "--max-nfev: must be at least 1, got 0",
            0,
        ),
    ] {
        let out = incal()
            .arg("calibrate")
            .arg("--data")
            .arg(&stand)
            .args(&flags)
            .arg("--out")
            .arg(d.path().join("p.json"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{flags:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.matches(needle).count(), 1, "{err}");
        assert_eq!(err.matches("TRR solver").count(), solver, "{err}");
    }
}

/// `simulate` never writes a stand file its own reader refuses, and `--plan` refuses zero
/// cores per shard (issue 21 item 12).
#[test]
fn simulate_refuses_unreadable_readings_and_plan_refuses_zero_cores() {
    let d = tempfile::tempdir().unwrap();
    let exp = d.path().join("e.toml");
    std::fs::write(&exp, "name = \"e\"\n[scenario]\nnoise.sigma_g = 1e300\n").unwrap();
    let out = d.path().join("s.csv");
    let o = incal()
        .args(["simulate", "--experiment"])
        .arg(&exp)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("e.toml") && err.contains("noise.sigma_g") && err.contains("1e15"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
    let o = incal()
        .args([
            "sweep",
            "experiments/paper.toml",
            "--plan",
            "--cores-per-shard",
            "0",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "clap's usage error");
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("--cores-per-shard"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

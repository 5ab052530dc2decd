//! `incal sweep --shard K/N` and `incal merge` through the real binary, each shard its own
//! process: the merge of 1 and of 4 shards is byte-identical to a plain `incal sweep`
//! (timings aside), resume of a shard keeps its pieces, and the merge refuses a missing,
//! a duplicated and a foreign shard with messages naming them.

use assert_cmd::Command;
use std::path::Path;

const TINY: &str = r#"
name = "tiny"
seed = 11
trials = 6
[scenario]
train_positions = 20
test_positions = 8
[[methods]]
label = "Method I P_g"
method = "trr"
objective = "tilt"
[[methods]]
label = "Method II P_g"
method = "sqp"
objective = "tilt"
[[methods]]
label = "RBF"
method = "rbf"
[sweep]
mode = "grid"
[[sweep.axes]]
key = "noise.sigma_g"
values = [0.001, 0.01, 0.03]
"#;

fn incal(dir: &Path, args: &[&str]) -> assert_cmd::assert::Assert {
    Command::cargo_bin("incal")
        .unwrap()
        .current_dir(dir)
        .env("RAYON_NUM_THREADS", "2")
        .args(args)
        .assert()
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn stderr(a: &assert_cmd::assert::Assert) -> String {
    String::from_utf8_lossy(&a.get_output().stderr).into_owned()
}

/// Every file a sweep writes but `timings.csv` (wall times), by name.
fn outputs(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "timings.csv")
        .map(|n| {
            let b = read(&dir.join(&n));
            (n, b)
        })
        .collect();
    v.sort();
    v
}

fn shards(dir: &Path, exp: &str, n: usize, prefix: &str) -> Vec<String> {
    (0..n)
        .map(|k| {
            let out = format!("{prefix}{k}");
            incal(
                dir,
                &["sweep", exp, "--shard", &format!("{k}/{n}"), "--out", &out],
            )
            .success();
            out
        })
        .collect()
}

#[test]
fn one_and_four_shards_merge_to_the_bytes_of_a_plain_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("tiny.toml"), TINY).unwrap();
    incal(d, &["sweep", "tiny.toml", "--out", "plain"]).success();
    let plain = outputs(&d.join("plain"));
    let names: Vec<&str> = plain.iter().map(|(n, _)| n.as_str()).collect();
    for f in ["trials.csv", "summary.csv", "summary.md"] {
        assert!(names.contains(&f), "{f} missing from {names:?}");
    }
    assert!(
        names.iter().any(|n| n.ends_with(".svg")),
        "no figure: {names:?}"
    );
    assert!(d.join("plain/timings.csv").exists());

    for n in [1, 4] {
        let dirs = shards(d, "tiny.toml", n, &format!("s{n}-"));
        let out = format!("merged{n}");
        let mut args = vec!["merge"];
        args.extend(dirs.iter().map(String::as_str));
        args.extend(["--out", &out]);
        incal(d, &args).success();
        let merged = outputs(&d.join(&out));
        assert_eq!(
            merged.iter().map(|x| &x.0).collect::<Vec<_>>(),
            plain.iter().map(|x| &x.0).collect::<Vec<_>>(),
            "{n} shards: the same files"
        );
        for ((name, a), (_, b)) in merged.iter().zip(&plain) {
            assert!(a == b, "{n} shards: {name} differs from the plain sweep's");
        }
        assert!(d.join(&out).join("timings.csv").exists());
    }

    // the shards' own records do not depend on N: shard 0/1 holds what 0..3 of 4 hold
    let one = read(&d.join("s1-0/records.csv"));
    let mut four = Vec::new();
    for k in 0..4 {
        let b = read(&d.join(format!("s4-{k}/records.csv")));
        let text = String::from_utf8(b).unwrap();
        let mut lines = text.lines();
        let header = lines.next().unwrap().to_string();
        if k == 0 {
            four.push(header);
        }
        four.extend(lines.map(String::from));
    }
    let one = String::from_utf8(one).unwrap();
    assert_eq!(
        one.lines().collect::<Vec<_>>(),
        four.iter().map(String::as_str).collect::<Vec<_>>()
    );
}

#[test]
fn a_shard_resumes_its_pieces_and_refuses_another_shards_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("tiny.toml"), TINY).unwrap();
    incal(d, &["sweep", "tiny.toml", "--shard", "1/3", "--out", "a"]).success();
    let before = read(&d.join("a/records.csv"));
    let a = incal(
        d,
        &[
            "sweep",
            "tiny.toml",
            "--shard",
            "1/3",
            "--out",
            "a",
            "--resume",
        ],
    )
    .success();
    let out = String::from_utf8_lossy(&a.get_output().stdout).into_owned();
    assert!(!out.contains(" 0 pieces resumed"), "{out}");
    assert_eq!(read(&d.join("a/records.csv")), before);
    let e = incal(
        d,
        &[
            "sweep",
            "tiny.toml",
            "--shard",
            "2/3",
            "--out",
            "a",
            "--resume",
        ],
    )
    .failure();
    let msg = stderr(&e);
    assert!(
        msg.contains("holds shard 1/3") && msg.contains("not shard 2/3"),
        "{msg}"
    );
    let e = incal(d, &["sweep", "tiny.toml", "--shard", "3/3", "--out", "b"]).failure();
    assert!(
        stderr(&e).contains("K must be less than N"),
        "{}",
        stderr(&e)
    );
}

#[test]
fn merge_refuses_missing_duplicated_and_foreign_shards_naming_them() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("tiny.toml"), TINY).unwrap();
    std::fs::write(d.join("other.toml"), TINY.replace("seed = 11", "seed = 12")).unwrap();
    shards(d, "tiny.toml", 3, "s");
    incal(
        d,
        &["sweep", "other.toml", "--shard", "1/3", "--out", "foreign"],
    )
    .success();

    // missing: shard 2 left out
    let e = incal(d, &["merge", "s0", "s1", "--out", "m"]).failure();
    let msg = stderr(&e);
    assert!(
        msg.contains("missing") && msg.contains("shard 2/3 not given") && msg.contains("cell 2"),
        "{msg}"
    );
    // duplicated: shard 1 twice (under another folder name)
    let copy = d.join("s1-copy");
    std::fs::create_dir_all(&copy).unwrap();
    for f in [
        "shard.json",
        "records.csv",
        "experiment.toml",
        "timings.json",
    ] {
        std::fs::copy(d.join("s1").join(f), copy.join(f)).unwrap();
    }
    let e = incal(d, &["merge", "s0", "s1", "s1-copy", "s2", "--out", "m"]).failure();
    let msg = stderr(&e);
    assert!(
        msg.contains("s1 (shard 1/3) and s1-copy (shard 1/3) both hold cell"),
        "{msg}"
    );
    // foreign: shard 1 of another plan
    let e = incal(d, &["merge", "s0", "foreign", "s2", "--out", "m"]).failure();
    let msg = stderr(&e);
    assert!(msg.contains("foreign: shard 1/3 of another plan"), "{msg}");
    // damaged records: the checksum names the folder and file
    let rec = d.join("s2/records.csv");
    let mut b = read(&rec);
    let last = b.len() - 2;
    b[last] = if b[last] == b'1' { b'2' } else { b'1' };
    std::fs::write(&rec, b).unwrap();
    let e = incal(d, &["merge", "s0", "s1", "s2", "--out", "m"]).failure();
    let msg = stderr(&e);
    assert!(
        msg.contains("s2: records.csv does not match its manifest"),
        "{msg}"
    );
    shards(d, "tiny.toml", 3, "t");
    // an edited experiment.toml in a shard listed after the first: its checksum names it
    let exp = d.join("t2/experiment.toml");
    let edited = format!("{}\n# edited\n", String::from_utf8_lossy(&read(&exp)));
    std::fs::write(&exp, &edited).unwrap();
    let e = incal(d, &["merge", "t0", "t1", "t2", "--out", "m"]).failure();
    let msg = stderr(&e);
    assert!(
        msg.contains("t2: experiment.toml does not match its manifest"),
        "{msg}"
    );
    // ... and with its manifest's checksum rewritten to match (tampering, not damage): the
    // texts differ, which the merge names too
    let man = d.join("t2/shard.json");
    let mut m: serde_json::Value = serde_json::from_slice(&read(&man)).unwrap();
    let old = m["files"]["experiment.toml"].clone();
    m["files"]["experiment.toml"]["bytes"] = serde_json::json!(edited.len());
    m["files"]["experiment.toml"]["fnv1a"] =
        serde_json::json!(format!("{:016x}", harness::stats::fnv1a(edited.as_bytes())));
    assert_ne!(old, m["files"]["experiment.toml"]);
    std::fs::write(&man, serde_json::to_vec(&m).unwrap()).unwrap();
    let e = incal(d, &["merge", "t0", "t1", "t2", "--out", "m"]).failure();
    let msg = stderr(&e);
    assert!(
        msg.contains("t2") && msg.contains("experiment.toml differs from t0/experiment.toml"),
        "{msg}"
    );
    // not a shard at all
    let e = incal(d, &["merge", "s0", "nowhere", "--out", "m"]).failure();
    assert!(
        stderr(&e).contains("nowhere: not a finished shard"),
        "{}",
        stderr(&e)
    );
    assert!(!d.join("m").exists(), "nothing written on a refused merge");
}

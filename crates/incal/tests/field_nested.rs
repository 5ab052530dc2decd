//! `incal loo --nonlinear auto` reports the nested leave-one-out: the same figure as an
//! explicit outer loop that runs `calibrate-field --nonlinear auto` on each fold's 23
//! training shots and scores the held-out shot with `angles-field`.

use assert_cmd::Command;
use std::path::PathBuf;

fn incal() -> Command {
    Command::cargo_bin("incal").expect("the incal binary")
}

fn direction(inc_deg: f64, az_deg: f64) -> [f64; 3] {
    let (i, a) = (inc_deg.to_radians(), az_deg.to_radians());
    [i.sin() * a.cos(), i.sin() * a.sin(), i.cos()]
}

fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let c = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let cn = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
    let d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    cn.atan2(d).to_degrees()
}

#[test]
fn loo_auto_is_an_outer_loop_of_calibrate_field_auto() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../data/real_shots/ab.csv");
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().to_string();
    let rows: Vec<String> = lines
        .filter(|l| !l.trim().is_empty())
        .map(str::to_string)
        .collect();
    let group = |r: &String| r.rsplit(',').next().unwrap().trim().parse::<i64>().unwrap();

    let out = incal()
        .args([
            "loo",
            "--axis",
            "y",
            "--nonlinear",
            "auto",
            "--json",
            "--shots",
        ])
        .arg(&data)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["nested"], true);
    let reported = v["loo_mean_deg"].as_f64().unwrap();

    let dir = tempfile::tempdir().unwrap();
    let mut errors = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        let gi = group(row);
        if gi < 0 {
            continue;
        }
        let train = dir.path().join(format!("train{i}.csv"));
        let mut t = header.clone() + "\n";
        for (j, r) in rows.iter().enumerate() {
            if j != i {
                t += r;
                t += "\n";
            }
        }
        std::fs::write(&train, t).unwrap();
        let params = dir.path().join(format!("p{i}.json"));
        let st = incal()
            .args([
                "calibrate-field",
                "--axis",
                "y",
                "--nonlinear",
                "auto",
                "--shots",
            ])
            .arg(&train)
            .arg("--out")
            .arg(&params)
            .output()
            .unwrap();
        assert!(
            st.status.success(),
            "{}",
            String::from_utf8_lossy(&st.stderr)
        );
        let ang = incal()
            .args(["angles-field", "--json", "--shots"])
            .arg(&data)
            .arg("--params")
            .arg(&params)
            .output()
            .unwrap();
        assert!(
            ang.status.success(),
            "{}",
            String::from_utf8_lossy(&ang.stderr)
        );
        let a: Vec<serde_json::Value> = serde_json::from_slice(&ang.stdout).unwrap();
        let d = |k: usize| {
            direction(
                a[k]["inc_deg"].as_f64().unwrap(),
                a[k]["az_deg"].as_f64().unwrap(),
            )
        };
        let mut rest = [0.0; 3];
        for (j, r) in rows.iter().enumerate() {
            if j != i && group(r) == gi {
                let w = d(j);
                for q in 0..3 {
                    rest[q] += w[q];
                }
            }
        }
        let e = angle_deg(d(i), rest);
        let per = v["per_shot"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["index"].as_u64() == Some(i as u64))
            .unwrap()["error_deg"]
            .as_f64()
            .unwrap();
        // The same fits; the file's K is inverted back and the angles pass through degrees:
        // agreement to round-off.
        assert!((e - per).abs() < 1e-7, "shot {i}: {e} vs {per}");
        errors.push(e);
    }
    assert_eq!(errors.len(), 16);
    let mean = errors.iter().sum::<f64>() / 16.0;
    assert!((mean - reported).abs() < 1e-7, "{mean} vs {reported}");
}

//! `incal survey`, the real binary on real files: ISCWSA example well #1 (the tables, the
//! workbook's semi-axes at TD, the figures), a calibration's covariance, and bad input.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn wells() -> PathBuf {
    root().join("experiments/wells")
}

fn incal() -> Command {
    let mut c = Command::cargo_bin("incal").unwrap();
    c.current_dir(root());
    c
}

/// Run `incal survey` with these arguments; (exit status, stdout, stderr).
fn survey(args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = incal().arg("survey").args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn os(s: &Path) -> &std::ffi::OsStr {
    s.as_os_str()
}

fn well1_args<'a>(traj: &'a Path, site: &'a Path, out: &'a Path) -> Vec<&'a std::ffi::OsStr> {
    vec![
        "--trajectory".as_ref(),
        os(traj),
        "--site".as_ref(),
        os(site),
        "--out".as_ref(),
        os(out),
    ]
}

fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap()
        .to_string()
}

#[test]
fn well1_writes_the_tables_the_workbooks_semi_axes_and_the_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("well1");
    let (traj, site) = (wells().join("well1.csv"), wells().join("well1_site.toml"));
    let (code, stdout, stderr) = survey(&well1_args(&traj, &site, &out));
    assert_eq!(code, 0, "{stderr}");
    // the workbook's TD semi-axes sqrt(hh, ll, aa) = 22.656 / 95.258 / 10.585 m (its
    // `well1_totals.csv`: aa = 112.0385 m^2, 10.5848 m), to the printed digits
    assert!(
        stdout.contains("high side 22.66 m, lateral 95.26 m, along hole 10.58 m"),
        "{stdout}"
    );
    assert!(stdout.contains("largest contributors at TD"), "{stdout}");
    assert!(stdout.contains("AMIL"), "{stdout}");
    assert_eq!(
        header(&out.join("stations.csv")),
        "md,north,east,tvd,nn,ee,vv,ne,nv,ev,hh,ll,aa,hl,ha,la"
    );
    assert_eq!(
        header(&out.join("sources.csv")),
        "md,source,nn,ee,vv,ne,nv,ev"
    );
    let stations = std::fs::read_to_string(out.join("stations.csv")).unwrap();
    assert_eq!(stations.lines().count(), 1 + 268, "one row per station");
    let td: Vec<f64> = stations
        .lines()
        .last()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(td[0], 8000.0);
    assert!(
        (td[11] - 9074.149787691387).abs() < 1e-4 * 9074.0,
        "ll {}",
        td[11]
    );
    let sources = std::fs::read_to_string(out.join("sources.csv")).unwrap();
    assert_eq!(
        sources.lines().count(),
        1 + 268 * 35,
        "every source at every station"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["stations"], 268);
    for f in ["semi_axes.svg", "plan_view.svg", "section_view.svg"] {
        let svg = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{f}"
        );
        assert!(svg.contains("(m)"), "{f}: axes with units");
    }
    let plan = std::fs::read_to_string(out.join("plan_view.svg")).unwrap();
    assert!(plan.contains("95%") && plan.contains("east (m)") && plan.contains("north (m)"));
    let section = std::fs::read_to_string(out.join("section_view.svg")).unwrap();
    assert!(section.contains("TVD (m)") && section.contains("vertical section (m)"));
    // no calibration files without --params
    assert!(!out.join("calibration_terms.json").exists());
    // running again into the same folder is fine
    let (code, _, stderr) = survey(&well1_args(&traj, &site, &out));
    assert_eq!(code, 0, "{stderr}");
}

#[test]
fn params_replace_the_sensor_terms_and_both_totals_are_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cal");
    let (traj, site) = (wells().join("well1.csv"), wells().join("well1_site.toml"));
    let params = wells().join("well1_calibration.json");
    let mut args = well1_args(&traj, &site, &out);
    args.extend(["--params".as_ref(), os(&params)]);
    let (code, stdout, stderr) = survey(&args);
    assert_eq!(code, 0, "{stderr}");
    assert!(
        stdout.contains("sensor terms from the calibration"),
        "{stdout}"
    );
    assert!(
        stdout.contains("calibration toolface: averaged"),
        "{stdout}"
    );
    let sources = std::fs::read_to_string(out.join("sources.csv")).unwrap();
    assert!(sources.contains(",CAL-E1,") && !sources.contains(",MBZ,"));
    assert!(out.join("calibration_terms.json").exists());
    assert!(out.join("calibration_summary.toml").exists());
    let semi = std::fs::read_to_string(out.join("semi_axes.svg")).unwrap();
    assert!(semi.contains("calibration terms") && semi.contains("total with the calibration"));
    let plan = std::fs::read_to_string(out.join("plan_view.svg")).unwrap();
    assert!(plan.contains("total with the calibration, 95%"));
}

/// A copy of well #1's files in a temporary folder with one edit.
fn edited(dir: &Path, file: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let p = dir.join(file);
    let s = std::fs::read_to_string(wells().join(file)).unwrap();
    std::fs::write(&p, edit(&s)).unwrap();
    p
}

#[test]
fn bad_input_exits_1_naming_the_file_line_or_key() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let (traj, site) = (wells().join("well1.csv"), wells().join("well1_site.toml"));

    // MD not increasing: line 4 of the file (header, 0, 30, then 30 again)
    let bad = edited(dir.path(), "well1.csv", |s| {
        s.replacen("\n60,0,0,60", "\n30,0,0,60", 1)
    });
    let (code, _, err) = survey(&well1_args(&bad, &site, &out));
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("Error: "), "{err}");
    assert!(
        err.contains("well1.csv") && err.contains("line 4") && err.contains("md"),
        "{err}"
    );

    // INC outside [0, 180]
    let bad = edited(dir.path(), "well1.csv", |s| {
        s.replacen("\n60,0,0,60", "\n60,181,0,60", 1)
    });
    let (code, _, err) = survey(&well1_args(&bad, &site, &out));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("line 4") && err.contains("inc_deg"), "{err}");

    // AZ not finite
    let bad = edited(dir.path(), "well1.csv", |s| {
        s.replacen("\n60,0,0,60", "\n60,0,NaN,60", 1)
    });
    let (code, _, err) = survey(&well1_args(&bad, &site, &out));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("line 4") && err.contains("az_deg"), "{err}");

    // an unknown site key, a missing one
    let bad = edited(dir.path(), "well1_site.toml", |s| {
        format!("{s}magnetic_model = \"BGGM\"\n")
    });
    let (code, _, err) = survey(&well1_args(&traj, &bad, &out));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("well1_site.toml") && err.contains("magnetic_model"),
        "{err}"
    );
    let bad = edited(dir.path(), "well1_site.toml", |s| {
        s.replace("dip_deg = 72.0\n", "")
    });
    let (code, _, err) = survey(&well1_args(&traj, &bad, &out));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("well1_site.toml") && err.contains("dip_deg"),
        "{err}"
    );

    // a calibration covariance that is not one (a correlation of Og_z and Om_z above 1):
    // the file and the parameters
    let bad = edited(dir.path(), "well1_calibration.json", |s| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        let m = &mut v["report"]["covariance"]["matrix_row_major"];
        m[8][17] = 1.0.into();
        m[17][8] = 1.0.into();
        v.to_string()
    });
    let mut args = well1_args(&traj, &site, &out);
    args.extend(["--params".as_ref(), os(&bad)]);
    let (code, _, err) = survey(&args);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("well1_calibration.json")
            && err.contains("Om_z")
            && err.contains("not positive semi-definite"),
        "{err}"
    );
    // a parameter file without a covariance: the file, and how to get one
    let bad = edited(dir.path(), "well1_calibration.json", |s| {
        let mut v: serde_json::Value = serde_json::from_str(s).unwrap();
        v["report"].as_object_mut().unwrap().remove("covariance");
        v.to_string()
    });
    let mut args = well1_args(&traj, &site, &out);
    args.extend(["--params".as_ref(), os(&bad)]);
    let (code, _, err) = survey(&args);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("well1_calibration.json")
            && err.contains("no parameter covariance")
            && err.contains("incal calibrate"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written on bad input");
}

#[test]
fn a_missing_site_flag_or_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let traj = wells().join("well1.csv");
    let (code, _, err) = survey(&[
        "--trajectory".as_ref(),
        os(&traj),
        "--out".as_ref(),
        os(&out),
    ]);
    // bad input like any other: exit 1, the flag named
    assert_eq!(code, 1, "{err}");
    assert!(err.starts_with("Error: missing --site"), "{err}");
    let missing = dir.path().join("nowhere.toml");
    let (code, _, err) = survey(&well1_args(&traj, &missing, &out));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("nowhere.toml"), "{err}");
}

#[test]
fn an_out_that_is_an_input_or_another_commands_folder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let traj = edited(dir.path(), "well1.csv", str::to_string);
    let site = wells().join("well1_site.toml");
    let before = std::fs::read(&traj).unwrap();
    let (code, _, err) = survey(&well1_args(&traj, &site, &traj));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.starts_with("Error: ") && err.contains("well1.csv"),
        "{err}"
    );
    assert_eq!(
        std::fs::read(&traj).unwrap(),
        before,
        "the input is untouched"
    );

    // an input inside --out under an output's name
    let out = dir.path().join("o");
    std::fs::create_dir(&out).unwrap();
    let inside = out.join("stations.csv");
    std::fs::copy(&traj, &inside).unwrap();
    let (code, _, err) = survey(&well1_args(&inside, &site, &out));
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("stations.csv"), "{err}");

    // a sweep's folder
    let sweep = dir.path().join("sweep");
    std::fs::create_dir(&sweep).unwrap();
    std::fs::write(sweep.join("summary.md"), "# a sweep\n").unwrap();
    let (code, _, err) = survey(&well1_args(&traj, &site, &sweep));
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("another command") && err.contains("summary.md"),
        "{err}"
    );
    assert!(!sweep.join("stations.csv").exists());
}

#[test]
fn a_well_in_feet_reports_feet_and_the_same_covariances() {
    let dir = tempfile::tempdir().unwrap();
    let (traj_m, site_m) = (wells().join("well1.csv"), wells().join("well1_site.toml"));
    // MD and TVD (columns 1 and 4) in feet
    let traj_ft = edited(dir.path(), "well1.csv", |s| {
        s.lines()
            .map(|l| {
                let mut v: Vec<String> = l.split(',').map(str::to_string).collect();
                for i in [0, 3] {
                    if let Ok(x) = v[i].parse::<f64>() {
                        v[i] = (x / 0.3048).to_string();
                    }
                }
                v.join(",")
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let site_ft = edited(dir.path(), "well1_site.toml", |s| {
        s.replace("depth_unit = \"m\"", "depth_unit = \"ft\"")
    });
    let (out_m, out_ft) = (dir.path().join("m"), dir.path().join("ft"));
    let (code, m, err) = survey(&well1_args(&traj_m, &site_m, &out_m));
    assert_eq!(code, 0, "{err}");
    let (code, ft, err) = survey(&well1_args(&traj_ft, &site_ft, &out_ft));
    assert_eq!(code, 0, "{err}");
    let line = |s: &str| s.lines().nth(1).unwrap().to_string();
    assert_eq!(line(&m), line(&ft), "semi-axes in m either way");
    assert!(ft.contains("ft"), "{ft}");
    let plan = std::fs::read_to_string(out_ft.join("plan_view.svg")).unwrap();
    assert!(plan.contains("east (ft)"));
}

/// `incal calibrate` writes the covariance into its parameter file, and `incal survey
/// --params` of that file gives the position covariance of the same covariance given
/// directly to the survey library (read back by calib's reader, its own path): the
/// calibration's eigenvector terms in `sources.csv` sum, at every station, to
/// `survey::calibration_covariance` of it, to 1e-9 of the station's trace (the two sum the
/// same products in different orders: rounding, about 1e-14 relative). The vector
/// calibration's covariance is positive definite; Method I joint's is semi-definite (its
/// two scale gauges are fixed by convention).
#[test]
fn the_survey_of_a_parameter_file_is_the_survey_of_its_covariance() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |args: &[&str]| {
        let out = incal().args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let (train, az) = (d.join("train.csv"), d.join("az.csv"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    run(&["simulate", "--seed", "7", "--out", &s(&train)]);
    run(&[
        "simulate",
        "--set",
        "azimuth",
        "--seed",
        "7",
        "--out",
        &s(&az),
    ]);
    let (traj, site) = (wells().join("well1.csv"), wells().join("well1_site.toml"));
    let site_v = survey::Site::from_path(&site).unwrap();
    let t = survey::Trajectory::from_path(&traj, site_v.depth_unit).unwrap();
    for method in [
        &["--method", "vector"][..],
        &["--method", "trr", "--objective", "joint"],
    ] {
        let p = d.join(format!("{}.json", method.join("_")));
        let mut args = vec!["calibrate"];
        args.extend_from_slice(method);
        let (ts, azs, ps) = (s(&train), s(&az), s(&p));
        args.extend(["--data", &ts, "--azimuth-data", &azs, "--out", &ps]);
        run(&args);
        let file = calib::ParamsFile::load(&p).unwrap();
        let cov = file
            .report
            .covariance
            .clone()
            .expect("a covariance in the file");
        let calib::Calibration::Sensor(c) = &file.calibration else {
            panic!("a sensor calibration")
        };
        let mut theta = c.parameterisation.pack(&c.acc).unwrap();
        theta.extend(c.parameterisation.pack(&c.mag.unwrap()).unwrap());
        let flat: Vec<f64> = cov.matrix.iter().flatten().copied().collect();
        let direct = survey::Calibration::from_row_major(
            c.parameterisation,
            model::Free::Both,
            theta,
            &flat,
            1.0,
            cov.field_norm,
        )
        .unwrap();
        let want =
            survey::calibration_covariance(&t, &site_v, &direct, &survey::Toolface::Averaged)
                .unwrap();
        let out = d.join(format!("survey_{}", method.join("_")));
        let mut sargs = well1_args(&traj, &site, &out);
        sargs.extend(["--params".as_ref(), os(&p)]);
        let (code, _, err) = survey(&sargs);
        assert_eq!(code, 0, "{err}");
        let text = std::fs::read_to_string(out.join("sources.csv")).unwrap();
        let mut got = vec![[0.0f64; 6]; t.len()];
        let mut k = usize::MAX;
        let mut last_md = f64::NAN;
        for line in text.lines().skip(1) {
            let f: Vec<&str> = line.split(',').collect();
            let md: f64 = f[0].parse().unwrap();
            if md != last_md {
                k = k.wrapping_add(1);
                last_md = md;
            }
            if f[1].starts_with("CAL-E") {
                for (g, v) in got[k].iter_mut().zip(&f[2..8]) {
                    *g += v.parse::<f64>().unwrap();
                }
            }
        }
        assert_eq!(k + 1, t.len());
        for (k, (g, w)) in got.iter().zip(&want.total).enumerate() {
            let w6 = [
                w[(0, 0)],
                w[(1, 1)],
                w[(2, 2)],
                w[(0, 1)],
                w[(0, 2)],
                w[(1, 2)],
            ];
            let tol = 1e-9 * w.trace().max(1e-30);
            for (a, b) in g.iter().zip(&w6) {
                assert!(
                    (a - b).abs() <= tol,
                    "{method:?} station {k}: {g:?} against {w6:?}"
                );
            }
        }
        assert!(want.total.last().unwrap().trace() > 0.0);
    }
}

//! Parameter files: version 2 writes rows, reads back losslessly; version 1 reads the way it
//! was written; every error names its key.

use calib::ParamsFile;
use calib::report::Termination;
use calib::{Calibration, ErrorStats, FitReport, RbfCalibration, SensorCalibration, SolverReport};
use formats::ParamsError;
use formats::params::{FORMAT, FORMAT_V1, SensorTemperature, Temperature};
use model::{Parameterisation, SensorErrors};
use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../formats/tests/fixtures")
        .join(name)
}

/// A K with every entry distinct, so any transposition or reordering shows.
fn general_k(scale: f64) -> Matrix3<f64> {
    Matrix3::new(
        scale,
        0.011 * scale,
        -0.023 * scale, //
        0.037 * scale,
        1.01 * scale,
        0.041 * scale, //
        -0.053 * scale,
        0.067 * scale,
        0.99 * scale,
    )
}

fn symmetric_k(scale: f64) -> Matrix3<f64> {
    let k = general_k(scale);
    (k + k.transpose()) * 0.5
}

fn stats(x: f64) -> ErrorStats {
    ErrorStats {
        mean: x,
        std: x / 3.0,
        min: x / 7.0,
        max: 3.1 * x,
        rms: 1.1 * x,
        p95: 2.9 * x,
        n: 40,
    }
}

fn stage(solver: &str, initial: f64, fin: f64, termination: Termination) -> SolverReport {
    SolverReport {
        stage: "joint".into(),
        solver: solver.into(),
        iterations: 12,
        nfev: 23,
        njev: 13,
        initial_cost: initial,
        final_cost: fin,
        optimality: 3.3e-7,
        status: "ftol satisfied: relative cost reduction 2.663e-9 < 1e-8".into(),
        termination,
        success: true,
        time_s: 0.113,
    }
}

fn sensor_report(method: &str, param: Parameterisation, with_mag: bool) -> FitReport {
    let mut names = param.sensor_names("Kg", "Og");
    if with_mag {
        names.extend(param.sensor_names("Km", "Om"));
    }
    let parameters = names
        .iter()
        .enumerate()
        .map(|(i, n)| (n.clone(), 0.1 + 1.37 * i as f64 / 7.0))
        .collect();
    let mut stages = vec![stage(
        "trr",
        1.815_881_627_949_838,
        9.441e-5,
        Termination::Ftol,
    )];
    if method == "sqp" {
        stages.push(stage("sqp", 5.346e-3, 2.999e-3, Termination::Converged));
    }
    FitReport {
        method: method.into(),
        objective: if with_mag { "joint" } else { "tilt" }.into(),
        parameterisation: param.name().into(),
        start: "initial guess".into(),
        stages,
        parameters,
        identifiability: Some(calib::identify::Identifiability {
            singular_values: vec![55.7, 7.8, 1.17e-15],
            rank: 2,
            n_params: 3,
            condition: None,
            directions: vec![calib::identify::Direction {
                relative_singular_value: 2.1e-17,
                unidentified: true,
                components: vec![("Kg_zz".into(), 1.0), (names[4].clone(), -0.652)],
                inclination_rms_deg_per_unit: 8.57,
                azimuth_rms_deg_per_unit: with_mag.then_some(21.36),
                summary: "unidentified".into(),
            }],
        }),
        train_inclination: Some(stats(0.042)),
        train_azimuth: with_mag.then(|| stats(0.097)),
        equioscillation: (method == "sqp").then_some(calib::report::Equioscillation {
            active: 17,
            required: 17,
            tolerance: 1e-5,
        }),
        covariance: Some(covariance(names, method == "sqp")),
        warnings: vec!["a \"quoted\" warning".into()],
    }
}

/// A covariance over `names`: positive definite, every entry distinct, with entries that
/// do not print short (so a lossy write would show).
fn covariance(names: Vec<String>, sandwich: bool) -> calib::ParameterCovariance {
    let n = names.len();
    let a = nalgebra::DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 3) % 11) as f64 / 13.0 + 0.1);
    let m = &a * a.transpose() * 1.234_567_891e-6 + nalgebra::DMatrix::identity(n, n) * 1e-7;
    calib::ParameterCovariance::new(
        if sandwich {
            calib::Estimator::Sandwich
        } else {
            calib::Estimator::GaussNewton
        },
        names,
        &m,
        0.987_654_321,
    )
}

fn sensor_file(param: Parameterisation, with_mag: bool, method: &str) -> ParamsFile {
    let k = |s| match param {
        Parameterisation::Symmetric => symmetric_k(s),
        _ => general_k(s),
    };
    let cal = Calibration::Sensor(SensorCalibration {
        parameterisation: param,
        acc: SensorErrors::new(k(9.8), Vector3::new(0.012, -0.0006, 0.0013)),
        mag: with_mag.then(|| SensorErrors::new(k(0.65), Vector3::new(0.15, 0.077, -0.031))),
        temperature: None,
    });
    ParamsFile::new(cal, sensor_report(method, param, with_mag))
}

fn rbf_file(input: calib::rbf_comp::RbfInput, standardise: bool) -> ParamsFile {
    let (d, q) = match input {
        calib::rbf_comp::RbfInput::Angles => (2, 2),
        calib::rbf_comp::RbfInput::Sensors => (6, 3),
    };
    let k = 4;
    let centres = (0..k * d).map(|i| 0.3 * i as f64 - 1.1).collect();
    let b = (0..k).map(|i| 0.8 + 0.1 * i as f64).collect();
    let weights = (0..q * k).map(|i| (i as f64).sin()).collect();
    let bias = (0..q).map(|i| 0.01 * i as f64).collect();
    let st = standardise.then(|| rbf::Standardisation {
        mean: (0..d).map(|i| i as f64 * 3.3).collect(),
        scale: (0..d).map(|i| 1.0 + i as f64).collect(),
    });
    let network = rbf::Network::new(d, q, centres, b, weights, bias, st).unwrap();
    let mut report = sensor_report("rbf", Parameterisation::Full, false);
    report.objective = match input {
        calib::rbf_comp::RbfInput::Angles => "angles".into(),
        calib::rbf_comp::RbfInput::Sensors => "sensors".into(),
    };
    report.parameters.clear();
    report.identifiability = None;
    report.covariance = None;
    report.stages = vec![stage("rbf", 0.0, 4.875e-29, Termination::Solved)];
    ParamsFile::new(Calibration::Rbf(RbfCalibration { input, network }), report)
}

fn every_kind() -> Vec<(String, ParamsFile)> {
    let mut v = Vec::new();
    for p in Parameterisation::ALL {
        for mag in [false, true] {
            for method in ["trr", "sqp"] {
                v.push((
                    format!("{p} mag={mag} {method}"),
                    sensor_file(p, mag, method),
                ));
            }
        }
    }
    for input in [
        calib::rbf_comp::RbfInput::Angles,
        calib::rbf_comp::RbfInput::Sensors,
    ] {
        for st in [false, true] {
            v.push((format!("rbf {input:?} std={st}"), rbf_file(input, st)));
        }
    }
    let temp = Temperature {
        t0_c: 25.0,
        acc: SensorTemperature {
            k1_per_c: [1e-5, -2e-5, 3e-5],
            o1_per_c: [3e-4, 0.0, -1e-4],
            k2_per_c2: Some([1e-8, 2e-8, -3e-8]),
            o2_per_c2: None,
        },
        mag: Some(SensorTemperature {
            k1_per_c: [4e-5, 5e-5, 6e-5],
            o1_per_c: [1e-3, 2e-3, 3e-3],
            k2_per_c2: None,
            o2_per_c2: Some([1e-7, 0.0, 0.0]),
        }),
    };
    let mut f = sensor_file(Parameterisation::Full, true, "trr").with_temperature(temp);
    // the covariance's layout then includes each sensor's temperature terms (second order:
    // the accelerometer's k2 and the magnetometer's o2 make both quadratic)
    let q = model::TemperatureOrder::Quadratic;
    let full = Parameterisation::Full;
    let mut names = full.sensor_names("Kg", "Og");
    names.extend(q.names("Kg", "Og"));
    names.extend(full.sensor_names("Km", "Om"));
    names.extend(q.names("Km", "Om"));
    f.report.covariance = Some(covariance(names, false));
    v.push(("full mag temperature".into(), f));
    v
}

fn write_tmp(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_non_symmetric_k_is_written_row_by_row() {
    let dir = tempfile::tempdir().unwrap();
    let f = sensor_file(Parameterisation::Full, true, "trr");
    let path = dir.path().join("p.json");
    f.save(&path).unwrap();
    // Read it back with a plain JSON parser, no incal types involved.
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["format"], "incal-params/2");
    for (sensor, key, scale) in [("acc", "Kg_row_major", 9.8), ("mag", "Km_row_major", 0.65)] {
        let rows = v["calibration"][sensor][key].as_array().unwrap();
        let k = general_k(scale);
        assert_eq!(rows.len(), 3);
        for (i, row) in rows.iter().enumerate() {
            let row: Vec<f64> = row
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            // Exact: a float written by serde_json (float_roundtrip) reads back bit for bit.
            assert_eq!(
                row,
                vec![k[(i, 0)], k[(i, 1)], k[(i, 2)]],
                "{sensor} row {i}"
            );
        }
        assert!(k[(0, 1)] != k[(1, 0)], "the test K must not be symmetric");
    }
}

#[test]
fn version_2_keys_carry_their_units() {
    let f = sensor_file(Parameterisation::Axes, true, "sqp");
    let v: Value = serde_json::from_str(&f.to_json(Path::new("x.json")).unwrap()).unwrap();
    let params = v["report"]["parameters"].as_object().unwrap();
    let (rad_name, rad) = &f.report.parameters[4];
    assert_eq!(rad_name, "Kg_mis_xz");
    let deg = params["Kg_mis_xz_deg"].as_f64().unwrap();
    // One multiplication by 180/pi: within an ulp of the textbook conversion.
    assert!((deg - rad.to_degrees()).abs() <= 2.0 * f64::EPSILON * deg.abs());
    assert!(params.contains_key("Kg_scale_x") && !params.contains_key("Kg_mis_xz"));
    let trr = &v["report"]["stages"][0];
    let want = 1.815_881_627_949_838 * (180.0 / std::f64::consts::PI).powi(2);
    let got = trr["initial_cost_deg2"].as_f64().unwrap();
    assert!(
        (got - want).abs() <= 4.0 * f64::EPSILON * want,
        "{got} vs {want}"
    );
    assert!(trr.get("initial_cost").is_none());
    let sqp = &v["report"]["stages"][1];
    let want = 2.999e-3_f64.to_degrees();
    let got = sqp["final_cost_deg"].as_f64().unwrap();
    assert!((got - want).abs() <= 4.0 * f64::EPSILON * want);
    assert_eq!(sqp["termination"], "converged");
    assert!(v["report"]["train_inclination_deg"]["mean"].is_number());
    let comp = v["report"]["identifiability"]["directions"][0]["components"]
        .as_object()
        .unwrap();
    assert!(comp.contains_key("Kg_mis_xz_rad"), "{comp:?}");
}

#[test]
fn version_2_round_trips_losslessly_for_every_kind() {
    let dir = tempfile::tempdir().unwrap();
    for (name, f) in every_kind() {
        let path = dir.path().join("p.json");
        f.save(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let back = ParamsFile::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(back.format, FORMAT);
        assert_eq!(back.version(), 2);
        // The calibration and the temperature model are copied, never converted: exact.
        assert_eq!(back.calibration, f.calibration, "{name}");
        assert_eq!(back.temperature, f.temperature, "{name}");
        // The file written again is the same file, byte for byte.
        back.save(&path).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{name}");
        // Report values converted to degrees and back are within an ulp of the originals
        // (one multiplication and one division by 180/pi each round once).
        let close = |a: f64, b: f64| (a - b).abs() <= 2.0 * f64::EPSILON * a.abs().max(b.abs());
        for (s, t) in f.report.stages.iter().zip(&back.report.stages) {
            assert!(close(s.initial_cost, t.initial_cost) && close(s.final_cost, t.final_cost));
            assert_eq!(
                (s.termination, &s.status, s.nfev),
                (t.termination, &t.status, t.nfev)
            );
        }
        for ((n, a), (m, b)) in f.report.parameters.iter().zip(&back.report.parameters) {
            assert_eq!(n, m, "{name}");
            assert!(close(*a, *b), "{name}: {n} {a} vs {b}");
        }
        // the covariance: entries of `axes` angles converted likewise, within an ulp
        if let (Some(a), Some(b)) = (&f.report.covariance, &back.report.covariance) {
            assert_eq!((&a.names, a.estimator), (&b.names, b.estimator), "{name}");
            for (ra, rb) in a.matrix.iter().zip(&b.matrix) {
                for (x, y) in ra.iter().zip(rb) {
                    assert!(close(*x, *y), "{name}: covariance {x} vs {y}");
                }
            }
        }
        assert_eq!(
            f.report.covariance.is_some(),
            back.report.covariance.is_some()
        );
        let mut r = back.report.clone();
        r.stages = f.report.stages.clone();
        r.parameters = f.report.parameters.clone();
        r.covariance = f.report.covariance.clone();
        assert_eq!(
            r, f.report,
            "{name}: every other report field is copied exactly"
        );
    }
}

#[test]
fn version_1_files_read_column_major_as_written() {
    for name in [
        "v1_full_joint.json",
        "v1_axes_joint.json",
        "v1_symmetric_tilt.json",
        "v1_sqp_joint.json",
    ] {
        let f = ParamsFile::load(&fixture(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!((f.format.as_str(), f.version()), (FORMAT_V1, 1));
        let Calibration::Sensor(s) = &f.calibration else {
            panic!("{name}: not a sensor calibration")
        };
        // The old writer's own report names each K entry (row-major names, `Kg_xy` is row
        // x, column y): the column-major array must read into those places.
        let raw: Value =
            serde_json::from_str(&std::fs::read_to_string(fixture(name)).unwrap()).unwrap();
        let flat: Vec<f64> = raw["calibration"]["acc"]["k"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        for c in 0..3 {
            for r in 0..3 {
                assert_eq!(s.acc.k[(r, c)], flat[3 * c + r], "{name} ({r}, {c})");
            }
        }
        if s.parameterisation == Parameterisation::Full {
            let p = |n: &str| f.report.parameters.iter().find(|(m, _)| m == n).unwrap().1;
            assert_eq!(s.acc.k[(0, 1)], p("Kg_xy"));
            assert_eq!(s.acc.k[(1, 0)], p("Kg_yx"));
            let km = s.mag.as_ref().unwrap().k;
            assert_eq!(km[(2, 0)], p("Km_zx"));
            assert!(
                s.acc.k[(0, 1)] != s.acc.k[(1, 0)],
                "the fixture's K is not symmetric"
            );
        }
        if s.parameterisation == Parameterisation::Axes {
            // Row r of K is k_r d_r(a, b) (eqs 12-14) from the report's radian parameters.
            let p = |n: &str| f.report.parameters.iter().find(|(m, _)| m == n).unwrap().1;
            let d = model::param::axis_direction(0, p("Kg_mis_xy"), p("Kg_mis_xz"));
            let row = d * p("Kg_scale_x");
            for c in 0..3 {
                assert!((s.acc.k[(0, c)] - row[c]).abs() < 1e-12 * p("Kg_scale_x"));
            }
        }
        assert!(f.report.stages.iter().all(|s| s.termination.is_success()));
        // And it writes as version 2 and reads back the same calibration.
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("v2.json");
        f.save(&out).unwrap();
        let v2 = ParamsFile::load(&out).unwrap();
        assert_eq!(v2.calibration, f.calibration, "{name}");
        assert_eq!(
            v2.report.stages[0].termination,
            f.report.stages[0].termination
        );
    }
    let tilt = ParamsFile::load(&fixture("v1_symmetric_tilt.json")).unwrap();
    assert!(matches!(&tilt.calibration, Calibration::Sensor(s) if s.mag.is_none()));
    let sqp = ParamsFile::load(&fixture("v1_sqp_joint.json")).unwrap();
    assert_eq!(sqp.report.stages[0].termination, Termination::Converged);
    let rbf = ParamsFile::load(&fixture("v1_rbf.json")).unwrap();
    let Calibration::Rbf(r) = &rbf.calibration else {
        panic!("not rbf")
    };
    assert_eq!((r.network.n_inputs(), r.network.n_neurons()), (2, 40));
    assert_eq!(rbf.report.stages[0].termination, Termination::Solved);
}

fn err_of(dir: &Path, text: &str) -> ParamsError {
    let p = write_tmp(dir, "bad.json", text);
    ParamsFile::load(&p).expect_err("must be refused")
}

fn v2_text() -> String {
    sensor_file(Parameterisation::Symmetric, true, "trr")
        .to_json(Path::new("x"))
        .unwrap()
}

#[test]
fn unknown_keys_are_rejected_with_their_path() {
    let dir = tempfile::tempdir().unwrap();
    let text = v2_text().replacen("\"Og\"", "\"Kx\": 1,\n      \"Og\"", 1);
    let e = err_of(dir.path(), &text);
    let msg = e.to_string();
    match &e {
        ParamsError::Shape { key, .. } => assert_eq!(key, "calibration.acc.Kx", "{msg}"),
        other => panic!("{other}"),
    }
    assert!(msg.contains("unknown field `Kx`"), "{msg}");
    // The same in a version-1 file.
    let v1 = std::fs::read_to_string(fixture("v1_full_joint.json"))
        .unwrap()
        .replacen("\"o\"", "\"Kx\": 1, \"o\"", 1);
    match err_of(dir.path(), &v1) {
        ParamsError::Shape { key, .. } => assert_eq!(key, "calibration.acc.Kx"),
        other => panic!("{other}"),
    }
    let top = v2_text().replacen("\"report\"", "\"extra\": 1, \"report\"", 1);
    match err_of(dir.path(), &top) {
        ParamsError::Shape { key, .. } => assert_eq!(key, "extra"),
        other => panic!("{other}"),
    }
}

#[test]
fn a_type_error_is_reported_at_its_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = v2_text().replacen("\"nfev\": 23", "\"nfev\": \"many\"", 1);
    let line = text.lines().position(|l| l.contains("\"many\"")).unwrap() + 1;
    match err_of(dir.path(), &text) {
        ParamsError::Shape {
            key,
            line: l,
            message,
            ..
        } => {
            assert_eq!(key, "report.stages[0].nfev");
            assert_eq!(
                l, line,
                "reported at the value's line, not the end of the array"
            );
            assert!(message.contains("expected usize"), "{message}");
        }
        other => panic!("{other}"),
    }
    // Inside the `parameters` object: at the parameter's name.
    let text = v2_text().replacen("\"Kg_yy\": ", "\"Kg_yy\": \"x\", \"Kg_yy_old\": ", 1);
    match err_of(dir.path(), &text) {
        ParamsError::Shape { key, .. } => assert_eq!(key, "report.parameters.Kg_yy"),
        other => panic!("{other}"),
    }
    let text = v2_text().replacen("\"Kg_yy\": ", "\"Kg_xx\": ", 1);
    match err_of(dir.path(), &text) {
        ParamsError::Shape { key, message, .. } => {
            assert_eq!(key, "report.parameters", "{message}");
            assert!(message.contains("`Kg_xx` appears twice"), "{message}");
        }
        other => panic!("{other}"),
    }
    // A string inside K: at the element, on its own line.
    let text = v2_text();
    let first_row = text.find("\"Kg_row_major\"").unwrap();
    let (head, tail) = text.split_at(first_row);
    let tail = tail.replacen("9.8", "\"9.8\"", 1);
    let text = format!("{head}{tail}");
    let line = text.lines().position(|l| l.contains("\"9.8\"")).unwrap() + 1;
    match err_of(dir.path(), &text) {
        ParamsError::Shape { key, line: l, .. } => {
            assert_eq!(key, "calibration.acc.Kg_row_major[0][0]");
            assert_eq!(l, line);
        }
        other => panic!("{other}"),
    }
}

#[test]
fn a_symmetric_file_with_a_non_symmetric_k_is_an_error_naming_the_key() {
    let dir = tempfile::tempdir().unwrap();
    let f = sensor_file(Parameterisation::Full, true, "trr");
    let text = f.to_json(Path::new("x")).unwrap().replace(
        "\"parameterisation\": \"full\"",
        "\"parameterisation\": \"symmetric\"",
    );
    match err_of(dir.path(), &text) {
        ParamsError::Invalid { key, problem, .. } => {
            assert_eq!(key, "calibration.acc.Kg_row_major");
            assert!(problem.contains("not symmetric"), "{problem}");
        }
        other => panic!("{other}"),
    }
    // Version 1: the full fixture relabelled symmetric.
    let v1 = std::fs::read_to_string(fixture("v1_full_joint.json"))
        .unwrap()
        .replacen(
            "\"parameterisation\": \"full\"",
            "\"parameterisation\": \"symmetric\"",
            1,
        );
    match err_of(dir.path(), &v1) {
        ParamsError::Invalid { key, .. } => assert_eq!(key, "calibration.acc.k"),
        other => panic!("{other}"),
    }
    // Writing one is refused too: it would not read back.
    let mut bad = f.clone();
    if let Calibration::Sensor(s) = &mut bad.calibration {
        s.parameterisation = Parameterisation::Symmetric;
    }
    assert!(matches!(
        bad.save(&dir.path().join("w.json")),
        Err(ParamsError::Unwritable { .. })
    ));
    assert!(!dir.path().join("w.json").exists());
}

#[test]
fn a_singular_k_is_blamed_on_the_parameter_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut f = sensor_file(Parameterisation::Full, true, "trr");
    if let Calibration::Sensor(s) = &mut f.calibration {
        s.mag.as_mut().unwrap().k = Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 0.0, 1.0);
    }
    let text = serde_json::to_string_pretty(&f.to_document()).unwrap();
    let p = write_tmp(dir.path(), "singular.json", &text);
    let e = ParamsFile::load(&p).unwrap_err();
    let msg = e.to_string();
    assert!(msg.starts_with(&p.display().to_string()), "{msg}");
    assert!(
        matches!(&e, ParamsError::Invalid { key, .. } if key == "calibration.mag.Km_row_major"),
        "{msg}"
    );
}

#[test]
fn files_that_are_not_parameter_files_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let nul = write_tmp(dir.path(), "nul.json", &"\0".repeat(4096));
    let e = ParamsFile::load(&nul).unwrap_err();
    assert!(matches!(e, ParamsError::NulByte { offset: 0, .. }), "{e}");
    assert!(e.to_string().len() < 300, "the content is not echoed: {e}");
    let bin = dir.path().join("bin.json");
    std::fs::write(&bin, [0x7b, 0xff, 0xfe, 0x41]).unwrap();
    assert!(matches!(
        ParamsFile::load(&bin),
        Err(ParamsError::NotUtf8 { offset: 1, .. })
    ));
    assert!(matches!(
        err_of(dir.path(), "{\"format\": "),
        ParamsError::Syntax { .. }
    ));
    assert!(matches!(err_of(dir.path(), "3"), ParamsError::Shape { .. }));
    assert!(matches!(
        err_of(dir.path(), "{}"),
        ParamsError::MissingFormat { .. }
    ));
    let e = err_of(dir.path(), "{\"format\": \"incal-params/9\"}");
    assert!(
        matches!(&e, ParamsError::Format { found, .. } if found == "incal-params/9"),
        "{e}"
    );
    let e = err_of(
        dir.path(),
        &v2_text().replacen("\"kind\": \"sensor\",", "\"kind\": \"rbf\",", 1),
    );
    assert!(
        matches!(&e, ParamsError::Invalid { key, .. } if key == "calibration.parameterisation"),
        "{e}"
    );
    let e = err_of(dir.path(), &format!("{}  trailing", v2_text()));
    assert!(matches!(e, ParamsError::Syntax { .. }), "{e}");
    let missing = std::path::Path::new("/nonexistent/dir/p.json");
    assert!(matches!(
        ParamsFile::load(missing),
        Err(ParamsError::Io { .. })
    ));
}

#[test]
fn temperature_coefficients_are_validated() {
    let dir = tempfile::tempdir().unwrap();
    let t = Temperature {
        t0_c: 25.0,
        acc: SensorTemperature {
            k1_per_c: [1e-5; 3],
            o1_per_c: [1e-4; 3],
            k2_per_c2: None,
            o2_per_c2: None,
        },
        mag: None,
    };
    let mut f = sensor_file(Parameterisation::Full, true, "trr").with_temperature(t);
    // (the covariance's layout would need the temperature terms: a file without one)
    f.report.covariance = None;
    let text = f.to_json(Path::new("x")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["calibration"]["temperature"]["t0_c"], 25.0);
    assert!(v["calibration"]["temperature"]["acc"]["k1_per_c"].is_array());
    let e = err_of(
        dir.path(),
        &text.replace("\"t0_c\": 25.0", "\"t0_c\": -300.0"),
    );
    assert!(
        matches!(&e, ParamsError::Invalid { key, .. } if key == "calibration.temperature.t0_c"),
        "{e}"
    );
    let e = err_of(dir.path(), &text.replace("\"k1_per_c\"", "\"k1\""));
    assert!(
        matches!(&e, ParamsError::Shape { key, .. } if key == "calibration.temperature.acc.k1"),
        "{e}"
    );
}

#[test]
fn a_non_finite_report_value_is_refused_at_write_with_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let mut f = sensor_file(Parameterisation::Full, true, "trr");
    f.report.train_azimuth.as_mut().unwrap().rms = f64::NAN;
    let out = dir.path().join("nan.json");
    match f.save(&out) {
        Err(ParamsError::Unwritable { key, .. }) => assert_eq!(key, "report.train_azimuth_deg.rms"),
        other => panic!("{other:?}"),
    }
    assert!(!out.exists());
}

/// Random calibrations and reports, 1,000 cases from a fixed seed: write -> read -> write is
/// the same file byte for byte, the calibration comes back exactly, and the converted
/// report values within one rounding of the originals.
#[test]
fn random_version_2_files_round_trip_byte_for_byte() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let config = Config {
        cases: 1_000,
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::from_seed(RngAlgorithm::ChaCha, &[9; 32]));
    // Magnitudes across the whole double range (costs, angles, offsets), and K entries that
    // keep K invertible: a dominant diagonal.
    let wide = (-1.0f64..1.0, -300i32..300).prop_map(|(m, e)| m * 10f64.powi(e));
    let diag = (0.1f64..100.0, any::<bool>()).prop_map(|(x, s)| if s { x } else { -x });
    let strategy = (
        0usize..3,
        any::<bool>(),
        any::<bool>(),
        prop::array::uniform3(diag),
        prop::array::uniform6(-0.03f64..0.03),
        prop::collection::vec(wide.clone(), 24),
        prop::array::uniform4(wide),
    );
    let path = Path::new("r.json");
    runner
        .run(&strategy, |(p, mag, sqp, d, off, values, costs)| {
            let param = Parameterisation::ALL[p];
            let mut k = Matrix3::from_diagonal(&Vector3::from(d));
            for (n, (i, j)) in [(0, 1), (0, 2), (1, 2), (1, 0), (2, 0), (2, 1)]
                .iter()
                .enumerate()
            {
                k[(*i, *j)] = off[n] * k[(*i, *i)].abs();
            }
            if param == Parameterisation::Symmetric {
                k = (k + k.transpose()) * 0.5;
            }
            let mut f = sensor_file(param, mag, if sqp { "sqp" } else { "trr" });
            if let Calibration::Sensor(s) = &mut f.calibration {
                s.acc = SensorErrors::new(k, Vector3::new(values[0], values[1], values[2]));
                if let Some(m) = &mut s.mag {
                    *m = SensorErrors::new(k * 0.07, Vector3::new(values[3], values[4], values[5]));
                }
            }
            for (q, v) in f.report.parameters.iter_mut().zip(&values) {
                q.1 = *v;
            }
            for (s, c) in f.report.stages.iter_mut().zip(costs.chunks(2)) {
                (s.initial_cost, s.final_cost) = (c[0], c[1]);
            }
            // In memory (the file system's fsync would only slow the test down).
            let a = f.to_json(path).unwrap();
            let back = ParamsFile::parse(a.as_bytes(), path).unwrap();
            prop_assert_eq!(&back.calibration, &f.calibration);
            prop_assert_eq!(back.to_json(path).unwrap(), a);
            let close = |x: f64, y: f64| (x - y).abs() <= 2.0 * f64::EPSILON * x.abs().max(y.abs());
            for ((_, x), (_, y)) in f.report.parameters.iter().zip(&back.report.parameters) {
                prop_assert!(close(*x, *y), "{} vs {}", x, y);
            }
            for (s, t) in f.report.stages.iter().zip(&back.report.stages) {
                prop_assert!(
                    close(s.initial_cost, t.initial_cost) && close(s.final_cost, t.final_cost)
                );
            }
            Ok(())
        })
        .unwrap();
}

#[test]
fn the_covariance_is_validated_at_its_key() {
    let dir = tempfile::tempdir().unwrap();
    let text = v2_text();
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["report"]["covariance"]["estimator"], "gauss-newton");
    assert_eq!(v["report"]["covariance"]["names"][0], "Kg_xx");
    let edit = |f: &dyn Fn(&mut Value)| {
        let mut v: Value = serde_json::from_str(&text).unwrap();
        f(&mut v);
        err_of(dir.path(), &v.to_string())
    };
    fn cov(v: &mut Value) -> &mut Value {
        &mut v["report"]["covariance"]
    }
    let key_of = |e: &ParamsError| match e {
        ParamsError::Invalid { key, .. } | ParamsError::Shape { key, .. } => key.clone(),
        other => panic!("{other}"),
    };
    // names from another layout
    let e = edit(&|v| cov(v)["names"][3] = "Kg_yx".into());
    assert_eq!(key_of(&e), "report.covariance.names[3]", "{e}");
    assert!(e.to_string().contains("expected `Kg_xy`"), "{e}");
    let e = edit(&|v| {
        cov(v)["names"].as_array_mut().unwrap().pop();
    });
    assert_eq!(key_of(&e), "report.covariance.names", "{e}");
    // not square
    let e = edit(&|v| {
        cov(v)["matrix_row_major"].as_array_mut().unwrap().pop();
    });
    assert_eq!(key_of(&e), "report.covariance.matrix_row_major", "{e}");
    let e = edit(&|v| {
        cov(v)["matrix_row_major"][4].as_array_mut().unwrap().pop();
    });
    assert_eq!(key_of(&e), "report.covariance.matrix_row_major[4]", "{e}");
    // not symmetric (beyond 1e-9 of sqrt(C_ii C_jj))
    let e = edit(&|v| {
        let x = cov(v)["matrix_row_major"][1][2].as_f64().unwrap();
        cov(v)["matrix_row_major"][1][2] = (x * 1.001).into();
    });
    assert_eq!(
        key_of(&e),
        "report.covariance.matrix_row_major[1][2]",
        "{e}"
    );
    assert!(e.to_string().contains("symmetric"), "{e}");
    // a negative variance
    let e = edit(&|v| cov(v)["matrix_row_major"][2][2] = (-1e-9).into());
    assert_eq!(
        key_of(&e),
        "report.covariance.matrix_row_major[2][2]",
        "{e}"
    );
    assert!(e.to_string().contains("Kg_zz"), "{e}");
    // not a number, an unknown estimator, a bad field norm, an unknown key
    let e = edit(&|v| cov(v)["matrix_row_major"][0][0] = "x".into());
    assert_eq!(
        key_of(&e),
        "report.covariance.matrix_row_major[0][0]",
        "{e}"
    );
    let e = edit(&|v| cov(v)["estimator"] = "bootstrap".into());
    assert_eq!(key_of(&e), "report.covariance.estimator", "{e}");
    let e = edit(&|v| cov(v)["field_norm"] = 0.0.into());
    assert_eq!(key_of(&e), "report.covariance.field_norm", "{e}");
    let e = edit(&|v| cov(v)["extra"] = 1.0.into());
    assert_eq!(key_of(&e), "report.covariance.extra", "{e}");
    // an RBF calibration has none
    let rbf = rbf_file(calib::rbf_comp::RbfInput::Angles, false)
        .to_json(Path::new("x"))
        .unwrap();
    let mut r: Value = serde_json::from_str(&rbf).unwrap();
    r["report"]["covariance"] = v["report"]["covariance"].clone();
    let e = err_of(dir.path(), &r.to_string());
    assert_eq!(key_of(&e), "report.covariance", "{e}");
    // a file without it still reads
    let mut w: Value = serde_json::from_str(&text).unwrap();
    w["report"].as_object_mut().unwrap().remove("covariance");
    let p = write_tmp(dir.path(), "old.json", &w.to_string());
    assert!(ParamsFile::load(&p).unwrap().report.covariance.is_none());
}

/// The `axes` angles' rows and columns are written in degrees (`Kg_mis_xy_deg`) and read
/// back to radians: the variance of an angle scales by (180 / pi)^2.
#[test]
fn axes_angle_covariances_are_written_in_degrees() {
    let f = sensor_file(Parameterisation::Axes, false, "trr");
    let text = f.to_json(Path::new("x")).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let c = &v["report"]["covariance"];
    assert_eq!(c["names"][3], "Kg_mis_xy_deg");
    let mem = f.report.covariance.as_ref().unwrap();
    let deg = 180.0 / std::f64::consts::PI;
    let written = c["matrix_row_major"][3][3].as_f64().unwrap();
    assert!((written - mem.matrix[3][3] * deg * deg).abs() <= 1e-15 * written);
    let written = c["matrix_row_major"][0][3].as_f64().unwrap();
    assert!((written - mem.matrix[0][3] * deg).abs() <= 1e-15 * written.abs());
    assert_eq!(
        c["matrix_row_major"][0][0].as_f64().unwrap(),
        mem.matrix[0][0]
    );
}

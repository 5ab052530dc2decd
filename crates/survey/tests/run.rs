//! The `incal survey` library function on real files: outputs, feet, a calibration file,
//! and bad input named by file, line or key.

use std::path::Path;
use survey::{DepthUnit, Site, SurveyOptions, ToolModel, Trajectory, run};

const SITE: &str = "latitude_deg = 60\ng_m_s2 = 9.80665\nb_nt = 50000\ndip_deg = 72\n\
declination_deg = -4\nconvergence_deg = 0\ndepth_unit = \"m\"\nazimuth_reference = \"true\"\n";

fn write(dir: &Path, name: &str, s: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, s).unwrap();
    p
}

fn opts(dir: &Path, site: &str, traj: &str) -> SurveyOptions {
    SurveyOptions {
        trajectory: write(dir, "well.csv", traj),
        site: write(dir, "site.toml", site),
        tool_model: None,
        params: None,
        sigma: 1.0,
        out: dir.join("out"),
    }
}

#[test]
fn writes_stations_sources_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let o = opts(dir.path(), SITE, include_str!("data/well1_wellpath.csv"));
    let s = run(&o).unwrap();
    println!("{s}");
    assert!((s.semi_axes_hla_m[1] - 95.258).abs() < 1e-3, "{s:?}");
    let st = std::fs::read_to_string(o.out.join("stations.csv")).unwrap();
    let mut lines = st.lines();
    assert_eq!(
        lines.next().unwrap(),
        "md,north,east,tvd,nn,ee,vv,ne,nv,ev,hh,ll,aa,hl,ha,la"
    );
    assert_eq!(st.lines().count(), 269);
    let src = std::fs::read_to_string(o.out.join("sources.csv")).unwrap();
    assert!(
        src.starts_with("md,source,nn,ee,vv,ne,nv,ev\n0.0,DRFR,"),
        "{}",
        &src[..80]
    );
    assert_eq!(src.lines().count(), 1 + 268 * 35);
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.out.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(sum["stations"], 268);
    // 3 sigma
    let s3 = run(&SurveyOptions {
        sigma: 3.0,
        ..o.clone()
    })
    .unwrap();
    assert!((s3.semi_axes_hla_m[1] - 3.0 * s.semi_axes_hla_m[1]).abs() < 1e-9);
    assert!(run(&SurveyOptions { sigma: -1.0, ..o }).is_err());
}

#[test]
fn a_well_in_feet_gives_the_same_covariances_in_m2() {
    let metric = include_str!("data/well1_wellpath.csv");
    let mut feet = String::from("md,inc_deg,az_deg\n");
    for l in metric.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let md: f64 = f[0].parse().unwrap();
        feet.push_str(&format!("{},{},{}\n", md / 0.3048, f[1], f[2]));
    }
    let tm = Trajectory::from_csv_str(metric, "m.csv", DepthUnit::Metre).unwrap();
    let tf = Trajectory::from_csv_str(&feet, "ft.csv", DepthUnit::Foot).unwrap();
    let mut site = Site::iscwsa_well1();
    // the metric run on the same footing: TVD from minimum curvature, not the file
    let tm = Trajectory::new(
        tm.stations()
            .iter()
            .map(|s| survey::Station { tvd: None, ..*s })
            .collect(),
        DepthUnit::Metre,
    )
    .unwrap();
    let a = survey::position_covariances(&tm, &site, &ToolModel::mwd_rev5());
    site.depth_unit = DepthUnit::Foot;
    let b = survey::position_covariances(&tf, &site, &ToolModel::mwd_rev5());
    for k in 0..a.len() {
        assert!(
            (a.total[k] - b.total[k]).amax() <= 1e-9 * (1.0 + a.total[k].amax()),
            "{k}"
        );
        assert!((a.points[k].pos / 0.3048 - b.points[k].pos).norm() < 1e-6);
    }
}

#[test]
fn a_calibration_file_replaces_the_sensor_terms() {
    let dir = tempfile::tempdir().unwrap();
    let mut o = opts(dir.path(), SITE, include_str!("data/well1_wellpath.csv"));
    let p = model::Parameterisation::Symmetric;
    let mut theta = p.pack(&model::SensorErrors::ideal(9.80665)).unwrap();
    theta.extend(p.pack(&model::SensorErrors::ideal(50000.0)).unwrap());
    let mut cov = nalgebra::DMatrix::zeros(18, 18);
    for i in 0..18 {
        let scale = if i < 9 { 9.80665 } else { 50000.0 };
        let bias: f64 = if i < 9 { 0.004 } else { 70.0 };
        cov[(i, i)] = if i % 9 >= 6 { bias } else { 0.0005 * scale }.powi(2);
    }
    let cal = survey::Calibration {
        param: p,
        free: model::Free::Both,
        theta,
        covariance: cov,
        g_norm: 1.0,
        b_norm: 1.0,
    };
    let json = params_json(&cal);
    o.params = Some(write(dir.path(), "cal.json", &json));
    let s = run(&o).unwrap();
    println!("{s}");
    assert!(
        s.calibration_toolface
            .as_deref()
            .unwrap()
            .starts_with("averaged")
    );
    let src = std::fs::read_to_string(o.out.join("sources.csv")).unwrap();
    assert!(src.contains(",CAL-E1,") && !src.contains(",ABZ,"));
    let terms: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(o.out.join("calibration_terms.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(terms.as_array().unwrap().len(), 18);
    assert!(terms[0]["direction"]["Om_z"].is_number());
    let summary = ToolModel::from_path(&o.out.join("calibration_summary.toml")).unwrap();
    assert!((summary.source("MBZ").unwrap().magnitude - 70.0).abs() < 1e-9);
    // bad: a names list from another layout
    let bad = json.replace("\"Kg_xx\"", "\"Kg_x\"");
    o.params = Some(write(dir.path(), "bad.json", &bad));
    let e = run(&o).unwrap_err().to_string();
    assert!(
        e.contains("bad.json") && e.contains("report.covariance.names[0]") && e.contains("`Kg_x`"),
        "{e}"
    );
    // bad: a parameter file without a covariance says how to get one
    let mut v: serde_json::Value = serde_json::from_str(&json).unwrap();
    v["report"].as_object_mut().unwrap().remove("covariance");
    o.params = Some(write(dir.path(), "nocov.json", &v.to_string()));
    let e = run(&o).unwrap_err().to_string();
    assert!(
        e.contains("nocov.json")
            && e.contains("no parameter covariance")
            && e.contains("incal calibrate"),
        "{e}"
    );
}

/// A sensor calibration's `incal-params/2` file with its covariance (a symmetric
/// calibration of both sensors; the report carries only what the survey reads).
fn params_json(cal: &survey::Calibration) -> String {
    let k =
        |t: &[f64]| serde_json::json!([[t[0], t[3], t[4]], [t[3], t[1], t[5]], [t[4], t[5], t[2]]]);
    let rows: Vec<Vec<f64>> = cal
        .covariance
        .row_iter()
        .map(|r| r.iter().copied().collect())
        .collect();
    serde_json::json!({
        "format": "incal-params/2",
        "calibration": {
            "kind": "sensor",
            "parameterisation": "symmetric",
            "acc": {"Kg_row_major": k(&cal.theta[..9]), "Og": &cal.theta[6..9]},
            "mag": {"Km_row_major": k(&cal.theta[9..]), "Om": &cal.theta[15..18]},
        },
        "report": {
            "method": "none", "objective": "none", "parameterisation": "symmetric",
            "start": "test", "stages": [], "parameters": {}, "identifiability": null,
            "train_inclination_deg": null, "train_azimuth_deg": null,
            "equioscillation": null, "warnings": [],
            "covariance": {
                "estimator": "gauss-newton",
                "names": cal.names(),
                "matrix_row_major": rows,
                "field_norm": cal.b_norm,
            },
        },
    })
    .to_string()
}

#[test]
fn bad_input_names_the_file_line_or_key() {
    let dir = tempfile::tempdir().unwrap();
    let good = include_str!("data/well1_wellpath.csv");
    let o = opts(dir.path(), &SITE.replace("dip_deg = 72\n", ""), good);
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("site.toml") && e.contains("dip_deg"), "{e}");
    let o = opts(dir.path(), &format!("{SITE}dipp_deg = 3\n"), good);
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("site.toml") && e.contains("dipp_deg"), "{e}");
    let o = opts(
        dir.path(),
        SITE,
        &good.replace("\n90,0,0,90,", "\n50,0,0,90,"),
    );
    let e = run(&o).unwrap_err().to_string();
    assert!(e.contains("well.csv, line 5") && e.contains("md"), "{e}");
    let mut o = opts(dir.path(), SITE, good);
    o.tool_model = Some(write(
        dir.path(),
        "tool.toml",
        &survey::tool_model::MWD_REV5_TOML.replace("weighting = \"SAGE\"", "weighting = \"SAGA\""),
    ));
    let e = run(&o).unwrap_err().to_string();
    assert!(
        e.contains("tool.toml") && e.contains("SAGE") && e.contains("`SAGA`"),
        "{e}"
    );
}

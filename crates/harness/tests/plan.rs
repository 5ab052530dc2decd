//! The plan's two front doors agree, and its checks name what is wrong.

use calib::Objective;
use harness::{MethodFlags, MethodPlan, Plan, RunOptions};

fn plan_of(methods: &str) -> Result<Plan, String> {
    Plan::from_toml(&format!("name = \"t\"\n{methods}"), "t.toml").map_err(|e| e.to_string())
}

/// For every method and every objective, the same settings given as TOML keys and as
/// command-line flags give the same typed method.
#[test]
fn toml_and_flags_give_the_same_plan_for_every_method_and_objective() {
    use calib::MethodKind;
    for kind in [MethodKind::Trr, MethodKind::Sqp] {
        for objective in Objective::ALL {
            for param in model::Parameterisation::ALL {
                let toml = format!(
                    "[[methods]]\nmethod = \"{kind}\"\nobjective = \"{objective}\"\nparam = \"{param}\"\nmax_nfev = 50\ndip_weight = 0.5\n"
                );
                let from_toml = plan_of(&toml).unwrap().methods.remove(0);
                let flags = MethodFlags {
                    method: Some(kind),
                    objective: Some(objective),
                    param: Some(param),
                    max_nfev: Some(50),
                    dip_weight: Some(0.5),
                    ..MethodFlags::default()
                };
                let from_flags = MethodPlan::from_flags(&flags).unwrap();
                assert_eq!(from_toml, from_flags, "{kind} {objective} {param}");
            }
        }
    }
    let toml = "[[methods]]\nmethod = \"rbf\"\nrbf_input = \"sensors\"\nrbf_design = \"ridge\"\nlambda = 0.001\ncv = true\n";
    let flags = MethodFlags {
        method: Some(MethodKind::Rbf),
        rbf_input: Some(calib::spec::RbfInput::Sensors),
        rbf_design: Some(calib::spec::RbfDesign::Ridge),
        lambda: Some(0.001),
        cv: true,
        ..MethodFlags::default()
    };
    assert_eq!(
        plan_of(toml).unwrap().methods.remove(0),
        MethodPlan::from_flags(&flags).unwrap()
    );
    let toml = "[[methods]]\nmethod = \"field\"\nstage = \"aligned\"\nknown_dip = true\ngroup_tol_deg = 0.5\nmax_nfev = 80\n";
    let flags = MethodFlags {
        method: Some(MethodKind::Field),
        stage: Some(calib::FieldStage::Aligned),
        known_dip: true,
        group_tol_deg: Some(0.5),
        max_nfev: Some(80),
        ..MethodFlags::default()
    };
    assert_eq!(
        plan_of(toml).unwrap().methods.remove(0),
        MethodPlan::from_flags(&flags).unwrap()
    );
    let toml = "[[methods]]\nmethod = \"trr\"\nx_scale = \"unit\"\nalgorithm = \"lm\"\n";
    let flags = MethodFlags {
        method: Some(MethodKind::Trr),
        x_scale: Some(calib::spec::XScaleName::Unit),
        algorithm: Some(calib::spec::Algorithm::Lm),
        ..MethodFlags::default()
    };
    assert_eq!(
        plan_of(toml).unwrap().methods.remove(0),
        MethodPlan::from_flags(&flags).unwrap()
    );
    // Method II has no x_scale of its own (its Method I start uses the default)
    let e = plan_of("[[methods]]\nmethod = \"sqp\"\nx_scale = \"unit\"\n").unwrap_err();
    assert!(e.contains("x_scale"), "{e}");
    // the robust-loss scale is in degrees through both doors, with one default
    let t = plan_of("[[methods]]\nmethod = \"trr\"\nloss = \"soft-l1\"\n").unwrap();
    let calib::MethodSpec::Trr(s) = &t.methods[0].spec else {
        panic!("trr")
    };
    assert_eq!(s.f_scale_deg, calib::spec::DEFAULT_F_SCALE_DEG);
}

#[test]
fn a_setting_of_another_method_is_an_error_naming_the_key() {
    let e = plan_of("[[methods]]\nmethod = \"trr\"\nspread = 2.0\n").unwrap_err();
    assert!(
        e.contains("methods[0]") && e.contains("`spread`") && e.contains("method `trr`"),
        "{e}"
    );
    let flags = MethodFlags {
        method: Some(calib::MethodKind::Rbf),
        max_nfev: Some(3),
        ..MethodFlags::default()
    };
    let e = MethodPlan::from_flags(&flags).unwrap_err();
    assert!(
        e.contains("--max-nfev") && e.contains("method `rbf`"),
        "{e}"
    );
    let e = plan_of(
        "[[methods]]\nmethod = \"field\"\nstage = \"ellipsoid\"\ntemperature = \"linear\"\n",
    )
    .unwrap_err();
    assert!(e.contains("needs stage = \"joint\""), "{e}");
    let e = plan_of("[[methods]]\nmethod = \"trr\"\nobjective = \"tilted\"\n").unwrap_err();
    assert!(e.contains("tilted"), "{e}");
}

#[test]
fn labels_must_be_unique() {
    let e = plan_of("[[methods]]\nmethod = \"trr\"\n[[methods]]\nmethod = \"trr\"\n").unwrap_err();
    assert!(
        e.contains("label `trr tilt symmetric` is also the label of methods[0]"),
        "{e}"
    );
}

#[test]
fn the_constraints_take_the_dip_of_each_cell() {
    // Validation builds every method for every cell with that cell's field: an impossible
    // dip in one cell is that cell's error (not a fixed 60 deg for all).
    let p = plan_of(
        "[[methods]]\nmethod = \"trr\"\nobjective = \"azimuth\"\ndip_weight = 1.0\n[sweep]\n[[sweep.axes]]\nkey = \"dip_deg\"\nvalues = [30.0, 70.0]\n",
    )
    .unwrap();
    let dips: Vec<f64> = p.cells.iter().map(|c| c.site(false).dip_deg).collect();
    assert_eq!(dips, vec![30.0, 70.0]);
}

const NOISE: &str = "seed = 5\ntrials = 6\n[scenario]\ntrain_positions = 20\ntest_positions = 8\n[[methods]]\nmethod = \"trr\"\n[sweep]\n[[sweep.axes]]\nkey = \"noise.sigma_g\"\n";

/// Common random numbers: trial t is the same stand in every cell, so adding a value to an
/// axis leaves the other cells' records exactly as they were.
#[test]
fn adding_an_axis_value_leaves_the_other_cells_unchanged() {
    let small = plan_of(&format!("{NOISE}values = [0.004, 0.008]\n")).unwrap();
    let big = plan_of(&format!("{NOISE}values = [0.002, 0.004, 0.008]\n")).unwrap();
    let a = harness::run(&small, &RunOptions::default())
        .unwrap()
        .records;
    let b = harness::run(&big, &RunOptions::default()).unwrap().records;
    let strip = |r: &harness::TrialRecord| {
        let mut r = r.clone();
        r.cell = 0;
        r
    };
    // small cells 0, 1 are big cells 1, 2 (6 trials x 1 method per cell)
    let a_cells: Vec<_> = a.iter().map(strip).collect();
    let b_cells: Vec<_> = b[6..].iter().map(strip).collect();
    assert_eq!(a_cells, b_cells);
    // and every cell's trial t has the same seed
    for t in 0..6 {
        assert_eq!(b[t].seed, b[6 + t].seed);
        assert_eq!(b[t].seed, b[12 + t].seed);
    }
}

/// A label with a quote and a comma survives the CSV records (quoted by the csv crate, not
/// by hand) and reads back equal.
#[test]
fn labels_with_quotes_round_trip_through_the_records() {
    let p = plan_of("trials = 2\n[scenario]\ntrain_positions = 20\ntest_positions = 8\n[[methods]]\nlabel = 'Method \"I\", P_g'\nmethod = \"trr\"\n").unwrap();
    let run = harness::run(&p, &RunOptions::default()).unwrap();
    let bytes = harness::runner::records_csv(&run.records, "t").unwrap();
    let back: Vec<harness::TrialRecord> = harness::runner::parse_records(&bytes, "t").unwrap();
    assert_eq!(back, run.records);
    assert_eq!(back[0].method, "Method \"I\", P_g");
}

/// Thousands of records are written in pieces in parallel: the bytes are those of one
/// writer over all of them (one header, every record in order), and they read back equal.
#[test]
fn many_records_are_written_as_one_writer_would() {
    let p = plan_of("trials = 3\n[scenario]\ntrain_positions = 20\ntest_positions = 8\n[[methods]]\nlabel = 'Method \"I\", P_g'\nmethod = \"trr\"\n").unwrap();
    let run = harness::run(&p, &RunOptions::default()).unwrap();
    // 3 distinct records repeated past several pieces, with a ragged last piece
    let many: Vec<_> = run.records.iter().cycle().take(10_007).cloned().collect();
    let bytes = harness::runner::records_csv(&many, "t").unwrap();
    let mut one = csv::Writer::from_writer(Vec::new());
    for r in &many {
        one.serialize(r).unwrap();
    }
    assert_eq!(bytes, one.into_inner().unwrap());
    assert_eq!(
        harness::runner::parse_records::<harness::TrialRecord>(&bytes, "t").unwrap(),
        many
    );
}

/// A plan with a `[well]` records each sensor-model method's position error at TD (and a
/// tilt-only method none: it has no azimuth); a missing trajectory is an error naming the
/// file, before any trial runs.
#[test]
fn a_well_gives_every_trial_a_position_error_at_td() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments");
    let source = dir.join("well_test.toml").display().to_string();
    let text = "name = \"w\"\ntrials = 3\n[well]\ntrajectory = \"wells/well1.csv\"\nsite = \"wells/well1_site.toml\"\n[scenario]\ntrain_positions = 30\ntest_positions = 8\n[[methods]]\nmethod = \"trr\"\nobjective = \"tilt\"\n[[methods]]\nmethod = \"vector\"\n";
    let plan = Plan::from_toml(text, &source).unwrap();
    let run = harness::run(&plan, &RunOptions::default()).unwrap();
    for r in &run.records {
        let td = [r.td_hs_m, r.td_lat_m, r.td_ah_m, r.td_3d_m];
        if r.method.contains("tilt") {
            assert!(td.iter().all(Option::is_none), "{r:?}");
        } else {
            let [h, l, a, d] = td.map(|x| x.unwrap());
            // the 3-D distance is the norm of the three axes (an orthonormal frame)
            assert!(((h * h + l * l + a * a).sqrt() - d).abs() <= 1e-9 * d.max(1.0));
            assert!(d > 0.0 && d < 100.0, "{r:?}");
        }
    }
    let bad = text.replace("wells/well1.csv", "wells/nowhere.csv");
    let e = Plan::from_toml(&bad, &source).unwrap_err().to_string();
    assert!(e.contains("nowhere.csv"), "{e}");
}

/// Plans that used to run and report numbers that cannot be true are refused when read,
/// each naming its key: a vertical field (no azimuth exists), plot values that do not
/// match the values, a temperature fit of a stand at one temperature.
#[test]
fn plans_whose_results_cannot_be_true_are_refused_naming_the_key() {
    let base = "name = \"t\"\ntrials = 2\n[scenario]\ntrain_positions = 20\ntest_positions = 8\n";
    let method = "[[methods]]\nmethod = \"trr\"\nobjective = \"tilt\"\n";
    let e = Plan::from_toml(
        &format!(
            "{}{method}",
            base.replace("[scenario]\n", "[scenario]\ndip_deg = 90.0\n")
        ),
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("scenario.dip_deg") && e.contains("no horizontal component"),
        "{e}"
    );
    let sweep = "[sweep]\n[[sweep.axes]]\nkey = \"noise.sigma_g\"\nvalues = [0.001, 0.01, 0.1]\nplot_values = [1.0, 2.0]\n";
    let e = Plan::from_toml(&format!("{base}{method}{sweep}"), "t.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("plot_values has 2 entries, values has 3"), "{e}");
    let temp = "[[methods]]\nmethod = \"trr\"\nobjective = \"tilt\"\ntemperature = \"linear\"\n";
    let one = "[scenario.temperature]\nrange_c = [25.0, 25.0]\nreference_c = 25.0\n";
    let e = Plan::from_toml(&format!("{base}{one}{temp}"), "t.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("at least 2 distinct temperatures") && e.contains("gives 1"),
        "{e}"
    );
    let e = Plan::from_toml(&format!("{base}{temp}"), "t.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("no [scenario.temperature]"), "{e}");
    let two = "[scenario.temperature]\nrange_c = [25.0, 150.0]\nreference_c = 25.0\nsteps = 2\n";
    Plan::from_toml(&format!("{base}{two}{temp}"), "t.toml").unwrap();
}

/// A bad setting is typed data (where, which key, what is wrong), rendered with the key as
/// the user wrote it: `methods[0].tol` in a file, `--tol` on the command line.
#[test]
fn setting_errors_name_the_key_as_typed() {
    let table = |text: &str| -> toml::Table { toml::from_str(text).unwrap() };
    for (text, key, problem) in [
        (
            "method = \"trr\"\ntol = -1.0",
            "tol",
            "must be a positive number, got -1",
        ),
        (
            "method = \"sqp\"\nmax_nfev = 0",
            "max_nfev",
            "must be at least 1, got 0",
        ),
        (
            "method = \"rbf\"\nspread = 0.0",
            "spread",
            "must be a positive number",
        ),
        (
            "method = \"trr\"\nsigma_g = 0.01\nrow_weights = \"noise\"",
            "sigma_m",
            "missing",
        ),
        (
            "method = \"trr\"\nobjective = \"tilted\"",
            "objective",
            "unknown variant `tilted`",
        ),
        ("method = \"trr\"\ntol = \"x\"", "tol", "invalid type"),
        (
            "method = \"trr\"\njoint_weights = [0.0, 0.0]",
            "joint_weights",
            "not both zero",
        ),
    ] {
        let e = MethodPlan::from_table(table(text), "methods[0]").unwrap_err();
        assert_eq!(e.key.as_deref(), Some(key), "{text}: {e}");
        assert!(e.problem.contains(problem), "{text}: {e}");
        assert!(!e.unknown);
        assert!(
            e.to_string().starts_with(&format!("methods[0].{key}: ")),
            "{e}"
        );
        let flag = format!("--{}: ", key.replace('_', "-"));
        assert!(e.for_flags().starts_with(&flag), "{}", e.for_flags());
    }
    let e =
        MethodPlan::from_table(table("method = \"trr\"\nspread = 1.0"), "methods[0]").unwrap_err();
    assert!(e.unknown && e.key.as_deref() == Some("spread"));
    assert!(
        e.expected.iter().any(|k| k == "max_nfev"),
        "{:?}",
        e.expected
    );
    assert!(e.to_string().contains("its keys: objective, param"), "{e}");
    assert!(
        e.for_flags().contains("unknown flag `--spread`")
            && e.for_flags().contains("--max-nfev")
            && !e.for_flags().contains("max_nfev"),
        "{}",
        e.for_flags()
    );
}

/// A TOML syntax error quotes its line escaped and shortened: no NUL or control byte and no
/// 300-digit number is echoed back whole.
#[test]
fn toml_errors_quote_the_line_escaped_and_shortened() {
    let digits = "1".repeat(300);
    let e = Plan::from_toml(
        &format!("name = \"t\"\n[scenario]\ntrain_positions = {digits}\n"),
        "t.toml",
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with("t.toml: line 3, column 19 (`train_positions = 111"),
        "{e}"
    );
    assert!(e.contains("...") && !e.contains(&digits[..100]), "{e}");
    assert!(e.len() < 400, "{} characters: {e}", e.len());
    let e = Plan::from_toml("name = \"b\u{1}\u{0}\"\n", "t.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("line 1, column"), "{e}");
    assert!(!e.chars().any(|c| c.is_control() && c != '\n'), "{e:?}");
    assert!(e.contains("\\u{1}"), "{e}");
}

/// A shots experiment's counts have the stand experiments' size limit, checked before any
/// allocation (each count, their total, and the stand comparison's positions): an error
/// naming the key, never an aborted allocation or an overflow.
#[test]
fn absurd_shots_layouts_are_refused_naming_the_key() {
    let source = concat!(env!("CARGO_MANIFEST_DIR"), "/../../experiments/field.toml");
    let text = std::fs::read_to_string(source).unwrap();
    for (from, to, key) in [
        ("per_group = 8", "per_group = 1000000000", "shots.per_group"),
        ("free = 8", "free = 1000000000", "shots.free"),
        ("groups = 2", "groups = 100000000", "shots.groups"),
        (
            "groups = 2",
            "groups = 400000",
            "shots.free + shots.groups x shots.per_group",
        ),
        (
            "per_group = 8",
            "per_group = 9223372036854775807",
            "shots.per_group",
        ),
        (
            "train_positions = 100",
            "train_positions = 1000000000",
            "scenario.train_positions",
        ),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        let e = Plan::from_toml(&bad, source).unwrap_err().to_string();
        assert!(e.contains(&format!("{key} = ")), "{to}: {e}");
        assert!(e.contains("limit"), "{to}: {e}");
    }
}

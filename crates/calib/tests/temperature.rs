//! Temperature-compensated calibration on the simulated stand: the compensated fits undo
//! the bias drift of `experiments/sweep_temperature.toml` (its largest value, 3e-4 m/s^2
//! per degC over 20-150 degC), the uncompensated ones do not; what a stand's temperature
//! spread leaves undetermined; and the errors a missing temperature gives.

use calib::{Calibration, FitData, Method, MethodI, MethodII, Objective};
use model::{AngleResiduals, Observation, Parameterisation, TemperatureOrder};
use simulator::{Drift, Role, Scenario, Set, Temperature};

/// The sweep's largest drift: accelerometer bias 3e-4 m/s^2 per degC (x, -y, z/2), the
/// magnetometer's at the same relative size; positions uniform in 20-150 degC, the true
/// errors holding at 20 degC.
fn drifting(scale: f64) -> Scenario {
    Scenario {
        temperature: Some(Temperature {
            range_c: [20.0, 150.0],
            reference_c: 20.0,
            acc: Drift {
                bias_per_c: [3e-4 * scale, -3e-4 * scale, 1.5e-4 * scale],
                scale_ppm_per_c: [0.0; 3],
            },
            mag: Drift {
                bias_per_c: [2.0e-5 * scale, -2.0e-5 * scale, 1.0e-5 * scale],
                scale_ppm_per_c: [0.0; 3],
            },
            ..Temperature::default()
        }),
        ..Scenario::paper()
    }
}

struct Sets {
    train_tilt: Vec<Observation>,
    train_az: Vec<Observation>,
    test_tilt: Vec<Observation>,
    test_az: Vec<Observation>,
    clean_tilt: Vec<Observation>,
    clean_az: Vec<Observation>,
}

fn sets(sc: &Scenario, seed: u64) -> Sets {
    let st = |set, role, n, noise| sc.stand(set, role, n, seed, noise).unwrap().observations();
    Sets {
        train_tilt: st(Set::Tilt, Role::Train, 100, true),
        train_az: st(Set::Azimuth, Role::Train, 100, true),
        test_tilt: st(Set::Tilt, Role::Test, 25, true),
        test_az: st(Set::Azimuth, Role::Test, 25, true),
        clean_tilt: st(Set::Tilt, Role::Test, 25, false),
        clean_az: st(Set::Azimuth, Role::Test, 25, false),
    }
}

/// Mean over seeds of the test sets' mean |error| (degrees): `[noisy, clean]` of the
/// inclination and, for a method with azimuths, of the azimuth.
fn mean_errors(method: &dyn Method, sc: &Scenario, seeds: &[u64]) -> ([f64; 2], [f64; 2]) {
    let (mut inc, mut az) = ([0.0; 2], [0.0; 2]);
    for &seed in seeds {
        let s = sets(sc, seed);
        let fit = method
            .fit(&FitData {
                tilt: &s.train_tilt,
                azimuth: &s.train_az,
            })
            .unwrap();
        for (k, (t, a)) in [(&s.test_tilt, &s.test_az), (&s.clean_tilt, &s.clean_az)]
            .into_iter()
            .enumerate()
        {
            let ev = fit.calibration.evaluate(t, a).unwrap();
            inc[k] += ev.inclination.unwrap().mean;
            if let Some(e) = ev.azimuth {
                az[k] += e.mean;
            }
        }
    }
    let n = seeds.len() as f64;
    (inc.map(|v| v / n), az.map(|v| v / n))
}

fn method_i(objective: Objective, temperature: TemperatureOrder) -> MethodI {
    let mut m = MethodI::new(objective, Parameterisation::Symmetric);
    m.settings.temperature = temperature;
    m.settings.identify = false;
    m
}

/// Four seeds: the comparison below is between fits on the same positions and noise (the
/// simulator draws attitudes, noise and temperatures from separate streams, so the drift
/// changes nothing else), and a compensated fit absorbs a linear bias drift exactly (it
/// only moves `O0` and `o1`), so its errors with and without drift agree to the solver's
/// tolerance on every seed; the seeds only guard the uncompensated side against one
/// lucky draw.
const SEEDS: [u64; 4] = [1, 2, 3, 4];

/// `mean_errors` of a compensated and a plain method without drift and at the sweep's
/// largest drift: `[comp no-drift, comp max, plain no-drift, plain max]`, each (inclination,
/// azimuth) as [`mean_errors`] gives them.
fn drift_errors(comp: &dyn Method, plain: &dyn Method) -> [([f64; 2], [f64; 2]); 4] {
    let (none, max) = (drifting(0.0), drifting(1.0));
    [
        mean_errors(comp, &none, &SEEDS),
        mean_errors(comp, &max, &SEEDS),
        mean_errors(plain, &none, &SEEDS),
        mean_errors(plain, &max, &SEEDS),
    ]
}

/// Issue 14's criterion for a method that fits both sensors: at the largest drift the
/// compensated fit's inclination and azimuth errors stay within 10% of its no-drift ones on
/// the noisy and the clean test set, the uncompensated fit's do not.
fn assert_compensation_holds(name: &str, comp: &dyn Method, plain: &dyn Method) {
    let [(c0, ca0), (c1, ca1), (p0, pa0), (p1, pa1)] = drift_errors(comp, plain);
    for (k, set) in ["noisy", "clean"].into_iter().enumerate() {
        println!(
            "{name} {set}: tilt compensated {:.5} -> {:.5}, uncompensated {:.5} -> {:.5}; azimuth compensated {:.5} -> {:.5}, uncompensated {:.5} -> {:.5} deg",
            c0[k], c1[k], p0[k], p1[k], ca0[k], ca1[k], pa0[k], pa1[k]
        );
        assert!(c1[k] <= 1.10 * c0[k], "{name} {set} tilt: {c1:?} vs {c0:?}");
        assert!(
            ca1[k] <= 1.10 * ca0[k],
            "{name} {set} azimuth: {ca1:?} vs {ca0:?}"
        );
        assert!(p1[k] > 1.10 * p0[k], "{name} {set} tilt: {p1:?} vs {p0:?}");
        assert!(
            pa1[k] > 1.10 * pa0[k],
            "{name} {set} azimuth: {pa1:?} vs {pa0:?}"
        );
    }
}

#[test]
fn compensated_method_i_undoes_the_largest_drift_of_the_sweep() {
    for objective in [Objective::Tilt, Objective::TwoStage] {
        let comp = method_i(objective, TemperatureOrder::Linear);
        let plain = method_i(objective, TemperatureOrder::None);
        let [(c0, ca0), (c1, ca1), (p0, pa0), (p1, pa1)] = drift_errors(&comp, &plain);
        for (k, set) in ["noisy", "clean"].into_iter().enumerate() {
            println!(
                "{objective} {set}: tilt compensated {:.5} -> {:.5} deg, uncompensated {:.5} -> {:.5} deg",
                c0[k], c1[k], p0[k], p1[k]
            );
            // within 10% of its own no-drift error (in fact equal to the solver tolerance:
            // the drift is in the model)
            assert!(
                c1[k] <= 1.10 * c0[k],
                "{objective} {set} tilt: {c1:?} vs {c0:?}"
            );
            // the uncompensated fit is not: the drift's 0.02-0.04 m/s^2 of offset over the
            // range is several times the noise of 0.008 m/s^2 (measured: 1.3x on the noisy
            // test, where the test readings' own noise dominates, 5x on the clean one)
            assert!(
                p1[k] > 1.10 * p0[k],
                "{objective} {set} tilt: {p1:?} vs {p0:?}"
            );
            if objective.has_mag() {
                println!(
                    "{objective} {set}: azimuth compensated {:.5} -> {:.5} deg, uncompensated {:.5} -> {:.5} deg",
                    ca0[k], ca1[k], pa0[k], pa1[k]
                );
                assert!(ca1[k] <= 1.10 * ca0[k], "{objective} {set} azimuth");
                assert!(pa1[k] > 1.10 * pa0[k], "{objective} {set} azimuth");
            }
        }
    }
}

/// Method II absorbs the drift in the same way (two seeds: the argument above holds per
/// seed, and the minimax fits are slower).
#[test]
fn compensated_method_ii_undoes_the_largest_drift() {
    let mut comp = MethodII::new(Objective::Tilt, Parameterisation::Symmetric);
    comp.settings.temperature = TemperatureOrder::Linear;
    comp.settings.identify = false;
    let (c0, _) = mean_errors(&comp, &drifting(0.0), &SEEDS[..2]);
    let (c1, _) = mean_errors(&comp, &drifting(1.0), &SEEDS[..2]);
    println!("sqp tilt: compensated {c0:?} -> {c1:?} deg (noisy, clean)");
    for k in 0..2 {
        assert!(c1[k] <= 1.10 * c0[k], "{c1:?} vs {c0:?}");
    }
}

/// The fitted temperature model of the drifting stand (seed 5, 100 + 100
/// positions, with or without noise) by `method`, and the positions' temperatures.
fn drifting_fit(method: &dyn Method, noise: bool) -> (model::TemperatureModel, Vec<f64>) {
    let sc = drifting(1.0);
    let st = |set, role| sc.stand(set, role, 100, 5, noise).unwrap().observations();
    let (tilt, az) = (st(Set::Tilt, Role::Train), st(Set::Azimuth, Role::Train));
    let fit = method
        .fit(&FitData {
            tilt: &tilt,
            azimuth: &az,
        })
        .unwrap();
    let Calibration::Sensor(c) = &fit.calibration else {
        panic!("a sensor calibration")
    };
    let temps = tilt.iter().chain(&az).map(|o| o.temp_c.unwrap()).collect();
    (c.temperature.expect("a temperature model"), temps)
}

/// The offset slopes of `t` are the simulated drift within `tol`.
fn assert_slopes_are_the_drift(t: &model::TemperatureModel, tol: f64) {
    let (o1, om) = (t.coefficients.acc.o1, t.coefficients.mag.o1);
    for (got, want) in o1.iter().zip([3e-4, -3e-4, 1.5e-4]) {
        assert!((got - want).abs() < tol, "Og_o1 {o1:?}");
    }
    for (got, want) in om.iter().zip([2e-5, -2e-5, 1e-5]) {
        assert!((got - want).abs() < tol, "Om_o1 {om:?}");
    }
}

/// The model is exact for the simulated drift: without noise, the fitted offset slopes
/// are the simulated bias drift (3e-4 m/s^2 per degC) to round-off, and T0 is the mean
/// training temperature; with noise they are estimates (printed).
#[test]
fn fitted_coefficients_are_the_drift() {
    for noise in [false, true] {
        let (t, temps) = drifting_fit(
            &method_i(Objective::TwoStage, TemperatureOrder::Linear),
            noise,
        );
        let mean = temps.iter().sum::<f64>() / temps.len() as f64;
        assert!((t.t0_c - mean).abs() < 1e-12);
        println!(
            "noise {noise}: Og_o1 {:?}, Om_o1 {:?}",
            t.coefficients.acc.o1, t.coefficients.mag.o1
        );
        if !noise {
            // the solver stops at gtol 1e-8 on residuals that are zero at the truth: the
            // slopes come out to ~1e-16 (1e-12 leaves room for other platforms' libm)
            assert_slopes_are_the_drift(&t, 1e-12);
        }
    }
}

fn identifiability(
    objective: Objective,
    order: TemperatureOrder,
    t: Temperature,
) -> calib::identify::Identifiability {
    let sc = Scenario {
        temperature: Some(t),
        ..Scenario::paper()
    };
    let s = sets(&sc, 9);
    let mut m = MethodI::new(objective, Parameterisation::Full);
    m.settings.temperature = order;
    m.fit(&FitData {
        tilt: &s.train_tilt,
        azimuth: &s.train_az,
    })
    .unwrap()
    .report
    .identifiability
    .unwrap()
}

/// Names of the parameters in the unidentified directions (the report keeps the components
/// of at least 1e-3 of the largest, judged in the scaled parameters).
fn unidentified(id: &calib::identify::Identifiability) -> Vec<String> {
    let mut v: Vec<String> = id
        .directions
        .iter()
        .filter(|d| d.unidentified)
        .flat_map(|d| d.components.iter())
        .map(|c| c.0.clone())
        .collect();
    v.sort();
    v.dedup();
    v
}

#[test]
fn one_temperature_determines_no_slope() {
    let at_25 = Temperature::default();
    let id = identifiability(Objective::Tilt, TemperatureOrder::Linear, at_25);
    let names = unidentified(&id);
    println!("one temperature: {names:?}");
    // all six temperature terms of the accelerometer, none determined
    for n in [
        "Kg_s1_x", "Kg_s1_y", "Kg_s1_z", "Og_o1_x", "Og_o1_y", "Og_o1_z",
    ] {
        assert!(names.iter().any(|x| x == n), "{n} not reported: {names:?}");
    }
    // six temperature terms, less the common scale slope the gauge row holds at zero, and
    // the tilt's own gauges (the scale and the rotation about z of a full Kg)
    assert_eq!(id.n_params - id.rank, 5 + 2, "{:?}", id.singular_values);
}

#[test]
fn two_temperatures_determine_no_second_order() {
    let two_steps = Temperature {
        range_c: [25.0, 150.0],
        reference_c: 25.0,
        steps: Some(2),
        ..Temperature::default()
    };
    let id = identifiability(Objective::Tilt, TemperatureOrder::Quadratic, two_steps);
    let names = unidentified(&id);
    println!("two temperatures: {names:?}");
    // dT^2 is a line in dT through two temperatures: the second-order offsets are the
    // first-order ones and O0 (and, with a full K0, the second-order scales are the
    // first-order ones and a column scaling of K0)
    for n in ["Og_o2_x", "Og_o2_y", "Og_o2_z", "Kg_s2_x", "Kg_s2_y"] {
        assert!(names.iter().any(|x| x == n), "{n} not reported: {names:?}");
    }
    // three temperatures determine the second order too
    let three = Temperature {
        steps: Some(3),
        ..two_steps
    };
    let id3 = identifiability(Objective::Tilt, TemperatureOrder::Quadratic, three);
    println!(
        "two temperatures: {} of {} determined; three: {} of {}",
        id.rank, id.n_params, id3.rank, id3.n_params
    );
    // Two: the three o2, the two differences of the s2 (their common part is held by the
    // gauge row) and the scale of Kg. Three: the scale of Kg alone. (The rotation of a full
    // Kg about z, an exact gauge of the tilt without temperature terms, is only weakly
    // identified here: per-axis scale slopes do not commute with it.)
    assert_eq!(id.n_params - id.rank, 3 + 2 + 1, "{:?}", id.singular_values);
    assert_eq!(id3.n_params - id3.rank, 1, "{:?}", unidentified(&id3));
}

#[test]
fn missing_temperatures_are_named() {
    let s = sets(&drifting(1.0), 3);
    let mut tilt = s.train_tilt.clone();
    tilt[17].temp_c = None;
    let m = method_i(Objective::Tilt, TemperatureOrder::Linear);
    let e = m
        .fit(&FitData {
            tilt: &tilt,
            azimuth: &[],
        })
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "tilt position 17 has no temperature (temp_c): a temperature-compensated fit or calibration needs the temperature of every reading"
    );
    // a temperature calibration meets a reading without a temperature
    let fit = m
        .fit(&FitData {
            tilt: &s.train_tilt,
            azimuth: &[],
        })
        .unwrap();
    let mut test = s.test_tilt.clone();
    test[4].temp_c = None;
    let e = fit.calibration.evaluate(&test, &[]).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("tilt position 4 has no temperature"),
        "{e}"
    );
    let e = fit.calibration.angles(&test[0].g, &test[0].m).unwrap_err();
    assert!(
        e.to_string().starts_with("the reading has no temperature"),
        "{e}"
    );
    // with the temperature it corrects
    let a = fit.calibration.angles_of(&test[0]).unwrap();
    assert!((a.inc - test[0].inc).abs().to_degrees() < 0.5);
}

/// A fit without temperature terms never reads `temp_c`: the same data with the
/// temperatures removed give the same fit, bit for bit.
#[test]
fn fits_without_temperature_ignore_temp_c() {
    let s = sets(&drifting(1.0), 6);
    let strip = |v: &[Observation]| -> Vec<Observation> {
        v.iter()
            .map(|o| Observation { temp_c: None, ..*o })
            .collect()
    };
    let (tilt, az) = (strip(&s.train_tilt), strip(&s.train_az));
    for objective in [Objective::Tilt, Objective::TwoStage] {
        let m = method_i(objective, TemperatureOrder::None);
        let a = m
            .fit(&FitData {
                tilt: &s.train_tilt,
                azimuth: &s.train_az,
            })
            .unwrap();
        let b = m
            .fit(&FitData {
                tilt: &tilt,
                azimuth: &az,
            })
            .unwrap();
        assert_eq!(a.calibration, b.calibration);
        assert_eq!(a.report.parameters, b.report.parameters);
    }
}

/// The temperature columns of the whole two-stage problem at a fitted solution on
/// simulated data agree with central finite differences (the model's property tests do
/// this over random inputs; this is the same check where the fits actually work).
#[test]
fn temperature_columns_match_finite_differences_at_a_fit() {
    let s = sets(&drifting(1.0), 8);
    let fit = method_i(Objective::Joint, TemperatureOrder::Quadratic)
        .fit(&FitData {
            tilt: &s.train_tilt,
            azimuth: &s.train_az,
        })
        .unwrap();
    let Calibration::Sensor(c) = &fit.calibration else {
        panic!("a sensor calibration")
    };
    let mut res = AngleResiduals::joint(Parameterisation::Symmetric, &s.train_tilt, &s.train_az);
    res.temperature = c.temperature;
    let probe = model::ProbeErrors {
        acc: c.acc,
        mag: c.mag.unwrap(),
    };
    let p = res.pack(&probe).unwrap();
    let names = res.names();
    let (m, n) = (res.n_residuals(), res.n_params());
    let (mut r, mut jac) = (vec![0.0; m], vec![0.0; m * n]);
    res.residuals_jacobian(&p, &mut r, &mut jac).unwrap();
    let mut checked = 0;
    for j in (0..n).filter(|&j| names[j].contains("_s") || names[j].contains("_o")) {
        // the step moves the sensor by a relative 1e-6 at the stand's largest |T - T0|
        // (~65 degC): see the model's property test for why 1e-6 of the column's scale
        // plus 1e-8 holds
        let order = if names[j].contains('2') { 2 } else { 1 };
        let unit = 65f64.powi(-order);
        let h = 1e-6 * unit;
        let (mut pp, mut pm) = (p.clone(), p.clone());
        pp[j] += h;
        pm[j] -= h;
        let (mut rp, mut rm) = (vec![0.0; m], vec![0.0; m]);
        res.residuals(&pp, &mut rp).unwrap();
        res.residuals(&pm, &mut rm).unwrap();
        let scale = (0..m)
            .map(|i| (jac[i * n + j] * unit).abs())
            .fold(0.0, f64::max);
        for i in 0..m {
            let fd = (rp[i] - rm[i]) / (2.0 * h) * unit;
            let an = jac[i * n + j] * unit;
            assert!(
                (fd - an).abs() <= 1e-6 * scale + 1e-8,
                "d r{i} / d {}: {an} vs {fd}",
                names[j]
            );
        }
        checked += 1;
    }
    assert_eq!(checked, 2 * 12);
}

fn vector(temperature: TemperatureOrder) -> calib::VectorMethod {
    calib::VectorMethod {
        param: Parameterisation::Symmetric,
        field: model::EarthField::from_degrees(1.0, 60.0),
        temperature,
    }
}

/// The efficient estimator with temperature terms: at the sweep's largest drift the
/// compensated vector calibration keeps its no-drift errors (the drift is in its model, so
/// on the same positions and noise the errors agree to the solver's tolerance), the plain
/// one does not; without noise its offset slopes are the simulated drift.
#[test]
fn compensated_vector_calibration_undoes_the_largest_drift() {
    let comp = vector(TemperatureOrder::Linear);
    let plain = vector(TemperatureOrder::None);
    assert_compensation_holds("vector", &comp, &plain);
    // noise-free readings, an exact model: LM's tolerances (1e-8 relative) leave the
    // slopes within ~1e-10 of the truth; 1e-9 is the tolerance
    let (t, _) = drifting_fit(&comp, false);
    assert_slopes_are_the_drift(&t, 1e-9);
}

/// A stand at one temperature determines no slope: the vector calibration says so, naming
/// the temperatures it found, instead of returning arbitrary coefficients.
#[test]
fn vector_calibration_needs_a_temperature_spread() {
    let sc = drifting(1.0);
    let mut obs = sc
        .stand(Set::Azimuth, Role::Train, 40, 3, true)
        .unwrap()
        .observations();
    for o in &mut obs {
        o.temp_c = Some(25.0);
    }
    let err = vector(TemperatureOrder::Linear)
        .fit(&FitData {
            tilt: &obs,
            azimuth: &obs,
        })
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("2 or more distinct temperatures") && err.contains("25 degC"),
        "{err}"
    );
    for o in &mut obs {
        o.temp_c = None;
    }
    let err = vector(TemperatureOrder::Linear)
        .fit(&FitData {
            tilt: &obs,
            azimuth: &obs,
        })
        .unwrap_err()
        .to_string();
    assert!(err.contains("training position 0"), "{err}");
}

/// The reference-free calibration of the stand's readings (`method = "field"`) with linear
/// temperature terms keeps its no-drift errors at the sweep's largest drift; without them it
/// does not (the same criteria as the stand methods above). The paper's stand has no
/// same-direction groups, so the probe frame is the field fit's own and the terms carry
/// over exactly.
#[test]
fn compensated_field_calibration_undoes_the_largest_drift() {
    let field = |t: TemperatureOrder| {
        calib::MethodSpec::Field(calib::FieldSpec {
            temperature: t,
            ..calib::FieldSpec::default()
        })
        .build(&calib::Site::default())
        .unwrap()
    };
    let (comp, plain) = (
        field(TemperatureOrder::Linear),
        field(TemperatureOrder::None),
    );
    assert_compensation_holds("field", comp.as_ref(), plain.as_ref());
}

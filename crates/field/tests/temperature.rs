//! Temperature-compensated field calibration on the simulator's shots: exact recovery of
//! the temperature terms on noiseless shots, the leave-one-out accuracy under a large
//! drift, and clear errors.
use field::{Error, Options, Stage, calibrate, loo};
use model::{BodyAxis, Shot, TemperatureOrder};
use simulator::{Drift, GivenSensor, Scenario, ShotsPattern, Temperature, TrueErrors};

/// The drift at the largest point of the stand's temperature sweep, in units of the field:
/// 3e-4 m/s^2 per degC on an accelerometer of 9.8 m/s^2 per g is 3.06e-5 g per degC (and
/// the sweep's magnetometer drift is the same relative size).
const BIAS_PER_C: f64 = 3.06e-5;

/// A scale drift of 300 ppm/degC (4 % over 20-150 degC): the bias drift alone moves a
/// field calibration's LOO accuracy by under 2 % (its mean is absorbed by the offsets and
/// its spread, 0.2 % of the field, is near the noise), the scale drift is what makes the
/// uncompensated fit lose accuracy.
const SCALE_PPM_PER_C: f64 = 300.0;

/// The MEMS device of the field experiment with its shots' temperatures uniform over
/// 20-150 degC and the given drift per axis (bias per degC in units of the field, scale
/// in ppm per degC), different on each axis.
fn scenario(bias: f64, scale_ppm: f64) -> Scenario {
    let d = |b: f64, s: f64| Drift {
        bias_per_c: [b, -b, 0.5 * b],
        scale_ppm_per_c: [s, -0.8 * s, 0.6 * s],
    };
    Scenario {
        temperature: Some(Temperature {
            range_c: [20.0, 150.0],
            reference_c: 20.0,
            acc: d(bias, scale_ppm),
            mag: d(bias, scale_ppm),
            ..Temperature::default()
        }),
        ..Scenario::field_mems()
    }
}

#[test]
fn compensated_loo_accuracy_is_unmoved_by_a_large_drift() {
    // 12 devices of the field experiment, the usual 24-shot layout, noise 0.1 deg per
    // component; the same devices, attitudes, noise and temperatures with and without the
    // drift (the simulator's streams are per purpose).
    let pattern = ShotsPattern::field_mems();
    let plain = Options::default();
    let comp = Options::default().temperature(TemperatureOrder::Linear);
    let calm = scenario(0.0, 0.0);
    let hot = scenario(BIAS_PER_C, SCALE_PPM_PER_C);
    let n = 12;
    let (mut p0, mut c0, mut p1, mut c1) = (0.0, 0.0, 0.0, 0.0);
    for seed in 0..n {
        let s0 = calm.shots(&pattern, seed).unwrap().shots;
        let s1 = hot.shots(&pattern, seed).unwrap().shots;
        let axis = BodyAxis::Z;
        let r = [
            loo(&s0, axis, &plain).unwrap(),
            loo(&s0, axis, &comp).unwrap(),
            loo(&s1, axis, &plain).unwrap(),
            loo(&s1, axis, &comp).unwrap(),
        ];
        for x in &r {
            assert_eq!(x.unconverged, 0, "seed {seed}");
        }
        println!(
            "seed {seed}: no drift plain {:.4} compensated {:.4}; drift plain {:.4} compensated {:.4} deg",
            r[0].accuracy_deg, r[1].accuracy_deg, r[2].accuracy_deg, r[3].accuracy_deg
        );
        p0 += r[0].accuracy_deg;
        c0 += r[1].accuracy_deg;
        p1 += r[2].accuracy_deg;
        c1 += r[3].accuracy_deg;
    }
    let k = n as f64;
    let (p0, c0, p1, c1) = (p0 / k, c0 / k, p1 / k, c1 / k);
    println!(
        "mean LOO: no drift plain {p0:.4} compensated {c0:.4}; drift plain {p1:.4} ({:.3} x) \
         compensated {c1:.4} ({:.3} x its no-drift, {:.3} x plain no-drift)",
        p1 / p0,
        c1 / c0,
        c1 / p0
    );
    // Measured: compensated 1.008 x its no-drift accuracy (the remainder: the simulator
    // scales the raw axes, diag(1 + s dT) K, and the model the calibrated ones,
    // K (I + S1 dT), which differ by s dT times the misalignment, ~1e-4 of the field).
    // The bound is 10 %.
    assert!(c1 < 1.10 * c0, "compensated {c1} vs its no-drift {c0}");
    // Measured: uncompensated 1.51 x. Well outside the 10 % band.
    assert!(p1 > 1.3 * p0, "uncompensated {p1} vs its no-drift {p0}");
    // The 12 temperature terms cost accuracy when there is no drift (24 shots, 35 instead
    // of 23 parameters): measured 1.08 x; and against the plain fit without drift the
    // compensated one under drift is 1.09 x. 15 % bounds both with a margin for the
    // trial-to-trial scatter of means of 12 devices.
    assert!(
        c0 < 1.15 * p0,
        "compensated {c0} vs plain {p0} without drift"
    );
    assert!(
        c1 < 1.15 * p0,
        "compensated {c1} vs plain {p0} without drift"
    );
}

/// A device whose sensors have no misalignment (diagonal K, no rotation between them):
/// then the simulator's raw-axis scale drift `diag(1 + s dT) K` is exactly the model's
/// `K (I + S1 dT)`, so noiseless shots determine the terms exactly.
fn diagonal_device() -> Scenario {
    let diag = |a: f64, b: f64, c: f64, o: [f64; 3]| GivenSensor {
        k: [[a, 0.0, 0.0], [0.0, b, 0.0], [0.0, 0.0, c]],
        o,
    };
    Scenario {
        errors: TrueErrors::Given {
            acc: diag(1.02, 0.98, 1.01, [0.03, -0.02, 0.01]),
            mag: diag(0.97, 1.03, 1.0, [0.2, -0.1, 0.25]),
        },
        noise: simulator::Noise {
            sigma_g: 0.0,
            sigma_m: 0.0,
        },
        ..scenario(BIAS_PER_C, SCALE_PPM_PER_C)
    }
}

#[test]
fn noiseless_shots_recover_the_temperature_terms() {
    let pattern = ShotsPattern::field_mems();
    let sc = diagonal_device();
    let sim = sc.shots(&pattern, 3).unwrap();
    let drift = sc.temperature.unwrap();
    for order in [TemperatureOrder::Linear, TemperatureOrder::Quadratic] {
        let opts = Options::default().temperature(order).t0_c(Some(20.0));
        let cal = calibrate(&sim.shots, BodyAxis::Z, &opts).unwrap();
        assert!(cal.solve.as_ref().unwrap().converged);
        let t = cal.temperature.unwrap();
        assert_eq!((t.order, t.t0_c), (order, 20.0));
        // The true device is at 20 degC: the calibration's K0 and O0 hold there. The
        // gauge-fixed frame is the true one (a diagonal K_g is symmetric). K is recovered
        // up to its scale (the calibrated fields have mean norm 1; this device's true
        // calibrated norms at the shots' temperatures are 1 too); 1e-6 relative is the
        // solver's tolerance (1e-10 on order-one parameters) through a condition of ~1e3.
        for (fit, truth, c, d) in [
            (&cal.acc, &sim.errors.acc, &t.coefficients.acc, &drift.acc),
            (&cal.mag, &sim.errors.mag, &t.coefficients.mag, &drift.mag),
        ] {
            assert!((fit.k - truth.k).norm() < 1e-6, "{}\n{}", fit.k, truth.k);
            assert!((fit.o - truth.o).norm() < 1e-6);
            for a in 0..3 {
                // s1 in 1/degC against ppm/degC; o1 in raw units per degC.
                assert!(
                    (c.s1[a] - d.scale_ppm_per_c[a] * 1e-6).abs() < 1e-9,
                    "{c:?}"
                );
                assert!((c.o1[a] - d.bias_per_c[a]).abs() < 1e-9, "{c:?}");
                // The drift is linear: no curvature.
                assert!(c.s2[a].abs() < 1e-11 && c.o2[a].abs() < 1e-11, "{c:?}");
            }
        }
        // Every shot's pointing direction is the truth's, at its own temperature.
        for (s, truth) in cal.angles(&sim.shots).unwrap().iter().zip(&sim.truth) {
            assert!((s.inc_deg - truth.inc_deg).abs() < 1e-5);
            assert!(model::wrap_180_deg(s.az_deg - truth.az_deg).abs() < 1e-5);
        }
        // And the identifiability report names the terms.
        let j = cal.jacobian_physical();
        for name in ["Kg_s1_x", "Og_o1_z", "Km_s1_y", "Om_o1_x"] {
            assert!(j.names.iter().any(|n| n == name), "{name}: {:?}", j.names);
        }
        assert_eq!(
            j.names.iter().filter(|n| n.contains("_s2_")).count(),
            if order == TemperatureOrder::Quadratic {
                6
            } else {
                0
            }
        );
    }
}

fn field_shots(seed: u64) -> Vec<Shot> {
    scenario(BIAS_PER_C, SCALE_PPM_PER_C)
        .shots(&ShotsPattern::field_mems(), seed)
        .unwrap()
        .shots
}

#[test]
fn temperature_errors_are_clear() {
    let lin = Options::default().temperature(TemperatureOrder::Linear);
    // A shot without a temperature.
    let mut s = field_shots(1);
    s[7].temp_c = None;
    let e = calibrate(&s, BodyAxis::Z, &lin).unwrap_err();
    assert!(
        matches!(e, Error::MissingTemperature { index: 7, .. }),
        "{e}"
    );
    assert!(
        e.to_string()
            .contains("shot 8 (1-based) has no temperature (temp_c)"),
        "{e}"
    );
    // Without temperature terms the temperatures are not needed.
    assert!(calibrate(&s, BodyAxis::Z, &Options::default()).is_ok());
    // A non-finite one.
    s[7].temp_c = Some(f64::NAN);
    let e = calibrate(&s, BodyAxis::Z, &lin).unwrap_err();
    assert!(
        matches!(e, Error::NonFiniteTemperature { index: 7, .. }),
        "{e}"
    );
    // All at one temperature: no slope.
    let mut s = field_shots(1);
    for x in &mut s {
        x.temp_c = Some(25.0);
    }
    let e = calibrate(&s, BodyAxis::Z, &lin).unwrap_err();
    assert_eq!(
        e.to_string(),
        "a linear temperature fit needs shots at 2 or more distinct temperatures, found 1: \
         25 degC; the temperature terms are not determined (take shots across the \
         temperature range, or fit without temperature terms)"
    );
    // Two temperatures: a slope, but no curvature.
    for (i, x) in s.iter_mut().enumerate() {
        x.temp_c = Some(if i % 2 == 0 { 25.0 } else { 90.0 });
    }
    assert!(calibrate(&s, BodyAxis::Z, &lin).is_ok());
    let quad = Options::default().temperature(TemperatureOrder::Quadratic);
    let e = calibrate(&s, BodyAxis::Z, &quad).unwrap_err();
    assert!(
        matches!(e, Error::TooFewTemperatures { needed: 3, ref found, .. } if found == &[25.0, 90.0]),
        "{e}"
    );
    // Only the joint refinement fits temperature terms.
    let e = calibrate(&s, BodyAxis::Z, &lin.clone().stage(Stage::Aligned)).unwrap_err();
    assert!(matches!(e, Error::TemperatureStage { .. }), "{e}");
    // A calibration with temperature terms refuses a reading without a temperature
    // rather than guess it.
    let cal = calibrate(&field_shots(2), BodyAxis::Z, &lin).unwrap();
    let mut s = field_shots(2);
    s[3].temp_c = None;
    let e = cal.angles(&s).unwrap_err();
    assert!(
        matches!(e, Error::MissingTemperature { index: 3, .. }),
        "{e}"
    );
    assert!(cal.pointing(&s[3].g, &s[3].m, None).is_err());
    assert!(cal.pointing(&s[3].g, &s[3].m, Some(60.0)).is_ok());
    // T0 defaults to the mean of the shots' temperatures (1e-12: the same sum).
    let all = field_shots(2);
    let mean = all.iter().filter_map(|x| x.temp_c).sum::<f64>() / all.len() as f64;
    let t0 = cal.temperature.unwrap().t0_c;
    assert!((t0 - mean).abs() < 1e-12, "{t0} vs {mean}");
}

#[test]
fn loo_refits_with_the_same_temperature_order() {
    let s = field_shots(4);
    let lin = Options::default().temperature(TemperatureOrder::Linear);
    let l = loo(&s, BodyAxis::Z, &lin).unwrap();
    let p = loo(&s, BodyAxis::Z, &Options::default()).unwrap();
    assert_eq!(l.shots.len(), 16);
    assert_eq!(l.unconverged, 0);
    // Under this drift the compensated refits predict the held-out shots better.
    assert!(
        l.accuracy_deg < p.accuracy_deg,
        "{} vs {}",
        l.accuracy_deg,
        p.accuracy_deg
    );
}

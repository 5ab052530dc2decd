//! The reference-free calibration as a stand method (`method = "field"`): the grouping of
//! stand positions, the frame conversion into the probe frame, and its accuracy on the
//! paper's stand and on a stand with rolled settings.

use calib::field_method::stand_shots;
use calib::{FieldSpec, FieldStage, FitData, MethodSpec, Site};
use model::{Attitude, EarthField, Observation};
use simulator::{Scenario, Simulator, derive_seed};

/// The field magnitude of the noiseless stands: not 1, so that a wrong scale of `Km` shows
/// (not in the azimuth, which ignores it, but in the corrected field's magnitude).
const B: f64 = 2.0;

fn site() -> Site {
    Site {
        b: B,
        dip_deg: 60.0,
        identify: false,
    }
}

fn spec(stage: FieldStage) -> MethodSpec {
    MethodSpec::Field(FieldSpec {
        stage,
        ..FieldSpec::default()
    })
}

/// Noiseless readings of attitudes `atts` (degrees) with the paper's true errors.
fn clean(atts: &[[f64; 3]]) -> Vec<Observation> {
    let sim = Simulator::new(&Scenario::paper()).unwrap();
    let truth = sim.trial(derive_seed(7, &[0])).truth;
    let field = EarthField::from_degrees(B, 60.0);
    atts.iter()
        .map(|d| {
            let a = Attitude::from_degrees(d[0], d[1], d[2]);
            let g = truth.acc.apply(&model::gravity_probe(&a));
            let m = truth.mag.apply(&model::field_probe(&a, &field));
            let mut o = Observation::new(g, m, a.inc, a.az);
            o.tf = Some(a.tf);
            o
        })
        .collect()
}

/// Four settings 90 deg apart in heading at INC 30, 60, 90, 120, each rolled in four
/// toolface steps, plus 16 free positions: the layout of a stand that rolls the tool.
fn rolled_stand() -> Vec<[f64; 3]> {
    let mut v = Vec::new();
    for (k, inc) in [30.0, 60.0, 90.0, 120.0].into_iter().enumerate() {
        for tf in [0.0, 90.0, 180.0, 270.0] {
            v.push([inc, 90.0 * k as f64 + 10.0, tf + 15.0 * k as f64]);
        }
    }
    for i in 0..16 {
        let f = i as f64;
        v.push([10.0 + 7.0 * f, 23.0 * f + 5.0, 41.0 * f + 3.0]);
    }
    v
}

#[test]
fn stand_positions_sharing_a_direction_form_groups_of_three_or_more() {
    let mut atts = rolled_stand();
    // two positions at a fifth setting: too few for a group
    atts.push([45.0, 300.0, 0.0]);
    atts.push([45.0, 300.0, 180.0]);
    // vertical positions point the same way whatever their azimuth
    for az in [0.0, 120.0, 240.0] {
        atts.push([0.0, az, az]);
    }
    let obs = clean(&atts);
    let shots = stand_shots(&obs, 0.05);
    let groups: Vec<Option<u32>> = shots.iter().map(|s| s.group).collect();
    for k in 0..4 {
        assert!(
            groups[4 * k..4 * k + 4]
                .iter()
                .all(|g| *g == Some(k as u32))
        );
    }
    assert!(groups[16..34].iter().all(Option::is_none), "{groups:?}");
    assert!(groups[34..].iter().all(|g| *g == Some(4)), "{groups:?}");
    // readings and temperatures pass through unchanged
    assert!(
        shots
            .iter()
            .zip(&obs)
            .all(|(s, o)| s.g == o.g && s.m == o.m)
    );
}

/// Without noise, the reference-free calibration of a symmetric-K probe is exact, so the
/// probe-frame conversion (`Kg = K_g R^T`, `Km = K_m R^T / B`) must reproduce every angle:
/// the errors are round-off (1e-9 deg is 2e-11 rad, a thousand times the rounding of the
/// solves). The paper's true errors are symmetric (eq 27, eq 32).
#[test]
fn noiseless_stand_angles_are_exact_at_every_stage() {
    let obs = clean(&rolled_stand());
    let test = clean(&[
        [17.0, 33.0, 71.0],
        [64.0, 200.0, 10.0],
        [101.0, 290.0, 250.0],
    ]);
    for stage in [
        FieldStage::Ellipsoid,
        FieldStage::Aligned,
        FieldStage::Joint,
    ] {
        let m = spec(stage).build(&site()).unwrap();
        let fit = m
            .fit(&FitData {
                tilt: &obs,
                azimuth: &obs,
            })
            .unwrap();
        assert!(fit.report.success(), "{stage:?}: {:?}", fit.report.stages);
        let ev = fit.calibration.evaluate(&test, &test).unwrap();
        let (inc, az) = (ev.inclination.unwrap().max, ev.azimuth.unwrap().max);
        assert!(inc < 1e-9 && az < 1e-9, "{stage:?}: inc {inc:e}, az {az:e}");
        // the calibrated field has the site's magnitude, gravity magnitude 1 (relative
        // 1e-9: round-off of the solves, as above)
        let calib::Calibration::Sensor(s) = &fit.calibration else {
            panic!("a sensor calibration")
        };
        let mag = s.mag.unwrap();
        for o in &test {
            let g = s.acc.correct(&o.g, "Kg").unwrap().norm();
            let m = mag.correct(&o.m, "Km").unwrap().norm();
            assert!(
                (g - 1.0).abs() < 1e-9 && (m / B - 1.0).abs() < 1e-9,
                "{g} {m}"
            );
        }
    }
}

/// On the paper's noisy stand (random attitudes, no repeated directions) every stage works
/// without groups. Clean-test mean errors over 20 trials: the ellipsoid stage (an algebraic
/// fit, not a maximum-likelihood one) within 0.05 deg inclination and 0.1 deg azimuth;
/// the joint refinement (maximum likelihood on the magnitudes and the dip) better in both
/// by more than 15 % (measured 0.0085 / 0.026 deg against 0.0064 / 0.020: 1.34 and 1.27
/// times); for scale, the angle-and-invariant method, which also
/// has INC and AZ, reaches about 0.006 / 0.015 deg on this stand.
#[test]
fn paper_stand_is_calibrated_without_references() {
    let sim = Simulator::new(&Scenario::paper()).unwrap();
    let mut mean = Vec::new();
    for stage in [FieldStage::Ellipsoid, FieldStage::Joint] {
        let m = spec(stage).build(&site()).unwrap();
        let (mut inc, mut az) = (0.0, 0.0);
        let n = 20;
        for t in 0..n {
            let trial = sim.trial(derive_seed(11, &[t]));
            let tilt = trial.train_tilt.observations();
            let azim = trial.train_azimuth.observations();
            let fit = m
                .fit(&FitData {
                    tilt: &tilt,
                    azimuth: &azim,
                })
                .unwrap();
            assert!(fit.report.success(), "{stage:?}: {:?}", fit.report.stages);
            let ev = fit
                .calibration
                .evaluate(
                    &trial.test_tilt_clean.observations(),
                    &trial.test_azimuth_clean.observations(),
                )
                .unwrap();
            inc += ev.inclination.unwrap().mean / n as f64;
            az += ev.azimuth.unwrap().mean / n as f64;
        }
        eprintln!("paper stand, {stage:?} stage, clean test: inc {inc:.5}, az {az:.5} deg");
        mean.push((inc, az));
    }
    let [(ei, ea), (ji, ja)] = mean[..] else {
        unreachable!()
    };
    assert!(ei < 0.05 && ea < 0.1, "ellipsoid: inc {ei}, az {ea}");
    assert!(
        1.15 * ji < ei && 1.15 * ja < ea,
        "joint {ji} {ja} vs ellipsoid {ei} {ea}"
    );
}

/// The report names what reference-free readings cannot determine: on a stand without
/// groups, six directions: the common rotation of the body frame (three combinations of the
/// two sensors' antisymmetric parts) and the three rotations of the pointing axis (its two
/// tilts have no group to fix them, the roll is never fixed); with rolled groups four: the
/// common rotation (now turning the axis with it) and the roll.
#[test]
fn the_report_names_what_the_readings_do_not_determine() {
    let site = Site {
        identify: true,
        ..site()
    };
    let m = spec(FieldStage::Joint).build(&site).unwrap();
    let note = |obs: &[Observation]| -> String {
        let fit = m
            .fit(&FitData {
                tilt: obs,
                azimuth: obs,
            })
            .unwrap();
        fit.report
            .warnings
            .iter()
            .find(|w| w.starts_with("identifiability"))
            .cloned()
            .unwrap()
    };
    let sim = Simulator::new(&Scenario::paper()).unwrap();
    let free = sim
        .trial(derive_seed(11, &[0]))
        .train_azimuth
        .observations();
    let n = note(&free);
    assert!(n.contains("rank 22 of 28"), "{n}");
    for axis in ["axis_rot_x", "axis_rot_y", "axis_rot_z"] {
        assert!(n.contains(axis), "{n}");
    }
    // 4 groups add 8 direction parameters
    let n = note(&clean(&rolled_stand()));
    assert!(
        n.contains("rank 32 of 36") && n.contains("axis_rot_z"),
        "{n}"
    );
}

//! Method I and Method II on the paper scenario (docs/MODEL.md section 4): what the issues ask them
//! to show, as tests.

use calib::{Calibration, FitData, Method, MethodI, MethodII, Objective};
use model::{Observation, Parameterisation};
use simulator::{Role, Scenario, Set};

fn stand(set: Set, role: Role, n: usize, seed: u64, noise: bool) -> Vec<Observation> {
    Scenario::paper()
        .stand(set, role, n, seed, noise)
        .unwrap()
        .observations()
}

struct Sets {
    train_tilt: Vec<Observation>,
    train_az: Vec<Observation>,
    test_tilt: Vec<Observation>,
    test_az: Vec<Observation>,
    test_tilt_clean: Vec<Observation>,
}

fn sets(seed: u64) -> Sets {
    Sets {
        train_tilt: stand(Set::Tilt, Role::Train, 100, seed, true),
        train_az: stand(Set::Azimuth, Role::Train, 100, seed, true),
        test_tilt: stand(Set::Tilt, Role::Test, 25, seed, true),
        test_az: stand(Set::Azimuth, Role::Test, 25, seed, true),
        test_tilt_clean: stand(Set::Tilt, Role::Test, 25, seed, false),
    }
}

fn data(s: &Sets) -> FitData<'_> {
    FitData {
        tilt: &s.train_tilt,
        azimuth: &s.train_az,
    }
}

/// The final cost of Method I tilt on `incal simulate --positions 100 --seed 7` (the paper
/// scenario's tilt training set, seed 7) computed once with an independent solver:
/// scipy 1.x `least_squares(method='trf', ftol=xtol=gtol=1e-15)` on the same residuals
/// (eq 19 from eq 17, symmetric K), started from Kg = 9.8 I, Og = 0; the script is
/// `scripts/reference_tilt_cost.py`.
const SCIPY_TILT_COST_SEED7: f64 = 3.353_461_446_620e-5;

#[test]
fn method_i_tilt_recovers_the_identifiable_part() {
    let s = sets(7);
    let fit = MethodI::new(Objective::Tilt, Parameterisation::Symmetric)
        .fit(&data(&s))
        .unwrap();
    assert!(fit.report.success(), "{}", fit.report.status_line());
    // the reference cost, to 1e-8 relative (both solvers stop at ftol-level changes of a
    // cost that is flat to 1e-10 relative near the optimum; the gauge direction (scale of
    // Kg) leaves the cost unchanged, so only the cost is compared, not the parameters)
    let cost = fit.report.stages[0].final_cost;
    assert!(
        ((cost - SCIPY_TILT_COST_SEED7) / SCIPY_TILT_COST_SEED7).abs() < 1e-8,
        "cost {cost:.10e} vs scipy {SCIPY_TILT_COST_SEED7:.10e}"
    );
    // test errors of the paper's order (mean a few hundredths of a degree)
    let noisy = fit
        .calibration
        .evaluate(&s.test_tilt, &[])
        .unwrap()
        .inclination
        .unwrap();
    let clean = fit
        .calibration
        .evaluate(&s.test_tilt_clean, &[])
        .unwrap()
        .inclination
        .unwrap();
    assert!(
        noisy.mean > 0.01 && noisy.mean < 0.1,
        "noisy mean {}",
        noisy.mean
    );
    // the clean twin separates calibration error from noise
    assert!(
        clean.mean < noisy.mean,
        "clean {} vs noisy {}",
        clean.mean,
        noisy.mean
    );
    // identifiability: the overall scale of Kg is not determined by tilt (docs/MODEL.md section 2)
    let id = fit.report.identifiability.as_ref().unwrap();
    assert_eq!(id.rank, 8, "{:?}", id.singular_values);
    let d = &id.directions[0];
    assert!(d.unidentified);
    let diag: Vec<&(String, f64)> = d
        .components
        .iter()
        .filter(|(n, _)| n == "Kg_xx" || n == "Kg_yy" || n == "Kg_zz")
        .collect();
    assert_eq!(diag.len(), 3, "{:?}", d.components);
    assert!(diag.iter().all(|(_, c)| (c - 1.0).abs() < 0.05));
    assert!(d.inclination_rms_deg_per_unit < 1e-9);
}

#[test]
fn azimuth_only_drifts_in_tilt_and_the_report_names_the_valley() {
    let s = sets(7);
    let fit = MethodI::new(Objective::Azimuth, Parameterisation::Symmetric)
        .fit(&data(&s))
        .unwrap();
    let ev = fit.calibration.evaluate(&s.test_az, &s.test_az).unwrap();
    let inc = ev.inclination.unwrap();
    let az = ev.azimuth.unwrap();
    // azimuth fine, inclination off by a degree or more (the paper's 6 deg phenomenon)
    assert!(az.mean < 0.3, "azimuth mean {}", az.mean);
    assert!(inc.mean > 0.5, "inclination mean {}", inc.mean);
    // the weakly identified direction: mostly the axial offset Og_z, with Om_z
    let id = fit.report.identifiability.as_ref().unwrap();
    let weak: Vec<_> = id.directions.iter().filter(|d| !d.unidentified).collect();
    assert!(!weak.is_empty(), "{:?}", id.directions);
    let w = weak[0];
    assert_eq!(w.components[0].0, "Og_z", "{:?}", w.components);
    assert!(w.components.iter().any(|(n, _)| n == "Om_z"));
    // it moves the inclination by degrees per unit (docs/MODEL.md section 2: about 5 deg rms per m/s^2)
    assert!(
        w.inclination_rms_deg_per_unit > 1.0 && w.inclination_rms_deg_per_unit < 20.0,
        "{}",
        w.inclination_rms_deg_per_unit
    );
    assert!(w.azimuth_rms_deg_per_unit.unwrap() < 0.1 * w.inclination_rms_deg_per_unit);
}

#[test]
fn joint_and_two_stage_cure_the_drift() {
    let s = sets(7);
    for objective in [Objective::Joint, Objective::TwoStage] {
        let fit = MethodI::new(objective, Parameterisation::Symmetric)
            .fit(&data(&s))
            .unwrap();
        let ev = fit.calibration.evaluate(&s.test_tilt, &s.test_az).unwrap();
        // noise level: inclination noise floor ~0.05 deg, azimuth ~0.11 deg at docs/MODEL.md section 4 sigma
        assert!(ev.inclination.unwrap().mean < 0.1, "{objective}");
        assert!(ev.azimuth.unwrap().mean < 0.3, "{objective}");
    }
}

/// Any true minimax optimum: max training error not above Method I's, and at least
/// rank + 1 errors at the maximum (equioscillation). On several seeds.
#[test]
fn method_ii_minimax_properties() {
    for seed in [1, 2, 3, 7] {
        let s = sets(seed);
        for objective in [Objective::Tilt, Objective::Joint] {
            let f1 = MethodI::new(objective, Parameterisation::Symmetric)
                .fit(&data(&s))
                .unwrap();
            let f2 = MethodII::new(objective, Parameterisation::Symmetric)
                .fit(&data(&s))
                .unwrap();
            assert!(f2.report.success(), "{}", f2.report.status_line());
            let max = |f: &calib::Fit| {
                let ev = f
                    .calibration
                    .evaluate(
                        &s.train_tilt,
                        if objective == Objective::Tilt {
                            &[]
                        } else {
                            &s.train_az
                        },
                    )
                    .unwrap();
                ev.inc_errors_deg
                    .iter()
                    .chain(&ev.az_errors_deg)
                    .fold(0.0_f64, |a, b| a.max(b.abs()))
            };
            let (m1, m2) = (max(&f1), max(&f2));
            // not above, up to the solver's feasibility tolerance (1e-8 of t)
            assert!(
                m2 <= m1 * (1.0 + 1e-8),
                "seed {seed} {objective}: {m2} > {m1}"
            );
            let eq = f2.report.equioscillation.unwrap();
            assert!(eq.active >= eq.required, "seed {seed} {objective}: {eq:?}");
            assert!(matches!(f2.calibration, Calibration::Sensor(_)));
        }
    }
}

#[test]
fn bad_data_is_refused_before_solving() {
    let s = sets(7);
    let few = &s.train_tilt[..5];
    let e = MethodI::new(Objective::Tilt, Parameterisation::Symmetric)
        .fit(&FitData {
            tilt: few,
            azimuth: &[],
        })
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "tilt fit with the symmetric parameterisation has 9 free parameters but only 5 residuals (5 tilt): add positions"
    );
    // the tilt set has near-vertical positions: refused for azimuth
    let e = MethodI::new(Objective::Azimuth, Parameterisation::Symmetric)
        .fit(&FitData {
            tilt: &[],
            azimuth: &s.train_tilt,
        })
        .unwrap_err();
    assert!(e.to_string().contains("have INC < 9 deg"), "{e}");
    let mut bad = s.train_tilt.clone();
    bad[3].g.x = f64::NAN;
    let e = MethodI::new(Objective::Tilt, Parameterisation::Symmetric)
        .fit(&FitData {
            tilt: &bad,
            azimuth: &[],
        })
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "position 4 (1-based, in the order given): a reading or reference angle of the tilt set is not finite"
    );
}

#[test]
fn every_parameterisation_fits() {
    let s = sets(7);
    for param in Parameterisation::ALL {
        for objective in Objective::ALL {
            let fit = MethodI::new(objective, param).fit(&data(&s)).unwrap();
            let ev = fit.calibration.evaluate(&s.test_tilt, &s.test_az).unwrap();
            if objective != Objective::Azimuth {
                assert!(ev.inclination.unwrap().mean < 0.1, "{param} {objective}");
            }
        }
    }
}

/// The paper's finding: newrbe with spread 1 on degree inputs does far worse than the
/// sensor model (azimuth errors about two orders of magnitude above a joint Method I
/// fit's, inclination several times). With spread 1 deg the neurons barely overlap (the
/// kernel is near the identity), so off the training points the network returns almost
/// nothing and the raw errors stay.
#[test]
fn rbf_exact_spread_one_generalises_poorly() {
    let s = sets(7);
    let rbf = calib::MethodSpec::Rbf(calib::RbfSpec::default())
        .build(&calib::Site::default())
        .unwrap()
        .fit(&data(&s))
        .unwrap();
    let joint = MethodI::new(Objective::Joint, Parameterisation::Symmetric)
        .fit(&data(&s))
        .unwrap();
    let er = rbf.calibration.evaluate(&s.test_tilt, &s.test_az).unwrap();
    let ej = joint
        .calibration
        .evaluate(&s.test_tilt, &s.test_az)
        .unwrap();
    let (ra, ja) = (er.azimuth.unwrap().mean, ej.azimuth.unwrap().mean);
    let (ri, ji) = (er.inclination.unwrap().mean, ej.inclination.unwrap().mean);
    assert!(ra > 30.0 * ja, "rbf az {ra} vs joint {ja}");
    assert!(ri > 2.0 * ji, "rbf inc {ri} vs joint {ji}");
    // unwrapped differences are never smaller than wrapped ones
    assert!(er.azimuth_unwrapped.unwrap().max >= er.azimuth.unwrap().max);
    // the network round-trips through JSON and predicts the same
    let json = serde_json::to_string(&rbf.calibration).unwrap();
    let back: Calibration = serde_json::from_str(&json).unwrap();
    let eb = back.evaluate(&s.test_tilt, &s.test_az).unwrap();
    assert_eq!(eb.az_errors_deg, er.az_errors_deg);
}

/// docs/MODEL.md section 2's last fix: magnitude and dip constraints make the azimuth-only fit fully
/// identified (the scales by |G| = 1, |M| = B; the axial-offset valley by the dip) and cure
/// its tilt drift.
#[test]
fn magnitude_and_dip_constraints_identify_everything() {
    let s = sets(7);
    let spec = calib::TrrSpec {
        magnitude_weight: 1.0,
        dip_weight: 1.0,
        ..calib::TrrSpec::new(Objective::Azimuth, Parameterisation::Symmetric)
    };
    let site = calib::Site::default();
    let fit = calib::MethodSpec::Trr(spec)
        .build(&site)
        .unwrap()
        .fit(&data(&s))
        .unwrap();
    let id = fit.report.identifiability.as_ref().unwrap();
    assert_eq!(id.rank, 18);
    assert!(id.directions.is_empty(), "{:?}", id.directions);
    assert!(id.condition.unwrap() < 1e3, "{:?}", id.condition);
    let ev = fit.calibration.evaluate(&s.test_az, &s.test_az).unwrap();
    assert!(ev.inclination.unwrap().mean < 0.1);
    assert!(ev.azimuth.unwrap().mean < 0.3);
    // and Method II with the same constraints converges quickly on the now well-posed problem
    let sqp = calib::SqpSpec {
        magnitude_weight: 1.0,
        dip_weight: 1.0,
        ..calib::SqpSpec::new(Objective::Azimuth, Parameterisation::Symmetric)
    };
    let f2 = calib::MethodSpec::Sqp(sqp)
        .build(&site)
        .unwrap()
        .fit(&data(&s))
        .unwrap();
    assert!(f2.report.success(), "{}", f2.report.status_line());
}

/// The scales the angles leave free are reported by the stated convention (mean |G| = 1,
/// mean |M| = B over the training readings), so the parameter file's K is the physical
/// gain whatever the start: from a start at half the true scale (Kg = 4.9 I, Km = 0.3 I),
/// the tilt and joint fits report Kg (and Km) within 0.2 % of the paper's true gains. (The
/// azimuth-only fit is left out: its Kg also drifts along the valley the azimuth cannot see,
/// `azimuth_only_drifts_in_tilt_and_the_report_names_the_valley`.) (The mean of 100-200 readings' |G| carries the noise 0.008 / 9.8 / sqrt(100) ~
/// 1e-4 and the misfit of the offsets; 0.2 % is ten times that.) The angles are those of
/// the fit from the usual start.
#[test]
fn reported_gains_are_the_physical_ones() {
    let s = sets(7);
    let truth = Scenario::paper().trial(7).unwrap().truth;
    for objective in [Objective::Tilt, Objective::Joint] {
        let mut m = MethodI::new(objective, Parameterisation::Symmetric);
        m.settings.initial = calib::InitialGuess { kg: 4.9, km: 0.3 };
        let fit = m.fit(&data(&s)).unwrap();
        let Calibration::Sensor(c) = &fit.calibration else {
            panic!("a sensor calibration")
        };
        let rel = |a: &nalgebra::Matrix3<f64>, b: &nalgebra::Matrix3<f64>| {
            (a.trace() / b.trace() - 1.0).abs()
        };
        assert!(
            rel(&c.acc.k, &truth.acc.k) < 2e-3,
            "{objective}: Kg {} vs {}",
            c.acc.k,
            truth.acc.k
        );
        if objective != Objective::Tilt {
            let km = c.mag.unwrap().k;
            assert!(
                rel(&km, &truth.mag.k) < 2e-3,
                "{objective}: Km {km} vs {}",
                truth.mag.k
            );
        }
        assert!(
            fit.report
                .warnings
                .iter()
                .any(|w| w.contains("mean |G| = 1")),
            "{:?}",
            fit.report.warnings
        );
    }
}

/// An axis-aligned stand (`six`: gravity along the six probe-axis directions, 24 positions)
/// leaves the relative scales of the accelerometer's axes weakly determined by the
/// inclination. Method I tilt still ends converged on every one of 20 seeds (it crept to
/// its evaluation budget on most of them before its variables were scaled by the
/// Jacobian), the report's weakest non-gauge singular value is far below that of 24 random
/// positions of the same seed (measured: 4e-4 to 1e-3 of the largest against 0.09 to 0.21,
/// at least 120x; the test asks for 30x), and where it counts as weak (below
/// `identify::WEAK_RTOL`) the named combination is one of Kg's diagonal terms.
#[test]
fn method_i_converges_on_axis_aligned_stands_and_names_what_they_leave_weak() {
    let random = Scenario::paper();
    let mut six = Scenario::paper();
    six.tilt_set = simulator::Pattern::Six {
        az_offset_deg: [0.0, 0.0],
    };
    // the smallest relative singular value above the exact scale gauge
    let weakest = |id: &calib::identify::Identifiability| {
        let s = &id.singular_values;
        s[s.len() - 2] / s[0]
    };
    for seed in 0..20 {
        let fit = |scenario: &Scenario| {
            let tilt = scenario
                .stand(Set::Tilt, Role::Train, 24, seed, true)
                .unwrap()
                .observations();
            let fit = MethodI::new(Objective::Tilt, Parameterisation::Symmetric)
                .fit(&FitData {
                    tilt: &tilt,
                    azimuth: &[],
                })
                .unwrap();
            assert!(
                fit.report.success(),
                "seed {seed}: {}",
                fit.report.status_line()
            );
            fit.report.identifiability.unwrap()
        };
        let (id_six, id_random) = (fit(&six), fit(&random));
        if seed == 0 {
            // in the parameters' raw units the same solve creeps to its budget
            let tilt = six
                .stand(Set::Tilt, Role::Train, 24, seed, true)
                .unwrap()
                .observations();
            let unit = calib::TrrSpec {
                x_scale: calib::spec::XScaleName::Unit,
                ..calib::TrrSpec::new(Objective::Tilt, Parameterisation::Symmetric)
            };
            let fit = calib::MethodSpec::Trr(unit)
                .build(&calib::Site::default())
                .unwrap()
                .fit(&FitData {
                    tilt: &tilt,
                    azimuth: &[],
                })
                .unwrap();
            assert!(
                !fit.report.success(),
                "unit scaling: {}",
                fit.report.status_line()
            );
        }
        assert!(
            weakest(&id_six) < weakest(&id_random) / 30.0,
            "seed {seed}: {} vs {}",
            weakest(&id_six),
            weakest(&id_random)
        );
        if let Some(weak) = id_six.directions.iter().find(|d| !d.unidentified) {
            let diagonal = weak
                .components
                .iter()
                .filter(|(name, c)| {
                    matches!(name.as_str(), "Kg_xx" | "Kg_yy" | "Kg_zz") && c.abs() > 0.1
                })
                .count();
            assert!(diagonal >= 2, "seed {seed}: {:?}", weak.components);
        }
    }
}

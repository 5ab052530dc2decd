//! Non-linear terms chosen honestly: the selection inside each fold, the nested
//! leave-one-out, and what the terms do on linear and non-linear simulated devices.
mod common;
use common::*;
use field::{
    Candidate, Family, NonLinear, Options, Stage, calibrate, calibrate_candidate, held_out_error,
    loo, loo_of, nested_loo, one_step_loo, select, terms::candidates,
};
use model::{BodyAxis, Shot};
use nalgebra::Vector3;

fn auto() -> Options {
    Options::default().nonlinear(NonLinear::Auto { max_order: 2 })
}

/// A magnetometer whose raw x and z axes change gain near their zero crossing (as the
/// SAP compasses' do): `b (1 + beta exp(-(b / 0.3)^2))`, `b` the axis's field in units of
/// the field, `beta` up to 3 %.
fn distort_zero_crossing(shots: &mut [Shot], t: &Truth, beta: f64) {
    for s in shots {
        for j in [0, 2] {
            let b = (s.m[j] - t.mag.o[j]) / M_RAW;
            s.m[j] += beta * b * (-(b / 0.3).powi(2)).exp() * M_RAW;
        }
    }
}

/// A cubic distortion of each magnetometer axis of `beta` at full field.
fn distort_cubic(shots: &mut [Shot], t: &Truth, beta: [f64; 3]) {
    for s in shots {
        for (j, b) in beta.iter().enumerate() {
            let x = (s.m[j] - t.mag.o[j]) / M_RAW;
            s.m[j] += b * x.powi(3) * M_RAW;
        }
    }
}

#[test]
fn nested_loo_is_an_outer_loop_of_the_selection_on_the_training_shots() {
    let mut r = rng(41);
    let t = device(&mut r, BodyAxis::Y);
    let (mut shots, _) = shots(&t, USUAL, 0.001, &mut r);
    distort_zero_crossing(&mut shots, &t, 0.03);
    let n = nested_loo(&shots, BodyAxis::Y, &auto()).unwrap();
    assert_eq!(n.per_fold.len(), 16);
    let mut total = 0.0;
    for f in &n.per_fold {
        let i = f.index;
        let train: Vec<Shot> = (0..shots.len())
            .filter(|&j| j != i)
            .map(|j| shots[j])
            .collect();
        let cal = calibrate(&train, BodyAxis::Y, &auto()).unwrap();
        assert_eq!(cal.candidate, f.chosen);
        // The statistic by hand: the held-out shot against the mean of the rest of its group.
        let d = |s: &Shot| cal.direction_of(&s.g, &s.m, None, 0).unwrap();
        let rest: Vector3<f64> = shots
            .iter()
            .enumerate()
            .filter(|(j, s)| *j != i && s.group == shots[i].group)
            .map(|(_, s)| d(s))
            .sum();
        let e = field::frame::angle(&d(&shots[i]), &rest).to_degrees();
        assert!((e - f.error_deg).abs() < 1e-12, "{e} vs {}", f.error_deg);
        total += e;
    }
    assert!((total / 16.0 - n.mean_deg).abs() < 1e-12);
    // `loo` with Auto reports the same nested figure.
    let l = loo(&shots, BodyAxis::Y, &auto()).unwrap();
    assert_eq!(l.accuracy_deg, n.mean_deg);
    assert_eq!(l.nested.as_ref(), Some(&n));
}

#[test]
fn one_step_leave_one_out_matches_the_refits() {
    // From a solution that fits the other 23 shots, one Gauss-Newton step is nearly the
    // whole refit: the leave-one-out figures agree within 1 %.
    let mut r = rng(42);
    let t = device(&mut r, BodyAxis::Y);
    let (mut shots, _) = shots(&t, USUAL, 0.002, &mut r);
    distort_zero_crossing(&mut shots, &t, 0.03);
    for c in candidates(&Family::ALL, 2, BodyAxis::Y) {
        let o = Options::default();
        let cal = calibrate_candidate(&shots, BodyAxis::Y, &o, &c).unwrap();
        let e = one_step_loo(&cal, &shots, BodyAxis::Y).unwrap();
        let one = e.iter().sum::<f64>() / e.len() as f64;
        let exact = loo_of(&shots, &cal, BodyAxis::Y, &o).unwrap().accuracy_deg;
        println!("{c}: one-step {one:.4} exact {exact:.4}");
        assert!((one - exact).abs() < 0.01 * exact, "{c}: {one} vs {exact}");
    }
}

#[test]
fn linear_devices_keep_the_linear_model() {
    // Twelve linear devices: the selection keeps the linear model on all the shots, and on
    // four of them the nested figure is the linear one within 3 % (a fold may still pick
    // small terms).
    let mut kept = 0;
    for seed in 0..12 {
        let mut r = rng(500 + seed);
        let axis = if seed.is_multiple_of(2) {
            BodyAxis::Y
        } else {
            BodyAxis::Z
        };
        let t = device(&mut r, axis);
        let (shots, _) = shots(&t, USUAL, 0.002, &mut r);
        let cal = select(&shots, axis, &auto()).unwrap();
        let sel = cal.selection.as_ref().unwrap();
        let best = sel
            .scores
            .iter()
            .min_by(|a, b| a.loo_deg.total_cmp(&b.loo_deg))
            .unwrap();
        println!(
            "seed {seed}: chose {}; linear {:.4} +- {:.4}, best {} {:.4} +- {:.4}",
            cal.candidate,
            sel.scores[0].loo_deg,
            sel.scores[0].se_deg,
            best.candidate,
            best.loo_deg,
            best.se_deg
        );
        if cal.candidate == Candidate::LINEAR {
            kept += 1;
            assert!(cal.nonlinear_acc.is_none() && cal.nonlinear_mag.is_none());
        }
        // The nested figure (16 selections) on the first four: the expensive part.
        if seed < 4 {
            let lin = loo(&shots, axis, &Options::default()).unwrap().accuracy_deg;
            let n = nested_loo(&shots, axis, &auto()).unwrap();
            println!("  linear {lin:.4} nested auto {:.4}", n.mean_deg);
            assert!(
                n.mean_deg < 1.03 * lin,
                "seed {seed}: {} vs {lin}",
                n.mean_deg
            );
        }
    }
    println!("linear kept on {kept} of 12");
    assert_eq!(kept, 12);
}

#[test]
fn a_non_linear_magnetometer_is_improved() {
    // A 3 % gain change near the zero crossing of the magnetometer's x and z axes.
    let mut r = rng(43);
    let t = device(&mut r, BodyAxis::Y);
    let (mut shots, _) = shots(&t, USUAL, 0.001, &mut r);
    distort_zero_crossing(&mut shots, &t, 0.03);
    let lin = loo(&shots, BodyAxis::Y, &Options::default()).unwrap();
    let n = nested_loo(&shots, BodyAxis::Y, &auto()).unwrap();
    println!(
        "linear {:.4} nested auto {:.4} ({} folds non-linear)",
        lin.accuracy_deg, n.mean_deg, n.nonlinear_folds
    );
    assert!(n.nonlinear_folds >= 12);
    assert!(n.mean_deg < 0.7 * lin.accuracy_deg);
}

#[test]
fn a_cubic_magnetometer_is_improved_by_the_odd_terms() {
    let mut r = rng(31);
    let t = device(&mut r, BodyAxis::Y);
    let (mut shots, _) = shots(&t, USUAL, 0.0005, &mut r);
    // Cubic on the two axes across the pointing axis (the terms' axes).
    distort_cubic(&mut shots, &t, [0.02, 0.0, 0.01]);
    let lin = loo(&shots, BodyAxis::Y, &Options::default()).unwrap();
    let o = auto().families(&[Family::Odd]);
    let n = nested_loo(&shots, BodyAxis::Y, &o).unwrap();
    println!(
        "linear {:.4} nested odd {:.4}",
        lin.accuracy_deg, n.mean_deg
    );
    assert!(n.mean_deg < 0.5 * lin.accuracy_deg);
    let cal = calibrate(&shots, BodyAxis::Y, &o).unwrap();
    assert!(cal.nonlinear_mag.is_some());
    // The fixed order still works (no shrinkage).
    let c1 = calibrate(
        &shots,
        BodyAxis::Y,
        &Options::default().nonlinear(NonLinear::Order(1)),
    )
    .unwrap();
    let l1 = loo_of(&shots, &c1, BodyAxis::Y, &Options::default()).unwrap();
    assert_eq!(l1.order, 1);
    assert!(l1.accuracy_deg < 0.5 * lin.accuracy_deg);
}

#[test]
fn selection_errors_are_named() {
    let mut r = rng(44);
    let t = device(&mut r, BodyAxis::Z);
    let (shots, _) = shots(&t, USUAL, 0.002, &mut r);
    let cal = calibrate(&shots, BodyAxis::Z, &Options::default()).unwrap();
    // A free shot has no held-out error.
    let e = held_out_error(&cal, &shots, 0).unwrap_err().to_string();
    assert!(e.contains("shot 0 of 24 is not a grouped shot"), "{e}");
    // One-step LOO needs the joint stage.
    let el = calibrate(
        &shots,
        BodyAxis::Z,
        &Options::default().stage(Stage::Ellipsoid),
    )
    .unwrap();
    assert!(one_step_loo(&el, &shots, BodyAxis::Z).is_err());
    // A candidate with a non-positive prior size.
    let mut c = candidates(&[Family::Gaussian], 2, BodyAxis::Z)[1];
    c.tau = 0.0;
    let e = calibrate_candidate(&shots, BodyAxis::Z, &Options::default(), &c)
        .unwrap_err()
        .to_string();
    assert!(e.contains("tau must be positive"), "{e}");
    // Too high an odd order.
    let e = calibrate(
        &shots,
        BodyAxis::Z,
        &Options::default().nonlinear(NonLinear::Auto { max_order: 3 }),
    )
    .unwrap_err();
    assert!(matches!(e, field::Error::NonLinearOrder(3)), "{e}");
}

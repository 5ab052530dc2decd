//! Degenerate inputs: each gets its own error, whose message says what was found and what
//! is needed.
mod common;
use common::*;
use field::{Error, NonLinear, Options, calibrate, loo};
use model::{BodyAxis, Shot};
use nalgebra::{Matrix3, Rotation3, Vector3};

fn usual(seed: u64) -> (Truth, Vec<Shot>) {
    let mut r = rng(seed);
    let t = device(&mut r, BodyAxis::Y);
    let (s, _) = shots(&t, USUAL, 0.001, &mut r);
    (t, s)
}

#[test]
fn too_few_shots() {
    let (_, s) = usual(1);
    let e = calibrate(&s[..6], BodyAxis::Y, &Options::default()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::TooFewShots {
                found: 6,
                needed: 9,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "too few shots: found 6, need at least 9 (each sensor's ellipsoid has 9 parameters)"
    );
}

#[test]
fn no_groups() {
    let (_, mut s) = usual(2);
    for x in &mut s {
        x.group = None;
    }
    let e = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap_err();
    assert!(matches!(e, Error::NoGroups { shots: 24 }), "{e}");
    assert!(
        e.to_string()
            .starts_with("no same-direction groups: all 24 shots are free")
    );
    // The LOO needs groups too.
    assert!(matches!(
        loo(&s, BodyAxis::Y, &Options::default()),
        Err(Error::NoGroups { .. })
    ));
}

#[test]
fn a_group_of_two() {
    let (_, mut s) = usual(3);
    // Keep two shots of group 1, free the rest of it.
    let mut kept = 0;
    for x in &mut s {
        if x.group == Some(1) {
            kept += 1;
            if kept > 2 {
                x.group = None;
            }
        }
    }
    let e = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap_err();
    assert!(matches!(e, Error::SmallGroup { group: 1, found: 2 }), "{e}");
    assert_eq!(
        e.to_string(),
        "group 1 has 2 shot(s), need at least 3 (a held-out shot is compared with the mean of \
         at least 2 others)"
    );
}

#[test]
fn all_shots_in_one_plane() {
    // Every attitude a rotation about the body x axis: gravity stays in the body y-z plane.
    let (t, _) = usual(4);
    let field_w = Vector3::new(t.dip.cos(), 0.0, t.dip.sin());
    let s: Vec<Shot> = (0..24)
        .map(|i| {
            let c = *Rotation3::from_axis_angle(&Vector3::x_axis(), 0.26 * i as f64).matrix();
            Shot {
                g: t.acc.apply(&(c * Vector3::z())),
                m: t.mag.apply(&(c * field_w)),
                group: if i < 12 { None } else { Some(0) },
                temp_c: None,
            }
        })
        .collect();
    let e = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Planar {
                sensor: "accelerometer",
                ..
            }
        ),
        "{e}"
    );
    assert!(
        e.to_string()
            .starts_with("all shots lie in one plane for the accelerometer")
    );
}

#[test]
fn fields_nearly_parallel() {
    let mut r = rng(5);
    let mut t = device(&mut r, BodyAxis::Z);
    t.dip = 88.0_f64.to_radians();
    let (s, _) = shots(&t, USUAL, 0.0005, &mut r);
    let e = calibrate(&s, BodyAxis::Z, &Options::default()).unwrap_err();
    let Error::FieldsParallel {
        angle_deg,
        needed_deg,
    } = e
    else {
        panic!("{e}")
    };
    // Dip 88 deg: the fields are 2 deg apart (within the noise of the dip estimate).
    assert!((angle_deg - 2.0).abs() < 0.2, "{angle_deg}");
    assert_eq!(needed_deg, 5.0);
}

#[test]
fn groups_not_rolled() {
    let mut r = rng(6);
    let t = device(&mut r, BodyAxis::Y);
    let layout = Layout {
        roll_deg: 0.0,
        ..USUAL
    };
    let (s, _) = shots(&t, layout, 0.001, &mut r);
    let e = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap_err();
    assert!(matches!(e, Error::AxisUndetermined { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("roll the device about its pointing axis")
    );
}

#[test]
fn non_finite_reading() {
    let (_, mut s) = usual(7);
    s[5].m.y = f64::NAN;
    let e = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::NonFinite {
                index: 5,
                sensor: "magnetometer",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn invalid_options() {
    let (_, s) = usual(8);
    let e = calibrate(&s, BodyAxis::Y, &Options::default().dip_deg(Some(95.0))).unwrap_err();
    assert_eq!(e.to_string(), "known dip 95 deg is outside (-90, 90) deg");
    let e = calibrate(
        &s,
        BodyAxis::Y,
        &Options::default().nonlinear(NonLinear::Order(3)),
    )
    .unwrap_err();
    assert!(matches!(e, Error::NonLinearOrder(3)), "{e}");
}

#[test]
fn a_single_reading_with_parallel_fields() {
    let (_, s) = usual(9);
    let cal = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap();
    // A raw pair whose calibrated fields are parallel: m along g.
    let g = s[0].g;
    let gc = cal.correct(&g, &s[0].m, None).unwrap().0;
    let m_raw = cal.mag.k * gc + cal.mag.o;
    let e = cal.pointing(&g, &m_raw, None).unwrap_err();
    assert!(matches!(e, Error::ShotFieldsParallel { .. }), "{e}");
    let _ = Matrix3::<f64>::identity();
}

/// Every shot twice gives the leave-one-out of every shot once: a held-out shot's exact
/// copy leaves its fold with it (else the copy vouches for it), and doubling every other
/// shot's residuals leaves the least-squares minimum where it was, so the refits differ
/// only by where the solver stops (its tolerance, 1e-10 relative in cost): 1e-6 deg is
/// five orders below the accuracy measured (about 0.05 deg here) and far above that.
#[test]
fn duplicated_shots_give_the_loo_of_the_shots_once() {
    let (_, s) = usual(3);
    let once = loo(&s, BodyAxis::Y, &Options::default()).unwrap();
    let twice: Vec<Shot> = s.iter().flat_map(|x| [*x, *x]).collect();
    let two = loo(&twice, BodyAxis::Y, &Options::default()).unwrap();
    let d = (two.accuracy_deg - once.accuracy_deg).abs();
    assert!(
        d < 1e-6,
        "twice {} vs once {} deg",
        two.accuracy_deg,
        once.accuracy_deg
    );
    assert_eq!(two.shots.len(), 2 * once.shots.len());
    for (a, b) in two.shots.iter().zip(once.shots.iter().flat_map(|x| [x, x])) {
        assert!((a.error_deg - b.error_deg).abs() < 1e-6, "{a:?} vs {b:?}");
    }
}

/// Duplicates are reported as data; a group made of copies of one shot has nothing to
/// compare a held-out shot with: its folds are failed, out of the mean.
#[test]
fn duplicates_are_reported_and_a_group_of_copies_is_not_scored() {
    let (_, mut s) = usual(3);
    let first = s.iter().position(|x| x.group == Some(1)).unwrap();
    let g1: Vec<usize> = (0..s.len()).filter(|&i| s[i].group == Some(1)).collect();
    for &i in &g1 {
        s[i] = s[first];
    }
    let l = loo(&s, BodyAxis::Y, &Options::default()).unwrap();
    assert_eq!(l.duplicates, vec![g1.clone()]);
    for f in &l.shots {
        if f.group == 1 {
            assert_eq!(f.fold, field::Fold::NoReference, "{f:?}");
            assert!(f.error_deg.is_nan());
        } else {
            assert_eq!(f.fold, field::Fold::Ok, "{f:?}");
        }
    }
    assert_eq!(l.no_reference, g1.len());
    let ok: Vec<f64> = l
        .shots
        .iter()
        .filter(|f| f.group != 1)
        .map(|f| f.error_deg)
        .collect();
    let mean = ok.iter().sum::<f64>() / ok.len() as f64;
    assert!(
        (l.accuracy_deg - mean).abs() < 1e-12,
        "{} vs {mean}",
        l.accuracy_deg
    );
}

//! Parameterisations, the error model and the residual Jacobians.

use model::attitude::{Attitude, EarthField, field_probe, gravity_probe};
use model::{
    AngleResiduals, Free, Observation, Parameterisation, Physics, PhysicsOn, ProbeErrors,
    SensorErrors,
};
use nalgebra::{Matrix3, Rotation3, Vector3};
use proptest::prelude::*;

/// A plausible sensor: scale `s`, small misalignment/cross terms `e`, offset `o`.
fn sensor(s: f64, e: [f64; 6], o: [f64; 3], symmetric: bool) -> SensorErrors {
    let k = if symmetric {
        Matrix3::new(
            s * (1.0 + e[0]),
            s * e[3],
            s * e[4],
            s * e[3],
            s * (1.0 + e[1]),
            s * e[5],
            s * e[4],
            s * e[5],
            s * (1.0 + e[2]),
        )
    } else {
        Matrix3::new(
            s * (1.0 + e[0]),
            s * e[3],
            -s * e[4],
            s * e[5],
            s * (1.0 + e[1]),
            s * e[3] * 0.5,
            s * e[4] * 0.7,
            -s * e[5],
            s * (1.0 + e[2]),
        )
    };
    SensorErrors::new(k, Vector3::from(o))
}

fn small() -> impl Strategy<Value = [f64; 6]> {
    prop::array::uniform6(-0.02..0.02f64)
}
fn offs() -> impl Strategy<Value = [f64; 3]> {
    prop::array::uniform3(-0.2..0.2f64)
}
fn attitude() -> impl Strategy<Value = (f64, f64, f64)> {
    (9.0..120.0f64, 0.0..360.0f64, 0.0..360.0f64)
}

proptest! {
    /// `correct(apply(x)) == x` to round-off, for every parameterisation.
    #[test]
    fn correct_inverts_apply(e in small(), o in offs(), x in prop::array::uniform3(-2.0..2.0f64)) {
        for (param, sym) in [(Parameterisation::Symmetric, true), (Parameterisation::Full, false), (Parameterisation::Axes, false)] {
            let s = sensor(9.8, e, o, sym);
            let p = param.pack(&s).unwrap();
            let prepared = param.prepare(&p, "Kg").unwrap();
            let x = Vector3::from(x);
            let back = prepared.correct(&s.apply(&x));
            // K has condition ~1.1, entries ~10: round-off of a 3x3 solve is a few ulps of |x|.
            prop_assert!((back - x).norm() <= 1e-13 * (1.0 + x.norm()), "{param}: {back:?} vs {x:?}");
        }
    }

    /// pack / unpack round trip.
    #[test]
    fn pack_unpack_round_trip(e in small(), o in offs()) {
        for (param, sym) in [(Parameterisation::Symmetric, true), (Parameterisation::Full, false), (Parameterisation::Axes, false)] {
            let s = sensor(0.65, e, o, sym);
            let p = param.pack(&s).unwrap();
            prop_assert_eq!(p.len(), param.n_sensor());
            let back = param.unpack(&p);
            prop_assert!((back.k - s.k).amax() < 1e-14, "{}", param);
            prop_assert!((back.o - s.o).amax() == 0.0);
            let p2 = param.pack(&back).unwrap();
            for (a, b) in p.iter().zip(&p2) { prop_assert!((a - b).abs() < 1e-13); }
        }
    }

    /// Every analytic Jacobian agrees with central finite differences, for every
    /// parameterisation and for tilt, azimuth and joint residuals.
    #[test]
    fn jacobians_match_central_differences(e in small(), o in offs(), em in small(), om in offs(),
                                           atts in prop::collection::vec(attitude(), 3..6)) {
        let field = EarthField::from_degrees(1.0, 60.0);
        for (param, sym) in [(Parameterisation::Symmetric, true), (Parameterisation::Full, false), (Parameterisation::Axes, false)] {
            let probe = ProbeErrors { acc: sensor(9.8, e, o, sym), mag: sensor(0.65, em, om, sym) };
            // Observations from a probe with different (true) errors, so residuals are not 0.
            let truth = ProbeErrors { acc: sensor(9.81, [0.0; 6], [0.01, 0.0, 0.0], true), mag: sensor(0.64, [0.0; 6], [0.1, 0.0, 0.0], true) };
            let obs: Vec<Observation> = atts.iter().map(|&(i, a, t)| {
                let att = Attitude::from_degrees(i, a, t);
                Observation::new(truth.acc.apply(&gravity_probe(&att)), truth.mag.apply(&field_probe(&att, &field)), att.inc, att.az)
            }).collect();
            let physics = [None, Some(Physics { b: 1.0, dip: 60f64.to_radians(), w_magnitude: 0.5, w_dip: 2.0 })];
            let on = [PhysicsOn::Azimuth, PhysicsOn::Tilt, PhysicsOn::Both];
            for ((free, ph), physics_on) in [Free::Acc, Free::Mag, Free::Both].into_iter().flat_map(|f| physics.map(|p| (f, p))).flat_map(|fp| on.into_iter().take(if fp.1.is_some() { 3 } else { 1 }).map(move |o| (fp, o))) {
                // distinct tilt and azimuth sets, so the three placements of the physics rows differ
                let mut res = AngleResiduals::joint(param, &obs, &obs[1..]);
                res.physics = ph;
                res.physics_on = physics_on;
                res.free = free;
                res.fixed = probe;
                res.w_tilt = 0.7;
                if free == Free::Mag { res.tilt = &[]; }
                // per-row weights scale each row and its Jacobian row alike
                let weights: Vec<f64> = (0..res.n_residuals()).map(|i| 0.5 + 0.25 * (i % 5) as f64).collect();
                res.row_weights = Some(&weights);
                prop_assert_eq!(res.rows().len(), res.n_residuals());
                let p = res.pack(&probe).unwrap();
                let (m, n) = (res.n_residuals(), res.n_params());
                // (physics rows on the tilt set of a magnetometer-only fit, which has none: no rows)
                if ph.is_some() && !(free == Free::Mag && physics_on == PhysicsOn::Tilt) { prop_assert!(m > res.tilt.len() + res.azimuth.len()); }
                let mut r = vec![0.0; m];
                let mut jac = vec![0.0; m * n];
                res.residuals_jacobian(&p, &mut r, &mut jac).unwrap();
                for j in 0..n {
                    // Five-point central differences with h = 1e-6 (relative to max(|p_j|, 1)):
                    // truncation h^4 f^(5) / 30 stays far below 1e-9 even near INC = 9 deg,
                    // where the azimuth's derivatives grow fast (a three-point difference was
                    // off by 2e-4 on a column of scale 138 there: its h^2 f''' / 6 term);
                    // round-off is ~1.5 eps |r| / h < 1e-9 for |r| <= pi. The tolerance is
                    // 1e-6 of the column's scale plus 1e-8 for those two.
                    let h = 1e-6 * p[j].abs().max(1.0);
                    let at = |k: f64| {
                        let mut q = p.clone();
                        q[j] += k * h;
                        let mut r = vec![0.0; m];
                        res.residuals(&q, &mut r).unwrap();
                        r
                    };
                    let (rp2, rp, rm, rm2) = (at(2.0), at(1.0), at(-1.0), at(-2.0));
                    let col_scale = (0..m).map(|i| jac[i * n + j].abs()).fold(0.0, f64::max).max(1e-8);
                    for i in 0..m {
                        let fd = (-rp2[i] + 8.0 * rp[i] - 8.0 * rm[i] + rm2[i]) / (12.0 * h);
                        let an = jac[i * n + j];
                        // relative 1e-6 of the column's scale (entries near zero are compared absolutely at that scale)
                        prop_assert!((fd - an).abs() <= 1e-6 * col_scale + 1e-8,
                            "{param} {free:?} d r{i} / d {}: analytic {an}, fd {fd}", res.names()[j]);
                    }
                }
            }
        }
    }

    /// docs/MODEL.md section 2: the inclination is unchanged when G is scaled or rotated about the
    /// probe z axis: scaling Kg or right-multiplying by Rz leaves the tilt residuals equal.
    #[test]
    fn tilt_invariances(e in small(), o in offs(), att in attitude(), s in 0.5..2.0f64, a in -3.0..3.0f64) {
        let acc = sensor(9.8, e, o, false);
        let g = acc.apply(&gravity_probe(&Attitude::from_degrees(att.0, att.1, att.2)));
        let t = |k: Matrix3<f64>| {
            let c = SensorErrors::new(k, acc.o).correct(&g, "Kg").unwrap();
            model::inclination(&c)
        };
        let t0 = t(acc.k);
        // G -> G / s   <=>  K -> s K
        prop_assert!((t(acc.k * s) - t0).abs() < 1e-13);
        // G -> Rz(a)^T G  <=>  K -> K Rz(a)
        let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), a).matrix();
        prop_assert!((t(acc.k * rz) - t0).abs() < 1e-13);
    }

    /// docs/MODEL.md section 2: the azimuth ignores the separate scales of Kg and Km and a common
    /// rotation about probe z; and a matched axial offset dG = a e_z, dM = a (G.M)/|G|^2 e_z
    /// leaves eq (20) unchanged to first order (the change is O(a^2)).
    #[test]
    fn azimuth_invariances(att in attitude(), sg in 0.5..2.0f64, sm in 0.5..2.0f64, rot in -3.0..3.0f64) {
        let field = EarthField::from_degrees(1.0, 60.0);
        let at = Attitude::from_degrees(att.0, att.1, att.2);
        let g = gravity_probe(&at);
        let m = field_probe(&at, &field);
        let a0 = model::azimuth(&g, &m);
        prop_assert!(model::wrap_pi(model::azimuth(&(g * sg), &(m * sm)) - a0).abs() < 1e-12);
        let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), rot).matrix();
        prop_assert!(model::wrap_pi(model::azimuth(&(rz * g), &(rz * m)) - a0).abs() < 1e-12);
        let ez = Vector3::z();
        let c = g.dot(&m) / g.norm_squared();
        // First order: directional derivative zero; second order: the change scales as a^2.
        let d = |a: f64| model::wrap_pi(model::azimuth(&(g + ez * a), &(m + ez * (a * c))) - a0);
        let (d1, d2) = (d(1e-4), d(2e-4));
        prop_assert!(d1.abs() < 1e-6, "first-order change {d1}");
        // quadratic: d(2a) / d(a) ~ 4 (allow 3..5 for the cubic term), unless both are round-off
        if d1.abs() > 1e-12 { prop_assert!((d2 / d1 - 4.0).abs() < 1.0, "ratio {}", d2 / d1); }
        // whereas the same axial offset of the accelerometer alone moves the inclination
        // at first order (that is why azimuth-only fits drift in tilt).
        let t = |a: f64| model::inclination(&(g + ez * a)) - model::inclination(&g);
        if att.0 > 10.0 && att.0 < 110.0 { prop_assert!(t(1e-4).abs() > 1e-6); }
    }
}

#[test]
fn names_are_unique_and_sized() {
    for param in Parameterisation::ALL {
        let res = AngleResiduals::azimuth(param, &[]);
        let names = res.names();
        assert_eq!(names.len(), res.n_params());
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), names.len(), "{param}: {names:?}");
    }
    assert_eq!(
        Parameterisation::Symmetric.sensor_names("Kg", "Og"),
        [
            "Kg_xx", "Kg_yy", "Kg_zz", "Kg_xy", "Kg_xz", "Kg_yz", "Og_x", "Og_y", "Og_z"
        ]
    );
}

#[test]
fn initial_guess_is_scaled_identity() {
    for param in Parameterisation::ALL {
        let s = param.unpack(&param.initial_sensor(9.8));
        assert!((s.k - Matrix3::identity() * 9.8).amax() < 1e-15);
        assert_eq!(s.o, Vector3::zeros());
    }
}

#[test]
fn bad_inputs_are_errors() {
    let res = AngleResiduals::tilt(Parameterisation::Symmetric, &[]);
    let e = res.residuals(&[1.0; 8], &mut []).unwrap_err();
    assert_eq!(
        e.to_string(),
        "parameter vector has 8 entries, the symmetric parameterisation of P_g needs 9"
    );
    let obs = [Observation::new(
        Vector3::new(0.0, 0.0, 9.8),
        Vector3::zeros(),
        0.0,
        0.0,
    )];
    let res = AngleResiduals::tilt(Parameterisation::Full, &obs);
    let mut p = Parameterisation::Full.initial_sensor(9.8);
    p[0] = 0.0;
    p[1] = 0.0;
    p[2] = 0.0; // row x of K is zero
    let e = res.residuals(&p, &mut [0.0]).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("Kg sensitivity matrix K is singular"),
        "{e}"
    );
    let e = Parameterisation::Symmetric
        .pack(&sensor(1.0, [0.01; 6], [0.0; 3], false))
        .unwrap_err();
    assert!(e.to_string().starts_with("K is not symmetric"));
    assert_eq!(
        "diag".parse::<Parameterisation>().unwrap_err().to_string(),
        "unknown parameterisation `diag`: expected one of symmetric, full, axes"
    );
}

/// At the true errors and without noise the physics rows vanish: |G| = 1, |M| = B and the
/// dip of G, M is DIP, for every attitude.
#[test]
fn physics_rows_vanish_at_the_truth() {
    let field = EarthField::from_degrees(0.8, 55.0);
    let truth = ProbeErrors {
        acc: sensor(
            9.8,
            [0.01, -0.01, 0.005, 0.002, -0.003, 0.001],
            [0.01, 0.0, -0.02],
            true,
        ),
        mag: sensor(
            0.65,
            [0.02, 0.0, -0.01, 0.001, 0.002, -0.004],
            [0.15, 0.07, 0.03],
            true,
        ),
    };
    let obs: Vec<Observation> = (0..30)
        .map(|k| {
            let att =
                Attitude::from_degrees(10.0 + 3.0 * k as f64, 12.0 * k as f64, 7.0 * k as f64);
            Observation::new(
                truth.acc.apply(&gravity_probe(&att)),
                truth.mag.apply(&field_probe(&att, &field)),
                att.inc,
                att.az,
            )
        })
        .collect();
    let mut res = AngleResiduals::joint(Parameterisation::Symmetric, &obs, &obs);
    res.physics = Some(Physics {
        b: 0.8,
        dip: 55f64.to_radians(),
        w_magnitude: 1.0,
        w_dip: 1.0,
    });
    assert_eq!(res.n_residuals(), 30 + 30 + 3 * 30);
    let p = res.pack(&truth).unwrap();
    let mut r = vec![0.0; res.n_residuals()];
    res.residuals(&p, &mut r).unwrap();
    // round-off of a 3x3 solve and a few trig functions: far below 1e-12
    assert!(r.iter().all(|v| v.abs() < 1e-12), "{:?}", &r[60..66]);
}

/// The `axes` angles are spherical coordinates of each sensitive axis, so a K that a gauge
/// rotation about z has carried far from nominal (here 120 degrees) still round-trips.
#[test]
fn axes_represents_any_axis_direction() {
    let base = sensor(
        9.8,
        [0.01, -0.02, 0.0, 0.003, 0.001, -0.002],
        [0.01, 0.02, 0.03],
        false,
    );
    let rz = *Rotation3::from_axis_angle(&Vector3::z_axis(), 120f64.to_radians()).matrix();
    let s = SensorErrors::new(base.k * rz, base.o);
    assert!(s.k[(0, 0)] < 0.0);
    let p = Parameterisation::Axes.pack(&s).unwrap();
    let back = Parameterisation::Axes.unpack(&p);
    assert!((back.k - s.k).amax() < 1e-13, "{:?} vs {:?}", back.k, s.k);
}

/// The row map says what each row is: its quantity, position and weight match the residual
/// it labels (tilt rows the inclination error of their position, physics rows |G| - 1,
/// (|M| - B) / B and the dip error), and `physics_on` places the physics rows on the sets it
/// names, once per position.
#[test]
fn rows_label_every_residual() {
    use model::{RowKind, RowSet};
    let field = EarthField::from_degrees(1.0, 60.0);
    let truth = ProbeErrors {
        acc: SensorErrors::ideal(1.0),
        mag: SensorErrors::ideal(1.0),
    };
    let obs: Vec<Observation> = [(30.0, 10.0, 5.0), (60.0, 100.0, 50.0), (90.0, 200.0, 95.0)]
        .iter()
        .map(|&(i, a, t)| {
            let att = Attitude::from_degrees(i, a, t);
            // references off by 0.01 rad, so every angle row is 0.01 (times its weight)
            Observation::new(
                truth.acc.apply(&gravity_probe(&att)) * 1.1,
                truth.mag.apply(&field_probe(&att, &field)),
                att.inc + 0.01,
                att.az + 0.01,
            )
        })
        .collect();
    for (on, n_phys_positions) in [
        (PhysicsOn::Azimuth, 2),
        (PhysicsOn::Tilt, 3),
        (PhysicsOn::Both, 5),
    ] {
        let mut res = AngleResiduals::joint(Parameterisation::Symmetric, &obs, &obs[1..]);
        res.physics = Some(Physics {
            b: 1.0,
            dip: 60f64.to_radians(),
            w_magnitude: 1.0,
            w_dip: 1.0,
        });
        res.physics_on = on;
        res.fixed = truth;
        let rows = res.rows();
        assert_eq!(rows.len(), res.n_residuals());
        assert_eq!(rows.len(), 3 + 2 + 3 * n_phys_positions, "{on:?}");
        let p = res.pack(&truth).unwrap();
        let mut r = vec![0.0; res.n_residuals()];
        res.residuals(&p, &mut r).unwrap();
        for (row, v) in rows.iter().zip(&r) {
            let o = res.row_position(row).unwrap();
            let expect = match row.kind {
                // the readings are exact, the references 0.01 rad high
                RowKind::Inclination | RowKind::Azimuth => -0.01,
                // |G| = 1.1 (the reading scaled), |M| = B, the dip exact
                RowKind::GravityMagnitude => 0.1,
                RowKind::FieldMagnitude | RowKind::Dip => 0.0,
                RowKind::TemperatureGauge => unreachable!(),
            };
            assert!((v - expect).abs() < 1e-9, "{row:?}: {v} vs {expect}");
            let in_set = match row.set {
                RowSet::Tilt => obs.iter().any(|x| x == o),
                RowSet::Azimuth => obs[1..].iter().any(|x| x == o),
            };
            assert!(in_set);
        }
    }
}

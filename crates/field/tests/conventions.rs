//! The pointing angles follow incal's conventions: for the `z` axis they are the probe's
//! eq (4), (5) and (20) of the model crate; for the other axes the same with the body axes
//! cyclically renamed.
mod common;
use common::*;
use field::{Options, calibrate};
use model::{Attitude, BodyAxis, EarthField, SensorErrors, field_probe, gravity_probe};
use nalgebra::{Matrix3, Vector3};

/// A device whose accelerometer K is symmetric and whose pointing axis is exactly on the
/// named axis: then the calibration's body frame (the symmetric gauge) is the true one and
/// the angles can be compared with the model crate's directly.
fn symmetric_device(axis: BodyAxis) -> Truth {
    let kg = Matrix3::new(9.7, 0.02, -0.01, 0.02, 9.9, 0.03, -0.01, 0.03, 9.8);
    let km = Matrix3::new(47.0, 0.5, -0.3, -0.2, 49.0, 0.4, 0.6, -0.1, 48.5);
    Truth {
        acc: SensorErrors::new(kg, Vector3::new(0.1, -0.05, 0.08)),
        mag: SensorErrors::new(km, Vector3::new(8.0, -5.0, 3.0)),
        p: axis.unit(),
        dip: 62.0_f64.to_radians(),
        axis,
    }
}

/// Body vector expressed in the probe order of the pointing axis `(x_P, y_P, z_P)`.
fn to_probe(axis: BodyAxis, v: &Vector3<f64>) -> Vector3<f64> {
    match axis {
        BodyAxis::Z => *v,
        BodyAxis::Y => Vector3::new(v.z, v.x, v.y),
        BodyAxis::X => Vector3::new(v.y, v.z, v.x),
    }
}

#[test]
fn angles_match_the_model_crate() {
    for axis in BodyAxis::ALL {
        let t = symmetric_device(axis);
        let mut r = rng(21);
        let (shots, _) = shots(&t, USUAL, 0.0, &mut r);
        let cal = calibrate(&shots, axis, &Options::default()).unwrap();
        let field = EarthField { b: 1.0, dip: t.dip };
        for (inc, az, tf) in [
            (30.0, 40.0, 10.0),
            (95.0, 200.0, -120.0),
            (150.0, 330.0, 75.0),
        ] {
            let att = Attitude::from_degrees(inc, az, tf);
            // Probe-frame vectors, mapped to the body frame of this axis.
            let gp = gravity_probe(&att);
            let mp = field_probe(&att, &field);
            let from_probe = |v: &Vector3<f64>| match axis {
                BodyAxis::Z => *v,
                BodyAxis::Y => Vector3::new(v.y, v.z, v.x),
                BodyAxis::X => Vector3::new(v.z, v.x, v.y),
            };
            let (gb, mb) = (from_probe(&gp), from_probe(&mp));
            assert!((to_probe(axis, &gb) - gp).norm() < 1e-15);
            let p = cal
                .pointing(&t.acc.apply(&gb), &t.mag.apply(&mb), None)
                .unwrap();
            // Noiseless recovery: 1e-6 deg (the solver's tolerance propagated).
            assert!((p.inc_deg - inc).abs() < 1e-6, "{axis}: {p:?} vs {inc}");
            assert!(
                model::wrap_180_deg(p.az_deg - az).abs() < 1e-6,
                "{axis}: {p:?} vs {az}"
            );
            assert!(
                model::wrap_180_deg(p.tf_deg - tf).abs() < 1e-6,
                "{axis}: {p:?} vs {tf}"
            );
            // And the model crate's own formulas agree on the same vectors.
            assert!((model::inclination(&gp).to_degrees() - inc).abs() < 1e-9);
            assert!(model::wrap_180_deg(model::azimuth(&gp, &mp).to_degrees() - az).abs() < 1e-9);
            assert!(model::wrap_180_deg(model::toolface(&gp).to_degrees() - tf).abs() < 1e-9);
        }
        // angles() returns one record per shot in input order.
        let all = cal.angles(&shots).unwrap();
        assert_eq!(all.len(), shots.len());
        assert_eq!(
            all[3],
            cal.pointing(&shots[3].g, &shots[3].m, None).unwrap()
        );
    }
}

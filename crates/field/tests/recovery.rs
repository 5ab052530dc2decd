//! Noiseless shots: the joint refinement recovers the true device up to the gauges the
//! data cannot see (a common rotation of the body frame; the roll about the pointing axis).
mod common;
use common::*;
use field::{Options, calibrate, evaluate};
use model::BodyAxis;
use nalgebra::{DMatrix, Matrix3, Vector3};

/// Relative agreement of gauge-invariant quantities on noiseless data. The solver stops at
/// tol 1e-10 on parameters of order one; the invariants inherit errors of that order, and
/// 1e-7 leaves room for the conditioning of the 28-parameter problem (~1e2..1e3).
const TOL: f64 = 1e-7;

fn rel(a: &Matrix3<f64>, b: &Matrix3<f64>) -> f64 {
    (a - b).norm() / b.norm()
}

#[test]
fn noiseless_joint_recovers_the_truth_up_to_the_gauges() {
    for (seed, axis) in [
        (1, BodyAxis::Y),
        (2, BodyAxis::Z),
        (3, BodyAxis::X),
        (4, BodyAxis::Y),
    ] {
        let mut r = rng(seed);
        let t = device(&mut r, axis);
        let (shots, _) = shots(&t, USUAL, 0.0, &mut r);
        let cal = calibrate(&shots, axis, &Options::default()).unwrap();
        assert!(cal.solve.as_ref().unwrap().converged);
        // Gauge: the estimated body frame is Q times the true one for some rotation Q, so
        // A_est = Q A_true for both sensors and p_est = Q p_true. Invariant under Q:
        // A_g^T A_g, K_g K_m^-1 (= A_g^-1 A_m), A_g^T p, the offsets and the dip.
        let ag_t = t.acc.k.try_inverse().unwrap();
        let ag_e = cal.acc.k.try_inverse().unwrap();
        assert!(rel(&(ag_e.transpose() * ag_e), &(ag_t.transpose() * ag_t)) < TOL);
        let cross_t = t.acc.k * t.mag.k.try_inverse().unwrap();
        let cross_e = cal.acc.k * cal.mag.k.try_inverse().unwrap();
        assert!(rel(&cross_e, &cross_t) < TOL, "{cross_e} vs {cross_t}");
        let pa_t = ag_t.transpose() * t.p;
        let pa_e = ag_e.transpose() * cal.pointing_axis;
        assert!((pa_e - pa_t).norm() / pa_t.norm() < TOL);
        assert!((cal.acc.o - t.acc.o).norm() / G_RAW < TOL);
        assert!((cal.mag.o - t.mag.o).norm() / M_RAW < TOL);
        assert!((cal.dip_deg - t.dip.to_degrees()).abs() < 1e-6);
        // Every shot's pointing inclination and azimuth equal the truth's.
        for s in &shots {
            let w = t.direction(&s.g, &s.m);
            let e = cal.direction_of(&s.g, &s.m, None, 0).unwrap();
            assert!(field::frame::angle(&w, &e).to_degrees() < 1e-6);
        }
        let ev = evaluate(&cal, &shots).unwrap();
        assert!(ev.group_spread_deg < 1e-6, "{ev:?}");
        assert!(ev.magnitude_uniformity < 1e-8, "{ev:?}");
        assert!(ev.dip_std_deg < 1e-6, "{ev:?}");
    }
}

/// Singular values of a row-major matrix, largest first.
fn singular_values(j: &field::NamedJacobian) -> Vec<f64> {
    let m = DMatrix::from_row_slice(j.rows, j.cols, &j.values);
    let mut s: Vec<f64> = m.singular_values().iter().copied().collect();
    s.sort_by(|a, b| b.total_cmp(a));
    s
}

#[test]
fn identifiability_the_gauges_are_the_only_null_directions() {
    let mut r = rng(11);
    let t = device(&mut r, BodyAxis::Y);
    let (shots, _) = shots(&t, USUAL, 0.001, &mut r);
    let cal = calibrate(&shots, BodyAxis::Y, &Options::default()).unwrap();
    // Gauge-fixed solve parameters: full rank (1e-8 relative: calib's rank threshold).
    let j = cal.jacobian();
    let s = singular_values(&j);
    assert_eq!(j.names.len(), j.cols);
    assert!(s[s.len() - 1] / s[0] > 1e-8, "{s:?}");
    // Over-complete physical parameters (general A_g, a 3-D rotation of the axis): exactly
    // four null directions, the body-frame rotation (3) and the roll about the axis (1).
    let jf = cal.jacobian_physical();
    let sf = singular_values(&jf);
    let null = sf.iter().filter(|&&x| x < 1e-8 * sf[0]).count();
    assert_eq!(null, 4, "{sf:?}");
    assert_eq!(jf.cols, j.cols + 4);
    // The roll: a rotation of the pointing axis about itself moves no residual.
    let ax = jf.names.iter().position(|n| n == "axis_rot_x").unwrap();
    let p = cal.pointing_axis;
    let col: Vec<f64> = (0..jf.rows)
        .map(|i| (0..3).map(|c| jf.values[i * jf.cols + ax + c] * p[c]).sum())
        .collect();
    assert!(col.iter().all(|v| v.abs() < 1e-12), "roll moves residuals");
    // And the pointing axis is within the named axis's 1 deg truth + a little.
    assert!(cal.axis_misalignment_deg() < 1.5);
    let _ = Vector3::<f64>::zeros();
}

//! Azimuth references: the same well given in grid or magnetic azimuths gives the same
//! covariances, rotated into that frame; toolfaces from the trajectory file.

use nalgebra::Matrix3;
use survey::calibration::Toolface;
use survey::{AzimuthReference, DepthUnit, Site, Station, ToolModel, Trajectory};

fn well() -> Trajectory {
    let s = include_str!("data/well1_wellpath.csv");
    Trajectory::from_csv_str(s, "well1_wellpath.csv", DepthUnit::Metre).unwrap()
}

/// The well's azimuths shifted by `-shift` (degrees), TVD column kept.
fn shifted(t: &Trajectory, shift: f64) -> Trajectory {
    let st = t
        .stations()
        .iter()
        .map(|s| Station {
            az: model::wrap_2pi(s.az - shift.to_radians()),
            ..*s
        })
        .collect();
    Trajectory::new(st, DepthUnit::Metre).unwrap()
}

/// Rotation taking true-north NEV coordinates into a frame whose north is `angle` east
/// of true north.
fn rot(angle_deg: f64) -> Matrix3<f64> {
    let (s, c) = angle_deg.to_radians().sin_cos();
    Matrix3::new(c, s, 0.0, -s, c, 0.0, 0.0, 0.0, 1.0)
}

#[test]
fn grid_and_magnetic_references_rotate_the_frame() {
    let t = well();
    let site = Site::iscwsa_well1();
    let model = ToolModel::mwd_rev5();
    let truth = survey::position_covariances(&t, &site, &model);
    for (reference, angle) in [
        (AzimuthReference::Grid, 1.7f64),
        (AzimuthReference::Magnetic, -4.0),
    ] {
        let mut s = site;
        s.azimuth_reference = reference;
        if reference == AzimuthReference::Grid {
            s.convergence = angle.to_radians();
        }
        let other = survey::position_covariances(&shifted(&t, angle), &s, &model);
        let r = rot(angle);
        for k in 0..t.len() {
            let want = r * truth.total[k] * r.transpose();
            assert!(
                (other.total[k] - want).amax() < 1e-9 * (1.0 + want.amax()),
                "{reference:?} {k}"
            );
            assert!(
                (other.points[k].pos - r * truth.points[k].pos).norm()
                    < 1e-9 * (1.0 + truth.points[k].pos.norm())
            );
            // HLA does not depend on the frame
            assert!((other.hla(k) - truth.hla(k)).amax() < 1e-9 * (1.0 + want.amax()));
        }
    }
}

#[test]
fn toolface_from_the_trajectory_file_equals_per_station() {
    let text = include_str!("data/well1_wellpath.csv");
    let mut with_tf = String::from("md,inc_deg,az_deg,tvd,toolface_deg\n");
    let mut tfs = Vec::new();
    for (k, l) in text.lines().skip(1).enumerate() {
        let f: Vec<&str> = l.trim().split(',').collect();
        let tf = (37.0 * k as f64) % 360.0;
        tfs.push(tf.to_radians());
        with_tf.push_str(&format!("{},{},{},{},{tf}\n", f[0], f[1], f[2], f[3]));
    }
    let t = Trajectory::from_csv_str(&with_tf, "tf.csv", DepthUnit::Metre).unwrap();
    let site = Site::iscwsa_well1();
    let p = model::Parameterisation::Full;
    let mut theta = p.pack(&model::SensorErrors::ideal(site.g)).unwrap();
    theta.extend(p.pack(&model::SensorErrors::ideal(site.b_nt)).unwrap());
    let mut cov = nalgebra::DMatrix::identity(24, 24);
    for i in 0..24 {
        cov[(i, i)] = if i < 12 { 1e-6 } else { 100.0 };
    }
    let cal = survey::Calibration {
        param: p,
        free: model::Free::Both,
        theta,
        covariance: cov,
        g_norm: 1.0,
        b_norm: 1.0,
    };
    let a = survey::calibration_covariance(&t, &site, &cal, &Toolface::FromTrajectory).unwrap();
    let b = survey::calibration_covariance(&t, &site, &cal, &Toolface::PerStation(tfs)).unwrap();
    assert_eq!(a.total, b.total);
    let c = survey::calibration_covariance(&t, &site, &cal, &Toolface::Averaged).unwrap();
    // a rotating toolface decorrelates the x/y terms: smaller than the common-toolface average
    let k = t.len() - 1;
    assert!(a.total[k].trace() < c.total[k].trace());
}

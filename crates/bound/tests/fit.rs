//! The vector fit: exact on noiseless data, clear errors on data that cannot determine it.

mod common;

use bound::{Error, fit_probe, fit_sensor, reference_vectors, vector_fit, vector_fit_symmetric};
use common::{field, paper_trial};
use model::{Attitude, Parameterisation, gravity_probe};
use nalgebra::{Matrix3, Vector3};

#[test]
fn noiseless_readings_are_fitted_exactly() {
    let (sim, t) = paper_trial(2);
    // the clean twin of the azimuth training set: no noise
    let clean = sim
        .stand_with(
            &t.truth,
            simulator::Set::Azimuth,
            simulator::Role::Train,
            100,
            2,
            false,
        )
        .unwrap();
    let obs = clean.observations();
    for param in Parameterisation::ALL {
        let fit = fit_probe(param, &obs, &field()).unwrap();
        // QR least squares on exact data: backward stable, error ~ eps * cond(design) * |K|
        // with cond ~ 10: 1e-12 relative
        for (got, want) in [(fit.acc, t.truth.acc), (fit.mag, t.truth.mag)] {
            let dk = (got.k - want.k).amax() / want.k.amax();
            let d_o = (got.o - want.o).amax() / want.k.amax();
            assert!(dk < 1e-12 && d_o < 1e-12, "{param}: dK {dk:e} dO {d_o:e}");
        }
    }
    // a general (non-symmetric) K is recovered by the full fit
    let k = Matrix3::new(9.8, 0.05, -0.02, -0.03, 9.7, 0.04, 0.01, -0.06, 9.9);
    let o = Vector3::new(0.01, -0.02, 0.03);
    let (u, _) = reference_vectors(&obs, &field()).unwrap();
    let y: Vec<_> = u.iter().map(|x| k * x + o).collect();
    let s = vector_fit(&u, &y).unwrap();
    assert!((s.k - k).amax() < 1e-12 * 9.9 && (s.o - o).amax() < 1e-12 * 9.9);
    // the symmetric fit of a non-symmetric K is its least-squares symmetric model, not K
    let sym = vector_fit_symmetric("Kg", &u, &y).unwrap();
    assert!((sym.k - sym.k.transpose()).amax() == 0.0);
}

#[test]
fn coplanar_positions_are_rank_deficient_and_say_so() {
    // every position horizontal: u_z = 0 for all, so K's column z is undetermined
    let att: Vec<Attitude> = (0..12)
        .map(|i| Attitude::from_degrees(90.0, 17.0 * i as f64, 30.0 * i as f64))
        .collect();
    let u: Vec<_> = att.iter().map(gravity_probe).collect();
    let y: Vec<_> = u.iter().map(|x| x * 9.8).collect();
    let e = vector_fit(&u, &y).unwrap_err();
    assert!(matches!(e, Error::RankDeficient { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("x_z") && msg.contains("plane"), "{msg}");
    let e = fit_sensor(Parameterisation::Symmetric, "Kg", &u, &y).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("Kg") && msg.contains("zz"), "{msg}");
}

#[test]
fn too_few_or_mismatched_positions_and_missing_toolfaces() {
    let u = vec![Vector3::new(0.0, 0.0, 1.0); 3];
    let e = vector_fit(&u, &u).unwrap_err();
    assert!(
        matches!(
            e,
            Error::TooFewPositions {
                needed: 4,
                got: 3,
                ..
            }
        ),
        "{e}"
    );
    let e = vector_fit(&u, &u[..2]).unwrap_err();
    assert!(
        matches!(
            e,
            Error::LengthMismatch {
                readings: 2,
                vectors: 3
            }
        ),
        "{e}"
    );
    let (_, t) = paper_trial(3);
    let mut obs = t.train_tilt.observations();
    obs[7].tf = None;
    let e = fit_probe(Parameterisation::Full, &obs, &field()).unwrap_err();
    assert_eq!(e, Error::ToolfaceMissing { position: 7 });
    assert!(e.to_string().contains("position 8 (1-based)"), "{e}");
    let mut bad = t.train_tilt.observations();
    bad[2].g.x = f64::NAN;
    let e = fit_probe(Parameterisation::Full, &bad, &field()).unwrap_err();
    assert!(e.to_string().contains("position 3 (1-based)"), "{e}");
}

/// The residual noise estimate recovers the simulated sigma: over 200 positions there are
/// 588 residual degrees of freedom, so sigma_hat has relative standard error
/// 1/sqrt(2 * 588) = 2.9 %; 4 standard errors.
#[test]
fn residual_sigma_recovers_the_noise() {
    let (_, t) = paper_trial(13);
    let mut obs = t.train_tilt.observations();
    obs.extend(t.train_azimuth.observations());
    let (u, v) = reference_vectors(&obs, &field()).unwrap();
    let g: Vec<_> = obs.iter().map(|o| o.g).collect();
    let m: Vec<_> = obs.iter().map(|o| o.m).collect();
    for param in Parameterisation::ALL {
        for (x, y, sigma, name) in [(&u, &g, 0.008, "Kg"), (&v, &m, 5.3e-4, "Km")] {
            let fit = fit_sensor(param, name, x, y).unwrap();
            let s = bound::residual_sigma(&fit, param, name, x, y).unwrap();
            assert!(
                (s / sigma - 1.0).abs() < 4.0 * 0.029,
                "{param} {name}: {s} vs {sigma}"
            );
        }
    }
    let e = bound::residual_sigma(&t.truth.acc, Parameterisation::Full, "Kg", &u[..4], &g[..4])
        .unwrap_err();
    assert!(matches!(e, Error::TooFewPositions { needed: 5, .. }), "{e}");
}

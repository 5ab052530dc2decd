//! Noisy shots: the joint refinement's leave-one-out accuracy reaches the noise floor and
//! beats an ellipsoid-only calibration; it converges from the ellipsoid start on simulated
//! devices.
mod common;
use common::*;
use field::{Options, Stage, Start, calibrate, loo, refine_from};
use model::BodyAxis;
use model::SensorErrors;

/// Noise per raw component as a fraction of the field: 0.002 (0.11 deg per component), the
/// middle of the low-cost MEMS range.
const NOISE: f64 = 0.002;

#[test]
fn loo_accuracy_reaches_the_noise_floor_and_beats_the_ellipsoid() {
    // The noise floor: the same leave-one-out statistic computed with the TRUE calibration
    // on the same noisy shots (what a perfect calibration scores on these shots).
    let trials = 12;
    let (mut joint, mut ell, mut aligned, mut floor) = (0.0, 0.0, 0.0, 0.0);
    for seed in 0..trials {
        let mut r = rng(100 + seed);
        let axis = BodyAxis::ALL[seed as usize % 3];
        let t = device(&mut r, axis);
        let (shots, _) = shots(&t, USUAL, NOISE, &mut r);
        let j = loo(&shots, axis, &Options::default()).unwrap();
        let a = loo(&shots, axis, &Options::default().stage(Stage::Aligned)).unwrap();
        let e = loo(&shots, axis, &Options::default().stage(Stage::Ellipsoid)).unwrap();
        let f = oracle_loo(&t, &shots);
        println!(
            "seed {seed} axis {axis}: joint {:.4} aligned {:.4} ellipsoid {:.4} floor {f:.4} deg",
            j.accuracy_deg, a.accuracy_deg, e.accuracy_deg
        );
        assert_eq!(j.unconverged, 0);
        // One device: within 40 % of its floor (the LOO refit is fitted without the held-out
        // shot, so it is never better on average; 16 errors scatter by ~12 % each way).
        assert!(
            j.accuracy_deg < 1.4 * f,
            "seed {seed}: {} vs floor {f}",
            j.accuracy_deg
        );
        joint += j.accuracy_deg;
        ell += e.accuracy_deg;
        aligned += a.accuracy_deg;
        floor += f;
    }
    let n = trials as f64;
    let (joint, ell, aligned, floor) = (joint / n, ell / n, aligned / n, floor / n);
    println!("mean: joint {joint:.4} aligned {aligned:.4} ellipsoid {ell:.4} floor {floor:.4}");
    // On average within 20 % of the floor: the calibration is itself estimated from 24
    // noisy shots (28 parameters, 120 residuals), and that estimation error adds to the
    // noise of the held-out shot; measured ~1.11 over these 12 devices.
    assert!(joint < 1.2 * floor, "joint {joint} vs floor {floor}");
    // And a clear factor better than the ellipsoid-only calibration, whose nominal pointing
    // axis is off by the laser misalignment plus the ellipsoid's arbitrary frame.
    assert!(ell > 2.0 * joint, "ellipsoid {ell} vs joint {joint}");
    assert!(aligned >= joint);
}

#[test]
fn converges_from_the_ellipsoid_start_on_200_devices() {
    convergence(200, NOISE, 10_000);
}

/// At the top of the MEMS noise range (0.0035 = 0.2 deg per component).
#[test]
fn converges_at_high_noise_on_100_devices() {
    convergence(100, 0.0035, 20_000);
}

fn convergence(devices: u64, noise: f64, seed0: u64) {
    // Converged = a convergence test stopped the solver AND it found the same minimum as
    // the refinement started at the true device: every shot's pointing direction within
    // 1e-4 deg of that solution's. The noise moves a direction by ~0.1-0.3 deg, a wrong
    // minimum by as much or more; the solver's tolerance (1e-10 on parameters of order
    // one, condition ~1e3) by under 1e-5 deg.
    let mut failures = Vec::new();
    let mut iters = Vec::new();
    let mut worst_all = 0.0_f64;
    for seed in 0..devices {
        let mut r = rng(seed0 + seed);
        let axis = BodyAxis::ALL[seed as usize % 3];
        let t = device(&mut r, axis);
        let (shots, _) = shots(&t, USUAL, noise, &mut r);
        // The true device, except the dip: the start's dip also sets the residual weights,
        // so it is the ellipsoid stage's estimate, as in `calibrate` (the same objective).
        let ell = calibrate(&shots, axis, &Options::default().stage(Stage::Aligned)).unwrap();
        let truth = Start {
            acc: SensorErrors::new(t.acc.k.try_inverse().unwrap(), t.acc.o),
            mag: SensorErrors::new(t.mag.k.try_inverse().unwrap(), t.mag.o),
            pointing_axis: t.p,
            dip_deg: ell.dip_deg,
        };
        let reference = refine_from(&shots, axis, &truth, &Options::default()).unwrap();
        match calibrate(&shots, axis, &Options::default()) {
            Ok(cal) => {
                let s = cal.solve.as_ref().unwrap();
                iters.push(s.iterations);
                let worst = shots
                    .iter()
                    .map(|sh| {
                        field::frame::angle(
                            &reference.direction_of(&sh.g, &sh.m, None, 0).unwrap(),
                            &cal.direction_of(&sh.g, &sh.m, None, 0).unwrap(),
                        )
                        .to_degrees()
                    })
                    .fold(0.0_f64, f64::max);
                worst_all = worst_all.max(worst);
                if !s.converged || worst > 1e-4 {
                    failures.push(format!("seed {seed}: {} worst {worst:.3e} deg", s.status));
                }
            }
            Err(e) => failures.push(format!("seed {seed}: {e}")),
        }
    }
    iters.sort_unstable();
    println!(
        "failures {}: {failures:?}; iterations median {} max {}; largest difference from the \
         truth-started solution {worst_all:.2e} deg",
        failures.len(),
        iters[iters.len() / 2],
        iters[iters.len() - 1]
    );
    // >= 99 %.
    assert!(100 * failures.len() as u64 <= devices, "{failures:?}");
}

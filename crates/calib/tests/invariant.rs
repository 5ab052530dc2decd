//! The noise model of the residual rows, the noise estimate, and the angle-and-invariant
//! calibration against the toolface-free Cramer-Rao bound (docs/MODEL.md section 7).

use bound::{Stand, Toolface};
use calib::noise::{NoiseModel, SensorNoise};
use calib::{FitData, InvariantMethod, Method, MethodI, Objective};
use model::{
    AngleResiduals, Attitude, EarthField, Observation, Parameterisation, Physics, PhysicsOn,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use simulator::{Scenario, Simulator, derive_seed};

const SIGMA_G: f64 = 0.008;
const SIGMA_M: f64 = 5.3e-4;

fn paper_field() -> EarthField {
    EarthField::from_degrees(1.0, 60.0)
}

/// The standard deviation of every row (inclination, azimuth, |G|, |M|, dip) that the noise
/// model predicts is the spread of that row over repeated noisy readings of the same
/// position, evaluated at the true calibration.
#[test]
fn row_deviations_match_the_simulated_spread() {
    let sim = Simulator::new(&Scenario::paper()).unwrap();
    let trial = sim.trial(derive_seed(7, &[0]));
    let truth = trial.truth;
    let field = paper_field();
    let atts: Vec<Attitude> = trial.train_azimuth.positions[..12]
        .iter()
        .map(|p| p.truth)
        .collect();
    let clean: Vec<Observation> = atts
        .iter()
        .map(|a| {
            let g = truth.acc.apply(&model::gravity_probe(a));
            let m = truth.mag.apply(&model::field_probe(a, &field));
            Observation::new(g, m, a.inc, a.az)
        })
        .collect();
    fn residuals(obs: &[Observation]) -> AngleResiduals<'_> {
        let mut r = AngleResiduals::joint(Parameterisation::Symmetric, obs, obs);
        r.physics = Some(Physics {
            b: 1.0,
            dip: paper_field().dip,
            w_magnitude: 1.0,
            w_dip: 1.0,
        });
        r.physics_on = PhysicsOn::Azimuth;
        r
    }
    let noise = SensorNoise {
        sigma_g: SIGMA_G,
        sigma_m: SIGMA_M,
    };
    let model = NoiseModel::new(noise, &truth, field).unwrap();
    let predicted = model.row_sigmas(&residuals(&clean)).unwrap();
    let res = residuals(&clean);
    let p = res.pack(&truth).unwrap();
    let m = res.n_residuals();
    // 4,000 draws: the sample standard deviation has a relative standard error of
    // 1 / sqrt(2 * 4000) = 1.1 %; 5 % is 4.5 of those. The first-order propagation is
    // exact to O(sigma^2 / |G|^2) ~ 1e-6 here.
    let draws = 4000;
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let (ng, nm) = (
        Normal::new(0.0, SIGMA_G).unwrap(),
        Normal::new(0.0, SIGMA_M).unwrap(),
    );
    let mut sum2 = vec![0.0; m];
    let mut r = vec![0.0; m];
    for _ in 0..draws {
        let noisy: Vec<Observation> = clean
            .iter()
            .map(|o| {
                let mut o = *o;
                for k in 0..3 {
                    o.g[k] += ng.sample(&mut rng);
                    o.m[k] += nm.sample(&mut rng);
                }
                o
            })
            .collect();
        residuals(&noisy).residuals(&p, &mut r).unwrap();
        for (s, x) in sum2.iter_mut().zip(&r) {
            *s += x * x;
        }
    }
    for (i, (s, pred)) in sum2.iter().zip(&predicted).enumerate() {
        let empirical = (s / draws as f64).sqrt();
        assert!(
            (empirical / pred - 1.0).abs() < 0.05,
            "row {i} ({:?}): simulated {empirical:.4e}, predicted {pred:.4e}",
            res.rows()[i].kind
        );
    }
}

fn att(s: &simulator::Stand) -> Vec<Attitude> {
    s.positions.iter().map(|p| p.truth).collect()
}

/// The noise estimate printed in a fit's report: `(sigma_g, sigma_m)`.
fn reported_noise(warnings: &[String]) -> Option<(f64, f64)> {
    let w = warnings
        .iter()
        .find(|w| w.contains("noise estimated from the residuals"))?;
    let num = |key: &str| -> Option<f64> {
        let rest = &w[w.find(key)? + key.len()..];
        rest.split([',', ' ']).next()?.parse().ok()
    };
    Some((num("sigma_g = ")?, num("sigma_m = ")?))
}

/// On the paper scenario (100 trials, the seeds of `incal reproduce`): the angle-and-
/// invariant calibration reaches the toolface-free bound of its data within 10 % on the
/// clean test sets (inclination and azimuth), where Method I's joint objective on the same
/// data stays far from it; and the noise it estimates from its residuals is the simulated
/// noise.
#[test]
fn invariant_reaches_the_toolface_free_bound() {
    let sim = Simulator::new(&Scenario::paper()).unwrap();
    let field = paper_field();
    let invariant = InvariantMethod {
        identify: false,
        ..InvariantMethod::new(Parameterisation::Symmetric, field)
    };
    let joint = MethodI::new(Objective::Joint, Parameterisation::Symmetric);
    let trials = 100;
    let (mut inv, mut jnt, mut bnd) = ([0.0; 2], [0.0; 2], [0.0; 2]);
    let (mut sg, mut sm) = (Vec::new(), Vec::new());
    for t in 0..trials {
        let tr = sim.trial(derive_seed(7, &[t]));
        let (tilt, az) = (
            tr.train_tilt.observations(),
            tr.train_azimuth.observations(),
        );
        let data = FitData {
            tilt: &tilt,
            azimuth: &az,
        };
        let (ct, ca) = (
            tr.test_tilt_clean.observations(),
            tr.test_azimuth_clean.observations(),
        );
        let fit = invariant.fit(&data).unwrap();
        assert!(fit.report.stages.iter().all(|s| s.success), "trial {t}");
        let e = fit.calibration.evaluate(&ct, &ca).unwrap();
        inv[0] += e.inclination.unwrap().mean;
        inv[1] += e.azimuth.unwrap().mean;
        let (g, m) = reported_noise(&fit.report.warnings).expect("a noise estimate");
        sg.push(g);
        sm.push(m);
        let e = joint
            .fit(&data)
            .unwrap()
            .calibration
            .evaluate(&ct, &ca)
            .unwrap();
        jnt[0] += e.inclination.unwrap().mean;
        jnt[1] += e.azimuth.unwrap().mean;
        let stand = Stand::new(att(&tr.train_tilt), SIGMA_G, SIGMA_M, field).concat(&Stand::new(
            att(&tr.train_azimuth),
            SIGMA_G,
            SIGMA_M,
            field,
        ));
        let f = bound::fisher(
            &stand,
            &tr.truth,
            Parameterisation::Symmetric,
            Toolface::Free,
            false,
        )
        .unwrap();
        bnd[0] += f
            .angle_bound(&att(&tr.test_tilt))
            .unwrap()
            .inc_clean_deg()
            .unwrap();
        bnd[1] += f
            .angle_bound(&att(&tr.test_azimuth))
            .unwrap()
            .az_clean_deg()
            .unwrap();
    }
    for (k, angle) in ["inclination", "azimuth"].iter().enumerate() {
        let eff = bnd[k] / inv[k];
        let eff_joint = bnd[k] / jnt[k];
        // 100 trials put a 95 % interval of about +-6 % around the efficiency (the bootstrap
        // of results/paper/table.md); the estimator measures 0.97-0.98, Method I joint 0.3
        eprintln!("{angle}: efficiency invariant {eff:.3}, joint {eff_joint:.3}");
        assert!(eff > 0.9, "{angle}: invariant efficiency {eff:.3}");
        assert!(eff_joint < 0.5, "{angle}: joint efficiency {eff_joint:.3}");
    }
    // Each trial's estimate comes from 500 rows, so it scatters by a few per cent; the mean
    // over 100 trials is within 3 % unless the estimator is biased (the dof correction and
    // the first-order variances are what this checks).
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let (g, m) = (mean(&sg), mean(&sm));
    eprintln!("mean noise estimate: sigma_g {g:.4e}, sigma_m {m:.4e}");
    assert!((g / SIGMA_G - 1.0).abs() < 0.03, "sigma_g estimate {g:.4e}");
    assert!((m / SIGMA_M - 1.0).abs() < 0.03, "sigma_m estimate {m:.4e}");
}

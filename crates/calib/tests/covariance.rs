//! The parameter covariance of the fits (crate::covariance) against what it claims: the
//! Gauss-Newton form against `s^2 (J^T J)^-1` from a finite-difference Jacobian, and the
//! reported covariance against the empirical covariance of the estimates over Monte-Carlo
//! stands with known true parameters (the same positions, fresh reading noise per trial).

use calib::{Calibration, Estimator, FitData, Method, MethodI, Objective, VectorMethod};
use model::{EarthField, Observation, Parameterisation};
use nalgebra::{DMatrix, DVector, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use simulator::{Role, Scenario, Set, derive_seed};

const SIGMA_G: f64 = 0.008;
const SIGMA_M: f64 = 5.3e-4;

fn field() -> EarthField {
    EarthField::from_degrees(1.0, 60.0)
}

/// The paper scenario's noise-free stand of `n` positions (seed 3).
fn clean(set: Set, n: usize) -> Vec<Observation> {
    Scenario::paper()
        .stand(set, Role::Train, n, 3, false)
        .unwrap()
        .observations()
}

/// `clean` with white reading noise of the paper scenario, from its own generator
/// (experiment seed 41, trial `t`).
fn noisy(clean: &[Observation], t: u64) -> Vec<Observation> {
    let mut rng = ChaCha8Rng::seed_from_u64(derive_seed(41, &[t]));
    let (ng, nm) = (
        Normal::new(0.0, SIGMA_G).unwrap(),
        Normal::new(0.0, SIGMA_M).unwrap(),
    );
    clean
        .iter()
        .map(|o| {
            let mut o = *o;
            for k in 0..3 {
                o.g[k] += ng.sample(&mut rng);
                o.m[k] += nm.sample(&mut rng);
            }
            o
        })
        .collect()
}

/// The parameter vector of a sensor calibration in the covariance's layout.
fn theta(cal: &Calibration, param: Parameterisation) -> Vec<f64> {
    let Calibration::Sensor(s) = cal else {
        panic!("not a sensor calibration")
    };
    let mut v = param.pack(&s.acc).unwrap();
    if let Some(m) = &s.mag {
        v.extend(param.pack(m).unwrap());
    }
    v
}

/// The upper and lower `1 - alpha` quantiles of `chi^2_nu / nu` by the Wilson-Hilferty
/// approximation (relative error under 1e-3 for nu > 50), at `z` standard normal
/// deviations.
fn chi2_ratio_bounds(nu: f64, z: f64) -> (f64, f64) {
    let a = 2.0 / (9.0 * nu);
    (
        (1.0 - a - z * a.sqrt()).powi(3),
        (1.0 - a + z * a.sqrt()).powi(3),
    )
}

/// What a Monte-Carlo run of a method gives: the empirical covariance of the estimates
/// (about their mean) and the mean of the reported covariances.
struct MonteCarlo {
    mean: DVector<f64>,
    empirical: DMatrix<f64>,
    reported: DMatrix<f64>,
    trials: usize,
    names: Vec<String>,
}

fn monte_carlo(
    method: &dyn Method,
    param: Parameterisation,
    tilt: &[Observation],
    azimuth: Option<&[Observation]>,
    trials: usize,
    estimator: Estimator,
) -> MonteCarlo {
    let mut est: Vec<DVector<f64>> = Vec::with_capacity(trials);
    let mut reported: Option<DMatrix<f64>> = None;
    let mut names = Vec::new();
    for t in 0..trials as u64 {
        let tilt_n = noisy(tilt, t);
        let az_n = azimuth.map(|a| noisy(a, 1_000_000 + t));
        let data = FitData {
            tilt: &tilt_n,
            azimuth: az_n.as_deref().unwrap_or(&tilt_n),
        };
        let fit = method.fit(&data).unwrap();
        let cov = fit.report.covariance.as_ref().expect("a covariance");
        assert_eq!(cov.estimator, estimator);
        names.clone_from(&cov.names);
        let c = cov.to_matrix();
        reported = Some(match reported {
            None => c,
            Some(r) => r + c,
        });
        est.push(DVector::from_vec(theta(&fit.calibration, param)));
    }
    let n = est.len() as f64;
    let mean = est.iter().fold(DVector::zeros(est[0].len()), |a, e| a + e) / n;
    let p = mean.len();
    let mut emp = DMatrix::zeros(p, p);
    for e in &est {
        let d = e - &mean;
        emp += &d * d.transpose();
    }
    MonteCarlo {
        mean,
        empirical: emp / (n - 1.0),
        reported: reported.unwrap() / n,
        trials,
        names,
    }
}

impl MonteCarlo {
    /// Every parameter whose reported variance is not zero (a gauge fixed by convention
    /// has its variance along the convention's constraint only) has its empirical variance
    /// within the chi-square bounds of `trials - 1` degrees of freedom at `z` deviations,
    /// widened by `slack` for what the first-order covariance leaves out.
    fn check_variances(&self, z: f64, slack: f64) {
        let (lo, hi) = chi2_ratio_bounds(self.trials as f64 - 1.0, z);
        for (j, name) in self.names.iter().enumerate() {
            let (e, r) = (self.empirical[(j, j)], self.reported[(j, j)]);
            let ratio = e / r;
            assert!(
                ratio > lo * (1.0 - slack) && ratio < hi * (1.0 + slack),
                "{name}: empirical variance {e:.4e}, reported {r:.4e}: ratio {ratio:.3} outside [{:.3}, {:.3}]",
                lo * (1.0 - slack),
                hi * (1.0 + slack)
            );
        }
    }

    /// The whole matrix: `tr(R^+ E) / rank` (R reported, E empirical, on R's range) is
    /// `chi^2` distributed as the mean of `rank` independent variance ratios of
    /// `trials - 1` degrees of freedom each: mean 1, standard deviation
    /// `sqrt(2 / (rank (trials - 1)))`.
    ///
    /// Both matrices are first taken modulo the scale gauges (`gauges` sensors of 9
    /// symmetric parameters, each scaled as a whole: `K -> c K` changes no angle): the
    /// convention that fixes them, mean |G| = 1 over the training readings, moves with the
    /// readings' noise, and that scatter along the gauge (about sigma / (|G| sqrt N), 1e-4
    /// relative) is not part of the reported covariance (docs: "Parameter covariance").
    fn whitened_trace(&self, gauges: usize) -> (f64, f64) {
        let p = self.mean.len();
        let mut q = DMatrix::identity(p, p);
        for s in 0..gauges {
            let mut d = DVector::zeros(p);
            for j in 0..6 {
                d[9 * s + j] = self.mean[9 * s + j];
            }
            let d = d.normalize();
            q -= &d * d.transpose();
        }
        let reported = &q * &self.reported * &q;
        let empirical = &q * &self.empirical * &q;
        let eig = reported.clone().symmetric_eigen();
        let top = eig.eigenvalues.max();
        let mut tr = 0.0;
        let mut rank = 0usize;
        for (i, &l) in eig.eigenvalues.iter().enumerate() {
            if l > 1e-10 * top {
                let v = eig.eigenvectors.column(i);
                tr += (v.transpose() * &empirical * v)[0] / l;
                rank += 1;
            }
        }
        let sd = (2.0 / (rank as f64 * (self.trials as f64 - 1.0))).sqrt();
        (tr / rank as f64, sd)
    }
}

/// Monte-Carlo tolerances. 400 trials: a variance ratio has 399 degrees of freedom, and
/// z = 4.0 makes each of up to 18 parameters' two-sided bounds a 6e-5 chance of a false
/// failure (Bonferroni: 1e-3 for all of them). `SLACK` (5 %) is what the first-order
/// covariance itself may miss: the reported covariance is the mean of 400 estimates
/// (each off by O(1 / sqrt(m)) ~ 10 %, their mean by about 0.5 %), and the estimator's
/// nonlinearity adds O(sigma^2) relative terms (sigma / |G| = 1e-3 here).
const TRIALS: usize = 400;
const Z: f64 = 4.0;
const SLACK: f64 = 0.05;

#[test]
fn vector_covariance_matches_the_monte_carlo_spread() {
    let obs = clean(Set::Tilt, 60);
    let m = VectorMethod {
        param: Parameterisation::Symmetric,
        field: field(),
        temperature: model::TemperatureOrder::None,
    };
    let mc = monte_carlo(
        &m,
        Parameterisation::Symmetric,
        &obs,
        None,
        TRIALS,
        Estimator::GaussNewton,
    );
    assert_eq!(mc.names.len(), 18);
    mc.check_variances(Z, SLACK);
    let (t, sd) = mc.whitened_trace(0);
    assert!(
        (t - 1.0).abs() < Z * sd + SLACK,
        "whitened trace {t:.4} (sd {sd:.4})"
    );
}

#[test]
fn method_i_tilt_sandwich_matches_the_monte_carlo_spread() {
    let obs = clean(Set::Tilt, 100);
    let mut m = MethodI::new(Objective::Tilt, Parameterisation::Symmetric);
    m.settings.identify = false;
    let mc = monte_carlo(
        &m,
        Parameterisation::Symmetric,
        &obs,
        None,
        TRIALS,
        Estimator::Sandwich,
    );
    assert_eq!(mc.names.len(), 9);
    mc.check_variances(Z, SLACK);
    let (t, sd) = mc.whitened_trace(1);
    assert!(
        (t - 1.0).abs() < Z * sd + SLACK,
        "whitened trace {t:.4} (sd {sd:.4})"
    );
}

#[test]
fn method_i_joint_sandwich_matches_the_monte_carlo_spread() {
    let tilt = clean(Set::Tilt, 100);
    let az = clean(Set::Azimuth, 100);
    let mut m = MethodI::new(Objective::Joint, Parameterisation::Symmetric);
    m.settings.identify = false;
    let mc = monte_carlo(
        &m,
        Parameterisation::Symmetric,
        &tilt,
        Some(&az),
        TRIALS,
        Estimator::Sandwich,
    );
    assert_eq!(mc.names.len(), 18);
    mc.check_variances(Z, SLACK);
    let (t, sd) = mc.whitened_trace(2);
    assert!(
        (t - 1.0).abs() < Z * sd + SLACK,
        "whitened trace {t:.4} (sd {sd:.4})"
    );
}

/// The vector fit's Gauss-Newton covariance is `s^2 (J^T J)^-1` per sensor, with J the
/// central-difference Jacobian of the raw-reading residuals `K(p) x_i + O(p) - y_i` (here
/// in the nonlinear `axes` parameterisation) and `s^2 = rss / (3 N - n)`. Tolerance 1e-6
/// relative: the difference step 1e-6 of the parameter leaves a truncation error of order
/// 1e-12 and a rounding error of about 1e-16 / 1e-6 = 1e-10 in each Jacobian entry,
/// amplified by the condition of `J^T J` (about 1e3 here).
#[test]
fn gauss_newton_is_s2_inverse_jtj_from_finite_differences() {
    let param = Parameterisation::Axes;
    let obs = noisy(&clean(Set::Tilt, 40), 7);
    let fit = VectorMethod {
        param,
        field: field(),
        temperature: model::TemperatureOrder::None,
    }
    .fit(&FitData {
        tilt: &obs,
        azimuth: &obs,
    })
    .unwrap();
    let cov = fit.report.covariance.clone().unwrap().to_matrix();
    let Calibration::Sensor(s) = &fit.calibration else {
        panic!()
    };
    let (u, v) = bound::reference_vectors(&obs, &field()).unwrap();
    let ns = param.n_sensor();
    for (k, (sensor, x, y)) in [
        (s.acc, &u, obs.iter().map(|o| o.g).collect::<Vec<_>>()),
        (
            s.mag.unwrap(),
            &v,
            obs.iter().map(|o| o.m).collect::<Vec<_>>(),
        ),
    ]
    .into_iter()
    .enumerate()
    {
        let p = param.pack(&sensor).unwrap();
        let res = |p: &[f64]| -> Vec<f64> {
            let e = param.unpack(p);
            x.iter()
                .zip(&y)
                .flat_map(|(xi, yi)| {
                    let r: Vector3<f64> = e.apply(xi) - yi;
                    [r.x, r.y, r.z]
                })
                .collect()
        };
        let r0 = res(&p);
        let m = r0.len();
        let mut j = DMatrix::zeros(m, ns);
        for c in 0..ns {
            let h = 1e-6 * p[c].abs().max(1e-3);
            let (mut a, mut b) = (p.clone(), p.clone());
            a[c] += h;
            b[c] -= h;
            let (ra, rb) = (res(&a), res(&b));
            for i in 0..m {
                j[(i, c)] = (ra[i] - rb[i]) / (2.0 * h);
            }
        }
        let s2 = r0.iter().map(|v| v * v).sum::<f64>() / (m - ns) as f64;
        let want = (j.transpose() * &j).try_inverse().unwrap() * s2;
        let got = cov.view((k * ns, k * ns), (ns, ns));
        for a in 0..ns {
            for b in 0..ns {
                let scale = (want[(a, a)] * want[(b, b)]).sqrt();
                assert!(
                    (got[(a, b)] - want[(a, b)]).abs() < 1e-6 * scale,
                    "sensor {k} ({a}, {b}): {} against {}",
                    got[(a, b)],
                    want[(a, b)]
                );
            }
        }
        // the two sensors' noises are independent: no cross block
        if k == 0 {
            assert!(cov.view((0, ns), (ns, ns)).iter().all(|v| *v == 0.0));
        }
    }
}

//! One calibration solve on the paper scenario: Method I (TRR) and Method II (SQP), for
//! N = 25 .. 1600 training positions. Identifiability (an SVD) and the parameter
//! covariance are off: they are not part of the solve. The `covariance` group measures
//! what the covariance adds to a fit (the same fit with it on and off).

use calib::{FitData, Method, MethodI, MethodII, Objective};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use model::{Observation, Parameterisation};
use simulator::{Role, Scenario, Set};
use std::hint::black_box;

fn obs(set: Set, n: usize) -> Vec<Observation> {
    Scenario::paper()
        .stand(set, Role::Train, n, 7, true)
        .unwrap()
        .observations()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("solve");
    g.sample_size(20);
    for &n in &[25usize, 100, 400, 1600] {
        let tilt = obs(Set::Tilt, n);
        let az = obs(Set::Azimuth, n);
        let data = FitData {
            tilt: &tilt,
            azimuth: &az,
        };
        for objective in [Objective::Tilt, Objective::Azimuth, Objective::Joint] {
            let mut m1 = MethodI::new(objective, Parameterisation::Symmetric);
            m1.settings.identify = false;
            m1.settings.covariance = false;
            g.bench_with_input(
                BenchmarkId::new(format!("trr/{objective}"), n),
                &n,
                |b, _| b.iter(|| black_box(m1.fit(black_box(&data)).unwrap())),
            );
            let mut m2 = MethodII::new(objective, Parameterisation::Symmetric);
            m2.settings.identify = false;
            m2.settings.covariance = false;
            // Method II started from Method I: the bench includes that Method I solve.
            g.bench_with_input(
                BenchmarkId::new(format!("sqp/{objective}"), n),
                &n,
                |b, _| b.iter(|| black_box(m2.fit(black_box(&data)).unwrap())),
            );
        }
    }
    g.finish();
}

/// The angle-and-invariant calibration on 100 + 100 positions: noise given (two passes,
/// weights at the start and at the first solution) and estimated (the same two passes, the
/// estimate between them).
fn bench_invariant(c: &mut Criterion) {
    let mut g = c.benchmark_group("invariant");
    g.sample_size(20);
    let tilt = obs(Set::Tilt, 100);
    let az = obs(Set::Azimuth, 100);
    let data = FitData {
        tilt: &tilt,
        azimuth: &az,
    };
    let field = model::EarthField::from_degrees(1.0, 60.0);
    let estimated = calib::InvariantMethod {
        identify: false,
        ..calib::InvariantMethod::new(Parameterisation::Symmetric, field)
    };
    let given = calib::InvariantMethod {
        noise: Some(calib::SensorNoise {
            sigma_g: 0.008,
            sigma_m: 5.3e-4,
        }),
        ..estimated.clone()
    };
    for (name, m) in [("estimated", &estimated), ("given", &given)] {
        g.bench_function(format!("noise {name}/100+100"), |b| {
            b.iter(|| black_box(m.fit(black_box(&data)).unwrap()))
        });
    }
    g.finish();
}

/// The cost of the parameter covariance (crate::covariance) per calibration: the same fit
/// with it on and off, 100 positions per set (identifiability off in both). The
/// difference is the covariance: the Jacobian at the optimum, one SVD, the scores, and for
/// the fits with a scale convention its constraint's gradient by central differences.
fn bench_covariance(c: &mut Criterion) {
    let mut g = c.benchmark_group("covariance");
    g.sample_size(30);
    let tilt = obs(Set::Tilt, 100);
    let az = obs(Set::Azimuth, 100);
    let data = FitData {
        tilt: &tilt,
        azimuth: &az,
    };
    for objective in [Objective::Tilt, Objective::Joint, Objective::TwoStage] {
        for on in [false, true] {
            let mut m1 = MethodI::new(objective, Parameterisation::Symmetric);
            m1.settings.identify = false;
            m1.settings.covariance = on;
            let id = if on { "on" } else { "off" };
            g.bench_function(BenchmarkId::new(format!("trr/{objective}"), id), |b| {
                b.iter(|| black_box(m1.fit(black_box(&data)).unwrap()))
            });
        }
    }
    g.finish();
}

criterion_group!(benches, bench, bench_invariant, bench_covariance);
criterion_main!(benches);

//! Speed of the ISCWSA model and of a calibration's position covariance along ISCWSA
//! example well #1 (268 stations).
//!
//! Each case is measured by criterion (wall clock) and as the CPU time per call of the
//! benchmark thread (Linux `/proc/thread-self/schedstat`, printed before criterion's
//! figure), which a shared machine does not inflate by the time the thread waits for a core.

use criterion::{Criterion, criterion_group, criterion_main};
use model::{Free, Parameterisation, SensorErrors};
use nalgebra::DMatrix;
use std::hint::black_box;
use survey::calibration::{Toolface, calibration_covariance_on};
use survey::{Calibration, DepthUnit, Geometry, Site, ToolModel, Trajectory};

fn thread_cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn cpu_per_call(name: &str, mut f: impl FnMut()) {
    let Some(t0) = thread_cpu_ns() else {
        return;
    };
    let mut n = 0u64;
    loop {
        for _ in 0..20 {
            f();
        }
        n += 20;
        let t = thread_cpu_ns().unwrap_or(t0).saturating_sub(t0);
        if t >= 500_000_000 {
            println!(
                "cpu time per call {name}: {:.1} us ({n} calls)",
                t as f64 / n as f64 / 1e3
            );
            return;
        }
    }
}

fn well() -> (Trajectory, Site) {
    let s = include_str!("../tests/data/well1_wellpath.csv");
    let t = Trajectory::from_csv_str(s, "well1_wellpath.csv", DepthUnit::Metre)
        .expect("the shipped well parses");
    (t, Site::iscwsa_well1())
}

/// Symmetric, both sensors (18 parameters), a dense positive-definite covariance.
fn calibration(site: &Site) -> Calibration {
    let p = Parameterisation::Symmetric;
    let mut theta = p.pack(&SensorErrors::ideal(site.g)).expect("ideal");
    theta.extend(p.pack(&SensorErrors::ideal(site.b_nt)).expect("ideal"));
    let n = 18;
    let a = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5);
    let mut c = &a * a.transpose() + DMatrix::identity(n, n);
    for i in 0..n {
        for j in 0..n {
            let s = |k: usize| if k < 9 { 1e-3 } else { 50.0 };
            c[(i, j)] *= s(i) * s(j);
        }
    }
    Calibration {
        param: p,
        free: Free::Both,
        theta,
        covariance: c,
        g_norm: 1.0,
        b_norm: 1.0,
    }
}

fn bench(c: &mut Criterion) {
    let (t, site) = well();
    let model = ToolModel::mwd_rev5();
    let geom = Geometry::new(&t, &site);
    let cal = calibration(&site);
    let tf = Toolface::PerStation((0..t.len()).map(|k| 0.7 * k as f64).collect());

    let mut g = c.benchmark_group("well1_268_stations");
    cpu_per_call("iscwsa_rev5_35_sources", || {
        black_box(survey::position_covariances(&t, &site, &model));
    });
    g.bench_function("iscwsa_rev5_35_sources", |b| {
        b.iter(|| survey::position_covariances(black_box(&t), &site, &model))
    });
    cpu_per_call("iscwsa_rev5_propagate_only", || {
        black_box(survey::propagate(&geom, &model));
    });
    g.bench_function("iscwsa_rev5_propagate_only", |b| {
        b.iter(|| survey::propagate(black_box(&geom), &model))
    });
    cpu_per_call("geometry", || {
        black_box(Geometry::new(&t, &site));
    });
    g.bench_function("geometry", |b| {
        b.iter(|| Geometry::new(black_box(&t), &site))
    });
    cpu_per_call("calibration_18_params_toolface_per_station", || {
        black_box(calibration_covariance_on(&geom, &t, &site, &cal, &tf).expect("ok"));
    });
    g.bench_function("calibration_18_params_toolface_per_station", |b| {
        b.iter(|| calibration_covariance_on(&geom, black_box(&t), &site, &cal, &tf))
    });
    cpu_per_call("calibration_18_params_toolface_averaged", || {
        black_box(
            calibration_covariance_on(&geom, &t, &site, &cal, &Toolface::Averaged).expect("ok"),
        );
    });
    g.bench_function("calibration_18_params_toolface_averaged", |b| {
        b.iter(|| calibration_covariance_on(&geom, black_box(&t), &site, &cal, &Toolface::Averaged))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);

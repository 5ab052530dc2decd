//! Speed of a complete reference-free calibration (24 shots: 8 free + 2 groups of 8), of
//! its leave-one-out accuracy (16 grouped shots), of a calibration with the selection of
//! its terms (`NonLinear::Auto`) and of the nested leave-one-out of one real device (16
//! folds, each with its own selection).
use criterion::{BenchmarkId, Criterion, criterion_group};
use field::{NonLinear, Options, Stage, calibrate, loo, nested_loo};
use model::{BodyAxis, Shot};
use nalgebra::Vector3;
use std::hint::black_box;

/// A real device of `data/real_shots/` (SAP5 `hj`).
fn real_device() -> Vec<Shot> {
    let path = format!(
        "{}/../../data/real_shots/hj.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter_map(|l| {
            let v: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            (v.len() == 7).then(|| Shot {
                g: Vector3::new(v[0], v[1], v[2]),
                m: Vector3::new(v[3], v[4], v[5]),
                group: (v[6] >= 0.0).then_some(v[6] as u32),
                temp_c: None,
            })
        })
        .collect()
}

fn auto() -> Options {
    Options::default().nonlinear(NonLinear::Auto { max_order: 2 })
}

#[path = "../tests/common/mod.rs"]
mod common;

fn bench(c: &mut Criterion) {
    let mut r = common::rng(7);
    let t = common::device(&mut r, BodyAxis::Y);
    let (shots, _) = common::shots(&t, common::USUAL, 0.002, &mut r);
    let mut g = c.benchmark_group("calibrate_24_shots");
    for stage in [Stage::Ellipsoid, Stage::Aligned, Stage::Joint] {
        let o = Options::default().stage(stage);
        g.bench_with_input(
            BenchmarkId::from_parameter(format!("{stage:?}")),
            &o,
            |b, o| b.iter(|| calibrate(black_box(&shots), BodyAxis::Y, o).map(|c| c.dip_deg)),
        );
    }
    g.finish();
    let mut g = c.benchmark_group("loo_16_grouped");
    for stage in [Stage::Ellipsoid, Stage::Joint] {
        let o = Options::default().stage(stage);
        g.bench_with_input(
            BenchmarkId::from_parameter(format!("{stage:?}")),
            &o,
            |b, o| b.iter(|| loo(black_box(&shots), BodyAxis::Y, o).map(|r| r.accuracy_deg)),
        );
    }
    g.finish();
    let real = real_device();
    let mut g = c.benchmark_group("selection_real_hj");
    g.sample_size(10);
    let o = auto();
    g.bench_function("calibrate_auto", |b| {
        b.iter(|| calibrate(black_box(&real), BodyAxis::Y, &o).map(|c| c.dip_deg))
    });
    g.bench_function("nested_loo_auto", |b| {
        b.iter(|| nested_loo(black_box(&real), BodyAxis::Y, &o).map(|n| n.mean_deg))
    });
    g.finish();
}

/// CPU time of this thread, ns (`/proc/thread-self/schedstat`, Linux), when available.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// CPU time per call over `reps` calls: on a loaded machine the steadier figure (criterion
/// measures wall time, which includes waiting for a core).
fn cpu_per_call(name: &str, reps: u32, mut f: impl FnMut()) {
    let (Some(t0), w0) = (cpu_ns(), std::time::Instant::now()) else {
        return;
    };
    for _ in 0..reps {
        f();
    }
    if let Some(t1) = cpu_ns() {
        let cpu = (t1 - t0) as f64 / f64::from(reps) / 1e3;
        let wall = w0.elapsed().as_secs_f64() / f64::from(reps) * 1e6;
        println!("{name}: CPU {cpu:.0} us per call (wall {wall:.0} us), {reps} calls");
    }
}

fn cpu_report() {
    let mut r = common::rng(7);
    let t = common::device(&mut r, BodyAxis::Y);
    let (shots, _) = common::shots(&t, common::USUAL, 0.002, &mut r);
    let o = Options::default();
    cpu_per_call("calibrate_24_shots/Joint", 2000, || {
        black_box(calibrate(black_box(&shots), BodyAxis::Y, &o).map(|c| c.dip_deg)).ok();
    });
    cpu_per_call("loo_16_grouped/Joint", 100, || {
        black_box(loo(black_box(&shots), BodyAxis::Y, &o).map(|r| r.accuracy_deg)).ok();
    });
    let real = real_device();
    let a = auto();
    cpu_per_call("selection_real_hj/calibrate_linear", 200, || {
        black_box(calibrate(black_box(&real), BodyAxis::Y, &o).map(|c| c.dip_deg)).ok();
    });
    cpu_per_call("selection_real_hj/calibrate_auto", 20, || {
        black_box(calibrate(black_box(&real), BodyAxis::Y, &a).map(|c| c.dip_deg)).ok();
    });
    cpu_per_call("selection_real_hj/nested_loo_auto", 3, || {
        black_box(nested_loo(black_box(&real), BodyAxis::Y, &a).map(|n| n.mean_deg)).ok();
    });
}

criterion_group!(benches, bench);

fn main() {
    cpu_report();
    benches();
    Criterion::default().configure_from_args().final_summary();
}

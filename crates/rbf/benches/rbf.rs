//! Criterion benches: the exact design (newrbe) over N, the other designs at N = 100,
//! prediction of 25 test points (the paper's test set size) for k = 100 neurons, and the
//! cross-validated spread / lambda search of calib's "RBF (cross-validated spread)" on one
//! paper trial's azimuth set (9 spreads x 4 lambdas, then the final ridge fit), by the
//! eigendecomposition path and by the per-candidate QR path it replaced.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rbf::{
    CrossValidation, Dataset, Design, Options, fit, newrbe, select_spread, select_spread_lambda,
};

/// `n` seeded points in `[0, 10)^d`, `q` smooth targets.
fn data(n: usize, d: usize, q: usize, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f64> = (0..n * d).map(|_| 10.0 * rng.random::<f64>()).collect();
    let t = (0..n)
        .flat_map(|i| {
            let s: f64 = x[i * d..(i + 1) * d].iter().map(|v| v.sin()).sum();
            (0..q).map(move |o| s * (o + 1) as f64)
        })
        .collect();
    (x, t)
}

fn exact(c: &mut Criterion) {
    let mut g = c.benchmark_group("newrbe");
    g.sample_size(10);
    for n in [25usize, 100, 400, 1600] {
        let (x, t) = data(n, 2, 2, n as u64);
        let ds = Dataset::new(&x, &t, n, 2, 2).unwrap();
        g.bench_with_input(BenchmarkId::new("exact_d2_q2", n), &ds, |b, ds| {
            b.iter(|| newrbe(black_box(ds), black_box(1.0)).unwrap())
        });
    }
    g.finish();
}

fn designs(c: &mut Criterion) {
    let mut g = c.benchmark_group("design_n100");
    let n = 100;
    let (x, t) = data(n, 2, 2, 5);
    let ds = Dataset::new(&x, &t, n, 2, 2).unwrap();
    for (name, design) in [
        ("exact", Design::Exact),
        ("exact_min_norm", Design::ExactMinNorm),
        ("ridge", Design::Ridge { lambda: 1e-6 }),
        (
            "ols_budget_50",
            Design::Ols {
                goal_mse: 0.0,
                max_neurons: 50,
            },
        ),
    ] {
        let opts = Options::new().design(design);
        g.bench_function(name, |b| b.iter(|| fit(black_box(&ds), &opts).unwrap()));
    }
    g.finish();
}

fn predict(c: &mut Criterion) {
    let mut g = c.benchmark_group("predict_25_points_k100_q2");
    for d in [2usize, 6] {
        let (x, t) = data(100, d, 2, 7);
        let ds = Dataset::new(&x, &t, 100, d, 2).unwrap();
        for standardise in [false, true] {
            let (net, _) = fit(&ds, &Options::new().spread(3.0).standardise(standardise)).unwrap();
            let (pts, _) = data(25, d, 1, 99);
            let mut out = vec![0.0; 25 * 2];
            let id = format!("d{d}{}", if standardise { "_std" } else { "" });
            g.bench_function(BenchmarkId::from_parameter(id), |b| {
                b.iter(|| {
                    for (p, o) in pts.chunks_exact(d).zip(out.chunks_exact_mut(2)) {
                        net.predict(black_box(p), o).unwrap();
                    }
                    black_box(&out);
                })
            });
        }
    }
    g.finish();
}

/// The azimuth training set of trial 0 of the paper reproduction (see tests/data).
fn paper_trial0() -> (Vec<f64>, Vec<f64>, usize) {
    let text = include_str!("../tests/data/paper_trial0_azimuth.csv");
    let (mut x, mut t) = (Vec::new(), Vec::new());
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        x.extend_from_slice(&v[..2]);
        t.extend_from_slice(&v[2..]);
    }
    let n = x.len() / 2;
    (x, t, n)
}

/// calib's grid: spreads relative to the RMS distance of the inputs from their mean.
const CV_SPREADS: [f64; 9] = [0.01, 0.0316, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0];
const CV_LAMBDAS: [f64; 4] = [1e-8, 1e-6, 1e-4, 1e-2];

fn cv_grid(c: &mut Criterion) {
    let mut g = c.benchmark_group("cv_grid_paper_trial0");
    g.sample_size(10);
    let (x, t, n) = paper_trial0();
    let ds = Dataset::new(&x, &t, n, 2, 2).unwrap();
    let mean: Vec<f64> = (0..2)
        .map(|k| (0..n).map(|i| x[i * 2 + k]).sum::<f64>() / n as f64)
        .collect();
    let scale = ((0..n * 2)
        .map(|v| (x[v] - mean[v % 2]).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let spreads: Vec<f64> = CV_SPREADS.iter().map(|s| s * scale).collect();
    let base = Options::new().design(Design::Ridge { lambda: 1e-8 });
    g.bench_function("eigen_select_and_final_fit", |b| {
        b.iter(|| {
            let sel = select_spread_lambda(black_box(&ds), &spreads, &CV_LAMBDAS, &base).unwrap();
            fit(&ds, &sel.options(&base)).unwrap()
        })
    });
    g.bench_function("eigen_select_only", |b| {
        b.iter(|| select_spread_lambda(black_box(&ds), &spreads, &CV_LAMBDAS, &base).unwrap())
    });
    g.bench_function("final_ridge_fit_only", |b| {
        let o = base.spread(spreads[4]);
        b.iter(|| fit(black_box(&ds), &o).unwrap())
    });
    g.bench_function("qr_select_spread_per_lambda_and_final_fit", |b| {
        b.iter(|| {
            let mut best: Option<(f64, f64, f64)> = None;
            for &lambda in &CV_LAMBDAS {
                let o = base.design(Design::Ridge { lambda });
                let sel = select_spread(black_box(&ds), &spreads, CrossValidation::LeaveOneOut, &o)
                    .unwrap();
                let score = sel.scores[sel.best_index].cv_mse;
                if best.is_none_or(|b| score < b.2) {
                    best = Some((sel.best_spread, lambda, score));
                }
            }
            let (s, l, _) = best.unwrap();
            fit(&ds, &base.spread(s).design(Design::Ridge { lambda: l })).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, exact, designs, predict, cv_grid);
criterion_main!(benches);

//! Seeded test data shared by the integration tests.
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rbf::{Dataset, Network, fit_output_layer};

/// `n` points uniform in `[0, scale)^d` and targets `sin(x0) + x1^2 / 4 ...` (q outputs).
pub fn smooth_data(n: usize, d: usize, q: usize, scale: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x: Vec<f64> = (0..n * d).map(|_| scale * rng.random::<f64>()).collect();
    let mut t = Vec::with_capacity(n * q);
    for i in 0..n {
        let p = &x[i * d..(i + 1) * d];
        for o in 0..q {
            let s: f64 = p
                .iter()
                .enumerate()
                .map(|(k, v)| ((o + 1) as f64 * v + k as f64).sin())
                .sum();
            t.push(s + 0.1 * o as f64);
        }
    }
    (x, t)
}

/// A `side x side` grid with spacing `h` in 2-D (well separated points).
pub fn grid(side: usize, h: f64) -> Vec<f64> {
    let mut x = Vec::new();
    for i in 0..side {
        for j in 0..side {
            x.push(i as f64 * h);
            x.push(j as f64 * h);
        }
    }
    x
}

pub fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1.0)
}

/// The azimuth training set of trial 0 of the paper reproduction (inputs `[INC, AZ]` and
/// targets `[INC error, AZ error]`, degrees, row-major): `(inputs, targets, n)`.
pub fn paper_trial0() -> (Vec<f64>, Vec<f64>, usize) {
    let text = include_str!("../data/paper_trial0_azimuth.csv");
    let (mut x, mut t) = (Vec::new(), Vec::new());
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        assert_eq!(v.len(), 4, "{line}");
        x.extend_from_slice(&v[..2]);
        t.extend_from_slice(&v[2..]);
    }
    let n = x.len() / 2;
    (x, t, n)
}

/// The spread grid of calib's cross-validated RBF (relative to the input scale) and its
/// ridge parameters.
pub const CV_SPREADS: [f64; 9] = [0.01, 0.0316, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0];
pub const CV_LAMBDAS: [f64; 4] = [1e-8, 1e-6, 1e-4, 1e-2];

/// RMS distance of row-major inputs (`d` columns) from their mean.
pub fn input_scale(x: &[f64], d: usize) -> f64 {
    let n = x.len() / d;
    let mut s = 0.0;
    for k in 0..d {
        let mean = (0..n).map(|i| x[i * d + k]).sum::<f64>() / n as f64;
        s += (0..n).map(|i| (x[i * d + k] - mean).powi(2)).sum::<f64>() / n as f64;
    }
    s.sqrt()
}

/// Brute force with the hidden layer of `net` fixed: refit only the output layer on the
/// other N - 1 samples (same centres, spread, lambda, z-score) and predict the left-out one.
pub fn brute_force_fixed_hidden(
    data: &Dataset,
    net: &Network,
    spread: f64,
    lambda: f64,
) -> Vec<f64> {
    let (n, d, q) = (data.n_samples, data.n_inputs, data.n_outputs);
    let mut out = Vec::with_capacity(n * q);
    for i in 0..n {
        let keep: Vec<usize> = (0..n).filter(|&j| j != i).collect();
        let xi: Vec<f64> = keep.iter().flat_map(|&j| data.input(j).to_vec()).collect();
        let ti: Vec<f64> = keep.iter().flat_map(|&j| data.target(j).to_vec()).collect();
        let sub = Dataset::new(&xi, &ti, n - 1, d, q).unwrap();
        let refit = fit_output_layer(
            &sub,
            net.centres(),
            spread,
            lambda,
            net.standardisation().cloned(),
        )
        .unwrap();
        let mut y = vec![0.0; q];
        refit.predict(data.input(i), &mut y).unwrap();
        out.extend(data.target(i).iter().zip(&y).map(|(t, f)| t - f));
    }
    out
}

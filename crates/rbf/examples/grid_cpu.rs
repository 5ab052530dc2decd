// CPU-time check of the cross-validated spread / lambda search on one paper trial's azimuth
// set (wall clock is unreliable on a shared machine): the eigendecomposition path
// (`select_spread_lambda`) against `select_spread` once per lambda (the QR path it replaced),
// each followed by the final ridge fit. `cargo run --release -p rbf --example grid_cpu`;
// with the argument `profile` it only loops the eigendecomposition path (for perf).
use rbf::{CrossValidation, Dataset, Design, Options, fit, select_spread, select_spread_lambda};

#[cfg(target_os = "linux")]
fn cpu() -> f64 {
    let mut ru = [0i64; 18];
    unsafe { getrusage(1, ru.as_mut_ptr()) }; // RUSAGE_THREAD = 1
    ru[0] as f64 + ru[1] as f64 * 1e-6
}
#[cfg(target_os = "linux")]
unsafe extern "C" {
    fn getrusage(who: i32, r: *mut i64) -> i32;
}

const CV_SPREADS: [f64; 9] = [0.01, 0.0316, 0.1, 0.316, 1.0, 3.16, 10.0, 31.6, 100.0];
const CV_LAMBDAS: [f64; 4] = [1e-8, 1e-6, 1e-4, 1e-2];

#[cfg(target_os = "linux")]
fn main() {
    let text = include_str!("../tests/data/paper_trial0_azimuth.csv");
    let (mut x, mut t) = (Vec::new(), Vec::new());
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let v: Vec<f64> = line.split(',').map(|s| s.parse().unwrap()).collect();
        x.extend_from_slice(&v[..2]);
        t.extend_from_slice(&v[2..]);
    }
    let n = x.len() / 2;
    let ds = Dataset::new(&x, &t, n, 2, 2).unwrap();
    let mean = [0, 1].map(|k| (0..n).map(|i| x[i * 2 + k]).sum::<f64>() / n as f64);
    let scale = ((0..n * 2)
        .map(|v| (x[v] - mean[v % 2]).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let spreads: Vec<f64> = CV_SPREADS.iter().map(|s| s * scale).collect();
    let base = Options::new().design(Design::Ridge { lambda: 1e-8 });
    if std::env::args().any(|a| a == "profile") {
        for _ in 0..300 {
            std::hint::black_box(select_spread_lambda(&ds, &spreads, &CV_LAMBDAS, &base).unwrap());
        }
        return;
    }
    let time = |name: &str, reps: usize, f: &dyn Fn()| {
        let (c0, w0) = (cpu(), std::time::Instant::now());
        for _ in 0..reps {
            f();
        }
        let (c, w) = (
            (cpu() - c0) / reps as f64,
            w0.elapsed().as_secs_f64() / reps as f64,
        );
        println!(
            "{name}: wall {:.2} ms, main-thread cpu {:.2} ms",
            w * 1e3,
            c * 1e3
        );
    };
    time("eigen path, select + final fit", 30, &|| {
        let sel = select_spread_lambda(&ds, &spreads, &CV_LAMBDAS, &base).unwrap();
        std::hint::black_box(fit(&ds, &sel.options(&base)).unwrap());
    });
    time("eigen path, select only", 30, &|| {
        std::hint::black_box(select_spread_lambda(&ds, &spreads, &CV_LAMBDAS, &base).unwrap());
    });
    time("final ridge fit only", 30, &|| {
        std::hint::black_box(fit(&ds, &base.spread(spreads[4])).unwrap());
    });
    time("QR path (select_spread per lambda) + final fit", 5, &|| {
        let mut best: Option<(f64, f64, f64)> = None;
        for &lambda in &CV_LAMBDAS {
            let o = base.design(Design::Ridge { lambda });
            let sel = select_spread(&ds, &spreads, CrossValidation::LeaveOneOut, &o).unwrap();
            let score = sel.scores[sel.best_index].cv_mse;
            if best.is_none_or(|b| score < b.2) {
                best = Some((sel.best_spread, lambda, score));
            }
        }
        let (s, l, _) = best.unwrap();
        std::hint::black_box(
            fit(&ds, &base.spread(s).design(Design::Ridge { lambda: l })).unwrap(),
        );
    });
}

#[cfg(not(target_os = "linux"))]
fn main() {
    eprintln!("this CPU-time check uses Linux getrusage; run the criterion bench instead");
}

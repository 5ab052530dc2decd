use field::{SensorNoise, Family, NonLinear, Options, loo, nested_loo};
use model::{BodyAxis, Shot};
use nalgebra::Vector3;

fn read(path: &str) -> Vec<Shot> {
    let t = std::fs::read_to_string(path).unwrap();
    t.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
            Shot {
                g: Vector3::new(v[0], v[1], v[2]),
                m: Vector3::new(v[3], v[4], v[5]),
                group: (v[6] >= 0.0).then_some(v[6] as u32),
                temp_c: None,
            }
        })
        .collect()
}

fn main() {
    let fams: Vec<(&str, Vec<Family>)> = vec![
        ("auto", Family::ALL.to_vec()),
        ("odd", vec![Family::Odd]),
        ("gauss", vec![Family::Gaussian]),
        ("quad", vec![Family::Quadratic]),
    ];
    let mut sums = vec![0.0; 2 + fams.len()];
    let est = std::env::var("EST").is_ok();
    let mut base = if est { Options::default().sensor_noise(SensorNoise::Estimated) } else { Options::default() }; if std::env::var("ROB").is_ok() { base = base.loss(field::FitLoss::Cauchy); }
    for d in ["ab", "bh", "ee", "hj", "hj2", "BB", "FG"] {
        let s = read(&format!("data/real_shots/{d}.csv"));
        let lin = loo(&s, BodyAxis::Y, &base).unwrap().accuracy_deg;
        let linx = nested_loo(&s, BodyAxis::Y, &base).unwrap().mean_deg;
        print!("{d:4} lin {lin:.3} linx {linx:.3}");
        sums[0] += lin;
        sums[1] += linx;
        for (k, (name, f)) in fams.iter().enumerate() {
            let o = base.clone()
                .nonlinear(NonLinear::Auto { max_order: 2 })
                .families(f);
            let t = std::time::Instant::now();
            let n = nested_loo(&s, BodyAxis::Y, &o).unwrap();
            let el = t.elapsed().as_secs_f64();
            print!(" | {name} {:.3} ({} nl, {:.2}s)", n.mean_deg, n.nonlinear_folds, el);
            sums[2 + k] += n.mean_deg;
        }
        println!();
    }
    println!("mean {:?}", sums.iter().map(|x| x / 7.0).collect::<Vec<_>>());
}

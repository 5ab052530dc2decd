use field::{NonLinear, Options, calibrate, nested_loo};
use model::{BodyAxis, Shot};
use nalgebra::Vector3;
fn read(path: &str) -> Vec<Shot> {
    let t = std::fs::read_to_string(path).unwrap();
    t.lines().skip(1).filter(|l| !l.trim().is_empty()).map(|l| {
        let v: Vec<f64> = l.split(',').map(|x| x.trim().parse().unwrap()).collect();
        Shot { g: Vector3::new(v[0], v[1], v[2]), m: Vector3::new(v[3], v[4], v[5]), group: (v[6] >= 0.0).then_some(v[6] as u32), temp_c: None }
    }).collect()
}
fn main() {
    let s = read("data/real_shots/hj.csv");
    let o = Options::default().nonlinear(NonLinear::Auto { max_order: 2 });
    let t = std::time::Instant::now();
    for _ in 0..20 { std::hint::black_box(calibrate(&s, BodyAxis::Y, &o).unwrap()); }
    println!("calibrate auto {:.1} ms", t.elapsed().as_secs_f64() * 1e3 / 20.0);
    let t = std::time::Instant::now();
    std::hint::black_box(nested_loo(&s, BodyAxis::Y, &o).unwrap());
    println!("nested {:.3} s", t.elapsed().as_secs_f64());
}

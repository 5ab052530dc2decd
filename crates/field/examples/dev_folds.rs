use field::{Family, NonLinear, Options, nested_loo};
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
    let d = std::env::args().nth(1).unwrap();
    let s = read(&format!("data/real_shots/{d}.csv"));
    for f in [Family::ALL.to_vec(), vec![Family::Gaussian]] {
        let o = Options::default().nonlinear(NonLinear::Auto { max_order: 2 }).families(&f);
        let n = nested_loo(&s, BodyAxis::Y, &o).unwrap();
        for x in &n.per_fold { println!("{:2} {:.3} {}", x.index, x.error_deg, x.chosen); }
        println!("mean {:.3}", n.mean_deg);
    }
}

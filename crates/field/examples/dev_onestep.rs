use field::{Options, calibrate_candidate, loo_of, one_step_loo, terms::candidates, Family};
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
    for d in std::env::args().skip(1) {
        let s = read(&format!("data/real_shots/{d}.csv"));
        for c in candidates(&Family::ALL, 2, BodyAxis::Y) {
            let o = Options::default().loss(field::FitLoss::Cauchy); let cal = calibrate_candidate(&s, BodyAxis::Y, &o, &c).unwrap();
            let e = one_step_loo(&cal, &s, BodyAxis::Y).unwrap();
            let os = e.iter().sum::<f64>() / e.len() as f64;
            let ex = loo_of(&s, &cal, BodyAxis::Y, &o).unwrap();
            println!("{d} {c}: one-step {os:.3} exact {:.3}", ex.accuracy_deg);
        }
    }
}

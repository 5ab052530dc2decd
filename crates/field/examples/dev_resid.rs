use field::{Options, calibrate, loo};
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
    for d in ["ab", "bh", "ee", "hj", "hj2", "BB", "FG"] {
        let s = read(&format!("data/real_shots/{d}.csv"));
        let c = calibrate(&s, BodyAxis::Y, &Options::default()).unwrap();
        let j = c.jacobian();
        let r = &j.residuals;
        let (mut gg, mut mm, mut dd, mut ww) = (vec![], vec![], vec![], vec![]);
        let mut row = 0;
        for sh in &s { gg.push(r[row]); mm.push(r[row+1]); dd.push(r[row+2]); if sh.group.is_some() { ww.extend_from_slice(&r[row+3..row+6]); row += 6 } else { row += 3 } }
        let rms = |v: &Vec<f64>| (v.iter().map(|x| x*x).sum::<f64>()/v.len() as f64).sqrt();
        let l = loo(&s, BodyAxis::Y, &Options::default()).unwrap();
        let e: Vec<String> = l.shots.iter().map(|x| format!("{:.2}", x.error_deg)).collect();
        println!("{d:4} dip {:.1} rms |g| {:.4} |m| {:.4} dip {:.4} dir {:.4}  loo {:.3} [{}]", c.dip_deg, rms(&gg), rms(&mm), rms(&dd), rms(&ww), l.accuracy_deg, e.join(" "));
    }
}

//! The 7 real SAP compasses of `data/real_shots/` (see its README): the linear and the
//! nested `auto` leave-one-out figures, as a regression test.
//!
//! The figures are deterministic for one build. The tolerances allow a change in the order
//! of floating-point operations (a compiler, nalgebra or trr update) to flip the choice of
//! one fold: that moves a device's mean by that fold's change of error over 16, up to about
//! 0.5 / 16 = 0.03 deg, and the mean of the 7 by about 0.005 deg.
use field::{NonLinear, Options, loo, nested_loo};
use model::{BodyAxis, Shot};
use nalgebra::Vector3;

fn read(device: &str) -> Vec<Shot> {
    let path = format!(
        "{}/../../data/real_shots/{device}.csv",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|x| x.trim().parse().expect("a number"))
                .collect();
            Shot {
                g: Vector3::new(v[0], v[1], v[2]),
                m: Vector3::new(v[3], v[4], v[5]),
                group: (v[6] >= 0.0).then_some(v[6] as u32),
                temp_c: None,
            }
        })
        .collect()
}

/// Device, linear LOO, nested `auto` LOO (degrees), as measured when this test was written
/// (results/real_shots/summary.md).
const RECORDED: [(&str, f64, f64); 7] = [
    ("ab", 0.4778, 0.2602),
    ("bh", 0.5077, 0.2305),
    ("ee", 0.3146, 0.3174),
    ("hj", 0.4277, 0.4296),
    ("hj2", 0.3842, 0.3825),
    ("BB", 0.7814, 0.7156),
    ("FG", 0.9888, 0.9179),
];

#[test]
fn real_devices_nested_auto_is_never_much_worse_than_linear() {
    let auto = Options::default().nonlinear(NonLinear::Auto { max_order: 2 });
    let (mut sum_lin, mut sum_auto) = (0.0, 0.0);
    for (d, rec_lin, rec_auto) in RECORDED {
        let shots = read(d);
        let lin = loo(&shots, BodyAxis::Y, &Options::default())
            .unwrap()
            .accuracy_deg;
        let n = nested_loo(&shots, BodyAxis::Y, &auto).unwrap();
        println!(
            "{d}: linear {lin:.4}, nested auto {:.4} ({} folds non-linear)",
            n.mean_deg, n.nonlinear_folds
        );
        // The linear figure: one solve per fold, no choice: tight.
        assert!(
            (lin - rec_lin).abs() < 1e-3,
            "{d}: linear {lin} vs {rec_lin}"
        );
        assert!(
            (n.mean_deg - rec_auto).abs() < 0.03,
            "{d}: auto {} vs {rec_auto}",
            n.mean_deg
        );
        // The criterion: never more than 0.02 deg worse than the linear fit.
        assert!(
            n.mean_deg <= lin + 0.02,
            "{d}: auto {} vs linear {lin}",
            n.mean_deg
        );
        sum_lin += lin;
        sum_auto += n.mean_deg;
    }
    let (ml, ma) = (sum_lin / 7.0, sum_auto / 7.0);
    println!("mean: linear {ml:.4}, nested auto {ma:.4}");
    assert!((ml - 0.5546).abs() < 1e-3);
    assert!((ma - 0.4648).abs() < 0.005, "mean auto {ma}");
}

//! ISCWSA MWD Rev5 example well #1: every source's diagnostic covariance at 1200, 2100,
//! 5100 and 8000 m and the total (NEV and HLA) at every station, against the example
//! workbook (tests/data/README.md). Tolerance: 5e-5 m^2 absolute or 1e-4 relative,
//! whichever is larger.

use survey::{DepthUnit, Site, ToolModel, Trajectory, covariance::six};

fn well() -> (Trajectory, Site) {
    let s = include_str!("data/well1_wellpath.csv");
    let t = Trajectory::from_csv_str(s, "well1_wellpath.csv", DepthUnit::Metre).unwrap();
    (t, Site::iscwsa_well1())
}

fn tol(want: f64) -> f64 {
    (5e-5f64).max(1e-4 * want.abs())
}

/// Worst |got - want| / tolerance over a set of comparisons.
fn worst(pairs: impl Iterator<Item = (String, f64, f64)>) -> (f64, String) {
    let mut w = (0.0, String::new());
    for (what, got, want) in pairs {
        let r = (got - want).abs() / tol(want);
        if r.is_nan() || r > w.0 {
            w = (r, format!("{what}: got {got}, want {want}"));
        }
    }
    w
}

#[test]
fn positions_match_the_wellpath_tvd() {
    let (t, _) = well();
    let p = t.positions();
    for (s, p) in t.stations().iter().zip(&p) {
        let tvd = s.tvd.unwrap();
        assert!(
            (p.pos.z - tvd).abs() < 0.005,
            "{} {} {}",
            s.md,
            p.pos.z,
            tvd
        );
    }
}

#[test]
fn every_source_at_the_validation_depths() {
    let (t, site) = well();
    let cov = survey::position_covariances(&t, &site, &ToolModel::mwd_rev5());
    let rows = include_str!("data/well1_validation.csv");
    let mut pairs = Vec::new();
    let mut diag = Vec::new();
    for line in rows.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let md: f64 = f[0].parse().unwrap();
        let code = if f[1] == "XCLA" { "XCLL" } else { f[1] };
        let want: Vec<f64> = f[2..8].iter().map(|v| v.parse().unwrap()).collect();
        let calc: Vec<f64> = f[8..14].iter().map(|v| v.parse().unwrap()).collect();
        let k = t.stations().iter().position(|s| s.md == md).unwrap();
        let got = if code == "TOTAL" {
            cov.total[k]
        } else {
            cov.sources
                .iter()
                .find(|s| s.code == code)
                .unwrap_or_else(|| panic!("{code}"))
                .nev[k]
        };
        let got = six(&got);
        const N: [&str; 6] = ["nn", "ee", "vv", "ne", "nv", "ev"];
        for i in 0..6 {
            pairs.push((format!("{md} {code} {}", N[i]), got[i], want[i]));
            diag.push((format!("{md} {code} {} (calc)", N[i]), got[i], calc[i]));
        }
    }
    let (w, what) = worst(pairs.into_iter());
    let (wc, whatc) = worst(diag.into_iter());
    println!("worst against the 4-decimal values: {w:.3e} of the tolerance ({what})");
    println!("worst against the full-precision calc: {wc:.3e} of the tolerance ({whatc})");
    assert!(w <= 1.0, "{what}");
    assert!(wc <= 1.0, "{whatc}");
}

#[test]
fn total_at_every_station_nev_and_hla() {
    let (t, site) = well();
    let cov = survey::position_covariances(&t, &site, &ToolModel::mwd_rev5());
    let rows = include_str!("data/well1_totals.csv");
    let mut pairs = Vec::new();
    for (k, line) in rows.lines().skip(1).enumerate() {
        let f: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(f[0], t.stations()[k].md);
        let nev = six(&cov.total[k]);
        let h = cov.hla(k);
        let hla = [
            h[(0, 0)],
            h[(1, 1)],
            h[(2, 2)],
            h[(0, 1)],
            h[(0, 2)],
            h[(1, 2)],
        ];
        const N: [&str; 12] = [
            "nn", "ee", "vv", "ne", "nv", "ev", "hh", "ll", "aa", "hl", "ha", "la",
        ];
        for i in 0..6 {
            pairs.push((format!("{} {}", f[0], N[i]), nev[i], f[1 + i]));
            pairs.push((format!("{} {}", f[0], N[6 + i]), hla[i], f[7 + i]));
        }
    }
    let (w, what) = worst(pairs.into_iter());
    println!("worst total: {w:.3e} of the tolerance ({what})");
    assert!(w <= 1.0, "{what}");
    let s = cov.hla_sigmas(t.len() - 1);
    println!("TD semi-axes {s:?}");
    // the data README quotes them to 2 decimals (10.5848 printed as 10.59)
    assert!(
        (s[0] - 22.66).abs() < 0.01 && (s[1] - 95.26).abs() < 0.01 && (s[2] - 10.59).abs() < 0.01
    );
}

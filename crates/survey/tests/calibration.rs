//! A calibration's covariance as position uncertainty: the sensitivities against the
//! ISCWSA weighting functions, the Rev5 sensor magnitudes as a diagonal covariance against
//! the Rev5 sources on well #1, the eigenvector export, bad input, and a Monte-Carlo
//! resurvey against the first-order covariance.

use model::{Free, Parameterisation, ProbeErrors, SensorErrors};
use nalgebra::{DMatrix, Matrix3};
use survey::calibration::{Sensitivities, Toolface};
use survey::geometry::Geometry;
use survey::weighting::StationTerms;
use survey::{
    Calibration, DepthUnit, Site, ToolModel, Trajectory, Weighting, calibration_covariance,
    covariance::six, eigen_terms, iscwsa_summary,
};

fn well() -> (Trajectory, Site) {
    let s = include_str!("data/well1_wellpath.csv");
    let t = Trajectory::from_csv_str(s, "well1_wellpath.csv", DepthUnit::Metre).unwrap();
    (t, Site::iscwsa_well1())
}

fn tol(want: f64) -> f64 {
    (5e-5f64).max(1e-4 * want.abs())
}

/// A nominal tool: Kg = G I (readings in m/s^2), Km = B I (readings in nT), no offsets,
/// symmetric parameterisation, both sensors; corrected norms 1.
fn nominal(site: &Site, cov: DMatrix<f64>) -> Calibration {
    let probe = ProbeErrors {
        acc: SensorErrors::ideal(site.g),
        mag: SensorErrors::ideal(site.b_nt),
    };
    let p = Parameterisation::Symmetric;
    let mut theta = p.pack(&probe.acc).unwrap();
    theta.extend(p.pack(&probe.mag).unwrap());
    Calibration {
        param: p,
        free: Free::Both,
        theta,
        covariance: cov,
        g_norm: 1.0,
        b_norm: 1.0,
    }
}

fn index(cal: &Calibration, name: &str) -> usize {
    cal.names().iter().position(|n| n == name).unwrap()
}

#[test]
fn z_sensitivities_are_the_iscwsa_weighting_functions() {
    let site = Site::iscwsa_well1();
    let cal = nominal(&site, DMatrix::identity(18, 18));
    let sens = Sensitivities::new(&cal, &site).unwrap();
    let f = Geometry::new(&well().0, &site).field;
    let (mut si, mut sa) = (vec![0.0; 18], vec![0.0; 18]);
    let (g, b) = (site.g, site.b_nt);
    for &(inc, az, tf) in &[
        (5.0, 10.0, 0.0),
        (37.0, 75.0, 123.0),
        (90.0, 200.0, 300.0),
        (130.0, 321.0, 45.0),
    ] {
        let (inc, azm, tf) = (
            f64::to_radians(inc),
            f64::to_radians(az),
            f64::to_radians(tf),
        );
        sens.at(inc, azm, tf, &mut si, &mut sa);
        let (sn, cs) = inc.sin_cos();
        let t = StationTerms {
            md: 0.0,
            tvd: 0.0,
            dmd: 30.0,
            si: sn,
            ci: cs,
            sam: azm.sin(),
            cam: azm.cos(),
            sat: 0.0,
            cat: 1.0,
        };
        // weights: (w_D, w_I, w_A sin I); per unit of the ISCWSA magnitude
        let check = |w: Weighting, k: usize, per_unit: f64| {
            let want = w.weights(&t, &f);
            let (gi, ga) = (si[k] * per_unit, sa[k] * per_unit * sn);
            assert!(
                (gi - want[1]).abs() < 1e-12 * (1.0 + want[1].abs()),
                "{w} inc {gi} {}",
                want[1]
            );
            assert!(
                (ga - want[2]).abs() < 1e-12 * (1.0 + want[2].abs()),
                "{w} az {ga} {}",
                want[2]
            );
        };
        check(Weighting::Abz, index(&cal, "Og_z"), 1.0);
        check(Weighting::Asz, index(&cal, "Kg_zz"), g);
        check(Weighting::Mbz, index(&cal, "Om_z"), 1.0);
        check(Weighting::Msz, index(&cal, "Km_zz"), b);
    }
}

/// The Rev5 sensor magnitudes as a diagonal covariance (cross-axis terms 1e-12 of a
/// scale variance, to keep it positive definite).
fn rev5_diagonal(site: &Site) -> Calibration {
    let mut cal = nominal(site, DMatrix::zeros(18, 18));
    let (g, b) = (site.g, site.b_nt);
    let v = |cal: &Calibration, n: &str| -> f64 {
        match n {
            "Og_x" | "Og_y" | "Og_z" => 0.004f64.powi(2),
            "Kg_xx" | "Kg_yy" | "Kg_zz" => (0.0005 * g).powi(2),
            "Om_x" | "Om_y" | "Om_z" => 70f64.powi(2),
            "Km_xx" | "Km_yy" | "Km_zz" => (0.0016 * b).powi(2),
            n if n.starts_with("Kg") => 1e-12 * (0.0005 * g).powi(2),
            n if n.starts_with("Km") => 1e-12 * (0.0016 * b).powi(2),
            _ => unreachable!("{n} {}", cal.names().len()),
        }
    };
    for (i, n) in cal.names().iter().enumerate() {
        cal.covariance[(i, i)] = v(&cal, n);
    }
    cal
}

#[test]
fn rev5_magnitudes_as_a_diagonal_covariance_reproduce_the_sensor_sources() {
    let (t, site) = well();
    let cal = rev5_diagonal(&site);
    let rev5 = survey::position_covariances(&t, &site, &ToolModel::mwd_rev5());
    let sum = |codes: &[&str], k: usize| -> Matrix3<f64> {
        codes
            .iter()
            .map(|c| rev5.sources.iter().find(|s| s.code == *c).unwrap().nev[k])
            .sum()
    };
    let sensor = [
        "ABXY-TI1S",
        "ABXY-TI2S",
        "ABZ",
        "ASXY-TI1S",
        "ASXY-TI2S",
        "ASXY-TI3S",
        "ASZ",
        "MBXY-TI1S",
        "MBXY-TI2S",
        "MBZ",
        "MSXY-TI1S",
        "MSXY-TI2S",
        "MSXY-TI3S",
        "MSZ",
    ];
    // averaged over a common toolface: all 14 sensor sources
    let avg = calibration_covariance(&t, &site, &cal, &Toolface::Averaged).unwrap();
    // one parameter at a time (the others at 1e-12 of their variance): one source each
    let single = |name: &str| -> survey::PositionCovariances {
        let mut c = cal.clone();
        for i in 0..18 {
            if c.names()[i] != name {
                c.covariance[(i, i)] *= 1e-12;
            }
        }
        calibration_covariance(&t, &site, &c, &Toolface::Averaged).unwrap()
    };
    let z: Vec<(&str, survey::PositionCovariances)> = [
        ("ABZ", "Og_z"),
        ("ASZ", "Kg_zz"),
        ("MBZ", "Om_z"),
        ("MSZ", "Km_zz"),
    ]
    .iter()
    .map(|(c, n)| (*c, single(n)))
    .collect();
    let mut worst = 0.0f64;
    let mut worst_z = 0.0f64;
    for k in 0..t.len() {
        let want = six(&sum(&sensor, k));
        let got = six(&avg.total[k]);
        for i in 0..6 {
            worst = worst.max((got[i] - want[i]).abs() / tol(want[i]));
        }
        for (code, got) in &z {
            let want = six(&sum(&[code], k));
            let got = six(&got.total[k]);
            for i in 0..6 {
                let r = (got[i] - want[i]).abs() / tol(want[i]);
                if r > 1e-2 && std::env::var("Z_DEBUG").is_ok() {
                    println!("{code} k {k} i {i} got {} want {}", got[i], want[i]);
                }
                worst_z = worst_z.max(r);
            }
        }
    }
    println!("sensor sources: worst {worst:.3e} of the tolerance; single z terms {worst_z:.3e}");
    assert!(worst <= 1.0 && worst_z <= 1.0, "{worst} {worst_z}");
}

#[test]
fn eigen_terms_sum_to_the_total_and_toolface_per_station_works() {
    let (t, site) = well();
    let mut cal = rev5_diagonal(&site);
    // correlate the axial offsets (the matched-offset valley of an azimuth fit)
    let (a, b) = (index(&cal, "Og_z"), index(&cal, "Om_z"));
    let c = 0.9 * (cal.covariance[(a, a)] * cal.covariance[(b, b)]).sqrt();
    cal.covariance[(a, b)] = c;
    cal.covariance[(b, a)] = c;
    let tf: Vec<f64> = (0..t.len())
        .map(|k| (k as f64 * 0.7).rem_euclid(std::f64::consts::TAU))
        .collect();
    for toolface in [Toolface::Averaged, Toolface::PerStation(tf)] {
        let tot = calibration_covariance(&t, &site, &cal, &toolface).unwrap();
        let (_, per) = eigen_terms(&t, &site, &cal, &toolface).unwrap();
        for k in 0..t.len() {
            let s: Matrix3<f64> = per.sources.iter().map(|s| s.nev[k]).sum();
            assert!((s - tot.total[k]).amax() <= 1e-9 * (1.0 + tot.total[k].amax()));
            assert!((per.total[k] - tot.total[k]).amax() <= 1e-9 * (1.0 + tot.total[k].amax()));
        }
    }
    let summary = iscwsa_summary(&cal, &site).unwrap();
    let m = |c: &str| summary.source(c).unwrap().magnitude;
    assert!((m("ABZ") - 0.004).abs() < 1e-12 && (m("ABXY-TI1S") - 0.004).abs() < 1e-12);
    assert!((m("ASZ") - 0.0005).abs() < 1e-12 && (m("MBZ") - 70.0).abs() < 1e-9);
    assert!((m("MSXY-TI3S") - 0.0016).abs() < 1e-12);
    // the summary is a loadable tool model
    ToolModel::from_toml_str(&summary.to_toml_string(), "summary.toml").unwrap();
}

#[test]
fn bad_calibrations_are_named_errors() {
    let (t, site) = well();
    let mut cal = rev5_diagonal(&site);
    let i = index(&cal, "Om_y");
    // a zero variance (a gauge fixed by convention) is semi-definite: accepted, and that
    // parameter adds nothing
    cal.covariance[(i, i)] = 0.0;
    let zero = calibration_covariance(&t, &site, &cal, &Toolface::Averaged).unwrap();
    assert!(zero.total.last().unwrap().trace() > 0.0);
    // a negative one is not a covariance
    cal.covariance[(i, i)] = -1.0;
    let e = calibration_covariance(&t, &site, &cal, &Toolface::Averaged)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not positive semi-definite") && e.contains("Om_y"),
        "{e}"
    );
    let mut cal = rev5_diagonal(&site);
    let (a, b) = (index(&cal, "Og_x"), index(&cal, "Og_y"));
    // a correlation above 1: indefinite
    let c = 1.5 * (cal.covariance[(a, a)] * cal.covariance[(b, b)]).sqrt();
    cal.covariance[(a, b)] = c;
    cal.covariance[(b, a)] = c;
    let e = calibration_covariance(&t, &site, &cal, &Toolface::Averaged)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("not positive semi-definite") && e.contains("Og_x") && e.contains("Og_y"),
        "{e}"
    );
    let cal = rev5_diagonal(&site);
    let e =
        Calibration::from_row_major(cal.param, cal.free, cal.theta.clone(), &[1.0; 17], 1.0, 1.0)
            .unwrap_err()
            .to_string();
    assert!(e.contains("17 entries"), "{e}");
    let row_major: Vec<f64> = cal.covariance.transpose().iter().copied().collect();
    let again =
        Calibration::from_row_major(cal.param, cal.free, cal.theta.clone(), &row_major, 1.0, 1.0)
            .unwrap();
    assert_eq!(again, cal);
    let mut cal = rev5_diagonal(&site);
    cal.theta.pop();
    assert!(calibration_covariance(&t, &site, &cal, &Toolface::Averaged).is_err());
    let cal = rev5_diagonal(&site);
    let e = calibration_covariance(&t, &site, &cal, &Toolface::FromTrajectory)
        .unwrap_err()
        .to_string();
    assert!(e.contains("station 1") && e.contains("toolface"), "{e}");
    let e =
        calibration_covariance(&t, &site, &cal, &Toolface::PerStation(vec![0.0; 3])).unwrap_err();
    assert!(e.to_string().contains("3 toolfaces"), "{e}");
}

#[test]
fn monte_carlo_resurvey_matches_the_first_order_covariance() {
    use model::{Attitude, azimuth, inclination};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};
    use survey::Station;

    let (t, site) = well();
    let mut cal = rev5_diagonal(&site);
    // a full-rank, correlated covariance: add cross-axis terms and an Og_z / Om_z correlation
    for (i, n) in cal.names().iter().enumerate() {
        if n.starts_with("Kg_x") && n.len() == 5 && n != "Kg_xx" || n == "Kg_yz" {
            cal.covariance[(i, i)] = (0.0005 * site.g).powi(2);
        }
        if n == "Km_xy" || n == "Km_xz" || n == "Km_yz" {
            cal.covariance[(i, i)] = (0.0016 * site.b_nt).powi(2);
        }
    }
    let (a, b) = (index(&cal, "Og_z"), index(&cal, "Om_z"));
    let c = 0.8 * (cal.covariance[(a, a)] * cal.covariance[(b, b)]).sqrt();
    cal.covariance[(a, b)] = c;
    cal.covariance[(b, a)] = c;
    // a tenth of the Rev5 magnitudes: the test is of the first-order propagation, and
    // second-order terms (the TVD shortening of the vertical section, zero to first
    // order) shrink 100 times faster than the first-order covariance
    cal.covariance *= 0.01;
    let n = t.len();
    let tf: Vec<f64> = (0..n)
        .map(|k| (1.3 * k as f64).rem_euclid(std::f64::consts::TAU))
        .collect();
    let first = calibration_covariance(&t, &site, &cal, &Toolface::PerStation(tf.clone())).unwrap();

    let l = cal.cholesky().unwrap();
    let truth = t.positions();
    let p = cal.param;
    let nominal_acc = p.unpack(&cal.theta[..9]);
    let nominal_mag = p.unpack(&cal.theta[9..]);
    let (ca, cm) = (
        nominal_acc.corrector("Kg").unwrap(),
        nominal_mag.corrector("Km").unwrap(),
    );
    let field = nalgebra::Vector3::new(site.dip.cos(), 0.0, site.dip.sin());
    let mut rng = ChaCha8Rng::seed_from_u64(20260522);
    let samples: usize = std::env::var("MC_SAMPLES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1000);
    // [minimum curvature, balanced tangential]
    let mut sum = [
        vec![Matrix3::<f64>::zeros(); n],
        vec![Matrix3::<f64>::zeros(); n],
    ];
    let mut mean = [
        vec![nalgebra::Vector3::<f64>::zeros(); n],
        vec![nalgebra::Vector3::<f64>::zeros(); n],
    ];
    let bt = |st: &[Station]| -> Vec<nalgebra::Vector3<f64>> {
        let mut r = nalgebra::Vector3::zeros();
        let mut out = vec![r];
        for k in 1..st.len() {
            let t = |s: &Station| survey::mincurve::tangent(s.inc, s.az);
            r += (t(&st[k - 1]) + t(&st[k])) * ((st[k].md - st[k - 1].md) / 2.0);
            out.push(r);
        }
        out
    };
    let truth_bt = bt(t.stations());
    let mut stations = t.stations().to_vec();
    for _ in 0..samples {
        let z: Vec<f64> = (0..18).map(|_| StandardNormal.sample(&mut rng)).collect();
        let d = &l * nalgebra::DVector::from_vec(z);
        let theta: Vec<f64> = cal.theta.iter().zip(d.iter()).map(|(a, b)| a + b).collect();
        let (ta, tm) = (p.unpack(&theta[..9]), p.unpack(&theta[9..]));
        let measure = |s: &Station, tf: f64| -> (f64, f64) {
            let azm = site.magnetic_azimuth(s.az);
            let c = Attitude {
                inc: s.inc,
                az: azm,
                tf,
            }
            .rotation();
            let g = ca.correct(&ta.apply(&(c * nalgebra::Vector3::new(0.0, 0.0, 1.0))));
            let m = cm.correct(&tm.apply(&(c * field)));
            (inclination(&g), azimuth(&g, &m) + site.declination)
        };
        for (k, station) in stations.iter_mut().enumerate() {
            // the surface tie-on: station 0 takes the error of station 1 (the workbook's
            // doubled first leg); here both are vertical at the same azimuth
            let kk = k.max(1);
            let (inc, az) = measure(&t.stations()[kk], tf[kk]);
            station.inc = if k == 0 {
                t.stations()[0].inc + inc - t.stations()[1].inc
            } else {
                inc
            };
            station.az = az;
        }
        let got = survey::mincurve::positions_from(&stations, nalgebra::Vector3::zeros());
        let got_bt = bt(&stations);
        for k in 0..n {
            for (m, e) in [got[k].pos - truth[k].pos, got_bt[k] - truth_bt[k]]
                .into_iter()
                .enumerate()
            {
                sum[m][k] += e * e.transpose();
                mean[m][k] += e;
            }
        }
    }
    let ns = samples as f64;
    // the well's largest dogleg per leg: 2 deg / 30 m
    let beta = 2f64.to_radians();
    let mut worst = [0.0f64; 2];
    for (m, w) in worst.iter_mut().enumerate() {
        for k in 1..n {
            // centred: the second-order TVD shortening has a mean, not a first-order variance
            let mu = mean[m][k] / ns;
            let s = sum[m][k] / ns - mu * mu.transpose();
            let f = first.total[k];
            for i in 0..3 {
                for j in i..3 {
                    // standard error of a sample covariance entry (Gaussian); the sample's
                    // own variances where second-order terms exceed the first-order ones
                    // (the TVD of the vertical section: zero to first order)
                    let (vi, vj) = (f[(i, i)].max(s[(i, i)]), f[(j, j)].max(s[(j, j)]));
                    let se = ((vi * vj + f[(i, j)] * f[(i, j)]) / ns).sqrt();
                    // floors: second-order terms (angle errors ~1e-4 rad square to ~1e-8:
                    // 1e-5 of the trace is far above them); for minimum curvature also the
                    // first-order terms the balanced-tangential derivative of SPE 67616
                    // leaves out, through the ratio factor: dMD t (beta / 6) d beta, at
                    // most beta / 3 of the trace in a covariance entry
                    let floor = if m == 0 { beta / 3.0 } else { 1e-5 } * f.trace();
                    let r = (s[(i, j)] - f[(i, j)]).abs() / (se + floor);
                    if r > *w && std::env::var("MC_DEBUG").is_ok() {
                        println!(
                            "{m} k {k} ({i},{j}) sample {} first {} r {r}",
                            s[(i, j)],
                            f[(i, j)]
                        );
                    }
                    *w = w.max(r);
                }
            }
        }
    }
    println!(
        "Monte Carlo: worst |sample - first order| = {:.2} (minimum curvature), {:.2} (balanced tangential) standard errors",
        worst[0], worst[1]
    );
    assert!(worst[0] < 5.0 && worst[1] < 5.0, "{worst:?}");
}

#[test]
fn what_the_iscwsa_summary_loses() {
    let (t, site) = well();
    let base = rev5_diagonal(&site);
    // (1) the diagonal Rev5 set: the summary is the Rev5 sensor set itself
    // (2) + an Og_z / Om_z correlation of +-0.9 and (3) cross-axis terms
    let mut cases = vec![("diagonal Rev5", base.clone())];
    for rho in [0.9, -0.9] {
        let mut c = base.clone();
        let (a, b) = (index(&c, "Og_z"), index(&c, "Om_z"));
        let v = rho * (c.covariance[(a, a)] * c.covariance[(b, b)]).sqrt();
        c.covariance[(a, b)] = v;
        c.covariance[(b, a)] = v;
        cases.push((
            if rho > 0.0 {
                "Og_z/Om_z +0.9"
            } else {
                "Og_z/Om_z -0.9"
            },
            c,
        ));
    }
    let mut c = base.clone();
    for n in ["Kg_xy", "Kg_xz", "Kg_yz"] {
        let i = index(&c, n);
        c.covariance[(i, i)] = (0.0005 * site.g).powi(2);
    }
    for n in ["Km_xy", "Km_xz", "Km_yz"] {
        let i = index(&c, n);
        c.covariance[(i, i)] = (0.0016 * site.b_nt).powi(2);
    }
    cases.push(("cross-axis terms", c));
    let k = t.len() - 1;
    for (name, cal) in cases {
        let exact = calibration_covariance(&t, &site, &cal, &Toolface::Averaged).unwrap();
        let summary = iscwsa_summary(&cal, &site).unwrap();
        let approx = survey::position_covariances(&t, &site, &summary);
        let (e, a) = (exact.hla_sigmas(k), approx.hla_sigmas(k));
        println!(
            "{name}: TD 1-sigma H/L/A exact {:.3} / {:.3} / {:.3} m, summary {:.3} / {:.3} / {:.3} m",
            e[0], e[1], e[2], a[0], a[1], a[2]
        );
        if name == "diagonal Rev5" {
            // the summary of the diagonal Rev5 set is the Rev5 sensor set (XYM from the
            // 1e-12 cross terms is negligible)
            for i in 0..3 {
                assert!((e[i] - a[i]).abs() < 1e-4 * e[i], "{e:?} {a:?}");
            }
        }
    }
}

/// The sensitivities against central differences of the measured angles (the true sensor
/// perturbed, the reading corrected with the calibration), every parameterisation and set
/// of free sensors, at a non-ideal nominal calibration.
#[test]
fn sensitivities_match_central_differences() {
    use model::{Attitude, azimuth, inclination, wrap_pi};
    let site = Site::iscwsa_well1();
    let acc = SensorErrors::new(
        Matrix3::new(9.81, 0.03, -0.01, 0.03, 9.79, 0.02, -0.01, 0.02, 9.80),
        nalgebra::Vector3::new(0.01, -0.005, 0.002),
    );
    let mag = SensorErrors::new(
        Matrix3::new(
            0.65, 0.002, 0.001, 0.002, 0.648, -0.002, 0.001, -0.002, 0.655,
        ),
        nalgebra::Vector3::new(0.15, 0.08, 0.03),
    );
    let field = nalgebra::Vector3::new(site.dip.cos(), 0.0, site.dip.sin());
    for param in Parameterisation::ALL {
        for free in [Free::Acc, Free::Mag, Free::Both] {
            let mut theta = Vec::new();
            if free != Free::Mag {
                theta.extend(param.pack(&acc).unwrap());
            }
            if free != Free::Acc {
                theta.extend(param.pack(&mag).unwrap());
            }
            let p = theta.len();
            let cal = Calibration {
                param,
                free,
                theta: theta.clone(),
                covariance: DMatrix::identity(p, p),
                g_norm: 1.0,
                b_norm: 1.0,
            };
            let sens = Sensitivities::new(&cal, &site).unwrap();
            let ns = param.n_sensor();
            let sensors = |th: &[f64]| -> (SensorErrors, SensorErrors) {
                match free {
                    Free::Acc => (param.unpack(&th[..ns]), mag),
                    Free::Mag => (acc, param.unpack(&th[..ns])),
                    Free::Both => (param.unpack(&th[..ns]), param.unpack(&th[ns..])),
                }
            };
            let (a0, m0) = sensors(&theta);
            let (ca, cm) = (a0.corrector("Kg").unwrap(), m0.corrector("Km").unwrap());
            for &(inc, az, tf) in &[
                (20.0, 30.0, 10.0),
                (75.0, 200.0, 250.0),
                (120.0, 300.0, 90.0),
            ] {
                let att = Attitude::from_degrees(inc, az, tf);
                let c = att.rotation();
                let angles = |th: &[f64]| -> (f64, f64) {
                    let (ta, tm) = sensors(th);
                    let g = ca.correct(&ta.apply(&(c * nalgebra::Vector3::new(0.0, 0.0, 1.0))));
                    let m = cm.correct(&tm.apply(&(c * field)));
                    (inclination(&g), azimuth(&g, &m))
                };
                let (mut si, mut sa) = (vec![0.0; p], vec![0.0; p]);
                sens.at(att.inc, att.az, att.tf, &mut si, &mut sa);
                for j in 0..p {
                    let h = 1e-6 * theta[j].abs().max(1e-2);
                    let (mut up, mut dn) = (theta.clone(), theta.clone());
                    up[j] += h;
                    dn[j] -= h;
                    let ((iu, au), (id, ad)) = (angles(&up), angles(&dn));
                    let (fi, fa) = ((iu - id) / (2.0 * h), wrap_pi(au - ad) / (2.0 * h));
                    let scale = fi
                        .abs()
                        .max(fa.abs())
                        .max(si[j].abs())
                        .max(sa[j].abs())
                        .max(1e-3);
                    assert!(
                        (fi - si[j]).abs() < 1e-5 * scale,
                        "{param} {free:?} {j} inc {fi} {}",
                        si[j]
                    );
                    assert!(
                        (fa - sa[j]).abs() < 1e-5 * scale,
                        "{param} {free:?} {j} az {fa} {}",
                        sa[j]
                    );
                }
            }
        }
    }
}

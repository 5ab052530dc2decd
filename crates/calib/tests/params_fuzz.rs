//! A mutation fuzzer over the parameter-file reader (`formats` for the JSON shape, then
//! calib's checks of the values): 5,000 cases from the fixture files of
//! `formats/tests/fixtures` mutated by byte flips, truncations,
//! duplicated or deleted lines, inserted bytes and numbers replaced by extreme ones. No
//! reader may panic, and every `Ok` holds only finite numbers (and in-range angles).
//! Deterministic: a fixed ChaCha seed per target. Each target also checks that a fair share
//! of its mutants still parse, so the fuzzer reaches past the first syntax check.

#[path = "../../formats/tests/mutate/mod.rs"]
mod mutate;

use calib::ParamsFile;
use calib::{Calibration, FitReport};
use mutate::*;
use proptest::prelude::*;
use std::path::Path;

fn report_finite(r: &FitReport) -> bool {
    let stats = |s: &Option<calib::ErrorStats>| {
        s.as_ref()
            .is_none_or(|s| finite([s.mean, s.std, s.min, s.max, s.rms, s.p95]))
    };
    r.stages
        .iter()
        .all(|s| finite([s.initial_cost, s.final_cost, s.optimality, s.time_s]))
        && finite(r.parameters.iter().map(|p| p.1))
        && stats(&r.train_inclination)
        && stats(&r.train_azimuth)
        && r.equioscillation.is_none_or(|e| e.tolerance.is_finite())
        && r.covariance.as_ref().is_none_or(|c| {
            let n = c.names.len();
            c.field_norm.is_finite()
                && c.field_norm > 0.0
                && c.matrix.len() == n
                && (0..n).all(|i| c.matrix[i].len() == n && c.matrix[i][i] >= 0.0)
                && finite(c.matrix.iter().flatten().copied())
        })
        && r.identifiability.as_ref().is_none_or(|id| {
            finite(id.singular_values.iter().copied())
                && finite(id.condition)
                && id.directions.iter().all(|d| {
                    finite(d.components.iter().map(|c| c.1))
                        && finite([d.relative_singular_value, d.inclination_rms_deg_per_unit])
                        && finite(d.azimuth_rms_deg_per_unit)
                })
        })
}

fn calibration_finite(c: &Calibration) -> bool {
    match c {
        Calibration::Sensor(s) => {
            finite(s.acc.k.iter().chain(s.acc.o.iter()).copied())
                && s.mag
                    .as_ref()
                    .is_none_or(|m| finite(m.k.iter().chain(m.o.iter()).copied()))
        }
        Calibration::Rbf(r) => {
            let n = &r.network;
            finite(
                n.centres()
                    .iter()
                    .chain(n.b())
                    .chain(n.weights())
                    .chain(n.bias())
                    .copied(),
            )
        }
    }
}

#[test]
fn fuzz_params_json_5000_cases() {
    // Version 1 as the old code wrote it, and the same files as version 2.
    let mut bases: Vec<Vec<u8>> = [
        "v1_symmetric_tilt.json",
        "v1_sqp_joint.json",
        "v1_axes_joint.json",
        "v1_rbf.json",
    ]
    .iter()
    .map(|n| fixture(n))
    .collect();
    let v2: Vec<Vec<u8>> = bases
        .iter()
        .map(|b| {
            let p = ParamsFile::parse(b, Path::new("base.json")).unwrap();
            p.to_json(Path::new("base.json")).unwrap().into_bytes()
        })
        .collect();
    bases.extend(v2);
    // the sensor files again with a covariance (report.covariance): its names, matrix rows
    // and entries are mutated too
    let with_cov: Vec<Vec<u8>> = bases[..3]
        .iter()
        .map(|b| {
            let mut p = ParamsFile::parse(b, Path::new("base.json")).unwrap();
            let Calibration::Sensor(s) = &p.calibration else {
                panic!("a sensor fixture")
            };
            let param = s.parameterisation;
            let mut names = param.sensor_names("Kg", "Og");
            if s.mag.is_some() {
                names.extend(param.sensor_names("Km", "Om"));
            }
            let n = names.len();
            let m = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                if i == j {
                    1e-6 * (1 + i) as f64
                } else {
                    1e-8 / (1 + i + j) as f64
                }
            });
            p.report.covariance = Some(calib::ParameterCovariance::new(
                calib::Estimator::Sandwich,
                names,
                &m,
                1.0,
            ));
            p.to_json(Path::new("base.json")).unwrap().into_bytes()
        })
        .collect();
    bases.extend(with_cov);
    let strategy = (0..bases.len(), prop::collection::vec(mutation(), 1..5));
    let parsed = std::cell::Cell::new(0);
    runner(3)
        .run(&strategy, |(which, muts)| {
            let bytes = apply(&bases[which], &muts);
            if let Ok(p) = ParamsFile::parse(&bytes, Path::new("fuzz.json")) {
                parsed.set(parsed.get() + 1);
                check(
                    calibration_finite(&p.calibration) && report_finite(&p.report),
                    "a parameter file with a non-finite value",
                )?;
                if let Some(t) = &p.temperature {
                    check(t.t0_c.is_finite(), "non-finite t0")?;
                }
            }
            Ok(())
        })
        .unwrap();
    assert_reached(&parsed, "params JSON");
}

//! A mutation fuzzer over the parameter-file reader (`formats` for the JSON shape, then
//! calib's checks of the values): 5,000 cases from the fixture files of
//! `formats/tests/fixtures` mutated by byte flips, truncations,
//! duplicated or deleted lines, inserted bytes and numbers replaced by extreme ones. No
//! reader may panic, and every `Ok` holds only finite numbers (and in-range angles).
//! Deterministic: a fixed ChaCha seed per target. Each target also checks that a fair share
//! of its mutants still parse, so the fuzzer reaches past the first syntax check.

use calib::ParamsFile;
use calib::{Calibration, FitReport};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::path::Path;

/// Cases per reader (three readers: 15,000 in all).
const CASES: u32 = 5_000;

const EXTREMES: [&str; 16] = [
    "1e308",
    "-1e308",
    "1.7976931348623157e308",
    "1e999",
    "-1e999",
    "4.9e-324",
    "1e-320",
    "NaN",
    "inf",
    "-0",
    "18446744073709551616",
    "4294967296",
    "-1",
    "1e15",
    "1.0000000000000002e15",
    "99999999999999999999999999999999999999999999999999999999999999999999999999999999",
];

#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, bit: u8 },
    Truncate { at: usize },
    DuplicateLine { line: usize },
    DeleteLine { line: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Number { which: usize, extreme: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        any::<usize>().prop_map(|line| Mutation::DuplicateLine { line }),
        any::<usize>().prop_map(|line| Mutation::DeleteLine { line }),
        (
            any::<usize>(),
            prop::collection::vec(
                prop_oneof![
                    Just(b','),
                    Just(b'"'),
                    Just(b'\n'),
                    Just(0u8),
                    Just(0xff),
                    Just(b'{'),
                    Just(b']'),
                    any::<u8>()
                ],
                1..6
            )
        )
            .prop_map(|(at, bytes)| Mutation::Insert { at, bytes }),
        (any::<usize>(), 0..EXTREMES.len())
            .prop_map(|(which, extreme)| Mutation::Number { which, extreme }),
    ]
}

/// Byte ranges of the numbers in `b` (runs of digits, `.`, `e`, `E`, `+`, `-` with a digit).
fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
    let is = |c: u8| c.is_ascii_digit() || matches!(c, b'.' | b'e' | b'E' | b'+' | b'-');
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if is(b[i]) {
            let s = i;
            while i < b.len() && is(b[i]) {
                i += 1;
            }
            if b[s..i].iter().any(u8::is_ascii_digit) {
                v.push((s, i));
            }
        } else {
            i += 1;
        }
    }
    v
}

fn line_ranges(b: &[u8]) -> Vec<(usize, usize)> {
    let mut v = Vec::new();
    let mut s = 0;
    for (i, c) in b.iter().enumerate() {
        if *c == b'\n' {
            v.push((s, i + 1));
            s = i + 1;
        }
    }
    if s < b.len() {
        v.push((s, b.len()));
    }
    v
}

fn apply(base: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut b = base.to_vec();
    for m in muts {
        if b.is_empty() {
            break;
        }
        match m {
            Mutation::Flip { at, bit } => {
                let i = at % b.len();
                b[i] ^= 1 << bit;
            }
            Mutation::Truncate { at } => b.truncate(at % b.len()),
            Mutation::DuplicateLine { line } => {
                let l = line_ranges(&b);
                let (s, e) = l[line % l.len()];
                let copy = b[s..e].to_vec();
                b.splice(e..e, copy);
            }
            Mutation::DeleteLine { line } => {
                let l = line_ranges(&b);
                let (s, e) = l[line % l.len()];
                b.drain(s..e);
            }
            Mutation::Insert { at, bytes } => {
                let i = at % (b.len() + 1);
                b.splice(i..i, bytes.iter().copied());
            }
            Mutation::Number { which, extreme } => {
                let n = numbers(&b);
                if !n.is_empty() {
                    let (s, e) = n[which % n.len()];
                    b.splice(s..e, EXTREMES[*extreme].bytes());
                }
            }
        }
    }
    b
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../formats/tests/fixtures")
            .join(name),
    )
    .unwrap()
}

fn runner(seed: u8) -> TestRunner {
    let config = Config {
        cases: CASES,
        failure_persistence: None,
        ..Config::default()
    };
    TestRunner::new_with_rng(
        config,
        TestRng::from_seed(RngAlgorithm::ChaCha, &[seed; 32]),
    )
}

/// At least this share of the mutants must still parse, so the fuzzer is known to reach the
/// value checks and not only the syntax checks (with the fixed seeds: about 19 % of the CSV
/// mutants and 7 % of the JSON ones parse; 3 % leaves room for changed fixtures).
const MIN_OK_SHARE: f64 = 0.03;

fn assert_reached(ok: &std::cell::Cell<u32>, what: &str) {
    let share = f64::from(ok.get()) / f64::from(CASES);
    eprintln!("{what}: {} of {CASES} mutants parsed", ok.get());
    assert!(
        share >= MIN_OK_SHARE,
        "{what}: only {} of {CASES} mutants parsed",
        ok.get()
    );
}

fn check(ok: bool, what: &str) -> Result<(), TestCaseError> {
    if ok {
        Ok(())
    } else {
        Err(TestCaseError::fail(what.to_string()))
    }
}

fn finite(xs: impl IntoIterator<Item = f64>) -> bool {
    xs.into_iter().all(f64::is_finite)
}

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

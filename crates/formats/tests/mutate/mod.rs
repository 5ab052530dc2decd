//! The mutation machinery of the readers' fuzzers (formats' CSV readers, calib's
//! parameter-file reader): real files mutated by byte flips, truncations, duplicated or
//! deleted lines, inserted bytes and numbers replaced by extreme ones, on a fixed ChaCha
//! seed per target. Included by `formats/tests/fuzz.rs` and, by path,
//! `calib/tests/params_fuzz.rs` and `harness/tests/field_fuzz.rs`.
#![allow(dead_code)]

use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestCaseError, TestRng, TestRunner};
use std::path::Path;

/// Cases per reader.
pub const CASES: u32 = 5_000;

pub const EXTREMES: [&str; 16] = [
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
pub enum Mutation {
    Flip { at: usize, bit: u8 },
    Truncate { at: usize },
    DuplicateLine { line: usize },
    DeleteLine { line: usize },
    Insert { at: usize, bytes: Vec<u8> },
    Number { which: usize, extreme: usize },
}

pub fn mutation() -> impl Strategy<Value = Mutation> {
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
pub fn numbers(b: &[u8]) -> Vec<(usize, usize)> {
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

pub fn line_ranges(b: &[u8]) -> Vec<(usize, usize)> {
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

pub fn apply(base: &[u8], muts: &[Mutation]) -> Vec<u8> {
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

pub fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../formats/tests/fixtures")
            .join(name),
    )
    .unwrap()
}

pub fn runner(seed: u8) -> TestRunner {
    runner_of(seed, CASES)
}

/// [`runner`] with `cases` cases (for targets whose every case runs a calibration).
pub fn runner_of(seed: u8, cases: u32) -> TestRunner {
    let config = Config {
        cases,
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
pub const MIN_OK_SHARE: f64 = 0.03;

pub fn assert_reached(ok: &std::cell::Cell<u32>, what: &str) {
    assert_reached_of(ok, CASES, what);
}

/// [`assert_reached`] of a target of `cases` cases.
pub fn assert_reached_of(ok: &std::cell::Cell<u32>, cases: u32, what: &str) {
    let share = f64::from(ok.get()) / f64::from(cases);
    eprintln!("{what}: {} of {cases} mutants parsed", ok.get());
    assert!(
        share >= MIN_OK_SHARE,
        "{what}: only {} of {cases} mutants parsed",
        ok.get()
    );
}

pub fn check(ok: bool, what: &str) -> Result<(), TestCaseError> {
    if ok {
        Ok(())
    } else {
        Err(TestCaseError::fail(what.to_string()))
    }
}

pub fn finite(xs: impl IntoIterator<Item = f64>) -> bool {
    xs.into_iter().all(f64::is_finite)
}

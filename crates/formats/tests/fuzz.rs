//! A mutation fuzzer over the CSV readers: 10,000 cases in all (5,000 each for stand CSV
//! and shots CSV; the parameter JSON's, which needs the calibration types, is in
//! `calib/tests/params_fuzz.rs`), from real files mutated by byte flips, truncations,
//! duplicated or deleted lines, inserted bytes and numbers replaced by extreme ones. No
//! reader may panic, and every `Ok` holds only finite numbers (and in-range angles).
//! Deterministic: a fixed ChaCha seed per target. Each target also checks that a fair share
//! of its mutants still parse, so the fuzzer reaches past the first syntax check.

mod mutate;

use formats::{shots, stand};
use mutate::*;
use proptest::prelude::*;
use std::path::Path;

#[test]
fn fuzz_stand_csv_5000_cases() {
    let base = fixture("stand.csv");
    let strategy = prop::collection::vec(mutation(), 1..5);
    let parsed = std::cell::Cell::new(0);
    runner(1)
        .run(&strategy, |muts| {
            let bytes = apply(&base, &muts);
            if let Ok(rows) = stand::parse(&bytes, Path::new("fuzz.csv")) {
                parsed.set(parsed.get() + 1);
                for r in &rows {
                    check(
                        finite(r.g.iter().chain(r.m.iter()).copied())
                            && finite(r.temp_c)
                            && finite(r.tf_deg)
                            && (0.0..=180.0).contains(&r.inc_deg)
                            && (0.0..360.0).contains(&r.az_deg)
                            && r.tf_deg.is_none_or(|t| (0.0..360.0).contains(&t)),
                        "a row with a non-finite or out-of-range value",
                    )?;
                }
            }
            Ok(())
        })
        .unwrap();
    assert_reached(&parsed, "stand CSV");
}

#[test]
fn fuzz_shots_csv_5000_cases() {
    let base = fixture("shots.csv");
    let strategy = prop::collection::vec(mutation(), 1..5);
    let parsed = std::cell::Cell::new(0);
    runner(2)
        .run(&strategy, |muts| {
            let bytes = apply(&base, &muts);
            if let Ok(shots) = shots::parse(&bytes, Path::new("fuzz.csv")) {
                parsed.set(parsed.get() + 1);
                for s in &shots {
                    check(
                        finite(s.g.iter().chain(s.m.iter()).copied()) && finite(s.temp_c),
                        "a shot with a non-finite value",
                    )?;
                }
            }
            Ok(())
        })
        .unwrap();
    assert_reached(&parsed, "shots CSV");
}

//! A mutation fuzzer over the field path's inputs, with the machinery of the readers'
//! fuzzers (`formats/tests/mutate`): field parameter files (`incal-field/1`, 5,000 cases,
//! then the angles of real shots by each file that reads), shots files through the field
//! calibration itself (400 cases: each one a calibration) and field experiment files
//! (5,000 cases of `experiments/field.toml` turned into a plan). Nothing may panic; every
//! rejection names the file (and its line and column, or its key); every `Ok` holds finite
//! numbers within the limits. Deterministic: a fixed ChaCha seed per target.

#[path = "../../formats/tests/mutate/mod.rs"]
mod mutate;

use calib::field_file::FieldPointer;
use formats::{field_params, shots};
use harness::Plan;
use mutate::*;
use proptest::prelude::*;
use std::path::Path;

fn field_shots() -> Vec<model::Shot> {
    shots::parse(&fixture("field_shots.csv"), Path::new("field_shots.csv")).unwrap()
}

#[test]
fn fuzz_field_params_json_5000_cases() {
    let base = fixture("field.json");
    let shots = field_shots();
    let strategy = prop::collection::vec(mutation(), 1..5);
    let parsed = std::cell::Cell::new(0);
    runner(4)
        .run(&strategy, |muts| {
            let bytes = apply(&base, &muts);
            match field_params::parse(&bytes, Path::new("fuzz.json")) {
                Err(e) => {
                    let m = e.to_string();
                    check(
                        m.starts_with("fuzz.json: ")
                            && (m.contains("line ") || m.contains("at `") || m.contains("byte ")),
                        &format!("an error without the file and its place or key: {m}"),
                    )?;
                }
                Ok(doc) => {
                    parsed.set(parsed.get() + 1);
                    let p = FieldPointer::new(&doc);
                    check(p.is_ok(), "a file that reads but makes no pointer")?;
                    let p = p.unwrap();
                    for (i, s) in shots.iter().enumerate() {
                        // an error (a row the file cannot correct) is fine; NaN is not
                        if let Ok(a) = p.pointing(i, s) {
                            check(
                                finite([a.inc_deg, a.az_deg, a.tf_deg]),
                                "a non-finite angle",
                            )?;
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    assert_reached(&parsed, "field params JSON");
}

/// Each case calibrates (a few milliseconds optimised): 400 keep the target near a few
/// seconds.
const SHOTS_CASES: u32 = 400;

#[test]
fn fuzz_shots_through_the_field_calibration_400_cases() {
    let base = fixture("field_shots.csv");
    let strategy = prop::collection::vec(mutation(), 1..4);
    let parsed = std::cell::Cell::new(0);
    runner_of(5, SHOTS_CASES)
        .run(&strategy, |muts| {
            let bytes = apply(&base, &muts);
            let Ok(s) = shots::parse(&bytes, Path::new("fuzz.csv")) else {
                return Ok(());
            };
            parsed.set(parsed.get() + 1);
            let opts = field::Options::default();
            match field::calibrate(&s, model::BodyAxis::Z, &opts) {
                Err(e) => check(!e.to_string().is_empty(), "an empty error")?,
                Ok(cal) => {
                    check(
                        finite(cal.acc.k.iter().chain(cal.mag.k.iter()).copied())
                            && finite(cal.acc.o.iter().chain(cal.mag.o.iter()).copied())
                            && cal.dip_deg.is_finite(),
                        "a calibration with a non-finite value",
                    )?;
                    // its file is written or refused naming a key, never with a NaN
                    match calib::field_file::document(&cal, &s, false) {
                        Ok(doc) => {
                            if let Err(e) = field_params::to_json(&doc, Path::new("out.json")) {
                                check(
                                    e.to_string().contains("at `"),
                                    &format!("an unwritable file without its key: {e}"),
                                )?;
                            }
                        }
                        Err(e) => check(!e.to_string().is_empty(), "an empty error")?,
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    assert_reached_of(&parsed, SHOTS_CASES, "shots CSV (field calibration)");
}

#[test]
fn fuzz_field_experiments_5000_cases() {
    let base =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../experiments/field.toml"))
            .unwrap();
    let strategy = prop::collection::vec(mutation(), 1..4);
    let parsed = std::cell::Cell::new(0);
    runner(6)
        .run(&strategy, |muts| {
            let bytes = apply(&base, &muts);
            let Ok(text) = std::str::from_utf8(&bytes) else {
                return Ok(());
            };
            match Plan::from_toml(text, "fuzz.toml") {
                Err(e) => {
                    let m = e.to_string();
                    check(
                        m.contains("fuzz.toml"),
                        &format!("an error without the file: {m}"),
                    )?;
                }
                Ok(plan) => {
                    parsed.set(parsed.get() + 1);
                    check(
                        plan.trials <= harness::plan::MAX_TRIALS,
                        "trials over the limit",
                    )?;
                    for c in &plan.cells {
                        let sc = &c.scenario;
                        check(
                            sc.train_positions <= harness::plan::MAX_POSITIONS
                                && sc.test_positions <= harness::plan::MAX_POSITIONS
                                && finite([sc.dip_deg, sc.b, sc.noise.sigma_g, sc.noise.sigma_m]),
                            "a cell over the limits or with a non-finite value",
                        )?;
                        if let Some(p) = c.shots.as_ref().or(plan.shots().map(|s| &s.pattern)) {
                            check(
                                p.len() <= harness::plan::MAX_POSITIONS,
                                "a shots layout over the limit",
                            )?;
                        }
                    }
                }
            }
            Ok(())
        })
        .unwrap();
    assert_reached(&parsed, "field experiments");
}

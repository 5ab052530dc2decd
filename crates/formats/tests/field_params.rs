//! Field parameter files (`incal-field/1`): the fixture reads and writes back byte for
//! byte; each value that makes no calibration is an error naming its key.

use formats::field_params::{self, FieldDocument};
use std::path::Path;

fn fixture() -> (String, &'static Path) {
    let p = Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/field.json"
    ));
    (std::fs::read_to_string(p).unwrap(), p)
}

#[test]
fn the_fixture_reads_and_writes_back_byte_for_byte() {
    let (text, p) = fixture();
    let doc = field_params::parse(text.as_bytes(), p).unwrap();
    assert_eq!(field_params::to_json(&doc, p).unwrap(), text);
    assert_eq!(field_params::load(p).unwrap(), doc);
}

fn err_of(doc: &FieldDocument) -> String {
    let e = field_params::to_json(doc, Path::new("out.json")).unwrap_err();
    e.to_string()
}

/// The writer refuses what the reader would: a document in memory is checked as a file.
#[test]
fn the_writer_refuses_values_the_reader_would() {
    let (text, p) = fixture();
    let good = field_params::parse(text.as_bytes(), p).unwrap();
    type Mutate = Box<dyn Fn(&mut FieldDocument)>;
    let cases: Vec<(Mutate, &str)> = vec![
        (
            Box::new(|d| d.acc.k_row_major[8] = 1e-17),
            "acc.k_row_major",
        ),
        (
            Box::new(|d| d.mag.k_row_major[0] = f64::NAN),
            "mag.k_row_major[0]",
        ),
        (Box::new(|d| d.acc.o[2] = 1e308), "acc.o[2]"),
        (Box::new(|d| d.dip_deg = 90.5), "dip_deg"),
        (Box::new(|d| d.dip_deg = f64::NAN), "dip_deg"),
        (
            Box::new(|d| d.pointing_axis = [0.0, 0.0, 2.0]),
            "pointing_axis",
        ),
        (Box::new(|d| d.axis = "q".into()), "axis"),
        (
            Box::new(|d| d.axis_misalignment_deg = -1.0),
            "axis_misalignment_deg",
        ),
        (
            Box::new(|d| d.mag.nonlinear = vec![[0.1; 3]]),
            "mag.nonlinear",
        ),
    ];
    for (mutate, key) in cases {
        let mut d = good.clone();
        mutate(&mut d);
        let e = err_of(&d);
        assert!(
            e.starts_with(&format!(
                "out.json: cannot write a parameter file that would not read back: at `{key}`"
            )),
            "{key}: {e}"
        );
    }
}

/// A stand parameter file, or no JSON at all, is told apart from a damaged field file.
#[test]
fn other_files_are_named_for_what_they_are() {
    let p = Path::new("p.json");
    let e = field_params::parse(b"{\"format\": \"incal-params/2\"}", p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("is a stand parameter file"), "{e}");
    let e = field_params::parse(b"{\"axis\": \"z\"}", p)
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("p.json: at `format`: missing"), "{e}");
    let e = field_params::parse(b"[1, 2", p).unwrap_err().to_string();
    assert!(
        e.starts_with("p.json: line 1, column 5: not valid JSON"),
        "{e}"
    );
    let (text, _) = fixture();
    let bad = text.replacen("\"o\": [", "\"offset\": [", 1);
    let e = field_params::parse(bad.as_bytes(), p)
        .unwrap_err()
        .to_string();
    assert!(e.contains("at `acc.offset`: unknown field `offset`"), "{e}");
}

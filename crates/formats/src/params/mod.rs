//! Calibration parameter files: JSON holding a calibration (the sensor matrices and
//! offsets, or an RBF network), optional temperature coefficients, and the fit's report.
//!
//! [`to_json`] writes version 2 (`incal-params/2`, [`v2::DocumentV2`]); [`load`] reads
//! version 2 and version 1 (`incal-params/1`, the way it was written: K column-major,
//! radians). Both reject unknown keys by their path and report a value of the wrong type
//! at its key. The documents are plain data: `calib::ParamsFile` turns them into a
//! calibration and back.

pub mod temperature;
pub mod units;
#[allow(missing_docs)] // the fields are the file's keys, described in the module's docs
pub mod v1;
pub mod v2;

use crate::error::{check_text, excerpt};
use serde::Deserialize;
use std::path::Path;
pub use v2::DocumentV2;

pub use crate::error::{DocError, ParamsError};
pub use temperature::{SensorTemperature, Temperature};

pub use crate::tags::{PARAMS as FORMAT, PARAMS_V1 as FORMAT_V1};

/// A parameter file as read: the document of its version, each key checked for its type
/// (the meaning of the values, a K's symmetry or invertibility, is checked where the
/// document becomes a calibration: `calib::ParamsFile`).
#[derive(Debug, Clone, PartialEq)]
pub enum Document {
    /// Version 2.
    V2(Box<DocumentV2>),
    /// Version 1 (read only).
    V1(Box<v1::DocumentV1>),
}

/// Read a parameter file's document (version 2 or 1).
pub fn load(path: &Path) -> Result<Document, ParamsError> {
    let bytes = std::fs::read(path).map_err(|cause| ParamsError::Io {
        file: path.into(),
        cause,
    })?;
    parse(&bytes, path)
}

/// The text of a JSON file incal reads (no NUL byte, valid UTF-8) and the value of its
/// top-level `format` key, read first so that one kind of file is told apart from a
/// damaged file of another; `shape` says what the top level should be when it is not an
/// object.
pub(crate) fn probe<'a>(
    bytes: &'a [u8],
    path: &Path,
    shape: &str,
) -> Result<(&'a str, Option<serde_json::Value>), ParamsError> {
    let file = || path.to_path_buf();
    let text = check_text(bytes).map_err(|(offset, nul)| {
        if nul {
            ParamsError::NulByte {
                file: file(),
                offset,
            }
        } else {
            ParamsError::NotUtf8 {
                file: file(),
                offset,
            }
        }
    })?;
    #[derive(Deserialize)]
    struct Probe {
        format: Option<serde_json::Value>,
    }
    let probe: Probe = serde_json::from_str(text).map_err(|e| {
        if e.is_syntax() || e.is_eof() {
            ParamsError::Syntax {
                file: file(),
                line: e.line(),
                column: e.column(),
                message: message(&e),
            }
        } else {
            ParamsError::Shape {
                file: file(),
                line: e.line(),
                column: e.column(),
                key: "(top level)".into(),
                message: shape.into(),
            }
        }
    })?;
    Ok((text, probe.format))
}

/// Parse parameter-file bytes; `path` names the file in errors.
pub fn parse(bytes: &[u8], path: &Path) -> Result<Document, ParamsError> {
    let file = || path.to_path_buf();
    let (text, format) = probe(
        bytes,
        path,
        "expected a JSON object with the keys `format`, `calibration` and `report`",
    )?;
    let tag = match format {
        None => return Err(ParamsError::MissingFormat { file: file() }),
        Some(serde_json::Value::String(s)) => s,
        Some(_) => {
            return Err(ParamsError::Invalid {
                file: file(),
                key: "format".into(),
                problem: format!("expected the string `{FORMAT}`"),
            });
        }
    };
    if tag == FORMAT {
        Ok(Document::V2(Box::new(deserialize_at_path(text, path)?)))
    } else if tag == FORMAT_V1 {
        Ok(Document::V1(Box::new(deserialize_at_path(text, path)?)))
    } else {
        Err(ParamsError::Format {
            file: file(),
            found: excerpt(&tag, 60),
        })
    }
}

/// The JSON text of a version-2 document (pretty-printed, matrices by rows, with a final
/// newline), checked to read back: a non-finite number is an error naming its key.
/// `path` names the file in errors.
pub fn to_json(doc: &DocumentV2, path: &Path) -> Result<String, ParamsError> {
    let unwritable = |e: DocError| ParamsError::Unwritable {
        file: path.into(),
        key: e.key,
        problem: e.problem,
    };
    // serde_json writes NaN and infinity as `null`: reading the value back finds them.
    let value = serde_json::to_value(doc)
        .map_err(|e| unwritable(DocError::new("(top level)", e.to_string())))?;
    let _: DocumentV2 = serde_path_to_error::deserialize(value).map_err(|e| {
        unwritable(DocError::new(
            e.path().to_string(),
            format!("not a finite number ({})", e.inner()),
        ))
    })?;
    let s = serde_json::to_string_pretty(doc)
        .map_err(|e| unwritable(DocError::new("(top level)", e.to_string())))?;
    let mut s = compact_number_arrays(&s);
    s.push('\n');
    Ok(s)
}

/// Pretty-printed JSON with every array of plain numbers on one line (`[1.0, 2.0, 3.0]`),
/// so a matrix reads as its rows. Text inside strings is never touched.
pub(crate) fn compact_number_arrays(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    let (mut i, mut copied) = (0, 0);
    let mut in_string = false;
    while i < b.len() {
        let c = b[i];
        if in_string {
            match c {
                b'\\' => i += 1,
                b'"' => in_string = false,
                _ => {}
            }
        } else if c == b'"' {
            in_string = true;
        } else if c == b'[' {
            let mut j = i + 1;
            while j < b.len()
                && matches!(
                    b[j],
                    b'0'..=b'9' | b'-' | b'+' | b'.' | b'e' | b'E' | b',' | b' ' | b'\n'
                )
            {
                j += 1;
            }
            if j < b.len() && b[j] == b']' {
                let items: Vec<&str> = s[i + 1..j]
                    .split(',')
                    .map(str::trim)
                    .filter(|t| !t.is_empty())
                    .collect();
                out.push_str(&s[copied..i]);
                out.push('[');
                out.push_str(&items.join(", "));
                out.push(']');
                i = j + 1;
                copied = i;
                continue;
            }
        }
        i += 1;
    }
    out.push_str(&s[copied..]);
    out
}

/// serde_json's message without its ` at line L column C` (the error says where).
pub(crate) fn message(e: &serde_json::Error) -> String {
    let s = e.to_string();
    let s = match s.rfind(" at line ") {
        Some(i) => &s[..i],
        None => &s,
    };
    excerpt(s, 300)
}

/// Deserialize `text` tracking the path of the key where an error happens.
pub(crate) fn deserialize_at_path<T: serde::de::DeserializeOwned>(
    text: &str,
    path: &Path,
) -> Result<T, ParamsError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let r: Result<T, _> = serde_path_to_error::deserialize(&mut de);
    let shape = |key: String, e: &serde_json::Error| ParamsError::Shape {
        file: path.into(),
        line: e.line(),
        column: e.column(),
        key: if key == "." {
            "(top level)".into()
        } else {
            excerpt(&key, 120)
        },
        message: message(e),
    };
    let v = r.map_err(|e| {
        let key = e.path().to_string();
        let inner = e.into_inner();
        if inner.is_syntax() || inner.is_eof() {
            ParamsError::Syntax {
                file: path.into(),
                line: inner.line(),
                column: inner.column(),
                message: message(&inner),
            }
        } else {
            shape(key, &inner)
        }
    })?;
    de.end().map_err(|e| ParamsError::Syntax {
        file: path.into(),
        line: e.line(),
        column: e.column(),
        message: message(&e),
    })?;
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::compact_number_arrays;

    #[test]
    fn number_arrays_go_on_one_line_and_strings_are_untouched() {
        let pretty = "{\n  \"k\": [\n    [\n      1.0,\n      -2e-7\n    ],\n    []\n  ],\n  \"s\": \"a [1,  2] \\\"[3,\\n 4]\",\n  \"t\": [\n    \"x\"\n  ]\n}";
        let want = "{\n  \"k\": [\n    [1.0, -2e-7],\n    []\n  ],\n  \"s\": \"a [1,  2] \\\"[3,\\n 4]\",\n  \"t\": [\n    \"x\"\n  ]\n}";
        assert_eq!(compact_number_arrays(pretty), want);
        let v: serde_json::Value = serde_json::from_str(want).unwrap();
        assert_eq!(
            v,
            serde_json::from_str::<serde_json::Value>(pretty).unwrap()
        );
    }
}

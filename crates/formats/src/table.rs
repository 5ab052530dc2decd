//! The CSV machinery the stand and shots readers share: text checks, the header, and typed
//! fields with errors that name the file, line and column.

use crate::error::{CsvError, check_text, excerpt};
use std::path::{Path, PathBuf};

/// Longest piece of a field quoted back in an error message.
const QUOTE: usize = 40;

/// The largest |value| accepted for a raw sensor reading: far beyond any sensor's output
/// in any unit, and small enough that squares and sums of readings cannot overflow.
pub const MAX_READING: f64 = 1e15;

/// A parsed header: the column names and where the wanted ones are.
pub(crate) struct Table<'a> {
    pub file: PathBuf,
    pub header: Vec<String>,
    pub required: Vec<usize>,
    pub optional: Vec<Option<usize>>,
    rdr: csv::Reader<&'a [u8]>,
}

/// Check that `bytes` are text, read the header and locate the columns.
pub(crate) fn open<'a>(
    bytes: &'a [u8],
    path: &Path,
    required: &[&str],
    optional: &[&str],
) -> Result<Table<'a>, CsvError> {
    let file = path.to_path_buf();
    let text = check_text(bytes).map_err(|(offset, nul)| {
        if nul {
            CsvError::NulByte {
                file: file.clone(),
                offset,
            }
        } else {
            CsvError::NotUtf8 {
                file: file.clone(),
                offset,
            }
        }
    })?;
    // A spreadsheet's byte-order mark is not part of the first column's name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    if text.trim().is_empty() {
        return Err(CsvError::Empty {
            file,
            expected: required.join(","),
        });
    }
    let mut rdr = csv::ReaderBuilder::new()
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| CsvError::Csv {
            file: file.clone(),
            line: 1,
            message: excerpt(&e.to_string(), 200),
        })?
        .iter()
        .map(str::to_string)
        .collect();
    for (j, name) in header.iter().enumerate() {
        if name.is_empty() {
            continue;
        }
        if let Some(k) = header[j + 1..].iter().position(|h| h == name) {
            return Err(CsvError::DuplicateColumn {
                file,
                column: excerpt(name, QUOTE),
                first: j + 1,
                second: j + k + 2,
            });
        }
    }
    let find = |name: &str| header.iter().position(|h| h == name);
    let mut req = Vec::with_capacity(required.len());
    for name in required {
        match find(name) {
            Some(j) => req.push(j),
            None => {
                return Err(CsvError::MissingColumn {
                    file,
                    column: name.to_string(),
                    found: excerpt(&header.join(","), 200),
                    required: required.join(","),
                });
            }
        }
    }
    let optional = optional.iter().map(|n| find(n)).collect();
    Ok(Table {
        file,
        header,
        required: req,
        optional,
        rdr,
    })
}

/// One data row, with typed access to its fields.
pub(crate) struct Row<'t> {
    file: &'t Path,
    header: &'t [String],
    rec: csv::StringRecord,
    pub line: u64,
}

impl Table<'_> {
    /// Call `f` on every non-blank row, in order.
    pub fn for_each_row(
        &mut self,
        mut f: impl FnMut(&Row<'_>) -> Result<(), CsvError>,
    ) -> Result<(), CsvError> {
        let mut rec = csv::StringRecord::new();
        loop {
            let more = self.rdr.read_record(&mut rec).map_err(|e| CsvError::Csv {
                file: self.file.clone(),
                line: e.position().map_or(0, |p| p.line()),
                message: excerpt(&e.to_string(), 200),
            })?;
            if !more {
                return Ok(());
            }
            let line = rec.position().map_or(0, |p| p.line());
            if rec.iter().all(str::is_empty) && rec.len() <= 1 {
                continue; // a blank line
            }
            if rec.len() != self.header.len() {
                return Err(CsvError::FieldCount {
                    file: self.file.clone(),
                    line,
                    expected: self.header.len(),
                    found: rec.len(),
                });
            }
            let row = Row {
                file: &self.file,
                header: &self.header,
                rec: std::mem::take(&mut rec),
                line,
            };
            f(&row)?;
            rec = row.rec;
        }
    }
}

impl Row<'_> {
    fn field(&self, col: usize) -> &str {
        self.rec.get(col).unwrap_or("")
    }

    fn name(&self, col: usize) -> String {
        excerpt(&self.header[col], QUOTE)
    }

    /// A finite number, or `None` for an empty field.
    pub fn number_opt(&self, col: usize) -> Result<Option<f64>, CsvError> {
        let s = self.field(col);
        if s.is_empty() {
            return Ok(None);
        }
        let v: f64 = s.parse().map_err(|_| CsvError::NotANumber {
            file: self.file.to_path_buf(),
            line: self.line,
            col: col + 1,
            column: self.name(col),
            text: excerpt(s, QUOTE),
        })?;
        if !v.is_finite() {
            return Err(CsvError::NotFinite {
                file: self.file.to_path_buf(),
                line: self.line,
                col: col + 1,
                column: self.name(col),
                text: excerpt(s, QUOTE),
            });
        }
        Ok(Some(v))
    }

    /// A finite number that must be there.
    pub fn number(&self, col: usize, expected: &'static str) -> Result<f64, CsvError> {
        self.number_opt(col)?.ok_or_else(|| CsvError::EmptyValue {
            file: self.file.to_path_buf(),
            line: self.line,
            col: col + 1,
            column: self.name(col),
            expected,
        })
    }

    /// The error for a value outside `range`, quoting the field as written.
    pub fn out_of_range(&self, col: usize, range: &'static str) -> CsvError {
        CsvError::OutOfRange {
            file: self.file.to_path_buf(),
            line: self.line,
            col: col + 1,
            column: self.name(col),
            text: excerpt(self.field(col), QUOTE),
            range,
        }
    }

    /// A raw sensor reading: finite, |v| <= [`MAX_READING`].
    pub fn reading(&self, col: usize) -> Result<f64, CsvError> {
        let v = self.number(col, "a number (a raw sensor reading)")?;
        if v.abs() > MAX_READING {
            return Err(self.out_of_range(
                col,
                "|value| <= 1e15 for a raw sensor reading (larger values overflow the calibration arithmetic)",
            ));
        }
        Ok(v)
    }

    /// An optional temperature, degC, in [-273.15, 1000].
    pub fn temperature(&self, col: Option<usize>) -> Result<Option<f64>, CsvError> {
        let Some(col) = col else { return Ok(None) };
        let t = self.number_opt(col)?;
        if let Some(t) = t
            && !(-273.15..=1000.0).contains(&t)
        {
            return Err(self.out_of_range(col, "a temperature in degC within [-273.15, 1000]"));
        }
        Ok(t)
    }

    /// A group id: `-1` (free shot) or `0, 1, 2, ...` up to `u32::MAX`.
    pub fn group(&self, col: usize) -> Result<Option<u32>, CsvError> {
        let s = self.field(col);
        let bad = || CsvError::BadGroup {
            file: self.file.to_path_buf(),
            line: self.line,
            col: col + 1,
            column: self.name(col),
            text: excerpt(s, QUOTE),
        };
        if s.is_empty() {
            return Err(CsvError::EmptyValue {
                file: self.file.to_path_buf(),
                line: self.line,
                col: col + 1,
                column: self.name(col),
                expected: "a group id (-1 for a free shot, 0, 1, 2, ... for a target)",
            });
        }
        if s == "-1" {
            return Ok(None);
        }
        let digits = s.strip_prefix('+').unwrap_or(s);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(bad());
        }
        digits.parse::<u32>().map(Some).map_err(|_| bad())
    }
}

/// A float as CSV text: the shortest decimal that reads back to the same double, in plain
/// notation for every magnitude a reading has (the bytes earlier versions wrote) and in
/// exponent notation below 1e-30 or from 1e16 on (never hundreds of digits).
pub fn fmt_f64(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || (1e-30..1e16).contains(&a) || !x.is_finite() {
        x.to_string()
    } else {
        format!("{x:e}")
    }
}

/// An optional float as CSV text (empty for `None`).
pub(crate) fn fmt_opt(x: Option<f64>) -> String {
    x.map_or(String::new(), fmt_f64)
}

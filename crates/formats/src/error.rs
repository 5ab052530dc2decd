//! The errors of every reader and writer in this crate: one variant per cause, each message
//! naming the file, the line and column or the key, and what was expected.

use std::path::PathBuf;

/// What can be wrong with a CSV table (a stand file or a shots file).
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file cannot be read.
    #[error("{}: cannot read: {cause}", file.display())]
    Io {
        /// File.
        file: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
    /// A NUL byte: a binary file, not CSV text (the content is not echoed).
    #[error("{}: not a CSV text file (byte {offset} is a NUL byte): expected comma-separated text with a header line", file.display())]
    NulByte {
        /// File.
        file: PathBuf,
        /// 0-based byte offset of the first NUL.
        offset: usize,
    },
    /// Bytes that are not UTF-8 text (the content is not echoed).
    #[error("{}: not a CSV text file (byte {offset} is not UTF-8): expected comma-separated UTF-8 text with a header line", file.display())]
    NotUtf8 {
        /// File.
        file: PathBuf,
        /// 0-based byte offset of the first invalid byte.
        offset: usize,
    },
    /// Nothing in the file.
    #[error("{}: the file is empty: expected a header line with the columns {expected}", file.display())]
    Empty {
        /// File.
        file: PathBuf,
        /// The required columns, comma-separated.
        expected: String,
    },
    /// A header without any row.
    #[error("{}: the file has a header but no {what}", file.display())]
    NoRows {
        /// File.
        file: PathBuf,
        /// What a row is (`positions`, `shots`).
        what: &'static str,
    },
    /// A required column is missing from the header.
    #[error("{}: line 1: missing required column `{column}` (the header has: {found}; required: {required})", file.display())]
    MissingColumn {
        /// File.
        file: PathBuf,
        /// Missing column.
        column: String,
        /// The header as found (shortened, control characters escaped).
        found: String,
        /// The required columns, comma-separated.
        required: String,
    },
    /// The same column name twice in the header.
    #[error("{}: line 1: column `{column}` appears twice in the header (columns {first} and {second}): expected each name once", file.display())]
    DuplicateColumn {
        /// File.
        file: PathBuf,
        /// The name (shortened, control characters escaped).
        column: String,
        /// 1-based column of the first occurrence.
        first: usize,
        /// 1-based column of the second.
        second: usize,
    },
    /// A row with the wrong number of fields.
    #[error("{}: line {line}: expected {expected} fields (as in the header), found {found}", file.display())]
    FieldCount {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// Header fields.
        expected: usize,
        /// Fields found.
        found: usize,
    },
    /// An empty field where a value is required.
    #[error("{}: line {line}, column {col} (`{column}`): empty, expected {expected}", file.display())]
    EmptyValue {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        col: usize,
        /// Column name.
        column: String,
        /// What the column holds.
        expected: &'static str,
    },
    /// A field that is not a number.
    #[error("{}: line {line}, column {col} (`{column}`): `{text}` is not a number", file.display())]
    NotANumber {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        col: usize,
        /// Column name.
        column: String,
        /// The field (shortened, control characters escaped).
        text: String,
    },
    /// `inf`, `NaN` or a number too large for a double.
    #[error("{}: line {line}, column {col} (`{column}`): `{text}` is not finite: expected a finite number", file.display())]
    NotFinite {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        col: usize,
        /// Column name.
        column: String,
        /// The field (shortened).
        text: String,
    },
    /// A finite number outside the range the column allows.
    #[error("{}: line {line}, column {col} (`{column}`): `{text}` is out of range: expected {range}", file.display())]
    OutOfRange {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        col: usize,
        /// Column name.
        column: String,
        /// The field as written (shortened: never a 300-digit expansion).
        text: String,
        /// The accepted range, in words.
        range: &'static str,
    },
    /// A group id that is not an integer >= -1.
    #[error("{}: line {line}, column {col} (`{column}`): `{text}` is not a group id: expected an integer, -1 for a free shot or 0, 1, 2, ... for the shots aimed at one target", file.display())]
    BadGroup {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// 1-based column.
        col: usize,
        /// Column name.
        column: String,
        /// The field (shortened, control characters escaped).
        text: String,
    },
    /// A CSV syntax error (for example an unterminated quote).
    #[error("{}: line {line}: {message}", file.display())]
    Csv {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: u64,
        /// Message from the CSV reader.
        message: String,
    },
}

/// What can be wrong with a parameter file.
#[derive(Debug, thiserror::Error)]
pub enum ParamsError {
    /// The file cannot be read.
    #[error("{}: cannot read: {cause}", file.display())]
    Io {
        /// File.
        file: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
    /// The file cannot be written.
    #[error("{}: cannot write: {cause}", file.display())]
    Write {
        /// File.
        file: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
    /// A NUL byte: a binary file, not JSON text (the content is not echoed).
    #[error("{}: not a JSON text file (byte {offset} is a NUL byte): expected a parameter file written by incal", file.display())]
    NulByte {
        /// File.
        file: PathBuf,
        /// 0-based byte offset.
        offset: usize,
    },
    /// Bytes that are not UTF-8 (the content is not echoed).
    #[error("{}: not a JSON text file (byte {offset} is not UTF-8): expected a parameter file written by incal", file.display())]
    NotUtf8 {
        /// File.
        file: PathBuf,
        /// 0-based byte offset.
        offset: usize,
    },
    /// Not JSON at all (a syntax error).
    #[error("{}: line {line}, column {column}: not valid JSON: {message}", file.display())]
    Syntax {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// serde_json's message (shortened).
        message: String,
    },
    /// JSON of the wrong shape: an unknown or missing key, a value of the wrong type,
    /// reported at the key where it happened.
    #[error("{}: line {line}, column {column}, at `{key}`: {message}", file.display())]
    Shape {
        /// File.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// Dotted path of the offending key (`calibration.acc.Kx`, `report.stages[0].nfev`).
        key: String,
        /// What is wrong (shortened).
        message: String,
    },
    /// No `format` key.
    #[error("{}: no key `format`: expected `\"format\": \"{}\"` (or `{}`) at the top level of a parameter file", file.display(), crate::tags::PARAMS, crate::tags::PARAMS_V1)]
    MissingFormat {
        /// File.
        file: PathBuf,
    },
    /// A format tag this version does not read.
    #[error("{}: key `format` is `{found}`, expected `{}` or `{}`", file.display(), crate::tags::PARAMS, crate::tags::PARAMS_V1)]
    Format {
        /// File.
        file: PathBuf,
        /// The tag found (shortened).
        found: String,
    },
    /// Well-formed JSON whose values do not make a calibration (a `symmetric` K that is
    /// not symmetric, a singular K, an RBF network of inconsistent sizes, ...).
    #[error("{}: at `{key}`: {problem}", file.display())]
    Invalid {
        /// File.
        file: PathBuf,
        /// Dotted path of the key.
        key: String,
        /// What is wrong and what was expected.
        problem: String,
    },
    /// A calibration that cannot be written as a file that reads back (a non-finite
    /// value, or a calibration the reader would refuse).
    #[error("{}: cannot write a parameter file that would not read back: at `{key}`: {problem}", file.display())]
    Unwritable {
        /// File.
        file: PathBuf,
        /// Dotted path of the key.
        key: String,
        /// What is wrong.
        problem: String,
    },
}

/// A value of a parameter document that does not make a calibration, by key; turned into
/// [`ParamsError::Invalid`] with the file name by the loader.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("at `{key}`: {problem}")]
pub struct DocError {
    /// Dotted path of the key from the document's root (`calibration.acc.Kg_row_major`).
    pub key: String,
    /// What is wrong and what was expected.
    pub problem: String,
}

impl DocError {
    /// The problem `problem` at key `key`.
    pub fn new(key: impl Into<String>, problem: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            problem: problem.into(),
        }
    }
}

/// What can be wrong with an output path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The output is one of the inputs: writing it would destroy that input.
    #[error("{}: the output is the input file {}: writing it would destroy the input; choose another output path", output.display(), input.display())]
    SameFile {
        /// The output path as given.
        output: PathBuf,
        /// The input path as given.
        input: PathBuf,
    },
    /// The output path names a folder.
    #[error("{}: the output is a folder: expected a file path", output.display())]
    IsDirectory {
        /// The output path as given.
        output: PathBuf,
    },
    /// A path cannot be examined.
    #[error("{}: cannot examine: {cause}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// Cause.
        cause: std::io::Error,
    },
}

/// Any error of this crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A stand or shots file.
    #[error(transparent)]
    Csv(#[from] CsvError),
    /// A parameter file.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// An output path.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// `Result` with this crate's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

/// A piece of user text fit for an error message: control characters escaped, at most
/// `max` characters after escaping (then `...`), so a message never echoes a binary file or a 300-digit
/// number back.
pub fn excerpt(s: &str, max: usize) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if out.chars().count() >= max {
            out.push_str("...");
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A parser's message about `text` at byte `offset` (e.g. a TOML error's span), as incal
/// shows it: `line L, column C (`the line`): message`, the line and the message through
/// [`excerpt`] (escaped, at most 80 and 200 characters), so an error never echoes NUL
/// bytes or a 300-digit number back whole.
pub fn source_message(text: &str, offset: Option<usize>, message: &str) -> String {
    let message = excerpt(message.trim_end(), 200);
    let Some(at) = offset.filter(|&o| o <= text.len() && text.is_char_boundary(o)) else {
        return message;
    };
    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let line = 1 + text[..line_start].matches('\n').count();
    let column = 1 + text[line_start..at].chars().count();
    let src = text[line_start..].lines().next().unwrap_or("").trim();
    format!(
        "line {line}, column {column} (`{}`): {message}",
        excerpt(src, 80)
    )
}

/// The first NUL byte or invalid UTF-8 sequence of `bytes`: `Err((offset, is_nul))`.
pub(crate) fn check_text(bytes: &[u8]) -> std::result::Result<&str, (usize, bool)> {
    if let Some(i) = bytes.iter().position(|&b| b == 0) {
        return Err((i, true));
    }
    std::str::from_utf8(bytes).map_err(|e| (e.valid_up_to(), false))
}

//! What the run format's files share: its error (a file, a key, a line and column) and the
//! reading of its comma-separated tables. Below `run`, `camera` and `markers`, which each read
//! one of the files.

use std::path::{Path, PathBuf};

/// What went wrong reading or writing a run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RunError {
    /// I/O.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax.
    #[error("{path}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A missing or ill-typed key.
    #[error("{path}: key `{key}`: {expected}")]
    Key {
        /// The file.
        path: PathBuf,
        /// The dotted key.
        key: String,
        /// What was expected.
        expected: String,
    },
    /// A CSV problem at a line (and column).
    #[error("{path}:{line}{}: {message}", .column.map(|c| format!(":{c}")).unwrap_or_default())]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column (field) if known.
        column: Option<usize>,
        /// What is wrong.
        message: String,
    },
}

/// A record of a comma-separated file with its 1-based line number.
pub(crate) type NumberedRecord = (usize, csv::StringRecord);

/// A comma-separated file's header column names and its non-blank records after it, with
/// their 1-based line numbers, read by the `csv` crate. Shared by the run format's CSV
/// readers; the field count of each record is checked by [`csv_fields`], so a short row is
/// reported with its line rather than by the reader.
pub(crate) fn csv_lines(
    text: &str,
    path: &Path,
) -> Result<(Vec<String>, Vec<NumberedRecord>), RunError> {
    let err = |line: usize, message: String| RunError::Csv {
        path: path.to_path_buf(),
        line,
        column: None,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut records = rdr.records();
    let header = match records.next() {
        Some(Ok(h)) => h,
        Some(Err(e)) => return Err(err(1, format!("unreadable header row: {e}"))),
        None => return Err(err(1, "empty file: expected a header row".into())),
    };
    let names = header.iter().map(str::to_string).collect();
    let mut rows = Vec::new();
    for r in records {
        let r = r.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line() as usize);
            err(line, format!("unreadable row: {e}"))
        })?;
        let line = r.position().map_or(0, |p| p.line() as usize);
        if r.iter().all(str::is_empty) {
            continue;
        }
        rows.push((line, r));
    }
    Ok((names, rows))
}

/// A record's fields, which must number `width` (the header's).
pub(crate) fn csv_fields<'a>(
    record: &'a csv::StringRecord,
    lineno: usize,
    width: usize,
    path: &Path,
) -> Result<Vec<&'a str>, RunError> {
    if record.len() != width {
        return Err(RunError::Csv {
            path: path.to_path_buf(),
            line: lineno,
            column: None,
            message: format!(
                "expected {width} fields as in the header, found {}",
                record.len()
            ),
        });
    }
    Ok(record.iter().collect())
}


//! CSV rows as types: a table's row is a `#[derive(Serialize, Default)]` struct (or a tuple
//! of such structs, for a column present only in some runs), written with
//! `csv::Writer::serialize` (written whole by [`super::output::write_csv`], streamed by
//! [`super::output::CsvFile::for_rows`]), so the header is the struct's field names and names and values
//! cannot drift apart. Numbers are [`Float`]s: written as Rust's `{}` (shortest round-trip
//! decimal, never an exponent), the text every wavepump CSV has always had.
//!
//! ```
//! use wavepump::report::rows::{csv_text, Float};
//! #[derive(serde::Serialize, Default)]
//! struct Row {
//!     t_s: Float,
//!     x_m: Float,
//! }
//! let rows = [Row { t_s: Float(0.0), x_m: Float(1e-7) }];
//! assert_eq!(csv_text(rows).unwrap(), "t_s,x_m\n0,0.0000001\n");
//! let none: [Row; 0] = [];
//! assert_eq!(csv_text(none).unwrap(), "t_s,x_m\n");
//! ```

use crate::error::OutputError;
use serde::{Serialize, Serializer};
use std::path::Path;

/// A number of a CSV row, written as `format!("{}")` (`1`, `0.0000001`, `NaN`, `inf`).
///
/// The csv crate writes a bare `f64` with `ryu` (`1.0`, `1e-7`); this wrapper keeps the
/// bytes wavepump's tables have always had (and that `docs/study.md` shows).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Float(pub f64);

impl Serialize for Float {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(&self.0)
    }
}

/// The writer every table uses: `\n` line ends; `headers` whether serialising the first row
/// writes its field names first (only [`header_of`] asks: a table's header is written once
/// by it, so that a table without rows still has one).
fn writer<W: std::io::Write>(w: W, headers: bool) -> csv::Writer<W> {
    csv::WriterBuilder::new()
        .has_headers(headers)
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w)
}

/// The CSV error of `path`.
fn csv_err(path: &Path) -> impl Fn(csv::Error) -> OutputError + '_ {
    move |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    }
}

/// The bytes of an in-memory writer (its flush error, an io error, kept as the source).
fn finish(w: csv::Writer<Vec<u8>>, path: &Path) -> Result<Vec<u8>, OutputError> {
    w.into_inner().map_err(|e| OutputError::Io {
        path: path.to_path_buf(),
        source: e.into_error(),
    })
}

/// The header line of the row type `R` (its field names, `\n`-terminated), read from the
/// serialisation of `R::default()`.
pub(crate) fn header_of<R: Serialize + Default>(path: &Path) -> Result<Vec<u8>, OutputError> {
    let mut w = writer(Vec::new(), true);
    w.serialize(R::default()).map_err(csv_err(path))?;
    let bytes = finish(w, path)?;
    let end = bytes.iter().position(|&b| b == b'\n').map_or(0, |i| i + 1);
    Ok(bytes[..end].to_vec())
}

/// The field names of the row type `R`, in column order.
pub(crate) fn columns_of<R: Serialize + Default>() -> Vec<String> {
    let header = header_of::<R>(Path::new("<memory>")).unwrap_or_default();
    let text = String::from_utf8_lossy(&header);
    let line = text.trim_end_matches('\n');
    line.split(',').map(str::to_string).collect()
}

/// The fields of one row, as text (a shard file's JSON row).
pub(crate) fn fields_of<R: Serialize>(row: &R) -> Result<Vec<String>, OutputError> {
    let bytes = encode(None, std::iter::once(row), Path::new("<memory>"))?;
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(&bytes[..]);
    let record = r
        .records()
        .next()
        .transpose()
        .map_err(|source| OutputError::Csv {
            path: "<memory>".into(),
            source,
        })?
        .unwrap_or_default();
    Ok(record.iter().map(str::to_string).collect())
}

/// `header` (if any) then every row, as CSV bytes.
pub(crate) fn encode<R: Serialize>(
    header: Option<&[String]>,
    rows: impl IntoIterator<Item = R>,
    path: &Path,
) -> Result<Vec<u8>, OutputError> {
    let mut w = writer(Vec::new(), false);
    if let Some(h) = header {
        w.write_record(h).map_err(csv_err(path))?;
    }
    for row in rows {
        w.serialize(row).map_err(csv_err(path))?;
    }
    finish(w, path)
}

/// The table of `rows` (header: `R`'s fields, also without rows) as CSV bytes.
pub(crate) fn table_bytes<R: Serialize + Default>(
    rows: impl IntoIterator<Item = R>,
    path: &Path,
) -> Result<Vec<u8>, OutputError> {
    let mut bytes = header_of::<R>(path)?;
    bytes.extend(encode(None, rows, path)?);
    Ok(bytes)
}

/// The table of `rows` as CSV text (RFC 4180 quoting, `\n` line ends).
pub fn csv_text<R: Serialize + Default>(
    rows: impl IntoIterator<Item = R>,
) -> Result<String, OutputError> {
    let bytes = table_bytes(rows, Path::new("<memory>"))?;
    Ok(String::from_utf8(bytes).expect("CSV built from Strings is UTF-8"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize, Default)]
    struct Row<'a> {
        name: &'a str,
        n: usize,
        x_m: Float,
    }

    #[derive(Serialize, Default)]
    struct Extra {
        share: Float,
    }

    /// The header is the struct's fields; numbers read as Rust's `{}` (not ryu's `1.0`,
    /// `1e-7`); a tuple of row structs adds its columns after the first's.
    #[test]
    fn rows_are_written_as_their_fields_with_display_numbers() {
        let rows = [Row {
            name: "a,b",
            n: 3,
            x_m: Float(1e-7),
        }];
        assert_eq!(csv_text(rows).unwrap(), "name,n,x_m\n\"a,b\",3,0.0000001\n");
        let with = [(
            Row {
                name: "c",
                n: 0,
                x_m: Float(1.0),
            },
            Extra {
                share: Float(f64::NAN),
            },
        )];
        assert_eq!(csv_text(with).unwrap(), "name,n,x_m,share\nc,0,1,NaN\n");
        assert_eq!(columns_of::<(Row, Extra)>(), ["name", "n", "x_m", "share"]);
        assert_eq!(
            fields_of(&(Float(-2.5), Extra { share: Float(0.1) })).unwrap(),
            ["-2.5", "0.1"]
        );
    }
}

//! Reader for NDBC spectral wave density (`swden`) text files.
//!
//! Layout (NDBC "Spectral Wave Density" historical files, e.g. `41001w2018.txt`, and the
//! file bundled with MHKiT-Python `examples/data/wave/data.txt`):
//!
//! ```text
//! #YY  MM DD hh mm  .0200  .0325  .0375 ...      <- header: date fields then frequencies (Hz)
//! 2018 01 01 00 40   0.00   0.00   0.00 ...      <- one record per line, densities in m^2/Hz
//! ```
//!
//! * The header is the first non-blank line. Its leading non-numeric tokens (`#YY`, `MM`,
//!   `DD`, `hh`, `mm`; older files lack `mm`) name the date/time columns; the remaining
//!   tokens are the band centre frequencies. A leading `#` is optional.
//! * Further lines starting with `#` (the units line of realtime files) are ignored.
//! * Two-digit years (pre-1999 files) are read as 19YY.
//! * Missing values: NDBC codes a missing spectral density as `999.00` (and uses `99.00` /
//!   `9999` as missing codes in other fields). Any density equal to 99, 999 or 9999 marks the
//!   record as missing: the record is **skipped and reported** in [`NdbcSwden::skipped`],
//!   never silently dropped. (A genuine density of exactly 99.00 m^2/Hz would therefore be
//!   reported as missing.)
//! * A row with the wrong number of fields, a non-numeric field, an out-of-range date or a
//!   negative density is malformed: an [`Error::Parse`] naming file, line and column.
//!
//! Bin widths follow MHKiT's convention (see [`crate::sea::spectrum::mhkit_bin_widths`]),
//! because NDBC does not publish them in the file.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::sea::spectrum::{mhkit_bin_widths, Spectrum};

/// One valid record.
#[derive(Debug, Clone, PartialEq)]
pub struct NdbcRecord {
    /// Timestamp `YYYY-MM-DD hh:mm` (UTC, as NDBC; `mm` is `00` when the file has no
    /// minute column).
    pub timestamp: String,
    /// 0-based index of the record among all data rows of the file (skipped ones included).
    pub row_index: usize,
    /// 1-based line number in the file.
    pub line: usize,
    /// The spectrum (MHKiT bin-width convention).
    pub spectrum: Spectrum,
}

/// A record that was skipped, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SkippedRecord {
    /// Timestamp `YYYY-MM-DD hh:mm`.
    pub timestamp: String,
    /// 0-based index among all data rows.
    pub row_index: usize,
    /// 1-based line number.
    pub line: usize,
    /// Why it was skipped.
    pub reason: String,
}

/// Contents of a swden file.
#[derive(Debug, Clone, PartialEq)]
pub struct NdbcSwden {
    /// The file read (or the label given to [`parse_swden`]).
    pub file: PathBuf,
    /// Band frequencies from the header (Hz).
    pub freq_hz: Vec<f64>,
    /// Valid records, in file order.
    pub records: Vec<NdbcRecord>,
    /// Skipped records, in file order.
    pub skipped: Vec<SkippedRecord>,
}

/// Missing-value codes of NDBC files.
pub(crate) fn is_missing(v: f64) -> bool {
    v == 99.0 || v == 999.0 || v == 9999.0
}

/// Read an NDBC swden file; see the module documentation for the layout.
pub fn read_swden(path: impl AsRef<Path>) -> Result<NdbcSwden> {
    let path = path.as_ref();
    let text = crate::input::read_text(path, crate::input::MAX_TABLE_BYTES)?;
    parse_swden(&text, path)
}

/// Parse swden text; `file` is used in error messages and stored in the result.
pub fn parse_swden(text: &str, file: &Path) -> Result<NdbcSwden> {
    let mut lines = text.lines().enumerate();
    let (header_line, header) = loop {
        match lines.next() {
            Some((_, l)) if l.trim().is_empty() => continue,
            Some((i, l)) => break (i + 1, l),
            None => return Err(Error::parse(file, 1, "header", "file is empty")),
        }
    };
    let h = Header::parse(header, header_line, file)?;
    let widths = mhkit_bin_widths(&h.freq_hz);
    let mut records = Vec::new();
    let mut skipped = Vec::new();
    let mut row_index = 0usize;
    for (i, l) in lines {
        let line = i + 1;
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let (timestamp, density, missing) = h.row(t, line, file)?;
        if missing.is_empty() {
            let spectrum = Spectrum::measured(h.freq_hz.clone(), density, Some(widths.clone()))
                .map_err(|e| Error::parse(file, line, "row", e.to_string()).because(e))?;
            records.push(NdbcRecord {
                timestamp,
                row_index,
                line,
                spectrum,
            });
        } else {
            skipped.push(SkippedRecord {
                timestamp,
                row_index,
                line,
                reason: format!(
                    "missing value (99/999/9999) at {} of {} frequencies: {}",
                    missing.len(),
                    h.freq_hz.len(),
                    missing.join(" ")
                ),
            });
        }
        row_index += 1;
    }
    Ok(NdbcSwden {
        file: file.to_path_buf(),
        freq_hz: h.freq_hz,
        records,
        skipped,
    })
}

/// The header of a swden file: the date/time column names, then the band frequencies.
struct Header<'a> {
    tokens: Vec<&'a str>,
    /// Date/time columns (4 or 5).
    n_date: usize,
    freq_hz: Vec<f64>,
}

impl<'a> Header<'a> {
    /// Parse the header `text` (line `line` of `file`).
    fn parse(text: &'a str, line: usize, file: &Path) -> Result<Header<'a>> {
        let tokens: Vec<&str> = text
            .trim()
            .trim_start_matches('#')
            .split_whitespace()
            .collect();
        let n_date = tokens
            .iter()
            .take_while(|t| t.parse::<f64>().is_err())
            .count();
        if !(4..=5).contains(&n_date) {
            return Err(Error::parse(
                file,
                line,
                "header",
                format!(
                    "expected 4 or 5 date/time columns (YY MM DD hh [mm]) before the frequencies, found {n_date}"
                ),
            ));
        }
        let mut freq_hz = Vec::with_capacity(tokens.len() - n_date);
        for (j, t) in tokens[n_date..].iter().enumerate() {
            let f: f64 = t.parse().map_err(|_| {
                Error::parse(
                    file,
                    line,
                    format!("frequency {}", j + 1),
                    format!("not a number: `{t}`"),
                )
            })?;
            if !(f.is_finite() && f > 0.0) || freq_hz.last().is_some_and(|&p| f <= p) {
                return Err(Error::parse(
                    file,
                    line,
                    format!("frequency {}", j + 1),
                    format!("frequencies must be positive and strictly increasing, got {f}"),
                ));
            }
            freq_hz.push(f);
        }
        if freq_hz.len() < 2 {
            return Err(Error::parse(
                file,
                line,
                "header",
                "need at least two frequencies",
            ));
        }
        Ok(Header {
            tokens,
            n_date,
            freq_hz,
        })
    }

    /// A data row `t` (line `line`): its timestamp `YYYY-MM-DD hh:mm`, its densities and the
    /// columns holding a missing-value code.
    fn row(&self, t: &str, line: usize, file: &Path) -> Result<(String, Vec<f64>, Vec<String>)> {
        let n_date = self.n_date;
        let n_fields = n_date + self.freq_hz.len();
        let fields: Vec<&str> = t.split_whitespace().collect();
        if fields.len() != n_fields {
            return Err(Error::parse(
                file,
                line,
                "row",
                format!(
                    "expected {n_fields} fields ({n_date} date/time + {} densities), found {}",
                    self.freq_hz.len(),
                    fields.len()
                ),
            ));
        }
        let timestamp = self.timestamp(&fields, line, file)?;
        let mut density = Vec::with_capacity(self.freq_hz.len());
        let mut missing = Vec::new();
        for (j, tok) in fields[n_date..].iter().enumerate() {
            let column = || self.tokens[n_date + j].to_string();
            let v: f64 = tok.parse().map_err(|_| {
                Error::parse(file, line, column(), format!("not a number: `{tok}`"))
            })?;
            if !v.is_finite() {
                return Err(Error::parse(
                    file,
                    line,
                    column(),
                    format!("not finite: `{tok}`"),
                ));
            }
            if is_missing(v) {
                missing.push(column());
            } else if v < 0.0 {
                return Err(Error::parse(
                    file,
                    line,
                    column(),
                    format!("negative density {v}"),
                ));
            }
            density.push(v);
        }
        Ok((timestamp, density, missing))
    }

    /// The row's date and time columns as `YYYY-MM-DD hh:mm` (two-digit years are 19YY).
    fn timestamp(&self, fields: &[&str], line: usize, file: &Path) -> Result<String> {
        let mut date = [0u32; 5];
        let limits = [(0, 9999), (1, 12), (1, 31), (0, 23), (0, 59)];
        for (k, name) in self.tokens[..self.n_date].iter().enumerate() {
            let v: u32 = fields[k].parse().map_err(|_| {
                Error::parse(
                    file,
                    line,
                    *name,
                    format!("not an integer: `{}`", fields[k]),
                )
            })?;
            if v < limits[k].0 || v > limits[k].1 {
                return Err(Error::parse(
                    file,
                    line,
                    *name,
                    format!("{v} outside [{}, {}]", limits[k].0, limits[k].1),
                ));
            }
            date[k] = v;
        }
        if date[0] < 100 {
            date[0] += 1900;
        }
        Ok(format!(
            "{:04}-{:02}-{:02} {:02}:{:02}",
            date[0], date[1], date[2], date[3], date[4]
        ))
    }
}

impl NdbcSwden {
    /// The valid record with the given timestamp (`YYYY-MM-DD hh:mm`).
    pub(crate) fn by_timestamp(&self, timestamp: &str) -> Option<&NdbcRecord> {
        self.records.iter().find(|r| r.timestamp == timestamp)
    }

    /// The valid record at 0-based data-row index `row_index` (skipped rows count).
    pub(crate) fn by_row_index(&self, row_index: usize) -> Option<&NdbcRecord> {
        self.records.iter().find(|r| r.row_index == row_index)
    }

    /// Why the record with this timestamp or row index was skipped, if it was.
    pub(crate) fn skipped_reason(
        &self,
        timestamp: Option<&str>,
        row_index: Option<usize>,
    ) -> Option<&str> {
        self.skipped
            .iter()
            .find(|s| Some(s.timestamp.as_str()) == timestamp || Some(s.row_index) == row_index)
            .map(|s| s.reason.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TXT: &str = "#YY  MM DD hh mm  .0200  .0325  .0375\n\
2018 01 01 00 40   0.00   1.50   0.20\n\
2018 01 01 01 40   0.00 999.00   0.20\n\
2018 01 01 02 40   0.10   1.00   0.30\n";

    #[test]
    fn parses_and_skips() {
        let s = parse_swden(TXT, Path::new("t.txt")).unwrap();
        assert_eq!(s.freq_hz, vec![0.02, 0.0325, 0.0375]);
        assert_eq!(s.records.len(), 2);
        assert_eq!(s.skipped.len(), 1);
        assert_eq!(s.skipped[0].timestamp, "2018-01-01 01:40");
        assert_eq!(s.skipped[0].line, 3);
        assert!(s.skipped[0].reason.contains(".0325"));
        assert_eq!(s.records[1].row_index, 2);
        assert_eq!(s.by_timestamp("2018-01-01 02:40").unwrap().line, 4);
        assert!(s.by_row_index(1).is_none());
        assert!(s.skipped_reason(None, Some(1)).is_some());
    }

    #[test]
    fn malformed_rows() {
        let bad = "#YY  MM DD hh mm  .0200  .0325\n2018 01 01 00 40 0.0\n";
        let e = parse_swden(bad, Path::new("b.txt"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.txt:2"), "{e}");
        let bad = "#YY  MM DD hh mm  .0200  .0325\n2018 01 01 00 40 0.0 x\n";
        let e = parse_swden(bad, Path::new("b.txt"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("b.txt:2") && e.contains(".0325"), "{e}");
        let bad = "#YY  MM DD hh mm  .0200  .0325\n2018 13 01 00 40 0.0 1\n";
        let e = parse_swden(bad, Path::new("b.txt"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("MM"), "{e}");
    }
}

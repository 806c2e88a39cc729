//! Reader for a plain CSV spectrum.
//!
//! ```text
//! freq_hz,density_m2_hz[,bin_width_hz]
//! 0.05,0.012
//! 0.06,0.210
//! ```
//!
//! Columns are found by header name (any order, surrounding spaces ignored, other columns
//! rejected); lines starting with `#` are comments. Without `bin_width_hz` MHKiT's
//! bin-width convention applies (`df_0 = f_1 - f_0`, `df_i = f_i - f_{i-1}`, see
//! [`crate::sea::spectrum::mhkit_bin_widths`]). Every problem — missing column, unknown
//! column, unparsable number, NaN/infinite value, negative density, non-positive frequency
//! or width, non-increasing frequency — is an [`Error::Parse`] naming file, line and column.

use std::path::Path;

use crate::error::{Error, Result};
use crate::sea::spectrum::Spectrum;

/// Read a CSV spectrum file; see the module documentation.
pub fn read_csv_spectrum(path: impl AsRef<Path>) -> Result<Spectrum> {
    let path = path.as_ref();
    let text = crate::input::read_text(path, crate::input::MAX_TABLE_BYTES)?;
    parse_csv_spectrum(&text, path)
}

/// Parse CSV spectrum text; `file` labels error messages.
pub fn parse_csv_spectrum(text: &str, file: &Path) -> Result<Spectrum> {
    let mut rdr = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .has_headers(true)
        .from_reader(text.as_bytes());
    let headers = rdr
        .headers()
        .map_err(|e| Error::parse(file, 1, "header", e.to_string()).because(e))?
        .clone();
    let hline = headers
        .position()
        .map(|p| p.line() as usize)
        .unwrap_or(1)
        .max(1);
    let cols = Columns::of(&headers, file, hline)?;
    let mut f = Vec::new();
    let mut s = Vec::new();
    let mut w = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize).unwrap_or(0);
            Error::parse(file, line, "row", e.to_string())
        })?;
        let line = rec.position().map(|p| p.line() as usize).unwrap_or(0);
        if f.len() as u64 >= crate::config::limits::MAX_CSV_ROWS {
            return Err(Error::parse(
                file,
                line,
                "row",
                format!(
                    "more than {} data rows (the limit of a data file)",
                    crate::config::limits::MAX_CSV_ROWS
                ),
            ));
        }
        let (fi, si, wi) = cols.row(&rec, line, f.last().copied(), file)?;
        f.push(fi);
        s.push(si);
        w.extend(wi);
    }
    if f.len() < 2 && cols.width.is_none() {
        return Err(Error::parse(
            file,
            hline,
            "freq_hz",
            format!(
                "need at least two rows without a bin_width_hz column, got {}",
                f.len()
            ),
        ));
    }
    if f.is_empty() {
        return Err(Error::parse(file, hline, "freq_hz", "no data rows"));
    }
    Spectrum::measured(f, s, cols.width.map(|_| w))
        .map_err(|e| Error::parse(file, 0, "spectrum", e.to_string()).because(e))
}

/// The positions of the columns in the header.
struct Columns {
    freq: usize,
    density: usize,
    width: Option<usize>,
}

impl Columns {
    /// The columns of `headers` (line `hline`): known names only, each once.
    fn of(headers: &csv::StringRecord, file: &Path, hline: usize) -> Result<Columns> {
        let mut col_f = None;
        let mut col_s = None;
        let mut col_w = None;
        for (i, h) in headers.iter().enumerate() {
            let slot =
                match h {
                    "freq_hz" => &mut col_f,
                    "density_m2_hz" => &mut col_s,
                    "bin_width_hz" => &mut col_w,
                    other => return Err(Error::parse(
                        file,
                        hline,
                        other,
                        "unknown column (expected freq_hz, density_m2_hz, optional bin_width_hz)",
                    )),
                };
            if slot.is_some() {
                return Err(Error::parse(file, hline, h, "duplicate column"));
            }
            *slot = Some(i);
        }
        Ok(Columns {
            freq: col_f.ok_or_else(|| Error::parse(file, hline, "freq_hz", "missing column"))?,
            density: col_s
                .ok_or_else(|| Error::parse(file, hline, "density_m2_hz", "missing column"))?,
            width: col_w,
        })
    }

    /// Frequency (above `prev`), density and bin width (when the file has them) of a row.
    fn row(
        &self,
        rec: &csv::StringRecord,
        line: usize,
        prev: Option<f64>,
        file: &Path,
    ) -> Result<(f64, f64, Option<f64>)> {
        let get = |col: usize, name: &str| -> Result<f64> {
            let t = rec
                .get(col)
                .ok_or_else(|| Error::parse(file, line, name, "missing value"))?;
            let v: f64 = t
                .parse()
                .map_err(|_| Error::parse(file, line, name, format!("not a number: `{t}`")))?;
            if !v.is_finite() {
                return Err(Error::parse(file, line, name, format!("not finite: `{t}`")));
            }
            Ok(v)
        };
        let fi = get(self.freq, "freq_hz")?;
        if fi <= 0.0 {
            return Err(Error::parse(
                file,
                line,
                "freq_hz",
                format!("must be positive, got {fi}"),
            ));
        }
        if let Some(prev) = prev.filter(|&p| fi <= p) {
            return Err(Error::parse(
                file,
                line,
                "freq_hz",
                format!("frequencies must increase strictly, got {fi} after {prev}"),
            ));
        }
        let si = get(self.density, "density_m2_hz")?;
        if si < 0.0 {
            return Err(Error::parse(
                file,
                line,
                "density_m2_hz",
                format!("must be non-negative, got {si}"),
            ));
        }
        let wi = match self.width {
            Some(cw) => {
                let wi = get(cw, "bin_width_hz")?;
                if wi <= 0.0 {
                    return Err(Error::parse(
                        file,
                        line,
                        "bin_width_hz",
                        format!("must be positive, got {wi}"),
                    ));
                }
                Some(wi)
            }
            None => None,
        };
        Ok((fi, si, wi))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(t: &str) -> Result<Spectrum> {
        parse_csv_spectrum(t, Path::new("s.csv"))
    }

    #[test]
    fn reads() {
        let s = p("freq_hz,density_m2_hz\n0.1,1.0\n0.2,2.0\n").unwrap();
        assert_eq!(s.bin_width_hz(), &[0.1, 0.1][..]);
        let s = p("# c\ndensity_m2_hz, freq_hz ,bin_width_hz\n1.0,0.1,0.05\n").unwrap();
        assert_eq!(s.freq_hz(), &[0.1][..]);
        assert_eq!(s.bin_width_hz(), &[0.05][..]);
    }

    #[test]
    fn errors_name_line_and_column() {
        let e = p("freq_hz,density_m2_hz\n0.1,1.0\n0.2,NaN\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:3") && e.contains("density_m2_hz"), "{e}");
        let e = p("freq_hz,density_m2_hz\n0.1,1.0\n0.2,-1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:3") && e.contains("non-negative"), "{e}");
        let e = p("freq_hz,density_m2_hz\n0.1,1.0\n0.1,1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("s.csv:3") && e.contains("freq_hz"), "{e}");
        let e = p("freq_hz\n0.1\n").unwrap_err().to_string();
        assert!(
            e.contains("density_m2_hz") && e.contains("missing column"),
            "{e}"
        );
        let e = p("freq_hz,density_m2_hz,x\n0.1,1,2\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`x`"), "{e}");
    }
}

//! Record sources of a sea-state file (`[[records]]`, see `docs/sea-states.md`): every
//! record of NDBC spectral files or of a parametric hindcast CSV is one sea state, in time
//! order, weighted by its duration.
//!
//! * `kind = "ndbc"`: swden history files (plain or gzipped `.txt.gz`, two- or four-digit
//!   years, with or without minutes; [`crate::sea::ndbc`]) and the realtime `.data_spec`
//!   layout (`YYYY MM DD hh mm sep_freq d1 (f1) d2 (f2) ...`, newest first).
//! * `kind = "csv"`: `time` (ISO 8601 UTC), `hs_m`, `tp_s`, optional `te_s`, `gamma`; each
//!   row a JONSWAP spectrum (DNV gamma unless given).
//!
//! Records with missing values (NDBC 99/999/9999, empty CSV cells) are skipped and listed.
//! A record's weight is the time to the next record, capped at `max_weight_s` (the last
//! record gets the median spacing, capped); spacings longer than 1.5 median spacings are
//! reported as gaps. Two records at the same minute are refused.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::input::read_text_maybe_gz;
use crate::sea::ndbc::{parse_swden, NdbcRecord, NdbcSwden, SkippedRecord};
use crate::sea::record_rows::FileSpectra;
pub use crate::sea::record_rows::{RecordSea, SeaRecord, SkippedInfo};
use crate::sea::record_table::Filter;
pub use crate::sea::record_table::{CsvColumns, RecordKind, RecordsToml, StationRef};
use crate::sea::records_csv::csv_records;
use crate::sea::spectrum::{mhkit_bin_widths, Spectrum};
use crate::sea::utc::{check_record_time, format_iso8601, parse_iso8601};

/// What a reader selected in a multi-station or gridded file (the summary's `selected`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectedInfo {
    pub file: PathBuf,
    /// The station or grid point read.
    pub selected: String,
}

/// A gap between consecutive records longer than 1.5 median spacings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gap {
    pub after_utc: String,
    pub before_utc: String,
    pub hours: f64,
}

/// Every record of a sea-state file's `[[records]]` tables.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordSet {
    pub files: Vec<PathBuf>,
    /// In time order.
    pub records: Vec<SeaRecord>,
    pub skipped: Vec<SkippedInfo>,
    pub gaps: Vec<Gap>,
    /// Median spacing of the records [s].
    pub median_step_s: f64,
    /// The station or grid point read from each multi-station or gridded file.
    pub selected: Vec<SelectedInfo>,
}

/// Read an NDBC spectral file: swden (plain or gzipped) or realtime `.data_spec`.
pub(crate) fn read_ndbc_any(path: &Path) -> Result<NdbcSwden> {
    let text = read_text_maybe_gz(path)?;
    let first = text
        .lines()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    if first.is_some_and(|l| l.contains('(')) {
        parse_data_spec(&text, path)
    } else {
        parse_swden(&text, path)
    }
}

/// Parse NDBC's realtime `.data_spec` layout: `YYYY MM DD hh mm sep_freq d1 (f1) d2 (f2)
/// ...` (lines starting with `#` are headers). Records keep the file's order (newest first).
pub(crate) fn parse_data_spec(text: &str, file: &Path) -> Result<NdbcSwden> {
    let mut out = NdbcSwden {
        file: file.to_path_buf(),
        freq_hz: Vec::new(),
        records: Vec::new(),
        skipped: Vec::new(),
    };
    let mut row_index = 0;
    for (i, l) in text.lines().enumerate() {
        let line = i + 1;
        let t = l.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = t.split_whitespace().collect();
        if f.len() < 10 || !(f.len() - 6).is_multiple_of(2) {
            return Err(Error::parse(
                file,
                line,
                "row",
                format!(
                    "expected YYYY MM DD hh mm sep_freq then density (freq) pairs, found {} fields",
                    f.len()
                ),
            ));
        }
        let names = ["YYYY", "MM", "DD", "hh", "mm"];
        let mut d = [0u32; 5];
        for k in 0..5 {
            d[k] = f[k].parse().map_err(|_| {
                Error::parse(file, line, names[k], format!("not an integer: `{}`", f[k]))
            })?;
        }
        let ts = format!(
            "{:04}-{:02}-{:02} {:02}:{:02}",
            d[0], d[1], d[2], d[3], d[4]
        );
        parse_iso8601(&ts)
            .map_err(|e| Error::parse(file, line, "date", e.to_string()).because(e))?;
        let (freq, dens, missing) = data_spec_pairs(&f[6..], line, file)?;
        if missing > 0 {
            out.skipped.push(SkippedRecord {
                timestamp: ts,
                row_index,
                line,
                reason: format!(
                    "missing value (99/999/9999) at {missing} of {} frequencies",
                    freq.len()
                ),
            });
        } else {
            let w = mhkit_bin_widths(&freq);
            let spectrum = Spectrum::measured(freq.clone(), dens, Some(w))
                .map_err(|e| Error::parse(file, line, "row", e.to_string()).because(e))?;
            if out.freq_hz.is_empty() {
                out.freq_hz = freq;
            }
            out.records.push(NdbcRecord {
                timestamp: ts,
                row_index,
                line,
                spectrum,
            });
        }
        row_index += 1;
    }
    if out.records.is_empty() && out.skipped.is_empty() {
        return Err(Error::parse(file, 1, "row", "no records"));
    }
    Ok(out)
}

/// The `density (freq)` pairs of a `.data_spec` row (line `line`): frequencies, densities and
/// the number of missing-value codes.
fn data_spec_pairs(
    pairs: &[&str],
    line: usize,
    file: &Path,
) -> Result<(Vec<f64>, Vec<f64>, usize)> {
    let (mut freq, mut dens, mut missing) = (Vec::new(), Vec::new(), 0usize);
    for (j, pair) in pairs.chunks(2).enumerate() {
        let col = format!("pair {}", j + 1);
        let v: f64 = pair[0].parse().map_err(|_| {
            Error::parse(
                file,
                line,
                &col,
                format!("density not a number: `{}`", pair[0]),
            )
        })?;
        let fr = pair[1]
            .strip_prefix('(')
            .and_then(|s| s.strip_suffix(')'))
            .and_then(|s| s.parse::<f64>().ok())
            .ok_or_else(|| {
                Error::parse(
                    file,
                    line,
                    &col,
                    format!("frequency must be `(number)`, got `{}`", pair[1]),
                )
            })?;
        if !v.is_finite() || (v < 0.0) {
            return Err(Error::parse(file, line, &col, format!("bad density {v}")));
        }
        if crate::sea::ndbc::is_missing(v) {
            missing += 1;
        }
        freq.push(fr);
        dens.push(v);
    }
    Ok((freq, dens, missing))
}

/// One raw record before weighting: its `weight_s` holds the cap of its table.
type Raw = SeaRecord;

/// The records of a spectral reader's `fs` (file `path`, number `fi`) inside the window; what
/// it selected in the file goes to `selected`.
fn spectral_records(
    path: &Path,
    fi: usize,
    fs: FileSpectra,
    flt: &Filter,
    out: &mut Vec<Raw>,
    sk: &mut Vec<SkippedInfo>,
    selected: &mut Vec<SelectedInfo>,
) -> Result<()> {
    let time = |t: i64, index: usize| {
        check_record_time(t)
            .map_err(|e| Error::parse(path, index, "time", format!("record {index}: {e}")))
    };
    for r in fs.records {
        if flt.keeps(time(r.time_s, r.index)?) {
            out.push(SeaRecord {
                time_s: r.time_s,
                file: fi,
                line: r.index,
                sea: RecordSea::Measured(Box::new(r.spectrum)),
                te_given_s: None,
                weight_s: flt.max_weight_s,
            });
        }
    }
    for (t, index, reason) in fs.skipped {
        if flt.keeps(time(t, index)?) {
            sk.push(SkippedInfo {
                time_utc: format_iso8601(t),
                file: path.to_path_buf(),
                line: index,
                reason,
            });
        }
    }
    if !fs.selected.is_empty() {
        selected.push(SelectedInfo {
            file: path.to_path_buf(),
            selected: fs.selected,
        });
    }
    Ok(())
}

fn ndbc_records(
    path: &Path,
    fi: usize,
    flt: &Filter,
    out: &mut Vec<Raw>,
    sk: &mut Vec<SkippedInfo>,
) -> Result<()> {
    let d = read_ndbc_any(path)?;
    let time = |ts: &str, line: usize| {
        parse_iso8601(ts)
            .and_then(check_record_time)
            .map_err(|e| Error::parse(path, line, "date", e.to_string()).because(e))
    };
    for r in d.records {
        let t = time(&r.timestamp, r.line)?;
        if flt.keeps(t) {
            out.push(SeaRecord {
                time_s: t,
                file: fi,
                line: r.line,
                sea: RecordSea::Measured(Box::new(r.spectrum)),
                te_given_s: None,
                weight_s: flt.max_weight_s,
            });
        }
    }
    for s in d.skipped {
        let t = time(&s.timestamp, s.line)?;
        if flt.keeps(t) {
            sk.push(SkippedInfo {
                time_utc: format_iso8601(t),
                file: path.to_path_buf(),
                line: s.line,
                reason: s.reason,
            });
        }
    }
    Ok(())
}

impl RecordSet {
    /// Read every `[[records]]` table of the sea-state file `file`.
    pub fn load(tables: &[RecordsToml], file: &Path) -> Result<RecordSet> {
        let base = file.parent().unwrap_or(Path::new(""));
        let (mut raw, mut skipped, mut files) = (Vec::new(), Vec::new(), Vec::new());
        let mut selected = Vec::new();
        for (ti, t) in tables.iter().enumerate() {
            let key = format!("records[{ti}]");
            let flt = Filter::of(t, file, &key)?;
            t.check_keys(file, &key)?;
            if t.files.is_empty() {
                return Err(Error::invalid(file, format!("{key}.files"), "empty list"));
            }
            for (j, f) in t.files.iter().enumerate() {
                let p = base.join(f);
                if let Some(why) = crate::input::why_not_regular(&p, "not found") {
                    return Err(Error::invalid(
                        file,
                        format!("{key}.files[{j}]"),
                        format!("{} {why}", p.display()),
                    ));
                }
                let fi = files.len();
                files.push(p.clone());
                match t.kind {
                    RecordKind::Ndbc => ndbc_records(&p, fi, &flt, &mut raw, &mut skipped)?,
                    RecordKind::Swan => {
                        let fs = crate::sea::swan::read(&p, t.station.as_ref())?;
                        spectral_records(&p, fi, fs, &flt, &mut raw, &mut skipped, &mut selected)?
                    }
                    RecordKind::Ww3 | RecordKind::Era5 | RecordKind::NdbcNc | RecordKind::Cdip => {
                        let fs = crate::sea::nc_records::read(&p, t)?;
                        spectral_records(&p, fi, fs, &flt, &mut raw, &mut skipped, &mut selected)?
                    }
                    RecordKind::Csv => {
                        csv_records(&p, fi, t.columns.as_ref(), &flt, &mut raw, &mut skipped)?
                    }
                }
            }
        }
        if raw.is_empty() {
            return Err(Error::invalid(file, "records", format!("no records used ({} skipped for missing values, the rest outside the window or months)", skipped.len())));
        }
        raw.sort_by_key(|r| r.time_s);
        skipped.sort_by(|a, b| a.time_utc.cmp(&b.time_utc));
        for w in raw.windows(2) {
            if w[1].time_s / 60 == w[0].time_s / 60 {
                return Err(Error::invalid(
                    file,
                    "records",
                    format!(
                        "two records at {}: {}:{} and {}:{}",
                        format_iso8601(w[0].time_s),
                        files[w[0].file].display(),
                        w[0].line,
                        files[w[1].file].display(),
                        w[1].line
                    ),
                ));
            }
        }
        let mut set = Self::weighted(raw, skipped, files);
        set.selected = selected;
        Ok(set)
    }

    fn weighted(raw: Vec<Raw>, skipped: Vec<SkippedInfo>, files: Vec<PathBuf>) -> RecordSet {
        let mut steps: Vec<i64> = raw.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
        steps.sort_unstable();
        let median = if steps.is_empty() {
            3600.0
        } else {
            steps[steps.len() / 2] as f64
        };
        let mut gaps = Vec::new();
        // Weighted in place (the records are the largest thing a long record study holds).
        let mut records = raw;
        for i in 0..records.len() {
            let next = records.get(i + 1).map(|r| r.time_s);
            let r = &mut records[i];
            let dt = next.map_or(median, |t| (t - r.time_s) as f64);
            if let Some(t) = next.filter(|_| dt > 1.5 * median) {
                gaps.push(Gap {
                    after_utc: format_iso8601(r.time_s),
                    before_utc: format_iso8601(t),
                    hours: dt / 3600.0,
                });
            }
            r.weight_s = dt.min(r.weight_s);
        }
        records.shrink_to_fit();
        RecordSet {
            files,
            records,
            skipped,
            gaps,
            median_step_s: median,
            selected: Vec::new(),
        }
    }

    /// Sum of the duration weights [s].
    pub(crate) fn total_weight_s(&self) -> f64 {
        self.records.iter().map(|r| r.weight_s).sum()
    }
}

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

use std::io::Read;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::sea::ndbc::{parse_swden, NdbcRecord, NdbcSwden, SkippedRecord};
use crate::sea::records_csv::{csv_records, CsvColumns};
use crate::sea::spectrum::{mhkit_bin_widths, Spectrum};
use crate::sea::utc::{check_record_time, format_iso8601, month_of, parse_iso8601};

/// Largest decompressed size of one record file [bytes].
pub const MAX_RECORD_FILE_BYTES: u64 = 1 << 30;

/// Which reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RecordKind {
    /// NDBC swden (plain or gzipped) or realtime `.data_spec`.
    Ndbc,
    /// Parametric hindcast CSV.
    Csv,
    /// WAVEWATCH III spectral NetCDF (`efth`).
    Ww3,
    /// ERA5 / ECMWF 2-D spectra NetCDF (`d2fd`).
    Era5,
    /// NDBC's NetCDF archive (`spectral_wave_density`).
    NdbcNc,
    /// SWAN `.spec` ASCII.
    Swan,
    /// CDIP NetCDF (`waveEnergyDensity`).
    Cdip,
}

impl RecordKind {
    /// The keys of a `[[records]]` table that only some kinds read, and whether this kind
    /// reads each.
    fn reads(self, key: &str) -> bool {
        match key {
            "columns" => self == RecordKind::Csv,
            "station" => matches!(self, RecordKind::Ww3 | RecordKind::Swan),
            "latitude" | "longitude" => self == RecordKind::Era5,
            _ => true,
        }
    }
}

/// A station of a multi-station file: its 0-based index or its name.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum StationRef {
    Index(usize),
    Name(String),
}

/// The 0-based index of the station `want` (index or name) among the `n` stations (or
/// locations: `what`) of the file `path`, whose names are `names`; `None` only when there is
/// one.
pub(crate) fn station_index(
    path: &Path,
    names: &[String],
    n: usize,
    want: Option<&StationRef>,
    what: &str,
) -> Result<usize> {
    let err = |why: String| Err(Error::invalid(path, "station", why));
    match want {
        None if n == 1 => Ok(0),
        None => err(format!(
            "the file holds {n} {what} {names:?}: give `station` (0-based index or name)"
        )),
        Some(StationRef::Index(i)) if *i < n => Ok(*i),
        Some(StationRef::Index(i)) => err(format!(
            "station {i} asked for, the file has {n} {what} (0-based)"
        )),
        Some(StationRef::Name(s)) => match names.iter().position(|x| x == s) {
            Some(i) => Ok(i),
            None => err(format!("no station named `{s}` (the file has {names:?})")),
        },
    }
}

/// One spectrum of a record file, before the window.
#[derive(Debug)]
pub struct FileRecord {
    pub(crate) time_s: i64,
    /// 1-based position of the record in the file (its time index).
    pub(crate) index: usize,
    pub(crate) spectrum: Spectrum,
}

/// The spectra of a record file: what each spectral reader returns.
#[derive(Debug)]
pub struct FileSpectra {
    pub(crate) records: Vec<FileRecord>,
    /// (time, 1-based index, reason) of each record missing values.
    pub(crate) skipped: Vec<(i64, usize, String)>,
    /// What was selected in the file (station, grid point), for the summary.
    pub(crate) selected: String,
}

impl FileSpectra {
    pub(crate) fn new(selected: String) -> FileSpectra {
        FileSpectra {
            records: Vec::new(),
            skipped: Vec::new(),
            selected,
        }
    }

    pub(crate) fn skip(&mut self, time_s: i64, index: usize, reason: String) {
        self.skipped.push((time_s, index, reason));
    }
}

/// A `[[records]]` table as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RecordsToml {
    pub kind: RecordKind,
    /// Paths relative to the sea-state file.
    pub files: Vec<PathBuf>,
    /// First time used (ISO 8601 UTC, inclusive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// Last time used (ISO 8601 UTC, exclusive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub end: Option<String>,
    /// Months used (1-12); all when absent.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub months: Option<Vec<u32>>,
    /// Cap on a record's duration weight [s] (default 10800).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_weight_s: Option<f64>,
    /// `kind = "csv"`: the file's own header names (extra columns then ignored).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub columns: Option<CsvColumns>,
    /// `kind = "ww3"`, `"swan"`: the station (0-based index, or its name in a WW3 file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station: Option<StationRef>,
    /// `kind = "era5"`: the grid point nearest this latitude [degrees north].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latitude: Option<f64>,
    /// `kind = "era5"`: the grid point nearest this longitude [degrees east, modulo 360].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub longitude: Option<f64>,
}

impl RecordsToml {
    /// Refuse a key this kind does not read, and a latitude or longitude out of range.
    fn check_keys(&self, file: &Path, key: &str) -> Result<()> {
        let given = [
            ("columns", self.columns.is_some()),
            ("station", self.station.is_some()),
            ("latitude", self.latitude.is_some()),
            ("longitude", self.longitude.is_some()),
        ];
        if let Some((k, _)) = given.iter().find(|(k, g)| *g && !self.kind.reads(k)) {
            return Err(Error::invalid(
                file,
                format!("{key}.{k}"),
                format!("not read by kind = \"{}\"", self.kind.name()),
            ));
        }
        for (k, v, range) in [
            (
                "latitude",
                self.latitude,
                crate::config::limits::Range::closed(-90.0, 90.0),
            ),
            (
                "longitude",
                self.longitude,
                crate::config::limits::Range::closed(-360.0, 360.0),
            ),
        ] {
            if let Some(v) = v.filter(|v| !range.contains(*v)) {
                return Err(Error::invalid(file, format!("{key}.{k}"), range.reason(v)));
            }
        }
        if self.latitude.is_some() != self.longitude.is_some() {
            return Err(Error::invalid(
                file,
                format!("{key}.latitude"),
                "give latitude and longitude together",
            ));
        }
        Ok(())
    }
}

impl RecordKind {
    /// The kind's name as written.
    pub fn name(self) -> &'static str {
        match self {
            RecordKind::Ndbc => "ndbc",
            RecordKind::Csv => "csv",
            RecordKind::Ww3 => "ww3",
            RecordKind::Era5 => "era5",
            RecordKind::NdbcNc => "ndbc_nc",
            RecordKind::Swan => "swan",
            RecordKind::Cdip => "cdip",
        }
    }
}

/// The sea of one record.
#[derive(Debug, Clone, PartialEq)]
pub enum RecordSea {
    /// A measured spectrum (boxed: a CSV record's row stays small).
    Measured(Box<Spectrum>),
    /// A JONSWAP spectrum on the default grid; `gamma` `None` = DNV rule.
    Jonswap {
        hs_m: f64,
        tp_s: f64,
        gamma: Option<f64>,
    },
}

/// One record used.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaRecord {
    /// Seconds since 1970-01-01 UTC.
    pub time_s: i64,
    /// Index into [`RecordSet::files`].
    pub file: usize,
    /// 1-based line.
    pub line: usize,
    pub sea: RecordSea,
    /// The hindcast's own Te when its CSV gives `te_s`.
    pub te_given_s: Option<f64>,
    /// Duration weight [s].
    pub weight_s: f64,
}

/// A record skipped for missing values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SkippedInfo {
    pub time_utc: String,
    pub file: PathBuf,
    pub line: usize,
    pub reason: String,
}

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

/// The window, months and weight cap of a `[[records]]` table.
pub(crate) struct Filter {
    start: Option<i64>,
    end: Option<i64>,
    months: Option<Vec<u32>>,
    pub(crate) max_weight_s: f64,
}

impl Filter {
    /// Whether the record at `t` is used.
    pub(crate) fn keeps(&self, t: i64) -> bool {
        self.start.is_none_or(|s| t >= s)
            && self.end.is_none_or(|e| t < e)
            && self
                .months
                .as_ref()
                .is_none_or(|m| m.contains(&month_of(t)))
    }
}

fn filter_of(t: &RecordsToml, file: &Path, key: &str) -> Result<Filter> {
    let time = |k: &str, v: &Option<String>| {
        v.as_deref()
            .map(parse_iso8601)
            .transpose()
            .map_err(|e| Error::invalid(file, format!("{key}.{k}"), e.to_string()))
    };
    let (start, end) = (time("start", &t.start)?, time("end", &t.end)?);
    if let (Some(s), Some(e)) = (start, end) {
        if e <= s {
            return Err(Error::invalid(
                file,
                format!("{key}.end"),
                "must be after start",
            ));
        }
    }
    if let Some(m) = &t.months {
        if m.is_empty() {
            return Err(Error::invalid(
                file,
                format!("{key}.months"),
                "months must be a non-empty list of 1..12",
            ));
        }
        if let Some(i) = m.iter().position(|m| !(1..=12).contains(m)) {
            return Err(Error::invalid(
                file,
                format!("{key}.months[{i}]"),
                format!("months must be a non-empty list of 1..12, got {m:?}"),
            ));
        }
    }
    let max_weight_s = t.max_weight_s.unwrap_or(10_800.0);
    let range = crate::config::limits::Range::positive(1e7);
    if !range.contains(max_weight_s) {
        return Err(Error::invalid(
            file,
            format!("{key}.max_weight_s"),
            range.reason(max_weight_s),
        ));
    }
    Ok(Filter {
        start,
        end,
        months: t.months.clone(),
        max_weight_s,
    })
}

/// Read a text file, gunzipping it when it starts with the gzip magic bytes.
pub(crate) fn read_text_maybe_gz(path: &Path) -> Result<String> {
    // A regular file of at most the limit (from its metadata, before reading), read in
    // bounded lines (`crate::input`).
    let (f, len) = crate::input::open_bounded(path, MAX_RECORD_FILE_BYTES)?;
    let mut head = [0u8; 2];
    let gz = {
        let mut r = &f;
        r.read(&mut head).map_err(|e| Error::io(path, e))? == 2 && head == [0x1f, 0x8b]
    };
    let (f, _) = crate::input::open_bounded(path, MAX_RECORD_FILE_BYTES)?;
    let bytes = if gz {
        let unzip = flate2::read::MultiGzDecoder::new(f);
        crate::input::read_capped(path, unzip, len, MAX_RECORD_FILE_BYTES)
    } else {
        crate::input::read_capped(path, f, len, MAX_RECORD_FILE_BYTES)
    }?;
    String::from_utf8(bytes).map_err(|e| {
        Error::parse(
            path,
            0,
            "file",
            format!(
                "not UTF-8 text ({e}); gzip is read when the file starts with the gzip magic bytes"
            ),
        )
    })
}

/// Read an NDBC spectral file: swden (plain or gzipped) or realtime `.data_spec`.
pub fn read_ndbc_any(path: &Path) -> Result<NdbcSwden> {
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
pub fn parse_data_spec(text: &str, file: &Path) -> Result<NdbcSwden> {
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
        parse_iso8601(&ts).map_err(|e| Error::parse(file, line, "date", e.to_string()))?;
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
                .map_err(|e| Error::parse(file, line, "row", e.to_string()))?;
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
            .map_err(|e| Error::parse(path, line, "date", e.to_string()))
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
            let flt = filter_of(t, file, &key)?;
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
    pub fn total_weight_s(&self) -> f64 {
        self.records.iter().map(|r| r.weight_s).sum()
    }
}

//! The `[[records]]` table of a sea-state file as written (`docs/sea-states.md`): which
//! reader ([`RecordKind`]), its files, the window, months and weight cap ([`Filter`]), and the
//! keys only some kinds read (the station of a multi-station file, the grid point of a gridded
//! one, the hindcast CSV's own column names). Every reader is handed this table; none
//! imports another.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::limits::Range;
use crate::error::{Error, Result};
use crate::sea::utc::{month_of, parse_iso8601};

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
    pub(crate) fn check_keys(&self, file: &Path, key: &str) -> Result<()> {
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
            ("latitude", self.latitude, Range::closed(-90.0, 90.0)),
            ("longitude", self.longitude, Range::closed(-360.0, 360.0)),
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

/// `[records.columns]`: the hindcast CSV's own header names.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CsvColumns {
    /// Header of the time column.
    pub time: String,
    /// Header of the spectral significant wave height Hm0 [m].
    pub hm0: String,
    /// Header of the peak period [s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tp: Option<String>,
    /// Header of the energy period [s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub te: Option<String>,
    /// Header of the JONSWAP peak-enhancement factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<String>,
    /// CF units of a numeric time column (`hours since 1900-01-01 00:00:00`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_units: Option<String>,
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

impl Filter {
    /// The filter of the table `t` (at `key` of the sea-state file `file`), its window,
    /// months and weight cap checked.
    pub(crate) fn of(t: &RecordsToml, file: &Path, key: &str) -> Result<Filter> {
        let time = |k: &str, v: &Option<String>| {
            v.as_deref()
                .map(parse_iso8601)
                .transpose()
                .map_err(|e| Error::invalid(file, format!("{key}.{k}"), e.to_string()).because(e))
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
        let range = Range::positive(1e7);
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
}

//! The rows every record reader returns: the spectra of one file before the window
//! ([`FileSpectra`]) and the records used and skipped ([`SeaRecord`], [`SkippedInfo`]).

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::sea::spectrum::Spectrum;

/// One spectrum of a record file, before the window.
#[derive(Debug)]
pub(crate) struct FileRecord {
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
    /// Index into [`RecordSet::files`](crate::sea::records::RecordSet::files).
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

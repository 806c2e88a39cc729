//! Sea-state files (`sea-states/*.toml`): a named set of sea states, each with an
//! occurrence and a spectrum. See `docs/sea-states.md` for the format.
//!
//! ```toml
//! name = "Example"
//! description = "optional"
//! source = "optional"
//!
//! [[sea_state]]
//! name = "Hs 1.5 Tp 8"
//! hours_per_year = 1200          # or `probability = 0.137`; one kind per file
//! spectrum = "jonswap"           # jonswap | pierson_moskowitz | ndbc | csv
//! hs_m = 1.5
//! tp_s = 8.0
//! gamma = 3.3                    # optional: DNV-RP-C205 default when absent
//! renormalise = true             # optional, default false
//!
//! [[sea_state]]
//! name = "measured"
//! hours_per_year = 10
//! spectrum = "ndbc"
//! file = "data/ndbc.txt"         # relative to this file
//! record = "2018-01-01 00:40"    # timestamp or 0-based data-row index
//! ```
//!
//! Occurrences are normalised: `probability_i = occ_i / sum(occ)` and
//! `hours_per_year_i = probability_i * 8766` (8766 h = 365.25 d). Unknown keys, keys that
//! do not belong to the chosen spectrum, mixed occurrence kinds, negative occurrences or a
//! zero total, Hs/Tp not positive, gamma outside [1, 10] and missing or unreadable
//! spectrum files are errors that name the file, the sea state and the key. Measured
//! spectra are read when the file is loaded.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::limits::Range;
use crate::error::{Error, Result};
use crate::sea::csv_spectrum::read_csv_spectrum;
use crate::sea::ndbc::{read_swden, NdbcSwden};
use crate::sea::records::{RecordSet, RecordsToml};
use crate::sea::spectrum::check_gamma;
use crate::sea::spectrum_spec::check_on_grid_variance;
pub use crate::sea::spectrum_spec::{default_grid_hz, RecordRef, ResolvedSpectrum, SpectrumSpec};

/// Hours per (Julian) year used to convert probabilities to hours: 365.25 x 24.
pub(crate) const HOURS_PER_YEAR: f64 = 8766.0;

/// Spectrum kind keyword of a sea state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpectrumKind {
    /// JONSWAP (hs_m, tp_s, gamma?, renormalise?).
    Jonswap,
    /// Pierson-Moskowitz (hs_m, tp_s).
    PiersonMoskowitz,
    /// NDBC swden record (file, record).
    Ndbc,
    /// CSV spectrum (file).
    Csv,
}

/// The raw `[[sea_state]]` table as written in the file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaStateToml {
    /// Sea-state name.
    pub name: String,
    /// Occurrence in hours per year.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hours_per_year: Option<f64>,
    /// Occurrence as a probability (or any relative weight).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probability: Option<f64>,
    /// Spectrum kind.
    pub spectrum: SpectrumKind,
    /// Significant wave height (m), parametric spectra.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hs_m: Option<f64>,
    /// Peak period (s), parametric spectra.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tp_s: Option<f64>,
    /// JONSWAP peak-enhancement factor.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gamma: Option<f64>,
    /// JONSWAP: scale to m0 = Hs^2/16 exactly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub renormalise: Option<bool>,
    /// Spectrum file (ndbc, csv), relative to the sea-state file.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// NDBC record.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub record: Option<RecordRef>,
}

/// The raw file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeaStateFileToml {
    /// Name of the set.
    pub name: String,
    /// Free-text description.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Provenance of the data.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub source: Option<String>,
    /// The sea states.
    #[serde(default)]
    pub sea_state: Vec<SeaStateToml>,
    /// Record sources (NDBC files, hindcast CSV): each record one sea state.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub records: Vec<RecordsToml>,
}

/// One validated sea state.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaState {
    /// 0-based position in the file (use it for [`crate::sea::synthesis::stream_index`]).
    pub index: u32,
    /// Name.
    pub name: String,
    /// Normalised probability of occurrence (sums to 1 over the file).
    pub probability: f64,
    /// Normalised occurrence in hours per year (sums to 8766 over the file).
    pub hours_per_year: f64,
    /// The occurrence exactly as given in the file.
    pub occurrence_given: f64,
    /// The spectrum.
    pub spectrum: SpectrumSpec,
}

/// How occurrences are given in a file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OccurrenceKind {
    /// `hours_per_year`.
    HoursPerYear,
    /// `probability`.
    Probability,
}

/// A validated sea-state file.
#[derive(Debug, Clone, PartialEq)]
pub struct SeaStateSet {
    /// The file read.
    pub file: PathBuf,
    /// Name of the set.
    pub name: String,
    /// Description.
    pub description: Option<String>,
    /// Provenance.
    pub source: Option<String>,
    /// How occurrences were given.
    pub occurrence_kind: OccurrenceKind,
    /// Sum of the occurrences as given (hours or probability).
    pub occurrence_total_given: f64,
    /// The sea states, in file order (empty for a record file).
    pub sea_states: Vec<SeaState>,
    /// The records of `[[records]]` tables (then `sea_states` is empty).
    pub records: Option<RecordSet>,
}

impl SeaStateSet {
    /// The files the set was read from: the sea-state file, each measured spectrum's file and
    /// every record file.
    pub fn input_files(&self) -> Vec<PathBuf> {
        let spectra = self.sea_states.iter().filter_map(|s| match &s.spectrum {
            SpectrumSpec::Ndbc { file, .. } | SpectrumSpec::Csv { file, .. } => Some(file.clone()),
            SpectrumSpec::Jonswap { .. } | SpectrumSpec::PiersonMoskowitz { .. } => None,
        });
        let records = self.records.iter().flat_map(|r| r.files.iter().cloned());
        std::iter::once(self.file.clone())
            .chain(spectra)
            .chain(records)
            .collect()
    }

    /// Read and validate a sea-state file (reads the measured spectra it references).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        Self::from_raw(Self::read_raw(path)?, path)
    }

    /// Read and parse a sea-state file without validating its entries (nothing it references
    /// is read): its `[[sea_state]]` tables are counted and bounded ([`MAX_SEA_STATES`]) so
    /// that a caller can check the sizes they set before [`SeaStateSet::from_raw`].
    pub(crate) fn read_raw(path: &Path) -> Result<SeaStateFileToml> {
        let text = crate::config::read_text(path)?;
        let raw: SeaStateFileToml = crate::config::parse_toml(path, &text)?;
        check_count(&raw, path)?;
        Ok(raw)
    }

    /// Parse and validate TOML text; `file` labels errors and relative paths resolve
    /// against its directory.
    pub fn from_toml_str(text: &str, file: &Path) -> Result<Self> {
        let raw: SeaStateFileToml = crate::config::parse_toml(file, text)?;
        Self::from_raw(raw, file)
    }

    /// Validate an already-deserialised file.
    pub fn from_raw(raw: SeaStateFileToml, file: &Path) -> Result<Self> {
        check_count(&raw, file)?;
        if !raw.records.is_empty() {
            return Self::of_records(raw, file);
        }
        if raw.sea_state.is_empty() {
            return Err(Error::invalid(
                file,
                "sea_state",
                "no [[sea_state]] tables and no [[records]] sources",
            ));
        }
        let base = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut kind = None;
        let mut ndbc_cache: HashMap<PathBuf, NdbcSwden> = HashMap::new();
        let mut states = Vec::with_capacity(raw.sea_state.len());
        for (i, s) in raw.sea_state.iter().enumerate() {
            let err = |k: &str, r: String| {
                Error::invalid(file, format!("sea_state[{i}] ({}).{k}", s.name), r)
            };
            let (k_here, occurrence) = occurrence_of(s, &err)?;
            if kind.is_some_and(|k0| k0 != k_here) {
                return Err(err(
                    k_here.key(),
                    "occurrence kinds are mixed in this file (use hours_per_year everywhere or probability everywhere)".into(),
                ));
            }
            kind = Some(k_here);
            check_spectrum_keys(s, &err)?;
            let spectrum = spectrum_of(s, &base, &mut ndbc_cache, &err)?;
            check_on_grid_variance(&spectrum).map_err(|r| err("tp_s", r))?;
            check_not_calm(&spectrum).map_err(|(k, r)| err(k, r))?;
            states.push(SeaState {
                index: i as u32,
                name: s.name.clone(),
                probability: 0.0,
                hours_per_year: 0.0,
                occurrence_given: occurrence,
                spectrum,
            });
        }
        let kind = kind.expect("at least one sea state");
        let total: f64 = states.iter().map(|s| s.occurrence_given).sum();
        if !total.is_finite() || total <= 0.0 {
            return Err(Error::invalid(
                file,
                format!("sea_state[*].{}", kind.key()),
                "occurrences sum to zero",
            ));
        }
        for s in &mut states {
            s.probability = s.occurrence_given / total;
            s.hours_per_year = s.probability * HOURS_PER_YEAR;
        }
        Ok(SeaStateSet {
            file: file.to_path_buf(),
            name: raw.name,
            description: raw.description,
            source: raw.source,
            occurrence_kind: kind,
            occurrence_total_given: total,
            sea_states: states,
            records: None,
        })
    }

    /// A file of `[[records]]` sources (no `[[sea_state]]` tables).
    fn of_records(raw: SeaStateFileToml, file: &Path) -> Result<Self> {
        if !raw.sea_state.is_empty() {
            return Err(Error::invalid(
                file,
                "records",
                "give either [[sea_state]] tables or [[records]] sources, not both",
            ));
        }
        let set = RecordSet::load(&raw.records, file)?;
        Ok(SeaStateSet {
            file: file.to_path_buf(),
            name: raw.name,
            description: raw.description,
            source: raw.source,
            occurrence_kind: OccurrenceKind::HoursPerYear,
            occurrence_total_given: set.total_weight_s() / 3600.0,
            sea_states: Vec::new(),
            records: Some(set),
        })
    }
}

/// Most `[[sea_state]]` tables of one file (a scatter diagram of 0.5 m Hs by 0.5 s Tp bins
/// up to 30 m and 40 s has 4,800 cells).
pub const MAX_SEA_STATES: usize = 10_000;

/// The file's `[[sea_state]]` tables are at most [`MAX_SEA_STATES`], counted before any is
/// validated or any spectrum file read.
fn check_count(raw: &SeaStateFileToml, file: &Path) -> Result<()> {
    if raw.sea_state.len() > MAX_SEA_STATES {
        return Err(Error::invalid(
            file,
            "sea_state",
            format!(
                "{} [[sea_state]] tables, above the limit of {MAX_SEA_STATES} per file",
                raw.sea_state.len()
            ),
        ));
    }
    Ok(())
}

/// An error at key `k` of one sea state.
type StateError<'a> = dyn Fn(&str, String) -> Error + 'a;

impl OccurrenceKind {
    /// The key that gives it.
    fn key(self) -> &'static str {
        match self {
            OccurrenceKind::HoursPerYear => "hours_per_year",
            OccurrenceKind::Probability => "probability",
        }
    }
}

/// The occurrence of sea state `s` and how it is given: finite, non-negative, at most
/// [`MAX_HOURS_PER_YEAR`] hours or [`MAX_RELATIVE_WEIGHT`].
fn occurrence_of(s: &SeaStateToml, err: &StateError) -> Result<(OccurrenceKind, f64)> {
    let (kind, v) = match (s.hours_per_year, s.probability) {
        (Some(h), None) => (OccurrenceKind::HoursPerYear, h),
        (None, Some(p)) => (OccurrenceKind::Probability, p),
        (Some(_), Some(_)) => {
            return Err(err(
                "probability",
                "give either hours_per_year or probability, not both".into(),
            ))
        }
        (None, None) => {
            return Err(err(
                "hours_per_year",
                "missing occurrence: give hours_per_year or probability".into(),
            ))
        }
    };
    if !(v.is_finite() && v >= 0.0) {
        return Err(err(
            kind.key(),
            format!("must be finite and non-negative, got {v}"),
        ));
    }
    let most = match kind {
        OccurrenceKind::HoursPerYear => MAX_HOURS_PER_YEAR,
        OccurrenceKind::Probability => MAX_RELATIVE_WEIGHT,
    };
    if v > most {
        return Err(err(kind.key(), format!("must be at most {most}, got {v}")));
    }
    Ok((kind, v))
}

/// Only the keys of the sea state's spectrum kind are given.
fn check_spectrum_keys(s: &SeaStateToml, err: &StateError) -> Result<()> {
    let allowed: &[&str] = match s.spectrum {
        SpectrumKind::Jonswap => &["hs_m", "tp_s", "gamma", "renormalise"],
        SpectrumKind::PiersonMoskowitz => &["hs_m", "tp_s"],
        SpectrumKind::Ndbc => &["file", "record"],
        SpectrumKind::Csv => &["file"],
    };
    let present = [
        ("hs_m", s.hs_m.is_some()),
        ("tp_s", s.tp_s.is_some()),
        ("gamma", s.gamma.is_some()),
        ("renormalise", s.renormalise.is_some()),
        ("file", s.file.is_some()),
        ("record", s.record.is_some()),
    ];
    for (k, p) in present {
        if p && !allowed.contains(&k) {
            return Err(err(
                k,
                format!(
                    "not a key of spectrum = \"{}\" (allowed: {})",
                    kind_name(s.spectrum),
                    allowed.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Range of a parametric `hs_m` [m].
const HS_M: Range = Range::positive(crate::sea::spectrum::MAX_HS_M);
/// Range of a parametric `tp_s` [s].
const TP_S: Range = Range::positive(crate::sea::spectrum::MAX_TP_S);

/// The spectrum of sea state `s` (measured files resolved against `base`, NDBC files read
/// once into `ndbc_cache`).
fn spectrum_of(
    s: &SeaStateToml,
    base: &Path,
    ndbc_cache: &mut HashMap<PathBuf, NdbcSwden>,
    err: &StateError,
) -> Result<SpectrumSpec> {
    let in_range = |k: &str, v: Option<f64>, range: Range| -> Result<f64> {
        let v = v.ok_or_else(|| err(k, "missing".into()))?;
        if !range.contains(v) {
            return Err(err(k, range.reason(v)));
        }
        Ok(v)
    };
    let resolve_file = || -> Result<PathBuf> {
        let f = s
            .file
            .as_ref()
            .ok_or_else(|| err("file", "missing".into()))?;
        let p = base.join(f);
        if let Some(why) = crate::input::why_not_regular(&p, "not found") {
            return Err(err("file", format!("spectrum file {} {why}", p.display())));
        }
        Ok(p)
    };
    Ok(match s.spectrum {
        SpectrumKind::Jonswap => {
            let hs_m = in_range("hs_m", s.hs_m, HS_M)?;
            let tp_s = in_range("tp_s", s.tp_s, TP_S)?;
            if let Some(g) = s.gamma {
                check_gamma(g).map_err(|e| err("gamma", e.to_string()).because(e))?;
            }
            SpectrumSpec::Jonswap {
                hs_m,
                tp_s,
                gamma: s.gamma,
                renormalise: s.renormalise.unwrap_or(false),
            }
        }
        SpectrumKind::PiersonMoskowitz => SpectrumSpec::PiersonMoskowitz {
            hs_m: in_range("hs_m", s.hs_m, HS_M)?,
            tp_s: in_range("tp_s", s.tp_s, TP_S)?,
        },
        SpectrumKind::Ndbc => {
            let p = resolve_file()?;
            let record = s
                .record
                .clone()
                .ok_or_else(|| err("record", "missing".into()))?;
            if !ndbc_cache.contains_key(&p) {
                let d = read_swden(&p).map_err(|e| err("file", e.to_string()).because(e))?;
                ndbc_cache.insert(p.clone(), d);
            }
            ndbc_spectrum(&ndbc_cache[&p], p, record, err)?
        }
        SpectrumKind::Csv => {
            let p = resolve_file()?;
            let spectrum =
                read_csv_spectrum(&p).map_err(|e| err("file", e.to_string()).because(e))?;
            SpectrumSpec::Csv { file: p, spectrum }
        }
    })
}

/// The `record` of the NDBC file `d` (read from `file`), or why it is not there.
fn ndbc_spectrum(
    d: &NdbcSwden,
    file: PathBuf,
    record: RecordRef,
    err: &StateError,
) -> Result<SpectrumSpec> {
    let found = match &record {
        RecordRef::Index(ix) => d.by_row_index(*ix),
        RecordRef::Timestamp(t) => d.by_timestamp(t),
    };
    let Some(rec) = found else {
        let why = match &record {
            RecordRef::Index(ix) => d.skipped_reason(None, Some(*ix)),
            RecordRef::Timestamp(t) => d.skipped_reason(Some(t), None),
        };
        return Err(err(
            "record",
            match why {
                Some(w) => format!("record {record} of {} was skipped: {w}", file.display()),
                None => format!("record {record} not found in {}", file.display()),
            },
        ));
    };
    Ok(SpectrumSpec::Ndbc {
        timestamp: rec.timestamp.clone(),
        spectrum: rec.spectrum.clone(),
        file,
        record,
    })
}

/// A measured spectrum with no energy (every density 0) is a calm: it has no period (Te =
/// m-1/m0 is 0/0), so it cannot be a scatter sea state; a `[[records]]` study uses calms.
/// `Err` gives the key (`record` or `file`) and the reason.
fn check_not_calm(spec: &SpectrumSpec) -> std::result::Result<(), (&'static str, String)> {
    let (key, s, what) = match spec {
        SpectrumSpec::Ndbc {
            spectrum,
            file,
            record,
            ..
        } => (
            "record",
            spectrum,
            format!("record {record} of {}", file.display()),
        ),
        SpectrumSpec::Csv { spectrum, file } => ("file", spectrum, file.display().to_string()),
        _ => return Ok(()),
    };
    if crate::sea::metrics::moment(s, 0) > 0.0 {
        return Ok(());
    }
    Err((
        key,
        format!(
            "{what} has no energy (every density 0): a calm has no period and is refused as a \
             scatter sea state (a [[records]] study uses calms)"
        ),
    ))
}

/// Largest `hours_per_year` of one sea state (a leap year).
const MAX_HOURS_PER_YEAR: f64 = 8784.0;
/// Largest `probability` (a relative weight; normalised over the file).
const MAX_RELATIVE_WEIGHT: f64 = 1e12;
fn kind_name(k: SpectrumKind) -> &'static str {
    match k {
        SpectrumKind::Jonswap => "jonswap",
        SpectrumKind::PiersonMoskowitz => "pierson_moskowitz",
        SpectrumKind::Ndbc => "ndbc",
        SpectrumKind::Csv => "csv",
    }
}

impl SeaState {
    /// Sample this sea state's spectrum (see [`SpectrumSpec::build`]); errors name the
    /// sea state.
    pub fn spectrum(&self, freq_hz: &[f64]) -> Result<ResolvedSpectrum> {
        self.spectrum.build(freq_hz).map_err(|e| {
            Error::value(
                format!("sea_state[{}] ({})", self.index, self.name),
                e.to_string(),
            )
        })
    }
}

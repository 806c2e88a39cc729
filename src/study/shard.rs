//! Past one machine: `wavepump study FILE --shard I/N --out DIR` evaluates only shard I
//! (0-based) of N of the study's items (records, or (sea state, realisation) pairs of a
//! scatter study; contiguous blocks `[I n / N, (I + 1) n / N)`) and writes
//! `DIR/shard-I-of-N.json`; `wavepump merge OUT DIR...` checks the set (every shard once,
//! one version, the same SHA-256 of every input file, which must still match) and every row
//! (its hash, finite numbers inside the documented ranges, record times and weights those of
//! the study), and writes exactly the outputs of a one-machine run (timing fields aside).
//! Results cross the file as Rust's shortest round-trip decimal text, so merged numbers are
//! bit-identical. Format: `docs/shards.md`.

use crate::content_hash::{FileHash, Hasher};
use crate::error::{Error, Result};
use crate::report::output::write_json_atomic;
use crate::report::rows::{self, fields_of, Float};
use crate::sea::records::{RecordSet, SeaRecord};
use crate::sea::utc::format_iso8601;
use crate::sea::SeaStateSet;
use crate::study::config::{load_study, Study};
use crate::study::evaluate::sea_state_stats;
use crate::study::evaluate::{
    build_excitation, evaluate_items, ExcitationSettings, RealisationStats, StateExcitation,
};
use crate::study::output::write_study;
use crate::study::record_study::{
    record_result, record_set, record_timing, write_record_study, RecordStudyResult,
};
use crate::study::records::{evaluate_records, RecordFigures, RecordRow, RECORD_FIGURES};
use crate::study::run::{progress_bar, scatter_result, StudyResult, Timing};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Format tag of a shard file.
pub const SHARD_FORMAT: &str = "wavepump-shard-3";

/// Largest shard file `merge` reads [bytes]: 1 GiB.
pub const MAX_SHARD_FILE_BYTES: u64 = 1 << 30;

/// Largest shard count N (a merge keeps a slot per shard; `I x items / N` stays exact).
pub const MAX_SHARDS: usize = 100_000;

/// Which shard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShardSpec {
    pub index: usize,
    pub count: usize,
}

impl ShardSpec {
    /// Parse `I/N`: I is 0-based (0 <= I < N); `N/N` is taken as `0/N`, so that 1-based
    /// numbering (1..=N, as Slurm arrays started at 1 or Playwright's `--shard` count) also
    /// gives each shard exactly once.
    pub fn parse(text: &str) -> Result<ShardSpec> {
        let bad = |reason: &str| Error::value("--shard", format!("`{text}`: {reason}"));
        let (i, n) = text
            .split_once('/')
            .ok_or_else(|| bad("expected I/N (0-based I), e.g. 0/4, or auto"))?;
        let number = |v: &str, what: &str| {
            v.trim().parse::<usize>().map_err(|e| {
                Error::failed(
                    format!("--shard `{text}`"),
                    format!("{what} is not a number"),
                    e,
                )
            })
        };
        let (index, count) = (number(i, "I")?, number(n, "N")?);
        let index = if index == count { 0 } else { index };
        Self::new(index, count).map_err(|reason| bad(&reason))
    }

    /// Shard `index` of `count`, or why not.
    fn new(index: usize, count: usize) -> std::result::Result<ShardSpec, String> {
        if count == 0 || index >= count {
            return Err(format!(
                "shard index {index} must be in 0..{count} (0-based, N >= 1)"
            ));
        }
        if count > MAX_SHARDS {
            return Err(format!(
                "{count} shards is above the limit of {MAX_SHARDS} (AWS Batch arrays hold 10,000 jobs)"
            ));
        }
        Ok(ShardSpec { index, count })
    }

    /// `auto`: Slurm (task ids `SLURM_ARRAY_TASK_MIN` (0 when unset), min + step, ... with
    /// the step `SLURM_ARRAY_TASK_STEP` (1 when unset): shard (id - min) / step of
    /// `SLURM_ARRAY_TASK_COUNT`) or AWS Batch (`AWS_BATCH_JOB_ARRAY_INDEX` of `count`). A
    /// `count` (`--shard-count`) other than `SLURM_ARRAY_TASK_COUNT` is refused naming both.
    pub fn auto(env: &dyn Fn(&str) -> Option<String>, count: Option<usize>) -> Result<ShardSpec> {
        let bad = |reason: String| Error::value("--shard auto", reason);
        if let Some(slurm) = SlurmTask::from_env(env)? {
            let n = match (slurm.count, count) {
                (Some(n), Some(c)) if n != c => {
                    return Err(bad(format!(
                        "--shard-count {c} conflicts with SLURM_ARRAY_TASK_COUNT={n}: give one"
                    )))
                }
                (Some(n), _) | (None, Some(n)) => n,
                (None, None) => {
                    return Err(bad(
                        "SLURM_ARRAY_TASK_COUNT is not set (give --shard-count N)".into(),
                    ))
                }
            };
            return Self::new(slurm.index()?, n).map_err(bad);
        }
        if let Some(id) = env_number(env, "AWS_BATCH_JOB_ARRAY_INDEX")? {
            let n = count.ok_or_else(|| {
                bad("on AWS Batch it needs --shard-count N (the array size)".into())
            })?;
            return Self::new(id, n).map_err(bad);
        }
        Err(bad(
            "neither SLURM_ARRAY_TASK_ID nor AWS_BATCH_JOB_ARRAY_INDEX is set".into(),
        ))
    }

    /// `--shard TEXT` (`auto` or `I/N`) with `--shard-count` and the array variables of
    /// `env`. An explicit `I/N` is refused, naming both, when `--shard-count` or the
    /// environment says otherwise: N against `--shard-count` and `SLURM_ARRAY_TASK_COUNT`,
    /// I against the task's shard index and its raw id (either numbering is accepted, so
    /// `--shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT` works on a 1-based array).
    pub fn resolve(
        text: &str,
        count: Option<usize>,
        env: &dyn Fn(&str) -> Option<String>,
    ) -> Result<ShardSpec> {
        if text == "auto" {
            return Self::auto(env, count);
        }
        let spec = Self::parse(text)?;
        let conflict = |theirs: String| {
            Err(Error::value(
                "--shard",
                format!("`{text}` conflicts with {theirs}: give one"),
            ))
        };
        if let Some(c) = count.filter(|c| *c != spec.count) {
            return conflict(format!("--shard-count {c}"));
        }
        let given: usize = text
            .split('/')
            .next()
            .unwrap_or("")
            .trim()
            .parse()
            .unwrap_or(0);
        if let Some(slurm) = SlurmTask::from_env(env)? {
            if let Some(n) = slurm.count.filter(|n| *n != spec.count) {
                return conflict(format!("SLURM_ARRAY_TASK_COUNT={n}"));
            }
            let index = slurm.index()?;
            if given != index && given != slurm.id && spec.index != index {
                return conflict(format!(
                    "SLURM_ARRAY_TASK_ID={} (shard {index} of the array)",
                    slurm.id
                ));
            }
        } else if let Some(id) = env_number(env, "AWS_BATCH_JOB_ARRAY_INDEX")? {
            if id != spec.index && id != given {
                return conflict(format!("AWS_BATCH_JOB_ARRAY_INDEX={id}"));
            }
        }
        Ok(spec)
    }

    /// Items `[I n / N, (I + 1) n / N)` of `n`.
    pub fn range(&self, n: usize) -> std::ops::Range<usize> {
        // In u128: `n` may come from a shard file, and I x n must not wrap.
        let at = |i: usize| (i as u128 * n as u128 / self.count as u128) as usize;
        at(self.index)..at(self.index + 1)
    }

    /// `shard-I-of-N.json`.
    pub fn file_name(&self) -> String {
        format!("shard-{}-of-{}.json", self.index, self.count)
    }
}

/// The number in the variable `key` of `env`, if set.
fn env_number(env: &dyn Fn(&str) -> Option<String>, key: &str) -> Result<Option<usize>> {
    env(key)
        .map(|v| {
            v.trim()
                .parse::<usize>()
                .map_err(|e| Error::failed("--shard", format!("{key}=`{v}` is not a number"), e))
        })
        .transpose()
}

/// A Slurm array task: `SLURM_ARRAY_TASK_ID`, `_MIN`, `_STEP` and `_COUNT`.
struct SlurmTask {
    id: usize,
    min: usize,
    step: usize,
    count: Option<usize>,
}

impl SlurmTask {
    fn from_env(env: &dyn Fn(&str) -> Option<String>) -> Result<Option<SlurmTask>> {
        let Some(id) = env_number(env, "SLURM_ARRAY_TASK_ID")? else {
            return Ok(None);
        };
        Ok(Some(SlurmTask {
            id,
            min: env_number(env, "SLURM_ARRAY_TASK_MIN")?.unwrap_or(0),
            step: env_number(env, "SLURM_ARRAY_TASK_STEP")?.unwrap_or(1),
            count: env_number(env, "SLURM_ARRAY_TASK_COUNT")?,
        }))
    }

    /// (id - min) / step, refused unless whole and non-negative.
    fn index(&self) -> Result<usize> {
        let bad = |reason: String| Error::value("--shard auto", reason);
        let (id, min, step) = (self.id, self.min, self.step);
        let off = id.checked_sub(min).ok_or_else(|| {
            bad(format!(
                "SLURM_ARRAY_TASK_ID={id} is below SLURM_ARRAY_TASK_MIN={min}"
            ))
        })?;
        if step == 0 || off % step != 0 {
            return Err(bad(format!(
                "SLURM_ARRAY_TASK_ID={id} is not SLURM_ARRAY_TASK_MIN={min} plus a multiple of SLURM_ARRAY_TASK_STEP={step}"
            )));
        }
        Ok(off / step)
    }
}

/// What a shard holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShardKind {
    Records,
    Scatter,
}

/// A shard file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    pub format: String,
    pub version: String,
    /// The study file as given to `wavepump study` (merge reads it from there when it
    /// exists, so the outputs name it as a one-machine run does) ...
    pub study_file: PathBuf,
    /// ... else from its absolute path.
    pub study_file_absolute: PathBuf,
    /// SHA-256 of the `sha256` of [`ShardFile::inputs`], one per line (`\n` after each):
    /// equal exactly when every input is.
    pub fingerprint: String,
    /// Every file the study reads ([`Study::input_files`]) with its size and SHA-256.
    pub inputs: Vec<FileHash>,
    pub kind: ShardKind,
    pub shard: usize,
    pub shards: usize,
    pub items: usize,
    pub first: usize,
    pub end: usize,
    pub wall_s: f64,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
    /// SHA-256 of the rows as text: each row's fields joined by `,`, `\n` after every row
    /// (`jq -r '.rows[] | join(",")' FILE | sha256sum`).
    pub rows_sha256: String,
}

/// The size and SHA-256 of every input file of the study.
pub(crate) fn input_hashes(study: &Study) -> Result<Vec<FileHash>> {
    study
        .input_files()
        .iter()
        .map(|f| FileHash::of(f))
        .collect()
}

/// The fingerprint of `inputs` (see [`ShardFile::fingerprint`]).
pub(crate) fn fingerprint(inputs: &[FileHash]) -> String {
    let mut h = Hasher::default();
    for f in inputs {
        h.update(f.sha256.as_bytes());
        h.update(b"\n");
    }
    h.finish()
}

/// The hash of `rows` (see [`ShardFile::rows_sha256`]).
pub(crate) fn rows_hash(rows: &[Vec<String>]) -> String {
    let mut h = Hasher::default();
    for r in rows {
        h.update(r.join(",").as_bytes());
        h.update(b"\n");
    }
    h.finish()
}

/// The time column of a records shard row.
#[derive(Debug, Default, Serialize)]
struct ShardTime {
    time_s: i64,
}

/// The last column of a records shard row: 1 when short of the required flow, else 0.
#[derive(Debug, Default, Serialize)]
struct ShardShortfall {
    shortfall: u8,
}

/// A row of a records shard: the time, the figures of `records.csv`, the shortfall flag.
type RecordShardRow = (ShardTime, RecordFigures, ShardShortfall);

/// A row of a scatter shard: one (sea state, realisation) item's statistics.
#[derive(Debug, Default, Serialize)]
struct StatsRow {
    mean_flow_m3_s: Float,
    mean_hydraulic_power_w: Float,
    peak_rod_force_n: Float,
    min_abs_chamber_pressure_pa: Float,
    min_free_chamber_pressure_pa: Float,
    cavitation_time_fraction: Float,
    impacts_per_hour: Float,
    stuck_time_fraction: Float,
    stroke_used_m: Float,
    duration_s: Float,
    leakage_share: Float,
}

/// How many columns a [`StatsRow`] has.
const STATS_COUNT: usize = 11;

impl From<&RealisationStats> for StatsRow {
    fn from(s: &RealisationStats) -> Self {
        StatsRow {
            mean_flow_m3_s: Float(s.mean_flow_m3_s),
            mean_hydraulic_power_w: Float(s.mean_hydraulic_power_w),
            peak_rod_force_n: Float(s.peak_rod_force_n),
            min_abs_chamber_pressure_pa: Float(s.min_abs_chamber_pressure_pa),
            min_free_chamber_pressure_pa: Float(s.min_free_chamber_pressure_pa),
            cavitation_time_fraction: Float(s.cavitation_time_fraction),
            impacts_per_hour: Float(s.impacts_per_hour),
            stuck_time_fraction: Float(s.stuck_time_fraction),
            stroke_used_m: Float(s.stroke_used_m),
            duration_s: Float(s.duration_s),
            leakage_share: Float(s.leakage_share),
        }
    }
}

fn record_fields(r: &RecordRow) -> Result<Vec<String>> {
    let time = ShardTime { time_s: r.time_s };
    let flag = ShardShortfall {
        shortfall: u8::from(r.shortfall),
    };
    Ok(fields_of(&(time, RecordFigures::from(r), flag))?)
}

fn stats_fields(s: &RealisationStats) -> Result<Vec<String>> {
    Ok(fields_of(&StatsRow::from(s))?)
}

/// The documented range of a shard column: a finite number from `lo` (excluded when
/// `lo_open`) to `hi` (either may be infinite: finite is then the only bound).
#[derive(Debug, Clone, Copy)]
struct Bound {
    lo: f64,
    lo_open: bool,
    hi: f64,
}

impl Bound {
    const fn closed(lo: f64, hi: f64) -> Bound {
        Bound {
            lo,
            lo_open: false,
            hi,
        }
    }

    const fn positive(hi: f64) -> Bound {
        Bound {
            lo: 0.0,
            lo_open: true,
            hi,
        }
    }

    const NON_NEGATIVE: Bound = Bound::closed(0.0, f64::INFINITY);
    const FINITE: Bound = Bound::closed(f64::NEG_INFINITY, f64::INFINITY);
    const FRACTION: Bound = Bound::closed(0.0, 1.0);

    fn check(&self, v: f64) -> std::result::Result<f64, String> {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        if v.is_finite() && above && v <= self.hi {
            return Ok(v);
        }
        let open = if self.lo_open { '(' } else { '[' };
        let close = if self.hi.is_finite() { ']' } else { ')' };
        Err(format!(
            "{v} is not a finite number in {open}{}, {}{close}",
            self.lo, self.hi
        ))
    }
}

/// The ranges of the [`RecordFigures`] columns in a records shard (`docs/shards.md`).
const RECORD_BOUNDS: [Bound; RECORD_FIGURES] = [
    Bound::closed(0.0, 30.0),
    Bound::closed(0.0, 100.0),
    Bound::closed(0.0, 100.0),
    Bound::NON_NEGATIVE,
    Bound::positive(1e7),
    Bound::closed(0.0, 10.0),
    Bound::NON_NEGATIVE,
    Bound::NON_NEGATIVE,
    Bound::NON_NEGATIVE,
    Bound::FRACTION,
];

/// The ranges of the [`StatsRow`] columns for `study` (`docs/shards.md`).
fn stats_bounds(study: &Study) -> [Bound; STATS_COUNT] {
    [
        Bound::closed(0.0, 10.0),
        Bound::NON_NEGATIVE,
        Bound::NON_NEGATIVE,
        Bound::FINITE,
        Bound::FINITE,
        Bound::FRACTION,
        Bound::NON_NEGATIVE,
        Bound::FRACTION,
        Bound::closed(0.0, study.pump.params.cylinder_length_m),
        Bound::positive(study.settings.duration_s),
        Bound::FRACTION,
    ]
}

/// Where a row sits: its shard file, its row in the file and its item of the study.
struct RowAt<'a> {
    file: &'a Path,
    row: usize,
    item: usize,
}

impl RowAt<'_> {
    fn err(&self, column: &str, reason: impl Into<String>) -> Error {
        Error::data(
            self.file,
            format!("row {} (item {}), column `{column}`", self.row, self.item),
            format!("{}: refused", reason.into()),
        )
    }

    /// The numbers of `fields`, each finite and inside the bound of its column.
    fn numbers(&self, fields: &[String], columns: &[String], bounds: &[Bound]) -> Result<Vec<f64>> {
        fields
            .iter()
            .zip(columns.iter().zip(bounds))
            .map(|(x, (c, b))| {
                let v = x
                    .parse::<f64>()
                    .map_err(|_| self.err(c, format!("`{x}` is not a number")))?;
                b.check(v).map_err(|reason| self.err(c, reason))
            })
            .collect()
    }

    fn count(&self, fields: &[String], n: usize) -> Result<()> {
        if fields.len() != n {
            return Err(self.err("*", format!("has {} fields, expected {n}", fields.len())));
        }
        Ok(())
    }
}

/// A records row, checked against the study's record `rec` (time, weight) and itself
/// (capture width P/J, shortfall below `required_min`).
fn record_of(at: &RowAt, f: &[String], rec: &SeaRecord, required_min: f64) -> Result<RecordRow> {
    let n = RECORD_FIGURES;
    at.count(f, n + 2)?;
    let time_s: i64 = f[0]
        .parse()
        .map_err(|_| at.err("time_s", format!("`{}` is not a whole second", f[0])))?;
    if time_s != rec.time_s {
        return Err(at.err(
            "time_s",
            format!(
                "{time_s} is not the time of the study's record {} ({}, {})",
                at.item,
                rec.time_s,
                format_iso8601(rec.time_s)
            ),
        ));
    }
    let v = at.numbers(
        &f[1..=n],
        &columns_of(ShardKind::Records)[1..=n],
        &RECORD_BOUNDS,
    )?;
    let mut figures = [0.0; RECORD_FIGURES];
    figures.copy_from_slice(&v);
    let row = RecordRow::from_figures(time_s, figures, f[n + 1] == "1");
    if row.duration_weight_s.to_bits() != rec.weight_s.to_bits() {
        let got = row.duration_weight_s;
        return Err(at.err(
            "duration_weight_s",
            format!("{got} is not the record's weight {} s", rec.weight_s),
        ));
    }
    let j = row.energy_flux_w_m;
    let cw = if j > 0.0 { row.mean_power_w / j } else { 0.0 };
    if row.capture_width_m.to_bits() != cw.to_bits() {
        let got = row.capture_width_m;
        return Err(at.err(
            "capture_width_m",
            format!("{got} is not mean_power_w / energy_flux_w_m = {cw}"),
        ));
    }
    let short = row.mean_flow_m3_s < required_min;
    if f[n + 1] != u8::from(short).to_string() {
        return Err(at.err(
            "shortfall",
            format!(
                "`{}` does not say whether mean_flow_m3_s is below {required_min} (expected {})",
                f[n + 1],
                u8::from(short)
            ),
        ));
    }
    Ok(row)
}

fn stats_of(at: &RowAt, f: &[String], bounds: &[Bound; STATS_COUNT]) -> Result<RealisationStats> {
    at.count(f, STATS_COUNT)?;
    let v = at.numbers(f, &columns_of(ShardKind::Scatter), bounds)?;
    Ok(RealisationStats {
        mean_flow_m3_s: v[0],
        mean_hydraulic_power_w: v[1],
        peak_rod_force_n: v[2],
        min_abs_chamber_pressure_pa: v[3],
        min_free_chamber_pressure_pa: v[4],
        cavitation_time_fraction: v[5],
        impacts_per_hour: v[6],
        stuck_time_fraction: v[7],
        stroke_used_m: v[8],
        duration_s: v[9],
        leakage_share: v[10],
    })
}

/// Number of items of a study.
pub fn item_count(study: &Study) -> usize {
    match &study.sea_states.records {
        Some(r) => r.records.len(),
        None => study.sea_states.sea_states.len() * study.settings.realisations as usize,
    }
}

/// What [`run_shard`] did.
#[derive(Debug, Clone, PartialEq)]
pub enum ShardOutcome {
    Written(PathBuf),
    AlreadyFinished(PathBuf),
}

/// Evaluate shard `spec` of the study and write `out/shard-I-of-N.json`; a finished shard of
/// the same study and version is left as it is.
pub fn run_shard(
    study: &Study,
    spec: ShardSpec,
    out: &Path,
    progress: bool,
) -> Result<ShardOutcome> {
    refuse_table_mode(study)?;
    let path = out.join(spec.file_name());
    let inputs = input_hashes(study)?;
    let fp = fingerprint(&inputs);
    if finished(&path, spec, &fp) {
        return Ok(ShardOutcome::AlreadyFinished(path));
    }
    let n = item_count(study);
    let range = spec.range(n);
    let t0 = Instant::now();
    let bar = progress_bar(progress, range.len(), "items", "shard");
    let (kind, columns, rows): (_, _, Vec<Vec<String>>) = match &study.sea_states.records {
        Some(set) => {
            let rows = evaluate_records(study, set, range.clone(), Some(&bar))?;
            (
                ShardKind::Records,
                columns_of(ShardKind::Records),
                rows.iter().map(record_fields).collect::<Result<_>>()?,
            )
        }
        None => {
            let set = build_excitation(
                &study.sea_states,
                &|f| study.drive.transfer(f),
                &ExcitationSettings::of(&study.settings),
            )?;
            let bodies: Vec<_> = set
                .states
                .iter()
                .map(|st| study.drive.body(st.tp_s))
                .collect();
            let stats = evaluate_items(&study.pump, &bodies, &set, range.clone(), Some(&bar))?;
            (
                ShardKind::Scatter,
                columns_of(ShardKind::Scatter),
                stats.iter().map(stats_fields).collect::<Result<_>>()?,
            )
        }
    };
    bar.finish_and_clear();
    crate::report::output::ensure_dir(out)?;
    let file = ShardFile {
        format: SHARD_FORMAT.into(),
        version: env!("CARGO_PKG_VERSION").into(),
        study_file: study.path.clone(),
        study_file_absolute: std::fs::canonicalize(&study.path)
            .unwrap_or_else(|_| study.path.clone()),
        fingerprint: fp,
        inputs,
        kind,
        shard: spec.index,
        shards: spec.count,
        items: n,
        first: range.start,
        end: range.end,
        wall_s: t0.elapsed().as_secs_f64(),
        columns,
        rows_sha256: rows_hash(&rows),
        rows,
    };
    write_json_atomic(&path, &file)?;
    Ok(ShardOutcome::Written(path))
}

/// A whole shard file of this version for `spec` at `path`, of the inputs of fingerprint
/// `fp` and with its rows' hash: a resubmitted task leaves it. Any other (inputs changed,
/// another version, an edited or partial file) is recomputed.
fn finished(path: &Path, spec: ShardSpec, fp: &str) -> bool {
    read_shard(path).is_ok_and(|old| {
        old.fingerprint == fp
            && old.version == env!("CARGO_PKG_VERSION")
            && (old.shard, old.shards) == (spec.index, spec.count)
            && old.rows_sha256 == rows_hash(&old.rows)
    })
}

/// Read a shard file.
pub(crate) fn read_shard(path: &Path) -> Result<ShardFile> {
    let text = crate::input::read_text(path, MAX_SHARD_FILE_BYTES)?;
    let s: ShardFile = serde_json::from_str(&text)
        .map_err(|e| Error::failed(format!("shard {}", path.display()), "not a shard file", e))?;
    if s.format != SHARD_FORMAT {
        return Err(Error::data(
            path,
            "format",
            format!("`{}`, expected `{SHARD_FORMAT}`", s.format),
        ));
    }
    Ok(s)
}

/// The shard files of `dirs` (`shard-*-of-*.json`), sorted by name.
fn shard_files(dirs: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for d in dirs {
        let mut here = Vec::new();
        for e in std::fs::read_dir(d).map_err(|e| Error::io(d, e))? {
            let p = e.map_err(|e| Error::io(d, e))?.path();
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            if name.starts_with("shard-") && name.ends_with(".json") {
                here.push(p);
            }
        }
        if here.is_empty() {
            return Err(refused(format!(
                "shard directory {} holds no shard-I-of-N.json",
                d.display()
            )));
        }
        out.extend(here);
    }
    out.sort();
    Ok(out)
}

/// A merge refused for `reason`.
fn refused(reason: String) -> Error {
    Error::model("merge", reason)
}

/// Check a complete, consistent set and return the shards in order.
pub(crate) fn check_set(files: &[PathBuf]) -> Result<Vec<(PathBuf, ShardFile)>> {
    let shards: Vec<(PathBuf, ShardFile)> = files
        .iter()
        .map(|p| read_shard(p).map(|s| (p.clone(), s)))
        .collect::<Result<_>>()?;
    let Some((p0, s0)) = shards.first() else {
        return Err(refused("no shard files given".into()));
    };
    ShardSpec::new(s0.shard, s0.shards).map_err(|reason| Error::data(p0, "shard", reason))?;
    let mut slots: Vec<Option<&PathBuf>> = vec![None; s0.shards];
    for (p, s) in &shards {
        check_same_run(p0, s0, p, s)?;
        check_rows(p, s)?;
        let r = ShardSpec::new(s.shard, s.shards)
            .map_err(|reason| Error::data(p, "shard", reason))?
            .range(s.items);
        if (s.first, s.end) != (r.start, r.end) || s.rows.len() != r.len() {
            return Err(refused(format!(
                "shard {}: holds items {}..{} ({} rows), shard {}/{} is {}..{}",
                p.display(),
                s.first,
                s.end,
                s.rows.len(),
                s.shard,
                s.shards,
                r.start,
                r.end
            )));
        }
        if let Some(other) = slots[s.shard] {
            return Err(refused(format!(
                "shard {}/{} given twice: {} and {}",
                s.shard,
                s.shards,
                other.display(),
                p.display()
            )));
        }
        slots[s.shard] = Some(p);
    }
    if let Some(i) = slots.iter().position(|s| s.is_none()) {
        return Err(refused(format!(
            "shard {i}/{} (shard-{i}-of-{}.json) is missing from the set",
            s0.shards, s0.shards
        )));
    }
    let mut shards = shards;
    shards.sort_by_key(|(_, s)| s.shard);
    Ok(shards)
}

/// The columns of a shard of `kind`: the fields of its row type.
fn columns_of(kind: ShardKind) -> Vec<String> {
    match kind {
        ShardKind::Records => rows::columns_of::<RecordShardRow>(),
        ShardKind::Scatter => rows::columns_of::<StatsRow>(),
    }
}

/// The shard `s` (file `p`) has its kind's columns and the rows its hash says.
fn check_rows(p: &Path, s: &ShardFile) -> Result<()> {
    if s.columns != columns_of(s.kind) {
        return Err(Error::data(
            p,
            "columns",
            format!(
                "`{}`, expected `{}`: refused",
                s.columns.join(","),
                columns_of(s.kind).join(",")
            ),
        ));
    }
    let h = rows_hash(&s.rows);
    if h != s.rows_sha256 {
        return Err(Error::data(
            p,
            "rows",
            format!(
                "their SHA-256 is {h}, the file records {} (rows edited, reordered, added or removed since the shard was written): refused",
                s.rows_sha256
            ),
        ));
    }
    Ok(())
}

/// Shard `s` (file `p`) is of the same version, study, inputs and shard count as `s0` (file
/// `p0`).
fn check_same_run(p0: &Path, s0: &ShardFile, p: &Path, s: &ShardFile) -> Result<()> {
    let differs = |what: &str, a: &str, b: &str| {
        Err(refused(format!(
            "shard {} is of another {what} ({b}) than {} ({a}): refused",
            p.display(),
            p0.display()
        )))
    };
    if s.version != s0.version {
        return differs("version", &s0.version, &s.version);
    }
    if s.study_file_absolute != s0.study_file_absolute || s.items != s0.items || s.kind != s0.kind {
        return differs(
            "study",
            &s0.study_file.display().to_string(),
            &s.study_file.display().to_string(),
        );
    }
    let labels = [p0, p].map(|f| format!("in {}", f.display()));
    if let Some(why) = inputs_differ(&s0.inputs, &s.inputs, [&labels[0], &labels[1]]) {
        return Err(refused(format!(
            "the shards were run on different inputs: {why} (a file changed between array tasks; rerun the shards): refused"
        )));
    }
    if s.fingerprint != s0.fingerprint || s.fingerprint != fingerprint(&s.inputs) {
        return Err(Error::data(
            p,
            "fingerprint",
            format!(
                "`{}` is not the fingerprint of its inputs (`{}`): refused",
                s.fingerprint,
                fingerprint(&s.inputs)
            ),
        ));
    }
    if s.shards != s0.shards {
        return differs("shard count", &s0.shards.to_string(), &s.shards.to_string());
    }
    Ok(())
}

/// How the input lists `a` and `b` (named `labels`: two shards, or the shards' record and
/// the files now) differ, naming the file; `None` when every hash is the same.
fn inputs_differ(a: &[FileHash], b: &[FileHash], labels: [&str; 2]) -> Option<String> {
    for (x, y) in a.iter().zip(b) {
        if x.sha256 != y.sha256 || x.bytes != y.bytes {
            return Some(format!(
                "input file {} has SHA-256 {} ({} bytes) {}, {} ({} bytes) {}",
                y.path.display(),
                x.sha256,
                x.bytes,
                labels[0],
                y.sha256,
                y.bytes,
                labels[1]
            ));
        }
    }
    let name = |l: &[FileHash]| {
        l.iter()
            .map(|f| f.path.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    (a.len() != b.len()).then(|| {
        format!(
            "{} input files ({}) against {} ({})",
            a.len(),
            name(a),
            b.len(),
            name(b)
        )
    })
}

/// Every input file of the merged `study` still has the hash the shards recorded (`p0`,
/// `s0`: the first shard).
fn check_inputs_unchanged(study: &Study, p0: &Path, s0: &ShardFile) -> Result<()> {
    let now = input_hashes(study)?;
    let recorded = format!("recorded in {}", p0.display());
    match inputs_differ(&s0.inputs, &now, [&recorded, "now"]) {
        None => Ok(()),
        Some(why) => Err(refused(format!(
            "the study {} or a file it reads changed since the shards were run: {why}: refused",
            s0.study_file.display()
        ))),
    }
}

fn scatter_headers(sea: &SeaStateSet) -> Result<Vec<StateExcitation>> {
    let grid = crate::sea::sea_state::default_grid_hz();
    sea.sea_states
        .iter()
        .map(|st| Ok(StateExcitation::header(st, &st.spectrum(&grid)?.spectrum)))
        .collect()
}

/// What [`merge`] wrote.
pub enum Merged {
    Records(Box<Study>, Box<RecordStudyResult>),
    Scatter(Box<Study>, Box<StudyResult>),
}

/// Merge the shards of `dirs` and write the one-machine outputs into `out`.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<Merged> {
    let shards = check_set(&shard_files(dirs)?)?;
    let (p0, s0) = &shards[0];
    let path = if s0.study_file.is_file() {
        &s0.study_file
    } else {
        &s0.study_file_absolute
    };
    let study = load_study(path)?;
    check_inputs_unchanged(&study, p0, s0)?;
    if s0.items != item_count(&study) {
        return Err(refused(format!(
            "the shards hold {} items, study {} has {}: refused",
            s0.items,
            s0.study_file.display(),
            item_count(&study)
        )));
    }
    let wall: f64 = shards.iter().map(|(_, s)| s.wall_s).sum();
    match s0.kind {
        ShardKind::Records => {
            let set = record_set(&study)?;
            let rows = record_rows(&study, set, &shards)?;
            let timing = record_timing(&study, rows.len(), wall);
            let r = record_result(&study, set, rows, timing);
            write_record_study(&study, &r, out)?;
            Ok(Merged::Records(Box::new(study), Box::new(r)))
        }
        ShardKind::Scatter => {
            let bounds = stats_bounds(&study);
            let stats: Vec<RealisationStats> = rows_at(&shards)
                .map(|(at, r)| stats_of(&at, r, &bounds))
                .collect::<Result<_>>()?;
            let r = merged_scatter(&study, &stats, wall)?;
            write_study(&study, &r, out)?;
            Ok(Merged::Scatter(Box::new(study), Box::new(r)))
        }
    }
}

/// Every row of the ordered `shards` with its place.
fn rows_at(shards: &[(PathBuf, ShardFile)]) -> impl Iterator<Item = (RowAt<'_>, &[String])> {
    shards.iter().flat_map(|(p, s)| {
        s.rows.iter().enumerate().map(move |(i, r)| {
            let at = RowAt {
                file: p,
                row: i,
                item: s.first + i,
            };
            (at, r.as_slice())
        })
    })
}

/// The checked rows of a records merge (item `k` is the study's record `k`).
fn record_rows(
    study: &Study,
    set: &RecordSet,
    shards: &[(PathBuf, ShardFile)],
) -> Result<Vec<RecordRow>> {
    let q_min = study.settings.required_min_flow_m3_s;
    rows_at(shards)
        .map(|(at, r)| record_of(&at, r, &set.records[at.item], q_min))
        .collect()
}

/// The scatter study's result from the merged items' statistics (state-major order).
fn merged_scatter(study: &Study, stats: &[RealisationStats], wall_s: f64) -> Result<StudyResult> {
    let heads = scatter_headers(&study.sea_states)?;
    let n = study.settings.realisations as usize;
    let per_state = heads
        .iter()
        .enumerate()
        .map(|(k, h)| sea_state_stats(&study.pump, h, &stats[k * n..(k + 1) * n]))
        .collect();
    let hours = record_timing(study, heads.len(), wall_s).simulated_hours;
    let timing = Timing {
        threads: rayon::current_num_threads(),
        excitation_s: 0.0,
        monte_carlo_s: wall_s,
        regular_s: 0.0,
        total_s: wall_s,
        simulated_hours: hours,
        simulated_hours_per_wall_s: hours / wall_s,
    };
    scatter_result(study, per_state, timing)
}

/// Table mode is not sharded: its grid adapts to every record's parameters and to the
/// check's errors over the whole record, so no shard can build its part alone.
fn refuse_table_mode(study: &Study) -> Result<()> {
    if study.evaluation == crate::study::table::Evaluation::Table {
        return Err(Error::invalid(
            &study.path,
            "study.evaluation",
            "\"table\" cannot be run with --shard (the table adapts to all records and its check at once); run it whole on one machine, or shard the study with evaluation = \"exact\"",
        ));
    }
    Ok(())
}

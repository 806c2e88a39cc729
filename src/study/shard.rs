//! Past one machine: `wavepump study FILE --shard I/N --out DIR` evaluates only shard I
//! (0-based) of N of the study's items (records, or (sea state, realisation) pairs of a
//! scatter study; contiguous blocks `[I n / N, (I + 1) n / N)`) and writes
//! `DIR/shard-I-of-N.json`; `wavepump merge OUT DIR...` checks the set (every shard once,
//! one study fingerprint, one version) and writes exactly the outputs of a one-machine run
//! (timing fields aside). Results cross the file as Rust's shortest round-trip decimal text,
//! so merged numbers are bit-identical. Format: `docs/shards.md`.

use crate::error::{Error, Result};
use crate::report::output::{format_f64, write_json_atomic};
use crate::sea::SeaStateSet;
use crate::study::config::{load_study, Study};
use crate::study::evaluate::{
    build_excitation, evaluate_items, ExcitationSettings, RealisationStats, StateExcitation,
};
use crate::study::montecarlo::summarise;
use crate::study::output::{progress_bar, scatter_result, write_study, Timing};
use crate::study::record_study::{
    record_result, record_set, record_timing, write_record_study, RecordStudyResult,
};
use crate::study::records::{evaluate_records, RecordRow, RECORD_FIGURE_COLUMNS};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Format tag of a shard file.
pub const SHARD_FORMAT: &str = "wavepump-shard-1";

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

    /// `auto`: Slurm (`SLURM_ARRAY_TASK_ID` minus `SLURM_ARRAY_TASK_MIN` if set, of
    /// `SLURM_ARRAY_TASK_COUNT`) or AWS Batch (`AWS_BATCH_JOB_ARRAY_INDEX` of `count`).
    pub fn auto(env: &dyn Fn(&str) -> Option<String>, count: Option<usize>) -> Result<ShardSpec> {
        let bad = |reason: String| Error::value("--shard auto", reason);
        let num = |k: &str| -> Result<Option<usize>> {
            env(k)
                .map(|v| {
                    v.trim().parse::<usize>().map_err(|e| {
                        Error::failed("--shard auto", format!("{k}=`{v}` is not a number"), e)
                    })
                })
                .transpose()
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
            let n = match (num("SLURM_ARRAY_TASK_COUNT")?, count) {
                (Some(n), _) | (None, Some(n)) => n,
                (None, None) => {
                    return Err(bad(
                        "SLURM_ARRAY_TASK_COUNT is not set (give --shard-count N)".into(),
                    ))
                }
            };
            let index = id
                .checked_sub(min)
                .ok_or_else(|| bad("SLURM_ARRAY_TASK_ID below SLURM_ARRAY_TASK_MIN".into()))?;
            return Self::new(index, n).map_err(bad);
        }
        if let Some(id) = num("AWS_BATCH_JOB_ARRAY_INDEX")? {
            let n = count.ok_or_else(|| {
                bad("on AWS Batch it needs --shard-count N (the array size)".into())
            })?;
            return Self::new(id, n).map_err(bad);
        }
        Err(bad(
            "neither SLURM_ARRAY_TASK_ID nor AWS_BATCH_JOB_ARRAY_INDEX is set".into(),
        ))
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
    /// FNV-1a 64 of the study file, its sea-state file and every record file.
    pub fingerprint: String,
    pub kind: ShardKind,
    pub shard: usize,
    pub shards: usize,
    pub items: usize,
    pub first: usize,
    pub end: usize,
    pub wall_s: f64,
    pub columns: Vec<String>,
    pub rows: Vec<Vec<String>>,
}

fn fnv(h: &mut u64, bytes: &[u8]) {
    for b in bytes {
        *h ^= *b as u64;
        *h = h.wrapping_mul(0x100_0000_01b3);
    }
}

/// The study's fingerprint: its file, its sea-state file and the record files.
pub(crate) fn fingerprint(study: &Study) -> Result<String> {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    let mut files = vec![study.path.clone(), study.settings.sea_states_file.clone()];
    if let Some(r) = &study.sea_states.records {
        files.extend(r.files.iter().cloned());
    }
    for f in files {
        fnv(&mut h, &std::fs::read(&f).map_err(|e| Error::io(&f, e))?);
        fnv(&mut h, &[0xff]);
    }
    Ok(format!("{h:016x}"))
}

/// The columns of a records shard: the time, the figures, the shortfall flag.
fn record_columns() -> Vec<String> {
    std::iter::once("time_s")
        .chain(RECORD_FIGURE_COLUMNS)
        .chain(["shortfall"])
        .map(String::from)
        .collect()
}

const STATS_COLUMNS: [&str; 10] = [
    "mean_flow_m3_s",
    "mean_hydraulic_power_w",
    "peak_rod_force_n",
    "min_abs_chamber_pressure_pa",
    "min_free_chamber_pressure_pa",
    "cavitation_time_fraction",
    "impacts_per_hour",
    "stuck_time_fraction",
    "stroke_used_m",
    "duration_s",
];

fn record_fields(r: &RecordRow) -> Vec<String> {
    std::iter::once(r.time_s.to_string())
        .chain(r.figures().iter().map(|x| format_f64(*x)))
        .chain([u8::from(r.shortfall).to_string()])
        .collect()
}

fn stats_fields(s: &RealisationStats) -> Vec<String> {
    [
        s.mean_flow_m3_s,
        s.mean_hydraulic_power_w,
        s.peak_rod_force_n,
        s.min_abs_chamber_pressure_pa,
        s.min_free_chamber_pressure_pa,
        s.cavitation_time_fraction,
        s.impacts_per_hour,
        s.stuck_time_fraction,
        s.stroke_used_m,
        s.duration_s,
    ]
    .iter()
    .map(|x| format_f64(*x))
    .collect()
}

fn numbers(file: &Path, row: usize, f: &[String], n: usize) -> Result<Vec<f64>> {
    if f.len() != n {
        return Err(Error::data(
            file,
            format!("row {row}"),
            format!("has {} fields, expected {n}", f.len()),
        ));
    }
    f.iter()
        .map(|x| {
            x.parse::<f64>().map_err(|e| {
                Error::failed(
                    format!("{}: row {row}", file.display()),
                    format!("`{x}` is not a number"),
                    e,
                )
            })
        })
        .collect()
}

fn record_of(file: &Path, row: usize, f: &[String]) -> Result<RecordRow> {
    let n = RECORD_FIGURE_COLUMNS.len();
    let v = numbers(file, row, f.get(1..).unwrap_or_default(), n + 1)?;
    let time_s = f[0]
        .parse()
        .map_err(|e| Error::failed(format!("{}: row {row}", file.display()), "bad time", e))?;
    let mut figures = [0.0; RECORD_FIGURE_COLUMNS.len()];
    figures.copy_from_slice(&v[..n]);
    Ok(RecordRow::from_figures(time_s, figures, v[n] != 0.0))
}

fn stats_of(file: &Path, row: usize, f: &[String]) -> Result<RealisationStats> {
    let v = numbers(file, row, f, 10)?;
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
    let path = out.join(spec.file_name());
    let fp = fingerprint(study)?;
    if path.is_file() {
        if let Ok(old) = read_shard(&path) {
            if old.fingerprint == fp && old.version == env!("CARGO_PKG_VERSION") {
                return Ok(ShardOutcome::AlreadyFinished(path));
            }
        }
    }
    let n = item_count(study);
    let range = spec.range(n);
    let t0 = Instant::now();
    let bar = progress_bar(progress, range.len(), "items", "shard");
    let (kind, columns, rows) = match &study.sea_states.records {
        Some(set) => {
            let rows = evaluate_records(study, set, range.clone(), Some(&bar))?;
            (
                ShardKind::Records,
                record_columns(),
                rows.iter().map(record_fields).collect(),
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
                STATS_COLUMNS.map(String::from).to_vec(),
                stats.iter().map(stats_fields).collect(),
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
        kind,
        shard: spec.index,
        shards: spec.count,
        items: n,
        first: range.start,
        end: range.end,
        wall_s: t0.elapsed().as_secs_f64(),
        columns,
        rows,
    };
    write_json_atomic(&path, &file)?;
    Ok(ShardOutcome::Written(path))
}

/// Read a shard file.
pub(crate) fn read_shard(path: &Path) -> Result<ShardFile> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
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

/// Shard `s` (file `p`) is of the same version, study and shard count as `s0` (file `p0`).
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
    if s.fingerprint != s0.fingerprint
        || s.study_file_absolute != s0.study_file_absolute
        || s.items != s0.items
        || s.kind != s0.kind
    {
        return differs(
            "study",
            &s0.study_file.display().to_string(),
            &s.study_file.display().to_string(),
        );
    }
    if s.shards != s0.shards {
        return differs("shard count", &s0.shards.to_string(), &s.shards.to_string());
    }
    Ok(())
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
    Scatter(Box<Study>, Box<crate::study::output::StudyResult>),
}

/// Merge the shards of `dirs` and write the one-machine outputs into `out`.
pub fn merge(out: &Path, dirs: &[PathBuf]) -> Result<Merged> {
    let shards = check_set(&shard_files(dirs)?)?;
    let s0 = &shards[0].1;
    let path = if s0.study_file.is_file() {
        &s0.study_file
    } else {
        &s0.study_file_absolute
    };
    let study = load_study(path)?;
    if fingerprint(&study)? != s0.fingerprint {
        return Err(refused(format!(
            "study {} (or its sea-state or record files) changed since the shards were run: refused",
            s0.study_file.display()
        )));
    }
    if s0.items != item_count(&study) {
        return Err(refused(format!(
            "the shards hold {} items, study {} has {}: refused",
            s0.items,
            s0.study_file.display(),
            item_count(&study)
        )));
    }
    let wall: f64 = shards.iter().map(|(_, s)| s.wall_s).sum();
    let rows = shards
        .iter()
        .flat_map(|(p, s)| s.rows.iter().enumerate().map(move |(i, r)| (p, i, r)));
    match s0.kind {
        ShardKind::Records => {
            let rows: Vec<RecordRow> = rows
                .map(|(p, i, r)| record_of(p, i, r))
                .collect::<Result<_>>()?;
            let set = record_set(&study)?;
            let timing = record_timing(&study, rows.len(), wall);
            let r = record_result(&study, set, rows, timing);
            write_record_study(&study, &r, out)?;
            Ok(Merged::Records(Box::new(study), Box::new(r)))
        }
        ShardKind::Scatter => {
            let stats: Vec<RealisationStats> = rows
                .map(|(p, i, r)| stats_of(p, i, r))
                .collect::<Result<_>>()?;
            let r = merged_scatter(&study, &stats, wall)?;
            write_study(&study, &r, out)?;
            Ok(Merged::Scatter(Box::new(study), Box::new(r)))
        }
    }
}

/// The scatter study's result from the merged items' statistics (state-major order).
fn merged_scatter(
    study: &Study,
    stats: &[RealisationStats],
    wall_s: f64,
) -> Result<crate::study::output::StudyResult> {
    let heads = scatter_headers(&study.sea_states)?;
    let n = study.settings.realisations as usize;
    let per_state = heads
        .iter()
        .enumerate()
        .map(|(k, h)| summarise(h, &stats[k * n..(k + 1) * n]))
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

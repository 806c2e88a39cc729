//! Campaign files: the pump, the fluid and one `[[run]]` per laboratory run with its CSV.
//!
//! Format: `docs/calibration.md`. Every error names the campaign or CSV file, the run and the
//! reason; a bad run is skipped only when the caller asks for it (`--skip-bad-runs`), and is
//! then listed in [`Campaign::skipped`].

use crate::calibrate::seals::RingSplit;
use crate::config::pump_file::{explain_duplicate_pump, resolve_pump, PumpEntry};
use crate::config::sections::{EffectsSection, FluidSection, HeadsSection};
use crate::config::{case::read_columns, parse_toml, read_text};
use crate::error::{Error, Result};
use crate::pump::seal::{ClearanceSeal, Seal};
use crate::pump::{Effects, FluidParams, Heads, PumpParams};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Required CSV columns.
pub const REQUIRED_COLUMNS: [&str; 4] = ["time_s", "position_m", "velocity_m_s", "force_n"];

/// The raw campaign file.
#[derive(Debug, Clone, Deserialize, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    pub name: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// An inline `[pump]` table or `pump = "FILE"` (see [`crate::config::pump_file`]).
    pub pump: PumpEntry,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid: Option<FluidSection>,
    /// Effects known to be present; their parameters are held fixed.
    #[serde(default)]
    pub effects: EffectsSection,
    #[serde(rename = "run", default)]
    pub runs: Vec<RunSection>,
}

/// One `[[run]]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct RunSection {
    pub name: String,
    /// CSV path, relative to the campaign file.
    pub csv: PathBuf,
    pub period_s: f64,
    pub stroke_m: f64,
    pub inlet_head_m: f64,
    pub outlet_head_m: f64,
}

/// A measured channel besides the required ones.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    Serialize,
    Deserialize,
    PartialOrd,
    Ord,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Rod force (load cell) [N].
    Force,
    /// Chamber 1 (upper) pressure, before the upper outlet valve [Pa].
    P1,
    /// Chamber 2 (lower) pressure, before the lower outlet valve [Pa].
    P2,
    /// Common inlet hose, before the inlet valves [Pa].
    PSupply,
    /// Common outlet hose, after the outlet valves [Pa].
    PMainOut,
    /// Flow meter [m^3/s].
    Flow,
}

impl Channel {
    pub const ALL: [Channel; 6] = [
        Channel::Force,
        Channel::P1,
        Channel::P2,
        Channel::PSupply,
        Channel::PMainOut,
        Channel::Flow,
    ];

    /// Index in [`Channel::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The CSV column.
    pub fn column(self) -> &'static str {
        match self {
            Channel::Force => "force_n",
            Channel::P1 => "p_upper_out_pa",
            Channel::P2 => "p_lower_out_pa",
            Channel::PSupply => "p_supply_pa",
            Channel::PMainOut => "p_main_out_pa",
            Channel::Flow => "flow_m3_s",
        }
    }

    /// Short name used in reports (`force`, `p1`, `p2`, `p_supply`, `p_main_out`, `flow`).
    pub fn short(self) -> &'static str {
        match self {
            Channel::Force => "force",
            Channel::P1 => "p1",
            Channel::P2 => "p2",
            Channel::PSupply => "p_supply",
            Channel::PMainOut => "p_main_out",
            Channel::Flow => "flow",
        }
    }

    /// SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            Channel::Force => "n",
            Channel::Flow => "m3_s",
            _ => "pa",
        }
    }

    /// The unit as a person writes it (for reports).
    pub fn display_unit(self) -> &'static str {
        match self {
            Channel::Force => "N",
            Channel::Flow => "m^3/s",
            _ => "Pa",
        }
    }

    /// Largest magnitude a reading of this channel may have: a force of
    /// [`crate::config::limits::MAX_FORCE_N`], a gauge pressure of 1e8 Pa (1000 bar), a flow
    /// of 10 m^3/s. A larger value is a corrupt sample, refused naming its line.
    pub fn max_abs(self) -> f64 {
        match self {
            Channel::Force => crate::config::limits::MAX_FORCE_N,
            Channel::Flow => 10.0,
            _ => 1e8,
        }
    }

    pub fn is_pressure(self) -> bool {
        matches!(
            self,
            Channel::P1 | Channel::P2 | Channel::PSupply | Channel::PMainOut
        )
    }
}

/// One loaded run.
#[derive(Debug, Clone)]
pub struct RunData {
    pub name: String,
    pub csv: PathBuf,
    pub period_s: f64,
    pub stroke_m: f64,
    pub heads: Heads,
    pub time_s: Vec<f64>,
    pub position_m: Vec<f64>,
    /// Tachometer reading (+-3 %); used only as a check.
    pub velocity_m_s: Vec<f64>,
    /// Measured channels by [`Channel::index`]; `None` when the column is absent.
    pub channels: [Option<Vec<f64>>; 6],
    /// Data rows read from the CSV.
    pub rows: usize,
    /// Rows averaged into each sample above: 1 as read; more once averaged in blocks for the
    /// fit ([`super::blocks::average_oversampled`]).
    pub rows_per_sample: usize,
}

impl RunData {
    /// Channels present in this run.
    pub fn present(&self) -> Vec<Channel> {
        Channel::ALL
            .into_iter()
            .filter(|c| self.channels[c.index()].is_some())
            .collect()
    }
}

/// A run that was refused, with the reason (reported, and skipped only on request).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SkippedRun {
    pub name: String,
    pub reason: String,
}

/// A loaded, checked campaign.
#[derive(Debug, Clone)]
pub struct Campaign {
    pub name: String,
    pub path: PathBuf,
    /// Pump with placeholders where a coefficient is to be fitted (see `fit_*`).
    pub params: PumpParams,
    pub fluid: FluidParams,
    /// Effects known to be present (held fixed).
    pub known_effects: Effects,
    /// `Some(c)` when `viscous_damping_n_s_m` (or the film model) is given: held fixed.
    pub fixed_damping_n_s_m: Option<f64>,
    /// `Some` for a `[pump.seal] kind = "rings"` campaign: the pump is fitted as the lumped
    /// model (`params.seal` is `fixed`) and the totals are split into the rings by this.
    pub ring_split: Option<RingSplit>,
    /// `Some` for a `[pump.seal] kind = "clearance"` campaign: the file's seal (its length,
    /// eccentricity, viscosity and rod seal are held; the clearance is fitted,
    /// [`super::clearance`]); `params.seal` is `fixed` and the leak is a correction of the
    /// measured channels.
    pub clearance: Option<ClearanceSeal>,
    /// `Some(C)` when `orifice_coefficient` is given: held fixed.
    pub fixed_orifice_coefficient: Option<f64>,
    pub runs: Vec<RunData>,
    pub skipped: Vec<SkippedRun>,
    pub file: CampaignFile,
    /// The `[fluid]` used (the campaign's, else its pump file's).
    pub fluid_section: FluidSection,
    /// The pump file of `pump = "FILE"`.
    pub pump_file: Option<PathBuf>,
}

impl Campaign {
    /// Every file the campaign reads: the campaign file and each run's CSV (skipped runs'
    /// included). A run keeps them out of its output folder.
    pub fn input_files(&self) -> Vec<PathBuf> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        std::iter::once(self.path.clone())
            .chain(self.pump_file.clone())
            .chain(self.file.runs.iter().map(|r| dir.join(&r.csv)))
            .collect()
    }
}

/// The seal of a campaign's pump, as the calibrator fits it: `params.seal` becomes `fixed`
/// (the lumped model) and `rings` keep a [`RingSplit`] (their own coefficients only set the
/// split), `clearance` the file's seal (what is held while the clearance is fitted).
type SealPlan = (Option<RingSplit>, Option<ClearanceSeal>);

fn seal_split(
    path: &Path,
    params: &mut PumpParams,
    fixed_damping: Option<f64>,
) -> Result<SealPlan> {
    let seal = params.seal;
    if !seal.is_fixed() && fixed_damping.is_some() {
        return Err(Error::invalid(
            path,
            "pump.viscous_damping_n_s_m",
            format!(
                "with [pump.seal] kind = \"{}\" the calibrator fits the seal's damping; leave viscous_damping_n_s_m (and the film model) out",
                seal.kind_name()
            ),
        ));
    }
    params.seal = Seal::Fixed;
    Ok(match seal {
        Seal::Fixed => (None, None),
        Seal::Rings(r) => (Some(RingSplit::new(&r)), None),
        Seal::Clearance(c) => (None, Some(c)),
    })
}

/// Read and check a campaign. With `skip_bad_runs` a bad run is recorded in
/// [`Campaign::skipped`] and left out; otherwise the first bad run is an error.
pub fn load_campaign(path: &Path, skip_bad_runs: bool) -> Result<Campaign> {
    parse_campaign(&read_text(path)?, path, skip_bad_runs)
}

/// Check the TOML `text` of the campaign file `path` (errors name `path`; run CSVs are read
/// relative to its folder). [`load_campaign`] is this on the file's text.
pub fn parse_campaign(text: &str, path: &Path, skip_bad_runs: bool) -> Result<Campaign> {
    let file: CampaignFile = parse_toml(path, text).map_err(|e| explain_duplicate_pump(path, e))?;
    let r = resolve_pump(path, &file.pump, file.fluid.as_ref(), &file.effects)?;
    let fluid = r.fluid.validate(&r.fluid_path)?;
    let fixed_damping = r.pump.damping(&r.pump_path, &r.fluid)?;
    let mut section = r.pump.clone();
    if section.orifice_coefficient.is_none() {
        section.orifice_coefficient = Some(0.5);
    }
    if fixed_damping.is_none() {
        section.viscous_damping_n_s_m = Some(0.0);
    }
    let mut params = section.validate(&r.pump_path, &r.fluid)?;
    let (ring_split, clearance) = seal_split(&r.pump_path, &mut params, fixed_damping)?;
    let known_effects = r.effects.validate(path, &fluid)?;
    if file.runs.is_empty() {
        return Err(Error::invalid(path, "run", "the campaign has no [[run]]"));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut runs = Vec::new();
    let mut skipped = Vec::new();
    let mut names = std::collections::HashSet::new();
    // The runs' CSVs are read in parallel and taken in file order: the first problem in that
    // order is the one reported, as reading them one by one would.
    let loaded: Vec<Result<RunData>> = file
        .runs
        .par_iter()
        .enumerate()
        .map(|(i, spec)| load_run(path, dir, i, spec, &params))
        .collect();
    for ((i, spec), loaded) in file.runs.iter().enumerate().zip(loaded) {
        if !names.insert(spec.name.clone()) {
            return Err(Error::invalid(
                path,
                format!("run[{i}].name"),
                format!("duplicate run name `{}`", spec.name),
            ));
        }
        match loaded {
            Ok(run) => runs.push(run),
            Err(e) if skip_bad_runs => skipped.push(SkippedRun {
                name: spec.name.clone(),
                reason: e.to_string(),
            }),
            Err(e) => return Err(e),
        }
    }
    if runs.is_empty() {
        return Err(Error::invalid(
            path,
            "run",
            format!(
                "no usable run: {}",
                skipped
                    .iter()
                    .map(|s| format!("{}: {}", s.name, s.reason))
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        ));
    }
    Ok(Campaign {
        name: file.name.clone(),
        path: path.to_path_buf(),
        params,
        fluid,
        known_effects,
        fixed_damping_n_s_m: fixed_damping,
        ring_split,
        clearance,
        fixed_orifice_coefficient: r.pump.orifice_coefficient,
        runs,
        skipped,
        file,
        fluid_section: r.fluid,
        pump_file: r.file,
    })
}

fn load_run(
    campaign: &Path,
    dir: &Path,
    i: usize,
    spec: &RunSection,
    params: &PumpParams,
) -> Result<RunData> {
    let key = |k: &str| format!("run[{i}] `{}`: {k}", spec.name);
    let c = crate::config::Checker { path: campaign };
    // A lab run's commanded period: the same physical range as a case's `drive.period_s`.
    let period = c.range(
        &key("period_s"),
        spec.period_s,
        crate::config::limits::Range::positive(3600.0),
    )?;
    let stroke = c.positive(&key("stroke_m"), spec.stroke_m)?;
    if 0.5 * stroke > params.half_travel_m() + 1e-12 {
        return c.fail(
            &key("stroke_m"),
            format!(
                "stroke {stroke} m exceeds the free travel +-{} m",
                params.half_travel_m()
            ),
        );
    }
    let heads = HeadsSection {
        inlet_head_m: spec.inlet_head_m,
        outlet_head_m: spec.outlet_head_m,
    }
    .validate(campaign, &format!("run[{i}] `{}`: ", spec.name))?;
    let csv = dir.join(&spec.csv);
    let run_err = |location: String, reason: String| {
        Error::data(&csv, format!("run `{}`, {location}", spec.name), reason)
    };
    if let Some(why) = crate::input::why_not_regular(&csv, "file not found") {
        return Err(run_err(
            "csv".into(),
            format!("{why} (campaign {})", campaign.display()),
        ));
    }
    let RunColumns {
        time_s,
        position_m,
        velocity_m_s,
        channels,
    } = read_run_columns(&csv, &run_err)?;
    let line = |row: usize| data_line(&csv, row);
    check_sampling(&time_s, period, &line).map_err(|(l, reason)| run_err(l, reason))?;
    check_motion(
        &time_s,
        &position_m,
        period,
        stroke,
        params.half_travel_m(),
        &line,
    )
    .map_err(|(location, reason)| run_err(location, reason))?;
    check_readings(&velocity_m_s, &channels, &line)
        .map_err(|(location, reason)| run_err(location, reason))?;
    check_coverage(&time_s, period).map_err(|reason| run_err("rows".into(), reason))?;
    Ok(RunData {
        name: spec.name.clone(),
        csv,
        period_s: period,
        stroke_m: stroke,
        heads,
        rows: time_s.len(),
        rows_per_sample: 1,
        time_s,
        position_m,
        velocity_m_s,
        channels,
    })
}

/// The columns of a run CSV: the required ones and the optional channels its header has.
struct RunColumns {
    time_s: Vec<f64>,
    position_m: Vec<f64>,
    velocity_m_s: Vec<f64>,
    channels: [Option<Vec<f64>>; 6],
}

/// Read a run CSV's required columns and whichever optional channels its header names;
/// errors go through `run_err` (the run's name and the file).
fn read_run_columns(csv: &Path, run_err: &dyn Fn(String, String) -> Error) -> Result<RunColumns> {
    let header = read_header(csv).map_err(|e| run_err("header".into(), e))?;
    check_header(&header).map_err(|e| run_err("header".into(), e))?;
    let mut names: Vec<&str> = REQUIRED_COLUMNS.to_vec();
    let optional: Vec<Channel> = Channel::ALL[1..]
        .iter()
        .copied()
        .filter(|ch| header.iter().any(|h| h == ch.column()))
        .collect();
    names.extend(optional.iter().map(|c| c.column()));
    let cols = read_columns(csv, &names).map_err(|e| match e {
        Error::Data {
            location, reason, ..
        } => run_err(location, reason),
        other => run_err("read".into(), other.to_string()),
    })?;
    let mut it = cols.into_iter();
    let time_s = it.next().unwrap_or_default();
    let position_m = it.next().unwrap_or_default();
    let velocity_m_s = it.next().unwrap_or_default();
    let force = it.next().unwrap_or_default();
    let mut channels: [Option<Vec<f64>>; 6] = Default::default();
    channels[0] = Some(force);
    for ch in &optional {
        channels[ch.index()] = it.next();
    }
    Ok(RunColumns {
        time_s,
        position_m,
        velocity_m_s,
        channels,
    })
}

/// Longest span of a run CSV, in cycles of its `period_s` (the limit of a case's
/// `drive.cycles`).
const MAX_RUN_CYCLES: f64 = 1e4;
/// Longest step between consecutive samples of a run CSV, in median steps.
const MAX_STEP_OVER_MEDIAN: f64 = 10.0;

/// A lab run is sampled evenly: no step between consecutive samples longer than
/// [`MAX_STEP_OVER_MEDIAN`] times the median step (a run with a hole in it cannot be fitted
/// by the harmonic motion model), and the run spans at most [`MAX_RUN_CYCLES`] cycles of
/// `period_s`. `t` is finite and strictly increasing (the CSV reader's check), with at
/// least 2 samples. Errors: (location, reason), the location naming the line and `time_s`.
fn check_sampling(
    t: &[f64],
    period_s: f64,
    line: &dyn Fn(usize) -> usize,
) -> std::result::Result<(), (String, String)> {
    let at = |i: usize| format!("line {}, column `time_s`", line(i));
    let max_span = MAX_RUN_CYCLES * period_s;
    if let Some(i) = t.iter().position(|&v| v - t[0] > max_span) {
        return Err((
            at(i),
            format!(
                "time {} s is {:e} s after the first sample ({} s): a run spans at most {MAX_RUN_CYCLES:e} cycles of its period_s ({max_span} s)",
                t[i],
                t[i] - t[0],
                t[0]
            ),
        ));
    }
    let mut steps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).collect();
    let mid = steps.len() / 2;
    let median = *steps.select_nth_unstable_by(mid, f64::total_cmp).1;
    drop(steps);
    let limit = MAX_STEP_OVER_MEDIAN * median;
    if let Some(i) = t.windows(2).position(|w| w[1] - w[0] > limit) {
        return Err((
            at(i + 1),
            format!(
                "time {} s is {:e} s after the previous sample, more than {MAX_STEP_OVER_MEDIAN} times the median step of {median:e} s: a run with a gap in it cannot be fitted by the harmonic motion model",
                t[i + 1],
                t[i + 1] - t[i]
            ),
        ));
    }
    Ok(())
}

/// The samples must cover at least one whole cycle of `period_s`, at 20 samples per cycle
/// or more.
fn check_coverage(time_s: &[f64], period_s: f64) -> std::result::Result<(), String> {
    let duration = time_s[time_s.len() - 1] - time_s[0];
    if duration < period_s {
        return Err(format!(
            "the samples cover {duration:.3} s, less than one whole cycle of {period_s} s"
        ));
    }
    let min_samples_per_cycle = 20.0;
    let per_cycle = time_s.len() as f64 * period_s / duration;
    if per_cycle < min_samples_per_cycle {
        return Err(format!(
            "only {per_cycle:.1} samples per cycle (need at least {min_samples_per_cycle})"
        ));
    }
    Ok(())
}

/// Every column of a run CSV must be known and appear once: a typo would otherwise drop a
/// channel silently.
fn check_header(header: &[String]) -> std::result::Result<(), String> {
    let known: Vec<&str> = REQUIRED_COLUMNS
        .iter()
        .copied()
        .chain(Channel::ALL[1..].iter().map(|c| c.column()))
        .collect();
    for (i, h) in header.iter().enumerate() {
        if !known.contains(&h.as_str()) {
            return Err(format!(
                "unknown column `{h}` (column {}; known: {})",
                i + 1,
                known.join(", ")
            ));
        }
        if header[..i].contains(h) {
            return Err(format!("column `{h}` appears twice (column {})", i + 1));
        }
    }
    Ok(())
}

/// Sensor slack on the cylinder's travel when checking measured positions [m].
const POSITION_SLACK_M: f64 = 0.005;
/// Largest relative difference between the measured and the commanded stroke or period.
const MOTION_TOLERANCE: f64 = 0.25;

/// The measured motion must be the commanded one: positions inside the cylinder's travel,
/// peak-to-peak within [`MOTION_TOLERANCE`] of `stroke_m`, and the period (from crossings of
/// the mid-position with a hysteresis of a quarter stroke) within it of `period_s`. A run
/// whose `period_s` or `stroke_m` is mistyped would otherwise be fitted to a wrong motion.
/// Errors: (location, reason).
fn check_motion(
    t: &[f64],
    x: &[f64],
    period_s: f64,
    stroke_m: f64,
    half_travel_m: f64,
    line: &dyn Fn(usize) -> usize,
) -> std::result::Result<(), (String, String)> {
    let limit = half_travel_m + POSITION_SLACK_M;
    if let Some(i) = x.iter().position(|v| v.abs() > limit) {
        return Err((
            format!("line {}, column `position_m`", line(i)),
            format!(
                "{} m is outside the cylinder's free travel +-{half_travel_m} m",
                x[i]
            ),
        ));
    }
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let p2p = hi - lo;
    if (p2p - stroke_m).abs() > MOTION_TOLERANCE * stroke_m {
        return Err((
            "column `position_m`".into(),
            format!("the measured stroke (peak to peak) is {p2p:.4} m but the run's stroke_m is {stroke_m} m"),
        ));
    }
    let mid = 0.5 * (lo + hi);
    let band = 0.25 * p2p;
    let mut side = 0i8;
    let mut ups = Vec::new();
    for (ti, xi) in t.iter().zip(x) {
        if *xi > mid + band && side <= 0 {
            if side < 0 {
                ups.push(*ti);
            }
            side = 1;
        } else if *xi < mid - band {
            side = -1;
        }
    }
    if ups.len() >= 2 {
        let measured = (ups[ups.len() - 1] - ups[0]) / (ups.len() - 1) as f64;
        if (measured - period_s).abs() > MOTION_TOLERANCE * period_s {
            return Err((
                "column `position_m`".into(),
                format!(
                    "the measured period is {measured:.3} s but the run's period_s is {period_s} s"
                ),
            ));
        }
    }
    Ok(())
}

/// Largest tachometer reading [m/s].
const MAX_VELOCITY_M_S: f64 = 100.0;

/// Every reading of the velocity and the channels inside its physical magnitude
/// ([`Channel::max_abs`], [`MAX_VELOCITY_M_S`]); else the line and column.
fn check_readings(
    velocity_m_s: &[f64],
    channels: &[Option<Vec<f64>>; 6],
    line: &dyn Fn(usize) -> usize,
) -> std::result::Result<(), (String, String)> {
    let columns = std::iter::once(("velocity_m_s", velocity_m_s, MAX_VELOCITY_M_S, "m/s")).chain(
        Channel::ALL.iter().filter_map(|ch| {
            let v = channels[ch.index()].as_deref()?;
            Some((ch.column(), v, ch.max_abs(), ch.display_unit()))
        }),
    );
    for (column, values, max, unit) in columns {
        if let Some(i) = values.iter().position(|v| v.abs() > max) {
            return Err((
                format!("line {}, column `{column}`", line(i)),
                format!(
                    "{} {unit} is beyond the physical range (magnitude at most {max:e} {unit})",
                    values[i]
                ),
            ));
        }
    }
    Ok(())
}

/// The file line of data row `row` (0-based) of the CSV `path`, comment and blank lines
/// counted; read again only for an error message (`row + 2` if the file cannot be read).
fn data_line(path: &Path, row: usize) -> usize {
    csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(path)
        .ok()
        .and_then(|mut r| {
            r.byte_records()
                .nth(row)?
                .ok()?
                .position()
                .map(|p| p.line())
        })
        .map_or(row + 2, |l| l as usize)
}

fn read_header(path: &Path) -> std::result::Result<Vec<String>, String> {
    let mut builder = csv::ReaderBuilder::new();
    builder.trim(csv::Trim::All).comment(Some(b'#'));
    // The caller names the file: an I/O error gives its own reason only.
    let mut reader = crate::input::csv_reader(path, crate::input::MAX_DATA_CSV_BYTES, &builder)
        .map_err(|e| match e {
            Error::Io { source, .. } => source.to_string(),
            other => other.to_string(),
        })?;
    let h = reader.headers().map_err(|e| e.to_string())?;
    Ok(h.iter().map(|s| s.to_string()).collect())
}

//! Case files (`studies/nrc-*.toml`): one pump, one drive, run by `wavepump simulate`.
//! Format: `docs/case-file.md`.

use super::limits::Range;
use super::pump_file::{checked_pump, explain_duplicate_pump, PumpEntry};
use super::sections::{EffectsSection, FluidSection, HeadsSection};
use super::{limits, parse_toml, read_text, Checker};
use crate::error::{Error, Result};
use crate::pump::{Heads, Pump};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The raw case file.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: Option<String>,
    pub description: Option<String>,
    /// Heads may stand at the top level ...
    pub inlet_head_m: Option<f64>,
    pub outlet_head_m: Option<f64>,
    /// ... or in a `[heads]` table.
    pub heads: Option<HeadsSection>,
    /// An inline `[pump]` table or `pump = "FILE"` (see [`super::pump_file`]).
    pub pump: PumpEntry,
    pub fluid: Option<FluidSection>,
    #[serde(default)]
    pub effects: EffectsSection,
    pub drive: DriveSection,
    #[serde(default)]
    pub solver: SolverSection,
}

/// `[drive]`, by `kind`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DriveSection {
    /// The laboratory test: x = offset + stroke/2 sin(2 pi t / period) (A.16).
    Sinusoid {
        stroke_m: f64,
        period_s: f64,
        #[serde(default)]
        offset_m: f64,
        /// Number of periods (default 5, as in the report's runs).
        cycles: Option<f64>,
        /// Output sample spacing [s] (default period / 1000).
        sample_dt_s: Option<f64>,
    },
    /// A measured or designed position series: CSV with `time_s,position_m`.
    PositionSeries { csv: PathBuf },
    /// A rod-force series: CSV with `time_s,force_n`; solved by the force-driven ODE (A.13).
    ForceSeries { csv: PathBuf },
    /// F = mean + amplitude cos(2 pi t / period) (the report's Figure 8 run).
    ForceCosine {
        amplitude_n: f64,
        period_s: f64,
        #[serde(default)]
        mean_n: f64,
        duration_s: f64,
    },
}

/// `[solver]`: the force-driven ODE's settings.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    /// Step [s] (default 1 ms; the solver is stable at 10-50 ms).
    pub dt_s: Option<f64>,
    pub initial_position_m: Option<f64>,
    pub initial_velocity_m_s: Option<f64>,
}

/// Checked solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolverSettings {
    pub dt_s: f64,
    pub initial_position_m: f64,
    pub initial_velocity_m_s: f64,
}

/// Periods and sample steps of a drive [s].
const PERIOD_S: Range = Range::positive(3600.0);

/// Default force-driven step [s].
pub const DEFAULT_DT_S: f64 = 1e-3;

/// A checked drive.
#[derive(Debug, Clone, PartialEq)]
pub enum DriveSpec {
    Sinusoid {
        stroke_m: f64,
        period_s: f64,
        offset_m: f64,
        cycles: f64,
        sample_dt_s: f64,
    },
    PositionSeries {
        time_s: Vec<f64>,
        position_m: Vec<f64>,
    },
    ForceSeries {
        time_s: Vec<f64>,
        force_n: Vec<f64>,
    },
    ForceCosine {
        amplitude_n: f64,
        period_s: f64,
        mean_n: f64,
        duration_s: f64,
    },
}

/// A checked case, ready to run.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub path: PathBuf,
    pub pump: Pump,
    pub drive: DriveSpec,
    pub solver: SolverSettings,
    /// The series CSV of a `position_series` or `force_series` drive.
    pub series_file: Option<PathBuf>,
    /// The pump file of `pump = "FILE"`.
    pub pump_file: Option<PathBuf>,
}

impl Case {
    /// Every file the case reads: the case file, its pump file and its series CSV. A run
    /// keeps them out of its output folder.
    pub fn input_files(&self) -> Vec<PathBuf> {
        std::iter::once(self.path.clone())
            .chain(self.pump_file.clone())
            .chain(self.series_file.clone())
            .collect()
    }
}

/// Heads from the top-level keys or the `[heads]` table (exactly one of the two).
pub(crate) fn heads_of(
    path: &Path,
    top_inlet: Option<f64>,
    top_outlet: Option<f64>,
    table: Option<HeadsSection>,
) -> Result<Heads> {
    let c = Checker { path };
    match (top_inlet, top_outlet, table) {
        (Some(i), Some(o), None) => HeadsSection {
            inlet_head_m: i,
            outlet_head_m: o,
        }
        .validate(path, ""),
        (None, None, Some(h)) => h.validate(path, "heads."),
        (None, None, None) => c.fail(
            "outlet_head_m",
            "missing: give inlet_head_m and outlet_head_m",
        ),
        (_, _, Some(_)) => c.fail(
            "heads",
            "heads are given both at the top level and in [heads]",
        ),
        (None, Some(_), None) => c.fail("inlet_head_m", "missing (outlet_head_m is given)"),
        (Some(_), None, None) => c.fail("outlet_head_m", "missing (inlet_head_m is given)"),
    }
}

/// Read and check a case file.
pub fn load_case(path: &Path) -> Result<Case> {
    parse_case(&read_text(path)?, path)
}

/// Check the TOML `text` of the case file `path` (errors name `path`; series files are read
/// relative to its folder). [`load_case`] is this on the file's text.
pub fn parse_case(text: &str, path: &Path) -> Result<Case> {
    let raw: CaseFile = parse_toml(path, text).map_err(|e| explain_duplicate_pump(path, e))?;
    let c = Checker { path };
    let heads = || heads_of(path, raw.inlet_head_m, raw.outlet_head_m, raw.heads);
    let (pump, pump_file) = checked_pump(path, &raw.pump, raw.fluid.as_ref(), &raw.effects, heads)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let series_file = match &raw.drive {
        DriveSection::PositionSeries { csv } | DriveSection::ForceSeries { csv } => {
            Some(dir.join(csv))
        }
        _ => None,
    };
    let drive = drive_of(&c, raw.drive, &pump, dir)?;
    let solver = solver_of(&c, &raw.solver, &drive, &pump)?;
    Ok(Case {
        name: raw.name.unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "case".to_string(), |s| s.to_string_lossy().into_owned())
        }),
        path: path.to_path_buf(),
        pump,
        drive,
        solver,
        series_file,
        pump_file,
    })
}

/// The checked `[drive]` table; series files are read relative to `dir`.
/// The series file `csv` of `drive.csv` (relative to `dir`): a regular file, else an error
/// naming the key.
fn series_file(c: &Checker<'_>, dir: &Path, csv: &Path) -> Result<std::path::PathBuf> {
    let file = dir.join(csv);
    match crate::input::why_not_regular(&file, "does not exist") {
        None => Ok(file),
        Some(why) => c.fail("drive.csv", format!("series file {} {why}", file.display())),
    }
}

fn drive_of(c: &Checker<'_>, section: DriveSection, pump: &Pump, dir: &Path) -> Result<DriveSpec> {
    let drive = match section {
        DriveSection::Sinusoid {
            stroke_m,
            period_s,
            offset_m,
            cycles,
            sample_dt_s,
        } => sinusoid_of(c, pump, stroke_m, period_s, offset_m, cycles, sample_dt_s)?,
        DriveSection::PositionSeries { csv } => {
            let file = series_file(c, dir, &csv)?;
            let (time_s, position_m) = read_two_columns(&file, "time_s", "position_m")?;
            let travel = pump.params.half_travel_m();
            if let Some(i) = position_m.iter().position(|x| x.abs() > travel + 1e-12) {
                return Err(Error::data(
                    file,
                    format!("line {}, column `position_m`", i + 2),
                    format!(
                        "{} m is outside the free travel +-{travel} m of the cylinder",
                        position_m[i]
                    ),
                ));
            }
            if time_s.len() < 3 {
                return Err(Error::data(
                    file,
                    "rows",
                    "a position series needs at least 3 samples for its acceleration",
                ));
            }
            DriveSpec::PositionSeries { time_s, position_m }
        }
        DriveSection::ForceSeries { csv } => {
            let file = series_file(c, dir, &csv)?;
            let (time_s, force_n) = read_two_columns(&file, "time_s", "force_n")?;
            if let Some(i) = force_n.iter().position(|f| f.abs() > limits::MAX_FORCE_N) {
                return Err(Error::parse(
                    file,
                    i + 2,
                    "force_n",
                    format!(
                        "{} N is above the largest force accepted ({:e} N)",
                        force_n[i],
                        limits::MAX_FORCE_N
                    ),
                ));
            }
            DriveSpec::ForceSeries { time_s, force_n }
        }
        DriveSection::ForceCosine {
            amplitude_n,
            period_s,
            mean_n,
            duration_s,
        } => DriveSpec::ForceCosine {
            amplitude_n: limits::checked_force(c.path, "drive.amplitude_n", amplitude_n)?,
            period_s: c.range("drive.period_s", period_s, PERIOD_S)?,
            mean_n: limits::checked_force(c.path, "drive.mean_n", mean_n)?,
            duration_s: c.range("drive.duration_s", duration_s, Range::positive(1e6))?,
        },
    };
    Ok(drive)
}

/// The checked `sinusoid` drive: the stroke at its offset inside the free travel, the samples
/// fine enough and bounded in number.
fn sinusoid_of(
    c: &Checker<'_>,
    pump: &Pump,
    stroke_m: f64,
    period_s: f64,
    offset_m: f64,
    cycles: Option<f64>,
    sample_dt_s: Option<f64>,
) -> Result<DriveSpec> {
    let stroke = c.range("drive.stroke_m", stroke_m, Range::positive(2.0))?;
    let period = c.range("drive.period_s", period_s, PERIOD_S)?;
    let offset = c.range("drive.offset_m", offset_m, Range::closed(-10.0, 10.0))?;
    let travel = pump.params.half_travel_m();
    c.refuse_if(offset.abs() > travel, "drive.offset_m", || {
        format!("offset {offset} m is outside the free travel +-{travel} m")
    })?;
    c.refuse_if(
        offset.abs() + 0.5 * stroke > travel + 1e-12,
        "drive.stroke_m",
        || {
            format!(
                "stroke {stroke} m at offset {offset} m leaves the cylinder (free travel +-{} m)",
                pump.params.half_travel_m()
            )
        },
    )?;
    let sample_dt = c.range(
        "drive.sample_dt_s",
        sample_dt_s.unwrap_or(period / 1000.0),
        PERIOD_S,
    )?;
    c.refuse_if(sample_dt > period / 20.0, "drive.sample_dt_s", || {
        format!("{sample_dt} s is too coarse for a {period} s period (at most period/20)")
    })?;
    let cycles = c.range("drive.cycles", cycles.unwrap_or(5.0), Range::positive(1e4))?;
    limits::checked_samples(
        c.path,
        "drive.cycles",
        cycles * period,
        sample_dt,
        limits::MAX_CASE_SAMPLES,
    )?;
    Ok(DriveSpec::Sinusoid {
        stroke_m: stroke,
        period_s: period,
        offset_m: offset,
        cycles,
        sample_dt_s: sample_dt,
    })
}

/// The run lengths of a case, bounded before any allocation ([`limits::MAX_CASE_SAMPLES`]).
fn check_case_sizes(c: &Checker<'_>, drive: &DriveSpec, dt: f64) -> Result<()> {
    let max = limits::MAX_CASE_SAMPLES;
    match drive {
        DriveSpec::ForceCosine { duration_s, .. } => {
            limits::sample_count(*duration_s, dt, max).map_err(|e| {
                Error::invalid(
                    c.path,
                    "drive.duration_s",
                    format!("{duration_s} s at solver.dt_s = {dt} s: {e}"),
                )
            })?;
        }
        DriveSpec::ForceSeries { time_s, .. } => {
            let span = time_s[time_s.len() - 1] - time_s[0];
            limits::sample_count(span, dt, max).map_err(|e| {
                Error::invalid(
                    c.path,
                    "drive.csv",
                    format!("the force series spans {span} s at solver.dt_s = {dt} s: {e}"),
                )
            })?;
        }
        DriveSpec::PositionSeries { time_s, .. } => {
            c.refuse_if(time_s.len() as u64 > max, "drive.csv", || {
                format!("{} samples, above the limit of {max}", time_s.len())
            })?;
        }
        DriveSpec::Sinusoid { .. } => {}
    }
    Ok(())
}

/// The checked `[solver]` table for `drive` (a step that resolves the drive).
fn solver_of(
    c: &Checker<'_>,
    raw: &SolverSection,
    drive: &DriveSpec,
    pump: &Pump,
) -> Result<SolverSettings> {
    let dt = c.range(
        "solver.dt_s",
        raw.dt_s.unwrap_or(DEFAULT_DT_S),
        Range::positive(1.0),
    )?;
    let resolving_period = match drive {
        DriveSpec::ForceCosine { period_s, .. } => Some(*period_s),
        _ => None,
    };
    if let Some(period) = resolving_period {
        c.refuse_if(dt > period / 20.0, "solver.dt_s", || {
            format!("{dt} s is too coarse for a {period} s period (at most period/20)")
        })?;
    }
    check_case_sizes(c, drive, dt)?;
    if let DriveSpec::ForceSeries { time_s, .. } = drive {
        c.refuse_if(
            dt > time_s[time_s.len() - 1] - time_s[0],
            "solver.dt_s",
            || format!("{dt} s is longer than the force series"),
        )?;
        // The force is taken linear between solver steps: a step coarser than the series
        // would skip its samples silently.
        let mut spacing: Vec<f64> = time_s.windows(2).map(|w| w[1] - w[0]).collect();
        spacing.sort_by(f64::total_cmp);
        let median = spacing[spacing.len() / 2];
        c.refuse_if(dt > median * (1.0 + 1e-9), "solver.dt_s", || {
                format!(
                    "{dt} s is coarser than the force series' sample spacing ({median} s): the solver would skip samples; use a step of at most {median} s or resample the series"
                )
        })?;
    }
    let x0 = c.range(
        "solver.initial_position_m",
        raw.initial_position_m.unwrap_or(0.0),
        Range::closed(-10.0, 10.0),
    )?;
    c.refuse_if(
        x0.abs() > pump.params.half_travel_m(),
        "solver.initial_position_m",
        || {
            format!(
                "{x0} m is outside the free travel +-{} m",
                pump.params.half_travel_m()
            )
        },
    )?;
    Ok(SolverSettings {
        dt_s: dt,
        initial_position_m: x0,
        initial_velocity_m_s: c.range(
            "solver.initial_velocity_m_s",
            raw.initial_velocity_m_s.unwrap_or(0.0),
            Range::closed(-100.0, 100.0),
        )?,
    })
}

/// Read two named columns of a CSV with a header row; NaN, non-finite values and
/// non-increasing time are refused with the line and column.
pub(crate) fn read_two_columns(
    path: &Path,
    time_col: &str,
    value_col: &str,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let cols = read_columns(path, &[time_col, value_col])?;
    let mut it = cols.into_iter();
    let t = it.next().unwrap_or_default();
    let v = it.next().unwrap_or_default();
    Ok((t, v))
}

/// Read the named columns (the first is time) of a CSV with a header row.
pub(crate) fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let data_err = |location: String, reason: String| Error::data(path, location, reason);
    let mut builder = csv::ReaderBuilder::new();
    builder.trim(csv::Trim::All).comment(Some(b'#'));
    let mut reader = crate::input::csv_reader(path, crate::input::MAX_DATA_CSV_BYTES, &builder)?;
    let header = reader
        .headers()
        .map_err(|e| data_err("header".into(), e.to_string()).because(e))?
        .clone();
    let idx = column_indices(path, &header, names)?;
    // Columns go straight into f64 vectors; one record buffer is reused for every row (no
    // per-row allocation: a 10^6-row run CSV is read in about a second).
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut rec = csv::ByteRecord::new();
    for row in 0usize.. {
        let more = reader.read_byte_record(&mut rec).map_err(|e| {
            let line = e.position().map_or(row + 2, |p| p.line() as usize);
            data_err(format!("line {line}"), e.to_string())
        })?;
        if !more {
            break;
        }
        // The file's own line (comment and blank lines counted), else the row's place.
        let line = rec.position().map_or(row + 2, |p| p.line() as usize);
        if row as u64 >= limits::MAX_CSV_ROWS {
            return Err(data_err(
                format!("line {line}"),
                format!(
                    "more than {} data rows (the limit of a data file)",
                    limits::MAX_CSV_ROWS
                ),
            ));
        }
        for (c, &i) in idx.iter().enumerate() {
            let at = || format!("line {line}, column `{}`", names[c]);
            let value =
                finite_cell(rec.get(i).unwrap_or(b"")).map_err(|why| data_err(at(), why))?;
            if c == 0 {
                if let Some(&prev) = cols[0].last().filter(|&&p| value <= p) {
                    return Err(data_err(
                        at(),
                        format!("time {value} does not increase (previous {prev})"),
                    ));
                }
            }
            cols[c].push(value);
        }
    }
    let t = &cols[0];
    if t.len() < 2 {
        return Err(data_err(
            "rows".into(),
            format!("need at least 2 samples, found {}", t.len()),
        ));
    }
    Ok(cols)
}

/// The position of each of the columns `names` in the `header` of the CSV `path`.
fn column_indices(path: &Path, header: &csv::StringRecord, names: &[&str]) -> Result<Vec<usize>> {
    names
        .iter()
        .map(|name| {
            header.iter().position(|h| h == *name).ok_or_else(|| {
                Error::data(
                    path,
                    "header",
                    format!(
                        "missing column `{name}` (found: {})",
                        header.iter().collect::<Vec<_>>().join(", ")
                    ),
                )
            })
        })
        .collect()
}

/// The number in one CSV cell: a finite float, else why not.
fn finite_cell(bytes: &[u8]) -> std::result::Result<f64, String> {
    let parsed: Option<f64> = std::str::from_utf8(bytes).ok().and_then(|t| t.parse().ok());
    let value =
        parsed.ok_or_else(|| format!("`{}` is not a number", String::from_utf8_lossy(bytes)))?;
    if !value.is_finite() {
        return Err(format!("{value} is not finite"));
    }
    Ok(value)
}

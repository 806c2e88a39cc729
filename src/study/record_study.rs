//! A study on records: the evaluation's rows reduced to availability, shortfall episodes,
//! the shore tank, the IEC matrices and the plot series ([`record_result`]), and the files
//! of `wavepump study` for it ([`write_record_study`]). Formats: `docs/study.md`.

use crate::error::{Error, Result};
use crate::report::output::{ensure_dir, write_csv, write_json_atomic, CsvFile, OutputError};
use crate::report::page::write_page;
use crate::report::plot::{bar_chart, line_plot, BarChart, LinePlot, Series};
use crate::report::rows::Float;
use crate::sea::records::{Gap, RecordSet, SelectedInfo, SkippedInfo};
use crate::sea::utc::{format_iso8601, month_of};
use crate::study::config::Study;
use crate::study::continuity::{
    availability, episode_histogram, episodes, flow_duration, tank, Episode, TankSummary,
    EPISODE_BINS_H,
};
use crate::study::iec::{matrices, IecMatrices};
use crate::study::records::{evaluate_records, RecordFigures, RecordRow};
use crate::study::table::{Evaluation, RecordTable, TableCheck};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `shortfall_episodes` of the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpisodeSummary {
    pub count: usize,
    pub longest_h: f64,
    pub mean_h: f64,
    /// Histogram of episode durations: bin lower edges [h] (the last bin open) and counts.
    pub histogram_edges_h: Vec<f64>,
    pub histogram_counts: Vec<usize>,
}

/// One calendar month over all years of the record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MonthFigures {
    pub month: u32,
    pub hours: f64,
    pub availability: f64,
    pub mean_flow_m3_s: f64,
    /// Episodes starting in the month.
    pub shortfall_episodes: usize,
}

/// Wall time of the record evaluation (the only fields that differ between runs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordTiming {
    pub threads: usize,
    pub evaluation_s: f64,
    /// Simulated hours after the ramps.
    pub simulated_hours: f64,
    pub simulated_hours_per_wall_s: f64,
}

/// `summary.json` of a record study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordSummary {
    pub name: String,
    pub description: Option<String>,
    pub study_file: PathBuf,
    pub sea_state_file: PathBuf,
    pub first_record_utc: String,
    pub last_record_utc: String,
    pub records_used: usize,
    pub records_skipped: usize,
    pub skipped: Vec<SkippedInfo>,
    pub gaps: Vec<Gap>,
    /// The station or grid point read from each multi-station or gridded file.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub selected: Vec<SelectedInfo>,
    pub record_hours: f64,
    pub required_min_flow_m3_s: f64,
    pub availability: f64,
    pub mean_flow_m3_s: f64,
    pub delivered_volume_m3: f64,
    pub mean_annual_energy_production_kwh: f64,
    pub shortfall_episodes: EpisodeSummary,
    pub monthly: Vec<MonthFigures>,
    pub tank: TankSummary,
    pub timing: RecordTiming,
    /// Table mode's certifying check (absent in exact mode; `docs/study.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub table_check: Option<TableCheck>,
}

/// Everything a record study produced.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordStudyResult {
    pub rows: Vec<RecordRow>,
    /// Tank level at each record's end [m^3].
    pub tank_level_m3: Vec<f64>,
    pub flow_duration: Vec<(f64, f64)>,
    pub episodes: Vec<Episode>,
    pub iec: IecMatrices,
    pub summary: RecordSummary,
    /// Plot series: (days since the first record, flow L/s, tank level m^3), bucket means
    /// of at most 4000 points.
    pub plot_series: Vec<(f64, f64, f64)>,
}

fn monthly(rows: &[RecordRow], eps: &[Episode], q_min: f64) -> Vec<MonthFigures> {
    (1..=12)
        .filter_map(|m| {
            let idx: Vec<usize> = (0..rows.len())
                .filter(|&i| month_of(rows[i].time_s) == m)
                .collect();
            if idx.is_empty() {
                return None;
            }
            let f: Vec<f64> = idx.iter().map(|&i| rows[i].mean_flow_m3_s).collect();
            let w: Vec<f64> = idx.iter().map(|&i| rows[i].duration_weight_s).collect();
            let tw: f64 = w.iter().sum();
            Some(MonthFigures {
                month: m,
                hours: tw / 3600.0,
                availability: availability(&f, &w, q_min),
                mean_flow_m3_s: f.iter().zip(&w).map(|(q, w)| q * w).sum::<f64>() / tw,
                shortfall_episodes: eps
                    .iter()
                    .filter(|e| month_of(rows[e.first].time_s) == m)
                    .count(),
            })
        })
        .collect()
}

fn plot_series(rows: &[RecordRow], level: &[f64]) -> Vec<(f64, f64, f64)> {
    let k = rows.len().div_ceil(4000).max(1);
    let t0 = rows[0].time_s;
    rows.chunks(k)
        .zip(level.chunks(k))
        .map(|(r, l)| {
            let n = r.len() as f64;
            (
                (r[0].time_s - t0) as f64 / 86_400.0,
                r.iter().map(|x| x.mean_flow_m3_s).sum::<f64>() / n * 1000.0,
                l.iter().sum::<f64>() / n,
            )
        })
        .collect()
}

/// Evaluate every record of the study (progress bar on stderr when `progress`; exact mode)
/// or its table (`[study] evaluation = "table"`) and reduce.
pub fn run_record_study(study: &Study, progress: bool) -> Result<RecordStudyResult> {
    let set = record_set(study)?;
    if study.evaluation == Evaluation::Table {
        return run_table_study(study, set);
    }
    let t0 = std::time::Instant::now();
    let bar = crate::study::run::progress_bar(progress, set.records.len(), "records", "records");
    let rows = evaluate_records(study, set, 0..set.records.len(), Some(&bar))?;
    bar.finish_and_clear();
    let timing = record_timing(study, rows.len(), t0.elapsed().as_secs_f64());
    Ok(record_result(study, set, rows, timing))
}

/// Table mode: the table built, adapted and checked for the study's design, its rows
/// reduced as exact mode's are, with the check in the summary.
fn run_table_study(study: &Study, set: &RecordSet) -> Result<RecordStudyResult> {
    let t0 = std::time::Instant::now();
    let (_, run) = RecordTable::build(study)?;
    let mut timing = record_timing(study, run.rows.len(), t0.elapsed().as_secs_f64());
    let per_sim =
        timing.simulated_hours / (run.rows.len() as f64 * study.settings.realisations as f64);
    timing.simulated_hours = per_sim * run.check.simulations.total as f64;
    timing.simulated_hours_per_wall_s = timing.simulated_hours / timing.evaluation_s;
    let mut r = record_result(study, set, run.rows, timing);
    r.summary.table_check = Some(run.check);
    Ok(r)
}

/// The study's records (an error for a scatter study).
pub fn record_set(study: &Study) -> Result<&RecordSet> {
    study.sea_states.records.as_ref().ok_or_else(|| {
        Error::invalid(
            &study.path,
            "study.sea_states",
            format!(
                "not a record study ({} has no [[records]])",
                study.settings.sea_states_file.display()
            ),
        )
    })
}

/// Timing of `n` records evaluated in `wall_s`.
pub(crate) fn record_timing(study: &Study, n: usize, wall_s: f64) -> RecordTiming {
    let s = &study.settings;
    let steps = (s.duration_s / s.dt_s).round()
        - (crate::study::evaluate::ramp_samples(s.ramp_s, s.dt_s) as f64);
    let hours = n as f64 * s.realisations as f64 * steps * s.dt_s / 3600.0;
    RecordTiming {
        threads: rayon::current_num_threads(),
        evaluation_s: wall_s,
        simulated_hours: hours,
        simulated_hours_per_wall_s: hours / wall_s,
    }
}

/// Reduce the rows of every record (in time order) to the study's figures.
pub(crate) fn record_result(
    study: &Study,
    set: &RecordSet,
    rows: Vec<RecordRow>,
    timing: RecordTiming,
) -> RecordStudyResult {
    let q_min = study.settings.required_min_flow_m3_s;
    let f: Vec<f64> = rows.iter().map(|r| r.mean_flow_m3_s).collect();
    let w: Vec<f64> = rows.iter().map(|r| r.duration_weight_s).collect();
    let t: Vec<i64> = rows.iter().map(|r| r.time_s).collect();
    let short: Vec<bool> = rows.iter().map(|r| r.shortfall).collect();
    let eps = episodes(&short, &t, &w);
    let (tank_summary, level) = tank(&f, &w, study.tank.demand_m3_s, study.tank.volume_m3);
    let iec_rows: Vec<_> = rows
        .iter()
        .map(|r| (r.hm0_m, r.te_s, r.capture_width_m, r.energy_flux_w_m, 1.0))
        .collect();
    let iec = matrices(&iec_rows, study.iec);
    let total_w: f64 = w.iter().sum();
    let volume: f64 = f.iter().zip(&w).map(|(q, w)| q * w).sum();
    let summary = RecordSummary {
        name: study.name.clone(),
        description: study.description.clone(),
        study_file: study.path.clone(),
        sea_state_file: study.settings.sea_states_file.clone(),
        first_record_utc: format_iso8601(t[0]),
        last_record_utc: format_iso8601(t[t.len() - 1]),
        records_used: rows.len(),
        records_skipped: set.skipped.len(),
        skipped: set.skipped.clone(),
        gaps: set.gaps.clone(),
        selected: set.selected.clone(),
        record_hours: total_w / 3600.0,
        required_min_flow_m3_s: q_min,
        availability: availability(&f, &w, q_min),
        mean_flow_m3_s: volume / total_w,
        delivered_volume_m3: volume,
        mean_annual_energy_production_kwh: iec.mean_annual_energy_production_kwh,
        shortfall_episodes: EpisodeSummary {
            count: eps.len(),
            longest_h: eps.iter().map(|e| e.hours).fold(0.0, f64::max),
            mean_h: if eps.is_empty() {
                0.0
            } else {
                eps.iter().map(|e| e.hours).sum::<f64>() / eps.len() as f64
            },
            histogram_edges_h: EPISODE_BINS_H.to_vec(),
            histogram_counts: episode_histogram(&eps),
        },
        monthly: monthly(&rows, &eps, q_min),
        tank: tank_summary,
        timing,
        table_check: None,
    };
    RecordStudyResult {
        flow_duration: flow_duration(&f, &w),
        plot_series: plot_series(&rows, &level),
        tank_level_m3: level,
        episodes: eps,
        iec,
        summary,
        rows,
    }
}

/// The columns of a `records.csv` row after its record's figures.
#[derive(Debug, Default, Serialize)]
struct RecordTail {
    /// 1 when the mean flow is below the required minimum, else 0.
    shortfall: u8,
    tank_level_m3: Float,
}

/// The time column of a `records.csv` row.
#[derive(Debug, Default, Serialize)]
struct RecordTime {
    time_utc: String,
}

/// `records.csv`, streamed row by row to disk (a table in memory would cost about 1.2 KB per
/// record: a String per field). A row is `(RecordTime, RecordFigures, RecordTail)`.
fn write_records_csv(r: &RecordStudyResult, path: &Path) -> Result<()> {
    type Row = (RecordTime, RecordFigures, RecordTail);
    let mut f = CsvFile::for_rows::<Row>(path)?;
    for (row, level) in r.rows.iter().zip(&r.tank_level_m3) {
        let time = RecordTime {
            time_utc: row.time_utc(),
        };
        let tail = RecordTail {
            shortfall: u8::from(row.shortfall),
            tank_level_m3: Float(*level),
        };
        f.serialize(&(time, RecordFigures::from(row), tail))?;
    }
    f.commit()?;
    Ok(())
}

/// A row of `flow_duration.csv`.
#[derive(Debug, Default, Serialize)]
struct FlowDurationRow {
    exceedance_share: Float,
    flow_m3_s: Float,
}

/// A row of `shortfall_episodes.csv`.
#[derive(Debug, Default, Serialize)]
struct EpisodeRow {
    start_utc: String,
    records: usize,
    hours: Float,
    month: u32,
}

/// A row of `monthly.csv`.
#[derive(Debug, Default, Serialize)]
struct MonthRow {
    month: u32,
    hours: Float,
    availability: Float,
    mean_flow_m3_s: Float,
    shortfall_episodes: usize,
}

impl From<&MonthFigures> for MonthRow {
    fn from(m: &MonthFigures) -> Self {
        MonthRow {
            month: m.month,
            hours: Float(m.hours),
            availability: Float(m.availability),
            mean_flow_m3_s: Float(m.mean_flow_m3_s),
            shortfall_episodes: m.shortfall_episodes,
        }
    }
}

/// `records.csv`, `flow_duration.csv`, `shortfall_episodes.csv`, `monthly.csv` and the IEC
/// matrices into `out`.
fn write_tables(r: &RecordStudyResult, out: &Path) -> Result<()> {
    write_records_csv(r, &out.join("records.csv"))?;
    let fd = r.flow_duration.iter().map(|(p, q)| FlowDurationRow {
        exceedance_share: Float(*p),
        flow_m3_s: Float(*q),
    });
    write_csv(&out.join("flow_duration.csv"), fd)?;
    let episodes = r.episodes.iter().map(|e| {
        let t = r.rows[e.first].time_s;
        EpisodeRow {
            start_utc: format_iso8601(t),
            records: e.records,
            hours: Float(e.hours),
            month: month_of(t),
        }
    });
    write_csv(&out.join("shortfall_episodes.csv"), episodes)?;
    let months = r.summary.monthly.iter().map(MonthRow::from);
    write_csv(&out.join("monthly.csv"), months)?;
    r.iec.write(out)?;
    Ok(())
}

/// A line chart of `series` into `out/stem`.
fn plot(out: &Path, stem: &str, spec: LinePlot) -> Result<()> {
    line_plot(&out.join(stem), &spec)?;
    Ok(())
}

/// The required flow as a reference line from `x0` to `x1` [L/s].
fn required_line(r: &RecordStudyResult, x0: f64, x1: f64) -> Series {
    let q = 1e3 * r.summary.required_min_flow_m3_s;
    Series::reference(format!("required flow {q:.3} L/s"), x0, x1, q)
}

/// The category names of the episode histogram: "a-b h" per bin, the last open.
fn episode_bins(edges: &[f64]) -> Vec<String> {
    edges
        .iter()
        .enumerate()
        .map(|(i, a)| match edges.get(i + 1) {
            Some(b) => format!("{a}-{b} h"),
            None => format!("≥ {a} h"),
        })
        .collect()
}

fn write_plots(study: &Study, r: &RecordStudyResult, out: &Path) -> Result<()> {
    let n = &study.name;
    let days: Vec<f64> = r.plot_series.iter().map(|p| p.0).collect();
    let (d0, d1) = (
        days.first().copied().unwrap_or(0.0),
        days.last().copied().unwrap_or(1.0),
    );
    let since = format!("Days since {}", r.summary.first_record_utc);
    let flow = Series::line(
        "mean flow of the records",
        days.clone(),
        r.plot_series.iter().map(|p| p.1).collect(),
    );
    plot(
        out,
        "record_flow",
        LinePlot {
            title: format!("{n}: mean flow over the record"),
            x_label: since.clone(),
            y_label: "Flow [L/s]".into(),
            series: vec![flow, required_line(r, d0, d1)],
            log_x: false,
            y_from_zero: true,
        },
    )?;
    let v = study.tank.volume_m3;
    plot(
        out,
        "tank_level",
        LinePlot {
            title: format!("{n}: shore tank level ({v} m³ tank)"),
            x_label: since,
            y_label: "Tank level [m³]".into(),
            series: vec![
                Series::line(
                    "level at the record's end",
                    days,
                    r.plot_series.iter().map(|p| p.2).collect(),
                ),
                Series::reference(format!("tank volume {v} m³"), d0, d1, v),
            ],
            log_x: false,
            y_from_zero: true,
        },
    )?;
    plot(
        out,
        "flow_duration",
        LinePlot {
            title: format!("{n}: flow-duration curve"),
            x_label: "Share of time exceeded [%]".into(),
            y_label: "Flow [L/s]".into(),
            series: vec![
                Series::line(
                    "flow exceeded",
                    r.flow_duration.iter().map(|p| 100.0 * p.0).collect(),
                    r.flow_duration.iter().map(|p| 1000.0 * p.1).collect(),
                ),
                required_line(r, 0.0, 100.0),
            ],
            log_x: false,
            y_from_zero: true,
        },
    )?;
    write_bar_plots(study, r, out)
}

/// `shortfall_durations` and `monthly_availability`: bars per duration bin and per month.
fn write_bar_plots(study: &Study, r: &RecordStudyResult, out: &Path) -> Result<()> {
    let n = &study.name;
    let e = &r.summary.shortfall_episodes;
    bar_chart(
        &out.join("shortfall_durations"),
        &BarChart {
            title: format!("{n}: shortfall episodes by duration"),
            x_label: "Episode duration".into(),
            y_label: "Episodes".into(),
            categories: episode_bins(&e.histogram_edges_h),
            values: e.histogram_counts.iter().map(|c| *c as f64).collect(),
            labels: e.histogram_counts.iter().map(|c| c.to_string()).collect(),
            y_max: None,
        },
    )?;
    let m = &r.summary.monthly;
    bar_chart(
        &out.join("monthly_availability"),
        &BarChart {
            title: format!("{n}: availability by calendar month"),
            x_label: "Month (all years of the record)".into(),
            y_label: "Availability [%]".into(),
            categories: m
                .iter()
                .map(|m| {
                    crate::study::page::MONTHS
                        .get((m.month as usize).wrapping_sub(1))
                        .copied()
                        .unwrap_or("?")
                        .to_string()
                })
                .collect(),
            values: m.iter().map(|m| 100.0 * m.availability).collect(),
            labels: m
                .iter()
                .map(|m| format!("{:.1} %", 100.0 * m.availability))
                .collect(),
            y_max: Some(100.0),
        },
    )?;
    Ok(())
}

/// Write every output of a record study into `out`.
pub fn write_record_study(study: &Study, r: &RecordStudyResult, out: &Path) -> Result<()> {
    ensure_dir(out)?;
    write_tables(r, out)?;
    if study.outputs.plots {
        write_plots(study, r, out)?;
    }
    write_json_atomic(&out.join("summary.json"), &r.summary)?;
    let doc = serde_json::to_value(&r.summary).map_err(|source| OutputError::Json {
        path: out.join("summary.json"),
        source,
    })?;
    write_page(&crate::study::page::record_page(study, &doc)?, out)?;
    Ok(())
}

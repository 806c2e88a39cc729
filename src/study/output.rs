//! The files of a scatter study (each written whole: temp then rename), from its
//! [`StudyResult`] (computed by [`crate::study::run`]).
//!
//! Files (columns in `docs/study.md`): `sea_states.csv`, `matrix_flow.csv`,
//! `matrix_power.csv`, `regular.csv` (when `[regular]` is given), `sample_timeseries.csv`,
//! `summary.json`; plots (PNG + SVG) `matrix_flow`, `regular_flow`, `regular_power`,
//! `sample_timeseries`. Every CSV is a row type here (`docs/contributing.md`).

use crate::error::Result;
use crate::report::output::{ensure_dir, write_atomic, write_csv, write_json_atomic, OutputError};
use crate::report::page::write_page;
use crate::report::plot::{
    heatmap, line_plot, stacked_time_series, Heatmap, LinePlot, Panel, Series, SeriesStyle,
};
use crate::report::rows::{csv_text, Float};
use crate::study::config::Study;
use crate::study::montecarlo::SeaStateStats;
use crate::study::run::{SampleSeries, StudyResult};
use crate::study::summary::StudySummary;
use crate::study::transfer::{MatrixCell, RegularPoint};
use serde::Serialize;
use std::path::Path;

/// A row of `sea_states.csv`: one sea state's Monte Carlo statistics.
#[derive(Debug, Default, Serialize)]
pub(crate) struct SeaStateRow<'a> {
    index: u32,
    name: &'a str,
    hs_m: Float,
    tp_s: Float,
    probability: Float,
    hours_per_year: Float,
    realisations: usize,
    mean_flow_m3_s: Float,
    flow_ci95_m3_s: Float,
    flow_std_m3_s: Float,
    flow_p10_m3_s: Float,
    flow_p50_m3_s: Float,
    flow_p90_m3_s: Float,
    mean_hydraulic_power_w: Float,
    power_ci95_w: Float,
    peak_rod_force_mean_n: Float,
    peak_rod_force_p90_n: Float,
    min_abs_chamber_pressure_pa: Float,
    cavitation_time_fraction: Float,
    impacts_per_hour: Float,
    stuck_time_fraction: Float,
    stroke_used_m: Float,
}

impl<'a> From<&'a SeaStateStats> for SeaStateRow<'a> {
    fn from(s: &'a SeaStateStats) -> Self {
        SeaStateRow {
            index: s.index,
            name: &s.name,
            hs_m: Float(s.hs_m),
            tp_s: Float(s.tp_s),
            probability: Float(s.probability),
            hours_per_year: Float(s.hours_per_year),
            realisations: s.realisations,
            mean_flow_m3_s: Float(s.mean_flow_m3_s),
            flow_ci95_m3_s: Float(s.flow_ci95_m3_s),
            flow_std_m3_s: Float(s.flow_std_m3_s),
            flow_p10_m3_s: Float(s.flow_p10_m3_s),
            flow_p50_m3_s: Float(s.flow_p50_m3_s),
            flow_p90_m3_s: Float(s.flow_p90_m3_s),
            mean_hydraulic_power_w: Float(s.mean_hydraulic_power_w),
            power_ci95_w: Float(s.power_ci95_w),
            peak_rod_force_mean_n: Float(s.peak_rod_force_mean_n),
            peak_rod_force_p90_n: Float(s.peak_rod_force_p90_n),
            min_abs_chamber_pressure_pa: Float(s.min_abs_chamber_pressure_pa),
            cavitation_time_fraction: Float(s.cavitation_time_fraction),
            impacts_per_hour: Float(s.impacts_per_hour),
            stuck_time_fraction: Float(s.stuck_time_fraction),
            stroke_used_m: Float(s.stroke_used_m),
        }
    }
}

/// The column a leaking (clearance-sealed) pump adds after a [`SeaStateRow`]: written as the
/// row tuple `(SeaStateRow, LeakageColumn)` when any sea state has a leakage share.
#[derive(Debug, Default, Serialize)]
pub(crate) struct LeakageColumn {
    leakage_share: Float,
}

/// `sea_states.csv` as text (a leaking pump adds `leakage_share` as the last column).
pub fn sea_states_csv(stats: &[SeaStateStats]) -> Result<String> {
    if stats.iter().any(|s| s.leakage_share.is_some()) {
        let rows = stats.iter().map(|s| {
            let leak = LeakageColumn {
                leakage_share: Float(s.leakage_share.unwrap_or(0.0)),
            };
            (SeaStateRow::from(s), leak)
        });
        return Ok(csv_text(rows)?);
    }
    Ok(csv_text(stats.iter().map(SeaStateRow::from))?)
}

/// The columns every cell row of the matrix tables starts with.
#[derive(Debug, Default, Serialize)]
struct CellKey {
    hs_m: Float,
    tp_s: Float,
    hours_per_year: Float,
    states: usize,
    count: usize,
}

impl From<&MatrixCell> for CellKey {
    fn from(c: &MatrixCell) -> Self {
        CellKey {
            hs_m: Float(c.hs_m),
            tp_s: Float(c.tp_s),
            hours_per_year: Float(c.hours_per_year),
            states: c.states,
            count: c.count,
        }
    }
}

/// The flow of a row of `matrix_flow.csv` (after its [`CellKey`]).
#[derive(Debug, Default, Serialize)]
struct CellFlow {
    mean_m3_s: Float,
    ci95_m3_s: Float,
    std_m3_s: Float,
    p10_m3_s: Float,
    p90_m3_s: Float,
}

/// The power of a row of `matrix_power.csv` (after its [`CellKey`]).
#[derive(Debug, Default, Serialize)]
struct CellPower {
    mean_w: Float,
    ci95_w: Float,
}

/// The tidy matrix tables `matrix_flow.csv` and `matrix_power.csv`, as text.
pub fn matrix_csvs(cells: &[MatrixCell]) -> Result<(String, String)> {
    let flow = cells.iter().map(|c| {
        let f = CellFlow {
            mean_m3_s: Float(c.mean_flow_m3_s),
            ci95_m3_s: Float(c.flow_ci95_m3_s),
            std_m3_s: Float(c.flow_std_m3_s),
            p10_m3_s: Float(c.flow_p10_m3_s),
            p90_m3_s: Float(c.flow_p90_m3_s),
        };
        (CellKey::from(c), f)
    });
    let power = cells.iter().map(|c| {
        let p = CellPower {
            mean_w: Float(c.mean_power_w),
            ci95_w: Float(c.power_ci95_w),
        };
        (CellKey::from(c), p)
    });
    Ok((csv_text(flow)?, csv_text(power)?))
}

/// A row of `regular.csv`: one regular wave.
#[derive(Debug, Default, Serialize)]
struct RegularRow {
    height_m: Float,
    period_s: Float,
    force_amplitude_n: Float,
    mean_flow_m3_s: Float,
    mean_hydraulic_power_w: Float,
    peak_rod_force_n: Float,
    min_abs_chamber_pressure_pa: Float,
    cavitation_time_fraction: Float,
    impacts_per_hour: Float,
    stuck_time_fraction: Float,
    stroke_used_m: Float,
}

impl From<&RegularPoint> for RegularRow {
    fn from(p: &RegularPoint) -> Self {
        let s = &p.stats;
        RegularRow {
            height_m: Float(p.height_m),
            period_s: Float(p.period_s),
            force_amplitude_n: Float(p.force_amplitude_n),
            mean_flow_m3_s: Float(s.mean_flow_m3_s),
            mean_hydraulic_power_w: Float(s.mean_hydraulic_power_w),
            peak_rod_force_n: Float(s.peak_rod_force_n),
            min_abs_chamber_pressure_pa: Float(s.min_abs_chamber_pressure_pa),
            cavitation_time_fraction: Float(s.cavitation_time_fraction),
            impacts_per_hour: Float(s.impacts_per_hour),
            stuck_time_fraction: Float(s.stuck_time_fraction),
            stroke_used_m: Float(s.stroke_used_m),
        }
    }
}

/// A row of `sample_timeseries.csv` (absolute chamber pressures).
#[derive(Debug, Default, Serialize)]
struct SampleRow {
    time_s: Float,
    elevation_m: Float,
    wave_force_n: Float,
    rod_force_n: Float,
    position_m: Float,
    velocity_m_s: Float,
    flow_m3_s: Float,
    p1_abs_pa: Float,
    p2_abs_pa: Float,
}

/// The rows of the sample time series (`p_atm` added to the chamber pressures).
fn sample_rows(sample: &SampleSeries, p_atm: f64) -> impl Iterator<Item = SampleRow> + '_ {
    let (eta, force) = (&sample.elevation_m, &sample.wave_force_n);
    sample
        .samples
        .iter()
        .zip(eta)
        .zip(force)
        .map(move |((smp, eta), force)| SampleRow {
            time_s: Float(smp.time_s),
            elevation_m: Float(*eta),
            wave_force_n: Float(*force),
            rod_force_n: Float(smp.force_n),
            position_m: Float(smp.position_m),
            velocity_m_s: Float(smp.velocity_m_s),
            flow_m3_s: Float(smp.flow_m3_s),
            p1_abs_pa: Float(smp.p1_pa + p_atm),
            p2_abs_pa: Float(smp.p2_pa + p_atm),
        })
}

/// Write every output of a scatter study into `out` (nothing is computed here).
pub fn write_study(study: &Study, result: &StudyResult, out: &Path) -> Result<()> {
    ensure_dir(out)?;
    let text = |name: &str, csv: String| write_atomic(&out.join(name), csv.as_bytes());
    text("sea_states.csv", sea_states_csv(&result.sea_states)?)?;
    let (flow, power) = matrix_csvs(&result.matrix)?;
    text("matrix_flow.csv", flow)?;
    text("matrix_power.csv", power)?;
    if !result.regular.is_empty() {
        let rows = result.regular.iter().map(RegularRow::from);
        write_csv(&out.join("regular.csv"), rows)?;
    }
    result.iec.write(out)?;
    let p_atm = study.pump.fluid.atmospheric_pressure_pa;
    let samples = sample_rows(&result.sample, p_atm);
    write_csv(&out.join("sample_timeseries.csv"), samples)?;
    if study.outputs.plots {
        matrix_plot(study, &result.matrix, out)?;
        if let Some(r) = &study.regular {
            regular_plots(study, &r.heights_m, &result.regular, out)?;
        }
        sample_plot(study, &result.sample, out)?;
    }
    // Through a Value: keys sorted at every level, as this file has always been written.
    let path = out.join("summary.json");
    let summary = serde_json::to_value(StudySummary::of(study, result)).map_err(|source| {
        OutputError::Json {
            path: path.clone(),
            source,
        }
    })?;
    write_json_atomic(&path, &summary)?;
    write_page(&crate::study::page::scatter_page(study, &summary)?, out)?;
    Ok(())
}

/// The distinct values of `v` (to 1e-6), sorted.
fn centres(mut v: Vec<f64>) -> Vec<f64> {
    v.sort_by(|a, b| a.total_cmp(b));
    v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
    v
}

/// `matrix_flow`: the mean flow per (Hs, Tp) cell.
fn matrix_plot(study: &Study, matrix: &[MatrixCell], out: &Path) -> Result<()> {
    let tps = centres(matrix.iter().map(|c| c.tp_s).collect());
    let hss = centres(matrix.iter().map(|c| c.hs_m).collect());
    let mut values = vec![vec![None; tps.len()]; hss.len()];
    let at = |axis: &[f64], v: f64| axis.iter().position(|t| (t - v).abs() < 1e-6).unwrap_or(0);
    for c in matrix {
        values[at(&hss, c.hs_m)][at(&tps, c.tp_s)] = Some(c.mean_flow_m3_s * 1000.0);
    }
    heatmap(
        &out.join("matrix_flow"),
        &Heatmap {
            title: format!("{}: mean flow per sea state", study.name),
            x_label: "Tp [s]".into(),
            y_label: "Hs [m]".into(),
            x_centres: tps,
            y_centres: hss,
            values,
            colorbar_label: "Mean flow [L/s]".into(),
            annotate: true,
        },
    )?;
    Ok(())
}

/// A figure of a regular-wave point, with its plot: stem, title, y label.
type RegularFigure = (
    &'static str,
    &'static str,
    &'static str,
    fn(&RegularPoint) -> f64,
);

/// `regular_flow` and `regular_power`: one curve over the period per wave height.
fn regular_plots(
    study: &Study,
    heights_m: &[f64],
    points: &[RegularPoint],
    out: &Path,
) -> Result<()> {
    let figures: [RegularFigure; 2] = [
        (
            "regular_flow",
            "regular waves: mean flow",
            "Mean flow [L/s]",
            |p| 1000.0 * p.stats.mean_flow_m3_s,
        ),
        (
            "regular_power",
            "regular waves: hydraulic power",
            "Hydraulic power [W]",
            |p| p.stats.mean_hydraulic_power_w,
        ),
    ];
    for (stem, title, y_label, value) in figures {
        let curves: Vec<(f64, Vec<&RegularPoint>)> = heights_m
            .iter()
            .map(|&h| (h, points.iter().filter(|p| p.height_m == h).collect()))
            .collect();
        let series = curves
            .iter()
            .map(|(h, pts)| {
                Series::line(
                    format!("H = {h} m{}", overlap_note(*h, pts, &curves, value)),
                    pts.iter().map(|p| p.period_s).collect(),
                    pts.iter().map(|p| value(p)).collect(),
                )
                .styled(SeriesStyle::LinePoints)
            })
            .collect();
        line_plot(
            &out.join(stem),
            &LinePlot {
                title: format!("{}: {title}", study.name),
                x_label: "Period [s]".into(),
                y_label: y_label.into(),
                series,
                log_x: false,
                y_from_zero: false,
            },
        )?;
    }
    Ok(())
}

/// A legend note for a curve that lies on a lower height's curve (within 0.5 %) over two or
/// more periods: where, and whether both hit the end stops there (stroke-limited).
fn overlap_note(
    h: f64,
    pts: &[&RegularPoint],
    curves: &[(f64, Vec<&RegularPoint>)],
    value: fn(&RegularPoint) -> f64,
) -> String {
    let close = |a: &RegularPoint, b: &RegularPoint| {
        let (va, vb) = (value(a), value(b));
        a.period_s == b.period_s && (va - vb).abs() <= 5e-3 * va.abs().max(vb.abs()).max(1e-12)
    };
    for (h0, other) in curves.iter().filter(|(h0, _)| *h0 < h) {
        let on: Vec<(&RegularPoint, &RegularPoint)> = pts
            .iter()
            .zip(other)
            .filter(|(a, b)| close(a, b))
            .map(|(a, b)| (*a, *b))
            .collect();
        if on.len() < 2 {
            continue;
        }
        let (t0, t1) = (on[0].0.period_s, on[on.len() - 1].0.period_s);
        let limited = on
            .iter()
            .all(|(a, b)| a.stats.impacts_per_hour > 0.0 && b.stats.impacts_per_hour > 0.0);
        let why = if limited { ": both stroke-limited" } else { "" };
        return format!(" (on H = {h0} m at T {t0}-{t1} s{why})");
    }
    String::new()
}

/// `sample_timeseries`: elevation, forces, position, flow and chamber pressures.
fn sample_plot(study: &Study, sample: &SampleSeries, out: &Path) -> Result<()> {
    let samples = &sample.samples;
    let p_atm = study.pump.fluid.atmospheric_pressure_pa;
    let t: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
    let col =
        |f: &dyn Fn(&crate::series::Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
    let panels = vec![
        Panel {
            y_label: "Elevation [m]".into(),
            series: vec![("wave elevation".into(), sample.elevation_m.clone())],
        },
        Panel {
            y_label: "Wave and rod force [N]".into(),
            series: vec![
                ("wave force on the body".into(), sample.wave_force_n.clone()),
                ("rod force".into(), col(&|s| s.force_n)),
            ],
        },
        Panel {
            y_label: "Position [m]".into(),
            series: vec![("piston position".into(), col(&|s| s.position_m))],
        },
        Panel {
            y_label: "Flow [L/s]".into(),
            series: vec![("delivered flow".into(), col(&|s| s.flow_m3_s * 1000.0))],
        },
        Panel {
            y_label: "Pressure abs [kPa]".into(),
            series: vec![
                (
                    "p1 (upper chamber)".into(),
                    col(&|s| (s.p1_pa + p_atm) / 1000.0),
                ),
                (
                    "p2 (lower chamber)".into(),
                    col(&|s| (s.p2_pa + p_atm) / 1000.0),
                ),
            ],
        },
    ];
    let (si, st_name) = &sample.state;
    stacked_time_series(
        &out.join("sample_timeseries"),
        &format!("{}: {} (realisation 0, state {si})", study.name, st_name),
        &t,
        &panels,
    )?;
    Ok(())
}

//! `wavepump study`: run a study and write its files (each written whole: temp then rename).
//!
//! Files (columns in `docs/study.md`): `sea_states.csv`, `matrix_flow.csv`,
//! `matrix_power.csv`, `regular.csv` (when `[regular]` is given), `sample_timeseries.csv`,
//! `summary.json`; plots (PNG + SVG) `matrix_flow`, `regular_flow`, `regular_power`,
//! `sample_timeseries`.

use crate::drive::Body;
use crate::error::{Error, Result};
use crate::report::output::{ensure_dir, format_f64, write_json_atomic, CsvTable, OutputError};
use crate::report::page::write_page;
use crate::report::plot::{
    heatmap, line_plot, stacked_time_series, Heatmap, LinePlot, Panel, Series, SeriesStyle,
};
use crate::simulate::run_force_driven_memory;
use crate::study::config::Study;
use crate::study::evaluate::{build_excitation, evaluate_bodies_with_progress, ExcitationSettings};
use crate::study::iec::IecMatrices;
use crate::study::montecarlo::SeaStateStats;
use crate::study::summary::StudySummary;
use crate::study::transfer::{matrix, regular_waves, year, MatrixCell, RegularPoint, YearSummary};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// Wall times and throughput of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Timing {
    pub threads: usize,
    pub excitation_s: f64,
    pub monte_carlo_s: f64,
    pub regular_s: f64,
    pub total_s: f64,
    /// Simulated hours of the Monte Carlo (after the ramps).
    pub simulated_hours: f64,
    /// Simulated hours per wall second of the Monte Carlo (synthesis + integration).
    pub simulated_hours_per_wall_s: f64,
}

/// Everything a study produced.
#[derive(Debug, Clone, Serialize)]
pub struct StudyResult {
    pub name: String,
    pub year: YearSummary,
    pub sea_states: Vec<SeaStateStats>,
    pub matrix: Vec<MatrixCell>,
    pub regular: Vec<RegularPoint>,
    /// IEC TS 62600-100 matrices over the sea states (frequency = probability).
    pub iec: IecMatrices,
    /// The sample time series (written as CSV and plot, not in the summary).
    #[serde(skip)]
    pub sample: SampleSeries,
    pub timing: Timing,
}

/// A progress bar with ETA on stderr (hidden unless `show` and stderr is a terminal).
pub(crate) fn progress_bar(show: bool, len: usize, unit: &str, msg: &'static str) -> ProgressBar {
    let bar = if show && std::io::stderr().is_terminal() {
        ProgressBar::with_draw_target(Some(len as u64), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(msg);
    bar
}

/// Run the study's computations (no files). `progress`: show a bar on stderr when it is a
/// terminal.
pub fn run_study(study: &Study, progress: bool) -> Result<StudyResult> {
    let t0 = Instant::now();
    let settings = ExcitationSettings::of(&study.settings);
    let drive = &study.drive;
    let set =
        build_excitation(&study.sea_states, &|f| drive.transfer(f), &settings).map_err(|e| {
            Error::failed(
                study.path.display().to_string(),
                "building the excitation",
                e,
            )
        })?;
    let t1 = Instant::now();
    let bar = progress_bar(progress, set.n_items(), "realisations", "Monte Carlo");
    let bodies: Vec<Body> = set.states.iter().map(|st| drive.body(st.tp_s)).collect();
    let stats = evaluate_bodies_with_progress(&study.pump, &bodies, &set, Some(&bar))
        .map_err(|e| Error::failed(study.path.display().to_string(), "the Monte Carlo", e))?;
    bar.finish_and_clear();
    let t2 = Instant::now();
    let hours = set.simulated_hours();
    let mut r = scatter_result(
        study,
        stats,
        Timing {
            threads: rayon::current_num_threads(),
            excitation_s: (t1 - t0).as_secs_f64(),
            monte_carlo_s: (t2 - t1).as_secs_f64(),
            regular_s: 0.0,
            total_s: 0.0,
            simulated_hours: hours,
            simulated_hours_per_wall_s: hours / (t2 - t0).as_secs_f64(),
        },
    )?;
    let t3 = Instant::now();
    r.timing.regular_s = (t3 - t2).as_secs_f64();
    r.timing.total_s = (t3 - t0).as_secs_f64();
    Ok(r)
}

/// IEC TS 62600-100 matrices of a scatter study: one row per sea state (Hm0, Te and the
/// energy flux of its spectrum, capture width = mean power / J), weighted by its probability.
pub(crate) fn scatter_iec(study: &Study, stats: &[SeaStateStats]) -> Result<IecMatrices> {
    let grid = crate::sea::sea_state::default_grid_hz();
    let rows = study
        .sea_states
        .sea_states
        .iter()
        .zip(stats)
        .map(|(st, s)| {
            let spec = st.spectrum(&grid)?.spectrum;
            let m = crate::sea::SpectralMetrics::of(&spec);
            let j = crate::sea::metrics::wave_power_w_m(
                &spec,
                study.settings.water_depth_m,
                crate::study::records::water_density(study),
                study.pump.fluid.gravity_m_s2,
            )?;
            let cw = if j > 0.0 {
                s.mean_hydraulic_power_w / j
            } else {
                0.0
            };
            Ok((m.hm0_m, m.te_s, cw, j, st.probability))
        })
        .collect::<crate::error::Result<Vec<_>>>()?;
    Ok(crate::study::iec::matrices(&rows, study.iec))
}

/// The study's result from its per-state statistics: the year, the matrix, the IEC matrices
/// and the regular-wave curves (computed here).
pub(crate) fn scatter_result(
    study: &Study,
    stats: Vec<SeaStateStats>,
    timing: Timing,
) -> Result<StudyResult> {
    let s = &study.settings;
    let regular = match &study.regular {
        Some(r) => regular_waves(
            &study.pump,
            &study.drive,
            &r.heights_m,
            &r.periods_s,
            r.cycles,
            s.dt_s,
            s.ramp_s,
        )?,
        None => Vec::new(),
    };
    Ok(StudyResult {
        name: study.name.clone(),
        year: year(&stats, s.required_min_flow_m3_s),
        matrix: matrix(&stats),
        iec: scatter_iec(study, &stats)?,
        sample: sample_series(study)?,
        sea_states: stats,
        regular,
        timing,
    })
}

fn record(t: &mut CsvTable, text: &[&str], nums: &[f64]) -> Result<()> {
    let mut v: Vec<String> = text.iter().map(|s| s.to_string()).collect();
    v.extend(nums.iter().map(|x| format_f64(*x)));
    t.push_record(v)?;
    Ok(())
}

/// The per-state table.
pub fn sea_states_table(stats: &[SeaStateStats]) -> Result<CsvTable> {
    // A leaking (clearance-sealed) pump adds `leakage_share` as the last column.
    let leaking = stats.iter().any(|s| s.leakage_share.is_some());
    let mut columns = vec![
        "index",
        "name",
        "hs_m",
        "tp_s",
        "probability",
        "hours_per_year",
        "realisations",
        "mean_flow_m3_s",
        "flow_ci95_m3_s",
        "flow_std_m3_s",
        "flow_p10_m3_s",
        "flow_p50_m3_s",
        "flow_p90_m3_s",
        "mean_hydraulic_power_w",
        "power_ci95_w",
        "peak_rod_force_mean_n",
        "peak_rod_force_p90_n",
        "min_abs_chamber_pressure_pa",
        "cavitation_time_fraction",
        "impacts_per_hour",
        "stuck_time_fraction",
        "stroke_used_m",
    ];
    if leaking {
        columns.push("leakage_share");
    }
    let mut t = CsvTable::with_columns(&columns);
    for s in stats {
        let mut nums = vec![
            s.hs_m,
            s.tp_s,
            s.probability,
            s.hours_per_year,
            s.realisations as f64,
            s.mean_flow_m3_s,
            s.flow_ci95_m3_s,
            s.flow_std_m3_s,
            s.flow_p10_m3_s,
            s.flow_p50_m3_s,
            s.flow_p90_m3_s,
            s.mean_hydraulic_power_w,
            s.power_ci95_w,
            s.peak_rod_force_mean_n,
            s.peak_rod_force_p90_n,
            s.min_abs_chamber_pressure_pa,
            s.cavitation_time_fraction,
            s.impacts_per_hour,
            s.stuck_time_fraction,
            s.stroke_used_m,
        ];
        if leaking {
            nums.push(s.leakage_share.unwrap_or(0.0));
        }
        record(&mut t, &[&s.index.to_string(), &s.name], &nums)?;
    }
    Ok(t)
}

/// Tidy matrix tables (flow, power).
pub fn matrix_tables(cells: &[MatrixCell]) -> Result<(CsvTable, CsvTable)> {
    let mut flow = CsvTable::with_columns(&[
        "hs_m",
        "tp_s",
        "hours_per_year",
        "states",
        "count",
        "mean_m3_s",
        "ci95_m3_s",
        "std_m3_s",
        "p10_m3_s",
        "p90_m3_s",
    ]);
    let mut power = CsvTable::with_columns(&[
        "hs_m",
        "tp_s",
        "hours_per_year",
        "states",
        "count",
        "mean_w",
        "ci95_w",
    ]);
    for c in cells {
        flow.push_row(&[
            c.hs_m,
            c.tp_s,
            c.hours_per_year,
            c.states as f64,
            c.count as f64,
            c.mean_flow_m3_s,
            c.flow_ci95_m3_s,
            c.flow_std_m3_s,
            c.flow_p10_m3_s,
            c.flow_p90_m3_s,
        ])?;
        power.push_row(&[
            c.hs_m,
            c.tp_s,
            c.hours_per_year,
            c.states as f64,
            c.count as f64,
            c.mean_power_w,
            c.power_ci95_w,
        ])?;
    }
    Ok((flow, power))
}

/// The regular-wave table.
pub(crate) fn regular_table(points: &[RegularPoint]) -> Result<CsvTable> {
    let mut t = CsvTable::with_columns(&[
        "height_m",
        "period_s",
        "force_amplitude_n",
        "mean_flow_m3_s",
        "mean_hydraulic_power_w",
        "peak_rod_force_n",
        "min_abs_chamber_pressure_pa",
        "cavitation_time_fraction",
        "impacts_per_hour",
        "stuck_time_fraction",
        "stroke_used_m",
    ]);
    for p in points {
        let s = &p.stats;
        t.push_row(&[
            p.height_m,
            p.period_s,
            p.force_amplitude_n,
            s.mean_flow_m3_s,
            s.mean_hydraulic_power_w,
            s.peak_rod_force_n,
            s.min_abs_chamber_pressure_pa,
            s.cavitation_time_fraction,
            s.impacts_per_hour,
            s.stuck_time_fraction,
            s.stroke_used_m,
        ])?;
    }
    Ok(t)
}

/// The sample time series: realisation 0 of the most frequent sea state (the first of
/// equals), its first `[outputs] sample_time_series_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleSeries {
    /// Index and name of the sea state.
    pub state: (usize, String),
    pub elevation_m: Vec<f64>,
    pub wave_force_n: Vec<f64>,
    /// The pump's samples of the force-driven run.
    pub samples: Vec<crate::series::Sample>,
}

/// Compute the [`SampleSeries`] of a scatter study.
pub(crate) fn sample_series(study: &Study) -> Result<SampleSeries> {
    let s = &study.settings;
    let (si, st) = study
        .sea_states
        .sea_states
        .iter()
        .enumerate()
        .max_by(|a, b| {
            a.1.hours_per_year
                .total_cmp(&b.1.hours_per_year)
                .then(b.0.cmp(&a.0))
        })
        .ok_or_else(|| {
            Error::data(
                &study.settings.sea_states_file,
                "sea_state",
                "no sea states",
            )
        })?;
    let spec = st.spectrum(&crate::sea::sea_state::default_grid_hz())?;
    let real = ExcitationSettings::of(s).realisation(&spec.spectrum, st, 0)?;
    let n =
        ((study.outputs.sample_time_series_s / s.dt_s).round() as usize + 1).min(real.n_samples());
    let mut eta = real.elevation_m();
    let mut force = real.synthesise(|f| study.drive.transfer(f));
    crate::sea::ramp(&mut eta, s.ramp_s, s.dt_s);
    crate::sea::ramp(&mut force, s.ramp_s, s.dt_s);
    eta.truncate(n);
    force.truncate(n);
    let ballast = study.pump.params.piston_mass_kg * study.pump.fluid.gravity_m_s2;
    let applied: Vec<f64> = force.iter().map(|f| f + ballast).collect();
    let (_, tp_s) = crate::study::evaluate::hs_tp_of(&st.spectrum, &spec.spectrum);
    let body = study.drive.body(tp_s);
    let run = run_force_driven_memory(
        &study.pump,
        body.terms,
        body.memory.as_ref(),
        &applied,
        s.dt_s,
        0.0,
        0.0,
        false,
    );
    Ok(SampleSeries {
        state: (si, st.name.clone()),
        elevation_m: eta,
        wave_force_n: force,
        samples: run.samples,
    })
}

/// Write every output of a scatter study into `out` (nothing is computed here).
pub fn write_study(study: &Study, result: &StudyResult, out: &Path) -> Result<()> {
    ensure_dir(out)?;
    sea_states_table(&result.sea_states)?.write_atomic(&out.join("sea_states.csv"))?;
    let (mf, mp) = matrix_tables(&result.matrix)?;
    mf.write_atomic(&out.join("matrix_flow.csv"))?;
    mp.write_atomic(&out.join("matrix_power.csv"))?;
    if !result.regular.is_empty() {
        regular_table(&result.regular)?.write_atomic(&out.join("regular.csv"))?;
    }
    crate::study::record_study::write_iec(&result.iec, out)?;
    let p_atm = study.pump.fluid.atmospheric_pressure_pa;
    sample_table(&result.sample, p_atm)?.write_atomic(&out.join("sample_timeseries.csv"))?;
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

/// The sample time series table (absolute chamber pressures: `p_atm` added).
fn sample_table(sample: &SampleSeries, p_atm: f64) -> Result<CsvTable> {
    let mut ts = CsvTable::with_columns(&[
        "time_s",
        "elevation_m",
        "wave_force_n",
        "rod_force_n",
        "position_m",
        "velocity_m_s",
        "flow_m3_s",
        "p1_abs_pa",
        "p2_abs_pa",
    ]);
    let (eta, force) = (&sample.elevation_m, &sample.wave_force_n);
    for ((smp, eta), force) in sample.samples.iter().zip(eta).zip(force) {
        ts.push_row(&[
            smp.time_s,
            *eta,
            *force,
            smp.force_n,
            smp.position_m,
            smp.velocity_m_s,
            smp.flow_m3_s,
            smp.p1_pa + p_atm,
            smp.p2_pa + p_atm,
        ])?;
    }
    Ok(ts)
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

//! `wavepump study`: run a study and write its files (each written whole: temp then rename).
//!
//! Files (columns in `docs/study.md`): `sea_states.csv`, `matrix_flow.csv`,
//! `matrix_power.csv`, `regular.csv` (when `[regular]` is given), `sample_timeseries.csv`,
//! `summary.json`; plots (PNG + SVG) `matrix_flow`, `regular_flow`, `regular_power`,
//! `sample_timeseries`.

use crate::drive::Body;
use crate::report::output::{ensure_dir, format_f64, write_json_atomic, CsvTable};
use crate::report::plot::{
    heatmap, line_plot, stacked_time_series, Heatmap, LinePlot, Panel, Series,
};
use crate::sea::{stream_index, Amplitudes, Realisation};
use crate::simulate::run_force_driven_memory;
use crate::study::config::Study;
use crate::study::evaluate::{build_excitation, evaluate_bodies_with_progress, ExcitationSettings};
use crate::study::iec::IecMatrices;
use crate::study::montecarlo::SeaStateStats;
use crate::study::summary::StudySummary;
use crate::study::transfer::{matrix, regular_waves, year, MatrixCell, RegularPoint, YearSummary};
use anyhow::Context;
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
pub fn progress_bar(show: bool, len: usize, unit: &str, msg: &'static str) -> ProgressBar {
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
pub fn run_study(study: &Study, progress: bool) -> anyhow::Result<StudyResult> {
    let t0 = Instant::now();
    let s = &study.settings;
    let settings = ExcitationSettings {
        realisations: s.realisations,
        duration_s: s.duration_s,
        dt_s: s.dt_s,
        seed: s.seed,
        ramp_s: s.ramp_s,
        random_amplitude: s.random_amplitude,
    };
    let drive = &study.drive;
    let set = build_excitation(&study.sea_states, &|f| drive.transfer(f), &settings)
        .with_context(|| format!("{}: building the excitation", study.path.display()))?;
    let t1 = Instant::now();
    let bar = progress_bar(progress, set.n_items(), "realisations", "Monte Carlo");
    let bodies: Vec<Body> = set.states.iter().map(|st| drive.body(st.tp_s)).collect();
    let stats = evaluate_bodies_with_progress(&study.pump, &bodies, &set, Some(&bar));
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
pub fn scatter_iec(study: &Study, stats: &[SeaStateStats]) -> anyhow::Result<IecMatrices> {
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
pub fn scatter_result(
    study: &Study,
    stats: Vec<SeaStateStats>,
    timing: Timing,
) -> anyhow::Result<StudyResult> {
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
        ),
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

fn record(t: &mut CsvTable, text: &[&str], nums: &[f64]) -> anyhow::Result<()> {
    let mut v: Vec<String> = text.iter().map(|s| s.to_string()).collect();
    v.extend(nums.iter().map(|x| format_f64(*x)));
    t.push_record(v)?;
    Ok(())
}

fn header(cols: &[&str]) -> Vec<String> {
    cols.iter().map(|s| s.to_string()).collect()
}

/// The per-state table.
pub fn sea_states_table(stats: &[SeaStateStats]) -> anyhow::Result<CsvTable> {
    let mut t = CsvTable::new(header(&[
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
    ]));
    for s in stats {
        record(
            &mut t,
            &[&s.index.to_string(), &s.name],
            &[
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
            ],
        )?;
    }
    Ok(t)
}

/// Tidy matrix tables (flow, power).
pub fn matrix_tables(cells: &[MatrixCell]) -> anyhow::Result<(CsvTable, CsvTable)> {
    let mut flow = CsvTable::new(header(&[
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
    ]));
    let mut power = CsvTable::new(header(&[
        "hs_m",
        "tp_s",
        "hours_per_year",
        "states",
        "count",
        "mean_w",
        "ci95_w",
    ]));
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
pub fn regular_table(points: &[RegularPoint]) -> anyhow::Result<CsvTable> {
    let mut t = CsvTable::new(header(&[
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
    ]));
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
pub fn sample_series(study: &Study) -> anyhow::Result<SampleSeries> {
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
        .context("no sea states")?;
    let spec = st.spectrum(&crate::sea::sea_state::default_grid_hz())?;
    let real = Realisation::new(
        &spec.spectrum,
        s.duration_s,
        s.dt_s,
        s.seed,
        stream_index(st.index, 0),
        if s.random_amplitude {
            Amplitudes::Rayleigh
        } else {
            Amplitudes::Deterministic
        },
    )?;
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
pub fn write_study(study: &Study, result: &StudyResult, out: &Path) -> anyhow::Result<()> {
    ensure_dir(out)?;
    sea_states_table(&result.sea_states)?.write_atomic(&out.join("sea_states.csv"))?;
    let (mf, mp) = matrix_tables(&result.matrix)?;
    mf.write_atomic(&out.join("matrix_flow.csv"))?;
    mp.write_atomic(&out.join("matrix_power.csv"))?;
    if !result.regular.is_empty() {
        regular_table(&result.regular)?.write_atomic(&out.join("regular.csv"))?;
    }
    crate::study::record_study::write_iec(&result.iec, out)?;
    let sample = &result.sample;
    let (samples, eta, force) = (&sample.samples, &sample.elevation_m, &sample.wave_force_n);
    let (si, st_name) = (&sample.state.0, &sample.state.1);
    let p_atm = study.pump.fluid.atmospheric_pressure_pa;
    let mut ts = CsvTable::new(header(&[
        "time_s",
        "elevation_m",
        "wave_force_n",
        "rod_force_n",
        "position_m",
        "velocity_m_s",
        "flow_m3_s",
        "p1_abs_pa",
        "p2_abs_pa",
    ]));
    for (j, smp) in samples.iter().enumerate() {
        ts.push_row(&[
            smp.time_s,
            eta[j],
            force[j],
            smp.force_n,
            smp.position_m,
            smp.velocity_m_s,
            smp.flow_m3_s,
            smp.p1_pa + p_atm,
            smp.p2_pa + p_atm,
        ])?;
    }
    ts.write_atomic(&out.join("sample_timeseries.csv"))?;

    if study.outputs.plots {
        let mut tps: Vec<f64> = result.matrix.iter().map(|c| c.tp_s).collect();
        let mut hss: Vec<f64> = result.matrix.iter().map(|c| c.hs_m).collect();
        for v in [&mut tps, &mut hss] {
            v.sort_by(|a, b| a.total_cmp(b));
            v.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        }
        let mut values = vec![vec![None; tps.len()]; hss.len()];
        for c in &result.matrix {
            let i = tps
                .iter()
                .position(|t| (t - c.tp_s).abs() < 1e-6)
                .unwrap_or(0);
            let j = hss
                .iter()
                .position(|h| (h - c.hs_m).abs() < 1e-6)
                .unwrap_or(0);
            values[j][i] = Some(c.mean_flow_m3_s * 1000.0);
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
        if let Some(r) = &study.regular {
            for (stem, title, ylab, scale, get) in [
                (
                    "regular_flow",
                    "regular waves: mean flow",
                    "Mean flow [L/s]",
                    1000.0,
                    0usize,
                ),
                (
                    "regular_power",
                    "regular waves: hydraulic power",
                    "Hydraulic power [W]",
                    1.0,
                    1,
                ),
            ] {
                let series = r
                    .heights_m
                    .iter()
                    .map(|&h| {
                        let pts: Vec<&RegularPoint> =
                            result.regular.iter().filter(|p| p.height_m == h).collect();
                        Series::line(
                            format!("H = {h} m"),
                            pts.iter().map(|p| p.period_s).collect(),
                            pts.iter()
                                .map(|p| {
                                    scale
                                        * if get == 0 {
                                            p.stats.mean_flow_m3_s
                                        } else {
                                            p.stats.mean_hydraulic_power_w
                                        }
                                })
                                .collect(),
                        )
                    })
                    .collect();
                line_plot(
                    &out.join(stem),
                    &LinePlot {
                        title: format!("{}: {title}", study.name),
                        x_label: "Period [s]".into(),
                        y_label: ylab.into(),
                        series,
                        log_x: false,
                    },
                )?;
            }
        }
        let t: Vec<f64> = samples.iter().map(|s| s.time_s).collect();
        let col =
            |f: &dyn Fn(&crate::series::Sample) -> f64| samples.iter().map(f).collect::<Vec<f64>>();
        let panels = vec![
            Panel {
                y_label: "Elevation [m]".into(),
                series: vec![("eta".into(), eta.clone())],
            },
            Panel {
                y_label: "Force [N]".into(),
                series: vec![
                    ("wave force".into(), force.clone()),
                    ("rod force".into(), col(&|s| s.force_n)),
                ],
            },
            Panel {
                y_label: "Position [m]".into(),
                series: vec![("x".into(), col(&|s| s.position_m))],
            },
            Panel {
                y_label: "Flow [L/s]".into(),
                series: vec![("q".into(), col(&|s| s.flow_m3_s * 1000.0))],
            },
            Panel {
                y_label: "Pressure abs [kPa]".into(),
                series: vec![
                    ("p1".into(), col(&|s| (s.p1_pa + p_atm) / 1000.0)),
                    ("p2".into(), col(&|s| (s.p2_pa + p_atm) / 1000.0)),
                ],
            },
        ];
        stacked_time_series(
            &out.join("sample_timeseries"),
            &format!("{}: {} (realisation 0, state {si})", study.name, st_name),
            &t,
            &panels,
        )?;
    }
    // Through a Value: keys sorted at every level, as this file has always been written.
    let summary = serde_json::to_value(StudySummary::of(study, result))?;
    write_json_atomic(&out.join("summary.json"), &summary)?;
    Ok(())
}

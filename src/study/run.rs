//! The pipeline of a scatter study, `wavepump study` without `--shard`: the excitation,
//! the Monte Carlo over (sea state, realisation) items, then the year, the matrix, the IEC
//! matrices, the regular-wave curves and the sample time series ([`run_study`] ->
//! [`StudyResult`]). Nothing is written here: the files are [`crate::study::output`]'s.

use crate::drive::Body;
use crate::error::{Error, Result};
use crate::simulate::run_force_driven;
use crate::solve::DriveOptions;
use crate::study::config::Study;
use crate::study::evaluate::{build_excitation, evaluate_design, ExcitationSettings};
use crate::study::iec::IecMatrices;
use crate::study::montecarlo::SeaStateStats;
use crate::study::transfer::{matrix, regular_waves, year, MatrixCell, RegularPoint, YearSummary};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use serde::{Deserialize, Serialize};
use std::io::IsTerminal;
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
    let stats = evaluate_design(&study.pump, &bodies, &set, Some(&bar))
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
    let (_, tp_s) = crate::study::evaluate::hs_tp_of(&st.spectrum, &spec.spectrum);
    let body = study.drive.body(tp_s);
    let opts = DriveOptions {
        terms: body.terms,
        memory: body.memory.as_ref(),
        ballast: true,
        ..DriveOptions::default()
    };
    let run = run_force_driven(&study.pump, &force, s.dt_s, &opts);
    Ok(SampleSeries {
        state: (si, st.name.clone()),
        elevation_m: eta,
        wave_force_n: force,
        samples: run.samples,
    })
}

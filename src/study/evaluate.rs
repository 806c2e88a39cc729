//! THE shared evaluation API: excitation force series computed once per (sea state,
//! realisation) and reused across pump designs (common random numbers), and a deterministic
//! parallel evaluation of a design over them.
//!
//! Determinism: every (state, realisation) item draws its waves from its own random stream
//! ([`crate::sea::stream_index`]); items are evaluated with rayon, collected in index order
//! and reduced serially, so the results are bit-identical for any number of threads.

use crate::drive::Body;
use crate::error::{Error, Result};
use crate::pump::Pump;
use crate::sea::{
    ramp, stream_index, Amplitudes, Realisation, SeaState, SeaStateSet, SpectralMetrics, Spectrum,
    SpectrumSpec,
};
use crate::solve::check::{swept_m3, RunCheck, Violation};
use crate::solve::memory::StateSpace;
use crate::solve::stepper::{DriveTerms, Mode, Stepper};
use crate::solve::{self, DriveOptions, Step, StepObserver};
use crate::study::config::StudySettings;
use crate::study::montecarlo::{mean, mean_std_ci, percentile, SeaStateStats};
use indicatif::ProgressBar;
use rayon::prelude::*;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

/// How to draw the excitation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExcitationSettings {
    pub realisations: u32,
    pub duration_s: f64,
    pub dt_s: f64,
    pub seed: u64,
    /// Start-up ramp [s] (half-cosine); statistics exclude it.
    pub ramp_s: f64,
    pub random_amplitude: bool,
}

/// The excitation of one sea state.
#[derive(Debug, Clone)]
pub struct StateExcitation {
    /// Index in the sea-state file.
    pub index: u32,
    pub name: String,
    /// Hs (the file's for parametric spectra, else Hm0) [m].
    pub hs_m: f64,
    /// Tp (the file's for parametric spectra, else the spectral peak) [s].
    pub tp_s: f64,
    pub probability: f64,
    pub hours_per_year: f64,
    /// Wave force on the rod per realisation [N] (zero-mean, ramped), `n_samples` each.
    pub forces_n: Vec<Vec<f64>>,
}

/// Excitation force series per sea state and realisation, plus the step and ramp.
#[derive(Debug, Clone)]
pub struct ExcitationSet {
    pub settings: ExcitationSettings,
    pub dt_s: f64,
    pub ramp_s: f64,
    /// Samples inside the ramp (statistics start there).
    pub ramp_samples: usize,
    /// Samples per realisation.
    pub n_samples: usize,
    pub states: Vec<StateExcitation>,
}

impl ExcitationSet {
    /// Number of (state, realisation) items.
    pub fn n_items(&self) -> usize {
        self.states.iter().map(|s| s.forces_n.len()).sum()
    }

    /// Simulated time after the ramp over all items [h].
    pub fn simulated_hours(&self) -> f64 {
        let steps = (self.n_samples - 1 - self.ramp_samples.min(self.n_samples - 1)) as f64;
        self.n_items() as f64 * steps * self.dt_s / 3600.0
    }
}

/// Hs and Tp of a sea state.
pub(crate) fn hs_tp_of(spec: &SpectrumSpec, spectrum: &crate::sea::Spectrum) -> (f64, f64) {
    match spec {
        SpectrumSpec::Jonswap { hs_m, tp_s, .. }
        | SpectrumSpec::PiersonMoskowitz { hs_m, tp_s } => (*hs_m, *tp_s),
        _ => {
            let m = SpectralMetrics::of(spectrum);
            (m.hm0_m, m.tp_s)
        }
    }
}

impl ExcitationSettings {
    /// The excitation of a study's checked `[study]` table.
    pub fn of(s: &StudySettings) -> ExcitationSettings {
        ExcitationSettings {
            realisations: s.realisations,
            duration_s: s.duration_s,
            dt_s: s.dt_s,
            seed: s.seed,
            ramp_s: s.ramp_s,
            random_amplitude: s.random_amplitude,
        }
    }

    /// Realisation `r` of the spectrum `spectrum` of sea state `st` (its own random stream).
    pub(crate) fn realisation(
        &self,
        spectrum: &Spectrum,
        st: &SeaState,
        r: u32,
    ) -> Result<Realisation> {
        Realisation::new(
            spectrum,
            self.duration_s,
            self.dt_s,
            self.seed,
            stream_index(st.index, r),
            Amplitudes::random(self.random_amplitude),
        )
        .map_err(|e| {
            Error::failed(
                format!("sea_state[{}] ({})", st.index, st.name),
                "cannot draw a realisation",
                e,
            )
        })
    }
}

impl StateExcitation {
    /// Sea state `st` (its spectrum `spectrum` on the default grid) without force series.
    pub fn header(st: &SeaState, spectrum: &Spectrum) -> StateExcitation {
        let (hs_m, tp_s) = hs_tp_of(&st.spectrum, spectrum);
        StateExcitation {
            index: st.index,
            name: st.name.clone(),
            hs_m,
            tp_s,
            probability: st.probability,
            hours_per_year: st.hours_per_year,
            forces_n: Vec::new(),
        }
    }
}

/// A transfer function tabulated on the FFT bins `k df` shared by every realisation of one
/// duration and step: bit-identical to evaluating it per realisation, at 1/(realisations)
/// of the cost. Frequencies above the table take its last bin.
pub(crate) struct TransferTable {
    table: Vec<Complex<f64>>,
    df_hz: f64,
}

impl TransferTable {
    /// `transfer` on the bins of `probe`.
    pub(crate) fn new(probe: &Realisation, transfer: &dyn Fn(f64) -> Complex<f64>) -> Self {
        TransferTable {
            table: (0..=probe.fft_len() / 2)
                .map(|k| transfer(probe.freq_hz(k)))
                .collect(),
            df_hz: probe.df_hz(),
        }
    }

    /// `transfer` on this table's bins.
    pub(crate) fn retabulated(&self, transfer: &dyn Fn(f64) -> Complex<f64>) -> Self {
        TransferTable {
            table: (0..self.table.len())
                .map(|k| transfer(k as f64 * self.df_hz))
                .collect(),
            df_hz: self.df_hz,
        }
    }

    /// The transfer at bin frequency `f_hz`.
    pub(crate) fn at(&self, f_hz: f64) -> Complex<f64> {
        self.table[((f_hz / self.df_hz).round() as usize).min(self.table.len() - 1)]
    }

    /// The bin width [Hz].
    pub(crate) fn df_hz(&self) -> f64 {
        self.df_hz
    }
}

/// The study's inputs to [`build_excitation`]: at least one realisation and one sea state.
fn check_excitation_inputs(sea_states: &SeaStateSet, settings: &ExcitationSettings) -> Result<()> {
    if settings.realisations == 0 {
        return Err(Error::value("realisations", "must be at least 1, got 0"));
    }
    if sea_states.sea_states.is_empty() {
        return Err(Error::value(
            "sea_states",
            format!(
                "{} has no [[sea_state]] tables (a [[records]] file: `wavepump study` and `wavepump optimise` evaluate it record by record)",
                sea_states.file.display()
            ),
        ));
    }
    Ok(())
}

/// Draw every realisation of every sea state and pass it through `transfer` (rayon,
/// deterministic). The ramp is applied to each force series.
pub fn build_excitation(
    sea_states: &SeaStateSet,
    transfer: &(dyn Fn(f64) -> Complex<f64> + Sync),
    settings: &ExcitationSettings,
) -> Result<ExcitationSet> {
    check_excitation_inputs(sea_states, settings)?;
    let grid = crate::sea::sea_state::default_grid_hz();
    let spectra = sea_states
        .sea_states
        .iter()
        .map(|s| s.spectrum(&grid).map(|r| r.spectrum))
        .collect::<Result<Vec<_>>>()?;
    let first = &sea_states.sea_states[0];
    let table = TransferTable::new(&settings.realisation(&spectra[0], first, 0)?, transfer);
    let items: Vec<(usize, u32)> = (0..spectra.len())
        .flat_map(|i| (0..settings.realisations).map(move |r| (i, r)))
        .collect();
    let series: Vec<Vec<f64>> = items
        .par_iter()
        .map(|&(i, r)| {
            let real = settings.realisation(&spectra[i], &sea_states.sea_states[i], r)?;
            debug_assert_eq!(real.df_hz(), table.df_hz());
            let mut f = real.synthesise(|fr| table.at(fr));
            ramp(&mut f, settings.ramp_s, settings.dt_s);
            Ok(f)
        })
        .collect::<Result<Vec<_>>>()?;
    let n_samples = series[0].len();
    let mut it = series.into_iter();
    let states = sea_states
        .sea_states
        .iter()
        .zip(&spectra)
        .map(|(st, sp)| StateExcitation {
            forces_n: it.by_ref().take(settings.realisations as usize).collect(),
            ..StateExcitation::header(st, sp)
        })
        .collect();
    Ok(ExcitationSet {
        settings: *settings,
        dt_s: settings.dt_s,
        ramp_s: settings.ramp_s,
        ramp_samples: ramp_samples(settings.ramp_s, settings.dt_s),
        n_samples,
        states,
    })
}

/// Number of samples with t < ramp_s.
pub(crate) fn ramp_samples(ramp_s: f64, dt_s: f64) -> usize {
    if ramp_s > 0.0 {
        (ramp_s / dt_s).ceil() as usize
    } else {
        0
    }
}

/// Statistics of one realisation (after the ramp).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RealisationStats {
    /// Delivered volume / time [m^3/s].
    pub mean_flow_m3_s: f64,
    /// q (p_out - p_in) at the mean flow [W].
    pub mean_hydraulic_power_w: f64,
    /// Largest |rod force| F - k x - c_d x' - m_d x'' (including the m_p g ballast) [N].
    pub peak_rod_force_n: f64,
    /// Smallest absolute chamber pressure (either chamber) [Pa]; with cavitation on it does
    /// not go below the release pressure.
    pub min_abs_chamber_pressure_pa: f64,
    /// Smallest absolute chamber pressure the free (uncavitated) chamber laws demand: the
    /// orifice loss and acceleration head taken from the supply pressure without the clamp
    /// [Pa]. Below the vapour pressure the pump cavitates, and by how much it says how far the
    /// design is from not cavitating (an NPSH-style margin with a gradient in the design).
    pub min_free_chamber_pressure_pa: f64,
    /// Fraction of the time with a chamber clamped at the release pressure.
    pub cavitation_time_fraction: f64,
    /// End-stop impacts per hour.
    pub impacts_per_hour: f64,
    /// Fraction of the time at rest.
    pub stuck_time_fraction: f64,
    /// Highest minus lowest piston position [m].
    pub stroke_used_m: f64,
    /// Statistics time [s].
    pub duration_s: f64,
    /// Volume leaked past a clearance-sealed piston over the volume swept (delivered plus
    /// leaked) [-] (written only when not zero).
    #[serde(default, skip_serializing_if = "crate::pump::effects::is_zero")]
    pub leakage_share: f64,
}

/// The statistics of one realisation's run beside its physical check
/// ([`crate::solve::check`]): the optimiser marks a violating design infeasible, a study
/// asks [`CheckedRun::passed`].
#[derive(Debug, Clone)]
pub struct CheckedRun {
    pub stats: RealisationStats,
    pub check: RunCheck,
}

impl CheckedRun {
    /// The statistics of a run that passes its checks, else the first violation.
    pub fn passed(self) -> std::result::Result<RealisationStats, Violation> {
        match self.check.violation() {
            None => Ok(self.stats),
            Some(v) => Err(v),
        }
    }
}

/// Run one force series through the pump coupled to `body` (streaming statistics, nothing
/// stored): the one way a realisation is run, by the study, the records, the transfer
/// functions and the optimiser.
///
/// The applied rod force is `force_n[j] + m_p g` (the drive's ballast carries the piston's
/// weight at mid-stroke), linear between samples; the piston starts at rest at mid-stroke.
/// With radiation memory the memory states run with the piston
/// ([`crate::solve::memory::MemoryStates`]) and the rod force includes the memory force.
/// Statistics cover the steps after the first `ramp_samples` samples. The run's check holds
/// the physical checks of [`crate::solve::check`] (energy balance over the run, stroke and
/// delivered volume within the kinematic bounds after the ramp).
pub fn run_realisation(
    pump: &Pump,
    body: &Body,
    force_n: &[f64],
    dt_s: f64,
    ramp_samples: usize,
) -> CheckedRun {
    let (stats, check) = run_body(
        pump,
        &body.terms,
        body.memory.as_ref(),
        force_n,
        dt_s,
        ramp_samples,
    );
    CheckedRun { stats, check }
}

/// One realisation through the one integration loop ([`solve::drive`], with the ballast and
/// the energy ledger), its statistics kept by a [`RealisationTally`].
fn run_body(
    pump: &Pump,
    drive: &DriveTerms,
    memory: Option<&StateSpace>,
    force_n: &[f64],
    dt_s: f64,
    ramp_samples: usize,
) -> (RealisationStats, RunCheck) {
    let opts = DriveOptions {
        terms: *drive,
        memory,
        track_energy: true,
        ballast: true,
        ..DriveOptions::default()
    };
    let mut tally = RealisationTally::new(pump, drive, ramp_samples);
    let st = solve::drive(pump, force_n, dt_s, &opts, &mut tally);
    tally.finish(&st, dt_s)
}

/// The streaming statistics of one realisation, an observer of [`solve::drive`]: the steps
/// after the first `ramp_samples` count (the path before them only sets the start position).
struct RealisationTally<'a> {
    pump: &'a Pump,
    drive: DriveTerms,
    ramp_samples: usize,
    /// The position at the last step's start.
    x_prev: f64,
    swept: f64,
    delivered: f64,
    leaked: f64,
    stuck: f64,
    clamped: f64,
    impacts: u64,
    peak: f64,
    p_min: f64,
    p_free_min: f64,
    x_lo: f64,
    x_hi: f64,
    steps: usize,
}

impl<'a> RealisationTally<'a> {
    fn new(pump: &'a Pump, drive: &DriveTerms, ramp_samples: usize) -> Self {
        RealisationTally {
            pump,
            drive: *drive,
            ramp_samples,
            x_prev: 0.0,
            swept: 0.0,
            delivered: 0.0,
            leaked: 0.0,
            stuck: 0.0,
            clamped: 0.0,
            impacts: 0,
            peak: 0.0,
            p_min: f64::INFINITY,
            p_free_min: f64::INFINITY,
            x_lo: f64::INFINITY,
            x_hi: f64::NEG_INFINITY,
            steps: 0,
        }
    }

    /// The statistics over the counted steps and the run's check (`st` the stepper at the
    /// end, with its energy ledger).
    fn finish(self, st: &Stepper, dt_s: f64) -> (RealisationStats, RunCheck) {
        let t = self.steps as f64 * dt_s;
        let check = RunCheck::new(
            &st.energy.unwrap_or_default(),
            self.x_hi - self.x_lo, // -inf without steps
            2.0 * self.pump.params.half_travel_m(),
            self.delivered,
            self.swept,
        );
        if self.steps == 0 {
            return (RealisationStats::default(), check);
        }
        let q = self.delivered / t;
        // A step's stuck and clamped parts add up to at most dt but are summed piece by piece
        // (dt - tau, then tau): a pump stuck throughout (a calm) sums to t only within
        // rounding, about 1e-13 above it. The shares are shares of t.
        let share = |part_s: f64| (part_s / t).min(1.0);
        let stats = RealisationStats {
            mean_flow_m3_s: q,
            mean_hydraulic_power_w: self.pump.hydraulic_power_w(q),
            peak_rod_force_n: self.peak,
            min_abs_chamber_pressure_pa: self.p_min,
            min_free_chamber_pressure_pa: self.p_free_min.min(self.p_min),
            cavitation_time_fraction: share(self.clamped),
            impacts_per_hour: self.impacts as f64 / t * 3600.0,
            stuck_time_fraction: share(self.stuck),
            stroke_used_m: self.x_hi - self.x_lo,
            duration_s: t,
            leakage_share: if self.leaked > 0.0 {
                self.leaked / (self.delivered + self.leaked)
            } else {
                0.0
            },
        };
        (stats, check)
    }
}

impl StepObserver for RealisationTally<'_> {
    fn start(&mut self, st: &Stepper, _force_n: f64) {
        self.x_prev = st.position_m;
    }

    fn step(&mut self, step: &Step) {
        let (st, r) = (step.stepper, &step.report);
        let x_step = std::mem::replace(&mut self.x_prev, st.position_m);
        if step.index < self.ramp_samples {
            return;
        }
        self.steps += 1;
        self.swept += swept_m3(self.pump.areas_m2(), x_step, st.position_m);
        self.delivered += r.delivered_m3;
        self.leaked += r.leaked_m3;
        self.stuck += r.stuck_s;
        self.clamped += r.clamped_s;
        self.impacts += r.impacts as u64;
        let (x, v, a) = (st.position_m, st.velocity_m_s, st.acceleration_m_s2);
        let rod = self.drive.rod_force_n(step.force_n, x, v, a);
        raise(&mut self.peak, rod.abs());
        let (p_end, p_free) = end_pressures(self.pump, st);
        lower(&mut self.p_min, p_end);
        if let Some(p) = p_free {
            lower(&mut self.p_free_min, p);
        }
        lower(&mut self.x_lo, x);
        raise(&mut self.x_hi, x);
    }
}

/// `*least = least.min(x)` for a running minimum that is never NaN (it starts at +inf): a
/// NaN `x` leaves it, as `f64::min` would, without `min`'s NaN selects on every step.
#[inline(always)]
fn lower(least: &mut f64, x: f64) {
    if x < *least {
        *least = x;
    }
}

/// `*most = most.max(x)` for a running maximum that is never NaN (see [`lower`]).
#[inline(always)]
fn raise(most: &mut f64, x: f64) {
    if x > *most {
        *most = x;
    }
}

/// The smallest absolute chamber pressure at the end of the last step by the stepper's clamp
/// law, and, while moving, the smallest the free (unclamped) chamber laws demand [Pa].
fn end_pressures(pump: &Pump, st: &Stepper) -> (f64, Option<f64>) {
    let (v, a) = (st.velocity_m_s, st.acceleration_m_s2);
    let dir = st.current_direction();
    let free_regime = pump.regime_free(dir);
    // The free chamber laws' pressures serve the clamp law and, without a leak, the output.
    let laws = free_regime.chambers.map(|law| law.pressure_pa(v, a));
    let clamp = st.clamps_now_at(laws);
    let free = match pump.leak() {
        Some(_) => pump.chamber_pressures_pa(free_regime, v, a),
        None => laws,
    };
    let [p1, p2] = if clamp == [false, false] {
        free
    } else {
        pump.chamber_pressures_pa(pump.regime_ref(dir, clamp), v, a)
    };
    let p_atm = pump.fluid.atmospheric_pressure_pa;
    let moving = st.mode != Mode::Stuck;
    (
        p1.min(p2) + p_atm,
        moving.then(|| free[0].min(free[1]) + p_atm),
    )
}

/// Evaluate a design over every (state, realisation) of `set`, with one [`Body`] per sea
/// state (a rigid drive's [`Body::rigid`] for each, or a BEM drive's coefficients at each
/// state's Tp, or its memory states): per-state statistics in the order of the sea-state
/// file, ticking `progress` once per item. Bit-identical for any rayon thread count. A run
/// that fails its physical checks is an error naming the sea state and realisation.
pub fn evaluate_design(
    pump: &Pump,
    bodies: &[Body],
    set: &ExcitationSet,
    progress: Option<&ProgressBar>,
) -> Result<Vec<SeaStateStats>> {
    let stats = evaluate_items(pump, bodies, set, 0..set.n_items(), progress)?;
    let mut out = Vec::with_capacity(set.states.len());
    let mut k = 0;
    for st in &set.states {
        let n = st.forces_n.len();
        out.push(sea_state_stats(pump, st, &stats[k..k + n]));
        k += n;
    }
    Ok(out)
}

/// The statistics of one sea state from its realisations' (in index order, reduced
/// serially; the formulas are [`crate::study::montecarlo`]'s), with the mean leakage share
/// when `pump` leaks: the whole study and the merge of its shards both use it.
pub(crate) fn sea_state_stats(
    pump: &Pump,
    state: &StateExcitation,
    r: &[RealisationStats],
) -> SeaStateStats {
    let flows: Vec<f64> = r.iter().map(|s| s.mean_flow_m3_s).collect();
    let powers: Vec<f64> = r.iter().map(|s| s.mean_hydraulic_power_w).collect();
    let peaks: Vec<f64> = r.iter().map(|s| s.peak_rod_force_n).collect();
    let (q, qs, qci) = mean_std_ci(&flows);
    let (p, _, pci) = mean_std_ci(&powers);
    SeaStateStats {
        index: state.index,
        name: state.name.clone(),
        hs_m: state.hs_m,
        tp_s: state.tp_s,
        probability: state.probability,
        hours_per_year: state.hours_per_year,
        realisations: r.len(),
        mean_flow_m3_s: q,
        flow_ci95_m3_s: qci,
        flow_std_m3_s: qs,
        flow_p10_m3_s: percentile(&flows, 10.0),
        flow_p50_m3_s: percentile(&flows, 50.0),
        flow_p90_m3_s: percentile(&flows, 90.0),
        mean_hydraulic_power_w: p,
        power_ci95_w: pci,
        peak_rod_force_mean_n: mean(peaks.iter().copied()),
        peak_rod_force_p90_n: percentile(&peaks, 90.0),
        min_abs_chamber_pressure_pa: r
            .iter()
            .map(|s| s.min_abs_chamber_pressure_pa)
            .fold(f64::INFINITY, f64::min),
        cavitation_time_fraction: mean(r.iter().map(|s| s.cavitation_time_fraction)),
        impacts_per_hour: mean(r.iter().map(|s| s.impacts_per_hour)),
        stuck_time_fraction: mean(r.iter().map(|s| s.stuck_time_fraction)),
        stroke_used_m: mean(r.iter().map(|s| s.stroke_used_m)),
        leakage_share: pump.leak().is_some().then(|| mean_leakage_share(r)),
    }
}

/// The mean over realisations of the leakage share (in index order).
fn mean_leakage_share(stats: &[RealisationStats]) -> f64 {
    stats.iter().map(|s| s.leakage_share).sum::<f64>() / stats.len().max(1) as f64
}

/// The (state, realisation) pairs of `set` in state-major order.
pub(crate) fn items_of(set: &ExcitationSet) -> Vec<(usize, usize)> {
    set.states
        .iter()
        .enumerate()
        .flat_map(|(i, s)| (0..s.forces_n.len()).map(move |r| (i, r)))
        .collect()
}

/// The error of realisation `r` of sea state `state` that fails its physical checks.
pub(crate) fn violation_error(state: &StateExcitation, r: usize, v: Violation) -> Error {
    Error::model(
        format!(
            "sea state `{}` (sea_state[{}]), realisation {r}",
            state.name, state.index
        ),
        format!("the run fails its physical check: {v}"),
    )
}

/// Statistics of items `range` of `set` ((state, realisation) pairs in state-major order),
/// in order, with `bodies[i]` the drive's body in state i; bit-identical for any rayon thread
/// count. Ticks `progress` once per item. The first item in index order that fails its
/// physical checks is an error naming its sea state and realisation.
pub(crate) fn evaluate_items(
    pump: &Pump,
    bodies: &[Body],
    set: &ExcitationSet,
    range: std::ops::Range<usize>,
    progress: Option<&ProgressBar>,
) -> Result<Vec<RealisationStats>> {
    assert_eq!(bodies.len(), set.states.len(), "one body per sea state");
    let items = items_of(set);
    let runs: Vec<_> = items[range.clone()]
        .par_iter()
        .map(|&(i, r)| {
            let s = run_realisation(
                pump,
                &bodies[i],
                &set.states[i].forces_n[r],
                set.dt_s,
                set.ramp_samples,
            )
            .passed();
            if let Some(p) = progress {
                p.inc(1);
            }
            s
        })
        .collect();
    runs.into_iter()
        .zip(&items[range])
        .map(|(s, &(i, r))| s.map_err(|v| violation_error(&set.states[i], r, v)))
        .collect()
}

//! The Monte Carlo [`DesignModel`]: a study's sea states and drive, the excitation built once
//! (common random numbers: every design sees the same wave forces), each design evaluated over
//! every (sea state, realisation) in parallel with rayon via
//! [`crate::study::evaluate::run_realisation`], collected in index order (deterministic).

use super::design::{Design, FloatShape, SeaStateMetrics};
use super::problem::{boxed, DesignModel};
use crate::drive::{Body, Drive};
use crate::error::Result;
use crate::pump::{Pump, PumpParams};
use crate::solve::check::RunCheck;
use crate::study::evaluate::{
    build_excitation, items_of, run_realisation, violation_error, ExcitationSet,
    ExcitationSettings, RealisationStats,
};
use crate::study::Study;
use rayon::prelude::*;

/// A study's Monte Carlo as a design model.
pub struct MonteCarloModel {
    pub study: Study,
    pub set: ExcitationSet,
    /// The drive's body per sea state (a BEM drive's coefficients at each Tp, or memory).
    pub bodies: Vec<Body>,
}

impl MonteCarloModel {
    /// Build the excitation once, with the study's seed + `seed_offset` and `factor` x its
    /// realisations.
    pub fn new(study: &Study, seed_offset: u64, factor: usize) -> Result<Self> {
        let s = &study.settings;
        // Bounded like the study's own excitation, naming `optimise.check_realisation_factor`
        // (`parse_study` checks the out-of-sample check's factor the same way).
        let realisations = study.optimise_context().realisations_times(factor)?;
        let settings = ExcitationSettings {
            realisations,
            duration_s: s.duration_s,
            dt_s: s.dt_s,
            seed: s.seed.wrapping_add(seed_offset),
            ramp_s: s.ramp_s,
            random_amplitude: s.random_amplitude,
        };
        let drive = &study.drive;
        let set = build_excitation(&study.sea_states, &|f| drive.transfer(f), &settings)?;
        let bodies = set.states.iter().map(|st| drive.body(st.tp_s)).collect();
        Ok(MonteCarloModel {
            study: study.clone(),
            set,
            bodies,
        })
    }

    /// Number of (sea state, realisation) simulations per design.
    pub fn simulations_per_design(&self) -> usize {
        self.set.n_items()
    }
}

/// The study's pump (fluid, heads, effects) with the design's parameters.
pub(crate) fn design_pump(base: &Pump, params: &PumpParams) -> Pump {
    Pump::new(params.clone(), base.fluid.clone(), base.heads, base.effects)
}

impl DesignModel for MonteCarloModel {
    fn base_params(&self) -> &PumpParams {
        &self.study.pump.params
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.study.pump.fluid.vapour_pressure_pa
    }
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics> {
        self.run(params, &self.set, &self.bodies)
    }
    fn base_float(&self) -> Option<FloatShape> {
        base_float(&self.study.drive)
    }
    fn design_metrics(&self, design: &Design) -> Vec<SeaStateMetrics> {
        let Some(drive) = resized_drive(&self.study.drive, design.float) else {
            return self.metrics(&design.pump);
        };
        // The same seed and streams (common random numbers): only the transfer changes.
        let set = build_excitation(
            &self.study.sea_states,
            &|f| drive.transfer(f),
            &self.set.settings,
        )
        .expect("the study's excitation was built once with these settings");
        let bodies: Vec<Body> = set.states.iter().map(|st| drive.body(st.tp_s)).collect();
        self.run(&design.pump, &set, &bodies)
    }
    fn fresh(&self, offset: u64, factor: usize) -> Option<Box<dyn DesignModel>> {
        self.fresh_checked(offset, factor).ok().flatten()
    }
    fn fresh_checked(&self, offset: u64, factor: usize) -> Result<Option<Box<dyn DesignModel>>> {
        boxed(MonteCarloModel::new(&self.study, offset, factor))
    }
}

/// The shape of the study's float (`None` for another drive).
pub(crate) fn base_float(drive: &Drive) -> Option<FloatShape> {
    match drive {
        Drive::Float(f) => Some(FloatShape {
            radius_m: f.radius_m,
            draft_m: f.draft_m,
        }),
        _ => None,
    }
}

/// The study's float drive at the design's shape, `None` when the shape is the study's own
/// (or there is no float). The ballast rule and the table give mass, added mass and damping
/// ([`crate::drive::Float::resized`]); the box was checked against the table
/// ([`super::ProblemSpec::check_float`]), so the table covers every design inside it.
pub(crate) fn resized_drive(drive: &Drive, shape: Option<FloatShape>) -> Option<Drive> {
    let (Drive::Float(f), Some(s)) = (drive, shape) else {
        return None;
    };
    if s.radius_m == f.radius_m && s.draft_m == f.draft_m {
        return None;
    }
    let resized = f
        .resized(s.radius_m, s.draft_m)
        .expect("float variables need default coefficients (ProblemSpec::check_float)")
        .expect("the box lies inside the table (ProblemSpec::check_float)");
    Some(Drive::Float(resized))
}

impl MonteCarloModel {
    /// Every (sea state, realisation) of the excitation `set` on `bodies` through the pump.
    fn run(
        &self,
        params: &PumpParams,
        set: &ExcitationSet,
        bodies: &[Body],
    ) -> Vec<SeaStateMetrics> {
        let pump = design_pump(&self.study.pump, params);
        let items = items_of(set);
        let stats: Vec<_> = items
            .par_iter()
            .map(|&(i, r)| {
                let run = run_realisation(
                    &pump,
                    &bodies[i],
                    &set.states[i].forces_n[r],
                    set.dt_s,
                    set.ramp_samples,
                );
                (run.stats, run.check)
            })
            .collect();
        let mut out: Vec<SeaStateMetrics> = set
            .states
            .iter()
            .map(|s| SeaStateMetrics {
                weight: s.probability,
                ..Default::default()
            })
            .collect();
        for (&(i, r), (st, check)) in items.iter().zip(&stats) {
            record_run(&mut out[i], &pump, st, check, || {
                Some(violation_error(&set.states[i], r, check.violation()?).to_string())
            });
        }
        out
    }
}

/// Add one run's statistics to its sea state's (or record's) `m`; the first run that fails
/// its physical checks is named by `violation` (`None` when it passes).
pub(crate) fn record_run(
    m: &mut SeaStateMetrics,
    pump: &Pump,
    st: &RealisationStats,
    check: &RunCheck,
    violation: impl FnOnce() -> Option<String>,
) {
    if m.violation.is_none() && check.violation().is_some() {
        m.violation = violation();
    }
    m.mean_flow_m3_s.push(st.mean_flow_m3_s);
    m.peak_rod_force_n.push(st.peak_rod_force_n);
    // The free (unclamped) pressure: with cavitation on, the clamped one sits at the vapour
    // pressure and has no gradient in the design.
    m.min_abs_chamber_pressure_pa
        .push(st.min_free_chamber_pressure_pa);
    m.impacts_per_hour.push(st.impacts_per_hour);
    if pump.leak().is_some() {
        m.leakage_share.push(st.leakage_share);
    }
}

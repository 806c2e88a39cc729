//! The record [`DesignModel`]: a record study's records as the design "sea states", each
//! weighted by its duration. Common random numbers: every design draws record k's waves from
//! the same stream (keyed by the record's time stamp, as `wavepump study` does), so the
//! differences between designs are not Monte Carlo noise. The force series are synthesised
//! again for every design and dropped (a record's series is never kept, so memory does not
//! grow with the record's length); records run in parallel and are collected in time order,
//! so the statistics are bit-identical for any thread count and equal to `wavepump study`'s
//! rows for the same pump.

use super::confidence::FlowNoise;
use super::design::{Design, FloatShape, SeaStateMetrics};
use super::montecarlo::{base_float, design_pump, record_run, resized_drive};
use super::problem::{boxed, DesignModel, FlowNoisePilot, RecordContinuity};
use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::pump::PumpParams;
use crate::study::records::{record_context, record_violation, Plan};
use crate::study::Study;
use rayon::prelude::*;

/// A record study as a design model.
pub struct RecordModel {
    study: Study,
    plan: Plan,
    /// The seed offset and realisation factor the model was built with.
    offset_factor: (u64, usize),
    /// The pilot's flow noise ([`RecordModel::with_flow_noise`]).
    noise: Option<FlowNoise>,
}

impl RecordModel {
    /// The model with the study's seed + `seed_offset` and `factor` x its realisations per
    /// record. Every record is checked here (spectrum, BEM range, realisations), so that a
    /// design's evaluation cannot fail afterwards.
    pub fn new(study: &Study, seed_offset: u64, factor: usize) -> Result<Self> {
        let set = study.sea_states.records.as_ref().ok_or_else(|| {
            Error::value(
                "study.sea_states",
                format!(
                    "{} has no [[records]]: not a record study",
                    study.settings.sea_states_file.display()
                ),
            )
        })?;
        let first = set
            .records
            .first()
            .ok_or_else(|| Error::value("study.sea_states", "the record study has no records"))?;
        let s = &study.settings;
        let realisations = u32::try_from(factor.max(1))
            .ok()
            .and_then(|f| s.realisations.checked_mul(f))
            .ok_or_else(|| {
                Error::value(
                    "optimise.check_realisation_factor",
                    format!("{factor} x {} realisations overflows", s.realisations),
                )
            })?;
        let plan = Plan::new(study, first, s.seed.wrapping_add(seed_offset), realisations)?;
        set.records.par_iter().try_for_each(|rec| {
            plan.check(study, rec)
                .map_err(|e| Error::value(record_context(set, rec), e.to_string()).because(e))
        })?;
        Ok(RecordModel {
            study: study.clone(),
            plan,
            offset_factor: (seed_offset, factor),
            noise: None,
        })
    }

    /// The model with the noise of a record's flow estimated by a pilot run of `design` on
    /// twice its realisations per record (the same seed: the model's own realisations and as
    /// many more), pooled by [`FlowNoise::pooled`] around the required flow. Every design's
    /// standard errors then use it (smooth in the design); an error when no record gives
    /// a flow to pool.
    pub fn with_flow_noise(mut self, design: &Design) -> Result<Self> {
        let (offset, factor) = self.offset_factor;
        let pilot = RecordModel::new(&self.study, offset, 2 * factor.max(1))?;
        let q_ref = self.study.settings.required_min_flow_m3_s;
        let metrics = pilot.design_metrics(design);
        let noise = FlowNoise::pooled(&metrics, q_ref).ok_or_else(|| {
            Error::value(
                "optimise.constraints",
                "confidence: no record flows at the start design, so the Monte Carlo noise of \
                 a record's flow cannot be estimated; start from a design that delivers",
            )
        })?;
        self.noise = Some(noise);
        Ok(self)
    }

    /// The model with the flow noise `noise` estimated elsewhere (a table's nodes).
    pub(crate) fn with_noise(mut self, noise: FlowNoise) -> Self {
        self.noise = Some(noise);
        self
    }

    /// Number of records.
    pub fn records_count(&self) -> usize {
        self.record_list().len()
    }

    /// Realisations per record.
    pub fn realisations(&self) -> usize {
        self.plan.realisations as usize
    }

    /// Number of (record, realisation) simulations per design.
    pub fn simulations_per_design(&self) -> usize {
        self.record_list().len() * self.plan.realisations as usize
    }

    fn record_list(&self) -> &[crate::sea::records::SeaRecord] {
        self.study
            .sea_states
            .records
            .as_ref()
            .map_or(&[], |set| &set.records)
    }
}

impl DesignModel for RecordModel {
    fn base_params(&self) -> &PumpParams {
        &self.study.pump.params
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.study.pump.fluid.vapour_pressure_pa
    }
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics> {
        self.run(params, &self.plan, &self.study.drive)
    }
    fn base_float(&self) -> Option<FloatShape> {
        base_float(&self.study.drive)
    }
    fn design_metrics(&self, design: &Design) -> Vec<SeaStateMetrics> {
        match resized_drive(&self.study.drive, design.float) {
            // The same streams (common random numbers): only the transfer and body change.
            Some(drive) => self.run(&design.pump, &self.plan.with_drive(&drive), &drive),
            None => self.metrics(&design.pump),
        }
    }
    fn fresh(&self, offset: u64, factor: usize) -> Option<Box<dyn DesignModel>> {
        self.fresh_checked(offset, factor).ok().flatten()
    }
    fn fresh_checked(&self, offset: u64, factor: usize) -> Result<Option<Box<dyn DesignModel>>> {
        boxed(RecordModel::new(&self.study, offset, factor))
    }
    fn flow_noise(&self) -> Option<FlowNoise> {
        self.noise
    }
    fn records(&self) -> Option<RecordContinuity> {
        Some(RecordContinuity {
            required_min_flow_m3_s: self.study.settings.required_min_flow_m3_s,
            tank: self.study.tank,
        })
    }
}

impl RecordModel {
    /// Every record through the pump `params` driven by `drive` (tabulated in `plan`).
    fn run(&self, params: &PumpParams, plan: &Plan, drive: &Drive) -> Vec<SeaStateMetrics> {
        let pump = design_pump(&self.study.pump, params);
        let st = &self.study;
        let set = st
            .sea_states
            .records
            .as_ref()
            .expect("a record model has records");
        self.record_list()
            .par_iter()
            .map(|rec| {
                let checked = "every record was checked by RecordModel::new";
                let prep = plan.prepare_on(st, drive, rec).expect(checked);
                let mut m = SeaStateMetrics {
                    weight: rec.weight_s,
                    ..Default::default()
                };
                for r in 0..plan.realisations {
                    let (s, check) = plan.simulate(st, &pump, rec, &prep, r).expect(checked);
                    record_run(&mut m, &pump, &s, &check, || {
                        Some(record_violation(set, rec, r, check.violation()?).to_string())
                    });
                }
                m
            })
            .collect()
    }
}

impl FlowNoisePilot for RecordModel {
    fn piloted(self, design: &Design) -> Result<Self> {
        self.with_flow_noise(design)
    }
}

//! The table [`DesignModel`] (`[optimise] evaluation = "table"`): a record study's designs
//! evaluated on its certified transfer table ([`crate::study::table::RecordTable`]), built
//! and checked once with the study's own pump. The grid, the nodes' spectra and their random
//! streams are then held fixed for every design (common random numbers), so a design costs
//! the table's nodes instead of every record, and the finite differences of the SQP stay
//! smooth. The out-of-sample check is exact: the optimum is simulated on every record with a
//! fresh seed ([`RecordModel`]), and the flow noise of a `confidence` comes from the table's
//! nodes at the start design: the spread of their realisations, each one realisation of
//! `duration_s` on a node's sea state, as a record's exact realisation is (no exact pilot:
//! on ten years that would cost two exact designs). A constraint's standard error holds the
//! table's own error too: its nodes' Monte Carlo error, common to every record they serve
//! ([`NodeNoise`], each design's pilot streams), which the records' independent noise does
//! not see and which, at an optimum crowded at the required flow, moves availability and the
//! tank's share as one.

use super::confidence::{FlowNoise, NodeNoise, REPLICATES};
use super::design::{Design, FloatShape, SeaStateMetrics};
use super::montecarlo::{base_float, design_pump, resized_drive};
use super::problem::{DesignModel, FlowNoisePilot, RecordContinuity};
use super::records::RecordModel;
use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::pump::PumpParams;
use crate::study::records::RecordRow;
use crate::study::table::{RecordTable, TableCheck};
use crate::study::Study;

/// A record study's certified table as a design model.
pub struct TableModel {
    study: Study,
    table: RecordTable,
    /// The table's check at the study's own pump (`table_check` of a table-mode study).
    check: TableCheck,
    /// The exact model: the out-of-sample check and the flow-noise pilot.
    exact: RecordModel,
    /// Every record's corners on the table (node, weight), for the nodes' common error.
    stencils: std::sync::Arc<[Vec<(usize, f64)>]>,
}

impl TableModel {
    /// Build, adapt and check the study's table (its `[table]` settings), and the exact
    /// model for the verification (every record checked).
    pub fn new(study: &Study) -> Result<Self> {
        let (table, run) = RecordTable::build(study)?;
        Ok(TableModel {
            stencils: table.record_stencils().into(),
            study: study.clone(),
            table,
            check: run.check,
            exact: RecordModel::new(study, 0, 1)?,
        })
    }

    /// The table's check at the study's pump.
    pub fn table_check(&self) -> &TableCheck {
        &self.check
    }

    /// Simulations per design (the nodes, and the records outside the table, x realisations).
    pub fn simulations_per_design(&self) -> u64 {
        self.table.simulations_per_design()
    }

    /// The model with the flow noise of `design` pooled from the table's nodes (their
    /// realisations' spread, [`FlowNoise::pooled_sd`], the records' band of flows).
    pub fn with_flow_noise(mut self, design: &Design) -> Result<Self> {
        let drive = resized_drive(&self.study.drive, design.float);
        let drive = drive.as_ref().unwrap_or(&self.study.drive);
        let pump = design_pump(&self.study.pump, &design.pump);
        let values = self.table.node_values(&self.study, &pump, drive)?;
        let q_ref = self.study.settings.required_min_flow_m3_s;
        let noise = FlowNoise::pooled_sd(&values.flow_spread(), q_ref).ok_or_else(|| {
            Error::value(
                "optimise.constraints",
                "confidence: no table node flows at the start design, so the Monte Carlo noise \
                 of a record's flow cannot be estimated; start from a design that delivers",
            )
        })?;
        self.exact = self.exact.with_noise(noise);
        Ok(self)
    }

    /// Every record's figures for the pump `params` driven by `drive`, on the fixed table,
    /// and the nodes' common error at that design. A design whose node runs fail (a
    /// physical check) is infeasible: its error is the first record's violation.
    fn run(&self, params: &PumpParams, drive: &Drive) -> (Vec<SeaStateMetrics>, Option<NodeNoise>) {
        let pump = design_pump(&self.study.pump, params);
        match self.table.evaluate_values(&self.study, &pump, drive) {
            Ok((rows, values)) => {
                let dev = values.stream_deviations();
                let noise = NodeNoise::new(
                    &dev,
                    &values.realisations(),
                    self.stencils.clone(),
                    REPLICATES,
                );
                (rows.iter().map(metrics_of).collect(), noise)
            }
            Err(e) => {
                let mut m = self.exact_failure();
                if let Some(first) = m.first_mut() {
                    first.violation = Some(format!("table mode: {e}"));
                }
                (m, None)
            }
        }
    }

    /// Zero figures for every record (a design the table could not evaluate).
    fn exact_failure(&self) -> Vec<SeaStateMetrics> {
        (0..self.exact.records_count())
            .map(|_| SeaStateMetrics {
                weight: 1.0,
                mean_flow_m3_s: vec![0.0],
                ..Default::default()
            })
            .collect()
    }
}

/// A table row as a record's statistics: one "realisation", its mean flow and peak force
/// (the chamber pressure, impacts and leak are not tabulated; the constraints that need them
/// are refused in table mode).
fn metrics_of(r: &RecordRow) -> SeaStateMetrics {
    SeaStateMetrics {
        weight: r.duration_weight_s,
        mean_flow_m3_s: vec![r.mean_flow_m3_s],
        peak_rod_force_n: vec![r.peak_rod_force_n],
        ..Default::default()
    }
}

impl DesignModel for TableModel {
    fn base_params(&self) -> &PumpParams {
        &self.study.pump.params
    }
    fn vapour_pressure_pa(&self) -> f64 {
        self.study.pump.fluid.vapour_pressure_pa
    }
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics> {
        self.run(params, &self.study.drive).0
    }
    fn base_float(&self) -> Option<FloatShape> {
        base_float(&self.study.drive)
    }
    fn design_metrics(&self, design: &Design) -> Vec<SeaStateMetrics> {
        self.design_metrics_with_noise(design).0
    }
    fn design_metrics_with_noise(
        &self,
        design: &Design,
    ) -> (Vec<SeaStateMetrics>, Option<NodeNoise>) {
        match resized_drive(&self.study.drive, design.float) {
            Some(drive) => self.run(&design.pump, &drive),
            None => self.run(&design.pump, &self.study.drive),
        }
    }
    fn fresh(&self, offset: u64, factor: usize) -> Option<Box<dyn DesignModel>> {
        self.exact.fresh(offset, factor)
    }
    fn fresh_checked(&self, offset: u64, factor: usize) -> Result<Option<Box<dyn DesignModel>>> {
        self.exact.fresh_checked(offset, factor)
    }
    fn records(&self) -> Option<RecordContinuity> {
        self.exact.records()
    }
    fn flow_noise(&self) -> Option<FlowNoise> {
        self.exact.flow_noise()
    }
}

impl FlowNoisePilot for TableModel {
    fn piloted(self, design: &Design) -> Result<Self> {
        self.with_flow_noise(design)
    }
}

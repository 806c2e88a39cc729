//! How a table realises its nodes (`docs/study.md`, "Cost of table mode"): the pilot's
//! allocation ([`precision::allocate`]), then top-ups until the year figures' standard
//! errors, estimated from every stream the nodes have, meet their targets.
//!
//! The allocation needs the nodes' stream covariance before the nodes are realised, so it
//! takes it from the pilot's `min_realisations` streams, whose relative error is about
//! 1 / sqrt(2 (streams - 1)) (41 % on 4 streams). Once realised, the nodes hold many more
//! streams: [`precision::variance_nested`] estimates the same variance from all of them.
//! So the pilot's allocation aims at twice the targets ([`FIRST_STAGE`]), and when the
//! estimate from all the streams is above a target, the allocation is redone with the pilot's
//! prediction scaled by the ratio of the two estimates at the realisations reached (only
//! ever more realisations), and the new streams run; at most [`MAX_TOP_UPS`] times, or until
//! the nodes that need more are at `max_realisations` (the check then flags it).
//!
//! The targets are the stated `flow_standard_error` and `availability_standard_error`, or
//! `exact_error_share` (default a half) of exact mode's own Monte Carlo error on the same
//! figures where that is larger: a table need not be more precise than twice exact mode's
//! answer (on a month of 180 s realisations exact mode's availability carries 0.8 points).

use super::{precision, total, NodeValues, Pilot, RecordTable};
use crate::drive::Drive;
use crate::error::Result;
use crate::pump::Pump;
use crate::study::config::Study;
use crate::study::records::FigureSums;
use precision::FigureErrors;

/// Top-ups after the pilot's allocation, at most.
pub(crate) const MAX_TOP_UPS: u32 = 4;

/// The pilot's allocation aims at its targets' variance times this (twice the standard
/// errors, about a quarter of the realisations): the pilot's covariance is too rough to
/// spend the whole allocation on, and realisations once run cannot be taken back; the
/// top-ups then aim at the targets themselves with the covariance from all the streams.
const FIRST_STAGE: f64 = 4.0;

/// The largest correction of the pilot's covariance either way (a ratio of variances).
const BIAS_LIMIT: f64 = 100.0;

impl RecordTable {
    /// The node values of the study's own design from the adapted grid's `pilot`: realised
    /// to the pilot's allocation, then topped up (module docs).
    pub(super) fn realise(&mut self, study: &Study, pilot: Pilot) -> Result<NodeValues> {
        let (pump, drive) = (&study.pump, &study.drive);
        let first = (1.0 / FIRST_STAGE, 1.0 / FIRST_STAGE);
        self.realisations = self.allocate(study, &pilot.all, &pilot, first);
        self.check_size(study)?;
        let mut values = self.top_up(study, pump, drive, pilot)?;
        while self.top_ups < MAX_TOP_UPS {
            let Some(bias) = self.pilot_bias(study, &values) else {
                break;
            };
            let next: Vec<u32> = self
                .allocate(study, &values.sums, &values.pilot, bias)
                .iter()
                .zip(&self.realisations)
                .map(|(&a, &b)| a.max(b))
                .collect();
            if next == self.realisations {
                break;
            }
            let from = std::mem::replace(&mut self.realisations, next);
            self.check_size(study)?;
            values = self.top_up_more(study, pump, drive, values, &from)?;
            self.top_ups += 1;
        }
        Ok(values)
    }

    /// The year figures' standard-error targets: the stated ones, or
    /// `exact_error_share` of exact mode's own error on them (from the node `sums`' spread,
    /// [`precision::exact_mode_error`]) where that is larger.
    pub(super) fn year_targets_of(&self, study: &Study, sums: &[FigureSums]) -> FigureErrors {
        let ts = &self.settings;
        let t = self.targets(study);
        let (served, w) = (self.served(), self.total_weight_s());
        let exact = precision::exact_mode_error(&served, w, sums, &t, study.settings.realisations);
        let share = ts.exact_error_share;
        FigureErrors {
            mean_flow: ts.flow_standard_error.max(share * exact.mean_flow),
            availability: ts
                .availability_standard_error
                .max(share * exact.availability),
        }
    }

    /// Realisations per node for the year figures' targets (each divided by the square
    /// root of its `bias`, the pilot covariance's correction), from the pilot's covariance,
    /// the nodes' spread and influence in `sums`, within [`min_realisations`,
    /// `max_realisations`].
    fn allocate(
        &self,
        study: &Study,
        sums: &[FigureSums],
        pilot: &Pilot,
        bias: (f64, f64),
    ) -> Vec<u32> {
        let ts = &self.settings;
        let t = self.targets(study);
        let inf = precision::influence(&self.served(), self.total_weight_s(), sums, &t);
        let dev = precision::deviations(&pilot.streams, &pilot.all);
        let t = precision::Targets {
            mean_flow: t.mean_flow / bias.0.sqrt(),
            availability: t.availability / bias.1.sqrt(),
            ..t
        };
        let range = (ts.min_realisations, ts.max_realisations);
        precision::allocate(&inf, &dev, sums, &t, range)
    }

    /// `None` when both year figures' standard errors from all the streams of `values`
    /// meet their targets; else the ratios (flow, availability) of those variances to the
    /// pilot covariance's at the realisations reached.
    fn pilot_bias(&self, study: &Study, values: &NodeValues) -> Option<(f64, f64)> {
        let t = self.targets(study);
        let inf = precision::influence(&self.served(), self.total_weight_s(), &values.sums, &t);
        let all = precision::errors_nested(&inf, &precision::deviations_nested(&values.runs));
        let availability = t.q_min > 0.0;
        if all.mean_flow <= t.mean_flow && (!availability || all.availability <= t.availability) {
            return None;
        }
        let n: Vec<f64> = self.realisations.iter().map(|&v| f64::from(v)).collect();
        let dev = precision::deviations(&values.pilot.streams, &values.pilot.all);
        let pilot = precision::errors(&inf, &dev, &n);
        let ratio = |a: f64, p: f64| {
            if p > 0.0 {
                (a / p).powi(2).clamp(1.0 / BIAS_LIMIT, BIAS_LIMIT)
            } else {
                BIAS_LIMIT
            }
        };
        Some((
            ratio(all.mean_flow, pilot.mean_flow),
            ratio(all.availability, pilot.availability),
        ))
    }

    /// The year figures' standard errors of the node `values` at their realisations (from
    /// all their streams), and exact mode's own error on them.
    pub(super) fn figure_errors(
        &self,
        study: &Study,
        values: &NodeValues,
    ) -> (FigureErrors, FigureErrors) {
        let (served, w, sums) = (self.served(), self.total_weight_s(), &values.sums);
        let t = self.targets(study);
        let inf = precision::influence(&served, w, sums, &t);
        let dev = precision::deviations_nested(&values.runs);
        let exact = precision::exact_mode_error(&served, w, sums, &t, study.settings.realisations);
        (precision::errors_nested(&inf, &dev), exact)
    }

    /// The node values from the nodes' `pilot` sums: each node's realisations after the
    /// pilot's added, up to its allocation.
    pub(super) fn top_up(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        pilot: Pilot,
    ) -> Result<NodeValues> {
        let n0 = self.settings.min_realisations;
        let reals: Vec<_> = self.realisations.iter().map(|&n| n0..n.max(n0)).collect();
        let more = self.simulate_nodes(study, pump, drive, 0, &reals)?;
        let runs: Vec<Vec<FigureSums>> = more
            .into_iter()
            .enumerate()
            .map(|(n, m)| pilot.streams.iter().map(|st| st[n]).chain(m).collect())
            .collect();
        let mut values = NodeValues {
            sums: Vec::new(),
            pilot,
            runs,
        };
        values.sums = values.summed(n0 as usize);
        Ok(values)
    }

    /// `values` with every corner of a checked record realised on at least `k` streams
    /// (the judged check's, [`RecordTable::judged_check`]).
    pub(super) fn top_up_corners(
        &mut self,
        study: &Study,
        values: NodeValues,
        k: u32,
    ) -> Result<NodeValues> {
        let mut next = self.realisations.clone();
        for &i in &self.check {
            for (c, _) in self.record_corners(i) {
                next[c] = next[c].max(k);
            }
        }
        let from = std::mem::replace(&mut self.realisations, next);
        self.check_size(study)?;
        self.top_up_more(study, &study.pump, &study.drive, values, &from)
    }

    /// `values` with each node's streams from `from` (its realisations before) up to its
    /// allocation added.
    fn top_up_more(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        mut values: NodeValues,
        from: &[u32],
    ) -> Result<NodeValues> {
        let reals: Vec<_> = self
            .realisations
            .iter()
            .zip(from)
            .map(|(&n, &f)| f..n)
            .collect();
        let more = self.simulate_nodes(study, pump, drive, 0, &reals)?;
        for (r, m) in values.runs.iter_mut().zip(more) {
            r.extend(m);
        }
        values.sums = values.summed(self.settings.min_realisations as usize);
        Ok(values)
    }
}

impl NodeValues {
    /// Each node's sums over all its streams: the pilot's, then the rest (from stream
    /// `n0`) summed in stream order, the same operations however many top-ups ran.
    fn summed(&self, n0: usize) -> Vec<FigureSums> {
        self.pilot
            .all
            .iter()
            .zip(&self.runs)
            .map(|(p, r)| {
                let mut s = *p;
                s.merge(&total(&r[n0.min(r.len())..]));
                s
            })
            .collect()
    }
}

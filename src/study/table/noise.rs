//! The Monte Carlo noise left in the certifying check, and a check that is honest about it.
//!
//! The check compares a record simulated exactly with the table interpolated from its
//! cell's corners, both on the same streams. When the record's spectrum is the node
//! family's (a parametric record), the same streams give the same waves and the noise
//! cancels in the difference. A measured spectrum is not the family's: the same streams
//! then give different waves, and the difference keeps Monte Carlo noise. On the NDBC month
//! (`docs/study.md`, "Table mode") that noise is the largest part of the pilot check's error.
//!
//! So the check reports it: every checked record's paired difference
//! d_r = q_table,r - q_exact,r per stream r (the table's value of stream r interpolated from
//! the corners' flows of that stream, which [`super::NodeValues`] keeps for every pilot
//! stream, so no corner is simulated again) gives the standard error sd(d) / sqrt(n) of its
//! error (`flow_error_noise`; the differences of the check's pilot streams give sd(d), n is
//! the streams the check compares on).
//!
//! The check takes its streams incrementally: it starts on the first
//! `check_min_realisations` of the pilot's streams and adds one at a time, up to
//! `min_realisations`, until the p95 of that noise is at most [`CHECK_NOISE_SHARE`] of
//! `flow_error_p95` (on parametric records two streams do). And when the check on those
//! streams does not pass, it is judged on all the table's streams: the check records
//! simulated exactly on the streams of the most realised node (the pilot's streams reused,
//! only the rest run), the table interpolated from the nodes' full means, so that the noise
//! falls by sqrt(streams / pilot streams) before the result is judged
//! (`check_realisations`). `simulations.check` counts the check records' exact runs:
//! records checked x `check_realisations`, each stream run once.

use super::check::ErrorQuantiles;
use super::{total, NodeValues, Pilot, RecordTable};
use crate::drive::Drive;
use crate::error::Result;
use crate::pump::Pump;
use crate::study::config::Study;
use crate::study::records::{FigureSums, RecordMeans};

/// The check's noise (p95 over its records) the first check allows, as a share of
/// `flow_error_p95`: below it the check's error is mostly the table's own.
pub(crate) const CHECK_NOISE_SHARE: f64 = 0.5;

/// The exact side of a check: the checked records on streams `0..realisations`, the first
/// of them (the pilot streams the paired differences use) kept stream by stream.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CheckRun {
    /// `[stream][check record]` on the paired streams.
    streams: Vec<Vec<FigureSums>>,
    /// Per check record, the sums over every stream judged.
    exact: Vec<FigureSums>,
    pub realisations: u32,
}

/// The sample standard deviation of `d` (0 for fewer than two).
fn sample_sd(d: &[f64]) -> f64 {
    let n = d.len();
    if n < 2 {
        return 0.0;
    }
    let m = d.iter().sum::<f64>() / n as f64;
    (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
}

impl CheckRun {
    /// Of the checked records' runs `runs` (`[record][stream]`, streams from 0), the first
    /// `paired` streams kept one by one.
    fn of(runs: &[Vec<FigureSums>], paired: u32) -> CheckRun {
        let streams = (0..paired as usize)
            .map(|r| runs.iter().map(|rec| rec[r]).collect())
            .collect();
        CheckRun {
            streams,
            exact: runs.iter().map(|rec| total(rec)).collect(),
            realisations: runs.first().map_or(0, |r| r.len() as u32),
        }
    }

    /// The run with the checked records' next streams `more` (`[record][stream]`) added:
    /// paired too when `paired`.
    fn extended(mut self, more: &[Vec<FigureSums>], paired: bool) -> CheckRun {
        let k = more.first().map_or(0, Vec::len);
        if paired {
            for r in 0..k {
                self.streams.push(more.iter().map(|rec| rec[r]).collect());
            }
        }
        for (e, m) in self.exact.iter_mut().zip(more) {
            e.merge(&total(m));
        }
        self.realisations += k as u32;
        self
    }

    /// The exact means of the checked records.
    pub(crate) fn means(&self) -> Vec<RecordMeans> {
        self.exact.iter().map(FigureSums::means).collect()
    }

    /// The standard error of every checked record's relative flow error against `table`
    /// (its nodes' `pilot` streams): sd_r(q_table,r - q_exact,r) / sqrt(realisations) /
    /// max(q_exact, `flow_floor_m3_s`), p50, p95 and the largest.
    pub(super) fn flow_error_noise(&self, table: &RecordTable, pilot: &Pilot) -> ErrorQuantiles {
        let n = f64::from(self.realisations.max(1)).sqrt();
        let floor = table.settings.flow_floor_m3_s;
        let se: Vec<f64> = table
            .check
            .iter()
            .enumerate()
            .map(|(j, &i)| {
                let d: Vec<f64> = self
                    .streams
                    .iter()
                    .zip(&pilot.streams)
                    .map(|(ex, nodes)| {
                        let e = ex[j].means().mean_flow_m3_s;
                        table
                            .interpolate_sums(nodes, i)
                            .map_or(e, |m| m.mean_flow_m3_s)
                            - e
                    })
                    .collect();
                sample_sd(&d) / n / self.exact[j].means().mean_flow_m3_s.max(floor)
            })
            .collect();
        ErrorQuantiles::of(&se)
    }
}

impl RecordTable {
    /// The check of `pump` and `drive` on streams `0..reals`: the checked records simulated
    /// exactly, the first `check_streams` kept for the paired differences.
    pub(crate) fn check_run(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        reals: u32,
    ) -> Result<CheckRun> {
        let runs = self.exact(study, pump, drive, &self.check, 0..reals)?;
        Ok(CheckRun::of(&runs, self.check_streams.min(reals)))
    }

    /// The first check of a build: streams added one at a time, from
    /// `check_min_realisations` up to `min_realisations`, until the p95 of the check's noise
    /// against the first grid's `pilot` is at most [`CHECK_NOISE_SHARE`] x `flow_error_p95`
    /// (the pilot's check sums are then set to the streams taken).
    pub(super) fn first_check(&mut self, study: &Study, pilot: &mut Pilot) -> Result<CheckRun> {
        let (pump, drive) = (&study.pump, &study.drive);
        let mut run = self.check_run(study, pump, drive, self.check_streams)?;
        let ts = &self.settings;
        let target = CHECK_NOISE_SHARE * ts.flow_error_p95;
        while self.check_streams < ts.min_realisations
            && run.flow_error_noise(self, pilot).p95 > target
        {
            let r = self.check_streams;
            let more = self.exact(study, pump, drive, &self.check, r..r + 1)?;
            run = run.extended(&more, true);
            self.check_streams += 1;
        }
        self.check_realisations = self.check_streams;
        *pilot = self.pilot_of(std::mem::take(&mut pilot.streams));
        Ok(run)
    }

    /// The check that is judged, from the build's check `run` on the pilot streams: that
    /// one when it passes (or no node has more streams), else extended to the streams of
    /// the most realised node (noted in `check_realisations`, which
    /// [`RecordTable::check`] then uses for every design).
    pub(crate) fn judged_check(
        &mut self,
        study: &Study,
        values: &NodeValues,
        run: CheckRun,
    ) -> Result<CheckRun> {
        let p95 = ErrorQuantiles::of(&self.check_errors(&values.pilot.check, &run.means())).p95;
        let most = self.realisations.iter().copied().max().unwrap_or(0);
        if p95 <= self.settings.flow_error_p95 || most <= run.realisations {
            return Ok(run);
        }
        let (pump, drive) = (&study.pump, &study.drive);
        let more = self.exact(study, pump, drive, &self.check, run.realisations..most)?;
        self.check_realisations = most;
        Ok(run.extended(&more, false))
    }

    /// The node sums the check compares on: the pilot's check streams, or all the table's
    /// when the check runs on all its streams.
    pub(crate) fn check_sums<'a>(&self, values: &'a NodeValues) -> &'a [FigureSums] {
        if self.check_realisations > self.check_streams {
            &values.sums
        } else {
            &values.pilot.check
        }
    }
}

/// Why a check with the p95 flow error `p95` did not pass, as far as its `noise` tells:
/// the noise could explain it when the p95 of the standard errors is at least half the p95
/// (the p95 of pure noise is about twice its standard error); else the error is the table's
/// own (the node family's shape against the records' spectra, or interpolation).
pub(crate) fn noise_note(noise: &ErrorQuantiles, p95: f64, reals: u32) -> String {
    if noise.p95 >= 0.5 * p95 {
        format!(
            "the check's Monte Carlo noise is not resolved: the standard error of a checked record's flow error is up to {:.4} (p95) on {reals} streams, so noise alone could explain the p95 (the records' spectra are not the nodes', so the noise does not cancel between them)",
            noise.p95
        )
    } else {
        format!(
            "the check's Monte Carlo noise is resolved (standard error up to {:.4}, p95, on {reals} streams): the error is the table's own, the node family's shape against the records' spectra or interpolation",
            noise.p95
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sample standard deviation of 1, 2, 3, 4 is sqrt(5/3); of one value, 0.
    #[test]
    fn sample_sd_is_the_unbiased_one() {
        assert!((sample_sd(&[1.0, 2.0, 3.0, 4.0]) - (5.0f64 / 3.0).sqrt()).abs() < 1e-15);
        assert_eq!(sample_sd(&[2.0]), 0.0);
    }

    /// A check run keeps its paired streams one by one and sums every stream once: the
    /// first streams of the records' runs, the totals over all, the streams added later
    /// counted once (the flows add up to the sum of every stream's flow).
    #[test]
    fn a_check_run_counts_every_stream_once() {
        let one = |q: f64| FigureSums {
            n: 1,
            flow: q,
            flow_sq: q * q,
            ..FigureSums::default()
        };
        let runs: Vec<Vec<FigureSums>> = (0..2)
            .map(|k| (0..3).map(|r| one(f64::from(10 * k + r))).collect())
            .collect();
        let run = CheckRun::of(&runs, 2);
        assert_eq!(run.realisations, 3);
        assert_eq!(run.streams.len(), 2);
        assert_eq!(run.streams[1][1].flow, 11.0);
        let more: Vec<Vec<FigureSums>> = (0..2).map(|k| vec![one(f64::from(100 * k))]).collect();
        let run = run.extended(&more, false);
        assert_eq!((run.realisations, run.streams.len()), (4, 2));
        assert_eq!(run.exact[1].n, 4);
        assert_eq!(run.exact[1].flow, 10.0 + 11.0 + 12.0 + 100.0);
        assert!((run.means()[0].mean_flow_m3_s - 3.0 / 4.0).abs() < 1e-15);
    }
}

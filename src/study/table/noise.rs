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
//! streams does not pass, it is judged on K streams, as many as its noise needs (the p95 over
//! the records of (sd(d) / (CHECK_NOISE_SHARE `flow_error_p95` q))^2): every corner of a
//! checked record topped up to K streams, the checked records run on them (the pilot's
//! streams reused), and each record compared with its corners' sums over the same K streams
//! ([`Pairs`]), so that the comparison stays paired and the noise falls by
//! sqrt(K / pilot streams) before the result is judged
//! (`check_realisations`). `simulations.check` counts the check records' exact runs:
//! records checked x `check_realisations`, each stream run once.

use super::check::{ErrorQuantiles, Pairs};
use super::{total, NodeValues, Pilot, RecordTable};
use crate::drive::Drive;
use crate::error::Result;
use crate::pump::Pump;
use crate::study::config::Study;
use crate::study::records::{FigureSums, RecordMeans};

/// The check's noise (p95 over its records) the first check allows, as a share of
/// `flow_error_p95`: below it the check's error is mostly the table's own.
pub(crate) const CHECK_NOISE_SHARE: f64 = 0.5;

/// The exact side of a check: the checked records on streams `0..realisations`, kept
/// stream by stream (the paired differences and the comparison on the streams a record's
/// corners share, [`Pairs`]).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CheckRun {
    /// `[stream][check record]`.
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
    /// The checked records' runs `runs` (`[record][stream]`, streams from 0).
    fn of(runs: &[Vec<FigureSums>]) -> CheckRun {
        let k = runs.first().map_or(0, Vec::len);
        let streams = (0..k)
            .map(|r| runs.iter().map(|rec| rec[r]).collect())
            .collect();
        CheckRun {
            streams,
            exact: runs.iter().map(|rec| total(rec)).collect(),
            realisations: runs.first().map_or(0, |r| r.len() as u32),
        }
    }

    /// The run with the checked records' next streams `more` (`[record][stream]`) added.
    fn extended(mut self, more: &[Vec<FigureSums>]) -> CheckRun {
        let k = more.first().map_or(0, Vec::len);
        for r in 0..k {
            self.streams.push(more.iter().map(|rec| rec[r]).collect());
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

    /// The exact figures of checked record `j` on its first `m` streams.
    fn first_streams(&self, j: usize, m: u32) -> RecordMeans {
        let mut s = FigureSums::default();
        for st in &self.streams[..m as usize] {
            s.merge(&st[j]);
        }
        s.means()
    }

    /// The standard error of every checked record's relative flow error against `table`
    /// (its nodes' `pilot` streams): [`CheckRun::paired_sd`] / sqrt(n_j), n_j the streams
    /// record j is compared on (`streams`, else all of this run's), p50, p95 and the
    /// largest.
    pub(super) fn flow_error_noise(
        &self,
        table: &RecordTable,
        pilot: &Pilot,
        streams: Option<&[u32]>,
    ) -> ErrorQuantiles {
        let n = |j: usize| f64::from(streams.map_or(self.realisations, |s| s[j]).max(1)).sqrt();
        let sd = self.paired_sd(table, pilot);
        let se: Vec<f64> = sd.iter().enumerate().map(|(j, s)| s / n(j)).collect();
        ErrorQuantiles::of(&se)
    }

    /// Per checked record, the sample sd of its paired differences
    /// d_r = q_table,r - q_exact,r over the `pilot` streams this run holds (the table's
    /// value of stream r interpolated from the corners' stream r), relative to
    /// max(q_exact, `flow_floor_m3_s`).
    fn paired_sd(&self, table: &RecordTable, pilot: &Pilot) -> Vec<f64> {
        let floor = table.settings.flow_floor_m3_s;
        table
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
                sample_sd(&d) / self.exact[j].means().mean_flow_m3_s.max(floor)
            })
            .collect()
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
        Ok(CheckRun::of(&runs))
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
            && run.flow_error_noise(self, pilot, None).p95 > target
        {
            let r = self.check_streams;
            let more = self.exact(study, pump, drive, &self.check, r..r + 1)?;
            run = run.extended(&more);
            self.check_streams += 1;
        }
        self.check_realisations = self.check_streams;
        *pilot = self.pilot_of(std::mem::take(&mut pilot.streams));
        Ok(run)
    }

    /// The check that is judged, from the build's check `run` on the pilot streams: that
    /// one when it passes, else on K streams, enough for the p95 of its noise to fall to
    /// [`CHECK_NOISE_SHARE`] of `flow_error_p95` ([`RecordTable::check_streams_needed`]):
    /// every corner of a checked record topped up to K streams (`values`), the checked
    /// records run on them, K noted in `check_realisations` (which [`RecordTable::check`]
    /// then uses for every design).
    pub(crate) fn judged_check(
        &mut self,
        study: &Study,
        values: &mut NodeValues,
        run: CheckRun,
    ) -> Result<CheckRun> {
        let p95 = ErrorQuantiles::of(&self.check_errors(&values.pilot.check, &run.means())).p95;
        if p95 <= self.settings.flow_error_p95 {
            return Ok(run);
        }
        let k = self.check_streams_needed(&run, &values.pilot);
        if k <= run.realisations {
            return Ok(run);
        }
        *values = self.top_up_corners(study, std::mem::take(values), k)?;
        let (pump, drive) = (&study.pump, &study.drive);
        let more = self.exact(study, pump, drive, &self.check, run.realisations..k)?;
        self.check_realisations = k;
        Ok(run.extended(&more))
    }

    /// The streams the judged check needs: per checked record, K_j = (sd_j(d) /
    /// ([`CHECK_NOISE_SHARE`] `flow_error_p95` max(q_exact, floor)))^2 from the paired
    /// differences d of the `pilot` streams `run` holds, and their p95, within
    /// [`min_realisations`, `max_realisations`].
    fn check_streams_needed(&self, run: &CheckRun, pilot: &Pilot) -> u32 {
        let ts = &self.settings;
        let goal = CHECK_NOISE_SHARE * ts.flow_error_p95;
        let sd = run.paired_sd(self, pilot);
        let mut k: Vec<f64> = sd.iter().map(|s| (s / goal).powi(2).ceil()).collect();
        k.sort_by(f64::total_cmp);
        let k95 = super::check::quantile(&k, 0.95).ceil();
        let (lo, hi) = (
            f64::from(ts.min_realisations),
            f64::from(ts.max_realisations),
        );
        k95.clamp(lo, hi) as u32
    }

    /// Per checked record, the streams all its cell's corners have.
    fn shared_streams(&self, values: &NodeValues) -> Vec<u32> {
        self.check
            .iter()
            .map(|&i| {
                let corners = self.record_corners(i);
                let n = corners.iter().map(|&(c, _)| values.runs[c].len()).min();
                n.unwrap_or(0) as u32
            })
            .collect()
    }

    /// The checked records as the check compares them ([`Pairs`]): on the pilot's check
    /// streams, or, when the check runs on more, each record on the streams its corners
    /// share (at most the `run`'s).
    pub(crate) fn pairs(&self, values: &NodeValues, run: &CheckRun) -> Pairs {
        let exact = run.means();
        if self.check_realisations <= self.check_streams {
            let sums = &values.pilot.check;
            let table = self.check.iter().zip(&exact);
            return Pairs {
                table: table
                    .map(|(&i, e)| self.interpolate_sums(sums, i).unwrap_or(*e))
                    .collect(),
                exact,
                streams: None,
            };
        }
        let streams: Vec<u32> = self
            .shared_streams(values)
            .into_iter()
            .map(|m| m.min(run.realisations))
            .collect();
        let table = self
            .check
            .iter()
            .zip(&streams)
            .zip(&exact)
            .map(|((&i, &m), e)| {
                let prefix = |c: usize| total(&values.runs[c][..m as usize]).means();
                self.interpolate_with(i, prefix).unwrap_or(*e)
            });
        Pairs {
            table: table.collect(),
            exact: (0..streams.len())
                .map(|j| run.first_streams(j, streams[j]))
                .collect(),
            streams: Some(streams),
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
        let run = CheckRun::of(&runs);
        assert_eq!(run.realisations, 3);
        assert_eq!(run.streams.len(), 3);
        assert_eq!(run.streams[1][1].flow, 11.0);
        let more: Vec<Vec<FigureSums>> = (0..2).map(|k| vec![one(f64::from(100 * k))]).collect();
        let run = run.extended(&more);
        assert_eq!((run.realisations, run.streams.len()), (4, 4));
        assert_eq!(run.exact[1].n, 4);
        assert_eq!(run.exact[1].flow, 10.0 + 11.0 + 12.0 + 100.0);
        assert!((run.means()[0].mean_flow_m3_s - 3.0 / 4.0).abs() < 1e-15);
    }
}

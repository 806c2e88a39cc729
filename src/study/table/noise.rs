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
//! the corners' flows of that stream) gives the standard error sd(d) / sqrt(n) of its error
//! (`flow_error_noise`; the differences of the pilot streams give sd(d), n is the streams
//! the check compares on). And when the check on the pilot streams does not pass, it is rerun
//! on all the table's streams (the check records simulated exactly on the nodes' N
//! realisations, the table interpolated from the nodes' full means), so that the noise falls
//! by sqrt(N / pilot) before the result is judged (`check_realisations`).

use super::check::ErrorQuantiles;
use super::grid::key_of;
use super::{records_of, simulate_streams, NodeValues, RecordTable};
use crate::drive::{Body, Drive};
use crate::error::Result;
use crate::pump::Pump;
use crate::sea::Spectrum;
use crate::study::config::Study;
use crate::study::records::{FigureSums, RecordMeans};
use std::collections::BTreeMap;

/// The exact side of a check: every checked record's sums and per-stream flows on streams
/// `0..realisations`, and the paired standard deviation of its difference to the table.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct CheckRun {
    pub realisations: u32,
    pub exact: Vec<FigureSums>,
    /// sd over the pilot streams of q_table,r - q_exact,r, per checked record [m^3/s].
    pub paired_sd: Vec<f64>,
    /// Simulations the check ran: the checked records and the corners of their cells run
    /// again per stream for the paired differences.
    pub simulations: u64,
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
    /// The exact means of the checked records.
    pub(crate) fn means(&self) -> Vec<RecordMeans> {
        self.exact.iter().map(FigureSums::means).collect()
    }

    /// The standard error of every checked record's relative flow error:
    /// sd(d) / sqrt(n) / max(q_exact, `floor`).
    pub(crate) fn relative_standard_errors(&self, floor: f64) -> Vec<f64> {
        let n = f64::from(self.realisations.max(1)).sqrt();
        self.exact
            .iter()
            .zip(&self.paired_sd)
            .map(|(e, sd)| sd / n / e.means().mean_flow_m3_s.max(floor))
            .collect()
    }
}

impl RecordTable {
    /// Records `idx` simulated exactly on the table's streams `0..reals`: each record's sums
    /// and per-stream flows.
    pub(super) fn exact_streams(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        idx: &[usize],
        reals: u32,
    ) -> Result<Vec<(FigureSums, Vec<f64>)>> {
        let set = records_of(study)?;
        let preps = self.prepare(study, drive, idx)?;
        let plan = self.plan.with_drive(drive);
        let jobs: Vec<(&Spectrum, Body)> = preps
            .iter()
            .map(|p| (&p.spectrum, p.body.clone()))
            .collect();
        let name = |j: usize| crate::study::records::record_context(set, &set.records[idx[j]]);
        simulate_streams(study, &plan, pump, &jobs, 0..reals, &name)
    }

    /// The per-stream flows on streams `0..reals` of every node a checked record's cell
    /// has, by node index.
    fn corner_streams(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        reals: u32,
    ) -> Result<BTreeMap<usize, Vec<f64>>> {
        let mut wanted = std::collections::BTreeSet::new();
        for &i in &self.check {
            if let Some(x) = self.records[i].x {
                for (p, _) in self.grid.stencil(&x).corners {
                    wanted.insert(self.index[&key_of(&p)]);
                }
            }
        }
        let wanted: Vec<usize> = wanted.into_iter().collect();
        let plan = self.plan.with_drive(drive);
        let jobs: Vec<(&Spectrum, Body)> = wanted
            .iter()
            .map(|&k| (&self.nodes[k].spectrum, drive.body(self.nodes[k].tp_s)))
            .collect();
        let name = |j: usize| super::node_name(&self.nodes[wanted[j]].x);
        let flows = simulate_streams(study, &plan, pump, &jobs, 0..reals, &name)?;
        Ok(wanted
            .into_iter()
            .zip(flows.into_iter().map(|f| f.1))
            .collect())
    }

    /// The check of `pump` and `drive` on streams `0..reals`: the checked records simulated
    /// exactly, with their paired differences to the table.
    pub(crate) fn check_run(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        reals: u32,
    ) -> Result<CheckRun> {
        let exact = self.exact_streams(study, pump, drive, &self.check, reals)?;
        self.paired(study, pump, drive, exact, reals)
    }

    /// The check run of the checked records' `exact` sums and flows on `reals` streams: the
    /// paired difference to the table stream by stream on the pilot streams (the corners of
    /// their cells simulated again per stream; a record the table does not hold has none).
    fn paired(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        exact: Vec<(FigureSums, Vec<f64>)>,
        reals: u32,
    ) -> Result<CheckRun> {
        let n0 = self.settings.min_realisations.min(reals);
        let corners = self.corner_streams(study, pump, drive, n0)?;
        let paired_sd = self
            .check
            .iter()
            .zip(&exact)
            .map(|(&i, (_, e))| {
                let Some(x) = self.records[i].x else {
                    return 0.0;
                };
                let st = self.grid.stencil(&x);
                let d: Vec<f64> = (0..n0 as usize)
                    .map(|r| {
                        let t: f64 = st
                            .corners
                            .iter()
                            .map(|(p, w)| w * corners[&self.index[&key_of(p)]][r])
                            .sum();
                        t - e[r]
                    })
                    .collect();
                sample_sd(&d)
            })
            .collect();
        Ok(CheckRun {
            realisations: reals,
            exact: exact.into_iter().map(|e| e.0).collect(),
            paired_sd,
            simulations: self.check.len() as u64 * u64::from(reals)
                + corners.len() as u64 * u64::from(n0),
        })
    }

    /// The check that is judged, from the checked records' `pilot` runs: on the pilot
    /// streams when it passes there (or the table has no more streams), else rerun on all
    /// the table's streams (noted in `check_realisations`, which [`RecordTable::check`]
    /// then uses for every design).
    pub(crate) fn judged_check(
        &mut self,
        study: &Study,
        values: &NodeValues,
        pilot: Vec<(FigureSums, Vec<f64>)>,
    ) -> Result<CheckRun> {
        let means: Vec<RecordMeans> = pilot.iter().map(|p| p.0.means()).collect();
        let p95 = ErrorQuantiles::of(&self.check_errors(&values.pilot, &means)).p95;
        let (pump, drive) = (&study.pump, &study.drive);
        let n0 = self.settings.min_realisations;
        if p95 <= self.settings.flow_error_p95 || self.realisations <= n0 {
            return self.paired(study, pump, drive, pilot, n0);
        }
        self.check_realisations = self.realisations;
        let mut run = self.check_run(study, pump, drive, self.realisations)?;
        run.simulations += self.check.len() as u64 * u64::from(n0);
        Ok(run)
    }

    /// The node sums the check compares on: the pilot's, or all the table's when the check
    /// runs on all its streams.
    pub(crate) fn check_sums<'a>(&self, values: &'a NodeValues) -> &'a [FigureSums] {
        if self.check_realisations > self.settings.min_realisations {
            &values.sums
        } else {
            &values.pilot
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

    /// The relative standard error is sd / sqrt(n) over max(q_exact, floor).
    #[test]
    fn relative_standard_errors_use_the_floor() {
        let sums = |n: u32, q: f64| FigureSums {
            n,
            flow: q * f64::from(n),
            ..FigureSums::default()
        };
        let run = CheckRun {
            realisations: 16,
            exact: vec![sums(16, 2.0), sums(16, 0.01)],
            paired_sd: vec![0.4, 0.4],
            simulations: 0,
        };
        let se = run.relative_standard_errors(0.5);
        assert!((se[0] - 0.4 / 4.0 / 2.0).abs() < 1e-15);
        assert!((se[1] - 0.4 / 4.0 / 0.5).abs() < 1e-15);
    }
}

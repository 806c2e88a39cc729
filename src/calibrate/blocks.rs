//! Oversampled runs are fitted on block means.
//!
//! A run sampled far faster than its motion needs (a 20 s cycle logged at 1 kHz) carries no
//! more information about the pump's coefficients than the means of short blocks of its
//! rows: within a block the signals are smooth (the block is at most 1/[`MIN_SAMPLES_PER_CYCLE`]
//! of a cycle and 1/[`MIN_RATE_HZ`] s long) and the sensor noise averages down. Fitting the
//! block means instead of the rows makes a calibration's cost follow the physics, not the
//! logger: a 10^6-row run is fitted as 10^5 samples. The rows are read and checked one by
//! one first (every error still names its line); only then are they averaged.
//!
//! Every figure of the calibration (noise floors, RMSE, chi^2, sample counts) is then on the
//! block means; `calibration.json` lists `rows` and `rows_per_sample` for a run so averaged.
//! A run below twice [`MIN_RATE_HZ`] or with fewer than twice [`MIN_SAMPLES_PER_CYCLE`] rows
//! per cycle (the report's 100 Hz campaigns) is fitted row by row. Format: docs/calibration.md,
//! "Oversampled runs".

use super::campaign::RunData;

/// Fewest fitted samples per commanded cycle: the block means keep at least this many.
pub const MIN_SAMPLES_PER_CYCLE: f64 = 500.0;

/// Lowest fitted sample rate [Hz]: the block means are at least this frequent.
pub const MIN_RATE_HZ: f64 = 100.0;

/// A step longer than this many nominal steps ends a block (the rows on either side of a gap
/// are never averaged together).
const GAP_STEPS: f64 = 3.0;

/// Rows per block mean for a run with sample times `time_s` (increasing, at least 2) and
/// commanded period `period_s`: the largest whole number that keeps both
/// [`MIN_SAMPLES_PER_CYCLE`] and [`MIN_RATE_HZ`]; 1 when the run is not oversampled.
pub fn rows_per_sample(time_s: &[f64], period_s: f64) -> usize {
    let n = time_s.len();
    if n < 2 {
        return 1;
    }
    let rate = (n - 1) as f64 / (time_s[n - 1] - time_s[0]);
    let k = (rate / MIN_RATE_HZ)
        .min(rate * period_s / MIN_SAMPLES_PER_CYCLE)
        .floor();
    // Bounded by the row count, so the cast below cannot truncate.
    if k.is_finite() && k >= 2.0 {
        (k as usize).min(n)
    } else {
        1
    }
}

/// The blocks of `k` consecutive rows of `time_s` as index ranges; a block ends early where
/// the step to the next row exceeds [`GAP_STEPS`] nominal steps.
fn blocks(time_s: &[f64], k: usize) -> Vec<std::ops::Range<usize>> {
    let n = time_s.len();
    let nominal = (time_s[n - 1] - time_s[0]) / (n - 1) as f64;
    let mut out = Vec::with_capacity(n / k + 1);
    let mut start = 0;
    for i in 1..=n {
        let gap = i < n && time_s[i] - time_s[i - 1] > GAP_STEPS * nominal;
        if i == n || i - start == k || gap {
            out.push(start..i);
            start = i;
        }
    }
    out
}

fn means(values: &[f64], blocks: &[std::ops::Range<usize>]) -> Vec<f64> {
    blocks
        .iter()
        .map(|b| values[b.clone()].iter().sum::<f64>() / b.len() as f64)
        .collect()
}

/// How the rows of a run are fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RowFit {
    /// An oversampled run is fitted on block means ([`rows_per_sample`] rows each).
    #[default]
    BlockMeans,
    /// Every row is fitted as read (`wavepump calibrate --every-row`).
    EveryRow,
}

/// Average an oversampled run (as read: `rows_per_sample` 1) in blocks of
/// [`rows_per_sample`] rows: every column (time included: a block's time is its rows' mean
/// time) is replaced by its block means and `run.rows_per_sample` records the block size.
/// Nothing is done to a run that is not oversampled.
pub fn average_oversampled(run: &mut RunData) {
    if run.rows_per_sample != 1 {
        return;
    }
    let k = rows_per_sample(&run.time_s, run.period_s);
    if k < 2 {
        return;
    }
    run.rows_per_sample = k;
    let b = blocks(&run.time_s, k);
    run.time_s = means(&run.time_s, &b);
    run.position_m = means(&run.position_m, &b);
    run.velocity_m_s = means(&run.velocity_m_s, &b);
    for ch in run.channels.iter_mut().flatten() {
        *ch = means(ch, &b);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_size_keeps_both_floors() {
        let t = |rate: f64, secs: f64| -> Vec<f64> {
            (0..=(rate * secs) as usize)
                .map(|i| i as f64 / rate)
                .collect()
        };
        // 1 kHz, 20 s cycles: the 100 Hz floor binds (10 rows); 1 s cycles: 500 per cycle (2).
        assert_eq!(rows_per_sample(&t(1000.0, 40.0), 20.0), 10);
        assert_eq!(rows_per_sample(&t(1000.0, 4.0), 1.0), 2);
        // At 100 Hz, or at 1 kHz with 0.5 s cycles, nothing is averaged.
        assert_eq!(rows_per_sample(&t(100.0, 40.0), 20.0), 1);
        assert_eq!(rows_per_sample(&t(1000.0, 4.0), 0.5), 1);
    }

    #[test]
    fn a_gap_ends_a_block_and_means_are_exact_on_a_line() {
        // Rows at 0..9 ms and 100..109 ms: blocks of 4 never straddle the gap.
        let time: Vec<f64> = (0..10)
            .map(|i| i as f64 * 1e-3)
            .chain((0..10).map(|i| 0.1 + i as f64 * 1e-3))
            .collect();
        let b = blocks(&time, 4);
        let lens: Vec<usize> = b.iter().map(|r| r.len()).collect();
        assert_eq!(lens, [4, 4, 2, 4, 4, 2]);
        // On a straight line the block mean of the values is the line at the mean time.
        let v: Vec<f64> = time.iter().map(|t| 3.0 + 2.0 * t).collect();
        for (m, tm) in means(&v, &b).iter().zip(means(&time, &b)) {
            assert!((m - (3.0 + 2.0 * tm)).abs() < 1e-12);
        }
    }
}

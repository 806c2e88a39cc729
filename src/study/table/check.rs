//! The certifying check of a table: which records are simulated exactly (a stratified
//! random sample, reproducible from the study seed), and the figures `summary.json`
//! reports for them (`table_check`, `docs/study.md`).

use crate::study::continuity::{availability, tank, VolumeNeeded};
use crate::study::records::{RecordMeans, RecordRow};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Stream of the check sample's generator (apart from every record's and node's streams).
const SAMPLE_STREAM: u64 = 0x7461_626c_6521;

/// The check sample: of the `eligible` records (indices in time order), `n` strata of equal
/// length in time order with one record drawn from each, then one record of every table
/// cell (`cell_of`) that has none yet. Sorted in time order.
pub(crate) fn sample<C: Ord>(
    eligible: &[usize],
    n: usize,
    seed: u64,
    cell_of: impl Fn(usize) -> C,
) -> Vec<usize> {
    let m = eligible.len();
    if n >= m {
        return eligible.to_vec();
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(SAMPLE_STREAM);
    let mut picked: Vec<usize> = (0..n)
        .map(|k| {
            let (a, b) = (k * m / n, (k + 1) * m / n);
            eligible[rng.random_range(a..b)]
        })
        .collect();
    let covered: std::collections::BTreeSet<C> = picked.iter().map(|&i| cell_of(i)).collect();
    let mut by_cell: BTreeMap<C, Vec<usize>> = BTreeMap::new();
    for &i in eligible {
        let c = cell_of(i);
        if !covered.contains(&c) {
            by_cell.entry(c).or_default().push(i);
        }
    }
    for members in by_cell.values() {
        picked.push(members[rng.random_range(0..members.len())]);
    }
    picked.sort_unstable();
    picked
}

/// Records checked: the larger of `share` of `n` (rounded up) and `min`.
pub(crate) fn check_count(n: usize, share: f64, min: usize) -> usize {
    ((share * n as f64).ceil() as usize).max(min)
}

/// The relative flow error of a table value `q_t` against the exact `q_e`:
/// |q_t - q_e| / max(q_e, `floor`).
pub(crate) fn flow_error(q_t: f64, q_e: f64, floor: f64) -> f64 {
    (q_t - q_e).abs() / q_e.max(floor)
}

/// Quantile `q` of `sorted` (linear between order statistics, numpy's default).
pub(crate) fn quantile(sorted: &[f64], q: f64) -> f64 {
    let n = sorted.len();
    if n == 0 {
        return 0.0;
    }
    let h = q * (n - 1) as f64;
    let (i, t) = (h.floor() as usize, h - h.floor());
    let j = (i + 1).min(n - 1);
    sorted[i] + t * (sorted[j] - sorted[i])
}

/// p50, p95 and the largest of the relative flow errors.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorQuantiles {
    pub p50: f64,
    pub p95: f64,
    pub max: f64,
}

impl ErrorQuantiles {
    /// Of the errors `e` (any order).
    pub(crate) fn of(e: &[f64]) -> ErrorQuantiles {
        let mut s = e.to_vec();
        s.sort_by(f64::total_cmp);
        ErrorQuantiles {
            p50: quantile(&s, 0.5),
            p95: quantile(&s, 0.95),
            max: s.last().copied().unwrap_or(0.0),
        }
    }
}

/// A figure by the table and by the exact simulation, on the checked records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TableExact<T> {
    pub table: T,
    pub exact: T,
}

/// The check's statistics of `table` against `exact` rows (the checked records in time
/// order): the flow error quantiles, the availability and the tank volume needed (the
/// study's own laws run on the checked records' sequence).
pub(crate) fn compare(
    table: &[RecordRow],
    exact: &[RecordRow],
    floor: f64,
    q_min: f64,
    tank_m3: (f64, f64),
) -> (ErrorQuantiles, TableExact<f64>, TableExact<VolumeNeeded>) {
    let e: Vec<f64> = table
        .iter()
        .zip(exact)
        .map(|(t, x)| flow_error(t.mean_flow_m3_s, x.mean_flow_m3_s, floor))
        .collect();
    let w: Vec<f64> = exact.iter().map(|r| r.duration_weight_s).collect();
    let flows = |rows: &[RecordRow]| rows.iter().map(|r| r.mean_flow_m3_s).collect::<Vec<_>>();
    let (ft, fe) = (flows(table), flows(exact));
    let (demand, volume) = tank_m3;
    (
        ErrorQuantiles::of(&e),
        TableExact {
            table: availability(&ft, &w, q_min),
            exact: availability(&fe, &w, q_min),
        },
        TableExact {
            table: tank(&ft, &w, demand, volume).0.volume_needed_m3,
            exact: tank(&fe, &w, demand, volume).0.volume_needed_m3,
        },
    )
}

/// The checked records as the check compares them, in check order: the table interpolated
/// from the corners (before the shape correction) and the exact figures, both on the same
/// streams: the pilot's check streams (`streams` `None`), or per record the first
/// `streams[j]` of the table's, all its corners have (a node's realisations beyond them
/// would pair with no exact stream and only add the node's own noise, which the year
/// figures' standard errors account for).
pub(crate) struct Pairs {
    pub table: Vec<RecordMeans>,
    pub exact: Vec<RecordMeans>,
    pub streams: Option<Vec<u32>>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// numpy's linear quantiles: np.quantile([1, 2, 3, 4], [0.5, 0.95]) = [2.5, 3.85].
    #[test]
    fn quantiles_as_numpy() {
        let s = [1.0, 2.0, 3.0, 4.0];
        assert!((quantile(&s, 0.5) - 2.5).abs() < 1e-12);
        assert!((quantile(&s, 0.95) - 3.85).abs() < 1e-12);
        assert_eq!(quantile(&s, 1.0), 4.0);
    }

    /// One record per time stratum, every cell covered, the same sample from the same seed.
    #[test]
    fn sample_is_stratified_and_reproducible() {
        let eligible: Vec<usize> = (0..1000).collect();
        // Cell 7 holds only record 3 (inside the first stratum of 100, rarely drawn).
        let cell = |i: usize| if i == 3 { 7 } else { i / 250 };
        let a = sample(&eligible, 10, 42, cell);
        assert_eq!(a, sample(&eligible, 10, 42, cell));
        assert!(a.contains(&3));
        for k in 0..10 {
            assert!(
                a.iter().any(|&i| (k * 100..(k + 1) * 100).contains(&i)),
                "{k}"
            );
        }
        assert!(a.len() == 10 || a.len() == 11);
        assert_eq!(sample(&eligible[..5], 10, 42, cell), vec![0, 1, 2, 3, 4]);
    }
}

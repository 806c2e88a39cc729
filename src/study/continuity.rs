//! Continuity of supply over a record: availability, the flow-duration curve, shortfall
//! episodes and the shore tank. Every figure uses the records' duration weights; a record's
//! flow is its mean flow, held over its weight.
//!
//! * Availability: `sum w [q >= q_min] / sum w`.
//! * Flow-duration curve: for each exceedance share p = 0, 1, ..., 100 %, the largest flow
//!   q with `sum w [q_i >= q] / sum w >= p` (p = 0: the largest flow).
//! * Shortfall episodes: maximal runs of consecutive shortfall records (flow < q_min) with
//!   no hole between them (a record's weight reaches the next record); duration = sum of
//!   the weights.
//! * Shore tank of volume V, full at the start, filled at q, drawn at the demand d:
//!   within a record the level moves at q - d and is held in [0, V]; the demand is met while
//!   the tank is not empty (or q >= d). Volume needed for a share p: the smallest V whose
//!   met share is at least p (bisection; the met share does not decrease with V); for p =
//!   100 % the sequent-peak storage `max_t K_t`, `K_t = max(0, K_{t-1} + (d - q) w)`.

use serde::{Deserialize, Serialize};

/// Shortfall-duration histogram edges [h] (the last bin is open).
pub const EPISODE_BINS_H: [f64; 8] = [0.0, 3.0, 6.0, 12.0, 24.0, 48.0, 96.0, 192.0];

/// One shortfall episode.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Episode {
    /// Index of its first record.
    pub first: usize,
    pub records: usize,
    pub hours: f64,
}

/// The tank's figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VolumeNeeded {
    pub p95: f64,
    pub p99: f64,
    pub p100: f64,
}

/// `tank` of the summary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TankSummary {
    pub demand_m3_s: f64,
    pub volume_m3: f64,
    pub demand_met_share: f64,
    pub volume_needed_m3: VolumeNeeded,
}

/// Run the tank: the met share and the level at each record's end.
pub fn tank_run(flow: &[f64], w: &[f64], demand: f64, volume: f64) -> (f64, Vec<f64>) {
    let mut level = volume;
    let (mut met, mut total) = (0.0, 0.0);
    let mut levels = Vec::with_capacity(flow.len());
    for (&q, &dt) in flow.iter().zip(w) {
        let r = q - demand;
        total += dt;
        if r >= 0.0 {
            met += dt;
            level = (level + r * dt).min(volume);
        } else {
            met += dt.min(level / -r);
            level = (level + r * dt).max(0.0);
        }
        levels.push(level);
    }
    (if total > 0.0 { met / total } else { f64::NAN }, levels)
}

/// Sequent-peak storage: the smallest volume that meets the demand the whole record.
pub fn sequent_peak(flow: &[f64], w: &[f64], demand: f64) -> f64 {
    let (mut k, mut kmax) = (0.0f64, 0.0f64);
    for (&q, &dt) in flow.iter().zip(w) {
        k = (k + (demand - q) * dt).max(0.0);
        kmax = kmax.max(k);
    }
    kmax
}

/// The smallest volume whose met share is at least `share`.
pub fn volume_for_share(flow: &[f64], w: &[f64], demand: f64, share: f64) -> f64 {
    let hi0 = sequent_peak(flow, w, demand);
    if tank_run(flow, w, demand, 0.0).0 >= share {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0, hi0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if tank_run(flow, w, demand, mid).0 >= share {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}

/// The tank summary.
pub fn tank(flow: &[f64], w: &[f64], demand: f64, volume: f64) -> (TankSummary, Vec<f64>) {
    let (met, levels) = tank_run(flow, w, demand, volume);
    (
        TankSummary {
            demand_m3_s: demand,
            volume_m3: volume,
            demand_met_share: met,
            volume_needed_m3: VolumeNeeded {
                p95: volume_for_share(flow, w, demand, 0.95),
                p99: volume_for_share(flow, w, demand, 0.99),
                p100: sequent_peak(flow, w, demand),
            },
        },
        levels,
    )
}

/// Duration-weighted share of time with flow >= q_min.
pub fn availability(flow: &[f64], w: &[f64], q_min: f64) -> f64 {
    let total: f64 = w.iter().sum();
    let ok: f64 = flow
        .iter()
        .zip(w)
        .filter(|(q, _)| **q >= q_min)
        .map(|(_, w)| *w)
        .sum();
    ok / total
}

/// A smooth lower bound of [`availability`] for the optimiser: each record counts
/// `S((q - q_min) / (width q_min))`, S the cubic smoothstep `3t^2 - 2t^3` on [0, 1] (0 at
/// q_min, 1 from q_min (1 + width)), so it is continuously differentiable in the flows and
/// never above the exact share. `width = 0` is the exact step.
pub(crate) fn soft_availability(flow: &[f64], w: &[f64], q_min: f64, width: f64) -> f64 {
    if width <= 0.0 {
        return availability(flow, w, q_min);
    }
    let total: f64 = w.iter().sum();
    let ok: f64 = flow
        .iter()
        .zip(w)
        .map(|(q, w)| {
            let t = ((q - q_min) / (width * q_min)).clamp(0.0, 1.0);
            w * t * t * (3.0 - 2.0 * t)
        })
        .sum();
    ok / total
}

/// Flow-duration curve: (exceedance share, flow) at shares 0, 0.01, ..., 1.
pub fn flow_duration(flow: &[f64], w: &[f64]) -> Vec<(f64, f64)> {
    let mut order: Vec<usize> = (0..flow.len()).collect();
    order.sort_by(|&a, &b| flow[b].total_cmp(&flow[a]).then(a.cmp(&b)));
    let total: f64 = w.iter().sum();
    let mut cum = Vec::with_capacity(order.len());
    let mut c = 0.0;
    for &i in &order {
        c += w[i];
        cum.push(c / total);
    }
    (0..=100)
        .map(|k| {
            let p = k as f64 / 100.0;
            let j = cum.partition_point(|&s| s < p).min(order.len() - 1);
            (p, flow[order[j]])
        })
        .collect()
}

/// Shortfall episodes; `times_s` the record starts.
pub fn episodes(shortfall: &[bool], times_s: &[i64], w: &[f64]) -> Vec<Episode> {
    let mut out: Vec<Episode> = Vec::new();
    let mut open = false;
    for i in 0..shortfall.len() {
        let joined = i > 0 && (times_s[i] - times_s[i - 1]) as f64 <= w[i - 1];
        if shortfall[i] {
            match out.last_mut() {
                Some(e) if open && joined => {
                    e.records += 1;
                    e.hours += w[i] / 3600.0;
                }
                _ => out.push(Episode {
                    first: i,
                    records: 1,
                    hours: w[i] / 3600.0,
                }),
            }
            open = true;
        } else {
            open = false;
        }
    }
    out
}

/// Counts of episodes per [`EPISODE_BINS_H`] bin.
pub(crate) fn episode_histogram(eps: &[Episode]) -> Vec<usize> {
    let mut h = vec![0; EPISODE_BINS_H.len()];
    for e in eps {
        let k = EPISODE_BINS_H.partition_point(|&b| b <= e.hours).max(1) - 1;
        h[k] += 1;
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn episodes_join_only_contiguous_records() {
        let s = [true, true, false, true, true];
        let t = [0, 3600, 7200, 10_800, 30_000];
        let w = [3600.0; 5];
        let e = episodes(&s, &t, &w);
        assert_eq!(e.len(), 3);
        assert_eq!((e[0].records, e[0].hours), (2, 2.0));
        assert_eq!(episode_histogram(&e), vec![3, 0, 0, 0, 0, 0, 0, 0]);
    }

    #[test]
    fn soft_availability_bounds_the_step_from_below() {
        let w = [1.0, 2.0, 1.0, 4.0];
        let q = [0.5, 1.0, 1.05, 1.2];
        // Exact: the last three meet q_min = 1 (7 of 8).
        assert_eq!(availability(&q, &w, 1.0), 7.0 / 8.0);
        assert_eq!(soft_availability(&q, &w, 1.0, 0.0), 7.0 / 8.0);
        // Width 0.1: q = 1 counts 0, q = 1.05 counts S(0.5) = 0.5, q = 1.2 counts 1.
        let soft = soft_availability(&q, &w, 1.0, 0.1);
        assert!((soft - (0.5 + 4.0) / 8.0).abs() < 1e-12, "{soft}");
        assert!(soft <= availability(&q, &w, 1.0));
    }

    #[test]
    fn flow_duration_of_two_levels() {
        let f = flow_duration(&[1.0, 2.0], &[3.0, 1.0]);
        assert_eq!(f[0], (0.0, 2.0));
        assert_eq!(f[25], (0.25, 2.0));
        assert_eq!(f[26], (0.26, 1.0));
        assert_eq!(f[100], (1.0, 1.0));
    }
}

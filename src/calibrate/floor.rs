//! The flat level of the chamber pressure channels across runs: where a filling chamber is
//! floored at a gas-release (or vapour) pressure, its pressure channel sits at one level, the
//! same in every run that cavitates, whatever the run's period or head. That level is a
//! direct reading of the release pressure, independent of the force channel and of the
//! coefficients the chamber states are computed with (an inertia still missing from the model
//! or biased by the clipped samples cannot hide it), so the release pressure's search also
//! tries it ([`flat_floor_pa`]). It is only a candidate: the fit's chi^2 and every selection
//! test still judge the cavitation found there.

use super::campaign::Channel;
use super::model::{PreparedRun, Split, NCH};

/// Share of a channel's training samples below which a run's lowest level is read (the lower
/// quantile the cluster is searched from).
const LOW_QUANTILE: f64 = 0.01;
/// Half-width of a level's cluster and the agreement between runs, in noise floors.
const CLUSTER_SIGMAS: f64 = 3.0;

/// A run's lowest level on one chamber channel: the median of its training samples within
/// 2 x [`CLUSTER_SIGMAS`] noise floors above their [`LOW_QUANTILE`] quantile (a floor's flat
/// samples, the quick passes through that band excepted) [Pa, gauge]. `None` for fewer than
/// 20 samples.
fn lowest_level(y: &[f64], split: &[Split], sigma: f64) -> Option<f64> {
    let mut v: Vec<f64> = y
        .iter()
        .zip(split)
        .filter(|(x, s)| **s != Split::Holdout && x.is_finite())
        .map(|(x, _)| *x)
        .collect();
    if v.len() < 20 {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let low = v[(LOW_QUANTILE * v.len() as f64) as usize];
    let band: Vec<f64> = v
        .into_iter()
        .take_while(|x| *x <= low + 2.0 * CLUSTER_SIGMAS * sigma)
        .filter(|x| *x >= low)
        .collect();
    Some(band[band.len() / 2])
}

/// The floor shared by the runs' chamber pressure channels (`p_upper_out_pa`, `p_lower_out_pa`)
/// [Pa, absolute]: the lowest of the runs' lowest levels ([`lowest_level`]) when at least two
/// runs reach it (within [`CLUSTER_SIGMAS`] noise floors of it), the median of those runs'
/// levels; `None` when no two runs share their lowest level or no chamber channel is present.
pub(crate) fn flat_floor_pa(
    runs: &[PreparedRun],
    sigma: &[f64; NCH],
    atmospheric_pa: f64,
) -> Option<f64> {
    let mut levels: Vec<(usize, f64)> = Vec::new();
    for (ri, run) in runs.iter().enumerate() {
        for ch in [Channel::P1, Channel::P2] {
            if let Some(y) = &run.data.channels[ch.index()] {
                if let Some(l) = lowest_level(y, &run.split, sigma[ch.index()]) {
                    levels.push((ri, l));
                }
            }
        }
    }
    let tol = CLUSTER_SIGMAS * sigma[Channel::P1.index()].max(sigma[Channel::P2.index()]);
    let lowest = levels.iter().map(|l| l.1).fold(f64::INFINITY, f64::min);
    let mut shared: Vec<(usize, f64)> =
        levels.into_iter().filter(|l| l.1 <= lowest + tol).collect();
    let mut distinct: Vec<usize> = shared.iter().map(|l| l.0).collect();
    distinct.dedup();
    if distinct.len() < 2 {
        return None;
    }
    shared.sort_by(|a, b| a.1.total_cmp(&b.1));
    Some(shared[shared.len() / 2].1 + atmospheric_pa)
}

#[cfg(test)]
mod tests {
    use super::{lowest_level, Split};

    /// A half-wave dipping to -30 kPa gauge, clipped at -31.3 kPa: the level is the clip.
    #[test]
    fn lowest_level_is_the_clip_of_a_floored_signal() {
        let n = 4000;
        let y: Vec<f64> = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64 * 4.0 * std::f64::consts::PI;
                // deterministic "noise" of about 250 Pa
                let e = 250.0 * ((i * 7919 % 1000) as f64 / 1000.0 - 0.5) * 3.4;
                (-40_000.0 * t.sin()).max(-31_300.0) + e
            })
            .collect();
        let split = vec![Split::Train(0); n];
        let l = lowest_level(&y, &split, 250.0).unwrap();
        assert!((l + 31_300.0).abs() < 100.0, "{l}");
        // Without a clip the lowest level is the bottom of the wave, 40 kPa below.
        let y2: Vec<f64> = (0..n)
            .map(|i| -40_000.0 * (i as f64 / n as f64 * 4.0 * std::f64::consts::PI).sin())
            .collect();
        let l2 = lowest_level(&y2, &split, 250.0).unwrap();
        assert!(l2 < -39_000.0, "{l2}");
    }
}

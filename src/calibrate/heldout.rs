//! Held-out evidence of a candidate over the current model: its held-out chi^2 gain pooled
//! over all channels and per channel ([`heldout_gain`], the passenger test), and local.
//!
//! Local evidence: its held-out gain where its signature lives. A friction law
//! that differs from Coulomb's step only within a few mm/s of a reversal, or a clamp that
//! acts for a tenth of a stroke, changes a few samples per cycle: a test of its parameters
//! against the whole residual (Wald) can call it unidentifiable while the residual in those
//! samples falls by many standard errors. So the held-out samples (the last cycle of each run,
//! never fitted; near-reversal samples left out as everywhere) are also grouped into the bins
//! the residual analysis uses ([`PHASE_BINS`] phase bins, [`PROFILE_BINS`] velocity bins of the
//! run's peak) per channel, and the gain over the current model is judged in each bin as the
//! pooled gain is ([`HeldoutGain`]). The bin with the largest gain in standard uncertainties is
//! the candidate's local evidence; it is strong when that ratio exceeds [`LOCAL_Z`] (a
//! look-elsewhere margin over the 36 bins x channels) *and* the bin's held-out RMSE falls by
//! more than its own statistical uncertainty ([`HeldoutGain::above_noise`]).

use super::campaign::Channel;
use super::fit::{Context, Fit};
use super::model::{PreparedRun, Split, NCH};
use super::residual::{PHASE_BINS, PROFILE_BINS, Z_LIMIT};
use std::f64::consts::PI;

/// Standard uncertainties the best bin's gain must exceed for strong local evidence.
pub const LOCAL_Z: f64 = Z_LIMIT;

/// Fewest held-out samples a bin needs to be judged.
const MIN_BIN_SAMPLES: usize = 20;

/// A bin of the residual analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Band {
    /// Phase bin `k` of [`PHASE_BINS`] on [0, 2 pi) (0: mid-stroke moving up).
    Phase(usize),
    /// Velocity bin `k` of [`PROFILE_BINS`] on [-1, 1] of the run's peak velocity.
    Velocity(usize),
}

impl std::fmt::Display for Band {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Band::Phase(k) => {
                let w = 360.0 / PHASE_BINS as f64;
                write!(f, "phase {:.0}-{:.0} deg", k as f64 * w, (k + 1) as f64 * w)
            }
            Band::Velocity(k) => {
                let w = 2.0 / PROFILE_BINS as f64;
                write!(
                    f,
                    "velocity {:.2}..{:.2} of its peak",
                    -1.0 + k as f64 * w,
                    -1.0 + (k + 1) as f64 * w
                )
            }
        }
    }
}

/// The peak |velocity| of a run (at least 1e-12): the scale of its velocity bins.
pub(crate) fn peak_velocity(run: &PreparedRun) -> f64 {
    run.velocity_m_s
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(1e-12)
}

/// The phase bin and the velocity bin of sample `i` of `run` (`vmax`: [`peak_velocity`]).
fn bins_of(run: &PreparedRun, i: usize, vmax: f64) -> (usize, usize) {
    let b = ((run.phase_rad[i] / (2.0 * PI)) * PHASE_BINS as f64).floor() as usize % PHASE_BINS;
    let v = ((run.velocity_m_s[i] / vmax + 1.0) / 2.0 * PROFILE_BINS as f64)
        .floor()
        .clamp(0.0, PROFILE_BINS as f64 - 1.0) as usize;
    (b, v)
}

/// The two bins sample `i` of `run` is in (`vmax`: [`peak_velocity`]).
pub(crate) fn bands_of(run: &PreparedRun, i: usize, vmax: f64) -> [Band; 2] {
    let (b, v) = bins_of(run, i, vmax);
    [Band::Phase(b), Band::Velocity(v)]
}

/// A candidate's held-out gain in the bin where it is largest in standard uncertainties.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalEvidence {
    pub channel: Channel,
    pub band: Band,
    pub gain: HeldoutGain,
}

impl LocalEvidence {
    /// The gain in standard uncertainties.
    pub fn z(&self) -> f64 {
        z_of(&self.gain)
    }

    /// Whether the evidence is strong: above [`LOCAL_Z`] uncertainties and beyond the noise of
    /// the bin's own held-out chi^2.
    pub fn strong(&self) -> bool {
        self.z() > LOCAL_Z && self.gain.above_noise()
    }
}

impl std::fmt::Display for LocalEvidence {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} at {}: held-out chi2 gain {:.1} +- {:.1} ({:.1} uncertainties) on {} samples (held-out chi2 {:.1})",
            self.channel.short(),
            self.band,
            self.gain.gain,
            self.gain.uncertainty,
            self.z(),
            self.gain.samples,
            self.gain.before
        )
    }
}

fn z_of(g: &HeldoutGain) -> f64 {
    if g.uncertainty > 0.0 {
        g.gain / g.uncertainty
    } else if g.gain > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// The local evidence of `f` over `current` (squared held-out residuals in noise units,
/// uncertainties inflated by `inflation` = n / n_eff): `None` when nothing is held out or no
/// bin has [`MIN_BIN_SAMPLES`].
pub fn local_evidence(
    ctx: &Context,
    current: &Fit,
    f: &Fit,
    inflation: f64,
) -> Option<LocalEvidence> {
    let mut best: Option<LocalEvidence> = None;
    for &ch in &ctx.present {
        let mut phase: Vec<Vec<(f64, f64)>> = vec![Vec::new(); PHASE_BINS];
        let mut velocity: Vec<Vec<(f64, f64)>> = vec![Vec::new(); PROFILE_BINS];
        for (ri, run) in ctx.runs.iter().enumerate() {
            let Some((y, p0, p1)) = measured_and_predicted(run, current, f, ri, ch) else {
                continue;
            };
            let sigma = ctx.sigma[ch.index()];
            let vmax = peak_velocity(run);
            for i in 0..y.len() {
                if run.split[i] != Split::Holdout || run.near_reversal[i] {
                    continue;
                }
                let (e0, e1) = ((y[i] - p0[i]) / sigma, (y[i] - p1[i]) / sigma);
                let pair = (e0 * e0, e1 * e1);
                let (b, v) = bins_of(run, i, vmax);
                phase[b].push(pair);
                velocity[v].push(pair);
            }
        }
        let bins = phase
            .iter()
            .enumerate()
            .map(|(k, p)| (Band::Phase(k), p))
            .chain(
                velocity
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (Band::Velocity(k), p)),
            );
        for (band, pairs) in bins {
            if pairs.len() < MIN_BIN_SAMPLES {
                continue;
            }
            let Some(gain) = HeldoutGain::of(pairs, inflation) else {
                continue;
            };
            let e = LocalEvidence {
                channel: ch,
                band,
                gain,
            };
            if best.as_ref().is_none_or(|b| e.z() > b.z()) {
                best = Some(e);
            }
        }
    }
    best
}

/// Held-out chi^2 gain of a candidate over the current model: the sum over held-out samples of
/// the fall of the squared residual in noise units, and its standard uncertainty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldoutGain {
    pub gain: f64,
    pub uncertainty: f64,
    /// The current model's held-out chi^2 (sum of its squared residuals in noise units) and
    /// the samples it sums.
    pub before: f64,
    pub samples: usize,
}

impl HeldoutGain {
    /// The gain of the pairs (e0^2, e1^2) of squared residuals in noise units (one per held-out
    /// sample, current model and candidate): the sum of the falls d = e0^2 - e1^2, with the
    /// uncertainty sqrt(sum (d - mean d)^2) inflated by sqrt(`inflation`) for correlated
    /// residuals.
    pub(crate) fn of(pairs: &[(f64, f64)], inflation: f64) -> Option<Self> {
        if pairs.is_empty() {
            return None;
        }
        let n = pairs.len() as f64;
        let gain = pairs.iter().map(|(a, b)| a - b).sum::<f64>();
        let mean = gain / n;
        let spread = pairs
            .iter()
            .map(|(a, b)| (a - b - mean).powi(2))
            .sum::<f64>()
            .sqrt();
        Some(HeldoutGain {
            gain,
            uncertainty: spread * inflation.sqrt(),
            before: pairs.iter().map(|p| p.0).sum(),
            samples: pairs.len(),
        })
    }

    /// Whether the gain stands out of the noise: above [`PASSENGER_Z`] uncertainties (it is
    /// not chance) *and* above the standard deviation of the held-out chi^2 itself,
    /// sqrt(2 n) x its mean (the held-out RMSE falls by more than its own statistical
    /// uncertainty, RMSE / sqrt(2 n)): a real but negligible change of a large structured
    /// residual is within noise.
    pub fn above_noise(&self) -> bool {
        let n = self.samples as f64;
        self.gain > PASSENGER_Z * self.uncertainty && self.gain > self.before * (2.0 / n).sqrt()
    }
}

/// Standard uncertainties a candidate's held-out gain must exceed on at least one channel
/// ([`Rejection::Passenger`]).
pub const PASSENGER_Z: f64 = 2.0;

/// The held-out gains of a candidate: over all channels and per channel (by
/// [`Channel::index`], `None` for a channel not present or with nothing held out).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeldoutGains {
    pub total: HeldoutGain,
    pub per_channel: [Option<HeldoutGain>; NCH],
}

/// Channel `ch` of run `ri`: the measured series, the current fit's prediction and the
/// candidate `f`'s; `None` when the run lacks the channel or either fit has no prediction.
fn measured_and_predicted<'a>(
    run: &'a PreparedRun,
    current: &'a Fit,
    f: &'a Fit,
    ri: usize,
    ch: Channel,
) -> Option<(&'a [f64], &'a [f64], &'a [f64])> {
    Some((
        run.data.channels[ch.index()].as_deref()?,
        current.predictions[ri][ch.index()].as_deref()?,
        f.predictions[ri][ch.index()].as_deref()?,
    ))
}

/// Held-out chi^2 gains of `f` over `current` ([`HeldoutGains`]): per held-out sample and
/// channel the squared residuals e0^2, e1^2 in noise units, uncertainties inflated by n/n_eff. `None` when nothing is held out.
pub(crate) fn heldout_gain(ctx: &Context, current: &Fit, f: &Fit) -> Option<HeldoutGains> {
    let infl = (f.n_train as f64 / f.n_eff).max(1.0);
    let mut all = Vec::new();
    let mut per_channel = [None; NCH];
    for ch in &ctx.present {
        let mut d = Vec::new();
        for (ri, run) in ctx.runs.iter().enumerate() {
            let Some((y, p0, p1)) = measured_and_predicted(run, current, f, ri, *ch) else {
                continue;
            };
            let sigma = ctx.sigma[ch.index()];
            for i in 0..y.len() {
                if run.split[i] == Split::Holdout && !run.near_reversal[i] {
                    let (e0, e1) = ((y[i] - p0[i]) / sigma, (y[i] - p1[i]) / sigma);
                    d.push((e0 * e0, e1 * e1));
                }
            }
        }
        per_channel[ch.index()] = HeldoutGain::of(&d, infl);
        all.extend(d);
    }
    Some(HeldoutGains {
        total: HeldoutGain::of(&all, infl)?,
        per_channel,
    })
}

#[cfg(test)]
mod tests {
    use super::HeldoutGain;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    /// Pairs (e0^2, e1^2) of held-out samples: unit noise, the current model off by `miss`
    /// (in noise units) on a residual of `structure` that the candidate leaves.
    fn pairs(n: usize, miss: f64, structure: f64) -> Vec<(f64, f64)> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let normal = Normal::new(0.0, 1.0).unwrap();
        (0..n)
            .map(|i| {
                let s = structure * (i as f64 * 0.01).sin();
                let e1 = normal.sample(&mut rng) + s;
                let e0 = e1 + miss * if i % 2 == 0 { 1.0 } else { -1.0 };
                (e0 * e0, e1 * e1)
            })
            .collect()
    }

    #[test]
    fn heldout_gain_beyond_noise() {
        // An effect of half the noise on a clean residual stands out (RMSE falls 11 %).
        assert!(HeldoutGain::of(&pairs(40_000, 0.5, 0.0), 1.0)
            .unwrap()
            .above_noise());
        // Nothing changed: within noise.
        assert!(!HeldoutGain::of(&pairs(40_000, 0.0, 0.0), 1.0)
            .unwrap()
            .above_noise());
        // A real but negligible change (0.5 noise) of a residual 10 x the noise: the held-out
        // RMSE falls by 0.13 %, below its own uncertainty (1 / sqrt(2 n) = 0.35 %).
        let h = HeldoutGain::of(&pairs(40_000, 0.5, 14.0), 1.0).unwrap();
        assert!(h.gain > 2.0 * h.uncertainty, "{h:?}");
        assert!(!h.above_noise(), "{h:?}");
    }
}

//! Residual analysis: residual of each channel against phase, velocity, acceleration and
//! position, structure tests, and correlation with each candidate effect's signature.
//!
//! Structure tests, per channel (samples within one sample step of a velocity reversal are
//! left out, since the direction there is uncertain):
//! - phase structure: per run, the residual is averaged in [`PHASE_BINS`] phase bins; with
//!   white noise of the noise floor sigma, chi^2 = sum n_b mean_b^2 / sigma^2 is chi^2 with one
//!   degree of freedom per bin, so z = (chi^2 - dof) / sqrt(2 dof) ~ N(0, 1). The size of the
//!   structure is its RMS above the noise, sqrt((sum n_b mean_b^2 - dof sigma^2) / N).
//! - lag-1 autocorrelation of the residual decimated to samples at least
//!   [`DECORRELATION_S`] apart; white noise gives r1 ~ N(0, 1/n).
//!
//! A structure is significant when z > [`Z_LIMIT`] or r1 > [`Z_LIMIT`] / sqrt(n), and it is
//! "above the noise floor" when its RMS exceeds [`STRUCTURE_SHARE`] of the noise floor.

use super::campaign::Channel;
use super::fit::{Context, Fit};
use super::model::{row, Param, PreparedRun, NP};
use super::stats::{autocorrelation, correlation};
use crate::report::serde_nan;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

pub const PHASE_BINS: usize = 24;
pub const PROFILE_BINS: usize = 12;
pub const DECORRELATION_S: f64 = 0.05;
pub const Z_LIMIT: f64 = 5.0;
pub const STRUCTURE_SHARE: f64 = 0.25;

/// Structure of one channel's residual (in `calibration.json` under `residual_analysis`; the
/// fields in key order, as serde_json wrote them when the entry was a map; `null` for a
/// statistic over no samples, read back as NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChannelStructure {
    pub above_noise_floor: bool,
    pub channel: Channel,
    #[serde(with = "serde_nan")]
    pub lag1_autocorrelation: f64,
    #[serde(with = "serde_nan")]
    pub lag1_limit: f64,
    #[serde(with = "serde_nan")]
    pub noise_floor: f64,
    #[serde(with = "serde_nan")]
    pub phase_chi2_z: f64,
    #[serde(with = "serde_nan")]
    pub rms: f64,
    pub significant: bool,
    #[serde(with = "serde_nan")]
    pub structure_rms: f64,
    #[serde(with = "serde_nan")]
    pub structure_share_of_noise: f64,
    /// Mean residual per bin, pooled over runs: phase [0, 2 pi), and velocity, acceleration,
    /// position each normalised by the run's peak to [-1, 1].
    #[serde(with = "serde_nan::vec")]
    pub vs_acceleration: Vec<f64>,
    #[serde(with = "serde_nan::vec")]
    pub vs_phase: Vec<f64>,
    #[serde(with = "serde_nan::vec")]
    pub vs_position: Vec<f64>,
    #[serde(with = "serde_nan::vec")]
    pub vs_velocity: Vec<f64>,
}

/// Index and value of the bin with the largest |mean| (NaN bins skipped).
fn peak_bin(bins: &[f64]) -> Option<(usize, f64)> {
    bins.iter()
        .copied()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
}

impl ChannelStructure {
    /// Where the structure lies, for a person to trace it to a cause: the cycle phase, the
    /// stroke position and the velocity at which the binned mean residual is largest.
    pub fn localisation(&self) -> String {
        let mut parts = Vec::new();
        if let Some((b, v)) = peak_bin(&self.vs_phase) {
            let w = 360.0 / PHASE_BINS as f64;
            let (lo, hi) = (b as f64 * w, (b + 1) as f64 * w);
            // Phase 0 is mid-stroke moving up: (0, 90) up to the top, (90, 270) down.
            let part = if hi <= 90.0 {
                "upstroke, lower half to top"
            } else if hi <= 180.0 {
                "downstroke from the top"
            } else if hi <= 270.0 {
                "downstroke to the bottom"
            } else {
                "upstroke from the bottom"
            };
            parts.push(format!(
                "largest at phase {lo:.0}-{hi:.0} deg ({part}), mean residual {v:.3e}"
            ));
        }
        let band = |bins: &[f64], what: &str| {
            peak_bin(bins).map(|(b, v)| {
                let w = 2.0 / bins.len() as f64;
                format!(
                    "{what} {:.2}..{:.2} of its peak (mean {v:.3e})",
                    -1.0 + b as f64 * w,
                    -1.0 + (b + 1) as f64 * w
                )
            })
        };
        parts.extend(band(&self.vs_position, "at stroke position"));
        parts.extend(band(&self.vs_velocity, "at velocity"));
        parts.join("; ")
    }
}

fn binned(values: &[(f64, f64)], lo: f64, hi: f64, bins: usize) -> Vec<f64> {
    let mut s = vec![0.0; bins];
    let mut n = vec![0usize; bins];
    for &(x, r) in values {
        let b = (((x - lo) / (hi - lo)) * bins as f64)
            .floor()
            .clamp(0.0, bins as f64 - 1.0) as usize;
        s[b] += r;
        n[b] += 1;
    }
    s.iter()
        .zip(&n)
        .map(|(s, &n)| if n > 0 { s / n as f64 } else { f64::NAN })
        .collect()
}

/// Structure of every channel's residual for `fit` (all samples, training and held-out).
/// The channels are tallied in parallel, each over its runs in order (the same result for any
/// thread count).
pub fn structure(ctx: &Context, fit: &Fit) -> Vec<ChannelStructure> {
    ctx.present
        .par_iter()
        .map(|&ch| {
            let sigma = ctx.sigma[ch.index()];
            let mut tally = StructureTally::default();
            for (ri, run) in ctx.runs.iter().enumerate() {
                if let Some(res) = fit.residual(ctx, ri, ch) {
                    tally.add_run(run, &res, sigma);
                }
            }
            tally.finish(ch, sigma)
        })
        .collect()
}

/// Largest |x| of a series, at least 1e-12 (the scale a profile is normalised by).
fn abs_max(xs: &[f64]) -> f64 {
    xs.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-12)
}

/// One channel's residual sums over the runs: the phase-bin chi-square, the lag-1
/// autocorrelation of the decorrelated residual, and the profiles against phase, velocity,
/// acceleration and position.
#[derive(Default)]
struct StructureTally {
    chi2: f64,
    dof: f64,
    n_tot: usize,
    between: f64,
    r1_num: f64,
    r1_n: usize,
    ss: f64,
    cnt: usize,
    ph: Vec<(f64, f64)>,
    vv: Vec<(f64, f64)>,
    aa: Vec<(f64, f64)>,
    xx: Vec<(f64, f64)>,
}

impl StructureTally {
    /// Add one run's residual `res` (noise floor `sigma`); samples near a reversal count in
    /// the RMS but not in the bins.
    fn add_run(&mut self, run: &PreparedRun, res: &[f64], sigma: f64) {
        let mut sum = [0.0; PHASE_BINS];
        let mut n = [0usize; PHASE_BINS];
        let vmax = abs_max(&run.velocity_m_s);
        let amax = abs_max(&run.acceleration_m_s2);
        let xmax = abs_max(&run.position_fit_m);
        for (i, &ri) in res.iter().enumerate() {
            self.ss += ri * ri;
            self.cnt += 1;
            if run.near_reversal[i] {
                continue;
            }
            let b =
                ((run.phase_rad[i] / (2.0 * PI)) * PHASE_BINS as f64).floor() as usize % PHASE_BINS;
            sum[b] += ri;
            n[b] += 1;
            self.ph.push((run.phase_rad[i], ri));
            self.vv.push((run.velocity_m_s[i] / vmax, ri));
            self.aa.push((run.acceleration_m_s2[i] / amax, ri));
            self.xx.push((run.position_fit_m[i] / xmax, ri));
        }
        for b in 0..PHASE_BINS {
            if n[b] > 0 {
                let m = sum[b] / n[b] as f64;
                self.chi2 += n[b] as f64 * m * m / (sigma * sigma);
                self.between += n[b] as f64 * m * m;
                self.dof += 1.0;
                self.n_tot += n[b];
            }
        }
        let dt = (run.data.time_s[run.data.time_s.len() - 1] - run.data.time_s[0])
            / (res.len() - 1) as f64;
        let stride = ((DECORRELATION_S / dt).ceil() as usize).max(1);
        let dec: Vec<f64> = res.iter().step_by(stride).copied().collect();
        self.r1_num += autocorrelation(&dec, 1) * dec.len() as f64;
        self.r1_n += dec.len();
    }

    /// The channel's structure: the chi-square z, the structure RMS above the noise floor,
    /// the lag-1 test and the binned profiles.
    fn finish(self, channel: Channel, sigma: f64) -> ChannelStructure {
        let z = if self.dof > 0.0 {
            (self.chi2 - self.dof) / (2.0 * self.dof).sqrt()
        } else {
            0.0
        };
        let srms = if self.n_tot > 0 {
            ((self.between - self.dof * sigma * sigma) / self.n_tot as f64)
                .max(0.0)
                .sqrt()
        } else {
            0.0
        };
        let r1 = if self.r1_n > 0 {
            self.r1_num / self.r1_n as f64
        } else {
            0.0
        };
        let r1_limit = Z_LIMIT / (self.r1_n.max(1) as f64).sqrt();
        ChannelStructure {
            channel,
            noise_floor: sigma,
            rms: if self.cnt > 0 {
                (self.ss / self.cnt as f64).sqrt()
            } else {
                f64::NAN
            },
            phase_chi2_z: z,
            structure_rms: srms,
            structure_share_of_noise: srms / sigma,
            lag1_autocorrelation: r1,
            lag1_limit: r1_limit,
            significant: z > Z_LIMIT || r1 > r1_limit,
            above_noise_floor: srms > STRUCTURE_SHARE * sigma,
            vs_phase: binned(&self.ph, 0.0, 2.0 * PI, PHASE_BINS),
            vs_velocity: binned(&self.vv, -1.0, 1.0, PROFILE_BINS),
            vs_acceleration: binned(&self.aa, -1.0, 1.0, PROFILE_BINS),
            vs_position: binned(&self.xx, -1.0, 1.0, PROFILE_BINS),
        }
    }
}

/// Correlation of each channel's residual with each coefficient's column (the effect
/// signatures), pooled over runs: channel -> parameter key -> r.
pub fn signature_correlations(
    ctx: &Context,
    fit: &Fit,
) -> Vec<(Channel, Vec<(&'static str, f64)>)> {
    // The channels in parallel, each over its runs in order (the same for any thread count).
    ctx.present
        .par_iter()
        .map(|&ch| {
            let mut res = Vec::new();
            let mut cols: Vec<Vec<f64>> = vec![Vec::new(); NP];
            for (ri, run) in ctx.runs.iter().enumerate() {
                let Some(r) = fit.residual(ctx, ri, ch) else {
                    continue;
                };
                for (i, &e) in r.iter().enumerate() {
                    let (_, row) = row(run, &fit.states[ri], ch, i);
                    res.push(e);
                    for j in 0..NP {
                        cols[j].push(row[j]);
                    }
                }
            }
            let list: Vec<(&'static str, f64)> = Param::ALL
                .iter()
                .filter(|p| !matches!(p, Param::Damping | Param::InvC2))
                .filter(|p| cols[p.index()].iter().any(|&v| v != 0.0))
                .map(|p| (p.key(), correlation(&res, &cols[p.index()])))
                .collect();
            (ch, list)
        })
        .collect()
}

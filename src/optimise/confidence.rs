//! Record constraints with a stated confidence (docs/optimise.md, "Constraints with a stated
//! confidence"). A record's flow is the mean of a few random realisations, so a record
//! statistic (availability, the tank's demand-met share, the volume needed) is itself a Monte
//! Carlo estimate, and an optimiser that puts it exactly on its limit tunes the design to that
//! noise. The constraint is therefore put on `statistic - allowance` (`>=`) or
//! `statistic + allowance` (`<=`), where the allowance is `z SE` (`confidence`, z the normal
//! quantile) or a stated `margin`.
//!
//! * The noise of a record's flow: [`FlowNoise`], one relative standard deviation c of a
//!   realisation's mean flow, pooled over the records near the required flow from their
//!   realisations' spread (at least two per record: a pilot run of the start design on twice
//!   the realisations when the study has one, [`crate::optimise::RecordModel::with_flow_noise`]).
//! * The standard error of a statistic: [`replicated`], a parametric bootstrap: the
//!   statistic of flows q_k (1 + c z_jk / sqrt(n_k)) over [`REPLICATES`] fixed normal draws
//!   z_jk (the same for every design, so that the SE is smooth in the design and the SQP's
//!   finite differences see it), records independent (each has its own random stream).
//! * On a table ([`crate::optimise::TableModel`]) the records are not independent: each
//!   record's flow is interpolated from a few nodes, every node serves many records, and the
//!   nodes share their streams. The Monte Carlo error of the nodes' means is then common to
//!   the records, and moves a statistic as one: [`NodeNoise`] adds it to every replicate
//!   (each replicate's node shifts drawn with the nodes' stream covariance, spread to the
//!   records through their interpolation weights), so that the bound holds the table's own
//!   standard error too (docs/optimise.md, "The table's own error in the bound").

use super::design::{mean, SeaStateMetrics};
use crate::config::Checker;
use crate::error::Result;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Bootstrap replicates of a standard error (the SE's own relative error is about
/// 1 / sqrt(2 x 128) = 6 %).
pub(crate) const REPLICATES: usize = 128;
/// Seed of the bootstrap's normal draws (fixed: every design sees the same draws).
const BOOTSTRAP_SEED: u64 = 0x000b_0075_7aa9;
/// Seed of the table nodes' shifts (apart from the records' draws, so that a model without
/// nodes sees the draws it always did).
const NODE_SEED: u64 = 0x000b_0075_70de;
/// Least `confidence` (z = 0) and largest (z = 3.72).
pub(crate) const CONFIDENCE_RANGE: (f64, f64) = (0.5, 0.9999);
/// The records pooled for the flow noise: mean flow within this factor of the required flow.
const BAND_FACTOR: f64 = 2.0;
/// Fewest degrees of freedom pooled in the band before the pool widens to every record
/// with a positive flow.
const MIN_BAND_DOF: usize = 30;

/// How a record constraint's bound is set back from its statistic (in the constraint's unit).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Allowance {
    /// `z SE`, z the standard normal quantile of the one-sided `level`.
    Confidence { level: f64, z: f64 },
    /// A stated margin.
    Margin { margin: f64 },
}

impl Allowance {
    /// The allowance of a table's `confidence` and `margin` keys (at most one), checked:
    /// `confidence` in [`CONFIDENCE_RANGE`], `margin` in [0, `margin_max`].
    pub(crate) fn from_keys(
        ck: &Checker<'_>,
        table: &str,
        confidence: Option<f64>,
        (margin_key, margin, margin_max): (&str, Option<f64>, f64),
    ) -> Result<Option<Allowance>> {
        match (confidence, margin) {
            (Some(_), Some(_)) => ck.fail(
                &format!("{table}.{margin_key}"),
                format!("give {table}.confidence or {table}.{margin_key}, not both"),
            ),
            (Some(level), None) => {
                let (lo, hi) = CONFIDENCE_RANGE;
                ck.within(&format!("{table}.confidence"), level, lo, hi)?;
                Ok(Some(Allowance::Confidence {
                    level,
                    z: normal_quantile(level),
                }))
            }
            (None, Some(m)) => {
                ck.within(&format!("{table}.{margin_key}"), m, 0.0, margin_max)?;
                Ok(Some(Allowance::Margin { margin: m }))
            }
            (None, None) => Ok(None),
        }
    }

    /// The allowance for a statistic of standard error `se` [the constraint's unit].
    pub(crate) fn amount(self, se: f64) -> f64 {
        match self {
            Allowance::Confidence { z, .. } => z * se,
            Allowance::Margin { margin } => margin,
        }
    }
}

/// A constraint's statistic, its Monte Carlo standard error and the bound put on it
/// (`optimum.json`: `constraints[].uncertainty`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// The statistic of the design's per-record flows [the constraint's unit].
    pub statistic: f64,
    /// Its Monte Carlo standard error (bootstrap over the flow noise) [unit]; `None` without
    /// a noise estimate (a `margin` needs none).
    pub standard_error: Option<f64>,
    /// How the bound is set.
    pub allowance: Allowance,
    /// `statistic - allowance` (`>=`) or `statistic + allowance` (`<=`): the value the solver
    /// holds to the limit [unit].
    pub bound: f64,
}

/// The Monte Carlo noise of a record's flow: the relative standard deviation of one
/// realisation's mean flow about the record's mean, pooled over records.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlowNoise {
    /// c: standard deviation of one realisation's mean flow over the record's mean [-].
    pub relative_sd: f64,
    /// Records pooled.
    pub records_pooled: usize,
    /// Degrees of freedom pooled (sum over the pooled records of realisations - 1).
    pub degrees_of_freedom: usize,
    /// Realisations per record in the run it was estimated from.
    pub realisations: usize,
    /// The pooled records' mean flows lie in [lo, hi] [m^3/s] (hi infinite: every record
    /// with a positive flow).
    pub band_m3_s: [f64; 2],
}

impl FlowNoise {
    /// c pooled over the records whose mean flow lies within [`BAND_FACTOR`] of `q_ref`
    /// (widened to every record with a positive flow when the band holds fewer than
    /// [`MIN_BAND_DOF`] degrees of freedom): c^2 = sum_k sum_r (q_kr - q_k)^2 / q_k^2 over
    /// sum_k (n_k - 1). `None` without two realisations of a flowing record.
    pub(crate) fn pooled(metrics: &[SeaStateMetrics], q_ref: f64) -> Option<FlowNoise> {
        let spread: Vec<Spread> = metrics
            .iter()
            .map(|m| {
                let (q, n) = (mean(&m.mean_flow_m3_s), m.mean_flow_m3_s.len());
                let ss = m.mean_flow_m3_s.iter().map(|x| ((x - q) / q).powi(2)).sum();
                Spread { q, ss, n }
            })
            .collect();
        FlowNoise::pooled_spread(&spread, q_ref)
    }

    /// c pooled as [`FlowNoise::pooled`] from each sea state's mean flow `q`, its
    /// realisations `n` and their sample sd `sd` (a table's nodes: `(q, sd, n)`).
    pub(crate) fn pooled_sd(stats: &[(f64, f64, usize)], q_ref: f64) -> Option<FlowNoise> {
        let spread: Vec<Spread> = stats
            .iter()
            .map(|&(q, sd, n)| Spread {
                q,
                ss: n.saturating_sub(1) as f64 * (sd / q).powi(2),
                n,
            })
            .collect();
        FlowNoise::pooled_spread(&spread, q_ref)
    }

    fn pooled_spread(spread: &[Spread], q_ref: f64) -> Option<FlowNoise> {
        let band = [q_ref / BAND_FACTOR, q_ref * BAND_FACTOR];
        pool(spread, band)
            .filter(|n| n.degrees_of_freedom >= MIN_BAND_DOF)
            .or_else(|| pool(spread, [f64::MIN_POSITIVE, f64::INFINITY]))
    }
}

/// A sea state's mean flow, sum of squared relative deviations and realisations.
struct Spread {
    q: f64,
    ss: f64,
    n: usize,
}

fn pool(spread: &[Spread], band: [f64; 2]) -> Option<FlowNoise> {
    let (mut ss, mut dof, mut records, mut most) = (0.0, 0usize, 0usize, 0usize);
    for &Spread { q, ss: s, n } in spread {
        most = most.max(n);
        if n < 2 || !(q >= band[0] && q <= band[1]) {
            continue;
        }
        ss += s;
        dof += n - 1;
        records += 1;
    }
    (dof > 0).then(|| FlowNoise {
        relative_sd: (ss / dof as f64).sqrt(),
        records_pooled: records,
        degrees_of_freedom: dof,
        realisations: most,
        band_m3_s: band,
    })
}

/// The Monte Carlo error of a table's node means, common to the records they serve: per
/// bootstrap replicate j a shift of every node's mean flow,
///
///   delta_jn = sum_r g_jr d_rn / sqrt((R - 1) N_n),
///
/// d_rn the deviation of pilot stream r's flow at node n from the node's pilot mean (R pilot
/// streams), g_jr fixed standard normal draws and N_n the node's realisations. Its covariance
/// is C_nm / sqrt(N_n N_m), C the pilot's stream covariance of one realisation's flow: the
/// nodes' correlation through their common streams is kept (a little conservative where
/// N_n and N_m differ: nested streams give C_nm / max(N_n, N_m)). A record's shift is its
/// interpolation weights times its corners' shifts.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeNoise {
    /// `[replicate][node]` [m^3/s].
    shifts: Vec<Vec<f64>>,
    /// Per record, its corners (node, weight); empty for a record the table does not hold.
    stencils: std::sync::Arc<[Vec<(usize, f64)>]>,
}

impl NodeNoise {
    /// The shifts of `replicates` replicates (those of [`replicated`]) from the pilot
    /// deviations `dev` (`[stream][node]`, m^3/s) and the nodes' realisations `n`, spread by
    /// `stencils`. `None` with fewer than two pilot streams (no covariance to draw from).
    pub(crate) fn new(
        dev: &[Vec<f64>],
        n: &[u32],
        stencils: std::sync::Arc<[Vec<(usize, f64)>]>,
        replicates: usize,
    ) -> Option<NodeNoise> {
        let streams = dev.len();
        if streams < 2 || replicates == 0 {
            return None;
        }
        let shifts = (0..replicates)
            .map(|j| {
                let mut rng = ChaCha8Rng::seed_from_u64(NODE_SEED.wrapping_add(j as u64));
                let g: Vec<f64> = (0..streams)
                    .map(|_| StandardNormal.sample(&mut rng))
                    .collect();
                (0..n.len())
                    .map(|k| {
                        let s: f64 = dev.iter().zip(&g).map(|(d, g)| g * d[k]).sum();
                        s / ((streams - 1) as f64 * f64::from(n[k].max(1))).sqrt()
                    })
                    .collect()
            })
            .collect();
        Some(NodeNoise { shifts, stencils })
    }

    /// Record `k`'s flow shift in replicate `j` [m^3/s].
    fn shift(&self, j: usize, k: usize) -> f64 {
        let shifts = &self.shifts[j % self.shifts.len()];
        self.stencils
            .get(k)
            .map_or(0.0, |c| c.iter().map(|&(n, w)| w * shifts[n]).sum())
    }
}

/// The mean and the standard deviation of `stat` over `replicates` bootstrap flows
/// max(0, (q_k + s_jk) (1 + c z_jk / sqrt(n_k))), z_jk fixed standard normal draws (replicate
/// j's stream seeded by j: the same draws for every design and thread count) and s_jk the
/// `common` error's shift of record k (a table's nodes, [`NodeNoise`]; 0 without). The sd is
/// the statistic's standard error; the mean is the statistic as records simulated with the
/// noise of their `realisations` would give it (a step-like statistic such as the
/// availability of noisy flows is not that of their means).
pub(crate) fn replicated(
    flows: &[f64],
    realisations: &[usize],
    (relative_sd, common): (f64, Option<&NodeNoise>),
    replicates: usize,
    stat: &(dyn Fn(&[f64]) -> f64 + Sync),
) -> (f64, f64) {
    let values: Vec<f64> = (0..replicates)
        .into_par_iter()
        .map(|j| {
            let mut rng = ChaCha8Rng::seed_from_u64(BOOTSTRAP_SEED.wrapping_add(j as u64));
            let q: Vec<f64> = flows
                .iter()
                .zip(realisations)
                .enumerate()
                .map(|(k, (&q, &n))| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    let q = match common {
                        Some(c) => q + c.shift(j, k),
                        None => q,
                    };
                    (q * (1.0 + relative_sd * z / (n.max(1) as f64).sqrt())).max(0.0)
                })
                .collect();
            stat(&q)
        })
        .collect();
    let m = mean(&values);
    let var = values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (replicates.max(2) - 1) as f64;
    (m, var.sqrt())
}

/// The standard normal quantile Phi^-1(p), p in (0, 1) (Acklam's rational approximation,
/// relative error below 1.2e-9).
pub(crate) fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    const P_LOW: f64 = 0.02425;
    if p < P_LOW {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - P_LOW {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::continuity::availability;

    #[test]
    fn normal_quantile_matches_published_values() {
        // Abramowitz & Stegun table 26.5 / NIST: Phi^-1(0.95) = 1.644853627, (0.975) =
        // 1.959963985, (0.999) = 3.090232306, (0.5) = 0.
        for (p, z) in [
            (0.95, 1.644_853_627),
            (0.975, 1.959_963_985),
            (0.999, 3.090_232_306),
            (0.01, -2.326_347_874),
        ] {
            assert!((normal_quantile(p) - z).abs() < 1e-8, "{p}");
        }
        assert!(normal_quantile(0.5).abs() < 1e-15);
    }

    fn record(flows: Vec<f64>) -> SeaStateMetrics {
        SeaStateMetrics {
            weight: 1.0,
            mean_flow_m3_s: flows,
            ..Default::default()
        }
    }

    #[test]
    fn pooled_noise_recovers_a_known_relative_sd() {
        // 400 records at flows 0.6 to 1.6 (q_ref 1), 3 realisations each with relative sd
        // 0.05: the pooled c has 800 degrees of freedom, relative error ~ 1 / sqrt(1600).
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let metrics: Vec<_> = (0..400)
            .map(|k| {
                let q = 0.6 + k as f64 / 400.0;
                let r: Vec<f64> = (0..3)
                    .map(|_| {
                        let z: f64 = StandardNormal.sample(&mut rng);
                        q * (1.0 + 0.05 * z)
                    })
                    .collect();
                record(r)
            })
            .collect();
        let n = FlowNoise::pooled(&metrics, 1.0).unwrap();
        assert_eq!(n.degrees_of_freedom, 800);
        assert!((n.relative_sd - 0.05).abs() < 0.0035, "{}", n.relative_sd);
        // One realisation per record: nothing to pool.
        let one: Vec<_> = (0..10).map(|_| record(vec![1.0])).collect();
        assert!(FlowNoise::pooled(&one, 1.0).is_none());
    }

    #[test]
    fn bootstrap_se_of_the_availability_is_the_binomial_closed_form() {
        // Records independent, flow q_k with sd s_k = c q_k: the exact-step availability
        // sum_k 1[q_k' >= 1] / N has variance sum_k p_k (1 - p_k) / N^2 with
        // p_k = Phi((q_k - 1) / s_k) (computed here by the error-function-free relation
        // p = P(Z >= (1 - q) / s) through a fine midpoint sum of the normal density).
        let n = 300;
        let c = 0.05;
        let flows: Vec<f64> = (0..n).map(|k| 0.9 + 0.2 * k as f64 / n as f64).collect();
        let w = vec![1.0; n];
        let counts = vec![1; n];
        let phi = |x: f64| -> f64 {
            let (lo, steps) = (-10.0, 20_000);
            let h = (x - lo) / steps as f64;
            (0..steps)
                .map(|i| {
                    let t = lo + (i as f64 + 0.5) * h;
                    (-0.5 * t * t).exp() * h
                })
                .sum::<f64>()
                / (2.0 * std::f64::consts::PI).sqrt()
        };
        let var: f64 = flows
            .iter()
            .map(|q| {
                let p = phi((q - 1.0) / (c * q));
                p * (1.0 - p)
            })
            .sum::<f64>()
            / (n * n) as f64;
        let se = replicated(&flows, &counts, (c, None), 4000, &|q| {
            availability(q, &w, 1.0)
        })
        .1;
        let rel = (se - var.sqrt()).abs() / var.sqrt();
        assert!(rel < 0.04, "bootstrap {se} vs closed form {}", var.sqrt());
        // Twice the realisations per record: the noise of each flow falls by sqrt(2).
        let two = vec![2; n];
        let se2 = replicated(&flows, &two, (c, None), 4000, &|q| availability(q, &w, 1.0)).1;
        assert!(se2 < se, "{se2} vs {se}");
    }

    /// A linear statistic of records interpolated from correlated nodes: the bootstrap SE
    /// with the nodes' common error is the closed form sqrt(u' C u / N), u_n the statistic's
    /// weight on node n (its records' interpolation weights), C the streams' covariance.
    #[test]
    fn node_noise_gives_the_closed_form_se_of_a_linear_statistic() {
        let dev = vec![
            vec![0.02, 0.03, -0.01],
            vec![-0.01, 0.01, 0.02],
            vec![0.00, -0.03, 0.01],
            vec![-0.01, -0.01, -0.02],
        ];
        let stencils: std::sync::Arc<[Vec<(usize, f64)>]> =
            vec![vec![(0, 0.5), (1, 0.5)], vec![(1, 0.3), (2, 0.7)], vec![]].into();
        let reps = 20_000;
        let noise = NodeNoise::new(&dev, &[4, 4, 4], stencils, reps).unwrap();
        let flows = [1.0, 2.0, 1.5];
        let mean = |q: &[f64]| q.iter().sum::<f64>() / 3.0;
        let se = replicated(&flows, &[1, 1, 1], (0.0, Some(&noise)), reps, &mean).1;
        let u = [0.5 / 3.0, 0.8 / 3.0, 0.7 / 3.0];
        let cov = |a: usize, b: usize| dev.iter().map(|d| d[a] * d[b]).sum::<f64>() / 3.0;
        let var: f64 = (0..3)
            .flat_map(|a| (0..3).map(move |b| (a, b)))
            .map(|(a, b)| u[a] * u[b] * cov(a, b))
            .sum::<f64>()
            / 4.0;
        assert!(
            (se / var.sqrt() - 1.0).abs() < 0.03,
            "{se} vs {}",
            var.sqrt()
        );
        // Without the common error (and no record noise) nothing moves.
        let none = replicated(&flows, &[1, 1, 1], (0.0, None), 64, &mean).1;
        assert!(none < 1e-15, "{none}");
        // One pilot stream: no covariance to draw from.
        let one: std::sync::Arc<[Vec<(usize, f64)>]> = vec![vec![(0, 1.0)]].into();
        assert!(NodeNoise::new(&dev[..1], &[4, 4, 4], one, 8).is_none());
    }

    #[test]
    fn allowance_keys_are_checked() {
        let path = std::path::Path::new("s.toml");
        let ck = Checker { path };
        let t = "optimise.constraints.availability";
        let m = ("margin", None, 1.0);
        let a = Allowance::from_keys(&ck, t, Some(0.95), m)
            .unwrap()
            .unwrap();
        assert_eq!(a.amount(0.01), normal_quantile(0.95) * 0.01);
        let e = Allowance::from_keys(&ck, t, Some(0.3), m).unwrap_err();
        assert!(e.to_string().contains("availability.confidence"), "{e}");
        let e = Allowance::from_keys(&ck, t, Some(0.9), ("margin", Some(0.01), 1.0)).unwrap_err();
        assert!(e.to_string().contains("not both"), "{e}");
        let e = Allowance::from_keys(&ck, t, None, ("margin", Some(-0.01), 1.0)).unwrap_err();
        assert!(e.to_string().contains("availability.margin"), "{e}");
        assert_eq!(Allowance::from_keys(&ck, t, None, m).unwrap(), None);
    }
}

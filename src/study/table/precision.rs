//! How many realisations each node of a table gets: as many as the study's figures need,
//! not as many as a node's own mean would (`docs/study.md`, "Cost of table mode").
//!
//! A year figure is a sum over thousands of records, and a node serves the records of its
//! cells through their interpolation weights. The Monte Carlo error of node n's mean flow,
//! se_n = sd_n / sqrt(N_n), moves the year's figures by
//!
//! * mean flow: a_n se_n, a_n = sum_k w_k W_kn / sum_k w_k (w_k the record's duration
//!   weight, W_kn its interpolation weight on node n);
//! * availability: b_n se_n, b_n = sum_k w_k W_kn K(q_k - q_min) / sum_k w_k, K the
//!   triangular kernel of half-width [`AVAILABILITY_BAND`] x q_min (unit area): the density
//!   of the year's time at the required flow that node n's records carry.
//!
//! The nodes share their random streams (common random numbers), so their errors are
//! correlated, and the year figure's variance is that of the weighted sum of correlated node
//! means. With node n on streams 0..N_n, two nodes share min(N_n, N_m) streams, so
//!
//!   Var = sum_n sum_m u_n u_m C_nm / max(N_n, N_m),
//!
//! u_n the node's coefficient (a_n or b_n) and C_nm the covariance of one stream's flows at
//! nodes n and m, estimated from the pilot's `min_realisations` streams ([`variance`]; the
//! estimate's own relative error is about 1 / sqrt(2 (streams - 1))). Perfectly correlated
//! nodes make it (sum_n u_n sd_n / sqrt(N_n))^2, independent ones sum_n u_n^2 sd_n^2 / N_n.
//! [`allocate`] gives node n N_n = kappa g_n sd_n, g_n = max(a_n / (target_q Q),
//! b_n / target_a) (Neyman's allocation, the optimum for independent nodes), held in
//! [`min_realisations`, `max_realisations`], with the least kappa (bisection) for which both
//! figures' standard errors meet their targets.
//!
//! [`exact_mode_error`] estimates what exact mode's own figures carry: each record one
//! independent set of `[study] realisations` realisations, its spread the one its nodes
//! show (interpolated), so the year's mean flow has standard error
//! sqrt(sum_k w_k^2 sd_k^2 / R) / sum_k w_k and the availability
//! sqrt(sum_k w_k^2 p_k (1 - p_k)) / sum_k w_k, p_k = Phi((q_k - q_min) / (sd_k / sqrt R)).

use crate::study::records::FigureSums;
use serde::{Deserialize, Serialize};

/// The share of each target the allocation aims at: the check reports the errors with the
/// nodes' means over all their realisations, which move the influence (the records' flows)
/// slightly from the pilot's.
pub(crate) const ALLOCATION_SHARE: f64 = 0.9;

/// Half-width of the availability kernel, as a share of the required flow.
pub(crate) const AVAILABILITY_BAND: f64 = 0.1;

/// A record as the precision sees it: its duration weight and its corners (node index,
/// interpolation weight).
pub(crate) struct Served {
    pub weight_s: f64,
    pub corners: Vec<(usize, f64)>,
}

/// The year's figures' standard errors: the mean flow's (relative) and the availability's
/// (a share).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FigureErrors {
    pub mean_flow: f64,
    pub availability: f64,
}

/// What the study asks of the table's figures.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Targets {
    /// Standard error of the year's mean flow, relative.
    pub mean_flow: f64,
    /// Standard error of the availability, a share.
    pub availability: f64,
    /// The required flow [m^3/s] (0: no availability figure).
    pub q_min: f64,
    /// Floor of the relative flow's denominator [m^3/s].
    pub flow_floor: f64,
}

/// The nodes' influence on the year's figures.
pub(crate) struct Influence {
    /// a_n [-].
    flow: Vec<f64>,
    /// b_n [1 / (m^3/s)].
    availability: Vec<f64>,
    /// The year's mean flow by the table (records the table does not hold count as 0)
    /// [m^3/s], at least the flow floor.
    mean_flow_m3_s: f64,
}

/// The interpolated mean flow and per-realisation spread of a record from the node `sums`.
fn record_flow(r: &Served, sums: &[FigureSums]) -> (f64, f64) {
    r.corners.iter().fold((0.0, 0.0), |(q, s), &(n, w)| {
        (
            q + w * sums[n].means().mean_flow_m3_s,
            s + w * sums[n].flow_sd(),
        )
    })
}

/// The triangular kernel of half-width `h` (unit area) at `x`.
fn kernel(x: f64, h: f64) -> f64 {
    (1.0 - x.abs() / h).max(0.0) / h
}

/// The influence of each of `nodes` on the year's figures, from the records `served`
/// (their weights summing with the records outside the table to `total_weight_s`) and the
/// node `sums`.
pub(crate) fn influence(
    served: &[Served],
    total_weight_s: f64,
    sums: &[FigureSums],
    t: &Targets,
) -> Influence {
    let nodes = sums.len();
    let (mut a, mut b) = (vec![0.0; nodes], vec![0.0; nodes]);
    let mut q_year = 0.0;
    let h = AVAILABILITY_BAND * t.q_min;
    for r in served {
        let (q, _) = record_flow(r, sums);
        let share = r.weight_s / total_weight_s;
        q_year += share * q;
        let k = if h > 0.0 { kernel(q - t.q_min, h) } else { 0.0 };
        for &(n, w) in &r.corners {
            a[n] += share * w;
            b[n] += share * w * k;
        }
    }
    Influence {
        flow: a,
        availability: b,
        mean_flow_m3_s: q_year.max(t.flow_floor),
    }
}

/// The deviations of each pilot stream's flow from the node's pilot mean, `[stream][node]`.
pub(crate) fn deviations(streams: &[Vec<FigureSums>], all: &[FigureSums]) -> Vec<Vec<f64>> {
    streams
        .iter()
        .map(|st| {
            st.iter()
                .zip(all)
                .map(|(s, a)| s.means().mean_flow_m3_s - a.means().mean_flow_m3_s)
                .collect()
        })
        .collect()
}

/// The variance of sum_n u_n (mean of node n over N_n nested streams) from the pilot
/// deviations `dev` (`[stream][node]`): sum_n sum_m u_n u_m C_nm / max(N_n, N_m), C from the
/// streams (divisor streams - 1). O(streams x nodes log nodes): the nodes in ascending N,
/// each pair counted once against the larger N.
pub(crate) fn variance(u: &[f64], dev: &[Vec<f64>], n: &[f64]) -> f64 {
    if dev.len() < 2 {
        return 0.0;
    }
    let mut order: Vec<usize> = (0..n.len()).collect();
    order.sort_by(|&i, &j| n[i].total_cmp(&n[j]).then(i.cmp(&j)));
    let mut total = 0.0;
    for d in dev {
        let mut prefix = 0.0;
        for &m in &order {
            let x = u[m] * d[m];
            total += x * (2.0 * prefix + x) / n[m];
            prefix += x;
        }
    }
    (total / (dev.len() - 1) as f64).max(0.0)
}

/// The deviations of every stream of each node from its mean over them, `[node][stream]`
/// (node n's streams 0..N_n: `runs[n]`).
pub(crate) fn deviations_nested(runs: &[Vec<FigureSums>]) -> Vec<Vec<f64>> {
    runs.iter()
        .map(|r| {
            let q: Vec<f64> = r.iter().map(|s| s.means().mean_flow_m3_s).collect();
            let m = q.iter().sum::<f64>() / q.len().max(1) as f64;
            q.iter().map(|v| v - m).collect()
        })
        .collect()
}

/// [`variance`] from every stream each node has rather than the pilot's: `dev[n]` the
/// deviations of node n's streams 0..N_n (N_n = its length) from its mean. C_nm comes
/// from the min(N_n, N_m) streams two nodes share (divisor min - 1), so a node's own
/// spread and its covariance with the well-realised nodes are estimated on many streams;
/// nodes with fewer than two streams count 0. O(sum_n N_n) after a sort by N: for stream r
/// the nodes holding it are a suffix of that order, and each pair (n before m) adds
/// 2 x_n x_m / ((N_n - 1) N_m), x = u d.
pub(crate) fn variance_nested(u: &[f64], dev: &[Vec<f64>]) -> f64 {
    let mut order: Vec<usize> = (0..dev.len()).filter(|&n| dev[n].len() >= 2).collect();
    order.sort_by(|&i, &j| dev[i].len().cmp(&dev[j].len()).then(i.cmp(&j)));
    let longest = order.last().map_or(0, |&n| dev[n].len());
    let (mut total, mut start) = (0.0, 0);
    for r in 0..longest {
        while dev[order[start]].len() <= r {
            start += 1;
        }
        let mut prefix = 0.0;
        for &m in &order[start..] {
            let k = dev[m].len() as f64;
            let x = u[m] * dev[m][r];
            total += x / k * (2.0 * prefix + x / (k - 1.0));
            prefix += x / (k - 1.0);
        }
    }
    total.max(0.0)
}

/// The year figures' standard errors from every stream of the nodes (`dev` of
/// [`deviations_nested`]): what the table reports and is judged on.
pub(crate) fn errors_nested(inf: &Influence, dev: &[Vec<f64>]) -> FigureErrors {
    FigureErrors {
        mean_flow: variance_nested(&inf.flow, dev).sqrt() / inf.mean_flow_m3_s,
        availability: variance_nested(&inf.availability, dev).sqrt(),
    }
}

/// The year figures' standard errors for node realisations `n` (module docs).
pub(crate) fn errors(inf: &Influence, dev: &[Vec<f64>], n: &[f64]) -> FigureErrors {
    FigureErrors {
        mean_flow: variance(&inf.flow, dev, n).sqrt() / inf.mean_flow_m3_s,
        availability: variance(&inf.availability, dev, n).sqrt(),
    }
}

/// The larger of the two figures' standard errors over their targets.
fn ratio(inf: &Influence, dev: &[Vec<f64>], n: &[f64], t: &Targets) -> f64 {
    let e = errors(inf, dev, n);
    let a = if t.q_min > 0.0 {
        e.availability / t.availability
    } else {
        0.0
    };
    (e.mean_flow / t.mean_flow).max(a)
}

/// Realisations per node (in `[floor, cap]`) for both year figures' standard errors to meet
/// [`ALLOCATION_SHARE`] of their `t`argets: Neyman's shape kappa g_n sd_n with the least kappa that does (module
/// docs), from the pilot's per-stream deviations `dev` and all-stream sums `pilot`. All at
/// `cap` when even that misses (the check then flags it).
pub(crate) fn allocate(
    inf: &Influence,
    dev: &[Vec<f64>],
    pilot: &[FigureSums],
    t: &Targets,
    (floor, cap): (u32, u32),
) -> Vec<u32> {
    let t = &Targets {
        mean_flow: ALLOCATION_SHARE * t.mean_flow,
        availability: ALLOCATION_SHARE * t.availability,
        ..*t
    };
    let (lo, hi) = (f64::from(floor), f64::from(cap));
    let shape: Vec<f64> = (0..pilot.len())
        .map(|n| {
            let gq = inf.flow[n] / (t.mean_flow * inf.mean_flow_m3_s);
            let ga = if t.q_min > 0.0 {
                inf.availability[n] / t.availability
            } else {
                0.0
            };
            gq.max(ga) * pilot[n].flow_sd()
        })
        .collect();
    let at = |kappa: f64| -> Vec<f64> { shape.iter().map(|g| (kappa * g).clamp(lo, hi)).collect() };
    let top = shape.iter().copied().fold(0.0, f64::max);
    let whole = |n: Vec<f64>| n.iter().map(|v| v.ceil() as u32).collect();
    if top <= 0.0 || ratio(inf, dev, &at(0.0), t) <= 1.0 {
        return whole(at(0.0));
    }
    let (mut k_lo, mut k_hi) = (
        lo / top,
        hi / shape
            .iter()
            .copied()
            .filter(|g| *g > 0.0)
            .fold(f64::INFINITY, f64::min),
    );
    if ratio(inf, dev, &at(k_hi), t) > 1.0 {
        return whole(at(k_hi));
    }
    for _ in 0..60 {
        let mid = (k_lo * k_hi).sqrt();
        if ratio(inf, dev, &at(mid), t) <= 1.0 {
            k_hi = mid;
        } else {
            k_lo = mid;
        }
    }
    whole(at(k_hi))
}

/// Exact mode's own Monte Carlo error on the year figures with `realisations` per record,
/// each record's spread interpolated from the node `sums` (module docs).
pub(crate) fn exact_mode_error(
    served: &[Served],
    total_weight_s: f64,
    sums: &[FigureSums],
    t: &Targets,
    realisations: u32,
) -> FigureErrors {
    let r = f64::from(realisations.max(1));
    let (mut vq, mut va, mut q_year) = (0.0, 0.0, 0.0);
    for rec in served {
        let (q, sd) = record_flow(rec, sums);
        let w = rec.weight_s / total_weight_s;
        q_year += w * q;
        vq += w * w * sd * sd / r;
        if t.q_min > 0.0 {
            let p = if sd > 0.0 {
                normal_cdf((q - t.q_min) / (sd / r.sqrt()))
            } else {
                f64::from(u8::from(q >= t.q_min))
            };
            va += w * w * p * (1.0 - p);
        }
    }
    FigureErrors {
        mean_flow: vq.sqrt() / q_year.max(t.flow_floor),
        availability: va.sqrt(),
    }
}

/// The standard normal distribution function (erfc by Numerical Recipes' Chebyshev fit,
/// fractional error below 1.2e-7).
pub(crate) fn normal_cdf(x: f64) -> f64 {
    let z = (x / std::f64::consts::SQRT_2).abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let erfc = t * poly.exp();
    if x >= 0.0 {
        1.0 - 0.5 * erfc
    } else {
        0.5 * erfc
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Phi at published points (Abramowitz and Stegun table 26.1).
    #[test]
    fn normal_cdf_matches_tables() {
        for (x, p) in [
            (0.0, 0.5),
            (1.0, 0.841_344_746),
            (-1.959_964, 0.025),
            (2.5, 0.993_790_335),
        ] {
            assert!((normal_cdf(x) - p).abs() < 2e-7, "{x}: {}", normal_cdf(x));
        }
    }

    /// `variance` is the double sum sum_n sum_m u_n u_m C_nm min(N_n, N_m) / (N_n N_m)
    /// written out, and the closed forms of perfectly correlated and of equal-N nodes.
    #[test]
    fn variance_is_the_double_sum_and_its_closed_forms() {
        let dev = vec![
            vec![0.3, -0.1, 0.2, 0.0],
            vec![-0.2, 0.4, -0.1, 0.1],
            vec![0.1, -0.2, 0.3, -0.3],
            vec![-0.2, -0.1, -0.4, 0.2],
        ];
        let u: [f64; 4] = [0.5, 1.5, 0.25, 2.0];
        let n: [f64; 4] = [4.0, 9.0, 4.0, 30.0];
        let mut brute = 0.0;
        for a in 0..4 {
            for b in 0..4 {
                let c: f64 = dev.iter().map(|d| d[a] * d[b]).sum::<f64>() / 3.0;
                brute += u[a] * u[b] * c * n[a].min(n[b]) / (n[a] * n[b]);
            }
        }
        assert!((variance(&u, &dev, &n) - brute).abs() < 1e-14, "{brute}");
        // Equal N: Var(sum_n u_n x_n) / N.
        let y: Vec<f64> = dev
            .iter()
            .map(|d| (0..4).map(|k| u[k] * d[k]).sum())
            .collect();
        let vy = y.iter().map(|v| v * v).sum::<f64>() / 3.0;
        assert!((variance(&u, &dev, &[7.0; 4]) - vy / 7.0).abs() < 1e-14);
        // Perfect correlation (d_rn = sd_n z_r): (sum u sd / sqrt N)^2.
        let (sd, z) = ([0.1, 0.2, 0.3, 0.4], [1.0, -1.0, 0.5, -0.5]);
        let dev: Vec<Vec<f64>> = z
            .iter()
            .map(|&zr| sd.iter().map(|s| s * zr).collect())
            .collect();
        let vz = z.iter().map(|v| v * v).sum::<f64>() / 3.0;
        let want: f64 = (0..4)
            .map(|k| u[k] * sd[k] / n[k].sqrt())
            .sum::<f64>()
            .powi(2)
            * vz;
        let got = variance(&u, &dev, &n);
        // The nested-stream law gives min/max, below the bound unless all N are equal.
        assert!(got <= want + 1e-14 && got > 0.5 * want, "{got} {want}");
    }

    /// `variance_nested` is the double sum sum_n sum_m u_n u_m C_nm / max(N_n, N_m) with
    /// C_nm on the min(N_n, N_m) shared streams (divisor min - 1), written out; with equal N
    /// it is `variance`; a node of one stream counts 0.
    #[test]
    fn nested_variance_is_the_double_sum_on_shared_streams() {
        let dev: Vec<Vec<f64>> = vec![
            vec![0.3, -0.1, 0.2, -0.4],
            vec![-0.2, 0.4, -0.1, 0.1, 0.3, -0.5, 0.0],
            vec![0.1, -0.2, 0.3, -0.3, 0.1],
            vec![-0.2, -0.1, -0.4, 0.2, 0.5, 0.1, -0.3, 0.2, 0.0],
            vec![0.7],
        ];
        let u = [0.5, 1.5, 0.25, 2.0, 3.0];
        let mut brute = 0.0;
        for a in 0..4 {
            for b in 0..4 {
                let (na, nb) = (dev[a].len(), dev[b].len());
                let k = na.min(nb);
                let c: f64 = (0..k).map(|r| dev[a][r] * dev[b][r]).sum::<f64>() / (k - 1) as f64;
                brute += u[a] * u[b] * c / na.max(nb) as f64;
            }
        }
        let got = variance_nested(&u, &dev);
        assert!(
            (got - brute).abs() < 1e-14 * brute.abs().max(1.0),
            "{got} {brute}"
        );
        let equal: Vec<Vec<f64>> = dev.iter().take(4).map(|d| d[..4].to_vec()).collect();
        let by_stream: Vec<Vec<f64>> = (0..4)
            .map(|r| equal.iter().map(|d| d[r]).collect())
            .collect();
        let v = variance(&u[..4], &by_stream, &[4.0; 4]);
        assert!((variance_nested(&u[..4], &equal) - v).abs() < 1e-14, "{v}");
    }

    /// Node sums of `n` realisations with mean `q` and sample sd `sd`.
    fn sums(q: f64, sd: f64, n: u32) -> FigureSums {
        let k = f64::from(n);
        FigureSums {
            n,
            flow: q * k,
            flow_sq: (k - 1.0) * sd * sd + k * q * q,
            ..Default::default()
        }
    }

    /// The allocation meets the target with the least kappa: the error at the allocation is
    /// at or below the target, 5 % fewer realisations on the free nodes miss it; a loose
    /// target leaves every node at the floor, an unreachable one at the cap.
    #[test]
    fn allocation_meets_the_target_with_the_least_realisations() {
        let dev = vec![
            vec![0.02, -0.05, 0.01],
            vec![-0.01, 0.06, -0.02],
            vec![0.03, 0.01, 0.02],
            vec![-0.04, -0.02, -0.01],
        ];
        let pilot: Vec<FigureSums> = (0..3)
            .map(|k| {
                let v: Vec<f64> = dev.iter().map(|d| d[k]).collect();
                let sd = (v.iter().map(|x| x * x).sum::<f64>() / 3.0).sqrt();
                sums(1.0, sd, 4)
            })
            .collect();
        let served: Vec<Served> = [(1.0, 0), (3.0, 1), (2.0, 2)]
            .iter()
            .map(|&(w, n)| Served {
                weight_s: w,
                corners: vec![(n, 1.0)],
            })
            .collect();
        let t = |target: f64| Targets {
            mean_flow: target,
            availability: 1.0,
            q_min: 0.0,
            flow_floor: 1e-9,
        };
        let inf = influence(&served, 6.0, &pilot, &t(0.002));
        let n = allocate(&inf, &dev, &pilot, &t(0.002), (4, 100_000));
        let nf: Vec<f64> = n.iter().map(|&v| f64::from(v)).collect();
        let e = errors(&inf, &dev, &nf).mean_flow;
        let aim = ALLOCATION_SHARE * 0.002;
        assert!(e <= aim, "{e} at {n:?}");
        let fewer: Vec<f64> = nf
            .iter()
            .map(|&v| if v > 4.0 { 0.95 * v } else { v })
            .collect();
        assert!(errors(&inf, &dev, &fewer).mean_flow > aim, "{n:?}");
        assert_eq!(
            allocate(&inf, &dev, &pilot, &t(0.5), (4, 100_000)),
            vec![4, 4, 4]
        );
        assert_eq!(
            allocate(&inf, &dev, &pilot, &t(1e-5), (4, 50)),
            vec![50, 50, 50]
        );
    }
}

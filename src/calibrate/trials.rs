//! Cheap trials of the inner searches whose parameter leaves the chamber states alone.
//!
//! A fit's inner search ([`super::fit`]) re-solves the linear coefficients at every trial
//! value. The flow-meter time constant changes only the flow channel's column, and the friction
//! shape only the two friction columns of the force channel (they depend on the velocity alone,
//! not on the chamber states). So, for a sweep of either, the chamber states and the training
//! statistics of everything else are computed once ([`FlowTrials::new`], [`ShapeTrials::new`]),
//! and a trial only adds the changing columns: for the shape, two columns per force sample
//! against the stored rest of its row, instead of every row of every channel.
//!
//! The flow trials are exact. The shape trials hold the chamber states of the sweep's start:
//! only the choice at the few samples whose state is ambiguous (next to a cavitation clamp
//! starting or ending, `fit::resolve_ambiguous`) could depend on the shape; the fit is solved
//! in full at the value found.

use super::campaign::Channel;
use super::linear::Context;
use super::linear::{
    accumulate_run, add_flow_sample, gain_position, solve, states_at, symmetrise, Inner, Problem,
    Stats, Status, CHUNK_SAMPLES,
};
use super::model::{
    first_order_lag, friction_peak, friction_sign, row_of_block, FrictionShape, Param, Split, NP,
};
use crate::error::Result;
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// Free coefficients of `status`, by index.
fn free_of(status: &[Status; NP]) -> Vec<usize> {
    (0..NP).filter(|&j| status[j] == Status::Free).collect()
}

/// Training totals (every fold, no hold-out) of one run's statistics of `channels`.
fn training_total(
    ctx: &Context,
    (status, base): Problem,
    free: &[usize],
    (k, st): (usize, &super::model::RunState),
    channels: &[Channel],
) -> Stats {
    let b = base.map(|b| b.run(k));
    let folds = accumulate_run(ctx, status, free, (&ctx.runs[k], st), b, channels);
    let mut s = Stats::new(free.len());
    for f in &folds {
        s.add(f, 1.0);
    }
    s
}

/// Sum `parts` in order onto `rest`, make it symmetric and return the chi^2 of its solution
/// (infinite if the QP fails).
fn chi2_of(free: &[usize], rest: &Stats, parts: &[Stats]) -> f64 {
    let mut s = rest.clone();
    for p in parts {
        s.add(p, 1.0);
    }
    symmetrise(&mut s);
    match solve(free, &s) {
        Ok(x) => s.chi2(&x),
        Err(_) => f64::INFINITY,
    }
}

/// Trials of the flow-meter time constant: the chamber states and delivered flow of the
/// sweep's start, and the training statistics of every channel but flow.
pub(crate) struct FlowTrials<'a> {
    ctx: &'a Context,
    status: &'a [Status; NP],
    free: Vec<usize>,
    rest: Stats,
    flow_true: Vec<Vec<f64>>,
}

impl<'a> FlowTrials<'a> {
    pub(crate) fn new(
        ctx: &'a Context,
        prob: Problem<'a>,
        theta_ref: &[f64; NP],
        inner: Inner,
    ) -> Result<Self> {
        let states = states_at(ctx, theta_ref, inner, None);
        let free = free_of(prob.0);
        let others: Vec<Channel> = ctx
            .present
            .iter()
            .copied()
            .filter(|c| *c != Channel::Flow)
            .collect();
        let parts: Vec<Stats> = states
            .par_iter()
            .enumerate()
            .map(|(k, st)| training_total(ctx, prob, &free, (k, st), &others))
            .collect();
        let mut rest = Stats::new(free.len());
        for p in &parts {
            rest.add(p, 1.0);
        }
        Ok(FlowTrials {
            ctx,
            status: prob.0,
            free,
            rest,
            flow_true: states.into_iter().map(|s| s.flow_true).collect(),
        })
    }

    /// Training chi^2 at time constant `tau_s`.
    pub(crate) fn chi2(&self, tau_s: f64) -> f64 {
        let ctx = self.ctx;
        let w = 1.0 / ctx.sigma[Channel::Flow.index()].powi(2);
        let gain = gain_position(&self.free);
        let parts: Vec<Stats> = (0..ctx.runs.len())
            .into_par_iter()
            .map(|k| {
                let run = &ctx.runs[k];
                let mut s = Stats::new(self.free.len());
                let Some(y) = &run.data.channels[Channel::Flow.index()] else {
                    return s;
                };
                let lagged = first_order_lag(&run.data.time_s, &self.flow_true[k], tau_s);
                for (i, &yi) in y.iter().enumerate() {
                    if run.near_reversal[i] || run.split[i] == Split::Holdout {
                        continue;
                    }
                    add_flow_sample(&mut s, (w, yi, lagged[i]), self.status, gain);
                }
                s
            })
            .collect();
        chi2_of(&self.free, &self.rest, &parts)
    }
}

/// The friction coefficients (running and Stribeck), whose force columns depend on the shape.
const FRICTION: [Param; 2] = [Param::Friction, Param::Stribeck];

/// Trials of the friction shape: the training statistics of every channel with the friction
/// columns of the force channel left out, and per force sample its weight, target, velocity
/// and the rest of its row (the free coefficients other than friction).
pub(crate) struct ShapeTrials {
    free: Vec<usize>,
    rest: Stats,
    /// Positions in `free` of the free coefficients other than friction.
    others: Vec<usize>,
    /// Per friction coefficient: its position in `free`, or its fixed value.
    friction: [std::result::Result<usize, f64>; 2],
    /// Per run: [w, target, v, row at `others`...] per training force sample.
    samples: Vec<Vec<f64>>,
    /// The friction law's two factors at every sample, kept for the velocity that set them.
    factors: Mutex<Factors>,
}

/// The factors of the friction columns ([`friction_sign`], [`friction_peak`]) per run and
/// training force sample, with the regularisation and Stribeck velocity each was computed at:
/// a search of one velocity re-evaluates that factor only (the sign's tanh is most of a
/// trial's cost while the Stribeck velocity is searched). They are computed and used outside
/// the lock (trials may run at the same time, e.g. a curvature's two sides).
#[derive(Default)]
struct Factors {
    sign: Option<(u64, Arc<Vec<Vec<f64>>>)>,
    peak: Option<(u64, Arc<Vec<Vec<f64>>>)>,
}

/// One factor of [`Factors`] per run and training force sample.
type Factor = Arc<Vec<Vec<f64>>>;

impl ShapeTrials {
    /// The factors at `shape` (computed where the velocity changed).
    fn factors_at(&self, shape: FrictionShape, stride: usize) -> (Factor, Factor) {
        let eval = |f: &(dyn Fn(f64) -> f64 + Sync)| -> Factor {
            Arc::new(
                self.samples
                    .par_iter()
                    .map(|s| s.chunks_exact(stride).map(|c| f(c[2])).collect())
                    .collect(),
            )
        };
        let lock = || self.factors.lock().unwrap_or_else(|e| e.into_inner());
        let vr = shape.regularisation_velocity_m_s.to_bits();
        let vs = shape.stribeck_velocity_m_s.to_bits();
        let hit = |c: &Option<(u64, Factor)>, key: u64| {
            c.as_ref()
                .filter(|(k, _)| *k == key)
                .map(|(_, f)| f.clone())
        };
        let (sign, peak) = {
            let f = lock();
            (hit(&f.sign, vr), hit(&f.peak, vs))
        };
        let sign = sign.unwrap_or_else(|| {
            let v = eval(&|v| friction_sign(shape, v));
            lock().sign = Some((vr, v.clone()));
            v
        });
        let peak = peak.unwrap_or_else(|| {
            let v = eval(&|v| friction_peak(shape, v));
            lock().peak = Some((vs, v.clone()));
            v
        });
        (sign, peak)
    }
}

impl ShapeTrials {
    pub(crate) fn new(
        ctx: &Context,
        prob: Problem,
        theta_ref: &[f64; NP],
        inner: Inner,
    ) -> Result<Self> {
        let states = states_at(ctx, theta_ref, inner, None);
        let status = prob.0;
        let free = free_of(status);
        let pos = |p: Param| free.iter().position(|&j| j == p.index());
        let others: Vec<usize> = (0..free.len())
            .filter(|&a| !FRICTION.iter().any(|p| p.index() == free[a]))
            .collect();
        let friction = FRICTION.map(|p| match status[p.index()] {
            Status::Free => Ok(pos(p).unwrap_or(0)),
            Status::Fixed(v) => Err(v),
        });
        let channels: Vec<Channel> = ctx
            .present
            .iter()
            .copied()
            .filter(|c| *c != Channel::Force)
            .collect();
        let parts: Vec<(Stats, Vec<f64>)> = states
            .par_iter()
            .enumerate()
            .map(|(k, st)| {
                let mut s = training_total(ctx, prob, &free, (k, st), &channels);
                let samples = force_rest(ctx, (status, &free, &others), (k, st), &mut s);
                (s, samples)
            })
            .collect();
        let mut rest = Stats::new(free.len());
        let mut samples = Vec::with_capacity(parts.len());
        for (s, v) in parts {
            rest.add(&s, 1.0);
            samples.push(v);
        }
        Ok(ShapeTrials {
            free,
            rest,
            others,
            friction,
            samples,
            factors: Mutex::default(),
        })
    }

    /// Training chi^2 at friction shape `shape`.
    pub(crate) fn chi2(&self, shape: FrictionShape) -> f64 {
        let m = self.free.len();
        let stride = 3 + self.others.len();
        // Fixed chunks of each run's samples (one per run for runs up to CHUNK_SAMPLES),
        // summed in order: the same result for any thread count.
        let chunks: Vec<&[f64]> = self
            .samples
            .iter()
            .flat_map(|s| s.chunks(CHUNK_SAMPLES * stride))
            .collect();
        let (sign, peak) = self.factors_at(shape, stride);
        let sign = sign.iter().flat_map(|s| s.chunks(CHUNK_SAMPLES));
        let peak = peak.iter().flat_map(|s| s.chunks(CHUNK_SAMPLES));
        let chunks: Vec<(&[f64], &[f64], &[f64])> = chunks
            .into_iter()
            .zip(sign.zip(peak))
            .map(|(c, (s, p))| (c, s, p))
            .collect();
        let layout = TrialLayout::of(&self.others, &self.friction);
        let parts: Vec<Stats> = chunks
            .par_iter()
            .map(|&(samples, sign, peak)| layout.sums(m, (samples, stride), (sign, peak)))
            .collect();
        chi2_of(&self.free, &self.rest, &parts)
    }
}

/// Where a friction-shape trial's sums go ([`ShapeTrials::chi2`]): the positions among the
/// free coefficients of the other coefficients and of the free friction coefficients (with
/// which factor of the law each takes), and the fixed friction coefficients' values.
struct TrialLayout<'a> {
    others: &'a [usize],
    /// (position in `free`, index of its column in [sign, peak x sign]).
    free_friction: Vec<(usize, usize)>,
    /// (fixed value, index of its column).
    fixed_friction: Vec<(f64, usize)>,
}

impl<'a> TrialLayout<'a> {
    fn of(others: &'a [usize], friction: &[std::result::Result<usize, f64>; 2]) -> Self {
        let mut free_friction = Vec::new();
        let mut fixed_friction = Vec::new();
        for (g, f) in friction.iter().enumerate() {
            match *f {
                Ok(pc) => free_friction.push((pc, g)),
                Err(value) => fixed_friction.push((value, g)),
            }
        }
        TrialLayout {
            others,
            free_friction,
            fixed_friction,
        }
    }

    /// The change of the statistics (over `m` free coefficients) when the friction columns at
    /// the factors `(sign, peak)` join the stored samples ([w, target, v, row at `others`...],
    /// `stride` values each). Each sum has its own accumulator, added in sample order: the
    /// same products and sums as adding every sample's terms to the statistics in turn.
    fn sums(
        &self,
        m: usize,
        (samples, stride): (&[f64], usize),
        (sign, peak): (&[f64], &[f64]),
    ) -> Stats {
        // The usual layout (both friction coefficients free, a few other coefficients) with
        // its accumulators in registers: the same sums (see `sums_both_free`).
        if let ([(p0, 0), (p1, 1)], []) = (&self.free_friction[..], &self.fixed_friction[..]) {
            let job = (m, (*p0, *p1), (samples, stride), (sign, peak));
            macro_rules! fixed {
                ($($n:literal)*) => {
                    match self.others.len() {
                        $($n => return self.sums_both_free::<$n>(job),)*
                        _ => {}
                    }
                };
            }
            fixed!(0 1 2 3 4 5 6 7 8 9 10);
        }
        self.sums_any(m, (samples, stride), (sign, peak))
    }

    /// [`Self::sums`] with both friction coefficients free (at positions `(p0, p1)` of the free
    /// coefficients, taking the sign and the peak x sign) and `NO` other coefficients: each
    /// accumulator takes the same terms in the same order as [`Self::sums_any`]'s (so the
    /// same bits), held in fixed-size arrays.
    fn sums_both_free<const NO: usize>(
        &self,
        (m, (p0, p1), (samples, stride), (sign, peak)): SumsJob,
    ) -> Stats {
        // With no friction coefficient fixed the target is unchanged: the changes of y'Wy and
        // of the other coefficients' X'Wy are zeros (left out; the statistics start at 0).
        let mut xtx_of = [[0.0; 2]; NO];
        let mut xty_f = [0.0; 2];
        let mut xtx_ff = [[0.0; 2]; 2];
        let pos = [p0, p1];
        let rows = samples.chunks_exact(stride).zip(sign.iter().zip(peak));
        for (c, (&sgn, &pk)) in rows {
            let (w, t) = (c[0], c[1]);
            let g = [sgn, pk * sgn];
            let x: &[f64; NO] = c[3..3 + NO].try_into().expect("stride");
            for q in 0..NO {
                let wx = w * x[q];
                xtx_of[q][0] += wx * g[0];
                xtx_of[q][1] += wx * g[1];
            }
            for k in 0..2 {
                xty_f[k] += w * g[k] * t;
                for l in 0..2 {
                    if pos[l] >= pos[k] {
                        xtx_ff[k][l] += w * g[k] * g[l];
                    }
                }
            }
        }
        let mut d = Stats::new(m);
        for (q, &a) in self.others.iter().enumerate() {
            for (k, &pc) in pos.iter().enumerate() {
                d.xtx[a.min(pc)][a.max(pc)] += xtx_of[q][k];
            }
        }
        for (k, &pc) in pos.iter().enumerate() {
            d.xty[pc] += xty_f[k];
            for (l, &pd) in pos.iter().enumerate() {
                if pd >= pc {
                    d.xtx[pc][pd] += xtx_ff[k][l];
                }
            }
        }
        d
    }

    /// [`Self::sums`] for any layout.
    fn sums_any(
        &self,
        m: usize,
        (samples, stride): (&[f64], usize),
        (sign, peak): (&[f64], &[f64]),
    ) -> Stats {
        let no = self.others.len();
        let mut yty = 0.0;
        let mut xty_o = [0.0; NP];
        let mut xtx_of = [[0.0; 2]; NP];
        let mut xty_f = [0.0; 2];
        let mut xtx_ff = [[0.0; 2]; 2];
        let rows = samples.chunks_exact(stride).zip(sign.iter().zip(peak));
        for (c, (&sgn, &pk)) in rows {
            let (w, t) = (c[0], c[1]);
            // friction_columns(shape, v), its two factors kept between trials.
            let g = [sgn, pk * sgn];
            let mut tp = t;
            for &(value, gi) in &self.fixed_friction {
                tp -= value * g[gi];
            }
            yty += w * (tp * tp - t * t);
            for (q, &x) in c[3..3 + no].iter().enumerate() {
                let wx = w * x;
                xty_o[q] += wx * (tp - t);
                for (k, &(_, gi)) in self.free_friction.iter().enumerate() {
                    xtx_of[q][k] += wx * g[gi];
                }
            }
            for (k, &(pc, gk)) in self.free_friction.iter().enumerate() {
                xty_f[k] += w * g[gk] * tp;
                for (l, &(pd, gl)) in self.free_friction.iter().enumerate() {
                    if pd >= pc {
                        xtx_ff[k][l] += w * g[gk] * g[gl];
                    }
                }
            }
        }
        let mut d = Stats::new(m);
        d.yty += yty;
        for (q, &a) in self.others.iter().enumerate() {
            d.xty[a] += xty_o[q];
            for (k, &(pc, _)) in self.free_friction.iter().enumerate() {
                d.xtx[a.min(pc)][a.max(pc)] += xtx_of[q][k];
            }
        }
        for (k, &(pc, _)) in self.free_friction.iter().enumerate() {
            d.xty[pc] += xty_f[k];
            for (l, &(pd, _)) in self.free_friction.iter().enumerate() {
                if pd >= pc {
                    d.xtx[pc][pd] += xtx_ff[k][l];
                }
            }
        }
        d
    }
}

/// What [`TrialLayout::sums_both_free`] sums: the number of free coefficients, the positions
/// of the two friction coefficients among them, the samples and their stride, the factors.
type SumsJob<'a> = (
    usize,
    (usize, usize),
    (&'a [f64], usize),
    (&'a [f64], &'a [f64]),
);

/// Add run `k`'s training force samples to `s` with their friction columns left out, and
/// return them as [w, target, v, row at `others`...] for [`ShapeTrials::chi2`].
fn force_rest(
    ctx: &Context,
    (status, free, others): (&[Status; NP], &[usize], &[usize]),
    (k, st): (usize, &super::model::RunState),
    s: &mut Stats,
) -> Vec<f64> {
    let run = &ctx.runs[k];
    let Some(y) = &run.data.channels[Channel::Force.index()] else {
        return Vec::new();
    };
    let w = 1.0 / ctx.sigma[Channel::Force.index()].powi(2);
    let used: [bool; NP] = std::array::from_fn(|j| {
        status[j] != Status::Fixed(0.0) && !FRICTION.iter().any(|p| p.index() == j)
    });
    let mut out = Vec::with_capacity(y.len() * (3 + others.len()));
    for (i, &yi) in y.iter().enumerate() {
        if run.near_reversal[i] || run.split[i] == Split::Holdout {
            continue;
        }
        let (mut known, r) = row_of_block(run, st, (Channel::Force, i), &used);
        for j in 0..NP {
            if let (Status::Fixed(v), true) = (status[j], used[j]) {
                known += r[j] * v;
            }
        }
        let t = yi - known;
        s.n += 1;
        s.yty += w * t * t;
        out.extend([w, t, run.velocity_m_s[i]]);
        for (q, &a) in others.iter().enumerate() {
            let xa = r[free[a]];
            out.push(xa);
            s.xty[a] += w * xa * t;
            for &b in &others[q..] {
                s.xtx[a][b] += w * xa * r[free[b]];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The change of the statistics term by term, sample after sample (what
    /// [`TrialLayout::sums`] replaces): the reference for its bits.
    fn direct(
        m: usize,
        (others, friction): (&[usize], &[std::result::Result<usize, f64>; 2]),
        (samples, stride): (&[f64], usize),
        (sign, peak): (&[f64], &[f64]),
    ) -> Stats {
        let mut d = Stats::new(m);
        let rows = samples.chunks_exact(stride).zip(sign.iter().zip(peak));
        for (c, (&sgn, &pk)) in rows {
            let (w, t) = (c[0], c[1]);
            let g = [sgn, pk * sgn];
            let mut tp = t;
            for (f, gf) in friction.iter().zip(g) {
                if let Err(value) = f {
                    tp -= value * gf;
                }
            }
            d.yty += w * (tp * tp - t * t);
            for (q, &a) in others.iter().enumerate() {
                let wx = w * c[3 + q];
                d.xty[a] += wx * (tp - t);
                for (f, gf) in friction.iter().zip(g) {
                    if let Ok(pc) = *f {
                        d.xtx[a.min(pc)][a.max(pc)] += wx * gf;
                    }
                }
            }
            for (f, gf) in friction.iter().zip(g) {
                let Ok(pc) = *f else { continue };
                d.xty[pc] += w * gf * tp;
                for (h, gh) in friction.iter().zip(g) {
                    if let Ok(pd) = *h {
                        if pd >= pc {
                            d.xtx[pc][pd] += w * gf * gh;
                        }
                    }
                }
            }
        }
        d
    }

    fn bits(s: &Stats) -> (Vec<u64>, Vec<u64>, u64) {
        let xtx = s.xtx.iter().flatten().map(|v| v.to_bits()).collect();
        (
            xtx,
            s.xty.iter().map(|v| v.to_bits()).collect(),
            s.yty.to_bits(),
        )
    }

    #[test]
    fn trial_sums_are_the_term_by_term_sums_bit_for_bit() {
        // A fixed pseudo-random sequence of samples of widely different sizes.
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        // Layouts of 0 to 11 other coefficients: the fixed-size sums (up to 10) and the
        // general ones, with both friction coefficients free, one or none.
        for others in [
            vec![],
            vec![0usize],
            vec![0, 2, 3, 5],
            (0..11).collect::<Vec<usize>>(),
        ] {
            let m = 2 + others.iter().max().map_or(0, |&a| a + 1);
            let (fa, fb) = (m - 2, m - 1);
            let stride = 3 + others.len();
            let n = 2000;
            let mut samples = Vec::with_capacity(n * stride);
            let (mut sign, mut peak) = (Vec::new(), Vec::new());
            for _ in 0..n {
                samples.push(1.0 + next().abs() * 1e3);
                samples.push(next() * 40.0);
                samples.push(next() * 0.3);
                for _ in &others {
                    samples.push(next() * 10f64.powi((next() * 4.0) as i32));
                }
                sign.push(next());
                peak.push(next().abs());
            }
            for friction in [
                [Ok(fa), Ok(fb)],
                [Ok(fb), Ok(fa)],
                [Ok(fb), Err(0.7)],
                [Err(35.0), Ok(fa)],
                [Err(2.0), Err(0.1)],
            ] {
                let layout = TrialLayout::of(&others, &friction);
                let got = layout.sums(m, (&samples, stride), (&sign, &peak));
                let want = direct(m, (&others, &friction), (&samples, stride), (&sign, &peak));
                assert_eq!(bits(&got), bits(&want), "{others:?}, friction {friction:?}");
                assert_eq!(got.n, want.n);
            }
        }
    }
}

//! The linear layer of a fit: the context every fit shares (prepared runs, noise floors,
//! fixed coefficients), the coefficients' status, the weighted least-squares sufficient
//! statistics of the training folds, and the bounded linear solve at given
//! inner nonlinear parameters ([`linear`]). The fit ([`super::fit`]) and the cheap inner trials
//! ([`super::trials`]) are built on it.

use super::campaign::{Campaign, Channel, RunData};
use super::clamp_blocks::ClampBlocks;
use super::floor::flat_floor_pa;
use super::free_rows::attach_free_rows;
use super::library::LibraryEffect;
use super::model::{
    clamp_blocks_for, prepare, row_at, row_of, row_of_block, run_state, run_state_with,
    FrictionShape, HoseLaw, Param, PreparedRun, RunState, Split, FOLDS, NCH, NP,
};
use super::qp::solve_bounded_ls;
use super::stats::{noise_sigma, rms};
use crate::error::Result;
use crate::pump::{Cavitation, FluidParams, PumpParams};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// Smallest noise floor as a share of a channel's RMS. Noise-free (computed) data would
/// otherwise get a floor at the print precision of the CSV (~1e-10 relative), so that model
/// round-off counted as structure and nil effects were accepted; every real sensor is far
/// noisier than 1e-6 of its signal.
pub const NOISE_FLOOR_SHARE: f64 = 1e-6;

/// Everything the fits share: the prepared runs, noise floors and the fixed coefficients.
#[derive(Debug, Clone)]
pub struct Context {
    pub base: PumpParams,
    pub fluid: FluidParams,
    pub runs: Vec<PreparedRun>,
    /// Channels present in at least one run.
    pub present: Vec<Channel>,
    /// Noise floor per channel (pooled over runs) [SI].
    pub sigma: [f64; NCH],
    /// Smallest noise floor per channel: [`NOISE_FLOOR_SHARE`] of the channel's RMS.
    pub sigma_floor: [f64; NCH],
    /// Coefficients held fixed by the campaign (given keys and known effects).
    pub fixed: [Option<f64>; NP],
    /// Known cavitation (held fixed), with what the inlet hose sensor reads during its
    /// clamps ([`HoseLaw`]; the pump's law for a campaign's known cavitation, the full fit's
    /// for the run-to-run refits).
    pub known_cavitation: Option<Cavitation>,
    pub known_hose: HoseLaw,
    /// The flat level the chamber pressure channels share across runs, a candidate of the
    /// release pressure's search ([`super::floor::flat_floor_pa`]) [Pa, absolute].
    pub flat_floor_pa: Option<f64>,
    /// Friction shape held fixed (the run-to-run refits hold the full fit's): not searched.
    pub held_shape: Option<FrictionShape>,
    /// Library effects given in the campaign's `[effects]` (not candidates).
    pub known: Vec<LibraryEffect>,
    /// The base statistics with every column, kept between the fits of this context
    /// ([`shared_free_stats`]); `None` for a context fitted once (a run-to-run refit's). A
    /// context whose data or known effects change takes a new one ([`Context::fresh_cache`]).
    pub(crate) base_cache: Option<Arc<BaseCache>>,
}

/// When no run is long enough to hold out a cycle of its own (all have fewer than two whole
/// cycles), hold out whole runs instead: every third run from the third (the second of two),
/// so that the held-out error is still measured on data the fit never saw.
fn hold_out_whole_runs_if_needed(runs: &mut [PreparedRun]) {
    let any_holdout = runs.iter().any(|r| r.split.contains(&Split::Holdout));
    if any_holdout || runs.len() < 2 {
        return;
    }
    let n = runs.len();
    let held = |i: usize| if n == 2 { i == 1 } else { i % 3 == 2 };
    for (i, r) in runs.iter_mut().enumerate() {
        if held(i) {
            r.split.iter_mut().for_each(|s| *s = Split::Holdout);
        }
    }
}

impl Context {
    pub fn new(c: &Campaign) -> Self {
        Self::with_runs(c, c.runs.clone())
    }

    /// [`Context::new`] with the campaign's runs given by value (they are not copied: the
    /// calibration moves them out of the campaign).
    pub fn with_runs(c: &Campaign, runs: Vec<RunData>) -> Self {
        let mut runs: Vec<PreparedRun> =
            runs.into_par_iter().map(|r| prepare(r, &c.fluid)).collect();
        hold_out_whole_runs_if_needed(&mut runs);
        attach_free_rows(&mut runs, &c.params, &c.fluid);
        let present: Vec<Channel> = Channel::ALL
            .into_iter()
            .filter(|ch| runs.iter().any(|r| r.data.channels[ch.index()].is_some()))
            .collect();
        let mut sigma = [0.0; NCH];
        let mut floor = [0.0; NCH];
        // Each run's floor and RMS in parallel, pooled in run order below.
        let per_run: Vec<Vec<Option<(f64, usize, f64)>>> = present
            .par_iter()
            .map(|ch| {
                runs.par_iter()
                    .map(|r| {
                        let y = r.data.channels[ch.index()].as_ref()?;
                        Some((noise_sigma(y), y.len(), rms(y)))
                    })
                    .collect()
            })
            .collect();
        for (ch, per_run) in present.iter().zip(per_run) {
            let (mut num, mut den, mut scale) = (0.0, 0.0, 0.0f64);
            for (s, len, r) in per_run.into_iter().flatten() {
                num += s * s * len as f64;
                den += len as f64;
                scale = scale.max(r);
            }
            // Floor for noise-free data (see NOISE_FLOOR_SHARE).
            floor[ch.index()] = (NOISE_FLOOR_SHARE * scale).max(1e-300);
            sigma[ch.index()] = (num / den).sqrt().max(floor[ch.index()]);
        }
        let flat_floor_pa = flat_floor_pa(&runs, &sigma, c.fluid.atmospheric_pressure_pa);
        let mut fixed = [None; NP];
        fixed[Param::Damping.index()] = c.fixed_damping_n_s_m;
        fixed[Param::InvC2.index()] = c.fixed_orifice_coefficient.map(|v| 1.0 / (v * v));
        let mut known = Vec::new();
        let e = &c.known_effects;
        for effect in LibraryEffect::ALL {
            if let Some(given) = (effect.spec().known)(e) {
                for (p, v) in given {
                    fixed[p.index()] = Some(v);
                }
                known.push(effect);
            }
        }
        Context {
            base: c.params.clone(),
            fluid: c.fluid.clone(),
            runs,
            present,
            sigma,
            sigma_floor: floor,
            fixed,
            known_cavitation: e.cavitation,
            known_hose: HoseLaw::default(),
            flat_floor_pa,
            held_shape: None,
            known,
            base_cache: Some(Arc::default()),
        }
    }

    /// This context with an empty cache of base statistics: for a copy whose channels or
    /// known effects were changed (the cached sums are of the data they were made from).
    pub(crate) fn fresh_cache(mut self) -> Context {
        self.base_cache = self.base_cache.map(|_| Arc::default());
        self
    }

    /// This context with run `r` alone (the other runs are not copied).
    pub fn for_run(&self, r: usize) -> Context {
        Context {
            base: self.base.clone(),
            fluid: self.fluid.clone(),
            runs: vec![self.runs[r].clone()],
            present: self.present.clone(),
            sigma: self.sigma,
            sigma_floor: self.sigma_floor,
            fixed: self.fixed,
            known_cavitation: self.known_cavitation,
            known_hose: self.known_hose,
            flat_floor_pa: self.flat_floor_pa,
            held_shape: self.held_shape,
            known: self.known.clone(),
            base_cache: None,
        }
    }

    /// Whether any pressure channel is present.
    pub fn has_pressures(&self) -> bool {
        self.present.iter().any(|c| c.is_pressure())
    }
}

/// Status of a linear coefficient in a model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Status {
    Free,
    Fixed(f64),
}

/// The coefficients' status for the baseline plus `effects`.
pub fn status_for(ctx: &Context, effects: &[LibraryEffect]) -> [Status; NP] {
    let mut st = [Status::Fixed(0.0); NP];
    st[Param::FlowGain.index()] = Status::Fixed(1.0);
    st[Param::Damping.index()] = Status::Free;
    st[Param::InvC2.index()] = Status::Free;
    for e in effects {
        for p in e.params(&ctx.present) {
            st[p.index()] = Status::Free;
        }
    }
    for (j, f) in ctx.fixed.iter().enumerate() {
        if let Some(v) = f {
            st[j] = Status::Fixed(*v);
        }
    }
    st
}

/// Sufficient statistics of a weighted LS problem over the free coefficients.
#[derive(Debug, Clone)]
pub struct Stats {
    pub xtx: Vec<Vec<f64>>,
    pub xty: Vec<f64>,
    pub yty: f64,
    pub n: usize,
}

impl Stats {
    pub(crate) fn new(m: usize) -> Self {
        Stats {
            xtx: vec![vec![0.0; m]; m],
            xty: vec![0.0; m],
            yty: 0.0,
            n: 0,
        }
    }

    pub(crate) fn add(&mut self, o: &Stats, sign: f64) {
        for (a, b) in self.xtx.iter_mut().zip(&o.xtx) {
            for (x, y) in a.iter_mut().zip(b) {
                *x += sign * y;
            }
        }
        for (x, y) in self.xty.iter_mut().zip(&o.xty) {
            *x += sign * y;
        }
        self.yty += sign * o.yty;
        self.n = (self.n as i64 + sign as i64 * o.n as i64) as usize;
    }

    /// chi^2 of coefficients `x` on these samples.
    pub fn chi2(&self, x: &[f64]) -> f64 {
        let m = x.len();
        let mut v = self.yty;
        for i in 0..m {
            v -= 2.0 * x[i] * self.xty[i];
            for j in 0..m {
                v += x[i] * self.xtx[i][j] * x[j];
            }
        }
        v.max(0.0)
    }
}

pub(crate) fn full_theta(status: &[Status; NP], free: &[usize], x: &[f64]) -> [f64; NP] {
    let mut t = [0.0; NP];
    for j in 0..NP {
        if let Status::Fixed(v) = status[j] {
            t[j] = v;
        }
    }
    for (c, &j) in free.iter().enumerate() {
        t[j] = x[c];
    }
    t
}

/// Per-fold training statistics of one run (upper triangle of X'WX). The held-out samples are
/// in no fit's statistics: the hold-out is judged on the predictions ([`super::heldout`]).
pub(crate) type RunStats = Vec<Stats>;

/// Add (sign +1) or remove (-1) one sample of one channel to the statistics.
#[inline]
pub(crate) fn add_sample(
    s: &mut Stats,
    sign: f64,
    w: f64,
    y: f64,
    (mut known, r): (f64, [f64; NP]),
    status: &[Status; NP],
    free: &[usize],
) {
    for j in 0..NP {
        if let Status::Fixed(v) = status[j] {
            known += r[j] * v;
        }
    }
    let target = y - known;
    let w = sign * w;
    s.n = (s.n as i64 + sign as i64) as usize;
    s.yty += w * target * target;
    // The free columns gathered once; w x_a formed once per row of X'WX (the same products
    // and sums as term by term: (w x_a) x_b is how w * x_a * x_b associates).
    let m = free.len();
    let mut x = [0.0; NP];
    for (xb, &jb) in x.iter_mut().zip(free) {
        *xb = r[jb];
    }
    for (a, row) in s.xtx.iter_mut().enumerate().take(m) {
        let xa = x[a];
        if xa == 0.0 {
            continue;
        }
        let wx = w * xa;
        s.xty[a] += wx * target;
        for (v, &xb) in row[a..m].iter_mut().zip(&x[a..m]) {
            *v += wx * xb;
        }
    }
}

/// [`add_sample`] (sign +1) of a flow sample whose lagged delivered flow is `lagged`
/// ([`super::model::flow_row`]): the row has it in the flow-meter gain's column alone (`gain`, its position
/// among the free coefficients when free), so only that entry of X'WX and X'Wy changes; the
/// other terms of [`add_sample`] add exact zeros, which change nothing.
#[inline]
pub(crate) fn add_flow_sample(
    s: &mut Stats,
    (w, y, lagged): (f64, f64, f64),
    status: &[Status; NP],
    gain: Option<usize>,
) {
    // The known part of [`add_sample`] for the row of [`super::model::flow_row`]: its only nonzero column is
    // the gain's, so the sum over the fixed coefficients is 0.0 + lagged x the fixed gain (the
    // other terms add zeros, which change nothing).
    let known = match status[Param::FlowGain.index()] {
        Status::Fixed(v) => 0.0 + lagged * v,
        Status::Free => 0.0,
    };
    let target = y - known;
    s.n += 1;
    s.yty += w * target * target;
    if let Some(a) = gain {
        if lagged != 0.0 {
            let wx = w * lagged;
            s.xty[a] += wx * target;
            s.xtx[a][a] += wx * lagged;
        }
    }
}

/// The position of the flow-meter gain among the free coefficients `free`, when free.
pub(crate) fn gain_position(free: &[usize]) -> Option<usize> {
    free.iter().position(|&j| j == Param::FlowGain.index())
}

/// Statistics of one run. Without `base`, every channel present. With `base` (the run's
/// statistics of the channels other than flow with no chamber clamped, [`free_stats`]), only the
/// clamped samples are changed from it and the flow channel is added: sufficient statistics
/// reused across the inner searches instead of re-accumulating every sample.
///
/// A run longer than [`CHUNK_SAMPLES`] is summed in fixed chunks in parallel, added in chunk
/// order (the same result for any thread count; a shorter run is one chunk).
pub(crate) fn accumulate_run(
    ctx: &Context,
    status: &[Status; NP],
    free: &[usize],
    (run, st): (&PreparedRun, &RunState),
    base: Option<(&RunStats, &[Channel])>,
    channels: &[Channel],
) -> RunStats {
    let m = free.len();
    let n = run.data.time_s.len();
    let start = |first: bool| match base {
        Some((b, _)) if first => b.clone(),
        _ => vec![Stats::new(m); FOLDS],
    };
    let in_base = base.map(|(_, c)| c);
    let chunk = |c: usize| {
        let range = c * CHUNK_SAMPLES..n.min((c + 1) * CHUNK_SAMPLES);
        let job = (status, free, in_base, channels);
        accumulate_range(ctx, job, (run, st), range, start(c == 0))
    };
    let chunks = n.div_ceil(CHUNK_SAMPLES).max(1);
    if chunks == 1 {
        return chunk(0);
    }
    let parts: Vec<RunStats> = (0..chunks).into_par_iter().map(chunk).collect();
    let mut parts = parts.into_iter();
    let mut total = parts.next().unwrap_or_else(|| start(true));
    for p in &mut parts {
        add_run_stats(&mut total, &p);
    }
    total
}

/// Add the statistics `other` to `total`, fold by fold.
fn add_run_stats(total: &mut RunStats, other: &RunStats) {
    for (a, b) in total.iter_mut().zip(other) {
        a.add(b, 1.0);
    }
}

/// Samples per chunk of a run's statistics ([`accumulate_run`]).
pub(crate) const CHUNK_SAMPLES: usize = 1 << 15;

/// What [`accumulate_range`] sums: the coefficients' status, the free ones, the channels held
/// in the base statistics (changed only where a chamber is clamped), the channels.
type RangeJob<'a> = (
    &'a [Status; NP],
    &'a [usize],
    Option<&'a [Channel]>,
    &'a [Channel],
);

/// [`accumulate_run`] on the training samples of `range`, added to `folds`.
fn accumulate_range(
    ctx: &Context,
    (status, free, in_base, channels): RangeJob,
    (run, st): (&PreparedRun, &RunState),
    range: std::ops::Range<usize>,
    mut folds: RunStats,
) -> RunStats {
    // Columns of coefficients fixed at 0 are not needed.
    let used: [bool; NP] = std::array::from_fn(|j| status[j] != Status::Fixed(0.0));
    let gain = gain_position(free);
    // The training samples whose state differs from no chamber clamped, found once: the only
    // ones a channel held in the base changes (in sample order, as a full pass adds them).
    let changed: Vec<(usize, usize)> = match in_base {
        Some(_) => range
            .clone()
            .filter(|&i| st.any_clamped(i) && !run.near_reversal[i])
            .filter_map(|i| match run.split[i] {
                Split::Train(f) => Some((i, f)),
                Split::Holdout => None,
            })
            .collect(),
        None => Vec::new(),
    };
    for ch in channels {
        let Some(y) = &run.data.channels[ch.index()] else {
            continue;
        };
        let w = 1.0 / ctx.sigma[ch.index()].powi(2);
        if in_base.is_some_and(|in_base| in_base.contains(ch)) {
            for &(i, f) in &changed {
                let unclamped = row_of(run, st, (*ch, i, [false, false]), &used);
                add_sample(&mut folds[f], -1.0, w, y[i], unclamped, status, free);
                let r = row_of_block(run, st, (*ch, i), &used);
                add_sample(&mut folds[f], 1.0, w, y[i], r, status, free);
            }
            continue;
        }
        for (i, &yi) in y.iter().enumerate().take(range.end).skip(range.start) {
            if run.near_reversal[i] {
                continue;
            }
            let Split::Train(f) = run.split[i] else {
                continue;
            };
            let s = &mut folds[f];
            // A block shared between clamp states takes the share-weighted row (below).
            if *ch == Channel::Flow && !st.shares.get(i).is_some_and(Option::is_some) {
                add_flow_sample(s, (w, yi, st.flow_lagged[i]), status, gain);
                continue;
            }
            let r = row_of_block(run, st, (*ch, i), &used);
            add_sample(s, 1.0, w, yi, r, status, free);
        }
    }
    folds
}

/// Per-run statistics with no chamber clamped of the channels that do not depend on the inner
/// parameters being searched (all but flow, and but force when the friction shape is searched):
/// the `base` of [`accumulate_run`].
#[derive(Debug)]
pub(crate) struct Base {
    stats: Vec<RunStats>,
    channels: Vec<Channel>,
}

/// `shape`: the friction shape the force rows are taken at, `None` when it is searched (the
/// force channel is then left out).
pub(crate) fn free_stats(
    ctx: &Context,
    status: &[Status; NP],
    shape: Option<FrictionShape>,
) -> Base {
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    let channels: Vec<Channel> = ctx
        .present
        .iter()
        .copied()
        .filter(|ch| *ch != Channel::Flow && !(shape.is_none() && *ch == Channel::Force))
        .collect();
    let stats = ctx
        .runs
        .par_iter()
        .map(|r| {
            let none = (None, shape.unwrap_or_default());
            let st = run_state(r, &ctx.base, &ctx.fluid, &[0.0; NP], none, None);
            accumulate_run(ctx, status, &free, (r, &st), None, &channels)
        })
        .collect();
    Base { stats, channels }
}

/// [`free_stats`] through the context's cache ([`Context::base_cache`]): the statistics with
/// every column (every coefficient free, none fixed) are accumulated once per friction shape
/// and noise floors, and a fit's are their rows and columns of its free coefficients. The
/// same sums in the same order: a sample's products of two free columns, its target and
/// weight do not depend on which other columns are free, so the result is bit for bit
/// [`free_stats`]'s. That holds while every fixed coefficient is 0 in these channels (the
/// flow-meter gain's column is 0 outside the flow channel): otherwise [`free_stats`] is
/// called.
pub(crate) fn shared_free_stats(
    ctx: &Context,
    status: &[Status; NP],
    shape: Option<FrictionShape>,
) -> Base {
    let exact = (0..NP).all(|j| match status[j] {
        Status::Free => true,
        Status::Fixed(v) => v == 0.0 || j == Param::FlowGain.index(),
    });
    let Some(cache) = ctx.base_cache.as_deref().filter(|_| exact) else {
        return free_stats(ctx, status, shape);
    };
    let key = base_key(ctx, shape);
    let found = cache.find(&key);
    let full = found.unwrap_or_else(|| {
        let full = Arc::new(free_stats(ctx, &[Status::Free; NP], shape));
        cache.insert(key, full.clone());
        full
    });
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    Base {
        stats: full.stats.iter().map(|r| subset(r, &free)).collect(),
        channels: full.channels.clone(),
    }
}

/// What the base statistics of a context depend on besides its runs: the friction shape
/// (bits), the noise floors (bits) and the channels present.
type BaseKey = (Option<[u64; 2]>, [u64; NCH], Vec<Channel>);

fn base_key(ctx: &Context, shape: Option<FrictionShape>) -> BaseKey {
    (
        shape.map(|s| {
            [
                s.stribeck_velocity_m_s.to_bits(),
                s.regularisation_velocity_m_s.to_bits(),
            ]
        }),
        ctx.sigma.map(f64::to_bits),
        ctx.present.clone(),
    )
}

/// Most base statistics a context keeps (the oldest is dropped first).
const BASE_CACHE_ENTRIES: usize = 8;

/// The full-column base statistics of a context by [`BaseKey`] ([`shared_free_stats`]).
/// Filled without holding the lock while summing: two fits may sum the same entry at once
/// (with the same result); a fit never waits for another's.
#[derive(Debug, Default)]
pub(crate) struct BaseCache {
    entries: Mutex<Vec<(BaseKey, Arc<Base>)>>,
}

impl BaseCache {
    fn find(&self, key: &BaseKey) -> Option<Arc<Base>> {
        let entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        entries
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, b)| b.clone())
    }

    fn insert(&self, key: BaseKey, base: Arc<Base>) {
        let mut entries = self.entries.lock().unwrap_or_else(|e| e.into_inner());
        if entries.iter().any(|(k, _)| *k == key) {
            return;
        }
        if entries.len() >= BASE_CACHE_ENTRIES {
            entries.remove(0);
        }
        entries.push((key, base));
    }
}

/// The statistics of the coefficients `free` (by index, increasing) out of statistics with
/// every column: the upper triangle, as [`accumulate_run`] leaves it.
fn subset(full: &RunStats, free: &[usize]) -> RunStats {
    let m = free.len();
    full.iter()
        .map(|s| {
            let mut o = Stats::new(m);
            for (a, &ja) in free.iter().enumerate() {
                o.xty[a] = s.xty[ja];
                for (b, &jb) in free.iter().enumerate().skip(a) {
                    o.xtx[a][b] = s.xtx[ja][jb];
                }
            }
            o.yty = s.yty;
            o.n = s.n;
            o
        })
        .collect()
}

impl Base {
    /// Run `k`'s statistics and the channels they hold (the `base` of [`accumulate_run`]).
    pub(crate) fn run(&self, k: usize) -> (&RunStats, &[Channel]) {
        (&self.stats[k], &self.channels[..])
    }
}

/// Fill the lower triangle of X'WX from the upper one.
pub(crate) fn symmetrise(s: &mut Stats) {
    for a in 0..s.xtx.len() {
        for b in 0..a {
            s.xtx[a][b] = s.xtx[b][a];
        }
    }
}

/// Accumulate per-fold training statistics: runs in parallel, summed in run order (the
/// same result for any thread count).
pub(crate) fn accumulate(
    ctx: &Context,
    status: &[Status; NP],
    free: &[usize],
    states: &[RunState],
    base: Option<&Base>,
) -> RunStats {
    let m = free.len();
    let per_run: Vec<RunStats> = (0..ctx.runs.len())
        .into_par_iter()
        .map(|k| {
            let b = base.map(|b| b.run(k));
            accumulate_run(
                ctx,
                status,
                free,
                (&ctx.runs[k], &states[k]),
                b,
                &ctx.present,
            )
        })
        .collect();
    let mut folds = vec![Stats::new(m); FOLDS];
    for r in &per_run {
        add_run_stats(&mut folds, r);
    }
    for s in folds.iter_mut() {
        symmetrise(s);
    }
    folds
}

pub(crate) fn solve(free: &[usize], s: &Stats) -> Result<Vec<f64>> {
    let q: Vec<f64> = s.xty.iter().map(|v| -v).collect();
    let nonneg: Vec<bool> = free.iter().map(|&j| Param::ALL[j].nonnegative()).collect();
    solve_bounded_ls(&s.xtx, &q, &nonneg)
}

pub(crate) struct Linear {
    pub(crate) theta: [f64; NP],
    pub(crate) folds: Vec<Stats>,
    pub(crate) total: Stats,
    pub(crate) x: Vec<f64>,
    pub(crate) states: Vec<RunState>,
}

/// The coefficients' status and the sufficient statistics reused across a fit's searches.
pub(crate) type Problem<'a> = (&'a [Status; NP], Option<&'a Base>);

pub(crate) fn linear(
    ctx: &Context,
    prob: Problem,
    theta_ref: &[f64; NP],
    inner: Inner,
) -> Result<Linear> {
    linear_with(ctx, prob, theta_ref, inner, None)
}

/// [`linear`], a release-pressure trial's chamber states integrated only where they can clamp
/// when `sweep` (its sweep's [`ClampSweep`]) is given and holds for them: the same result.
pub(crate) fn linear_with(
    ctx: &Context,
    (status, base): Problem,
    theta_ref: &[f64; NP],
    inner: Inner,
    sweep: Option<&ClampSweep>,
) -> Result<Linear> {
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    let states = states_at(ctx, theta_ref, inner, sweep);
    let folds = accumulate(ctx, status, &free, &states, base);
    let mut total = Stats::new(free.len());
    for f in &folds {
        total.add(f, 1.0);
    }
    let x = solve(&free, &total)?;
    Ok(Linear {
        theta: full_theta(status, &free, &x),
        folds,
        total,
        x,
        states,
    })
}

/// The chamber states of every run that [`linear_with`] fits with (at `theta_ref` and
/// `inner`, the ambiguous samples resolved): what the cheap trials ([`super::trials`]) hold.
pub(crate) fn states_at(
    ctx: &Context,
    theta_ref: &[f64; NP],
    inner: Inner,
    sweep: Option<&ClampSweep>,
) -> Vec<RunState> {
    let Inner {
        cav,
        tau,
        shape,
        hose,
    } = inner;
    ctx.runs
        .par_iter()
        .enumerate()
        .map(|(k, r)| {
            let blocks = sweep.and_then(|s| s.run(k, theta_ref, (cav, shape)));
            let with = (&ctx.base, &ctx.fluid);
            let mut st = run_state_with(r, with, theta_ref, (cav, shape), tau, blocks);
            st.hose = hose;
            let changes = resolve_ambiguous(ctx, r, &st, theta_ref);
            st.set_clamped(r, &changes, tau);
            st
        })
        .collect()
}

/// At a sample next to a predicted clamp start or void collapse the state is not determined
/// (the collapse instant moves by a sample with the smallest change of the void volume): the
/// sample takes whichever of its own and its neighbours' chamber roles fits the pressure and
/// force channels best at `theta`. Choosing among the neighbours' states (rather than leaving
/// the sample out) keeps the sample set the same for every model, so a spurious clamp cannot
/// gain by dropping noisy samples. Returns the samples whose state changes, with the new
/// state ([`RunState::set_clamped`] applies them).
fn resolve_ambiguous(
    ctx: &Context,
    run: &PreparedRun,
    st: &RunState,
    theta: &[f64; NP],
) -> Vec<(usize, [bool; 2])> {
    let n = st.clamped.len();
    let cost = |i: usize, c: [bool; 2]| -> f64 {
        let mut cost = 0.0;
        for ch in ctx.present.iter().filter(|ch| **ch != Channel::Flow) {
            let Some(y) = &run.data.channels[ch.index()] else {
                continue;
            };
            let (known, r) = row_at(run, st, *ch, i, c);
            let pred = known + r.iter().zip(theta).map(|(a, b)| a * b).sum::<f64>();
            cost += ((y[i] - pred) / ctx.sigma[ch.index()]).powi(2);
        }
        cost
    };
    let mut changes = Vec::new();
    for i in (0..n).filter(|&i| st.ambiguous[i] && !run.near_reversal[i]) {
        let own = st.clamped[i];
        let mut best = (cost(i, own), own);
        let neighbours = [i.checked_sub(1), (i + 1 < n).then_some(i + 1)];
        for c in neighbours.into_iter().flatten().map(|k| st.clamped[k]) {
            let v = cost(i, c);
            if v < best.0 {
                best = (v, c);
            }
        }
        if best.1 != own {
            changes.push((i, best.1));
        }
    }
    changes
}

/// The inner nonlinear parameters of a fit.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inner {
    pub(crate) cav: Option<Cavitation>,
    pub(crate) tau: Option<f64>,
    pub(crate) shape: FrictionShape,
    pub(crate) hose: HoseLaw,
}

/// Every run's [`ClampBlocks`] for one sweep of release-pressure trials at coefficients
/// `theta`, friction shape `shape` and void persistence `vp`, what their chamber states depend
/// on besides the release pressure ([`linear_with`]).
#[derive(Debug, Clone)]
pub(crate) struct ClampSweep {
    theta: [f64; NP],
    shape: FrictionShape,
    vp: f64,
    runs: Vec<Option<ClampBlocks>>,
}

impl ClampSweep {
    pub(crate) fn new(ctx: &Context, theta: &[f64; NP], shape: FrictionShape, vp: f64) -> Self {
        let with = (&ctx.base, &ctx.fluid);
        let runs = ctx
            .runs
            .par_iter()
            .map(|r| clamp_blocks_for(r, with, theta, shape, vp))
            .collect();
        ClampSweep {
            theta: *theta,
            shape,
            vp,
            runs,
        }
    }

    /// The lowest free filling-chamber pressure of any run on the motion its states are
    /// integrated on (a release pressure at or below it clamps nothing); `None` when a run
    /// has no blocks.
    pub(crate) fn lowest(&self) -> Option<f64> {
        self.runs
            .iter()
            .try_fold(f64::INFINITY, |low, r| Some(low.min(r.as_ref()?.lowest())))
    }

    /// Run `k`'s blocks when they hold for the states at `theta`, `cavitation` and `shape`
    /// (the sweep's coefficients, shape and void persistence); `None` otherwise.
    fn run(
        &self,
        k: usize,
        theta: &[f64; NP],
        (cavitation, shape): (Option<Cavitation>, FrictionShape),
    ) -> Option<&ClampBlocks> {
        let bits = |t: &[f64; NP]| t.map(f64::to_bits);
        let same = bits(&self.theta) == bits(theta) && shape == self.shape;
        let limit = cavitation.is_some_and(|c| c.void_persistence == self.vp);
        self.runs[k].as_ref().filter(|_| same && limit)
    }
}

/// Training chi^2 of the linear fit at given inner parameters (infinite if the QP fails).
pub(crate) fn chi2_at(ctx: &Context, prob: Problem, inner: Inner, tr: &[f64; NP]) -> f64 {
    chi2_at_with(ctx, prob, inner, tr, None)
}

/// [`chi2_at`] through [`linear_with`] (a release trial of the sweep `sweep`).
pub(crate) fn chi2_at_with(
    ctx: &Context,
    prob: Problem,
    inner: Inner,
    tr: &[f64; NP],
    sweep: Option<&ClampSweep>,
) -> f64 {
    match linear_with(ctx, prob, tr, inner, sweep) {
        Ok(l) => l.total.chi2(&l.x),
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::calibrate::{load_campaign, write_campaign, RunPlan, SynthOptions};

    /// The bits of a fit's base statistics, run by run and fold by fold.
    fn bits(b: &Base) -> Vec<(Vec<u64>, Vec<u64>, u64, usize)> {
        let flat = |s: &Stats| {
            let xtx = s.xtx.iter().flatten().map(|v| v.to_bits()).collect();
            let xty = s.xty.iter().map(|v| v.to_bits()).collect();
            (xtx, xty, s.yty.to_bits(), s.n)
        };
        b.stats.iter().flatten().map(flat).collect()
    }

    /// The cached base statistics (every column summed once, a fit's free rows and columns
    /// taken) are the directly summed ones bit for bit, for models with different free
    /// coefficients (baseline, inertia and friction, the flow meter's gain, cracking), at the
    /// default and a held friction shape and with the force left out, on a cache miss and a
    /// hit; a model with a coefficient fixed at a nonzero value is summed directly.
    #[test]
    fn shared_base_statistics_are_the_direct_ones_bit_for_bit() {
        let dir = tempfile::tempdir().unwrap();
        let mut opts = SynthOptions {
            runs: vec![
                RunPlan {
                    outlet_head_m: 0.64,
                    period_s: 3.0,
                },
                RunPlan {
                    outlet_head_m: 4.04,
                    period_s: 5.0,
                },
            ],
            cycles: 3.0,
            ..SynthOptions::default()
        };
        for e in ["fluid_inertia", "coulomb_friction:force_n=30"] {
            opts.hidden.add(e).unwrap();
        }
        let path = write_campaign(dir.path(), &opts).unwrap();
        let ctx = Context::new(&load_campaign(&path, false).unwrap());
        let models = [
            vec![],
            vec![LibraryEffect::FluidInertia, LibraryEffect::CoulombFriction],
            vec![
                LibraryEffect::Flowmeter,
                LibraryEffect::ValveCracking,
                LibraryEffect::PressureOffset,
            ],
        ];
        let held = FrictionShape {
            stribeck_velocity_m_s: 0.04,
            regularisation_velocity_m_s: 0.002,
        };
        let mut fixed = status_for(&ctx, &models[1]);
        fixed[Param::Damping.index()] = Status::Fixed(1600.0);
        let statuses: Vec<[Status; NP]> = models
            .iter()
            .map(|m| status_for(&ctx, m))
            .chain([fixed])
            .collect();
        for shape in [Some(FrictionShape::default()), Some(held), None] {
            for status in &statuses {
                for _ in 0..2 {
                    let want = bits(&free_stats(&ctx, status, shape));
                    let got = bits(&shared_free_stats(&ctx, status, shape));
                    assert_eq!(got, want, "{status:?} at {shape:?}");
                }
            }
        }
        let cache = ctx.base_cache.as_deref().unwrap();
        let entries = cache.entries.lock().unwrap().len();
        assert_eq!(entries, 3, "one entry per shape");
    }
}

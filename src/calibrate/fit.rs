//! Fitting one model (the baseline plus a set of library effects) to the training samples.
//!
//! All channels present are fitted jointly, each weighted by 1/sigma^2 with sigma its noise
//! floor, so that chi^2 = sum (residual / sigma)^2. The linear coefficients are a bounded
//! least-squares QP ([`super::qp`]); the inner nonlinear parameters (cavitation release
//! pressure, flow-meter time constant, friction velocities) are found by a grid scan followed
//! by Brent's method seeded with the bracket around the best grid point ([`super::bracket`]),
//! the linear coefficients being re-solved at each trial value. Cavitation's chamber states
//! depend on the coefficients, so that search is repeated with the updated coefficients (a
//! fixed-point sweep).

use super::bracket::{best_index, brent_seeded, Bracket};
use super::campaign::Channel;
use super::library::{searches, Fitted, InnerSearch, LibraryEffect, FLOW_LAG_RANGE_S};
use super::library::{REGULARISATION_VELOCITY_RANGE, STRIBECK_VELOCITY_RANGE};
use super::linear::shared_free_stats;
use super::linear::Problem;
use super::linear::{accumulate, chi2_at, free_stats, full_theta, linear, solve, Inner, Linear};
use super::linear::{chi2_at_with, linear_with, ClampSweep};
pub use super::linear::{status_for, Context, Stats, Status, NOISE_FLOOR_SHARE};
use super::model::{
    predictions, pump_for, run_state, FrictionShape, HoseLaw, Param, PreparedRun, RunState,
};
use super::model::{Split, FOLDS, NCH, NP};
use super::qp::solve_bounded_ls;
use super::stats::{autocorrelation, effective_count, noise_sigma};
use super::trials::{FlowTrials, ShapeTrials};
use crate::error::Result;
use crate::pump::prescribed::lowest_filling_pressure_pa;
use crate::pump::{Cavitation, CoulombFriction};
use nalgebra::DMatrix;
use rayon::prelude::*;

/// The optimum of one cavitation limit searched: the cavitation and the inlet hose sensor's
/// law it was searched with.
pub type CavitationOptimum = (Cavitation, HoseLaw);

/// A fitted model.
#[derive(Debug, Clone)]
pub struct Fit {
    pub effects: Vec<LibraryEffect>,
    pub status: [Status; NP],
    pub theta: [f64; NP],
    pub std_err: [f64; NP],
    pub release_pa: Option<f64>,
    pub release_se_pa: Option<f64>,
    /// Void persistence of the fitted cavitation: 1 vaporous, 0 gaseous (both limits tried).
    pub void_persistence: f64,
    /// The optimum of each cavitation limit searched (the better one is `release_pa`): where
    /// the next selection step starts this candidate's search; with the hose law each was
    /// searched with.
    pub cavitation_limits: Vec<CavitationOptimum>,
    /// What the inlet hose sensor reads while a chamber is clamped (chosen with the
    /// cavitation when the `p_supply_pa` channel is present; the pump's law otherwise).
    pub hose: HoseLaw,
    /// Friction shape (Stribeck and regularisation velocities) and their standard errors.
    pub shape: FrictionShape,
    pub shape_se: [Option<f64>; 2],
    pub tau_s: Option<f64>,
    pub tau_se_s: Option<f64>,
    /// Training chi^2 and weighted sample count.
    pub chi2_train: f64,
    pub n_train: usize,
    /// Cross-validated chi^2 (sum over folds of the chi^2 of a fold predicted from the others).
    pub cv_chi2: f64,
    /// Effective (decorrelated) training sample count.
    pub n_eff: f64,
    /// Number of fitted parameters (linear free + nonlinear).
    pub n_params: usize,
    pub states: Vec<RunState>,
    /// Per run, per channel: prediction.
    pub predictions: Vec<[Option<Vec<f64>>; NCH]>,
    /// RMSE per channel over held-out and training samples [SI].
    pub heldout_rmse: [f64; NCH],
    pub train_rmse: [f64; NCH],
}

impl Context {
    /// Re-estimate the noise floors from the second differences of `fit`'s residuals (which
    /// removes the curvature of the signal itself from the estimate).
    pub fn refine_noise(&mut self, fit: &Fit) {
        // Each run's floor in parallel, pooled in run order (the same for any thread count).
        let ctx: &Context = self;
        let per_run: Vec<Vec<Option<(f64, usize)>>> = ctx
            .present
            .par_iter()
            .map(|&ch| {
                (0..ctx.runs.len())
                    .into_par_iter()
                    .map(|r| {
                        fit.residual(ctx, r, ch)
                            .map(|res| (noise_sigma(&res), res.len()))
                    })
                    .collect()
            })
            .collect();
        for (ch, per_run) in self.present.clone().into_iter().zip(per_run) {
            let (mut num, mut den) = (0.0, 0.0);
            for (s, len) in per_run.into_iter().flatten() {
                num += s * s * len as f64;
                den += len as f64;
            }
            if den > 0.0 {
                self.sigma[ch.index()] = (num / den).sqrt().max(self.sigma_floor[ch.index()]);
            }
        }
    }
}

impl Fit {
    pub fn free(&self, p: Param) -> bool {
        self.status[p.index()] == Status::Free
    }

    /// Residual (measured - model) of channel `ch` in run `r`.
    pub fn residual(&self, ctx: &Context, r: usize, ch: Channel) -> Option<Vec<f64>> {
        let y = ctx.runs[r].data.channels[ch.index()].as_ref()?;
        let p = self.predictions[r][ch.index()].as_ref()?;
        Some(y.iter().zip(p).map(|(a, b)| a - b).collect())
    }

    /// The fitted values the effects' descriptors read.
    pub(crate) fn fitted(&self) -> Fitted<'_> {
        Fitted {
            theta: &self.theta,
            std_err: &self.std_err,
            shape: self.shape,
            release_pa: self.release_pa,
            void_persistence: self.void_persistence,
            hose: self.hose,
            tau_s: self.tau_s,
        }
    }

    /// The fitted seal friction (Coulomb, with the Stribeck form when it was fitted).
    pub fn friction(&self) -> CoulombFriction {
        self.fitted().friction()
    }

    /// The fitted (or known) cavitation.
    pub fn cavitation(&self) -> Option<Cavitation> {
        self.fitted().cavitation()
    }

    /// C_orifice.
    pub fn orifice_coefficient(&self) -> f64 {
        1.0 / self.theta[Param::InvC2.index()].max(1e-300).sqrt()
    }

    pub fn orifice_coefficient_se(&self) -> f64 {
        let u = self.theta[Param::InvC2.index()].max(1e-300);
        0.5 * u.powf(-1.5) * self.std_err[Param::InvC2.index()]
    }
}

/// Grid scan of `f` on [lo, hi], then Brent on the bracket around the best grid point.
pub fn search_1d(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, grid: usize) -> (f64, f64) {
    let g = Scan::of(f, lo, hi, grid);
    g.refined(f)
}

/// A 1-D search's optimum and the parameter's resolution there: its standard error from the
/// curvature of the grid around the best point ([`Scan::resolution`]; `None` at an end of the
/// grid or where the objective is not convex there).
type Resolved = (f64, Option<f64>);

/// [`search_1d`]: the optimum and its resolution.
fn search_1d_resolved(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, grid: usize) -> Resolved {
    let g = Scan::of(f, lo, hi, grid);
    (g.refined(f).0, g.resolution())
}

/// Most times [`search_window`] moves its window, and the relative fall of the objective
/// needed to move it.
const MAX_WINDOW_SHIFTS: usize = 4;
const WINDOW_IMPROVEMENT: f64 = 1e-9;

/// Grid intervals of a [`search_window`] window: its points a half-width apart, as far apart
/// as the grid of the first (cold) search whose optimum it starts from; the seeded Brent
/// ([`Scan::refined`]) takes the bracket from there.
const WINDOW_INTERVALS: usize = 4;

/// Search `f` on a window of half-width `w` around `x0` ([`WINDOW_INTERVALS`] grid intervals)
/// inside `bounds`; while the best grid point lies on an edge of the window that is not a
/// bound, the window is moved there, twice as wide, and scanned again (the optimum moved
/// further than the window).
/// Brent then refines the bracket around the best grid point of all the windows: once, not in
/// each window passed through. A point a moved window shares with an earlier one (to
/// [`SAME_POINT`] of the range) takes that point and its value instead of a new evaluation.
pub fn search_window(f: &dyn Fn(f64) -> f64, x0: f64, w: f64, bounds: (f64, f64)) -> f64 {
    search_window_resolved(f, x0, w, bounds).0
}

/// [`search_window`]: the optimum and its resolution (from the window that found it).
fn search_window_resolved(
    f: &dyn Fn(f64) -> f64,
    x0: f64,
    w: f64,
    (lo, hi): (f64, f64),
) -> Resolved {
    let seen = std::cell::RefCell::new(Vec::<(f64, f64)>::new());
    let near = SAME_POINT * (hi - lo);
    let known = |x: f64| -> (f64, f64) {
        let hit = seen
            .borrow()
            .iter()
            .copied()
            .find(|p| (p.0 - x).abs() <= near);
        hit.unwrap_or_else(|| {
            let v = (x, f(x));
            seen.borrow_mut().push(v);
            v
        })
    };
    let mut best: Option<Scan> = None;
    let (mut centre, mut w) = (x0, w);
    for shift in 0..=MAX_WINDOW_SHIFTS {
        // Each move doubles the window: a long walk (the optimum far away) takes few moves.
        if shift > 0 {
            w *= 2.0;
        }
        let (a, b) = ((centre - w).max(lo), (centre + w).min(hi));
        let scan = Scan::with(&known, a, b, WINDOW_INTERVALS);
        // Moved on only for a real fall: on a plateau (a release pressure below every
        // chamber's pressure clamps nothing) chi^2 differs only by round-off.
        let improved = best
            .as_ref()
            .is_none_or(|b| scan.fx() < b.fx() - WINDOW_IMPROVEMENT * b.fx().abs());
        let open_edge = match scan.edge() {
            Some(Edge::Low) => a > lo,
            Some(Edge::High) => b < hi,
            None => false,
        };
        centre = scan.x();
        if improved {
            best = Some(scan);
        }
        if !(improved && open_edge) {
            break;
        }
    }
    best.map_or((x0, None), |b| (b.refined(f).0, b.resolution()))
}

/// The change of a chi^2 (in noise units) below which a search's bracket is flat and not
/// refined ([`Scan::refined`]): a hundredth of the unit a single sample's noise contributes,
/// far below the margins candidates are judged by (several units).
const FLAT_CHI2: f64 = 1e-2;

/// Points closer than this share of a search's range are one point ([`search_window`]).
const SAME_POINT: f64 = 1e-9;

/// The end of the grid where a scan's best point lies.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Edge {
    Low,
    High,
}

/// A grid scan: the points (`grid` intervals of [lo, hi]), their values and the best's index.
struct Scan {
    xs: Vec<f64>,
    fs: Vec<f64>,
    k: usize,
}

impl Scan {
    fn of(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, grid: usize) -> Scan {
        Scan::with(&|x| (x, f(x)), lo, hi, grid)
    }

    /// The scan with each grid point's (point, value) from `at` (which may answer an
    /// earlier point the same to round-off).
    fn with(at: &dyn Fn(f64) -> (f64, f64), lo: f64, hi: f64, grid: usize) -> Scan {
        let (xs, fs): (Vec<f64>, Vec<f64>) = grid_points(lo, hi, grid).into_iter().map(at).unzip();
        Scan {
            k: best_index(&fs),
            xs,
            fs,
        }
    }

    fn x(&self) -> f64 {
        self.xs[self.k]
    }

    fn fx(&self) -> f64 {
        self.fs[self.k]
    }

    /// The end of the grid the best point is at, if any.
    fn edge(&self) -> Option<Edge> {
        if self.k == 0 {
            Some(Edge::Low)
        } else if self.k + 1 == self.xs.len() {
            Some(Edge::High)
        } else {
            None
        }
    }

    /// Brent on the bracket around the best grid point, seeded with the grid's three points
    /// there ([`brent_seeded`]): the better of its result and that point, with its value.
    /// The objectives are chi^2 in noise units, so the curvature of the three points around
    /// the best says the parameter's resolution (its standard error sqrt(2 / chi^2'')); Brent
    /// stops at a tenth of it (but not before 1e-4 of the grid's range), and is not run where
    /// the grid already resolves that well, where the objective varies by less than
    /// [`FLAT_CHI2`] over the bracket (no point inside can fall by more than about that: the
    /// objectives are smooth between the grid points), or where it rises from an end of the
    /// grid that is the best point ([`Scan::rises_from_edge`]).
    fn refined(&self, f: &dyn Fn(f64) -> f64) -> (f64, f64) {
        let bracket = Bracket::around(&self.xs, &self.fs, self.k);
        let mut best = bracket.x;
        if bracket.a.1.max(bracket.b.1) - best.1 < FLAT_CHI2 || self.rises_from_edge() {
            return best;
        }
        let span = self.xs[self.xs.len() - 1] - self.xs[0];
        let tolerance = (1e-4 * span).max(0.1 * self.resolution().unwrap_or(0.0));
        if tolerance >= 0.5 * (bracket.b.0 - bracket.a.0) {
            return best;
        }
        let found = brent_seeded(f, bracket, tolerance, 15);
        if found.1 < best.1 {
            best = found;
        }
        best
    }

    /// Whether the best point is at an end of the grid and the objective rises from there
    /// into the grid: the slope at the end of the parabola through the three points there
    /// points uphill inwards, so the minimum on the bracket is the end itself (a parameter at
    /// its bound, or unresolved) and Brent would only spend evaluations approaching it.
    fn rises_from_edge(&self) -> bool {
        let (f, l) = (&self.fs, self.xs.len() - 1);
        if l < 2 {
            return false;
        }
        // The slope towards the interior, times twice the grid step.
        match self.edge() {
            Some(Edge::Low) => -3.0 * f[0] + 4.0 * f[1] - f[2] >= 0.0,
            Some(Edge::High) => -3.0 * f[l] + 4.0 * f[l - 1] - f[l - 2] >= 0.0,
            None => false,
        }
    }

    /// The standard error sqrt(2 / chi^2'') of the parameter from the curvature of the best
    /// grid point and its two neighbours (equally spaced); `None` at an end of the grid or
    /// where the three are not convex.
    fn resolution(&self) -> Option<f64> {
        let k = self.k;
        if k == 0 || k + 1 == self.xs.len() {
            return None;
        }
        let h = 0.5 * (self.xs[k + 1] - self.xs[k - 1]);
        let curvature = (self.fs[k - 1] - 2.0 * self.fs[k] + self.fs[k + 1]) / (h * h);
        (curvature > 0.0 && curvature.is_finite()).then(|| (2.0 / curvature).sqrt())
    }
}

/// The `grid + 1` points of a scan on [lo, hi].
fn grid_points(lo: f64, hi: f64, grid: usize) -> Vec<f64> {
    (0..=grid)
        .map(|k| lo + (hi - lo) * k as f64 / grid as f64)
        .collect()
}

/// Which inner parameters a fit searches.
#[derive(Debug, Clone, Copy)]
struct Searched {
    /// Void persistence of the cavitation limit whose release pressure is searched.
    persistence: Option<f64>,
    flow: bool,
    shape: bool,
    /// Parameters whose start value is already an optimum of a nested model (the current
    /// model of the selection): searched near it only, never over the whole range.
    warm: Warm,
    /// Whether the training chi^2 of the result is needed (several cavitation limits are
    /// compared by it); otherwise it is not computed.
    compare: bool,
}

impl Searched {
    /// Whether every inner parameter searched starts warm.
    fn all_warm(&self) -> bool {
        (!self.flow || self.warm.flow)
            && (!self.shape || self.warm.shape)
            && (self.persistence.is_none() || self.warm.cavitation)
    }
}

/// Which inner parameters start warm (see [`Searched::warm`]).
#[derive(Debug, Clone, Copy, Default)]
struct Warm {
    cavitation: bool,
    flow: bool,
    shape: bool,
}

/// Search the inner parameters (flow-meter time constant, friction shape, cavitation release
/// pressure at a given void persistence) by alternating 1-D searches, the coefficients updated
/// after each sweep (cavitation's chamber states depend on them). Returns the inner
/// parameters, the coefficients they were found with and the training chi^2.
fn search_inner(
    ctx: &Context,
    prob: Problem,
    what: Searched,
    start: (&[f64; NP], Inner),
) -> Result<(Inner, [f64; NP], f64)> {
    let (mut theta_ref, mut inner) = (*start.0, start.1);
    let (rel_lo, rel_hi) = (
        ctx.fluid.vapour_pressure_pa,
        0.95 * ctx.fluid.atmospheric_pressure_pa,
    );
    let tau_hi = FLOW_LAG_RANGE_S.1;
    // The first sweep scans the whole range; the next ones only two grid steps either side
    // of the last optimum, which is where it moves. Cavitation's chamber states need a
    // second sweep with the updated coefficients; the two coupled friction
    // velocities need more, until neither moves by more than SWEEP_TOLERANCE of its range
    // (or SWEEP_RESOLUTION of its standard error, [`settled`]).
    let sweeps = if what.shape {
        MAX_SWEEPS
    } else if what.persistence.is_some() {
        2
    } else {
        what.flow as usize
    };
    // The friction velocities' resolutions at the last sweep's optima.
    let mut shape_se = [None; 2];
    for sweep in 0..sweeps {
        let before = inner;
        let search =
            |f: &dyn Fn(f64) -> f64, x: f64, (lo, hi): (f64, f64), grid: usize, warm: bool| {
                if sweep == 0 && !warm {
                    search_1d_resolved(f, lo, hi, grid)
                } else {
                    search_window_resolved(f, x, 2.0 * (hi - lo) / grid as f64, (lo, hi))
                }
            };
        if what.flow {
            let trials = FlowTrials::new(ctx, prob, &theta_ref, inner)?;
            let f = |t: f64| trials.chi2(t);
            let t0 = inner.tau.unwrap_or(0.0);
            inner.tau = Some(search(&f, t0, FLOW_LAG_RANGE_S, 30, what.warm.flow).0);
        }
        if what.shape {
            let searched = (&theta_ref, inner);
            (inner.shape, shape_se) = search_shape(ctx, prob, searched, what.warm.shape, &search)?;
        }
        // The release trials' chamber states, integrated only where they can clamp: also
        // the states of the sweep's last fit (the same coefficients, shape and limit).
        let mut clamps = None;
        if let Some(vp) = what.persistence {
            let cold = sweep == 0 && !what.warm.cavitation;
            let trials = ClampSweep::new(ctx, &theta_ref, inner.shape, vp);
            let p = search_release(
                ctx,
                prob,
                (what.shape, vp),
                (inner, &theta_ref, &trials),
                cold,
                &search,
            );
            inner.cav = Some(Cavitation {
                release_pressure_pa: p,
                void_persistence: vp,
            });
            clamps = Some(trials);
        }
        theta_ref = linear_with(ctx, prob, &theta_ref, inner, clamps.as_ref())?.theta;
        // A search that started at an optimum found before (every parameter warm) and did
        // not move from it has converged in its first sweep.
        let ranges = ((rel_lo, rel_hi), tau_hi);
        if (sweep >= 1 || what.all_warm()) && settled(before, inner, ranges, shape_se) {
            break;
        }
    }
    let chi2 = if what.compare {
        chi2_at(ctx, prob, inner, &theta_ref)
    } else {
        f64::NAN
    };
    Ok((inner, theta_ref, chi2))
}

/// The signature of `search_inner`'s 1-D search: objective, start, range, grid, warm; the
/// optimum and its resolution.
type Search1d<'a> = &'a dyn Fn(&dyn Fn(f64) -> f64, f64, (f64, f64), usize, bool) -> Resolved;

/// One sweep's search of the friction shape from `inner`'s (the Stribeck velocity, then the
/// regularisation velocity at it), on cheap trials ([`ShapeTrials`]) at the coefficients
/// `theta_ref`; with the two velocities' resolutions.
fn search_shape(
    ctx: &Context,
    prob: Problem,
    (theta_ref, inner): (&[f64; NP], Inner),
    warm: bool,
    search: Search1d,
) -> Result<(FrictionShape, [Option<f64>; 2])> {
    let with = |vs: f64, vr: f64| FrictionShape {
        stribeck_velocity_m_s: vs,
        regularisation_velocity_m_s: vr,
    };
    let (vs0, vr) = (
        inner.shape.stribeck_velocity_m_s,
        inner.shape.regularisation_velocity_m_s,
    );
    let trials = ShapeTrials::new(ctx, prob, theta_ref, inner)?;
    let f = |vs: f64| trials.chi2(with(vs, vr));
    let (vs, vs_se) = search(&f, vs0, STRIBECK_VELOCITY_RANGE, 16, warm);
    let f = |vr: f64| trials.chi2(with(vs, vr));
    let (vr, vr_se) = search(&f, vr, REGULARISATION_VELOCITY_RANGE, 16, warm);
    Ok((with(vs, vr), [vs_se, vr_se]))
}

/// One sweep's search of the cavitation release pressure at void persistence `vp` (the
/// friction shape searched too when `shape_searched`), the other inner parameters held at
/// `inner`: a grid only when `cold` (the next sweep searches near its best with the updated
/// coefficients; a Brent refinement here would be searched again there), else `search`.
fn search_release(
    ctx: &Context,
    prob: Problem,
    (shape_searched, vp): (bool, f64),
    (inner, theta_ref, sweep): (Inner, &[f64; NP], &ClampSweep),
    cold: bool,
    search: Search1d,
) -> f64 {
    let (rel_lo, rel_hi) = (
        ctx.fluid.vapour_pressure_pa,
        0.95 * ctx.fluid.atmospheric_pressure_pa,
    );
    // The force rows at this sweep's friction shape join the base for the release
    // pressure's trials when the shape is searched (they are then not in it).
    let local = shape_searched.then(|| free_stats(ctx, prob.0, Some(inner.shape)));
    let prob = (prob.0, local.as_ref().or(prob.1));
    // A release pressure at or below every filling pressure clamps nothing: chi^2 is the
    // same there (computed once). The sweep's blocks know it (on the samples in the gaseous
    // limit, which clamps only there).
    let floor = sweep
        .lowest()
        .unwrap_or_else(|| lowest_filling_pressure(ctx, theta_ref, inner.shape));
    let plateau = std::cell::OnceCell::new();
    // Each trial integrates the chamber states only where they can clamp (`sweep`, at
    // `theta_ref`, this sweep's shape and `vp`: the same states).
    let at = |p: f64| {
        let inner = Inner {
            cav: Some(Cavitation {
                release_pressure_pa: p,
                void_persistence: vp,
            }),
            ..inner
        };
        chi2_at_with(ctx, prob, inner, theta_ref, Some(sweep))
    };
    let f = |p: f64| {
        if p <= floor {
            *plateau.get_or_init(|| at(p))
        } else {
            at(p)
        }
    };
    // The flat level the chamber pressure channels share across runs, when there is one: a
    // candidate beside the grid (cold) or the warm start.
    let flat = ctx.flat_floor_pa.filter(|p| *p > rel_lo && *p < rel_hi);
    if cold {
        // The grid's points in parallel (each trial is independent; the plateau's value is
        // computed first, at the first point on it, as the scan in order would).
        let xs = grid_points(rel_lo, rel_hi, 24);
        let low = xs.iter().find(|&&p| p <= floor).map(|&p| f(p));
        let fs: Vec<f64> = xs
            .par_iter()
            .map(|&p| match low {
                Some(v) if p <= floor => v,
                _ => at(p),
            })
            .collect();
        let k = best_index(&fs);
        return match flat {
            Some(p) if f(p) < fs[k] => p,
            _ => xs[k],
        };
    }
    // A warm start on the plateau (it clamped nothing at the coefficients it was found with,
    // e.g. before the inertia that makes the chambers reach the floor was in the model) says
    // nothing about where the optimum is: the flat level is searched instead when it fits
    // better.
    let p0 = inner.cav.map_or(rel_lo, |c| c.release_pressure_pa);
    let start = match flat {
        Some(p) if p0 <= floor && f(p) < f(p0) => p,
        _ => p0,
    };
    search(&f, start, (rel_lo, rel_hi), 24, true).0 // near the start
}

/// The lowest filling-chamber pressure of any run at coefficients `theta` (on the sub-steps the
/// voids are integrated on, which include the samples) [Pa, absolute].
fn lowest_filling_pressure(ctx: &Context, theta: &[f64; NP], shape: FrictionShape) -> f64 {
    let lows: Vec<f64> = ctx
        .runs
        .par_iter()
        .map(|r| {
            let pump = pump_for(&ctx.base, &ctx.fluid, r.data.heads, theta, (None, shape));
            lowest_filling_pressure_pa(&pump, &r.fine_motion)
        })
        .collect();
    lows.into_iter().fold(f64::INFINITY, f64::min)
}

/// Most sweeps of [`search_inner`], and the move (share of each parameter's range) below
/// which a sweep ends the search.
const MAX_SWEEPS: usize = 6;
const SWEEP_TOLERANCE: f64 = 1e-3;
/// The move, as a share of a friction velocity's standard error, below which a sweep leaves
/// it settled ([`settled`]).
const SWEEP_RESOLUTION: f64 = 0.1;

/// Whether no inner parameter moved by more than [`SWEEP_TOLERANCE`] of its range; a
/// friction velocity whose resolution `shape_se` is known also when it moved by no more than
/// [`SWEEP_RESOLUTION`] of it (a velocity the data barely resolve, e.g. a Stribeck velocity
/// without a Stribeck peak, creeps along a flat valley by more than a thousandth of its
/// range per sweep, each move far inside its standard error).
fn settled(
    a: Inner,
    b: Inner,
    ((rel_lo, rel_hi), tau_hi): ((f64, f64), f64),
    shape_se: [Option<f64>; 2],
) -> bool {
    let close = |x: f64, y: f64, (lo, hi): (f64, f64)| (x - y).abs() <= SWEEP_TOLERANCE * (hi - lo);
    let resolved = |x: f64, y: f64, se: Option<f64>| {
        se.is_some_and(|se| (x - y).abs() <= SWEEP_RESOLUTION * se)
    };
    let close_shape = |x: f64, y: f64, range: (f64, f64), se: Option<f64>| {
        close(x, y, range) || resolved(x, y, se)
    };
    let p = |i: Inner| i.cav.map_or(0.0, |c| c.release_pressure_pa);
    close(p(a), p(b), (rel_lo, rel_hi))
        && close(a.tau.unwrap_or(0.0), b.tau.unwrap_or(0.0), (0.0, tau_hi))
        && close_shape(
            a.shape.stribeck_velocity_m_s,
            b.shape.stribeck_velocity_m_s,
            STRIBECK_VELOCITY_RANGE,
            shape_se[0],
        )
        && close_shape(
            a.shape.regularisation_velocity_m_s,
            b.shape.regularisation_velocity_m_s,
            REGULARISATION_VELOCITY_RANGE,
            shape_se[1],
        )
}

/// Where a fit's inner search starts.
#[derive(Debug, Clone, Copy)]
pub enum Start<'a> {
    /// Every inner parameter searched over its whole range.
    Cold,
    /// From a fitted model nested in this one (the current model of the forward selection):
    /// its inner parameters (cavitation release pressure and limit, friction shape, flow-meter
    /// time constant) are held at its optimum and only the new ones searched. A candidate is
    /// judged so; the winner is then refitted [`Start::Near`].
    /// The second fit, when given, is this candidate's own fit at the previous selection step:
    /// its inner parameters start from their optimum there (searched near it, the window
    /// moving with the optimum) instead of over the whole range again.
    Hold(&'a Fit, Option<&'a Fit>),
    /// As [`Start::Hold`], but the nested model's inner parameters are searched near its
    /// optimum (never over the whole range again).
    Near(&'a Fit),
}

/// The cavitation limits a fit searches (void persistence, inlet hose sensor law): vaporous (1)
/// and gaseous (0) with the pump's hose law, and when the `p_supply_pa` channel is present
/// and the chamber pressure channels show a floor shared across runs ([`Context::flat_floor_pa`]),
/// gaseous and vaporous with the sensor following the column ([`HoseLaw::FollowsColumn`]: with
/// no void the liquid stays against the piston; with a void a sensor far up a long hose can
/// still read the column's acceleration head, as the lab-style virtual campaigns write it).
fn cavitation_limits(ctx: &Context) -> Vec<Option<(f64, HoseLaw)>> {
    let mut out = vec![
        Some((1.0, HoseLaw::StaticHead)),
        Some((0.0, HoseLaw::StaticHead)),
    ];
    // The sensor law matters only during clamps: tried when the chamber pressure channels
    // show a floor shared across runs (speed: each limit costs a cavitation search more).
    if ctx.present.contains(&Channel::PSupply) && ctx.flat_floor_pa.is_some() {
        out.push(Some((0.0, HoseLaw::FollowsColumn)));
        out.push(Some((1.0, HoseLaw::FollowsColumn)));
    }
    out
}

/// What a fit searches: the cavitation limits (void persistence and hose law; `None`: release
/// pressure not searched), whether the flow-meter time constant and friction shape are, which
/// of them start warm, the start values and the coefficients that give the first chamber
/// states.
struct Plan {
    limits: Vec<Option<(f64, HoseLaw)>>,
    /// Per limit, the release pressure its search starts warm from (see [`Start::Hold`]).
    limit_start: Vec<Option<f64>>,
    flow: bool,
    shape: bool,
    warm: Warm,
    inner: Inner,
    theta_ref: [f64; NP],
}

/// The plan of a fit of the baseline plus `effects` from `from`.
fn plan(ctx: &Context, prob: Problem, effects: &[LibraryEffect], from: Start) -> Result<Plan> {
    let has = |s: InnerSearch| searches(effects, s);
    let (nested_fit, hold, prior) = match from {
        Start::Cold => (None, false, None),
        Start::Hold(f, prior) => (Some(f), true, prior),
        Start::Near(f) => (Some(f), false, None),
    };
    let nested = |s: InnerSearch| nested_fit.filter(|w| has(s) && searches(&w.effects, s));
    let mut p = Plan {
        limits: if has(InnerSearch::ReleasePressure) {
            cavitation_limits(ctx)
        } else {
            vec![None]
        },
        limit_start: vec![None; 4],
        flow: has(InnerSearch::FlowLag),
        shape: has(InnerSearch::FrictionShape) && ctx.held_shape.is_none(),
        warm: Warm::default(),
        inner: Inner {
            cav: ctx.known_cavitation,
            hose: ctx.known_hose,
            tau: has(InnerSearch::FlowLag).then_some(0.0),
            shape: ctx.held_shape.unwrap_or(FrictionShape {
                stribeck_velocity_m_s: 0.05,
                regularisation_velocity_m_s: 0.005,
            }),
        },
        theta_ref: [0.0; NP],
    };
    if !has(InnerSearch::FrictionShape) {
        p.inner.shape = FrictionShape::default();
    }
    if let Some(w) = nested(InnerSearch::FrictionShape) {
        p.inner.shape = w.shape;
        (p.shape, p.warm.shape) = (p.shape && !hold, true);
    }
    if let Some(w) = nested(InnerSearch::FlowLag) {
        p.inner.tau = w.tau_s;
        (p.flow, p.warm.flow) = (!hold, true);
    }
    if let Some(c) = nested(InnerSearch::ReleasePressure).and_then(Fit::cavitation) {
        // The limit was chosen when cavitation was accepted; only its release pressure moves.
        p.inner.cav = Some(c);
        p.inner.hose = nested_fit.map_or(HoseLaw::default(), |w| w.hose);
        p.warm.cavitation = true;
        p.limits = vec![(!hold).then_some((c.void_persistence, p.inner.hose))];
    }
    if let Some(pr) = prior {
        warm_from_prior(&mut p, pr, |s| has(s) && nested(s).is_none());
    }
    p.theta_ref = match nested_fit {
        Some(w) => w.theta,
        None => linear(ctx, prob, &[0.0; NP], p.inner)?.theta,
    };
    if nested_fit.is_none() && ctx.known_cavitation.is_some() {
        p.theta_ref = linear(ctx, prob, &p.theta_ref, p.inner)?.theta;
    }
    Ok(p)
}

/// Start the inner parameters of the effects `new` says are new to the nested model from
/// `prior`, the candidate's fit at the previous selection step (see [`Start::Hold`]).
fn warm_from_prior(p: &mut Plan, prior: &Fit, new: impl Fn(InnerSearch) -> bool) {
    let had = |s: InnerSearch| new(s) && searches(&prior.effects, s);
    if p.shape && had(InnerSearch::FrictionShape) {
        (p.inner.shape, p.warm.shape) = (prior.shape, true);
    }
    if p.flow && had(InnerSearch::FlowLag) {
        (p.inner.tau, p.warm.flow) = (prior.tau_s, true);
    }
    if had(InnerSearch::ReleasePressure) {
        p.limit_start = p
            .limits
            .iter()
            .map(|lim| {
                let c = prior.cavitation_limits.iter();
                lim.and_then(|(v, h)| {
                    c.clone()
                        .find(|(c, ch)| c.void_persistence == v && *ch == h)
                })
                .map(|(c, _)| c.release_pressure_pa)
            })
            .collect();
    }
}

/// The inner search of `plan` in each cavitation limit (in parallel), the best kept: its
/// inner parameters and coefficients, and the optimum of every limit searched.
fn search_limits(
    ctx: &Context,
    prob: Problem,
    plan: &Plan,
) -> Result<(Inner, [f64; NP], Vec<CavitationOptimum>)> {
    let searched: Vec<Result<(Inner, [f64; NP], f64)>> = plan
        .limits
        .par_iter()
        .zip(&plan.limit_start)
        .map(|(&lim, &start)| {
            let vp = lim.map(|l| l.0);
            let mut what = Searched {
                persistence: vp,
                flow: plan.flow,
                shape: plan.shape,
                warm: plan.warm,
                compare: plan.limits.len() > 1,
            };
            let mut inner = plan.inner;
            if let (Some(v), Some(p0)) = (vp, start) {
                inner.cav = Some(Cavitation {
                    release_pressure_pa: p0,
                    void_persistence: v,
                });
                what.warm.cavitation = true;
            }
            if let Some((_, hose)) = lim {
                inner.hose = hose;
            }
            search_inner(ctx, prob, what, (&plan.theta_ref, inner))
        })
        .collect();
    let mut best: Option<(Inner, [f64; NP], f64)> = None;
    let mut cavitation_limits = Vec::new();
    for r in searched {
        let r = r?;
        if plan.limits.len() > 1 {
            cavitation_limits.extend(r.0.cav.map(|c| (c, r.0.hose)));
        }
        if best.as_ref().is_none_or(|b| r.2 < b.2) {
            best = Some(r);
        }
    }
    let (inner, theta_ref, _) = best.expect("at least one limit");
    Ok((inner, theta_ref, cavitation_limits))
}

/// Fit the baseline plus `effects` to the training samples. Cavitation is fitted in both
/// limits (vaporous, void persistence 1; gaseous, 0) and the better one kept.
pub fn fit(ctx: &Context, effects: &[LibraryEffect]) -> Result<Fit> {
    fit_from(ctx, effects, Start::Cold)
}

/// The friction shape the force rows are built with: in the base only when it is not
/// searched (held by the context, or by the model `from` holds when it has Stribeck friction).
fn held_shape(ctx: &Context, effects: &[LibraryEffect], from: Start) -> Option<FrictionShape> {
    if searches(effects, InnerSearch::FrictionShape) {
        ctx.held_shape.or(match from {
            Start::Hold(f, _) if searches(&f.effects, InnerSearch::FrictionShape) => Some(f.shape),
            _ => None,
        })
    } else {
        Some(FrictionShape::default())
    }
}

/// Cross-validation over the training folds (nonlinear parameters at their full-data value):
/// the chi^2 of each fold under the fit to the other folds, summed.
fn cross_validated_chi2(lin: &Linear, free: &[usize]) -> Result<f64> {
    let mut cv = 0.0;
    for f in 0..FOLDS {
        if lin.folds[f].n == 0 {
            continue;
        }
        let mut rest = lin.total.clone();
        rest.add(&lin.folds[f], -1.0);
        let x = solve(free, &rest)?;
        cv += lin.folds[f].chi2(&x);
    }
    Ok(cv)
}

/// [`fit`] with the inner search started as `from` says.
pub fn fit_from(ctx: &Context, effects: &[LibraryEffect], from: Start) -> Result<Fit> {
    let status = status_for(ctx, effects);
    let base = shared_free_stats(ctx, &status, held_shape(ctx, effects, from));
    let prob: Problem = (&status, Some(&base));
    let plan = plan(ctx, prob, effects, from)?;
    let (inner, theta_ref, cavitation_limits) = search_limits(ctx, prob, &plan)?;
    let lin = linear(ctx, prob, &theta_ref, inner)?;
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    let chi2_train = lin.total.chi2(&lin.x);
    let cv = cross_validated_chi2(&lin, &free)?;
    let mut out = Fit {
        effects: effects.to_vec(),
        status,
        theta: lin.theta,
        std_err: [0.0; NP],
        release_pa: inner.cav.map(|c| c.release_pressure_pa),
        release_se_pa: None,
        void_persistence: inner.cav.map_or(1.0, |c| c.void_persistence),
        cavitation_limits,
        hose: inner.hose,
        tau_s: inner.tau,
        tau_se_s: None,
        chi2_train,
        n_train: lin.total.n,
        cv_chi2: cv,
        n_eff: lin.total.n as f64,
        n_params: free.len() + effects.iter().map(|e| e.inner_dof()).sum::<usize>(),
        shape: inner.shape,
        shape_se: [None; 2],
        states: lin.states,
        predictions: Vec::new(),
        heldout_rmse: [f64::NAN; NCH],
        train_rmse: [f64::NAN; NCH],
    };
    predict(ctx, &mut out);
    let searched = Searched {
        persistence: plan.limits.iter().flatten().next().map(|l| l.0),
        flow: plan.flow,
        shape: plan.shape,
        warm: plan.warm,
        compare: false,
    };
    standard_errors(
        ctx,
        (prob, searched),
        &mut out,
        &lin.total,
        inner,
        &theta_ref,
    );
    Ok(out)
}

/// Standard errors: s^2 (X'WX)^-1 for the coefficients, the curvature of chi^2 for the inner
/// parameters, both inflated by n / n_eff for correlated residuals.
fn standard_errors(
    ctx: &Context,
    (prob, searched): (Problem, Searched),
    out: &mut Fit,
    total: &Stats,
    inner: Inner,
    theta_ref: &[f64; NP],
) {
    let free: Vec<usize> = (0..NP).filter(|&j| prob.0[j] == Status::Free).collect();
    let m = free.len();
    let dof = (out.n_train as f64 - out.n_params as f64).max(1.0);
    // In noise units; never below 1: when the residual is below the noise floor (noise-free
    // data at NOISE_FLOOR_SHARE) the floor, not the residual, limits what can be resolved.
    let scale = ErrorScale {
        s2: (out.chi2_train / dof).max(1.0),
        infl: (out.n_train as f64 / out.n_eff).max(1.0),
    };
    if m > 0 {
        let a = DMatrix::from_fn(m, m, |i, j| total.xtx[i][j]);
        if let Ok(inv) = a.clone().pseudo_inverse(1e-12 * a.diagonal().max()) {
            for (c, &j) in free.iter().enumerate() {
                out.std_err[j] = (scale.s2 * scale.infl * inv[(c, c)].max(0.0)).sqrt();
            }
        }
    }
    inner_standard_errors(ctx, (prob, searched), out, (inner, theta_ref), scale);
}

/// How a fit's standard errors are scaled: the residual variance per sample in noise units
/// (never below 1) and the inflation n / n_eff for correlated residuals (never below 1).
#[derive(Debug, Clone, Copy)]
struct ErrorScale {
    s2: f64,
    infl: f64,
}

impl ErrorScale {
    /// The standard error of a parameter at `x` from the curvature of chi^2 `f` (central
    /// difference of step `h`); `None` where chi^2 is not convex there.
    fn curvature_se(self, f: &(dyn Fn(f64) -> f64 + Sync), x: f64, h: f64) -> Option<f64> {
        // The three trials in parallel (independent).
        let ((fm, f0), fp) = rayon::join(|| rayon::join(|| f(x - h), || f(x)), || f(x + h));
        self.curvature_from(fm, f0, fp, h)
    }

    /// [`Self::curvature_se`] from chi^2 at x - h, x and x + h.
    fn curvature_from(self, fm: f64, f0: f64, fp: f64, h: f64) -> Option<f64> {
        let d2 = (fp - 2.0 * f0 + fm) / (h * h);
        (d2 > 0.0).then(|| (2.0 * self.s2 * self.infl / d2).sqrt())
    }
}

/// Standard errors of the inner parameters searched (flow-meter time constant, release
/// pressure, friction shape), from the curvature of chi^2 at `inner` with the coefficients
/// re-solved from `theta_ref`.
fn inner_standard_errors(
    ctx: &Context,
    (prob, searched): (Problem, Searched),
    out: &mut Fit,
    (inner, theta_ref): (Inner, &[f64; NP]),
    scale: ErrorScale,
) {
    let curvature_se =
        |f: &(dyn Fn(f64) -> f64 + Sync), x: f64, h: f64| scale.curvature_se(f, x, h);
    // The time constant's and the shape's trials on the cheap trials of their searches (the
    // same chi^2 up to round-off: the chamber states at `theta_ref` held).
    if let (true, Some(t)) = (searched.flow, inner.tau) {
        if let Ok(trials) = FlowTrials::new(ctx, prob, theta_ref, inner) {
            let f = |x: f64| trials.chi2(x);
            let h = (0.01 * t).max(1e-3);
            out.tau_se_s = curvature_se(&f, t.max(h), h);
        }
    }
    if let (Some(_), Some(c)) = (searched.persistence, inner.cav) {
        let sweep = ClampSweep::new(ctx, theta_ref, inner.shape, c.void_persistence);
        let f = |x: f64| {
            let cav = Cavitation {
                release_pressure_pa: x,
                ..c
            };
            let inner = Inner {
                cav: Some(cav),
                ..inner
            };
            chi2_at_with(ctx, prob, inner, theta_ref, Some(&sweep))
        };
        let p = c.release_pressure_pa;
        out.release_se_pa = curvature_se(&f, p, 0.01 * p.max(100.0));
    }
    if searched.shape {
        out.shape_se = shape_standard_errors(ctx, prob, (inner, theta_ref), scale);
    }
}

/// The friction shape's standard errors (Stribeck, regularisation velocity) from the curvature
/// of chi^2 on the shape's cheap trials ([`ShapeTrials`], one trial at a time: they share
/// their factors' cache).
fn shape_standard_errors(
    ctx: &Context,
    prob: Problem,
    (inner, theta_ref): (Inner, &[f64; NP]),
    scale: ErrorScale,
) -> [Option<f64>; 2] {
    let Ok(trials) = ShapeTrials::new(ctx, prob, theta_ref, inner) else {
        return [None; 2];
    };
    let sh = inner.shape;
    let curvature = |f: &dyn Fn(f64) -> f64, x: f64, h: f64| {
        let (fm, f0, fp) = (f(x - h), f(x), f(x + h));
        scale.curvature_from(fm, f0, fp, h)
    };
    let f = |x: f64| {
        trials.chi2(FrictionShape {
            stribeck_velocity_m_s: x,
            ..sh
        })
    };
    let vs = sh.stribeck_velocity_m_s;
    let se_vs = curvature(&f, vs, 0.02 * vs);
    let f = |x: f64| {
        trials.chi2(FrictionShape {
            regularisation_velocity_m_s: x,
            ..sh
        })
    };
    let vr = sh.regularisation_velocity_m_s;
    let h = (0.02 * vr).max(1e-5);
    [se_vs, curvature(&f, vr.max(h), h)]
}

/// Fill in predictions, RMSEs and the effective sample count of a fit.
pub fn predict(ctx: &Context, fit: &mut Fit) {
    // Every channel of every run in parallel; the squared residuals are then summed run by
    // run in sample order (the same sums, in the same order, for any thread count).
    let jobs: Vec<(usize, Channel)> = (0..ctx.runs.len())
        .flat_map(|k| {
            let run = &ctx.runs[k];
            ctx.present
                .iter()
                .filter(move |ch| run.data.channels[ch.index()].is_some())
                .map(move |&ch| (k, ch))
        })
        .collect();
    let done: Vec<(Vec<f64>, f64)> = jobs
        .par_iter()
        .map(|&(k, ch)| predict_channel(&ctx.runs[k], &fit.states[k], ch, &fit.theta))
        .collect();
    let mut preds: Vec<[Option<Vec<f64>>; NCH]> =
        (0..ctx.runs.len()).map(|_| Default::default()).collect();
    let mut sums = [ChannelSums::default(); NCH];
    let mut n_eff = 0.0;
    for (&(k, ch), (out, n)) in jobs.iter().zip(done) {
        sums[ch.index()].add_run(&ctx.runs[k], ch, &out);
        n_eff += n;
        preds[k][ch.index()] = Some(out);
    }
    fit.predictions = preds;
    let rmse = |sse: f64, n: usize| {
        if n > 0 {
            (sse / n as f64).sqrt()
        } else {
            f64::NAN
        }
    };
    for (c, s) in sums.iter().enumerate() {
        fit.heldout_rmse[c] = rmse(s.hold_sse, s.hold_n);
        fit.train_rmse[c] = rmse(s.train_sse, s.train_n);
    }
    fit.n_eff = n_eff.max(1.0);
}

/// Squared residuals and counts of one channel, held out and training.
#[derive(Debug, Clone, Copy, Default)]
struct ChannelSums {
    hold_sse: f64,
    hold_n: usize,
    train_sse: f64,
    train_n: usize,
}

impl ChannelSums {
    /// Add the squared residuals of channel `ch` of `run` predicted as `pred`.
    fn add_run(&mut self, run: &PreparedRun, ch: Channel, pred: &[f64]) {
        let y = run.data.channels[ch.index()].as_deref().unwrap_or(&[]);
        for (i, (&yi, &v)) in y.iter().zip(pred).enumerate() {
            if run.near_reversal[i] {
                continue;
            }
            let e = yi - v;
            match run.split[i] {
                Split::Holdout => {
                    self.hold_sse += e * e;
                    self.hold_n += 1;
                }
                Split::Train(_) => {
                    self.train_sse += e * e;
                    self.train_n += 1;
                }
            }
        }
    }
}

/// The prediction of channel `ch` of `run` at `theta`, and the effective sample count of its
/// training residual.
fn predict_channel(
    run: &PreparedRun,
    st: &RunState,
    ch: Channel,
    theta: &[f64; NP],
) -> (Vec<f64>, f64) {
    let y = run.data.channels[ch.index()].as_deref().unwrap_or(&[]);
    let out = predictions(run, st, ch, theta);
    let train_res: Vec<f64> = y
        .iter()
        .zip(&out)
        .enumerate()
        .filter(|&(i, _)| !run.near_reversal[i] && matches!(run.split[i], Split::Train(_)))
        .map(|(_, (&yi, &v))| yi - v)
        .collect();
    let n_eff = effective_count(train_res.len(), autocorrelation(&train_res, 1));
    (out, n_eff)
}

/// Unconstrained baseline (c_visc and 1/C^2 free of bounds) for the plausibility checks:
/// returns (c_visc, C_orifice or NaN when 1/C^2 <= 0).
pub fn unconstrained_baseline(ctx: &Context) -> Result<(f64, f64)> {
    let status = status_for(ctx, &[]);
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    let states: Vec<RunState> = ctx
        .runs
        .iter()
        .map(|r| {
            let mut st = run_state(
                r,
                &ctx.base,
                &ctx.fluid,
                &[0.0; NP],
                (ctx.known_cavitation, FrictionShape::default()),
                None,
            );
            st.hose = ctx.known_hose;
            st
        })
        .collect();
    let folds = accumulate(ctx, &status, &free, &states, None);
    let mut total = Stats::new(free.len());
    for f in &folds {
        total.add(f, 1.0);
    }
    let q: Vec<f64> = total.xty.iter().map(|v| -v).collect();
    let x = solve_bounded_ls(&total.xtx, &q, &vec![false; free.len()])?;
    let t = full_theta(&status, &free, &x);
    let u = t[Param::InvC2.index()];
    Ok((
        t[Param::Damping.index()],
        if u > 0.0 { 1.0 / u.sqrt() } else { f64::NAN },
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::Cell;

    /// `f` counting its evaluations.
    fn counted(f: impl Fn(f64) -> f64) -> (impl Fn(f64) -> f64, std::rc::Rc<Cell<usize>>) {
        let n = std::rc::Rc::new(Cell::new(0));
        let m = n.clone();
        (
            move |x| {
                m.set(m.get() + 1);
                f(x)
            },
            n,
        )
    }

    #[test]
    fn a_search_finds_an_interior_minimum_to_a_tenth_of_its_resolution() {
        // chi^2 = ((x - 0.3137) / 0.01)^2 + 40: a standard error of 0.01 sqrt 2.
        let (f, n) = counted(|x: f64| ((x - 0.3137) / 0.01).powi(2) + 40.0);
        let (x, fx) = search_1d(&f, 0.0, 1.0, 16);
        assert!((x - 0.3137).abs() < 1e-3, "{x}");
        assert!((fx - 40.0).abs() < 1e-2);
        // The grid's 17 points and the parabola's vertex (a parabola: found at once).
        assert!(n.get() <= 19, "{} evaluations", n.get());
        // From a warm start two windows away: the window moves, then refines.
        let x = search_window(&f, 0.42, 0.05, (0.0, 1.0));
        assert!((x - 0.3137).abs() < 1e-3, "{x}");
    }

    #[test]
    fn a_minimum_at_a_bound_is_the_bound_without_refinement() {
        // Rising from the lower bound: the grid's points only.
        let (f, n) = counted(|x: f64| 3.0 * x + (x - 0.2).powi(2));
        let (x, _) = search_1d(&f, 0.0, 1.0, 16);
        assert_eq!((x, n.get()), (0.0, 17));
        // Falling to the upper bound of a window: its points only.
        let (g, m) = counted(|x: f64| -x.powi(3));
        assert_eq!(search_window(&g, 0.9, 0.1, (0.0, 1.0)), 1.0);
        assert_eq!(m.get(), WINDOW_INTERVALS + 1, "the window's points only");
        // A minimum just inside the bound is refined (the slope at the end points downhill
        // inwards).
        let h = |x: f64| ((x - 0.01) / 0.02).powi(2);
        let (x, _) = search_1d(&h, 0.0, 1.0, 16);
        assert!((x - 0.01).abs() < 2e-3, "{x}");
    }
}

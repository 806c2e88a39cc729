//! Fitting one model (the baseline plus a set of library effects) to the training samples.
//!
//! All channels present are fitted jointly, each weighted by 1/sigma^2 with sigma its noise
//! floor, so that chi^2 = sum (residual / sigma)^2. The linear coefficients are a bounded
//! least-squares QP ([`super::qp`]); the inner nonlinear parameters (cavitation release
//! pressure, flow-meter time constant) are found by a grid scan followed by argmin's `BrentOpt`
//! on the bracket around the best grid point, the linear coefficients being re-solved at each
//! trial value. Cavitation's chamber states depend on the coefficients, so that search is
//! repeated once with the updated coefficients (a fixed-point sweep).

use super::campaign::{Campaign, Channel};
use super::library::LibraryEffect;
use super::model::{
    first_order_lag, prepare, row, run_state, Geometry, Param, PreparedRun, RunState, Split, FOLDS,
    NCH, NP,
};
use super::qp::solve_bounded_ls;
use super::stats::{autocorrelation, effective_count, noise_sigma, rms};
use crate::error::Result;
use crate::pump::{ChamberRole, FluidParams, PumpParams};
use argmin::core::{CostFunction, Executor};
use argmin::solver::brent::BrentOpt;
use nalgebra::DMatrix;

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
    pub geo: Geometry,
    pub runs: Vec<PreparedRun>,
    /// Channels present in at least one run.
    pub present: Vec<Channel>,
    /// Noise floor per channel (pooled over runs) [SI].
    pub sigma: [f64; NCH],
    /// Smallest noise floor per channel: [`NOISE_FLOOR_SHARE`] of the channel's RMS.
    pub sigma_floor: [f64; NCH],
    /// Coefficients held fixed by the campaign (given keys and known effects).
    pub fixed: [Option<f64>; NP],
    /// Known cavitation (held fixed).
    pub known_release_pa: Option<f64>,
    /// Library effects given in the campaign's `[effects]` (not candidates).
    pub known: Vec<LibraryEffect>,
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
        let mut runs: Vec<PreparedRun> = c
            .runs
            .iter()
            .cloned()
            .map(|r| prepare(r, &c.fluid))
            .collect();
        hold_out_whole_runs_if_needed(&mut runs);
        let present: Vec<Channel> = Channel::ALL
            .into_iter()
            .filter(|ch| runs.iter().any(|r| r.data.channels[ch.index()].is_some()))
            .collect();
        let mut sigma = [0.0; NCH];
        let mut floor = [0.0; NCH];
        for ch in &present {
            let (mut num, mut den, mut scale) = (0.0, 0.0, 0.0f64);
            for r in &runs {
                if let Some(y) = &r.data.channels[ch.index()] {
                    let s = noise_sigma(y);
                    num += s * s * y.len() as f64;
                    den += y.len() as f64;
                    scale = scale.max(rms(y));
                }
            }
            // Floor for noise-free data (see NOISE_FLOOR_SHARE).
            floor[ch.index()] = (NOISE_FLOOR_SHARE * scale).max(1e-300);
            sigma[ch.index()] = (num / den).sqrt().max(floor[ch.index()]);
        }
        let mut fixed = [None; NP];
        fixed[Param::Damping.index()] = c.fixed_damping_n_s_m;
        fixed[Param::InvC2.index()] = c.fixed_orifice_coefficient.map(|v| 1.0 / (v * v));
        let mut known = Vec::new();
        let e = &c.known_effects;
        if let Some(f) = e.fluid_inertia {
            fixed[Param::InletLength.index()] = Some(f.inlet_hose_length_m);
            fixed[Param::OutletLength.index()] = Some(f.outlet_hose_length_m);
            known.push(LibraryEffect::FluidInertia);
        }
        if let Some(f) = e.coulomb_friction {
            fixed[Param::Friction.index()] = Some(f.force_n);
            known.push(LibraryEffect::CoulombFriction);
        }
        if let Some(v) = e.valve_cracking {
            fixed[Param::Cracking.index()] = Some(v.cracking_pressure_pa);
            known.push(LibraryEffect::ValveCracking);
        }
        if e.cavitation.is_some() {
            known.push(LibraryEffect::Cavitation);
        }
        Context {
            base: c.params.clone(),
            fluid: c.fluid.clone(),
            geo: Geometry::new(&c.params, &c.fluid),
            runs,
            present,
            sigma,
            sigma_floor: floor,
            fixed,
            known_release_pa: e.cavitation.map(|c| c.release_pressure_pa),
            known,
        }
    }

    /// Re-estimate the noise floors from the second differences of `fit`'s residuals (which
    /// removes the curvature of the signal itself from the estimate).
    pub fn refine_noise(&mut self, fit: &Fit) {
        for ch in self.present.clone() {
            let (mut num, mut den) = (0.0, 0.0);
            for r in 0..self.runs.len() {
                if let Some(res) = fit.residual(self, r, ch) {
                    let s = noise_sigma(&res);
                    num += s * s * res.len() as f64;
                    den += res.len() as f64;
                }
            }
            if den > 0.0 {
                self.sigma[ch.index()] = (num / den).sqrt().max(self.sigma_floor[ch.index()]);
            }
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
    fn new(m: usize) -> Self {
        Stats {
            xtx: vec![vec![0.0; m]; m],
            xty: vec![0.0; m],
            yty: 0.0,
            n: 0,
        }
    }

    fn add(&mut self, o: &Stats, sign: f64) {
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

/// A fitted model.
#[derive(Debug, Clone)]
pub struct Fit {
    pub effects: Vec<LibraryEffect>,
    pub status: [Status; NP],
    pub theta: [f64; NP],
    pub std_err: [f64; NP],
    pub release_pa: Option<f64>,
    pub release_se_pa: Option<f64>,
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

    /// C_orifice.
    pub fn orifice_coefficient(&self) -> f64 {
        1.0 / self.theta[Param::InvC2.index()].max(1e-300).sqrt()
    }

    pub fn orifice_coefficient_se(&self) -> f64 {
        let u = self.theta[Param::InvC2.index()].max(1e-300);
        0.5 * u.powf(-1.5) * self.std_err[Param::InvC2.index()]
    }
}

fn full_theta(status: &[Status; NP], free: &[usize], x: &[f64]) -> [f64; NP] {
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

/// Accumulate per-fold and hold-out statistics.
fn accumulate(
    ctx: &Context,
    status: &[Status; NP],
    free: &[usize],
    states: &[RunState],
    release: Option<f64>,
) -> (Vec<Stats>, Stats) {
    let m = free.len();
    let mut folds = vec![Stats::new(m); FOLDS];
    let mut hold = Stats::new(m);
    for (run, st) in ctx.runs.iter().zip(states) {
        for ch in &ctx.present {
            let Some(y) = &run.data.channels[ch.index()] else {
                continue;
            };
            let w = 1.0 / ctx.sigma[ch.index()].powi(2);
            for i in 0..y.len() {
                if run.near_reversal[i] {
                    continue;
                }
                let (mut known, r) = row(&ctx.geo, run, st, release, *ch, i);
                for j in 0..NP {
                    if let Status::Fixed(v) = status[j] {
                        known += r[j] * v;
                    }
                }
                let target = y[i] - known;
                let s = match run.split[i] {
                    Split::Train(f) => &mut folds[f],
                    Split::Holdout => &mut hold,
                };
                s.n += 1;
                s.yty += w * target * target;
                for (a, &ja) in free.iter().enumerate() {
                    let xa = r[ja];
                    if xa == 0.0 {
                        continue;
                    }
                    s.xty[a] += w * xa * target;
                    for (b, &jb) in free.iter().enumerate().skip(a) {
                        s.xtx[a][b] += w * xa * r[jb];
                    }
                }
            }
        }
    }
    for s in folds.iter_mut().chain(std::iter::once(&mut hold)) {
        for a in 0..m {
            for b in 0..a {
                s.xtx[a][b] = s.xtx[b][a];
            }
        }
    }
    (folds, hold)
}

fn solve(free: &[usize], s: &Stats) -> Result<Vec<f64>> {
    let q: Vec<f64> = s.xty.iter().map(|v| -v).collect();
    let nonneg: Vec<bool> = free.iter().map(|&j| Param::ALL[j].nonnegative()).collect();
    solve_bounded_ls(&s.xtx, &q, &nonneg)
}

struct Linear {
    theta: [f64; NP],
    folds: Vec<Stats>,
    total: Stats,
    x: Vec<f64>,
    states: Vec<RunState>,
}

fn linear(
    ctx: &Context,
    status: &[Status; NP],
    theta_ref: &[f64; NP],
    release: Option<f64>,
    tau: Option<f64>,
) -> Result<Linear> {
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    let states: Vec<RunState> = ctx
        .runs
        .iter()
        .map(|r| {
            let mut st = run_state(r, &ctx.base, &ctx.fluid, theta_ref, release, tau);
            resolve_ambiguous(ctx, r, &mut st, theta_ref, release, tau);
            st
        })
        .collect();
    let (folds, _hold) = accumulate(ctx, status, &free, &states, release);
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

/// At a sample next to a predicted clamp start or void collapse the state is not determined
/// (the collapse instant moves by a sample with the smallest change of the void volume): the
/// sample takes whichever of its own and its neighbours' chamber roles fits the pressure and
/// force channels best at `theta`. Choosing among the neighbours' states (rather than leaving
/// the sample out) keeps the sample set the same for every model, so a spurious clamp cannot
/// gain by dropping noisy samples.
fn resolve_ambiguous(
    ctx: &Context,
    run: &PreparedRun,
    st: &mut RunState,
    theta: &[f64; NP],
    release: Option<f64>,
    tau: Option<f64>,
) {
    let n = st.roles.len();
    if !st.ambiguous.iter().any(|&a| a) {
        return;
    }
    let original = st.roles.clone();
    let mut changed = false;
    for i in 0..n {
        if !st.ambiguous[i] || run.near_reversal[i] {
            continue;
        }
        let mut cands = vec![original[i]];
        if i > 0 {
            cands.push(original[i - 1]);
        }
        if i + 1 < n {
            cands.push(original[i + 1]);
        }
        let mut best = (f64::INFINITY, original[i]);
        for c in cands {
            st.roles[i] = c;
            let mut cost = 0.0;
            for ch in &ctx.present {
                if *ch == Channel::Flow {
                    continue;
                }
                let Some(y) = &run.data.channels[ch.index()] else {
                    continue;
                };
                let (known, r) = row(&ctx.geo, run, st, release, *ch, i);
                let pred = known + r.iter().zip(theta).map(|(a, b)| a * b).sum::<f64>();
                cost += ((y[i] - pred) / ctx.sigma[ch.index()]).powi(2);
            }
            if cost < best.0 {
                best = (cost, c);
            }
        }
        st.roles[i] = best.1;
        if best.1 != original[i] {
            // Delivered flow of the chosen state: nothing while the discharging chamber's
            // void collapses, the swept flow once it has.
            let v = run.velocity_m_s[i];
            let dis = if v >= 0.0 { 0 } else { 1 };
            st.flow_true[i] = if best.1[dis] == ChamberRole::Clamped {
                0.0
            } else {
                ctx.geo.areas[dis] * v.abs()
            };
            changed = true;
        }
    }
    if changed {
        st.flow_lagged = first_order_lag(&run.data.time_s, &st.flow_true, tau.unwrap_or(0.0));
    }
}

struct Wrap<'a>(&'a dyn Fn(f64) -> f64);

impl CostFunction for Wrap<'_> {
    type Param = f64;
    type Output = f64;
    fn cost(&self, x: &f64) -> std::result::Result<f64, argmin::core::Error> {
        Ok((self.0)(*x))
    }
}

/// Grid scan of `f` on [lo, hi], then Brent on the bracket around the best grid point.
pub fn search_1d(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, grid: usize) -> (f64, f64) {
    let xs: Vec<f64> = (0..=grid)
        .map(|k| lo + (hi - lo) * k as f64 / grid as f64)
        .collect();
    let fs: Vec<f64> = xs.iter().map(|&x| f(x)).collect();
    let mut k = 0;
    for j in 1..fs.len() {
        if fs[j] < fs[k] {
            k = j;
        }
    }
    let (a, b) = (xs[k.saturating_sub(1)], xs[(k + 1).min(grid)]);
    let mut best = (xs[k], fs[k]);
    let solver = BrentOpt::new(a, b).set_tolerance(1e-8, 1e-6 * (hi - lo));
    if let Ok(res) = Executor::new(Wrap(f), solver)
        .configure(|s| s.max_iters(40))
        .run()
    {
        if let Some(x) = res.state().best_param {
            if res.state().best_cost < best.1 {
                best = (x, res.state().best_cost);
            }
        }
    }
    best
}

/// Fit the baseline plus `effects` to the training samples.
pub fn fit(ctx: &Context, effects: &[LibraryEffect]) -> Result<Fit> {
    let status = status_for(ctx, effects);
    let has_cav = effects.contains(&LibraryEffect::Cavitation);
    let has_flow = effects.contains(&LibraryEffect::Flowmeter);
    let mut release = ctx.known_release_pa;
    let mut tau: Option<f64> = if has_flow { Some(0.0) } else { None };
    let mut theta_ref = linear(ctx, &status, &[0.0; NP], release, tau)?.theta;
    if ctx.known_release_pa.is_some() {
        theta_ref = linear(ctx, &status, &theta_ref, release, tau)?.theta;
    }
    let chi2_at = |rel: Option<f64>, tau: Option<f64>, tr: &[f64; NP]| -> f64 {
        match linear(ctx, &status, tr, rel, tau) {
            Ok(l) => l.total.chi2(&l.x),
            Err(_) => f64::INFINITY,
        }
    };
    let (rel_lo, rel_hi) = (
        ctx.fluid.vapour_pressure_pa,
        0.95 * ctx.fluid.atmospheric_pressure_pa,
    );
    let (tau_lo, tau_hi) = (
        0.0,
        LibraryEffect::Flowmeter.nonlinear().map_or(3.0, |n| n.2),
    );
    let sweeps = if has_cav {
        2
    } else if has_flow {
        1
    } else {
        0
    };
    for _ in 0..sweeps {
        if has_flow {
            let tr = theta_ref;
            let f = |t: f64| chi2_at(release, Some(t), &tr);
            tau = Some(search_1d(&f, tau_lo, tau_hi, 30).0);
        }
        if has_cav {
            let tr = theta_ref;
            let f = |p: f64| chi2_at(Some(p), tau, &tr);
            release = Some(search_1d(&f, rel_lo, rel_hi, 24).0);
        }
        theta_ref = linear(ctx, &status, &theta_ref, release, tau)?.theta;
    }
    let lin = linear(ctx, &status, &theta_ref, release, tau)?;
    let free: Vec<usize> = (0..NP).filter(|&j| status[j] == Status::Free).collect();
    let chi2_train = lin.total.chi2(&lin.x);
    // Cross-validation over the training folds (nonlinear parameters at their full-data value).
    let mut cv = 0.0;
    for f in 0..FOLDS {
        if lin.folds[f].n == 0 {
            continue;
        }
        let mut rest = lin.total.clone();
        rest.add(&lin.folds[f], -1.0);
        let x = solve(&free, &rest)?;
        cv += lin.folds[f].chi2(&x);
    }
    let mut out = Fit {
        effects: effects.to_vec(),
        status,
        theta: lin.theta,
        std_err: [0.0; NP],
        release_pa: release,
        release_se_pa: None,
        tau_s: tau,
        tau_se_s: None,
        chi2_train,
        n_train: lin.total.n,
        cv_chi2: cv,
        n_eff: lin.total.n as f64,
        n_params: free.len() + has_cav as usize + has_flow as usize,
        states: lin.states,
        predictions: Vec::new(),
        heldout_rmse: [f64::NAN; NCH],
        train_rmse: [f64::NAN; NCH],
    };
    predict(ctx, &mut out);
    // Standard errors: s^2 (X'WX)^-1, inflated by n / n_eff for correlated residuals.
    let m = free.len();
    let dof = (out.n_train as f64 - out.n_params as f64).max(1.0);
    // In noise units; never below 1: when the residual is below the noise floor (noise-free
    // data at NOISE_FLOOR_SHARE) the floor, not the residual, limits what can be resolved.
    let s2 = (chi2_train / dof).max(1.0);
    let infl = (out.n_train as f64 / out.n_eff).max(1.0);
    if m > 0 {
        let a = DMatrix::from_fn(m, m, |i, j| lin.total.xtx[i][j]);
        if let Ok(inv) = a.clone().pseudo_inverse(1e-12 * a.diagonal().max()) {
            for (c, &j) in free.iter().enumerate() {
                out.std_err[j] = (s2 * infl * inv[(c, c)].max(0.0)).sqrt();
            }
        }
    }
    let curvature_se = |f: &dyn Fn(f64) -> f64, x: f64, h: f64| -> Option<f64> {
        let (fm, f0, fp) = (f(x - h), f(x), f(x + h));
        let d2 = (fp - 2.0 * f0 + fm) / (h * h);
        (d2 > 0.0).then(|| (2.0 * s2 * infl / d2).sqrt())
    };
    if let (true, Some(t)) = (has_flow, tau) {
        let f = |x: f64| chi2_at(release, Some(x), &theta_ref);
        let h = (0.01 * t).max(1e-3);
        out.tau_se_s = curvature_se(&f, t.max(h), h);
    }
    if let (true, Some(p)) = (has_cav, release) {
        let f = |x: f64| chi2_at(Some(x), tau, &theta_ref);
        out.release_se_pa = curvature_se(&f, p, 0.01 * p.max(100.0));
    }
    Ok(out)
}

/// Fill in predictions, RMSEs and the effective sample count of a fit.
pub fn predict(ctx: &Context, fit: &mut Fit) {
    let mut preds = Vec::with_capacity(ctx.runs.len());
    let mut hold_sse = [0.0; NCH];
    let mut hold_n = [0usize; NCH];
    let mut train_sse = [0.0; NCH];
    let mut train_n = [0usize; NCH];
    let mut n_eff = 0.0;
    for (run, st) in ctx.runs.iter().zip(&fit.states) {
        let mut p: [Option<Vec<f64>>; NCH] = Default::default();
        for ch in &ctx.present {
            let Some(y) = &run.data.channels[ch.index()] else {
                continue;
            };
            let mut out = Vec::with_capacity(y.len());
            let mut train_res = Vec::new();
            for i in 0..y.len() {
                let (known, r) = row(&ctx.geo, run, st, fit.release_pa, *ch, i);
                let v = known
                    + r.iter()
                        .zip(fit.theta.iter())
                        .map(|(a, b)| a * b)
                        .sum::<f64>();
                let e = y[i] - v;
                out.push(v);
                if run.near_reversal[i] {
                    continue;
                }
                match run.split[i] {
                    Split::Holdout => {
                        hold_sse[ch.index()] += e * e;
                        hold_n[ch.index()] += 1;
                    }
                    Split::Train(_) => {
                        train_sse[ch.index()] += e * e;
                        train_n[ch.index()] += 1;
                        train_res.push(e);
                    }
                }
            }
            n_eff += effective_count(train_res.len(), autocorrelation(&train_res, 1));
            p[ch.index()] = Some(out);
        }
        preds.push(p);
    }
    fit.predictions = preds;
    for c in 0..NCH {
        fit.heldout_rmse[c] = if hold_n[c] > 0 {
            (hold_sse[c] / hold_n[c] as f64).sqrt()
        } else {
            f64::NAN
        };
        fit.train_rmse[c] = if train_n[c] > 0 {
            (train_sse[c] / train_n[c] as f64).sqrt()
        } else {
            f64::NAN
        };
    }
    fit.n_eff = n_eff.max(1.0);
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
            run_state(
                r,
                &ctx.base,
                &ctx.fluid,
                &[0.0; NP],
                ctx.known_release_pa,
                None,
            )
        })
        .collect();
    let (folds, _) = accumulate(ctx, &status, &free, &states, ctx.known_release_pa);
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

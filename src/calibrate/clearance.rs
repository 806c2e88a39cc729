//! Calibrating a clearance seal (`[pump.seal] kind = "clearance"`, issue 23 item 5): a ringless
//! piston in an annular gap of radial clearance h, with a rod seal (`crate::pump::seal`).
//!
//! The gap acts in two ways, and both carry h:
//! - the Couette damping mu pi D L / h, linear in 1/h, adds to the rod seal's damping in the
//!   force rows (the fitted total c);
//! - the leak Q = G dp, G = pi D h^3 (1 + 1.5 e^2) / (12 mu L), takes flow from the
//!   discharging to the filling chamber: the delivered flow falls by Q, each chamber's valve
//!   passes less, so the chamber pressures and the pressure force change too
//!   (`crate::pump::leak`, the pump's own law).
//!
//! For a trial h, the leak's change of every channel is computed from the pump's law at the
//! current coefficients (C_orifice and the cracking pressure set the chamber pressures the leak
//! solves with) and taken off the measured channels; the lumped model (the fixed seal) is then
//! fitted to the rest by the usual selection. Like the other inner parameters, h is searched
//! by a grid scan and Brent ([`super::fit::search_1d`], [`super::fit::search_window`], on
//! log10 h) with the coefficients re-solved at each trial, the leak's change updated from them
//! in a second sweep (a fixed point: the leak depends on C_orifice only through the chamber
//! pressures it solves with).
//!
//! Three estimates are reported ([`super::seals::ClearanceFit`]):
//! - **leak**: h from the leak alone, the damping c free;
//! - **force**: h from the Couette damping alone, mu pi D L / (c - c'_r pi d), c fitted with
//!   the leak at its own estimate and the rod seal's damping held at the file's value;
//! - **joint** (the answer): the damping tied to h, c = mu pi D L / h + c'_r pi d, so both
//!   the force and the leak judge h.
//!
//! When the force and leak estimates differ by more than [`DISAGREEMENT_Z`] standard errors
//! the seal is not the clean annulus of the law (a finding). The gap length L, the
//! eccentricity e, the viscosity mu and the rod seal's damping are held at the campaign file's
//! values: one geometry gives G ~ h^3 / L and c ~ L / h, so h is identified only with them
//! known. Fluid inertia and cavitation are not candidates: the leaking chamber law does not
//! solve them (docs/seals.md).

use super::campaign::{Campaign, Channel};
use super::findings::Finding;
use super::fit::{fit_from, search_1d, search_window, Fit, Start};
use super::library::LibraryEffect;
use super::linear::Context;
use super::model::{first_order_lag, pump_for, FrictionShape, Param, NCH, NP};
use super::seals::{ClearanceEstimate, ClearanceFit};
use super::select::{select_with_noise_refinement, Progress, Selection};
use crate::error::{Error, Result};
use crate::pump::seal::{ClearanceSeal, Seal, LAMINAR_GAP_REYNOLDS};
use crate::pump::{Direction, Pump};
use rayon::prelude::*;
use std::path::Path;

/// The range h is searched in [m]: 2 um up to 1 mm (or [`MAX_SEARCH_OVER_BORE`] of the bore,
/// whichever is smaller), on a logarithmic grid of [`GRID`] points.
pub const CLEARANCE_SEARCH_M: (f64, f64) = (2e-6, 1e-3);

/// A fitted gap within this factor of an end of the search range is at the limit (flagged).
const SEARCH_LIMIT_FACTOR: f64 = 1.02;
/// The largest clearance searched as a share of the bore (the pump's own limit, h << D).
const MAX_SEARCH_OVER_BORE: f64 = 0.05;
const GRID: usize = 24;
pub use super::seals::DISAGREEMENT_Z;

/// The effects a clearance campaign does not try: the leaking chamber law has no fluid inertia
/// and no cavitation (docs/seals.md).
pub const EXCLUDED: [LibraryEffect; 2] = [LibraryEffect::FluidInertia, LibraryEffect::Cavitation];

/// The columns that see the leak: without one of them the leak is not identified.
const LEAK_COLUMNS: [Channel; 3] = [Channel::Flow, Channel::P1, Channel::P2];

/// The clearance search on one campaign: the context with the measured channels as read, and
/// the file's seal.
struct Search<'a> {
    raw: &'a Context,
    seal: ClearanceSeal,
    range_log: (f64, f64),
}

impl Search<'_> {
    /// The file's seal with clearance `h`.
    fn seal_at(&self, h: f64) -> ClearanceSeal {
        ClearanceSeal {
            clearance_m: h,
            ..self.seal
        }
    }

    /// The damping the seal gives at clearance `h`: Couette plus the rod seal's [N s/m].
    fn damping(&self, h: f64) -> f64 {
        let p = &self.raw.base;
        Seal::Clearance(self.seal_at(h)).damping_n_s_m(p.piston_diameter_m, p.rod_diameter_m)
    }

    /// The context with the leak at clearance `h` taken off the measured channels, the leak
    /// solved at the coefficients of `at` (and, with `tie`, the damping held at the seal's).
    fn corrected(&self, h: f64, at: &Fit, tie: bool) -> Context {
        let mut ctx = self.raw.clone();
        let seal = self.seal_at(h);
        let deltas: Vec<[Option<Vec<f64>>; NCH]> = (0..ctx.runs.len())
            .into_par_iter()
            .map(|r| leak_deltas(self.raw, r, &seal, &at.theta, at.tau_s))
            .collect();
        for (run, d) in ctx.runs.iter_mut().zip(deltas) {
            for (y, d) in run.data.channels.iter_mut().zip(d) {
                if let (Some(y), Some(d)) = (y.as_mut(), d) {
                    y.iter_mut().zip(d).for_each(|(y, d)| *y -= d);
                }
            }
        }
        if tie {
            ctx.fixed[Param::Damping.index()] = Some(self.damping(h));
        }
        ctx.fresh_cache()
    }

    /// How many standard errors the damping `fit` found (the leak at `h` taken off) is from
    /// the seal's damping at `h` (Couette plus the rod seal's), the error of h (`se`) carried
    /// through the Couette term: the force and the leak compared on h, in the damping.
    fn disagreement(&self, h: f64, se: Option<f64>, fit: &Fit) -> Option<f64> {
        let j = Param::Damping.index();
        let (c, c_se) = (fit.theta[j], fit.std_err[j]);
        let rod = self.damping(f64::INFINITY);
        let slope = (self.damping(h) - rod) / h; // |d(couette)/dh|
        let var = c_se * c_se + (slope * se?).powi(2);
        (var > 0.0).then(|| (c - self.damping(h)).abs() / var.sqrt())
    }

    /// The model `effects` fitted at clearance `h`, the leak solved at `at`'s coefficients.
    fn fit_at(&self, h: f64, effects: &[LibraryEffect], at: &Fit, tie: bool) -> Result<Fit> {
        let ctx = self.corrected(h, at, tie);
        let start = if effects.is_empty() {
            Start::Cold
        } else {
            Start::Near(at)
        };
        fit_from(&ctx, effects, start)
    }

    /// h of the model `effects` (with `tie`, the damping held at the seal's): two sweeps of
    /// a 1-D search on log10 h, the leak re-solved at the coefficients of the first sweep's
    /// optimum; a grid over the whole range when `start` is `None`, else near it. Returns
    /// h, its standard error (the curvature of chi^2) and the fit there.
    fn search(
        &self,
        effects: &[LibraryEffect],
        tie: bool,
        start: Option<f64>,
        prior: &Fit,
    ) -> Result<(f64, Option<f64>, Fit)> {
        let (lo, hi) = self.range_log;
        let step = (hi - lo) / GRID as f64;
        let mut at = prior.clone();
        let mut x = start.map(f64::log10);
        for _ in 0..2 {
            let f = |x: f64| {
                self.fit_at(10f64.powf(x), effects, &at, tie)
                    .map_or(f64::INFINITY, |f| f.chi2_train)
            };
            x = Some(match x {
                None => search_1d(&f, lo, hi, GRID).0,
                Some(x0) => search_window(&f, x0, 2.0 * step, (lo, hi)),
            });
            at = self.fit_at(10f64.powf(x.unwrap_or(lo)), effects, &at, tie)?;
        }
        let h = 10f64.powf(x.unwrap_or(lo));
        let f = |h: f64| {
            self.fit_at(h, effects, &at, tie)
                .map_or(f64::INFINITY, |f| f.chi2_train)
        };
        Ok((h, curvature_se(&f, h, 0.01 * h, &at), at))
    }
}

/// The standard error of a parameter at `x` from the curvature of chi^2 `f` (central
/// difference of step `dx`), scaled as the fit's inner parameters are (`super::fit`): the
/// residual variance in noise units and the inflation n / n_eff, each at least 1. `None`
/// where chi^2 is not convex there.
fn curvature_se(f: &dyn Fn(f64) -> f64, x: f64, dx: f64, fit: &Fit) -> Option<f64> {
    let dof = (fit.n_train as f64 - fit.n_params as f64 - 1.0).max(1.0);
    let s2 = (fit.chi2_train / dof).max(1.0);
    let infl = (fit.n_train as f64 / fit.n_eff).max(1.0);
    let d2 = (f(x + dx) - 2.0 * f(x) + f(x - dx)) / (dx * dx);
    (d2 > 0.0 && d2.is_finite()).then(|| (2.0 * s2 * infl / d2).sqrt())
}

/// The leak's change of each channel of run `r` at clearance seal `seal`, coefficients
/// `theta` and flow-meter lag `tau_s`: the leaking pump's value minus the sealed pump's (the
/// pump's own law, `Pump::leak_flow`); `None` for the hose pressures (no column inertia with a
/// clearance seal, so the leak does not reach them) and absent channels.
fn leak_deltas(
    ctx: &Context,
    r: usize,
    seal: &ClearanceSeal,
    theta: &[f64; NP],
    tau_s: Option<f64>,
) -> [Option<Vec<f64>>; NCH] {
    let run = &ctx.runs[r];
    let heads = run.data.heads;
    let inner = (None, FrictionShape::default());
    let sealed = pump_for(&ctx.base, &ctx.fluid, heads, theta, inner);
    let mut leaky_params = ctx.base.clone();
    leaky_params.seal = Seal::Clearance(*seal);
    let leaky = pump_for(&leaky_params, &ctx.fluid, heads, theta, inner);
    let n = run.velocity_m_s.len();
    let (mut force, mut p1, mut p2, mut flow) = (
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
        Vec::with_capacity(n),
    );
    for (&v, &a) in run.velocity_m_s.iter().zip(&run.acceleration_m_s2) {
        let d = sample_delta(&sealed, &leaky, v, a);
        force.push(d[0]);
        p1.push(d[1]);
        p2.push(d[2]);
        flow.push(d[3]);
    }
    let gain = theta[Param::FlowGain.index()];
    let flow: Vec<f64> = first_order_lag(&run.data.time_s, &flow, tau_s.unwrap_or(0.0))
        .into_iter()
        .map(|q| gain * q)
        .collect();
    let mut out: [Option<Vec<f64>>; NCH] = Default::default();
    for (ch, d) in [
        (Channel::Force, force),
        (Channel::P1, p1),
        (Channel::P2, p2),
        (Channel::Flow, flow),
    ] {
        if run.data.channels[ch.index()].is_some() {
            out[ch.index()] = Some(d);
        }
    }
    out
}

/// The leak's change at one sample (v, a): [rod force, p1, p2, delivered flow], the leaking
/// pump's minus the sealed pump's. The rod force changes by minus the pressure force's change
/// (the Couette damping is the fitted c, not part of this).
#[inline]
fn sample_delta(sealed: &Pump, leaky: &Pump, v: f64, a: f64) -> [f64; 4] {
    let dir = Direction::of_velocity(v);
    let (rs, rl) = (
        sealed.regime(dir, [false, false]),
        leaky.regime(dir, [false, false]),
    );
    let [s1, s2] = sealed.chamber_pressures_pa(&rs, v, a);
    let [l1, l2] = leaky.chamber_pressures_pa(&rl, v, a);
    let q = leaky.leak_flow(dir, v).map_or(0.0, |f| {
        f.outlet_m3_s - sealed.discharge_area_m2(dir) * v.abs()
    });
    [
        -(leaky.pressure_force_n(&rl, v, a) - sealed.pressure_force_n(&rs, v, a)),
        l1 - s1,
        l2 - s2,
        q,
    ]
}

/// The largest gap Reynolds number over every sample of `ctx`'s runs at seal `seal`
/// (`ClearanceSeal::gap_reynolds`, the leak from the pump's law at `theta`).
fn max_gap_reynolds(ctx: &Context, seal: &ClearanceSeal, theta: &[f64; NP]) -> f64 {
    let mut params = ctx.base.clone();
    params.seal = Seal::Clearance(*seal);
    let d = params.piston_diameter_m;
    let rho = ctx.fluid.density_kg_m3;
    let inner = (None, FrictionShape::default());
    ctx.runs
        .iter()
        .map(|run| {
            let pump = pump_for(&params, &ctx.fluid, run.data.heads, theta, inner);
            run.velocity_m_s.iter().fold(0.0_f64, |m, &v| {
                let q = pump
                    .leak_flow(Direction::of_velocity(v), v)
                    .map_or(0.0, |f| f.leak_m3_s);
                m.max(seal.gap_reynolds(rho, d, q, v))
            })
        })
        .fold(0.0, f64::max)
}

/// Refuse a clearance campaign whose runs have no flow or chamber pressure channel: the leak
/// is then not identified (the force alone cannot tell the leak from damping).
fn require_leak_channels(ctx: &Context, path: &Path) -> Result<()> {
    if LEAK_COLUMNS.iter().any(|c| ctx.present.contains(c)) {
        return Ok(());
    }
    let names: Vec<&str> = LEAK_COLUMNS.iter().map(|c| c.column()).collect();
    Err(Error::invalid(
        path,
        "pump.seal.kind",
        format!(
            "a clearance seal's leak is seen only in the flow and chamber pressure channels, and no run has any of the columns {}: the leak (and so the clearance) is not identified from the force alone; add a column, or calibrate with kind = \"fixed\"",
            names.join(", ")
        ),
    ))
}

/// The context of a clearance campaign: fluid inertia and cavitation held out of the
/// selection (their coefficients fixed at 0).
fn without_excluded(mut ctx: Context) -> Context {
    for p in [Param::InletLength, Param::OutletLength] {
        ctx.fixed[p.index()] = Some(0.0);
    }
    for e in EXCLUDED {
        if !ctx.known.contains(&e) {
            ctx.known.push(e);
        }
    }
    ctx.fresh_cache()
}

/// The selection of a clearance campaign (see the module doc): the leak-only search with the
/// baseline, the selection at that clearance, the leak-only and the joint searches with the
/// selected effects, and the final selection at the joint clearance with the damping tied to
/// it. Returns the final context (channels leak-corrected), its selection and the fit.
pub(crate) fn select(
    ctx: Context,
    seal: &ClearanceSeal,
    path: &Path,
    progress: Progress,
) -> Result<(Context, Selection, ClearanceFit)> {
    require_leak_channels(&ctx, path)?;
    let mut raw = without_excluded(ctx);
    let d = raw.base.piston_diameter_m;
    let hi = CLEARANCE_SEARCH_M.1.min(MAX_SEARCH_OVER_BORE * d);
    let range_log = (CLEARANCE_SEARCH_M.0.log10(), hi.log10());
    progress("searching the clearance seal's gap on the baseline");
    let first = fit_from(&raw, &[], Start::Cold)?;
    let (h0, _, base_fit) = Search {
        raw: &raw,
        seal: *seal,
        range_log,
    }
    .search(&[], false, None, &first)?;
    let s0 = Search {
        raw: &raw,
        seal: *seal,
        range_log,
    };
    let (refined, sel) =
        select_with_noise_refinement(s0.corrected(h0, &base_fit, false), progress)?;
    raw.sigma = refined.sigma;
    let s = Search {
        raw: &raw,
        seal: *seal,
        range_log,
    };
    let effects = sel.final_fit.effects.clone();
    progress("fitting the clearance from the leak, and from the leak and the damping together");
    let (h_leak, se_leak, leak_fit) = s.search(&effects, false, Some(h0), &sel.final_fit)?;
    let z = s.disagreement(h_leak, se_leak, &leak_fit);
    // Tied only when the force and the leak agree on h: otherwise the final model keeps the
    // leak's h and a free damping (the damping that is not the gap's is reported).
    let tie = z.is_some_and(|z| z <= DISAGREEMENT_Z);
    let (h, se, at) = if tie {
        s.search(&effects, true, Some(h_leak), &leak_fit)?
    } else {
        (h_leak, se_leak, leak_fit.clone())
    };
    let (ctx, sel) = select_with_noise_refinement(s.corrected(h, &at, tie), progress)?;
    let fit = estimates(&s, (h_leak, se_leak, &leak_fit), (h, se, z), &sel);
    Ok((ctx, sel, fit))
}

/// The three estimates of h and the figures of the fit (see the module doc).
fn estimates(
    s: &Search,
    (h_leak, se_leak, leak_fit): (f64, Option<f64>, &Fit),
    (h, se, z): (f64, Option<f64>, Option<f64>),
    sel: &Selection,
) -> ClearanceFit {
    let p = &s.raw.base;
    let rod_damping = s.seal.rod.damping_n_s_m(p.rod_diameter_m);
    let c = leak_fit.theta[Param::Damping.index()];
    let c_se = leak_fit.std_err[Param::Damping.index()];
    let couette_one = s.damping(1.0) - rod_damping; // mu pi D L (h = 1 m)
    let force = (c > rod_damping).then(|| {
        let h_f = couette_one / (c - rod_damping);
        ClearanceEstimate {
            clearance_m: h_f,
            clearance_se_m: Some(h_f * c_se / (c - rod_damping)),
        }
    });
    let leak = ClearanceEstimate {
        clearance_m: h_leak,
        clearance_se_m: se_leak,
    };
    let joint = s.seal_at(h);
    let reynolds = max_gap_reynolds(s.raw, &joint, &sel.final_fit.theta);
    ClearanceFit::new(
        (joint, p.piston_diameter_m, p.rod_diameter_m),
        (se, leak, force, z),
        (c, c_se),
        (reynolds, LAMINAR_GAP_REYNOLDS),
        (
            EXCLUDED.iter().map(|e| e.name().to_string()).collect(),
            (10f64.powf(s.range_log.0), 10f64.powf(s.range_log.1)),
        ),
    )
}

/// The selection of `campaign` on `ctx`: [`select`] for a clearance-sealed campaign (with its
/// fit), the usual noise-refined selection otherwise.
pub(crate) fn select_for(
    campaign: &Campaign,
    ctx: Context,
    progress: Progress,
) -> Result<(Context, Selection, Option<ClearanceFit>)> {
    match &campaign.clearance {
        Some(seal) => {
            let (ctx, sel, fit) = select(ctx, seal, &campaign.path, progress)?;
            Ok((ctx, sel, Some(fit)))
        }
        None => {
            let (ctx, sel) = select_with_noise_refinement(ctx, progress)?;
            Ok((ctx, sel, None))
        }
    }
}

/// What is wrong with a clearance fit: the estimates disagreeing, the gap flow not laminar.
pub(crate) fn findings(fit: &ClearanceFit) -> Vec<Finding> {
    let mut out = Vec::new();
    if let (Some(z), false) = (fit.disagreement_z, fit.estimates_agree) {
        let se = |e: &ClearanceEstimate| e.clearance_se_m.unwrap_or(f64::NAN);
        let force = fit
            .force_estimate
            .map_or((f64::NAN, f64::NAN), |f| (f.clearance_m, se(&f)));
        out.push(Finding::ClearanceDisagrees {
            force,
            leak: (fit.leak_estimate.clearance_m, se(&fit.leak_estimate)),
            z,
        });
    }
    let (lo, hi) = fit.search_range_m;
    let at_limit = |h: f64| h <= lo * SEARCH_LIMIT_FACTOR || h >= hi / SEARCH_LIMIT_FACTOR;
    if at_limit(fit.clearance_m) || at_limit(fit.leak_estimate.clearance_m) {
        out.push(Finding::ClearanceAtSearchLimit {
            clearance_m: fit.clearance_m,
            range_m: fit.search_range_m,
        });
    }
    if !fit.laminar {
        out.push(Finding::GapNotLaminar {
            reynolds: fit.max_gap_reynolds,
            limit: fit.laminar_gap_reynolds,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pump::seal::RodSeal;

    /// A clearance fit at gap `h` (and its leak estimate at `h`) searched on 2 um .. 1 mm.
    fn fit_at(h: f64) -> ClearanceFit {
        let seal = ClearanceSeal {
            clearance_m: h,
            length_m: 0.05,
            eccentricity: 0.0,
            viscosity_pa_s: 1.0e-3,
            rod: RodSeal::default(),
        };
        let leak = ClearanceEstimate {
            clearance_m: h,
            clearance_se_m: Some(0.01 * h),
        };
        ClearanceFit::new(
            (seal, 0.1, 0.03),
            (Some(0.01 * h), leak, None, None),
            (1.0, 1.0),
            (100.0, LAMINAR_GAP_REYNOLDS),
            (Vec::new(), CLEARANCE_SEARCH_M),
        )
    }

    fn at_limit(fit: &ClearanceFit) -> bool {
        findings(fit)
            .iter()
            .any(|f| matches!(f, Finding::ClearanceAtSearchLimit { .. }))
    }

    #[test]
    fn a_gap_at_either_end_of_its_search_is_flagged_and_one_inside_is_not() {
        assert!(at_limit(&fit_at(CLEARANCE_SEARCH_M.1)));
        assert!(at_limit(&fit_at(CLEARANCE_SEARCH_M.0)));
        assert!(!at_limit(&fit_at(1e-4)));
        assert!(!at_limit(&fit_at(1.05 * CLEARANCE_SEARCH_M.0)));
        let text = findings(&fit_at(CLEARANCE_SEARCH_M.1))[0].to_string();
        assert!(
            text.contains("1000.000 um") && text.contains("bound"),
            "{text}"
        );
    }
}

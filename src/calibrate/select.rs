//! Forward selection of library effects.
//!
//! Starting from the baseline (c_visc and 1/C^2 over all training runs), every remaining
//! candidate is fitted jointly with the coefficients already in the model. A candidate is
//! acceptable when all of
//! - its cross-validated chi^2 (folds of whole training cycles) falls by more than noise can
//!   explain: gain > (dp + 3 sqrt(2 dp)) s^2 n/n_eff, with dp the added parameters, s^2 the
//!   residual variance per sample in noise units and n/n_eff the autocorrelation inflation,
//! - BIC on decorrelated samples falls: n_eff ln(chi2_new/chi2_old) + dp ln(n_eff) < 0,
//! - its own parameters are significant (Wald test),
//! - the held-out chi^2 falls by more than its uncertainty.
//!
//! The acceptable candidate with the largest gain is added if its own parameters agree between
//! runs ([`run_consistency`]), otherwise the next; the loop stops when none is left. Every
//! candidate not accepted carries the reason. Candidates whose cross-validated chi^2 is within
//! the margin of the winner's are reported as indistinguishable from it with the channels
//! present.

use super::campaign::Channel;
use super::fit::{fit, fit as fit_model, fit_from, predict, Context, Fit, Start};
use super::library::LibraryEffect;
use super::model::{Param, Split};
use super::residual::Z_LIMIT;
use crate::error::Result;
use rayon::prelude::*;

/// One candidate tried at one step.
#[derive(Debug, Clone)]
pub struct Trial {
    pub effect: LibraryEffect,
    pub step: usize,
    pub fit: Fit,
    pub cv_gain: f64,
    pub cv_margin: f64,
    pub delta_bic: f64,
    /// Wald statistic sum ((theta - null) / se)^2 of the effect's own parameters and its
    /// acceptance limit k + 3 sqrt(2 k) (k parameters); `None` for cavitation (no null value
    /// inside the search range).
    pub wald: Option<f64>,
    pub wald_limit: Option<f64>,
    /// Held-out chi^2 gain over the current model and its standard uncertainty (`None` when
    /// nothing is held out).
    pub heldout_gain: Option<f64>,
    pub heldout_uncertainty: Option<f64>,
    pub acceptable: bool,
    /// Why the candidate was not accepted (`None` when accepted or never judged best).
    pub reason: Option<String>,
}

/// Wald statistic of `effect`'s parameters in `f` against "no effect" (0 for lengths,
/// forces, pressures and offsets; gain 1 and time constant 0 for the flow meter), with the
/// number of parameters. Without it, a candidate whose own parameter is nil could still be
/// accepted when adding it merely moves an inner nonlinear search (cavitation) to a better
/// optimum.
pub fn wald_statistic(f: &Fit, effect: LibraryEffect) -> Option<(f64, f64)> {
    let mut w = 0.0;
    let mut k = 0.0;
    let mut add = |z: f64| {
        if z.is_nan() {
            // 0 / 0: a nil parameter with no spread; adds nothing.
        } else if z.is_finite() {
            w += z * z;
        } else {
            w = f64::INFINITY;
        }
        k += 1.0;
    };
    match effect {
        LibraryEffect::Cavitation => return None,
        LibraryEffect::Flowmeter => {
            let j = Param::FlowGain.index();
            if f.free(Param::FlowGain) {
                add((f.theta[j] - 1.0) / f.std_err[j]);
            }
            if let (Some(t), Some(se)) = (f.tau_s, f.tau_se_s) {
                add(t / se);
            }
        }
        _ => {
            for p in Param::ALL {
                if f.free(p) && effect_owns(effect, p) {
                    add(f.theta[p.index()] / f.std_err[p.index()]);
                }
            }
        }
    }
    (k > 0.0).then_some((w, k))
}

fn effect_owns(effect: LibraryEffect, p: Param) -> bool {
    effect.own_params(&Channel::ALL).contains(&p)
}

/// Outcome of forward selection.
#[derive(Debug, Clone)]
pub struct Selection {
    pub baseline: Fit,
    pub final_fit: Fit,
    /// Accepted effects in order, with the trial that accepted each.
    pub accepted: Vec<Trial>,
    /// The last trial of every candidate not accepted.
    pub rejected: Vec<Trial>,
    /// Pairs (accepted effect, candidates it cannot be told apart from).
    pub indistinguishable: Vec<(LibraryEffect, Vec<LibraryEffect>)>,
}

/// Held-out chi^2 gain of `f` over `current` (sum over held-out samples and channels of the
/// fall of the squared residual in noise units) and its standard uncertainty: the spread of the
/// per-sample falls, sqrt(sum (d - mean d)^2), inflated by sqrt(n / n_eff) for correlated
/// residuals. `None` when nothing is held out.
fn heldout_gain(ctx: &Context, current: &Fit, f: &Fit) -> Option<(f64, f64)> {
    let mut d = Vec::new();
    for (ri, run) in ctx.runs.iter().enumerate() {
        for ch in &ctx.present {
            let (Some(y), Some(p0), Some(p1)) = (
                run.data.channels[ch.index()].as_ref(),
                current.predictions[ri][ch.index()].as_ref(),
                f.predictions[ri][ch.index()].as_ref(),
            ) else {
                continue;
            };
            let sigma = ctx.sigma[ch.index()];
            for i in 0..y.len() {
                if run.split[i] == Split::Holdout && !run.near_reversal[i] {
                    let (e0, e1) = ((y[i] - p0[i]) / sigma, (y[i] - p1[i]) / sigma);
                    d.push(e0 * e0 - e1 * e1);
                }
            }
        }
    }
    if d.is_empty() {
        return None;
    }
    let n = d.len() as f64;
    let mean = d.iter().sum::<f64>() / n;
    let spread = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>().sqrt();
    let infl = (f.n_train as f64 / f.n_eff).max(1.0);
    Some((mean * n, spread * infl.sqrt()))
}

fn judge(ctx: &Context, current: &Fit, mut f: Fit, effect: LibraryEffect, step: usize) -> Trial {
    let dp = (f.n_params as f64 - current.n_params as f64).max(1.0);
    let n = f.n_train as f64;
    // Never below 1 (the noise floor limits what can be resolved; see `fit`).
    let s2 = (f.chi2_train / (n - f.n_params as f64).max(1.0)).max(1.0);
    let infl = (n / f.n_eff).max(1.0);
    let margin = (dp + 3.0 * (2.0 * dp).sqrt()) * s2 * infl;
    let gain = current.cv_chi2 - f.cv_chi2;
    let ratio = (f.chi2_train.max(1e-300) / current.chi2_train.max(1e-300)).min(1.0 + 1e-12);
    let dbic = f.n_eff * ratio.ln() + dp * f.n_eff.ln();
    let wald = wald_statistic(&f, effect);
    let wald_limit = wald.map(|(_, k)| k + 3.0 * (2.0 * k).sqrt());
    let significant = match (wald, wald_limit) {
        (Some((w, _)), Some(l)) => w > l,
        _ => true,
    };
    let held = heldout_gain(ctx, current, &f);
    // The per-sample predictions are not kept for a trial (memory: a trial is reported by its
    // numbers; the model that wins is predicted again).
    f.predictions = Vec::new();
    let held_ok = held.is_none_or(|(g, u)| g > u);
    let reason = if gain <= margin {
        Some(format!(
            "cross-validated chi2 gain {gain:.1} is not above the noise margin {margin:.1}"
        ))
    } else if dbic >= 0.0 {
        Some(format!("BIC does not fall (delta {dbic:.1})"))
    } else if !significant {
        Some(format!(
            "its parameters are not significant (Wald {:.1} <= {:.1})",
            wald.map_or(0.0, |w| w.0),
            wald_limit.unwrap_or(0.0)
        ))
    } else if !held_ok {
        let (g, u) = held.unwrap_or((0.0, 0.0));
        Some(format!(
            "held-out chi2 gain {g:.1} does not exceed its uncertainty {u:.1}"
        ))
    } else {
        None
    };
    Trial {
        effect,
        step,
        acceptable: reason.is_none(),
        reason,
        heldout_gain: held.map(|h| h.0),
        heldout_uncertainty: held.map(|h| h.1),
        wald: wald.map(|w| w.0),
        wald_limit,
        cv_gain: gain,
        cv_margin: margin,
        delta_bic: dbic,
        fit: f,
    }
}

/// Run forward selection over the applicable library effects not already known.
pub fn forward_select(ctx: &Context) -> Result<Selection> {
    let baseline = fit(ctx, &[])?;
    forward_from(ctx, baseline, &|_| {})
}

/// Noise floors refined on the baseline residual ([`Context::refine_noise`]), then
/// [`forward_select`]. Returns the refined context with the selection.
pub fn select_with_noise_refinement(
    ctx: Context,
    progress: Progress,
) -> Result<(Context, Selection)> {
    let first = fit(&ctx, &[])?;
    let mut refined = ctx;
    refined.refine_noise(&first);
    drop(first);
    let baseline = fit(&refined, &[])?;
    let s = forward_from(&refined, baseline, progress)?;
    Ok((refined, s))
}

/// The acceptable trial with the largest cross-validated gain whose own parameters agree
/// between runs ([`run_consistency`]); a winner that fails is made unacceptable with the
/// finding as its reason, and the next is tried.
fn best_consistent(ctx: &Context, trials: &mut [Trial]) -> Result<Option<usize>> {
    loop {
        let best = trials
            .iter()
            .enumerate()
            .filter(|(_, t)| t.acceptable)
            .max_by(|a, b| a.1.cv_gain.total_cmp(&b.1.cv_gain))
            .map(|(i, _)| i);
        let Some(bi) = best else {
            return Ok(None);
        };
        let found = run_consistency(ctx, &trials[bi].fit, Some(trials[bi].effect))?;
        if found.is_empty() {
            return Ok(Some(bi));
        }
        trials[bi].acceptable = false;
        trials[bi].reason = Some(format!("run-to-run consistency: {}", found.join("; ")));
    }
}

/// Whether a model has inner (nonlinear) parameters: cavitation, flow meter or friction shape.
fn has_inner(f: &Fit) -> bool {
    f.effects.iter().any(|e| {
        matches!(
            e,
            LibraryEffect::Cavitation | LibraryEffect::Flowmeter | LibraryEffect::StribeckFriction
        )
    })
}

/// Where the calibration says what it is doing (a progress line on a terminal).
pub type Progress<'a> = &'a (dyn Fn(&str) + Sync);

/// The effects of a model, for a person ("the baseline" when none).
fn model_name(f: &Fit) -> String {
    if f.effects.is_empty() {
        "the baseline".into()
    } else {
        f.effects
            .iter()
            .map(|e| e.name())
            .collect::<Vec<_>>()
            .join(" + ")
    }
}

fn forward_from(ctx: &Context, baseline: Fit, progress: Progress) -> Result<Selection> {
    let mut current = baseline.clone();
    let mut remaining: Vec<LibraryEffect> = LibraryEffect::ALL
        .into_iter()
        .filter(|e| e.applicable(&ctx.present) && !ctx.known.contains(e))
        .collect();
    let mut accepted = Vec::new();
    let mut last: Vec<Trial> = Vec::new();
    let mut previous: Vec<Trial> = Vec::new();
    let mut indist = Vec::new();
    let mut step = 0;
    while !remaining.is_empty() {
        step += 1;
        // Candidates in parallel, judged in their fixed order (deterministic).
        // Each candidate's inner search starts from its own optimum at the previous step.
        progress(&format!(
            "selection step {step}: {} candidates on top of {}",
            remaining.len(),
            model_name(&current)
        ));
        let judged: Vec<Result<Trial>> = remaining
            .par_iter()
            .map(|&e| {
                let mut effects = current.effects.clone();
                effects.push(e);
                let prior = previous.iter().find(|t| t.effect == e).map(|t| &t.fit);
                let f = fit_from(ctx, &effects, Start::Hold(&current, prior))?;
                Ok(judge(ctx, &current, f, e, step))
            })
            .collect();
        let mut trials = judged.into_iter().collect::<Result<Vec<Trial>>>()?;
        let Some(bi) = best_consistent(ctx, &mut trials)? else {
            last.extend(trials);
            break;
        };
        let mut winner = trials.remove(bi);
        let twins: Vec<LibraryEffect> = trials
            .iter()
            .filter(|t| {
                t.acceptable && (t.fit.cv_chi2 - winner.fit.cv_chi2).abs() < winner.cv_margin
            })
            .map(|t| t.effect)
            .collect();
        if !twins.is_empty() {
            indist.push((winner.effect, twins.clone()));
            // The twins explain the same thing; they are not tried again on top of it.
            remaining.retain(|e| !twins.contains(e));
            let (set_aside, rest): (Vec<Trial>, Vec<Trial>) =
                trials.into_iter().partition(|t| twins.contains(&t.effect));
            last.extend(set_aside);
            trials = rest;
        }
        remaining.retain(|&e| e != winner.effect);
        // The candidates were judged with the current model's inner parameters held; the
        // winner's are searched again near their values.
        current = if has_inner(&current) {
            fit_from(ctx, &winner.fit.effects, Start::Near(&winner.fit))?
        } else {
            let mut f = winner.fit.clone();
            predict(ctx, &mut f);
            f
        };
        // Only the current model keeps its chamber states.
        for t in trials.iter_mut().chain(std::iter::once(&mut winner)) {
            t.fit.states = Vec::new();
        }
        accepted.push(winner);
        previous = trials;
    }
    // Keep the latest trial of each rejected candidate (twins were recorded when set aside).
    let mut rejected: Vec<Trial> = Vec::new();
    for t in last {
        rejected.retain(|r: &Trial| r.effect != t.effect);
        rejected.push(t);
    }
    Ok(Selection {
        baseline,
        final_fit: current,
        accepted,
        rejected,
        indistinguishable: indist,
    })
}

/// Run-to-run consistency of c_visc, 1/C^2 and the accepted effects' linear parameters: the
/// final model is
/// refitted on each run alone (inner nonlinear parameters, cavitation release pressure and
/// friction shape, held at their final values; flow channel left out), and for each parameter chi^2 = sum_r ((theta_r - theta) / se_r)^2 with
/// R - 1 degrees of freedom is turned into z = (chi^2 - dof) / sqrt(2 dof). A physical
/// constant of the rig must agree between runs; one that does not (z > Z_LIMIT and a spread
/// above [`CONSISTENCY_SPREAD`] of its value) is standing in for something outside the
/// library, e.g. a velocity-dependent loss fitted as Coulomb friction. Returns the findings.
pub fn run_consistency(
    ctx: &Context,
    fit: &Fit,
    only: Option<LibraryEffect>,
) -> Result<Vec<String>> {
    let effects: Vec<LibraryEffect> = fit
        .effects
        .iter()
        .copied()
        .filter(|e| !matches!(e, LibraryEffect::Cavitation | LibraryEffect::Flowmeter))
        .collect();
    let params: Vec<Param> = match only {
        Some(e) => e.own_params(&ctx.present),
        None => [Param::Damping, Param::InvC2]
            .into_iter()
            .chain(effects.iter().flat_map(|e| e.params(&ctx.present)))
            .collect(),
    }
    .into_iter()
    .filter(|p| fit.free(*p))
    .collect();
    if params.is_empty() || ctx.runs.len() < 3 {
        return Ok(Vec::new());
    }
    let per_run: Vec<Result<Fit>> = (0..ctx.runs.len())
        .into_par_iter()
        .map(|r| {
            let mut c = ctx.for_run(r);
            c.present.retain(|ch| *ch != Channel::Flow);
            c.present
                .retain(|ch| c.runs[0].data.channels[ch.index()].is_some());
            if fit.release_pa.is_some() {
                c.known_cavitation = fit.cavitation();
            }
            if fit.effects.contains(&LibraryEffect::StribeckFriction) {
                c.held_shape = Some(fit.shape);
            }
            fit_model(&c, &effects)
        })
        .collect();
    let mut values: Vec<Vec<(f64, f64)>> = vec![Vec::new(); params.len()];
    for f in per_run {
        let f = f?;
        for (k, p) in params.iter().enumerate() {
            if f.free(*p) {
                values[k].push((f.theta[p.index()], f.std_err[p.index()]));
            }
        }
    }
    let mut out = Vec::new();
    for (k, p) in params.iter().enumerate() {
        let v = &values[k];
        if v.len() < 3 {
            continue;
        }
        let all = fit.theta[p.index()];
        let mut chi2 = 0.0;
        for &(t, se) in v {
            if se > 0.0 {
                chi2 += ((t - all) / se).powi(2);
            }
        }
        let dof = (v.len() - 1) as f64;
        let z = (chi2 - dof) / (2.0 * dof).sqrt();
        let lo = v.iter().map(|x| x.0).fold(f64::INFINITY, f64::min);
        let hi = v.iter().map(|x| x.0).fold(f64::NEG_INFINITY, f64::max);
        if z > Z_LIMIT && (hi - lo) > CONSISTENCY_SPREAD * all.abs() {
            out.push(format!(
                "`{}` = {:.4e} is not consistent between runs: per-run fits {:.4e} .. {:.4e}, chi2 = {:.1} on {} dof (z = {:.1}); the effect is standing in for something outside the library",
                p.key(),
                all,
                lo,
                hi,
                chi2,
                dof,
                z
            ));
        }
    }
    Ok(out)
}

/// Share of a parameter's value that its run-to-run range must exceed to count as
/// inconsistent ([`run_consistency`]).
pub const CONSISTENCY_SPREAD: f64 = 0.2;

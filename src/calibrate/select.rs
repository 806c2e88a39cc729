//! Forward selection of library effects.
//!
//! Starting from the baseline (c_visc and 1/C^2 over all training runs), every remaining
//! candidate is fitted jointly with the coefficients already in the model. A candidate is
//! acceptable when both
//! - its cross-validated chi^2 (folds of whole training cycles) falls by more than noise can
//!   explain: gain > (dp + 3 sqrt(2 dp)) s^2 n/n_eff, with dp the added parameters, s^2 the
//!   residual variance per sample in noise units and n/n_eff the autocorrelation inflation, and
//! - BIC on decorrelated samples falls: n_eff ln(chi2_new/chi2_old) + dp ln(n_eff) < 0.
//!
//! The acceptable candidate with the largest gain is added; the loop stops when none is left.
//! Candidates whose cross-validated chi^2 is within the margin of the winner's are reported as
//! indistinguishable from it with the channels present.

use super::fit::{fit, Context, Fit};
use super::library::LibraryEffect;
use crate::error::Result;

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
    pub acceptable: bool,
}

/// Wald statistic of `effect`'s parameters in `f` against "no effect" (0 for lengths,
/// forces, pressures and offsets; gain 1 and time constant 0 for the flow meter), with the
/// number of parameters. Without it, a candidate whose own parameter is nil could still be
/// accepted when adding it merely moves an inner nonlinear search (cavitation) to a better
/// optimum.
pub fn wald_statistic(f: &Fit, effect: LibraryEffect) -> Option<(f64, f64)> {
    use super::model::Param;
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

fn effect_owns(effect: LibraryEffect, p: super::model::Param) -> bool {
    use super::campaign::Channel;
    effect.params(&Channel::ALL).contains(&p)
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

fn judge(current: &Fit, f: Fit, effect: LibraryEffect, step: usize) -> Trial {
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
    Trial {
        effect,
        step,
        acceptable: gain > margin && dbic < 0.0 && significant,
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
    forward_from(ctx, baseline)
}

/// Noise floors refined on the baseline residual ([`Context::refine_noise`]), then
/// [`forward_select`]. Returns the refined context with the selection.
pub fn select_with_noise_refinement(ctx: &Context) -> Result<(Context, Selection)> {
    let first = fit(ctx, &[])?;
    let mut refined = ctx.clone();
    refined.refine_noise(&first);
    let baseline = fit(&refined, &[])?;
    let s = forward_from(&refined, baseline)?;
    Ok((refined, s))
}

fn forward_from(ctx: &Context, baseline: Fit) -> Result<Selection> {
    let mut current = baseline.clone();
    let mut remaining: Vec<LibraryEffect> = LibraryEffect::ALL
        .into_iter()
        .filter(|e| e.applicable(&ctx.present) && !ctx.known.contains(e))
        .collect();
    let mut accepted = Vec::new();
    let mut last: Vec<Trial> = Vec::new();
    let mut indist = Vec::new();
    let mut step = 0;
    while !remaining.is_empty() {
        step += 1;
        let mut trials = Vec::new();
        for &e in &remaining {
            let mut effects = current.effects.clone();
            effects.push(e);
            trials.push(judge(&current, fit(ctx, &effects)?, e, step));
        }
        let best = trials
            .iter()
            .enumerate()
            .filter(|(_, t)| t.acceptable)
            .max_by(|a, b| {
                a.1.cv_gain
                    .partial_cmp(&b.1.cv_gain)
                    .unwrap_or(std::cmp::Ordering::Equal)
            })
            .map(|(i, _)| i);
        let Some(bi) = best else {
            last.extend(trials);
            break;
        };
        let winner = trials.remove(bi);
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
            for t in trials.into_iter().filter(|t| twins.contains(&t.effect)) {
                last.push(t);
            }
        }
        remaining.retain(|&e| e != winner.effect);
        current = winner.fit.clone();
        accepted.push(winner);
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

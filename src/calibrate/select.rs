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

use super::fit::{fit, fit_from, predict, Context, Fit, Start};
pub use super::heldout::{HeldoutGain, HeldoutGains, LocalEvidence, PASSENGER_Z};
use super::interactions::{after_singles, Interaction};
use super::judge::{best_consistent, has_inner, judge};
pub use super::judge::{
    run_consistency, wald_statistic, Rejection, Trial, VelocityResolution, CONSISTENCY_SPREAD,
};
use super::library::LibraryEffect;
use crate::error::Result;
use rayon::prelude::*;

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
    /// The refits and pairs tried when no single was accepted and a structured residual
    /// remained ([`super::interactions`]), in the order tried.
    pub interactions: Vec<Interaction>,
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

/// Every candidate of `remaining` fitted on top of `current` (in parallel, judged in their
/// fixed order: deterministic), each inner search started from the candidate's own optimum at
/// the previous step (its trial in `previous`).
fn try_candidates(
    ctx: &Context,
    current: &Fit,
    remaining: &[LibraryEffect],
    previous: &[Trial],
    step: usize,
) -> Result<Vec<Trial>> {
    let judged: Vec<Result<Trial>> = remaining
        .par_iter()
        .map(|&e| {
            let mut effects = current.effects.clone();
            effects.push(e);
            let prior = previous.iter().find(|t| t.effect == e).map(|t| &t.fit);
            let f = fit_from(ctx, &effects, Start::Hold(current, prior))?;
            Ok(judge(ctx, current, f, e, step))
        })
        .collect();
    judged.into_iter().collect()
}

/// The model the winner makes current: the candidates were judged with `current`'s inner
/// parameters held, so the winner's are searched again near their values (or, without any,
/// its fit is predicted).
fn refit_winner(ctx: &Context, current: &Fit, winner: &Fit) -> Result<Fit> {
    if has_inner(current) {
        fit_from(ctx, &winner.effects, Start::Near(winner))
    } else {
        let mut f = winner.clone();
        predict(ctx, &mut f);
        Ok(f)
    }
}

/// The candidates of `trials` that the winner `w` cannot be told apart from (acceptable, with a
/// cross-validated chi^2 within its margin): recorded in `indist`, taken out of `remaining` and
/// moved from `trials` to `last` (they are not tried again on top of it).
fn set_aside_twins(
    w: &Trial,
    trials: &mut Vec<Trial>,
    remaining: &mut Vec<LibraryEffect>,
    last: &mut Vec<Trial>,
    indist: &mut Vec<(LibraryEffect, Vec<LibraryEffect>)>,
) {
    let twins: Vec<LibraryEffect> = trials
        .iter()
        .filter(|t| t.acceptable && (t.fit.cv_chi2 - w.fit.cv_chi2).abs() < w.cv_margin)
        .map(|t| t.effect)
        .collect();
    if twins.is_empty() {
        return;
    }
    indist.push((w.effect, twins.clone()));
    remaining.retain(|e| !twins.contains(e));
    let (set_aside, rest): (Vec<Trial>, Vec<Trial>) = std::mem::take(trials)
        .into_iter()
        .partition(|t| twins.contains(&t.effect));
    last.extend(set_aside);
    *trials = rest;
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
    let mut interactions = Vec::new();
    let mut step = 0;
    while !remaining.is_empty() {
        step += 1;
        progress(&format!(
            "selection step {step}: {} candidates on top of {}",
            remaining.len(),
            model_name(&current)
        ));
        let mut trials = try_candidates(ctx, &current, &remaining, &previous, step)?;
        let mut winners = match best_consistent(ctx, &mut trials)? {
            Some(bi) => {
                let w = trials.remove(bi);
                set_aside_twins(&w, &mut trials, &mut remaining, &mut last, &mut indist);
                vec![w]
            }
            None => match after_singles(ctx, &current, &trials, step, &mut interactions)? {
                Some(w) => w,
                None => {
                    last.extend(trials);
                    break;
                }
            },
        };
        trials.retain(|t| winners.iter().all(|w| w.effect != t.effect));
        remaining.retain(|&e| winners.iter().all(|w| w.effect != e));
        current = match winners[0].pair_with {
            // A pair's inner searches started cold: search them again near their optimum.
            Some(_) => fit_from(ctx, &winners[0].fit.effects, Start::Near(&winners[0].fit))?,
            None => refit_winner(ctx, &current, &winners[0].fit)?,
        };
        // Only the current model keeps its chamber states.
        for t in trials.iter_mut().chain(winners.iter_mut()) {
            t.fit.states = Vec::new();
        }
        accepted.extend(winners);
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
        interactions,
    })
}

//! Interactions (issue 23, item 2): what the forward selection tries when no single candidate
//! is accepted at a step but the current model still leaves a structured residual (the
//! residual analysis's test, [`structured`]). Nothing here runs otherwise, so a campaign the
//! singles explain costs what it did.
//!
//! 1. **Refit of the earlier effects**: every remaining candidate is fitted again with the
//!    inner parameters of the effects already accepted (release pressure, friction shape,
//!    flow-meter time constant) searched jointly with it near their optimum
//!    ([`Start::Near`]), instead of held at the values fitted without it ([`Start::Hold`], how
//!    the candidates of a step are judged). A cavitation accepted before the inertia has its
//!    chamber states computed without the inertia; judged with them held, the inertia comes
//!    out biased and changes from run to run. Judged by the same tests as a single.
//! 2. **Pairs**: the pairs of [`INTERACTIONS`] whose members both remain (at most
//!    [`MAX_PAIRS`]) are fitted together on top of the current model, each new inner search
//!    over its whole range. A pair is acceptable when it passes every test of a single over
//!    the current model *and each member earns its place*: the pair judged over the single
//!    with the other member (its fit at this step) passes every test of a single too (cross-
//!    validation, BIC, the member's Wald test or strong local evidence, the held-out gain and
//!    the passenger test). The acceptable pair with the largest cross-validated gain whose
//!    members both pass the run-to-run check is accepted; both members are added at the step.
//!
//! What was tried is kept ([`Interaction`], `calibration.json` `interactions`).

pub use super::document::InteractionKind;
use super::fit::{fit_from, predict, Context, Fit, Start};
use super::judge::{best_consistent, has_inner, judge, run_consistency, Rejection, Trial};
use super::library::{LibraryEffect, INTERACTIONS};
use super::model::NCH;
use super::residual::structure;
use crate::error::Result;
use rayon::prelude::*;

/// Most pairs tried at a step.
pub const MAX_PAIRS: usize = INTERACTIONS.len();

/// Whether `fit` leaves a structured residual: on some channel significant *and* above a
/// quarter of the noise floor (the test of `unexplained_residual`).
pub(crate) fn structured(ctx: &Context, fit: &Fit) -> bool {
    structure(ctx, fit)
        .iter()
        .any(|s| s.significant && s.above_noise_floor)
}

/// Why an interaction was not accepted.
#[derive(Debug, Clone, PartialEq)]
pub enum InteractionRejection {
    /// Over the current model (the refit, or the pair as a whole, run-to-run included).
    Together(Rejection),
    /// `member` does not earn its place: the pair over the single with the other member
    /// failed this test.
    Member {
        member: LibraryEffect,
        failed: Rejection,
    },
}

impl std::fmt::Display for InteractionRejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            InteractionRejection::Together(r) => write!(f, "{r}"),
            InteractionRejection::Member { member, failed } => write!(
                f,
                "{} does not earn its place (over the other member alone): {failed}",
                member.name()
            ),
        }
    }
}

/// A refit or a pair tried at a selection step.
#[derive(Debug, Clone)]
pub struct Interaction {
    pub kind: InteractionKind,
    pub members: Vec<LibraryEffect>,
    pub step: usize,
    /// Cross-validated chi^2 gain over the current model.
    pub cv_gain: f64,
    /// Held-out RMSE per channel of the model with the members added [SI].
    pub heldout_rmse: [f64; NCH],
    /// Whether it was accepted (the winner of its step).
    pub accepted: bool,
    /// The first test it failed; `None` when accepted, or acceptable but another had the
    /// larger cross-validated gain.
    pub reason: Option<InteractionRejection>,
}

impl Interaction {
    fn of(kind: InteractionKind, members: Vec<LibraryEffect>, t: &Trial) -> Self {
        Interaction {
            kind,
            members,
            step: t.step,
            cv_gain: t.cv_gain,
            heldout_rmse: t.fit.heldout_rmse,
            accepted: false,
            reason: t.reason.clone().map(InteractionRejection::Together),
        }
    }
}

/// After a step where no single of `singles` (the trials of the remaining candidates) was
/// accepted: when `current` leaves a structured residual, the refit of the earlier effects,
/// then the pairs. Returns the winners (one trial, or the two members' trials sharing the
/// pair's fit, each with `pair_with` set), logging what was tried in `log`.
pub(crate) fn after_singles(
    ctx: &Context,
    current: &Fit,
    singles: &[Trial],
    step: usize,
    log: &mut Vec<Interaction>,
) -> Result<Option<Vec<Trial>>> {
    if singles.is_empty() || !structured(ctx, current) {
        return Ok(None);
    }
    let at = StepAt {
        ctx,
        current,
        singles,
        step,
    };
    if has_inner(current) {
        if let Some(w) = refit_earlier(&at, log)? {
            return Ok(Some(vec![w]));
        }
    }
    pairs(&at, log)
}

/// The selection step the interactions are tried at: the context, the current model, the
/// trials of the remaining candidates and the step's number.
struct StepAt<'a> {
    ctx: &'a Context,
    current: &'a Fit,
    singles: &'a [Trial],
    step: usize,
}

/// Every remaining candidate with the earlier effects' inner parameters searched jointly
/// ([`Start::Near`]), judged as a single; the best consistent one, if any.
fn refit_earlier(at: &StepAt, log: &mut Vec<Interaction>) -> Result<Option<Trial>> {
    let (ctx, current, step) = (at.ctx, at.current, at.step);
    // The reference: the current model with its own inner parameters searched again, so that
    // a candidate is credited with its own gain only, not with that of the search.
    let reference = fit_from(ctx, &current.effects, Start::Near(current))?;
    let judged: Vec<Result<Trial>> = at
        .singles
        .par_iter()
        .map(|s| {
            let effects = with(current, &[s.effect]);
            let f = fit_from(ctx, &effects, Start::Near(current))?;
            Ok(judge(ctx, &reference, f, s.effect, step))
        })
        .collect();
    let mut trials = judged.into_iter().collect::<Result<Vec<Trial>>>()?;
    let best = best_consistent(ctx, &mut trials)?;
    log.extend(trials.iter().enumerate().map(|(i, t)| Interaction {
        accepted: Some(i) == best,
        ..Interaction::of(InteractionKind::Refit, vec![t.effect], t)
    }));
    Ok(best.map(|i| trials.swap_remove(i)))
}

/// `current`'s effects and `more`.
fn with(current: &Fit, more: &[LibraryEffect]) -> Vec<LibraryEffect> {
    let mut effects = current.effects.clone();
    effects.extend_from_slice(more);
    effects
}

/// A pair fitted and judged: over the current model, and each member over the other alone.
struct PairTrial {
    members: [LibraryEffect; 2],
    together: Trial,
    member_trials: [Trial; 2],
}

impl PairTrial {
    fn reason(&self) -> Option<InteractionRejection> {
        if let Some(r) = &self.together.reason {
            return Some(InteractionRejection::Together(r.clone()));
        }
        self.member_trials.iter().find_map(|t| {
            t.reason.clone().map(|failed| InteractionRejection::Member {
                member: t.effect,
                failed,
            })
        })
    }

    fn log(&self) -> Interaction {
        let mut i = Interaction::of(InteractionKind::Pair, self.members.to_vec(), &self.together);
        i.reason = self.reason();
        i
    }
}

/// The pairs of [`INTERACTIONS`] whose members both have a trial in `singles`, fitted and
/// judged; the acceptable one with the largest cross-validated gain whose members pass the
/// run-to-run check.
fn pairs(at: &StepAt, log: &mut Vec<Interaction>) -> Result<Option<Vec<Trial>>> {
    let ctx = at.ctx;
    let single = |e: LibraryEffect| at.singles.iter().find(|t| t.effect == e);
    let candidates: Vec<(&Trial, &Trial)> = INTERACTIONS
        .iter()
        .filter_map(|&(a, b)| Some((single(a)?, single(b)?)))
        .take(MAX_PAIRS)
        .collect();
    let judged: Vec<Result<PairTrial>> = candidates
        .par_iter()
        .map(|&(a, b)| pair_trial(ctx, at.current, a, b, at.step))
        .collect();
    let mut tried = judged.into_iter().collect::<Result<Vec<PairTrial>>>()?;
    let mut order: Vec<usize> = (0..tried.len())
        .filter(|&i| tried[i].reason().is_none())
        .collect();
    order.sort_by(|&i, &j| {
        tried[j]
            .together
            .cv_gain
            .total_cmp(&tried[i].together.cv_gain)
    });
    let mut winner = None;
    for i in order {
        let findings = tried[i]
            .members
            .iter()
            .map(|&m| run_consistency(ctx, &tried[i].together.fit, Some(m)))
            .collect::<Result<Vec<_>>>()?
            .concat();
        if findings.is_empty() {
            winner = Some(i);
            break;
        }
        tried[i].together.reason = Some(Rejection::RunToRun { findings });
    }
    log.extend(tried.iter().enumerate().map(|(i, p)| Interaction {
        accepted: Some(i) == winner,
        ..p.log()
    }));
    Ok(winner.map(|i| {
        let p = tried.swap_remove(i);
        let [x, y] = p.member_trials;
        let partner = |mut t: Trial, other: LibraryEffect| {
            t.pair_with = Some(other);
            t.fit = p.together.fit.clone();
            t
        };
        vec![partner(x, p.members[1]), partner(y, p.members[0])]
    }))
}

/// The pair of the singles `a` and `b` fitted on top of `current` (the earlier effects' inner
/// parameters searched near their optimum when there are any, the members' over their whole
/// range) and judged over `current` and over each single.
fn pair_trial(
    ctx: &Context,
    current: &Fit,
    a: &Trial,
    b: &Trial,
    step: usize,
) -> Result<PairTrial> {
    let effects = with(current, &[a.effect, b.effect]);
    let start = if has_inner(current) {
        Start::Near(current)
    } else {
        Start::Hold(current, None)
    };
    let f = fit_from(ctx, &effects, start)?;
    let alone = |t: &Trial| {
        let mut s = t.fit.clone();
        predict(ctx, &mut s);
        s
    };
    let (only_a, only_b) = (alone(a), alone(b));
    let member_trials = [
        judge(ctx, &only_b, f.clone(), a.effect, step),
        judge(ctx, &only_a, f.clone(), b.effect, step),
    ];
    let together = judge(ctx, current, f, a.effect, step);
    Ok(PairTrial {
        members: [a.effect, b.effect],
        together,
        member_trials,
    })
}

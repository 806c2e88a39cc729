//! The tests a candidate of the forward selection is judged by ([`judge`]): cross-validation,
//! BIC, the Wald test of its own parameters (or strong local evidence), the held-out gain and
//! the passenger test, and, for the winner, the run-to-run consistency of its parameters
//! ([`run_consistency`]). The selection itself is [`super::select`]; the interactions tried
//! when no single is accepted, [`super::interactions`].

use super::campaign::Channel;
use super::findings::{texts, Finding, RunSpread};
use super::fit::{fit_from, Context, Fit, Start};
pub use super::heldout::PASSENGER_Z;
use super::heldout::{heldout_gain, local_evidence, HeldoutGain, HeldoutGains, LocalEvidence};
use super::library::{searches, InnerSearch, LibraryEffect};
use super::model::Param;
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
    /// Held-out chi^2 gains over the current model, in all and per channel (`None` when
    /// nothing is held out).
    pub heldout: Option<HeldoutGains>,
    /// Held-out gain in the phase or velocity bin where it is largest
    /// ([`super::heldout::local_evidence`]); when strong, it stands in for a Wald test the
    /// effect's parameters fail globally and for the per-channel passenger test.
    pub local: Option<LocalEvidence>,
    pub acceptable: bool,
    /// The other member when accepted as a pair ([`super::interactions`]): `fit` is the
    /// pair's, and the tests are over the single with the other member.
    pub pair_with: Option<LibraryEffect>,
    /// Why the candidate was not accepted (`None` when accepted or never judged best).
    pub reason: Option<Rejection>,
}

/// Wald statistic of `effect`'s parameters in `f` against "no effect" (0 for lengths,
/// forces, pressures and offsets; gain 1 and time constant 0 for the flow meter), with the
/// number of parameters. Without it, a candidate whose own parameter is nil could still be
/// accepted when adding it merely moves an inner nonlinear search (cavitation) to a better
/// optimum.
///
/// The regularised law's transition velocity counts only where the data resolve it: above
/// `resolution_m_s` ([`VelocityResolution::limit_m_s`]); below, a discrete sampling of the
/// reversals can give it a spuriously small standard error.
pub fn wald_statistic(f: &Fit, effect: LibraryEffect, resolution_m_s: f64) -> Option<(f64, f64)> {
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
    // The release pressure has no null value inside its search range.
    if effect.inner() == Some(InnerSearch::ReleasePressure) {
        return None;
    }
    for p in Param::ALL {
        if f.free(p) && effect_owns(effect, p) {
            add((f.theta[p.index()] - p.null()) / f.std_err[p.index()]);
        }
    }
    match effect.inner() {
        Some(InnerSearch::FlowLag) => {
            if let (Some(t), Some(se)) = (f.tau_s, f.tau_se_s) {
                add(t / se);
            }
        }
        // The regularised law's own parameter is its transition velocity too (null 0:
        // Coulomb's step): a seal that changes smoothly through zero velocity with no
        // breakaway peak (F_s = 0) is significant by it.
        Some(InnerSearch::FrictionShape) => {
            let v_reg = f.shape.regularisation_velocity_m_s;
            if let (true, Some(se)) = (v_reg > resolution_m_s, f.shape_se[1]) {
                add(v_reg / se);
            }
        }
        _ => {}
    }
    (k > 0.0).then_some((w, k))
}

fn effect_owns(effect: LibraryEffect, p: Param) -> bool {
    effect.own_params(&Channel::ALL).contains(&p)
}

/// Why a candidate was not accepted: the first test it failed, with its numbers
/// (`Display` gives the report's `rejected_because`).
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// The cross-validated chi^2 gain is within the noise margin.
    CrossValidation { gain: f64, margin: f64 },
    /// BIC does not fall.
    Bic { delta: f64 },
    /// The effect's own parameters are not significant (Wald test).
    NotSignificant { wald: f64, limit: f64 },
    /// The regularised friction failed `failed` (cross-validation, BIC or Wald), and the data
    /// cannot show a transition through zero velocity narrower than `resolution`.
    TransitionBelowResolution {
        failed: Box<Rejection>,
        resolution: VelocityResolution,
    },
    /// The held-out chi^2 gain over all channels does not exceed its uncertainty.
    NoHeldoutGain { gain: f64, uncertainty: f64 },
    /// A passenger: on no channel does the held-out gain exceed [`PASSENGER_Z`] of its
    /// uncertainty, whatever the other tests say (the largest ratio is given).
    Passenger {
        channel: Channel,
        gain: f64,
        uncertainty: f64,
        before: f64,
        samples: usize,
    },
    /// The winner's own parameters change from run to run.
    RunToRun { findings: Vec<Finding> },
}

impl Rejection {
    /// Whether the candidate's signature was not seen in the data (cross-validation, BIC or
    /// Wald), as opposed to seen but of no held-out use or inconsistent between runs.
    fn not_seen(&self) -> bool {
        matches!(
            self,
            Rejection::CrossValidation { .. }
                | Rejection::Bic { .. }
                | Rejection::NotSignificant { .. }
        )
    }
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::CrossValidation { gain, margin } => write!(
                f,
                "cross-validated chi2 gain {gain:.1} is not above the noise margin {margin:.1}"
            ),
            Rejection::Bic { delta } => write!(f, "BIC does not fall (delta {delta:.1})"),
            Rejection::NotSignificant { wald, limit } => write!(
                f,
                "its parameters are not significant (Wald {wald:.1} <= {limit:.1})"
            ),
            Rejection::TransitionBelowResolution { failed, resolution } => write!(
                f,
                "{failed}; a transition through zero velocity narrower than {:.2} mm/s is below the data's resolution (the velocity moves {:.2} mm/s between samples at the reversals of run {} at {:.0} Hz; the fitted motion's velocity error is about {:.3} mm/s)",
                1000.0 * resolution.limit_m_s(),
                1000.0 * resolution.step_m_s,
                resolution.run,
                resolution.rate_hz,
                1000.0 * resolution.velocity_error_m_s
            ),
            Rejection::NoHeldoutGain { gain, uncertainty } => write!(
                f,
                "held-out chi2 gain {gain:.1} does not exceed its uncertainty {uncertainty:.1}"
            ),
            Rejection::Passenger {
                channel,
                gain,
                uncertainty,
                before,
                samples,
            } => write!(
                f,
                "no held-out gain beyond noise on any channel (a passenger; best: {} chi2 gain {gain:.1}, uncertainty {uncertainty:.1}, held-out chi2 {before:.1} on {samples} samples: the gain must exceed {PASSENGER_Z} uncertainties and sqrt(2 n) x the mean chi2)",
                channel.short()
            ),
            Rejection::RunToRun { findings } => {
                write!(f, "run-to-run consistency: {}", texts(findings).join("; "))
            }
        }
    }
}

/// What velocity detail the data resolve around a reversal: the finest velocity step between
/// samples at the reversals over the runs (|x''| dt where x' = 0, of run `run` sampled at
/// `rate_hz`) and the fitted motion's velocity error there (position-fit RMS x omega).
#[derive(Debug, Clone, PartialEq)]
pub struct VelocityResolution {
    pub step_m_s: f64,
    pub run: String,
    pub rate_hz: f64,
    pub velocity_error_m_s: f64,
}

impl VelocityResolution {
    fn of(ctx: &Context) -> Self {
        let mut best = VelocityResolution {
            step_m_s: f64::INFINITY,
            run: String::new(),
            rate_hz: f64::NAN,
            velocity_error_m_s: f64::NAN,
        };
        for run in &ctx.runs {
            let t = &run.data.time_s;
            let n = t.len();
            if n < 2 {
                continue;
            }
            let dt = (t[n - 1] - t[0]) / (n - 1) as f64;
            // |x''| at the reversals (the fitted velocity changes sign), the smallest.
            let a_rev = run
                .velocity_m_s
                .windows(2)
                .zip(run.acceleration_m_s2.windows(2))
                .filter(|(v, _)| v[0].signum() != v[1].signum())
                .map(|(_, a)| 0.5 * (a[0].abs() + a[1].abs()))
                .fold(f64::INFINITY, f64::min);
            if a_rev * dt < best.step_m_s {
                best = VelocityResolution {
                    step_m_s: a_rev * dt,
                    run: run.data.name.clone(),
                    rate_hz: 1.0 / dt,
                    velocity_error_m_s: run.motion.residual_rms_m * run.motion.omega_rad_s,
                };
            }
        }
        best
    }

    /// The narrowest transition the data can show: the larger of the step and the error.
    pub fn limit_m_s(&self) -> f64 {
        self.step_m_s.max(self.velocity_error_m_s)
    }
}

/// The passenger test: `None` when some channel's held-out gain stands out of the noise,
/// otherwise the channel closest to it.
fn passenger(gains: &HeldoutGains) -> Option<Rejection> {
    let present = gains
        .per_channel
        .iter()
        .zip(Channel::ALL)
        .filter_map(|(g, ch)| Some((ch, (*g)?)));
    if present.clone().any(|(_, g)| g.above_noise()) {
        return None;
    }
    let share = |g: &HeldoutGain| g.gain / g.before.max(f64::MIN_POSITIVE);
    let (channel, g) = present.max_by(|a, b| share(&a.1).total_cmp(&share(&b.1)))?;
    Some(Rejection::Passenger {
        channel,
        gain: g.gain,
        uncertainty: g.uncertainty,
        before: g.before,
        samples: g.samples,
    })
}

pub(crate) fn judge(
    ctx: &Context,
    current: &Fit,
    mut f: Fit,
    effect: LibraryEffect,
    step: usize,
) -> Trial {
    let dp = (f.n_params as f64 - current.n_params as f64).max(1.0);
    let n = f.n_train as f64;
    // Never below 1 (the noise floor limits what can be resolved; see `fit`).
    let s2 = (f.chi2_train / (n - f.n_params as f64).max(1.0)).max(1.0);
    let infl = (n / f.n_eff).max(1.0);
    let margin = (dp + 3.0 * (2.0 * dp).sqrt()) * s2 * infl;
    let gain = current.cv_chi2 - f.cv_chi2;
    let ratio = (f.chi2_train.max(1e-300) / current.chi2_train.max(1e-300)).min(1.0 + 1e-12);
    let dbic = f.n_eff * ratio.ln() + dp * f.n_eff.ln();
    let resolution = VelocityResolution::of(ctx);
    let wald = wald_statistic(&f, effect, resolution.limit_m_s());
    let wald_limit = wald.map(|(_, k)| k + 3.0 * (2.0 * k).sqrt());
    let held = heldout_gain(ctx, current, &f);
    let local = local_evidence(ctx, current, &f, infl);
    let locally_strong = local.is_some_and(|l| l.strong());
    // The local evidence is a gain over the current model: it speaks for the effect's own
    // parameters only where their Wald null is the current model (the effect absent). The
    // Stribeck/regularised law's null is Coulomb's step, a model of its own: its local gain
    // over the current model is mostly Coulomb's, so its Wald test stays.
    let shaped = effect.inner() == Some(InnerSearch::FrictionShape);
    let stands_for_wald = locally_strong && !shaped;
    // The per-sample predictions are not kept for a trial (memory: a trial is reported by its
    // numbers; the model that wins is predicted again).
    f.predictions = Vec::new();
    let reason = if gain <= margin {
        Some(Rejection::CrossValidation { gain, margin })
    } else if dbic >= 0.0 {
        Some(Rejection::Bic { delta: dbic })
    } else if let Some(((w, _), l)) = wald
        .zip(wald_limit)
        .filter(|((w, _), l)| w <= l && !stands_for_wald)
    {
        Some(Rejection::NotSignificant { wald: w, limit: l })
    } else if let Some(h) = held.filter(|h| h.total.gain <= h.total.uncertainty) {
        Some(Rejection::NoHeldoutGain {
            gain: h.total.gain,
            uncertainty: h.total.uncertainty,
        })
    } else if locally_strong {
        None
    } else {
        held.as_ref().and_then(passenger)
    };
    // Regularised friction not seen: say what the data can resolve.
    let reason = match reason {
        Some(r) if shaped && r.not_seen() => Some(Rejection::TransitionBelowResolution {
            failed: Box::new(r),
            resolution,
        }),
        r => r,
    };
    Trial {
        effect,
        step,
        acceptable: reason.is_none(),
        pair_with: None,
        reason,
        heldout: held,
        local,
        wald: wald.map(|w| w.0),
        wald_limit,
        cv_gain: gain,
        cv_margin: margin,
        delta_bic: dbic,
        fit: f,
    }
}

/// The acceptable trial with the largest cross-validated gain whose own parameters agree
/// between runs ([`run_consistency`]); a winner that fails is made unacceptable with the
/// finding as its reason, and the next is tried.
pub(crate) fn best_consistent(ctx: &Context, trials: &mut [Trial]) -> Result<Option<usize>> {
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
        trials[bi].reason = Some(Rejection::RunToRun { findings: found });
    }
}

/// Whether a model has inner (nonlinear) parameters: cavitation, flow meter or friction shape.
pub(crate) fn has_inner(f: &Fit) -> bool {
    f.effects.iter().any(|e| e.inner().is_some())
}

/// Run-to-run consistency of c_visc, 1/C^2 and the accepted effects' linear parameters: the
/// final model is
/// refitted on each run alone (inner nonlinear parameters, cavitation release pressure and
/// friction shape, held at their final values, the chamber states computed with its
/// coefficients; flow channel left out), and for each parameter chi^2 = sum_r ((theta_r - theta) / se_r)^2 with
/// R - 1 degrees of freedom is turned into z = (chi^2 - dof) / sqrt(2 dof). A physical
/// constant of the rig must agree between runs; one that does not (z > Z_LIMIT and a spread
/// above [`CONSISTENCY_SPREAD`] of its value) is standing in for something outside the
/// library, e.g. a velocity-dependent loss fitted as Coulomb friction. Returns the findings.
pub fn run_consistency(
    ctx: &Context,
    fit: &Fit,
    only: Option<LibraryEffect>,
) -> Result<Vec<Finding>> {
    let effects: Vec<LibraryEffect> = fit
        .effects
        .iter()
        .copied()
        .filter(|e| e.spec().refit_per_run)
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
        .map(|r| fit_from(&run_context(ctx, fit, r), &effects, Start::Hold(fit, None)))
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
    let spreads = params.iter().zip(&values).filter(|(_, v)| v.len() >= 3);
    Ok(spreads
        .filter_map(|(p, v)| inconsistency(*p, fit.theta[p.index()], v))
        .collect())
}

/// Run `r` alone for the run-to-run refit of `fit`: the flow channel and the channels the run
/// lacks left out, the cavitation and friction shape held at `fit`'s.
fn run_context(ctx: &Context, fit: &Fit, r: usize) -> Context {
    let mut c = ctx.for_run(r);
    c.present.retain(|ch| *ch != Channel::Flow);
    c.present
        .retain(|ch| c.runs[0].data.channels[ch.index()].is_some());
    if fit.release_pa.is_some() {
        c.known_cavitation = fit.cavitation();
        c.known_hose = fit.hose;
    }
    if searches(&fit.effects, InnerSearch::FrictionShape) {
        c.held_shape = Some(fit.shape);
    }
    c
}

/// The finding when parameter `p`, `all` over the whole campaign, changes between the
/// per-run fits `v` (value, standard error) beyond noise and [`CONSISTENCY_SPREAD`].
fn inconsistency(p: Param, all: f64, v: &[(f64, f64)]) -> Option<Finding> {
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
    (z > Z_LIMIT && (hi - lo) > CONSISTENCY_SPREAD * all.abs()).then_some(Finding::Inconsistent {
        key: p.key(),
        spread: RunSpread {
            value: all,
            lowest: lo,
            highest: hi,
            chi2,
            dof,
            z,
        },
    })
}

/// Share of a parameter's value that its run-to-run range must exceed to count as
/// inconsistent ([`run_consistency`]).
pub const CONSISTENCY_SPREAD: f64 = 0.2;

//! The calibration pipeline: load a campaign, select effects with noise floors refined on the
//! baseline, check plausibility and run-to-run consistency, analyse the residual structure.
//! The result is a [`CalibrationRun`] (written by [`super::report`]).

use super::blocks::{average_oversampled, RowFit};
use super::campaign::{load_campaign, Campaign};
use super::findings::{Finding, ModelLabel, StructureEvidence};
use super::fit::{unconstrained_baseline, Fit};
use super::library::LibraryEffect;
use super::linear::Context;
use super::local_se::local_std_errors;
use super::model::Param;
use super::residual::{structure, ChannelStructure, Z_LIMIT};
use super::select::{run_consistency, Progress, Selection};
use crate::error::Result;
use std::path::Path;

/// A finished calibration: the campaign, the fits and the findings, from which the outputs
/// are written ([`CalibrationRun::report`], [`CalibrationRun::write_outputs`]).
#[derive(Debug, Clone)]
pub struct CalibrationRun {
    /// The campaign, its runs moved into `ctx.runs` (`campaign.runs` is empty).
    pub campaign: Campaign,
    pub ctx: Context,
    pub selection: Selection,
    pub baseline_structure: Vec<ChannelStructure>,
    pub final_structure: Vec<ChannelStructure>,
    /// Unconstrained baseline for the plausibility check.
    pub unconstrained: UnconstrainedFit,
    pub implausible: Vec<Finding>,
    pub unexplained: bool,
    pub unexplained_evidence: Vec<Finding>,
    /// Per accepted effect with strong local evidence, in the order accepted: the local
    /// standard errors of its own linear parameters in the final model
    /// ([`super::local_se`]).
    pub local_std_errors: Vec<(LibraryEffect, Vec<(Param, f64)>)>,
    /// A clearance-sealed campaign's fitted gap ([`super::clearance`]).
    pub clearance: Option<super::seals::ClearanceFit>,
    /// Per accepted effect with an inner search: its nonlinear parameters' profile standard
    /// errors in the final model, global and local ([`super::profile_se`]).
    pub(crate) nonlinear_std_errors: Vec<(LibraryEffect, Vec<super::profile_se::NonlinearSe>)>,
}

/// The baseline fitted without bounds ([`unconstrained_baseline`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnconstrainedFit {
    pub viscous_damping_n_s_m: f64,
    /// C_orifice, NaN when 1/C^2 <= 0.
    pub orifice_coefficient: f64,
}

/// How a campaign is calibrated.
#[derive(Clone, Copy, Default)]
pub struct CalibrateOptions<'a> {
    /// How the rows of oversampled runs are fitted ([`RowFit`]: block means by default).
    pub rows: RowFit,
    /// Where the calibration says what it is doing (the CLI shows it on a terminal).
    pub progress: Option<Progress<'a>>,
}

/// Load `path` and calibrate with the default options.
pub fn calibrate_file(path: &Path, skip_bad_runs: bool) -> Result<CalibrationRun> {
    calibrate(
        load_campaign(path, skip_bad_runs)?,
        &CalibrateOptions::default(),
    )
}

/// Calibrate a loaded campaign. The campaign's runs move into the context
/// (`CalibrationRun::ctx`, with their fitted motion): `CalibrationRun::campaign.runs` is left
/// empty.
pub fn calibrate(mut campaign: Campaign, opts: &CalibrateOptions) -> Result<CalibrationRun> {
    let progress = opts.progress.unwrap_or(&|_| {});
    let mut runs = std::mem::take(&mut campaign.runs);
    if opts.rows == RowFit::BlockMeans {
        runs.iter_mut().for_each(average_oversampled);
    }
    progress("fitting the piston motion of each run");
    let ctx = Context::with_runs(&campaign, runs);
    let (ctx, selection, clearance) = super::clearance::select_for(&campaign, ctx, progress)?;
    progress("checking plausibility and run-to-run consistency");
    let (u_damping, u_orifice) = unconstrained_baseline(&ctx)?;
    let unconstrained = UnconstrainedFit {
        viscous_damping_n_s_m: u_damping,
        orifice_coefficient: u_orifice,
    };
    let mut implausible = plausibility(&unconstrained, &selection);
    let inconsistent = run_consistency(&ctx, &selection.final_fit, None)?;
    implausible.extend(inconsistent.iter().cloned());
    progress("analysing the residual structure");
    let baseline_structure = structure(&ctx, &selection.baseline);
    let final_structure = structure(&ctx, &selection.final_fit);
    let mut evidence: Vec<Finding> = final_structure.iter().filter_map(evidence_of).collect();
    evidence.extend(inconsistent);
    let local_std_errors = local_errors(&ctx, &selection);
    Ok(CalibrationRun {
        nonlinear_std_errors: super::profile_se::of_selection(&ctx, &selection),
        local_std_errors,
        clearance,
        unexplained: !evidence.is_empty(),
        unexplained_evidence: evidence,
        campaign,
        ctx,
        selection,
        baseline_structure,
        final_structure,
        unconstrained,
        implausible,
    })
}

/// The local standard errors of the accepted effects with strong local evidence.
fn local_errors(ctx: &Context, s: &Selection) -> Vec<(LibraryEffect, Vec<(Param, f64)>)> {
    s.accepted
        .iter()
        .filter_map(|t| Some((t, t.local.filter(|l| l.strong())?)))
        .map(|(t, l)| (t.effect, local_std_errors(ctx, &s.final_fit, t.effect, &l)))
        .collect()
}

/// Coefficients that are not physical: in the baseline fitted without bounds, and at a bound
/// or C_orifice above 1 in the baseline and the final model.
fn plausibility(unconstrained: &UnconstrainedFit, selection: &Selection) -> Vec<Finding> {
    let mut out = Vec::new();
    let (d, c) = (
        unconstrained.viscous_damping_n_s_m,
        unconstrained.orifice_coefficient,
    );
    if d < 0.0 {
        out.push(Finding::NegativeDamping(d));
    }
    if c.is_nan() || c > 1.0 {
        out.push(Finding::UnboundedOrifice(c));
    }
    for (model, f) in [
        (ModelLabel::Baseline, &selection.baseline),
        (ModelLabel::Final, &selection.final_fit),
    ] {
        out.extend(at_bound(model, f));
        if f.orifice_coefficient() > 1.0 {
            out.push(Finding::OrificeAboveOne {
                model,
                value: f.orifice_coefficient(),
            });
        }
    }
    out
}

/// The positive coefficients of `f` (c_visc, 1/C^2) pushed to their bound 0.
fn at_bound(model: ModelLabel, f: &Fit) -> impl Iterator<Item = Finding> + '_ {
    Param::ALL
        .into_iter()
        .filter(move |&p| {
            f.free(p) && f.theta[p.index()] <= 0.0 && matches!(p, Param::Damping | Param::InvC2)
        })
        .map(move |p| Finding::AtBound {
            model,
            key: p.key(),
        })
}

/// A channel's residual structure as evidence, when significant and above the noise floor.
fn evidence_of(s: &ChannelStructure) -> Option<Finding> {
    (s.significant && s.above_noise_floor).then(|| {
        Finding::Structure(StructureEvidence {
            channel: s.channel,
            share_of_noise: s.structure_share_of_noise,
            noise_floor: s.noise_floor,
            phase_chi2_z: s.phase_chi2_z,
            z_limit: Z_LIMIT,
            lag1_autocorrelation: s.lag1_autocorrelation,
            lag1_limit: s.lag1_limit,
            localisation: s.localisation(),
        })
    })
}

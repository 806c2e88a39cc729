//! The calibration pipeline: load a campaign, select effects with noise floors refined on the
//! baseline, check plausibility and run-to-run consistency, analyse the residual structure.
//! The result is a [`CalibrationRun`] (written by [`super::report`]).

use super::blocks::{average_oversampled, RowFit};
use super::campaign::{load_campaign, Campaign};
use super::fit::{unconstrained_baseline, Context};
use super::model::Param;
use super::report::CalibrationRun;
use super::residual::structure;
use super::select::{run_consistency, select_with_noise_refinement, Progress};
use crate::error::Result;
use std::path::Path;

/// Load `path` and calibrate.
pub fn calibrate_file(path: &Path, skip_bad_runs: bool) -> Result<CalibrationRun> {
    calibrate(load_campaign(path, skip_bad_runs)?)
}

/// Calibrate a loaded campaign.
pub fn calibrate(campaign: Campaign) -> Result<CalibrationRun> {
    calibrate_with_progress(campaign, &|_| {})
}

/// [`calibrate`], saying what it is doing through `progress` (the CLI shows it on a terminal).
/// The campaign's runs move into the context (`CalibrationRun::ctx`, with their fitted
/// motion): `CalibrationRun::campaign.runs` is left empty.
pub fn calibrate_with_progress(campaign: Campaign, progress: Progress) -> Result<CalibrationRun> {
    calibrate_rows(campaign, RowFit::BlockMeans, progress)
}

/// [`calibrate_with_progress`], with the rows of oversampled runs fitted as `rows` says
/// ([`RowFit`]: block means by default).
pub fn calibrate_rows(
    mut campaign: Campaign,
    rows: RowFit,
    progress: Progress,
) -> Result<CalibrationRun> {
    let mut runs = std::mem::take(&mut campaign.runs);
    if rows == RowFit::BlockMeans {
        runs.iter_mut().for_each(average_oversampled);
    }
    progress("fitting the piston motion of each run");
    let ctx = Context::with_runs(&campaign, runs);
    let (ctx, selection) = select_with_noise_refinement(ctx, progress)?;
    progress("checking plausibility and run-to-run consistency");
    let unconstrained = unconstrained_baseline(&ctx)?;
    let mut implausible = Vec::new();
    if unconstrained.0 < 0.0 {
        implausible.push(format!(
            "baseline without bounds: negative viscous damping {:.1} N s/m",
            unconstrained.0
        ));
    }
    if unconstrained.1.is_nan() || unconstrained.1 > 1.0 {
        implausible.push(format!(
            "baseline without bounds: C_orifice {:.3} (> 1 or 1/C^2 <= 0) is not physical",
            unconstrained.1
        ));
    }
    for (label, f) in [
        ("baseline", &selection.baseline),
        ("final", &selection.final_fit),
    ] {
        for p in Param::ALL {
            if f.free(p) && f.theta[p.index()] <= 0.0 && matches!(p, Param::Damping | Param::InvC2)
            {
                implausible.push(format!("{label}: `{}` pushed to its bound 0", p.key()));
            }
        }
        if f.orifice_coefficient() > 1.0 {
            implausible.push(format!(
                "{label}: C_orifice {:.3} > 1",
                f.orifice_coefficient()
            ));
        }
    }
    let inconsistent = run_consistency(&ctx, &selection.final_fit, None)?;
    implausible.extend(inconsistent.iter().cloned());
    progress("analysing the residual structure");
    let baseline_structure = structure(&ctx, &selection.baseline);
    let final_structure = structure(&ctx, &selection.final_fit);
    let mut evidence = Vec::new();
    for s in &final_structure {
        if s.significant && s.above_noise_floor {
            evidence.push(format!(
                "{}: residual structure {:.2} x noise floor ({:.4e}); phase-bin chi2 z = {:.1} (limit {}); lag-1 autocorrelation of decorrelated residual {:.3} (limit {:.3}); {}",
                s.channel.short(),
                s.structure_share_of_noise,
                s.noise_floor,
                s.phase_chi2_z,
                super::residual::Z_LIMIT,
                s.lag1_autocorrelation,
                s.lag1_limit,
                s.localisation()
            ));
        }
    }
    evidence.extend(inconsistent);
    Ok(CalibrationRun {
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

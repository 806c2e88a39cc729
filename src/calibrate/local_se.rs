//! Local standard errors (issue 23, item 1): what the samples where an effect's signature
//! lives say about its parameters.
//!
//! An effect accepted on strong local evidence ([`super::heldout::LocalEvidence`]) is seen in
//! one phase or velocity bin of one channel. Its own linear parameters' local standard errors
//! come from the Fisher information of the training samples of that bin and channel in the
//! final model: I_jk = sum_i (dy_i/dtheta_j)(dy_i/dtheta_k) / sigma^2, the derivatives being
//! the columns of the model's rows (the prediction is affine in the linear coefficients for
//! given chamber states, so a unit change of a coefficient gives its column exactly), and
//! se_j = sqrt(s^2 (n/n_eff) (I^-1)_jj) with the residual variance s^2 and the inflation of the
//! global standard errors (`fit`). They say how well the bin alone pins the parameters; the
//! global `std_errors` stay the fit's. Inner parameters (release pressure, friction shape,
//! time constant) have none here.

use super::campaign::Channel;
use super::fit::{predict, Context, Fit};
use super::heldout::{bands_of, peak_velocity, LocalEvidence};
use super::library::LibraryEffect;
use super::model::{Param, Split};
use nalgebra::DMatrix;

/// The local standard errors of `effect`'s own free linear parameters in `fit` (the final
/// model, predicted, with its chamber states), over the training samples of `local`'s bin
/// and channel; NaN (reported `null`) when the bin cannot separate them ([`SEPARABLE`]).
pub(crate) fn local_std_errors(
    ctx: &Context,
    fit: &Fit,
    effect: LibraryEffect,
    local: &LocalEvidence,
) -> Vec<(Param, f64)> {
    let params: Vec<Param> = effect
        .own_params(&ctx.present)
        .into_iter()
        .filter(|p| fit.free(*p))
        .collect();
    if params.is_empty() || fit.states.len() != ctx.runs.len() {
        return Vec::new();
    }
    let columns: Vec<Vec<Vec<f64>>> = params
        .iter()
        .map(|p| column(ctx, fit, *p, local.channel))
        .collect();
    let k = params.len();
    let sigma = ctx.sigma[local.channel.index()];
    let mut info = DMatrix::<f64>::zeros(k, k);
    for (ri, run) in ctx.runs.iter().enumerate() {
        if columns[0][ri].is_empty() {
            continue;
        }
        let vmax = peak_velocity(run);
        for i in 0..run.data.time_s.len() {
            let in_bin = matches!(run.split[i], Split::Train(_))
                && !run.near_reversal[i]
                && bands_of(run, i, vmax).contains(&local.band);
            if !in_bin {
                continue;
            }
            for a in 0..k {
                for b in 0..k {
                    info[(a, b)] += columns[a][ri][i] * columns[b][ri][i] / (sigma * sigma);
                }
            }
        }
    }
    let n = fit.n_train as f64;
    let s2 = (fit.chi2_train / (n - fit.n_params as f64).max(1.0)).max(1.0);
    let infl = (n / fit.n_eff).max(1.0);
    let cov = separable(&info).and_then(|i| i.try_inverse());
    params
        .iter()
        .enumerate()
        .map(|(j, p)| {
            let v = cov.as_ref().map_or(f64::NAN, |c| c[(j, j)]);
            (
                *p,
                if v > 0.0 {
                    (s2 * infl * v).sqrt()
                } else {
                    f64::NAN
                },
            )
        })
        .collect()
}

/// Smallest eigenvalue of the Fisher matrix's correlation form, as a share of its largest,
/// below which the bin cannot separate the parameters (their columns are collinear there:
/// both hose lengths move the force in one phase bin only as the acceleration does).
const SEPARABLE: f64 = 1e-9;

/// `info` when its parameters are separable ([`SEPARABLE`]), `None` otherwise.
fn separable(info: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let d: Vec<f64> = (0..info.nrows()).map(|j| info[(j, j)]).collect();
    if d.iter().any(|v| v.is_nan() || *v <= 0.0 || v.is_infinite()) {
        return None;
    }
    let corr = DMatrix::from_fn(info.nrows(), info.ncols(), |a, b| {
        info[(a, b)] / (d[a] * d[b]).sqrt()
    });
    let eig = corr.symmetric_eigenvalues();
    let (lo, hi) = (eig.min(), eig.max());
    (lo > SEPARABLE * hi).then(|| info.clone())
}

/// Per run, the column of coefficient `p` on channel `ch` in `fit` (empty for a run without
/// the channel): the change of the prediction for a unit change of the coefficient, its
/// chamber states held.
fn column(ctx: &Context, fit: &Fit, p: Param, ch: Channel) -> Vec<Vec<f64>> {
    let mut moved = fit.clone();
    moved.theta[p.index()] += 1.0;
    predict(ctx, &mut moved);
    fit.predictions
        .iter()
        .zip(&moved.predictions)
        .map(|(a, b)| match (&a[ch.index()], &b[ch.index()]) {
            (Some(a), Some(b)) => a.iter().zip(b).map(|(x, y)| y - x).collect(),
            _ => Vec::new(),
        })
        .collect()
}

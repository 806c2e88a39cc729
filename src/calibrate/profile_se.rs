//! Standard errors of the nonlinear (inner) parameters of the accepted effects (issue 23,
//! item 1), from the curvature of the **profile** chi^2 in each parameter: at every trial
//! value the linear coefficients are refitted, so the curvature is the parameter's own
//! information with every linear coefficient's correlation with it taken out.
//!
//! - **Global**: the training chi^2 of the whole model ([`super::linear::linear`] at the trial
//!   value, every free coefficient re-solved, the chamber states at the final coefficients).
//! - **Local** (an effect accepted on strong local evidence, [`super::heldout::LocalEvidence`]):
//!   the chi^2 of the training samples of its bin and channel, the effect's own linear
//!   coefficients refitted on those samples at each trial value (the others held at the final
//!   model's values, as [`super::local_se`] does for the linear parameters). It says how well
//!   the samples where the signature lives pin the parameter.
//!
//! The step: the second central difference (f(x+h) - 2 f(x) + f(x-h)) / h^2 gives
//! se = sqrt(2 s^2 (n/n_eff) / f''), with the residual variance s^2 and the inflation of the
//! global standard errors. The step starts from the parameter's scale ([`first_step`]) and is
//! set to the standard error found (moving at most 10 x at a time) until the two agree within
//! [`AGREE`]: the step is then one standard error, where chi^2 rises by about s^2 n/n_eff on
//! each side. The quadratic-range check: the curvature at twice that step must give the same
//! standard error within [`AGREE`] (a kink, or a profile that is not parabolic over +-2 standard
//! errors, fails it). Where the second difference is not positive the step is widened 3 x
//! (a few samples changing chamber state can outweigh a small step's rise). A curvature that
//! is not positive at any step, a step that fails the check or never
//! settles within [`MAX_STEPS`], or a step that does not fit inside the parameter's search
//! range leave the parameter **unresolved**, with no number ([`Unresolved`]).

use super::campaign::Channel;
pub use super::document::Unresolved;
use super::fit::Fit;
use super::heldout::{bands_of, peak_velocity, LocalEvidence};
use super::library::{InnerRange, InnerSearch, LibraryEffect};
use super::linear::{free_stats, linear, states_at, Base, Context, Inner, Status};
use super::model::{row_of_block, FrictionShape, RunState, Split, NP};
use super::select::Selection;
use super::trials::ShapeTrials;
use crate::pump::Cavitation;
use nalgebra::{DMatrix, DVector};

/// Two standard errors from successive steps agree when their ratio is within 1 +- this.
pub(crate) const AGREE: f64 = 0.2;
/// Most steps tried before a parameter is called unresolved (not quadratic).
pub(crate) const MAX_STEPS: usize = 8;
/// A step moves by at most this factor from the one before.
const STEP_RATIO: f64 = 10.0;
/// The factor a step is widened by where the profile is not convex.
const WIDER: f64 = 3.0;

/// The curvature standard error of one parameter on one set of samples, or why there is none.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Curvature {
    /// The standard error, or why it is unresolved.
    pub(crate) se: std::result::Result<f64, Unresolved>,
    /// The last step tried (the parameter's unit).
    pub(crate) step: f64,
    /// Steps tried.
    pub(crate) steps: usize,
}

/// The standard errors of one nonlinear parameter of an accepted effect in the final model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct NonlinearSe {
    /// Its key within the effect (`regularisation_velocity_m_s`).
    pub(crate) key: &'static str,
    pub(crate) value: f64,
    pub(crate) global: Curvature,
    /// Over the bin of the effect's strong local evidence (`None` without it).
    pub(crate) local: Option<Curvature>,
}

/// The nonlinear parameters' standard errors of every accepted effect with an inner search,
/// in the final model `fit`; `local` gives the strong local evidence of an effect.
pub(crate) fn nonlinear_std_errors(
    ctx: &Context,
    fit: &Fit,
    local: &dyn Fn(LibraryEffect) -> Option<LocalEvidence>,
) -> Vec<(LibraryEffect, Vec<NonlinearSe>)> {
    if fit.states.len() != ctx.runs.len() {
        return Vec::new();
    }
    fit.effects
        .iter()
        .filter_map(|&e| Some((e, e.inner()?)))
        .map(|(e, search)| {
            let profile = Profile::new(ctx, fit, search);
            let ses = (0..search.params().len())
                .map(|k| profile.parameter(k, e, local(e)))
                .collect();
            (e, ses)
        })
        .collect()
}

/// [`nonlinear_std_errors`] of a selection's final model, each accepted effect's local
/// evidence taken when strong.
pub(crate) fn of_selection(ctx: &Context, s: &Selection) -> Vec<(LibraryEffect, Vec<NonlinearSe>)> {
    let local = |e: LibraryEffect| {
        let t = s.accepted.iter().find(|t| t.effect == e)?;
        t.local.filter(|l| l.strong())
    };
    nonlinear_std_errors(ctx, &s.final_fit, &local)
}

/// The scale of the standard errors: 2 s^2 n/n_eff (as the fit's, never below 2).
fn error_scale(fit: &Fit) -> f64 {
    let n = fit.n_train as f64;
    let s2 = (fit.chi2_train / (n - fit.n_params as f64).max(1.0)).max(1.0);
    2.0 * s2 * (n / fit.n_eff).max(1.0)
}

/// One inner search of the final model, its parameters moved one at a time.
struct Profile<'a> {
    ctx: &'a Context,
    fit: &'a Fit,
    search: InnerSearch,
    inner: Inner,
    /// Statistics with no chamber clamped of the channels the search leaves alone.
    base: Base,
    /// The friction shape's cheap trials, built at the first use.
    trials: std::sync::OnceLock<Option<ShapeTrials>>,
}

impl<'a> Profile<'a> {
    fn new(ctx: &'a Context, fit: &'a Fit, search: InnerSearch) -> Self {
        let held = (search != InnerSearch::FrictionShape).then_some(fit.shape);
        Profile {
            ctx,
            fit,
            search,
            inner: Inner {
                cav: fit.cavitation(),
                tau: fit.tau_s,
                shape: fit.shape,
                hose: fit.hose,
            },
            base: free_stats(ctx, &fit.status, held),
            trials: std::sync::OnceLock::new(),
        }
    }

    /// The value of parameter `k` of the search in the final model.
    fn value(&self, k: usize) -> f64 {
        let i = self.inner;
        match (self.search, k) {
            (InnerSearch::ReleasePressure, _) => i.cav.map_or(f64::NAN, |c| c.release_pressure_pa),
            (InnerSearch::FlowLag, _) => i.tau.unwrap_or(f64::NAN),
            (InnerSearch::FrictionShape, 0) => i.shape.stribeck_velocity_m_s,
            (InnerSearch::FrictionShape, _) => i.shape.regularisation_velocity_m_s,
        }
    }

    /// The final model's inner parameters with parameter `k` at `x`.
    fn with(&self, k: usize, x: f64) -> Inner {
        let i = self.inner;
        match (self.search, k) {
            (InnerSearch::ReleasePressure, _) => Inner {
                cav: i.cav.map(|c| Cavitation {
                    release_pressure_pa: x,
                    ..c
                }),
                ..i
            },
            (InnerSearch::FlowLag, _) => Inner { tau: Some(x), ..i },
            (InnerSearch::FrictionShape, 0) => Inner {
                shape: FrictionShape {
                    stribeck_velocity_m_s: x,
                    ..i.shape
                },
                ..i
            },
            (InnerSearch::FrictionShape, _) => Inner {
                shape: FrictionShape {
                    regularisation_velocity_m_s: x,
                    ..i.shape
                },
                ..i
            },
        }
    }

    /// The search range of parameter `k`.
    fn range(&self, k: usize) -> (f64, f64) {
        match self.search.params()[k].range {
            InnerRange::Between(lo, hi) => (lo, hi),
            InnerRange::VapourToAtmosphere => (
                self.ctx.fluid.vapour_pressure_pa,
                0.95 * self.ctx.fluid.atmospheric_pressure_pa,
            ),
        }
    }

    /// The global and (with `local`) local standard errors of parameter `k` of `effect`.
    fn parameter(
        &self,
        k: usize,
        effect: LibraryEffect,
        local: Option<LocalEvidence>,
    ) -> NonlinearSe {
        let x = self.value(k);
        let range = self.range(k);
        let scale = error_scale(self.fit);
        let global = |v: f64| self.global_chi2(k, v);
        let g = curvature(&global, x, first_step(x, range), (scale, range));
        let local = local.map(|l| {
            let bin = LocalBin::new(self.ctx, self.fit, effect, &l);
            let f = |v: f64| bin.chi2(self, k, v);
            // The bin alone pins the parameter less well: start from the global step.
            let h = match g.se {
                Ok(se) => se,
                Err(_) => g.step,
            };
            curvature(&f, x, h, (scale, range))
        });
        NonlinearSe {
            key: self.search.params()[k].key,
            value: x,
            global: g,
            local,
        }
    }

    /// Training chi^2 of the whole model with parameter `k` at `x`, every free linear
    /// coefficient refitted (infinite if the fit fails). The friction shape's on the cheap
    /// trials of its search ([`ShapeTrials`]: the same chi^2 up to round-off, the chamber
    /// states at the final coefficients held).
    fn global_chi2(&self, k: usize, x: f64) -> f64 {
        let prob = (&self.fit.status, Some(&self.base));
        let theta = &self.fit.theta;
        let trials = self.trials.get_or_init(|| {
            (self.search == InnerSearch::FrictionShape)
                .then(|| ShapeTrials::new(self.ctx, prob, theta, self.inner).ok())
                .flatten()
        });
        let inner = self.with(k, x);
        match trials {
            Some(t) => t.chi2(inner.shape),
            None => match linear(self.ctx, prob, theta, inner) {
                Ok(l) => l.total.chi2(&l.x),
                Err(_) => f64::INFINITY,
            },
        }
    }

    /// The chamber states of the final model with parameter `k` at `x` (at the final
    /// coefficients), as its linear fit has them.
    fn states_at(&self, k: usize, x: f64) -> Option<Vec<RunState>> {
        Some(states_at(self.ctx, &self.fit.theta, self.with(k, x), None))
    }
}

/// The first step of parameter `x` on `range`: 1 % of the value, at least 1e-4 of the range.
fn first_step(x: f64, (lo, hi): (f64, f64)) -> f64 {
    (0.01 * x.abs()).max(1e-4 * (hi - lo))
}

/// The curvature standard error of `f` at `x` ([`AGREE`], [`MAX_STEPS`]): `scale` is
/// 2 s^2 n/n_eff, `range` the parameter's search range.
pub(crate) fn curvature(
    f: &(dyn Fn(f64) -> f64 + Sync),
    x: f64,
    first: f64,
    (scale, (lo, hi)): (f64, (f64, f64)),
) -> Curvature {
    let f0 = f(x);
    let se_at = |h: f64| -> std::result::Result<f64, Unresolved> {
        if !(h > 0.0) || x - h < lo || x + h > hi {
            return Err(Unresolved::AtRangeEnd);
        }
        let (fm, fp) = rayon::join(|| f(x - h), || f(x + h));
        let d2 = (fp - 2.0 * f0 + fm) / (h * h);
        if !(d2 > 0.0 && d2.is_finite()) {
            return Err(Unresolved::NotConvex);
        }
        Ok((scale / d2).sqrt())
    };
    let agree = |a: f64, b: f64| (a / b - 1.0).abs() <= AGREE;
    let mut h = first;
    // Not convex at a step: a few samples changing state can outweigh a small step's rise,
    // so a wider step is tried; the reason stays if none is convex.
    let mut flat = false;
    for steps in 1..=MAX_STEPS {
        let done = |se| Curvature { se, step: h, steps };
        let se = match se_at(h) {
            Ok(se) => se,
            Err(Unresolved::NotConvex) if steps < MAX_STEPS => {
                flat = true;
                h *= WIDER;
                continue;
            }
            Err(Unresolved::AtRangeEnd) if flat => return done(Err(Unresolved::NotConvex)),
            Err(why) => return done(Err(why)),
        };
        if agree(se, h) {
            // The step is one standard error: check the curvature at twice the step.
            return done(match se_at(2.0 * h) {
                Ok(se2) if agree(se2, se) => Ok(se),
                Ok(_) => Err(Unresolved::NotQuadratic),
                Err(why) => Err(why),
            });
        }
        h = se.clamp(h / STEP_RATIO, h * STEP_RATIO);
    }
    Curvature {
        se: Err(if flat {
            Unresolved::NotConvex
        } else {
            Unresolved::NotQuadratic
        }),
        step: h,
        steps: MAX_STEPS,
    }
}

/// The training samples of one bin and channel, and the effect's free linear coefficients
/// refitted on them.
struct LocalBin {
    channel: Channel,
    /// Per run, the samples in the bin.
    samples: Vec<Vec<usize>>,
    /// The effect's free linear coefficients (indices into theta).
    own: Vec<usize>,
    sigma: f64,
}

impl LocalBin {
    fn new(ctx: &Context, fit: &Fit, effect: LibraryEffect, local: &LocalEvidence) -> Self {
        let samples = ctx
            .runs
            .iter()
            .map(|run| {
                let vmax = peak_velocity(run);
                (0..run.data.time_s.len())
                    .filter(|&i| {
                        matches!(run.split[i], Split::Train(_))
                            && !run.near_reversal[i]
                            && bands_of(run, i, vmax).contains(&local.band)
                    })
                    .collect()
            })
            .collect();
        let own = effect
            .params(&ctx.present)
            .into_iter()
            .map(|p| p.index())
            .filter(|&j| fit.status[j] == Status::Free)
            .collect();
        LocalBin {
            channel: local.channel,
            samples,
            own,
            sigma: ctx.sigma[local.channel.index()],
        }
    }

    /// The bin's chi^2 with parameter `k` of `p` at `x`, the effect's own free linear
    /// coefficients refitted on the bin's samples (infinite if the model cannot be evaluated).
    /// The prediction is affine in the coefficients for given chamber states, so each sample's
    /// row gives both the prediction at the final coefficients and the own coefficients'
    /// columns.
    fn chi2(&self, p: &Profile, k: usize, x: f64) -> f64 {
        let Some(states) = p.states_at(k, x) else {
            return f64::INFINITY;
        };
        let theta = &p.fit.theta;
        let used: [bool; NP] = std::array::from_fn(|j| theta[j] != 0.0 || self.own.contains(&j));
        let (mut r, mut cols) = (Vec::new(), vec![Vec::new(); self.own.len()]);
        for (ri, idx) in self.samples.iter().enumerate() {
            let run = &p.ctx.runs[ri];
            let Some(y) = run.data.channels[self.channel.index()].as_deref() else {
                continue;
            };
            for &i in idx {
                let (known, row) = row_of_block(run, &states[ri], (self.channel, i), &used);
                let pred = known + row.iter().zip(theta).map(|(a, b)| a * b).sum::<f64>();
                r.push((y[i] - pred) / self.sigma);
                for (c, &j) in cols.iter_mut().zip(&self.own) {
                    c.push(row[j] / self.sigma);
                }
            }
        }
        refitted_chi2(&DVector::from_vec(r), &cols)
    }
}

/// min over a of |r - C a|^2 (C's columns `cols`): r'r - b' (C'C)^+ b with b = C'r.
fn refitted_chi2(r: &DVector<f64>, cols: &[Vec<f64>]) -> f64 {
    let rr = r.dot(r);
    if cols.is_empty() {
        return rr;
    }
    let c = DMatrix::from_fn(r.len(), cols.len(), |i, j| cols[j][i]);
    let ctc = c.transpose() * &c;
    let b = c.transpose() * r;
    let tol = 1e-12 * ctc.diagonal().max().max(f64::MIN_POSITIVE);
    match ctc.pseudo_inverse(tol) {
        Ok(inv) => rr - (b.transpose() * inv * &b)[(0, 0)],
        Err(_) => f64::INFINITY,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// On an exact parabola the step converges and the standard error is the closed form
    /// sqrt(scale / f''), whatever the first step.
    #[test]
    fn curvature_of_a_parabola_is_the_closed_form() {
        let a = 37.0;
        let f = |x: f64| a * (x - 3.0).powi(2) + 5.0;
        for first in [1e-4, 0.01, 0.5, 3.0] {
            let c = curvature(&f, 3.0, first, (2.0, (0.0, 10.0)));
            let want = (2.0 / (2.0 * a)).sqrt();
            let se = c.se.expect("resolved");
            assert!((se / want - 1.0).abs() < 1e-6, "{se} vs {want}");
        }
    }

    /// A flat or concave profile is unresolved, never given a number; so is a step that does
    /// not fit in the range, and a profile whose curvature depends on the step (|x|^1.2 has
    /// f'' ~ h^-0.8: no two steps agree).
    #[test]
    fn unresolved_profiles_get_no_number() {
        let flat = |_x: f64| 4.0;
        let c = curvature(&flat, 1.0, 0.1, (2.0, (0.0, 10.0)));
        assert_eq!(c.se, Err(Unresolved::NotConvex));
        let concave = |x: f64| -(x - 1.0).powi(2);
        assert_eq!(
            curvature(&concave, 1.0, 0.1, (2.0, (0.0, 10.0))).se,
            Err(Unresolved::NotConvex)
        );
        let parabola = |x: f64| 1e-4 * x * x;
        assert_eq!(
            curvature(&parabola, 0.01, 0.001, (2.0, (0.0, 10.0))).se,
            Err(Unresolved::AtRangeEnd)
        );
        let cusp = |x: f64| 1e6 * (x - 5.0).abs().powf(1.2);
        assert_eq!(
            curvature(&cusp, 5.0, 0.1, (2.0, (0.0, 10.0))).se,
            Err(Unresolved::NotQuadratic)
        );
    }

    /// The bin's refit removes the part of the residual its columns explain: with r in the
    /// span of the columns the chi^2 is 0; with r orthogonal to them it is r'r.
    #[test]
    fn refitted_chi2_projects_out_the_columns() {
        let cols = vec![vec![1.0, 0.0, 1.0], vec![0.0, 1.0, 1.0]];
        let inside = DVector::from_vec(vec![2.0, 3.0, 5.0]);
        assert!(refitted_chi2(&inside, &cols).abs() < 1e-12);
        let ortho = DVector::from_vec(vec![1.0, 1.0, -1.0]);
        assert!((refitted_chi2(&ortho, &cols) - 3.0).abs() < 1e-12);
    }
}

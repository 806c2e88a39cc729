//! The calibration result: `calibration.json`, `calibration.md`, SVG plots, the terminal
//! summary and the `--write-pump` fragment. JSON fields: `docs/calibration.md`.

use super::campaign::Channel;
use super::clearance::{self, EXCLUDED};
use super::document::{
    Calibration, ChannelValues, EffectEntry, FitSummary, Indistinguishable, InteractionEntry,
    LocalEvidenceEntry, ResidualAnalysis, RunEntry, UnconstrainedBaseline, Unexplained,
};
/// The document's value types, also at their former path.
pub use super::document::{CavitationLimit, ParameterValue};
use super::document::{LocalCurvature, NonlinearStdError, NONLINEAR_SE_METHOD};
use super::findings::{texts, Finding};
use super::fit::Fit;
use super::library::{searches, InnerSearch, LibraryEffect};
use super::linear::Context;
use super::model::{HoseLaw, Param, Split};
use super::pipeline::CalibrationRun;
use super::profile_se::NonlinearSe;
use super::residual::signature_correlations;
use super::seals::{ClearanceFit, RingsFit};
use super::select::Trial;
pub use super::stats::with_se;
use crate::config::sections::{EffectsSection, FluidSection, PumpSection};
use crate::error::{Error, Result};
use crate::pump::seal::Seal;
use crate::pump::{Effects, PumpParams};
use crate::report::{ensure_dir, write_atomic, write_json_atomic};
use crate::report::{line_plot, LinePlot, Series, SeriesStyle};
use rayon::prelude::*;
use serde_json::Value;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::Path;

/// How the data are split (`holdout_scheme` of `calibration.json`).
const HOLDOUT_SCHEME: &str = "the last whole cycle of each run with at least two whole cycles is held out; the other cycles are training data, dealt into 4 cross-validation folds by cycle index; samples within half a sample step of a velocity reversal are left out everywhere";

/// How effects are selected (`selection_rule` of `calibration.json`).
/// `rejected_because` of an interaction that passed every test but was not chosen.
const LARGER_GAIN: &str =
    "acceptable, but another with a larger cross-validated gain was accepted at this step";

const SELECTION_RULE: &str = "forward selection: add the candidate with the largest cross-validated chi2 gain while the gain exceeds (dp + 3 sqrt(2 dp)) s^2 n/n_eff, BIC on the effective (decorrelated) sample count falls, its own parameters are significant (Wald), the held-out chi2 falls by more than its uncertainty, on some channel the held-out gain is beyond noise (no passengers) and its parameters agree between runs";

impl FitSummary {
    fn of(fit: &Fit, ctx: &Context) -> Self {
        FitSummary {
            cv_chi2: fit.cv_chi2,
            effective_samples: fit.n_eff,
            effects: None,
            fitted: None,
            fitted_parameters: fit.n_params,
            heldout_rmse: ChannelValues::of(&ctx.present, |ch| fit.heldout_rmse[ch.index()]),
            std_errors: None,
            train_chi2: fit.chi2_train,
            train_rmse: ChannelValues::of(&ctx.present, |ch| fit.train_rmse[ch.index()]),
            train_samples: fit.n_train,
        }
    }
}

/// A finite number, or `None`.
fn finite(v: f64) -> Option<f64> {
    v.is_finite().then_some(v)
}

/// Parameter values and standard errors of one fit, by key.
type ParameterMaps = (
    BTreeMap<String, ParameterValue>,
    BTreeMap<String, Option<f64>>,
);

/// The values and standard errors of `effect`'s parameters in `fit` (keys within the effect),
/// or of the baseline's NRC coefficients (their own keys) when `effect` is `None`.
fn parameter_maps(fit: &Fit, effect: Option<LibraryEffect>, ctx: &Context) -> ParameterMaps {
    let mut v = BTreeMap::new();
    let mut s = BTreeMap::new();
    let mut put = |key: &str, value: f64, se: Option<f64>| {
        v.insert(key.to_string(), ParameterValue::number(value));
        s.insert(key.to_string(), se.and_then(finite));
    };
    let params: Vec<Param> = match effect {
        Some(e) => e.params(&ctx.present),
        None => vec![Param::Damping, Param::InvC2],
    };
    for p in params {
        if p == Param::InvC2 {
            put(
                "orifice_coefficient",
                fit.orifice_coefficient(),
                Some(fit.orifice_coefficient_se()),
            );
        } else if effect.is_none() {
            put(p.key(), fit.theta[p.index()], Some(fit.std_err[p.index()]));
        } else {
            put(
                within_effect(p.key()),
                fit.theta[p.index()],
                Some(fit.std_err[p.index()]),
            );
        }
    }
    if let Some(search) = effect.and_then(LibraryEffect::inner) {
        inner_parameter_maps(fit, search, &mut v, &mut s);
    }
    (v, s)
}

/// The `calibration.json` entry of one nonlinear parameter's standard errors.
fn nonlinear_entry(p: &NonlinearSe) -> NonlinearStdError {
    NonlinearStdError {
        local: p.local.map(|c| LocalCurvature {
            local_std_error: c.se.ok(),
            local_step: c.step,
            local_steps: c.steps,
            local_unresolved: c.se.err(),
        }),
        method: NONLINEAR_SE_METHOD.to_string(),
        std_error: p.global.se.ok(),
        step: p.global.step,
        steps: p.global.steps,
        unresolved: p.global.se.err(),
    }
}

/// A parameter's key within its effect (`force_n` of `coulomb_friction.force_n`).
fn within_effect(key: &str) -> &str {
    key.rsplit('.').next().unwrap_or(key)
}

/// The values and standard errors of an inner search's parameters in `fit`, added to `v`
/// and `s` (keys within the effect).
fn inner_parameter_maps(
    fit: &Fit,
    search: InnerSearch,
    v: &mut BTreeMap<String, ParameterValue>,
    s: &mut BTreeMap<String, Option<f64>>,
) {
    let mut put = |k: usize, value: f64, se: Option<f64>| {
        let key = search.params()[k].key.to_string();
        v.insert(key.clone(), ParameterValue::number(value));
        s.insert(key, se.and_then(finite));
    };
    match search {
        InnerSearch::ReleasePressure => {
            put(0, fit.release_pa.unwrap_or(f64::NAN), fit.release_se_pa);
            v.insert(
                "void_persistence".into(),
                ParameterValue::number(fit.void_persistence),
            );
            let limit = if fit.void_persistence == 1.0 {
                CavitationLimit::Vaporous
            } else {
                CavitationLimit::Gaseous
            };
            v.insert("limit".into(), ParameterValue::Limit(limit));
            if fit.hose != HoseLaw::default() {
                v.insert("supply_sensor".into(), ParameterValue::HoseSensor(fit.hose));
            }
        }
        InnerSearch::FlowLag => put(0, fit.tau_s.unwrap_or(f64::NAN), fit.tau_se_s),
        InnerSearch::FrictionShape => {
            put(0, fit.shape.stribeck_velocity_m_s, fit.shape_se[0]);
            put(1, fit.shape.regularisation_velocity_m_s, fit.shape_se[1]);
        }
    }
}

impl CalibrationRun {
    /// All fitted values of the final model and their standard errors, library keys as
    /// `effect.parameter`.
    fn fitted_maps(&self) -> ParameterMaps {
        let f = &self.selection.final_fit;
        let (mut v, mut s) = (BTreeMap::new(), BTreeMap::new());
        let (bv, bs) = parameter_maps(f, None, &self.ctx);
        for p in [Param::Damping, Param::InvC2] {
            if f.free(p) {
                let key = if p == Param::InvC2 {
                    "orifice_coefficient"
                } else {
                    p.key()
                };
                v.insert(key.to_string(), bv[key]);
                s.insert(key.to_string(), bs[key]);
            }
        }
        for t in &self.selection.accepted {
            let (ev, es) = parameter_maps(f, Some(t.effect), &self.ctx);
            let name = t.effect.name();
            v.extend(ev.into_iter().map(|(k, x)| (format!("{name}.{k}"), x)));
            s.extend(es.into_iter().map(|(k, x)| (format!("{name}.{k}"), x)));
        }
        (v, s)
    }

    /// All fitted values of the final model (name -> value), library keys as
    /// `effect.parameter`.
    pub fn fitted(&self) -> BTreeMap<String, ParameterValue> {
        self.fitted_maps().0
    }

    /// The channels present, by short name, comma-separated.
    fn channel_list(&self) -> String {
        let names: Vec<&str> = self.ctx.present.iter().map(|c| c.short()).collect();
        names.join(", ")
    }

    /// Names of the accepted effects, in order.
    pub fn accepted_names(&self) -> Vec<&'static str> {
        self.selection
            .accepted
            .iter()
            .map(|t| t.effect.name())
            .collect()
    }

    /// The effects `t.effect` cannot be told apart from.
    fn twins(&self, effect: LibraryEffect) -> Vec<LibraryEffect> {
        self.selection
            .indistinguishable
            .iter()
            .filter_map(|(w, tw)| {
                if *w == effect {
                    Some(tw.clone())
                } else if tw.contains(&effect) {
                    Some(vec![*w])
                } else {
                    None
                }
            })
            .flatten()
            .collect()
    }

    fn effect_entry(&self, t: &Trial, accepted: bool) -> EffectEntry {
        let (parameters, std_errors) = parameter_maps(&t.fit, Some(t.effect), &self.ctx);
        EffectEntry {
            accepted,
            cv_chi2_gain: t.cv_gain,
            cv_margin: t.cv_margin,
            delta_bic: t.delta_bic,
            heldout_chi2_gain: t.heldout.map(|h| h.total.gain),
            heldout_chi2_gain_uncertainty: t.heldout.map(|h| h.total.uncertainty),
            heldout_rmse: ChannelValues::of(&self.ctx.present, |ch| t.fit.heldout_rmse[ch.index()]),
            indistinguishable_from: self.twins(t.effect),
            local_evidence: t.local.map(|l| LocalEvidenceEntry {
                bin: l.band.to_string(),
                channel: l.channel,
                heldout_chi2_before: l.gain.before,
                heldout_chi2_gain: l.gain.gain,
                heldout_chi2_gain_uncertainty: l.gain.uncertainty,
                samples: l.gain.samples,
                std_errors: if accepted {
                    self.local_errors_of(t.effect)
                } else {
                    BTreeMap::new()
                },
                strong: l.strong(),
            }),
            name: t.effect,
            nonlinear_std_errors: if accepted {
                self.nonlinear_errors_of(t.effect)
            } else {
                BTreeMap::new()
            },
            pair_with: t.pair_with,
            parameters,
            rejected_because: t.reason.as_ref().map(ToString::to_string),
            signature: t.effect.signature().to_string(),
            std_errors,
            step: t.step,
            wald: t.wald,
            wald_limit: t.wald_limit,
        }
    }

    /// The nonlinear parameters' profile standard errors of an accepted effect
    /// ([`CalibrationRun::nonlinear_std_errors`]) by their keys within the effect.
    fn nonlinear_errors_of(&self, effect: LibraryEffect) -> BTreeMap<String, NonlinearStdError> {
        let found = self.nonlinear_std_errors.iter().find(|(e, _)| *e == effect);
        found
            .into_iter()
            .flat_map(|(_, v)| v)
            .map(|p| (p.key.to_string(), nonlinear_entry(p)))
            .collect()
    }

    /// The local standard errors of an accepted effect ([`CalibrationRun::local_std_errors`])
    /// by their keys within the effect.
    fn local_errors_of(&self, effect: LibraryEffect) -> BTreeMap<String, Option<f64>> {
        let found = self.local_std_errors.iter().find(|(e, _)| *e == effect);
        found
            .into_iter()
            .flat_map(|(_, v)| v)
            .map(|(p, se)| (within_effect(p.key()).to_string(), finite(*se)))
            .collect()
    }

    fn interaction_entries(&self) -> Vec<InteractionEntry> {
        let present = &self.ctx.present;
        self.selection
            .interactions
            .iter()
            .map(|i| InteractionEntry {
                accepted: i.accepted,
                cv_chi2_gain: i.cv_gain,
                heldout_rmse: ChannelValues::of(present, |ch| i.heldout_rmse[ch.index()]),
                kind: i.kind,
                members: i.members.clone(),
                rejected_because: match &i.reason {
                    Some(r) => Some(r.to_string()),
                    None if !i.accepted => Some(LARGER_GAIN.into()),
                    None => None,
                },
                step: i.step,
            })
            .collect()
    }

    fn run_entries(&self) -> Vec<RunEntry> {
        self.ctx
            .runs
            .iter()
            .map(|r| RunEntry {
                channels: r.data.present(),
                fitted_period_s: 2.0 * std::f64::consts::PI / r.motion.omega_rad_s,
                fitted_stroke_m: r.motion.stroke_m(),
                heldout_samples: r.split.iter().filter(|s| **s == Split::Holdout).count(),
                inlet_head_m: r.data.heads.inlet_head_m,
                name: r.data.name.clone(),
                outlet_head_m: r.data.heads.outlet_head_m,
                period_s: r.data.period_s,
                position_fit_rms_m: r.motion.residual_rms_m,
                rows: (r.data.rows_per_sample > 1).then_some(r.data.rows),
                rows_per_sample: (r.data.rows_per_sample > 1).then_some(r.data.rows_per_sample),
                samples: r.data.time_s.len(),
                stroke_m: r.data.stroke_m,
                tachometer_gain: r.tachometer_gain,
            })
            .collect()
    }

    fn indistinguishable(&self) -> Vec<Indistinguishable> {
        self.selection
            .indistinguishable
            .iter()
            .map(|(w, t)| Indistinguishable {
                accepted: *w,
                indistinguishable_from: t.clone(),
                reason: format!(
                    "with the channels present ({}) the candidates fit equally well (cross-validated chi2 within the noise margin)",
                    self.channel_list()
                ),
            })
            .collect()
    }

    fn signature_correlations(&self) -> BTreeMap<String, BTreeMap<String, Option<f64>>> {
        signature_correlations(&self.ctx, &self.selection.baseline)
            .into_iter()
            .map(|(ch, l)| {
                let row = l.into_iter().map(|(k, r)| (k.to_string(), finite(r)));
                (ch.short().to_string(), row.collect())
            })
            .collect()
    }

    /// The `calibration.json` document as JSON.
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self.report()).unwrap_or(Value::Null)
    }

    /// The `calibration.json` document.
    pub fn report(&self) -> Calibration {
        let ctx = &self.ctx;
        let sel = &self.selection;
        let mut baseline = FitSummary::of(&sel.baseline, ctx);
        let (bv, bs) = parameter_maps(&sel.baseline, None, ctx);
        baseline.fitted = Some(bv);
        baseline.std_errors = Some(bs);
        let mut final_model = FitSummary::of(&sel.final_fit, ctx);
        final_model.effects = Some(sel.accepted.iter().map(|t| t.effect).collect());
        let mut effects: Vec<EffectEntry> = sel
            .accepted
            .iter()
            .map(|t| self.effect_entry(t, true))
            .collect();
        effects.extend(sel.rejected.iter().map(|t| self.effect_entry(t, false)));
        let held_fixed = Param::ALL
            .iter()
            .filter_map(|p| ctx.fixed[p.index()].map(|v| (p.key().to_string(), v)))
            .collect();
        let (fitted, std_errors) = self.fitted_maps();
        Calibration {
            campaign: self.campaign.name.clone(),
            campaign_file: self.campaign.path.display().to_string(),
            runs: self.run_entries(),
            skipped_runs: self.campaign.skipped.clone(),
            channels: ctx.present.clone(),
            holdout_scheme: HOLDOUT_SCHEME.into(),
            selection_rule: SELECTION_RULE.into(),
            noise_floor_force_n: ctx.sigma[0],
            noise_floor: ChannelValues::of(&ctx.present, |ch| ctx.sigma[ch.index()]),
            held_fixed,
            known_effects: self.known_effects(),
            fitted,
            std_errors,
            baseline,
            final_model,
            effects,
            indistinguishable: self.indistinguishable(),
            interactions: self.interaction_entries(),
            implausible: texts(&self.implausible_findings()),
            unconstrained_baseline: UnconstrainedBaseline {
                viscous_damping_n_s_m: finite(self.unconstrained.viscous_damping_n_s_m),
                orifice_coefficient: finite(self.unconstrained.orifice_coefficient),
            },
            unexplained_residual: Unexplained {
                value: self.unexplained,
                evidence: texts(&self.unexplained_evidence),
            },
            residual_analysis: ResidualAnalysis {
                baseline: self.baseline_structure.clone(),
                final_model: self.final_structure.clone(),
            },
            baseline_signature_correlations: self.signature_correlations(),
            seal: self.rings_fit(),
            clearance: self.clearance_fit(),
        }
    }

    /// A clearance-sealed campaign's gap, with the rod seal's friction from the accepted pure
    /// Coulomb friction; `None` for other campaigns.
    pub fn clearance_fit(&self) -> Option<ClearanceFit> {
        let f = &self.selection.final_fit;
        let friction = self.coulomb_accepted().then(|| {
            let j = Param::Friction.index();
            (f.theta[j], f.std_err[j])
        });
        let d_rod = self.campaign.params.rod_diameter_m;
        Some(self.clearance.clone()?.with_rod_friction(friction, d_rod))
    }

    /// The implausible findings, the clearance seal's included.
    fn implausible_findings(&self) -> Vec<Finding> {
        let mut out = self.implausible.clone();
        out.extend(self.clearance_fit().iter().flat_map(clearance::findings));
        out
    }

    /// The campaign's known effects as reported (a clearance campaign's excluded effects are
    /// held out of the selection, not known).
    fn known_effects(&self) -> Vec<LibraryEffect> {
        let excluded = |e: &LibraryEffect| self.clearance.is_some() && EXCLUDED.contains(e);
        let given = |e: &LibraryEffect| (e.spec().known)(&self.campaign.known_effects).is_some();
        let ctx = &self.ctx;
        ctx.known
            .iter()
            .copied()
            .filter(|e| !excluded(e) || given(e))
            .collect()
    }

    /// Whether the final model holds the pure Coulomb friction (which rings can carry).
    fn coulomb_accepted(&self) -> bool {
        let accepted: Vec<LibraryEffect> =
            self.selection.accepted.iter().map(|t| t.effect).collect();
        let step = accepted
            .iter()
            .any(|e| e.params(&[]).contains(&Param::Friction));
        step && !searches(&accepted, InnerSearch::FrictionShape)
    }

    /// A ring-sealed campaign's rings, split from the fitted damping and (pure Coulomb)
    /// friction by the campaign's assumption; `None` for other campaigns.
    pub fn rings_fit(&self) -> Option<RingsFit> {
        let split = self.campaign.ring_split?;
        let f = &self.selection.final_fit;
        let at = |p: Param| (f.theta[p.index()], f.std_err[p.index()]);
        let friction = self.coulomb_accepted().then(|| at(Param::Friction));
        let p = &self.campaign.params;
        Some(split.fit(
            at(Param::Damping),
            friction,
            p.piston_diameter_m,
            p.rod_diameter_m,
        ))
    }

    /// The calibrated pump parameters and effects (fixed and fitted together).
    pub fn calibrated_pump(&self) -> (PumpParams, Effects) {
        let (mut p, mut e) = self.lumped_pump();
        let seal = match (self.rings_fit(), self.clearance_fit()) {
            (Some(r), _) => Some(Seal::Rings(r.seal())),
            (_, Some(c)) => Some(Seal::Clearance(c.seal())),
            _ => None,
        };
        if let Some(seal) = seal {
            // A clearance seal whose damping was not tied to h (force and leak disagree):
            // the fitted damping that is not the seal's.
            p.viscous_damping_n_s_m = match self.clearance_fit() {
                Some(c) if !c.estimates_agree => p.viscous_damping_n_s_m - c.seal_damping_n_s_m,
                _ => 0.0,
            };
            p.seal = seal;
            if self.coulomb_accepted() {
                e.coulomb_friction = self.campaign.known_effects.coulomb_friction;
            }
        }
        (p, e)
    }

    /// The calibrated pump as the lumped (fixed-seal) model that was fitted.
    fn lumped_pump(&self) -> (PumpParams, Effects) {
        let f = &self.selection.final_fit;
        let mut p = self.campaign.params.clone();
        p.viscous_damping_n_s_m = f.theta[Param::Damping.index()];
        p.orifice_coefficient = f.orifice_coefficient();
        let mut e = self.campaign.known_effects;
        let fitted = f.fitted();
        // In the library's order: a shaped friction replaces the step.
        for x in LibraryEffect::ALL {
            if self.selection.accepted.iter().any(|t| t.effect == x) {
                (x.spec().apply)(&fitted, &mut e);
            }
        }
        (p, e)
    }

    /// The `--write-pump` TOML fragment: `[pump]`, `[fluid]`, `[effects]` of a case file.
    /// Sensor effects (offsets, flow meter, the inlet hose sensor's law during a clamp)
    /// describe the instruments, not the pump, and are written as comments.
    pub fn pump_fragment(&self) -> Result<String> {
        #[derive(serde::Serialize)]
        struct Fragment {
            pump: PumpSection,
            fluid: FluidSection,
            effects: EffectsSection,
        }
        let (p, e) = self.calibrated_pump();
        let frag = Fragment {
            pump: PumpSection::from_params(&p),
            fluid: self.campaign.fluid_section.clone(),
            effects: EffectsSection::from_effects(&e),
        };
        let body =
            toml::to_string(&frag).map_err(|err| Error::model("pump fragment", err.to_string()))?;
        let mut out = format!(
            "# Calibrated pump from campaign `{}` (wavepump calibrate).\n# Accepted effects: {}\n",
            self.campaign.name,
            if self.accepted_names().is_empty() {
                "none".into()
            } else {
                self.accepted_names().join(", ")
            }
        );
        for (k, v) in self.fitted() {
            let sensor = LibraryEffect::ALL
                .iter()
                .any(|e| e.spec().sensor && k.starts_with(e.name()));
            if sensor || k == "cavitation.supply_sensor" {
                let _ = writeln!(out, "# sensor: {k} = {v}");
            }
        }
        out.push('\n');
        out.push_str(&body);
        Ok(out)
    }

    /// The fragment, refused when the fitted pump is not physical (C_orifice outside (0, 1],
    /// c_visc negative or non-finite): a pump is never clamped into range silently. `path`
    /// is the pump file the error names.
    pub fn checked_pump_fragment(&self, path: &Path) -> Result<String> {
        let (p, _) = self.lumped_pump();
        let c = p.orifice_coefficient;
        let d = p.viscous_damping_n_s_m;
        let refuse = |key: &str, reason: String| {
            Err(Error::invalid(
                path,
                key,
                format!(
                    "not written: {reason} (campaign {})",
                    self.campaign.path.display()
                ),
            ))
        };
        if !(c.is_finite() && c > 0.0 && c <= 1.0) {
            return refuse(
                "pump.orifice_coefficient",
                format!("the fitted C_orifice {c:.4e} is not physical (it must lie in (0, 1]); check the runs' position and force channels"),
            );
        }
        if !(d.is_finite() && d >= 0.0) {
            return refuse(
                "pump.viscous_damping_n_s_m",
                format!("the fitted c_visc {d:.4e} N s/m is not physical"),
            );
        }
        if self.campaign.ring_split.is_some() || self.clearance.is_some() {
            // The split rings or the fitted gap must load as a pump: the ranges of [pump.seal].
            let (rings, _) = self.calibrated_pump();
            if let Err(e) =
                PumpSection::from_params(&rings).validate(path, &self.campaign.fluid_section)
            {
                return refuse("pump.seal", format!("the fitted seal does not load ({e})"));
            }
        }
        self.pump_fragment()
    }

    /// Write the checked fragment ([`CalibrationRun::checked_pump_fragment`]) atomically.
    pub fn write_pump(&self, path: &Path) -> Result<()> {
        if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            ensure_dir(dir)?;
        }
        Ok(write_atomic(
            path,
            self.checked_pump_fragment(path)?.as_bytes(),
        )?)
    }

    /// A readable summary for the terminal.
    pub fn summary(&self) -> String {
        let s = &self.selection;
        let mut o = String::new();
        let _ = writeln!(
            o,
            "calibration of `{}`: {} runs ({} skipped), channels {}",
            self.campaign.name,
            self.ctx.runs.len(),
            self.campaign.skipped.len(),
            self.channel_list()
        );
        for sk in &self.campaign.skipped {
            let _ = writeln!(o, "  skipped run {}: {}", sk.name, sk.reason);
        }
        let _ = writeln!(o, "  noise floor (force): {:.2} N", self.ctx.sigma[0]);
        let _ = writeln!(
            o,
            "  baseline: C_orifice {:.4}, c_visc {:.1} N s/m, held-out force RMSE {:.2} N",
            s.baseline.orifice_coefficient(),
            s.baseline.theta[0],
            s.baseline.heldout_rmse[0]
        );
        for t in &s.accepted {
            let _ = writeln!(
                o,
                "  + {:<17} held-out force RMSE {:.2} N  ({})",
                t.effect.name(),
                t.fit.heldout_rmse[0],
                t.effect
                    .describe(&s.final_fit.fitted(), &self.campaign.params)
            );
        }
        for (w, tw) in &s.indistinguishable {
            let _ = writeln!(
                o,
                "  ! {} cannot be told apart from {} with these channels",
                w.name(),
                tw.iter().map(|e| e.name()).collect::<Vec<_>>().join(", ")
            );
        }
        let _ = writeln!(
            o,
            "  final: C_orifice {:.4}, c_visc {:.1} N s/m, held-out force RMSE {:.2} N ({:.2} x noise floor)",
            s.final_fit.orifice_coefficient(),
            s.final_fit.theta[0],
            s.final_fit.heldout_rmse[0],
            s.final_fit.heldout_rmse[0] / self.ctx.sigma[0]
        );
        for i in &self.implausible_findings() {
            let _ = writeln!(o, "  implausible: {i}");
        }
        if self.unexplained {
            let _ = writeln!(o, "  UNEXPLAINED residual structure remains:");
            for e in &self.unexplained_evidence {
                let _ = writeln!(o, "    {e}");
            }
        } else {
            let _ = writeln!(o, "  residual: no structure above the noise floor");
        }
        o
    }

    /// The `calibration.md` report.
    pub fn markdown(&self) -> String {
        let s = &self.selection;
        let mut o = String::new();
        let _ = writeln!(o, "# Calibration of `{}`\n", self.campaign.name);
        let _ = writeln!(
            o,
            "Campaign file `{}`; {} runs used, {} skipped. Channels: {}.\n",
            self.campaign.path.display(),
            self.ctx.runs.len(),
            self.campaign.skipped.len(),
            self.channel_list()
        );
        for sk in &self.campaign.skipped {
            let _ = writeln!(o, "- skipped **{}**: {}", sk.name, sk.reason);
        }
        let _ = writeln!(o, "## What was found\n");
        let _ = writeln!(o, "Baseline (NRC model, c_visc and C_orifice fitted jointly over all training runs): C_orifice = {:.4}, c_visc = {:.1} N s/m.\n", s.baseline.orifice_coefficient(), s.baseline.theta[0]);
        if s.accepted.is_empty() {
            let _ = writeln!(o, "No library effect improved the cross-validated fit by more than noise explains: the NRC model suffices.\n");
        }
        for t in &s.accepted {
            let _ = writeln!(
                o,
                "- **{}**: {}. Held-out force RMSE after adding it: {:.2} N.",
                t.effect.name(),
                t.effect
                    .describe(&s.final_fit.fitted(), &self.campaign.params),
                t.fit.heldout_rmse[0]
            );
            self.markdown_pair_and_local(t, &mut o);
            self.markdown_nonlinear(t.effect, &mut o);
        }
        for (w, tw) in &s.indistinguishable {
            let _ = writeln!(o, "- **{}** and **{}** cannot be told apart with the channels present; both explain the data equally well (pressure channels would separate valve cracking from friction).", w.name(), tw.iter().map(|e| e.name()).collect::<Vec<_>>().join("**, **"));
        }
        let _ = writeln!(
            o,
            "\nFinal: C_orifice = {}, c_visc = {} N s/m.\n",
            with_se(
                s.final_fit.orifice_coefficient(),
                s.final_fit.orifice_coefficient_se()
            ),
            with_se(s.final_fit.theta[0], s.final_fit.std_err[0])
        );
        if let Some(r) = self.rings_fit() {
            let _ = writeln!(o, "Seal kind `rings`: {}. `--write-pump` writes these coefficients per metre as `[pump.seal]`:\n", r.assumption);
            for (k, v) in r.lines() {
                let _ = writeln!(o, "- `{k}` = {v}");
            }
            let _ = writeln!(o);
        }
        if let Some(c) = self.clearance_fit() {
            let _ = writeln!(o, "Seal kind `clearance`: {}. The measured channels are fitted with the leak at h taken off. `--write-pump` writes `[pump.seal]` with this clearance:\n", c.assumption);
            for (k, v) in c.lines() {
                let _ = writeln!(o, "- {k}: {v}");
            }
            let _ = writeln!(o);
        }
        let _ = writeln!(o, "Fitted parameters with their standard errors:\n");
        let (fitted, se) = self.fitted_maps();
        for (k, v) in fitted {
            if let Some(v) = v.as_f64() {
                let e = se.get(&k).copied().flatten().unwrap_or(f64::NAN);
                let _ = writeln!(o, "- `{k}` = {}", with_se(v, e));
            }
        }
        let _ = writeln!(o);
        self.markdown_errors_and_residual(&mut o);
        let _ = writeln!(o, "\n## Plots\n\n- `force_<run>.png/.svg`: measured force, baseline and final model\n- `residual_phase.png/.svg`: force residual against phase, baseline and final\n");
        o
    }

    /// `calibration.md`'s error table (held-out RMSE before and after) and residual section.
    /// Under an accepted effect: the pair it was accepted with, and its strong local evidence
    /// with the local standard errors.
    fn markdown_pair_and_local(&self, t: &Trial, o: &mut String) {
        if let Some(other) = t.pair_with {
            let _ = writeln!(o, "  Accepted together with **{}** (no single candidate was accepted and a structured residual remained; each member earned its place over the other alone).", other.name());
        }
        let Some(l) = t.local.filter(|l| l.strong()) else {
            return;
        };
        let se = self.local_errors_of(t.effect);
        let se: Vec<String> = se
            .iter()
            .map(|(k, v)| format!("{k} +- {}", v.map_or("n/a".into(), |v| format!("{v:.3e}"))))
            .collect();
        let _ = writeln!(o, "  Strong local evidence: {l}.");
        if !se.is_empty() {
            let _ = writeln!(
                o,
                "  Local standard errors (that bin alone): {}.",
                se.join(", ")
            );
        }
    }

    /// Under an accepted effect: its nonlinear parameters' profile standard errors, global and
    /// local, or why a parameter is unresolved.
    fn markdown_nonlinear(&self, effect: LibraryEffect, o: &mut String) {
        let text = |c: &super::profile_se::Curvature| match c.se {
            Ok(se) => format!("+- {se:.3e}"),
            Err(why) => why.to_string(),
        };
        let found = self.nonlinear_std_errors.iter().find(|(e, _)| *e == effect);
        let items: Vec<String> = found
            .into_iter()
            .flat_map(|(_, v)| v)
            .map(|p| {
                let local = p.local.map_or(String::new(), |c| {
                    format!(" (that bin alone: {})", text(&c))
                });
                format!("{} = {:.6e} {}{local}", p.key, p.value, text(&p.global))
            })
            .collect();
        if !items.is_empty() {
            let _ = writeln!(o, "  Nonlinear parameters (curvature of the profile chi^2, linear coefficients refitted): {}.", items.join("; "));
        }
    }

    fn markdown_errors_and_residual(&self, o: &mut String) {
        let s = &self.selection;
        let _ = writeln!(o, "## Error before and after (held-out cycles)\n\n| channel | noise floor | baseline | final |\n|---|---|---|---|");
        for ch in &self.ctx.present {
            let _ = writeln!(
                o,
                "| {} [{}] | {:.4e} | {:.4e} | {:.4e} |",
                ch.short(),
                ch.display_unit(),
                self.ctx.sigma[ch.index()],
                s.baseline.heldout_rmse[ch.index()],
                s.final_fit.heldout_rmse[ch.index()]
            );
        }
        let _ = writeln!(o, "\nHold-out: the last whole cycle of each run; selection used 4-fold cross-validation over the other cycles and BIC on the decorrelated sample count.\n");
        let _ = writeln!(o, "## Residual\n");
        if self.unexplained {
            let _ = writeln!(
                o,
                "**A structured residual remains that no library effect explains:**\n"
            );
            for e in &self.unexplained_evidence {
                let _ = writeln!(o, "- {e}");
            }
        } else {
            let _ = writeln!(
                o,
                "No residual structure above the noise floor after selection."
            );
        }
        for i in &self.implausible_findings() {
            let _ = writeln!(o, "- implausible coefficient: {i}");
        }
    }

    /// Write `calibration.json`, `calibration.md` and the plots into `dir`.
    pub fn write_outputs(&self, dir: &Path) -> Result<()> {
        ensure_dir(dir)?;
        let report = self.report();
        write_json_atomic(&dir.join("calibration.json"), &report)?;
        write_atomic(&dir.join("calibration.md"), self.markdown().as_bytes())?;
        // The plots are independent files: drawn at the same time.
        let (force_plots, phase) =
            rayon::join(|| self.force_plots(dir), || self.residual_phase_plot(dir));
        let force_plots = force_plots?;
        phase?;
        super::page::write_calibration_page(
            &report,
            &force_plots,
            (&self.campaign.path, self.campaign.pump_file.as_deref()),
            dir,
        )?;
        Ok(())
    }

    /// The `force_<run>` plots (measured force, baseline and final model) of the runs with a
    /// force channel: (run name, plot file stem) of each.
    fn force_plots(&self, dir: &Path) -> Result<Vec<(String, String)>> {
        let s = &self.selection;
        let mut force_plots = Vec::new();
        for (r, run) in self.ctx.runs.iter().enumerate() {
            let (Some(y), Some(b), Some(f)) = (
                run.data.channels[0].as_ref(),
                s.baseline.predictions[r][0].as_ref(),
                s.final_fit.predictions[r][0].as_ref(),
            ) else {
                continue;
            };
            let t = &run.data.time_s;
            let safe: String = run
                .data
                .name
                .chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                        c
                    } else {
                        '_'
                    }
                })
                .collect();
            let spec = LinePlot {
                title: format!("{}: rod force, measured and model", run.data.name),
                x_label: "Time [s]".into(),
                y_label: "Rod force [N]".into(),
                // The models dashed under the measured trace, drawn last on top.
                series: vec![
                    Series::line("baseline model (NRC, refitted)", t.clone(), b.clone())
                        .styled(SeriesStyle::Dashed),
                    Series::line("final model", t.clone(), f.clone()).styled(SeriesStyle::Dashed),
                    Series::line("measured (load cell)", t.clone(), y.clone()),
                ],
                log_x: false,
                y_from_zero: false,
            };
            force_plots.push((run.data.name.clone(), format!("force_{safe}"), spec));
        }
        // Drawn in parallel: each plot is its own files (the folder's manifest is sorted).
        let drawn: Vec<_> = force_plots
            .par_iter()
            .map(|(_, stem, spec)| line_plot(&dir.join(stem), spec))
            .collect();
        for d in drawn {
            d.map_err(|e| Error::model("plot", e.to_string()))?;
        }
        Ok(force_plots.into_iter().map(|(n, s, _)| (n, s)).collect())
    }

    /// The `residual_phase` plot: the force residual against phase, baseline and final, as the
    /// mean and the mean +- one standard deviation in [`PLOT_PHASE_BINS`] phase bins (a point
    /// per sample would be hundreds of thousands of SVG circles). Samples in the reversal band
    /// are left out, as in the fit: their bins are gaps in the lines.
    fn residual_phase_plot(&self, dir: &Path) -> Result<()> {
        let s = &self.selection;
        let x: Vec<f64> = (0..PLOT_PHASE_BINS)
            .map(|k| (k as f64 + 0.5) * 2.0 * PI / PLOT_PHASE_BINS as f64)
            .collect();
        let mut series = Vec::new();
        for (label, fit, style) in [
            ("baseline", &s.baseline, SeriesStyle::Dashed),
            ("final", &s.final_fit, SeriesStyle::Line),
        ] {
            let mut bins = vec![PhaseBin::default(); PLOT_PHASE_BINS];
            for (r, run) in self.ctx.runs.iter().enumerate() {
                let Some(res) = fit.residual(&self.ctx, r, Channel::Force) else {
                    continue;
                };
                for (i, v) in res.iter().enumerate() {
                    if !run.near_reversal[i] {
                        let k = (run.phase_rad[i] / (2.0 * PI) * PLOT_PHASE_BINS as f64).floor();
                        bins[(k as usize) % PLOT_PHASE_BINS].add(*v);
                    }
                }
            }
            let (mean, sd): (Vec<f64>, Vec<f64>) = bins.iter().map(PhaseBin::mean_sd).unzip();
            let shifted = |sign: f64| -> Vec<f64> {
                mean.iter().zip(&sd).map(|(m, d)| m + sign * d).collect()
            };
            series.push(
                Series::line(format!("{label}: mean + 1 sd"), x.clone(), shifted(1.0))
                    .styled(SeriesStyle::Dashed),
            );
            series.push(
                Series::line(format!("{label}: mean - 1 sd"), x.clone(), shifted(-1.0))
                    .styled(SeriesStyle::Dashed),
            );
            series.push(Series::line(format!("{label}: mean"), x.clone(), mean).styled(style));
        }
        let spec = LinePlot {
            title: format!(
                "Rod-force residual against phase ({PLOT_PHASE_BINS} bins; 0 = mid-stroke moving up; reversal band left out)"
            ),
            x_label: "Phase [rad]".into(),
            y_label: "Rod force, measured - model [N]".into(),
            series,
            log_x: false,
            y_from_zero: false,
        };
        line_plot(&dir.join("residual_phase"), &spec)
            .map_err(|e| Error::model("plot", e.to_string()))?;
        Ok(())
    }
}

/// Phase bins of the `residual_phase` plot (finer than the residual analysis's
/// [`super::residual::PHASE_BINS`]: the plot shows the shape, the analysis tests it).
const PLOT_PHASE_BINS: usize = 96;

/// One phase bin's running mean and sum of squared deviations (Welford's update).
#[derive(Debug, Clone, Copy, Default)]
struct PhaseBin {
    n: usize,
    mean: f64,
    m2: f64,
}

impl PhaseBin {
    fn add(&mut self, v: f64) {
        self.n += 1;
        let d = v - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (v - self.mean);
    }

    /// The bin's mean and standard deviation; NaN (a gap in the line) for an empty bin.
    fn mean_sd(&self) -> (f64, f64) {
        if self.n == 0 {
            return (f64::NAN, f64::NAN);
        }
        (self.mean, (self.m2 / self.n as f64).sqrt())
    }
}

#[cfg(test)]
mod tests {
    use super::{with_se, PhaseBin};

    #[test]
    fn a_phase_bin_gives_the_mean_and_population_sd_or_a_gap() {
        let mut b = PhaseBin::default();
        assert!(b.mean_sd().0.is_nan() && b.mean_sd().1.is_nan());
        // 1e6 offset: the naive sum of squares would lose the spread to cancellation.
        for v in [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0] {
            b.add(1.0e6 + v);
        }
        let (m, sd) = b.mean_sd();
        assert!((m - (1.0e6 + 5.0)).abs() < 1e-9, "{m}");
        assert!((sd - 2.0).abs() < 1e-9, "{sd}");
    }

    #[test]
    fn standard_errors_at_sensible_precision() {
        assert_eq!(with_se(0.413_62, 0.000_21), "0.41362 +- 0.00021");
        assert_eq!(with_se(1599.14, 12.3), "1599 +- 12");
        assert_eq!(with_se(30.04, 0.35), "30.04 +- 0.35");
        assert_eq!(with_se(2.0e-9, 3.0e-10), "2.000e-9 +- 3.00e-10");
        assert!(with_se(1.0, 0.0).contains("unknown"));
    }
}

//! The calibration result: `calibration.json`, `calibration.md`, SVG plots, the terminal
//! summary and the `--write-pump` fragment. JSON fields: `docs/calibration.md`.

use super::campaign::SkippedRun;
use super::campaign::{Campaign, Channel};
use super::fit::{Context, Fit, Status};
use super::library::LibraryEffect;
use super::model::{Param, Split, NCH};
use super::residual::{signature_correlations, ChannelStructure};
use super::select::{Selection, Trial};
use crate::config::sections::{EffectsSection, FluidSection, PumpSection};
use crate::error::{Error, Result};
use crate::pump::{CoulombFriction, Effects, FluidInertia, PumpParams, ValveCracking};
use crate::report::{ensure_dir, write_atomic, write_json_atomic};
use crate::report::{line_plot, LinePlot, Series, SeriesStyle};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::fmt::Write as _;
use std::path::Path;

/// The `calibration.json` document (fields: `docs/calibration.md`), written by serde and read
/// back as this type. The per-run, per-effect and residual-analysis entries keep their keys
/// (which depend on the channels present) as JSON objects.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub campaign: String,
    pub campaign_file: String,
    pub runs: Vec<Value>,
    pub skipped_runs: Vec<SkippedRun>,
    pub channels: Vec<String>,
    pub holdout_scheme: String,
    pub selection_rule: String,
    pub noise_floor_force_n: f64,
    pub noise_floor: Map<String, Value>,
    pub held_fixed: Map<String, Value>,
    pub known_effects: Vec<String>,
    pub fitted: Map<String, Value>,
    pub std_errors: Map<String, Value>,
    pub baseline: Map<String, Value>,
    #[serde(rename = "final")]
    pub final_model: Map<String, Value>,
    pub effects: Vec<Value>,
    pub indistinguishable: Vec<Indistinguishable>,
    pub implausible: Vec<String>,
    pub unconstrained_baseline: UnconstrainedBaseline,
    pub unexplained_residual: Unexplained,
    pub residual_analysis: ResidualAnalysis,
    pub baseline_signature_correlations: Map<String, Value>,
}

/// Accepted effect and the candidates it cannot be told apart from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Indistinguishable {
    pub accepted: String,
    pub indistinguishable_from: Vec<String>,
    pub reason: String,
}

/// The baseline fitted without bounds (plausibility check); `None` where not physical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnconstrainedBaseline {
    pub viscous_damping_n_s_m: Option<f64>,
    pub orifice_coefficient: Option<f64>,
}

/// Whether structure remains that no library effect explains, with the evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unexplained {
    pub value: bool,
    pub evidence: Vec<String>,
}

/// Residual structure per channel of the baseline and the final model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualAnalysis {
    pub baseline: Value,
    #[serde(rename = "final")]
    pub final_model: Value,
}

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
    /// Unconstrained baseline (c_visc, C_orifice) for the plausibility check.
    pub unconstrained: (f64, f64),
    pub implausible: Vec<String>,
    pub unexplained: bool,
    pub unexplained_evidence: Vec<String>,
}

fn param_value_map(
    fit: &Fit,
    effect: Option<LibraryEffect>,
    ctx: &Context,
) -> (Map<String, Value>, Map<String, Value>) {
    let mut v = Map::new();
    let mut s = Map::new();
    let params: Vec<Param> = match effect {
        Some(e) => e.params(&ctx.present),
        None => vec![Param::Damping, Param::InvC2],
    };
    for p in params {
        if p == Param::InvC2 {
            v.insert(
                "orifice_coefficient".into(),
                json!(fit.orifice_coefficient()),
            );
            s.insert(
                "orifice_coefficient".into(),
                json!(fit.orifice_coefficient_se()),
            );
            continue;
        }
        let key = p.key().rsplit('.').next().unwrap_or(p.key()).to_string();
        let key = if effect.is_none() {
            p.key().to_string()
        } else {
            key
        };
        v.insert(key.clone(), json!(fit.theta[p.index()]));
        s.insert(key, json!(fit.std_err[p.index()]));
    }
    match effect {
        Some(LibraryEffect::Cavitation) => {
            v.insert("release_pressure_pa".into(), json!(fit.release_pa));
            s.insert("release_pressure_pa".into(), json!(fit.release_se_pa));
            v.insert("void_persistence".into(), json!(fit.void_persistence));
            let limit = if fit.void_persistence == 1.0 {
                "vaporous"
            } else {
                "gaseous"
            };
            v.insert("limit".into(), json!(limit));
        }
        Some(LibraryEffect::Flowmeter) => {
            v.insert("time_constant_s".into(), json!(fit.tau_s));
            s.insert("time_constant_s".into(), json!(fit.tau_se_s));
        }
        Some(LibraryEffect::StribeckFriction) => {
            let sh = fit.shape;
            v.insert(
                "stribeck_velocity_m_s".into(),
                json!(sh.stribeck_velocity_m_s),
            );
            s.insert("stribeck_velocity_m_s".into(), json!(fit.shape_se[0]));
            let key = "regularisation_velocity_m_s";
            v.insert(key.into(), json!(sh.regularisation_velocity_m_s));
            s.insert(key.into(), json!(fit.shape_se[1]));
        }
        _ => {}
    }
    (v, s)
}

fn rmse_fields(fit: &Fit, ctx: &Context) -> Map<String, Value> {
    let mut m = Map::new();
    for ch in &ctx.present {
        m.insert(
            format!("heldout_{}_rmse_{}", ch.short(), ch.unit()),
            json!(fit.heldout_rmse[ch.index()]),
        );
        m.insert(
            format!("train_{}_rmse_{}", ch.short(), ch.unit()),
            json!(fit.train_rmse[ch.index()]),
        );
    }
    m.insert("cv_chi2".into(), json!(fit.cv_chi2));
    m.insert("train_chi2".into(), json!(fit.chi2_train));
    m.insert("train_samples".into(), json!(fit.n_train));
    m.insert("effective_samples".into(), json!(fit.n_eff));
    m.insert("fitted_parameters".into(), json!(fit.n_params));
    m
}

impl CalibrationRun {
    /// All fitted values of the final model (name -> value), library keys as
    /// `effect.parameter`.
    pub fn fitted(&self) -> Map<String, Value> {
        let f = &self.selection.final_fit;
        let mut m = Map::new();
        if f.free(Param::Damping) {
            m.insert("viscous_damping_n_s_m".into(), json!(f.theta[0]));
        }
        if f.free(Param::InvC2) {
            m.insert("orifice_coefficient".into(), json!(f.orifice_coefficient()));
        }
        for t in &self.selection.accepted {
            let (v, _) = param_value_map(f, Some(t.effect), &self.ctx);
            for (k, val) in v {
                m.insert(format!("{}.{k}", t.effect.name()), val);
            }
        }
        m
    }

    fn fitted_se(&self) -> Map<String, Value> {
        let f = &self.selection.final_fit;
        let mut m = Map::new();
        if f.free(Param::Damping) {
            m.insert("viscous_damping_n_s_m".into(), json!(f.std_err[0]));
        }
        if f.free(Param::InvC2) {
            m.insert(
                "orifice_coefficient".into(),
                json!(f.orifice_coefficient_se()),
            );
        }
        for t in &self.selection.accepted {
            let (_, s) = param_value_map(f, Some(t.effect), &self.ctx);
            for (k, val) in s {
                m.insert(format!("{}.{k}", t.effect.name()), val);
            }
        }
        m
    }

    /// Names of the accepted effects, in order.
    pub fn accepted_names(&self) -> Vec<&'static str> {
        self.selection
            .accepted
            .iter()
            .map(|t| t.effect.name())
            .collect()
    }

    fn effect_entry(&self, t: &Trial, accepted: bool) -> Value {
        let (v, s) = param_value_map(&t.fit, Some(t.effect), &self.ctx);
        let twins: Vec<&str> = self
            .selection
            .indistinguishable
            .iter()
            .filter_map(|(w, tw)| {
                if *w == t.effect {
                    Some(tw.iter().map(|e| e.name()).collect::<Vec<_>>())
                } else if tw.contains(&t.effect) {
                    Some(vec![w.name()])
                } else {
                    None
                }
            })
            .flatten()
            .collect();
        let mut e = json!({
            "name": t.effect.name(),
            "accepted": accepted,
            "step": t.step,
            "parameters": v,
            "std_errors": s,
            "heldout_force_rmse_n": t.fit.heldout_rmse[0],
            "cv_chi2_gain": t.cv_gain,
            "cv_margin": t.cv_margin,
            "delta_bic": t.delta_bic,
            "wald": t.wald,
            "wald_limit": t.wald_limit,
            "heldout_chi2_gain": t.heldout_gain,
            "heldout_chi2_gain_uncertainty": t.heldout_uncertainty,
            "rejected_because": t.reason,
            "signature": t.effect.signature(),
            "indistinguishable_from": twins,
        });
        for ch in &self.ctx.present {
            if *ch != Channel::Force {
                e[format!("heldout_{}_rmse_{}", ch.short(), ch.unit())] =
                    json!(t.fit.heldout_rmse[ch.index()]);
            }
        }
        e
    }

    /// The `calibration.json` document as JSON.
    pub fn to_json(&self) -> Value {
        serde_json::to_value(self.report()).unwrap_or(Value::Null)
    }

    /// The `calibration.json` document.
    pub fn report(&self) -> Calibration {
        let ctx = &self.ctx;
        let sel = &self.selection;
        let runs: Vec<Value> = ctx
            .runs
            .iter()
            .map(|r| {
                json!({
                    "name": r.data.name,
                    "period_s": r.data.period_s,
                    "fitted_period_s": 2.0 * std::f64::consts::PI / r.motion.omega_rad_s,
                    "stroke_m": r.data.stroke_m,
                    "fitted_stroke_m": r.motion.stroke_m(),
                    "inlet_head_m": r.data.heads.inlet_head_m,
                    "outlet_head_m": r.data.heads.outlet_head_m,
                    "samples": r.data.time_s.len(),
                    "heldout_samples": r.split.iter().filter(|s| **s == Split::Holdout).count(),
                    "position_fit_rms_m": r.motion.residual_rms_m,
                    "tachometer_gain": r.tachometer_gain,
                    "channels": r.data.present().iter().map(|c| c.short()).collect::<Vec<_>>(),
                })
            })
            .collect();
        let mut noise = Map::new();
        for ch in &ctx.present {
            noise.insert(
                format!("{}_{}", ch.short(), ch.unit()),
                json!(ctx.sigma[ch.index()]),
            );
        }
        let mut baseline = rmse_fields(&sel.baseline, ctx);
        let (bv, bs) = param_value_map(&sel.baseline, None, ctx);
        baseline.insert("fitted".into(), Value::Object(bv));
        baseline.insert("std_errors".into(), Value::Object(bs));
        let mut fin = rmse_fields(&sel.final_fit, ctx);
        fin.insert("effects".into(), json!(self.accepted_names()));
        let mut effects: Vec<Value> = sel
            .accepted
            .iter()
            .map(|t| self.effect_entry(t, true))
            .collect();
        effects.extend(sel.rejected.iter().map(|t| self.effect_entry(t, false)));
        let sig: Map<String, Value> = signature_correlations(ctx, &sel.baseline)
            .into_iter()
            .map(|(ch, l)| {
                (
                    ch.short().to_string(),
                    Value::Object(
                        l.into_iter()
                            .map(|(k, r)| (k.to_string(), json!(r)))
                            .collect(),
                    ),
                )
            })
            .collect();
        let indist: Vec<Indistinguishable> = sel
            .indistinguishable
            .iter()
            .map(|(w, t)| Indistinguishable {
                accepted: w.name().into(),
                indistinguishable_from: t.iter().map(|e| e.name().to_string()).collect(),
                reason: format!(
                    "with the channels present ({}) the candidates fit equally well (cross-validated chi2 within the noise margin)",
                    ctx.present.iter().map(|c| c.short()).collect::<Vec<_>>().join(", ")
                ),
            })
            .collect();
        let fixed: Map<String, Value> = Param::ALL
            .iter()
            .filter_map(|p| ctx.fixed[p.index()].map(|v| (p.key().to_string(), json!(v))))
            .collect();
        let finite = |v: f64| v.is_finite().then_some(v);
        Calibration {
            campaign: self.campaign.name.clone(),
            campaign_file: self.campaign.path.display().to_string(),
            runs,
            skipped_runs: self.campaign.skipped.clone(),
            channels: ctx.present.iter().map(|c| c.short().to_string()).collect(),
            holdout_scheme: "the last whole cycle of each run with at least two whole cycles is held out; the other cycles are training data, dealt into 4 cross-validation folds by cycle index; samples within half a sample step of a velocity reversal are left out everywhere".into(),
            selection_rule: "forward selection: add the candidate with the largest cross-validated chi2 gain while the gain exceeds (dp + 3 sqrt(2 dp)) s^2 n/n_eff, BIC on the effective (decorrelated) sample count falls, its own parameters are significant (Wald), the held-out chi2 falls by more than its uncertainty and its parameters agree between runs".into(),
            noise_floor_force_n: ctx.sigma[0],
            noise_floor: noise,
            held_fixed: fixed,
            known_effects: ctx.known.iter().map(|e| e.name().to_string()).collect(),
            fitted: self.fitted(),
            std_errors: self.fitted_se(),
            baseline,
            final_model: fin,
            effects,
            indistinguishable: indist,
            implausible: self.implausible.clone(),
            unconstrained_baseline: UnconstrainedBaseline {
                viscous_damping_n_s_m: finite(self.unconstrained.0),
                orifice_coefficient: finite(self.unconstrained.1),
            },
            unexplained_residual: Unexplained {
                value: self.unexplained,
                evidence: self.unexplained_evidence.clone(),
            },
            residual_analysis: ResidualAnalysis {
                baseline: json!(self.baseline_structure),
                final_model: json!(self.final_structure),
            },
            baseline_signature_correlations: sig,
        }
    }

    /// The calibrated pump parameters and effects (fixed and fitted together).
    pub fn calibrated_pump(&self) -> (PumpParams, Effects) {
        let f = &self.selection.final_fit;
        let mut p = self.campaign.params.clone();
        p.viscous_damping_n_s_m = f.theta[Param::Damping.index()];
        p.orifice_coefficient = f.orifice_coefficient();
        let mut e = self.campaign.known_effects;
        let has = |x: LibraryEffect| self.selection.accepted.iter().any(|t| t.effect == x);
        if has(LibraryEffect::FluidInertia) {
            e.fluid_inertia = Some(FluidInertia {
                inlet_hose_length_m: f.theta[Param::InletLength.index()],
                outlet_hose_length_m: f.theta[Param::OutletLength.index()],
            });
        }
        if has(LibraryEffect::StribeckFriction) {
            e.coulomb_friction = Some(f.friction());
        } else if has(LibraryEffect::CoulombFriction) {
            e.coulomb_friction = Some(CoulombFriction::coulomb(f.theta[Param::Friction.index()]));
        }
        if has(LibraryEffect::ValveCracking) {
            e.valve_cracking = Some(ValveCracking {
                cracking_pressure_pa: f.theta[Param::Cracking.index()],
            });
        }
        if let (true, Some(c)) = (has(LibraryEffect::Cavitation), f.cavitation()) {
            e.cavitation = Some(c);
        }
        (p, e)
    }

    /// The `--write-pump` TOML fragment: `[pump]`, `[fluid]`, `[effects]` of a case file.
    /// Sensor effects (offsets, flow meter) describe the instruments, not the pump, and are
    /// written as comments.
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
            fluid: self.campaign.file.fluid.clone(),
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
            if k.starts_with("force_offset")
                || k.starts_with("pressure_offset")
                || k.starts_with("flowmeter")
            {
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
        let (p, _) = self.calibrated_pump();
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
            self.ctx
                .present
                .iter()
                .map(|c| c.short())
                .collect::<Vec<_>>()
                .join(", ")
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
                describe(t.effect, &s.final_fit, &self.campaign.params)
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
        for i in &self.implausible {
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
            self.ctx
                .present
                .iter()
                .map(|c| c.short())
                .collect::<Vec<_>>()
                .join(", ")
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
                describe(t.effect, &s.final_fit, &self.campaign.params),
                t.fit.heldout_rmse[0]
            );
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
        let _ = writeln!(o, "Fitted parameters with their standard errors:\n");
        let se = self.fitted_se();
        for (k, v) in self.fitted() {
            if let Some(v) = v.as_f64() {
                let e = se.get(&k).and_then(Value::as_f64).unwrap_or(f64::NAN);
                let _ = writeln!(o, "- `{k}` = {}", with_se(v, e));
            }
        }
        let _ = writeln!(o);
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
        for i in &self.implausible {
            let _ = writeln!(o, "- implausible coefficient: {i}");
        }
        let _ = writeln!(o, "\n## Plots\n\n- `force_<run>.png/.svg`: measured force, baseline and final model\n- `residual_phase.png/.svg`: force residual against phase, baseline and final\n");
        o
    }

    /// Write `calibration.json`, `calibration.md` and the plots into `dir`.
    pub fn write_outputs(&self, dir: &Path) -> Result<()> {
        ensure_dir(dir)?;
        write_json_atomic(&dir.join("calibration.json"), &self.report())?;
        write_atomic(&dir.join("calibration.md"), self.markdown().as_bytes())?;
        let s = &self.selection;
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
                x_label: "time [s]".into(),
                y_label: "force [N]".into(),
                series: vec![
                    Series::line("measured", t.clone(), y.clone()),
                    Series::line("baseline", t.clone(), b.clone()),
                    Series::line("final", t.clone(), f.clone()),
                ],
                log_x: false,
            };
            line_plot(&dir.join(format!("force_{safe}")), &spec)
                .map_err(|e| Error::model("plot", e.to_string()))?;
        }
        let mut series: Vec<(String, Vec<f64>, Vec<f64>)> = Vec::new();
        for (label, fit) in [("baseline", &s.baseline), ("final", &s.final_fit)] {
            let (mut ph, mut rr) = (Vec::new(), Vec::new());
            for r in 0..self.ctx.runs.len() {
                if let Some(res) = fit.residual(&self.ctx, r, Channel::Force) {
                    for (i, v) in res.iter().enumerate() {
                        if !self.ctx.runs[r].near_reversal[i] {
                            ph.push(self.ctx.runs[r].phase_rad[i]);
                            rr.push(*v);
                        }
                    }
                }
            }
            series.push((label.into(), ph, rr));
        }
        let spec = LinePlot {
            title: "force residual against phase (0 = mid-stroke moving up)".into(),
            x_label: "phase [rad]".into(),
            y_label: "measured - model [N]".into(),
            series: series
                .into_iter()
                .map(|(l, x, y)| Series {
                    name: l,
                    x,
                    y,
                    style: SeriesStyle::Points,
                })
                .collect(),
            log_x: false,
        };
        line_plot(&dir.join("residual_phase"), &spec)
            .map_err(|e| Error::model("plot", e.to_string()))?;
        let _ = NCH;
        let _ = Status::Free;
        Ok(())
    }
}

/// `value +- se` with the standard error to two significant digits and the value to the same
/// decimal place (never "+- 0.0000"); the value alone at 6 significant digits when the error is
/// unknown.
pub fn with_se(value: f64, se: f64) -> String {
    if !(se.is_finite() && se > 0.0) {
        return format!("{value:.6} (standard error unknown)");
    }
    let exp = se.log10().floor() as i32;
    if !(-6..=6).contains(&exp) {
        return format!("{value:.3e} +- {se:.2e}");
    }
    let decimals = (1 - exp).max(0) as usize;
    format!("{value:.decimals$} +- {se:.decimals$}")
}

/// Physical meaning of an accepted effect, in words.
pub fn describe(e: LibraryEffect, f: &Fit, p: &PumpParams) -> String {
    let t = &f.theta;
    match e {
        LibraryEffect::FluidInertia => format!(
            "fluid inertia equal to {:.2} m of {:.1} mm hose on the inlet side and {:.2} m on the outlet side",
            t[Param::InletLength.index()],
            p.hose_inner_diameter_m * 1000.0,
            t[Param::OutletLength.index()]
        ),
        LibraryEffect::CoulombFriction => format!("seal friction of {:.1} N against the motion", t[Param::Friction.index()]),
        LibraryEffect::StribeckFriction => format!(
            "seal friction {:.1} N running, {:.1} N more at breakaway (Stribeck velocity {:.1} mm/s), smooth through zero velocity (regularisation {:.1} mm/s)",
            t[Param::Friction.index()],
            t[Param::Stribeck.index()],
            1000.0 * f.shape.stribeck_velocity_m_s,
            1000.0 * f.shape.regularisation_velocity_m_s
        ),
        LibraryEffect::ValveCracking => format!(
            "check valves crack at {:.2} kPa (a force step of {:.1} N)",
            t[Param::Cracking.index()] / 1000.0,
            t[Param::Cracking.index()] * (p.area_lower_m2() + p.area_upper_m2())
        ),
        LibraryEffect::Cavitation => format!(
            "filling chamber clamped at {:.1} kPa absolute ({})",
            f.release_pa.unwrap_or(f64::NAN) / 1000.0,
            if f.void_persistence == 1.0 {
                "vaporous cavitation: the void is refilled before the pressure recovers"
            } else {
                "gaseous cavitation: the pressure floors and recovers with the liquid pressure, no void"
            }
        ),
        LibraryEffect::ForceOffset => format!("load-cell zero offset {:.2} N", t[Param::ForceOffset.index()]),
        LibraryEffect::Flowmeter => format!(
            "flow meter reads {:.1} % of the flow with a {:.3} s lag",
            100.0 * t[Param::FlowGain.index()],
            f.tau_s.unwrap_or(0.0)
        ),
        LibraryEffect::PressureOffset => format!(
            "pressure zero offsets p1 {:.0} Pa, p2 {:.0} Pa, supply {:.0} Pa, main outlet {:.0} Pa",
            t[Param::P1Offset.index()],
            t[Param::P2Offset.index()],
            t[Param::PSupplyOffset.index()],
            t[Param::PMainOutOffset.index()]
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::with_se;

    #[test]
    fn standard_errors_at_sensible_precision() {
        assert_eq!(with_se(0.413_62, 0.000_21), "0.41362 +- 0.00021");
        assert_eq!(with_se(1599.14, 12.3), "1599 +- 12");
        assert_eq!(with_se(30.04, 0.35), "30.04 +- 0.35");
        assert_eq!(with_se(2.0e-9, 3.0e-10), "2.000e-9 +- 3.00e-10");
        assert!(with_se(1.0, 0.0).contains("unknown"));
    }
}

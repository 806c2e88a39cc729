//! The calibration result: `calibration.json`, `calibration.md`, SVG plots, the terminal
//! summary and the `--write-pump` fragment. JSON fields: `docs/calibration.md`.

use super::atomic::{write_atomic, write_json_atomic};
use super::campaign::{load_campaign, Campaign, Channel};
use super::fit::{unconstrained_baseline, Context, Fit, Status};
use super::library::LibraryEffect;
use super::model::{Param, Split, NCH};
use super::residual::{signature_correlations, structure, ChannelStructure};
use super::select::{select_with_noise_refinement, Selection, Trial};
use crate::config::sections::{EffectsSection, FluidSection, PumpSection};
use crate::error::{Error, Result};
use crate::pump::{Cavitation, CoulombFriction, Effects, FluidInertia, PumpParams, ValveCracking};
use crate::report::{line_plot, LinePlot, Series, SeriesStyle};
use serde_json::{json, Map, Value};
use std::fmt::Write as _;
use std::path::Path;

/// A finished calibration.
#[derive(Debug, Clone)]
pub struct Calibration {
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

/// Load `path` and calibrate.
pub fn calibrate_file(path: &Path, skip_bad_runs: bool) -> Result<Calibration> {
    calibrate(load_campaign(path, skip_bad_runs)?)
}

/// Calibrate a loaded campaign.
pub fn calibrate(campaign: Campaign) -> Result<Calibration> {
    let ctx0 = Context::new(&campaign);
    let (ctx, selection) = select_with_noise_refinement(&ctx0)?;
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
            if f.free(p)
                && p.nonnegative()
                && f.theta[p.index()] <= 0.0
                && p != Param::FlowGain
                && matches!(p, Param::Damping | Param::InvC2)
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
    let inconsistent = run_consistency(&ctx, &selection.final_fit)?;
    implausible.extend(inconsistent.iter().cloned());
    let baseline_structure = structure(&ctx, &selection.baseline);
    let final_structure = structure(&ctx, &selection.final_fit);
    let mut evidence = Vec::new();
    for s in &final_structure {
        if s.significant && s.above_noise_floor {
            evidence.push(format!(
                "{}: residual structure {:.2} x noise floor ({:.4e}); phase-bin chi2 z = {:.1} (limit {}); lag-1 autocorrelation of decorrelated residual {:.3} (limit {:.3})",
                s.channel,
                s.structure_share_of_noise,
                s.noise_floor,
                s.phase_chi2_z,
                super::residual::Z_LIMIT,
                s.lag1_autocorrelation,
                s.lag1_limit
            ));
        }
    }
    evidence.extend(inconsistent);
    Ok(Calibration {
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

/// Run-to-run consistency of c_visc, 1/C^2 and the accepted effects' linear parameters: the
/// final model is
/// refitted on each run alone (inner nonlinear parameters held at their final values, flow
/// channel left out), and for each parameter chi^2 = sum_r ((theta_r - theta) / se_r)^2 with
/// R - 1 degrees of freedom is turned into z = (chi^2 - dof) / sqrt(2 dof). A physical
/// constant of the rig must agree between runs; one that does not (z > Z_LIMIT and a spread
/// above [`CONSISTENCY_SPREAD`] of its value) is standing in for something outside the
/// library, e.g. a velocity-dependent loss fitted as Coulomb friction. Returns the findings.
pub fn run_consistency(ctx: &Context, fit: &Fit) -> Result<Vec<String>> {
    use super::fit::fit as fit_model;
    let effects: Vec<LibraryEffect> = fit
        .effects
        .iter()
        .copied()
        .filter(|e| !matches!(e, LibraryEffect::Cavitation | LibraryEffect::Flowmeter))
        .collect();
    let params: Vec<Param> = [Param::Damping, Param::InvC2]
        .into_iter()
        .chain(effects.iter().flat_map(|e| e.params(&ctx.present)))
        .filter(|p| fit.free(*p))
        .collect();
    if params.is_empty() || ctx.runs.len() < 3 {
        return Ok(Vec::new());
    }
    let mut values: Vec<Vec<(f64, f64)>> = vec![Vec::new(); params.len()];
    for r in 0..ctx.runs.len() {
        let mut c = ctx.clone();
        c.runs = vec![ctx.runs[r].clone()];
        c.present.retain(|ch| *ch != Channel::Flow);
        c.present
            .retain(|ch| c.runs[0].data.channels[ch.index()].is_some());
        if fit.release_pa.is_some() {
            c.known_release_pa = fit.release_pa;
        }
        let f = fit_model(&c, &effects)?;
        for (k, p) in params.iter().enumerate() {
            if f.free(*p) {
                values[k].push((f.theta[p.index()], f.std_err[p.index()]));
            }
        }
    }
    let mut out = Vec::new();
    for (k, p) in params.iter().enumerate() {
        let v = &values[k];
        if v.len() < 3 {
            continue;
        }
        let all = fit.theta[p.index()];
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
        if z > super::residual::Z_LIMIT && (hi - lo) > CONSISTENCY_SPREAD * all.abs() {
            out.push(format!(
                "`{}` = {:.4e} is not consistent between runs: per-run fits {:.4e} .. {:.4e}, chi2 = {:.1} on {} dof (z = {:.1}); the effect is standing in for something outside the library",
                p.key(),
                all,
                lo,
                hi,
                chi2,
                dof,
                z
            ));
        }
    }
    Ok(out)
}

/// Share of a parameter's value that its run-to-run range must exceed to count as
/// inconsistent ([`run_consistency`]).
pub const CONSISTENCY_SPREAD: f64 = 0.2;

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
        }
        Some(LibraryEffect::Flowmeter) => {
            v.insert("time_constant_s".into(), json!(fit.tau_s));
            s.insert("time_constant_s".into(), json!(fit.tau_se_s));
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

impl Calibration {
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

    /// The `calibration.json` document.
    pub fn to_json(&self) -> Value {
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
        let indist: Vec<Value> = sel
            .indistinguishable
            .iter()
            .map(|(w, t)| {
                json!({
                    "accepted": w.name(),
                    "indistinguishable_from": t.iter().map(|e| e.name()).collect::<Vec<_>>(),
                    "reason": format!(
                        "with the channels present ({}) the candidates fit equally well (cross-validated chi2 within the noise margin)",
                        ctx.present.iter().map(|c| c.short()).collect::<Vec<_>>().join(", ")
                    ),
                })
            })
            .collect();
        let fixed: Map<String, Value> = Param::ALL
            .iter()
            .filter_map(|p| ctx.fixed[p.index()].map(|v| (p.key().to_string(), json!(v))))
            .collect();
        json!({
            "campaign": self.campaign.name,
            "campaign_file": self.campaign.path.display().to_string(),
            "runs": runs,
            "skipped_runs": self.campaign.skipped,
            "channels": ctx.present.iter().map(|c| c.short()).collect::<Vec<_>>(),
            "holdout_scheme": "the last whole cycle of each run with at least two whole cycles is held out; the other cycles are training data, dealt into 4 cross-validation folds by cycle index; samples within half a sample step of a velocity reversal are left out everywhere",
            "selection_rule": "forward selection: add the candidate with the largest cross-validated chi2 gain while the gain exceeds (dp + 3 sqrt(2 dp)) s^2 n/n_eff and BIC on the effective (decorrelated) sample count falls",
            "noise_floor_force_n": ctx.sigma[0],
            "noise_floor": noise,
            "held_fixed": fixed,
            "known_effects": ctx.known.iter().map(|e| e.name()).collect::<Vec<_>>(),
            "fitted": self.fitted(),
            "std_errors": self.fitted_se(),
            "baseline": baseline,
            "final": fin,
            "effects": effects,
            "indistinguishable": indist,
            "implausible": self.implausible,
            "unconstrained_baseline": {"viscous_damping_n_s_m": self.unconstrained.0, "orifice_coefficient": self.unconstrained.1},
            "unexplained_residual": {"value": self.unexplained, "evidence": self.unexplained_evidence},
            "residual_analysis": {"baseline": self.baseline_structure, "final": self.final_structure},
            "baseline_signature_correlations": sig,
        })
    }

    /// The calibrated pump parameters and effects (fixed and fitted together).
    pub fn calibrated_pump(&self) -> (PumpParams, Effects) {
        let f = &self.selection.final_fit;
        let mut p = self.campaign.params.clone();
        p.viscous_damping_n_s_m = f.theta[Param::Damping.index()];
        p.orifice_coefficient = f.orifice_coefficient().min(1.0);
        let mut e = self.campaign.known_effects;
        let has = |x: LibraryEffect| self.selection.accepted.iter().any(|t| t.effect == x);
        if has(LibraryEffect::FluidInertia) {
            e.fluid_inertia = Some(FluidInertia {
                inlet_hose_length_m: f.theta[Param::InletLength.index()],
                outlet_hose_length_m: f.theta[Param::OutletLength.index()],
            });
        }
        if has(LibraryEffect::CoulombFriction) {
            e.coulomb_friction = Some(CoulombFriction {
                force_n: f.theta[Param::Friction.index()],
            });
        }
        if has(LibraryEffect::ValveCracking) {
            e.valve_cracking = Some(ValveCracking {
                cracking_pressure_pa: f.theta[Param::Cracking.index()],
            });
        }
        if let (true, Some(r)) = (has(LibraryEffect::Cavitation), f.release_pa) {
            e.cavitation = Some(Cavitation {
                release_pressure_pa: r,
            });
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

    /// Write the fragment atomically.
    pub fn write_pump(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.pump_fragment()?.as_bytes())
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
            "\nFinal: C_orifice = {:.4} +- {:.4}, c_visc = {:.1} +- {:.1} N s/m.\n",
            s.final_fit.orifice_coefficient(),
            s.final_fit.orifice_coefficient_se(),
            s.final_fit.theta[0],
            s.final_fit.std_err[0]
        );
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
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        write_json_atomic(&dir.join("calibration.json"), &self.to_json())?;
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
        LibraryEffect::ValveCracking => format!(
            "check valves crack at {:.2} kPa (a force step of {:.1} N)",
            t[Param::Cracking.index()] / 1000.0,
            t[Param::Cracking.index()] * (p.area_lower_m2() + p.area_upper_m2())
        ),
        LibraryEffect::Cavitation => format!(
            "filling chamber clamped at {:.1} kPa absolute (cavitation / gas release)",
            f.release_pa.unwrap_or(f64::NAN) / 1000.0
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

//! The checks of a [`ProblemSpec`] against the study around it: records, the seal, the
//! float's box, the sea-state indices and the out-of-sample check's size, run once by
//! `ProblemSpec::check_study` when the study file is read.

use super::{DesignEvaluation, ObjectiveKind, OptimiseSection, ProblemSpec};
use crate::config::Checker;
use crate::drive::{Drive, Float};
use crate::error::{Error, Result};
use crate::optimise::context::StudyContext;
use crate::optimise::design::{DesignVariable, FloatShape};
use crate::pump::{PumpParams, Seal};
use crate::solve::check::{largest_resolving_dt_s, natural_period_s};
use std::path::Path;
use std::sync::Arc;

/// A study's `[optimise]` table as `parse_study` leaves it: checked, or the refusal that
/// `wavepump optimise` reports (`wavepump study` ignores the table, so a bad one does not
/// stop a study). Shared, so the study stays `Clone`.
pub type CheckedOptimise = std::result::Result<ProblemSpec, Arc<Error>>;

impl ProblemSpec {
    /// Parse the `[optimise]` table of the study file's `text` and check it, alone and against
    /// the study `ctx`, in the order `wavepump optimise` reports refusals: the table, the
    /// records, the seal, the float, the sea-state indices, the out-of-sample size.
    pub(crate) fn check_study(text: &str, ctx: &StudyContext<'_>) -> Result<ProblemSpec> {
        let path = ctx.path;
        let has_float = matches!(ctx.drive, Drive::Float(_));
        let spec = OptimiseSection::from_study_text(path, text)?.validate(path, has_float)?;
        spec.check_records(path, ctx.records.is_some())?;
        spec.check_seal(path, &ctx.pump.params)?;
        spec.check_float(ctx)?;
        spec.check_sea_states(path, ctx.design_states())?;
        if ctx.records.is_none() {
            ctx.realisations_times(spec.check_realisation_factor)?;
        }
        Ok(spec)
    }

    /// The seal's design variables (`clearance_m`, `seal_length_m`) need the pump's
    /// `[pump.seal] kind = "clearance"`, and the largest clearance stays within the thin-film
    /// limit (5 % of the smallest bore the box allows) at every design.
    pub fn check_seal(&self, path: &Path, base: &PumpParams) -> Result<()> {
        let ck = Checker { path };
        let smallest_bore = self
            .range_of(DesignVariable::PistonDiameterM, base.piston_diameter_m)
            .0;
        for v in &self.variables {
            let key = format!("optimise.variables.{}", v.variable);
            let seal_variable = matches!(
                v.variable,
                DesignVariable::ClearanceM | DesignVariable::SealLengthM
            );
            if seal_variable && !matches!(base.seal, Seal::Clearance(_)) {
                return ck.fail(
                    &key,
                    format!(
                        "is a variable of a clearance seal: the pump's seal is kind = \"{}\" \
                         (set [pump.seal] kind = \"clearance\")",
                        base.seal.kind_name()
                    ),
                );
            }
            let limit = crate::config::sections::MAX_CLEARANCE_OVER_BORE * smallest_bore;
            if v.variable == DesignVariable::ClearanceM && v.max > limit {
                return ck.fail(
                    &format!("{key}.max"),
                    format!(
                        "{} m exceeds 5 % of the smallest bore {smallest_bore} m ({limit} m): \
                         the thin-film laws need h << D",
                        v.max
                    ),
                );
            }
        }
        Ok(())
    }

    /// The float's design variables (`float_radius_m`, `float_draft_m`) need a `[float]` of
    /// default coefficients (mass by the ballast rule, added mass and damping from the table:
    /// given values hold for one geometry) and a box the table covers (`check_float_box`);
    /// `float_draft_max_m` needs a float and lies below the water depth; the float's cost
    /// needs a float.
    pub fn check_float(&self, ctx: &StudyContext<'_>) -> Result<()> {
        let ck = Checker { path: ctx.path };
        let float = match ctx.drive {
            Drive::Float(f) => Some(f),
            _ => None,
        };
        for c in &self.constraints {
            c.check_study(&ck, ctx)?;
        }
        if float.is_none() && self.cost.per_float_volume_m3 > 0.0 {
            return ck.fail(
                "optimise.cost.per_float_volume_m3",
                "prices the displaced volume of a [float]: the study has none",
            );
        }
        let (Some(f), Some(v)) = (float, self.variables.iter().find(|v| v.variable.is_float()))
        else {
            return Ok(());
        };
        let vkey = format!("optimise.variables.{}", v.variable);
        if f.sizing.is_none() {
            return ck.fail(
                &vkey,
                "needs a [float] whose mass_kg, added_mass_kg and radiation_damping_n_s_m take their defaults (the ballast rule and the Capytaine table at each trial geometry): given values hold for one geometry",
            );
        }
        self.check_float_box(&ck, ctx, f, &vkey)
    }

    /// Every corner of the float's box lies in the Capytaine table (its T/r and
    /// omega sqrt(r/g) ranges; never extrapolated), keeps its draft above the sea bed and is
    /// resolved by `study.dt_s` (as the study checks its own float). `vkey` names the float's
    /// first variable.
    fn check_float_box(
        &self,
        ck: &Checker<'_>,
        ctx: &StudyContext<'_>,
        f: &Float,
        vkey: &str,
    ) -> Result<()> {
        let base = FloatShape {
            radius_m: f.radius_m,
            draft_m: f.draft_m,
        };
        let (r, t) = (
            self.range_of(DesignVariable::FloatRadiusM, base.radius_m),
            self.range_of(DesignVariable::FloatDraftM, base.draft_m),
        );
        for (ri, ti) in [(r.0, t.0), (r.0, t.1), (r.1, t.0), (r.1, t.1)] {
            let corner = match f.resized(ri, ti).expect("a float of default coefficients") {
                Ok(c) => c,
                Err(e) => {
                    return ck.fail(
                        vkey,
                        format!("the box corner radius {ri} m, draft {ti} m is outside the built-in table: {e}; narrow the box"),
                    )
                }
            };
            let (m, k) = (
                ctx.pump.mass_kg() + corner.terms().extra_mass_kg,
                corner.stiffness_n_m(),
            );
            let dt = ctx.dt_s;
            if let Some(dt_max) = largest_resolving_dt_s(m, k).filter(|&d| !(dt <= d)) {
                return ck.fail(
                    vkey,
                    format!("study.dt_s = {dt} s does not resolve the float at the box corner radius {ri} m, draft {ti} m (natural period {:.4e} s): use dt_s <= {dt_max:.4e} s or narrow the box", natural_period_s(m, k)),
                );
            }
            if ti >= f.water_depth_m {
                return ck.fail(
                    "optimise.variables.float_draft_m.max",
                    format!(
                        "draft {ti} m reaches the sea bed (water depth {} m)",
                        f.water_depth_m
                    ),
                );
            }
        }
        Ok(())
    }

    /// (min, max) of variable `v` in the box, or (base, base) when it is not a variable.
    fn range_of(&self, v: DesignVariable, base: f64) -> (f64, f64) {
        self.variables
            .iter()
            .find(|x| x.variable == v)
            .map_or((base, base), |x| (x.min, x.max))
    }

    /// Check the sea-state indices of the constraint tables against the study's
    /// `n_sea_states` (0-based; an index past the end is an error, never silently ignored).
    pub fn check_sea_states(&self, path: &Path, n_sea_states: usize) -> Result<()> {
        let ck = Checker { path };
        for list in &self.sea_state_lists {
            let key = list.key;
            if list.indices.is_empty() {
                return ck.fail(
                    key,
                    "is empty: list at least one sea state, or leave it out for all",
                );
            }
            if let Some(&bad) = list.indices.iter().find(|&&i| i >= n_sea_states) {
                return ck.fail(
                    key,
                    format!("sea state {bad} does not exist: the study has {n_sea_states} (indices from 0)"),
                );
            }
        }
        Ok(())
    }

    /// Refuse the record constraints and objective on a study without records.
    pub fn check_records(&self, path: &Path, has_records: bool) -> Result<()> {
        let ck = Checker { path };
        if self.evaluation == DesignEvaluation::Table {
            ck.refuse_if(!has_records, "optimise.evaluation", || {
                "\"table\" needs a record study (a sea-state file with [[records]])".into()
            })?;
            self.check_table_figures(&ck)?;
        }
        match self.records_needed_by {
            Some(key) if !has_records => ck.fail(
                key,
                "needs a record study (a sea-state file with [[records]]); on a scatter study use optimise.constraints.flow.annual_share_min",
            ),
            _ => Ok(()),
        }
    }

    /// The table holds each record's mean flow, power and peak force, not the chamber
    /// pressure, the end-stop impacts or the leak per realisation: the constraints and the
    /// objective that need those are refused with `evaluation = "table"`.
    fn check_table_figures(&self, ck: &Checker<'_>) -> Result<()> {
        match self.table_refusal() {
            Some(why) => ck.fail("optimise.evaluation", why),
            None => Ok(()),
        }
    }

    /// Why the table cannot answer this problem (a constraint or objective that needs every
    /// run), or `None`.
    fn table_refusal(&self) -> Option<String> {
        use crate::optimise::ConstraintKind as K;
        let needs_runs = |k: K| {
            matches!(
                k,
                K::Cavitation | K::Stroke | K::VolumetricEfficiency | K::Force | K::Buckling
            )
        };
        if let Some(c) = self.constraints.iter().find(|c| needs_runs(c.kind())) {
            return Some(format!("\"table\" holds mean flows only: constraint `{}` needs every run (use evaluation = \"exact\")", c.kind()));
        }
        (self.objective == ObjectiveKind::MinimisePeakForce).then(|| {
            "\"table\" holds mean flows only: minimise_peak_force needs every run (use evaluation = \"exact\")".into()
        })
    }

    /// Whether a record study's designs are evaluated on the table: `table`, or `auto` when
    /// a design costs at least [`super::AUTO_TABLE_MIN_SIMULATIONS`] record simulations
    /// (`record_simulations`) and the table can answer the problem.
    pub fn uses_table(&self, record_simulations: u64) -> bool {
        match self.evaluation {
            DesignEvaluation::Table => true,
            DesignEvaluation::Exact => false,
            DesignEvaluation::Auto => {
                record_simulations >= super::AUTO_TABLE_MIN_SIMULATIONS
                    && self.table_refusal().is_none()
            }
        }
    }
}

//! The constraints of a design as values: each switched-on constraint is one struct that holds
//! its limit and parameters (built when `[optimise.constraints]` is checked) and implements
//! `ConstraintLaw`: its name, unit, sense, limit, scale and how its raw statistic is
//! evaluated, in one `impl` block (after argmin's small capability traits: the solvers ask a
//! constraint for g, never which constraint it is). See docs/contributing.md, "How to add a
//! constraint".
//!
//! * [`sea_states`]: statistics over the sea states (flow, cavitation, end stops, leakage).
//! * [`structure`]: the rod and the geometry (force, buckling, wall, orifice, float draft).
//! * [`records`]: a record study's continuity (availability, the shore tank).

pub mod records;
pub mod sea_states;
pub mod structure;

use super::confidence::Allowance;
use super::context::StudyContext;
use super::design::{FloatShape, SeaStateMetrics};
use crate::config::Checker;
use crate::error::Result;
use crate::pump::PumpParams;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The serde default of every constraint table's `enabled`: a table written down is on.
pub(crate) fn enabled_by_default() -> bool {
    true
}

/// What a constraint's raw statistic is compared with (written `<=` / `>=` in reports).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Sense {
    /// value <= limit
    #[serde(rename = "<=")]
    AtMost,
    /// value >= limit
    #[serde(rename = ">=")]
    AtLeast,
}

impl Sense {
    /// `<=` or `>=`.
    pub fn symbol(self) -> &'static str {
        match self {
            Sense::AtMost => "<=",
            Sense::AtLeast => ">=",
        }
    }

    /// +1 for `<=`, -1 for `>=`: g = sign (value - limit) / scale.
    pub fn sign(self) -> f64 {
        match self {
            Sense::AtMost => 1.0,
            Sense::AtLeast => -1.0,
        }
    }
}

/// The name of a constraint in reports (`optimum.json`, the terminal summary); its law is
/// its struct's `ConstraintLaw` impl in [`sea_states`], [`structure`] or [`records`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConstraintKind {
    /// Smallest mean flow over the design sea states >= `q_min_m3_s` [m^3/s].
    Flow,
    /// Occurrence-weighted share of the year with mean flow >= `q_min_m3_s` [-].
    FlowAnnualShare,
    /// Smallest free absolute chamber pressure (percentile) >= vapour + margin [Pa].
    Cavitation,
    /// Peak rod force (percentile), worst sea state <= `max_n` [N].
    Force,
    /// Euler critical load of the rod >= safety factor x `max_n` [N].
    Buckling,
    /// Mean end-stop impacts per hour, worst sea state <= limit [1/h].
    Stroke,
    /// Piston diameter minus rod diameter >= wall margin [m].
    GeometryRod,
    /// Orifice diameter / piston diameter <= ratio [-].
    GeometryOrifice,
    /// Availability (soft lower bound, see [`records::AvailabilitySection`]) >= `min` [-].
    Availability,
    /// Share of the time the `[tank]` volume meets the demand >= limit [-].
    TankDemandMetShare,
    /// Tank volume needed for the constraint's share <= limit [m^3].
    TankVolumeNeeded,
    /// Smallest volumetric efficiency (delivered over swept) over the sea states >=
    /// `volumetric_efficiency_min` [-].
    VolumetricEfficiency,
    /// Float draft <= `float_draft_max_m` [m].
    FloatDraft,
}

impl ConstraintKind {
    /// The name in reports (the serde name).
    pub fn name(self) -> &'static str {
        match self {
            ConstraintKind::Flow => "flow",
            ConstraintKind::FlowAnnualShare => "flow_annual_share",
            ConstraintKind::Cavitation => "cavitation",
            ConstraintKind::Force => "force",
            ConstraintKind::Buckling => "buckling",
            ConstraintKind::Stroke => "stroke",
            ConstraintKind::GeometryRod => "geometry_rod",
            ConstraintKind::GeometryOrifice => "geometry_orifice",
            ConstraintKind::Availability => "availability",
            ConstraintKind::TankDemandMetShare => "tank_demand_met_share",
            ConstraintKind::TankVolumeNeeded => "tank_volume_needed",
            ConstraintKind::VolumetricEfficiency => "volumetric_efficiency",
            ConstraintKind::FloatDraft => "float_draft",
        }
    }
}

impl std::fmt::Display for ConstraintKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// What a limit or a scale may depend on besides the constraint's own table: the model's
/// fluid and base pump.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Basis<'a> {
    /// Vapour pressure of the fluid, absolute [Pa].
    pub vapour_pressure_pa: f64,
    /// The pump the decision variables modify.
    pub base: &'a PumpParams,
}

/// What a constraint reads of one design: its pump and float, and its statistics per sea
/// state (implemented by the design problem's statistics, which hold the percentile and
/// continuity laws of the study).
pub(crate) trait DesignFigures {
    /// The design's pump.
    fn params(&self) -> &PumpParams;
    /// The design's float (`None` without one).
    fn float(&self) -> Option<FloatShape>;
    /// The statistics of each sea state (or record).
    fn sea_states(&self) -> &[SeaStateMetrics];
    /// Mean flow of each sea state over its realisations [m^3/s].
    fn flows(&self) -> &[f64];
    /// Sum of the occurrence weights (positive).
    fn weight_sum(&self) -> f64;
    /// Peak rod force at percentile `p` [%] over realisations, worst sea state [N].
    fn worst_peak_force_n(&self, p: f64) -> f64;
    /// Smallest free absolute chamber pressure at percentile `p` [%] over realisations, over
    /// the sea states `states` (all when `None`) [Pa].
    fn least_chamber_pressure_pa(&self, p: f64, states: Option<&[usize]>) -> f64;
    /// Soft availability of the record ([`crate::study::continuity::soft_availability`]) [-].
    fn soft_availability(&self, smoothing: f64) -> f64;
    /// Share of the record's time the `[tank]` meets its demand [-].
    fn tank_demand_met_share(&self) -> f64;
    /// Tank volume needed to meet the demand `share` of the time (1: sequent peak) [m^3].
    fn tank_volume_needed_m3(&self, share: f64) -> f64;
}

/// A constraint's name in reports, the unit of its statistic and limit, and its sense.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Label {
    pub kind: ConstraintKind,
    pub unit: &'static str,
    pub sense: Sense,
}

impl Label {
    pub(crate) fn new(kind: ConstraintKind, unit: &'static str, sense: Sense) -> Self {
        Label { kind, unit, sense }
    }
}

/// A constraint's limit and the scale of its g, both in its unit (the scale positive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Bound {
    pub limit: f64,
    pub scale: f64,
}

impl Bound {
    pub(crate) fn new(limit: f64, scale: f64) -> Self {
        Bound { limit, scale }
    }
}

/// One constraint: everything about it in one `impl` block.
///
/// g = sign (value - limit) / scale <= 0 is feasible ([`ConstraintInfo::g`]).
pub(crate) trait ConstraintLaw: std::fmt::Debug + Send + Sync {
    /// Its name in reports, unit and sense.
    fn label(&self) -> Label;
    /// Its limit and scale on a model of `basis`.
    fn bound(&self, basis: &Basis<'_>) -> Bound;
    /// The raw statistic of a design.
    fn value(&self, design: &dyn DesignFigures) -> f64;
    /// What the constraint needs of the study around it (checked once, when the study file
    /// is read); most need nothing.
    fn check_study(&self, _ck: &Checker<'_>, _study: &StudyContext<'_>) -> Result<()> {
        Ok(())
    }
    /// How the bound is set back from the statistic for its Monte Carlo noise (record
    /// constraints with `confidence` or `margin`, [`super::confidence`]); most have none.
    fn allowance(&self) -> Option<Allowance> {
        None
    }
}

/// A switched-on constraint, built when `[optimise.constraints]` is checked.
#[derive(Debug, Clone)]
pub struct Constraint(Arc<dyn ConstraintLaw>);

impl Constraint {
    pub(crate) fn new(law: impl ConstraintLaw + 'static) -> Self {
        Constraint(Arc::new(law))
    }

    /// Its name in reports.
    pub fn kind(&self) -> ConstraintKind {
        self.0.label().kind
    }

    /// Its sense, unit, limit and scale on a model of `basis`.
    pub(crate) fn info(&self, basis: &Basis<'_>) -> ConstraintInfo {
        let (label, bound) = (self.0.label(), self.0.bound(basis));
        ConstraintInfo {
            kind: label.kind,
            unit: label.unit,
            sense: label.sense,
            limit: bound.limit,
            scale: bound.scale,
        }
    }

    /// The raw statistic of a design.
    pub(crate) fn value(&self, design: &dyn DesignFigures) -> f64 {
        self.0.value(design)
    }

    /// How its bound is set back from its statistic (`None`: the statistic itself).
    pub(crate) fn allowance(&self) -> Option<Allowance> {
        self.0.allowance()
    }

    /// Check what the constraint needs of the study around it.
    pub(crate) fn check_study(&self, ck: &Checker<'_>, study: &StudyContext<'_>) -> Result<()> {
        self.0.check_study(ck, study)
    }
}

/// A switched-on constraint on a model: its name, unit, sense, limit and the scale of g.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintInfo {
    pub kind: ConstraintKind,
    pub unit: &'static str,
    pub sense: Sense,
    pub limit: f64,
    /// g = (value - limit) / scale (AtMost) or (limit - value) / scale (AtLeast).
    pub scale: f64,
}

impl ConstraintInfo {
    /// Scaled g (<= 0 feasible) of a raw value.
    pub fn g(&self, value: f64) -> f64 {
        self.sense.sign() * (value - self.limit) / self.scale
    }

    /// Margin in the constraint's unit (positive: satisfied).
    pub fn margin(&self, value: f64) -> f64 {
        -self.g(value) * self.scale
    }
}

/// `[optimise.constraints]`: each table present switches its constraint on (`enabled = false`
/// switches a written-down table off; its keys are checked all the same).
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSection {
    #[serde(default)]
    pub flow: Option<sea_states::FlowSection>,
    #[serde(default)]
    pub cavitation: Option<sea_states::CavitationSection>,
    #[serde(default)]
    pub force: Option<structure::ForceSection>,
    #[serde(default)]
    pub stroke: Option<sea_states::StrokeSection>,
    #[serde(default)]
    pub geometry: Option<structure::GeometrySection>,
    #[serde(default)]
    pub availability: Option<records::AvailabilitySection>,
    #[serde(default)]
    pub tank: Option<records::TankConstraintSection>,
    /// Least volumetric efficiency, delivered over swept volume, in every sea state (mean
    /// over realisations) [-, 0..1]; below 1 only with a leaking (clearance) seal.
    #[serde(default)]
    pub volumetric_efficiency_min: Option<f64>,
    /// Largest float draft [m], below the water depth (with the float's design variables).
    #[serde(default)]
    pub float_draft_max_m: Option<f64>,
}

impl ConstraintsSection {
    /// Check every table's limits (in the order of the tables' keys in docs/optimise.md) and
    /// build the switched-on constraints, in report order. `piston_max_m`: the largest bore of
    /// the design box (`None` when the bore is not a variable: the base pump's).
    pub(crate) fn build(
        &self,
        ck: &Checker<'_>,
        piston_max_m: Option<f64>,
    ) -> Result<Vec<Constraint>> {
        if let Some(eta) = self.volumetric_efficiency_min {
            ck.within(
                "optimise.constraints.volumetric_efficiency_min",
                eta,
                0.0,
                1.0,
            )?;
        }
        self.flow.as_ref().map(|f| f.check(ck)).transpose()?;
        self.cavitation.as_ref().map(|c| c.check(ck)).transpose()?;
        self.force.as_ref().map(|f| f.check(ck)).transpose()?;
        self.stroke.as_ref().map(|s| s.check(ck)).transpose()?;
        self.geometry.as_ref().map(|g| g.check(ck)).transpose()?;
        self.availability
            .as_ref()
            .map(|a| a.check(ck))
            .transpose()?;
        self.tank.as_ref().map(|t| t.check(ck)).transpose()?;
        let mut out = Vec::new();
        if let Some(f) = self.flow.as_ref().filter(|f| f.enabled) {
            out.push(f.constraint());
        }
        if let Some(c) = self.cavitation.as_ref().filter(|c| c.enabled) {
            out.push(c.constraint());
        }
        if let Some(f) = self.force.as_ref().filter(|f| f.enabled) {
            out.extend(f.constraints());
        }
        if let Some(s) = self.stroke.as_ref().filter(|s| s.enabled) {
            out.push(s.constraint());
        }
        if let Some(a) = self.availability.as_ref().filter(|a| a.enabled) {
            out.push(a.constraint(ck)?);
        }
        if let Some(t) = self.tank.as_ref().filter(|t| t.enabled) {
            out.extend(t.constraints(ck)?);
        }
        out.extend(
            self.volumetric_efficiency_min
                .map(|min| Constraint::new(sea_states::VolumetricEfficiency { min })),
        );
        out.extend(
            self.float_draft_max_m
                .map(|max_m| Constraint::new(structure::FloatDraft { max_m })),
        );
        if let Some(g) = self.geometry.as_ref().filter(|g| g.enabled) {
            out.extend(g.constraints(piston_max_m));
        }
        Ok(out)
    }

    /// The sea-state lists of the tables (0-based indices, checked against the study by
    /// [`super::ProblemSpec::check_sea_states`]), with their keys.
    pub(crate) fn sea_state_lists(&self) -> Vec<SeaStateList> {
        let flow = self.flow.as_ref().and_then(|f| f.sea_states.clone());
        let cavitation = self.cavitation.as_ref().and_then(|c| c.sea_states.clone());
        [
            ("optimise.constraints.flow.sea_states", flow),
            ("optimise.constraints.cavitation.sea_states", cavitation),
        ]
        .into_iter()
        .filter_map(|(key, list)| list.map(|indices| SeaStateList { key, indices }))
        .collect()
    }

    /// The key of the first table that needs a record study.
    pub(crate) fn record_table(&self) -> Option<&'static str> {
        if self.availability.is_some() {
            Some("optimise.constraints.availability")
        } else if self.tank.is_some() {
            Some("optimise.constraints.tank")
        } else {
            None
        }
    }
}

/// The sea states a constraint table names (`sea_states = [...]`), with its key.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct SeaStateList {
    pub key: &'static str,
    pub indices: Vec<usize>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every constraint kind.
    const ALL: [ConstraintKind; 13] = [
        ConstraintKind::Flow,
        ConstraintKind::FlowAnnualShare,
        ConstraintKind::Cavitation,
        ConstraintKind::Force,
        ConstraintKind::Buckling,
        ConstraintKind::Stroke,
        ConstraintKind::GeometryRod,
        ConstraintKind::GeometryOrifice,
        ConstraintKind::Availability,
        ConstraintKind::TankDemandMetShare,
        ConstraintKind::TankVolumeNeeded,
        ConstraintKind::VolumetricEfficiency,
        ConstraintKind::FloatDraft,
    ];

    fn info(kind: ConstraintKind, sense: Sense, limit: f64, scale: f64) -> ConstraintInfo {
        ConstraintInfo {
            kind,
            unit: "-",
            sense,
            limit,
            scale,
        }
    }

    #[test]
    fn g_and_margin_follow_the_sense() {
        let at_most = info(ConstraintKind::Force, Sense::AtMost, 100.0, 50.0);
        assert_eq!(at_most.g(150.0), 1.0);
        assert_eq!(at_most.margin(150.0), -50.0);
        let at_least = info(ConstraintKind::Flow, Sense::AtLeast, 2.0, 2.0);
        assert_eq!(at_least.g(1.0), 0.5);
        assert_eq!(at_least.margin(3.0), 1.0);
    }

    #[test]
    fn names_are_the_serde_names() {
        for k in ALL {
            assert_eq!(
                serde_json::to_string(&k).unwrap(),
                format!("\"{}\"", k.name())
            );
        }
        assert_eq!(serde_json::to_string(&Sense::AtMost).unwrap(), "\"<=\"");
        assert_eq!(serde_json::to_string(&Sense::AtLeast).unwrap(), "\">=\"");
    }
}

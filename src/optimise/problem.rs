//! The `[optimise]` table of a study file and the design problem it defines.
//!
//! A design is a vector x of decision variables (pump geometry) within bounds. Its evaluation
//! is an objective (minimised; `maximise_annual_flow` is minimised as its negative) and a list
//! of scaled constraint values g_i(x) <= 0. Physical statistics come from a [`DesignModel`]
//! (the Monte Carlo study, or the closed-form sinusoid of [`super::analytic`]), so the
//! percentiles, the sea-state weighting and the scaling are shared by every model.

use crate::config::limits::Range;
use crate::config::Checker;
use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::pump::{PumpParams, Seal};
use crate::solve::check::{largest_resolving_dt_s, natural_period_s};
use crate::study::config::TankSettings;
use crate::study::continuity::{
    availability, sequent_peak, soft_availability, tank, tank_run, volume_for_share, TankSummary,
};
use crate::study::montecarlo::percentile;
use crate::study::Study;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// A decision variable of the design: a pump dimension (or the float radius) [m].
///
/// Read by serde from the keys of `[optimise.variables]` (`piston_diameter_m`, ...); the
/// order of the variants is the order of the variables in the design vector x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignVariable {
    /// Piston (bore) diameter D [m].
    PistonDiameterM,
    /// Rod diameter d [m].
    RodDiameterM,
    /// Orifice (valve port) diameter [m].
    OrificeDiameterM,
    /// Cylinder length (sets the free travel) [m].
    CylinderLengthM,
    /// Radius of the heaving float [m] (only with a `[float]` drive of default coefficients).
    FloatRadiusM,
    /// Draft of the heaving float [m] (only with a `[float]` drive of default coefficients).
    FloatDraftM,
    /// Radial clearance h of a clearance seal [m] (only with `pump.seal.kind = "clearance"`).
    ClearanceM,
    /// Gap length L of a clearance seal [m] (only with `pump.seal.kind = "clearance"`).
    SealLengthM,
}

impl DesignVariable {
    /// The physical range of the pump (or float) key this variable sets.
    pub fn range(self) -> Range {
        use crate::config::sections::{CYLINDER_LENGTH_M, DIAMETER_M};
        match self {
            DesignVariable::PistonDiameterM
            | DesignVariable::RodDiameterM
            | DesignVariable::OrificeDiameterM => DIAMETER_M,
            DesignVariable::CylinderLengthM => CYLINDER_LENGTH_M,
            DesignVariable::FloatRadiusM => {
                Range::closed(0.01, crate::config::limits::MAX_FLOAT_RADIUS_M)
            }
            DesignVariable::FloatDraftM => {
                Range::closed(0.01, crate::config::limits::MAX_FLOAT_DRAFT_M)
            }
            DesignVariable::ClearanceM => crate::config::sections::SEAL_CLEARANCE_M,
            DesignVariable::SealLengthM => crate::config::sections::SEAL_LENGTH_M,
        }
    }

    /// Every variable, in design-vector order.
    pub const ALL: [DesignVariable; 8] = [
        DesignVariable::PistonDiameterM,
        DesignVariable::RodDiameterM,
        DesignVariable::OrificeDiameterM,
        DesignVariable::CylinderLengthM,
        DesignVariable::FloatRadiusM,
        DesignVariable::FloatDraftM,
        DesignVariable::ClearanceM,
        DesignVariable::SealLengthM,
    ];

    /// The key in `[optimise.variables]` and the column name in `history.csv`.
    pub fn name(self) -> &'static str {
        match self {
            DesignVariable::PistonDiameterM => "piston_diameter_m",
            DesignVariable::RodDiameterM => "rod_diameter_m",
            DesignVariable::OrificeDiameterM => "orifice_diameter_m",
            DesignVariable::CylinderLengthM => "cylinder_length_m",
            DesignVariable::FloatRadiusM => "float_radius_m",
            DesignVariable::FloatDraftM => "float_draft_m",
            DesignVariable::ClearanceM => "clearance_m",
            DesignVariable::SealLengthM => "seal_length_m",
        }
    }

    /// Unit of the variable.
    pub fn unit(self) -> &'static str {
        "m"
    }

    /// Whether the variable sizes the float.
    pub fn is_float(self) -> bool {
        matches!(
            self,
            DesignVariable::FloatRadiusM | DesignVariable::FloatDraftM
        )
    }

    /// Set this variable to `value` on the design `d`. The float's variables need a float of
    /// default coefficients ([`ProblemSpec::check_float`]); the seal's a clearance seal
    /// ([`ProblemSpec::check_seal`]).
    fn apply(self, value: f64, d: &mut Design) {
        let p = &mut d.pump;
        match self {
            DesignVariable::PistonDiameterM => p.piston_diameter_m = value,
            DesignVariable::RodDiameterM => p.rod_diameter_m = value,
            DesignVariable::OrificeDiameterM => p.orifice_diameter_m = value,
            DesignVariable::CylinderLengthM => p.cylinder_length_m = value,
            DesignVariable::FloatRadiusM => {
                if let Some(f) = &mut d.float {
                    f.radius_m = value;
                }
            }
            DesignVariable::FloatDraftM => {
                if let Some(f) = &mut d.float {
                    f.draft_m = value;
                }
            }
            DesignVariable::ClearanceM => {
                if let Seal::Clearance(c) = &mut p.seal {
                    c.clearance_m = value;
                }
            }
            DesignVariable::SealLengthM => {
                if let Seal::Clearance(c) = &mut p.seal {
                    c.length_m = value;
                }
            }
        }
    }
}

/// The shape of a heaving cylinder float [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FloatShape {
    pub radius_m: f64,
    pub draft_m: f64,
}

impl FloatShape {
    /// Displaced volume pi r^2 T [m^3] (the float volume of the cost).
    pub fn volume_m3(&self) -> f64 {
        std::f64::consts::PI * self.radius_m * self.radius_m * self.draft_m
    }
}

/// A trial design: the pump's parameters and the float's shape (`None` without a float).
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    pub pump: PumpParams,
    pub float: Option<FloatShape>,
}

impl std::fmt::Display for DesignVariable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `[optimise.variables.NAME]`: bounds and start of one decision variable [its unit].
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct VariableSection {
    pub min: f64,
    pub max: f64,
    /// Starting value (default: mid-range).
    #[serde(default)]
    pub start: Option<f64>,
}

/// `[optimise.constraints.flow]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FlowSection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Required mean flow in each design sea state [m^3/s].
    pub q_min_m3_s: f64,
    /// Indices (0-based) of the design sea states (default: all).
    #[serde(default)]
    pub sea_states: Option<Vec<usize>>,
    /// If given, the constraint is instead: occurrence-weighted share of the year with mean
    /// flow >= q_min is at least this [-, 0..1] (a step function of the design).
    #[serde(default)]
    pub annual_share_min: Option<f64>,
}

/// `[optimise.constraints.cavitation]`.
///
/// The pressure is the smallest absolute chamber pressure the free (unclamped) chamber laws
/// demand: orifice loss and acceleration head below the supply pressure. With the
/// `cavitation` effect on, the simulated chamber is clamped at the vapour pressure; the free
/// value keeps going down, so it measures how far a design is from not cavitating (NPSH
/// available minus required) and has a gradient the SQP can follow.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CavitationSection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Smallest absolute chamber pressure >= vapour pressure + margin [Pa].
    #[serde(default)]
    pub margin_pa: f64,
    /// Percentile over realisations of the per-realisation minimum (low: e.g. 5) [%].
    #[serde(default = "five")]
    pub percentile: f64,
    /// Indices (0-based) of the sea states in which the pump must not cavitate (default: all;
    /// storms usually cavitate any pump sized for everyday seas).
    #[serde(default)]
    pub sea_states: Option<Vec<usize>>,
}

/// `[optimise.constraints.force.buckling]`: Euler buckling of the rod.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BucklingSection {
    pub youngs_modulus_pa: f64,
    pub rod_length_m: f64,
    /// Effective length factor K (2: one end fixed, one free) [-].
    #[serde(default = "two")]
    pub effective_length_factor: f64,
    #[serde(default = "one")]
    pub safety_factor: f64,
}

/// `[optimise.constraints.force]`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForceSection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Peak rod force limit [N].
    pub max_n: f64,
    /// Percentile over realisations of the per-realisation peak [%].
    #[serde(default = "ninety_five")]
    pub percentile: f64,
    #[serde(default)]
    pub buckling: Option<BucklingSection>,
}

/// `[optimise.constraints.stroke]`: end-stop impacts.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StrokeSection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Mean impacts per hour, worst sea state [1/h].
    #[serde(default)]
    pub max_impacts_per_hour: f64,
}

/// `[optimise.constraints.geometry]`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometrySection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// rod diameter <= piston diameter - wall margin [m].
    #[serde(default = "wall")]
    pub wall_margin_m: f64,
    /// orifice diameter <= this ratio x bore [-].
    #[serde(default = "half")]
    pub max_orifice_to_bore: f64,
}

/// `[optimise.constraints.availability]` (record studies): the duration-weighted share of the
/// record's time with flow >= `[study] required_min_flow_m3_s` is at least `min`.
///
/// Availability is a step function of the design (a record's flow crosses the minimum), so
/// the constraint is put on a smooth lower bound of it: each record counts
/// S((q - q_min) / (smoothing q_min)) with S the cubic smoothstep (0 at q_min, 1 at
/// q_min (1 + smoothing)). Meeting it meets the exact availability; `smoothing = 0` is the
/// exact step (use the swarm then).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AvailabilitySection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// Least availability [-, 0..1].
    pub min: f64,
    /// Width of the soft step relative to the required flow [-, 0..1].
    #[serde(default = "smoothing")]
    pub smoothing: f64,
}

/// `[optimise.constraints.tank]` (record studies): the shore tank of the study's `[tank]`
/// table (volume, demand). Give either key or both.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TankConstraintSection {
    #[serde(default = "yes")]
    pub enabled: bool,
    /// The `[tank]` volume meets the demand at least this share of the time [-, 0..1].
    #[serde(default)]
    pub demand_met_share_min: Option<f64>,
    /// The tank volume needed to meet the demand `share` of the time is at most this [m^3].
    #[serde(default)]
    pub volume_needed_max_m3: Option<f64>,
    /// Share of the time for `volume_needed_max_m3` [-, (0, 1]]; 1 (default) is the
    /// sequent-peak volume that never runs dry (`volume_needed_m3.p100`).
    #[serde(default = "one")]
    pub share: f64,
}

/// `[optimise.constraints]`: each table present switches its constraint on.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ConstraintsSection {
    #[serde(default)]
    pub flow: Option<FlowSection>,
    #[serde(default)]
    pub cavitation: Option<CavitationSection>,
    #[serde(default)]
    pub force: Option<ForceSection>,
    #[serde(default)]
    pub stroke: Option<StrokeSection>,
    #[serde(default)]
    pub geometry: Option<GeometrySection>,
    #[serde(default)]
    pub availability: Option<AvailabilitySection>,
    #[serde(default)]
    pub tank: Option<TankConstraintSection>,
    /// Least volumetric efficiency, delivered over swept volume, in every sea state (mean
    /// over realisations) [-, 0..1]; below 1 only with a leaking (clearance) seal.
    #[serde(default)]
    pub volumetric_efficiency_min: Option<f64>,
    /// Largest float draft [m], below the water depth (with the float's design variables).
    #[serde(default)]
    pub float_draft_max_m: Option<f64>,
}

/// `[optimise.cost]`: the weights of `objective = "minimise_cost"`, each per m^3 [cost/m^3].
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CostSection {
    /// Per m^3 of the cylinder's swept volume (A1 + A2) x travel.
    #[serde(default)]
    pub per_swept_volume_m3: f64,
    /// Per m^3 of the float's displaced volume pi r^2 T (needs a [float]).
    #[serde(default)]
    pub per_float_volume_m3: f64,
    /// Per m^3 of shore tank needed to meet the `[tank]` demand (record studies).
    #[serde(default)]
    pub per_tank_volume_m3: f64,
}

/// One term of the cost at a design: the quantity, its multiplier, its cost and share.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CostTerm {
    /// `swept_volume`, `float_volume` or `tank_volume`.
    pub name: String,
    pub quantity_m3: f64,
    /// The weight per m^3 ([optimise.cost]).
    pub multiplier_per_m3: f64,
    pub cost: f64,
    /// This term's share of the total cost [-].
    pub share: f64,
}

/// Objective of the design.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveKind {
    /// (A1 + A2) x stroke [m^3]: a cost proxy.
    MinimiseSweptVolume,
    /// Peak rod force at the force percentile, worst sea state [N].
    MinimisePeakForce,
    /// Occurrence-weighted mean flow over the sea states [m^3/s].
    MaximiseAnnualFlow,
    /// Shore-tank volume needed to meet the `[tank]` demand `objective_tank_share` of the
    /// record's time (record studies) [m^3].
    MinimiseTankVolume,
    /// The `[optimise.cost]` weights times the swept, float and tank volumes [cost units].
    MinimiseCost,
}

impl ObjectiveKind {
    /// What is minimised, with its unit (the `objective` of `optimum.json`).
    pub fn label(self) -> &'static str {
        match self {
            ObjectiveKind::MinimiseSweptVolume => "swept volume [m^3]",
            ObjectiveKind::MinimisePeakForce => "peak rod force [N]",
            ObjectiveKind::MaximiseAnnualFlow => "minus annual mean flow [m^3/s]",
            ObjectiveKind::MinimiseTankVolume => "tank volume needed [m^3]",
            ObjectiveKind::MinimiseCost => "cost [cost units]",
        }
    }

    /// Whether the objective needs a record study.
    pub fn needs_records(self) -> bool {
        matches!(self, ObjectiveKind::MinimiseTankVolume)
    }
}

/// Settings of the solvers (`[optimise.solver]`).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SolverSection {
    #[serde(default = "max_iter")]
    pub max_iterations: usize,
    #[serde(default = "particles")]
    pub particles: usize,
    #[serde(default = "swarm_iter")]
    pub swarm_iterations: u64,
    /// Nelder-Mead polish of the swarm's best (iterations; 0: none).
    #[serde(default = "polish")]
    pub polish_iterations: u64,
    #[serde(default)]
    pub seed: u64,
    /// Finite differences: central (true) or forward.
    #[serde(default = "yes")]
    pub central_differences: bool,
    /// Finite-difference step relative to each variable's range [-].
    #[serde(default = "fd_step")]
    pub fd_step: f64,
    /// Convergence tolerance on the step (relative to the ranges) [-].
    #[serde(default = "tol")]
    pub tolerance: f64,
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            max_iterations: max_iter(),
            particles: particles(),
            swarm_iterations: swarm_iter(),
            polish_iterations: polish(),
            seed: 0,
            central_differences: true,
            fd_step: fd_step(),
            tolerance: tol(),
        }
    }
}

/// `[optimise]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OptimiseSection {
    pub objective: ObjectiveKind,
    /// Percentile for `minimise_peak_force` (default: the force constraint's, or 95) [%].
    #[serde(default)]
    pub objective_percentile: Option<f64>,
    /// Share of the time for `minimise_tank_volume` [-, (0, 1]] (default 1: never dry).
    #[serde(default)]
    pub objective_tank_share: Option<f64>,
    pub variables: BTreeMap<DesignVariable, VariableSection>,
    /// The weights of `minimise_cost`.
    #[serde(default)]
    pub cost: Option<CostSection>,
    #[serde(default)]
    pub constraints: ConstraintsSection,
    #[serde(default)]
    pub solver: SolverSection,
    /// Out-of-sample check: seed offset and realisation factor.
    #[serde(default = "oos_seed")]
    pub check_seed_offset: u64,
    #[serde(default = "two_u")]
    pub check_realisation_factor: usize,
}

fn yes() -> bool {
    true
}
fn five() -> f64 {
    5.0
}
fn smoothing() -> f64 {
    0.05
}
fn ninety_five() -> f64 {
    95.0
}
fn two() -> f64 {
    2.0
}
fn one() -> f64 {
    1.0
}
fn wall() -> f64 {
    0.005
}
fn half() -> f64 {
    0.5
}
fn max_iter() -> usize {
    40
}
fn particles() -> usize {
    16
}
fn swarm_iter() -> u64 {
    30
}
fn polish() -> u64 {
    100
}
fn fd_step() -> f64 {
    1e-3
}
fn tol() -> f64 {
    1e-5
}
fn oos_seed() -> u64 {
    1000
}
fn two_u() -> usize {
    2
}

/// One decision variable, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variable {
    pub variable: DesignVariable,
    pub min: f64,
    pub max: f64,
    pub start: f64,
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

/// A design constraint: its name in reports, its unit, its sense and how its raw statistic
/// is evaluated from a design's statistics ([`ConstraintKind::value`]).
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
    /// Availability (soft lower bound, see [`AvailabilitySection`]) >= `min` [-].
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
    /// Every constraint kind.
    pub const ALL: [ConstraintKind; 13] = [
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

    /// The name in reports (`optimum.json`, the terminal summary).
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

    /// Unit of the raw statistic and the limit.
    pub fn unit(self) -> &'static str {
        match self {
            ConstraintKind::Flow => "m^3/s",
            ConstraintKind::FlowAnnualShare
            | ConstraintKind::GeometryOrifice
            | ConstraintKind::Availability
            | ConstraintKind::TankDemandMetShare
            | ConstraintKind::VolumetricEfficiency => "-",
            ConstraintKind::TankVolumeNeeded => "m^3",
            ConstraintKind::Cavitation => "Pa",
            ConstraintKind::Force | ConstraintKind::Buckling => "N",
            ConstraintKind::Stroke => "1/h",
            ConstraintKind::GeometryRod | ConstraintKind::FloatDraft => "m",
        }
    }

    /// Whether the statistic must stay below or above its limit.
    pub fn sense(self) -> Sense {
        match self {
            ConstraintKind::Force
            | ConstraintKind::Stroke
            | ConstraintKind::GeometryOrifice
            | ConstraintKind::TankVolumeNeeded
            | ConstraintKind::FloatDraft => Sense::AtMost,
            ConstraintKind::Flow
            | ConstraintKind::FlowAnnualShare
            | ConstraintKind::Availability
            | ConstraintKind::TankDemandMetShare
            | ConstraintKind::VolumetricEfficiency
            | ConstraintKind::Cavitation
            | ConstraintKind::Buckling
            | ConstraintKind::GeometryRod => Sense::AtLeast,
        }
    }

    /// The raw statistic of this constraint for a design.
    fn value(self, d: &DesignStats<'_>) -> f64 {
        let c = &d.spec.constraints;
        match self {
            ConstraintKind::Flow => d
                .flows
                .iter()
                .enumerate()
                .filter(|(i, _)| d.in_flow_design_states(*i))
                .map(|(_, q)| *q)
                .fold(f64::INFINITY, f64::min),
            ConstraintKind::FlowAnnualShare => {
                let q = c.flow.as_ref().map_or(0.0, |f| f.q_min_m3_s);
                d.metrics
                    .iter()
                    .zip(&d.flows)
                    .filter(|(_, f)| **f >= q)
                    .map(|(m, _)| m.weight)
                    .sum::<f64>()
                    / d.weight_sum
            }
            ConstraintKind::Cavitation => {
                let cav = c.cavitation.as_ref();
                let p = cav.map_or(five(), |c| c.percentile);
                let states = cav.and_then(|c| c.sea_states.as_ref());
                d.metrics
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| states.is_none_or(|s| s.contains(i)))
                    .map(|(_, m)| percentile(&m.min_abs_chamber_pressure_pa, p))
                    .fold(f64::INFINITY, f64::min)
            }
            ConstraintKind::Force => {
                d.worst_peak_force_n(c.force.map_or(ninety_five(), |f| f.percentile))
            }
            ConstraintKind::Buckling => {
                let b = c
                    .force
                    .and_then(|f| f.buckling)
                    .expect("the buckling constraint exists only with [optimise.constraints.force.buckling]");
                euler_buckling_n(d.params.rod_diameter_m, &b)
            }
            ConstraintKind::Stroke => d
                .metrics
                .iter()
                .map(|m| mean(&m.impacts_per_hour))
                .fold(0.0, f64::max),
            ConstraintKind::GeometryRod => d.params.piston_diameter_m - d.params.rod_diameter_m,
            ConstraintKind::GeometryOrifice => {
                d.params.orifice_diameter_m / d.params.piston_diameter_m
            }
            ConstraintKind::Availability => {
                let a = c.availability.expect("the availability constraint exists only with [optimise.constraints.availability]");
                let r = d.record_continuity();
                soft_availability(&d.flows, &d.weights, r.required_min_flow_m3_s, a.smoothing)
            }
            ConstraintKind::TankDemandMetShare => {
                let t = d.record_continuity().tank;
                tank_run(&d.flows, &d.weights, t.demand_m3_s, t.volume_m3).0
            }
            ConstraintKind::TankVolumeNeeded => {
                let share = c.tank.map_or(1.0, |t| t.share);
                d.tank_volume_needed_m3(share)
            }
            // A sealed pump reports no leakage: its efficiency is 1.
            ConstraintKind::VolumetricEfficiency => d
                .metrics
                .iter()
                .map(|m| 1.0 - mean(&m.leakage_share))
                .fold(1.0, f64::min),
            ConstraintKind::FloatDraft => {
                d.float
                    .expect("the float draft constraint needs a float (ProblemSpec::check_float)")
                    .draft_m
            }
        }
    }
}

impl std::fmt::Display for ConstraintKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A switched-on constraint: its kind, limit and the scale of g.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintInfo {
    pub kind: ConstraintKind,
    pub limit: f64,
    /// g = (value - limit) / scale (AtMost) or (limit - value) / scale (AtLeast).
    pub scale: f64,
}

impl ConstraintInfo {
    fn new(kind: ConstraintKind, limit: f64, scale: f64) -> Self {
        ConstraintInfo { kind, limit, scale }
    }

    /// Scaled g (<= 0 feasible) of a raw value.
    pub fn g(&self, value: f64) -> f64 {
        self.kind.sense().sign() * (value - self.limit) / self.scale
    }

    /// Margin in the constraint's unit (positive: satisfied).
    pub fn margin(&self, value: f64) -> f64 {
        -self.g(value) * self.scale
    }
}

/// The checked `[optimise]` table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProblemSpec {
    pub objective: ObjectiveKind,
    pub objective_percentile: f64,
    /// Share of the time for `minimise_tank_volume` (1: the sequent-peak volume).
    pub objective_tank_share: f64,
    pub variables: Vec<Variable>,
    /// The cost weights (all 0 unless `minimise_cost`).
    pub cost: CostSection,
    pub constraints: ConstraintsSection,
    pub solver: SolverSection,
    pub check_seed_offset: u64,
    pub check_realisation_factor: usize,
}

impl ProblemSpec {
    /// The seal's design variables (`clearance_m`, `seal_length_m`) need the pump's
    /// `[pump.seal] kind = "clearance"`, and the largest clearance stays within the thin-film
    /// limit (5 % of the smallest bore the box allows) at every design.
    pub fn check_seal(&self, path: &Path, base: &PumpParams) -> Result<()> {
        let ck = Checker { path };
        let smallest_bore = self
            .variables
            .iter()
            .find(|v| v.variable == DesignVariable::PistonDiameterM)
            .map_or(base.piston_diameter_m, |v| v.min);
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
    /// given values hold for one geometry), a box whose every corner the Capytaine table
    /// covers (its T/r and omega sqrt(r/g) ranges; never extrapolated) and whose drafts stay
    /// above the sea bed and whose body `study.dt_s` resolves (as the study checks its own
    /// float); `float_draft_max_m` needs a float and lies below the water depth.
    pub fn check_float(&self, path: &Path, study: &Study) -> Result<()> {
        let ck = Checker { path };
        let drive = &study.drive;
        let key = "optimise.constraints.float_draft_max_m";
        let float = match drive {
            Drive::Float(f) => Some(f),
            _ => None,
        };
        if let Some(t) = self.constraints.float_draft_max_m {
            let Some(f) = float else {
                return ck.fail(key, "limits the draft of a [float]: the study has none");
            };
            ck.positive(key, t)?;
            if t >= f.water_depth_m {
                return ck.fail(
                    key,
                    format!(
                        "{t} m reaches the sea bed (water depth {} m)",
                        f.water_depth_m
                    ),
                );
            }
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
        let base = self.float_of(f);
        let (r, t) = (
            self.range_of(DesignVariable::FloatRadiusM, base.radius_m),
            self.range_of(DesignVariable::FloatDraftM, base.draft_m),
        );
        for (ri, ti) in [(r.0, t.0), (r.0, t.1), (r.1, t.0), (r.1, t.1)] {
            let corner = match f.resized(ri, ti).expect("a float of default coefficients") {
                Ok(c) => c,
                Err(e) => {
                    return ck.fail(
                        &vkey,
                        format!("the box corner radius {ri} m, draft {ti} m is outside the built-in table: {e}; narrow the box"),
                    )
                }
            };
            let (m, k) = (
                study.pump.mass_kg() + corner.terms().extra_mass_kg,
                corner.stiffness_n_m(),
            );
            let dt = study.settings.dt_s;
            if let Some(dt_max) = largest_resolving_dt_s(m, k).filter(|&d| !(dt <= d)) {
                return ck.fail(
                    &vkey,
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

    /// The float shape of the study's float `f` with no variable applied.
    fn float_of(&self, f: &crate::drive::Float) -> FloatShape {
        FloatShape {
            radius_m: f.radius_m,
            draft_m: f.draft_m,
        }
    }

    /// (min, max) of variable `v` in the box, or (base, base) when it is not a variable.
    fn range_of(&self, v: DesignVariable, base: f64) -> (f64, f64) {
        self.variables
            .iter()
            .find(|x| x.variable == v)
            .map_or((base, base), |x| (x.min, x.max))
    }

    /// Check the sea-state indices of the constraints against the study's `n_sea_states`
    /// (0-based; an index past the end is an error, never silently ignored).
    pub fn check_sea_states(&self, path: &Path, n_sea_states: usize) -> Result<()> {
        let ck = Checker { path };
        let lists = [
            (
                "optimise.constraints.flow.sea_states",
                self.constraints
                    .flow
                    .as_ref()
                    .and_then(|f| f.sea_states.as_ref()),
            ),
            (
                "optimise.constraints.cavitation.sea_states",
                self.constraints
                    .cavitation
                    .as_ref()
                    .and_then(|c| c.sea_states.as_ref()),
            ),
        ];
        for (key, list) in lists {
            let Some(list) = list else { continue };
            if list.is_empty() {
                return ck.fail(
                    key,
                    "is empty: list at least one sea state, or leave it out for all",
                );
            }
            if let Some(&bad) = list.iter().find(|&&i| i >= n_sea_states) {
                return ck.fail(
                    key,
                    format!("sea state {bad} does not exist: the study has {n_sea_states} (indices from 0)"),
                );
            }
        }
        Ok(())
    }
}

/// A share of the record's time in (0, 1].
fn share_in_range(ck: &Checker<'_>, key: &str, v: f64) -> Result<f64> {
    if !(v > 0.0 && v <= 1.0) {
        return ck.fail(key, format!("must lie in (0, 1], got {v}"));
    }
    Ok(v)
}

impl ProblemSpec {
    /// Whether a constraint or the objective needs a record study.
    pub fn needs_records(&self) -> bool {
        let c = &self.constraints;
        self.objective.needs_records()
            || self.cost.per_tank_volume_m3 > 0.0
            || c.availability.is_some()
            || c.tank.is_some()
    }

    /// Refuse the record constraints and objective on a study without records.
    pub fn check_records(&self, path: &Path, has_records: bool) -> Result<()> {
        if has_records || !self.needs_records() {
            return Ok(());
        }
        let key = if self.objective.needs_records() {
            "optimise.objective"
        } else if self.cost.per_tank_volume_m3 > 0.0 {
            "optimise.cost.per_tank_volume_m3"
        } else if self.constraints.availability.is_some() {
            "optimise.constraints.availability"
        } else {
            "optimise.constraints.tank"
        };
        Checker { path }.fail(
            key,
            "needs a record study (a sea-state file with [[records]]); on a scatter study use optimise.constraints.flow.annual_share_min",
        )
    }
}

impl OptimiseSection {
    /// Parse the `[optimise]` table out of a whole study file's text (other tables ignored).
    pub fn from_study_text(path: &Path, text: &str) -> Result<Self> {
        /// The study file as far as `wavepump optimise` reads it.
        #[derive(Deserialize)]
        struct StudyOptimise {
            optimise: Option<OptimiseSection>,
        }
        let file: StudyOptimise = crate::config::parse_toml(path, text)?;
        file.optimise
            .ok_or_else(|| Error::invalid(path, "optimise", "the file has no [optimise] table"))
    }

    /// Check bounds, names and percentiles. `has_float`: whether the study has a float (for
    /// `float_radius_m`).
    pub fn validate(&self, path: &Path, has_float: bool) -> Result<ProblemSpec> {
        let ck = Checker { path };
        let variables = self.validated_variables(&ck, has_float)?;
        self.check_constraints(&ck)?;
        let objective_percentile = match self.objective_percentile {
            Some(p) => ck.within("optimise.objective_percentile", p, 0.0, 100.0)?,
            None => self
                .constraints
                .force
                .map_or(ninety_five(), |f| f.percentile),
        };
        self.check_solver(&ck)?;
        let cost = self.checked_cost(&ck)?;
        let objective_tank_share = match self.objective_tank_share {
            Some(_)
                if self.objective != ObjectiveKind::MinimiseTankVolume
                    && cost.per_tank_volume_m3 == 0.0 =>
            {
                return ck.fail(
                    "optimise.objective_tank_share",
                    "applies only to objective = \"minimise_tank_volume\" or a minimise_cost with optimise.cost.per_tank_volume_m3",
                )
            }
            Some(v) => share_in_range(&ck, "optimise.objective_tank_share", v)?,
            None => 1.0,
        };
        Ok(ProblemSpec {
            objective: self.objective,
            objective_percentile,
            objective_tank_share,
            variables,
            cost,
            constraints: self.constraints.clone(),
            solver: self.solver,
            check_seed_offset: self.check_seed_offset,
            check_realisation_factor: self.check_realisation_factor,
        })
    }

    /// The `[optimise.cost]` weights: only with `minimise_cost` (and required by it), each in
    /// [0, 1e12] per m^3, at least one positive.
    fn checked_cost(&self, ck: &Checker<'_>) -> Result<CostSection> {
        let is_cost = self.objective == ObjectiveKind::MinimiseCost;
        let Some(c) = self.cost else {
            if is_cost {
                return ck.fail(
                    "optimise.cost",
                    "objective = \"minimise_cost\" needs the [optimise.cost] weights (per_swept_volume_m3, per_float_volume_m3, per_tank_volume_m3)",
                );
            }
            return Ok(CostSection::default());
        };
        if !is_cost {
            return ck.fail(
                "optimise.cost",
                "applies only to objective = \"minimise_cost\"",
            );
        }
        for (key, w) in [
            ("optimise.cost.per_swept_volume_m3", c.per_swept_volume_m3),
            ("optimise.cost.per_float_volume_m3", c.per_float_volume_m3),
            ("optimise.cost.per_tank_volume_m3", c.per_tank_volume_m3),
        ] {
            ck.range(key, w, COST_PER_M3)?;
        }
        if c.per_swept_volume_m3 + c.per_float_volume_m3 + c.per_tank_volume_m3 <= 0.0 {
            return ck.fail(
                "optimise.cost",
                "every weight is 0: give at least one positive",
            );
        }
        Ok(c)
    }

    /// The decision variables with checked bounds and start, in design-vector order.
    fn validated_variables(&self, ck: &Checker<'_>, has_float: bool) -> Result<Vec<Variable>> {
        if self.variables.is_empty() {
            return ck.fail(
                "optimise.variables",
                "at least one design variable is needed",
            );
        }
        let mut variables = Vec::new();
        // BTreeMap order is the enum's order: the design-vector order.
        for (&variable, v) in &self.variables {
            let key = format!("optimise.variables.{variable}");
            if variable.is_float() && !has_float {
                return ck.fail(
                    &key,
                    "sizes a [float] (a heaving cylinder whose added mass, damping and excitation the built-in Capytaine table gives at each trial geometry): the study has no [float], and a [drive] (kind = \"bem\" or \"rao\") holds one body's coefficients, for one geometry only",
                );
            }
            ck.positive(&format!("{key}.min"), v.min)?;
            // The bounds lie in the pump key's own range (docs/limits.md).
            ck.range(&format!("{key}.max"), v.max, variable.range())?;
            if v.max <= v.min {
                return ck.fail(
                    &key,
                    format!(
                        "bounds reversed or empty: min = {} must be below max = {}",
                        v.min, v.max
                    ),
                );
            }
            let start = match v.start {
                Some(s) => ck.within(&format!("{key}.start"), s, v.min, v.max)?,
                None => 0.5 * (v.min + v.max),
            };
            variables.push(Variable {
                variable,
                min: v.min,
                max: v.max,
                start,
            });
        }
        Ok(variables)
    }

    /// Limits, percentiles and factors of the constraint tables.
    fn check_constraints(&self, ck: &Checker<'_>) -> Result<()> {
        let c = &self.constraints;
        if let Some(eta) = c.volumetric_efficiency_min {
            ck.within(
                "optimise.constraints.volumetric_efficiency_min",
                eta,
                0.0,
                1.0,
            )?;
        }
        if let Some(f) = &c.flow {
            // The range of the study's `required_min_flow_m3_s` (a flow of at most 10 m^3/s).
            ck.range(
                "optimise.constraints.flow.q_min_m3_s",
                f.q_min_m3_s,
                Range::positive(10.0),
            )?;
            if let Some(s) = f.annual_share_min {
                ck.within("optimise.constraints.flow.annual_share_min", s, 0.0, 1.0)?;
            }
        }
        if let Some(cv) = &c.cavitation {
            ck.within(
                "optimise.constraints.cavitation.percentile",
                cv.percentile,
                0.0,
                100.0,
            )?;
            // A margin on an absolute pressure: beyond 10 bar either way it is a typing error.
            ck.range(
                "optimise.constraints.cavitation.margin_pa",
                cv.margin_pa,
                Range::closed(-1e6, 1e6),
            )?;
        }
        if let Some(f) = &c.force {
            ck.positive("optimise.constraints.force.max_n", f.max_n)?;
            ck.within(
                "optimise.constraints.force.percentile",
                f.percentile,
                0.0,
                100.0,
            )?;
            if let Some(b) = &f.buckling {
                ck.positive(
                    "optimise.constraints.force.buckling.youngs_modulus_pa",
                    b.youngs_modulus_pa,
                )?;
                ck.positive(
                    "optimise.constraints.force.buckling.rod_length_m",
                    b.rod_length_m,
                )?;
                ck.positive(
                    "optimise.constraints.force.buckling.effective_length_factor",
                    b.effective_length_factor,
                )?;
                ck.positive(
                    "optimise.constraints.force.buckling.safety_factor",
                    b.safety_factor,
                )?;
            }
        }
        if let Some(s) = &c.stroke {
            ck.non_negative(
                "optimise.constraints.stroke.max_impacts_per_hour",
                s.max_impacts_per_hour,
            )?;
        }
        if let Some(g) = &c.geometry {
            ck.non_negative(
                "optimise.constraints.geometry.wall_margin_m",
                g.wall_margin_m,
            )?;
            ck.positive(
                "optimise.constraints.geometry.max_orifice_to_bore",
                g.max_orifice_to_bore,
            )?;
        }
        self.check_record_constraints(ck)
    }

    /// The availability and tank tables.
    fn check_record_constraints(&self, ck: &Checker<'_>) -> Result<()> {
        let c = &self.constraints;
        if let Some(a) = &c.availability {
            ck.within("optimise.constraints.availability.min", a.min, 0.0, 1.0)?;
            ck.within(
                "optimise.constraints.availability.smoothing",
                a.smoothing,
                0.0,
                1.0,
            )?;
        }
        if let Some(t) = &c.tank {
            if t.demand_met_share_min.is_none() && t.volume_needed_max_m3.is_none() {
                return ck.fail(
                    "optimise.constraints.tank",
                    "give demand_met_share_min, volume_needed_max_m3 or both",
                );
            }
            if let Some(m) = t.demand_met_share_min {
                ck.within(
                    "optimise.constraints.tank.demand_met_share_min",
                    m,
                    0.0,
                    1.0,
                )?;
            }
            if let Some(v) = t.volume_needed_max_m3 {
                ck.positive("optimise.constraints.tank.volume_needed_max_m3", v)?;
            }
            share_in_range(ck, "optimise.constraints.tank.share", t.share)?;
        }
        Ok(())
    }

    /// The solver settings and the out-of-sample check.
    fn check_solver(&self, ck: &Checker<'_>) -> Result<()> {
        let s = &self.solver;
        // Iteration and population counts bounded (docs/limits.md): each costs a study's
        // Monte Carlo per design, so 10^4 iterations of 10^3 particles is already days.
        let counts = [
            (
                "optimise.solver.max_iterations",
                s.max_iterations as u64,
                1,
                10_000,
            ),
            ("optimise.solver.particles", s.particles as u64, 2, 1_000),
            (
                "optimise.solver.swarm_iterations",
                s.swarm_iterations,
                0,
                10_000,
            ),
            (
                "optimise.solver.polish_iterations",
                s.polish_iterations,
                0,
                100_000,
            ),
            (
                "optimise.check_realisation_factor",
                self.check_realisation_factor as u64,
                1,
                MAX_CHECK_REALISATION_FACTOR as u64,
            ),
        ];
        for (key, v, lo, hi) in counts {
            if !(lo..=hi).contains(&v) {
                return ck.fail(key, format!("must be {lo} to {hi}, got {v}"));
            }
        }
        ck.within("optimise.solver.fd_step", s.fd_step, 1e-8, 0.1)?;
        ck.positive("optimise.solver.tolerance", s.tolerance)?;
        Ok(())
    }
}

/// The range of each `[optimise.cost]` weight [cost units per m^3].
pub const COST_PER_M3: Range = Range::closed(0.0, 1e12);

/// Largest `check_realisation_factor` (the out-of-sample check's realisations are the
/// study's times this; the study's size limits apply to the product as well).
pub const MAX_CHECK_REALISATION_FACTOR: usize = 100;

/// Statistics of one design in one sea state, one entry per realisation.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SeaStateMetrics {
    /// Occurrence weight of the sea state (any scale; normalised over the set).
    pub weight: f64,
    pub mean_flow_m3_s: Vec<f64>,
    pub peak_rod_force_n: Vec<f64>,
    pub min_abs_chamber_pressure_pa: Vec<f64>,
    pub impacts_per_hour: Vec<f64>,
    /// Share of the swept volume leaked past a clearance-sealed piston, per realisation
    /// (empty for a sealed pump: no leak).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub leakage_share: Vec<f64>,
    /// The first realisation that fails its physical checks ([`crate::solve::check`]), named
    /// with its sea state (or record): the design is then infeasible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub violation: Option<String>,
}

/// What the continuity figures of a record study are computed with: the required flow and
/// the shore tank (the study's `[study]` and `[tank]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordContinuity {
    pub required_min_flow_m3_s: f64,
    pub tank: TankSettings,
}

/// A design's continuity of supply over the record (the figures of a record study's
/// `summary.json`, computed by the same laws).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RecordFigures {
    pub required_min_flow_m3_s: f64,
    /// Exact duration-weighted share of time with flow >= the required minimum [-].
    pub availability: f64,
    pub tank: TankSummary,
}

impl RecordFigures {
    /// The figures of per-record flows `flows` with duration weights `w`.
    pub fn of(flows: &[f64], w: &[f64], c: &RecordContinuity) -> Self {
        RecordFigures {
            required_min_flow_m3_s: c.required_min_flow_m3_s,
            availability: availability(flows, w, c.required_min_flow_m3_s),
            tank: tank(flows, w, c.tank.demand_m3_s, c.tank.volume_m3).0,
        }
    }
}

/// A model that turns a pump geometry into statistics per sea state.
pub trait DesignModel: Sync {
    /// The base pump parameters the decision variables modify.
    fn base_params(&self) -> &PumpParams;
    /// Vapour pressure of the fluid, absolute [Pa].
    fn vapour_pressure_pa(&self) -> f64;
    /// Statistics of the design `params` (the study's float, if any).
    fn metrics(&self, params: &PumpParams) -> Vec<SeaStateMetrics>;
    /// The study's float shape (`None`: the model has no float to size).
    fn base_float(&self) -> Option<FloatShape> {
        None
    }
    /// Statistics of a whole design, its float included. A model that sizes a float
    /// overrides it; the default ignores the float (a model whose [`DesignModel::base_float`]
    /// is `None`).
    fn design_metrics(&self, design: &Design) -> Vec<SeaStateMetrics> {
        self.metrics(&design.pump)
    }
    /// The same model with fresh random numbers (seed offset) and `factor` x the realisations,
    /// for the out-of-sample check; `None` if the model is deterministic.
    fn fresh(&self, seed_offset: u64, factor: usize) -> Option<Box<dyn DesignModel>>;
    /// For a model over a record study's records (each [`SeaStateMetrics`] one record, its
    /// weight the duration weight in s): the required flow and the tank.
    fn records(&self) -> Option<RecordContinuity> {
        None
    }
}

/// Result of one design evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Objective in its physical unit (minimised; the negative flow for `maximise_annual_flow`).
    pub objective: f64,
    /// Scaled g_i(x) <= 0.
    pub constraints: Vec<f64>,
    /// Raw statistic of each constraint (compare with [`ConstraintInfo::limit`]).
    pub values: Vec<f64>,
    /// The first run of the design that fails its physical checks (energy balance, stroke,
    /// delivered within swept volume), with its sea state and realisation: such a design is
    /// infeasible whatever its constraints.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub violation: Option<String>,
}

impl Evaluation {
    /// Largest g (<= 0: feasible); -inf when unconstrained; +inf when a run of the design
    /// fails its physical checks.
    pub fn worst(&self) -> f64 {
        if self.violation.is_some() {
            return f64::INFINITY;
        }
        self.constraints
            .iter()
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// An optimisation problem over a box.
pub trait DesignProblem: Sync {
    /// Number of decision variables.
    fn n(&self) -> usize;
    /// Lower and upper bounds.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// Starting point.
    fn start(&self) -> Vec<f64>;
    /// The decision variables, in the order of x.
    fn variables(&self) -> Vec<DesignVariable>;
    /// The switched-on constraints, in the order of [`Evaluation::constraints`].
    fn constraint_info(&self) -> Vec<ConstraintInfo>;
    /// Name and unit of the objective.
    fn objective_name(&self) -> String;
    fn evaluate(&self, x: &[f64]) -> Evaluation;
}

/// The design box [lo, hi] mapped onto the unit box u in [0, 1]^n, where both solvers work.
#[derive(Debug, Clone)]
pub(crate) struct UnitBox {
    pub lo: Vec<f64>,
    pub hi: Vec<f64>,
}

impl UnitBox {
    pub(crate) fn of(problem: &dyn DesignProblem) -> Self {
        let (lo, hi) = problem.bounds();
        UnitBox { lo, hi }
    }

    /// x = lo + clamp(u, 0, 1) (hi - lo).
    pub(crate) fn x_of(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .enumerate()
            .map(|(i, ui)| self.lo[i] + ui.clamp(0.0, 1.0) * (self.hi[i] - self.lo[i]))
            .collect()
    }

    /// u = clamp((x - lo) / (hi - lo), 0, 1).
    pub(crate) fn u_of(&self, x: &[f64]) -> Vec<f64> {
        x.iter()
            .enumerate()
            .map(|(i, xi)| ((xi - self.lo[i]) / (self.hi[i] - self.lo[i])).clamp(0.0, 1.0))
            .collect()
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// The design problem of a [`ProblemSpec`] on a [`DesignModel`].
pub struct PumpDesignProblem<M: DesignModel> {
    pub spec: ProblemSpec,
    pub model: M,
}

impl<M: DesignModel> PumpDesignProblem<M> {
    pub fn new(spec: ProblemSpec, model: M) -> Self {
        PumpDesignProblem { spec, model }
    }

    /// The pump parameters of design x.
    pub fn params_of(&self, x: &[f64]) -> PumpParams {
        self.design_of(x).pump
    }

    /// The whole design x: pump and float.
    pub fn design_of(&self, x: &[f64]) -> Design {
        apply_design(
            &self.spec,
            &Design {
                pump: self.model.base_params().clone(),
                float: self.model.base_float(),
            },
            x,
        )
    }

    /// Evaluate design x on another model (the out-of-sample check).
    pub fn evaluate_on(&self, model: &dyn DesignModel, x: &[f64]) -> Evaluation {
        self.assess_on(model, x).0
    }

    /// Each term of the cost of design x (`minimise_cost`; empty otherwise).
    pub fn cost_terms(&self, x: &[f64]) -> Vec<CostTerm> {
        if self.spec.objective != ObjectiveKind::MinimiseCost {
            return Vec::new();
        }
        let d = self.design_of(x);
        let metrics = self.model.design_metrics(&d);
        DesignStats::new(&self.spec, &d, &metrics, self.model.records()).cost_terms()
    }

    /// Evaluate design x on `model` and, for a record model, its continuity figures.
    pub fn assess_on(
        &self,
        model: &dyn DesignModel,
        x: &[f64],
    ) -> (Evaluation, Option<RecordFigures>) {
        let d = self.design_of(x);
        let metrics = model.design_metrics(&d);
        let records = model.records();
        let ev = evaluate_metrics(&self.spec, &d, &metrics, &self.constraint_info(), records);
        let figures = records.map(|c| {
            let stats = DesignStats::new(&self.spec, &d, &metrics, Some(c));
            RecordFigures::of(&stats.flows, &stats.weights, &c)
        });
        (ev, figures)
    }
}

/// Set the decision variables of `x` on a copy of `base`.
pub(crate) fn apply_design(spec: &ProblemSpec, base: &Design, x: &[f64]) -> Design {
    let mut d = base.clone();
    for (v, &xi) in spec.variables.iter().zip(x) {
        v.variable.apply(xi, &mut d);
    }
    d
}

/// The constraints switched on by `spec`, with limits and scales.
pub(crate) fn constraint_info(
    spec: &ProblemSpec,
    base: &PumpParams,
    vapour_pa: f64,
) -> Vec<ConstraintInfo> {
    let c = &spec.constraints;
    let mut out = Vec::new();
    if let Some(f) = c.flow.as_ref().filter(|f| f.enabled) {
        out.push(match f.annual_share_min {
            None => ConstraintInfo::new(ConstraintKind::Flow, f.q_min_m3_s, f.q_min_m3_s),
            Some(s) => ConstraintInfo::new(ConstraintKind::FlowAnnualShare, s, 1.0),
        });
    }
    if let Some(cv) = c.cavitation.as_ref().filter(|c| c.enabled) {
        out.push(ConstraintInfo::new(
            ConstraintKind::Cavitation,
            vapour_pa + cv.margin_pa,
            1.0e4,
        ));
    }
    if let Some(f) = c.force.as_ref().filter(|f| f.enabled) {
        out.push(ConstraintInfo::new(ConstraintKind::Force, f.max_n, f.max_n));
        if let Some(b) = &f.buckling {
            let load = f.max_n * b.safety_factor;
            out.push(ConstraintInfo::new(ConstraintKind::Buckling, load, load));
        }
    }
    if let Some(s) = c.stroke.as_ref().filter(|s| s.enabled) {
        out.push(ConstraintInfo::new(
            ConstraintKind::Stroke,
            s.max_impacts_per_hour,
            s.max_impacts_per_hour.max(1.0),
        ));
    }
    record_constraint_info(spec, &mut out);
    if let Some(eta) = c.volumetric_efficiency_min {
        out.push(ConstraintInfo::new(
            ConstraintKind::VolumetricEfficiency,
            eta,
            1.0,
        ));
    }
    if let Some(t) = c.float_draft_max_m {
        out.push(ConstraintInfo::new(ConstraintKind::FloatDraft, t, t));
    }
    if let Some(g) = c.geometry.as_ref().filter(|g| g.enabled) {
        let d = spec
            .variables
            .iter()
            .find(|v| v.variable == DesignVariable::PistonDiameterM)
            .map_or(base.piston_diameter_m, |v| v.max);
        out.push(ConstraintInfo::new(
            ConstraintKind::GeometryRod,
            g.wall_margin_m,
            d,
        ));
        out.push(ConstraintInfo::new(
            ConstraintKind::GeometryOrifice,
            g.max_orifice_to_bore,
            1.0,
        ));
    }
    out
}

/// The availability and tank constraints switched on by `spec`.
fn record_constraint_info(spec: &ProblemSpec, out: &mut Vec<ConstraintInfo>) {
    let c = &spec.constraints;
    if let Some(a) = c.availability.as_ref().filter(|a| a.enabled) {
        out.push(ConstraintInfo::new(
            ConstraintKind::Availability,
            a.min,
            1.0,
        ));
    }
    if let Some(t) = c.tank.as_ref().filter(|t| t.enabled) {
        if let Some(m) = t.demand_met_share_min {
            out.push(ConstraintInfo::new(
                ConstraintKind::TankDemandMetShare,
                m,
                1.0,
            ));
        }
        if let Some(v) = t.volume_needed_max_m3 {
            out.push(ConstraintInfo::new(ConstraintKind::TankVolumeNeeded, v, v));
        }
    }
}

/// What the constraints and the objective of one design are evaluated from.
struct DesignStats<'a> {
    spec: &'a ProblemSpec,
    params: &'a PumpParams,
    float: Option<FloatShape>,
    metrics: &'a [SeaStateMetrics],
    /// Mean flow of each sea state over its realisations [m^3/s].
    flows: Vec<f64>,
    /// The occurrence weights (records: the duration weights [s]).
    weights: Vec<f64>,
    /// Sum of the occurrence weights (positive).
    weight_sum: f64,
    /// The continuity settings of a record model.
    records: Option<RecordContinuity>,
}

impl<'a> DesignStats<'a> {
    fn new(
        spec: &'a ProblemSpec,
        design: &'a Design,
        metrics: &'a [SeaStateMetrics],
        records: Option<RecordContinuity>,
    ) -> Self {
        let weights: Vec<f64> = metrics.iter().map(|m| m.weight).collect();
        let weight_sum = weights.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        DesignStats {
            spec,
            params: &design.pump,
            float: design.float,
            metrics,
            flows: metrics.iter().map(|m| mean(&m.mean_flow_m3_s)).collect(),
            weights,
            weight_sum,
            records,
        }
    }

    /// The record study's continuity settings (the record constraints and objective are
    /// refused by [`ProblemSpec::check_records`] on other models).
    fn record_continuity(&self) -> RecordContinuity {
        self.records.expect(
            "record constraints and objectives need a record model (ProblemSpec::check_records)",
        )
    }

    /// Tank volume needed to meet the demand `share` of the time (1: sequent peak) [m^3].
    fn tank_volume_needed_m3(&self, share: f64) -> f64 {
        let d = self.record_continuity().tank.demand_m3_s;
        if share >= 1.0 {
            sequent_peak(&self.flows, &self.weights, d)
        } else {
            volume_for_share(&self.flows, &self.weights, d, share)
        }
    }

    /// Whether sea state `i` is one of the flow constraint's design sea states.
    fn in_flow_design_states(&self, i: usize) -> bool {
        self.spec
            .constraints
            .flow
            .as_ref()
            .and_then(|f| f.sea_states.as_ref())
            .is_none_or(|s| s.contains(&i))
    }

    /// Peak rod force at percentile `p`, worst sea state [N].
    fn worst_peak_force_n(&self, p: f64) -> f64 {
        self.metrics
            .iter()
            .map(|m| percentile(&m.peak_rod_force_n, p))
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The objective in its unit (minimised).
    fn objective(&self) -> f64 {
        match self.spec.objective {
            ObjectiveKind::MinimiseSweptVolume => swept_volume_m3(self.params),
            ObjectiveKind::MinimisePeakForce => {
                self.worst_peak_force_n(self.spec.objective_percentile)
            }
            ObjectiveKind::MaximiseAnnualFlow => {
                -self
                    .metrics
                    .iter()
                    .zip(&self.flows)
                    .map(|(m, q)| m.weight * q)
                    .sum::<f64>()
                    / self.weight_sum
            }
            ObjectiveKind::MinimiseTankVolume => {
                self.tank_volume_needed_m3(self.spec.objective_tank_share)
            }
            ObjectiveKind::MinimiseCost => self.cost_terms().iter().map(|t| t.cost).sum(),
        }
    }

    /// The terms of the cost: each weighted volume (a term of weight 0 is left out, so a
    /// scatter study never asks for a tank).
    fn cost_terms(&self) -> Vec<CostTerm> {
        let c = &self.spec.cost;
        let mut terms = Vec::new();
        let mut push = |name: &str, w: f64, q: &dyn Fn() -> f64| {
            if w > 0.0 {
                let quantity_m3 = q();
                terms.push(CostTerm {
                    name: name.into(),
                    quantity_m3,
                    multiplier_per_m3: w,
                    cost: w * quantity_m3,
                    share: 0.0,
                });
            }
        };
        push("swept_volume", c.per_swept_volume_m3, &|| {
            swept_volume_m3(self.params)
        });
        push("float_volume", c.per_float_volume_m3, &|| {
            self.float.map_or(0.0, |f| f.volume_m3())
        });
        push("tank_volume", c.per_tank_volume_m3, &|| {
            self.tank_volume_needed_m3(self.spec.objective_tank_share)
        });
        let total: f64 = terms.iter().map(|t| t.cost).sum();
        for t in &mut terms {
            t.share = if total > 0.0 { t.cost / total } else { 0.0 };
        }
        terms
    }
}

/// Objective and constraints of `params` from its statistics.
pub(crate) fn evaluate_metrics(
    spec: &ProblemSpec,
    design: &Design,
    metrics: &[SeaStateMetrics],
    info: &[ConstraintInfo],
    records: Option<RecordContinuity>,
) -> Evaluation {
    let stats = DesignStats::new(spec, design, metrics, records);
    let values: Vec<f64> = info.iter().map(|ci| ci.kind.value(&stats)).collect();
    let constraints = info.iter().zip(&values).map(|(ci, v)| ci.g(*v)).collect();
    Evaluation {
        objective: stats.objective(),
        constraints,
        values,
        violation: metrics.iter().find_map(|m| m.violation.clone()),
    }
}

/// Swept volume per double stroke (A1 + A2) x full travel [m^3].
pub fn swept_volume_m3(p: &PumpParams) -> f64 {
    (p.area_upper_m2() + p.area_lower_m2()) * 2.0 * p.half_travel_m()
}

/// Euler critical load of the rod, pi^2 E I / (K L)^2 with I = pi d^4 / 64 [N].
pub(crate) fn euler_buckling_n(rod_diameter_m: f64, b: &BucklingSection) -> f64 {
    let i = std::f64::consts::PI * rod_diameter_m.powi(4) / 64.0;
    let kl = b.effective_length_factor * b.rod_length_m;
    std::f64::consts::PI.powi(2) * b.youngs_modulus_pa * i / (kl * kl)
}

impl<M: DesignModel> DesignProblem for PumpDesignProblem<M> {
    fn n(&self) -> usize {
        self.spec.variables.len()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        (
            self.spec.variables.iter().map(|v| v.min).collect(),
            self.spec.variables.iter().map(|v| v.max).collect(),
        )
    }
    fn start(&self) -> Vec<f64> {
        self.spec.variables.iter().map(|v| v.start).collect()
    }
    fn variables(&self) -> Vec<DesignVariable> {
        self.spec.variables.iter().map(|v| v.variable).collect()
    }
    fn constraint_info(&self) -> Vec<ConstraintInfo> {
        constraint_info(
            &self.spec,
            self.model.base_params(),
            self.model.vapour_pressure_pa(),
        )
    }
    fn objective_name(&self) -> String {
        self.spec.objective.label().to_string()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.evaluate_on(&self.model, x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_the_serde_names() {
        for v in DesignVariable::ALL {
            assert_eq!(
                serde_json::to_string(&v).unwrap(),
                format!("\"{}\"", v.name())
            );
            let back: DesignVariable = serde_json::from_str(&format!("\"{v}\"")).unwrap();
            assert_eq!(back, v);
        }
        for k in ConstraintKind::ALL {
            assert_eq!(
                serde_json::to_string(&k).unwrap(),
                format!("\"{}\"", k.name())
            );
        }
        assert_eq!(serde_json::to_string(&Sense::AtMost).unwrap(), "\"<=\"");
        assert_eq!(serde_json::to_string(&Sense::AtLeast).unwrap(), "\">=\"");
    }

    #[test]
    fn variable_order_is_the_design_vector_order() {
        let mut sorted = DesignVariable::ALL;
        sorted.sort();
        assert_eq!(sorted, DesignVariable::ALL);
    }

    #[test]
    fn g_and_margin_follow_the_sense() {
        let at_most = ConstraintInfo::new(ConstraintKind::Force, 100.0, 50.0);
        assert_eq!(at_most.g(150.0), 1.0);
        assert_eq!(at_most.margin(150.0), -50.0);
        let at_least = ConstraintInfo::new(ConstraintKind::Flow, 2.0, 2.0);
        assert_eq!(at_least.g(1.0), 0.5);
        assert_eq!(at_least.margin(3.0), 1.0);
    }
}

//! The `[optimise]` table of a study file and the design problem it defines.
//!
//! A design is a vector x of decision variables (pump geometry) within bounds. Its evaluation
//! is an objective (minimised; `maximise_annual_flow` is minimised as its negative) and a list
//! of scaled constraint values g_i(x) <= 0. Physical statistics come from a [`DesignModel`]
//! (the Monte Carlo study, or the closed-form sinusoid of [`super::analytic`]), so the
//! percentiles, the sea-state weighting and the scaling are shared by every model.

use crate::config::Checker;
use crate::error::{Error, Result};
use crate::pump::PumpParams;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Design variables the pump model has, in the order they appear in x.
pub const KNOWN_VARIABLES: [&str; 5] = [
    "piston_diameter_m",
    "rod_diameter_m",
    "orifice_diameter_m",
    "cylinder_length_m",
    "float_radius_m",
];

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
    pub variables: BTreeMap<String, VariableSection>,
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
    pub name: String,
    pub min: f64,
    pub max: f64,
    pub start: f64,
}

/// What a constraint's raw statistic is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Sense {
    /// value <= limit
    AtMost,
    /// value >= limit
    AtLeast,
}

/// A switched-on constraint: name, limit, unit and scale of g.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintInfo {
    pub name: String,
    pub sense: Sense,
    pub limit: f64,
    pub unit: String,
    /// g = (value - limit) / scale (AtMost) or (limit - value) / scale (AtLeast).
    pub scale: f64,
}

impl ConstraintInfo {
    /// Scaled g (<= 0 feasible) of a raw value.
    pub fn g(&self, value: f64) -> f64 {
        match self.sense {
            Sense::AtMost => (value - self.limit) / self.scale,
            Sense::AtLeast => (self.limit - value) / self.scale,
        }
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
    pub variables: Vec<Variable>,
    pub constraints: ConstraintsSection,
    pub solver: SolverSection,
    pub check_seed_offset: u64,
    pub check_realisation_factor: usize,
}

impl ProblemSpec {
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

impl OptimiseSection {
    /// Parse the `[optimise]` table out of a whole study file's text (other tables ignored).
    pub fn from_study_text(path: &Path, text: &str) -> Result<Self> {
        let table: toml::Table = toml::from_str(text).map_err(|e| Error::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let Some(opt) = table.get("optimise") else {
            return Err(Error::invalid(
                path,
                "optimise",
                "the file has no [optimise] table",
            ));
        };
        opt.clone()
            .try_into()
            .map_err(|e: toml::de::Error| Error::Toml {
                path: path.to_path_buf(),
                message: format!("in [optimise]: {}", e.to_string().trim_end()),
            })
    }

    /// Check bounds, names and percentiles. `has_float`: whether the study has a float (for
    /// `float_radius_m`).
    pub fn validate(&self, path: &Path, has_float: bool) -> Result<ProblemSpec> {
        let ck = Checker { path };
        if self.variables.is_empty() {
            return ck.fail(
                "optimise.variables",
                "at least one design variable is needed",
            );
        }
        let mut variables = Vec::new();
        for known in KNOWN_VARIABLES {
            let Some(v) = self.variables.get(known) else {
                continue;
            };
            let key = format!("optimise.variables.{known}");
            if known == "float_radius_m" && !has_float {
                return ck.fail(
                    &key,
                    "the study has no [float], so the float radius is not a design variable",
                );
            }
            if known == "float_radius_m" {
                return ck.fail(
                    &key,
                    "the float radius cannot be optimised yet: the excitation would have to be rebuilt for every design (docs/optimise.md); optimise the pump for a few fixed radii instead",
                );
            }
            ck.positive(&format!("{key}.min"), v.min)?;
            ck.positive(&format!("{key}.max"), v.max)?;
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
                name: known.to_string(),
                min: v.min,
                max: v.max,
                start,
            });
        }
        for name in self.variables.keys() {
            if !KNOWN_VARIABLES.contains(&name.as_str()) {
                return ck.fail(
                    &format!("optimise.variables.{name}"),
                    format!(
                        "the pump has no design variable `{name}`; known: {}",
                        KNOWN_VARIABLES.join(", ")
                    ),
                );
            }
        }
        let c = &self.constraints;
        if let Some(f) = &c.flow {
            ck.positive("optimise.constraints.flow.q_min_m3_s", f.q_min_m3_s)?;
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
            ck.finite("optimise.constraints.cavitation.margin_pa", cv.margin_pa)?;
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
        let objective_percentile = match self.objective_percentile {
            Some(p) => ck.within("optimise.objective_percentile", p, 0.0, 100.0)?,
            None => c.force.map_or(95.0, |f| f.percentile),
        };
        let s = &self.solver;
        if s.max_iterations == 0 {
            return ck.fail("optimise.solver.max_iterations", "must be at least 1");
        }
        if s.particles < 2 {
            return ck.fail("optimise.solver.particles", "must be at least 2");
        }
        ck.within("optimise.solver.fd_step", s.fd_step, 1e-8, 0.1)?;
        ck.positive("optimise.solver.tolerance", s.tolerance)?;
        if self.check_realisation_factor == 0 {
            return ck.fail("optimise.check_realisation_factor", "must be at least 1");
        }
        Ok(ProblemSpec {
            objective: self.objective,
            objective_percentile,
            variables,
            constraints: self.constraints.clone(),
            solver: self.solver,
            check_seed_offset: self.check_seed_offset,
            check_realisation_factor: self.check_realisation_factor,
        })
    }
}

/// Statistics of one design in one sea state, one entry per realisation.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SeaStateMetrics {
    /// Occurrence weight of the sea state (any scale; normalised over the set).
    pub weight: f64,
    pub mean_flow_m3_s: Vec<f64>,
    pub peak_rod_force_n: Vec<f64>,
    pub min_abs_chamber_pressure_pa: Vec<f64>,
    pub impacts_per_hour: Vec<f64>,
}

/// A model that turns a pump geometry into statistics per sea state.
pub trait DesignModel: Sync {
    /// The base pump parameters the decision variables modify.
    fn base_params(&self) -> &PumpParams;
    /// Vapour pressure of the fluid, absolute [Pa].
    fn vapour_pressure_pa(&self) -> f64;
    /// Statistics of the design `params` (and float radius, if a variable).
    fn metrics(&self, params: &PumpParams, float_radius_m: Option<f64>) -> Vec<SeaStateMetrics>;
    /// The same model with fresh random numbers (seed offset) and `factor` x the realisations,
    /// for the out-of-sample check; `None` if the model is deterministic.
    fn fresh(&self, seed_offset: u64, factor: usize) -> Option<Box<dyn DesignModel>>;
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
}

impl Evaluation {
    /// Largest g (<= 0: feasible); -inf when unconstrained.
    pub fn worst(&self) -> f64 {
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
    /// Names of the variables.
    fn variable_names(&self) -> Vec<String>;
    /// The switched-on constraints, in the order of [`Evaluation::constraints`].
    fn constraint_info(&self) -> Vec<ConstraintInfo>;
    /// Name and unit of the objective.
    fn objective_name(&self) -> String;
    fn evaluate(&self, x: &[f64]) -> Evaluation;
}

/// Percentile (linear interpolation between order statistics) of `v`, p in [0, 100].
pub fn percentile(v: &[f64], p: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s: Vec<f64> = v.to_vec();
    s.sort_by(|a, b| a.total_cmp(b));
    let pos = (p / 100.0).clamp(0.0, 1.0) * (s.len() - 1) as f64;
    let i = pos.floor() as usize;
    let j = (i + 1).min(s.len() - 1);
    s[i] + (pos - i as f64) * (s[j] - s[i])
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

    /// The pump parameters of design x (and the float radius, if a variable).
    pub fn params_of(&self, x: &[f64]) -> (PumpParams, Option<f64>) {
        apply_design(&self.spec, self.model.base_params(), x)
    }

    /// Evaluate design x on another model (the out-of-sample check).
    pub fn evaluate_on(&self, model: &dyn DesignModel, x: &[f64]) -> Evaluation {
        let (p, r) = self.params_of(x);
        let metrics = model.metrics(&p, r);
        evaluate_metrics(
            &self.spec,
            &p,
            model.vapour_pressure_pa(),
            &metrics,
            &self.constraint_info(),
        )
    }
}

/// Set the decision variables of `x` on a copy of `base`.
pub fn apply_design(spec: &ProblemSpec, base: &PumpParams, x: &[f64]) -> (PumpParams, Option<f64>) {
    let mut p = base.clone();
    let mut float = None;
    for (v, &xi) in spec.variables.iter().zip(x) {
        match v.name.as_str() {
            "piston_diameter_m" => p.piston_diameter_m = xi,
            "rod_diameter_m" => p.rod_diameter_m = xi,
            "orifice_diameter_m" => p.orifice_diameter_m = xi,
            "cylinder_length_m" => p.cylinder_length_m = xi,
            "float_radius_m" => float = Some(xi),
            _ => unreachable!("validated variable name"),
        }
    }
    (p, float)
}

/// The constraints switched on by `spec`, with limits and scales.
pub fn constraint_info(
    spec: &ProblemSpec,
    base: &PumpParams,
    vapour_pa: f64,
) -> Vec<ConstraintInfo> {
    let c = &spec.constraints;
    let mut out = Vec::new();
    if let Some(f) = c.flow.as_ref().filter(|f| f.enabled) {
        match f.annual_share_min {
            None => out.push(ConstraintInfo {
                name: "flow".into(),
                sense: Sense::AtLeast,
                limit: f.q_min_m3_s,
                unit: "m^3/s".into(),
                scale: f.q_min_m3_s,
            }),
            Some(s) => out.push(ConstraintInfo {
                name: "flow_annual_share".into(),
                sense: Sense::AtLeast,
                limit: s,
                unit: "-".into(),
                scale: 1.0,
            }),
        }
    }
    if let Some(cv) = c.cavitation.as_ref().filter(|c| c.enabled) {
        out.push(ConstraintInfo {
            name: "cavitation".into(),
            sense: Sense::AtLeast,
            limit: vapour_pa + cv.margin_pa,
            unit: "Pa".into(),
            scale: 1.0e4,
        });
    }
    if let Some(f) = c.force.as_ref().filter(|f| f.enabled) {
        out.push(ConstraintInfo {
            name: "force".into(),
            sense: Sense::AtMost,
            limit: f.max_n,
            unit: "N".into(),
            scale: f.max_n,
        });
        if let Some(b) = &f.buckling {
            out.push(ConstraintInfo {
                name: "buckling".into(),
                sense: Sense::AtLeast,
                limit: f.max_n * b.safety_factor,
                unit: "N".into(),
                scale: f.max_n * b.safety_factor,
            });
        }
    }
    if let Some(s) = c.stroke.as_ref().filter(|s| s.enabled) {
        out.push(ConstraintInfo {
            name: "stroke".into(),
            sense: Sense::AtMost,
            limit: s.max_impacts_per_hour,
            unit: "1/h".into(),
            scale: s.max_impacts_per_hour.max(1.0),
        });
    }
    if let Some(g) = c.geometry.as_ref().filter(|g| g.enabled) {
        let d = spec
            .variables
            .iter()
            .find(|v| v.name == "piston_diameter_m")
            .map_or(base.piston_diameter_m, |v| v.max);
        out.push(ConstraintInfo {
            name: "geometry_rod".into(),
            sense: Sense::AtLeast,
            limit: g.wall_margin_m,
            unit: "m".into(),
            scale: d,
        });
        out.push(ConstraintInfo {
            name: "geometry_orifice".into(),
            sense: Sense::AtMost,
            limit: g.max_orifice_to_bore,
            unit: "-".into(),
            scale: 1.0,
        });
    }
    out
}

/// Objective and constraints of `params` from its statistics.
pub fn evaluate_metrics(
    spec: &ProblemSpec,
    params: &PumpParams,
    _vapour_pa: f64,
    metrics: &[SeaStateMetrics],
    info: &[ConstraintInfo],
) -> Evaluation {
    let c = &spec.constraints;
    let wsum: f64 = metrics
        .iter()
        .map(|m| m.weight)
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let design = |i: usize| -> bool {
        c.flow
            .as_ref()
            .and_then(|f| f.sea_states.as_ref())
            .is_none_or(|s| s.contains(&i))
    };
    let flows: Vec<f64> = metrics.iter().map(|m| mean(&m.mean_flow_m3_s)).collect();
    let worst_peak = |p: f64| -> f64 {
        metrics
            .iter()
            .map(|m| percentile(&m.peak_rod_force_n, p))
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut values = Vec::with_capacity(info.len());
    for ci in info {
        let v = match ci.name.as_str() {
            "flow" => flows
                .iter()
                .enumerate()
                .filter(|(i, _)| design(*i))
                .map(|(_, q)| *q)
                .fold(f64::INFINITY, f64::min),
            "flow_annual_share" => {
                let q = c.flow.as_ref().map_or(0.0, |f| f.q_min_m3_s);
                metrics
                    .iter()
                    .zip(&flows)
                    .filter(|(_, f)| **f >= q)
                    .map(|(m, _)| m.weight)
                    .sum::<f64>()
                    / wsum
            }
            "cavitation" => {
                let cav = c.cavitation.as_ref();
                let p = cav.map_or(5.0, |c| c.percentile);
                let states = cav.and_then(|c| c.sea_states.as_ref());
                metrics
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| states.is_none_or(|s| s.contains(i)))
                    .map(|(_, m)| percentile(&m.min_abs_chamber_pressure_pa, p))
                    .fold(f64::INFINITY, f64::min)
            }
            "force" => worst_peak(c.force.map_or(95.0, |f| f.percentile)),
            "buckling" => {
                let b = c
                    .force
                    .and_then(|f| f.buckling)
                    .expect("buckling configured");
                euler_buckling_n(params.rod_diameter_m, &b)
            }
            "stroke" => metrics
                .iter()
                .map(|m| mean(&m.impacts_per_hour))
                .fold(0.0, f64::max),
            "geometry_rod" => params.piston_diameter_m - params.rod_diameter_m,
            "geometry_orifice" => params.orifice_diameter_m / params.piston_diameter_m,
            other => unreachable!("constraint {other}"),
        };
        values.push(v);
    }
    let objective = match spec.objective {
        ObjectiveKind::MinimiseSweptVolume => swept_volume_m3(params),
        ObjectiveKind::MinimisePeakForce => worst_peak(spec.objective_percentile),
        ObjectiveKind::MaximiseAnnualFlow => {
            -metrics
                .iter()
                .zip(&flows)
                .map(|(m, q)| m.weight * q)
                .sum::<f64>()
                / wsum
        }
    };
    let constraints = info.iter().zip(&values).map(|(ci, v)| ci.g(*v)).collect();
    Evaluation {
        objective,
        constraints,
        values,
    }
}

/// Swept volume per double stroke (A1 + A2) x full travel [m^3].
pub fn swept_volume_m3(p: &PumpParams) -> f64 {
    (p.area_upper_m2() + p.area_lower_m2()) * 2.0 * p.half_travel_m()
}

/// Euler critical load of the rod, pi^2 E I / (K L)^2 with I = pi d^4 / 64 [N].
pub fn euler_buckling_n(rod_diameter_m: f64, b: &BucklingSection) -> f64 {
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
    fn variable_names(&self) -> Vec<String> {
        self.spec.variables.iter().map(|v| v.name.clone()).collect()
    }
    fn constraint_info(&self) -> Vec<ConstraintInfo> {
        constraint_info(
            &self.spec,
            self.model.base_params(),
            self.model.vapour_pressure_pa(),
        )
    }
    fn objective_name(&self) -> String {
        match self.spec.objective {
            ObjectiveKind::MinimiseSweptVolume => "swept volume [m^3]",
            ObjectiveKind::MinimisePeakForce => "peak rod force [N]",
            ObjectiveKind::MaximiseAnnualFlow => "minus annual mean flow [m^3/s]",
        }
        .to_string()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.evaluate_on(&self.model, x)
    }
}

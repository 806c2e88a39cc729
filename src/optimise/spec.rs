//! The `[optimise]` table of a study file: its serde sections and their check into a
//! [`ProblemSpec`] (variables, objective, constraint values, solver settings). The checks
//! against the study around it are in [`checks`].

pub mod checks;

use super::constraint::records::{share_in_range, DEFAULT_TANK_SHARE};
use super::constraint::structure::DEFAULT_FORCE_PERCENTILE;
use super::constraint::{Constraint, ConstraintsSection, SeaStateList};
use super::design::DesignVariable;
use crate::config::limits::Range;
use crate::config::Checker;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

pub use checks::CheckedOptimise;

/// Default SQP iterations.
pub(crate) const DEFAULT_MAX_ITERATIONS: usize = 40;
/// Default swarm size (particles).
pub(crate) const DEFAULT_PARTICLES: usize = 16;
/// Default swarm iterations.
pub(crate) const DEFAULT_SWARM_ITERATIONS: u64 = 30;
/// Default Nelder-Mead polish iterations of the swarm's best.
pub(crate) const DEFAULT_POLISH_ITERATIONS: u64 = 100;
/// Default finite-difference step, relative to each variable's range [-].
pub(crate) const DEFAULT_FD_STEP: f64 = 1e-3;
/// Default SQP step tolerance, relative to the ranges [-].
pub(crate) const DEFAULT_TOLERANCE: f64 = 1e-5;
/// Default seed offset of the out-of-sample check.
pub(crate) const DEFAULT_CHECK_SEED_OFFSET: u64 = 1000;
/// Default realisation factor of the out-of-sample check.
pub(crate) const DEFAULT_CHECK_REALISATION_FACTOR: usize = 2;

fn default_max_iterations() -> usize {
    DEFAULT_MAX_ITERATIONS
}
fn default_particles() -> usize {
    DEFAULT_PARTICLES
}
fn default_swarm_iterations() -> u64 {
    DEFAULT_SWARM_ITERATIONS
}
fn default_polish_iterations() -> u64 {
    DEFAULT_POLISH_ITERATIONS
}
fn default_fd_step() -> f64 {
    DEFAULT_FD_STEP
}
fn default_tolerance() -> f64 {
    DEFAULT_TOLERANCE
}
fn default_check_seed_offset() -> u64 {
    DEFAULT_CHECK_SEED_OFFSET
}
fn default_check_realisation_factor() -> usize {
    DEFAULT_CHECK_REALISATION_FACTOR
}

/// The key of the first item of `[optimise]` that needs a record study: the objective, the
/// tank's cost, then the record constraint tables.
fn records_needed_by(
    objective: ObjectiveKind,
    cost: &CostSection,
    constraints: &ConstraintsSection,
) -> Option<&'static str> {
    if objective.needs_records() {
        Some("optimise.objective")
    } else if cost.per_tank_volume_m3 > 0.0 {
        Some("optimise.cost.per_tank_volume_m3")
    } else {
        constraints.record_table()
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
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    #[serde(default = "default_particles")]
    pub particles: usize,
    #[serde(default = "default_swarm_iterations")]
    pub swarm_iterations: u64,
    /// Nelder-Mead polish of the swarm's best (iterations; 0: none).
    #[serde(default = "default_polish_iterations")]
    pub polish_iterations: u64,
    #[serde(default)]
    pub seed: u64,
    /// Finite differences: central (true) or forward.
    #[serde(default = "crate::optimise::constraint::enabled_by_default")]
    pub central_differences: bool,
    /// Finite-difference step relative to each variable's range [-].
    #[serde(default = "default_fd_step")]
    pub fd_step: f64,
    /// Convergence tolerance on the step (relative to the ranges) [-].
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            max_iterations: DEFAULT_MAX_ITERATIONS,
            particles: DEFAULT_PARTICLES,
            swarm_iterations: DEFAULT_SWARM_ITERATIONS,
            polish_iterations: DEFAULT_POLISH_ITERATIONS,
            seed: 0,
            central_differences: true,
            fd_step: DEFAULT_FD_STEP,
            tolerance: DEFAULT_TOLERANCE,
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
    #[serde(default = "default_check_seed_offset")]
    pub check_seed_offset: u64,
    #[serde(default = "default_check_realisation_factor")]
    pub check_realisation_factor: usize,
    /// How a design is evaluated on a record study (default `auto`).
    #[serde(default)]
    pub evaluation: DesignEvaluation,
}

/// `[optimise] evaluation`: a record study's designs simulated record by record (`exact`), or
/// on the study's certified transfer table (`table`, [`crate::optimise::TableModel`]), or
/// (`auto`, the default) the table where it is cheaper and can answer
/// ([`ProblemSpec::uses_table`]); the optimum is verified exactly on every record either way.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignEvaluation {
    #[default]
    Auto,
    Exact,
    Table,
}

/// `evaluation = "auto"` takes the table from this many record simulations per design
/// (records x `[study] realisations`) on: measured cheaper there (the 10-year hindcast,
/// 87,648, docs/optimise.md), dearer on a month (743).
pub const AUTO_TABLE_MIN_SIMULATIONS: u64 = 20_000;

/// One decision variable, checked.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variable {
    pub variable: DesignVariable,
    pub min: f64,
    pub max: f64,
    pub start: f64,
}

/// The checked `[optimise]` table (built by [`OptimiseSection::validate`]; checked against its
/// study when the study file is read, into `Study::optimise`).
#[derive(Debug, Clone)]
pub struct ProblemSpec {
    pub objective: ObjectiveKind,
    pub objective_percentile: f64,
    /// Share of the time for `minimise_tank_volume` (1: the sequent-peak volume).
    pub objective_tank_share: f64,
    pub variables: Vec<Variable>,
    /// The cost weights (all 0 unless `minimise_cost`).
    pub cost: CostSection,
    /// The switched-on constraints, in report order.
    pub constraints: Vec<Constraint>,
    /// The sea states the constraint tables name, checked by [`ProblemSpec::check_sea_states`].
    pub(crate) sea_state_lists: Vec<SeaStateList>,
    /// The key of the first item that needs a record study ([`ProblemSpec::check_records`]).
    pub(crate) records_needed_by: Option<&'static str>,
    pub solver: SolverSection,
    pub check_seed_offset: u64,
    pub check_realisation_factor: usize,
    /// `exact` or `table` (a record study's).
    pub evaluation: DesignEvaluation,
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
        let piston_max_m = variables
            .iter()
            .find(|v| v.variable == DesignVariable::PistonDiameterM)
            .map(|v| v.max);
        let constraints = self.constraints.build(&ck, piston_max_m)?;
        let objective_percentile = match self.objective_percentile {
            Some(p) => ck.within("optimise.objective_percentile", p, 0.0, 100.0)?,
            None => self
                .constraints
                .force
                .map_or(DEFAULT_FORCE_PERCENTILE, |f| f.percentile),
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
            None => DEFAULT_TANK_SHARE,
        };
        Ok(ProblemSpec {
            objective: self.objective,
            objective_percentile,
            objective_tank_share,
            variables,
            cost,
            constraints,
            sea_state_lists: self.constraints.sea_state_lists(),
            records_needed_by: records_needed_by(self.objective, &cost, &self.constraints),
            solver: self.solver,
            check_seed_offset: self.check_seed_offset,
            check_realisation_factor: self.check_realisation_factor,
            evaluation: self.evaluation,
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
pub(crate) const COST_PER_M3: Range = Range::closed(0.0, 1e12);

/// Largest `check_realisation_factor` (the out-of-sample check's realisations are the
/// study's times this; the study's size limits apply to the product as well).
pub(crate) const MAX_CHECK_REALISATION_FACTOR: usize = 100;

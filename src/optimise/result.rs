//! What every solver reports: the optimum, each constraint's margin, active set, multipliers,
//! iteration history, and the infeasibility error.

use super::confidence::Uncertainty;
use super::constraint::{ConstraintInfo, ConstraintKind, Sense};
use super::design::DesignVariable;
use super::problem::{DesignProblem, Evaluation};
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// One iteration of a solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterRecord {
    pub iteration: usize,
    pub x: Vec<f64>,
    pub objective: f64,
    /// Largest scaled g (<= 0: feasible).
    pub worst_constraint: f64,
    /// Design evaluations so far.
    pub evaluations: usize,
}

/// One constraint at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ConstraintReport {
    /// The constraint (`name` in the JSON: `flow`, `force`, ...).
    #[serde(rename = "name")]
    pub kind: ConstraintKind,
    pub unit: String,
    /// `<=` or `>=`.
    pub sense: Sense,
    pub value: f64,
    pub limit: f64,
    /// Positive: satisfied by this much (in `unit`).
    pub margin: f64,
    /// Scaled g (<= 0 feasible).
    pub g: f64,
    pub active: bool,
    /// Lagrange multiplier of the scaled g (SQP only).
    pub multiplier: Option<f64>,
    /// d(objective)/d(limit): the change of the optimal objective per unit increase of the
    /// limit, in objective units per constraint unit (SQP only). "What one more unit buys."
    pub objective_per_unit_limit: Option<f64>,
    /// A record constraint with `confidence` or `margin`: its statistic, standard error and
    /// the bound held to the limit (`value` is then the bound; in the out-of-sample check the
    /// statistic).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<Uncertainty>,
}

/// Which solver produced a result.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// Sequential quadratic programming ([`super::sqp`]).
    Sqp,
    /// Particle swarm with a Nelder-Mead polish ([`super::global`]).
    Swarm,
}

impl SolverKind {
    /// The name in reports and in `history.csv`.
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Sqp => "sqp",
            SolverKind::Swarm => "swarm",
        }
    }
}

impl std::fmt::Display for SolverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why a solver stopped (after argmin's `TerminationReason`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The SQP step fell below the tolerance at a feasible design.
    StepBelowTolerance,
    /// The SQP trust region shrank below the tolerance without a decrease of the merit function.
    TrustRegionCollapsed,
    /// A QP subproblem could not be solved; the best design so far is kept.
    SubproblemFailed,
    /// The iteration budget ran out.
    MaxIterations,
    /// The swarm and its polish used their whole budgets (the swarm has no convergence test).
    BudgetUsed,
}

impl StopReason {
    /// Whether a solver that stopped for this reason at a feasible design counts as converged
    /// (`converged` in `optimum.json`).
    pub fn converged(self) -> bool {
        match self {
            StopReason::StepBelowTolerance
            | StopReason::TrustRegionCollapsed
            | StopReason::BudgetUsed => true,
            StopReason::SubproblemFailed | StopReason::MaxIterations => false,
        }
    }
}

/// Result of one solver.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OptimResult {
    pub solver: SolverKind,
    pub variables: Vec<DesignVariable>,
    pub x: Vec<f64>,
    pub objective_name: String,
    pub objective: f64,
    pub constraints: Vec<ConstraintReport>,
    /// Variables at a bound (`name=min` or `name=max`).
    pub active_bounds: Vec<String>,
    pub iterations: usize,
    pub evaluations: usize,
    pub converged: bool,
    /// Why the solver stopped.
    pub stop_reason: StopReason,
    pub wall_time_s: f64,
    pub history: Vec<IterRecord>,
    /// Every run of the design passed its physical checks ([`crate::solve::check`]: energy
    /// balance, stroke within the travel, delivered within the swept volume); a design that
    /// fails them is never reported.
    #[serde(default)]
    pub physics_checks_passed: bool,
}

/// Feasibility tolerance on scaled g.
pub(crate) const FEAS_TOL: f64 = 1e-4;
/// |g| below this counts as active.
pub(crate) const ACTIVE_TOL: f64 = 1e-3;

/// Build the constraint reports of `eval`; `multipliers` of the scaled g and the objective
/// scale used by the solver (objective = scale x solver objective).
pub(crate) fn constraint_reports(
    info: &[ConstraintInfo],
    eval: &Evaluation,
    multipliers: Option<&[f64]>,
    objective_scale: f64,
) -> Vec<ConstraintReport> {
    info.iter()
        .enumerate()
        .map(|(i, ci)| {
            let g = eval.constraints[i];
            let lambda = multipliers.map(|m| m[i]);
            let sens = lambda.map(|l| {
                // g = s (value - limit)/scale with s = +1 (<=) or -1 (>=): dg/dlimit = -s/scale;
                // df*/d(eps) = -lambda for g <= eps, so df*/dlimit = lambda s / scale x f-scale.
                -l * ci.sense.sign() / ci.scale * objective_scale
            });
            ConstraintReport {
                kind: ci.kind,
                unit: ci.unit.to_string(),
                sense: ci.sense,
                value: eval.values[i],
                limit: ci.limit,
                margin: ci.margin(eval.values[i]),
                g,
                active: g.abs() < ACTIVE_TOL || lambda.is_some_and(|l| l > 1e-6),
                multiplier: lambda,
                objective_per_unit_limit: sens,
                uncertainty: eval.uncertainty.get(i).copied().flatten(),
            }
        })
        .collect()
}

/// Names of the variables at a bound.
pub fn active_bounds(problem: &dyn DesignProblem, x: &[f64]) -> Vec<String> {
    let (lo, hi) = problem.bounds();
    let names = problem.variables();
    let mut out = Vec::new();
    for i in 0..x.len() {
        let tol = 1e-6 * (hi[i] - lo[i]);
        if x[i] - lo[i] <= tol {
            out.push(format!("{}=min", names[i]));
        } else if hi[i] - x[i] <= tol {
            out.push(format!("{}=max", names[i]));
        }
    }
    out
}

/// The error for a design that violates a constraint: "infeasible: constraint X cannot be met,
/// best violation Y".
pub(crate) fn check_feasible(
    solver: SolverKind,
    info: &[ConstraintInfo],
    eval: &Evaluation,
) -> Result<()> {
    if let Some(v) = &eval.violation {
        return Err(Error::model(
            solver.name(),
            format!("no design to report, the best one fails its physical checks: {v}"),
        ));
    }
    let worst = eval
        .constraints
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1));
    if let Some((i, &g)) = worst {
        if g > FEAS_TOL {
            let ci = &info[i];
            return Err(Error::model(
                solver.name(),
                format!(
                    "infeasible: constraint `{}` cannot be met, best violation {:.4e} {} \
                     (value {:.6e} against limit {} {:.6e}; scaled {:.3e})",
                    ci.kind,
                    -ci.margin(eval.values[i]),
                    ci.unit,
                    eval.values[i],
                    ci.sense.symbol(),
                    ci.limit,
                    g
                ),
            ));
        }
    }
    Ok(())
}

/// What a solver hands over when it stops, for [`finish`].
pub(crate) struct SolverRun {
    pub solver: SolverKind,
    pub x: Vec<f64>,
    pub eval: Evaluation,
    /// Multipliers of the scaled g (SQP only).
    pub multipliers: Option<Vec<f64>>,
    /// Objective scale of the solver (objective = scale x solver objective).
    pub objective_scale: f64,
    pub iterations: usize,
    pub evaluations: usize,
    pub stop: StopReason,
    pub started: std::time::Instant,
    pub history: Vec<IterRecord>,
}

/// The [`OptimResult`] of a solver run, or the infeasibility error.
pub(crate) fn finish(problem: &dyn DesignProblem, run: SolverRun) -> Result<OptimResult> {
    let info = problem.constraint_info();
    check_feasible(run.solver, &info, &run.eval)?;
    Ok(OptimResult {
        solver: run.solver,
        variables: problem.variables(),
        active_bounds: active_bounds(problem, &run.x),
        x: run.x,
        objective_name: problem.objective_name(),
        objective: run.eval.objective,
        constraints: constraint_reports(
            &info,
            &run.eval,
            run.multipliers.as_deref(),
            run.objective_scale,
        ),
        iterations: run.iterations,
        evaluations: run.evaluations,
        converged: run.stop.converged(),
        stop_reason: run.stop,
        wall_time_s: run.started.elapsed().as_secs_f64(),
        history: run.history,
        physics_checks_passed: run.eval.violation.is_none(),
    })
}

//! What every solver reports: the optimum, each constraint's margin, active set, multipliers,
//! iteration history, and the infeasibility error.

use super::problem::{ConstraintInfo, DesignProblem, Evaluation};
use crate::error::{Error, Result};
use serde::Serialize;

/// One iteration of a solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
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
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConstraintReport {
    pub name: String,
    pub unit: String,
    /// `<=` or `>=`.
    pub sense: String,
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
}

/// Result of one solver.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OptimResult {
    pub solver: String,
    pub variables: Vec<String>,
    pub x: Vec<f64>,
    pub objective_name: String,
    pub objective: f64,
    pub constraints: Vec<ConstraintReport>,
    /// Variables at a bound (`name=min` or `name=max`).
    pub active_bounds: Vec<String>,
    pub iterations: usize,
    pub evaluations: usize,
    pub converged: bool,
    pub wall_time_s: f64,
    pub history: Vec<IterRecord>,
}

/// Feasibility tolerance on scaled g.
pub const FEAS_TOL: f64 = 1e-4;
/// |g| below this counts as active.
pub const ACTIVE_TOL: f64 = 1e-3;

/// Build the constraint reports of `eval`; `multipliers` of the scaled g and the objective
/// scale used by the solver (objective = scale x solver objective).
pub fn constraint_reports(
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
                let s = match ci.sense {
                    super::problem::Sense::AtMost => 1.0,
                    super::problem::Sense::AtLeast => -1.0,
                };
                -l * s / ci.scale * objective_scale
            });
            ConstraintReport {
                name: ci.name.clone(),
                unit: ci.unit.clone(),
                sense: match ci.sense {
                    super::problem::Sense::AtMost => "<=".into(),
                    super::problem::Sense::AtLeast => ">=".into(),
                },
                value: eval.values[i],
                limit: ci.limit,
                margin: ci.margin(eval.values[i]),
                g,
                active: g.abs() < ACTIVE_TOL || lambda.is_some_and(|l| l > 1e-6),
                multiplier: lambda,
                objective_per_unit_limit: sens,
            }
        })
        .collect()
}

/// Names of the variables at a bound.
pub fn active_bounds(problem: &dyn DesignProblem, x: &[f64]) -> Vec<String> {
    let (lo, hi) = problem.bounds();
    let names = problem.variable_names();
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
pub fn check_feasible(solver: &str, info: &[ConstraintInfo], eval: &Evaluation) -> Result<()> {
    let worst = eval
        .constraints
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1));
    if let Some((i, &g)) = worst {
        if g > FEAS_TOL {
            let ci = &info[i];
            return Err(Error::model(
                solver,
                format!(
                    "infeasible: constraint `{}` cannot be met, best violation {:.4e} {} \
                     (value {:.6e} against limit {} {:.6e}; scaled {:.3e})",
                    ci.name,
                    -ci.margin(eval.values[i]),
                    ci.unit,
                    eval.values[i],
                    match ci.sense {
                        super::problem::Sense::AtMost => "<=",
                        super::problem::Sense::AtLeast => ">=",
                    },
                    ci.limit,
                    g
                ),
            ));
        }
    }
    Ok(())
}

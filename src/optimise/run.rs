//! Driving the solvers, the out-of-sample check, the feasible-region slice, and the output
//! files of `wavepump optimise` (the writer only writes what the pipeline computed).

use super::confidence::FlowNoise;
use super::constraint::{ConstraintKind, Sense};
use super::design::DesignVariable;
use super::problem::{
    Bounds, CostTerm, DesignModel, DesignProblem, PumpDesignProblem, RecordFigures,
};
use super::result::{constraint_reports, ConstraintReport, IterRecord, OptimResult, FEAS_TOL};
use super::{global, sqp, Progress};
use crate::error::{Error, Result};
use crate::report::output::{ensure_dir, write_json_atomic, CsvTable};
use crate::report::plot::{line_plot, region_plot, LinePlot, RegionPlot, Series};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::time::Instant;

/// Which solver(s) to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverChoice {
    Sqp,
    Swarm,
    /// Swarm, then SQP from the start (and from the swarm's best if that fails or is worse).
    Both,
}

/// The optimum re-simulated with fresh seeds and more realisations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutOfSample {
    pub seed_offset: u64,
    pub realisation_factor: usize,
    pub objective: f64,
    pub constraints: Vec<ConstraintReport>,
    /// Constraints violated out of sample (beyond the feasibility tolerance).
    pub violated: Vec<ConstraintKind>,
    /// A record study's continuity figures out of sample.
    #[serde(default)]
    pub records: Option<RecordFigures>,
    /// The first out-of-sample run that fails its physical checks, `None` when all pass.
    #[serde(default)]
    pub physics_violation: Option<String>,
    /// A record study: the verification on every record (each constraint's statistic, SE,
    /// limit and pass/fail); absent for other models.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub records_check: Option<RecordCheck>,
}

impl OutOfSample {
    /// Whether the check passed: no constraint violated, every run physical.
    pub fn passed(&self) -> bool {
        self.violated.is_empty() && self.physics_violation.is_none()
    }
}

/// The optimum verified on every record with fresh random numbers: each constraint's plain
/// statistic against its limit (not the bound the solvers held: the check asks whether the
/// requirement itself holds on new waves).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RecordCheck {
    pub records_checked: usize,
    /// The fewest realisations of any record in the check.
    pub realisations_per_record: usize,
    /// The flow noise pooled from the check's own realisations at the optimum (`None` when
    /// no constraint has an allowance).
    pub flow_noise: Option<FlowNoise>,
    /// No constraint violated and every run physical.
    pub passed: bool,
    pub constraints: Vec<CheckedConstraint>,
}

/// One constraint in the [`RecordCheck`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CheckedConstraint {
    pub name: ConstraintKind,
    pub unit: String,
    pub sense: Sense,
    /// The statistic on the fresh records [unit].
    pub statistic: f64,
    /// Its standard error on the fresh records (with `confidence` or `margin`) [unit].
    pub standard_error: Option<f64>,
    pub limit: f64,
    /// Positive: met by this much [unit].
    pub margin: f64,
    pub passed: bool,
}

/// Solver comparison.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    pub sqp_objective: f64,
    pub swarm_objective: f64,
    /// |sqp - swarm| / |swarm|.
    pub objective_relative_difference: f64,
    /// max_i |x_sqp,i - x_swarm,i| / range_i.
    pub design_max_relative_difference: f64,
    pub sqp_time_s: f64,
    pub swarm_time_s: f64,
}

/// Everything `optimum.json` holds (written by serde, read back by the tests as this type).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Optimum {
    pub objective: String,
    pub optimum: OptimResult,
    pub sqp: Option<OptimResult>,
    pub swarm: Option<OptimResult>,
    pub comparison: Option<Comparison>,
    /// `None` for a deterministic model.
    pub out_of_sample: Option<OutOfSample>,
    /// A record study's continuity figures at the optimum (exact availability, the tank's
    /// demand-met share and the volumes needed); `None` for other models.
    #[serde(default)]
    pub records: Option<RecordFigures>,
    /// `minimise_cost`: each term of the cost at the optimum (quantity, multiplier, cost,
    /// share); absent for the other objectives.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub cost: Vec<CostTerm>,
    /// The flow noise the constraints with an allowance were judged with at the optimum (the
    /// pilot's estimate, or pooled from the design's own realisations); absent without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub flow_noise: Option<FlowNoise>,
    /// Measured design evaluations per second over the whole run.
    pub designs_per_second: f64,
    pub total_time_s: f64,
}

/// Run the chosen solver(s) and the out-of-sample check.
pub fn optimise<M: DesignModel>(
    problem: &PumpDesignProblem<M>,
    choice: SolverChoice,
    progress: Progress<'_>,
) -> Result<Optimum> {
    let t0 = Instant::now();
    let (sqp_res, swarm) = run_solvers(problem, choice, progress)?;
    let optimum = sqp_res
        .clone()
        .or_else(|| swarm.clone())
        .ok_or_else(|| Error::model("optimise", "no solver ran"))?;
    let comparison = match (&sqp_res, &swarm) {
        (Some(a), Some(b)) => Some(compare(problem, a, b)),
        _ => None,
    };
    let out_of_sample = out_of_sample(problem, &optimum.x)?;
    let at_optimum = problem.assess_on(&problem.model, &optimum.x);
    let evals =
        sqp_res.as_ref().map_or(0, |r| r.evaluations) + swarm.as_ref().map_or(0, |r| r.evaluations);
    let solve_time = sqp_res.as_ref().map_or(0.0, |r| r.wall_time_s)
        + swarm.as_ref().map_or(0.0, |r| r.wall_time_s);
    Ok(Optimum {
        objective: problem.objective_name(),
        optimum,
        sqp: sqp_res,
        swarm,
        comparison,
        out_of_sample,
        records: at_optimum.records,
        cost: at_optimum.cost,
        flow_noise: at_optimum.noise,
        designs_per_second: evals as f64 / solve_time.max(1e-9),
        total_time_s: t0.elapsed().as_secs_f64(),
    })
}

/// The SQP and swarm results the choice asks for.
fn run_solvers<M: DesignModel>(
    problem: &PumpDesignProblem<M>,
    choice: SolverChoice,
    progress: Progress<'_>,
) -> Result<(Option<OptimResult>, Option<OptimResult>)> {
    let s = &problem.spec.solver;
    let sqp_opts = sqp::SqpOptions::from(s);
    let mut swarm = None;
    if matches!(choice, SolverChoice::Swarm | SolverChoice::Both) {
        swarm = Some(global::solve(
            problem,
            &global::SwarmOptions::from(s),
            progress,
        )?);
    }
    if !matches!(choice, SolverChoice::Sqp | SolverChoice::Both) {
        return Ok((None, swarm));
    }
    let first = sqp::solve(problem, None, &sqp_opts, progress);
    let sqp_res = match (first, &swarm) {
        (Ok(r), Some(g)) if r.objective > g.objective + 1e-3 * g.objective.abs() => {
            // The swarm found better: polish its design with the SQP.
            let mut second = sqp::solve(problem, Some(&g.x), &sqp_opts, progress)?;
            second.wall_time_s += r.wall_time_s;
            second
        }
        (Ok(r), _) => r,
        (Err(_), Some(g)) => sqp::solve(problem, Some(&g.x), &sqp_opts, progress)?,
        (Err(e), None) => return Err(e),
    };
    Ok((Some(sqp_res), swarm))
}

/// How far the SQP's and the swarm's optima lie apart.
fn compare(problem: &dyn DesignProblem, a: &OptimResult, b: &OptimResult) -> Comparison {
    let (lo, hi) = problem.bounds();
    Comparison {
        sqp_objective: a.objective,
        swarm_objective: b.objective,
        objective_relative_difference: (a.objective - b.objective).abs()
            / b.objective.abs().max(1e-300),
        design_max_relative_difference: (0..a.x.len())
            .map(|i| (a.x[i] - b.x[i]).abs() / (hi[i] - lo[i]))
            .fold(0.0, f64::max),
        sqp_time_s: a.wall_time_s,
        swarm_time_s: b.wall_time_s,
    }
}

/// The design x on the model with fresh random numbers, its plain statistics against the
/// limits (`None` for a deterministic model; an error when the fresh model cannot be built).
fn out_of_sample<M: DesignModel>(
    problem: &PumpDesignProblem<M>,
    x: &[f64],
) -> Result<Option<OutOfSample>> {
    let spec = &problem.spec;
    let Some(fresh) = problem
        .model
        .fresh_checked(spec.check_seed_offset, spec.check_realisation_factor)?
    else {
        return Ok(None);
    };
    let assessment = problem.assess_with(fresh.as_ref(), x, Bounds::Plain);
    let ev = &assessment.evaluation;
    let info = problem.constraint_info();
    let constraints = constraint_reports(&info, ev, None, 1.0);
    let violated: Vec<ConstraintKind> = constraints
        .iter()
        .filter(|c| c.g > FEAS_TOL)
        .map(|c| c.kind)
        .collect();
    let records_check = assessment.records.map(|_| RecordCheck {
        records_checked: assessment.runs.0,
        realisations_per_record: assessment.runs.1,
        flow_noise: assessment.noise,
        passed: violated.is_empty() && ev.violation.is_none(),
        constraints: constraints.iter().map(checked).collect(),
    });
    Ok(Some(OutOfSample {
        seed_offset: spec.check_seed_offset,
        realisation_factor: spec.check_realisation_factor,
        objective: ev.objective,
        constraints,
        violated,
        records: assessment.records,
        physics_violation: assessment.evaluation.violation.clone(),
        records_check,
    }))
}

/// A constraint of the out-of-sample check as the [`RecordCheck`] reports it.
fn checked(c: &ConstraintReport) -> CheckedConstraint {
    CheckedConstraint {
        name: c.kind,
        unit: c.unit.clone(),
        sense: c.sense,
        statistic: c.value,
        standard_error: c.uncertainty.and_then(|u| u.standard_error),
        limit: c.limit,
        margin: c.margin,
        passed: c.g <= FEAS_TOL,
    }
}

/// The feasible-region slice piston x orifice diameter (the other variables at the optimum)
/// on an `n_grid` x `n_grid` grid, ready to draw; `None` unless both diameters are variables.
pub fn region_slice(
    problem: &dyn DesignProblem,
    optimum: &OptimResult,
    n_grid: usize,
) -> Option<RegionPlot> {
    let vars = problem.variables();
    let ix = vars
        .iter()
        .position(|&v| v == DesignVariable::PistonDiameterM)?;
    let iy = vars
        .iter()
        .position(|&v| v == DesignVariable::OrificeDiameterM)?;
    let (lo, hi) = problem.bounds();
    let n = n_grid.max(3);
    let grid = |i: usize| -> Vec<f64> {
        (0..n)
            .map(|k| lo[i] + (hi[i] - lo[i]) * k as f64 / (n - 1) as f64)
            .collect()
    };
    let (xs, ys) = (grid(ix), grid(iy));
    let pts: Vec<(usize, usize)> = (0..n).flat_map(|j| (0..n).map(move |i| (i, j))).collect();
    let evals: Vec<_> = pts
        .par_iter()
        .map(|&(i, j)| {
            let mut x = optimum.x.clone();
            x[ix] = xs[i];
            x[iy] = ys[j];
            problem.evaluate(&x)
        })
        .collect();
    let info = problem.constraint_info();
    let mut feasible = vec![vec![false; n]; n];
    let mut boundaries: Vec<(String, Vec<Vec<f64>>)> = info
        .iter()
        .map(|c| (c.kind.name().to_string(), vec![vec![0.0; n]; n]))
        .collect();
    for (&(i, j), e) in pts.iter().zip(&evals) {
        feasible[j][i] = e.worst() <= FEAS_TOL;
        for (k, b) in boundaries.iter_mut().enumerate() {
            b.1[j][i] = e.constraints[k];
        }
    }
    Some(RegionPlot {
        title: "Feasible region: piston x orifice diameter (other variables at the optimum)".into(),
        x_label: "Piston diameter [m]".into(),
        y_label: "Orifice diameter [m]".into(),
        x: xs,
        y: ys,
        feasible,
        boundaries,
        marker: Some((
            optimum.x[ix],
            optimum.x[iy],
            format!("optimum ({})", optimum.solver),
        )),
    })
}

/// Write `optimum.json` and `history.csv`; with `plots`, the history plots and the
/// feasible-region slice `region.{png,svg}` when given (see [`region_slice`]).
pub fn write_outputs(
    report: &Optimum,
    region: Option<&RegionPlot>,
    out: &Path,
    plots: bool,
) -> Result<()> {
    ensure_dir(out)?;
    write_json_atomic(&out.join("optimum.json"), report)?;
    let runs: Vec<&OptimResult> = report.sqp.iter().chain(report.swarm.iter()).collect();
    history_table(&report.optimum.variables, &runs)?.write_atomic(&out.join("history.csv"))?;
    if !plots {
        return Ok(());
    }
    let series = |pick: &dyn Fn(&IterRecord) -> f64| -> Vec<Series> {
        runs.iter()
            .map(|r| {
                Series::line(
                    r.solver.name(),
                    r.history.iter().map(|h| h.iteration as f64).collect(),
                    r.history.iter().map(pick).collect(),
                )
            })
            .collect()
    };
    line_plot(
        &out.join("history_objective"),
        &LinePlot {
            title: "Optimisation history: objective".into(),
            x_label: "Iteration".into(),
            y_label: report.objective.clone(),
            series: series(&|h| h.objective),
            log_x: false,
            y_from_zero: false,
        },
    )?;
    line_plot(
        &out.join("history_constraint"),
        &LinePlot {
            title: "Optimisation history: worst scaled constraint g (<= 0 feasible)".into(),
            x_label: "Iteration".into(),
            y_label: "Worst scaled constraint g [-]".into(),
            series: series(&|h| h.worst_constraint),
            log_x: false,
            y_from_zero: false,
        },
    )?;
    if let Some(region) = region {
        region_plot(&out.join("region"), region)?;
    }
    Ok(())
}

/// `history.csv`: one row per solver iteration.
fn history_table(variables: &[DesignVariable], runs: &[&OptimResult]) -> Result<CsvTable> {
    let mut header = vec!["solver".to_string(), "iteration".to_string()];
    header.extend(variables.iter().map(|v| v.name().to_string()));
    header.extend(["objective", "worst_constraint", "evaluations"].map(String::from));
    let mut table = CsvTable::new(header);
    for r in runs {
        for h in &r.history {
            let mut f = vec![r.solver.name().to_string(), h.iteration.to_string()];
            f.extend(h.x.iter().map(|v| format!("{v:.9e}")));
            f.push(format!("{:.9e}", h.objective));
            f.push(format!("{:.6e}", h.worst_constraint));
            f.push(h.evaluations.to_string());
            table.push_record(f)?;
        }
    }
    Ok(table)
}

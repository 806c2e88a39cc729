//! Driving the solvers, the out-of-sample check and the output files of `wavepump optimise`.

use super::problem::{DesignModel, DesignProblem, PumpDesignProblem};
use super::result::{constraint_reports, ConstraintReport, OptimResult};
use super::{global, sqp, Progress};
use crate::error::{Error, Result};
use crate::report::output::{ensure_dir, write_json_atomic, CsvTable};
use crate::report::plot::{line_plot, region_plot, LinePlot, RegionPlot, Series};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Which solver(s) to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverChoice {
    Sqp,
    Swarm,
    /// Swarm, then SQP from the start (and from the swarm's best if that fails or is worse).
    Both,
}

/// The optimum re-simulated with fresh seeds and more realisations.
#[derive(Debug, Clone, Serialize)]
pub struct OutOfSample {
    pub seed_offset: u64,
    pub realisation_factor: usize,
    pub objective: f64,
    pub constraints: Vec<ConstraintReport>,
    /// Constraints violated out of sample (beyond the feasibility tolerance).
    pub violated: Vec<String>,
}

/// Solver comparison.
#[derive(Debug, Clone, Serialize)]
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

/// Everything `optimum.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct OptimiseReport {
    pub objective: String,
    pub optimum: OptimResult,
    pub sqp: Option<OptimResult>,
    pub swarm: Option<OptimResult>,
    pub comparison: Option<Comparison>,
    /// `None` for a deterministic model.
    pub out_of_sample: Option<OutOfSample>,
    /// Measured design evaluations per second over the whole run.
    pub designs_per_second: f64,
    pub total_time_s: f64,
}

/// Run the chosen solver(s) and the out-of-sample check.
pub fn optimise<M: DesignModel>(
    problem: &PumpDesignProblem<M>,
    choice: SolverChoice,
    progress: Progress<'_>,
) -> Result<OptimiseReport> {
    let t0 = Instant::now();
    let s = &problem.spec.solver;
    let sqp_opts = sqp::SqpOptions {
        max_iterations: s.max_iterations,
        central_differences: s.central_differences,
        fd_step: s.fd_step,
        tolerance: s.tolerance,
        ..Default::default()
    };
    let swarm_opts = global::SwarmOptions {
        particles: s.particles,
        iterations: s.swarm_iterations,
        seed: s.seed,
        polish_iterations: s.polish_iterations,
    };
    let mut swarm = None;
    let mut sqp_res = None;
    if matches!(choice, SolverChoice::Swarm | SolverChoice::Both) {
        swarm = Some(global::solve(problem, &swarm_opts, progress)?);
    }
    if matches!(choice, SolverChoice::Sqp | SolverChoice::Both) {
        let first = sqp::solve(problem, None, &sqp_opts, progress);
        sqp_res = match (&first, &swarm) {
            (Ok(r), Some(g)) if r.objective > g.objective + 1e-3 * g.objective.abs() => {
                // The swarm found better: polish its design with the SQP.
                let second = sqp::solve(problem, Some(&g.x), &sqp_opts, progress)?;
                let mut r = second;
                r.wall_time_s += first.as_ref().map_or(0.0, |f| f.wall_time_s);
                Some(r)
            }
            (Ok(_), _) => Some(first?),
            (Err(_), Some(g)) => Some(sqp::solve(problem, Some(&g.x), &sqp_opts, progress)?),
            (Err(_), None) => return Err(first.unwrap_err()),
        };
    }
    let optimum = sqp_res
        .clone()
        .or_else(|| swarm.clone())
        .ok_or_else(|| Error::model("optimise", "no solver ran"))?;
    let comparison = match (&sqp_res, &swarm) {
        (Some(a), Some(b)) => {
            let (lo, hi) = problem.bounds();
            Some(Comparison {
                sqp_objective: a.objective,
                swarm_objective: b.objective,
                objective_relative_difference: (a.objective - b.objective).abs()
                    / b.objective.abs().max(1e-300),
                design_max_relative_difference: (0..a.x.len())
                    .map(|i| (a.x[i] - b.x[i]).abs() / (hi[i] - lo[i]))
                    .fold(0.0, f64::max),
                sqp_time_s: a.wall_time_s,
                swarm_time_s: b.wall_time_s,
            })
        }
        _ => None,
    };
    let out_of_sample = problem
        .model
        .fresh(
            problem.spec.check_seed_offset,
            problem.spec.check_realisation_factor,
        )
        .map(|m| {
            let ev = problem.evaluate_on(m.as_ref(), &optimum.x);
            let info = problem.constraint_info();
            let constraints = constraint_reports(&info, &ev, None, 1.0);
            let violated = constraints
                .iter()
                .filter(|c| c.g > super::result::FEAS_TOL)
                .map(|c| c.name.clone())
                .collect();
            OutOfSample {
                seed_offset: problem.spec.check_seed_offset,
                realisation_factor: problem.spec.check_realisation_factor,
                objective: ev.objective,
                constraints,
                violated,
            }
        });
    let evals =
        sqp_res.as_ref().map_or(0, |r| r.evaluations) + swarm.as_ref().map_or(0, |r| r.evaluations);
    let solve_time = sqp_res.as_ref().map_or(0.0, |r| r.wall_time_s)
        + swarm.as_ref().map_or(0.0, |r| r.wall_time_s);
    Ok(OptimiseReport {
        objective: problem.objective_name(),
        optimum,
        sqp: sqp_res,
        swarm,
        comparison,
        out_of_sample,
        designs_per_second: evals as f64 / solve_time.max(1e-9),
        total_time_s: t0.elapsed().as_secs_f64(),
    })
}

/// Write `optimum.json`, `history.csv`, the history plots and (when piston and orifice
/// diameters are both variables) the feasible-region slice `region.{png,svg}` on an
/// `n_grid` x `n_grid` grid.
pub fn write_outputs<M: DesignModel>(
    report: &OptimiseReport,
    problem: &PumpDesignProblem<M>,
    out: &Path,
    plots: bool,
    n_grid: usize,
) -> anyhow::Result<()> {
    ensure_dir(out)?;
    write_json_atomic(&out.join("optimum.json"), report)?;
    let names = problem.variable_names();
    let mut header = vec!["solver".to_string(), "iteration".to_string()];
    header.extend(names.iter().cloned());
    header.extend(["objective", "worst_constraint", "evaluations"].map(String::from));
    let mut table = CsvTable::new(header);
    let runs: Vec<&OptimResult> = report.sqp.iter().chain(report.swarm.iter()).collect();
    for r in &runs {
        for h in &r.history {
            let mut f = vec![r.solver.clone(), h.iteration.to_string()];
            f.extend(h.x.iter().map(|v| format!("{v:.9e}")));
            f.push(format!("{:.9e}", h.objective));
            f.push(format!("{:.6e}", h.worst_constraint));
            f.push(h.evaluations.to_string());
            table.push_record(f)?;
        }
    }
    table.write_atomic(&out.join("history.csv"))?;
    if !plots {
        return Ok(());
    }
    let series = |pick: &dyn Fn(&super::result::IterRecord) -> f64| -> Vec<Series> {
        runs.iter()
            .map(|r| {
                Series::line(
                    r.solver.clone(),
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
            x_label: "iteration".into(),
            y_label: report.objective.clone(),
            series: series(&|h| h.objective),
            log_x: false,
        },
    )?;
    line_plot(
        &out.join("history_constraint"),
        &LinePlot {
            title: "Optimisation history: worst scaled constraint g (<= 0 feasible)".into(),
            x_label: "iteration".into(),
            y_label: "max g".into(),
            series: series(&|h| h.worst_constraint),
            log_x: false,
        },
    )?;
    let ix = names.iter().position(|n| n == "piston_diameter_m");
    let iy = names.iter().position(|n| n == "orifice_diameter_m");
    if let (Some(ix), Some(iy)) = (ix, iy) {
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
                let mut x = report.optimum.x.clone();
                x[ix] = xs[i];
                x[iy] = ys[j];
                problem.evaluate(&x)
            })
            .collect();
        let info = problem.constraint_info();
        let mut feasible = vec![vec![false; n]; n];
        let mut bounds: Vec<(String, Vec<Vec<f64>>)> = info
            .iter()
            .map(|c| (c.name.clone(), vec![vec![0.0; n]; n]))
            .collect();
        for (&(i, j), e) in pts.iter().zip(&evals) {
            feasible[j][i] = e.worst() <= super::result::FEAS_TOL;
            for (k, b) in bounds.iter_mut().enumerate() {
                b.1[j][i] = e.constraints[k];
            }
        }
        region_plot(
            &out.join("region"),
            &RegionPlot {
                title:
                    "Feasible region: piston x orifice diameter (other variables at the optimum)"
                        .into(),
                x_label: "piston diameter [m]".into(),
                y_label: "orifice diameter [m]".into(),
                x: xs,
                y: ys,
                feasible,
                boundaries: bounds,
                marker: Some((
                    report.optimum.x[ix],
                    report.optimum.x[iy],
                    format!("optimum ({})", report.optimum.solver),
                )),
            },
        )?;
    }
    Ok(())
}

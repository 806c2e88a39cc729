//! `wavepump optimise STUDY.toml [--out DIR] [--solver sqp|swarm|both]`.

use anyhow::Context;
use clap::{Args, ValueEnum};
use std::path::PathBuf;
use std::time::Instant;
use wavepump::error::Error;
use wavepump::optimise::montecarlo::MonteCarloModel;
use wavepump::optimise::{
    optimise, region_slice, write_outputs, write_report_page, DesignModel, DesignProblem, Optimum,
    ProblemSpec, PumpDesignProblem, RecordFigures, RecordModel, SolverChoice, TableModel,
};
use wavepump::report::OutputFolder;
use wavepump::study::{load_study, Study};

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum SolverArg {
    Sqp,
    Swarm,
    Both,
}

/// Optimise the pump geometry of a study file's `[optimise]` table over its Monte Carlo.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump optimise studies/optimise-lords-cove.toml
  wavepump optimise studies/optimise-lords-cove.toml --solver sqp --out /tmp/opt
  wavepump optimise studies/optimise-records-ndbc.toml --solver swarm   on a record study:
                                         availability and shore-tank constraints or objective

Writes DIR/optimum.json (optimum, objective, each constraint's value/limit/margin/active flag/
multiplier, solver comparison, out-of-sample check), DIR/history.csv, DIR/history_objective.*,
DIR/history_constraint.* and DIR/region.* (piston x orifice slice). DIR defaults to
out/<study name>-optimise. Format: docs/optimise.md.")]
pub struct OptimiseArgs {
    /// The study file with an [optimise] table (see docs/optimise.md).
    pub study: PathBuf,
    /// Output directory (default: out/<study name>-optimise).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Solver: sqp (from the start), swarm (particle swarm + Nelder-Mead), or both.
    #[arg(long, value_enum, default_value = "both")]
    pub solver: SolverArg,
    /// Points per axis of the feasible-region slice.
    #[arg(long, default_value_t = 12)]
    pub grid: usize,
    /// Skip the plots (and the region grid).
    #[arg(long)]
    pub no_plots: bool,
}

pub fn run(args: OptimiseArgs) -> anyhow::Result<()> {
    let t0 = Instant::now();
    let max_grid = wavepump::config::limits::MAX_GRID;
    if !(3..=max_grid).contains(&args.grid) {
        anyhow::bail!(
            "--grid must lie in [3, {max_grid}] points per axis, got {}",
            args.grid
        );
    }
    let study = load_study(&args.study)?;
    let out = wavepump::report::output::out_or_default(
        args.out.clone(),
        &args.study,
        &study.name,
        format!("{}-optimise", study.name),
    )?;
    let folder = wavepump::report::OutputFolder::begin_for(&out, &study.input_files())?;
    // Checked with the study file (docs/optimise.md); a refusal is reported here.
    let spec = match &study.optimise {
        None => {
            return Err(
                Error::invalid(&args.study, "optimise", "the file has no [optimise] table").into(),
            )
        }
        Some(checked) => checked.clone()?,
    };
    if study.sea_states.records.is_some() {
        run_records(&args, &study, spec, (&out, folder), t0)
    } else {
        let model = MonteCarloModel::new(&study, 0, 1)
            .with_context(|| format!("{}: building the excitation", args.study.display()))?;
        let per_design = model.simulations_per_design();
        let problem = PumpDesignProblem::new(spec, model);
        solve(&args, &study, problem, per_design, (&out, folder), t0)
    }
}

/// A record study: the table model (`[optimise] evaluation = "table"`, or `auto` on a long
/// record, [`ProblemSpec::uses_table`]) or the exact one, with the pilot for the flow noise
/// of a `confidence`.
fn run_records(
    args: &OptimiseArgs,
    study: &Study,
    spec: ProblemSpec,
    out: (&std::path::Path, OutputFolder),
    t0: Instant,
) -> anyhow::Result<()> {
    let file = args.study.display();
    let pilot = || format!("{file}: the pilot run for the flow noise");
    let records = study
        .sea_states
        .records
        .as_ref()
        .map_or(0, |s| s.records.len());
    let record_simulations = records as u64 * u64::from(study.settings.realisations);
    if spec.uses_table(record_simulations) {
        let model =
            TableModel::new(study).with_context(|| format!("{file}: building the table"))?;
        print_table_check(model.table_check());
        let per_design = model.simulations_per_design() as usize;
        let problem = PumpDesignProblem::new(spec, model).with_flow_noise();
        return solve(
            args,
            study,
            problem.with_context(pilot)?,
            per_design,
            out,
            t0,
        );
    }
    let model =
        RecordModel::new(study, 0, 1).with_context(|| format!("{file}: checking the records"))?;
    let per_design = model.simulations_per_design();
    let problem = PumpDesignProblem::new(spec, model).with_flow_noise();
    solve(
        args,
        study,
        problem.with_context(pilot)?,
        per_design,
        out,
        t0,
    )
}

/// Run the solvers on `model`, write the outputs and print the summary.
fn solve<M: DesignModel>(
    args: &OptimiseArgs,
    study: &Study,
    problem: PumpDesignProblem<M>,
    per_design: usize,
    (out, folder): (&std::path::Path, OutputFolder),
    t0: Instant,
) -> anyhow::Result<()> {
    eprintln!(
        "optimise {}: {} variables, {} simulations per design, set up in {:.2} s",
        study.name,
        problem.spec.variables.len(),
        per_design,
        t0.elapsed().as_secs_f64()
    );
    let names = problem.variables();
    let choice = match args.solver {
        SolverArg::Sqp => SolverChoice::Sqp,
        SolverArg::Swarm => SolverChoice::Swarm,
        SolverArg::Both => SolverChoice::Both,
    };
    let progress = |solver: &str, r: &wavepump::optimise::IterRecord| {
        let x: Vec<String> = names
            .iter()
            .zip(&r.x)
            .map(|(n, v)| format!("{n}={v:.5}"))
            .collect();
        eprintln!(
            "[{solver}] iter {:>3}  {}  objective {:.6e}  worst g {:+.3e}  ({} evaluations)",
            r.iteration,
            x.join(" "),
            r.objective,
            r.worst_constraint,
            r.evaluations
        );
    };
    let report = optimise(&problem, choice, &progress)?;
    let region = if args.no_plots {
        None
    } else {
        region_slice(&problem, &report.optimum, args.grid)
    };
    write_outputs(&report, region.as_ref(), folder.path(), !args.no_plots)?;
    write_report_page(
        &report,
        study,
        folder.path(),
        !args.no_plots,
        region.is_some(),
    )?;
    folder.commit()?;
    print_summary(&report);
    println!(
        "  {:.1} designs/s, total {:.1} s; outputs in {}",
        report.designs_per_second,
        t0.elapsed().as_secs_f64(),
        out.display()
    );
    check_passed(&report, out)
}

/// The run fails (after writing its outputs) when the optimum fails its out-of-sample check:
/// a violated constraint or a run that fails its physical checks on the fresh waves.
fn check_passed(report: &Optimum, out: &std::path::Path) -> anyhow::Result<()> {
    let Some(oos) = report.out_of_sample.as_ref().filter(|o| !o.passed()) else {
        return Ok(());
    };
    let names: Vec<&str> = oos.violated.iter().map(|k| k.name()).collect();
    anyhow::bail!(
        "the optimum fails its out-of-sample check (seed + {}, {} x realisations): violated [{}]{}; \
         see out_of_sample in {} (a `confidence` on the record constraints, more realisations or \
         longer records: docs/optimise.md)",
        oos.seed_offset,
        oos.realisation_factor,
        names.join(", "),
        oos.physics_violation
            .as_ref()
            .map_or(String::new(), |v| format!("; a run fails its physical checks: {v}")),
        out.join("optimum.json").display()
    )
}

/// The table's check at the study's pump (table mode): how well it reproduces exact mode.
fn print_table_check(c: &wavepump::study::table::TableCheck) {
    eprintln!(
        "table: {} nodes, {} records checked exactly, flow error p50 / p95 / max {:.2} / {:.2} / {:.2} %; {}",
        c.nodes,
        c.records_checked,
        100.0 * c.flow_error.p50,
        100.0 * c.flow_error.p95,
        100.0 * c.flow_error.max,
        if c.passed {
            "passed".to_string()
        } else {
            format!("FLAGGED: {}", c.flags.join("; "))
        }
    );
}

/// The record figures of a design: availability and the tank.
fn print_record_figures(indent: &str, r: &RecordFigures) {
    let t = &r.tank;
    let v = &t.volume_needed_m3;
    println!(
        "{indent}availability (flow >= {:.3} L/s) {:.2} %; tank {:.1} m3 at {:.3} L/s: demand met {:.2} %; volume needed for 95 / 99 / 100 %: {:.2} / {:.2} / {:.2} m3",
        1e3 * r.required_min_flow_m3_s,
        100.0 * r.availability,
        t.volume_m3,
        1e3 * t.demand_m3_s,
        100.0 * t.demand_met_share,
        v.p95,
        v.p99,
        v.p100
    );
}

/// The terminal summary: the optimum, each constraint's margin, the solver comparison and
/// the out-of-sample check.
fn print_summary(report: &Optimum) {
    let o = &report.optimum;
    println!("optimum ({}): {}", o.solver, report.objective);
    for (n, v) in o.variables.iter().zip(&o.x) {
        println!("  {n} = {v:.6}");
    }
    println!("  objective = {:.6e}", o.objective);
    for t in &report.cost {
        println!(
            "  cost of {:<13} {:.6e} m3 x {:.4e} per m3 = {:.6e} ({:.1} %)",
            t.name,
            t.quantity_m3,
            t.multiplier_per_m3,
            t.cost,
            100.0 * t.share
        );
    }
    if o.physics_checks_passed {
        println!(
            "  physical checks (energy balance, stroke, delivered <= swept): passed in every run"
        );
    }
    print_constraints(&o.constraints);
    if let Some(n) = &report.flow_noise {
        println!(
            "  flow noise: {:.2} % per realisation (pooled over {} records, {} degrees of freedom)",
            100.0 * n.relative_sd,
            n.records_pooled,
            n.degrees_of_freedom
        );
    }
    if let Some(r) = &report.records {
        print_record_figures("  ", r);
    }
    if let Some(c) = &report.comparison {
        println!(
            "  sqp {:.6e} ({:.2} s) vs swarm {:.6e} ({:.2} s): objective differs by {:.3} %",
            c.sqp_objective,
            c.sqp_time_s,
            c.swarm_objective,
            c.swarm_time_s,
            100.0 * c.objective_relative_difference
        );
    }
    if let Some(oos) = &report.out_of_sample {
        print_out_of_sample(oos);
    }
}

/// "name value V >= L" of a constraint report.
fn value_against_limit(c: &wavepump::optimise::ConstraintReport) -> String {
    format!(
        "{:<18} value {:.5e} {} {:.5e}",
        c.kind.name(),
        c.value,
        c.sense.symbol(),
        c.limit
    )
}

/// Each constraint at the optimum: value, limit, margin, activity, and with an allowance the
/// statistic, its standard error and the bound held.
fn print_constraints(constraints: &[wavepump::optimise::ConstraintReport]) {
    for c in constraints {
        println!(
            "  {} {}  margin {:+.4e}{}{}",
            value_against_limit(c),
            c.unit,
            c.margin,
            if c.active { "  ACTIVE" } else { "" },
            c.objective_per_unit_limit
                .map_or(String::new(), |s| format!("  d(obj)/d(limit) {s:.4e}"))
        );
        if let Some(u) = &c.uncertainty {
            println!(
                "  {:<18} statistic {:.5e}, standard error {}, bound held {:.5e}",
                "",
                u.statistic,
                u.standard_error
                    .map_or("-".into(), |se| format!("{se:.3e}")),
                u.bound
            );
        }
    }
}

/// The out-of-sample check: each constraint's value and pass/fail, the record check.
fn print_out_of_sample(oos: &wavepump::optimise::run::OutOfSample) {
    println!(
        "  out of sample (seed +{}, {}x realisations): objective {:.6e}",
        oos.seed_offset, oos.realisation_factor, oos.objective
    );
    for c in &oos.constraints {
        println!(
            "    {}  margin {:+.4e} {}{}  {}",
            value_against_limit(c),
            c.margin,
            c.unit,
            c.uncertainty
                .and_then(|u| u.standard_error)
                .map_or(String::new(), |se| format!("  (standard error {se:.3e})")),
            if oos.violated.contains(&c.kind) {
                "FAIL"
            } else {
                "pass"
            }
        );
    }
    if let Some(rc) = &oos.records_check {
        println!(
            "    verified on all {} records x {} realisations: {}",
            rc.records_checked,
            rc.realisations_per_record,
            if rc.passed { "passed" } else { "FAILED" }
        );
    }
    if let Some(r) = &oos.records {
        print_record_figures("    ", r);
    }
    if let Some(v) = &oos.physics_violation {
        println!("  WARNING: out of sample, a run fails its physical checks: {v}");
    }
    if !oos.violated.is_empty() {
        let names: Vec<&str> = oos.violated.iter().map(|k| k.name()).collect();
        println!("  WARNING: violated out of sample: {}", names.join(", "));
    }
}

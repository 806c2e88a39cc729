//! Design optimisation (`wavepump optimise`): the `[optimise]` table, the design problem over
//! the Monte Carlo study, a record study's records (or a closed-form model), an SQP with clarabel QP subproblems, a
//! particle swarm as global start and check, the out-of-sample check, and the reports.
//!
//! See `docs/optimise.md`.

pub mod analytic;
pub mod global;
pub mod montecarlo;
mod page;
pub mod problem;
pub mod records;
pub mod result;
pub mod run;
pub mod sqp;

pub use page::write_report_page;
pub use problem::{
    ConstraintInfo, ConstraintKind, CostSection, CostTerm, Design, DesignModel, DesignProblem,
    DesignVariable, Evaluation, FloatShape, ObjectiveKind, OptimiseSection, ProblemSpec,
    PumpDesignProblem, RecordContinuity, RecordFigures, SeaStateMetrics, Sense,
};
pub use records::RecordModel;
pub use result::{ConstraintReport, IterRecord, OptimResult, SolverKind, StopReason};
pub use run::{optimise, region_slice, write_outputs, Optimum, SolverChoice};

/// Progress callback: (solver name, iteration record); called from worker threads too.
pub type Progress<'a> = &'a (dyn Fn(&str, &IterRecord) + Sync);

//! Design optimisation (`wavepump optimise`): the `[optimise]` table ([`spec`], checked with
//! the study file), the constraints as values ([`constraint`]), the design and its statistics
//! ([`design`]), the design problem ([`problem`]) over the Monte Carlo study, a record study's
//! records (or a closed-form model), an SQP with clarabel QP subproblems, a particle swarm as
//! global start and check, the out-of-sample check, and the reports.
//!
//! See `docs/optimise.md`.

pub mod analytic;
pub mod confidence;
pub mod constraint;
pub mod context;
pub mod design;
pub mod global;
pub mod montecarlo;
mod page;
pub mod problem;
pub mod records;
pub mod result;
pub mod run;
pub mod spec;
pub mod sqp;
pub mod table;

pub use confidence::{Allowance, FlowNoise, NodeNoise, Uncertainty};
pub use constraint::{Constraint, ConstraintInfo, ConstraintKind, ConstraintsSection, Sense};
pub use context::StudyContext;
pub use design::{Design, DesignVariable, FloatShape, SeaStateMetrics};
pub use page::write_report_page;
pub use problem::{
    Assessment, Bounds, CostTerm, DesignModel, DesignProblem, Evaluation, PumpDesignProblem,
    RecordContinuity, RecordFigures,
};
pub use records::RecordModel;
pub use result::{ConstraintReport, IterRecord, OptimResult, SolverKind, StopReason};
pub use run::{optimise, region_slice, write_outputs, Optimum, SolverChoice};
pub use spec::{
    CheckedOptimise, CostSection, DesignEvaluation, ObjectiveKind, OptimiseSection, ProblemSpec,
};
pub use table::TableModel;

/// Progress callback: (solver name, iteration record); called from worker threads too.
pub type Progress<'a> = &'a (dyn Fn(&str, &IterRecord) + Sync);

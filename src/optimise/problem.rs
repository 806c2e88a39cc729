//! The design problem: a [`ProblemSpec`] on a [`DesignModel`]. A design is a vector x of
//! decision variables (pump geometry) within bounds. Its evaluation is an objective
//! (minimised; `maximise_annual_flow` is minimised as its negative) and a list of scaled
//! constraint values g_i(x) <= 0. Physical statistics come from a [`DesignModel`] (the Monte
//! Carlo study, a record study, or the closed-form sinusoid of [`super::analytic`]), so the
//! percentiles, the sea-state weighting and the scaling are shared by every model.

use super::confidence::{replicated, FlowNoise, NodeNoise, Uncertainty, REPLICATES};
use super::constraint::{Basis, Constraint, ConstraintInfo, DesignFigures};
use super::design::{mean, swept_volume_m3, Design, DesignVariable, FloatShape, SeaStateMetrics};
use super::spec::{ObjectiveKind, ProblemSpec};
use crate::pump::PumpParams;
use crate::study::config::TankSettings;
use crate::study::continuity::{
    availability, sequent_peak, soft_availability, tank, tank_run, volume_for_share, TankSummary,
};
use crate::study::montecarlo::percentile;
use serde::{Deserialize, Serialize};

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
    /// [`DesignModel::design_metrics`] with the model's own Monte Carlo error common to its
    /// records (a table's nodes, [`NodeNoise`]), which a constraint's standard error then
    /// holds too. The default: records independent, none.
    fn design_metrics_with_noise(
        &self,
        design: &Design,
    ) -> (Vec<SeaStateMetrics>, Option<NodeNoise>) {
        (self.design_metrics(design), None)
    }
    /// The same model with fresh random numbers (seed offset) and `factor` x the realisations,
    /// for the out-of-sample check; `None` if the model is deterministic.
    fn fresh(&self, seed_offset: u64, factor: usize) -> Option<Box<dyn DesignModel>>;
    /// For a model over a record study's records (each [`SeaStateMetrics`] one record, its
    /// weight the duration weight in s): the required flow and the tank.
    fn records(&self) -> Option<RecordContinuity> {
        None
    }
    /// The noise of a record's flow for the constraints with a stated confidence, estimated
    /// once (a pilot run, [`super::RecordModel::with_flow_noise`]); `None`: pooled from each
    /// design's own realisations (two or more per record), or none.
    fn flow_noise(&self) -> Option<FlowNoise> {
        None
    }
    /// The same model with fresh random numbers, as [`DesignModel::fresh`], with the error
    /// that kept it from being built (a record whose fresh realisations cannot be drawn).
    fn fresh_checked(
        &self,
        seed_offset: u64,
        factor: usize,
    ) -> crate::error::Result<Option<Box<dyn DesignModel>>> {
        Ok(self.fresh(seed_offset, factor))
    }
}

/// A model whose flow noise a pilot run estimates (the record and table models).
pub trait FlowNoisePilot: Sized {
    /// The model with the flow noise estimated at `design`.
    fn piloted(self, design: &Design) -> crate::error::Result<Self>;
}

impl<M: DesignModel + FlowNoisePilot> PumpDesignProblem<M> {
    /// The problem with its model's flow noise estimated at the start design when a
    /// constraint has an allowance (`confidence` or `margin`); unchanged otherwise.
    pub fn with_flow_noise(self) -> crate::error::Result<Self> {
        if !self
            .spec
            .constraints
            .iter()
            .any(|c| c.allowance().is_some())
        {
            return Ok(self);
        }
        let start = self.design_of(&self.start());
        let PumpDesignProblem { spec, model } = self;
        Ok(PumpDesignProblem::new(spec, model.piloted(&start)?))
    }
}

/// A built model as the boxed fresh model of [`DesignModel::fresh_checked`].
pub(crate) fn boxed<M: DesignModel + 'static>(
    model: crate::error::Result<M>,
) -> crate::error::Result<Option<Box<dyn DesignModel>>> {
    Ok(Some(Box::new(model?)))
}

/// Whether [`PumpDesignProblem::assess_with`] holds a constraint's bound (its statistic set
/// back by its allowance, [`super::confidence`]) or its plain statistic to the limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bounds {
    /// The solvers' view: `statistic - allowance >= limit` (`+` for `<=`).
    Applied,
    /// The out-of-sample check's: the statistic itself against the limit.
    Plain,
}

/// Result of one design evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Evaluation {
    /// Objective in its physical unit (minimised; the negative flow for `maximise_annual_flow`).
    pub objective: f64,
    /// Scaled g_i(x) <= 0.
    pub constraints: Vec<f64>,
    /// The value held to each constraint's limit (compare with [`ConstraintInfo::limit`]):
    /// its raw statistic, or with [`Bounds::Applied`] and an allowance, the bound.
    pub values: Vec<f64>,
    /// Each constraint's statistic, standard error and bound when it has an allowance
    /// (`confidence` or `margin`), in the order of `values`.
    #[serde(skip_serializing_if = "no_uncertainty")]
    pub uncertainty: Vec<Option<Uncertainty>>,
    /// The first run of the design that fails its physical checks (energy balance, stroke,
    /// delivered within swept volume), with its sea state and realisation: such a design is
    /// infeasible whatever its constraints.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub violation: Option<String>,
}

fn no_uncertainty(u: &[Option<Uncertainty>]) -> bool {
    u.iter().all(Option::is_none)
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

/// The design problem of a [`ProblemSpec`] on a [`DesignModel`].
pub struct PumpDesignProblem<M: DesignModel> {
    pub spec: ProblemSpec,
    pub model: M,
}

impl<M: DesignModel> PumpDesignProblem<M> {
    pub fn new(spec: ProblemSpec, model: M) -> Self {
        PumpDesignProblem { spec, model }
    }

    /// The whole design x: pump and float.
    pub fn design_of(&self, x: &[f64]) -> Design {
        let mut d = Design {
            pump: self.model.base_params().clone(),
            float: self.model.base_float(),
        };
        for (v, &xi) in self.spec.variables.iter().zip(x) {
            v.variable.apply(xi, &mut d);
        }
        d
    }

    /// Design x on `model` (the problem's own, or the out-of-sample check's): its evaluation,
    /// a record model's continuity figures and the terms of its cost; the constraints'
    /// bounds applied ([`Bounds::Applied`]).
    pub fn assess_on(&self, model: &dyn DesignModel, x: &[f64]) -> Assessment {
        self.assess_with(model, x, Bounds::Applied)
    }

    /// [`PumpDesignProblem::assess_on`] with the bounds applied or not.
    pub fn assess_with(&self, model: &dyn DesignModel, x: &[f64], bounds: Bounds) -> Assessment {
        let d = self.design_of(x);
        let (metrics, common) = model.design_metrics_with_noise(&d);
        let records = model.records();
        let stats = DesignStats::new(&d, &metrics, records);
        let info = constraint_info(&self.spec, &self.model);
        let noise = self.noise_for(model, &metrics);
        let judged: Vec<(f64, Option<Uncertainty>)> = self
            .spec
            .constraints
            .iter()
            .zip(&info)
            .map(|(c, ci)| judge(c, ci, &stats, (noise.as_ref(), common.as_ref()), bounds))
            .collect();
        let values: Vec<f64> = judged.iter().map(|j| j.0).collect();
        let evaluation = Evaluation {
            objective: stats.objective(&self.spec),
            constraints: info.iter().zip(&values).map(|(ci, v)| ci.g(*v)).collect(),
            values,
            uncertainty: judged.iter().map(|j| j.1).collect(),
            violation: metrics.iter().find_map(|m| m.violation.clone()),
        };
        let cost = if self.spec.objective == ObjectiveKind::MinimiseCost {
            stats.cost_terms(&self.spec)
        } else {
            Vec::new()
        };
        Assessment {
            evaluation,
            records: records.map(|c| RecordFigures::of(&stats.flows, &stats.weights, &c)),
            cost,
            noise,
            runs: (metrics.len(), counts_least(&metrics)),
        }
    }

    /// The flow noise for the allowances on `model`: its own estimate, else pooled from the
    /// design's realisations, else the problem model's (`None` when no constraint has an
    /// allowance, or nothing to estimate it from).
    fn noise_for(&self, model: &dyn DesignModel, metrics: &[SeaStateMetrics]) -> Option<FlowNoise> {
        if !self
            .spec
            .constraints
            .iter()
            .any(|c| c.allowance().is_some())
        {
            return None;
        }
        let q_ref = model.records()?.required_min_flow_m3_s;
        model
            .flow_noise()
            .or_else(|| FlowNoise::pooled(metrics, q_ref))
            .or_else(|| self.model.flow_noise())
    }
}

/// The value of constraint `c` held to its limit, with its statistic, standard error and
/// bound when it has an allowance. Without a noise estimate the SE is unknown: a `confidence`
/// bound is then infinitely far (the design infeasible), a `margin` bound still holds. The
/// SE holds the records' flow `noise` and the model's `common` error (a table's nodes).
fn judge(
    c: &Constraint,
    ci: &ConstraintInfo,
    stats: &DesignStats<'_>,
    (noise, common): (Option<&FlowNoise>, Option<&NodeNoise>),
    bounds: Bounds,
) -> (f64, Option<Uncertainty>) {
    let statistic = c.value(stats);
    let Some(allowance) = c.allowance() else {
        return (statistic, None);
    };
    let counts: Vec<usize> = stats
        .metrics
        .iter()
        .map(|m| m.mean_flow_m3_s.len())
        .collect();
    let replicates = noise.map(|n| {
        let stat = |q: &[f64]| c.value(&stats.with_flows(q));
        replicated(
            &stats.flows,
            &counts,
            (n.relative_sd, common),
            REPLICATES,
            &stat,
        )
    });
    let standard_error = replicates.map(|r| r.1);
    // On a table the records' flows are the nodes' means, less noisy than a record's exact
    // run: the statistic is then the one exact runs would give (the replicates' mean).
    let statistic = match (common, replicates) {
        (Some(_), Some((m, _))) => m,
        _ => statistic,
    };
    let amount = match (allowance, standard_error) {
        (super::Allowance::Margin { margin }, _) => margin,
        (a, Some(se)) => a.amount(se),
        (_, None) => f64::INFINITY,
    };
    let bound = statistic + ci.sense.sign() * amount;
    let u = Uncertainty {
        statistic,
        standard_error,
        allowance,
        bound,
    };
    let value = match bounds {
        Bounds::Applied => bound,
        Bounds::Plain => statistic,
    };
    (value, Some(u))
}

/// What [`PumpDesignProblem::assess_on`] finds of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct Assessment {
    pub evaluation: Evaluation,
    /// A record model's continuity figures (`None` for other models).
    pub records: Option<RecordFigures>,
    /// `minimise_cost`: each term of the cost (empty for the other objectives).
    pub cost: Vec<CostTerm>,
    /// The flow noise the constraints' standard errors were computed with (`None` when no
    /// constraint has an allowance).
    pub noise: Option<FlowNoise>,
    /// Sea states (records) run, and the fewest realisations of any of them.
    pub runs: (usize, usize),
}

/// The fewest realisations of any sea state (0 for none).
fn counts_least(metrics: &[SeaStateMetrics]) -> usize {
    metrics
        .iter()
        .map(|m| m.mean_flow_m3_s.len())
        .min()
        .unwrap_or(0)
}

/// The switched-on constraints of `spec` on `model`, with limits and scales.
fn constraint_info(spec: &ProblemSpec, model: &dyn DesignModel) -> Vec<ConstraintInfo> {
    let basis = Basis {
        vapour_pressure_pa: model.vapour_pressure_pa(),
        base: model.base_params(),
    };
    spec.constraints.iter().map(|c| c.info(&basis)).collect()
}

/// What the constraints and the objective of one design are evaluated from: the design and
/// its statistics per sea state, with the study's percentile and continuity laws.
struct DesignStats<'a> {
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
        design: &'a Design,
        metrics: &'a [SeaStateMetrics],
        records: Option<RecordContinuity>,
    ) -> Self {
        let weights: Vec<f64> = metrics.iter().map(|m| m.weight).collect();
        let weight_sum = weights.iter().sum::<f64>().max(f64::MIN_POSITIVE);
        DesignStats {
            params: &design.pump,
            float: design.float,
            metrics,
            flows: metrics.iter().map(|m| mean(&m.mean_flow_m3_s)).collect(),
            weights,
            weight_sum,
            records,
        }
    }

    /// The same statistics with the per-record flows replaced by `flows` (a bootstrap
    /// replicate, [`super::confidence::standard_error`]).
    fn with_flows(&self, flows: &[f64]) -> DesignStats<'a> {
        DesignStats {
            flows: flows.to_vec(),
            weights: self.weights.clone(),
            ..*self
        }
    }

    /// The record study's continuity settings (the record constraints and objective are
    /// refused by [`ProblemSpec::check_records`] on other models).
    fn record_continuity(&self) -> RecordContinuity {
        self.records.expect(
            "record constraints and objectives need a record model (ProblemSpec::check_records)",
        )
    }

    /// The objective of `spec` in its unit (minimised).
    fn objective(&self, spec: &ProblemSpec) -> f64 {
        match spec.objective {
            ObjectiveKind::MinimiseSweptVolume => swept_volume_m3(self.params),
            ObjectiveKind::MinimisePeakForce => self.worst_peak_force_n(spec.objective_percentile),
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
                self.tank_volume_needed_m3(spec.objective_tank_share)
            }
            ObjectiveKind::MinimiseCost => self.cost_terms(spec).iter().map(|t| t.cost).sum(),
        }
    }

    /// The terms of the cost of `spec`: each weighted volume (a term of weight 0 is left out,
    /// so a scatter study never asks for a tank).
    fn cost_terms(&self, spec: &ProblemSpec) -> Vec<CostTerm> {
        let c = &spec.cost;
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
            self.tank_volume_needed_m3(spec.objective_tank_share)
        });
        let total: f64 = terms.iter().map(|t| t.cost).sum();
        for t in &mut terms {
            t.share = if total > 0.0 { t.cost / total } else { 0.0 };
        }
        terms
    }
}

impl DesignFigures for DesignStats<'_> {
    fn params(&self) -> &PumpParams {
        self.params
    }
    fn float(&self) -> Option<FloatShape> {
        self.float
    }
    fn sea_states(&self) -> &[SeaStateMetrics] {
        self.metrics
    }
    fn flows(&self) -> &[f64] {
        &self.flows
    }
    fn weight_sum(&self) -> f64 {
        self.weight_sum
    }
    fn worst_peak_force_n(&self, p: f64) -> f64 {
        self.metrics
            .iter()
            .map(|m| percentile(&m.peak_rod_force_n, p))
            .fold(f64::NEG_INFINITY, f64::max)
    }
    fn least_chamber_pressure_pa(&self, p: f64, states: Option<&[usize]>) -> f64 {
        self.metrics
            .iter()
            .enumerate()
            .filter(|(i, _)| states.is_none_or(|s| s.contains(i)))
            .map(|(_, m)| percentile(&m.min_abs_chamber_pressure_pa, p))
            .fold(f64::INFINITY, f64::min)
    }
    fn soft_availability(&self, smoothing: f64) -> f64 {
        let q_min = self.record_continuity().required_min_flow_m3_s;
        soft_availability(&self.flows, &self.weights, q_min, smoothing)
    }
    fn tank_demand_met_share(&self) -> f64 {
        let t = self.record_continuity().tank;
        tank_run(&self.flows, &self.weights, t.demand_m3_s, t.volume_m3).0
    }
    fn tank_volume_needed_m3(&self, share: f64) -> f64 {
        let d = self.record_continuity().tank.demand_m3_s;
        if share >= 1.0 {
            sequent_peak(&self.flows, &self.weights, d)
        } else {
            volume_for_share(&self.flows, &self.weights, d, share)
        }
    }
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
        constraint_info(&self.spec, &self.model)
    }
    fn objective_name(&self) -> String {
        self.spec.objective.label().to_string()
    }
    fn evaluate(&self, x: &[f64]) -> Evaluation {
        self.assess_on(&self.model, x).evaluation
    }
}

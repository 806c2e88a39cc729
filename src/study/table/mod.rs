//! Table mode of a record study (`[study] evaluation = "table"`, `docs/study.md`): a
//! certified transfer table per design.
//!
//! * The records' sea-state parameters (Hm0, Te, spectral width epsilon_0) span a tensor
//!   grid ([`grid`]); only the cells holding records are built. A node simulates the
//!   one-peaked parametric spectrum of its parameters ([`family`]) for a fixed set of random
//!   streams (the same for every node and every design: common random numbers), as many of
//!   them as the study's year figures need: their Monte Carlo standard errors (the year's
//!   mean flow, `[table] flow_standard_error`, and its availability,
//!   `availability_standard_error`) bounded from the nodes' influence on them
//!   ([`precision`]).
//! * Each record's mean flow, power, peak rod force and cavitation share are interpolated
//!   multilinearly from its cell's corners; its Hm0, Te, Tp, energy flux and weight are its
//!   own. Records whose width the node family cannot reach, and calms, are simulated exactly
//!   on the same streams.
//! * The check ([`check`]): a stratified random sample of the records (at least
//!   `check_share` and `check_min`, in time order and across the cells) is simulated exactly
//!   on the first of the same streams (from `check_min_realisations` up, until the check's
//!   Monte Carlo noise is resolved, [`noise`]); the grid is refined (the cells of the badly
//!   interpolated check records split along the axis their flow varies most on) until the
//!   p95 of the relative flow error is at most `flow_error_p95`, or a limit is reached and
//!   the result is flagged. A check that does not pass on the pilot streams is judged on as
//!   many streams as its noise needs, every checked record's corners topped up to them.
//!
//! The optimiser's API: [`RecordTable::build`] (grid and streams for the study's design),
//! then [`RecordTable::evaluate`] for another pump and drive on the same fixed grid and
//! streams, [`RecordTable::node_values`] and [`RecordTable::interpolate`] for the pieces,
//! and [`RecordTable::check`] for the certifying check of any design.

mod allocation;
pub(crate) mod check;
pub(crate) mod family;
pub(crate) mod grid;
pub(crate) mod noise;
pub(crate) mod precision;
pub mod shape;

pub use crate::study::table_settings::{Evaluation, ShapeAxis, TableSection, TableSettings};
pub use check::{ErrorQuantiles, TableExact};
pub use precision::FigureErrors;
pub use shape::{NodeBand, ShapeCorrectionMode, ShapeCorrectionReport};

use crate::drive::{Body, Drive};
use crate::error::{Error, Result};
use crate::pump::Pump;
use crate::sea::records::RecordSet;
use crate::sea::{stream_index, Spectrum};
use crate::study::config::Study;
use crate::study::continuity::VolumeNeeded;
use crate::study::records::{FigureSums, Plan, PreparedRecord, RecordMeans, RecordRow, RowHead};
use grid::{key_of, Axis, Grid, NodeKey, Point};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The stream key of the table's realisations (nodes and check records): above every record
/// minute since 1900 (at most 4.26e9 for the last record time, 9998-12-31).
const TABLE_STREAM: u32 = u32::MAX;

/// Stream of the table's realisation `r`.
fn table_stream(r: u32) -> u64 {
    stream_index(TABLE_STREAM, r)
}

/// Share of the family's epsilon_0 range kept clear at each end when records are placed in
/// the table (a node's family range moves slightly with its Te on the frequency grid).
const FAMILY_MARGIN: f64 = 0.01;

/// One record as the table holds it.
#[derive(Debug, Clone, Copy)]
struct TableRecord {
    head: RowHead,
    /// Its point (Hm0, spectral Te / sqrt(Hm0), epsilon_0); `None`: simulated exactly (a calm, or a
    /// width outside the node family).
    x: Option<Point>,
}

/// A node: its point, spectrum and peak period.
#[derive(Debug, Clone)]
struct Node {
    x: Point,
    spectrum: Spectrum,
    tp_s: f64,
}

/// What one design gave at every node, in node order: the pilot's sums and the sums over
/// all of a node's realisations.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeValues {
    pilot: Pilot,
    sums: Vec<FigureSums>,
    /// Every stream of each node, `[node][stream]` (streams 0..N_n): the year figures'
    /// standard errors from all of them ([`precision::variance_nested`]).
    runs: Vec<Vec<FigureSums>>,
}

/// The nodes' sums over the pilot streams, in node order.
#[derive(Debug, Clone, PartialEq, Default)]
struct Pilot {
    /// Per pilot stream (`[stream][node]`): the nodes' covariance and the check's noise.
    streams: Vec<Vec<FigureSums>>,
    /// The check's streams together: what the check compares on.
    check: Vec<FigureSums>,
    /// Every pilot stream: the adaptation's split axes and the allocation's spread.
    all: Vec<FigureSums>,
}

impl Pilot {
    /// Append the nodes of `more` (the nodes after this pilot's).
    fn extend(&mut self, more: Pilot) {
        for (s, m) in self.streams.iter_mut().zip(more.streams) {
            s.extend(m);
        }
        self.check.extend(more.check);
        self.all.extend(more.all);
    }
}

/// The sums of `parts` merged element by element (all of one length).
fn merged(parts: &[Vec<FigureSums>]) -> Vec<FigureSums> {
    let mut out = parts.first().cloned().unwrap_or_default();
    for p in parts.iter().skip(1) {
        for (a, b) in out.iter_mut().zip(p) {
            a.merge(b);
        }
    }
    out
}

/// One round of the adaptation: the grid's size and the check's p95 flow error.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RoundFigures {
    pub cells: usize,
    pub nodes: usize,
    pub flow_error_p95: f64,
}

/// A Monte Carlo standard error of a year figure from the table's node noise: the target and
/// the bound reached (`precision`: no independence of the nodes assumed).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StandardError {
    pub target: f64,
    pub reached: f64,
}

/// Realisations per node: the fewest, the mean and the most.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NodeRealisations {
    pub min: u32,
    pub mean: f64,
    pub max: u32,
}

/// Simulations (realisations of one record length) run, against exact mode's.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Simulations {
    pub nodes: u64,
    pub check: u64,
    /// Records simulated exactly because the table does not hold them.
    pub records_outside_table: u64,
    pub total: u64,
    /// What exact mode runs: records x `[study] realisations`.
    pub exact_mode: u64,
}

/// `table_check` of `summary.json` (`docs/study.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableCheck {
    pub records_checked: usize,
    /// |q_table - q_exact| / max(q_exact, `flow_error_floor_m3_s`) on the checked records.
    pub flow_error: ErrorQuantiles,
    pub flow_error_floor_m3_s: f64,
    pub flow_error_p95_target: f64,
    pub availability: TableExact<f64>,
    /// The tank volume needed for 95 / 99 / 100 % of the demand, on the checked records.
    pub tank_volume_m3: TableExact<VolumeNeeded>,
    /// The p95 target and the standard error both met.
    pub passed: bool,
    /// Why not, one line each (empty when passed).
    pub flags: Vec<String>,
    /// Streams each checked record is compared on: the pilot's first streams the check
    /// took (from `check_min_realisations` until its noise was resolved), or, when the
    /// check on the pilot streams did not pass, the K streams its noise needs (every
    /// checked record's corners realised on them).
    pub check_realisations: u32,
    /// The standard error of the checked records' relative flow errors (their paired
    /// differences stream by stream on the pilot streams, over sqrt(`check_realisations`)):
    /// p50, p95 and the largest.
    pub flow_error_noise: ErrorQuantiles,
    pub shape_axis: ShapeAxis,
    pub cells_built: usize,
    pub nodes: usize,
    pub knots: [usize; 3],
    pub refinements: u32,
    /// The most realisations any node got.
    pub realisations_per_node: u32,
    /// Top-ups after the pilot's allocation, while a year figure's standard error from all
    /// the nodes' streams was above its target (`docs/study.md`, "Cost of table mode").
    pub top_ups: u32,
    pub node_realisations: NodeRealisations,
    /// The year's mean flow (relative).
    pub flow_standard_error: StandardError,
    /// The year's availability (a share).
    pub availability_standard_error: StandardError,
    /// Exact mode's own Monte Carlo error on the same figures (`[study] realisations` per
    /// record), estimated from the nodes' spread.
    pub exact_mode_standard_error: FigureErrors,
    pub records_interpolated: usize,
    pub records_simulated_exactly: usize,
    pub simulations: Simulations,
    /// The grid and error of every round, the first grid first.
    pub rounds: Vec<RoundFigures>,
    /// The node band and the shape correction ([`shape`]).
    pub shape_correction: ShapeCorrectionReport,
}

/// A table mode run of one design: every record's row and the check.
#[derive(Debug, Clone, PartialEq)]
pub struct TableRun {
    pub rows: Vec<RecordRow>,
    pub check: TableCheck,
}

/// A certified transfer table of a record study: the grid, the nodes' spectra and the
/// streams, fixed once built, so that any design is evaluated on them (common random
/// numbers across designs).
pub struct RecordTable {
    settings: TableSettings,
    plan: Plan,
    records: Vec<TableRecord>,
    grid: Grid,
    nodes: Vec<Node>,
    index: BTreeMap<NodeKey, usize>,
    /// Realisations per node, in node order.
    realisations: Vec<u32>,
    /// The pilot streams the check's paired differences use (from `check_min_realisations`
    /// up to `min_realisations`, until the check's noise is resolved: [`noise`]).
    check_streams: u32,
    /// Streams each checked record is compared on: `check_streams`, or the K streams the
    /// judged check's noise needs when the check on the pilot streams did not pass
    /// ([`RecordTable::judged_check`]); [`RecordTable::check`] uses it for every design.
    check_realisations: u32,
    /// The checked records (indices in time order).
    check: Vec<usize>,
    refinements: u32,
    rounds: Vec<RoundFigures>,
    flags: Vec<String>,
    /// Top-ups after the pilot's allocation ([`allocation`]).
    top_ups: u32,
    /// The year figures' standard-error targets: the stated ones, or `exact_error_share` of
    /// exact mode's own error when larger ([`allocation`]), set once from the pilot.
    year_targets: FigureErrors,
    /// The nodes' frequency grid: the records' band ([`family::node_grid`]).
    node_grid: Vec<f64>,
    /// The shape correction fitted on the check ([`shape`]).
    shape: shape::Correction,
}

/// The error of a node or record simulation that fails its physical check.
fn violation(what: &str, r: u32, v: impl std::fmt::Display) -> Error {
    Error::model(
        format!("{what}, realisation {r}"),
        format!("the run fails its physical check: {v}"),
    )
}

/// The energy period of point `x` [s]: its period axis is Te / sqrt(Hm0) (a steepness
/// period: equal values are equally steep seas), so that the corners of a cell stay as steep
/// as the records in it (a grid over Te itself puts a node at the highest Hm0 with the
/// shortest Te, a sea no record comes near and too steep to simulate).
fn te_of(x: &Point) -> f64 {
    x[1] * x[0].sqrt()
}

/// The node of point `x`, named in errors.
fn node_name(x: &Point) -> String {
    format!(
        "table node (Hm0 {:.4} m, Te {:.4} s, epsilon0 {:.4})",
        x[0],
        te_of(x),
        x[2]
    )
}

/// The one per-stream simulator of the table: realisations `reals[j]` of every job j (a
/// spectrum on a body, named by `name`) through `pump` on `plan`'s streams. Per job, one
/// [`FigureSums`] per stream of its range, in stream order (rayon over job x realisation,
/// collected in order, so bit-identical for any thread count); [`total`] merges them.
fn simulate_streams(
    study: &Study,
    plan: &Plan,
    pump: &Pump,
    jobs: &[(&Spectrum, Body)],
    reals: &[std::ops::Range<u32>],
    name: &(dyn Fn(usize) -> String + Sync),
) -> Result<Vec<Vec<FigureSums>>> {
    let work: Vec<(usize, u32)> = reals
        .iter()
        .enumerate()
        .flat_map(|(j, r)| r.clone().map(move |k| (j, k)))
        .collect();
    let out: Vec<Result<_>> = work
        .par_iter()
        .map(|&(j, r)| {
            let (spec, body) = &jobs[j];
            let (st, check) = plan.simulate_on(study, pump, spec, body, table_stream(r))?;
            match check.violation() {
                Some(v) => Err(violation(&name(j), r, v)),
                None => Ok(st),
            }
        })
        .collect();
    let mut runs: Vec<Vec<FigureSums>> =
        reals.iter().map(|r| Vec::with_capacity(r.len())).collect();
    for (&(j, _), st) in work.iter().zip(out) {
        let mut one = FigureSums::default();
        one.add(&st?);
        runs[j].push(one);
    }
    Ok(runs)
}

/// The sums of the streams `runs` together (in stream order).
fn total(runs: &[FigureSums]) -> FigureSums {
    let mut s = FigureSums::default();
    for r in runs {
        s.merge(r);
    }
    s
}

/// The median of `v` (sorted in place).
fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    check::quantile(v, 0.5)
}

/// The records of `set` as the table holds them: their row heads and points (`shape` says
/// whether epsilon_0 is the record's or the records' median).
fn place(
    study: &Study,
    set: &RecordSet,
    plan: &Plan,
    shape: ShapeAxis,
    grid: &[f64],
) -> Result<Vec<TableRecord>> {
    let placed: Vec<Result<(TableRecord, f64)>> = set
        .records
        .par_iter()
        .map(|rec| {
            let ctx = |e: Error| {
                Error::value(
                    crate::study::records::record_context(set, rec),
                    e.to_string(),
                )
                .because(e)
            };
            let prep = plan.prepare(study, rec).map_err(ctx)?;
            let head = plan.head(study, rec, &prep).map_err(ctx)?;
            let m = &prep.metrics;
            let x = (m.m0 > 0.0).then(|| [m.hm0_m, m.te_s / m.hm0_m.sqrt(), m.epsilon0]);
            Ok((TableRecord { head, x }, m.epsilon0))
        })
        .collect();
    let mut records = Vec::with_capacity(placed.len());
    for p in placed {
        records.push(p?.0);
    }
    let pts: Vec<Point> = records.iter().filter_map(|r| r.x).collect();
    if pts.is_empty() {
        return Ok(records);
    }
    // The family's range moves with the peak period on the grid: the range common to the
    // records' shortest and longest Te (a corner beyond it is built at the nearest width
    // the family reaches, `family::node_spectrum`).
    let (a, b) = family::te_span(&pts);
    let (lo_a, hi_a) = family::epsilon0_range(a, grid)?;
    let (lo_b, hi_b) = family::epsilon0_range(b, grid)?;
    let (lo, hi) = (lo_a.max(lo_b), hi_a.min(hi_b));
    let (lo, hi) = (
        lo + FAMILY_MARGIN * (hi - lo),
        hi - FAMILY_MARGIN * (hi - lo),
    );
    let mut eps: Vec<f64> = records.iter().filter_map(|r| r.x.map(|x| x[2])).collect();
    let mid = median(&mut eps).clamp(lo, hi);
    for r in &mut records {
        r.x = match (r.x, shape) {
            (Some([h, t, _]), ShapeAxis::None) => Some([h, t, mid]),
            (Some(x), ShapeAxis::Epsilon0) if (lo..=hi).contains(&x[2]) => Some(x),
            _ => None,
        };
    }
    Ok(records)
}

/// The first grid: `knots` per axis at the quantiles of the `points`.
fn first_grid(points: &[Point], knots: [u32; 3]) -> Grid {
    let axes = std::array::from_fn(|d| {
        let mut v: Vec<f64> = points.iter().map(|x| x[d]).collect();
        if v.is_empty() {
            return Axis { knots: vec![0.0] };
        }
        v.sort_by(f64::total_cmp);
        Axis::quantiles(&v, knots[d] as usize)
    });
    Grid { axes }
}

impl RecordTable {
    /// Build, adapt and check the table of `study`'s own pump and drive (`[table]` of the
    /// study): the table, every record's row and the check.
    pub fn build(study: &Study) -> Result<(RecordTable, TableRun)> {
        let mut t = RecordTable::place_records(study)?;
        let (pump, drive) = (&study.pump, &study.drive);
        t.add_nodes()?;
        // The grid adapts on the pilot realisations, and the check compares on its first
        // streams.
        let mut pilot = t.simulate_pilot(study, pump, drive, 0)?;
        let exact = t.first_check(study, &mut pilot)?;
        while t.adapt_round(&pilot, &exact)? {
            let from = pilot.all.len();
            pilot.extend(t.simulate_pilot(study, pump, drive, from)?);
        }
        t.year_targets = t.year_targets_of(study, &pilot.all);
        let mut values = t.realise(study, pilot)?;
        let exact = t.judged_check(study, &mut values, exact)?;
        t.fit_shape(study, &t.pairs(&values, &exact))?;
        let rows = t.rows_with(study, pump, drive, &values)?;
        let check = t.report(study, &values, &exact);
        Ok((t, TableRun { rows, check }))
    }

    /// The table of `study` before any node is simulated: the records placed, the first
    /// grid, the check sample.
    fn place_records(study: &Study) -> Result<RecordTable> {
        let set = records_of(study)?;
        let first = set.records.first().ok_or_else(|| {
            Error::invalid(
                &study.path,
                "study.sea_states",
                "the record set has no records",
            )
        })?;
        let ts = study.table.clone();
        let plan = Plan::new(study, first, study.settings.seed, ts.min_realisations)?;
        let plan = plan.with_drive(&study.drive);
        let node_grid = family::node_grid(set, ts.node_band);
        let records = place(study, set, &plan, ts.shape, &node_grid)?;
        let points: Vec<Point> = records.iter().filter_map(|r| r.x).collect();
        let grid = first_grid(&points, ts.initial_knots);
        let eligible: Vec<usize> = (0..records.len())
            .filter(|&i| records[i].x.is_some())
            .collect();
        let n = check::check_count(eligible.len(), ts.check_share, ts.check_min as usize);
        let at = |i: usize| records[i].x.map(|x| grid.stencil(&x).cell);
        let check = check::sample(&eligible, n, study.settings.seed, at);
        Ok(RecordTable {
            realisations: Vec::new(),
            check_streams: ts.check_min_realisations,
            check_realisations: ts.check_min_realisations,
            node_grid,
            shape: shape::Correction::default(),
            settings: ts,
            plan,
            records,
            grid,
            nodes: Vec::new(),
            index: BTreeMap::new(),
            check,
            refinements: 0,
            rounds: Vec::new(),
            flags: Vec::new(),
            top_ups: 0,
            year_targets: FigureErrors {
                mean_flow: study.table.flow_standard_error,
                availability: study.table.availability_standard_error,
            },
        })
    }

    /// The points of the records the table holds.
    fn points(&self) -> impl Iterator<Item = &Point> {
        self.records.iter().filter_map(|r| r.x.as_ref())
    }

    /// The nodes the grid needs and the table lacks.
    fn missing_nodes(&self, grid: &Grid) -> Vec<Point> {
        let cells = grid.active_cells(self.points());
        let mut nodes = grid.nodes_of(&cells);
        nodes.retain(|x| !self.index.contains_key(&key_of(x)));
        nodes
    }

    /// Build the spectra of the grid's missing nodes (refused above `table.max_nodes`).
    fn add_nodes(&mut self) -> Result<()> {
        let new = self.missing_nodes(&self.grid);
        let total = self.nodes.len() + new.len();
        if total > self.settings.max_nodes as usize {
            return Err(Error::value(
                "table.max_nodes",
                format!(
                    "the first grid needs {total} nodes, above the limit of {} (fewer table.initial_knots, or a larger table.max_nodes)",
                    self.settings.max_nodes
                ),
            ));
        }
        self.push_nodes(new)
    }

    /// Build and append the nodes of `points`.
    fn push_nodes(&mut self, points: Vec<Point>) -> Result<()> {
        let grid = &self.node_grid;
        let built: Vec<Result<Node>> = points
            .par_iter()
            .map(|x| {
                let (spectrum, tp_s) = family::node_spectrum(x[0], te_of(x), x[2], grid)
                    .map_err(|e| Error::value(node_name(x), e.to_string()).because(e))?;
                Ok(Node {
                    x: *x,
                    spectrum,
                    tp_s,
                })
            })
            .collect();
        for n in built {
            let n = n?;
            self.index.insert(key_of(&n.x), self.nodes.len());
            self.nodes.push(n);
        }
        Ok(())
    }

    /// The pilot of the nodes from index `from` on: each of the `min_realisations` streams
    /// alone.
    fn simulate_pilot(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        from: usize,
    ) -> Result<Pilot> {
        let n0 = self.settings.min_realisations;
        let runs = self.simulate_nodes(
            study,
            pump,
            drive,
            from,
            &vec![0..n0; self.nodes.len() - from],
        )?;
        let streams = (0..n0 as usize)
            .map(|r| runs.iter().map(|node| node[r]).collect())
            .collect();
        Ok(self.pilot_of(streams))
    }

    /// The pilot of per-stream node sums `streams`.
    fn pilot_of(&self, streams: Vec<Vec<FigureSums>>) -> Pilot {
        let c = self.check_streams as usize;
        Pilot {
            check: merged(&streams[..c.min(streams.len())]),
            all: merged(&streams),
            streams,
        }
    }

    /// Realisations `reals[j]` of the nodes from index `from` on (node `from + j`), through
    /// `pump` and `drive`.
    fn simulate_nodes(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        from: usize,
        reals: &[std::ops::Range<u32>],
    ) -> Result<Vec<Vec<FigureSums>>> {
        let plan = self.plan.with_drive(drive);
        let nodes = &self.nodes[from..];
        let jobs: Vec<(&Spectrum, Body)> = nodes
            .iter()
            .map(|n| (&n.spectrum, drive.body(n.tp_s)))
            .collect();
        let name = |j: usize| node_name(&nodes[j].x);
        simulate_streams(study, &plan, pump, &jobs, reals, &name)
    }
}

impl NodeValues {
    /// The mean figures of node `i`.
    pub fn means(&self, i: usize) -> RecordMeans {
        self.sums[i].means()
    }

    /// Each node's mean flow [m^3/s], the sample sd of its realisations' mean flows
    /// [m^3/s] and its realisations.
    pub fn flow_spread(&self) -> Vec<(f64, f64, usize)> {
        self.sums
            .iter()
            .map(|s| (s.means().mean_flow_m3_s, s.flow_sd(), s.n as usize))
            .collect()
    }

    /// Each node's realisations, in node order.
    pub fn realisations(&self) -> Vec<u32> {
        self.sums.iter().map(|s| s.n).collect()
    }

    /// The deviation of each pilot stream's mean flow from the node's pilot mean [m^3/s],
    /// `[stream][node]` (the nodes' stream covariance, [`precision::deviations`]).
    pub fn stream_deviations(&self) -> Vec<Vec<f64>> {
        precision::deviations(&self.pilot.streams, &self.pilot.all)
    }

    /// Nodes held.
    pub fn len(&self) -> usize {
        self.sums.len()
    }

    /// No node.
    pub fn is_empty(&self) -> bool {
        self.sums.is_empty()
    }
}

impl RecordTable {
    /// The records the table holds as the precision sees them: weights and corner nodes.
    fn served(&self) -> Vec<precision::Served> {
        self.records
            .iter()
            .zip(self.record_stencils())
            .filter(|(r, _)| r.x.is_some())
            .map(|(r, corners)| precision::Served {
                weight_s: r.head.duration_weight_s,
                corners,
            })
            .collect()
    }

    /// The duration weight of every record [s].
    fn total_weight_s(&self) -> f64 {
        let w: f64 = self.records.iter().map(|r| r.head.duration_weight_s).sum();
        w.max(f64::MIN_POSITIVE)
    }

    /// The year figures' targets of `study`.
    fn targets(&self, study: &Study) -> precision::Targets {
        precision::Targets {
            mean_flow: self.year_targets.mean_flow,
            availability: self.year_targets.availability,
            q_min: study.settings.required_min_flow_m3_s,
            flow_floor: self.settings.flow_floor_m3_s,
        }
    }

    /// Simulations of the nodes at their realisations.
    fn node_simulations(&self) -> u64 {
        self.realisations.iter().map(|&n| u64::from(n)).sum()
    }

    /// Records the table does not hold.
    fn outside(&self) -> usize {
        self.records.iter().filter(|r| r.x.is_none()).count()
    }

    /// The solver steps of the table at its realisations (the nodes at their allocation,
    /// the check and the records outside), at most
    /// [`crate::config::limits::MAX_STUDY_STEPS`].
    fn check_size(&self, study: &Study) -> Result<()> {
        let s = &study.settings;
        // The judged check may rerun on all the streams of the most realised node.
        let most = self.realisations.iter().copied().max().unwrap_or(0);
        let rerun = u64::from(most.saturating_sub(self.check_realisations));
        let sims = self.simulations(study).total + self.check.len() as u64 * rerun;
        let samples = (s.duration_s / s.dt_s).round() as u64;
        let steps = sims.saturating_mul(samples);
        if steps > crate::config::limits::MAX_STUDY_STEPS {
            return Err(Error::invalid(
                &study.path,
                "table.max_realisations",
                format!(
                    "the table would take {steps} solver steps ({sims} simulations of nodes and records x {samples} samples), above the limit of {}",
                    crate::config::limits::MAX_STUDY_STEPS
                ),
            ));
        }
        Ok(())
    }

    /// The simulations of the table and of exact mode.
    fn simulations(&self, study: &Study) -> Simulations {
        let ts = &self.settings;
        let nodes = self.node_simulations();
        let check = self.check.len() as u64 * u64::from(self.check_realisations);
        let outside = self.outside() as u64 * u64::from(ts.min_realisations);
        Simulations {
            nodes,
            check,
            records_outside_table: outside,
            total: nodes + check + outside,
            exact_mode: self.records.len() as u64 * u64::from(study.settings.realisations),
        }
    }

    /// The prepared spectra of records `idx` for `drive`.
    fn prepare(&self, study: &Study, drive: &Drive, idx: &[usize]) -> Result<Vec<PreparedRecord>> {
        let set = records_of(study)?;
        idx.par_iter()
            .map(|&i| self.plan.prepare_on(study, drive, &set.records[i]))
            .collect::<Vec<Result<_>>>()
            .into_iter()
            .collect()
    }

    /// Records `idx` simulated exactly on the table's streams `reals` through `pump` and
    /// `drive`: per record, one sums per stream.
    fn exact(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        idx: &[usize],
        reals: std::ops::Range<u32>,
    ) -> Result<Vec<Vec<FigureSums>>> {
        let set = records_of(study)?;
        let preps = self.prepare(study, drive, idx)?;
        let plan = self.plan.with_drive(drive);
        let jobs: Vec<(&Spectrum, Body)> = preps
            .iter()
            .map(|p| (&p.spectrum, p.body.clone()))
            .collect();
        let name = |j: usize| crate::study::records::record_context(set, &set.records[idx[j]]);
        simulate_streams(study, &plan, pump, &jobs, &vec![reals; idx.len()], &name)
    }

    /// The interpolated figures of record `i` from the node `values` (`None` for a record
    /// the table does not hold: a calm, or a width outside the node family).
    pub fn interpolate(&self, values: &NodeValues, i: usize) -> Option<RecordMeans> {
        self.interpolate_sums(&values.sums, i)
    }

    /// The multilinear interpolation of record `i`'s figures from its cell's corners in the
    /// nodes' `sums` (`None` for a record the table does not hold): the table's prediction
    /// before the shape correction, which the grid adapts on, the check's per-stream noise is
    /// taken from and the correction is fitted to (`shape.rs` corrects it for a record's row,
    /// `shape::Correction::corrected`, and for the certified check, `held_out_sums`).
    fn interpolate_sums(&self, sums: &[FigureSums], i: usize) -> Option<RecordMeans> {
        self.interpolate_with(i, |n| sums[n].means())
    }

    /// Record `i`'s corners (node index, interpolation weight; empty for a record the
    /// table does not hold).
    fn record_corners(&self, i: usize) -> Vec<(usize, f64)> {
        let Some(x) = self.records.get(i).and_then(|r| r.x) else {
            return Vec::new();
        };
        let st = self.grid.stencil(&x);
        st.corners
            .iter()
            .map(|(p, w)| (self.index[&key_of(p)], *w))
            .collect()
    }

    /// The multilinear interpolation of record `i`'s figures from its corners' figures
    /// `node(n)` (`None` for a record the table does not hold).
    fn interpolate_with(
        &self,
        i: usize,
        node: impl Fn(usize) -> RecordMeans,
    ) -> Option<RecordMeans> {
        let x = self.records.get(i)?.x?;
        let mut m = RecordMeans::default();
        for (p, w) in self.grid.stencil(&x).corners {
            let v = node(self.index[&key_of(&p)]);
            m.mean_flow_m3_s += w * v.mean_flow_m3_s;
            m.mean_power_w += w * v.mean_power_w;
            m.peak_rod_force_n += w * v.peak_rod_force_n;
            m.cavitation_share += w * v.cavitation_share;
        }
        Some(m)
    }

    /// The relative flow errors of the check records from the node `values` against
    /// their `exact` figures.
    fn check_errors(&self, pilot: &[FigureSums], exact: &[RecordMeans]) -> Vec<f64> {
        let floor = self.settings.flow_floor_m3_s;
        self.check
            .iter()
            .zip(exact)
            .map(|(&i, e)| {
                let t = self.interpolate_sums(pilot, i).unwrap_or(*e);
                check::flow_error(t.mean_flow_m3_s, e.mean_flow_m3_s, floor)
            })
            .collect()
    }
}

/// A refinement round that leaves the p95 flow error above this share of the previous
/// round's stops the adaptation (splitting cells no longer reduces the error).
const STALL_SHARE: f64 = 0.9;

/// Cells narrower than this share of their axis's span are not split.
const MIN_CELL_SHARE: f64 = 1e-3;

impl RecordTable {
    /// One round of the adaptation on the node `values`: the check's p95; `true` when the
    /// grid was refined (its new nodes still to simulate), `false` when it passes or a limit
    /// stops it (noted for the flag).
    fn adapt_round(&mut self, pilot: &Pilot, exact: &noise::CheckRun) -> Result<bool> {
        let errs = self.check_errors(&pilot.check, &exact.means());
        let p95 = ErrorQuantiles::of(&errs).p95;
        let cells = self.grid.active_cells(self.points()).len();
        self.rounds.push(RoundFigures {
            cells,
            nodes: self.nodes.len(),
            flow_error_p95: p95,
        });
        let ts = &self.settings;
        if p95 <= ts.flow_error_p95 {
            return Ok(false);
        }
        if let Some(prev) = self.rounds.iter().rev().nth(1).map(|r| r.flow_error_p95) {
            if p95 > STALL_SHARE * prev {
                let why = format!(
                    "refinement stalled: the last round took the p95 from {prev:.4} to {p95:.4} (less than {:.0} % better; the rest is not interpolation error: the node family's shape or Monte Carlo noise)",
                    100.0 * (1.0 - STALL_SHARE)
                );
                self.flags.push(why);
                return Ok(false);
            }
        }
        if self.refinements >= ts.max_refinements {
            let why = format!(
                "table.max_refinements = {} rounds reached",
                ts.max_refinements
            );
            self.flags.push(why);
            return Ok(false);
        }
        let Some(grid) = self.refined_grid(&pilot.all, &errs) else {
            let why =
                "no cell of a badly interpolated check record can be split further".to_string();
            self.flags.push(why);
            return Ok(false);
        };
        let new = self.missing_nodes(&grid);
        if self.nodes.len() + new.len() > ts.max_nodes as usize {
            let why = format!(
                "refining would need {} nodes, above table.max_nodes = {}",
                self.nodes.len() + new.len(),
                ts.max_nodes
            );
            self.flags.push(why);
            return Ok(false);
        }
        self.grid = grid;
        self.push_nodes(new)?;
        self.refinements += 1;
        Ok(true)
    }

    /// The grid with the cell of every check record above the error target split once,
    /// along the axis its flow varies most on (`None`: nothing to split).
    fn refined_grid(&self, pilot: &[FigureSums], errs: &[f64]) -> Option<Grid> {
        let target = self.settings.flow_error_p95;
        let mut splits = BTreeSet::new();
        for (&i, &e) in self.check.iter().zip(errs) {
            let Some(x) = self.records[i].x.filter(|_| e > target) else {
                continue;
            };
            let st = self.grid.stencil(&x);
            if let Some(d) = self.split_axis(pilot, &st) {
                splits.insert((d, self.grid.axes[d].knots[st.cell[d]].to_bits()));
            }
        }
        let mut grid = self.grid.clone();
        let mut any = false;
        for (d, lo) in splits {
            let axis = &mut grid.axes[d];
            let span = axis.knots[axis.knots.len() - 1] - axis.knots[0];
            if let Some(k) = axis.knots.iter().position(|&v| v.to_bits() == lo) {
                any |= axis.split(k, MIN_CELL_SHARE * span);
            }
        }
        any.then_some(grid)
    }

    /// The axis of a cell to split: the one its flow changes most along (relative to its
    /// mean), among the axes where the cell is still wide enough.
    fn split_axis(&self, pilot: &[FigureSums], st: &grid::Stencil) -> Option<usize> {
        let floor = self.settings.flow_floor_m3_s;
        let q = |p: &Point| pilot[self.index[&key_of(p)]].means().mean_flow_m3_s;
        let mean = st.corners.iter().map(|(p, _)| q(p)).sum::<f64>() / st.corners.len() as f64;
        let mut best: Option<(usize, f64)> = None;
        for d in 0..grid::DIMS {
            let kn = &self.grid.axes[d].knots;
            if kn.len() < 2 {
                continue;
            }
            let (a, b) = (kn[st.cell[d]], kn[st.cell[d] + 1]);
            let span = kn[kn.len() - 1] - kn[0];
            if b - a < 2.0 * MIN_CELL_SHARE * span {
                continue;
            }
            let side = |at: f64| {
                let v: Vec<f64> = st
                    .corners
                    .iter()
                    .filter(|(p, _)| p[d] == at)
                    .map(|(p, _)| q(p))
                    .collect();
                v.iter().sum::<f64>() / v.len().max(1) as f64
            };
            let score = (side(b) - side(a)).abs() / mean.max(floor) + 1e-9 * (b - a) / span;
            if best.is_none_or(|(_, s)| score > s) {
                best = Some((d, score));
            }
        }
        best.map(|b| b.0)
    }

    /// Every record's row: interpolated from the node `values`, or simulated exactly on
    /// the table's streams for the records the table does not hold.
    fn rows_with(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
        values: &NodeValues,
    ) -> Result<Vec<RecordRow>> {
        let outside: Vec<usize> = (0..self.records.len())
            .filter(|&i| self.records[i].x.is_none())
            .collect();
        let n0 = self.settings.min_realisations;
        let mut exact = self
            .exact(study, pump, drive, &outside, 0..n0)?
            .into_iter()
            .map(|s| total(&s).means());
        let q_min = study.settings.required_min_flow_m3_s;
        let mut rows = Vec::with_capacity(self.records.len());
        for (i, r) in self.records.iter().enumerate() {
            let m = match self.interpolate(values, i) {
                Some(m) => self.shape.corrected(i, m),
                None => exact.next().unwrap_or_default(),
            };
            rows.push(r.head.row(&m, q_min));
        }
        Ok(rows)
    }
}

impl RecordTable {
    /// `table_check` of a design: its node `values`, its check records' `exact` figures and
    /// every record's `rows`.
    fn report(&self, study: &Study, values: &NodeValues, exact: &noise::CheckRun) -> TableCheck {
        let ts = &self.settings;
        let q_min = study.settings.required_min_flow_m3_s;
        let rows_of = |means: &mut dyn Iterator<Item = (usize, RecordMeans)>| -> Vec<RecordRow> {
            means
                .map(|(i, m)| self.records[i].head.row(&m, q_min))
                .collect()
        };
        let pairs = self.pairs(values, exact);
        let table_rows = rows_of(
            &mut self
                .check
                .iter()
                .zip(&pairs.table)
                .map(|(&i, t)| (i, self.shape.held_out(i, *t))),
        );
        let exact_rows = rows_of(&mut self.check.iter().zip(&pairs.exact).map(|(&i, e)| (i, *e)));
        let tank = (study.tank.demand_m3_s, study.tank.volume_m3);
        let (flow_error, availability, tank_volume_m3) =
            check::compare(&table_rows, &exact_rows, ts.flow_floor_m3_s, q_min, tank);
        let (se, exact_mode_standard_error) = self.figure_errors(study, values);
        let noise = exact.flow_error_noise(self, &values.pilot, pairs.streams.as_deref());
        let flags = self.flags_of(
            (flow_error.p95, &noise, exact.realisations),
            &se,
            q_min > 0.0,
        );
        let outside = self.outside();
        let n = &self.realisations;
        let max = n.iter().copied().max().unwrap_or(0);
        let node_realisations = NodeRealisations {
            min: n.iter().copied().min().unwrap_or(0),
            mean: self.node_simulations() as f64 / n.len().max(1) as f64,
            max,
        };
        TableCheck {
            records_checked: self.check.len(),
            flow_error,
            flow_error_floor_m3_s: ts.flow_floor_m3_s,
            flow_error_p95_target: ts.flow_error_p95,
            availability,
            tank_volume_m3,
            passed: flags.is_empty(),
            flags,
            check_realisations: exact.realisations,
            flow_error_noise: noise,
            shape_axis: ts.shape,
            cells_built: self.grid.active_cells(self.points()).len(),
            nodes: self.nodes.len(),
            knots: std::array::from_fn(|d| self.grid.axes[d].knots.len()),
            refinements: self.refinements,
            realisations_per_node: max,
            top_ups: self.top_ups,
            node_realisations,
            flow_standard_error: StandardError {
                target: self.year_targets.mean_flow,
                reached: se.mean_flow,
            },
            availability_standard_error: StandardError {
                target: self.year_targets.availability,
                reached: se.availability,
            },
            exact_mode_standard_error,
            records_interpolated: self.records.len() - outside,
            records_simulated_exactly: outside,
            simulations: self.simulations(study),
            rounds: self.rounds.clone(),
            shape_correction: self.shape_report(study, &pairs),
        }
    }

    /// Why a check did not pass, one line each: the check's `p95` flow error above its
    /// target, or a year figure's standard error bound `se` above its target at
    /// `max_realisations` (the availability's only when the study requires a flow).
    fn flags_of(
        &self,
        (p95, noise, reals): (f64, &ErrorQuantiles, u32),
        se: &FigureErrors,
        has_availability: bool,
    ) -> Vec<String> {
        let ts = &self.settings;
        let mut flags = Vec::new();
        if p95 > ts.flow_error_p95 {
            let mut why = self.flags.clone();
            why.push(noise::noise_note(noise, p95, reals));
            let why = format!(" ({})", why.join("; "));
            flags.push(format!(
                "p95 flow error {p95:.4} above the target table.flow_error_p95 = {}{why}",
                ts.flow_error_p95
            ));
        }
        let most = self.realisations.iter().copied().max().unwrap_or(0);
        let at_cap = if most >= ts.max_realisations {
            format!("nodes at table.max_realisations = {}", ts.max_realisations)
        } else {
            format!(
                "estimated from all the nodes' streams after {} of at most {} top-ups",
                self.top_ups,
                allocation::MAX_TOP_UPS
            )
        };
        let share = ts.exact_error_share;
        let why = |stated: f64, target: f64| {
            if target > stated {
                format!("table.exact_error_share = {share} of exact mode's own error; ")
            } else {
                String::new()
            }
        };
        let y = &self.year_targets;
        if se.mean_flow > y.mean_flow {
            flags.push(format!(
                "standard error of the year's mean flow up to {:.5}, above its target {:.5} ({}table.flow_standard_error = {}; {at_cap})",
                se.mean_flow, y.mean_flow, why(ts.flow_standard_error, y.mean_flow), ts.flow_standard_error
            ));
        }
        if has_availability && se.availability > y.availability {
            flags.push(format!(
                "standard error of the availability up to {:.5}, above its target {:.5} ({}table.availability_standard_error = {}; {at_cap})",
                se.availability, y.availability, why(ts.availability_standard_error, y.availability), ts.availability_standard_error
            ));
        }
        flags
    }

    /// The node values of another `pump` and `drive` on this table's fixed grid and streams
    /// (common random numbers: the same nodes, spectra and streams as every design).
    pub fn node_values(&self, study: &Study, pump: &Pump, drive: &Drive) -> Result<NodeValues> {
        let pilot = self.simulate_pilot(study, pump, drive, 0)?;
        self.top_up(study, pump, drive, pilot)
    }

    /// Every record's row for `pump` and `drive` on the fixed grid and streams (the records
    /// outside the table simulated exactly on the same streams). With the study's own pump
    /// and drive this gives the rows [`RecordTable::build`] returned.
    pub fn evaluate(&self, study: &Study, pump: &Pump, drive: &Drive) -> Result<Vec<RecordRow>> {
        Ok(self.evaluate_values(study, pump, drive)?.0)
    }

    /// [`RecordTable::evaluate`] with the node values the rows come from.
    pub fn evaluate_values(
        &self,
        study: &Study,
        pump: &Pump,
        drive: &Drive,
    ) -> Result<(Vec<RecordRow>, NodeValues)> {
        let values = self.node_values(study, pump, drive)?;
        let rows = self.rows_with(study, pump, drive, &values)?;
        Ok((rows, values))
    }

    /// Every record's corners on the grid (node index, interpolation weight), in record
    /// order; empty for a record the table does not hold.
    pub fn record_stencils(&self) -> Vec<Vec<(usize, f64)>> {
        (0..self.records.len())
            .map(|i| self.record_corners(i))
            .collect()
    }

    /// [`RecordTable::evaluate`] with the certifying check of that design (its check
    /// records simulated exactly on the same streams; the grid is not refined).
    pub fn check(&self, study: &Study, pump: &Pump, drive: &Drive) -> Result<TableRun> {
        let values = self.node_values(study, pump, drive)?;
        let rows = self.rows_with(study, pump, drive, &values)?;
        let exact = self.check_run(study, pump, drive, self.check_realisations)?;
        let check = self.report(study, &values, &exact);
        Ok(TableRun { rows, check })
    }

    /// Realisations per node, in node order.
    pub fn node_realisations(&self) -> &[u32] {
        &self.realisations
    }

    /// Nodes of the table.
    pub fn nodes(&self) -> usize {
        self.nodes.len()
    }

    /// The checked records (indices into the study's records, in time order).
    pub fn checked_records(&self) -> &[usize] {
        &self.check
    }

    /// Simulations one [`RecordTable::evaluate`] runs (each node at its realisations, and
    /// the records outside the table at `min_realisations`).
    pub fn simulations_per_design(&self) -> u64 {
        let n0 = u64::from(self.settings.min_realisations);
        self.node_simulations() + self.outside() as u64 * n0
    }
}

/// The record set of a study (table mode is refused for scatter studies when the study is
/// read; this names it again for an API caller).
fn records_of(study: &Study) -> Result<&RecordSet> {
    study.sea_states.records.as_ref().ok_or_else(|| {
        Error::invalid(
            &study.path,
            "study.evaluation",
            "a table is built over the records of a record study, and this study has none",
        )
    })
}

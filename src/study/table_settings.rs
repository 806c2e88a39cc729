//! `[study] evaluation` and the `[table]` section of a record study: the raw keys
//! ([`TableSection`]) and their checked form ([`TableSettings`]). Ranges: `docs/limits.md`.

use crate::config::limits::Range;
use crate::config::Checker;
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// `[study] evaluation`: how a record study gets each record's row.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Evaluation {
    /// Every record simulated with its own spectrum and streams (the default).
    #[default]
    Exact,
    /// A certified transfer table over (Hm0, Te, spectral width), interpolated per record
    /// (`docs/study.md`, "Table mode").
    Table,
}

/// The spectral-shape axis of the table.
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ShapeAxis {
    /// The spectral width epsilon_0 = sqrt(m0 m_-2 / m_-1^2 - 1) (the default).
    #[default]
    Epsilon0,
    /// No shape axis: every node has the records' median epsilon_0 (a 2-D (Hm0, Te) table,
    /// for measuring what the shape axis explains).
    None,
}

/// The frequency band of the table's node spectra (`docs/study.md`, "Spectral shape in
/// table mode").
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum NodeBand {
    /// The records' band: nodes have no energy outside the lowest to highest frequency of
    /// the records' spectra (the default; the whole default grid for parametric records).
    #[default]
    Records,
    /// The whole default grid, 0.01 to 2 Hz, whatever the records' band (the tables of
    /// before this key).
    Full,
}

/// `[table] shape_correction`: the first-order correction of the records' spectral shape
/// (`docs/study.md`, "Spectral shape in table mode").
#[derive(
    Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ShapeCorrectionMode {
    /// `bands` when a record has a measured spectrum, else `off` (the default).
    #[default]
    Auto,
    /// Band-share deviations from the nodes, ridge-fitted on the check, certified held out.
    Bands,
    /// No correction (the tables of before this key).
    Off,
}

/// `[table]` as written (every key optional).
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TableSection {
    /// Target Monte Carlo standard error of the study's year mean flow from the table's
    /// node noise, relative (default 0.005; `docs/study.md`, "Cost of table mode").
    pub flow_standard_error: Option<f64>,
    /// Target p95 of the relative flow error on the check records (default 0.01).
    pub flow_error_p95: Option<f64>,
    /// Floor of the relative flow error's denominator [m^3/s] (default a tenth of
    /// `[study] required_min_flow_m3_s`, or 1e-6 when that is 0).
    pub flow_floor_m3_s: Option<f64>,
    /// Most refinement rounds after the first grid (default 8).
    pub max_refinements: Option<u32>,
    /// Most nodes of the table (default 4000).
    pub max_nodes: Option<u32>,
    /// Realisations per node of the pilot (default 8).
    pub min_realisations: Option<u32>,
    /// Most realisations per node (default 256).
    pub max_realisations: Option<u32>,
    /// Share of the records checked exactly (default 0.01).
    pub check_share: Option<f64>,
    /// Fewest records checked exactly (default 200; all records when there are fewer).
    pub check_min: Option<u32>,
    /// Knots of the first grid on the Hm0, Te and shape axes (default [6, 6, 3]).
    pub initial_knots: Option<[u32; 3]>,
    /// The shape axis (default `epsilon0`).
    pub shape: Option<ShapeAxis>,
    /// Target Monte Carlo standard error of the study's availability from the table's node
    /// noise, a share (default 0.0025).
    pub availability_standard_error: Option<f64>,
    /// The year figures' standard-error targets are at least this share of exact mode's
    /// own Monte Carlo error on them (default 0.5; 0: the stated targets alone; `docs/study.md`,
    /// "Cost of table mode").
    pub exact_error_share: Option<f64>,
    /// The pilot streams the check starts on (default 2, 2 to `min_realisations`); it adds
    /// streams up to `min_realisations` until its noise is resolved (`docs/study.md`,
    /// "Table mode"; the streams it used are `table_check.check_realisations`).
    pub check_min_realisations: Option<u32>,
    /// The node spectra's frequency band (default `records`).
    pub node_band: Option<NodeBand>,
    /// The shape correction (default `auto`).
    pub shape_correction: Option<ShapeCorrectionMode>,
}

/// Checked `[table]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableSettings {
    pub flow_standard_error: f64,
    pub flow_error_p95: f64,
    pub flow_floor_m3_s: f64,
    pub max_refinements: u32,
    pub max_nodes: u32,
    pub min_realisations: u32,
    pub max_realisations: u32,
    pub check_share: f64,
    pub check_min: u32,
    pub initial_knots: [u32; 3],
    pub shape: ShapeAxis,
    pub availability_standard_error: f64,
    pub exact_error_share: f64,
    pub check_min_realisations: u32,
    pub node_band: NodeBand,
    pub shape_correction: ShapeCorrectionMode,
}

/// Relative standard error and error targets.
const SHARE: Range = Range::closed(1e-4, 1.0);
/// Floor of the relative flow error [m^3/s].
const FLOOR_M3_S: Range = Range::positive(10.0);
/// Most refinement rounds.
pub const MAX_REFINEMENTS: u32 = 50;
/// Most nodes of a table.
pub const MAX_NODES: u32 = 100_000;
/// Most realisations per node.
pub const MAX_NODE_REALISATIONS: u32 = 100_000;
/// Most knots of an axis of the first grid.
pub const MAX_INITIAL_KNOTS: u32 = 64;

/// A whole-number key inside `lo..=hi`.
fn count(c: &Checker, key: &str, v: u32, lo: u32, hi: u32) -> Result<u32> {
    c.refuse_if(!(lo..=hi).contains(&v), key, || {
        format!("must be {lo} to {hi}, got {v}")
    })?;
    Ok(v)
}

impl TableSettings {
    /// Check `[table]` (`None`: every default) of a study whose required flow is `q_req`.
    pub(crate) fn of(c: &Checker, t: Option<&TableSection>, q_req: f64) -> Result<TableSettings> {
        let d = TableSection::default();
        let t = t.unwrap_or(&d);
        let floor = t
            .flow_floor_m3_s
            .unwrap_or(if q_req > 0.0 { 0.1 * q_req } else { 1e-6 });
        let min_r = count(
            c,
            "table.min_realisations",
            t.min_realisations.unwrap_or(4),
            2,
            MAX_NODE_REALISATIONS,
        )?;
        let max_r = count(
            c,
            "table.max_realisations",
            t.max_realisations.unwrap_or(256.max(min_r)),
            min_r,
            MAX_NODE_REALISATIONS,
        )?;
        let (availability_standard_error, exact_error_share, check_min_realisations) =
            cost_keys(c, t, min_r)?;
        let knots = t.initial_knots.unwrap_or([6, 6, 3]);
        for (i, (k, lo)) in knots.iter().zip([2, 2, 1]).enumerate() {
            count(
                c,
                &format!("table.initial_knots[{i}]"),
                *k,
                lo,
                MAX_INITIAL_KNOTS,
            )?;
        }
        Ok(TableSettings {
            flow_standard_error: c.range(
                "table.flow_standard_error",
                t.flow_standard_error.unwrap_or(0.005),
                SHARE,
            )?,
            flow_error_p95: c.range(
                "table.flow_error_p95",
                t.flow_error_p95.unwrap_or(0.01),
                SHARE,
            )?,
            flow_floor_m3_s: c.range("table.flow_floor_m3_s", floor, FLOOR_M3_S)?,
            max_refinements: count(
                c,
                "table.max_refinements",
                t.max_refinements.unwrap_or(8),
                0,
                MAX_REFINEMENTS,
            )?,
            max_nodes: count(
                c,
                "table.max_nodes",
                t.max_nodes.unwrap_or(4000),
                8,
                MAX_NODES,
            )?,
            min_realisations: min_r,
            max_realisations: max_r,
            check_share: c.range(
                "table.check_share",
                t.check_share.unwrap_or(0.01),
                Range::closed(0.01, 1.0),
            )?,
            check_min: count(
                c,
                "table.check_min",
                t.check_min.unwrap_or(200),
                200,
                1_000_000,
            )?,
            initial_knots: knots,
            shape: t.shape.unwrap_or_default(),
            availability_standard_error,
            exact_error_share,
            check_min_realisations,
            node_band: t.node_band.unwrap_or_default(),
            shape_correction: t.shape_correction.unwrap_or_default(),
        })
    }
}

/// `table.availability_standard_error` (default 0.0025), `table.exact_error_share` (default
/// 0.5, 0 to 1) and `table.check_min_realisations` (default 2, 2 to `min_r`: the check's noise
/// needs two streams), checked.
fn cost_keys(c: &Checker, t: &TableSection, min_r: u32) -> Result<(f64, f64, u32)> {
    let se = c.range(
        "table.availability_standard_error",
        t.availability_standard_error.unwrap_or(0.0025),
        SHARE,
    )?;
    let share = c.range(
        "table.exact_error_share",
        t.exact_error_share.unwrap_or(0.5),
        Range::closed(0.0, 1.0),
    )?;
    let streams = count(
        c,
        "table.check_min_realisations",
        t.check_min_realisations.unwrap_or(2),
        2,
        min_r,
    )?;
    Ok((se, share, streams))
}

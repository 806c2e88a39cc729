//! wavepump: design tool for wave-driven double-acting reciprocating water pumps.
//!
//! Grown from the model of Boileau and Raman-Nair, *NRC wave pump tests for numerical model
//! development*, NRC OCRE-TR-2013-030 (2013), doi 10.4224/21270175.
//!
//! The flow of data: files ([`config`]) -> pump model ([`pump`]) -> drive and solver
//! ([`solve`], [`simulate`]) -> statistics and reports ([`series`], [`report`]).
//!
//! # The library's API
//! The `wavepump` binary is a thin layer over these entry points (the tests, benchmarks and
//! fuzz targets use the same ones); everything else is an implementation detail that may
//! change, and helpers used only inside the crate are `pub(crate)`.
//! - Reading files: [`config::load_case`] (a case file), [`study::load_study`] (a study
//!   file), [`sea::SeaStateSet::load`] (a sea-state file), [`optimise::OptimiseSection`] (the
//!   `[optimise]` table, checked with its study into [`study::Study`]'s `optimise`),
//!   [`calibrate::campaign::load_campaign`] (a lab campaign); the
//!   parsers of data files ([`sea::read_swden`], [`sea::read_csv_spectrum`],
//!   [`drive::RaoDrive`]). Every number read is checked against its physical range
//!   ([`config::limits`], documented per key in `docs/limits.md`).
//! - The pump: [`pump::Pump`] from [`pump::PumpParams`], [`pump::FluidParams`],
//!   [`pump::Heads`] and [`pump::effects`]; the time stepper [`solve::stepper::Stepper`].
//! - Runs: [`simulate::run_case`] and [`simulate::run_force_driven`] (one case); a study:
//!   [`study::run::run_study`] then [`study::output::write_study`] (a scatter study),
//!   [`study::record_study::run_record_study`] then
//!   [`study::record_study::write_record_study`] (a record study; in table mode through
//!   [`study::table::RecordTable`]), and its shards
//!   [`study::shard::run_shard`] and [`study::shard::merge`]; the design optimisation
//!   [`optimise::optimise`] over a [`optimise::DesignModel`] (the Monte Carlo
//!   [`optimise::montecarlo::MonteCarloModel`], the record models
//!   [`optimise::RecordModel`] and [`optimise::TableModel`], or the closed-form
//!   [`optimise::analytic::SinusoidModel`]); the calibration [`calibrate::calibrate`] with its
//!   [`calibrate::CalibrateOptions`] (the effects are the descriptors of
//!   [`calibrate::library::EFFECTS`]).
//! - Pipelines compute, writers write: a `run_*` function returns a result struct holding
//!   every figure; a `write_*` function only writes it.
//! - Reports are serde structs written as JSON and read back as the same types
//!   ([`optimise::Optimum`], [`study::summary::StudySummary`],
//!   [`study::record_study::RecordSummary`], ...); CSV tables, plots and transactional output
//!   folders ([`report::OutputFolder`]) go through [`report`].
//! - Errors: one type, [`Error`], naming the file, the key or column, and the reason; errors
//!   of other libraries are kept as its source.
//!
//! Modules and items marked `pub(crate)` (the shared QP helper, the solvers' internals, the
//! study pipeline's stages) are not API.

// No function over 80 lines (clippy.toml's threshold; clippy counts code lines, comments and
// blanks aside); CI runs clippy with -D warnings.
#![warn(clippy::too_many_lines)]

pub mod calibrate;
pub mod config;
pub mod content_hash;
pub mod drive;
pub mod error;
pub(crate) mod input;
pub mod optimise;
pub mod pump;
pub(crate) mod qp;
pub mod report;
pub mod schema;
pub mod sea;
pub mod series;
pub mod simulate;
pub mod solve;
pub mod study;
pub mod threads;

pub use error::{Error, Result};

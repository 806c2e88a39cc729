//! Sea-state studies: waves -> force -> pump, Monte Carlo over realisations, transfer
//! functions (regular waves, the Hs x Tp matrix, the year). Format: `docs/study.md`.
//!
//! * [`config`] — the study TOML file.
//! * [`evaluate`] — the shared evaluation API (excitation computed once, reused across pump
//!   designs; deterministic parallel evaluation). The optimiser builds on it.
//! * [`montecarlo`] — statistics per sea state across realisations.
//! * [`transfer`] — regular-wave curves, the matrix, the year.
//! * [`run`] — the pipeline of a scatter study ([`run::run_study`]); [`output`] — its files
//!   and plots; [`summary`] its `summary.json`.
//! * [`records`] — record-by-record evaluation of `[[records]]` sea-state files;
//!   [`continuity`] (availability, shortfall episodes, the shore tank), [`iec`] (IEC TS
//!   62600-100 matrices as MHKiT), [`record_study`] (the record study's figures and files);
//!   [`table`] (table mode: a certified transfer table per design).

pub mod config;
pub mod continuity;
pub mod evaluate;
pub mod iec;
pub mod montecarlo;
pub mod output;
pub(crate) mod page;
pub mod record_study;
pub mod records;
pub mod run;
pub mod shard;
pub mod summary;
pub mod table;
pub mod transfer;

pub use config::{load_study, Study};
pub use evaluate::{
    build_excitation, evaluate_design, run_realisation, CheckedRun, ExcitationSet,
    ExcitationSettings, RealisationStats, StateExcitation,
};
pub use montecarlo::SeaStateStats;

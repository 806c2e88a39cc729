//! Sea-state studies: waves -> force -> pump, Monte Carlo over realisations, transfer
//! functions (regular waves, the Hs x Tp matrix, the year). Format: `docs/study.md`.
//!
//! * [`config`] — the study TOML file.
//! * [`evaluate`] — the shared evaluation API (excitation computed once, reused across pump
//!   designs; deterministic parallel evaluation). The optimiser builds on it.
//! * [`montecarlo`] — statistics per sea state across realisations.
//! * [`transfer`] — regular-wave curves, the matrix, the year.
//! * [`output`] — the files and plots of `wavepump study`.

pub mod config;
pub mod evaluate;
pub mod montecarlo;
pub mod output;
pub mod transfer;

pub use config::{load_study, Study};
pub use evaluate::{
    build_excitation, evaluate_design, run_realisation, ExcitationSet, ExcitationSettings,
    RealisationStats, StateExcitation,
};
pub use montecarlo::SeaStateStats;

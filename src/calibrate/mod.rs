//! Calibration against measured laboratory data (`wavepump calibrate`), and the virtual
//! campaigns that test it (`wavepump synth-campaign`). Format and method: `docs/calibration.md`.

pub mod blocks;
mod bracket;
pub mod campaign;
mod clamp_blocks;
pub mod clearance;
pub mod document;
pub mod findings;
pub mod fit;
mod floor;
mod free_rows;
pub mod heldout;
pub mod interactions;
pub mod judge;
pub mod kinematics;
pub mod library;
pub mod linear;
mod local_se;
pub mod model;
mod page;
pub mod pipeline;
mod profile_se;
pub mod qp;
pub mod report;
pub mod residual;
pub mod seals;
pub mod select;
pub mod stats;
pub mod synth;
mod trials;

pub use blocks::RowFit;
pub use campaign::{load_campaign, Campaign, Channel};
pub use document::Calibration;
pub use findings::Finding;
pub use library::LibraryEffect;
pub use pipeline::{calibrate, calibrate_file, CalibrateOptions, CalibrationRun};
pub use synth::{
    write_campaign, Actuator, HiddenEffects, NoiseLevel, RunMatrix, RunPlan, SynthOptions,
};

//! Calibration against measured laboratory data (`wavepump calibrate`), and the virtual
//! campaigns that test it (`wavepump synth-campaign`). Format and method: `docs/calibration.md`.

pub mod atomic;
pub mod campaign;
pub mod fit;
pub mod kinematics;
pub mod library;
pub mod model;
pub mod qp;
pub mod residual;
pub mod select;
pub mod stats;
pub mod synth;

//! Calibration against measured laboratory data (`wavepump calibrate`), and the virtual
//! campaigns that test it (`wavepump synth-campaign`). Format and method: `docs/calibration.md`.

pub mod campaign;
pub mod kinematics;
pub mod model;
pub mod qp;

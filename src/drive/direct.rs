//! A direct force drive: a force per metre of wave amplitude applied straight to the rod,
//! in phase with the elevation, with no body (no mass, damping or stiffness). Useful to
//! study the pump alone; the piston has no restoring force, so it rides to the stops when the
//! force is biased.

use crate::solve::stepper::DriveTerms;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

/// Rod force = `force_per_m_n_m` x elevation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectDrive {
    pub force_per_m_n_m: f64,
}

impl DirectDrive {
    /// Constant real transfer.
    pub fn transfer(&self, _f_hz: f64) -> Complex<f64> {
        Complex::new(self.force_per_m_n_m, 0.0)
    }

    /// No body: all zero.
    pub fn terms(&self) -> DriveTerms {
        DriveTerms::default()
    }
}

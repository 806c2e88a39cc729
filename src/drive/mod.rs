//! Drives: what turns the waves into the force on the piston rod.
//!
//! Each drive gives the complex excitation transfer H(f) [N per metre of wave amplitude] for
//! [`crate::sea::Realisation::synthesise`] and the [`DriveTerms`] (moving mass, damping,
//! stiffness) the [`crate::solve::stepper::Stepper`] adds to the piston's equation.
//!
//! * [`float`] — a heaving vertical cylinder rigidly coupled to the rod (Froude-Krylov,
//!   long-wave approximation).
//! * [`rao`] — an excitation RAO table exported by a BEM code, plus the body's terms.
//! * [`bem`] — a body from a BEM file (Capytaine NetCDF or WAMIT): frequency-dependent
//!   coefficients, radiation memory or constant coefficients at each sea state's Tp.
//! * [`direct`] — a force per metre of wave applied straight to the rod (no body).
//!
//! Ballast convention (all drives): the drive carries the piston's weight at mid-stroke, so
//! the study adds `m_p g` to the applied rod force (see
//! [`crate::study::evaluate::run_realisation`]); the excitation series themselves are
//! zero-mean wave forces.

pub mod bem;
mod cylinder_table;
pub mod direct;
pub mod float;
pub mod rao;

pub use bem::{BemDrive, Body, Radiation};
pub use direct::DirectDrive;
pub use float::Float;
pub use rao::RaoDrive;

use crate::solve::stepper::DriveTerms;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

/// One of the drives.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Drive {
    Float(Float),
    Rao(RaoDrive),
    Direct(DirectDrive),
    Bem(Box<BemDrive>),
}

impl Drive {
    /// The files the drive was read from (an RAO table, a BEM body's files; none for a float
    /// or a direct force).
    pub fn input_files(&self) -> Vec<std::path::PathBuf> {
        match self {
            Drive::Float(_) | Drive::Direct(_) => Vec::new(),
            Drive::Rao(d) => vec![d.file.clone()],
            Drive::Bem(d) => d.data.files(),
        }
    }

    /// Excitation transfer H(f) [N/m] (force per metre of wave amplitude, phase relative to
    /// the elevation at the body's axis).
    pub fn transfer(&self, f_hz: f64) -> Complex<f64> {
        match self {
            Drive::Float(d) => d.transfer(f_hz),
            Drive::Rao(d) => d.transfer(f_hz),
            Drive::Direct(d) => d.transfer(f_hz),
            Drive::Bem(d) => d.transfer(f_hz),
        }
    }

    /// The body's mass, damping and stiffness for the stepper (a BEM drive: its rigid part,
    /// see [`BemDrive::terms`]; use [`Drive::body`] to run it).
    pub fn terms(&self) -> DriveTerms {
        match self {
            Drive::Float(d) => d.terms(),
            Drive::Rao(d) => d.terms(),
            Drive::Direct(d) => d.terms(),
            Drive::Bem(d) => d.terms(),
        }
    }

    /// What the drive puts on the piston in a sea state of peak period `tp_s` (a regular
    /// wave of period `tp_s`): only a BEM drive depends on it or has memory states.
    pub fn body(&self, tp_s: f64) -> Body {
        match self {
            Drive::Bem(d) => d.body(tp_s),
            _ => Body::rigid(self.terms()),
        }
    }

    /// The smallest inertia (mass plus added mass, without the piston) the drive puts on the
    /// piston in any sea state [kg]: what the step must resolve on the drive's stiffness.
    pub(crate) fn min_inertia_kg(&self) -> f64 {
        match self {
            Drive::Bem(d) => d.min_inertia_kg(),
            _ => self.terms().extra_mass_kg,
        }
    }

    /// Where the drive's stiffness comes from, for messages: the key or the file.
    pub(crate) fn stiffness_source(&self) -> String {
        match self {
            Drive::Float(_) => "`float.radius_m` (rho g pi r^2)".into(),
            Drive::Rao(_) => "`drive.stiffness_n_m`".into(),
            Drive::Direct(_) => "the direct drive (none)".into(),
            Drive::Bem(d) => format!("the hydrostatic stiffness of {}", d.data.file.display()),
        }
    }

    /// Short name of the kind.
    pub fn kind(&self) -> &'static str {
        match self {
            Drive::Float(_) => "float",
            Drive::Rao(_) => "rao",
            Drive::Direct(_) => "direct",
            Drive::Bem(_) => "bem",
        }
    }
}

//! A validated spectrum description ([`SpectrumSpec`]): a parametric JONSWAP or
//! Pierson-Moskowitz sea, or a measured spectrum already read, and the one check that a
//! parametric sea puts its variance on the default frequency grid. Sea-state tables and the
//! hindcast CSV rows of `[[records]]` both build these.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::sea::spectrum::{uniform_grid, Spectrum};

/// Which NDBC record: a timestamp `YYYY-MM-DD hh:mm` or a 0-based data-row index.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum RecordRef {
    /// 0-based index among the file's data rows (skipped rows count).
    Index(usize),
    /// Timestamp `YYYY-MM-DD hh:mm`.
    Timestamp(String),
}

impl std::fmt::Display for RecordRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RecordRef::Index(i) => write!(f, "row index {i}"),
            RecordRef::Timestamp(t) => write!(f, "`{t}`"),
        }
    }
}

/// A validated spectrum description.
#[derive(Debug, Clone, PartialEq)]
pub enum SpectrumSpec {
    /// JONSWAP, see [`Spectrum::jonswap`].
    Jonswap {
        /// Significant wave height (m).
        hs_m: f64,
        /// Peak period (s).
        tp_s: f64,
        /// Peak-enhancement factor; `None` = DNV default.
        gamma: Option<f64>,
        /// Scale to Hs exactly on the grid.
        renormalise: bool,
    },
    /// Pierson-Moskowitz, see [`Spectrum::pierson_moskowitz`].
    PiersonMoskowitz {
        /// Significant wave height (m).
        hs_m: f64,
        /// Peak period (s).
        tp_s: f64,
    },
    /// A record of an NDBC swden file (already read).
    Ndbc {
        /// Resolved path of the file.
        file: PathBuf,
        /// The record reference as given.
        record: RecordRef,
        /// Its timestamp.
        timestamp: String,
        /// The measured spectrum.
        spectrum: Spectrum,
    },
    /// A CSV spectrum file (already read).
    Csv {
        /// Resolved path of the file.
        file: PathBuf,
        /// The measured spectrum.
        spectrum: Spectrum,
    },
}

/// A spectrum realised from a [`SpectrumSpec`].
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedSpectrum {
    /// The sampled spectrum.
    pub spectrum: Spectrum,
    /// JONSWAP gamma used (`None` for other kinds).
    pub gamma: Option<f64>,
    /// `true` when gamma came from the DNV default.
    pub gamma_defaulted: bool,
}

/// Default frequency grid for parametric spectra: 0.01 to 2.0 Hz in 0.0025 Hz steps
/// (797 points, MHKiT bin widths).
pub fn default_grid_hz() -> Vec<f64> {
    uniform_grid(0.01, 2.0, 797).expect("constant grid is valid")
}

impl SpectrumSpec {
    /// Sample the spectrum. Parametric kinds use `freq_hz` (MHKiT bin-width convention);
    /// measured kinds return their own spectrum and ignore the grid.
    pub fn build(&self, freq_hz: &[f64]) -> Result<ResolvedSpectrum> {
        match self {
            SpectrumSpec::Jonswap {
                hs_m,
                tp_s,
                gamma,
                renormalise,
            } => {
                let j = Spectrum::jonswap(*hs_m, *tp_s, *gamma, *renormalise, freq_hz, None)?;
                Ok(ResolvedSpectrum {
                    spectrum: j.spectrum,
                    gamma: Some(j.gamma),
                    gamma_defaulted: j.gamma_defaulted,
                })
            }
            SpectrumSpec::PiersonMoskowitz { hs_m, tp_s } => Ok(ResolvedSpectrum {
                spectrum: Spectrum::pierson_moskowitz(*hs_m, *tp_s, freq_hz, None)?,
                gamma: None,
                gamma_defaulted: false,
            }),
            SpectrumSpec::Ndbc { spectrum, .. } | SpectrumSpec::Csv { spectrum, .. } => {
                Ok(ResolvedSpectrum {
                    spectrum: spectrum.clone(),
                    gamma: None,
                    gamma_defaulted: false,
                })
            }
        }
    }
}

/// Largest relative difference between a parametric spectrum's variance on the default
/// frequency grid and Hs^2/16 (before any renormalisation).
const ON_GRID_VARIANCE_TOLERANCE: f64 = 0.1;

/// A parametric spectrum must put its variance Hs^2/16 on the default frequency grid (to
/// [`ON_GRID_VARIANCE_TOLERANCE`], before renormalisation): a peak period outside the grid
/// would be reported as Hs while its energy is lost. Measured spectra are taken as given.
pub(crate) fn check_on_grid_variance(spec: &SpectrumSpec) -> std::result::Result<(), String> {
    let (hs_m, tp_s, raw) = match spec {
        SpectrumSpec::Jonswap {
            hs_m, tp_s, gamma, ..
        } => (
            *hs_m,
            *tp_s,
            SpectrumSpec::Jonswap {
                hs_m: *hs_m,
                tp_s: *tp_s,
                gamma: *gamma,
                renormalise: false,
            },
        ),
        SpectrumSpec::PiersonMoskowitz { hs_m, tp_s } => (*hs_m, *tp_s, spec.clone()),
        SpectrumSpec::Ndbc { .. } | SpectrumSpec::Csv { .. } => return Ok(()),
    };
    let grid = default_grid_hz();
    let m0 = raw
        .build(&grid)
        .map_err(|e| e.to_string())?
        .spectrum
        .variance_m2();
    let want = hs_m * hs_m / 16.0;
    let off = (m0 - want).abs();
    if off.is_nan() || off > ON_GRID_VARIANCE_TOLERANCE * want {
        return Err(format!(
            "Hs {hs_m} m, Tp {tp_s} s puts a variance of {m0:.4e} m^2 on the frequency grid {} to {} Hz instead of Hs^2/16 = {want:.4e} m^2 (more than {} % off): the peak lies outside the grid",
            grid[0],
            grid[grid.len() - 1],
            100.0 * ON_GRID_VARIANCE_TOLERANCE
        ));
    }
    Ok(())
}

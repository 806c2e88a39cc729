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

/// [`check_on_grid_variance`] of many JONSWAP records (a hindcast's rows), remembered by
/// (Tp, gamma): the share of Hs^2/16 a JONSWAP puts on the grid depends on Hs only through
/// gamma (the density is Hs^2 times a function of f, Tp and gamma), and a hindcast of tens of
/// thousands of rows repeats a few thousand (Tp, gamma) pairs (87,648 rows, about 900 Tp
/// values, gamma mostly 1 or 5 by the DNV default, in `bench-10y-hourly`). The share is
/// computed once per pair at Hs = 1 m; a record whose share lies within the tolerance by more
/// than 1e-9 of it (far beyond the rounding of the Hs scaling, ~1e-15) passes, every other
/// record (near the limit, or failing: its message names its own Hs) takes the full check.
/// Same decisions as the full check on every record.
#[derive(Debug, Default)]
pub(crate) struct OnGridVarianceMemo {
    shares: std::collections::HashMap<(u64, u64), f64>,
}

impl OnGridVarianceMemo {
    /// The check of `JONSWAP(hs_m, tp_s, gamma)` (not renormalised).
    pub(crate) fn check_jonswap(
        &mut self,
        hs_m: f64,
        tp_s: f64,
        gamma: Option<f64>,
    ) -> std::result::Result<(), String> {
        let spec = |hs_m, gamma| SpectrumSpec::Jonswap {
            hs_m,
            tp_s,
            gamma,
            renormalise: false,
        };
        let g = gamma.unwrap_or_else(|| crate::sea::spectrum::dnv_default_gamma(hs_m, tp_s));
        let key = (tp_s.to_bits(), g.to_bits());
        let share = match self.shares.get(&key) {
            Some(&s) => s,
            None => {
                let unit = spec(1.0, Some(g)).build(&default_grid_hz());
                let s = unit.map_or(f64::NAN, |r| 16.0 * r.spectrum.variance_m2());
                self.shares.insert(key, s);
                s
            }
        };
        let clear = ON_GRID_VARIANCE_TOLERANCE * (1.0 - 1e-9);
        if hs_m.is_finite() && hs_m > 0.0 && (share - 1.0).abs() <= clear {
            return Ok(());
        }
        check_on_grid_variance(&spec(hs_m, gamma))
    }
}

#[cfg(test)]
mod tests {
    use super::{check_on_grid_variance, OnGridVarianceMemo, SpectrumSpec};

    /// The memo decides as the full check on every record, passing and failing (peaks off
    /// either end of the grid), with gamma given and defaulted, repeated pairs included.
    #[test]
    fn the_memo_decides_as_the_full_check() {
        let mut memo = OnGridVarianceMemo::default();
        let (mut passed, mut failed) = (0, 0);
        for round in 0..2 {
            for &tp in &[
                0.4, 0.55, 0.6, 0.8, 1.5, 6.62, 12.0, 60.0, 80.0, 95.0, 100.0,
            ] {
                for &hs in &[0.05, 0.7, 1.893, 9.0] {
                    for gamma in [None, Some(1.0), Some(3.3), Some(7.0)] {
                        let full = check_on_grid_variance(&SpectrumSpec::Jonswap {
                            hs_m: hs,
                            tp_s: tp,
                            gamma,
                            renormalise: false,
                        });
                        assert_eq!(memo.check_jonswap(hs, tp, gamma), full, "round {round}");
                        if full.is_ok() {
                            passed += 1;
                        } else {
                            failed += 1;
                        }
                    }
                }
            }
        }
        assert!(
            passed > 100 && failed > 10,
            "{passed} passed, {failed} failed"
        );
    }
}

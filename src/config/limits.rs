//! Every size limit of the tool in one place. Sizes are computed with checked arithmetic from
//! the keys that set them and refused above these limits *before* any allocation, with the
//! file and key in the message. The limits are documented beside their keys in `docs/`.

use crate::error::{Error, Result};
use std::path::Path;

/// Samples (solver steps) of one series: a study record, a regular-wave run, a force series
/// resampled at the solver step, a synthetic lab run. 2e7 samples is 5.5 h at 1 ms.
pub const MAX_SERIES_SAMPLES: u64 = 20_000_000;

/// Samples kept in memory by `wavepump simulate` for its time series (CSV and plot): about
/// 1 GB with the CSV text. 10^6 samples is 1000 s at the default 1 ms step.
pub const MAX_CASE_SAMPLES: u64 = 1_000_000;

/// Excitation samples a study holds at once: sea states x realisations x samples per record
/// (8 bytes each: 1.2 GB).
pub const MAX_STUDY_SAMPLES: u64 = 150_000_000;

/// Solver steps of a whole study run (the Monte Carlo plus the regular-wave runs): about an
/// hour on two cores.
pub const MAX_STUDY_STEPS: u64 = 20_000_000_000;

/// Rows of a data CSV (run CSV, position or force series, spectrum, RAO table).
pub const MAX_CSV_ROWS: u64 = 20_000_000;

/// Points per axis of `optimise --grid` (the feasible-region slice evaluates grid^2 designs).
pub const MAX_GRID: usize = 100;

/// `synth-campaign --sample-rate-hz`: at most 10 kHz (the NRC rig logged at 100 Hz).
pub const MAX_SAMPLE_RATE_HZ: f64 = 10_000.0;

/// `synth-campaign --cycles`: at most 1000 cycles per run.
pub const MAX_CYCLES: f64 = 1000.0;

/// Largest force a file may give (rod force amplitude, mean, series values, Coulomb
/// friction): 1 MN, about 170 times the NRC actuator's 6 kN rating. Larger values are typing
/// errors for a pump of this class and overflow the energy ledger's precision.
pub const MAX_FORCE_N: f64 = 1e6;

/// Largest excitation force per metre of wave amplitude [N/m] of an RAO table: about 8 times
/// the hydrostatic stiffness rho g pi r^2 of the largest float (r = 20 m, 1.3e7 N/m).
pub const MAX_EXCITATION_N_M: f64 = 1e8;

/// Frequencies of a BEM file (NetCDF and HDF5 dimensions, WAMIT periods): a study's spectra
/// live on 400 bins of 0.01-2 Hz, and BEM runs use tens to a few hundred frequencies.
/// Checked on the declared sizes before anything is read.
pub const MAX_BEM_FREQUENCIES: usize = 10_000;

/// Bodies of a multi-body BEM file (`drive.body` at most this).
pub const MAX_BEM_BODIES: usize = 50;

/// Dofs of a BEM file (6 per body, or generalised modes): the length of a dof dimension.
pub const MAX_BEM_DOFS: usize = 6 * MAX_BEM_BODIES;

/// Values of one BEM variable read whole (8 bytes each: 160 MB).
pub const MAX_BEM_VALUES: usize = 20_000_000;

/// Bytes of a WAMIT text file (`.1`, `.3`, `.hst`, `.out`), checked before it is read.
pub const MAX_BEM_TEXT_BYTES: u64 = 256 * 1024 * 1024;

/// Largest wave frequency of a BEM file [rad/s] (16 Hz; a study's spectra stop at 2 Hz, the
/// measured ones at 10 Hz).
pub const MAX_BEM_OMEGA_RAD_S: f64 = 100.0;

/// Largest |added mass| (the range of `drive.mass_kg`) [kg], |radiation damping| (the range of
/// `drive.radiation_damping_n_s_m`) [N s/m] and hydrostatic stiffness (the range of
/// `drive.stiffness_n_m`) [N/m] of a BEM file; its excitation stops at
/// [`MAX_EXCITATION_N_M`], as an RAO table's.
pub const MAX_BEM_MASS_KG: f64 = 1e7;
pub const MAX_BEM_DAMPING_N_S_M: f64 = 1e7;
pub const MAX_BEM_STIFFNESS_N_M: f64 = 1e8;

/// Largest float radius [m] of a study's `[float]` (a 40 m diameter buoy).
pub const MAX_FLOAT_RADIUS_M: f64 = 20.0;

/// Largest float draft [m].
pub const MAX_FLOAT_DRAFT_M: f64 = 30.0;

/// The number of samples `extent / step` (+1 for the closing sample), checked: both finite and
/// positive, the count at most `max`. `what` names the quantity in the error.
pub fn sample_count(extent: f64, step: f64, max: u64) -> std::result::Result<u64, String> {
    if !(extent.is_finite() && extent >= 0.0 && step.is_finite() && step > 0.0) {
        return Err(format!(
            "needs a finite extent and a positive step, got {extent} and {step}"
        ));
    }
    let n = (extent / step).ceil();
    if n >= max as f64 {
        return Err(format!(
            "{extent} / {step} gives {n:.3e} samples, above the limit of {max}"
        ));
    }
    Ok(n as u64 + 1)
}

/// [`sample_count`] with an error naming the file and key.
pub(crate) fn checked_samples(
    path: &Path,
    key: &str,
    extent: f64,
    step: f64,
    max: u64,
) -> Result<u64> {
    sample_count(extent, step, max).map_err(|reason| Error::invalid(path, key, reason))
}

/// `a * b` checked against `max`, with an error naming the file and key.
pub(crate) fn checked_product(
    path: &Path,
    key: &str,
    what: &str,
    factors: &[u64],
    max: u64,
) -> Result<u64> {
    let mut total: u64 = 1;
    for &f in factors {
        total = total.checked_mul(f).ok_or_else(|| {
            Error::invalid(path, key, format!("{what} overflows (factors {factors:?})"))
        })?;
    }
    if total > max {
        let shown: Vec<String> = factors.iter().map(u64::to_string).collect();
        return Err(Error::invalid(
            path,
            key,
            format!(
                "{what} = {} = {total}, above the limit of {max}",
                shown.join(" x ")
            ),
        ));
    }
    Ok(total)
}

/// The physical range of a number read from a file (each key's range is in the table
/// "Every number of an input file" of `docs/limits.md`): `lo` (excluded when `lo_open`) to
/// `hi`, both finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    lo: f64,
    hi: f64,
    lo_open: bool,
}

impl Range {
    /// `(0, hi]`: a positive quantity.
    pub const fn positive(hi: f64) -> Range {
        Range {
            lo: 0.0,
            hi,
            lo_open: true,
        }
    }

    /// `[lo, hi]`.
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range {
            lo,
            hi,
            lo_open: false,
        }
    }

    /// `value` is finite and inside.
    pub fn contains(&self, value: f64) -> bool {
        let above_lo = if self.lo_open {
            value > self.lo
        } else {
            value >= self.lo
        };
        value.is_finite() && above_lo && value <= self.hi
    }

    /// The refusal of `value`: `must be ...`.
    pub fn reason(&self, value: f64) -> String {
        match (self.lo == 0.0, self.lo_open) {
            (true, true) => format!(
                "must be a positive number of at most {}, got {value}",
                self.hi
            ),
            (true, false) => format!(
                "must be zero or positive and at most {}, got {value}",
                self.hi
            ),
            _ => format!("must lie in {self}, got {value}"),
        }
    }
}

impl std::fmt::Display for Range {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let open = if self.lo_open { '(' } else { '[' };
        write!(f, "{open}{}, {}]", self.lo, self.hi)
    }
}

/// `value` finite with `|value| <= MAX_FORCE_N`, with an error naming the file and key.
pub(crate) fn checked_force(path: &Path, key: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value.abs() <= MAX_FORCE_N {
        Ok(value)
    } else {
        Err(Error::invalid(
            path,
            key,
            format!("must be a force of at most {MAX_FORCE_N:e} N in magnitude, got {value}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_are_bounded_before_any_allocation() {
        assert_eq!(sample_count(25.0, 0.005, 100_000).unwrap(), 5001);
        assert!(sample_count(1e308, 1e-3, MAX_SERIES_SAMPLES).is_err());
        assert!(sample_count(1.0, 1e-9, MAX_SERIES_SAMPLES).is_err());
        assert!(sample_count(f64::INFINITY, 1.0, MAX_SERIES_SAMPLES).is_err());
        assert!(sample_count(1.0, 0.0, MAX_SERIES_SAMPLES).is_err());
        let p = Path::new("s.toml");
        assert!(checked_product(p, "k", "n", &[u64::MAX, 2], u64::MAX).is_err());
        assert_eq!(checked_product(p, "k", "n", &[3, 4], 12).unwrap(), 12);
        let e = checked_product(
            p,
            "study.realisations",
            "samples",
            &[38, 1_000_000_000, 24_000],
            MAX_STUDY_SAMPLES,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("s.toml") && e.contains("study.realisations"),
            "{e}"
        );
    }
}

//! An excitation RAO table as a BEM code (WAMIT, NEMOH, Capytaine) exports it: CSV with the
//! header `freq_hz,magnitude_n_m,phase_rad` (increasing frequencies, magnitude >= 0, phase
//! unwrapped). Magnitude and phase are interpolated linearly in frequency and held at the end
//! values outside the table. The body's mass, added mass, damping and stiffness are given in
//! the study file (constant coefficients).

use crate::config::limits::MAX_EXCITATION_N_M;
use crate::error::{Error, Result};
use crate::sea::spectrum::MAX_MEASURED_FREQ_HZ;
use crate::simulate::interpolate;
use crate::solve::stepper::DriveTerms;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Largest |phase| of an RAO table [rad]: an unwrapped phase over any table stays far below
/// (a 200-row table turning by pi per row reaches 630 rad).
pub(crate) const MAX_RAO_PHASE_RAD: f64 = 1e4;

/// The table's columns.
const COLS: [&str; 3] = ["freq_hz", "magnitude_n_m", "phase_rad"];

/// An RAO-table drive.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RaoDrive {
    pub file: PathBuf,
    pub freq_hz: Vec<f64>,
    pub magnitude_n_m: Vec<f64>,
    pub phase_rad: Vec<f64>,
    pub terms: DriveTerms,
}

impl RaoDrive {
    /// Read the table from `file` (errors name the file, line and column).
    pub fn read(file: &Path, terms: DriveTerms) -> Result<Self> {
        let text = crate::input::read_text(file, crate::input::MAX_TABLE_BYTES)?;
        Self::parse(&text, file, terms)
    }

    /// Parse the table text (`file` only names it in errors).
    pub fn parse(text: &str, file: &Path, terms: DriveTerms) -> Result<Self> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let Some((hline, header)) = lines.next() else {
            return Err(Error::parse(file, 1, "header", "empty file"));
        };
        let names: Vec<&str> = header.split(',').map(str::trim).collect();
        if names != COLS {
            return Err(Error::parse(
                file,
                hline + 1,
                "header",
                format!(
                    "expected `freq_hz,magnitude_n_m,phase_rad`, got `{}`",
                    header.trim()
                ),
            ));
        }
        let (mut f, mut m, mut p) = (Vec::new(), Vec::new(), Vec::new());
        for (i, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != 3 {
                return Err(Error::parse(
                    file,
                    i + 1,
                    "*",
                    format!("expected 3 columns, got {}", cells.len()),
                ));
            }
            let mut v = [0.0; 3];
            for c in 0..3 {
                v[c] = cells[c].parse::<f64>().map_err(|_| {
                    Error::parse(
                        file,
                        i + 1,
                        COLS[c],
                        format!("not a number: `{}`", cells[c]),
                    )
                })?;
                if !v[c].is_finite() {
                    return Err(Error::parse(file, i + 1, COLS[c], "not finite"));
                }
            }
            check_row(file, i + 1, &v, f.last().copied())?;
            f.push(v[0]);
            m.push(v[1]);
            p.push(v[2]);
        }
        if f.len() < 2 {
            return Err(Error::parse(
                file,
                hline + 1,
                "freq_hz",
                "need at least 2 rows",
            ));
        }
        Ok(RaoDrive {
            file: file.to_path_buf(),
            freq_hz: f,
            magnitude_n_m: m,
            phase_rad: p,
            terms,
        })
    }

    /// Interpolated excitation per metre of amplitude.
    pub fn transfer(&self, f_hz: f64) -> Complex<f64> {
        let m = interpolate(&self.freq_hz, &self.magnitude_n_m, f_hz);
        let p = interpolate(&self.freq_hz, &self.phase_rad, f_hz);
        Complex::from_polar(m, p)
    }

    /// The body's terms as given.
    pub fn terms(&self) -> DriveTerms {
        self.terms
    }
}

/// The checks of one row `v` (`freq_hz`, `magnitude_n_m`, `phase_rad`) at `line`, after the
/// row `last` frequency: each value inside its documented range, frequencies increasing.
fn check_row(file: &Path, line: usize, v: &[f64; 3], last: Option<f64>) -> Result<()> {
    if v[0] < 0.0 {
        return Err(Error::parse(file, line, COLS[0], "negative frequency"));
    }
    if v[0] > MAX_MEASURED_FREQ_HZ {
        return Err(Error::parse(
            file,
            line,
            COLS[0],
            format!("{} Hz is above {MAX_MEASURED_FREQ_HZ} Hz", v[0]),
        ));
    }
    if v[2].abs() > MAX_RAO_PHASE_RAD {
        return Err(Error::parse(
            file,
            line,
            COLS[2],
            format!("{} rad is above {MAX_RAO_PHASE_RAD} rad in magnitude", v[2]),
        ));
    }
    if let Some(last) = last {
        if v[0] <= last {
            return Err(Error::parse(
                file,
                line,
                COLS[0],
                format!("frequencies must increase ({} after {last})", v[0]),
            ));
        }
    }
    if v[1] < 0.0 {
        return Err(Error::parse(file, line, COLS[1], "negative magnitude"));
    }
    if v[1] > MAX_EXCITATION_N_M {
        return Err(Error::parse(
            file,
            line,
            COLS[1],
            format!("{} N/m is above {MAX_EXCITATION_N_M:e} N/m", v[1]),
        ));
    }
    Ok(())
}

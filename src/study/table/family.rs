//! The sea state a table node simulates: a one-peaked parametric spectrum with the node's
//! Hm0, Te and spectral width epsilon_0 = sqrt(m0 m_-2 / m_-1^2 - 1).
//!
//! One shape parameter `u` spans the family, continuous at `u = 0` (Pierson-Moskowitz):
//! * `u >= 0`: JONSWAP with gamma = 1 + u (gamma in [1, 10]; narrower than PM; the
//!   synthetic hindcast's records are of this kind, so a node at their parameters
//!   reproduces their spectrum);
//! * `u < 0`: the one-peaked Ochi-Hubble spectrum (Ochi and Hubble 1976, Proc. 15th Coastal
//!   Eng. Conf.) S(w) ~ w^-(4 lambda + 1) exp(-(4 lambda + 1)/4 (w_p/w)^4) with
//!   lambda = 1 + u in [0.2, 1) (broader than PM; most measured NDBC spectra are: their
//!   median epsilon_0 is 0.30 against PM's 0.28).
//!
//! epsilon_0 falls monotonically with `u`; it is matched by bisection on the frequency grid
//! itself, then the peak period is set so that the node's Te matches to 1e-12, and the
//! densities are scaled so that its Hm0 matches exactly.

use super::grid::Point;
use crate::error::{Error, Result};
use crate::sea::record_rows::RecordSea;
use crate::sea::records::RecordSet;
use crate::sea::Spectrum;
use crate::study::table_settings::NodeBand;

/// Lowest shape parameter (Ochi-Hubble lambda 0.05).
const U_MIN: f64 = -0.95;
/// Highest shape parameter (JONSWAP gamma 10).
const U_MAX: f64 = 9.0;
/// Te / Tp of Pierson-Moskowitz, the first guess of the peak period.
const PM_TE_TP: f64 = 0.857_2;

/// The family's unscaled spectrum of shape `u` and peak period `tp_s` on `grid`.
fn shape(u: f64, tp_s: f64, grid: &[f64]) -> Result<Spectrum> {
    if u >= 0.0 {
        return Ok(Spectrum::jonswap(1.0, tp_s, Some(1.0 + u), false, grid, None)?.spectrum);
    }
    let n = 4.0 * (1.0 + u) + 1.0;
    let fp = 1.0 / tp_s;
    let density = grid
        .iter()
        .map(|&f| (fp / f).powf(n) * (-(n / 4.0) * (fp / f).powi(4)).exp())
        .collect();
    Spectrum::new(grid.to_vec(), density, None)
}

/// epsilon_0 of `s`.
pub(crate) fn epsilon0(s: &Spectrum) -> f64 {
    let (a, b, c) = (s.moment(-2), s.moment(-1), s.moment(0));
    (c * a / (b * b) - 1.0).max(0.0).sqrt()
}

/// The range of epsilon_0 the family reaches at peak period `tp_s` (narrowest first).
pub(crate) fn epsilon0_range(tp_s: f64, grid: &[f64]) -> Result<(f64, f64)> {
    Ok((
        epsilon0(&shape(U_MAX, tp_s, grid)?),
        epsilon0(&shape(U_MIN, tp_s, grid)?),
    ))
}

/// The shape `u` whose epsilon_0 at `tp_s` is `eps0` (bisection, 60 halvings); the end of
/// the family's range at `tp_s` nearest to `eps0` when it lies outside (a node at a corner
/// of a cell reaching beyond the records, counted in `table_check.shape.nodes_width_limited`).
fn shape_for(eps0: f64, tp_s: f64, grid: &[f64]) -> Result<f64> {
    let (lo_e, hi_e) = epsilon0_range(tp_s, grid)?;
    if eps0 >= hi_e {
        return Ok(U_MIN);
    }
    if eps0 <= lo_e {
        return Ok(U_MAX);
    }
    let (mut lo, mut hi) = (U_MIN, U_MAX);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if epsilon0(&shape(mid, tp_s, grid)?) > eps0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The peak period of shape `u` whose Te is `te_s` (from `tp_s`; Te scales with Tp).
fn tp_for(u: f64, te_s: f64, mut tp_s: f64, grid: &[f64]) -> Result<f64> {
    for _ in 0..60 {
        let te = shape(u, tp_s, grid)?.te_s();
        if (te - te_s).abs() <= 1e-12 * te_s {
            return Ok(tp_s);
        }
        tp_s *= te_s / te;
    }
    Err(Error::value(
        "te_s",
        format!("no node spectrum of shape {u:.4} has Te {te_s} s on the frequency grid"),
    ))
}

/// A node's spectrum and peak period: Hm0 `hm0_m`, Te `te_s` and width `eps0` on `grid`.
pub(crate) fn node_spectrum(
    hm0_m: f64,
    te_s: f64,
    eps0: f64,
    grid: &[f64],
) -> Result<(Spectrum, f64)> {
    let mut tp = te_s / PM_TE_TP;
    let mut u = 0.0;
    // The width and Te hardly interact (both scale-free on a fine grid): three passes
    // settle both to the grid's resolution.
    for _ in 0..3 {
        u = shape_for(eps0, tp, grid)?;
        tp = tp_for(u, te_s, tp, grid)?;
    }
    let s = shape(u, tp, grid)?;
    let m0 = s.moment(0);
    let target = (hm0_m / 4.0).powi(2);
    let s = if m0 > 0.0 { s.scaled(target / m0)? } else { s };
    let tp_s = crate::sea::SpectralMetrics::of(&s).tp_s;
    Ok((s, tp_s))
}

/// Fewest frequencies of a node grid cut to the records' band (below it the full grid is
/// kept: a band that narrow holds no sea a table could interpolate).
const MIN_BAND_POINTS: usize = 16;

/// The frequency grid of the nodes: the default grid cut to the records' band, from the
/// lowest to the highest frequency any record's spectrum has (a JONSWAP record spans the
/// default grid). Exact mode synthesises a measured record on its own band only (NDBC's
/// stops at 0.485 Hz), so a node with the family's tail above it would carry energy no
/// record has, where this float's heave resonance (about 1.7 s) turns it into flow
/// (`docs/study.md`, "Spectral shape in table mode"). Records on the default grid (the
/// synthetic hindcast's) keep the whole grid.
pub(crate) fn node_grid(set: &RecordSet, band: NodeBand) -> Vec<f64> {
    let full = crate::sea::sea_state::default_grid_hz();
    if band == NodeBand::Full {
        return full;
    }
    let whole = (full[0], full[full.len() - 1]);
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for r in &set.records {
        let (a, b) = match &r.sea {
            RecordSea::Measured(s) => {
                let f = s.freq_hz();
                (f[0], f[f.len() - 1])
            }
            RecordSea::Jonswap { .. } => whole,
        };
        lo = lo.min(a);
        hi = hi.max(b);
    }
    let tol = 1e-9 * hi;
    let cut: Vec<f64> = full
        .iter()
        .copied()
        .filter(|&f| f >= lo - tol && f <= hi + tol)
        .collect();
    if cut.len() < MIN_BAND_POINTS {
        full
    } else {
        cut
    }
}

/// The peak periods of Pierson-Moskowitz at the shortest and longest energy period of
/// `points` (Hm0, Te / sqrt(Hm0), epsilon_0) [s].
pub(crate) fn te_span(points: &[Point]) -> (f64, f64) {
    let te = points.iter().map(|x| x[1] * x[0].sqrt());
    let lo = te.clone().fold(f64::INFINITY, f64::min);
    (lo / PM_TE_TP, te.fold(0.0, f64::max) / PM_TE_TP)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A node matches its three parameters: Hm0 exactly, Te to 1e-10 and epsilon_0 to the
    /// bisection's resolution, on both sides of Pierson-Moskowitz.
    #[test]
    fn node_matches_its_parameters() {
        let grid = crate::sea::sea_state::default_grid_hz();
        for eps in [0.19, 0.25, 0.28, 0.32, 0.4] {
            let (s, _) = node_spectrum(1.7, 6.5, eps, &grid).unwrap();
            let m = crate::sea::SpectralMetrics::of(&s);
            assert!((m.hm0_m - 1.7).abs() < 1e-12, "{}", m.hm0_m);
            assert!((m.te_s - 6.5).abs() < 1e-9, "{}", m.te_s);
            assert!((m.epsilon0 - eps).abs() < 2e-4, "{eps}: {}", m.epsilon0);
        }
    }

    /// gamma = 1 and lambda = 1 are the same Pierson-Moskowitz shape (the family is
    /// continuous at u = 0).
    #[test]
    fn family_is_continuous_at_pierson_moskowitz() {
        let grid = crate::sea::sea_state::default_grid_hz();
        let a = epsilon0(&shape(0.0, 8.0, &grid).unwrap());
        let b = epsilon0(&shape(-1e-9, 8.0, &grid).unwrap());
        assert!((a - b).abs() < 1e-6, "{a} {b}");
    }
}

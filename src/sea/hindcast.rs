//! A labelled SYNTHETIC multi-year hourly hindcast (for scale tests and examples, not a
//! site's data): log Hs is a seasonal mean plus an AR(1) anomaly (storms and calms persist
//! for about `persistence_h`), and Tp follows Hs by a steepness-like law with its own AR(1)
//! scatter:
//!
//! ```text
//! ln Hs_t = ln(hs_median) + A cos(2 pi (day_t - 15) / 365.25) + x_t,
//! x_t = phi x_{t-1} + sigma sqrt(1 - phi^2) e_t,   phi = exp(-1 h / persistence_h)
//! Tp_t = 6.0 Hs_t^0.33 exp(z_t),  z_t = phi z_{t-1} + 0.08 sqrt(1 - phi^2) u_t
//! ```
//!
//! e, u standard normal from one seeded ChaCha8 stream (the same seed gives the same file).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::config::limits::Range;
use crate::error::{Error, Result};
use crate::sea::spectrum::{MAX_HS_M, MAX_TP_S};
use crate::sea::utc::{format_iso8601, utc_seconds};

/// Generator settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HindcastSpec {
    pub start_year: i64,
    pub years: u32,
    pub seed: u64,
    /// Median Hs over the year [m].
    pub hs_median_m: f64,
    /// Seasonal amplitude of ln Hs (winter peak mid-January).
    pub seasonal_amplitude: f64,
    /// Standard deviation of the ln Hs anomaly.
    pub sigma: f64,
    /// Correlation time of storms and calms [h].
    pub persistence_h: f64,
}

/// Largest number of years written.
pub const MAX_YEARS: u32 = 200;

/// First years `--start-year` may give (ISO 8601 four-digit years for the whole span).
pub const START_YEARS: std::ops::RangeInclusive<i64> = 1000..=9000;

/// The settings inside their ranges, else an error naming the command-line flag.
fn check_spec(s: &HindcastSpec) -> Result<()> {
    if s.years == 0 || s.years > MAX_YEARS {
        return Err(Error::value(
            "--years",
            format!("must be 1..={MAX_YEARS}, got {}", s.years),
        ));
    }
    if !START_YEARS.contains(&s.start_year) {
        return Err(Error::value(
            "--start-year",
            format!(
                "must be {}..={}, got {}",
                START_YEARS.start(),
                START_YEARS.end(),
                s.start_year
            ),
        ));
    }
    for (k, v, range) in [
        ("--hs-median-m", s.hs_median_m, Range::positive(MAX_HS_M)),
        (
            "--seasonal-amplitude",
            s.seasonal_amplitude,
            Range::closed(0.0, 3.0),
        ),
        ("--sigma", s.sigma, Range::positive(3.0)),
        ("--persistence-h", s.persistence_h, Range::positive(1e5)),
    ] {
        if !range.contains(v) {
            return Err(Error::value(k, range.reason(v)));
        }
    }
    Ok(())
}

/// The hindcast as CSV text (`time,hs_m,tp_s`, header comments saying it is synthetic).
/// Refused when a generated Hs leaves the range of a sea state's (as written, to the
/// millimetre: (0, 30] m) or a Tp that of a period ((0, 100] s): never clamped.
pub fn synth_hindcast_csv(s: &HindcastSpec) -> Result<String> {
    check_spec(s)?;
    let t0 = utc_seconds(s.start_year, 1, 1, 0, 0, 0)?;
    let t1 = utc_seconds(s.start_year + s.years as i64, 1, 1, 0, 0, 0)?;
    let n = ((t1 - t0) / 3600) as usize;
    let phi = (-1.0 / s.persistence_h).exp();
    let kick = (1.0 - phi * phi).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let mut out = String::with_capacity(n * 40 + 512);
    out.push_str(&format!(
        "# SYNTHETIC hourly hindcast (not measured data), written by `wavepump synth-hindcast`:\n\
         # {} years from {}-01-01, seed {}, median Hs {} m, seasonal amplitude {}, sigma {}, persistence {} h.\n\
         # ln Hs = seasonal mean + AR(1); Tp = 6.0 Hs^0.33 exp(AR(1)). See src/sea/hindcast.rs.\n\
         time,hs_m,tp_s\n",
        s.years, s.start_year, s.seed, s.hs_median_m, s.seasonal_amplitude, s.sigma, s.persistence_h
    ));
    let (mut x, mut z) = (0.0f64, 0.0f64);
    for i in 0..n {
        let e: f64 = StandardNormal.sample(&mut rng);
        let u: f64 = StandardNormal.sample(&mut rng);
        x = if i == 0 {
            s.sigma * e
        } else {
            phi * x + s.sigma * kick * e
        };
        z = if i == 0 {
            0.08 * u
        } else {
            phi * z + 0.08 * kick * u
        };
        let t = t0 + 3600 * i as i64;
        let day = (t - t0) as f64 / 86_400.0 % 365.25;
        let mean = s.hs_median_m.ln()
            + s.seasonal_amplitude * (2.0 * std::f64::consts::PI * (day - 15.0) / 365.25).cos();
        let hs = (mean + x).exp();
        let tp = 6.0 * hs.powf(0.33) * z.exp();
        if !((0.0005..=MAX_HS_M).contains(&hs) && (0.005..=MAX_TP_S).contains(&tp)) {
            return Err(Error::value(
                "--hs-median-m",
                format!(
                    "the generated sea at {} has Hs {hs:.4e} m, Tp {tp:.4e} s, outside (0, {MAX_HS_M}] m, \
                     (0, {MAX_TP_S}] s as written: lower --sigma or --seasonal-amplitude, or move \
                     --hs-median-m",
                    format_iso8601(t)
                ),
            ));
        }
        out.push_str(&format!("{},{hs:.3},{tp:.2}\n", format_iso8601(t)));
    }
    Ok(out)
}

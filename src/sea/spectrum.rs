//! The sampled one-sided wave spectrum and the parametric JONSWAP / Pierson-Moskowitz forms.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// A sampled one-sided variance-density spectrum of surface elevation.
///
/// Invariants (checked by [`Spectrum::new`]): the three vectors have the same non-zero
/// length; frequencies are finite, strictly positive and strictly increasing; densities are
/// finite and non-negative; bin widths are finite and strictly positive.
///
/// The spectrum is treated as a set of bins: bin `i` is centred (nominally) on
/// `freq_hz[i]`, has width `bin_width_hz[i]` and carries variance
/// `density_m2_hz[i] * bin_width_hz[i]` (m^2). The spectral moments are Riemann sums over
/// the bins ([`Spectrum::moment`]), the one law every metric of [`crate::sea::metrics`] and
/// every range check here builds on.
///
/// **Bin-width convention** when the widths are not given (see [`mhkit_bin_widths`]):
/// MHKiT's — bin 0 has width `f1 - f0`, bin `i >= 1` has the backward difference
/// `f_i - f_{i-1}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "RawSpectrum")]
pub struct Spectrum {
    freq_hz: Vec<f64>,
    density_m2_hz: Vec<f64>,
    bin_width_hz: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpectrum {
    freq_hz: Vec<f64>,
    density_m2_hz: Vec<f64>,
    #[serde(default)]
    bin_width_hz: Option<Vec<f64>>,
}

impl TryFrom<RawSpectrum> for Spectrum {
    type Error = Error;
    fn try_from(r: RawSpectrum) -> Result<Self> {
        Spectrum::new(r.freq_hz, r.density_m2_hz, r.bin_width_hz)
    }
}

/// MHKiT's bin-width convention for a frequency vector without explicit widths:
/// `df_0 = f_1 - f_0`, `df_i = f_i - f_{i-1}` for `i >= 1`
/// (MHKiT-Python `mhkit.wave.resource.frequency_moment`, which uses `np.diff` and repeats
/// the first difference). With fewer than two frequencies there is no difference to take
/// and an empty vector is returned.
pub fn mhkit_bin_widths(freq_hz: &[f64]) -> Vec<f64> {
    if freq_hz.len() < 2 {
        return Vec::new();
    }
    let mut w = Vec::with_capacity(freq_hz.len());
    w.push(freq_hz[1] - freq_hz[0]);
    for i in 1..freq_hz.len() {
        w.push(freq_hz[i] - freq_hz[i - 1]);
    }
    w
}

/// A uniform frequency grid of `n` points from `f_min_hz` to `f_max_hz` inclusive.
///
/// Errors when `n < 2`, the bounds are not finite, `f_min_hz <= 0` or `f_max_hz <= f_min_hz`.
pub fn uniform_grid(f_min_hz: f64, f_max_hz: f64, n: usize) -> Result<Vec<f64>> {
    if n < 2 {
        return Err(Error::value(
            "n",
            format!("need at least 2 points, got {n}"),
        ));
    }
    if !(f_min_hz.is_finite() && f_min_hz > 0.0) {
        return Err(Error::value(
            "f_min_hz",
            format!("must be finite and positive, got {f_min_hz}"),
        ));
    }
    if !(f_max_hz.is_finite() && f_max_hz > f_min_hz) {
        return Err(Error::value(
            "f_max_hz",
            format!("must be finite and above f_min_hz = {f_min_hz}, got {f_max_hz}"),
        ));
    }
    let step = (f_max_hz - f_min_hz) / (n - 1) as f64;
    Ok((0..n)
        .map(|i| {
            if i == n - 1 {
                f_max_hz
            } else {
                f_min_hz + step * i as f64
            }
        })
        .collect())
}

/// The DNV-RP-C205 (sec. 3.5.5.5) default peak-enhancement factor:
///
/// ```text
/// gamma = 5                              if Tp/sqrt(Hs) <= 3.6
/// gamma = exp(5.75 - 1.15 Tp/sqrt(Hs))   if 3.6 < Tp/sqrt(Hs) < 5
/// gamma = 1                              if Tp/sqrt(Hs) >= 5
/// ```
/// with Tp in s and Hs in m.
pub fn dnv_default_gamma(hs_m: f64, tp_s: f64) -> f64 {
    let r = tp_s / hs_m.sqrt();
    if r <= 3.6 {
        5.0
    } else if r >= 5.0 {
        1.0
    } else {
        (5.75 - 1.15 * r).exp()
    }
}

/// The peak period of the JONSWAP of height `hs_m` whose energy period Te = m-1/m0, sampled
/// on `freq_hz` (MHKiT bin widths), is `te_s`; `gamma` `None` = the DNV default at that peak
/// period. Returns (Tp, gamma used).
///
/// The relation Te/Tp is a function of gamma alone on a continuous frequency axis (the
/// JONSWAP shape scales with f/fp): 0.8572 for gamma = 1 (Pierson-Moskowitz, Gamma(5/4) /
/// 1.25^(1/4)), about 0.90 for gamma = 3.3 (IEC TS 62600-101 sec. 6.3.2). It is evaluated
/// here numerically from the spectrum's moments on the grid itself, by the iteration
/// Tp <- Tp Te / Te(Tp) from Tp = Te / 0.8572, so that the record's own Te matches `te_s` to
/// 1e-12 relative. Errors: no convergence in 60 steps, or Tp leaving (0, [`MAX_TP_S`]].
pub fn jonswap_tp_for_te(
    hs_m: f64,
    te_s: f64,
    gamma: Option<f64>,
    freq_hz: &[f64],
) -> Result<(f64, f64)> {
    check_hs_tp(hs_m, te_s)?;
    let pm_ratio = 0.857_2;
    let mut tp = te_s / pm_ratio;
    for _ in 0..60 {
        if !(tp > 0.0 && tp <= MAX_TP_S) {
            break;
        }
        let j = Spectrum::jonswap(hs_m, tp, gamma, false, freq_hz, None)?;
        let te = j.spectrum.te_s();
        if (te - te_s).abs() <= 1e-12 * te_s {
            return Ok((tp, j.gamma));
        }
        tp *= te_s / te;
    }
    Err(Error::value(
        "te_s",
        format!(
            "no JONSWAP of Hs {hs_m} m with a peak period in (0, {MAX_TP_S}] s has Te {te_s} s \
             on the frequency grid"
        ),
    ))
}

/// A JONSWAP spectrum together with the peak-enhancement factor actually used.
#[derive(Debug, Clone, PartialEq)]
pub struct Jonswap {
    /// The sampled spectrum.
    pub spectrum: Spectrum,
    /// The peak-enhancement factor used (given, or the DNV default).
    pub gamma: f64,
    /// `true` when `gamma` was not given and [`dnv_default_gamma`] supplied it.
    pub gamma_defaulted: bool,
}

fn check_hs_tp(hs_m: f64, tp_s: f64) -> Result<()> {
    if !(hs_m.is_finite() && hs_m > 0.0) {
        return Err(Error::value(
            "hs_m",
            format!("must be finite and positive, got {hs_m}"),
        ));
    }
    if !(tp_s.is_finite() && tp_s > 0.0) {
        return Err(Error::value(
            "tp_s",
            format!("must be finite and positive, got {tp_s}"),
        ));
    }
    Ok(())
}

/// Check that a peak-enhancement factor is within the range `[1, 10]` covered by the
/// A_gamma normalisation (DNV-RP-C205 sec. 3.5.5.3 recommends 1 <= gamma <= 7; IEC TS
/// 62600-2 quotes 1..10 for the fit).
pub fn check_gamma(gamma: f64) -> Result<()> {
    if !(gamma.is_finite() && (1.0..=10.0).contains(&gamma)) {
        return Err(Error::value(
            "gamma",
            format!("must be within [1, 10], got {gamma}"),
        ));
    }
    Ok(())
}

/// Pierson-Moskowitz density at one frequency (IEC TS 62600-2 Annex, DNV-RP-C205 eq. 3.5.5.1
/// in frequency form):
///
/// ```text
/// S_PM(f) = (5/16) Hs^2 fp^4 f^-5 exp(-(5/4) (fp/f)^4),   fp = 1/Tp
/// ```
fn pm_density(hs_m: f64, fp_hz: f64, f_hz: f64) -> f64 {
    let r4 = (fp_hz / f_hz).powi(4);
    5.0 / 16.0 * hs_m * hs_m * fp_hz.powi(4) * f_hz.powi(-5) * (-1.25 * r4).exp()
}

/// Largest significant wave height of a sea state [m] (the largest measured are about 20 m):
/// the range of a parametric `hs_m` and the bound on a measured spectrum's Hm0.
pub const MAX_HS_M: f64 = 30.0;

/// Largest peak (or energy) period of a sea state [s].
pub const MAX_TP_S: f64 = 100.0;

/// Highest frequency a measured spectrum may give [Hz] (waves of 0.1 s; buoys report up to
/// about 0.5 Hz).
pub const MAX_MEASURED_FREQ_HZ: f64 = 10.0;

/// Largest spectral density a measured spectrum may give [m^2/Hz] (a JONSWAP of Hs 30 m,
/// Tp 25 s and gamma 10 peaks near 6e3 m^2/Hz).
pub const MAX_MEASURED_DENSITY_M2_HZ: f64 = 1e4;

/// The sample points of a spectrum: at least one frequency, finite, positive and strictly
/// increasing, and one finite non-negative density per frequency.
fn check_samples(freq_hz: &[f64], density_m2_hz: &[f64]) -> Result<()> {
    if freq_hz.is_empty() {
        return Err(Error::value("freq_hz", "spectrum has no frequencies"));
    }
    if density_m2_hz.len() != freq_hz.len() {
        return Err(Error::value(
            "density_m2_hz",
            format!(
                "length {} differs from freq_hz length {}",
                density_m2_hz.len(),
                freq_hz.len()
            ),
        ));
    }
    for (i, &f) in freq_hz.iter().enumerate() {
        if !(f.is_finite() && f > 0.0) {
            return Err(Error::value(
                format!("freq_hz[{i}]"),
                format!("must be finite and positive, got {f}"),
            ));
        }
        if i > 0 && f <= freq_hz[i - 1] {
            return Err(Error::value(
                format!("freq_hz[{i}]"),
                format!(
                    "frequencies must increase strictly, got {f} after {}",
                    freq_hz[i - 1]
                ),
            ));
        }
    }
    for (i, &s) in density_m2_hz.iter().enumerate() {
        if !(s.is_finite() && s >= 0.0) {
            return Err(Error::value(
                format!("density_m2_hz[{i}]"),
                format!("must be finite and non-negative, got {s}"),
            ));
        }
    }
    Ok(())
}

/// The bin widths of a spectrum on `freq_hz`: those given (one per frequency), else MHKiT's
/// ([`mhkit_bin_widths`], which needs two frequencies); each finite and positive.
fn bin_widths_of(freq_hz: &[f64], given: Option<Vec<f64>>) -> Result<Vec<f64>> {
    let bin_width_hz = match given {
        Some(w) => {
            if w.len() != freq_hz.len() {
                return Err(Error::value(
                    "bin_width_hz",
                    format!(
                        "length {} differs from freq_hz length {}",
                        w.len(),
                        freq_hz.len()
                    ),
                ));
            }
            w
        }
        None => {
            if freq_hz.len() < 2 {
                return Err(Error::value(
                    "bin_width_hz",
                    "a single-frequency spectrum needs explicit bin widths",
                ));
            }
            mhkit_bin_widths(freq_hz)
        }
    };
    for (i, &w) in bin_width_hz.iter().enumerate() {
        if !(w.is_finite() && w > 0.0) {
            return Err(Error::value(
                format!("bin_width_hz[{i}]"),
                format!("must be finite and positive, got {w}"),
            ));
        }
    }
    Ok(bin_width_hz)
}

impl Spectrum {
    /// Build and validate a spectrum. `bin_width_hz = None` applies MHKiT's convention
    /// ([`mhkit_bin_widths`]); a single-frequency spectrum then needs explicit widths.
    pub fn new(
        freq_hz: Vec<f64>,
        density_m2_hz: Vec<f64>,
        bin_width_hz: Option<Vec<f64>>,
    ) -> Result<Self> {
        check_samples(&freq_hz, &density_m2_hz)?;
        let bin_width_hz = bin_widths_of(&freq_hz, bin_width_hz)?;
        Ok(Spectrum {
            freq_hz,
            density_m2_hz,
            bin_width_hz,
        })
    }

    /// [`Spectrum::new`] for a measured spectrum (NDBC, CSV): its frequencies at most
    /// [`MAX_MEASURED_FREQ_HZ`], its densities at most [`MAX_MEASURED_DENSITY_M2_HZ`], its
    /// Hm0 = 4 sqrt(m0) at most [`MAX_HS_M`] and its energy and peak periods at most
    /// [`MAX_TP_S`], so that a
    /// typing error (a density of 1e200) is refused at the file rather than carried into the
    /// study's sizes and bins.
    pub fn measured(
        freq_hz: Vec<f64>,
        density_m2_hz: Vec<f64>,
        bin_width_hz: Option<Vec<f64>>,
    ) -> Result<Self> {
        let s = Spectrum::new(freq_hz, density_m2_hz, bin_width_hz)?;
        let f_max = s.freq_hz[s.freq_hz.len() - 1];
        if f_max > MAX_MEASURED_FREQ_HZ {
            return Err(Error::value(
                "freq_hz",
                format!(
                    "a measured spectrum's frequencies must be at most {MAX_MEASURED_FREQ_HZ} Hz, got {f_max}"
                ),
            ));
        }
        let hm0 = s.hm0_m();
        if !(hm0 <= MAX_HS_M) {
            return Err(Error::value(
                "density_m2_hz",
                format!("the spectrum's Hm0 = 4 sqrt(m0) is {hm0:.4e} m, above {MAX_HS_M} m"),
            ));
        }
        if let Some(i) = s
            .density_m2_hz
            .iter()
            .position(|&d| d > MAX_MEASURED_DENSITY_M2_HZ)
        {
            return Err(Error::value(
                format!("density_m2_hz[{i}]"),
                format!(
                    "a measured density must be at most {MAX_MEASURED_DENSITY_M2_HZ} m^2/Hz, got {}",
                    s.density_m2_hz[i]
                ),
            ));
        }
        let te = s.te_s();
        if hm0 > 0.0 && !(te <= MAX_TP_S) {
            return Err(Error::value(
                "freq_hz",
                format!(
                    "the spectrum's energy period Te = m-1/m0 is {te:.4e} s, above {MAX_TP_S} s"
                ),
            ));
        }
        let tp = s.tp_s();
        if hm0 > 0.0 && !(tp <= MAX_TP_S) {
            return Err(Error::value(
                "freq_hz",
                format!("the spectrum's peak period Tp = 1/f_p is {tp:.4e} s, above {MAX_TP_S} s"),
            ));
        }
        Ok(s)
    }

    /// JONSWAP spectrum on the frequency grid `freq_hz` (IEC TS 62600-2 Annex;
    /// DNV-RP-C205 sec. 3.5.5):
    ///
    /// ```text
    /// S_J(f) = A_gamma S_PM(f) gamma^exp(-(f - fp)^2 / (2 sigma^2 fp^2))
    /// A_gamma = 1 - 0.287 ln(gamma)
    /// sigma = 0.07 for f <= fp, 0.09 for f > fp
    /// ```
    ///
    /// with `S_PM` the Pierson-Moskowitz form of [`Spectrum::pierson_moskowitz`].
    /// A_gamma is an approximation: the resulting Hm0 is within about 1 % of `hs_m` for
    /// gamma in [1, 7]. With `renormalise = true` the density is then scaled so that
    /// m0 = Hs^2/16 exactly on the given grid (with the bin widths of `bin_width_hz`,
    /// or MHKiT's convention when `None`).
    ///
    /// `gamma = None` uses the DNV default ([`dnv_default_gamma`]); the value used is
    /// returned in [`Jonswap::gamma`]. Errors: `hs_m` or `tp_s` not positive, gamma outside
    /// [1, 10], invalid grid.
    pub fn jonswap(
        hs_m: f64,
        tp_s: f64,
        gamma: Option<f64>,
        renormalise: bool,
        freq_hz: &[f64],
        bin_width_hz: Option<Vec<f64>>,
    ) -> Result<Jonswap> {
        check_hs_tp(hs_m, tp_s)?;
        let (gamma, gamma_defaulted) = match gamma {
            Some(g) => (g, false),
            None => (dnv_default_gamma(hs_m, tp_s), true),
        };
        check_gamma(gamma)?;
        let fp = 1.0 / tp_s;
        let a_gamma = 1.0 - 0.287 * gamma.ln();
        let density: Vec<f64> = freq_hz
            .iter()
            .map(|&f| {
                if f.is_nan() || f <= 0.0 {
                    return f64::NAN; // rejected by Spectrum::new with a clear message
                }
                let sigma = if f <= fp { 0.07 } else { 0.09 };
                let shape = (-(f - fp).powi(2) / (2.0 * sigma * sigma * fp * fp)).exp();
                a_gamma * pm_density(hs_m, fp, f) * gamma.powf(shape)
            })
            .collect();
        let mut spectrum = Spectrum::new(freq_hz.to_vec(), density, bin_width_hz)?;
        if renormalise {
            let m0 = spectrum.variance_m2();
            if m0 > 0.0 {
                let k = hs_m * hs_m / 16.0 / m0;
                spectrum.density_m2_hz.iter_mut().for_each(|s| *s *= k);
            }
        }
        Ok(Jonswap {
            spectrum,
            gamma,
            gamma_defaulted,
        })
    }

    /// Pierson-Moskowitz spectrum on the grid `freq_hz` (IEC TS 62600-2 Annex;
    /// DNV-RP-C205 eq. 3.5.5.1):
    ///
    /// ```text
    /// S_PM(f) = (5/16) Hs^2 fp^4 f^-5 exp(-(5/4) (fp/f)^4),   fp = 1/Tp
    /// ```
    ///
    /// Equal to [`Spectrum::jonswap`] with gamma = 1 (then A_gamma = 1).
    pub fn pierson_moskowitz(
        hs_m: f64,
        tp_s: f64,
        freq_hz: &[f64],
        bin_width_hz: Option<Vec<f64>>,
    ) -> Result<Spectrum> {
        check_hs_tp(hs_m, tp_s)?;
        let fp = 1.0 / tp_s;
        let density = freq_hz
            .iter()
            .map(|&f| {
                if f > 0.0 {
                    pm_density(hs_m, fp, f)
                } else {
                    f64::NAN
                }
            })
            .collect();
        Spectrum::new(freq_hz.to_vec(), density, bin_width_hz)
    }

    /// Frequencies (Hz), strictly increasing.
    pub fn freq_hz(&self) -> &[f64] {
        &self.freq_hz
    }

    /// Variance densities (m^2/Hz).
    pub fn density_m2_hz(&self) -> &[f64] {
        &self.density_m2_hz
    }

    /// Bin widths (Hz).
    pub fn bin_width_hz(&self) -> &[f64] {
        &self.bin_width_hz
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.freq_hz.len()
    }

    /// Always `false` for a validated spectrum; provided for API completeness.
    pub fn is_empty(&self) -> bool {
        self.freq_hz.is_empty()
    }

    /// Zeroth moment m0 = sum S_i df_i (m^2), the variance of the surface elevation.
    pub fn variance_m2(&self) -> f64 {
        self.moment(0)
    }

    /// Spectral moment of order `n` (IEC TS 62600-101 sec. 6.3; MHKiT `frequency_moment`):
    ///
    /// ```text
    /// m_n = sum_i S_i f_i^n df_i
    /// ```
    pub fn moment(&self, n: i32) -> f64 {
        self.freq_hz
            .iter()
            .zip(&self.density_m2_hz)
            .zip(&self.bin_width_hz)
            .map(|((f, d), w)| d * f.powi(n) * w)
            .sum()
    }

    /// Hm0 = 4 sqrt(m0) (m), IEC TS 62600-101 sec. 6.3.
    pub fn hm0_m(&self) -> f64 {
        4.0 * self.moment(0).sqrt()
    }

    /// Energy period Te = m_-1/m0 (s), IEC TS 62600-101 sec. 6.3.
    pub fn te_s(&self) -> f64 {
        self.moment(-1) / self.moment(0)
    }

    /// Peak period Tp = 1/f_p (s), f_p the frequency of the largest density; ties resolve to
    /// the lowest such frequency (as `pandas.idxmax` in MHKiT `peak_period`).
    pub fn tp_s(&self) -> f64 {
        let d = &self.density_m2_hz;
        let mut imax = 0;
        for i in 1..d.len() {
            if d[i] > d[imax] {
                imax = i;
            }
        }
        1.0 / self.freq_hz[imax]
    }

    /// Density at `f_hz` by linear interpolation between the sample points; zero outside
    /// `[freq_hz[0], freq_hz[last]]` (a single-point spectrum gives its density only at
    /// exactly that frequency).
    pub fn density_at(&self, f_hz: f64) -> f64 {
        let f = &self.freq_hz;
        let n = f.len();
        if !(f_hz >= f[0] && f_hz <= f[n - 1]) {
            return 0.0;
        }
        // first index with f[i] >= f_hz
        let i = f.partition_point(|&x| x < f_hz);
        self.interpolated(i, f_hz)
    }

    /// The density at `f_hz` inside the range, `i` the first index with `f[i] >= f_hz`.
    fn interpolated(&self, i: usize, f_hz: f64) -> f64 {
        let f = &self.freq_hz;
        if f[i] == f_hz {
            return self.density_m2_hz[i];
        }
        let (f0, f1) = (f[i - 1], f[i]);
        let (s0, s1) = (self.density_m2_hz[i - 1], self.density_m2_hz[i]);
        s0 + (s1 - s0) * (f_hz - f0) / (f1 - f0)
    }

    /// [`Spectrum::density_at`] at `k df_hz` for every `k` in `bins`, in one sweep (the
    /// same values bit for bit, without a search per frequency).
    pub fn density_on_bins(&self, df_hz: f64, bins: std::ops::Range<usize>) -> Vec<f64> {
        let f = &self.freq_hz;
        let (lo, hi) = (f[0], f[f.len() - 1]);
        let mut i = 0;
        bins.map(|k| {
            let f_hz = k as f64 * df_hz;
            if !(f_hz >= lo && f_hz <= hi) {
                return 0.0;
            }
            while f[i] < f_hz {
                i += 1;
            }
            self.interpolated(i, f_hz)
        })
        .collect()
    }

    /// A copy with every density multiplied by `factor` (which must be finite and
    /// non-negative).
    pub fn scaled(&self, factor: f64) -> Result<Spectrum> {
        if !(factor.is_finite() && factor >= 0.0) {
            return Err(Error::value(
                "factor",
                format!("must be finite and non-negative, got {factor}"),
            ));
        }
        let mut s = self.clone();
        s.density_m2_hz.iter_mut().for_each(|d| *d *= factor);
        Ok(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation() {
        assert!(Spectrum::new(vec![0.1, 0.2], vec![1.0, -1.0], None).is_err());
        assert!(Spectrum::new(vec![0.2, 0.1], vec![1.0, 1.0], None).is_err());
        assert!(Spectrum::new(vec![0.1, 0.2], vec![1.0, f64::NAN], None).is_err());
        assert!(Spectrum::new(vec![0.1], vec![1.0], None).is_err());
        assert!(Spectrum::new(vec![0.1], vec![1.0], Some(vec![0.01])).is_ok());
        let s = Spectrum::new(vec![0.1, 0.2, 0.4], vec![1.0, 2.0, 0.0], None).unwrap();
        assert_eq!(s.bin_width_hz(), &[0.1, 0.1, 0.2][..]);
        assert_eq!(s.density_at(0.15), 1.5);
        assert_eq!(s.density_at(0.05), 0.0);
        assert_eq!(s.density_at(0.5), 0.0);
        assert_eq!(s.density_at(0.4), 0.0);
        assert_eq!(s.density_at(0.2), 2.0);
    }

    #[test]
    fn gamma_rules() {
        assert_eq!(dnv_default_gamma(4.0, 7.0), 5.0);
        assert_eq!(dnv_default_gamma(1.0, 12.0), 1.0);
        let g = dnv_default_gamma(4.0, 8.0);
        assert!((g - (5.75f64 - 1.15 * 4.0).exp()).abs() < 1e-12);
        let grid = uniform_grid(0.02, 1.0, 50).unwrap();
        assert!(Spectrum::jonswap(1.0, 8.0, Some(0.5), false, &grid, None).is_err());
        assert!(Spectrum::jonswap(1.0, 8.0, Some(11.0), false, &grid, None).is_err());
        assert!(Spectrum::jonswap(0.0, 8.0, None, false, &grid, None).is_err());
        assert!(Spectrum::jonswap(1.0, -8.0, None, false, &grid, None).is_err());
        let j = Spectrum::jonswap(4.0, 8.0, None, false, &grid, None).unwrap();
        assert!(j.gamma_defaulted);
        assert_eq!(j.gamma, g);
    }
}

//! Spectral moments and the IEC TS 62600-101 resource parameters.
//!
//! All moments are Riemann sums over the spectrum's bins,
//!
//! ```text
//! m_n = sum_i S_i f_i^n df_i        (IEC TS 62600-101 sec. 6.3; MHKiT frequency_moment)
//! ```
//!
//! with `df_i` the spectrum's `bin_width_hz`. When a spectrum is built without explicit
//! widths, MHKiT's convention applies: `df_0 = f_1 - f_0`, `df_i = f_i - f_{i-1}` (see
//! [`crate::sea::spectrum::mhkit_bin_widths`]). With that convention (or with the widths
//! stored in MHKiT's validation data) the results match MHKiT-Python to round-off.

use std::f64::consts::PI;

use crate::error::{Error, Result};
use crate::sea::spectrum::Spectrum;

/// Standard gravity used by default (m/s^2), as in MHKiT.
pub const G_M_S2: f64 = 9.81;
/// Sea-water density used by default (kg/m^3), IEC TS 62600-101.
pub const RHO_SEAWATER_KG_M3: f64 = 1025.0;

/// The standard set of spectral parameters of one spectrum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpectralMetrics {
    /// m_-2 (m^2 s^2).
    pub m_minus2: f64,
    /// m_-1 (m^2 s).
    pub m_minus1: f64,
    /// m_0 (m^2).
    pub m0: f64,
    /// m_1 (m^2/s).
    pub m1: f64,
    /// m_2 (m^2/s^2).
    pub m2: f64,
    /// m_4 (m^2/s^4).
    pub m4: f64,
    /// Spectral significant wave height Hm0 = 4 sqrt(m0) (m).
    pub hm0_m: f64,
    /// Energy period Te = m_-1/m0 (s).
    pub te_s: f64,
    /// Mean zero-crossing period T02 = sqrt(m0/m2) (s).
    pub t02_s: f64,
    /// Peak period Tp = 1/f_p, f_p the (first) frequency of the largest density (s).
    pub tp_s: f64,
    /// Spectral width epsilon_0 = sqrt(m0 m_-2 / m_-1^2 - 1) (dimensionless).
    pub epsilon0: f64,
}

/// Spectral moment of order `n`, m_n = sum_i S_i f_i^n df_i (IEC TS 62600-101; MHKiT
/// `frequency_moment`); the law is [`Spectrum::moment`].
pub fn moment(s: &Spectrum, n: i32) -> f64 {
    s.moment(n)
}

/// Hm0 = 4 sqrt(m0) (m), IEC TS 62600-101 sec. 6.3 ([`Spectrum::hm0_m`]).
pub fn hm0_m(s: &Spectrum) -> f64 {
    s.hm0_m()
}

/// Energy period Te = m_-1/m0 (s), IEC TS 62600-101 sec. 6.3 ([`Spectrum::te_s`]).
pub fn te_s(s: &Spectrum) -> f64 {
    s.te_s()
}

/// Mean zero-crossing period T02 = sqrt(m0/m2) (s) (MHKiT `average_zero_crossing_period`).
pub fn t02_s(s: &Spectrum) -> f64 {
    (moment(s, 0) / moment(s, 2)).sqrt()
}

/// Peak period Tp = 1/f_p (s), f_p the frequency of the largest density, the lowest on a
/// tie (MHKiT `peak_period`; [`Spectrum::tp_s`]).
pub fn tp_s(s: &Spectrum) -> f64 {
    s.tp_s()
}

/// Spectral width epsilon_0 = sqrt(m0 m_-2 / m_-1^2 - 1) (IEC TS 62600-101 sec. 6.3;
/// MHKiT `spectral_width`, which computes exactly this expression).
pub fn spectral_width(s: &Spectrum) -> f64 {
    let m0 = moment(s, 0);
    let mm1 = moment(s, -1);
    let mm2 = moment(s, -2);
    (m0 * mm2 / (mm1 * mm1) - 1.0).max(0.0).sqrt()
}

impl SpectralMetrics {
    /// Compute all metrics of `s`.
    pub fn of(s: &Spectrum) -> SpectralMetrics {
        let m_minus2 = moment(s, -2);
        let m_minus1 = moment(s, -1);
        let m0 = moment(s, 0);
        let m1 = moment(s, 1);
        let m2 = moment(s, 2);
        let m4 = moment(s, 4);
        SpectralMetrics {
            m_minus2,
            m_minus1,
            m0,
            m1,
            m2,
            m4,
            hm0_m: 4.0 * m0.sqrt(),
            te_s: m_minus1 / m0,
            t02_s: (m0 / m2).sqrt(),
            tp_s: tp_s(s),
            epsilon0: (m0 * m_minus2 / (m_minus1 * m_minus1) - 1.0)
                .max(0.0)
                .sqrt(),
        }
    }
}

impl Spectrum {
    /// All standard metrics, see [`SpectralMetrics`].
    pub fn metrics(&self) -> SpectralMetrics {
        SpectralMetrics::of(self)
    }
}

/// Deep-water omnidirectional wave power per metre of crest (W/m),
/// IEC TS 62600-101 sec. 6.3 / MHKiT `energy_flux(deep=True)`:
///
/// ```text
/// J = rho g^2 / (64 pi) Hm0^2 Te
/// ```
pub fn wave_power_deep_w_m(s: &Spectrum, rho_kg_m3: f64, g_m_s2: f64) -> f64 {
    let hm0 = hm0_m(s);
    rho_kg_m3 * g_m_s2 * g_m_s2 / (64.0 * PI) * hm0 * hm0 * te_s(s)
}

/// Wave number k (rad/m) of frequency `f_hz` in water of depth `depth_m` from the linear
/// dispersion relation (DNV-RP-C205 eq. 3.2.2.8; IEC TS 62600-101 sec. 6.3)
///
/// ```text
/// omega^2 = g k tanh(k h),   omega = 2 pi f
/// ```
///
/// solved by Newton's method from the deep-water guess k0 = omega^2/g (for shallow water
/// the start max(k0, omega/sqrt(g h)) is used), to a relative change below 1e-14.
/// `depth_m = f64::INFINITY` returns the deep-water value.
pub fn wave_number_rad_m(f_hz: f64, depth_m: f64, g_m_s2: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    let k0 = w * w / g_m_s2;
    if depth_m.is_infinite() || k0 * depth_m > 20.0 {
        // tanh(kh) = 1 to better than 1e-17
        return k0;
    }
    let mut k = k0.max(w / (g_m_s2 * depth_m).sqrt());
    for _ in 0..100 {
        let kh = k * depth_m;
        let t = kh.tanh();
        let f = g_m_s2 * k * t - w * w;
        let sech2 = 1.0 - t * t;
        let df = g_m_s2 * (t + kh * sech2);
        let dk = f / df;
        k -= dk;
        if dk.abs() <= 1e-14 * k {
            break;
        }
    }
    k
}

/// Group velocity c_g (m/s) of linear waves of frequency `f_hz` in depth `depth_m`
/// (DNV-RP-C205 sec. 3.2.2):
///
/// ```text
/// c_g = (omega/k) * (1/2) (1 + 2 k h / sinh(2 k h))
/// ```
pub(crate) fn group_velocity_m_s(f_hz: f64, depth_m: f64, g_m_s2: f64) -> f64 {
    let w = 2.0 * PI * f_hz;
    let k = wave_number_rad_m(f_hz, depth_m, g_m_s2);
    let kh2 = 2.0 * k * depth_m;
    let n = if depth_m.is_infinite() || kh2 > 700.0 {
        0.5
    } else {
        0.5 * (1.0 + kh2 / kh2.sinh())
    };
    w / k * n
}

/// Omnidirectional wave power per metre of crest in finite depth (W/m),
/// IEC TS 62600-101 sec. 6.3 / MHKiT `energy_flux(deep=False)`:
///
/// ```text
/// J = sum_i rho g S_i df_i c_g(f_i, h)
/// ```
///
/// Errors when `depth_m` is not positive (use `f64::INFINITY` for deep water, which
/// differs from [`wave_power_deep_w_m`] only in that the latter uses the Hm0/Te formula).
pub fn wave_power_w_m(s: &Spectrum, depth_m: f64, rho_kg_m3: f64, g_m_s2: f64) -> Result<f64> {
    if depth_m.is_nan() || depth_m <= 0.0 {
        return Err(Error::value(
            "depth_m",
            format!("must be positive (or infinite), got {depth_m}"),
        ));
    }
    if !(rho_kg_m3.is_finite() && rho_kg_m3 > 0.0) {
        return Err(Error::value(
            "rho_kg_m3",
            format!("must be finite and positive, got {rho_kg_m3}"),
        ));
    }
    if !(g_m_s2.is_finite() && g_m_s2 > 0.0) {
        return Err(Error::value(
            "g_m_s2",
            format!("must be finite and positive, got {g_m_s2}"),
        ));
    }
    Ok(s.freq_hz()
        .iter()
        .zip(s.density_m2_hz())
        .zip(s.bin_width_hz())
        .map(|((&f, &d), &w)| rho_kg_m3 * g_m_s2 * d * w * group_velocity_m_s(f, depth_m, g_m_s2))
        .sum())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dispersion_limits() {
        let g = 9.81;
        // deep water: k = omega^2/g
        let k = wave_number_rad_m(0.1, 1e4, g);
        let w = 2.0 * PI * 0.1;
        assert!((k - w * w / g).abs() / k < 1e-12);
        // shallow water: omega = k sqrt(g h)
        let h = 0.5;
        let k = wave_number_rad_m(0.01, h, g);
        assert!((w / 10.0 / k - (g * h).sqrt()).abs() / (g * h).sqrt() < 1e-3);
        // dispersion residual
        for &(f, h) in &[(0.05, 10.0), (0.2, 3.0), (0.5, 50.0)] {
            let k = wave_number_rad_m(f, h, g);
            let w = 2.0 * PI * f;
            assert!((g * k * (k * h).tanh() - w * w).abs() < 1e-12 * w * w);
        }
    }
}

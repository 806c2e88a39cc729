//! The phi functions of exponential integrators: phi_k(z) = sum_j z^j / (j + k)!.
//!
//! phi_0 = e^z, phi_{k+1}(z) = (phi_k(z) - 1/k!) / z. The recurrence is used for z < -0.5
//! (the stiff side, where it is well conditioned) and a Taylor series near zero.
//! Source: Hochbruck and Ostermann, Exponential integrators, Acta Numerica 19 (2010) 209-286.

/// Taylor coefficients 2!/(j+3)! of 2 phi3, j = 0..8 (|z| < 0.1: truncation below 1e-17).
const PHI3_SERIES: [f64; 9] = [
    1.0 / 3.0,
    1.0 / 12.0,
    1.0 / 60.0,
    1.0 / 360.0,
    1.0 / 2520.0,
    1.0 / 20160.0,
    1.0 / 181440.0,
    1.0 / 1814400.0,
    1.0 / 19958400.0,
];

/// (phi1, phi2, phi3) at z, and e^z.
///
/// For |z| >= 0.1 the recurrence (one division); rounding grows like 1/|z|^3 relative to
/// phi3, below 1e-13 at |z| = 0.1. Nearer zero a 9-term Taylor series.
#[inline]
pub(crate) fn phi123(z: f64) -> (f64, f64, f64, f64) {
    let phi = Phi::at(z);
    (phi.p1, phi.p2, phi.p3, phi.e)
}

/// [`phi123`] at z with what its recurrence computed on the way: 1/z (`None` where the
/// series was taken), so that a caller continuing the recurrence at the same z (the energy
/// ledger's moments, [`super::moments`]) needs neither the exponential nor the division again.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Phi {
    /// The argument.
    pub(crate) z: f64,
    pub(crate) p1: f64,
    pub(crate) p2: f64,
    pub(crate) p3: f64,
    /// e^z.
    pub(crate) e: f64,
    /// 1/z when the recurrence was taken (|z| >= 0.1).
    pub(crate) inv_z: Option<f64>,
}

impl Phi {
    /// The values of [`phi123`] at z (the same arithmetic).
    #[inline]
    pub(crate) fn at(z: f64) -> Phi {
        if z.abs() >= 0.1 {
            let e = z.exp();
            let iz = 1.0 / z;
            let p1 = (e - 1.0) * iz;
            let p2 = (p1 - 1.0) * iz;
            let p3 = (p2 - 0.5) * iz;
            Phi {
                z,
                p1,
                p2,
                p3,
                e,
                inv_z: Some(iz),
            }
        } else {
            let mut acc = PHI3_SERIES[8];
            for &c in PHI3_SERIES[..8].iter().rev() {
                acc = c + z * acc;
            }
            let p3 = 0.5 * acc;
            let p2 = 0.5 + z * p3;
            let p1 = 1.0 + z * p2;
            let e = 1.0 + z * p1;
            Phi {
                z,
                p1,
                p2,
                p3,
                e,
                inv_z: None,
            }
        }
    }
}

/// (phi1, phi2) at z given `e`, a value of e^z (within rounding): the recurrence of
/// [`phi123`] from `e` for |z| >= 0.1, its Taylor series (which needs no exponential) nearer
/// zero. For a run of points whose exponentials come from a product of a few (the energy
/// quadrature's nodes), so that each does not cost an `exp`.
#[inline]
pub(crate) fn phi12_with_exp(z: f64, e: f64) -> (f64, f64) {
    if z.abs() >= 0.1 {
        let iz = 1.0 / z;
        let p1 = (e - 1.0) * iz;
        let p2 = (p1 - 1.0) * iz;
        (p1, p2)
    } else {
        let (p1, p2, _, _) = phi123(z);
        (p1, p2)
    }
}

#[cfg(test)]
mod tests {
    use super::{phi123, phi12_with_exp};

    #[test]
    fn phi12_from_a_given_exponential_matches_phi123() {
        for &z in &[-3.0, -0.7, -0.1, -0.0999, -1e-3, 0.0, 0.05, 0.4] {
            let (p1, p2, _, e) = phi123(z);
            // e off by 4 ulp (a product of a few exponentials): phi1 moves by 4 eps e / |z|,
            // phi2 by 4 eps e / z^2 (5e-14 at |z| = 0.1), beside phi123's own rounding there.
            let (q1, q2) = phi12_with_exp(z, e * (1.0 + 4.0 * f64::EPSILON));
            assert!((q1 - p1).abs() <= 1e-14 * p1.abs(), "phi1 at {z}");
            assert!((q2 - p2).abs() <= 3e-13 * p2.abs(), "phi2 at {z}");
        }
    }

    fn series(z: f64, k: u32) -> f64 {
        let mut sum = 0.0;
        let mut fact = (1..=k).map(f64::from).product::<f64>();
        let mut zj = 1.0;
        for j in 0..40 {
            if j > 0 {
                fact *= f64::from(j + k);
                zj *= z;
            }
            sum += zj / fact;
        }
        sum
    }

    #[test]
    fn matches_series_across_the_switch() {
        for &z in &[
            -0.49, -0.1, -0.0999, 0.0999, 0.0, 1e-8, 0.3, -0.51, -1.0, -3.0,
        ] {
            let (p1, p2, p3, e) = phi123(z);
            assert!((e - z.exp()).abs() < 1e-14, "exp at {z}");
            assert!((p1 - series(z, 1)).abs() < 1e-13, "phi1 at {z}");
            assert!((p2 - series(z, 2)).abs() < 1e-13, "phi2 at {z}");
            assert!((p3 - series(z, 3)).abs() < 1e-13, "phi3 at {z}");
        }
    }

    #[test]
    fn stiff_limits() {
        let (p1, p2, p3, _) = phi123(-1e4);
        assert!((p1 - 1e-4).abs() < 1e-12);
        assert!((p2 - (1e-4 - 1e-8)).abs() < 1e-12);
        assert!((p3 - (0.5e-4 - 1e-8 + 1e-12)).abs() < 1e-12);
    }
}

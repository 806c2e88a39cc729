//! The phi functions of exponential integrators: phi_k(z) = sum_j z^j / (j + k)!.
//!
//! phi_0 = e^z, phi_{k+1}(z) = (phi_k(z) - 1/k!) / z. The recurrence is used for z < -0.5
//! (the stiff side, where it is well conditioned) and a Taylor series near zero.
//! Source: Hochbruck and Ostermann, Exponential integrators, Acta Numerica 19 (2010) 209-286.

/// (phi1, phi2, phi3) at z, and e^z.
#[inline]
pub fn phi123(z: f64) -> (f64, f64, f64, f64) {
    if z < -0.5 || z > 0.5 {
        let e = z.exp();
        let p1 = (e - 1.0) / z;
        let p2 = (p1 - 1.0) / z;
        let p3 = (p2 - 0.5) / z;
        (p1, p2, p3, e)
    } else {
        // Horner on the series of phi3 = sum z^j/(j+3)!, 14 terms (|z| <= 0.5: error < 1e-19).
        let mut p3 = 0.0;
        let mut k = 16.0;
        while k >= 3.0 {
            // coefficient 1/k! built by Horner: p3 = (1 + z p3') / (j+3) ...
            p3 = 1.0 / k + z * p3 / k;
            k -= 1.0;
        }
        // p3 now equals sum_j z^j * 2!/(j+3)! * ... normalise: the loop computes
        // 1/3 (1 + z/4 (1 + z/5 (...))) = 2! * phi3.
        let p3 = p3 / 2.0;
        let p2 = 0.5 + z * p3;
        let p1 = 1.0 + z * p2;
        let e = 1.0 + z * p1;
        (p1, p2, p3, e)
    }
}

#[cfg(test)]
mod tests {
    use super::phi123;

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
        for &z in &[-0.49, -0.1, 0.0, 1e-8, 0.3, -0.51, -1.0, -3.0] {
            let (p1, p2, p3, e) = phi123(z);
            assert!((e - (z as f64).exp()).abs() < 1e-14, "exp at {z}");
            assert!((p1 - series(z, 1)).abs() < 1e-13, "phi1 at {z}");
            assert!((p2 - series(z, 2)).abs() < 1e-13, "phi2 at {z}");
            assert!((p3 - series(z, 3)).abs() < 1e-12, "phi3 at {z}");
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

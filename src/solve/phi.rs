//! The phi functions of exponential integrators: phi_k(z) = sum_j z^j / (j + k)!.
//!
//! phi_0 = e^z, phi_{k+1}(z) = (phi_k(z) - 1/k!) / z. The recurrence is used for z < -0.5
//! (the stiff side, where it is well conditioned) and a Taylor series near zero.
//! Source: Hochbruck and Ostermann, Exponential integrators, Acta Numerica 19 (2010) 209-286.

/// 1/(j+3)!, j = 0..13.
const PHI3_COEFFS: [f64; 14] = {
    let mut c = [0.0; 14];
    let mut f = 6.0;
    let mut j = 0;
    while j < 14 {
        c[j] = 1.0 / f;
        f *= (j + 4) as f64;
        j += 1;
    }
    c
};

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
        // phi3 = sum_{j=0}^{13} z^j / (j+3)! (|z| <= 0.5: truncation < 1e-19), evaluated by
        // Estrin's scheme on precomputed coefficients: no divisions and a short dependency
        // chain (this sits in the solver's innermost loop).
        let z2 = z * z;
        let z4 = z2 * z2;
        let z8 = z4 * z4;
        let c = &PHI3_COEFFS;
        let a0 = c[0] + z * c[1];
        let a1 = c[2] + z * c[3];
        let a2 = c[4] + z * c[5];
        let a3 = c[6] + z * c[7];
        let a4 = c[8] + z * c[9];
        let a5 = c[10] + z * c[11];
        let a6 = c[12] + z * c[13];
        let b0 = a0 + z2 * a1;
        let b1 = a2 + z2 * a3;
        let b2 = a4 + z2 * a5;
        let b3 = a6;
        let d0 = b0 + z4 * b1;
        let d1 = b2 + z4 * b3;
        let p3 = d0 + z8 * d1;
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

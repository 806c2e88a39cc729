//! Small statistics: noise floor from second differences, autocorrelation, effective sample
//! counts.

/// Robust white-noise standard deviation of a smooth signal plus noise: for white noise of
/// variance s^2 the second difference has variance 6 s^2; the median absolute value (robust to
/// the valve-switching jumps) with the Gaussian factor 1.4826 gives s. The discrete steps of a
/// quantised signal are accounted for by the RMS of the second differences when the median is 0.
pub fn noise_sigma(y: &[f64]) -> f64 {
    if y.len() < 5 {
        return 0.0;
    }
    let mut d: Vec<f64> = y
        .windows(3)
        .map(|w| (w[2] - 2.0 * w[1] + w[0]).abs())
        .collect();
    d.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let med = d[d.len() / 2];
    if med > 0.0 {
        1.4826 * med / 6f64.sqrt()
    } else {
        // Mostly constant steps (quantisation): RMS of the central 95 %.
        let keep = &d[..(d.len() * 95 / 100).max(1)];
        (keep.iter().map(|x| x * x).sum::<f64>() / keep.len() as f64 / 6.0).sqrt()
    }
}

/// Lag-`lag` autocorrelation of `r` (mean removed).
pub fn autocorrelation(r: &[f64], lag: usize) -> f64 {
    let n = r.len();
    if n <= lag + 2 {
        return 0.0;
    }
    let m = r.iter().sum::<f64>() / n as f64;
    let den: f64 = r.iter().map(|x| (x - m) * (x - m)).sum();
    if den <= 0.0 {
        return 0.0;
    }
    let num: f64 = (lag..n).map(|i| (r[i] - m) * (r[i - lag] - m)).sum();
    num / den
}

/// Effective number of independent samples of an AR(1)-like series with lag-1 correlation r1.
pub fn effective_count(n: usize, r1: f64) -> f64 {
    let r = r1.clamp(0.0, 0.999);
    (n as f64 * (1.0 - r) / (1.0 + r)).max(1.0)
}

/// Root mean square.
pub fn rms(r: &[f64]) -> f64 {
    if r.is_empty() {
        return f64::NAN;
    }
    (r.iter().map(|x| x * x).sum::<f64>() / r.len() as f64).sqrt()
}

/// Pearson correlation.
pub fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    if n < 3 {
        return 0.0;
    }
    let ma = a[..n].iter().sum::<f64>() / n as f64;
    let mb = b[..n].iter().sum::<f64>() / n as f64;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for i in 0..n {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma).powi(2);
        sbb += (b[i] - mb).powi(2);
    }
    if saa <= 0.0 || sbb <= 0.0 {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// `value +- se` with the standard error to two significant digits and the value to the same
/// decimal place (never "+- 0.0000"); the value alone at 6 significant digits when the error is
/// unknown.
pub fn with_se(value: f64, se: f64) -> String {
    if !(se.is_finite() && se > 0.0) {
        return format!("{value:.6} (standard error unknown)");
    }
    let exp = se.log10().floor() as i32;
    if !(-6..=6).contains(&exp) {
        return format!("{value:.3e} +- {se:.2e}");
    }
    let decimals = (1 - exp).max(0) as usize;
    format!("{value:.decimals$} +- {se:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    #[test]
    fn noise_of_sine_plus_white_noise() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let nd = Normal::new(0.0, 3.0).unwrap();
        let y: Vec<f64> = (0..5000)
            .map(|i| {
                500.0 * (i as f64 * 0.01).sin()
                    + if i % 300 < 150 { 200.0 } else { 0.0 }
                    + nd.sample(&mut rng)
            })
            .collect();
        let s = noise_sigma(&y);
        assert!((s / 3.0 - 1.0).abs() < 0.05, "{s}");
    }
}

//! Robust piston kinematics from a noisy, quantised position record.
//!
//! The actuator is position-controlled on a sinusoid, so the position of a run is fitted by
//! least squares with the commanded frequency and its harmonics,
//! x(t) = x0 + sum_k (a_k cos k w t + b_k sin k w t), k = 1..K, with w refined by a bounded
//! 1-D search (a grid, then Brent's method seeded with its best bracket, [`super::bracket`])
//! within +-2 % of the nominal 2 pi / period. Velocity and acceleration are the analytic
//! derivatives of the fit: no differencing of raw samples.

use super::bracket::{best_index, brent_seeded, Bracket};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Harmonics fitted to the position.
pub const HARMONICS: usize = 6;

/// A fitted periodic motion.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionFit {
    /// Time origin of the fit (first sample) [s].
    pub t0_s: f64,
    /// Fitted angular frequency [rad/s].
    pub omega_rad_s: f64,
    pub mean_m: f64,
    /// (a_k, b_k) for k = 1..K.
    pub coeffs: Vec<(f64, f64)>,
    /// RMS of position minus fit [m].
    pub residual_rms_m: f64,
    /// Phase of the fundamental at t0 (x ~ x0 + R sin(w (t - t0) + phi)) [rad].
    pub phase0_rad: f64,
}

/// Columns of the motion's basis: the mean and a cosine and sine per harmonic.
const M: usize = 2 * HARMONICS + 1;

/// [1, cos k w tau, sin k w tau for k = 1..K]: the harmonics from the fundamental by the
/// angle-addition recurrence (one sin_cos per sample instead of K).
#[inline]
fn basis(omega: f64, tau: f64) -> [f64; M] {
    let mut row = [0.0; M];
    row[0] = 1.0;
    let (s1, c1) = (omega * tau).sin_cos();
    let (mut s, mut c) = (s1, c1);
    for k in 1..=HARMONICS {
        row[2 * k - 1] = c;
        row[2 * k] = s;
        (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
    }
    row
}

/// Samples per chunk of the parallel sums of [`lsq`].
const CHUNK: usize = 8192;

/// The upper triangle of A'A and A'x over samples `range` (each entry summed in sample order).
fn normal_equations(
    time_s: &[f64],
    x: &[f64],
    omega: f64,
    range: std::ops::Range<usize>,
) -> ([[f64; M]; M], [f64; M]) {
    let t0 = time_s[0];
    let mut ata = [[0.0; M]; M];
    let mut atb = [0.0; M];
    for i in range {
        let row = basis(omega, time_s[i] - t0);
        for p in 0..M {
            atb[p] += row[p] * x[i];
            let rp = row[p];
            for (a, &rq) in ata[p][p..].iter_mut().zip(&row[p..]) {
                *a += rp * rq;
            }
        }
    }
    (ata, atb)
}

/// Least-squares fit of the basis at `omega` to `x`: the coefficients and the sum of squared
/// residuals. Fixed-size sums (the same products and sums, in the same order, as summing into
/// nalgebra matrices entry by entry, without their indexing in the inner loop).
fn lsq(time_s: &[f64], x: &[f64], omega: f64) -> (DVector<f64>, f64) {
    let n = time_s.len();
    let m = M;
    let t0 = time_s[0];
    let range = |c: usize| c * CHUNK..((c + 1) * CHUNK).min(n);
    // Normal equations over fixed chunks of samples in parallel, summed in chunk order (the
    // same result for any thread count): a run of 10^6 samples is not one long serial loop.
    let parts: Vec<([[f64; M]; M], [f64; M])> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| normal_equations(time_s, x, omega, range(c)))
        .collect();
    let mut ata = DMatrix::<f64>::zeros(m, m);
    let mut atb = DVector::<f64>::zeros(m);
    for (a, b) in &parts {
        for p in 0..m {
            atb[p] += b[p];
            for q in 0..m {
                ata[(p, q)] += a[p][q];
            }
        }
    }
    for p in 0..m {
        for q in 0..p {
            ata[(p, q)] = ata[(q, p)];
        }
    }
    let sol = ata
        .clone()
        .cholesky()
        .map(|c| c.solve(&atb))
        .unwrap_or_else(|| {
            // nalgebra's own tolerance with an iteration cap: an SVD that does not converge
            // gives the zero fit, whose error the motion check then refuses (never a hang).
            ata.try_svd(true, true, 5.0 * f64::EPSILON, 100 * m)
                .and_then(|svd| svd.solve(&atb, 1e-12).ok())
                .unwrap_or_else(|| DVector::zeros(m))
        });
    let sse: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut sse = 0.0;
            for i in range(c) {
                let row = basis(omega, time_s[i] - t0);
                let f: f64 = row.iter().zip(sol.iter()).map(|(a, b)| a * b).sum();
                sse += (x[i] - f).powi(2);
            }
            sse
        })
        .collect();
    (sol, sse.iter().sum())
}

/// Fit the motion of a run whose nominal period is `period_s`.
pub fn fit_motion(time_s: &[f64], position_m: &[f64], period_s: f64) -> MotionFit {
    let w0 = 2.0 * PI / period_s;
    let duration = time_s[time_s.len() - 1] - time_s[0];
    // Resolution of the frequency over the record; search +-2 % but at least a few bins.
    let span = (0.02 * w0).max(2.0 * PI / duration * 0.5).min(0.2 * w0);
    // Coarse scan first (the SSE has side lobes about 2 pi / duration apart), a quarter of a
    // lobe per step (4 to 16 steps), then Brent seeded with the best step and its neighbours
    // (the SSE is near a parabola within a quarter lobe of its minimum).
    let lobe = 2.0 * PI / duration;
    let steps = ((2.0 * span / (0.25 * lobe)).ceil() as usize).clamp(4, 16);
    let ws: Vec<f64> = (0..=steps)
        .map(|j| w0 - span + 2.0 * span * j as f64 / steps as f64)
        .collect();
    let sse: Vec<f64> = ws.iter().map(|&w| lsq(time_s, position_m, w).1).collect();
    let bracket = Bracket::around(&ws, &sse, best_index(&sse));
    let sse_at = |w: f64| lsq(time_s, position_m, w).1;
    let omega = brent_seeded(&sse_at, bracket, 1e-10 * w0, 60).0;
    let (sol, sse) = lsq(time_s, position_m, omega);
    let coeffs: Vec<(f64, f64)> = (1..=HARMONICS)
        .map(|k| (sol[2 * k - 1], sol[2 * k]))
        .collect();
    let (a1, b1) = coeffs[0];
    MotionFit {
        t0_s: time_s[0],
        omega_rad_s: omega,
        mean_m: sol[0],
        coeffs,
        residual_rms_m: (sse / time_s.len() as f64).sqrt(),
        phase0_rad: a1.atan2(b1),
    }
}

impl MotionFit {
    /// (x, x', x'') at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let tau = t - self.t0_s;
        let (mut x, mut v, mut a) = (self.mean_m, 0.0, 0.0);
        let (s1, c1) = (self.omega_rad_s * tau).sin_cos();
        let (mut s, mut c) = (s1, c1);
        for (k, &(ak, bk)) in self.coeffs.iter().enumerate() {
            let kw = (k + 1) as f64 * self.omega_rad_s;
            if k > 0 {
                (s, c) = (s * c1 + c * s1, c * c1 - s * s1);
            }
            x += ak * c + bk * s;
            v += kw * (-ak * s + bk * c);
            a += -kw * kw * (ak * c + bk * s);
        }
        (x, v, a)
    }

    /// Unwrapped phase of the fundamental at `t` [rad]: 0 at mid-stroke moving up.
    pub fn phase_unwrapped(&self, t: f64) -> f64 {
        self.omega_rad_s * (t - self.t0_s) + self.phase0_rad
    }

    /// Phase in [0, 2 pi).
    pub fn phase(&self, t: f64) -> f64 {
        self.phase_unwrapped(t).rem_euclid(2.0 * PI)
    }

    /// Index of the cycle (counted from the first sample) that contains `t`.
    pub fn cycle(&self, t: f64) -> i64 {
        ((self.phase_unwrapped(t) - self.phase0_rad) / (2.0 * PI)).floor() as i64
    }

    /// Number of whole cycles between the first sample and `t_end`.
    pub fn whole_cycles(&self, t_end: f64) -> i64 {
        ((self.phase_unwrapped(t_end) - self.phase0_rad) / (2.0 * PI) + 1e-9).floor() as i64
    }

    /// Fitted stroke (twice the fundamental amplitude) [m].
    pub fn stroke_m(&self) -> f64 {
        let (a1, b1) = self.coeffs[0];
        2.0 * (a1 * a1 + b1 * b1).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_velocity_of_quantised_sinusoid() {
        let period = 4.0;
        let w = 2.0 * PI / period * 1.004;
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 0.01).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|&t| ((0.12 * (w * t + 0.3).sin()) / 1e-4).round() * 1e-4)
            .collect();
        let fit = fit_motion(&t, &x, period);
        assert!(
            (fit.omega_rad_s / w - 1.0).abs() < 1e-4,
            "{}",
            fit.omega_rad_s / w
        );
        for &ti in &[1.0, 7.3, 15.0] {
            let (_, v, a) = fit.eval(ti);
            assert!((v - 0.12 * w * (w * ti + 0.3).cos()).abs() < 1e-3);
            assert!((a + 0.12 * w * w * (w * ti + 0.3).sin()).abs() < 2e-3);
        }
        assert!((fit.stroke_m() - 0.24).abs() < 1e-3);
    }
}

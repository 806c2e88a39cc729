//! Statistics per sea state across realisations.
//!
//! * Mean flow with a 95 % confidence interval: `mean +- t_{0.975, n-1} s / sqrt(n)` (Student t,
//!   s the sample standard deviation of the per-realisation mean flows; 0 for n = 1).
//! * Flow percentiles 10/50/90 of the per-realisation mean flows (linear interpolation
//!   between order statistics, "type 7").
//! * Peak rod force: mean and 90th percentile of the per-realisation maxima.
//! * Smallest absolute chamber pressure over all realisations; cavitation time fraction,
//!   impacts per hour, time at rest and stroke used: means.
//!
//! The statistics themselves live here (a leaf); [`crate::study::evaluate`] reduces a sea
//! state's realisations with them into its [`SeaStateStats`].

use serde::{Deserialize, Serialize};

/// Monte Carlo statistics of one sea state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeaStateStats {
    pub index: u32,
    pub name: String,
    pub hs_m: f64,
    pub tp_s: f64,
    pub probability: f64,
    pub hours_per_year: f64,
    pub realisations: usize,
    pub mean_flow_m3_s: f64,
    /// Half-width of the 95 % confidence interval of the mean flow [m^3/s].
    pub flow_ci95_m3_s: f64,
    pub flow_std_m3_s: f64,
    pub flow_p10_m3_s: f64,
    pub flow_p50_m3_s: f64,
    pub flow_p90_m3_s: f64,
    pub mean_hydraulic_power_w: f64,
    pub power_ci95_w: f64,
    pub peak_rod_force_mean_n: f64,
    pub peak_rod_force_p90_n: f64,
    pub min_abs_chamber_pressure_pa: f64,
    pub cavitation_time_fraction: f64,
    pub impacts_per_hour: f64,
    pub stuck_time_fraction: f64,
    pub stroke_used_m: f64,
    /// Mean share of the swept volume that leaks past a clearance-sealed piston [-]; only for
    /// such a pump (the column `leakage_share` of sea_states.csv).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leakage_share: Option<f64>,
}

/// Two-sided 95 % Student t quantile t_{0.975, df}.
pub(crate) fn t975(df: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match df {
        0 => f64::NAN,
        1..=30 => T[df - 1],
        // Cornish-Fisher expansion around the normal quantile.
        _ => {
            let z: f64 = 1.959_963_984_540_054;
            let d = df as f64;
            z + (z.powi(3) + z) / (4.0 * d)
                + (5.0 * z.powi(5) + 16.0 * z.powi(3) + 3.0 * z) / (96.0 * d * d)
        }
    }
}

/// Percentile `p` (0-100) by linear interpolation between order statistics.
pub fn percentile(values: &[f64], p: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mut v = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let h = (v.len() - 1) as f64 * p / 100.0;
    let lo = h.floor() as usize;
    let hi = h.ceil() as usize;
    v[lo] + (h - lo as f64) * (v[hi] - v[lo])
}

/// Mean, sample standard deviation and 95 % CI half-width (0 for one value).
pub(crate) fn mean_std_ci(values: &[f64]) -> (f64, f64, f64) {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n as f64;
    if n < 2 {
        return (mean, 0.0, 0.0);
    }
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1) as f64;
    let s = var.sqrt();
    (mean, s, t975(n - 1) * s / (n as f64).sqrt())
}

/// The mean of `values` (in order).
pub(crate) fn mean(values: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    s / n as f64
}

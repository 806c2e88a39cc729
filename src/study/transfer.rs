//! Transfer functions of a design: (a) regular waves, (b) the Hs x Tp matrix, (c) the year.

use crate::drive::Drive;
use crate::error::{Error, Result};
use crate::pump::Pump;
use crate::sea::ramp;
use crate::study::evaluate::{ramp_samples, run_realisation, RealisationStats};
use crate::study::montecarlo::SeaStateStats;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// One regular-wave point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RegularPoint {
    pub height_m: f64,
    pub period_s: f64,
    /// |H(f)| x H/2: amplitude of the wave force [N].
    pub force_amplitude_n: f64,
    pub stats: RealisationStats,
}

/// The regular-wave force `(H/2) |X(f)| cos(2 pi f t + arg X(f))` sampled at `dt_s` for
/// `ramp_s + cycles T`, ramped.
pub(crate) fn regular_force(
    drive: &Drive,
    height_m: f64,
    period_s: f64,
    cycles: f64,
    dt_s: f64,
    ramp_s: f64,
) -> Vec<f64> {
    let f = 1.0 / period_s;
    let x = drive.transfer(f) * (0.5 * height_m);
    let n = ((ramp_s + cycles * period_s) / dt_s).round() as usize + 1;
    let mut out: Vec<f64> = (0..n)
        .map(|j| {
            let t = j as f64 * dt_s;
            let (s, c) = (2.0 * PI * f * t).sin_cos();
            x.re * c - x.im * s
        })
        .collect();
    ramp(&mut out, ramp_s, dt_s);
    out
}

/// Mean flow and power vs period for each height (rayon over points, collected in order).
/// The ramp is `max(ramp_s, 2 T)`; statistics cover the `cycles` periods after it. A point
/// whose run fails its physical checks is an error naming its height and period.
pub fn regular_waves(
    pump: &Pump,
    drive: &Drive,
    heights_m: &[f64],
    periods_s: &[f64],
    cycles: f64,
    dt_s: f64,
    ramp_s: f64,
) -> Result<Vec<RegularPoint>> {
    let items: Vec<(f64, f64)> = heights_m
        .iter()
        .flat_map(|&h| periods_s.iter().map(move |&t| (h, t)))
        .collect();
    let points: Vec<Result<RegularPoint>> = items
        .par_iter()
        .map(|&(h, t)| {
            let r = ramp_s.max(2.0 * t);
            let f = regular_force(drive, h, t, cycles, dt_s, r);
            let stats = run_realisation(pump, &drive.body(t), &f, dt_s, ramp_samples(r, dt_s))
                .passed()
                .map_err(|v| {
                    Error::model(
                        format!("regular wave H {h} m, T {t} s"),
                        format!("the run fails its physical check: {v}"),
                    )
                })?;
            Ok(RegularPoint {
                height_m: h,
                period_s: t,
                force_amplitude_n: drive.transfer(1.0 / t).norm() * 0.5 * h,
                stats,
            })
        })
        .collect();
    // The first failing point in order (deterministic whatever the threads).
    points.into_iter().collect()
}

/// One cell of the Hs x Tp matrix (states with the same Hs and Tp to 1e-6 pooled,
/// occurrence-weighted).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatrixCell {
    pub hs_m: f64,
    pub tp_s: f64,
    pub hours_per_year: f64,
    /// Sea states pooled in the cell.
    pub states: usize,
    /// Realisations over those states.
    pub count: usize,
    pub mean_flow_m3_s: f64,
    pub flow_ci95_m3_s: f64,
    pub flow_std_m3_s: f64,
    pub flow_p10_m3_s: f64,
    pub flow_p90_m3_s: f64,
    pub mean_power_w: f64,
    pub power_ci95_w: f64,
}

/// The Hs x Tp matrix, cells sorted by Hs then Tp.
pub fn matrix(stats: &[SeaStateStats]) -> Vec<MatrixCell> {
    let key = |s: &SeaStateStats| ((s.hs_m * 1e6).round() as i64, (s.tp_s * 1e6).round() as i64);
    let mut keys: Vec<(i64, i64)> = stats.iter().map(key).collect();
    keys.sort();
    keys.dedup();
    keys.iter()
        .map(|k| {
            let group: Vec<&SeaStateStats> = stats.iter().filter(|s| key(s) == *k).collect();
            let hours: f64 = group.iter().map(|s| s.hours_per_year).sum();
            let w = |s: &SeaStateStats| {
                if hours > 0.0 {
                    s.hours_per_year / hours
                } else {
                    1.0 / group.len() as f64
                }
            };
            let wsum =
                |f: &dyn Fn(&SeaStateStats) -> f64| group.iter().map(|s| w(s) * f(s)).sum::<f64>();
            MatrixCell {
                hs_m: group[0].hs_m,
                tp_s: group[0].tp_s,
                hours_per_year: hours,
                states: group.len(),
                count: group.iter().map(|s| s.realisations).sum(),
                mean_flow_m3_s: wsum(&|s| s.mean_flow_m3_s),
                flow_ci95_m3_s: wsum(&|s| s.flow_ci95_m3_s),
                flow_std_m3_s: wsum(&|s| s.flow_std_m3_s),
                flow_p10_m3_s: wsum(&|s| s.flow_p10_m3_s),
                flow_p90_m3_s: wsum(&|s| s.flow_p90_m3_s),
                mean_power_w: wsum(&|s| s.mean_hydraulic_power_w),
                power_ci95_w: wsum(&|s| s.power_ci95_w),
            }
        })
        .collect()
}

/// The year: occurrence-weighted figures.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct YearSummary {
    /// sum_i p_i q_i [m^3/s].
    pub mean_flow_m3_s: f64,
    /// sum_i p_i P_i [W].
    pub mean_hydraulic_power_w: f64,
    /// sum_i hours_i 3600 q_i [m^3].
    pub volume_per_year_m3: f64,
    pub required_min_flow_m3_s: f64,
    /// sum_i p_i [q_i >= q_required].
    pub fraction_meeting_required: f64,
    /// The same in hours per year.
    pub hours_meeting_required: f64,
}

/// Occurrence-weighted year figures (probabilities as normalised by the sea-state file).
pub fn year(stats: &[SeaStateStats], required_min_flow_m3_s: f64) -> YearSummary {
    let mut y = YearSummary {
        mean_flow_m3_s: 0.0,
        mean_hydraulic_power_w: 0.0,
        volume_per_year_m3: 0.0,
        required_min_flow_m3_s,
        fraction_meeting_required: 0.0,
        hours_meeting_required: 0.0,
    };
    for s in stats {
        y.mean_flow_m3_s += s.probability * s.mean_flow_m3_s;
        y.mean_hydraulic_power_w += s.probability * s.mean_hydraulic_power_w;
        y.volume_per_year_m3 += s.hours_per_year * 3600.0 * s.mean_flow_m3_s;
        if s.mean_flow_m3_s >= required_min_flow_m3_s {
            y.fraction_meeting_required += s.probability;
            y.hours_meeting_required += s.hours_per_year;
        }
    }
    y
}

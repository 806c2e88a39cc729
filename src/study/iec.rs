//! IEC TS 62600-100 performance matrices, binned as MHKiT 1.1.2 `mhkit.wave.performance`
//! does it: bin centres given (here multiples of the bin size, from one bin size up), edges
//! at the midpoints of the centres, the first edge 0 and the last half a spacing above the
//! last centre; a bin holds `lo <= x < hi` (the last one also its upper edge); values
//! outside the edges are in no bin but count in N.
//!
//! Per bin: capture width mean, standard deviation with N (ddof 0), count, min, max and
//! frequency (sum of the weights in the bin over the sum of all weights: count / N when
//! every record weighs 1); mean energy flux J; the power matrix = mean CW x mean J; the mean
//! annual energy production `8766 h x sum(CW J frequency)` over the filled bins.

use crate::report::output::{write_csv_with_header, OutputError};
use crate::report::rows::Float;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Hours per (Julian) year used by MHKiT's annual energy.
const HOURS_PER_YEAR: f64 = 8766.0;

/// Bin sizes (centres at multiples of these).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct IecBins {
    pub hm0_bin_m: f64,
    pub te_bin_s: f64,
}

impl Default for IecBins {
    fn default() -> Self {
        IecBins {
            hm0_bin_m: 0.5,
            te_bin_s: 1.0,
        }
    }
}

/// The matrices (rows Hm0 centres, columns Te centres; `NaN` in an empty bin except for
/// count and frequency, which are 0).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct IecMatrices {
    pub hm0_centres_m: Vec<f64>,
    pub te_centres_s: Vec<f64>,
    pub capture_width_mean_m: Vec<Vec<f64>>,
    pub capture_width_std_m: Vec<Vec<f64>>,
    pub capture_width_count: Vec<Vec<f64>>,
    pub capture_width_min_m: Vec<Vec<f64>>,
    pub capture_width_max_m: Vec<Vec<f64>>,
    pub frequency: Vec<Vec<f64>>,
    pub energy_flux_mean_w_m: Vec<Vec<f64>>,
    pub power_w: Vec<Vec<f64>>,
    pub mean_annual_energy_production_kwh: f64,
}

/// A row of an IEC matrix file: the Hm0 centre, then one value per Te centre (the header,
/// `hm0_m\te_s` and the Te centres, is data: written by [`IecMatrices::write`]).
#[derive(Debug, Serialize)]
struct IecRow {
    hm0_m: Float,
    cells: Vec<Float>,
}

impl IecMatrices {
    /// The files of the matrices, with the matrix each holds.
    fn files(&self) -> [(&'static str, &Vec<Vec<f64>>); 8] {
        [
            ("iec_capture_width_mean.csv", &self.capture_width_mean_m),
            ("iec_capture_width_std.csv", &self.capture_width_std_m),
            ("iec_capture_width_count.csv", &self.capture_width_count),
            ("iec_capture_width_min.csv", &self.capture_width_min_m),
            ("iec_capture_width_max.csv", &self.capture_width_max_m),
            ("iec_frequency.csv", &self.frequency),
            ("iec_wave_energy_flux_mean.csv", &self.energy_flux_mean_w_m),
            ("iec_power_matrix.csv", &self.power_w),
        ]
    }

    /// Writes the matrices into `out`: per file a first row `hm0_m\te_s` and the Te centres,
    /// then one row per Hm0 centre.
    pub(crate) fn write(&self, out: &Path) -> Result<(), OutputError> {
        let mut header = vec!["hm0_m\\te_s".to_string()];
        header.extend(self.te_centres_s.iter().map(|t| t.to_string()));
        for (name, values) in self.files() {
            let rows = self
                .hm0_centres_m
                .iter()
                .zip(values)
                .map(|(c, row)| IecRow {
                    hm0_m: Float(*c),
                    cells: row.iter().copied().map(Float).collect(),
                });
            write_csv_with_header(&out.join(name), &header, rows)?;
        }
        Ok(())
    }
}

/// Centres `k size`, k = 1..=K, K the smallest (at least 2) whose last edge covers `max`.
pub fn centres(max: f64, size: f64) -> Vec<f64> {
    let k = ((max / size - 0.5).ceil().max(2.0)) as usize;
    (1..=k).map(|i| i as f64 * size).collect()
}

/// MHKiT's edges of the given centres.
pub fn edges(c: &[f64]) -> Vec<f64> {
    let mut e = vec![0.0];
    e.extend(c.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    let n = c.len();
    e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
    e
}

/// The bin of `v` (scipy `binned_statistic_2d`: right-open bins, the last one closed).
pub(crate) fn bin_of(e: &[f64], v: f64) -> Option<usize> {
    let n = e.len() - 1;
    if !(v >= e[0] && v <= e[n]) {
        return None;
    }
    if v == e[n] {
        return Some(n - 1);
    }
    Some(e.partition_point(|&x| x <= v) - 1)
}

/// The matrices of records `(hm0, te, capture width, J, weight)` on the given centres.
pub(crate) fn matrices_on(
    rows: &[(f64, f64, f64, f64, f64)],
    hm0_c: Vec<f64>,
    te_c: Vec<f64>,
) -> IecMatrices {
    let (eh, et) = (edges(&hm0_c), edges(&te_c));
    let (nh, nt) = (hm0_c.len(), te_c.len());
    let mut cw: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); nt]; nh];
    let mut jv: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); nt]; nh];
    let mut wsum = vec![vec![0.0; nt]; nh];
    let total: f64 = rows.iter().map(|r| r.4).sum();
    for &(h, t, c, j, w) in rows {
        if let (Some(i), Some(k)) = (bin_of(&eh, h), bin_of(&et, t)) {
            cw[i][k].push(c);
            jv[i][k].push(j);
            wsum[i][k] += w;
        }
    }
    let map = |f: &dyn Fn(&[f64]) -> f64, v: &Vec<Vec<Vec<f64>>>| -> Vec<Vec<f64>> {
        v.iter().map(|r| r.iter().map(|b| f(b)).collect()).collect()
    };
    let mean = |b: &[f64]| {
        if b.is_empty() {
            f64::NAN
        } else {
            b.iter().sum::<f64>() / b.len() as f64
        }
    };
    let std = |b: &[f64]| {
        let m = mean(b);
        (b.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / b.len() as f64).sqrt()
    };
    let ext = |b: &[f64], f: fn(f64, f64) -> f64| b.iter().copied().reduce(f).unwrap_or(f64::NAN);
    let cwm = map(&mean, &cw);
    let jm = map(&mean, &jv);
    let frequency: Vec<Vec<f64>> = wsum
        .iter()
        .map(|r| r.iter().map(|w| w / total).collect())
        .collect();
    let power: Vec<Vec<f64>> = (0..nh)
        .map(|i| (0..nt).map(|k| cwm[i][k] * jm[i][k]).collect())
        .collect();
    let mut maep = 0.0;
    for i in 0..nh {
        for k in 0..nt {
            let v = power[i][k] * frequency[i][k];
            if !v.is_nan() {
                maep += v;
            }
        }
    }
    IecMatrices {
        capture_width_std_m: map(&std, &cw),
        capture_width_count: map(&|b| b.len() as f64, &cw),
        capture_width_min_m: map(&|b| ext(b, f64::min), &cw),
        capture_width_max_m: map(&|b| ext(b, f64::max), &cw),
        capture_width_mean_m: cwm,
        energy_flux_mean_w_m: jm,
        power_w: power,
        frequency,
        mean_annual_energy_production_kwh: HOURS_PER_YEAR * maep / 1000.0,
        hm0_centres_m: hm0_c,
        te_centres_s: te_c,
    }
}

/// The matrices with centres at multiples of the bin sizes covering every record.
pub fn matrices(rows: &[(f64, f64, f64, f64, f64)], bins: IecBins) -> IecMatrices {
    let hmax = rows.iter().map(|r| r.0).fold(0.0, f64::max);
    let tmax = rows.iter().map(|r| r.1).fold(0.0, f64::max);
    matrices_on(
        rows,
        centres(hmax, bins.hm0_bin_m),
        centres(tmax, bins.te_bin_s),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binning_follows_mhkit_edges() {
        let c = centres(1.6, 0.5);
        assert_eq!(c, vec![0.5, 1.0, 1.5]);
        let e = edges(&c);
        assert_eq!(e, vec![0.0, 0.75, 1.25, 1.75]);
        assert_eq!(bin_of(&e, 0.0), Some(0));
        assert_eq!(bin_of(&e, 0.75), Some(1));
        assert_eq!(bin_of(&e, 1.75), Some(2));
        assert_eq!(bin_of(&e, 1.76), None);
        assert!(centres(1.8, 0.5).len() == 4);
    }
}

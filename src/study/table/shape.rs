//! The shape correction of table mode (`[table] shape_correction`, `docs/study.md`,
//! "Spectral shape in table mode"): what the node family's one-peaked spectrum does not carry
//! of a measured record's shape, learned from the check's exact simulations and certified
//! out of sample.
//!
//! * A spectrum's **shape features** are the shares of its variance m0 in a few bands of
//!   absolute frequency ([`EDGES_HZ`]): the float and the pump respond to frequency, not to
//!   a normalised one. A record's feature deviation phi is its features less the
//!   interpolated features of its cell's corners (the spectra the table's flow comes from),
//!   so a record on the family's shape at a node has phi = 0.
//! * The **correction** is first order in the deviations: q = q_table (1 + z . beta), z the
//!   record's [`row`] (round 3, `docs/study.md` "Round 3: the correction"): phi, phi times
//!   ln Hm0 - c_h and phi times ln Te - c_t (a band's share moves the flow by how the float
//!   and pump respond at that frequency, which depends on how large and how long the sea is),
//!   the deviations of the shares in [`RELATIVE_EDGES`] of f Te (the shape in the sea's own
//!   period: how peaked and how wide), and ln Hm0 - c_h and ln Te - c_t themselves (what the
//!   family misses on these records as the sea grows). c_h and c_t are the means of ln Hm0
//!   and ln Te over the records the table holds (features, no exact result). beta is a ridge
//!   regression (no intercept, columns scaled to unit root mean square, penalty [`RIDGE`] x
//!   n) of the checked records' relative residuals y = (q_exact - q_table) /
//!   max(q_table, floor) on their z. A record set without deviations and at the centre gives
//!   beta = 0; the deviations alone vanish on a node.
//! * The **certified error is held out**: the checked records are cut into [`FOLDS`] folds
//!   (record k of the time-ordered check in fold k mod 10); each is corrected with the beta
//!   fitted on the other nine, and `table_check.flow_error` is the error of those held-out
//!   corrections (`shape_correction.flow_error_before` is the uncorrected table's). The beta
//!   fitted on all checked records corrects every other record.

use super::check::{flow_error, ErrorQuantiles, Pairs};
use super::grid::key_of;
use super::{te_of, RecordTable};
use crate::error::{Error, Result};
use crate::sea::Spectrum;
use crate::study::config::Study;
use crate::study::records::RecordMeans;
pub use crate::study::table_settings::{NodeBand, ShapeCorrectionMode};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Inner band edges [Hz]: 10 bands, the first below 0.06 Hz (long swell), the last above
/// 0.4 Hz (the short tail, where this float's heave resonance, about 0.6 Hz, lifts it).
pub const EDGES_HZ: [f64; 9] = [0.06, 0.08, 0.10, 0.125, 0.16, 0.2, 0.25, 0.3, 0.4];

/// Bands of the features.
pub const BANDS: usize = EDGES_HZ.len() + 1;

/// Folds of the held-out certification.
pub const FOLDS: usize = 10;

/// Ridge penalty per checked record (on unit-scaled columns).
pub const RIDGE: f64 = 1e-2;

/// Shape features of one spectrum: its variance shares per band.
pub type Features = [f64; BANDS];

/// Inner band edges of the relative features, in f Te (the sea's own period): 12 bands
/// about the energy frequency 1 / Te, where the spectrum's peak and its width lie.
pub const RELATIVE_EDGES: [f64; 11] = [0.5, 0.65, 0.8, 0.9, 1.0, 1.1, 1.25, 1.45, 1.7, 2.0, 2.5];

/// Bands of the relative features.
pub const RELATIVE_BANDS: usize = RELATIVE_EDGES.len() + 1;

/// Shape features of one spectrum in f Te: its variance shares per relative band.
pub type RelativeFeatures = [f64; RELATIVE_BANDS];

/// The factors each band deviation is multiplied by: 1, ln Hm0 - c_h, ln Te - c_t.
pub const TERMS: usize = 3;

/// Columns of a regression row ([`row`]).
pub const COLUMNS: usize = BANDS * TERMS + RELATIVE_BANDS + 2;

/// One record's regression row ([`row`]).
pub type Row = [f64; COLUMNS];

/// A record's deviations from its cell's corners and its centred logarithms.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Deviation {
    /// Band shares (absolute frequency) less the corners' interpolated ones.
    pub phi: Features,
    /// Relative band shares (f Te) less the corners' interpolated ones (each at its own Te).
    pub relative: RelativeFeatures,
    /// ln(Hm0 / 1 m) - c_h and ln(Te / 1 s) - c_t.
    pub ln_hm0: f64,
    pub ln_te: f64,
}

/// The regression row of a deviation: phi, phi (ln Hm0 - c_h), phi (ln Te - c_t) (term-major,
/// the first [`BANDS`] are phi itself), the relative deviations, then ln Hm0 - c_h and
/// ln Te - c_t themselves.
pub fn row(d: &Deviation) -> Row {
    let term = [1.0, d.ln_hm0, d.ln_te];
    let n = BANDS * TERMS;
    std::array::from_fn(|k| match k {
        _ if k < n => d.phi[k % BANDS] * term[k / BANDS],
        _ if k < n + RELATIVE_BANDS => d.relative[k - n],
        _ if k == COLUMNS - 2 => d.ln_hm0,
        _ => d.ln_te,
    })
}

/// The variance shares of `s` in bands of `edges` of `scale` x f (by bin centre; they sum
/// to 1).
fn shares<const K: usize>(s: &Spectrum, edges: &[f64], scale: f64) -> [f64; K] {
    let m0 = s.moment(0);
    let mut out = [0.0; K];
    if m0 <= 0.0 {
        return out;
    }
    let bins = s
        .freq_hz()
        .iter()
        .zip(s.density_m2_hz())
        .zip(s.bin_width_hz());
    for ((f, d), w) in bins {
        out[edges.partition_point(|&e| e <= *f * scale)] += d * w / m0;
    }
    out
}

/// The variance shares of `s` in the bands of [`EDGES_HZ`] (by bin centre; they sum to 1).
pub fn features(s: &Spectrum) -> Features {
    shares(s, &EDGES_HZ, 1.0)
}

/// The variance shares of `s` in the bands of [`RELATIVE_EDGES`] of f `te_s`.
pub fn relative_features(s: &Spectrum, te_s: f64) -> RelativeFeatures {
    shares(s, &RELATIVE_EDGES, te_s)
}

/// The fitted correction (empty when off): every record's feature deviation, the
/// coefficients and the checked records' held-out factors.
#[derive(Debug, Clone, Default, PartialEq)]
pub(crate) struct Correction {
    /// The regression row z per record (zeros for a record the table does not hold).
    phi: Vec<Row>,
    beta: Option<Row>,
    /// The centres c_h, c_t of ln Hm0 and ln Te.
    centre: [f64; 2],
    /// Checked record -> its held-out factor 1 + phi . beta_(-fold).
    held_out: BTreeMap<usize, f64>,
}

/// `table_check.shape_correction` of `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ShapeCorrectionReport {
    /// `[table] shape_correction` as resolved: `bands` or `off`.
    pub method: ShapeCorrectionMode,
    /// `[table] node_band` and the band the nodes' spectra span [Hz].
    pub node_band: NodeBand,
    pub node_band_hz: [f64; 2],
    /// Nodes built at the end of the family's width range (a cell corner beyond it).
    pub nodes_width_limited: usize,
    /// Inner band edges of the features [Hz].
    pub band_edges_hz: Vec<f64>,
    /// beta per band (empty when off): the band deviations' own coefficients.
    pub coefficients: Vec<f64>,
    /// beta per band of phi x (ln Hm0 - c_h) and of phi x (ln Te - c_t) (empty when off).
    pub coefficients_ln_hm0: Vec<f64>,
    pub coefficients_ln_te: Vec<f64>,
    /// Inner band edges of the relative features (in f Te) and their beta (empty when off).
    pub relative_band_edges: Vec<f64>,
    pub coefficients_relative: Vec<f64>,
    /// beta of ln Hm0 - c_h and of ln Te - c_t themselves (0 when off).
    pub coefficient_ln_hm0: f64,
    pub coefficient_ln_te: f64,
    /// c_h = the mean ln(Hm0 / 1 m) and c_t = the mean ln(Te / 1 s) of the records the
    /// table holds.
    pub centre_ln_hm0_m: f64,
    pub centre_ln_te_s: f64,
    pub folds: usize,
    /// The uncorrected table's flow error on the checked records (`flow_error` is the
    /// held-out corrected one; equal when off).
    pub flow_error_before: ErrorQuantiles,
}

/// Solve the ridge normal equations of rows `x` and targets `y` (columns scaled to unit
/// root mean square, penalty `RIDGE` x n): the coefficients on the unscaled columns.
fn ridge<const K: usize>(x: &[[f64; K]], y: &[f64]) -> [f64; K] {
    let n = x.len().max(1) as f64;
    let scale: [f64; K] = std::array::from_fn(|b| {
        let r = (x.iter().map(|v| v[b] * v[b]).sum::<f64>() / n).sqrt();
        if r > 0.0 {
            r
        } else {
            1.0
        }
    });
    let a = nalgebra::DMatrix::from_fn(K, K, |i, j| {
        let s: f64 = x.iter().map(|v| v[i] * v[j]).sum::<f64>() / (scale[i] * scale[j]);
        s + if i == j { RIDGE * n } else { 0.0 }
    });
    let rhs = nalgebra::DVector::from_fn(K, |i, _| {
        x.iter().zip(y).map(|(v, t)| v[i] * t).sum::<f64>() / scale[i]
    });
    // Positive definite (a Gram matrix plus a positive diagonal).
    let sol = a.cholesky().map(|c| c.solve(&rhs));
    std::array::from_fn(|b| sol.as_ref().map_or(0.0, |s| s[b] / scale[b]))
}

/// phi . beta.
fn dot<const K: usize>(phi: &[f64; K], beta: &[f64; K]) -> f64 {
    phi.iter().zip(beta).map(|(a, b)| a * b).sum()
}

/// The coefficients of the rows `x`, `y`, and the held-out factor of every row (row k in
/// fold k mod [`FOLDS`], corrected by the fit on the other folds).
pub fn fit_held_out<const K: usize>(x: &[[f64; K]], y: &[f64]) -> ([f64; K], Vec<f64>) {
    let beta = ridge(x, y);
    let mut held = vec![1.0; x.len()];
    for fold in 0..FOLDS.min(x.len()) {
        let keep = |k: &usize| k % FOLDS != fold;
        let xs: Vec<[f64; K]> = (0..x.len()).filter(keep).map(|k| x[k]).collect();
        let ys: Vec<f64> = (0..x.len()).filter(keep).map(|k| y[k]).collect();
        let b = ridge(&xs, &ys);
        for k in (fold..x.len()).step_by(FOLDS) {
            held[k] = 1.0 + dot(&x[k], &b);
        }
    }
    (beta, held)
}

impl Correction {
    /// The factor of record `i`'s table flow (1 when off).
    fn factor(&self, i: usize) -> f64 {
        self.beta.map_or(1.0, |b| 1.0 + dot(&self.phi[i], &b))
    }

    /// The flow of record `i`'s table `m` corrected (unchanged when off).
    pub(crate) fn corrected(&self, i: usize, mut m: RecordMeans) -> RecordMeans {
        m.mean_flow_m3_s *= self.factor(i);
        m
    }

    /// [`Correction::corrected`] for a checked record: by its held-out factor.
    pub(crate) fn held_out(&self, i: usize, mut m: RecordMeans) -> RecordMeans {
        m.mean_flow_m3_s *= self.held_out.get(&i).copied().unwrap_or(self.factor(i));
        m
    }

    /// A factor that is not a non-negative number (a correction larger than the flow) is
    /// refused, naming the record.
    fn refuse_negative(&self) -> Result<()> {
        let all = (0..self.phi.len()).map(|i| (i, self.factor(i)));
        let held = self.held_out.iter().map(|(&i, &f)| (i, f));
        for (i, f) in all.chain(held) {
            if !(f.is_finite() && f >= 0.0) {
                return Err(Error::model(
                    format!("table shape correction of record {i}"),
                    format!("the flow factor {f} is not a non-negative number (the shape deviation is outside what the check records cover; set [table] shape_correction = \"off\")"),
                ));
            }
        }
        Ok(())
    }
}

impl RecordTable {
    /// Whether the shape correction runs: `bands`, or `auto` with a measured record.
    fn shape_on(&self, study: &Study) -> bool {
        match self.settings.shape_correction {
            ShapeCorrectionMode::Off => false,
            ShapeCorrectionMode::Bands => true,
            ShapeCorrectionMode::Auto => super::records_of(study).is_ok_and(|s| {
                s.records
                    .iter()
                    .any(|r| matches!(r.sea, crate::sea::record_rows::RecordSea::Measured(_)))
            }),
        }
    }

    /// The regression row of every record the table holds ([`row`] of its deviation from
    /// its cell's corners) and the centres c_h, c_t.
    fn deviations(&self, study: &Study) -> Result<(Vec<Row>, [f64; 2])> {
        let all: Vec<usize> = (0..self.records.len()).collect();
        let preps = self.prepare(study, &study.drive, &all)?;
        let node_f: Vec<(Features, RelativeFeatures)> = self
            .nodes
            .iter()
            .map(|n| {
                (
                    features(&n.spectrum),
                    relative_features(&n.spectrum, te_of(&n.x)),
                )
            })
            .collect();
        let logs = |r: &super::TableRecord| [r.head.hm0_m.ln(), r.head.te_s.ln()];
        let held: Vec<[f64; 2]> = self
            .records
            .iter()
            .filter(|r| r.x.is_some())
            .map(logs)
            .collect();
        let n = held.len().max(1) as f64;
        let centre: [f64; 2] = std::array::from_fn(|k| held.iter().map(|l| l[k]).sum::<f64>() / n);
        let rows = self.records.iter().zip(&preps).map(|(r, p)| {
            let Some(x) = r.x else {
                return [0.0; COLUMNS];
            };
            let [h, t] = logs(r);
            let mut d = Deviation {
                phi: features(&p.spectrum),
                relative: relative_features(&p.spectrum, r.head.te_s),
                ln_hm0: h - centre[0],
                ln_te: t - centre[1],
            };
            for (c, w) in self.grid.stencil(&x).corners {
                let (f, g) = &node_f[self.index[&key_of(&c)]];
                d.phi.iter_mut().zip(f).for_each(|(v, n)| *v -= w * n);
                d.relative.iter_mut().zip(g).for_each(|(v, n)| *v -= w * n);
            }
            row(&d)
        });
        Ok((rows.collect(), centre))
    }

    /// Fit the shape correction on the checked records' exact means against the table
    /// interpolated on the streams they are compared on (`pairs`).
    pub(super) fn fit_shape(&mut self, study: &Study, pairs: &Pairs) -> Result<()> {
        if !self.shape_on(study) {
            return Ok(());
        }
        let (phi, centre) = self.deviations(study)?;
        let floor = self.settings.flow_floor_m3_s;
        let (mut x, mut y, mut idx) = (vec![], vec![], vec![]);
        for ((&i, e), t) in self.check.iter().zip(&pairs.exact).zip(&pairs.table) {
            let (qt, qe) = (t.mean_flow_m3_s, e.mean_flow_m3_s);
            x.push(phi[i]);
            y.push((qe - qt) / qt.max(floor));
            idx.push(i);
        }
        let (beta, held) = fit_held_out(&x, &y);
        let c = Correction {
            phi,
            beta: Some(beta),
            centre,
            held_out: idx.into_iter().zip(held).collect(),
        };
        c.refuse_negative()?;
        self.shape = c;
        Ok(())
    }

    /// `table_check.shape_correction` of a check: the checked records' exact means against
    /// the table interpolated on the streams they are compared on (`pairs`).
    pub(super) fn shape_report(&self, study: &Study, pairs: &Pairs) -> ShapeCorrectionReport {
        let floor = self.settings.flow_floor_m3_s;
        let before: Vec<f64> = pairs
            .table
            .iter()
            .zip(&pairs.exact)
            .map(|(t, e)| flow_error(t.mean_flow_m3_s, e.mean_flow_m3_s, floor))
            .collect();
        let g = &self.node_grid;
        let limited = self
            .nodes
            .iter()
            .filter(|n| (super::family::epsilon0(&n.spectrum) - n.x[2]).abs() > 1e-3)
            .count();
        let on = self.shape_on(study);
        let part = |a: usize, n: usize| {
            let b = self.shape.beta.as_ref();
            b.map(|b| b[a..a + n].to_vec()).unwrap_or_default()
        };
        let term = |k: usize| part(k * BANDS, BANDS);
        let main = |k: usize| self.shape.beta.map_or(0.0, |b| b[COLUMNS - 2 + k]);
        ShapeCorrectionReport {
            method: if on {
                ShapeCorrectionMode::Bands
            } else {
                ShapeCorrectionMode::Off
            },
            node_band: self.settings.node_band,
            node_band_hz: [g[0], g[g.len() - 1]],
            nodes_width_limited: limited,
            band_edges_hz: EDGES_HZ.to_vec(),
            coefficients: term(0),
            coefficients_ln_hm0: term(1),
            coefficients_ln_te: term(2),
            relative_band_edges: RELATIVE_EDGES.to_vec(),
            coefficients_relative: part(BANDS * TERMS, RELATIVE_BANDS),
            coefficient_ln_hm0: main(0),
            coefficient_ln_te: main(1),
            centre_ln_hm0_m: self.shape.centre[0],
            centre_ln_te_s: self.shape.centre[1],
            folds: FOLDS,
            flow_error_before: ErrorQuantiles::of(&before),
        }
    }
}

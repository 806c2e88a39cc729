//! Spectral shape in table mode (`[table] node_band`, `[table] shape_correction`,
//! docs/study.md "Spectral shape in table mode"):
//! * the correction's regression recovers a known (closed-form) linear response of the flow
//!   to the band-share deviations, and its certified error is held out: on a response with no
//!   relation to the features the held-out error is not the (optimistic) training fit;
//! * on measured two-peaked spectra (two days of the NDBC month) the nodes on the records'
//!   band reproduce the exact simulation better than nodes with the family's tail above
//!   NDBC's 0.485 Hz, the table's `flow_error` is the held-out corrected one, and the
//!   correction's fit is certified against the same check's exact simulations;
//! * on records of the node family's own shape (JONSWAP) the default (`auto`) is off and the
//!   band-share deviations of a record from its node vanish;
//! * round 3: a response whose band sensitivity grows with ln Hm0 and ln Te (closed form) is
//!   recovered out of sample by the correction's rows and not by the band shares alone, and
//!   the relative band shares (in f Te) of a self-similar spectrum do not move with its period.

mod common;

use common::{ndbc_study_with, study_table, STUDY_FLOAT, STUDY_PUMP};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use wavepump::study::record_study::run_record_study;
use wavepump::study::table::shape::{self, Deviation, Features, BANDS, RELATIVE_BANDS};
use wavepump::study::table::{NodeBand, ShapeCorrectionMode};

/// `n` rows of band-share deviations (zero sum, as shares of one variance are) from `seed`.
fn deviations(n: usize, seed: u64) -> Vec<Features> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let mut v: Features = std::array::from_fn(|_| rng.random_range(-0.05..0.05));
            let m = v.iter().sum::<f64>() / BANDS as f64;
            v.iter_mut().for_each(|x| *x -= m);
            v
        })
        .collect()
}

fn dot(a: &Features, b: &Features) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A flow whose relative change is exactly linear in the deviations, y = phi . beta (closed
/// form): the held-out factors predict every row's response within the ridge's shrinkage
/// (penalty 1e-2 per row on unit columns: about 1 %, 3 % allowed), and a row with phi = 0
/// (a record on the family's shape) gets factor 1 exactly.
#[test]
fn the_correction_recovers_a_linear_response_out_of_sample() {
    let beta: Features = std::array::from_fn(|b| 0.8 * ((b as f64) * 0.7).sin() - 0.3);
    let mut x = deviations(200, 7);
    x.push([0.0; BANDS]);
    let y: Vec<f64> = x.iter().map(|p| dot(p, &beta)).collect();
    let (_, held) = shape::fit_held_out(&x, &y);
    let scale = y.iter().map(|v| v.abs()).fold(0.0, f64::max);
    for (k, (f, t)) in held.iter().zip(&y).enumerate() {
        assert!(
            (f - 1.0 - t).abs() <= 0.03 * scale,
            "row {k}: held-out {} vs {t}",
            f - 1.0
        );
    }
    assert_eq!(*held.last().unwrap(), 1.0, "phi = 0 gives no correction");
}

/// A response with no relation to the features (pure noise): the fit on all rows explains
/// some of it (a training fit is optimistic), the held-out prediction does not (its error is
/// no smaller than the noise itself): the certified error is the held-out one.
#[test]
fn the_certified_error_is_held_out_not_the_training_fit() {
    let x = deviations(200, 11);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let y: Vec<f64> = (0..x.len())
        .map(|_| rng.random_range(-0.02..0.02))
        .collect();
    let (beta, held) = shape::fit_held_out(&x, &y);
    let rms = |r: &mut dyn Iterator<Item = f64>| {
        let v: Vec<f64> = r.collect();
        (v.iter().map(|e| e * e).sum::<f64>() / v.len() as f64).sqrt()
    };
    let noise = rms(&mut y.iter().copied());
    let train = rms(&mut x.iter().zip(&y).map(|(p, t)| t - dot(p, &beta)));
    let test = rms(&mut held.iter().zip(&y).map(|(f, t)| t - (f - 1.0)));
    assert!(train < noise, "training fit {train} vs noise {noise}");
    assert!(test > train, "held out {test} vs training {train}");
    assert!(test >= 0.99 * noise, "held out {test} vs noise {noise}");
    assert_eq!(held.len(), x.len());
}

/// A table study on `days` of the NDBC month from 2018-01-04 (`common::ndbc_study_with`),
/// `table` as its `[table]` section.
fn ndbc_study(days: u32, table: &str) -> (tempfile::TempDir, PathBuf) {
    ndbc_study_with(days, "evaluation = \"table\"", &format!("[table]\n{table}"))
}

/// The band of the whole default grid, 0.01 to 2 Hz.
fn whole_grid(band: [f64; 2]) -> bool {
    (band[0] - 0.01).abs() < 1e-9 && (band[1] - 2.0).abs() < 1e-9
}

fn check_of(p: &Path) -> wavepump::study::table::TableCheck {
    let st = wavepump::study::load_study(p).unwrap();
    let r = run_record_study(&st, false).unwrap();
    r.summary.table_check.unwrap()
}

/// On measured spectra: the nodes on the records' band (0.02 to 0.485 Hz) reproduce the
/// exact simulation better than nodes with the family's tail above it (energy no record has,
/// at this float's heave resonance); `auto` corrects the shape, its `flow_error` is the
/// held-out one and `flow_error_before` the uncorrected table's, whose p95 is the p95 the
/// same table gives with the correction off.
#[test]
fn on_measured_spectra_the_records_band_and_the_correction_reduce_the_error() {
    let fixed = "max_refinements = 1\nmin_realisations = 16\nmax_realisations = 16\n";
    let (_a, band) = ndbc_study(2, fixed);
    let (_b, full) = ndbc_study(2, &format!("{fixed}node_band = \"full\"\n"));
    let (_c, off) = ndbc_study(2, &format!("{fixed}shape_correction = \"off\"\n"));
    let (cb, cf, co) = (check_of(&band), check_of(&full), check_of(&off));
    let s = &cb.shape_correction;
    assert_eq!(s.method, ShapeCorrectionMode::Bands);
    assert_eq!(s.node_band, NodeBand::Records);
    assert!((s.node_band_hz[0] - 0.02).abs() < 1e-9 && (s.node_band_hz[1] - 0.485).abs() < 1e-9);
    assert!(whole_grid(cf.shape_correction.node_band_hz));
    assert_eq!(s.coefficients.len(), BANDS);
    assert!(s.coefficients.iter().all(|b| b.is_finite()));
    assert_eq!(s.coefficients_ln_hm0.len(), BANDS);
    assert_eq!(s.coefficients_ln_te.len(), BANDS);
    assert_eq!(s.coefficients_relative.len(), RELATIVE_BANDS);
    assert_eq!(s.relative_band_edges.len() + 1, RELATIVE_BANDS);
    assert!(s.centre_ln_hm0_m.is_finite() && s.centre_ln_te_s > 1.0);
    // The same table with the correction off gives the uncorrected error.
    assert_eq!(co.shape_correction.method, ShapeCorrectionMode::Off);
    assert!(co.shape_correction.coefficients.is_empty());
    assert_eq!(co.flow_error, s.flow_error_before, "{co:#?}");
    assert_eq!(co.flow_error, co.shape_correction.flow_error_before);
    // The records' band beats the family's tail (on the month: p95 2.90 -> 1.35 %; on these
    // two days, noisier, measured 2.36 -> 2.32 %), and the held-out correction beats the
    // uncorrected table (measured here 2.32 -> 1.51 %).
    let (p_records, p_full) = (
        s.flow_error_before.p95,
        cf.shape_correction.flow_error_before.p95,
    );
    assert!(
        p_records < p_full,
        "records' band {p_records} vs full grid {p_full}"
    );
    assert!(
        cb.flow_error.p95 < 0.8 * p_records,
        "held out {:?} vs uncorrected {:?}",
        cb.flow_error,
        s.flow_error_before
    );
    assert!(cb.flow_error.p95.is_finite() && cb.flow_error.max >= cb.flow_error.p95);
}

/// On the node family's own shape (JONSWAP records, the synthetic hindcast's kind) `auto`
/// is off: no coefficients and the uncorrected table; and a record's band shares equal the
/// family's JONSWAP spectrum of the same parameters on the same grid (phi = 0).
#[test]
fn on_the_family_shape_the_correction_is_zero() {
    let grid = wavepump::sea::sea_state::default_grid_hz();
    let s = wavepump::sea::Spectrum::jonswap(1.5, 8.0, Some(3.3), false, &grid, None)
        .unwrap()
        .spectrum;
    let t = s.scaled(4.0).unwrap();
    let (a, b) = (shape::features(&s), shape::features(&t));
    assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    assert_eq!(a, b, "band shares are of the shape, not the height");
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("time,hs_m,tp_s\n");
    for i in 0..60 {
        let hs = 1.0 + 0.8 * (i as f64 / 9.0).sin();
        csv.push_str(&format!(
            "2030-01-{:02}T{:02}:00:00Z,{hs:.3},7.5\n",
            1 + i / 24,
            i % 24
        ));
    }
    std::fs::write(dir.path().join("h.csv"), csv).unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n",
    )
    .unwrap();
    let text = format!(
        "name = \"tab\"\n{STUDY_PUMP}{STUDY_FLOAT}{}evaluation = \"table\"\n[tank]\nvolume_m3 = 1.0\n[outputs]\nplots = false\n[table]\nmax_realisations = 8\n",
        study_table(1, 120.0, 11, 0.0002)
    );
    let p = dir.path().join("study.toml");
    std::fs::write(&p, text).unwrap();
    let c = check_of(&p);
    let s = &c.shape_correction;
    assert_eq!(s.method, ShapeCorrectionMode::Off);
    assert!(s.coefficients.is_empty());
    assert!(whole_grid(s.node_band_hz));
    assert_eq!(c.flow_error, s.flow_error_before);
}

/// The held-out rms error of `fit_held_out` on rows `x` against `y`.
fn held_out_rms<const K: usize>(x: &[[f64; K]], y: &[f64]) -> f64 {
    let (_, held) = shape::fit_held_out(x, y);
    let s: f64 = held
        .iter()
        .zip(y)
        .map(|(f, t)| (t - (f - 1.0)).powi(2))
        .sum();
    (s / y.len() as f64).sqrt()
}

/// A flow whose band sensitivity depends on the sea (closed form):
/// y = phi . beta (1 + 3 l_h - 2 l_t) + r . gamma + 0.01 l_h, with l_h, l_t the centred
/// ln Hm0 and ln Te and r the relative band deviations. The correction's rows ([`shape::row`])
/// hold every term, so their held-out prediction is within the ridge's shrinkage (5 % of the
/// response's rms); the band shares alone (round 2's rows) miss the interaction and the
/// rest (more than 30 % of the rms left).
#[test]
fn the_rows_recover_a_sensitivity_that_grows_with_the_sea() {
    let phi = deviations(400, 21);
    let rel = deviations(400, 22);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(23);
    let beta: Features = std::array::from_fn(|b| 0.6 * ((b as f64) * 0.9).cos());
    let devs: Vec<Deviation> = phi
        .iter()
        .zip(&rel)
        .map(|(p, r)| Deviation {
            phi: *p,
            relative: std::array::from_fn(|b| r[b % BANDS]),
            ln_hm0: rng.random_range(-0.8..0.8),
            ln_te: rng.random_range(-0.3..0.3),
        })
        .collect();
    let y: Vec<f64> = devs
        .iter()
        .map(|d| {
            let g: f64 = d
                .relative
                .iter()
                .enumerate()
                .map(|(b, v)| v * (0.2 - 0.04 * b as f64))
                .sum();
            dot(&d.phi, &beta) * (1.0 + 3.0 * d.ln_hm0 - 2.0 * d.ln_te) + g + 0.01 * d.ln_hm0
        })
        .collect();
    let rms = (y.iter().map(|v| v * v).sum::<f64>() / y.len() as f64).sqrt();
    let rows: Vec<shape::Row> = devs.iter().map(shape::row).collect();
    let full = held_out_rms(&rows, &y);
    let bands = held_out_rms(&phi, &y);
    assert!(
        full < 0.05 * rms,
        "rows: held out rms {full} vs response rms {rms}"
    );
    assert!(bands > 0.3 * rms, "band shares alone: {bands} vs {rms}");
    // A record on the family's shape at a node (every deviation 0) is not corrected, whatever
    // its logarithms' terms: only the main effects remain.
    let at_node = shape::row(&Deviation {
        phi: [0.0; BANDS],
        relative: [0.0; RELATIVE_BANDS],
        ln_hm0: 0.0,
        ln_te: 0.0,
    });
    assert!(at_node.iter().all(|v| *v == 0.0));
}

/// JONSWAP spectra of one gamma are self-similar in f Tp (so in f Te): their relative band
/// shares agree at 6 s and 12 s (on a 0.2 mHz grid, to its binning: 0.005), while their shares
/// in absolute frequency do not.
#[test]
fn relative_shares_are_of_the_shape_not_the_period() {
    let grid: Vec<f64> = (50..=10_000).map(|k| f64::from(k) * 2e-4).collect();
    let spec = |tp: f64| {
        wavepump::sea::Spectrum::jonswap(2.0, tp, Some(2.0), false, &grid, None)
            .unwrap()
            .spectrum
    };
    let (a, b) = (spec(6.0), spec(12.0));
    let te = |s: &wavepump::sea::Spectrum| s.moment(-1) / s.moment(0);
    let (ra, rb) = (
        shape::relative_features(&a, te(&a)),
        shape::relative_features(&b, te(&b)),
    );
    assert!((ra.iter().sum::<f64>() - 1.0).abs() < 1e-12);
    for (x, y) in ra.iter().zip(&rb) {
        assert!((x - y).abs() < 0.005, "{ra:?} vs {rb:?}");
    }
    let (fa, fb) = (shape::features(&a), shape::features(&b));
    let moved = fa
        .iter()
        .zip(&fb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(moved > 0.2, "absolute shares move with the period: {moved}");
}

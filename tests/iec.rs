//! IEC TS 62600-100 matrices and annual energy against MHKiT 1.1.2's values on a committed
//! per-record table (tests/data/iec/: records.csv, golden.json, make_golden.py).

use serde_json::Value;
use wavepump::study::iec::{centres, matrices, IecBins, IecMatrices};

fn table() -> Vec<(f64, f64, f64, f64, f64)> {
    let text = std::fs::read_to_string("tests/data/iec/records.csv").unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            (v[0], v[1], v[2], v[3], 1.0)
        })
        .collect()
}

fn golden() -> Value {
    serde_json::from_str(&std::fs::read_to_string("tests/data/iec/golden.json").unwrap()).unwrap()
}

fn close(name: &str, got: &[Vec<f64>], want: &Value) {
    let want = want.as_array().unwrap();
    assert_eq!(got.len(), want.len(), "{name}: rows");
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        let w = w.as_array().unwrap();
        assert_eq!(g.len(), w.len(), "{name}: columns");
        for (k, (g, w)) in g.iter().zip(w).enumerate() {
            match w.as_f64() {
                None => assert!(g.is_nan(), "{name}[{i}][{k}]: MHKiT empty, got {g}"),
                Some(w) => assert!(
                    (g - w).abs() <= 1e-9 * w.abs().max(1e-300) || g == &w,
                    "{name}[{i}][{k}]: {g} against MHKiT {w}"
                ),
            }
        }
    }
}

fn ours() -> IecMatrices {
    matrices(&table(), IecBins::default())
}

#[test]
fn bin_centres_are_mhkit_s() {
    let g = golden();
    let m = ours();
    let c = |k: &str| -> Vec<f64> {
        g[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    };
    assert_eq!(m.hm0_centres_m, c("hm0_centres_m"));
    assert_eq!(m.te_centres_s, c("te_centres_s"));
    assert_eq!(centres(7.2, 0.5).last(), Some(&7.0));
    assert_eq!(centres(7.3, 0.5).last(), Some(&7.5));
}

#[test]
fn capture_width_matrices_equal_mhkit() {
    let g = golden();
    let m = ours();
    close("mean", &m.capture_width_mean_m, &g["capture_width_mean"]);
    close("std", &m.capture_width_std_m, &g["capture_width_std"]);
    close("count", &m.capture_width_count, &g["capture_width_count"]);
    close("min", &m.capture_width_min_m, &g["capture_width_min"]);
    close("max", &m.capture_width_max_m, &g["capture_width_max"]);
    close("frequency", &m.frequency, &g["capture_width_frequency"]);
}

#[test]
fn flux_power_and_annual_energy_equal_mhkit() {
    let g = golden();
    let m = ours();
    close("J", &m.energy_flux_mean_w_m, &g["wave_energy_flux_mean"]);
    close("power", &m.power_w, &g["power_matrix"]);
    let want = g["maep_wh"].as_f64().unwrap() / 1000.0;
    let got = m.mean_annual_energy_production_kwh;
    assert!(
        (got - want).abs() <= 1e-9 * want,
        "MAEP {got} kWh against MHKiT {want}"
    );
}

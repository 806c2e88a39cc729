//! Spectral metrics against MHKiT-Python's published validation values.

use wavepump::sea::metrics::{
    spectral_width, wave_power_deep_w_m, wave_power_w_m, SpectralMetrics,
};
use wavepump::sea::ndbc::read_swden;
use wavepump::sea::spectrum::{uniform_grid, Spectrum};

const CDIP: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/mhkit_ValData2_CDiP.json"
);
const NDBC: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/sea-states/data/mhkit_ndbc_swden_2018-01.txt"
);

fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// (spectrum, metrics object, J object, h, rho, g) of one CDIP case.
fn cdip(case: &str) -> (Spectrum, serde_json::Value) {
    let text = std::fs::read_to_string(CDIP).expect("MHKiT validation JSON");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let c = v[case].clone();
    let mut rows: Vec<(f64, f64, f64)> = c["S"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(f, s)| {
            (
                f.parse::<f64>().unwrap(),
                s.as_f64().unwrap(),
                c["freqBinWidth"][f].as_f64().unwrap(),
            )
        })
        .collect();
    rows.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let s = Spectrum::new(
        rows.iter().map(|r| r.0).collect(),
        rows.iter().map(|r| r.1).collect(),
        Some(rows.iter().map(|r| r.2).collect()),
    )
    .unwrap();
    (s, c)
}

fn check_cdip(case: &str, hm0: f64, te: f64, t02: f64, tp: f64, eps0: f64) {
    let (s, c) = cdip(case);
    let m = SpectralMetrics::of(&s);
    // the values quoted in the brief
    assert!(rel(m.hm0_m, hm0) < 1e-6, "{case} Hm0 {}", m.hm0_m);
    assert!(rel(m.te_s, te) < 1e-6, "{case} Te {}", m.te_s);
    assert!(rel(m.t02_s, t02) < 1e-6, "{case} T02 {}", m.t02_s);
    assert!((m.tp_s - tp).abs() < 0.5e-4, "{case} Tp {}", m.tp_s);
    assert!(rel(m.epsilon0, eps0) < 1e-6, "{case} eps0 {}", m.epsilon0);
    assert_eq!(spectral_width(&s), m.epsilon0);
    // the full-precision values stored in the JSON
    let mj = &c["metrics"];
    assert!(rel(m.hm0_m, mj["Hm0"].as_f64().unwrap()) < 1e-12);
    assert!(rel(m.te_s, mj["Te"].as_f64().unwrap()) < 1e-12);
    assert!(rel(m.t02_s, mj["T0"].as_f64().unwrap()) < 1e-12);
    assert!(rel(m.tp_s, mj["Tp"].as_f64().unwrap()) < 1e-12);
    assert!(rel(m.epsilon0, mj["v"].as_f64().unwrap()) < 1e-10);
    // moments
    for (n, key) in [(-1, "-1"), (0, "0"), (1, "1"), (2, "2"), (4, "4")] {
        let want = c["m"][key].as_f64().unwrap();
        assert!(rel(s.moment(n), want) < 1e-12, "{case} m{n}");
    }
}

#[test]
fn cdip1_metrics() {
    check_cdip("CDiP1", 3.0480892, 8.9033545, 6.9774889, 11.7647, 0.3002076);
}

#[test]
fn cdip6_metrics() {
    check_cdip("CDiP6", 1.0297165, 6.5135638, 4.9428634, 8.3333, 0.3883906);
}

#[test]
fn cdip_wave_power_finite_depth() {
    for case in ["CDiP1", "CDiP6"] {
        let (s, c) = cdip(case);
        let h = c["h"].as_array().unwrap();
        let rho = c["rho"].as_array().unwrap();
        let g = c["g"].as_array().unwrap();
        for i in 0..h.len() {
            let (h, rho, g) = (
                h[i].as_f64().unwrap(),
                rho[i].as_f64().unwrap(),
                g[i].as_f64().unwrap(),
            );
            let want = c["J"][i.to_string()].as_f64().unwrap();
            let got = wave_power_w_m(&s, h, rho, g).unwrap();
            // MHKiT solves the dispersion relation to its solver's tolerance (~1e-8)
            assert!(
                rel(got, want) < 1e-6,
                "{case} h {h} rho {rho}: {got} vs {want}"
            );
        }
    }
}

#[test]
fn deep_water_power_formula_and_limit() {
    let (s, _) = cdip("CDiP1");
    let m = s.metrics();
    let j = wave_power_deep_w_m(&s, 1025.0, 9.81);
    let want = 1025.0 * 9.81f64.powi(2) / (64.0 * std::f64::consts::PI) * m.hm0_m.powi(2) * m.te_s;
    assert!(rel(j, want) < 1e-14);
    // the finite-depth sum in very deep water tends to the same as sum rho g S df g/(4 pi f)
    // = rho g^2/(4 pi) m_-1 = rho g^2/(64 pi) Hm0^2 Te.
    let jd = wave_power_w_m(&s, 1e4, 1025.0, 9.81).unwrap();
    assert!(rel(jd, j) < 1e-12, "{jd} vs {j}");
    let ji = wave_power_w_m(&s, f64::INFINITY, 1025.0, 9.81).unwrap();
    assert!(rel(ji, j) < 1e-12);
    assert!(wave_power_w_m(&s, 0.0, 1025.0, 9.81).is_err());
}

#[test]
fn ndbc_first_record_mhkit_bin_widths() {
    let d = read_swden(NDBC).unwrap();
    assert_eq!(d.freq_hz.len(), 47);
    let r = &d.records[0];
    assert_eq!(r.timestamp, "2018-01-01 00:40");
    assert_eq!(r.line, 2);
    let m = r.spectrum.metrics();
    assert!(rel(m.hm0_m, 0.939574) < 1e-6, "Hm0 {}", m.hm0_m);
    assert!(rel(m.te_s, 7.458731) < 1e-6, "Te {}", m.te_s);
    // MHKiT convention: df_0 = f1 - f0, then backward differences
    let w = r.spectrum.bin_width_hz();
    assert!((w[0] - 0.0125).abs() < 1e-15 && (w[1] - 0.0125).abs() < 1e-15);
    assert!((w[46] - 0.02).abs() < 1e-12);
    // every row of this file is complete
    assert_eq!(d.records.len() + d.skipped.len(), 743);
    assert!(d.skipped.is_empty(), "{:?}", d.skipped.first());
}

fn fine_grid() -> Vec<f64> {
    uniform_grid(0.005, 5.0, 20_000).unwrap()
}

#[test]
fn jonswap_hm0_close_to_hs_and_exact_when_renormalised() {
    let grid = fine_grid();
    for &(hs, tp) in &[(2.0, 8.0), (1.0, 5.0), (4.0, 14.0)] {
        let j = Spectrum::jonswap(hs, tp, Some(3.3), false, &grid, None).unwrap();
        assert!(!j.gamma_defaulted);
        let hm0 = j.spectrum.metrics().hm0_m;
        assert!(rel(hm0, hs) < 0.02, "Hs {hs} Tp {tp}: Hm0 {hm0}");
        let j = Spectrum::jonswap(hs, tp, Some(3.3), true, &grid, None).unwrap();
        assert!(rel(j.spectrum.metrics().hm0_m, hs) < 1e-12);
        // peak where it should be (grid step 0.00025 Hz)
        assert!((1.0 / j.spectrum.metrics().tp_s - 1.0 / tp).abs() < 3e-4);
    }
    // renormalised on a coarse grid too
    let coarse = uniform_grid(0.03, 0.6, 30).unwrap();
    let j = Spectrum::jonswap(2.0, 9.0, None, true, &coarse, None).unwrap();
    assert!(rel(j.spectrum.metrics().hm0_m, 2.0) < 1e-12);
}

#[test]
fn jonswap_gamma_one_is_pierson_moskowitz() {
    let grid = fine_grid();
    let j = Spectrum::jonswap(2.5, 10.0, Some(1.0), false, &grid, None).unwrap();
    let pm = Spectrum::pierson_moskowitz(2.5, 10.0, &grid, None).unwrap();
    for (a, b) in j.spectrum.density_m2_hz().iter().zip(pm.density_m2_hz()) {
        assert!((a - b).abs() <= 1e-14 * b.abs().max(1e-300));
    }
    // PM integrates to Hs on a wide fine grid
    assert!(rel(pm.metrics().hm0_m, 2.5) < 1e-3);
}

#[test]
fn jonswap_default_gamma_reported() {
    let grid = fine_grid();
    // Tp/sqrt(Hs) = 7/2 = 3.5 -> 5
    let j = Spectrum::jonswap(4.0, 7.0, None, false, &grid, None).unwrap();
    assert!(j.gamma_defaulted);
    assert_eq!(j.gamma, 5.0);
    // 12/1 -> 1
    let j = Spectrum::jonswap(1.0, 12.0, None, false, &grid, None).unwrap();
    assert_eq!(j.gamma, 1.0);
}

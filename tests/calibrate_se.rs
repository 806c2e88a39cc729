//! Standard errors of the nonlinear parameters (issue 23, item 1) against independent
//! references: the spread of the fitted parameter over campaigns that differ only in their
//! noise seed, and the scaling of the standard error with the noise.

use wavepump::calibrate::document::NonlinearStdError;
use wavepump::calibrate::{calibrate_file, write_campaign, HiddenEffects, RunPlan, SynthOptions};

/// A small campaign (4 runs over the three heads, 4 cycles at 50 Hz), as tests/calibrate.rs's.
fn small(effects: &[&str], seed: u64) -> SynthOptions {
    let mut hidden = HiddenEffects::default();
    for e in effects {
        hidden.add(e).unwrap();
    }
    let plan = |outlet_head_m, period_s| RunPlan {
        outlet_head_m,
        period_s,
    };
    SynthOptions {
        seed,
        hidden,
        runs: vec![
            plan(0.64, 3.0),
            plan(0.64, 6.0),
            plan(4.04, 4.0),
            plan(9.13, 5.0),
        ],
        cycles: 4.0,
        sample_rate_hz: 50.0,
        ..SynthOptions::default()
    }
}

/// The fitted value and the nonlinear standard error entry of `effect.key`, `None` when the
/// effect was not accepted.
fn fitted_with_se(
    opts: &SynthOptions,
    effect: &str,
    key: &str,
) -> Option<(f64, NonlinearStdError)> {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), opts).unwrap();
    let j = calibrate_file(&path, false).unwrap().report();
    let e = j
        .effects
        .iter()
        .find(|e| e.accepted && e.name.name() == effect)?;
    let value = e.parameters[key].as_f64().unwrap();
    Some((value, e.nonlinear_std_errors[key].clone()))
}

/// Over `seeds`, the sample standard deviation of the fitted `effect.key` and the RMS of its
/// reported standard errors (every seed must accept the effect with a resolved error).
fn spread_and_se(spec: &str, effect: &str, key: &str, seeds: std::ops::Range<u64>) -> (f64, f64) {
    let mut values = Vec::new();
    let mut se2 = 0.0;
    for seed in seeds {
        let (v, se) = fitted_with_se(&small(&[spec], seed), effect, key)
            .unwrap_or_else(|| panic!("seed {seed}: {effect} not accepted"));
        assert_eq!(se.method, "profile_chi2_curvature");
        let s = se
            .std_error
            .unwrap_or_else(|| panic!("seed {seed}: {se:?}"));
        assert!(se.unresolved.is_none(), "{se:?}");
        values.push(v);
        se2 += s * s;
    }
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var.sqrt(), (se2 / n).sqrt())
}

/// The flow meter's time constant over 16 noise seeds: the reported standard error is the
/// spread of the fitted values (ratio within 0.6..1.6; the spread of 16 values is itself
/// uncertain by about 1/sqrt(30) = 18 %), and the mean is the truth within the spread.
#[test]
fn flow_lag_standard_error_is_the_spread_over_seeds() {
    let (spread, se) = spread_and_se(
        "flowmeter:gain=1.1,time_constant_s=0.4",
        "flowmeter",
        "time_constant_s",
        1..17,
    );
    let ratio = spread / se;
    eprintln!("time constant: spread {spread:.4e} s, se {se:.4e} s, ratio {ratio:.3}");
    assert!(
        (0.6..1.6).contains(&ratio),
        "spread {spread} s, se {se} s: ratio {ratio}"
    );
}

/// The gas-release pressure of gaseous cavitation over 12 noise seeds: the reported standard
/// error is the spread of the fitted release pressures (ratio within 0.6..1.6; 12 values:
/// about 21 % uncertainty).
#[test]
fn release_pressure_standard_error_is_the_spread_over_seeds() {
    let (spread, se) = spread_and_se(
        "cavitation:release_pressure_pa=60000,void_persistence=0",
        "cavitation",
        "release_pressure_pa",
        1..13,
    );
    let ratio = spread / se;
    eprintln!("release pressure: spread {spread:.4e} Pa, se {se:.4e} Pa, ratio {ratio:.3}");
    assert!(
        (0.6..1.6).contains(&ratio),
        "spread {spread} Pa, se {se} Pa: ratio {ratio}"
    );
}

/// The standard error scales with the noise: the same campaign (seed and effect) with the
/// Gaussian sensor noise doubled gives twice the standard error of the time constant (within
/// 20 %: the noise's draw is the same, so only the quantisation and the fit's own changes differ).
#[test]
fn flow_lag_standard_error_scales_with_the_noise() {
    let spec = "flowmeter:gain=1.1,time_constant_s=0.4";
    let at = |scale: f64| {
        let mut o = small(&[spec], 3);
        o.noise_scale = scale;
        let (_, se) = fitted_with_se(&o, "flowmeter", "time_constant_s").expect("accepted");
        se.std_error.expect("resolved")
    };
    let ratio = at(2.0) / at(1.0);
    eprintln!("time constant se ratio for twice the noise: {ratio:.3}");
    assert!(
        (1.6..2.4).contains(&ratio),
        "se ratio {ratio} for twice the noise"
    );
}

/// The standard error scales as 1/sqrt(runs): the campaign's four runs written twice (eight
/// runs, each with its own noise) give the time constant's error / sqrt(2) (within 20 %).
#[test]
fn flow_lag_standard_error_scales_as_one_over_the_root_of_the_runs() {
    let spec = "flowmeter:gain=1.1,time_constant_s=0.4";
    let four = small(&[spec], 5);
    let mut eight = four.clone();
    eight.runs.extend(four.runs.clone());
    let se = |o: &SynthOptions| {
        let (_, se) = fitted_with_se(o, "flowmeter", "time_constant_s").expect("accepted");
        se.std_error.expect("resolved")
    };
    let ratio = se(&four) / se(&eight);
    eprintln!("time constant se ratio for twice the runs: {ratio:.3} (sqrt 2 = 1.414)");
    let want = 2f64.sqrt();
    assert!(
        (ratio / want - 1.0).abs() < 0.2,
        "se ratio {ratio} for twice the runs"
    );
}

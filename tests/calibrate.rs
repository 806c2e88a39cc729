//! Calibration against virtual campaigns: each library effect found and recovered, nothing
//! found when nothing is there, out-of-library physics flagged, bad input refused.

use std::path::{Path, PathBuf};
use wavepump::calibrate::report::CavitationLimit;
use wavepump::calibrate::{
    calibrate, calibrate_file, load_campaign, write_campaign, CalibrateOptions, Calibration,
    Channel, HiddenEffects, LibraryEffect, NoiseLevel, RowFit, RunPlan, SynthOptions,
};

#[path = "../src/cli/calibrate.rs"]
#[allow(dead_code)]
mod cli_calibrate;
#[path = "../src/cli/synth_campaign.rs"]
#[allow(dead_code)]
mod cli_synth;

/// A small campaign (4 runs over the three heads, 4 cycles at 50 Hz) so the tests stay fast.
fn small(effects: &[&str], seed: u64) -> SynthOptions {
    let mut hidden = HiddenEffects::default();
    for e in effects {
        hidden.add(e).unwrap();
    }
    SynthOptions {
        seed,
        hidden,
        runs: vec![
            RunPlan {
                outlet_head_m: 0.64,
                period_s: 3.0,
            },
            RunPlan {
                outlet_head_m: 0.64,
                period_s: 6.0,
            },
            RunPlan {
                outlet_head_m: 4.04,
                period_s: 4.0,
            },
            RunPlan {
                outlet_head_m: 9.13,
                period_s: 5.0,
            },
        ],
        cycles: 4.0,
        sample_rate_hz: 50.0,
        ..SynthOptions::default()
    }
}

/// `calibration.json` read as the library's `Calibration` type.
fn read_calibration(path: &Path) -> Calibration {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn calibrated(opts: &SynthOptions) -> (tempfile::TempDir, Calibration) {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), opts).unwrap();
    let cal = calibrate_file(&path, false).unwrap();
    cal.write_outputs(&dir.path().join("out")).unwrap();
    let file = dir.path().join("out/calibration.json");
    // The document reads back as the library's `Calibration` type, which writes it again to
    // the same bytes (compared as text: NaN figures, written `null`, are not equal to
    // themselves).
    let typed = read_calibration(&file);
    let again = serde_json::to_string_pretty(&typed).unwrap() + "\n";
    assert_eq!(again, std::fs::read_to_string(&file).unwrap());
    assert_eq!(
        again,
        serde_json::to_string_pretty(&cal.report()).unwrap() + "\n"
    );
    assert_eq!(typed.unexplained_residual.value, cal.unexplained);
    (dir, typed)
}

fn accepted(j: &Calibration) -> Vec<String> {
    j.effects
        .iter()
        .filter(|e| e.accepted)
        .map(|e| e.name.name().to_string())
        .collect()
}

fn within(j: &Calibration, key: &str, truth: f64, tol: f64) {
    let v = j
        .fitted
        .get(key)
        .and_then(|v| v.as_f64())
        .unwrap_or_else(|| panic!("no fitted `{key}` in {:?}", j.fitted));
    assert!(
        (v / truth - 1.0).abs() <= tol,
        "{key}: fitted {v}, truth {truth}"
    );
}

/// The effect alone is found, its parameters recovered within 10 %, the held-out force error
/// is within 20 % of the noise floor, and nothing unexplained remains.
/// The held-out force error is within 1.2x the campaign's noise floor (issue 23's bar).
fn assert_force_at_noise_floor(j: &Calibration) {
    let noise = j.noise_floor_force_n;
    let fin = j.final_model.heldout_rmse.get(Channel::Force).unwrap();
    assert!(fin <= 1.2 * noise, "held-out {fin} vs noise {noise}");
}

fn check_library_effect(spec: &str, effect: &str, params: &[(&str, f64)]) {
    let (_d, j) = calibrated(&small(&[spec], 11));
    assert_eq!(
        accepted(&j),
        vec![effect.to_string()],
        "{spec}: {:?}",
        j.effects
    );
    for (k, truth) in params {
        within(&j, &format!("{effect}.{k}"), *truth, 0.10);
    }
    within(&j, "orifice_coefficient", 0.4136, 0.05);
    within(&j, "viscous_damping_n_s_m", 1600.0, 0.05);
    let noise = j.noise_floor_force_n;
    let fin = j.final_model.heldout_rmse.get(Channel::Force).unwrap();
    assert!(
        fin <= 1.2 * noise,
        "{spec}: held-out force RMSE {fin} vs noise floor {noise}"
    );
    assert!(j.baseline.heldout_rmse.get(Channel::Force).unwrap() >= 0.99 * fin);
    assert!(
        !j.unexplained_residual.value,
        "{spec}: {:?}",
        j.unexplained_residual
    );
}

#[test]
fn finds_fluid_inertia() {
    check_library_effect(
        "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=6",
        "fluid_inertia",
        &[("inlet_hose_length_m", 3.0), ("outlet_hose_length_m", 6.0)],
    );
}

#[test]
fn finds_coulomb_friction() {
    check_library_effect(
        "coulomb_friction:force_n=35",
        "coulomb_friction",
        &[("force_n", 35.0)],
    );
}

#[test]
fn finds_valve_cracking() {
    check_library_effect(
        "valve_cracking:cracking_pressure_pa=8000",
        "valve_cracking",
        &[("cracking_pressure_pa", 8000.0)],
    );
}

#[test]
fn finds_cavitation() {
    check_library_effect(
        "cavitation:release_pressure_pa=65000",
        "cavitation",
        &[("release_pressure_pa", 65000.0)],
    );
}

#[test]
fn finds_force_offset() {
    check_library_effect(
        "force_offset:offset_n=12",
        "force_offset",
        &[("offset_n", 12.0)],
    );
}

#[test]
fn finds_flowmeter() {
    check_library_effect(
        "flowmeter:gain=1.1,time_constant_s=0.4",
        "flowmeter",
        &[("gain", 1.1), ("time_constant_s", 0.4)],
    );
}

#[test]
fn finds_pressure_offsets() {
    check_library_effect(
        "pressure_offset:p1_pa=1500,p2_pa=-1200,p_supply_pa=800,p_main_out_pa=-900",
        "pressure_offset",
        &[
            ("p1_pa", 1500.0),
            ("p2_pa", -1200.0),
            ("p_supply_pa", 800.0),
            ("p_main_out_pa", -900.0),
        ],
    );
}

#[test]
fn clean_data_gains_no_effect() {
    let (_d, j) = calibrated(&small(&[], 5));
    assert!(accepted(&j).is_empty(), "{:?}", j.effects);
    assert!(!j.unexplained_residual.value);
    within(&j, "orifice_coefficient", 0.4136, 0.02);
    let noise = j.noise_floor_force_n;
    assert!(
        (noise / 4.0 - 1.0).abs() < 0.15,
        "noise floor {noise} (truth 4 N)"
    );
    assert!(j.implausible.is_empty(), "{:?}", j.implausible);
}

#[test]
fn out_of_library_binding_is_unexplained() {
    let (_d, j) = calibrated(&small(
        &["binding:force_n=60,position_m=0.05,width_m=0.02"],
        3,
    ));
    assert!(j.unexplained_residual.value, "{:?}", j.unexplained_residual);
    assert!(!j.unexplained_residual.evidence.is_empty());
}

/// Without the pressure channels friction and cracking look alike: both are reported.
#[test]
fn friction_and_cracking_indistinguishable_without_pressures() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &small(&["coulomb_friction:force_n=35"], 2)).unwrap();
    for f in std::fs::read_dir(dir.path().join("runs")).unwrap() {
        let p = f.unwrap().path();
        let text = std::fs::read_to_string(&p).unwrap();
        let kept: Vec<String> = text
            .lines()
            .map(|l| l.split(',').take(5).collect::<Vec<_>>().join(","))
            .collect();
        std::fs::write(&p, kept.join("\n") + "\n").unwrap();
    }
    let cal = calibrate_file(&path, false).unwrap();
    let j = cal.report();
    let acc = accepted(&j);
    assert_eq!(acc.len(), 1, "{:?}", j.effects);
    assert!(
        acc[0] == "coulomb_friction" || acc[0] == "valve_cracking",
        "{acc:?}: {:?}",
        j.effects
    );
    let ind = &j.indistinguishable;
    assert_eq!(ind.len(), 1, "{ind:?}");
    let pair = [ind[0].accepted, ind[0].indistinguishable_from[0]];
    assert!(
        pair.contains(&LibraryEffect::CoulombFriction)
            && pair.contains(&LibraryEffect::ValveCracking),
        "{pair:?}"
    );
    assert!(cal.summary().contains("cannot be told apart"));
}

#[test]
fn write_pump_fragment_is_a_valid_case_fragment() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(
        dir.path(),
        &small(
            &["coulomb_friction:force_n=35", "force_offset:offset_n=10"],
            4,
        ),
    )
    .unwrap();
    let cal = calibrate_file(&path, false).unwrap();
    let out = dir.path().join("pump.toml");
    cal.write_pump(&out).unwrap();
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Frag {
        pump: wavepump::config::PumpSection,
        fluid: wavepump::config::FluidSection,
        effects: wavepump::config::EffectsSection,
    }
    let f: Frag = wavepump::config::read_toml(&out).unwrap();
    let fluid = f.fluid.validate(&out).unwrap();
    let p = f.pump.validate(&out, &f.fluid).unwrap();
    let e = f.effects.validate(&out, &fluid).unwrap();
    assert!((p.orifice_coefficient / 0.4136 - 1.0).abs() < 0.05);
    let fc = e.coulomb_friction.expect("friction written").force_n;
    assert!((fc / 35.0 - 1.0).abs() < 0.1, "{fc}");
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("# sensor: force_offset.offset_n"), "{text}");
}

// ---- bad input ----

fn campaign_with_bad_run(edit: impl Fn(&Path)) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let mut opts = small(&[], 9);
    opts.runs.truncate(2);
    let path = write_campaign(dir.path(), &opts).unwrap();
    edit(dir.path());
    (dir, path)
}

fn first_csv(dir: &Path) -> PathBuf {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir.join("runs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v[0].clone()
}

fn edit_lines(p: &Path, f: impl Fn(usize, &str) -> Option<String>) {
    let text = std::fs::read_to_string(p).unwrap();
    let out: Vec<String> = text
        .lines()
        .enumerate()
        .filter_map(|(i, l)| f(i, l))
        .collect();
    std::fs::write(p, out.join("\n") + "\n").unwrap();
}

fn expect_error(path: &Path, needles: &[&str]) {
    let err = calibrate_file(path, false)
        .expect_err("bad run must be an error")
        .to_string();
    for n in needles {
        assert!(err.contains(n), "error `{err}` lacks `{n}`");
    }
    // With --skip-bad-runs the run is reported and left out; the rest is calibrated.
    let cal = calibrate_file(path, true).unwrap();
    assert_eq!(cal.campaign.skipped.len(), 1);
    assert!(cal.campaign.skipped[0]
        .reason
        .contains(needles[needles.len() - 1]));
    assert!(cal.summary().contains("skipped run"));
    assert_eq!(cal.report().skipped_runs.len(), 1);
}

#[test]
fn missing_required_column() {
    let (d, p) = campaign_with_bad_run(|d| {
        edit_lines(&first_csv(d), |_, l| {
            Some(
                l.split(',')
                    .filter(|_| true)
                    .enumerate()
                    .filter(|(j, _)| *j != 3)
                    .map(|(_, s)| s)
                    .collect::<Vec<_>>()
                    .join(","),
            )
        })
    });
    expect_error(&p, &["Flow_H0.64_T3_S240_001", "missing column `force_n`"]);
    drop(d);
}

#[test]
fn nan_value() {
    let (_d, p) = campaign_with_bad_run(|d| {
        edit_lines(&first_csv(d), |i, l| {
            Some(if i == 10 {
                let mut c: Vec<&str> = l.split(',').collect();
                c[3] = "NaN";
                c.join(",")
            } else {
                l.to_string()
            })
        })
    });
    expect_error(
        &p,
        &["Flow_H0.64_T3_S240_001", "line 11", "force_n", "not finite"],
    );
}

#[test]
fn non_increasing_time() {
    let (_d, p) = campaign_with_bad_run(|d| {
        let text = std::fs::read_to_string(first_csv(d)).unwrap();
        let line5 = text.lines().nth(5).unwrap().to_string();
        edit_lines(&first_csv(d), |i, l| {
            Some(if i == 6 { line5.clone() } else { l.to_string() })
        })
    });
    expect_error(&p, &["Flow_H0.64_T3_S240_001", "does not increase"]);
}

#[test]
fn run_shorter_than_a_cycle() {
    let (_d, p) = campaign_with_bad_run(|d| {
        edit_lines(&first_csv(d), |i, l| (i < 100).then(|| l.to_string()))
    });
    expect_error(&p, &["Flow_H0.64_T3_S240_001", "less than one whole cycle"]);
}

#[test]
fn campaign_names_missing_file() {
    let (_d, p) = campaign_with_bad_run(|d| std::fs::remove_file(first_csv(d)).unwrap());
    expect_error(&p, &["Flow_H0.64_T3_S240_001", "file not found"]);
}

#[test]
fn unknown_campaign_key_is_refused() {
    let (_d, p) = campaign_with_bad_run(|_| {});
    let text = std::fs::read_to_string(&p).unwrap();
    std::fs::write(&p, format!("colour = 3\n{text}")).unwrap();
    let err = calibrate_file(&p, true).unwrap_err().to_string();
    assert!(err.contains("colour"), "{err}");
}

#[test]
fn unknown_synth_effect_is_refused() {
    let mut h = HiddenEffects::default();
    assert!(h
        .add("warp_drive:x=1")
        .unwrap_err()
        .to_string()
        .contains("unknown effect"));
    assert!(h
        .add("coulomb_friction:speed=1")
        .unwrap_err()
        .to_string()
        .contains("unknown key"));
}

/// The CLI pieces end to end: synth-campaign, then calibrate with --out and --write-pump.
#[test]
fn cli_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    cli_synth::run(cli_synth::SynthCampaignArgs {
        out: dir.path().join("camp"),
        seed: 3,
        effects: vec!["force_offset:offset_n=20".into()],
        noise: cli_synth::Noise::Realistic,
        cycles: 2.0,
        sample_rate_hz: 25.0,
        matrix: cli_synth::Matrix::Report14,
        third_harmonic: 0.0,
        creep_m_s: 0.0,
        hose_follows_column: false,
        seal: None,
    })
    .unwrap();
    let out = dir.path().join("cal");
    cli_calibrate::run(cli_calibrate::CalibrateArgs {
        campaign: dir.path().join("camp/campaign.toml"),
        out: Some(out.clone()),
        write_pump: Some(dir.path().join("pump.toml")),
        skip_bad_runs: false,
        every_row: false,
    })
    .unwrap();
    for f in [
        "calibration.json",
        "calibration.md",
        "residual_phase.png",
        "residual_phase.svg",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert!(dir.path().join("pump.toml").is_file(), "pump.toml missing");
    let j = read_calibration(&out.join("calibration.json"));
    assert!(
        accepted(&j).contains(&"force_offset".to_string()),
        "{:?}",
        j.effects
    );
    let _ = NoiseLevel::None;
}

// ---- Outside-style campaigns (shapes and effects the fixtures above do not use) ----

fn plans(v: &[(f64, f64)]) -> Vec<RunPlan> {
    v.iter()
        .map(|&(h, t)| RunPlan {
            outlet_head_m: h,
            period_s: t,
        })
        .collect()
}

/// Cavitation at a gas-release pressure (50 kPa absolute) at short periods: the void of the
/// filling stroke collapses just after the reversal, where a tiny change of the void moves the
/// collapse by a sample. Before the voids were integrated on sub-steps and the samples next to
/// a collapse took the best of the neighbouring states, two samples per run cycle left
/// 66 kPa residuals in p2: held-out force RMSE 6.8 N against a 4.1 N floor, a spurious
/// `valve_cracking` (0.4 Pa) accepted and `unexplained_residual` true.
#[test]
fn gas_release_cavitation_at_short_periods() {
    let mut o = small(&["cavitation:release_pressure_pa=50000"], 1);
    o.runs = plans(&[(0.64, 2.0), (4.04, 2.5), (9.13, 3.0)]);
    o.sample_rate_hz = 100.0;
    let (_d, j) = calibrated(&o);
    assert_eq!(
        accepted(&j),
        vec!["cavitation".to_string()],
        "{:?}",
        j.effects
    );
    within(&j, "cavitation.release_pressure_pa", 50000.0, 0.02);
    assert_force_at_noise_floor(&j);
    assert!(
        !j.unexplained_residual.value,
        "{:?}",
        j.unexplained_residual
    );
}

/// A candidate whose own parameter is nil must not be accepted because adding it moved the
/// cavitation search to a better optimum (before: `pressure_offset` of ~10 Pa accepted on top
/// of 20 kPa cavitation). Every accepted effect passes its Wald test.
#[test]
fn accepted_effects_have_significant_parameters() {
    let mut o = small(&["cavitation:release_pressure_pa=20000"], 1);
    o.runs = plans(&[(0.64, 2.0), (4.04, 2.5), (9.13, 3.0)]);
    o.sample_rate_hz = 100.0;
    let (_d, j) = calibrated(&o);
    assert_eq!(
        accepted(&j),
        vec!["cavitation".to_string()],
        "{:?}",
        j.effects
    );
    within(&j, "cavitation.release_pressure_pa", 20000.0, 0.02);
    for e in &j.effects {
        if let (true, Some(wald)) = (e.accepted, e.wald) {
            assert!(wald > e.wald_limit.unwrap());
        }
    }
}

/// Out-of-library physics that a library effect or the baseline absorbs with a parameter that
/// changes from run to run is flagged: stroke-end cushioning was "explained" as 52 N of
/// Coulomb friction (truth: none) and cubic friction raised c_visc from 1600 to 2130 N s/m,
/// with nothing under `implausible`. Since the selection checks a winner's run-to-run
/// consistency before accepting it, such a stand-in is refused with that reason.
#[test]
fn out_of_library_stand_ins_are_flagged_implausible() {
    use wavepump::calibrate::select::Rejection;
    use wavepump::calibrate::Finding;
    for spec in [
        "cushioning:damping_n_s_m=3000,width_m=0.02",
        "cubic_friction:coefficient_n_s3_m3=20000",
    ] {
        let mut o = small(&[spec], 4);
        o.runs = plans(&[(0.64, 3.0), (0.64, 6.0), (4.04, 4.0), (9.13, 5.0)]);
        let dir = tempfile::tempdir().unwrap();
        let cal = calibrate_file(&write_campaign(dir.path(), &o).unwrap(), false).unwrap();
        assert!(cal.unexplained, "{spec}: {:?}", cal.unexplained_evidence);
        // Either the stand-in was refused at selection (its parameter fails the run-to-run
        // check, given as the reason) or the final model's constant is flagged implausible.
        let inconsistent = |f: &Finding| matches!(f, Finding::Inconsistent { .. });
        let refused = cal.selection.rejected.iter().any(|t| {
            matches!(&t.reason, Some(Rejection::RunToRun { findings }) if findings.iter().any(inconsistent))
        });
        assert!(
            refused || cal.implausible.iter().any(inconsistent),
            "{spec}: {:?}; {:?}",
            cal.implausible,
            cal.selection.rejected
        );
    }
}

/// Other out-of-library forces (position spring, velocity-squared seal friction) end
/// unexplained and are not passed off as a library effect.
#[test]
fn spring_and_quadratic_friction_are_unexplained() {
    for spec in [
        "spring:stiffness_n_m=400",
        "quadratic_friction:coefficient_n_s2_m2=400",
    ] {
        let (_d, j) = calibrated(&small(&[spec], 6));
        assert!(
            j.unexplained_residual.value,
            "{spec}: {:?}",
            j.unexplained_residual
        );
        assert!(accepted(&j).is_empty(), "{spec}: {:?}", j.effects);
    }
}

/// A campaign unlike the fixtures: another pump (100 mm bore, 40 mm rod, 25 mm ports, 4 kg,
/// C_orifice given), runs starting at phase 2 rad, 4.6 cycles, jittered time stamps, position
/// read from a mid-stroke 30 mm off zero, only force and the chamber pressures, one head.
#[test]
fn unusual_campaign_shape_and_geometry() {
    let mut o = small(&["coulomb_friction:force_n=30"], 8);
    o.runs = plans(&[(4.04, 3.0), (4.04, 5.0), (4.04, 8.0)]);
    o.cycles = 4.6;
    o.sample_rate_hz = 80.0;
    o.start_phase_rad = 2.0;
    o.time_jitter_s = 0.002;
    o.mid_offset_m = 0.03;
    o.columns = vec!["p_lower_out_pa".into(), "p_upper_out_pa".into()];
    o.params = wavepump::pump::PumpParams {
        piston_diameter_m: 0.100,
        rod_diameter_m: 0.040,
        orifice_diameter_m: 0.025,
        piston_mass_kg: 4.0,
        orifice_coefficient: 0.6,
        viscous_damping_n_s_m: 2500.0,
        hose_inner_diameter_m: 0.025,
        ..wavepump::pump::PumpParams::nrc_prototype()
    };
    o.give_orifice_coefficient = true;
    let (_d, j) = calibrated(&o);
    assert_eq!(
        accepted(&j),
        vec!["coulomb_friction".to_string()],
        "{:?}",
        j.effects
    );
    within(&j, "coulomb_friction.force_n", 30.0, 0.10);
    within(&j, "viscous_damping_n_s_m", 2500.0, 0.05);
    assert!(!j.fitted.contains_key("orifice_coefficient"));
    assert!(!j.unexplained_residual.value);
}

/// Clean force-only data with doubled sensor noise gains nothing over several seeds.
#[test]
fn clean_force_only_noisy_gains_nothing_over_seeds() {
    for seed in [21, 22, 23] {
        let mut o = small(&[], seed);
        o.columns = vec![];
        o.noise_scale = 2.0;
        let (_d, j) = calibrated(&o);
        assert!(accepted(&j).is_empty(), "seed {seed}: {:?}", j.effects);
        assert!(!j.unexplained_residual.value);
        assert!(j.implausible.is_empty(), "{:?}", j.implausible);
    }
}

/// Noise-free (computed) data: before, the noise floor fell to the CSV print precision
/// (~3e-8 N), the QP weights reached ~1e15 and clarabel stopped with `DualInfeasible`, so
/// `calibrate` failed; with the floor at 1e-6 of each channel's RMS the truth is recovered
/// and nil effects are not accepted.
#[test]
fn noise_free_campaign_calibrates() {
    let mut o = small(&[], 1);
    o.noise = NoiseLevel::None;
    let (_d, j) = calibrated(&o);
    assert!(accepted(&j).is_empty(), "{:?}", j.effects);
    assert!(!j.unexplained_residual.value);
    within(&j, "orifice_coefficient", 0.4136, 1e-3);
    let mut o = small(&["coulomb_friction:force_n=20"], 1);
    o.noise = NoiseLevel::None;
    let (_d, j) = calibrated(&o);
    assert_eq!(
        accepted(&j),
        vec!["coulomb_friction".to_string()],
        "{:?}",
        j.effects
    );
    within(&j, "coulomb_friction.force_n", 20.0, 1e-3);
    assert!(!j.unexplained_residual.value);
}

/// Runs shorter than two whole cycles cannot give a held-out cycle of their own: whole runs are
/// held out instead, and the held-out errors are still reported (and still honest).
#[test]
fn short_runs_hold_out_whole_runs() {
    let mut opts = small(&["coulomb_friction:force_n=30"], 11);
    opts.cycles = 1.6;
    opts.runs.push(RunPlan {
        outlet_head_m: 4.04,
        period_s: 8.0,
    });
    opts.runs.push(RunPlan {
        outlet_head_m: 9.13,
        period_s: 10.0,
    });
    let (_dir, j) = calibrated(&opts);
    let base = j
        .baseline
        .heldout_rmse
        .get(Channel::Force)
        .expect("held-out error reported");
    let fin = j.final_model.heldout_rmse.get(Channel::Force).unwrap();
    let floor = j.noise_floor_force_n;
    assert_eq!(accepted(&j), vec!["coulomb_friction".to_string()]);
    within(&j, "coulomb_friction.force_n", 30.0, 0.1);
    assert!(
        base > 2.0 * floor,
        "the missing friction shows on held-out runs: {base}"
    );
    assert!(fin < 1.2 * floor, "final {fin} vs noise floor {floor}");
}

/// A new library effect together with fluid inertia on the small campaign at 100 Hz: every
/// effect named, parameters within 10 %, held-out force error within 10 % of the noise floor,
/// nothing unexplained. Returns the report.
fn check_with_inertia(spec: &str, names: &[&str], params: &[(&str, f64)]) -> Calibration {
    let mut o = small(
        &[
            spec,
            "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5",
        ],
        17,
    );
    o.sample_rate_hz = 100.0;
    let (_d, j) = calibrated(&o);
    let acc = accepted(&j);
    for n in names.iter().chain(&["fluid_inertia"]) {
        assert!(
            acc.iter().any(|a| a == n),
            "{spec}: {n} not in {acc:?}: {:?}",
            j.effects
        );
    }
    for (k, truth) in params {
        within(&j, k, *truth, 0.10);
    }
    within(&j, "fluid_inertia.inlet_hose_length_m", 3.0, 0.10);
    within(&j, "fluid_inertia.outlet_hose_length_m", 5.0, 0.10);
    let noise = j.noise_floor_force_n;
    let fin = j.final_model.heldout_rmse.get(Channel::Force).unwrap();
    assert!(
        fin <= 1.1 * noise,
        "{spec}: held-out force RMSE {fin} vs noise floor {noise}"
    );
    assert!(
        !j.unexplained_residual.value,
        "{spec}: {:?}",
        j.unexplained_residual
    );
    j
}

/// Seal friction with a Stribeck peak and a smooth transition through zero velocity.
#[test]
fn finds_stribeck_friction_with_fluid_inertia() {
    let j = check_with_inertia(
        "coulomb_friction:force_n=30,stribeck_force_n=40,stribeck_velocity_m_s=0.04,regularisation_velocity_m_s=0.01",
        &["stribeck_friction"],
        &[
            ("stribeck_friction.force_n", 30.0),
            ("stribeck_friction.stribeck_force_n", 40.0),
            ("stribeck_friction.stribeck_velocity_m_s", 0.04),
            ("stribeck_friction.regularisation_velocity_m_s", 0.01),
        ],
    );
    // Standard errors at sensible precision: finite and positive.
    let se = j.std_errors["stribeck_friction.stribeck_force_n"].unwrap();
    assert!(se > 0.0 && se < 10.0, "{:?}", j.std_errors);
}

/// Gaseous cavitation (void persistence 0): the pressure floors and recovers with no void.
#[test]
fn finds_gaseous_cavitation_with_fluid_inertia() {
    let j = check_with_inertia(
        "cavitation:release_pressure_pa=60000,void_persistence=0",
        &["cavitation"],
        &[("cavitation.release_pressure_pa", 60000.0)],
    );
    assert_eq!(
        j.fitted["cavitation.void_persistence"].as_f64(),
        Some(0.0),
        "{:?}",
        j.fitted
    );
    assert_eq!(
        j.fitted["cavitation.limit"],
        wavepump::calibrate::report::ParameterValue::Limit(CavitationLimit::Gaseous)
    );
}

/// Vaporous cavitation (void persistence 1): the void is refilled before the pressure recovers.
#[test]
fn finds_vaporous_cavitation_with_fluid_inertia() {
    let j = check_with_inertia(
        "cavitation:release_pressure_pa=60000",
        &["cavitation"],
        &[("cavitation.release_pressure_pa", 60000.0)],
    );
    assert_eq!(
        j.fitted["cavitation.void_persistence"].as_f64(),
        Some(1.0),
        "{:?}",
        j.fitted
    );
    assert_eq!(
        j.fitted["cavitation.limit"],
        wavepump::calibrate::report::ParameterValue::Limit(CavitationLimit::Vaporous)
    );
}

/// A hidden effect far too small to matter (17 Pa valve cracking, the size the selection
/// once accepted with no held-out gain) is rejected, with the reason given.
#[test]
fn zero_gain_effect_is_rejected_with_its_reason() {
    let (_d, j) = calibrated(&small(&["valve_cracking:cracking_pressure_pa=17"], 9));
    assert!(accepted(&j).is_empty(), "{:?}", j.effects);
    let vc = j
        .effects
        .iter()
        .find(|e| e.name == LibraryEffect::ValveCracking)
        .expect("valve_cracking tried");
    assert!(vc.rejected_because.is_some(), "{vc:?}");
}

/// Clean data over 20 seeds: nothing added (a short 3-run campaign to keep the test quick),
/// the plain sinusoid and the lab-style actuator (third harmonic, creep, hose sensor following
/// the column: issue 23's campaigns, shortened to the 3 fastest runs of the 20-run matrix,
/// 3 cycles at 100 Hz) alternately.
#[test]
fn clean_data_gains_nothing_over_20_seeds() {
    for seed in 100..120 {
        let mut o = if seed % 2 == 0 {
            small(&[], seed)
        } else {
            lab_style(&[], seed)
        };
        o.runs.truncate(3);
        o.cycles = 3.0;
        let (_d, j) = calibrated(&o);
        assert!(accepted(&j).is_empty(), "seed {seed}: {:?}", j.effects);
    }
}

/// A large run (2 x 10^5 rows: 100 cycles of 4 s at 500 Hz, fluid inertia and Coulomb
/// friction hidden) is read and calibrated like a small one: both effects named, parameters
/// within 10 %, the held-out force error at the noise floor (the run CSV is read straight
/// into columns, the oversampled rows fitted on block means, and the same on one thread;
/// issue 8's 10^6-row reproducer is in docs/calibration.md).
#[test]
fn large_run_is_calibrated() {
    let mut o = small(
        &[
            "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5",
            "coulomb_friction:force_n=30",
        ],
        5,
    );
    o.runs = plans(&[(0.64, 4.0)]);
    o.cycles = 100.0;
    o.sample_rate_hz = 500.0;
    let (d, j) = calibrated(&o);
    // The run's statistics are summed in fixed chunks in parallel: one thread gives the
    // same report, bit for bit.
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| calibrate_file(&d.path().join("campaign.toml"), false).unwrap());
    let text = |c: &Calibration| serde_json::to_string(c).unwrap();
    assert_eq!(text(&one.report()), text(&j));
    // 2,000 rows per cycle at 500 Hz: fitted on block means of 4 rows (500 per cycle).
    assert_eq!(j.runs[0].rows, Some(200_001));
    assert_eq!(j.runs[0].rows_per_sample, Some(4));
    assert_eq!(j.runs[0].samples, 50_001);
    let acc = accepted(&j);
    for n in ["fluid_inertia", "coulomb_friction"] {
        assert!(acc.iter().any(|a| a == n), "{n} not in {acc:?}");
    }
    within(&j, "coulomb_friction.force_n", 30.0, 0.10);
    within(&j, "fluid_inertia.inlet_hose_length_m", 3.0, 0.10);
    within(&j, "fluid_inertia.outlet_hose_length_m", 5.0, 0.10);
    within(&j, "orifice_coefficient", 0.4136, 0.05);
    within(&j, "viscous_damping_n_s_m", 1600.0, 0.05);
    let noise = j.noise_floor_force_n;
    let fin = j.final_model.heldout_rmse.get(Channel::Force).unwrap();
    assert!(fin <= 1.1 * noise, "held-out {fin} vs noise {noise}");
}

/// Oversampled runs (1 kHz: 3,000 to 6,000 rows per cycle) are fitted on block means, with
/// vaporous cavitation (a void collapsing inside a block) and fluid inertia hidden: the same
/// effects as fitting every row, every parameter within 2 of the row fit's standard errors and
/// within 10 % of the truth, the held-out force error at the block means' noise floor, nothing
/// unexplained. The block sizes keep 500 samples per cycle and 100 Hz (the runs report them).
#[test]
fn oversampled_runs_are_fitted_on_block_means() {
    let mut o = small(
        &[
            "cavitation:release_pressure_pa=60000",
            "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5",
        ],
        17,
    );
    o.sample_rate_hz = 1000.0;
    o.cycles = 4.0;
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &o).unwrap();
    let fit = |rows: RowFit| {
        let opts = CalibrateOptions {
            rows,
            ..CalibrateOptions::default()
        };
        let cal = calibrate(load_campaign(&path, false).unwrap(), &opts).unwrap();
        cal.report()
    };
    let blocks = fit(RowFit::BlockMeans);
    let rows = fit(RowFit::EveryRow);
    // Periods 3, 6, 4 and 5 s: min(1000 / 100, rows per cycle / 500) rows per block.
    let sizes: Vec<Option<usize>> = blocks.runs.iter().map(|r| r.rows_per_sample).collect();
    assert_eq!(sizes, [Some(6), Some(10), Some(8), Some(10)]);
    for (b, r) in blocks.runs.iter().zip(&rows.runs) {
        assert_eq!((r.rows, r.rows_per_sample), (None, None));
        assert_eq!(b.rows, Some(r.samples));
        assert_eq!(b.samples, r.samples.div_ceil(b.rows_per_sample.unwrap()));
    }
    assert_eq!(accepted(&blocks), accepted(&rows));
    assert_eq!(accepted(&blocks), ["fluid_inertia", "cavitation"]);
    for (key, v) in &rows.fitted {
        let (Some(r), Some(b)) = (v.as_f64(), blocks.fitted[key].as_f64()) else {
            continue;
        };
        // The release pressure's precision is the void grid's (1.25 ms), not the noise's:
        // its standard error (under 1 Pa) undersells it, so 0.1 % is allowed too.
        let se = rows.std_errors.get(key).copied().flatten().unwrap_or(0.0);
        assert!(
            (b - r).abs() <= (2.0 * se).max(1e-3 * r.abs()),
            "{key}: blocks {b}, rows {r} +- {se}"
        );
    }
    within(&blocks, "cavitation.release_pressure_pa", 60000.0, 0.10);
    within(&blocks, "fluid_inertia.inlet_hose_length_m", 3.0, 0.10);
    within(&blocks, "fluid_inertia.outlet_hose_length_m", 5.0, 0.10);
    let noise = blocks.noise_floor_force_n;
    let fin = blocks.final_model.heldout_rmse.get(Channel::Force).unwrap();
    assert!(fin <= 1.1 * noise, "held-out {fin} vs noise {noise}");
    assert!(
        !blocks.unexplained_residual.value,
        "{:?}",
        blocks.unexplained_residual
    );
}

/// A campaign built as a lab would run it (issue 23): the report's 20-run matrix, 10 cycles
/// at 100 Hz, an actuator with a 2 % third harmonic and a slow creep (2 mm over the longest
/// run), realistic sensor noise, the inlet hose sensor following the column.
fn lab_style(effects: &[&str], seed: u64) -> SynthOptions {
    let mut o = small(effects, seed);
    o.runs = wavepump::calibrate::RunMatrix::Report20.runs();
    o.cycles = 10.0;
    o.sample_rate_hz = 100.0;
    o.actuator = wavepump::calibrate::Actuator {
        third_harmonic: 0.02,
        third_harmonic_phase_rad: 0.7,
        creep_m_s: 1e-5,
        hose_follows_column: true,
    };
    o
}

/// The last trial of a candidate not accepted.
fn rejected_trial(
    cal: &wavepump::calibrate::CalibrationRun,
    effect: LibraryEffect,
) -> &wavepump::calibrate::select::Trial {
    cal.selection
        .rejected
        .iter()
        .find(|t| t.effect == effect)
        .unwrap_or_else(|| panic!("{effect:?} tried and rejected"))
}

/// No passengers: an effect whose held-out gain on every channel is within noise is rejected,
/// whatever its Wald statistic. A campaign whose structured residual the library cannot fit:
/// an 8 m inlet hose with vaporous cavitation at 70 kPa absolute and the hose sensor following
/// the column (with a void the calibrator does not try that sensor law, see
/// `long_hose_gaseous_cavitation_is_named_with_inertia`). A valve cracking of about 0.08 kPa
/// passes cross-validation, BIC, Wald and the pooled held-out test at step 3 (held-out force
/// RMSE 12.04 N before and after; p1 chi2 gain 512 +- 377 on a held-out chi2 of 384,000) and
/// only the per-channel passenger test rejects it. (Issue 23's first passenger, 0.16 kPa on
/// the same campaign with gaseous cavitation, is gone since cavitation is named there.)
#[test]
fn zero_gain_passenger_is_rejected() {
    use wavepump::calibrate::select::Rejection;
    let dir = tempfile::tempdir().unwrap();
    let o = lab_style(
        &[
            "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
            "cavitation:release_pressure_pa=70000,void_persistence=1",
        ],
        1,
    );
    let path = write_campaign(dir.path(), &o).unwrap();
    let cal = calibrate_file(&path, false).unwrap();
    let names: Vec<LibraryEffect> = cal.selection.accepted.iter().map(|t| t.effect).collect();
    assert!(!names.contains(&LibraryEffect::ValveCracking), "{names:?}");
    let vc = rejected_trial(&cal, LibraryEffect::ValveCracking);
    assert!(
        matches!(vc.reason, Some(Rejection::Passenger { .. })),
        "{:?}",
        vc.reason
    );
    // Every accepted effect brought a held-out gain beyond noise on some channel.
    for t in &cal.selection.accepted {
        let h = t.heldout.expect("held out");
        assert!(
            h.per_channel.iter().flatten().any(|g| g.above_noise()),
            "{:?}: {h:?}",
            t.effect
        );
    }
}

/// Issue 23: a long inlet hose (8 m, and 3 m outlet) with the filling chamber floored at a
/// gas-release pressure of 70 kPa absolute (gaseous cavitation), the inlet hose sensor
/// following the column's inertia during the clamp, on the lab-style campaign. Before: the
/// inertia came out 7.44 m, cavitation was not named (its search stayed on the plateau where
/// it clamps nothing, and with the pump's hose law a clamp made the `p_supply_pa` channel
/// worse), held-out force error 2.19 x the noise floor. Now gaseous cavitation and fluid
/// inertia are named, with the sensor law, no valve-cracking passenger.
#[test]
fn long_hose_gaseous_cavitation_is_named_with_inertia() {
    let o = lab_style(
        &[
            "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
            "cavitation:release_pressure_pa=70000,void_persistence=0",
        ],
        1,
    );
    let (_d, j) = calibrated(&o);
    let mut acc = accepted(&j);
    acc.sort();
    assert_eq!(acc, ["cavitation", "fluid_inertia"], "{:?}", j.effects);
    within(&j, "cavitation.release_pressure_pa", 70000.0, 0.10);
    within(&j, "fluid_inertia.inlet_hose_length_m", 8.0, 0.10);
    within(&j, "fluid_inertia.outlet_hose_length_m", 3.0, 0.10);
    assert_eq!(
        j.fitted["cavitation.limit"],
        wavepump::calibrate::report::ParameterValue::Limit(CavitationLimit::Gaseous)
    );
    assert_eq!(
        j.fitted["cavitation.supply_sensor"],
        wavepump::calibrate::report::ParameterValue::HoseSensor(
            wavepump::calibrate::model::HoseLaw::FollowsColumn
        )
    );
    assert_force_at_noise_floor(&j);
    assert!(
        !j.unexplained_residual.value,
        "{:?}",
        j.unexplained_residual
    );
    // The release pressure's profile standard error: resolved, the truth within 4 of them.
    let cav = j
        .effects
        .iter()
        .find(|e| e.accepted && e.name == LibraryEffect::Cavitation)
        .unwrap();
    let rp = &cav.nonlinear_std_errors["release_pressure_pa"];
    let se = rp.std_error.unwrap_or_else(|| panic!("{rp:?}"));
    let fitted = j.fitted["cavitation.release_pressure_pa"].as_f64().unwrap();
    assert!(
        (fitted - 70000.0).abs() < 4.0 * se && se < 100.0,
        "{fitted} vs {rp:?}"
    );
}

/// Issue 23: a seal whose friction changes smoothly across about 2 mm/s around zero velocity
/// (regularised, tanh, no breakaway peak), on the lab-style campaign with fluid inertia. Before,
/// it was named Coulomb at 33.9 N of 35 and the regularised law rejected as "not significant
/// (Wald 4.6 <= 5.2)": its Wald test was on the breakaway force alone (truly nil here), not on
/// the transition velocity (2.003 +- 0.015 mm/s); held-out force error 1.21 x the noise floor.
#[test]
fn regularised_friction_is_told_apart_from_coulomb() {
    let o = lab_style(
        &[
            "fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5",
            "coulomb_friction:force_n=35,regularisation_velocity_m_s=0.002",
        ],
        2,
    );
    let (_d, j) = calibrated(&o);
    let acc = accepted(&j);
    assert!(
        acc.iter().any(|a| a == "stribeck_friction"),
        "{acc:?}: {:?}",
        j.effects
    );
    within(&j, "stribeck_friction.force_n", 35.0, 0.10);
    within(
        &j,
        "stribeck_friction.regularisation_velocity_m_s",
        0.002,
        0.10,
    );
    within(&j, "fluid_inertia.inlet_hose_length_m", 3.0, 0.10);
    within(&j, "fluid_inertia.outlet_hose_length_m", 5.0, 0.10);
    assert_force_at_noise_floor(&j);
    // Its local evidence: on the force channel, in a bin next to a reversal (a phase bin
    // within 15 deg of the top or bottom, or a velocity bin touching zero), strong.
    let st = j
        .effects
        .iter()
        .find(|e| e.accepted && e.name == LibraryEffect::StribeckFriction)
        .unwrap();
    let local = st.local_evidence.as_ref().expect("local evidence");
    assert!(local.strong && local.channel == Channel::Force, "{local:?}");
    let at_reversal = [
        "phase 75-90 deg",
        "phase 90-105 deg",
        "phase 255-270 deg",
        "phase 270-285 deg",
        "velocity -0.17..0.00 of its peak",
        "velocity 0.00..0.17 of its peak",
    ];
    assert!(at_reversal.contains(&local.bin.as_str()), "{local:?}");
    assert!(
        local.heldout_chi2_gain > 5.0 * local.heldout_chi2_gain_uncertainty,
        "{local:?}"
    );
    // Its nonlinear parameters' profile standard errors (issue 23, item 1): the transition
    // velocity resolved globally and over the reversal bin alone, the bin pinning it less well
    // than every sample; within 4 of them of the truth; the profile's curvature agrees with the
    // fit's own fixed-step curvature within 20 %. The Stribeck velocity of a friction with no
    // breakaway peak (F_s 0.07 N) is not pinned: unresolved, no number.
    let vr = &st.nonlinear_std_errors["regularisation_velocity_m_s"];
    let global = vr.std_error.expect("resolved globally");
    let lc = vr
        .local
        .as_ref()
        .expect("strong local evidence: a local error");
    let local_se = lc.local_std_error.expect("resolved locally");
    assert!(local_se > global, "{vr:?}");
    let fitted = j.fitted["stribeck_friction.regularisation_velocity_m_s"]
        .as_f64()
        .unwrap();
    assert!((fitted - 0.002).abs() < 4.0 * global, "{fitted} vs {vr:?}");
    let quick = j.std_errors["stribeck_friction.regularisation_velocity_m_s"].unwrap();
    assert!((global / quick - 1.0).abs() < 0.2, "{global} vs {quick}");
    let vs = &st.nonlinear_std_errors["stribeck_velocity_m_s"];
    assert!(vs.std_error.is_none() && vs.unresolved.is_some(), "{vs:?}");
}

/// A transition the data cannot resolve (0.5 mm/s at 50 Hz, where the velocity moves by
/// 2.6 mm/s or more between samples at the reversals) is named Coulomb, and the regularised
/// law is rejected saying that its transition is below the data's resolution.
#[test]
fn unresolved_transition_is_said_to_be_below_resolution() {
    use wavepump::calibrate::select::Rejection;
    let dir = tempfile::tempdir().unwrap();
    let o = small(
        &["coulomb_friction:force_n=35,regularisation_velocity_m_s=0.0005"],
        3,
    );
    let path = write_campaign(dir.path(), &o).unwrap();
    let cal = calibrate_file(&path, false).unwrap();
    let names: Vec<LibraryEffect> = cal.selection.accepted.iter().map(|t| t.effect).collect();
    assert_eq!(names, [LibraryEffect::CoulombFriction]);
    let st = rejected_trial(&cal, LibraryEffect::StribeckFriction);
    let Some(Rejection::TransitionBelowResolution { resolution, .. }) = &st.reason else {
        panic!("{:?}", st.reason);
    };
    // The 6 s run at 50 Hz: |x''| dt = 0.12 m (2 pi / 6 s)^2 / 50 Hz = 2.6 mm/s.
    let step = resolution.step_m_s;
    assert!((step / 0.00263 - 1.0).abs() < 0.1, "{resolution:?}");
}

/// Cavitation (vaporous) and fluid inertia named, their parameters within 10 %,
/// the held-out force error within 1.2 x the noise floor and nothing unexplained left.
fn named_with_inertia_and_vaporous(j: &Calibration, release_pa: f64) {
    let mut acc = accepted(j);
    acc.sort();
    assert_eq!(acc, ["cavitation", "fluid_inertia"], "{:?}", j.effects);
    within(j, "cavitation.release_pressure_pa", release_pa, 0.10);
    within(j, "fluid_inertia.inlet_hose_length_m", 8.0, 0.10);
    within(j, "fluid_inertia.outlet_hose_length_m", 3.0, 0.10);
    assert_eq!(
        j.fitted["cavitation.limit"],
        wavepump::calibrate::report::ParameterValue::Limit(CavitationLimit::Vaporous)
    );
    assert_force_at_noise_floor(j);
    assert!(
        !j.unexplained_residual.value,
        "{:?}",
        j.unexplained_residual
    );
}

/// Issue 23, pairs: an 8 m inlet hose (3 m outlet) with vaporous cavitation at 60 kPa, the
/// hose sensors on the pump's law, lab-style. No single is accepted: alone, the inertia is
/// biased by the clamped samples and changes from run to run (4.3 to 8.0 m), and cavitation
/// without the inertia barely clamps (a passenger). On main nothing was named and the
/// held-out force error stayed at 35.5 N, 9.0 x the noise floor. The pair search names both
/// at step 1, each member earning its place over the other alone.
#[test]
fn inertia_with_vaporous_cavitation_is_named_as_a_pair() {
    use wavepump::calibrate::document::InteractionKind;
    let mut o = lab_style(
        &[
            "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
            "cavitation:release_pressure_pa=60000,void_persistence=1",
        ],
        1,
    );
    o.actuator.hose_follows_column = false;
    let (_d, j) = calibrated(&o);
    named_with_inertia_and_vaporous(&j, 60000.0);
    let pair = [LibraryEffect::FluidInertia, LibraryEffect::Cavitation];
    for (e, other) in [(pair[0], pair[1]), (pair[1], pair[0])] {
        let entry = j
            .effects
            .iter()
            .find(|x| x.accepted && x.name == e)
            .unwrap();
        assert_eq!((entry.pair_with, entry.step), (Some(other), 1), "{entry:?}");
    }
    let won: Vec<_> = j.interactions.iter().filter(|i| i.accepted).collect();
    assert_eq!(won.len(), 1, "{:?}", j.interactions);
    assert_eq!(
        (won[0].kind, won[0].members.as_slice()),
        (InteractionKind::Pair, &pair[..])
    );
}

/// Issue 23, refit of the earlier effects: the same hoses with vaporous cavitation at 85 kPa.
/// Cavitation is accepted first (85.5 kPa, without the inertia); judged with its release
/// pressure held, the inertia came out 4.98 m and was rejected as changing from run to run,
/// and on main the held-out force error stayed at 27.6 N (7.0 x the noise floor). Refitted
/// with the release pressure searched jointly, the inertia is named at step 2.
#[test]
fn inertia_after_cavitation_is_named_with_the_release_refitted() {
    use wavepump::calibrate::document::InteractionKind;
    let mut o = lab_style(
        &[
            "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
            "cavitation:release_pressure_pa=85000,void_persistence=1",
        ],
        1,
    );
    o.actuator.hose_follows_column = false;
    let (_d, j) = calibrated(&o);
    named_with_inertia_and_vaporous(&j, 85000.0);
    let won: Vec<_> = j.interactions.iter().filter(|i| i.accepted).collect();
    assert_eq!(won.len(), 1, "{:?}", j.interactions);
    assert_eq!(won[0].kind, InteractionKind::Refit);
    assert_eq!(won[0].members, [LibraryEffect::FluidInertia]);
}

/// Local standard errors against a closed form: the Coulomb step's column in the force is
/// sign(x') = +-1 on every sample (near-reversal samples left out), so the Fisher information
/// of a bin is its training sample count n_b / sigma^2 and the local standard error of the
/// friction force is sqrt(s^2 n / n_eff) sigma / sqrt(n_b), with the final fit's s^2 and
/// inflation; counted here from the runs, independently of the library's bins.
#[test]
fn local_standard_error_of_a_force_step_is_the_closed_form() {
    use std::f64::consts::PI;
    use wavepump::calibrate::model::Split;
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &small(&["coulomb_friction:force_n=30"], 11)).unwrap();
    let cal = calibrate_file(&path, false).unwrap();
    let j = cal.report();
    let e = j
        .effects
        .iter()
        .find(|e| e.accepted && e.name == LibraryEffect::CoulombFriction)
        .expect("Coulomb friction accepted");
    let local = e.local_evidence.as_ref().expect("local evidence");
    assert!(local.strong && local.channel == Channel::Force, "{local:?}");
    let se = local.std_errors["force_n"].expect("a local standard error");
    // The bin's training samples.
    let words: Vec<&str> = local.bin.split([' ', '-']).collect();
    let in_bin = |run: &wavepump::calibrate::model::PreparedRun, i: usize| -> bool {
        if local.bin.starts_with("phase ") {
            let lo: f64 = words[1].parse().unwrap();
            let k = (lo / 15.0).round() as usize;
            ((run.phase_rad[i] / (2.0 * PI)) * 24.0).floor() as usize % 24 == k
        } else {
            let range: Vec<f64> = local.bin["velocity ".len()..]
                .split(" of")
                .next()
                .unwrap()
                .split("..")
                .map(|x| x.parse().unwrap())
                .collect();
            let vmax = run.velocity_m_s.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let k = ((range[0] + 1.0) / 2.0 * 12.0).round() as usize;
            let b = ((run.velocity_m_s[i] / vmax + 1.0) / 2.0 * 12.0).floor();
            b.clamp(0.0, 11.0) as usize == k
        }
    };
    let mut n_bin = 0usize;
    for run in &cal.ctx.runs {
        for i in 0..run.split.len() {
            let train = matches!(run.split[i], Split::Train(_));
            n_bin += usize::from(train && !run.near_reversal[i] && in_bin(run, i));
        }
    }
    let f = &cal.selection.final_fit;
    let n = f.n_train as f64;
    let s2 = (f.chi2_train / (n - f.n_params as f64).max(1.0)).max(1.0);
    let infl = (n / f.n_eff).max(1.0);
    let expected = (s2 * infl).sqrt() * cal.ctx.sigma[0] / (n_bin as f64).sqrt();
    assert!(
        (se / expected - 1.0).abs() < 1e-6,
        "local se {se}, closed form {expected} ({n_bin} samples in {})",
        local.bin
    );
    // The bin is a part of the samples: it pins the force less well than all of them.
    let global = e.std_errors["force_n"].unwrap();
    assert!(se > global, "local {se} vs global {global}");
}

/// Issue 23, the last lab-style case: vaporous cavitation at 60 kPa with the inlet hose sensor
/// following the column (the 8 m inlet and 3 m outlet hoses). The virtual lab's sensor reads
/// the column's acceleration head while the void persists; the calibrator tried that sensor
/// law only with gaseous cavitation, so on 7605e9d the gaseous limit was chosen and the
/// held-out force error stayed at 6.61 N, 1.67 x the noise floor, flagged unexplained. With the
/// vaporous limit also searched with the follows-column law, both effects are named with
/// the sensor law and the force error is at the floor (4.02 N, 1.02 x; 8.00 m, 3.00 m,
/// 60.0 kPa).
#[test]
fn vaporous_cavitation_with_the_hose_following_the_column_is_named() {
    let o = lab_style(
        &[
            "fluid_inertia:inlet_hose_length_m=8,outlet_hose_length_m=3",
            "cavitation:release_pressure_pa=60000,void_persistence=1",
        ],
        1,
    );
    let (_d, j) = calibrated(&o);
    named_with_inertia_and_vaporous(&j, 60000.0);
    assert_eq!(
        j.fitted["cavitation.supply_sensor"],
        wavepump::calibrate::report::ParameterValue::HoseSensor(
            wavepump::calibrate::model::HoseLaw::FollowsColumn
        )
    );
}

//! The calibrator on ring-sealed pumps (`[pump.seal] kind = "rings"`, issue 20 item 4): a
//! virtual campaign made with known ring coefficients per metre is calibrated back, the split
//! assumption is reported, and the `--write-pump` file, loaded as a case pump, gives the fitted
//! total damping at the lab diameters and the circumference law at another bore.

mod common;

use common::temp_file;
use std::path::Path;
use wavepump::calibrate::seals::{ClearanceFit, RingsFit};
use wavepump::calibrate::synth::with_seal;
use wavepump::calibrate::{calibrate_file, write_campaign, RunPlan, SynthOptions};
use wavepump::config::load_case;
use wavepump::pump::{PumpParams, RingSeal, RodSeal, Seal};

const PI: f64 = std::f64::consts::PI;
const D: f64 = 0.0635;
const D_ROD: f64 = 0.030;

/// The truth: per-metre damping 5000 (piston) and 9000 (rod) N s/m^2, so c = 5000 pi D +
/// 9000 pi d = 1845.6 N s/m; friction 60 and 100 N/m, F_c = 21.4 N.
fn truth() -> RingSeal {
    RingSeal {
        piston_damping_n_s_m2: 5000.0,
        piston_friction_n_m: 60.0,
        rod: RodSeal {
            rod_damping_n_s_m2: 9000.0,
            rod_friction_n_m: 100.0,
        },
    }
}

fn campaign(seal: RingSeal, seed: u64) -> SynthOptions {
    let plan = |h, t| RunPlan {
        outlet_head_m: h,
        period_s: t,
    };
    SynthOptions {
        seed,
        runs: vec![
            plan(0.64, 3.0),
            plan(0.64, 6.0),
            plan(4.04, 4.0),
            plan(9.13, 5.0),
        ],
        cycles: 4.0,
        sample_rate_hz: 50.0,
        params: PumpParams {
            viscous_damping_n_s_m: 0.0,
            seal: Seal::Rings(seal),
            ..PumpParams::nrc_prototype()
        },
        ..SynthOptions::default()
    }
}

/// Replace the `[pump.seal]` table of the campaign file by `table` (its other keys kept).
fn set_seal_table(path: &Path, table: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    let start = text
        .find("[pump.seal]")
        .expect("the campaign has a seal table");
    let end = text[start + 1..]
        .find("\n[")
        .map_or(text.len(), |i| start + 2 + i);
    let out = format!("{}{table}\n{}", &text[..start], &text[end..]);
    std::fs::write(path, out).unwrap();
}

fn close(fit: f64, se: f64, truth: f64, what: &str) {
    let err = (fit - truth).abs();
    eprintln!(
        "{what}: fitted {fit:.4} +- {se:.4}, truth {truth} ({:.3} %)",
        100.0 * err / truth
    );
    assert!(
        err <= 0.01 * truth && err <= 4.0 * se,
        "{what}: fitted {fit} +- {se}, truth {truth}"
    );
}

#[test]
fn ring_coefficients_are_recovered_in_the_files_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &campaign(truth(), 5)).unwrap();
    // The file's coefficients set only the ratio: three times the truth gives the same fit.
    set_seal_table(
        &path,
        "[pump.seal]\nkind = \"rings\"\npiston_damping_n_s_m2 = 15000.0\nrod_damping_n_s_m2 = 27000.0\npiston_friction_n_m = 180.0\nrod_friction_n_m = 300.0",
    );
    let cal = calibrate_file(&path, false).unwrap();
    let r: RingsFit = cal.report().seal.expect("a rings fit");
    assert_eq!(r.kind, "rings");
    assert!(
        r.assumption.contains("ratio piston:rod = 15000:27000"),
        "{}",
        r.assumption
    );
    let t = truth();
    close(
        r.piston_damping_n_s_m2,
        r.piston_damping_se,
        t.piston_damping_n_s_m2,
        "piston damping",
    );
    close(
        r.rod_damping_n_s_m2,
        r.rod_damping_se,
        t.rod.rod_damping_n_s_m2,
        "rod damping",
    );
    close(
        r.piston_friction_n_m,
        r.piston_friction_se,
        t.piston_friction_n_m,
        "piston friction",
    );
    close(
        r.rod_friction_n_m,
        r.rod_friction_se,
        t.rod.rod_friction_n_m,
        "rod friction",
    );
    // The standard errors are the totals' times the split factor w / (w_p pi D + w_r pi d).
    let s = 1.0 / (15000.0 * PI * D + 27000.0 * PI * D_ROD);
    assert!(
        (r.piston_damping_se - 15000.0 * s * r.total_damping_se).abs()
            <= 1e-12 * r.piston_damping_se
    );
    assert!(r.total_damping_se > 0.0);
    // The split reproduces the fitted totals.
    let c = r.piston_damping_n_s_m2 * PI * D + r.rod_damping_n_s_m2 * PI * D_ROD;
    assert!((c - r.total_damping_n_s_m).abs() <= 1e-9 * c);
    // It is reported in words in calibration.md and report.html too.
    let out = dir.path().join("out");
    cal.write_outputs(&out).unwrap();
    for f in ["calibration.md", "report.html"] {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.contains("pump.seal.rod_damping_n_s_m2"), "{f}");
        assert!(
            text.contains("one lab geometry identifies only the totals"),
            "{f}"
        );
    }
    let json = std::fs::read_to_string(out.join("calibration.json")).unwrap();
    assert!(json.contains("\"piston_damping_se\""));
}

#[test]
fn without_a_ratio_the_rings_share_one_coefficient_per_metre() {
    let per_m = 1600.0 / (PI * (D + D_ROD));
    let equal = RingSeal {
        piston_damping_n_s_m2: per_m,
        piston_friction_n_m: 0.0,
        rod: RodSeal {
            rod_damping_n_s_m2: per_m,
            rod_friction_n_m: 0.0,
        },
    };
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &campaign(equal, 8)).unwrap();
    set_seal_table(&path, "[pump.seal]\nkind = \"rings\"");
    let r = calibrate_file(&path, false).unwrap().report().seal.unwrap();
    assert!(
        r.assumption
            .contains("equal on the piston ring and the rod seal"),
        "{}",
        r.assumption
    );
    assert_eq!(r.piston_damping_n_s_m2, r.rod_damping_n_s_m2);
    close(
        r.piston_damping_n_s_m2,
        r.piston_damping_se,
        per_m,
        "damping per metre",
    );
    assert_eq!(
        r.total_friction_n, None,
        "no friction in the truth, none accepted"
    );
    assert_eq!(r.piston_friction_n_m, 0.0);
}

/// The pump fragment `calibrate --write-pump` writes for `cal`, written into `dir`.
fn written_pump(cal: &wavepump::calibrate::CalibrationRun, dir: &tempfile::TempDir) -> String {
    let out = dir.path().join("pump.toml");
    cal.write_pump(&out).unwrap();
    std::fs::read_to_string(&out).unwrap()
}

/// The written pump as a case: the fragment with a heads header and a drive.
fn case_with(dir: &tempfile::TempDir, fragment: &str, name: &str) -> wavepump::config::Case {
    let text = format!(
        "name = \"{name}\"\ninlet_head_m = 0.0\noutlet_head_m = 9.13\n{fragment}\n[drive]\nkind = \"sinusoid\"\nstroke_m = 0.24\nperiod_s = 5\ncycles = 2\n"
    );
    load_case(&temp_file(dir, &format!("{name}.toml"), &text)).unwrap()
}

#[test]
fn the_written_pump_scales_its_seals_by_circumference() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &campaign(truth(), 5)).unwrap();
    let cal = calibrate_file(&path, false).unwrap();
    let r = cal.report().seal.unwrap();
    let fragment = written_pump(&cal, &dir);
    assert!(fragment.contains("[pump.seal]") && fragment.contains("kind = \"rings\""));
    let lab = case_with(&dir, &fragment, "lab");
    let p = lab.pump.params.clone();
    assert_eq!(p.viscous_damping_n_s_m, 0.0);
    let Seal::Rings(rings) = p.seal else {
        panic!("rings written: {:?}", p.seal)
    };
    assert_eq!(rings, r.seal());
    // At the lab diameters: the fitted total damping and friction.
    let c = lab.pump.damping_n_s_m();
    assert!(
        (c - r.total_damping_n_s_m).abs() <= 1e-9 * c,
        "{c} vs {}",
        r.total_damping_n_s_m
    );
    let fc = p.seal.friction_n(D, D_ROD);
    let total_fc = r.total_friction_n.expect("friction accepted");
    assert!((fc - total_fc).abs() <= 1e-9 * fc);
    assert!(
        lab.pump.effects.coulomb_friction.is_none(),
        "the friction lives in the rings"
    );
    // At a 100 mm piston: c'_p pi D + c'_r pi d, the circumference law.
    let big = fragment.replace("piston_diameter_m = 0.0635", "piston_diameter_m = 0.1");
    assert_ne!(big, fragment);
    let big = case_with(&dir, &big, "big");
    let law = r.piston_damping_n_s_m2 * PI * 0.1 + r.rod_damping_n_s_m2 * PI * D_ROD;
    let c_big = big.pump.damping_n_s_m();
    assert!((c_big - law).abs() <= 1e-9 * law, "{c_big} vs {law}");
    assert!(c_big > 1.2 * c);
}

#[test]
fn fixed_damping_with_rings_or_clearance_is_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let path = write_campaign(dir.path(), &campaign(truth(), 5)).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(
        &path,
        text.replace(
            "[pump.seal]",
            "viscous_damping_n_s_m = 100.0\n\n[pump.seal]",
        ),
    )
    .unwrap();
    let msg = calibrate_file(&path, false).unwrap_err().to_string();
    assert!(
        msg.contains("pump.viscous_damping_n_s_m") && msg.contains("rings"),
        "{msg}"
    );
    // A clearance campaign is fitted now (below); with the damping given it is refused too.
    set_seal_table(
        &path,
        "[pump.seal]\nkind = \"clearance\"\nclearance_m = 1e-4\nlength_m = 0.05",
    );
    let msg = calibrate_file(&path, false).unwrap_err().to_string();
    assert!(
        msg.contains("pump.viscous_damping_n_s_m") && msg.contains("clearance"),
        "{msg}"
    );
}

#[test]
fn a_fixed_seal_campaign_reports_no_rings() {
    let dir = tempfile::tempdir().unwrap();
    let opts = SynthOptions {
        params: PumpParams::nrc_prototype(),
        ..campaign(truth(), 3)
    };
    let path = write_campaign(dir.path(), &opts).unwrap();
    assert!(!std::fs::read_to_string(&path)
        .unwrap()
        .contains("[pump.seal]"));
    let cal = calibrate_file(&path, false).unwrap();
    assert!(cal.report().seal.is_none());
    let json = serde_json::to_string_pretty(&cal.report()).unwrap();
    assert!(
        !json.contains("\"seal\""),
        "fixed outputs keep their fields"
    );
    assert!(!cal.pump_fragment().unwrap().contains("[pump.seal]"));
}

// ---- clearance seals (issue 23 item 5) ----

/// The truth of the clearance campaigns: h = 100 um, L = 50 mm, concentric, a rod seal of
/// 2000 N s/m^2 (188 N s/m) and 100 N/m (9.4 N). The Couette damping mu pi D L / h of water
/// in the gap is only 0.108 N s/m, below the damping's standard error (about 1.4 N s/m here):
/// the force cannot resolve h, the leak does (G ~ h^3).
const CLEARANCE: &str =
    "clearance:clearance_m=1e-4,length_m=0.05,rod_damping_n_s_m2=2000,rod_friction_n_m=100";
const H_TRUE: f64 = 1e-4;

/// A clearance campaign of [`campaign`]'s runs with `viscous_damping_n_s_m` of damping that is
/// not the gap's (0 for a clean annulus); the file's clearance is set to 3x the truth (it is
/// not used: the clearance is searched over its whole range).
fn clearance_campaign(dir: &Path, seed: u64, extra_damping: f64) -> std::path::PathBuf {
    let mut params = with_seal(&PumpParams::nrc_prototype(), CLEARANCE).unwrap();
    params.viscous_damping_n_s_m = extra_damping;
    let opts = SynthOptions {
        params,
        ..campaign(truth(), seed)
    };
    let path = write_campaign(dir, &opts).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("clearance_m = 0.0001"), "{text}");
    std::fs::write(
        &path,
        text.replace("clearance_m = 0.0001", "clearance_m = 0.0003"),
    )
    .unwrap();
    path
}

fn clearance_of(path: &Path) -> (wavepump::calibrate::CalibrationRun, ClearanceFit) {
    let cal = calibrate_file(path, false).unwrap();
    let c = cal.report().clearance.expect("a clearance fit");
    eprintln!("{}", serde_json::to_string_pretty(&c).unwrap());
    (cal, c)
}

#[test]
fn the_clearance_is_recovered_from_the_damping_and_the_leak() {
    let dir = tempfile::tempdir().unwrap();
    let (cal, c) = clearance_of(&clearance_campaign(dir.path(), 5, 0.0));
    assert_eq!(c.kind, "clearance");
    let se = c.clearance_se_m.expect("a standard error");
    close(c.clearance_m, se, H_TRUE, "clearance (joint)");
    let leak_se = c.leak_estimate.clearance_se_m.unwrap();
    close(
        c.leak_estimate.clearance_m,
        leak_se,
        H_TRUE,
        "clearance (leak)",
    );
    // The force estimate is consistent with the truth but unresolved (error above h).
    let f = c.force_estimate.expect("a force estimate");
    let f_se = f.clearance_se_m.unwrap();
    assert!(
        (f.clearance_m - H_TRUE).abs() <= 4.0 * f_se && f_se > H_TRUE,
        "{f:?}"
    );
    assert!(!c.couette_resolved);
    assert!(
        (c.couette_damping_n_s_m - 0.1077).abs() < 0.002,
        "{}",
        c.couette_damping_n_s_m
    );
    assert!(c.estimates_agree, "{:?}", c.disagreement_z);
    assert!(c.disagreement_z.unwrap() < 3.0);
    // The laminar check: the leak at 9.13 m head and the piston speed give Re of order 10.
    assert!(c.laminar && c.max_gap_reynolds > 1.0 && c.max_gap_reynolds < 2000.0);
    assert_eq!(c.length_m, 0.05);
    assert!(c.assumption.contains("L = 0.05 m"), "{}", c.assumption);
    // The rod seal's friction from the accepted Coulomb friction: 100 N/m.
    close(c.rod_friction_n_m, c.rod_friction_se, 100.0, "rod friction");
    assert_eq!(c.excluded_effects, ["fluid_inertia", "cavitation"]);
    let doc = cal.report();
    assert!(doc.seal.is_none());
    assert!(doc.known_effects.is_empty(), "{:?}", doc.known_effects);
    let json = serde_json::to_string(&doc).unwrap();
    assert!(json.contains("\"clearance\":{\"kind\":\"clearance\""));
    let out = dir.path().join("out");
    cal.write_outputs(&out).unwrap();
    for f in ["calibration.md", "report.html"] {
        let text = std::fs::read_to_string(out.join(f)).unwrap();
        assert!(text.contains("pump.seal.clearance_m"), "{f}");
        assert!(text.contains("clearance from the leak alone"), "{f}");
    }
}

#[test]
fn the_written_clearance_pump_reproduces_the_damping_and_the_leak() {
    let dir = tempfile::tempdir().unwrap();
    let (cal, c) = clearance_of(&clearance_campaign(dir.path(), 8, 0.0));
    let fragment = written_pump(&cal, &dir);
    assert!(fragment.contains("kind = \"clearance\""), "{fragment}");
    let lab = case_with(&dir, &fragment, "lab");
    let p = lab.pump.params.clone();
    assert_eq!(p.viscous_damping_n_s_m, 0.0);
    let Seal::Clearance(seal) = p.seal else {
        panic!("clearance written: {:?}", p.seal)
    };
    assert_eq!(seal, c.seal());
    // The damping of the final model (tied to h) and the fitted leak, to 1e-9.
    let fitted_c = cal.selection.final_fit.theta[0];
    let damping = lab.pump.damping_n_s_m();
    assert!((damping - c.seal_damping_n_s_m).abs() <= 1e-9 * damping);
    assert!(
        (damping - fitted_c).abs() <= 1e-9 * damping,
        "{damping} vs {fitted_c}"
    );
    let g = lab.pump.leak().expect("a leaking pump").conductance_m3_s_pa;
    assert!((g - c.leak_conductance_m3_s_pa).abs() <= 1e-9 * g);
    assert!(
        lab.pump.effects.coulomb_friction.is_none(),
        "the friction lives in the rod seal"
    );
    // The conductance follows h^3: the truth's within 3 x 4 % of it.
    let g_true = PI * D * H_TRUE.powi(3) / (12.0 * c.viscosity_pa_s * 0.05);
    assert!((g / g_true - 1.0).abs() < 0.12, "{g} vs {g_true}");
}

#[test]
fn a_damping_that_is_not_the_gaps_is_flagged_as_disagreement() {
    let dir = tempfile::tempdir().unwrap();
    // 800 N s/m of damping beside the gap's: the Couette reading of h falls to
    // mu pi D L / 800 = 0.013 um, resolved and far from the leak's.
    let (cal, c) = clearance_of(&clearance_campaign(dir.path(), 5, 800.0));
    let leak_se = c.leak_estimate.clearance_se_m.unwrap();
    close(
        c.leak_estimate.clearance_m,
        leak_se,
        H_TRUE,
        "clearance (leak)",
    );
    let f = c.force_estimate.unwrap();
    assert!(f.clearance_m < 0.7 * H_TRUE, "{f:?}");
    assert!(!c.estimates_agree && c.disagreement_z.unwrap() > 3.0);
    assert!(
        c.couette_resolved,
        "800 N s/m beside the gap is far above the damping's error"
    );
    let implausible = cal.report().implausible.join("\n");
    assert!(
        implausible.contains("not the clean annulus"),
        "{implausible}"
    );
    // Not tied: h is the leak's and the damping is fitted free (about 188.6 + 800 N s/m);
    // the written pump carries the part that is not the seal's as viscous_damping_n_s_m.
    assert_eq!(c.clearance_m, c.leak_estimate.clearance_m);
    let fitted_c = cal.selection.final_fit.theta[0];
    assert!((fitted_c - 988.6).abs() < 10.0, "{fitted_c}");
    let out = dir.path().join("pump.toml");
    cal.write_pump(&out).unwrap();
    let lab = case_with(&dir, &std::fs::read_to_string(&out).unwrap(), "lab");
    let extra = lab.pump.params.viscous_damping_n_s_m;
    assert!((extra - (fitted_c - c.seal_damping_n_s_m)).abs() < 1e-9 * fitted_c);
    let damping = lab.pump.damping_n_s_m();
    assert!(
        (damping - fitted_c).abs() <= 1e-9 * fitted_c,
        "{damping} vs {fitted_c}"
    );
}

#[test]
fn a_clearance_campaign_without_flow_or_chamber_pressures_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let mut params = with_seal(&PumpParams::nrc_prototype(), CLEARANCE).unwrap();
    params.viscous_damping_n_s_m = 0.0;
    let opts = SynthOptions {
        params,
        columns: vec!["p_supply_pa".into(), "p_main_out_pa".into()],
        ..campaign(truth(), 5)
    };
    let path = write_campaign(dir.path(), &opts).unwrap();
    let msg = calibrate_file(&path, false).unwrap_err().to_string();
    for needle in [
        "pump.seal.kind",
        "flow_m3_s",
        "p_upper_out_pa",
        "p_lower_out_pa",
        "not identified",
    ] {
        assert!(msg.contains(needle), "{needle}: {msg}");
    }
}

#[test]
fn the_seal_option_is_checked_by_the_case_files_rules() {
    let nrc = PumpParams::nrc_prototype();
    let msg = with_seal(&nrc, "clearance:clearance_m=1e-4")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("pump.seal.length_m"), "{msg}");
    let msg = with_seal(&nrc, "clearance:gap_m=1e-4")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("unknown key `gap_m`"), "{msg}");
    let p = with_seal(&nrc, CLEARANCE).unwrap();
    assert_eq!(p.viscous_damping_n_s_m, 0.0);
    let Seal::Clearance(c) = p.seal else { panic!() };
    // The water of the virtual campaigns: fresh at 17 C, 1.08 mPa s.
    assert!(
        (c.viscosity_pa_s - 1.08e-3).abs() < 0.01e-3,
        "{}",
        c.viscosity_pa_s
    );
}

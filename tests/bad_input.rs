//! Bad input is refused with a message naming the file, the key or column and the reason, a
//! non-zero exit, and no partial output.

mod common;

use common::{repo, temp_file};
use std::process::Command;
use wavepump::config::load_case;

fn good_case() -> String {
    std::fs::read_to_string(repo("studies/nrc-flow-h3-t5.toml")).unwrap()
}

/// Load a modified case and return its error message.
fn error_of(text: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_file(&dir, "case.toml", text);
    let err = load_case(&path).expect_err("the case must be refused");
    let msg = err.to_string();
    assert!(msg.contains("case.toml"), "names the file: {msg}");
    msg
}

#[test]
fn typo_in_a_key_is_refused_by_name() {
    let msg = error_of(&good_case().replace("piston_mass_kg", "pistn_mass_kg"));
    assert!(msg.contains("pistn_mass_kg"), "{msg}");
    let msg = error_of(&good_case().replace("stroke_m", "strok_m"));
    assert!(msg.contains("strok_m"), "{msg}");
}

#[test]
fn missing_key_is_named() {
    let msg = error_of(&good_case().replace("rod_diameter_m = 0.030\n", ""));
    assert!(msg.contains("rod_diameter_m"), "{msg}");
}

#[test]
fn non_physical_values_are_refused_with_the_key() {
    for (from, to, key) in [
        (
            "rod_diameter_m = 0.030",
            "rod_diameter_m = 0.0635",
            "pump.rod_diameter_m",
        ),
        (
            "piston_mass_kg = 1.8303",
            "piston_mass_kg = -1.0",
            "pump.piston_mass_kg",
        ),
        (
            "cylinder_length_m = 0.430",
            "cylinder_length_m = 0.0",
            "pump.cylinder_length_m",
        ),
        (
            "density_kg_m3 = 1000.0",
            "density_kg_m3 = 0.0",
            "fluid.density_kg_m3",
        ),
        ("period_s = 5", "period_s = -5", "drive.period_s"),
        (
            "orifice_diameter_m = 0.0158",
            "orifice_diameter_m = 0.08",
            "pump.orifice_diameter_m",
        ),
        (
            "orifice_coefficient = 0.4136",
            "orifice_coefficient = 1.7",
            "pump.orifice_coefficient",
        ),
        ("stroke_m = 0.24", "stroke_m = 0.60", "drive.stroke_m"),
        (
            "cycles = 5",
            "cycles = 5\nsample_dt_s = 1.0",
            "drive.sample_dt_s",
        ),
        (
            "outlet_head_m = 9.13",
            "outlet_head_m = -3.0",
            "outlet_head_m",
        ),
    ] {
        let text = good_case().replace(from, to);
        assert_ne!(text, good_case(), "fixture edit {from}");
        let msg = error_of(&text);
        assert!(msg.contains(key), "expected key {key} in: {msg}");
    }
}

#[test]
fn force_series_with_nan_or_time_going_back_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let case = good_case().replace(
        "[drive]\nkind = \"sinusoid\"\nstroke_m = 0.24\nperiod_s = 5\ncycles = 5\n",
        "[drive]\nkind = \"force_series\"\ncsv = \"force.csv\"\n",
    );
    assert!(case.contains("force_series"));
    let path = temp_file(&dir, "case.toml", &case);
    temp_file(&dir, "force.csv", "time_s,force_n\n0,0\n0.01,NaN\n0.02,1\n");
    let msg = load_case(&path).unwrap_err().to_string();
    assert!(
        msg.contains("force.csv") && msg.contains("line 3") && msg.contains("force_n"),
        "{msg}"
    );
    temp_file(&dir, "force.csv", "time_s,force_n\n0,0\n0.01,1\n0.01,2\n");
    let msg = load_case(&path).unwrap_err().to_string();
    assert!(
        msg.contains("line 4") && msg.contains("does not increase"),
        "{msg}"
    );
    temp_file(&dir, "force.csv", "time,force_n\n0,0\n0.01,1\n");
    let msg = load_case(&path).unwrap_err().to_string();
    assert!(msg.contains("missing column `time_s`"), "{msg}");
    temp_file(&dir, "force.csv", "time_s,force_n\n0,0\n0.01,1\n0.02,2\n");
    assert!(load_case(&path).is_ok());
    // A solver step coarser than the series would skip its samples.
    let coarse = temp_file(
        &dir,
        "coarse.toml",
        &format!("{case}\n[solver]\ndt_s = 0.015\n"),
    );
    let msg = load_case(&coarse).unwrap_err().to_string();
    assert!(
        msg.contains("solver.dt_s") && msg.contains("coarser than the force series"),
        "{msg}"
    );
}

#[test]
fn cli_refuses_with_exit_code_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let path = temp_file(
        &dir,
        "case.toml",
        &good_case().replace("rod_diameter_m = 0.030", "rod_diameter_m = 0.07"),
    );
    let out = dir.path().join("out");
    let run = Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args([
            "simulate",
            path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!run.status.success());
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(
        stderr.contains("pump.rod_diameter_m") && stderr.contains("smaller than the piston"),
        "{stderr}"
    );
    assert!(!out.exists(), "no partial output");
}

#[test]
fn cli_simulate_writes_the_series_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let run = Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args([
            "simulate",
            repo("studies/nrc-force-cosine.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    assert!(csv.starts_with("time_s,position_m,velocity_m_s,acceleration_m_s2,force_n,p1_pa,p2_pa"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "mean_flow_m3_s",
        "end_stop_impacts",
        "energy_balance_relative_error",
        "peak_rod_force_n",
        "min_abs_chamber_pressure_pa",
        "cavitation_time_fraction",
    ] {
        assert!(summary[key].is_number(), "summary.{key}");
    }
    assert!(summary["end_stop_impacts"].as_u64().unwrap() >= 1);
    assert!(summary["energy_balance_relative_error"].as_f64().unwrap() < 1e-6);
    assert!(summary["force_driven"]["steps"].as_u64().unwrap() > 1000);
    // The document is the library's `SimulateSummary`, and writes again to the same bytes.
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let typed: wavepump::simulate::SimulateSummary = serde_json::from_str(&text).unwrap();
    let again = serde_json::to_string_pretty(&typed.to_json().unwrap()).unwrap() + "\n";
    assert_eq!(again, text);
    let fd = typed.force_driven.expect("force-driven totals");
    assert_eq!(fd.end_stop_impacts, typed.figures.end_stop_impacts);
    assert_eq!(fd.delivered_volume_m3, typed.figures.delivered_volume_m3);
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        stdout.contains("mean flow") && stdout.contains("end-stop impacts"),
        "{stdout}"
    );
}

#[test]
fn position_series_outside_the_cylinder_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let case = good_case()
        .replace(
            "kind = \"sinusoid\"",
            "kind = \"position_series\"\ncsv = \"motion.csv\"",
        )
        .replace("stroke_m = 0.24\n", "")
        .replace("period_s = 5\n", "")
        .replace("cycles = 5\n", "");
    let path = temp_file(&dir, "case.toml", &case);
    temp_file(
        &dir,
        "motion.csv",
        "time_s,position_m\n0,0\n0.01,0.001\n0.02,0.3\n0.03,0.1\n",
    );
    let msg = load_case(&path).unwrap_err().to_string();
    assert!(
        msg.contains("motion.csv") && msg.contains("line 4") && msg.contains("free travel"),
        "{msg}"
    );
    temp_file(
        &dir,
        "motion.csv",
        "time_s,position_m\n0,0\n0.01,0.001\n0.02,0.002\n",
    );
    assert!(load_case(&path).is_ok());
}

/// Regularised or Stribeck friction and partly persistent voids are integrated by the
/// force-driven stepper as by prescribed motion: both cases load; bad values of the new keys
/// are refused by key.
#[test]
fn new_effect_keys_are_checked_and_taken_in_both_modes() {
    let force = std::fs::read_to_string(repo("studies/nrc-force-cosine.toml")).unwrap();
    let friction = "\n[effects.coulomb_friction]\nforce_n = 30.0\nstribeck_force_n = 20.0\nstribeck_velocity_m_s = 0.04\nregularisation_velocity_m_s = 0.001\n";
    let gas = "\n[effects.cavitation]\nvoid_persistence = 0.0\n";
    let dir = tempfile::tempdir().unwrap();
    let forced = temp_file(
        &dir,
        "nrc-force-cosine.toml",
        &format!("{force}{friction}{gas}"),
    );
    let case = load_case(&forced).expect("the force-driven stepper takes them");
    let f = case.pump.effects.coulomb_friction.unwrap();
    assert_eq!(f.regularisation_velocity_m_s, 0.001);
    assert_eq!(case.pump.effects.cavitation.unwrap().void_persistence, 0.0);
    let dir = tempfile::tempdir().unwrap();
    let path = temp_file(
        &dir,
        "case.toml",
        &format!("{}{friction}{gas}", good_case()),
    );
    load_case(&path).expect("prescribed motion takes them");
    let msg = error_of(&format!(
        "{}\n[effects.coulomb_friction]\nforce_n = 30.0\nstribeck_force_n = 20.0\n",
        good_case()
    ));
    assert!(
        msg.contains("effects.coulomb_friction.stribeck_velocity_m_s"),
        "{msg}"
    );
    let msg = error_of(&format!(
        "{}\n[effects.cavitation]\nvoid_persistence = 1.5\n",
        good_case()
    ));
    assert!(msg.contains("effects.cavitation.void_persistence"), "{msg}");
}

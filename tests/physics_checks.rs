//! Physical consistency of every answer (issue 18, part 1): a step that cannot resolve the
//! body is refused with the largest usable step, a non-positive BEM inertia and a float that
//! does not float at its draft are refused, and a `study` or `optimise` run that breaks the
//! energy balance or the kinematic bounds is an error naming its sea state and realisation.
//! Each case ran to exit 0 with an impossible answer on the original main (issue 18); the
//! expected figures are closed forms (the natural period 2 pi sqrt((m + A)/k), the ballasted
//! mass rho pi r^2 T - m_p), never copied from a run.
//!
//! The binary under test is the one cargo builds, or the one `WAVEPUMP_BIN_UNDER_TEST` names
//! (how these tests were shown to fail on a build of the original main).

mod common;

use common::repo;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wavepump() -> Command {
    let bin = std::env::var_os("WAVEPUMP_BIN_UNDER_TEST").map_or_else(
        || PathBuf::from(env!("CARGO_BIN_EXE_wavepump")),
        PathBuf::from,
    );
    Command::new(bin)
}

fn put(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

/// Runs `wavepump CMD FILE --out DIR/out`.
fn run(cmd: &str, file: &Path) -> Output {
    let out = file.parent().unwrap().join("out");
    wavepump()
        .args([cmd, file.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .expect("runs the binary")
}

/// Expects exit 2 with every needle in stderr and no output folder; returns stderr.
fn refused(out: &Output, dir: &Path, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "expected a refusal; stdout {} stderr {err}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
    assert!(!dir.join("out").exists(), "no output for a refused run");
    err
}

const SEA_STATES: &str = "name = \"two\"\n\
    [[sea_state]]\nname = \"a\"\nhours_per_year = 4000\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 7.0\n\
    [[sea_state]]\nname = \"b\"\nhours_per_year = 4766\nspectrum = \"jonswap\"\nhs_m = 1.5\ntp_s = 8.0\n";

/// The Lord's Cove study, small (two sea states, one 200 s realisation, one regular wave, no
/// plots), in `dir` with its sea states, its `[float]` replaced by `drive` when given.
fn small_study(dir: &Path, drive: Option<&str>) -> String {
    put(dir, "ss.toml", SEA_STATES);
    let text = common::fast_lords_cove("\"ss.toml\"");
    match drive {
        None => text,
        Some(d) => {
            let (head, rest) = text.split_once("[float]").unwrap();
            let (_, tail) = rest.split_once("[study]").unwrap();
            format!("{head}{d}\n\n[study]{tail}")
        }
    }
}

/// An RAO drive of `mass_kg` on `stiffness_n_m` whose excitation is k per metre of wave
/// (a body that follows the waves quasi-statically, as a float does).
fn rao_drive(dir: &Path, mass_kg: f64, stiffness_n_m: f64) -> String {
    put(
        dir,
        "rao.csv",
        &format!(
            "freq_hz,magnitude_n_m,phase_rad\n0.01,{stiffness_n_m},-0.4\n2.0,{stiffness_n_m},-0.9\n"
        ),
    );
    format!(
        "[drive]\nkind = \"rao\"\nfile = \"rao.csv\"\nmass_kg = {mass_kg:?}\nstiffness_n_m = {stiffness_n_m:?}"
    )
}

const PISTON_MASS_KG: f64 = 1.8303;

/// The largest usable step of the closed form, 0.5 sqrt((m + A)/k) (omega_n dt <= 0.5), as
/// the refusal prints it.
fn largest_step_s(mass_kg: f64, stiffness_n_m: f64) -> f64 {
    0.5 * (mass_kg / stiffness_n_m).sqrt()
}

#[test]
fn a_stiff_rao_body_is_refused_with_the_largest_usable_step() {
    // At dt 0.05 the 143 kg body on 1e6 to 1e8 N/m chattered between the stops: 7.7e-3 to
    // 0.19 m^3/s with 3e4 to 5.8e5 impacts an hour, exit 0 (converged: 4.3e-4 m^3/s).
    for k in [1e6, 1e7, 1e8] {
        let dir = tempfile::tempdir().unwrap();
        let drive = rao_drive(dir.path(), 143.0, k);
        let study = put(
            dir.path(),
            "stiff.toml",
            &small_study(dir.path(), Some(&drive)),
        );
        let err = refused(
            &run("study", &study),
            dir.path(),
            &["stiff.toml", "study.dt_s", "drive.stiffness_n_m"],
        );
        let m = 143.0 + PISTON_MASS_KG;
        let period = 2.0 * std::f64::consts::PI * (m / k).sqrt();
        for figure in [
            format!("{:.4e} s", period),
            format!("dt_s <= {:.4e} s", largest_step_s(m, k)),
        ] {
            assert!(err.contains(&figure), "`{figure}` missing from: {err}");
        }
    }
}

/// Mean flow of sea state `i` in the study's summary.json [m^3/s].
fn mean_flow(dir: &Path, i: usize) -> f64 {
    let s: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("out/summary.json")).unwrap()).unwrap();
    s["sea_states"][i]["mean_flow_m3_s"].as_f64().unwrap()
}

#[test]
fn at_the_largest_usable_step_the_stiff_body_runs_and_its_flow_is_converged() {
    // The refused body of 1e6 N/m at the step the refusal names (rounded down) and at half
    // of it: both pass their checks and agree to 0.1 %, and neither is the chatter's flow.
    let (m, k) = (143.0 + PISTON_MASS_KG, 1e6);
    let dt = (largest_step_s(m, k) * 1e4).floor() / 1e4;
    let mut flows = Vec::new();
    for step in [dt, dt / 2.0] {
        let dir = tempfile::tempdir().unwrap();
        let drive = rao_drive(dir.path(), 143.0, k);
        let text = small_study(dir.path(), Some(&drive))
            .replace("dt_s = 0.05", &format!("dt_s = {step:?}"))
            .replace("duration_s = 200.0", "duration_s = 120.0")
            .replace("ramp_s = 60.0", "ramp_s = 20.0");
        let study = put(dir.path(), "stiff.toml", &text);
        let out = run("study", &study);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        flows.push(mean_flow(dir.path(), 0));
    }
    let rel = (flows[0] - flows[1]).abs() / flows[1];
    assert!(rel < 1e-3, "flows {flows:?} differ by {rel:e}");
    // The swept-volume bound of one full double stroke per wave zero crossing is far above.
    assert!(flows[1] > 0.0 && flows[1] < 1e-3, "{flows:?}");
}

/// The Lord's Cove float as WAMIT files in `dir`, `edit_1` and `edit_hst` applied to the
/// `.1` and `.hst` texts; the drive table for it (radiation constant, mass given).
fn wamit_drive(dir: &Path, edit_1: impl Fn(&str) -> String, edit_hst: &str) -> String {
    let src = repo("studies/data/bem");
    let one = fs::read_to_string(src.join("lords-cove-float.1")).unwrap();
    put(dir, "float.1", &edit_1(&one));
    fs::copy(src.join("lords-cove-float.3"), dir.join("float.3")).unwrap();
    put(dir, "float.hst", edit_hst);
    "[drive]\nkind = \"bem\"\nfile = \"float.1\"\ndof = \"Heave\"\nradiation = \"constant\"\nmass_kg = 143.0"
        .to_string()
}

#[test]
fn a_stiff_bem_body_is_refused_naming_its_file() {
    // A WAMIT `.hst` heave stiffness of 1e6 N/m (C_33 = k / (rho g)) at dt 0.05.
    let dir = tempfile::tempdir().unwrap();
    let chat = 1e6 / (1025.0 * 9.81);
    let drive = wamit_drive(
        dir.path(),
        str::to_string,
        &format!("    3     3 {chat:e}\n"),
    );
    let study = put(
        dir.path(),
        "bem.toml",
        &small_study(dir.path(), Some(&drive)),
    );
    refused(
        &run("study", &study),
        dir.path(),
        &["bem.toml", "study.dt_s", "float.1", "dt_s <="],
    );
}

#[test]
fn a_negative_bem_inertia_is_refused_naming_the_file() {
    // A(w) = -1e5 kg at every frequency (Abar = A / rho): m + A < 0 had a stroke above the
    // free travel with exit 0.
    let dir = tempfile::tempdir().unwrap();
    let negative = |one: &str| {
        one.lines()
            .map(|l| {
                let f: Vec<&str> = l.split_whitespace().collect();
                if f.len() >= 4 && f[1] == "3" && f[2] == "3" {
                    let mut g: Vec<String> = f.iter().map(|s| s.to_string()).collect();
                    g[3] = format!("{:e}", -1e5 / 1025.0);
                    g.join("\t")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    let hst = fs::read_to_string(repo("studies/data/bem/lords-cove-float.hst")).unwrap();
    let drive = wamit_drive(dir.path(), negative, &hst);
    let study = put(
        dir.path(),
        "bem.toml",
        &small_study(dir.path(), Some(&drive)),
    );
    refused(
        &run("study", &study),
        dir.path(),
        &["float.1", "added_mass", "not positive"],
    );
}

#[test]
fn a_float_that_does_not_float_at_its_draft_is_refused() {
    // Radius 5 m, draft 2 m, 200 kg: it displaces rho pi r^2 T = 161 t; the model's ballast
    // (the drive carries the piston's weight at mid-stroke) needs m = rho pi r^2 T - m_p,
    // else the rod carries a static 1.6 MN the model leaves out. It ran with exit 0.
    let dir = tempfile::tempdir().unwrap();
    let text = small_study(dir.path(), None)
        .replace("radius_m = 0.30", "radius_m = 5.0")
        .replace("draft_m = 0.50", "draft_m = 2.0\nmass_kg = 200.0");
    let study = put(dir.path(), "big.toml", &text);
    let err = refused(
        &run("study", &study),
        dir.path(),
        &["big.toml", "float.mass_kg"],
    );
    let ballasted = 1025.0 * std::f64::consts::PI * 25.0 * 2.0 - PISTON_MASS_KG;
    let figure = format!("{ballasted:.6e} kg");
    assert!(err.contains(&figure), "`{figure}` missing from: {err}");
    // The same float at its ballasted mass (the default) runs and passes its checks.
    let dir = tempfile::tempdir().unwrap();
    let text = small_study(dir.path(), None)
        .replace("radius_m = 0.30", "radius_m = 5.0")
        .replace("draft_m = 0.50", "draft_m = 2.0");
    let out = run("study", &put(dir.path(), "big.toml", &text));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A direct drive of 3e5 N per metre of wave on the bare piston: forces the 0.05 s step does
/// not resolve (the energy balance is off by a few per cent).
const HARD_DRIVE: &str = "[drive]\nkind = \"direct\"\nforce_per_m_n_m = 3e5";

#[test]
fn a_study_run_that_breaks_the_energy_balance_names_its_sea_state_and_realisation() {
    let dir = tempfile::tempdir().unwrap();
    let study = put(
        dir.path(),
        "hard.toml",
        &small_study(dir.path(), Some(HARD_DRIVE)),
    );
    refused(
        &run("study", &study),
        dir.path(),
        &[
            "sea state `a` (sea_state[0]), realisation 0",
            "physical check",
            "energy balance",
        ],
    );
}

#[test]
fn optimise_never_reports_an_optimum_on_runs_that_break_their_checks() {
    let dir = tempfile::tempdir().unwrap();
    let opt = fs::read_to_string(repo("studies/optimise-lords-cove.toml")).unwrap();
    let (_, table) = opt.split_once("[optimise]").unwrap();
    let text = format!(
        "{}\n[optimise]{table}",
        small_study(dir.path(), Some(HARD_DRIVE))
    )
    .replace("sea_states = [7, 8, 13]", "sea_states = [0, 1]");
    let study = put(dir.path(), "hard-opt.toml", &text);
    let out = run("optimise", &study);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("physical check"), "{err}");
    assert!(err.contains("realisation"), "{err}");
}

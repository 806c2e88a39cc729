//! Shared fixtures of the integration tests.
#![allow(dead_code)]

pub mod folders;

use std::path::PathBuf;
use wavepump::pump::{Effects, FluidParams, Heads, Pump, PumpParams};

/// Path of a file in the repository.
pub fn repo(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The Lord's Cove study made fast: its sea-state file replaced by `sea_states` (a TOML
/// string, quotes included), one realisation of 200 s, one regular wave (H 1 m, T 5 s), a 50 s
/// sample series and no plots.
pub fn fast_lords_cove(sea_states: &str) -> String {
    std::fs::read_to_string(repo("studies/lords-cove.toml"))
        .unwrap()
        .replace("\"../sea-states/lords-cove.toml\"", sea_states)
        .replace("realisations = 8", "realisations = 1")
        .replace("duration_s = 1200.0", "duration_s = 200.0")
        .replace(
            "periods_s = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 14.0]",
            "periods_s = [5.0]",
        )
        .replace("heights_m = [0.5, 1.0, 2.0]", "heights_m = [1.0]")
        .replace(
            "sample_time_series_s = 300.0",
            "sample_time_series_s = 50.0",
        )
        .replace("plots = true", "plots = false")
}

/// The NRC prototype (Table 1, C 0.4136, c 1600) with the given heads and effects, g = 9.81,
/// rho = 1000.
pub fn nrc_pump(inlet_head_m: f64, outlet_head_m: f64, effects: Effects) -> Pump {
    Pump::new(
        PumpParams::nrc_prototype(),
        FluidParams::fresh_water(17.0),
        Heads {
            inlet_head_m,
            outlet_head_m,
        },
        effects,
    )
}

/// Relative difference with an absolute floor `scale`.
pub fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / b.abs().max(scale)
}

/// Write `text` to a fresh temporary directory as `name`, returning its path.
pub fn temp_file(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    temp_file_in(dir.path(), name, text)
}

/// Write `text` as `dir/name`, returning its path.
pub fn temp_file_in(dir: &std::path::Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The heads, `[pump]` and `[fluid]` tables of the example studies (studies/lords-cove.toml):
/// the NRC prototype (Table 1, C_orifice 0.4136, c_visc 1600 N s/m, the 15.9 mm hose) at an
/// outlet head of 9.13 m, fresh water at 10 C.
pub const STUDY_PUMP: &str = r#"
inlet_head_m = 0.0
outlet_head_m = 9.13

[pump]
piston_mass_kg = 1.8303
piston_diameter_m = 0.0635
rod_diameter_m = 0.030
cylinder_length_m = 0.430
orifice_diameter_m = 0.0158
orifice_coefficient = 0.4136
viscous_damping_n_s_m = 1600.0
lower_valve_height_m = 0.680
upper_valve_height_m = 1.166
hose_inner_diameter_m = 0.0159

[fluid]
density_kg_m3 = 1000.0
temperature_c = 10.0
gravity_m_s2 = 9.81
"#;

/// The `[float]` of the Lord's Cove study (radius 0.30 m, draft 0.50 m).
pub const STUDY_FLOAT: &str = "[float]\nradius_m = 0.30\ndraft_m = 0.50\n";

/// A `[study]` table over `sea.toml` beside the study: `realisations` of `duration_s` at
/// dt 0.05 s after a 20 s ramp, in 20 m of water.
pub fn study_table(
    realisations: u32,
    duration_s: f64,
    seed: u64,
    required_min_flow_m3_s: f64,
) -> String {
    format!(
        "[study]\nsea_states = \"sea.toml\"\nrealisations = {realisations}\nduration_s = {duration_s:?}\ndt_s = 0.05\nseed = {seed}\nramp_s = 20.0\nrequired_min_flow_m3_s = {required_min_flow_m3_s}\nwater_depth_m = 20.0\n"
    )
}

/// A record study on `days` of the measured NDBC month from 2018-01-04 (hourly records,
/// many two-peaked and broad spectra the one-peaked node family does not reproduce), 120 s
/// realisations, cavitation on; `study_extra` appended to `[study]` and `tail` to the file.
pub fn ndbc_study_with(days: u32, study_extra: &str, tail: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let month = repo("sea-states/data/mhkit_ndbc_swden_2018-01.txt");
    std::fs::write(
        dir.path().join("sea.toml"),
        format!(
            "name = \"m\"\n[[records]]\nkind = \"ndbc\"\nfiles = [{:?}]\nstart = \"2018-01-04T00:00Z\"\nend = \"2018-01-{:02}T00:00Z\"\n",
            month.display().to_string(),
            4 + days
        ),
    )
    .unwrap();
    let text = format!(
        "name = \"tab-ndbc\"\n{STUDY_PUMP}[effects.cavitation]\nenabled = true\n{STUDY_FLOAT}{}{study_extra}\n[tank]\nvolume_m3 = 1.0\n[outputs]\nplots = false\n{tail}",
        study_table(1, 120.0, 5, 0.0002)
    );
    let p = dir.path().join("study.toml");
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

/// The quasi-static lab model of the optimiser: `params` driven through the sinusoid of
/// `stroke_m` and `period_s`, fresh water at 17 C, inlet head 0.
pub fn sinusoid_model(
    params: PumpParams,
    outlet_head_m: f64,
    stroke_m: f64,
    period_s: f64,
) -> wavepump::optimise::analytic::SinusoidModel {
    wavepump::optimise::analytic::SinusoidModel::new(
        params,
        FluidParams::fresh_water(17.0),
        Heads {
            inlet_head_m: 0.0,
            outlet_head_m,
        },
        stroke_m,
        period_s,
    )
}

/// The worked example of the optimiser (studies/optimise-lords-cove.toml): the study and its
/// checked `[optimise]` table.
pub fn lords_cove_design() -> (wavepump::study::Study, wavepump::optimise::ProblemSpec) {
    let path = repo("studies/optimise-lords-cove.toml");
    let study = wavepump::study::load_study(&path).expect("studies/optimise-lords-cove.toml");
    // Checked with the study file.
    let spec = study.optimise.clone().expect("an [optimise] table");
    (study, spec.expect("valid [optimise]"))
}

/// A rayon pool of `n` threads.
pub fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

/// The stderr of a run that must have been refused (exit 2, no panic) with a message naming
/// every `needle`; `what` names the run in a failure.
pub fn refusal(out: &std::process::Output, what: &dyn std::fmt::Debug, needles: &[&str]) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "expected a refusal of {what:?}; stdout {} stderr {err}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "the message names `{n}`: {err}");
    }
    err
}

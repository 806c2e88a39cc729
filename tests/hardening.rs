//! Hardening (issue 8): output folders are transactions, every size is bounded before work,
//! answers are checked before they are written. Each reproducer of the issue has a test here
//! that runs the release binary and asserts the message names the file and the key.

mod common;

use common::folders::{assert_complete, hidden_entries as hidden_leftovers, small_study, snapshot};
use common::repo;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn wavepump() -> Command {
    Command::new(env!("CARGO_BIN_EXE_wavepump"))
}

fn run(args: &[&str]) -> Output {
    wavepump().args(args).output().expect("runs the binary")
}

/// Runs the binary, expects exit 2 and returns stderr (which must name every `needle`).
fn refused(args: &[&str], needles: &[&str]) -> String {
    common::refusal(&run(args), &args, needles)
}

fn ok(args: &[&str]) -> String {
    let out = run(args);
    assert!(
        out.status.success(),
        "{args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `wavepump study STUDY --out OUT`, which must succeed; its stdout.
fn study_into(study: &Path, out: &Path) -> String {
    ok(&[
        "study",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn a_rerun_leaves_no_stale_files_beside_the_new_ones() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("res");
    let with_plots = small_study(dir.path(), 1, true);
    study_into(&with_plots, &out);
    assert!(out.join("matrix_flow.png").is_file());
    let text = fs::read_to_string(&with_plots)
        .unwrap()
        .replace("plots = true", "plots = false");
    let no_plots = dir.path().join("no-plots.toml");
    fs::write(&no_plots, text).unwrap();
    study_into(&no_plots, &out);
    assert_complete(&out);
    let names: Vec<String> = snapshot(&out).into_keys().collect();
    assert!(
        !names
            .iter()
            .any(|n| n.ends_with(".png") || n.ends_with(".svg")),
        "old plots left beside the new result: {names:?}"
    );
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());
}

#[test]
fn a_user_folder_is_never_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let mine = dir.path().join("mine");
    fs::create_dir(&mine).unwrap();
    fs::write(mine.join("notes.txt"), "keep me").unwrap();
    let case = repo("studies/nrc-flow-h3-t5.toml");
    refused(
        &[
            "simulate",
            case.to_str().unwrap(),
            "--out",
            mine.to_str().unwrap(),
        ],
        &["mine", "not a wavepump output folder"],
    );
    assert_eq!(
        fs::read_to_string(mine.join("notes.txt")).unwrap(),
        "keep me"
    );
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());
}

#[test]
fn out_is_checked_before_any_computation() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    fs::write(&file, "x").unwrap();
    let blocked = file.join("out");
    let study = repo("studies/optimise-lords-cove.toml");
    let err = refused(
        &[
            "optimise",
            study.to_str().unwrap(),
            "--out",
            blocked.to_str().unwrap(),
        ],
        &["a-file/out"],
    );
    assert!(
        !err.contains("excitation built"),
        "refused before the run: {err}"
    );
    let err = refused(
        &[
            "study",
            study.to_str().unwrap(),
            "--out",
            file.to_str().unwrap(),
        ],
        &["a-file", "not a folder"],
    );
    assert!(!err.contains("throughput"), "{err}");
}

// ---------------------------------------------------------------------------------------
// The reproducers: each is refused with the file and the key, fast, without a panic.

/// `text` written as `name` in `dir`.
fn put(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

fn case_text(rel: &str) -> String {
    fs::read_to_string(repo(rel)).unwrap()
}

/// Simulates `text` as a case and expects a refusal naming the case file and `key`.
fn simulate_refused(text: &str, key: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let case = put(dir.path(), "bad-case.toml", text);
    let out = dir.path().join("out");
    let err = refused(
        &[
            "simulate",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["bad-case.toml", key],
    );
    assert!(!out.exists(), "no output folder for a refused run");
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());
    err
}

#[test]
fn huge_run_lengths_of_a_case_are_refused_before_allocation() {
    let cosine = case_text("studies/nrc-force-cosine.toml");
    simulate_refused(
        &cosine.replace("duration_s = 120.0", "duration_s = 1e308"),
        "drive.duration_s",
    );
    simulate_refused(
        &cosine.replace("duration_s = 120.0", "duration_s = 1e9"),
        "drive.duration_s",
    );
    simulate_refused(
        &cosine.replace(
            "duration_s = 120.0",
            "duration_s = 120.0\n[solver]\ndt_s = 1e-9",
        ),
        "drive.duration_s",
    );
    let sine = case_text("studies/nrc-flow-h3-t5.toml");
    simulate_refused(&sine.replace("cycles = 5", "cycles = 1e9"), "drive.cycles");
}

#[test]
fn a_gap_in_a_force_series_is_refused_before_allocation() {
    let dir = tempfile::tempdir().unwrap();
    put(
        dir.path(),
        "force.csv",
        "time_s,force_n\n0,0\n0.001,10\n1e6,10\n",
    );
    let text = case_text("studies/nrc-force-cosine.toml").replace(
        "kind = \"force_cosine\"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0",
        "kind = \"force_series\"\ncsv = \"force.csv\"",
    );
    let case = put(dir.path(), "gap.toml", &text);
    let err = refused(
        &[
            "simulate",
            case.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ],
        &["gap.toml", "drive.csv"],
    );
    assert!(err.contains("limit"), "{err}");
}

#[test]
fn forces_beyond_the_model_are_refused_and_the_energy_balance_is_checked() {
    let cosine = case_text("studies/nrc-force-cosine.toml");
    // 1e12 N gave an energy balance off by 417x with exit 0; 1e308 hung the plot.
    simulate_refused(
        &cosine.replace("amplitude_n = 120.0", "amplitude_n = 1e12"),
        "drive.amplitude_n",
    );
    simulate_refused(
        &cosine.replace("amplitude_n = 120.0", "amplitude_n = 1e308"),
        "drive.amplitude_n",
    );
    let coulomb = cosine.replace(
        "[drive]",
        "[effects.coulomb_friction]\nenabled = true\nforce_n = 1e308\n\n[drive]",
    );
    simulate_refused(&coulomb, "effects.coulomb_friction.force_n");
    // Inside the range but beyond what the step resolves: the answer is refused, not written.
    let err = simulate_refused(
        &cosine.replace("amplitude_n = 120.0", "amplitude_n = 1e5"),
        "solver.dt_s",
    );
    assert!(err.contains("energy balance"), "{err}");
}

/// A study in a temporary folder: `edit` changes the small study's text; the sea states
/// are `ss` (or the small study's own when `None`).
fn study_refused(edit: impl Fn(String) -> String, ss: Option<&str>, needles: &[&str]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let base = small_study(dir.path(), 1, false);
    if let Some(ss) = ss {
        put(dir.path(), "ss.toml", ss);
    }
    let text = edit(fs::read_to_string(&base).unwrap());
    let study = put(dir.path(), "bad-study.toml", &text);
    study_refused_in(dir.path(), &study, needles)
}

#[test]
fn huge_studies_are_refused_before_allocation() {
    study_refused(
        |t| t.replace("duration_s = 300.0", "duration_s = 1e308"),
        None,
        &["bad-study.toml", "study.duration_s"],
    );
    study_refused(
        |t| t.replace("duration_s = 300.0", "duration_s = 1e9"),
        None,
        &["bad-study.toml", "study.duration_s"],
    );
    study_refused(
        |t| t.replace("dt_s = 0.05", "dt_s = 1e-9"),
        None,
        &["bad-study.toml", "study.duration_s"],
    );
    study_refused(
        |t| t.replace("realisations = 2", "realisations = 1000000000"),
        None,
        &["bad-study.toml", "study.realisations", "limit"],
    );
}

#[test]
fn a_sample_series_longer_than_the_record_is_refused() {
    // `inf` panicked inside the writer and left four CSVs without a summary.
    study_refused(
        |t| t.replace("sample_time_series_s = 100.0", "sample_time_series_s = inf"),
        None,
        &["bad-study.toml", "outputs.sample_time_series_s"],
    );
}

#[test]
fn a_float_radius_beyond_the_model_is_refused() {
    study_refused(
        |t| t.replace("radius_m = 0.30", "radius_m = 1e308"),
        None,
        &["bad-study.toml", "float.radius_m"],
    );
}

#[test]
fn sea_states_are_counted_before_any_is_loaded() {
    // 1e5 [[sea_state]] tables were refused by the size limit only after about 12 s of
    // validating each. Every state here references a spectrum file that does not exist: the
    // refusal must be the count, made before any state is validated.
    let state = |i: usize| {
        format!("[[sea_state]]\nname = \"s{i}\"\nhours_per_year = 1\nspectrum = \"csv\"\nfile = \"missing.csv\"\n")
    };
    let many = |n: usize| format!("name = \"many\"\n{}", (0..n).map(state).collect::<String>());
    let dir = tempfile::tempdir().unwrap();
    // A state of this file is validated (and its missing file named) when the count allows.
    let study = study_on(dir.path(), &many(2));
    study_refused_in(
        dir.path(),
        &study,
        &["ss.toml", "sea_state[0]", "missing.csv"],
    );
    let study = study_on(dir.path(), &many(10_001));
    let err = study_refused_in(
        dir.path(),
        &study,
        &[
            "ss.toml",
            "key `sea_state`",
            "10001 [[sea_state]] tables",
            "10000",
        ],
    );
    assert!(!err.contains("missing.csv"), "{err}");
    let err = wavepump::sea::SeaStateSet::load(dir.path().join("ss.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("10001 [[sea_state]]"), "{err}");
    // 5000 states (within the count) x 8 realisations x 6001 samples is above the excitation
    // limit of 1.5e8 samples: refused naming the study, the key and the sea-state file,
    // before the missing spectrum file is looked for.
    let study = study_on(dir.path(), &many(5000));
    let text = fs::read_to_string(&study)
        .unwrap()
        .replace("realisations = 2", "realisations = 8");
    let study = put(dir.path(), "bad-study.toml", &text);
    let err = study_refused_in(
        dir.path(),
        &study,
        &[
            "bad-study.toml",
            "study.realisations",
            "ss.toml",
            "5000 x 8 x 6001",
        ],
    );
    assert!(!err.contains("missing.csv"), "{err}");
}

const ONE_STATE: &str = "name = \"one\"\n[[sea_state]]\nname = \"a\"\nhours_per_year = 8766\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 7.0\n";

#[test]
fn overflowing_occurrences_are_refused() {
    let ss = format!(
        "{ONE_STATE}[[sea_state]]\nname = \"b\"\nhours_per_year = 1e308\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 8.0\n"
    );
    study_refused(|t| t, Some(&ss), &["ss.toml", "hours_per_year"]);
    let ss = ONE_STATE.replace("hours_per_year = 8766", "probability = 1e308");
    study_refused(|t| t, Some(&ss), &["ss.toml", "probability"]);
}

#[test]
fn a_spectrum_with_its_energy_off_the_grid_is_refused() {
    for tp in ["0.01", "1e4"] {
        for renormalise in ["false", "true"] {
            let ss = ONE_STATE.replace(
                "tp_s = 7.0",
                &format!("tp_s = {tp}\nrenormalise = {renormalise}"),
            );
            let err = study_refused(|t| t, Some(&ss), &["ss.toml", "tp_s"]);
            // 1e4 s lies above the range of a peak period (docs/limits.md) as well.
            let why = if tp == "0.01" {
                "Hs^2/16"
            } else {
                "at most 100"
            };
            assert!(err.contains(why), "{err}");
        }
    }
}

#[test]
fn an_rao_table_that_does_not_cover_the_spectrum_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    // Covers 0.5-1.0 Hz only: the 7-9 s sea states' energy lies near 0.1-0.2 Hz.
    put(
        dir.path(),
        "rao.csv",
        "freq_hz,magnitude_n_m,phase_rad\n0.5,1900.0,-0.4\n1.0,800.0,-0.9\n",
    );
    let base = small_study(dir.path(), 1, false);
    let text = fs::read_to_string(&base).unwrap();
    let (head, rest) = text.split_once("[float]").unwrap();
    let (_, tail) = rest.split_once("[study]").unwrap();
    let text = format!(
        "{head}[drive]\nkind = \"rao\"\nfile = \"rao.csv\"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]{tail}"
    );
    let study = put(dir.path(), "rao-study.toml", &text);
    let err = refused(
        &[
            "study",
            study.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ],
        &["rao-study.toml", "drive.file", "rao.csv"],
    );
    assert!(err.contains("Hz"), "{err}");
}

/// `studies/optimise-lords-cove.toml` with its sea-state paths made absolute (to be written
/// into a temporary folder).
fn optimise_example() -> String {
    fs::read_to_string(repo("studies/optimise-lords-cove.toml"))
        .unwrap()
        .replace(
            "../sea-states/",
            &format!("{}/", repo("sea-states").display()),
        )
}

#[test]
fn optimise_refuses_a_float_radius_and_a_huge_grid() {
    let dir = tempfile::tempdir().unwrap();
    let text = optimise_example();
    let with_radius =
        format!("{text}\n[optimise.variables.float_radius_m]\nmin = 0.01\nmax = 0.4\n");
    let study = put(dir.path(), "opt.toml", &with_radius);
    refused(
        &[
            "optimise",
            study.to_str().unwrap(),
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ],
        &[
            "opt.toml",
            "optimise.variables.float_radius_m",
            "outside the built-in table",
        ],
    );
    let study = put(dir.path(), "opt2.toml", &text);
    refused(
        &[
            "optimise",
            study.to_str().unwrap(),
            "--grid",
            "100000",
            "--out",
            dir.path().join("o").to_str().unwrap(),
        ],
        &["--grid", "100000"],
    );
}

#[test]
fn synth_campaign_refuses_huge_rates_and_repeated_effects() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("camp");
    let out = out.to_str().unwrap();
    refused(
        &["synth-campaign", "--out", out, "--sample-rate-hz", "1e9"],
        &["--sample-rate-hz"],
    );
    refused(
        &["synth-campaign", "--out", out, "--cycles", "1e9"],
        &["--cycles"],
    );
    refused(
        &[
            "synth-campaign",
            "--out",
            out,
            "--effect",
            "coulomb_friction:force_n=30",
            "--effect",
            "coulomb_friction:force_n=50",
        ],
        &["coulomb_friction", "twice"],
    );
    assert!(!Path::new(out).exists());
}

/// A one-run campaign in `dir` whose run CSV is `csv` (with `period_s`, `stroke_m`).
fn campaign(dir: &Path, csv: &str, period_s: f64, stroke_m: f64) -> PathBuf {
    fs::create_dir_all(dir.join("runs")).unwrap();
    put(&dir.join("runs"), "r.csv", csv);
    put(
        dir,
        "camp.toml",
        &format!(
            "name = \"c\"\n[pump]\npiston_mass_kg = 1.8303\npiston_diameter_m = 0.0635\nrod_diameter_m = 0.03\ncylinder_length_m = 0.43\norifice_diameter_m = 0.0158\nlower_valve_height_m = 0.68\nupper_valve_height_m = 1.166\nhose_inner_diameter_m = 0.0159\n[fluid]\ndensity_kg_m3 = 1000.0\ntemperature_c = 17.0\n[[run]]\nname = \"r\"\ncsv = \"runs/r.csv\"\nperiod_s = {period_s}\nstroke_m = {stroke_m}\ninlet_head_m = 0.3\noutlet_head_m = 0.64\n"
        ),
    )
}

/// A clean 3 s, 0.24 m sinusoid run CSV with `extra` columns (header, value).
fn sine_run(extra: &[(&str, f64)], bad_line: Option<(usize, f64)>) -> String {
    let mut s = String::from("time_s,position_m,velocity_m_s,force_n");
    for (h, _) in extra {
        s.push(',');
        s.push_str(h);
    }
    s.push('\n');
    let w = 2.0 * std::f64::consts::PI / 3.0;
    for i in 0..=1500 {
        let t = i as f64 * 0.01;
        let mut x = 0.12 * (w * t).sin();
        if let Some((line, v)) = bad_line {
            if i + 2 == line {
                x = v;
            }
        }
        s.push_str(&format!(
            "{t},{x},{},{}",
            0.12 * w * (w * t).cos(),
            150.0 * (w * t).cos()
        ));
        for (_, v) in extra {
            s.push_str(&format!(",{v}"));
        }
        s.push('\n');
    }
    s
}

/// `calibrate CAMP --out OUT [extra]` is refused naming every needle.
fn calibrate_refused(camp: &Path, out: &Path, extra: &[&str], needles: &[&str]) -> String {
    let mut args = vec![
        "calibrate",
        camp.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    refused(&args, needles)
}

#[test]
fn unknown_or_duplicated_run_columns_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let camp = campaign(
        dir.path(),
        &sine_run(&[("flow_m3s", 1e-4)], None),
        3.0,
        0.24,
    );
    calibrate_refused(
        &camp,
        &dir.path().join("o"),
        &[],
        &["r.csv", "flow_m3s", "unknown column"],
    );
    let camp = campaign(
        dir.path(),
        &sine_run(&[("flow_m3_s", 1e-4), ("flow_m3_s", 2e-4)], None),
        3.0,
        0.24,
    );
    calibrate_refused(
        &camp,
        &dir.path().join("o"),
        &[],
        &["r.csv", "flow_m3_s", "twice"],
    );
}

#[test]
fn a_run_with_a_wrong_period_or_stroke_or_position_is_refused_or_skipped() {
    let dir = tempfile::tempdir().unwrap();
    let out = &dir.path().join("o");
    let camp = campaign(dir.path(), &sine_run(&[], None), 8.0, 0.24);
    calibrate_refused(&camp, out, &[], &["r.csv", "period"]);
    let camp = campaign(dir.path(), &sine_run(&[], None), 3.0, 0.12);
    calibrate_refused(&camp, out, &[], &["r.csv", "stroke"]);
    // One sample of 4.3e9 m gave C_orifice 6.4e13; 1e300 hung the SVD.
    for v in [4.3e9, 1e300] {
        let camp = campaign(dir.path(), &sine_run(&[], Some((40, v))), 3.0, 0.24);
        calibrate_refused(&camp, out, &[], &["r.csv", "line 40", "position_m"]);
    }
    // With --skip-bad-runs the run is reported and left out; with no run left, refused.
    let camp = campaign(dir.path(), &sine_run(&[], None), 8.0, 0.24);
    calibrate_refused(
        &camp,
        out,
        &["--skip-bad-runs"],
        &["camp.toml", "no usable run", "period"],
    );
}

#[test]
fn a_run_with_a_hole_or_an_endless_span_is_refused_at_its_time() {
    // A time of 1e308 on the last row was refused as "0.0 samples per cycle", naming `rows`.
    let dir = tempfile::tempdir().unwrap();
    let out = &dir.path().join("o");
    let mut lines: Vec<String> = sine_run(&[], None).lines().map(String::from).collect();
    let last = lines.len() - 1;
    let rest = lines[last].split_once(',').unwrap().1.to_string();
    lines[last] = format!("1e308,{rest}");
    let camp = campaign(dir.path(), &(lines.join("\n") + "\n"), 3.0, 0.24);
    calibrate_refused(
        &camp,
        out,
        &[],
        &[
            "r.csv",
            "line 1502",
            "column `time_s`",
            "cycles of its period_s",
        ],
    );
    // A hole of 2 s (200 steps of 10 ms) in the middle: the first sample after it is named.
    let lines: Vec<String> = sine_run(&[], None).lines().map(String::from).collect();
    let holed: Vec<String> = lines[..502].iter().chain(&lines[702..]).cloned().collect();
    let camp = campaign(dir.path(), &(holed.join("\n") + "\n"), 3.0, 0.24);
    calibrate_refused(
        &camp,
        out,
        &[],
        &["r.csv", "line 503", "column `time_s`", "median step", "gap"],
    );
}

#[test]
fn a_pump_outside_the_physical_range_is_not_written() {
    use wavepump::calibrate::{calibrate_file, synth, SynthOptions};
    let dir = tempfile::tempdir().unwrap();
    let opts = SynthOptions {
        cycles: 2.0,
        runs: SynthOptions::default().runs.into_iter().take(4).collect(),
        ..SynthOptions::default()
    };
    let camp = synth::write_campaign(dir.path(), &opts).unwrap();
    let mut cal = calibrate_file(&camp, false).unwrap();
    let pump = dir.path().join("pump.toml");
    cal.write_pump(&pump).expect("a healthy fit is written");
    assert!(cal.selection.final_fit.orifice_coefficient() <= 1.0);
    // A fit whose C_orifice is above 1 (1/C^2 = 0.25: C = 2) used to be clamped to 1 and
    // written; it is refused, naming the pump file and the key.
    let inv_c2 = wavepump::calibrate::model::Param::InvC2.index();
    cal.selection.final_fit.theta[inv_c2] = 0.25;
    let bad = dir.path().join("bad-pump.toml");
    let err = cal.write_pump(&bad).unwrap_err().to_string();
    assert!(
        err.contains("bad-pump.toml") && err.contains("pump.orifice_coefficient"),
        "{err}"
    );
    assert!(!bad.exists());
}

/// A two-cycle synthetic campaign (`synth-campaign`) in `dir/camp`, whose path it returns.
fn small_campaign(dir: &Path) -> PathBuf {
    let camp = dir.join("camp");
    ok(&[
        "synth-campaign",
        "--out",
        camp.to_str().unwrap(),
        "--cycles",
        "2",
    ]);
    camp
}

#[test]
fn an_output_folder_holding_the_input_is_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let camp = small_campaign(dir.path());
    assert_complete(&camp);
    let before = snapshot(&camp);
    let toml = camp.join("campaign.toml");
    refused(
        &[
            "calibrate",
            toml.to_str().unwrap(),
            "--out",
            camp.to_str().unwrap(),
        ],
        &["camp", "holds the input"],
    );
    assert_eq!(snapshot(&camp), before);
}

#[test]
fn merge_writes_its_folder_as_a_transaction() {
    let dir = tempfile::tempdir().unwrap();
    let study = small_study(dir.path(), 1, false);
    let shards = dir.path().join("shards");
    for i in 0..2 {
        let spec = format!("{i}/2");
        ok(&[
            "study",
            study.to_str().unwrap(),
            "--shard",
            &spec,
            "--out",
            shards.to_str().unwrap(),
        ]);
    }
    // An older result with plots (files the merge does not write) in OUT.
    let out = dir.path().join("res");
    let older = small_study(dir.path(), 2, true);
    study_into(&older, &out);
    assert!(out.join("matrix_flow.png").is_file());
    ok(&["merge", out.to_str().unwrap(), shards.to_str().unwrap()]);
    assert_complete(&out);
    let names: Vec<String> = snapshot(&out).into_keys().collect();
    assert!(names.contains(&"summary.json".to_string()), "{names:?}");
    assert!(
        !names.iter().any(|n| n.ends_with(".png")),
        "old plots left beside the merged result: {names:?}"
    );
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());

    // A refused merge (a shard missing) leaves OUT as it was and no staging folder.
    let merged = snapshot(&out);
    fs::remove_file(shards.join("shard-1-of-2.json")).unwrap();
    refused(
        &["merge", out.to_str().unwrap(), shards.to_str().unwrap()],
        &["shard 1/2", "missing"],
    );
    assert_eq!(snapshot(&out), merged);
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());
    // OUT may not hold the shards (the swap would delete them).
    refused(
        &[
            "merge",
            dir.path().to_str().unwrap(),
            shards.to_str().unwrap(),
        ],
        &["holds the input"],
    );
}

#[test]
fn synth_hindcast_checks_out_first_and_replaces_the_file_whole() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("h.csv");
    fs::write(&out, "an older file\n").unwrap();
    ok(&[
        "synth-hindcast",
        "--out",
        out.to_str().unwrap(),
        "--years",
        "1",
    ]);
    let text = fs::read_to_string(&out).unwrap();
    assert!(
        text.contains("SYNTHETIC") && !text.contains("older"),
        "{text}"
    );
    assert_eq!(
        text.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 8760
    );
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());
    // A folder that does not exist, and a folder as --out: refused naming --out, before work.
    let missing = dir.path().join("nope").join("h.csv");
    refused(
        &["synth-hindcast", "--out", missing.to_str().unwrap()],
        &["nope/h.csv", "cannot be written"],
    );
    refused(
        &["synth-hindcast", "--out", dir.path().to_str().unwrap()],
        &["is a folder"],
    );
    assert_eq!(fs::read_to_string(&out).unwrap(), text);
    assert_eq!(hidden_leftovers(dir.path()), Vec::<String>::new());
}

/// The text entry points the fuzz targets call (tests/fuzz) are the file loaders' own: the same
/// result for an example file, and the same error (naming the file and the key) for a bad one.
#[test]
fn text_entry_points_are_the_file_loaders_own() {
    use wavepump::calibrate::campaign::{load_campaign, parse_campaign};
    use wavepump::config::case::{load_case, parse_case};
    use wavepump::study::config::{load_study, parse_study};
    let case = repo("studies/nrc-force-cosine.toml");
    let text = fs::read_to_string(&case).unwrap();
    assert_eq!(
        format!("{:?}", parse_case(&text, &case).unwrap()),
        format!("{:?}", load_case(&case).unwrap())
    );
    let study = repo("studies/lords-cove.toml");
    let text = fs::read_to_string(&study).unwrap();
    assert_eq!(
        format!("{:?}", parse_study(&text, &study).unwrap()),
        format!("{:?}", load_study(&study).unwrap())
    );

    let dir = tempfile::tempdir().unwrap();
    let camp = small_campaign(dir.path());
    let toml = camp.join("campaign.toml");
    let text = fs::read_to_string(&toml).unwrap();
    let (a, b) = (
        parse_campaign(&text, &toml, false).unwrap(),
        load_campaign(&toml, false).unwrap(),
    );
    assert_eq!((a.runs.len(), &a.params), (b.runs.len(), &b.params));
    assert!(!a.runs.is_empty());
    assert_eq!(
        a.runs.iter().map(|r| &r.time_s).collect::<Vec<_>>(),
        b.runs.iter().map(|r| &r.time_s).collect::<Vec<_>>()
    );

    // A bad value: the same error from text and from the file, naming both.
    let bad = text.replacen("period_s =", "period_s = -1.0 #", 1);
    fs::write(&toml, &bad).unwrap();
    let (e1, e2) = (
        parse_campaign(&bad, &toml, false).unwrap_err().to_string(),
        load_campaign(&toml, false).unwrap_err().to_string(),
    );
    assert_eq!(e1, e2);
    assert!(
        e1.contains("campaign.toml") && e1.contains("period_s"),
        "{e1}"
    );
}

// ---------------------------------------------------------------------------------------
// Found by the outside audit (issue 8, second pass): each was a panic, a hang or an exit 0
// with a non-finite or implausible answer. The messages name the file (or flag) and the key.

/// A study of the small study's settings on the sea-state file text `ss` (in `dir`).
fn study_on(dir: &Path, ss: &str) -> PathBuf {
    let base = small_study(dir, 1, false);
    put(dir, "ss.toml", ss);
    base
}

fn study_refused_in(dir: &Path, study: &Path, needles: &[&str]) -> String {
    let out = dir.join("out");
    let err = refused(
        &[
            "study",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        needles,
    );
    assert!(!out.exists());
    err
}

#[test]
fn a_measured_spectrum_beyond_any_sea_is_refused_at_its_file() {
    // A density of 1e200 m^2/Hz panicked in the IEC binning (capacity overflow).
    let dir = tempfile::tempdir().unwrap();
    put(
        dir.path(),
        "s.csv",
        "freq_hz,density_m2_hz\n0.05,0\n0.1,1e200\n0.15,0.6\n0.2,0.1\n0.3,0\n",
    );
    let csv_state = "name = \"m\"\n[[sea_state]]\nname = \"m\"\nhours_per_year = 8766\nspectrum = \"csv\"\nfile = \"s.csv\"\n";
    let study = study_on(dir.path(), csv_state);
    let err = study_refused_in(dir.path(), &study, &["ss.toml", "s.csv", "Hm0"]);
    assert!(err.contains("above 30 m"), "{err}");
    // A frequency of 1e308 Hz was reported as a `study.dt_s` problem.
    put(
        dir.path(),
        "s.csv",
        "freq_hz,density_m2_hz\n0.1,0.5\n0.2,0.6\n1e308,0.1\n",
    );
    study_refused_in(dir.path(), &study, &["s.csv", "freq_hz", "at most 10 Hz"]);

    // The same density in an NDBC record, and a record with no energy at all (Te = 0/0 was
    // written as NaN in records.csv): the first refused at its line, the second kept as a
    // calm (no period, no flow: a shortfall of its own duration, not time lent to the
    // record before it).
    let ndbc = fs::read_to_string(repo("sea-states/data/mhkit_ndbc_swden_2018-01.txt")).unwrap();
    let mut lines: Vec<String> = ndbc.lines().take(30).map(String::from).collect();
    let mut fields: Vec<String> = lines[2].split_whitespace().map(String::from).collect();
    fields[20] = "1e300".into();
    lines[2] = fields.join(" ");
    put(dir.path(), "x.txt", &(lines.join("\n") + "\n"));
    let records = "name = \"r\"\n[[records]]\nkind = \"ndbc\"\nfiles = [\"x.txt\"]\n";
    let study = study_on(dir.path(), records);
    study_refused_in(dir.path(), &study, &["x.txt:3", "Hm0"]);
    let calm: Vec<&str> = fields[..5]
        .iter()
        .map(String::as_str)
        .chain(std::iter::repeat_n("0.00", fields.len() - 5))
        .collect();
    lines[2] = calm.join(" ");
    put(dir.path(), "x.txt", &(lines.join("\n") + "\n"));
    let out = dir.path().join("rec");
    study_into(&study, &out);
    let rows = fs::read_to_string(out.join("records.csv")).unwrap();
    assert!(!rows.contains("NaN"), "{rows}");
    assert_eq!(rows.lines().count(), 1 + 29, "all 29 records kept: {rows}");
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let calm_row: Vec<&str> = rows.lines().nth(2).unwrap().split(',').collect();
    for name in ["hm0_m", "te_s", "tp_s", "energy_flux_w_m", "mean_power_w"] {
        let v: f64 = calm_row[col(name)].parse().unwrap();
        assert_eq!(v, 0.0, "{name} of the calm: {rows}");
    }
    let q: f64 = calm_row[col("mean_flow_m3_s")].parse().unwrap();
    assert!(q.abs() < 1e-12, "no waves, no flow: {q}");
    assert_eq!(calm_row[col("shortfall")], "1", "a shortfall: {rows}");
    let weight: f64 = calm_row[col("duration_weight_s")].parse().unwrap();
    assert!(weight > 0.0, "the calm keeps its own duration");
}

#[test]
fn hindcast_rows_outside_a_sea_state_are_refused_at_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let records = "name = \"r\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n";
    let study = study_on(dir.path(), records);
    let head = "time,hs_m,tp_s\n2030-01-01T00:00:00Z,1.0,7.0\n";
    for (row, needles) in [
        (
            "2030-01-01T01:00:00Z,1e200,7.0",
            ["h.csv:3", "hs_m", "at most 30"],
        ),
        (
            "2030-01-01T01:00:00Z,1.0,1e4",
            ["h.csv:3", "tp_s", "at most 100"],
        ),
        (
            "2030-01-01T01:00:00Z,1.0,0.01",
            ["h.csv:3", "tp_s", "Hs^2/16"],
        ),
    ] {
        put(dir.path(), "h.csv", &format!("{head}{row}\n"));
        study_refused_in(dir.path(), &study, &needles);
    }
    put(
        dir.path(),
        "h.csv",
        "time,hs_m,tp_s,hs_m\n2030-01-01T00:00:00Z,1.0,7.0,2.0\n",
    );
    study_refused_in(dir.path(), &study, &["h.csv", "hs_m", "twice"]);
}

#[test]
fn an_rao_table_beyond_any_body_is_refused() {
    // 1e300 N/m ran to exit 0 with peak rod forces of 9e299 N in the summary.
    let dir = tempfile::tempdir().unwrap();
    put(
        dir.path(),
        "rao.csv",
        "freq_hz,magnitude_n_m,phase_rad\n0.01,1e300,0\n2.0,1e300,0\n",
    );
    let text = fs::read_to_string(small_study(dir.path(), 1, false)).unwrap();
    let (head, rest) = text.split_once("[float]").unwrap();
    let (_, tail) = rest.split_once("[study]").unwrap();
    let study = put(
        dir.path(),
        "rao-study.toml",
        &format!("{head}[drive]\nkind = \"rao\"\nfile = \"rao.csv\"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]{tail}"),
    );
    study_refused_in(dir.path(), &study, &["rao.csv:2", "magnitude_n_m", "1e8"]);
}

#[test]
fn a_name_never_puts_the_default_output_outside_out() {
    // `name = "../../escape"` without --out wrote ../../escape beside the working folder.
    let dir = tempfile::tempdir().unwrap();
    let work = dir.path().join("a").join("b");
    fs::create_dir_all(&work).unwrap();
    let text = fs::read_to_string(small_study(&work, 1, false))
        .unwrap()
        .replace("name = \"lords-cove\"", "name = \"../../escape\"");
    let study = put(&work, "esc.toml", &text);
    let out = wavepump()
        .current_dir(&work)
        .args(["study", study.to_str().unwrap()])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("esc.toml") && err.contains("`name`"), "{err}");
    assert!(!dir.path().join("escape").exists() && !work.join("out").exists());
}

#[test]
fn run_csv_readings_beyond_the_physics_are_refused_at_their_line() {
    // A force of 1e300 N on one line ran to exit 0 with C_orifice NaN in calibration.md.
    let dir = tempfile::tempdir().unwrap();
    let out = &dir.path().join("o");
    let with = |col: usize, v: &str, extra: &[(&str, f64)]| {
        let mut lines: Vec<String> = sine_run(extra, None).lines().map(String::from).collect();
        let mut f: Vec<String> = lines[49].split(',').map(String::from).collect();
        f[col] = v.into();
        lines[49] = f.join(",");
        lines.join("\n") + "\n"
    };
    for (col, name, extra) in [
        (3, "force_n", vec![]),
        (2, "velocity_m_s", vec![]),
        (4, "p_supply_pa", vec![("p_supply_pa", 3000.0)]),
    ] {
        let camp = campaign(dir.path(), &with(col, "1e300", &extra), 3.0, 0.24);
        calibrate_refused(&camp, out, &[], &["r.csv", "line 50", name]);
    }
    // Comment lines count in the line numbers: a run CSV's position (data row 39 after three
    // comment lines is line 43), and a force series' time.
    let mut lines: Vec<String> = sine_run(&[], Some((40, 4.3e9)))
        .lines()
        .map(String::from)
        .collect();
    lines.splice(1..1, ["# a", "# b", "# c"].map(String::from));
    let camp = campaign(dir.path(), &(lines.join("\n") + "\n"), 3.0, 0.24);
    calibrate_refused(&camp, out, &[], &["r.csv", "line 43", "position_m"]);
    let series = "time_s,force_n\n# a comment\n# another\n0,0\n1,10\n0.5,10\n2,0\n";
    put(dir.path(), "f.csv", series);
    let case = force_series_case(dir.path(), "f.csv");
    refused(
        &[
            "simulate",
            case.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        &["f.csv", "line 6", "time_s"],
    );
}

#[test]
fn synthetic_campaign_and_hindcast_flags_outside_their_ranges_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let camp = dir.path().join("camp");
    let camp = camp.to_str().unwrap();
    // Each ran to exit 0 writing inf or NaN into the run CSVs (or runs of 0 samples).
    for (flag, value, needle) in [
        (
            "--effect",
            "coulomb_friction:force_n=1e308",
            "effects.coulomb_friction.force_n",
        ),
        (
            "--effect",
            "fluid_inertia:inlet_hose_length_m=1e308",
            "inlet_hose_length_m",
        ),
        (
            "--effect",
            "spring:stiffness_n_m=1e308",
            "spring:stiffness_n_m",
        ),
        ("--sample-rate-hz", "1e-300", "samples per cycle"),
    ] {
        refused(
            &["synth-campaign", "--out", camp, flag, value],
            &[flag, needle],
        );
    }
    assert!(!Path::new(camp).exists());
    let h = dir.path().join("h.csv");
    let h = h.to_str().unwrap();
    for (flag, value) in [
        ("--start-year", "99999999999"),
        ("--hs-median-m", "1e308"),
        ("--seasonal-amplitude", "NaN"),
        ("--sigma", "inf"),
        ("--persistence-h", "-1e9"),
    ] {
        let arg = format!("{flag}={value}");
        refused(
            &["synth-hindcast", "--out", h, "--years", "1", &arg],
            &[flag],
        );
    }
    refused(
        &["synth-hindcast", "--out", h, "--years", "0"],
        &["--years"],
    );
    assert!(!Path::new(h).exists());
}

#[test]
fn optimiser_settings_that_would_run_for_ever_are_refused_before_the_run() {
    // particles, swarm_iterations or check_realisation_factor of 1e9 ran past any timeout;
    // bounds of 1e308 m or a flow of 1e308 m^3/s were reported as "infeasible" after the run.
    let dir = tempfile::tempdir().unwrap();
    let text = optimise_example();
    let objective = "objective = \"minimise_swept_volume\"";
    let factor = |f: &str| format!("{objective}\ncheck_realisation_factor = {f}");
    let cases: Vec<(Vec<(&str, String)>, &str)> = vec![
        (
            vec![("particles = 8", "particles = 1000000000".into())],
            "optimise.solver.particles",
        ),
        (
            vec![(
                "swarm_iterations = 6",
                "swarm_iterations = 1000000000".into(),
            )],
            "optimise.solver.swarm_iterations",
        ),
        (
            vec![(
                "max_iterations = 15",
                "max_iterations = 1000000000000".into(),
            )],
            "optimise.solver.max_iterations",
        ),
        (
            vec![(objective, factor("1000000000"))],
            "optimise.check_realisation_factor",
        ),
        // Inside its range, but 38 x 8 x 100 x 6001 samples is above the study's limit.
        (
            vec![
                (objective, factor("100")),
                ("realisations = 2", "realisations = 8".into()),
            ],
            "sea states x realisations x factor",
        ),
        (
            vec![("max = 0.10", "max = 1e308".into())],
            "optimise.variables.piston_diameter_m.max",
        ),
        (
            vec![("q_min_m3_s = 0.0002", "q_min_m3_s = 1e308".into())],
            "optimise.constraints.flow.q_min_m3_s",
        ),
        (
            vec![("margin_pa = 2000.0", "margin_pa = 1e308".into())],
            "optimise.constraints.cavitation.margin_pa",
        ),
    ];
    for (edits, key) in cases {
        let mut edited = text.clone();
        for (from, to) in &edits {
            assert!(edited.contains(from), "{from}");
            edited = edited.replacen(from, to, 1);
        }
        let study = put(dir.path(), "opt.toml", &edited);
        let err = refused(
            &[
                "optimise",
                study.to_str().unwrap(),
                "--out",
                dir.path().join("o").to_str().unwrap(),
            ],
            &["opt.toml", key],
        );
        assert!(
            !err.contains("infeasible") && !err.contains("[sqp]"),
            "refused before the run: {err}"
        );
    }
}

#[test]
fn shard_counts_are_bounded_before_a_slot_per_shard_is_allocated() {
    let dir = tempfile::tempdir().unwrap();
    let study = small_study(dir.path(), 1, false);
    let shards = dir.path().join("shards");
    let s = shards.to_str().unwrap();
    refused(
        &[
            "study",
            study.to_str().unwrap(),
            "--shard",
            "0/1000000000000",
            "--out",
            s,
        ],
        &["--shard", "limit of 100000"],
    );
    ok(&[
        "study",
        study.to_str().unwrap(),
        "--shard",
        "0/2",
        "--out",
        s,
    ]);
    // A shard file saying it is one of 1e15 (a merge allocated a slot per shard).
    let f = shards.join("shard-0-of-2.json");
    let text = fs::read_to_string(&f).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["shards"] = serde_json::json!(1_000_000_000_000_000u64);
    fs::write(&f, serde_json::to_string(&v).unwrap()).unwrap();
    refused(
        &["merge", dir.path().join("m").to_str().unwrap(), s],
        &["shard-0-of-2.json", "limit of 100000"],
    );
}

#[test]
fn a_case_run_too_long_for_its_step_names_the_step() {
    let err = simulate_refused(
        &case_text("studies/nrc-force-cosine.toml").replace(
            "duration_s = 120.0",
            "duration_s = 120.0\n[solver]\ndt_s = 1e-9",
        ),
        "drive.duration_s",
    );
    assert!(err.contains("solver.dt_s"), "{err}");
}

/// A command running the release binary as a user whom permission bits stop: as root (for
/// whom they do not), through `setpriv` as `nobody`; otherwise as ourselves. Panics when root
/// cannot drop its privileges, so the test never passes without testing.
fn unprivileged_wavepump(probe: &Path) -> Command {
    use std::os::unix::fs::MetadataExt;
    let me = fs::metadata(probe).unwrap().uid();
    let mut cmd = if me == 0 {
        let mut c = Command::new("setpriv");
        c.args(["--reuid=65534", "--regid=65534", "--clear-groups"]);
        c.arg(env!("CARGO_BIN_EXE_wavepump"));
        c
    } else {
        wavepump()
    };
    cmd.stdin(Stdio::null());
    cmd
}

/// The locked `file` (mode 000) must be unreadable to the user of `unprivileged_wavepump`.
fn assert_unreadable(file: &Path, probe: &Path) {
    use std::os::unix::fs::MetadataExt;
    let readable = if fs::metadata(probe).unwrap().uid() == 0 {
        let out = Command::new("setpriv")
            .args(["--reuid=65534", "--regid=65534", "--clear-groups", "cat"])
            .arg(file)
            .output()
            .expect("setpriv runs (root must be able to drop its privileges for this test)");
        assert!(
            !String::from_utf8_lossy(&out.stderr).contains("setpriv"),
            "setpriv could not drop root's privileges: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.status.success()
    } else {
        fs::read(file).is_ok()
    };
    assert!(
        !readable,
        "{} is still readable: the test would test nothing",
        file.display()
    );
}

#[test]
fn unreadable_inputs_and_an_unwritable_out_are_refused_naming_them() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // World-writable, so the unprivileged user can reach the files and stage an `--out`.
    fs::set_permissions(dir, fs::Permissions::from_mode(0o777)).unwrap();
    let probe = put(dir, "probe", "");
    let case = put(dir, "case.toml", &case_text("studies/nrc-flow-h3-t5.toml"));
    let study = small_study(dir, 1, false);
    let camp = campaign(dir, &sine_run(&[], None), 3.0, 0.24);
    let out = dir.join("o");
    let (case_s, study_s, camp_s) = (
        case.to_str().unwrap(),
        study.to_str().unwrap(),
        camp.to_str().unwrap(),
    );
    let out_s = out.to_str().unwrap();
    let locked = dir.join("locked");
    fs::create_dir(&locked).unwrap();
    fs::set_permissions(&locked, fs::Permissions::from_mode(0o555)).unwrap();
    const DENIED: &str = "Permission denied";
    let refusals: [(&[&str], PathBuf, &str, &str); 6] = [
        (
            &["simulate", case_s, "--out", out_s],
            case.clone(),
            "case.toml",
            DENIED,
        ),
        (
            &["study", study_s, "--out", out_s],
            study.clone(),
            "study-1.toml",
            DENIED,
        ),
        (
            &["study", study_s, "--out", out_s],
            dir.join("ss.toml"),
            "ss.toml",
            DENIED,
        ),
        (
            &["calibrate", camp_s, "--out", out_s],
            camp.clone(),
            "camp.toml",
            DENIED,
        ),
        (
            &["calibrate", camp_s, "--out", out_s],
            dir.join("runs/r.csv"),
            "r.csv",
            DENIED,
        ),
        (
            &["simulate", case_s, "--out", locked.to_str().unwrap()],
            locked.clone(),
            "locked",
            "read-only",
        ),
    ];
    for (args, target, needle, reason) in refusals {
        let mode = fs::metadata(&target).unwrap().permissions().mode();
        if target.is_file() {
            fs::set_permissions(&target, fs::Permissions::from_mode(0o000)).unwrap();
            assert_unreadable(&target, &probe);
        }
        let run = unprivileged_wavepump(&probe).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            err.contains(needle) && err.contains(reason),
            "{args:?} names {needle} ({reason}): {err}"
        );
        fs::set_permissions(&target, fs::Permissions::from_mode(mode)).unwrap();
        assert!(!out.exists(), "{args:?} left {out_s}");
    }
}

// ---- Issue 18, part 4: bounded reading (regular files only, per-file and per-line caps)
// and the thread pool (audit class R, tests/fuzz/audit/cases_merge.py).

/// A force-series case reading `csv` (a path written into the case as it is).
fn force_series_case(dir: &Path, csv: &str) -> PathBuf {
    let text = case_text("studies/nrc-force-cosine.toml").replace(
        "kind = \"force_cosine\"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0",
        &format!("kind = \"force_series\"\ncsv = {csv:?}"),
    );
    put(dir, "series.toml", &text)
}

/// A study of `small_study` on the RAO table `file` (a path written as it is).
fn rao_study(dir: &Path, file: &str) -> PathBuf {
    let text = fs::read_to_string(small_study(dir, 1, false)).unwrap();
    let (head, rest) = text.split_once("[float]").unwrap();
    let (_, tail) = rest.split_once("[study]").unwrap();
    put(
        dir,
        "rao-study.toml",
        &format!("{head}[drive]\nkind = \"rao\"\nfile = {file:?}\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n\n[study]{tail}"),
    )
}

#[cfg(target_os = "linux")]
fn mkfifo(path: &Path) {
    use std::os::unix::ffi::OsStrExt;
    let c = std::ffi::CString::new(path.as_os_str().as_bytes()).unwrap();
    // SAFETY: a valid NUL-terminated path; mkfifo only creates the node.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0, "mkfifo");
}

#[cfg(target_os = "linux")]
#[test]
fn inputs_that_are_not_regular_files_are_refused_naming_them() {
    // A FIFO as the study file blocked for ever; `force_series = "/dev/zero"` and an RAO
    // table at /dev/zero read without end and aborted; a directory gave an I/O error.
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("fifo.toml");
    mkfifo(&fifo);
    let o = dir.path().join("o");
    let o = o.to_str().unwrap();
    refused(
        &["study", fifo.to_str().unwrap(), "--out", o],
        &["fifo.toml", "not a regular file", "FIFO"],
    );
    refused(
        &["simulate", fifo.to_str().unwrap(), "--out", o],
        &["fifo.toml", "not a regular file"],
    );
    let case = force_series_case(dir.path(), "/dev/zero");
    refused(
        &["simulate", case.to_str().unwrap(), "--out", o],
        &[
            "series.toml",
            "drive.csv",
            "/dev/zero",
            "not a regular file",
            "device",
        ],
    );
    let study = rao_study(dir.path(), "/dev/zero");
    study_refused_in(
        dir.path(),
        &study,
        &[
            "rao-study.toml",
            "drive.file",
            "/dev/zero",
            "not a regular file",
        ],
    );
    fs::create_dir(dir.path().join("table.csv")).unwrap();
    let study = rao_study(dir.path(), "table.csv");
    study_refused_in(
        dir.path(),
        &study,
        &["drive.file", "table.csv", "not a regular file", "directory"],
    );
    let ss = fs::read_to_string(small_study(dir.path(), 2, false)).unwrap();
    let on_fifo = put(
        dir.path(),
        "on-fifo.toml",
        &ss.replace("\"ss.toml\"", "\"fifo.toml\""),
    );
    study_refused_in(
        dir.path(),
        &on_fifo,
        &["study.sea_states", "fifo.toml", "not a regular file"],
    );
}

#[test]
fn a_long_line_or_an_oversized_input_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    // One 2 MiB field in a hindcast CSV (a number: 1.000...0) was read whole, and a 1 GB
    // one cost 3.8 GB; now the line is refused at once, naming the file and the line.
    let records = "name = \"r\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n";
    let study = study_on(dir.path(), records);
    let long = format!("1.{}", "0".repeat(2 << 20));
    put(
        dir.path(),
        "h.csv",
        &format!("time,hs_m,tp_s\n2030-01-01T00:00:00Z,1.0,7.0\n2030-01-01T01:00:00Z,{long},7.0\n"),
    );
    study_refused_in(
        dir.path(),
        &study,
        &["h.csv", "line 3", "longer than 1048576 bytes"],
    );
    // The same in a force series (streamed by the CSV reader).
    put(
        dir.path(),
        "f.csv",
        &format!("time_s,force_n\n0,{long}\n1,0\n"),
    );
    let case = force_series_case(dir.path(), "f.csv");
    let o = dir.path().join("o");
    refused(
        &[
            "simulate",
            case.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ],
        &["f.csv", "line 2", "longer than 1048576 bytes"],
    );
    // Sizes come from the metadata, before a byte is read: sparse files of 17 MiB (a study)
    // and 1.5 GiB (a force series) cost nothing here and are refused naming the limit.
    let big = dir.path().join("big.toml");
    fs::File::create(&big).unwrap().set_len(17 << 20).unwrap();
    refused(
        &["study", big.to_str().unwrap(), "--out", o.to_str().unwrap()],
        &[
            "big.toml",
            "17825792 bytes",
            "above the limit of 16777216 bytes",
        ],
    );
    let huge = dir.path().join("huge.csv");
    fs::File::create(&huge).unwrap().set_len(3 << 29).unwrap();
    let case = force_series_case(dir.path(), "huge.csv");
    refused(
        &[
            "simulate",
            case.to_str().unwrap(),
            "--out",
            o.to_str().unwrap(),
        ],
        &["huge.csv", "above the limit of 1073741824 bytes"],
    );
}

/// Runs `args` in `dir` with `RAYON_NUM_THREADS=threads`, its address space capped at 3 GiB
/// (as a batch scheduler's memory cap would).
#[cfg(target_os = "linux")]
fn with_threads(args: &[&str], threads: &str) -> Output {
    use std::os::unix::process::CommandExt;
    let mut cmd = wavepump();
    cmd.args(args).env("RAYON_NUM_THREADS", threads);
    // SAFETY: setrlimit is async-signal-safe; nothing else runs between fork and exec.
    unsafe {
        cmd.pre_exec(|| {
            let cap = libc::rlimit {
                rlim_cur: 3 << 30,
                rlim_max: 3 << 30,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &cap) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.output().expect("runs the binary")
}

#[cfg(target_os = "linux")]
#[test]
fn the_thread_pool_is_capped_with_a_notice_and_a_bad_count_refused() {
    // RAYON_NUM_THREADS=100000 started thousands of threads, and under a memory cap panicked
    // ("global thread pool has not been initialized").
    let dir = tempfile::tempdir().unwrap();
    let study = small_study(dir.path(), 3, false);
    let out = dir.path().join("o");
    let args = [
        "study",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ];
    let run = with_threads(&args, "100000");
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "{err}");
    let cap = wavepump::threads::max_threads();
    assert!(
        err.contains("RAYON_NUM_THREADS 100000 is above the cap")
            && err.contains(&format!("using {cap}")),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["timing"]["threads"], cap, "{summary}");
    let run = with_threads(&args, "many");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("RAYON_NUM_THREADS=`many`"), "{err}");
}

//! Table mode of a record study (`[study] evaluation = "table"`, docs/study.md): on a small
//! parametric record (300 hourly JONSWAP records, 120 s realisations) the table reproduces
//! the exact simulation within its own certifying check (p95 flow error <= 1 %, availability
//! within 0.5 points); the table's API gives the same rows again and follows another design
//! on the same grid and streams; a target too tight to reach is flagged (and `wavepump study`
//! exits 2 with its outputs written); exact mode has no `table_check`; bad keys are refused
//! by name.

mod common;

use common::{ndbc_study_with, study_table, STUDY_FLOAT, STUDY_PUMP};
use std::path::{Path, PathBuf};
use wavepump::study::record_study::run_record_study;
use wavepump::study::table::RecordTable;

/// 300 hourly records from 2030-01-01: Hs from 0.4 to 2.6 m and Tp from 4.5 to 10 s along
/// two incommensurate slow cycles (a deterministic stand-in for a storm sequence), JONSWAP
/// with the DNV gamma.
fn hindcast_csv() -> String {
    let mut s = String::from("time,hs_m,tp_s\n");
    for i in 0..300 {
        let (d, h) = (1 + i / 24, i % 24);
        let a = (i as f64 / 37.0).sin();
        let b = (i as f64 / 23.0 + 1.0).cos();
        let hs = 1.5 + 1.1 * a;
        let tp = 7.25 + 1.75 * b + 0.5 * a;
        s.push_str(&format!("2030-01-{d:02}T{h:02}:00:00Z,{hs:.3},{tp:.3}\n"));
    }
    s
}

/// A record study over [`hindcast_csv`] in a temporary folder: the example pump and float,
/// `realisations` x 120 s, a 1 m^3 tank, no plots; `extra` appended to `[study]` and the
/// file's end.
fn study_with(study_extra: &str, tail: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("h.csv"), hindcast_csv()).unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n",
    )
    .unwrap();
    let text = format!(
        "name = \"tab\"\n{STUDY_PUMP}{STUDY_FLOAT}{}{study_extra}\n[tank]\nvolume_m3 = 1.0\n[outputs]\nplots = false\n{tail}",
        study_table(1, 120.0, 11, 0.0002)
    );
    let p = dir.path().join("study.toml");
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

fn load(p: &Path) -> wavepump::study::Study {
    wavepump::study::load_study(p).unwrap()
}

#[test]
fn table_reproduces_the_exact_simulation_within_its_check() {
    let (_d, p) = study_with("evaluation = \"table\"", "");
    let st = load(&p);
    let r = run_record_study(&st, false).unwrap();
    let c = r
        .summary
        .table_check
        .as_ref()
        .expect("table mode has a check");
    assert!(c.passed, "{c:#?}");
    // At least 200 records (all but the calms, of which there are none) are checked.
    assert_eq!(c.records_checked.min(300), c.records_checked);
    assert!(c.records_checked >= 200, "{}", c.records_checked);
    assert!(c.flow_error.p95 <= 0.01, "{:?}", c.flow_error);
    assert!(c.flow_error.p50 <= c.flow_error.p95 && c.flow_error.p95 <= c.flow_error.max);
    let da = (c.availability.table - c.availability.exact).abs();
    assert!(da <= 0.005, "{:?}", c.availability);
    assert!(c.flow_standard_error.reached <= c.flow_standard_error.target);
    // Every output of a record study exists in table mode: one row per record.
    assert_eq!(r.rows.len(), 300);
    assert_eq!(c.records_interpolated + c.records_simulated_exactly, 300);
    // The table rows are the records' own sea states: Hm0 from the CSV (to 3 decimals).
    let hs0 = hindcast_csv()
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse::<f64>()
        .unwrap();
    assert!(
        (r.rows[0].hm0_m - hs0).abs() < 2e-3 * hs0,
        "{} {hs0}",
        r.rows[0].hm0_m
    );
}

#[test]
fn the_table_api_gives_the_same_rows_and_follows_another_design() {
    let (_d, p) = study_with("evaluation = \"table\"", "");
    let st = load(&p);
    let (table, run) = RecordTable::build(&st).unwrap();
    // The same design on the fixed grid and streams: the same rows, bit for bit.
    let again = table.evaluate(&st, &st.pump, &st.drive).unwrap();
    assert_eq!(again, run.rows);
    // A larger orifice loses less head: more flow at every record, on the same grid.
    let mut params = st.pump.params.clone();
    params.orifice_diameter_m *= 1.25;
    let p0 = &st.pump;
    let other = wavepump::pump::Pump::new(params, p0.fluid.clone(), p0.heads, p0.effects);
    let checked = table.check(&st, &other, &st.drive).unwrap();
    let (q0, q1): (f64, f64) = (
        run.rows.iter().map(|r| r.mean_flow_m3_s).sum(),
        checked.rows.iter().map(|r| r.mean_flow_m3_s).sum(),
    );
    assert!(q1 > q0, "{q1} vs {q0}");
    // The check of the other design on the same streams still holds the table's error.
    assert!(
        checked.check.flow_error.p95 <= 0.02,
        "{:?}",
        checked.check.flow_error
    );
    assert_eq!(checked.check.nodes, run.check.nodes);
}

#[test]
fn a_target_too_tight_to_reach_is_flagged_and_exits_2() {
    let tail = "[table]\nflow_error_p95 = 0.0001\nmax_refinements = 1\nmax_realisations = 8\n";
    let (d, p) = study_with("evaluation = \"table\"", tail);
    let out = d.path().join("out");
    let res = std::process::Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args(["study", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(2));
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(err.contains("warning: table check NOT passed"), "{err}");
    assert!(err.contains("table.flow_error_p95"), "{err}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let c = &summary["table_check"];
    assert_eq!(c["passed"], serde_json::Value::Bool(false));
    assert!(c["flow_error"]["p95"].as_f64().unwrap() > 0.0001);
    for key in [
        "records_checked",
        "flow_error",
        "availability",
        "tank_volume_m3",
    ] {
        assert!(!c[key].is_null(), "{key}");
    }
    for k in ["table", "exact"] {
        assert!(c["availability"][k].is_f64());
        assert!(c["tank_volume_m3"][k]["p100"].is_f64());
    }
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.contains("Table check not passed"));
    assert!(out.join("records.csv").exists());
}

#[test]
fn exact_mode_has_no_table_check() {
    let (d, p) = study_with("", "");
    let out = d.path().join("out");
    let res = std::process::Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args(["study", p.to_str().unwrap(), "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        res.status.success(),
        "{}",
        String::from_utf8_lossy(&res.stderr)
    );
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(!text.contains("table_check"));
}

/// The error of loading the study with `study_extra` and `tail`.
fn refusal(study_extra: &str, tail: &str) -> String {
    let (_d, p) = study_with(study_extra, tail);
    match wavepump::study::load_study(&p) {
        Ok(_) => panic!("accepted: {study_extra} {tail}"),
        Err(e) => format!("{e:#}"),
    }
}

#[test]
fn bad_table_keys_are_refused_by_name() {
    let t = "evaluation = \"table\"";
    for (tail, key) in [
        ("[table]\nflow_error_p95 = 0.0\n", "table.flow_error_p95"),
        (
            "[table]\nflow_standard_error = 2.0\n",
            "table.flow_standard_error",
        ),
        ("[table]\ncheck_share = 0.001\n", "table.check_share"),
        ("[table]\ncheck_min = 10\n", "table.check_min"),
        ("[table]\nmin_realisations = 1\n", "table.min_realisations"),
        (
            "[table]\nmin_realisations = 16\nmax_realisations = 8\n",
            "table.max_realisations",
        ),
        ("[table]\nmax_nodes = 2\n", "table.max_nodes"),
        (
            "[table]\ninitial_knots = [1, 6, 3]\n",
            "table.initial_knots[0]",
        ),
        ("[table]\nflow_floor_m3_s = -1.0\n", "table.flow_floor_m3_s"),
        ("[table]\nmax_refinements = 99\n", "table.max_refinements"),
        ("[table]\nrefine = 3\n", "refine"),
        ("[table]\nshape = \"gamma\"\n", "gamma"),
        (
            "[table]\ncheck_min_realisations = 1\n",
            "table.check_min_realisations",
        ),
        (
            "[table]\nmin_realisations = 4\ncheck_min_realisations = 5\n",
            "table.check_min_realisations",
        ),
        (
            "[table]\navailability_standard_error = 0.0\n",
            "table.availability_standard_error",
        ),
        // cost21's name for check_min_realisations (the table_check field of that name is
        // the streams the check used): refused as unknown.
        ("[table]\ncheck_realisations = 2\n", "check_realisations"),
    ] {
        let e = refusal(t, tail);
        assert!(e.contains(key), "{tail}: {e}");
    }
    let e = refusal("evaluation = \"tabel\"", "");
    assert!(e.contains("tabel") && e.contains("evaluation"), "{e}");
}

#[test]
fn table_mode_needs_records_and_is_not_sharded() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        "name = \"s\"\n[[sea_state]]\nname = \"a\"\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 7.0\nhours_per_year = 8766.0\n",
    )
    .unwrap();
    let text = format!(
        "name = \"sc\"\n{STUDY_PUMP}{STUDY_FLOAT}{}evaluation = \"table\"\n",
        study_table(1, 60.0, 1, 0.0002)
    );
    let p = dir.path().join("study.toml");
    std::fs::write(&p, text).unwrap();
    let e = format!("{:#}", wavepump::study::load_study(&p).err().unwrap());
    assert!(
        e.contains("study.evaluation") && e.contains("record"),
        "{e}"
    );

    let (d, p) = study_with("evaluation = \"table\"", "");
    let res = std::process::Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args(["study", p.to_str().unwrap(), "--shard", "0/2", "--out"])
        .arg(d.path().join("shards"))
        .output()
        .unwrap();
    assert_eq!(res.status.code(), Some(2));
    let err = String::from_utf8_lossy(&res.stderr);
    assert!(
        err.contains("--shard") && err.contains("study.evaluation"),
        "{err}"
    );
}

/// On measured spectra the check is honest about its Monte Carlo noise: the paired
/// differences of the same streams do not cancel (a measured spectrum is not the node's),
/// so `flow_error_noise` is well above zero; a check that does not pass on the pilot
/// streams is judged on all the table's streams; and the table's month-mean flow matches an
/// exact-mode run on independent streams within the check's p95 (plus the exact run's own
/// Monte Carlo error).
#[test]
fn on_measured_spectra_the_check_reports_its_noise_and_the_table_holds() {
    let (_d, p) = ndbc_study_with(3, "evaluation = \"table\"", "");
    let st = load(&p);
    let r = run_record_study(&st, false).unwrap();
    let c = r.summary.table_check.as_ref().unwrap();
    assert_eq!(
        c.records_checked, 72,
        "every record of a short record is checked"
    );
    let pilot = st.table.min_realisations;
    let last = c.rounds.last().unwrap().flow_error_p95;
    if c.check_realisations > pilot {
        // Judged on K streams: only after the pilot check failed, every corner of a checked
        // record realised on them, and K enough for the noise's p95 to fall to half the
        // target (unless K is at the cap).
        assert!(last > c.flow_error_p95_target, "{c:#?}");
        assert!(c.check_realisations <= c.node_realisations.max, "{c:#?}");
        let goal = 0.5 * c.flow_error_p95_target;
        assert!(
            c.flow_error_noise.p95 <= 1.05 * goal
                || c.check_realisations == st.table.max_realisations,
            "{c:#?}"
        );
    } else {
        assert_eq!(c.check_realisations, pilot, "{c:#?}");
    }
    // Measured spectra: the noise of the paired difference is resolved but not zero.
    assert!(c.flow_error_noise.p50 > 1e-4, "{:?}", c.flow_error_noise);
    assert!(c.flow_error_noise.p50 <= c.flow_error_noise.p95);
    assert!(c.flow_error_noise.p95 <= c.flow_error_noise.max);
    // The simulations count the check as run.
    let exact_check = c.records_checked as u64 * u64::from(c.check_realisations);
    assert!(c.simulations.check >= exact_check, "{:?}", c.simulations);
    // Exact mode on 8 independent realisations per record (other streams: the record
    // streams, not the table's).
    let (_d2, p2) = ndbc_study_with(3, "", "");
    let text = std::fs::read_to_string(&p2)
        .unwrap()
        .replace("realisations = 1\n", "realisations = 8\n");
    std::fs::write(&p2, text).unwrap();
    let ex = run_record_study(&load(&p2), false).unwrap();
    let mean = |rows: &[wavepump::study::records::RecordRow]| {
        rows.iter().map(|r| r.mean_flow_m3_s).sum::<f64>() / rows.len() as f64
    };
    let (qt, qe) = (mean(&r.rows), mean(&ex.rows));
    // The exact month mean's own Monte Carlo error: per-realisation flows of a 120 s
    // realisation spread by about 6 % (measured: the nodes' flow_sd), over 72 x 8
    // realisations: 0.25 %; three of them allowed.
    let rel = (qt - qe).abs() / qe;
    assert!(
        rel <= c.flow_error.p95 + 0.0075,
        "{qt} vs {qe}: {rel} ({:?})",
        c.flow_error
    );
}

/// On parametric records (the node family's own JONSWAP spectra) the same streams give
/// nearly the same waves at a record and its corners (their Hm0 and Te differ across the
/// cell), so the check's noise largely cancels: a check that passes on the pilot streams has
/// resolved its noise (the p95 standard error below the target), and is judged there.
#[test]
fn on_parametric_records_the_check_noise_cancels() {
    let (_d, p) = study_with("evaluation = \"table\"", "");
    let st = load(&p);
    let r = run_record_study(&st, false).unwrap();
    let c = r.summary.table_check.as_ref().unwrap();
    assert!(c.passed, "{c:#?}");
    assert_eq!(c.check_realisations, st.table.min_realisations);
    assert!(
        c.flow_error_noise.p95 < c.flow_error_p95_target,
        "{:?}",
        c.flow_error_noise
    );
}

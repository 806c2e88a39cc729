//! Record sources and record studies: gzipped and realtime NDBC files read the same records
//! as the plain swden month, missing values are counted, windows and months filter, the shore
//! tank equals closed forms, and a record's result depends on its time stamp only (not the
//! thread count or the window).

mod common;

use common::{study_table, STUDY_FLOAT, STUDY_PUMP};
use std::path::{Path, PathBuf};
use wavepump::sea::records::RecordSea;
use wavepump::sea::SeaStateSet;
use wavepump::study::continuity::{sequent_peak, tank, tank_run, volume_for_share};
use wavepump::study::record_study::{record_set, run_record_study};

const MONTH: &str = "../../../sea-states/data/mhkit_ndbc_swden_2018-01.txt";

fn set(toml_body: &str) -> SeaStateSet {
    SeaStateSet::from_toml_str(
        &format!("name = \"t\"\n{toml_body}"),
        Path::new("tests/data/ndbc/virtual.toml"),
    )
    .unwrap()
}

fn ndbc(files: &str, extra: &str) -> SeaStateSet {
    set(&format!(
        "[[records]]\nkind = \"ndbc\"\nfiles = [{files}]\n{extra}"
    ))
}

#[test]
fn gzipped_month_gives_identical_records() {
    let plain = ndbc(&format!("\"{MONTH}\""), "").records.unwrap();
    let gz = ndbc("\"mhkit_ndbc_swden_2018-01.txt.gz\"", "")
        .records
        .unwrap();
    assert_eq!(plain.records.len(), 743);
    assert_eq!(plain.records.len(), gz.records.len());
    for (a, b) in plain.records.iter().zip(&gz.records) {
        assert_eq!(
            (a.time_s, a.line, &a.sea, a.weight_s),
            (b.time_s, b.line, &b.sea, b.weight_s)
        );
    }
    assert_eq!(plain.skipped, gz.skipped);
    // One gap in the month (a missing hour in the buoy's file) is reported.
    assert_eq!(plain.gaps.len(), 1);
}

#[test]
fn realtime_data_spec_reads_the_same_spectra_in_time_order() {
    let month = ndbc(&format!("\"{MONTH}\""), "").records.unwrap();
    let rt = ndbc("\"ndbc_2018-01_first6.data_spec\"", "")
        .records
        .unwrap();
    assert_eq!(rt.records.len(), 6);
    for (a, b) in month.records.iter().zip(&rt.records) {
        assert_eq!(a.time_s, b.time_s);
        match (&a.sea, &b.sea) {
            (RecordSea::Measured(x), RecordSea::Measured(y)) => assert_eq!(x, y),
            _ => panic!("measured spectra expected"),
        }
    }
    assert!(rt.records.windows(2).all(|w| w[0].time_s < w[1].time_s));
}

#[test]
fn missing_values_are_skipped_counted_and_bridged_by_the_weight() {
    let r = ndbc("\"ndbc_missing.txt\"", "").records.unwrap();
    assert_eq!(r.records.len(), 4);
    assert_eq!(r.skipped.len(), 1);
    assert_eq!(r.skipped[0].time_utc, "2018-01-01T02:40:00Z");
    assert!(
        r.skipped[0].reason.contains(".0325"),
        "{}",
        r.skipped[0].reason
    );
    let w: Vec<f64> = r.records.iter().map(|x| x.weight_s).collect();
    assert_eq!(w, vec![3600.0, 7200.0, 3600.0, 3600.0]);
    let capped = ndbc("\"ndbc_missing.txt\"", "max_weight_s = 5000")
        .records
        .unwrap();
    assert_eq!(capped.records[1].weight_s, 5000.0);
}

#[test]
fn window_and_months_filter() {
    let r = ndbc(
        &format!("\"{MONTH}\""),
        "start = \"2018-01-02T00:00Z\"\nend = \"2018-01-03T00:00:00Z\"",
    )
    .records
    .unwrap();
    assert_eq!(r.records.len(), 24);
    let e = SeaStateSet::from_toml_str(
        &format!(
            "name = \"t\"\n[[records]]\nkind = \"ndbc\"\nfiles = [\"{MONTH}\"]\nmonths = [2]\n"
        ),
        Path::new("tests/data/ndbc/virtual.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("no records used"), "{e}");
    let e = SeaStateSet::from_toml_str(
        &format!(
            "name = \"t\"\n[[records]]\nkind = \"ndbc\"\nfiles = [\"{MONTH}\"]\nmonths = [13]\n"
        ),
        Path::new("tests/data/ndbc/virtual.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("records[0].months"), "{e}");
}

#[test]
fn hindcast_csv_skips_empty_cells_and_names_bad_ones() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("h.csv");
    std::fs::write(
        &csv,
        "# SYNTHETIC\ntime,hs_m,tp_s,gamma\n2030-01-01T00:00Z,1.0,7.0,\n2030-01-01T01:00Z,,7.0,\n2030-01-01T02:00Z,1.2,8.0,2.0\n",
    )
    .unwrap();
    let toml = dir.path().join("s.toml");
    let s = SeaStateSet::from_toml_str(
        "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n",
        &toml,
    )
    .unwrap();
    let r = s.records.unwrap();
    assert_eq!((r.records.len(), r.skipped.len()), (2, 1));
    assert!(r.skipped[0].reason.contains("hs_m"));
    assert_eq!(
        r.records[1].sea,
        RecordSea::Jonswap {
            hs_m: 1.2,
            tp_s: 8.0,
            gamma: Some(2.0)
        }
    );
    std::fs::write(&csv, "time,hs_m,tp_s\n2030-01-01T00:00Z,-1,7.0\n").unwrap();
    let e = SeaStateSet::from_toml_str(
        "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n",
        &toml,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("h.csv:2") && e.contains("hs_m"), "{e}");
}

#[test]
fn tank_constant_inflow_and_demand() {
    // q < d: a full tank of V lasts V / (d - q), then the demand is not met.
    let (q, d, v) = (0.1, 0.3, 360.0);
    let n = 10;
    let flow = vec![q; n];
    let w = vec![3600.0; n];
    let (met, _) = tank_run(&flow, &w, d, v);
    let want = (v / (d - q)) / (n as f64 * 3600.0);
    assert!((met - want).abs() < 1e-12, "{met} {want}");
    assert!((sequent_peak(&flow, &w, d) - (d - q) * 36_000.0).abs() < 1e-9);
    // q >= d: always met, no storage needed.
    let (s, _) = tank(&vec![0.3; n], &w, 0.2, 0.0);
    assert_eq!((s.demand_met_share, s.volume_needed_m3.p100), (1.0, 0.0));
}

#[test]
fn tank_square_wave_with_a_known_deficit() {
    // Alternating hours of 0.5 and 0.1 against a demand of 0.3: each low hour has a deficit
    // D = 0.2 x 3600 = 720 m^3, each high hour a surplus of 720 m^3 (refills).
    let n = 20;
    let flow: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 0.5 } else { 0.1 }).collect();
    let w = vec![3600.0; n];
    let d = 0.3;
    assert!((sequent_peak(&flow, &w, d) - 720.0).abs() < 1e-9);
    let v = 360.0;
    let (met, _) = tank_run(&flow, &w, d, v);
    let want = (10.0 * 3600.0 + 10.0 * v / 0.2) / (n as f64 * 3600.0);
    assert!((met - want).abs() < 1e-12, "{met} {want}");
    // 95 %: met share 0.5 + 0.5 V/720 = 0.95 -> V = 648 m^3.
    let v95 = volume_for_share(&flow, &w, d, 0.95);
    assert!((v95 - 648.0).abs() < 1e-6, "{v95}");
}

/// The record study of these tests: the example pump on the Lord's Cove float, 2 x 120 s per
/// record, a 1 m^3 tank, no plots.
fn study_text() -> String {
    format!(
        "name = \"rec\"\n{STUDY_PUMP}{STUDY_FLOAT}{}[tank]\nvolume_m3 = 1.0\n[outputs]\nplots = false\n",
        study_table(2, 120.0, 7, 0.00021)
    )
}

fn study_with(window: &str) -> (tempfile::TempDir, PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let month = std::fs::canonicalize("sea-states/data/mhkit_ndbc_swden_2018-01.txt").unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        format!(
            "name = \"m\"\n[[records]]\nkind = \"ndbc\"\nfiles = [{:?}]\n{window}\n",
            month.display().to_string()
        ),
    )
    .unwrap();
    let p = dir.path().join("study.toml");
    std::fs::write(&p, study_text()).unwrap();
    (dir, p)
}

#[test]
fn record_results_depend_on_the_time_stamp_only() {
    let (_a, pa) = study_with("start = \"2018-01-01T00:00Z\"\nend = \"2018-01-01T12:00Z\"");
    let (_b, pb) = study_with("start = \"2018-01-01T06:00Z\"\nend = \"2018-01-01T18:00Z\"");
    let sa = wavepump::study::load_study(&pa).unwrap();
    let sb = wavepump::study::load_study(&pb).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let ra = one.install(|| run_record_study(&sa, false)).unwrap();
    let rb = run_record_study(&sb, false).unwrap();
    let common: Vec<_> = ra
        .rows
        .iter()
        .filter(|r| rb.rows.iter().any(|x| x.time_s == r.time_s))
        .collect();
    assert_eq!(common.len(), 6);
    for r in common {
        let other = rb.rows.iter().find(|x| x.time_s == r.time_s).unwrap();
        assert_eq!(r.mean_flow_m3_s, other.mean_flow_m3_s);
        assert_eq!(r.peak_rod_force_n, other.peak_rod_force_n);
    }
    assert_eq!(record_set(&sa).unwrap().records.len(), 12);
}

#[test]
fn record_study_writes_its_outputs_and_summary() {
    let (dir, p) = study_with("end = \"2018-01-02T00:00Z\"");
    let st = wavepump::study::load_study(&p).unwrap();
    let r = run_record_study(&st, false).unwrap();
    let out = dir.path().join("out");
    wavepump::study::record_study::write_record_study(&st, &r, &out).unwrap();
    let csv = std::fs::read_to_string(out.join("records.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for c in [
        "time_utc",
        "hm0_m",
        "te_s",
        "tp_s",
        "energy_flux_w_m",
        "duration_weight_s",
        "mean_flow_m3_s",
        "mean_power_w",
        "capture_width_m",
        "shortfall",
    ] {
        assert!(header.split(',').any(|h| h == c), "{c} missing in {header}");
    }
    assert_eq!(csv.lines().count(), 1 + 24);
    let s: wavepump::study::record_study::RecordSummary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!((s.records_used, s.records_skipped), (24, 0));
    // Availability by hand from the rows (duration-weighted).
    let ok: f64 = r
        .rows
        .iter()
        .filter(|x| !x.shortfall)
        .map(|x| x.duration_weight_s)
        .sum();
    let all: f64 = r.rows.iter().map(|x| x.duration_weight_s).sum();
    assert_eq!(s.availability, ok / all);
    assert!(s.tank.volume_needed_m3.p95 <= s.tank.volume_needed_m3.p99);
    assert!(s.tank.volume_needed_m3.p99 <= s.tank.volume_needed_m3.p100);
    for f in [
        "iec_capture_width_mean.csv",
        "iec_capture_width_std.csv",
        "iec_capture_width_count.csv",
        "iec_wave_energy_flux_mean.csv",
        "iec_power_matrix.csv",
        "flow_duration.csv",
        "shortfall_episodes.csv",
        "monthly.csv",
    ] {
        assert!(out.join(f).is_file(), "{f}");
    }
}

#[test]
fn a_record_file_is_refused_by_the_scatter_excitation_with_a_reason() {
    let s = ndbc("\"ndbc_missing.txt\"", "");
    let settings = wavepump::study::ExcitationSettings {
        realisations: 1,
        duration_s: 100.0,
        dt_s: 0.05,
        seed: 1,
        ramp_s: 0.0,
        random_amplitude: false,
    };
    let e = wavepump::study::build_excitation(
        &s,
        &|_| realfft::num_complex::Complex::new(1.0, 0.0),
        &settings,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("[[records]]"), "{e}");
}

#[test]
fn bem_drive_refuses_a_record_outside_its_frequency_range() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("h.csv"),
        "# SYNTHETIC\ntime,hs_m,tp_s\n2030-01-01T00:00Z,1.0,8.0\n2030-01-01T01:00Z,1.0,40.0\n",
    )
    .unwrap();
    std::fs::write(
        dir.path().join("sea.toml"),
        "name = \"h\"\n[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n",
    )
    .unwrap();
    // The Lord's Cove float's BEM run spans 0.2 to 12 rad/s; a 40 s swell peaks at 0.157 rad/s.
    let bem = std::fs::canonicalize("studies/data/bem/lords-cove-float.nc").unwrap();
    let study = study_text().replace(
        "[float]\nradius_m = 0.30\ndraft_m = 0.50\n",
        &format!(
            "[drive]\nkind = \"bem\"\nfile = {:?}\ndof = \"Heave\"\nradiation = \"constant\"\n",
            bem.display().to_string()
        ),
    );
    assert!(study.contains("kind = \"bem\""));
    let p = dir.path().join("study.toml");
    std::fs::write(&p, study).unwrap();
    let st = wavepump::study::load_study(&p).unwrap();
    let e = run_record_study(&st, false).unwrap_err().to_string();
    assert!(
        e.contains("drive.file")
            && e.contains("h.csv:4")
            && e.contains("outside the frequency range"),
        "{e}"
    );
}

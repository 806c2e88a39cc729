//! The wave-record readers of `[[records]] kind = "ww3" | "era5" | "ndbc_nc" | "swan" |
//! "cdip"` on fixtures in the layouts those tools write (tests/data/records/, made by
//! make_fixtures.py there): every record's Hm0, Te and Tp equal, to 1e-6 relative, what
//! wavespectra 4.9.0 reads and MHKiT 1.1.2 computes from the same file (golden.json, written
//! by the same script); missing values skip and list the record, gaps are reported, and bad
//! files and keys are refused by name.

mod common;

use common::repo;
use std::path::{Path, PathBuf};
use wavepump::sea::records::{RecordSea, RecordSet};
use wavepump::sea::{SeaStateSet, SpectralMetrics};

fn fixture(name: &str) -> PathBuf {
    repo(&format!("tests/data/records/{name}"))
}

/// The sea-state file of one `[[records]]` table in a fresh folder.
fn load_in(dir: &Path, table: &str) -> Result<RecordSet, String> {
    let p = dir.join("sea.toml");
    std::fs::write(&p, format!("name = \"t\"\n[[records]]\n{table}\n")).unwrap();
    SeaStateSet::load(&p)
        .map(|s| s.records.unwrap())
        .map_err(|e| e.to_string())
}

fn load(kind: &str, file: &Path, extra: &str) -> Result<RecordSet, String> {
    let dir = tempfile::tempdir().unwrap();
    load_in(
        dir.path(),
        &format!(
            "kind = \"{kind}\"\nfiles = [{:?}]\n{extra}",
            file.display().to_string()
        ),
    )
}

#[derive(serde::Deserialize)]
struct Golden {
    time_utc: String,
    hm0_m: f64,
    te_s: Option<f64>,
    tp_s: Option<f64>,
}

fn golden(key: &str) -> Vec<Golden> {
    let text = std::fs::read_to_string(fixture("golden.json")).unwrap();
    let mut all: std::collections::BTreeMap<String, serde_json::Value> =
        serde_json::from_str(&text).unwrap();
    serde_json::from_value(all.remove(key).unwrap_or_else(|| panic!("{key}"))).unwrap()
}

fn close(a: f64, b: f64, what: &str) {
    assert!(
        (a - b).abs() <= 1e-6 * b.abs(),
        "{what}: {a} vs {b} ({:.2e} relative)",
        (a - b).abs() / b.abs()
    );
}

/// Each record of `set` against the golden values of `key`, in time order.
fn matches_golden(set: &RecordSet, key: &str) {
    let g = golden(key);
    assert_eq!(set.records.len(), g.len(), "{key}: record count");
    for (r, g) in set.records.iter().zip(&g) {
        let t: jiff::Timestamp = g.time_utc.parse().unwrap();
        assert_eq!(r.time_s, t.as_second(), "{key} {}", g.time_utc);
        let RecordSea::Measured(s) = &r.sea else {
            panic!("a measured record")
        };
        let m = SpectralMetrics::of(s);
        let what = format!("{key} {}", g.time_utc);
        if g.hm0_m == 0.0 {
            assert_eq!(m.hm0_m, 0.0, "{what}: a calm");
            continue;
        }
        close(m.hm0_m, g.hm0_m, &format!("{what} Hm0"));
        close(m.te_s, g.te_s.unwrap(), &format!("{what} Te"));
        close(m.tp_s, g.tp_s.unwrap(), &format!("{what} Tp"));
    }
}

#[test]
fn ww3_stations_by_index_and_name_match_wavespectra_and_mhkit() {
    let f = fixture("ww3_2stations.nc");
    let s0 = load("ww3", &f, "station = 0").unwrap();
    matches_golden(&s0, "ww3_station_0");
    assert_eq!(s0.selected[0].selected, "station 0 `ARGO-A`");
    // The 3-hour hole between 02:00 and 05:00 is a gap.
    assert_eq!(s0.gaps.len(), 1);
    assert_eq!(s0.gaps[0].hours, 3.0);
    let s1 = load("ww3", &f, "station = \"NOMAD-B\"").unwrap();
    matches_golden(&s1, "ww3_station_1");
    // Its fill value at 05:00 skips that record, listed with the reason.
    assert_eq!(s1.skipped.len(), 1);
    assert_eq!(s1.skipped[0].time_utc, "2018-01-01T05:00:00Z");
    assert!(s1.skipped[0].reason.contains("missing"), "{:?}", s1.skipped);
    // Without a station, or with one that is not there, the file is refused by name.
    for (extra, needle) in [
        ("", "give `station`"),
        ("station = 2", "station 2"),
        ("station = \"BUOY\"", "BUOY"),
    ] {
        let e = load("ww3", &f, extra).unwrap_err();
        assert!(e.contains("ww3_2stations.nc") && e.contains(needle), "{e}");
    }
}

#[test]
fn era5_nearest_grid_point_on_ecmwfs_grid_matches_wavespectra_and_mhkit() {
    let f = fixture("era5_d2fd.nc");
    // 47.1 N, 53.2 W is nearest the grid point 47.0 N, 307.0 E (longitudes modulo 360).
    let s = load("era5", &f, "latitude = 47.1\nlongitude = -53.2").unwrap();
    matches_golden(&s, "era5_47.0_307.0");
    assert!(
        s.selected[0].selected.contains("latitude 47 longitude 307"),
        "{:?}",
        s.selected
    );
    let e = load("era5", &f, "").unwrap_err();
    assert!(e.contains("era5_d2fd.nc") && e.contains("latitude"), "{e}");
    let e = load("era5", &f, "latitude = 95.0\nlongitude = 0.0").unwrap_err();
    assert!(e.contains("records[0].latitude"), "{e}");
}

#[test]
fn ndbc_netcdf_archive_matches_mhkit_with_its_fill_value_and_missing_hour() {
    let s = load("ndbc_nc", &fixture("ndbc_46022w9999.nc"), "").unwrap();
    matches_golden(&s, "ndbc_nc");
    assert_eq!(s.skipped.len(), 1);
    assert_eq!(s.skipped[0].time_utc, "2018-01-01T02:40:00Z");
    // The skipped 02:40 and the absent 04:40 are bridged by the weights (median spacing 2 h:
    // no gap), as for NDBC text.
    assert!(s.gaps.is_empty(), "{:?}", s.gaps);
    let w: Vec<f64> = s.records.iter().map(|r| r.weight_s).collect();
    assert_eq!(w, [3600.0, 7200.0, 7200.0, 3600.0, 7200.0]);
    // The NetCDF archive gives the same spectra as the month's text file for the same hours.
    let text = load(
        "ndbc",
        &repo("sea-states/data/mhkit_ndbc_swden_2018-01.txt"),
        "end = \"2018-01-01T02:00Z\"",
    )
    .unwrap();
    for (a, b) in text.records.iter().zip(&s.records) {
        assert_eq!(a.time_s, b.time_s);
        let (RecordSea::Measured(x), RecordSea::Measured(y)) = (&a.sea, &b.sea) else {
            panic!()
        };
        let (mx, my) = (SpectralMetrics::of(x), SpectralMetrics::of(y));
        // float32 storage of two-decimal densities: within 1e-6.
        close(my.hm0_m, mx.hm0_m, "Hm0 of text and NetCDF");
        close(my.te_s, mx.te_s, "Te of text and NetCDF");
    }
}

#[test]
fn swan_locations_nodata_and_zero_match_wavespectra_and_mhkit() {
    let f = fixture("swan_2loc.spec");
    let s0 = load("swan", &f, "station = 0").unwrap();
    matches_golden(&s0, "swan_location_0");
    // ZERO is a calm record, used (as an all-zero NDBC record).
    assert_eq!(s0.skipped.len(), 0);
    let s1 = load("swan", &f, "station = \"P2\"").unwrap();
    matches_golden(&s1, "swan_location_1");
    assert_eq!(s1.skipped.len(), 1);
    assert!(s1.skipped[0].reason.contains("NODATA"), "{:?}", s1.skipped);
    let e = load("swan", &f, "").unwrap_err();
    assert!(e.contains("swan_2loc.spec") && e.contains("station"), "{e}");
}

#[test]
fn cdip_bandwidths_fill_values_and_flags_match_mhkit() {
    let s = load("cdip", &fixture("cdip_166p1.nc"), "").unwrap();
    matches_golden(&s, "cdip");
    let reasons: Vec<&str> = s.skipped.iter().map(|k| k.reason.as_str()).collect();
    assert_eq!(s.skipped.len(), 2, "{reasons:?}");
    assert!(
        reasons.iter().any(|r| r.contains("waveFlagPrimary 4")),
        "{reasons:?}"
    );
    assert!(reasons.iter().any(|r| r.contains("missing")), "{reasons:?}");
}

#[test]
fn bad_record_files_and_keys_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    // A truncated NetCDF file.
    let bytes = std::fs::read(fixture("ww3_2stations.nc")).unwrap();
    let cut = dir.path().join("cut.nc");
    std::fs::write(&cut, &bytes[..bytes.len() / 3]).unwrap();
    let e = load("ww3", &cut, "station = 0").unwrap_err();
    assert!(e.contains("cut.nc"), "{e}");
    // A CDIP file read as WW3: the variable it lacks is named.
    let e = load("ww3", &fixture("cdip_166p1.nc"), "station = 0").unwrap_err();
    assert!(e.contains("cdip_166p1.nc") && e.contains("efth"), "{e}");
    // A key the kind does not read.
    let e = load("ndbc_nc", &fixture("ndbc_46022w9999.nc"), "station = 0").unwrap_err();
    assert!(
        e.contains("records[0].station") && e.contains("ndbc_nc"),
        "{e}"
    );
    // A SWAN row with a value short, and an energy-density file, by file and line.
    let text = std::fs::read_to_string(fixture("swan_2loc.spec")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let first_factor = lines.iter().position(|l| l == "FACTOR").unwrap();
    lines[first_factor + 3] = lines[first_factor + 3][6..].to_string();
    let short = dir.path().join("short.spec");
    std::fs::write(&short, lines.join("\n")).unwrap();
    let e = load("swan", &short, "station = 0").unwrap_err();
    assert!(
        e.contains(&format!("short.spec:{}", first_factor + 4)) && e.contains("23 values"),
        "{e}"
    );
    let endens = dir.path().join("endens.spec");
    std::fs::write(&endens, text.replace("VaDens ", "EnDens ")).unwrap();
    let e = load("swan", &endens, "station = 0").unwrap_err();
    assert!(e.contains("endens.spec") && e.contains("VaDens"), "{e}");
}

//! Issue 18's record items (audit class W, tests/fuzz/AUDIT.md) and issue 22's hindcast
//! column map: record times outside 1900-01-01 to 9998-12-31 are refused (a u32 of minutes
//! since 1900 made the years 1000 and 9166 one random stream), every value of a record file
//! is held to its documented range, an all-zero NDBC record is refused as a scatter sea
//! state, and a hindcast CSV with its own headers, offsets, CF times or Te without Tp reads.

mod common;

use common::temp_file;
use wavepump::sea::records::RecordSea;
use wavepump::sea::{SeaStateSet, Spectrum};

/// The sea-state file `body` (with its data files) in a fresh folder: the set, or the error
/// text.
fn load(body: &str, files: &[(&str, &str)]) -> Result<SeaStateSet, String> {
    let dir = tempfile::tempdir().unwrap();
    for (name, text) in files {
        temp_file(&dir, name, text);
    }
    let p = temp_file(&dir, "sea.toml", &format!("name = \"t\"\n{body}"));
    SeaStateSet::load(&p).map_err(|e| e.to_string())
}

fn hindcast(text: &str, columns: &str) -> Result<SeaStateSet, String> {
    load(
        &format!("[[records]]\nkind = \"csv\"\nfiles = [\"h.csv\"]\n{columns}"),
        &[("h.csv", text)],
    )
}

fn ndbc(text: &str) -> Result<SeaStateSet, String> {
    load(
        "[[records]]\nkind = \"ndbc\"\nfiles = [\"x.txt\"]\n",
        &[("x.txt", text)],
    )
}

#[test]
fn record_times_outside_1900_to_9998_are_refused_naming_file_and_line() {
    // W01, W02: before, the year 1000 ran, on the stream of 9166-02-06.
    for t in ["1000-01-01T00:00:00Z", "1899-12-31T23:00:00Z"] {
        let e = hindcast(
            &format!("time,hs_m,tp_s\n2018-01-01T00:00Z,1,7\n{t},1.0,7.0\n"),
            "",
        )
        .unwrap_err();
        assert!(e.contains("h.csv:3") && e.contains("1900-01-01"), "{e}");
    }
    // W03: an NDBC row.
    let e = ndbc("#YY  MM DD hh mm .0500 .1000 .2000\n1000 01 01 00 40 0.1 0.9 0.2\n").unwrap_err();
    assert!(e.contains("x.txt:2") && e.contains("1900-01-01"), "{e}");
    // The bounds themselves are records.
    let s = hindcast(
        "time,hs_m,tp_s\n1900-01-01T00:00Z,1,7\n9998-12-31T23:59Z,1,7\n",
        "",
    )
    .unwrap();
    let r = s.records.unwrap();
    assert_eq!(r.records[0].time_s, -2_208_988_800);
    assert_eq!(r.records[1].time_s, 253_370_764_740);
}

#[test]
fn record_values_outside_their_documented_ranges_are_refused() {
    // W04: the peak at 0.005 Hz is a Tp of 200 s (Te 71 s passed the old check).
    let e =
        ndbc("#YY  MM DD hh mm .0050 .1000 .2000\n2018 01 01 00 40 1.0 0.99 0.99\n").unwrap_err();
    assert!(e.contains("x.txt:2") && e.contains("Tp"), "{e}");
    // W05: a density of 5e4 m^2/Hz on narrow bins (Hm0 12.6 m passed the old check).
    let e =
        ndbc("#YY  MM DD hh mm .1000 .1001 .1002 .2000\n2018 01 01 00 40 0.0 50000.0 0.0 0.1\n")
            .unwrap_err();
    assert!(e.contains("x.txt:2") && e.contains("density"), "{e}");
    // The same limits on the spectrum type itself.
    let ok = Spectrum::measured(vec![0.1, 0.1001], vec![1e4, 0.0], None);
    assert!(ok.is_ok(), "{ok:?}");
    assert!(Spectrum::measured(vec![0.1, 0.1001], vec![1.0001e4, 0.0], None).is_err());
    // Hindcast gamma, Te and Hm0 by their column names.
    for (row, col) in [
        ("2018-01-01T00:00Z,1.0,7.0,11", "gamma"),
        ("2018-01-01T00:00Z,31,7.0,3", "hs_m"),
        ("2018-01-01T00:00Z,1.0,101,3", "tp_s"),
    ] {
        let e = hindcast(&format!("time,hs_m,tp_s,gamma\n{row}\n"), "").unwrap_err();
        assert!(e.contains("h.csv:2") && e.contains(col), "{col}: {e}");
    }
}

#[test]
fn an_all_zero_record_is_refused_as_a_scatter_sea_state() {
    // W06: before, it ran with Tp 50 s (1 / the lowest frequency).
    let zero = "#YY  MM DD hh mm .0200 .0500 .1000\n2018 01 01 00 40 0.0 0.0 0.0\n";
    let e = load(
        "[[sea_state]]\nname = \"calm\"\nhours_per_year = 8766\nspectrum = \"ndbc\"\nfile = \"x.txt\"\nrecord = 0\n",
        &[("x.txt", zero)],
    )
    .unwrap_err();
    assert!(
        e.contains("sea.toml") && e.contains("record") && e.contains("no energy"),
        "{e}"
    );
    // W07: a spectrum CSV of zeros, the same.
    let e = load(
        "[[sea_state]]\nname = \"calm\"\nhours_per_year = 8766\nspectrum = \"csv\"\nfile = \"z.csv\"\n",
        &[("z.csv", "freq_hz,density_m2_hz\n0.05,0\n0.1,0\n0.2,0\n")],
    )
    .unwrap_err();
    assert!(e.contains("z.csv") && e.contains("no energy"), "{e}");
    // In a record study the calm is a record (docs/limits.md).
    let s = ndbc(zero).unwrap();
    assert_eq!(s.records.unwrap().records.len(), 1);
}

const MAPPED: &str = "\
# a hindcast with its own names, extra columns and local time stamps
datetime,lat,lon,Hsig,Tm-10,gam,dir
2018-01-01T01:00+01:00,47.1,-53.2,1.5,7.2,2.0,270
2018-01-01T01:00Z,47.1,-53.2,2.0,8.0,,280
2018-01-01T02:00Z,47.1,-53.2,,8.0,,280
";

#[test]
fn a_column_map_reads_its_own_headers_offsets_and_te_without_tp() {
    let cols =
        "[records.columns]\ntime = \"datetime\"\nhm0 = \"Hsig\"\nte = \"Tm-10\"\ngamma = \"gam\"\n";
    let set = hindcast(MAPPED, cols).unwrap().records.unwrap();
    // The +01:00 row is 00:00 UTC; the empty Hsig row is skipped and listed.
    assert_eq!(set.records.len(), 2);
    assert_eq!(set.records[0].time_s, 1_514_764_800);
    assert_eq!(set.skipped.len(), 1);
    assert!(set.skipped[0].reason.contains("Hsig"), "{:?}", set.skipped);
    let grid = wavepump::sea::sea_state::default_grid_hz();
    for (r, (hs, te, gamma)) in set
        .records
        .iter()
        .zip([(1.5, 7.2, Some(2.0)), (2.0, 8.0, None)])
    {
        let RecordSea::Jonswap {
            hs_m,
            tp_s,
            gamma: g,
        } = r.sea
        else {
            panic!("a JONSWAP record")
        };
        assert_eq!((hs_m, g), (hs, gamma));
        // The record's own spectrum has the given Te (the metrics' m-1/m0).
        let s = Spectrum::jonswap(hs_m, tp_s, g, false, &grid, None).unwrap();
        let te_of = wavepump::sea::metrics::te_s(&s.spectrum);
        assert!((te_of - te).abs() < 1e-9 * te, "{te_of} vs {te}");
        assert_eq!(r.te_given_s, Some(te));
    }
    // Without the map, the extra columns are refused by name, as before.
    let e = hindcast(MAPPED, "").unwrap_err();
    assert!(
        e.contains("datetime") && e.contains("[records.columns]"),
        "{e}"
    );
    // A mapped header that the file lacks is named.
    let e = hindcast(MAPPED, &cols.replace("Tm-10", "Te")).unwrap_err();
    assert!(e.contains("h.csv:1") && e.contains("`Te`"), "{e}");
}

#[test]
fn cf_hours_since_an_epoch_read_a_numeric_time_column() {
    let text = "t_h,hs,tp\n1034376,1.0,7.0\n1034377,1.1,7.5\n";
    let cols = "[records.columns]\ntime = \"t_h\"\nhm0 = \"hs\"\ntp = \"tp\"\ntime_units = \"hours since 1900-01-01 00:00:00.0\"\n";
    let set = hindcast(text, cols).unwrap().records.unwrap();
    assert_eq!(set.records[0].time_s, 1_514_764_800);
    assert_eq!(set.records[1].time_s, 1_514_768_400);
    let e = hindcast(text, &cols.replace("hours since", "moons since")).unwrap_err();
    assert!(e.contains("time_units") && e.contains("moons"), "{e}");
}

/// Te/Tp of a JONSWAP against the closed form of its Pierson-Moskowitz limit and the value
/// IEC TS 62600-101 cites for gamma 3.3.
#[test]
fn the_te_tp_relation_matches_its_closed_form_and_the_iec_figure() {
    let grid = wavepump::sea::sea_state::default_grid_hz();
    // gamma = 1: Te/Tp = Gamma(5/4) / 1.25^(1/4) = 0.857 205 (continuous axis).
    let pm = 0.906_402_477_055_477 / 1.25f64.powf(0.25);
    let (tp, _) = wavepump::sea::spectrum::jonswap_tp_for_te(1.0, 8.0, Some(1.0), &grid).unwrap();
    assert!((8.0 / tp - pm).abs() < 2e-3, "{} vs {pm}", 8.0 / tp);
    let (tp, _) = wavepump::sea::spectrum::jonswap_tp_for_te(1.0, 8.0, Some(3.3), &grid).unwrap();
    assert!((8.0 / tp - 0.90).abs() < 0.01, "{}", 8.0 / tp);
    // No JONSWAP on the grid has Te 99.9 s with Tp at most 100 s.
    assert!(wavepump::sea::spectrum::jonswap_tp_for_te(1.0, 99.9, None, &grid).is_err());
}

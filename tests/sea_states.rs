//! Sea-state TOML files: the shipped files and the validation errors.

use std::path::{Path, PathBuf};

use wavepump::sea::sea_state::{
    default_grid_hz, OccurrenceKind, RecordRef, SeaStateSet, SpectrumSpec,
};
use wavepump::Error;

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

#[test]
fn lords_cove_loads_and_sums() {
    let set = SeaStateSet::load(repo("sea-states/lords-cove.toml")).unwrap();
    assert_eq!(set.occurrence_kind, OccurrenceKind::HoursPerYear);
    let n = set.sea_states.len();
    assert!((20..=40).contains(&n), "{n} cells");
    assert!((set.occurrence_total_given - 8766.0).abs() < 50.0);
    let p: f64 = set.sea_states.iter().map(|s| s.probability).sum();
    let h: f64 = set.sea_states.iter().map(|s| s.hours_per_year).sum();
    assert!((p - 1.0).abs() < 1e-12 && (h - 8766.0).abs() < 1e-9);
    let mean_hs: f64 = set
        .sea_states
        .iter()
        .map(|s| match s.spectrum {
            SpectrumSpec::Jonswap { hs_m, .. } => hs_m * s.probability,
            _ => panic!("jonswap expected"),
        })
        .sum();
    assert!((1.5..=2.0).contains(&mean_hs), "mean Hs {mean_hs}");
    let grid = default_grid_hz();
    for s in &set.sea_states {
        let r = s.spectrum(&grid).unwrap();
        assert!(r.gamma_defaulted);
        let SpectrumSpec::Jonswap { hs_m, .. } = s.spectrum else {
            unreachable!()
        };
        assert!((r.spectrum.metrics().hm0_m / hs_m - 1.0).abs() < 1e-12);
    }
}

#[test]
fn ndbc_file_loads_records() {
    let set = SeaStateSet::load(repo("sea-states/ndbc-jan-2018.toml")).unwrap();
    assert_eq!(set.occurrence_kind, OccurrenceKind::Probability);
    assert_eq!(set.sea_states.len(), 4);
    let SpectrumSpec::Ndbc {
        spectrum,
        timestamp,
        ..
    } = &set.sea_states[0].spectrum
    else {
        panic!()
    };
    assert_eq!(timestamp, "2018-01-01 00:40");
    assert!((spectrum.metrics().hm0_m / 0.939574 - 1.0).abs() < 1e-6);
    let SpectrumSpec::Ndbc {
        record, timestamp, ..
    } = &set.sea_states[3].spectrum
    else {
        panic!()
    };
    assert_eq!(record, &RecordRef::Index(638));
    assert_eq!(timestamp, "2018-01-27 15:40");
    assert!((set.sea_states[2].hours_per_year - 8766.0 / 4.0).abs() < 1e-9);
}

/// Load `text` as if it were `dir/test.toml`, returning the error message.
fn err_of(dir: &Path, text: &str) -> String {
    let f = dir.join("test.toml");
    std::fs::write(&f, text).unwrap();
    match SeaStateSet::load(&f) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(e) => {
            let msg = e.to_string();
            if let Error::Invalid { path: file, .. } = &e {
                assert_eq!(file, &f);
            }
            assert!(msg.contains("test.toml"), "{msg}");
            msg
        }
    }
}

const HEAD: &str = "name = \"t\"\n";

fn jonswap(name: &str, occ: &str, extra: &str) -> String {
    format!("\n[[sea_state]]\nname = \"{name}\"\n{occ}\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 8.0\n{extra}\n")
}

#[test]
fn validation_errors() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ok = format!("{HEAD}{}", jonswap("a", "hours_per_year = 1", ""));
    std::fs::write(d.join("ok.toml"), &ok).unwrap();
    assert!(SeaStateSet::load(d.join("ok.toml")).is_ok());

    let m = err_of(
        d,
        &format!("{HEAD}{}", jonswap("a", "hours_per_year = -1", "")),
    );
    assert!(
        m.contains("(a).hours_per_year") && m.contains("non-negative"),
        "{m}"
    );
    let m = err_of(
        d,
        &format!(
            "{HEAD}{}{}",
            jonswap("a", "hours_per_year = 0", ""),
            jonswap("b", "hours_per_year = 0", "")
        ),
    );
    assert!(m.contains("sum to zero"), "{m}");
    let m = err_of(
        d,
        &format!(
            "{HEAD}{}{}",
            jonswap("a", "hours_per_year = 1", ""),
            jonswap("b", "probability = 0.5", "")
        ),
    );
    assert!(m.contains("sea_state[1] (b)") && m.contains("mixed"), "{m}");
    let m = err_of(
        d,
        &format!("{HEAD}{}", jonswap("a", "probability = 1", "gamma = 12.0")),
    );
    assert!(m.contains("(a).gamma") && m.contains("[1, 10]"), "{m}");
    let m = err_of(
        d,
        &format!("{HEAD}\n[[sea_state]]\nname = \"z\"\nprobability = 1\nspectrum = \"pierson_moskowitz\"\nhs_m = 0.0\ntp_s = 8.0\n"),
    );
    assert!(m.contains("(z).hs_m") && m.contains("positive"), "{m}");
    let m = err_of(
        d,
        &format!("{HEAD}\n[[sea_state]]\nname = \"z\"\nprobability = 1\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = -8.0\n"),
    );
    assert!(m.contains("(z).tp_s"), "{m}");
    // unknown key (serde deny_unknown_fields)
    let m = err_of(
        d,
        &format!("{HEAD}{}", jonswap("a", "probability = 1", "hs = 2")),
    );
    assert!(m.contains("unknown field") && m.contains("hs"), "{m}");
    // key of another spectrum kind
    let m = err_of(
        d,
        &format!(
            "{HEAD}{}",
            jonswap("a", "probability = 1", "file = \"x.csv\"")
        ),
    );
    assert!(m.contains("(a).file") && m.contains("not a key"), "{m}");
    // missing file names the file and the sea state
    let m = err_of(
        d,
        &format!("{HEAD}\n[[sea_state]]\nname = \"meas\"\nprobability = 1\nspectrum = \"csv\"\nfile = \"nope.csv\"\n"),
    );
    assert!(
        m.contains("(meas).file") && m.contains("nope.csv") && m.contains("not found"),
        "{m}"
    );
    // missing NDBC record
    std::fs::copy(
        repo("sea-states/data/mhkit_ndbc_swden_2018-01.txt"),
        d.join("n.txt"),
    )
    .unwrap();
    let m = err_of(
        d,
        &format!("{HEAD}\n[[sea_state]]\nname = \"meas\"\nprobability = 1\nspectrum = \"ndbc\"\nfile = \"n.txt\"\nrecord = \"2017-01-01 00:40\"\n"),
    );
    assert!(
        m.contains("(meas).record") && m.contains("not found"),
        "{m}"
    );
    // both occurrence kinds in one table
    let m = err_of(
        d,
        &format!(
            "{HEAD}{}",
            jonswap("a", "probability = 1\nhours_per_year = 2", "")
        ),
    );
    assert!(m.contains("not both"), "{m}");
}

#[test]
fn csv_sea_state_and_skipped_ndbc_record() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(
        d.join("s.csv"),
        "freq_hz,density_m2_hz\n0.05,0.0\n0.1,1.0\n0.15,0.5\n0.2,0.0\n",
    )
    .unwrap();
    std::fs::write(
        d.join("n.txt"),
        "#YY  MM DD hh mm  .0200  .0325\n2018 01 01 00 40 0.1 999.00\n2018 01 01 01 40 0.1 0.2\n",
    )
    .unwrap();
    let text = format!(
        "{HEAD}\n[[sea_state]]\nname = \"c\"\nhours_per_year = 3\nspectrum = \"csv\"\nfile = \"s.csv\"\n\
         \n[[sea_state]]\nname = \"n\"\nhours_per_year = 1\nspectrum = \"ndbc\"\nfile = \"n.txt\"\nrecord = 1\n"
    );
    std::fs::write(d.join("ok.toml"), &text).unwrap();
    let set = SeaStateSet::load(d.join("ok.toml")).unwrap();
    assert!((set.sea_states[0].probability - 0.75).abs() < 1e-15);
    assert!((set.sea_states[1].hours_per_year - 8766.0 / 4.0).abs() < 1e-9);
    let r = set.sea_states[0].spectrum(&[]).unwrap();
    assert_eq!(r.spectrum.len(), 4);
    // record 0 was skipped: the error says so and why
    let m = err_of(
        d,
        &format!("{HEAD}\n[[sea_state]]\nname = \"n\"\nhours_per_year = 1\nspectrum = \"ndbc\"\nfile = \"n.txt\"\nrecord = 0\n"),
    );
    assert!(m.contains("skipped") && m.contains("missing value"), "{m}");
}

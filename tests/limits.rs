//! Every number of an input file is finite and inside its documented range: this test reads
//! the table "Every number of an input file" of `docs/limits.md` and, for every row, writes the
//! row's example file with a value below the range, at an excluded bound, above the range,
//! NaN and +-infinity, and checks that each is refused with an error naming the key (integer
//! keys: below and above only). A row the code does not enforce fails here.

mod common;

use common::repo;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// One row of the table.
#[derive(Debug, Clone)]
struct Row {
    files: Vec<String>,
    key: String,
    lo: f64,
    hi: f64,
    lo_open: bool,
    integer: bool,
}

/// The rows of the table `## Every number of an input file` of docs/limits.md.
fn rows() -> Vec<Row> {
    let text = std::fs::read_to_string(repo("docs/limits.md")).unwrap();
    let start = text
        .find("## Every number of an input file")
        .expect("the table's heading in docs/limits.md");
    let section = &text[start..];
    let end = section[3..].find("\n## ").map_or(section.len(), |i| i + 3);
    let mut out = Vec::new();
    for line in section[..end].lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        // | file | key | range | unit | also |
        if cells.len() < 6 || !cells[2].starts_with('`') {
            continue;
        }
        let range = cells[3];
        let lo_open = range.starts_with('(');
        assert!(
            (lo_open || range.starts_with('['))
                && (range.ends_with(']') || range.ends_with("inf)")),
            "range `{range}` of {}: write (a, b], [a, b] or (a, inf)",
            cells[2]
        );
        let (lo, hi) = range[1..range.len() - 1]
            .split_once(',')
            .unwrap_or_else(|| panic!("range `{range}`"));
        out.push(Row {
            files: cells[1].split(',').map(|f| f.trim().to_string()).collect(),
            key: cells[2].trim_matches('`').to_string(),
            lo: lo.trim().parse().unwrap(),
            hi: hi.trim().parse().unwrap(),
            lo_open,
            integer: cells[4] == "integer",
        });
    }
    assert!(out.len() > 80, "only {} rows read", out.len());
    out
}

const EFFECTS: &str = "
[effects.fluid_inertia]
inlet_hose_length_m = 2.0
outlet_hose_length_m = 3.0

[effects.cavitation]
release_pressure_pa = 2500.0
void_persistence = 0.5

[effects.coulomb_friction]
force_n = 20.0
stribeck_force_n = 10.0
stribeck_velocity_m_s = 0.05
regularisation_velocity_m_s = 0.01

[effects.valve_cracking]
cracking_pressure_pa = 1000.0
";

const SEA: &str = "name = \"two\"
[[sea_state]]
name = \"a\"
hours_per_year = 5000
spectrum = \"jonswap\"
hs_m = 1.0
tp_s = 7.0
gamma = 3.3

[[sea_state]]
name = \"b\"
hours_per_year = 3000
spectrum = \"jonswap\"
hs_m = 1.5
tp_s = 8.0
";

/// The study of the tests: the Lord's Cove study on two sea states (file `sea.toml`) with a
/// tank and IEC bins.
fn study_text() -> String {
    std::fs::read_to_string(repo("studies/lords-cove.toml"))
        .unwrap()
        .replace("\"../sea-states/lords-cove.toml\"", "\"sea.toml\"")
        .replace("duration_s = 1200.0", "duration_s = 300.0")
        + "\n[tank]\nvolume_m3 = 5.0\ndemand_m3_s = 0.0002\n\n[iec]\nhm0_bin_m = 0.5\nte_bin_s = 1.0\n"
}

/// `study` with its `[float]` replaced by `drive` (a `[drive]` table's body).
fn with_drive(study: &str, drive: &str) -> String {
    let (head, rest) = study.split_once("[float]").unwrap();
    let (_, tail) = rest.split_once("[study]").unwrap();
    format!("{head}[drive]\n{drive}\n\n[study]{tail}")
}

/// The example file of a row's `file` entry, written into `dir`; returns its path.
fn example(kind: &str, dir: &Path) -> PathBuf {
    let put = |name: &str, text: &str| common::temp_file_in(dir, name, text);
    let case = || std::fs::read_to_string(repo("studies/nrc-flow-h3-t5.toml")).unwrap() + EFFECTS;
    match kind {
        "case" => put("case.toml", &case()),
        "case:film" => put(
            "case.toml",
            &case()
                .replace(
                    "viscous_damping_n_s_m = 1600.0",
                    "sliding_area_m2 = 0.02\nradial_clearance_m = 1e-5",
                )
                .replace("[fluid]", "[fluid]\ndynamic_viscosity_pa_s = 0.8"),
        ),
        "case:rings" | "case:clearance" => {
            let name = format!("studies/nrc-flow-h3-t5-{}.toml", &kind[5..]);
            put("case.toml", &std::fs::read_to_string(repo(&name)).unwrap())
        }
        "case:force_cosine" => put(
            "case.toml",
            &(std::fs::read_to_string(repo("studies/nrc-force-cosine.toml")).unwrap()
                + "\n[solver]\ndt_s = 0.001\ninitial_position_m = 0.0\ninitial_velocity_m_s = 0.0\n"),
        ),
        "study" | "study:direct" | "study:rao" | "study:bem" => {
            put("sea.toml", SEA);
            let bem = repo("studies/data/bem/lords-cove-float.nc");
            let text = match kind {
                "study" => study_text().replace(
                    "draft_m = 0.50",
                    "draft_m = 0.50\nmass_kg = 140.0\nadded_mass_kg = 50.0\nradiation_damping_n_s_m = 10.0\nreference_period_s = 8.0\nwater_density_kg_m3 = 1025.0",
                ),
                "study:direct" => with_drive(&study_text(), "kind = \"direct\"\nforce_per_m_n_m = 2840.0"),
                "study:rao" => {
                    let rows: String = (1..=200)
                        .map(|i| format!("{},2000.0,-0.1\n", f64::from(i) * 0.01))
                        .collect();
                    put("rao.csv", &format!("freq_hz,magnitude_n_m,phase_rad\n{rows}"));
                    with_drive(
                        &study_text(),
                        "kind = \"rao\"\nfile = \"rao.csv\"\nmass_kg = 143.0\nadded_mass_kg = 20.0\nradiation_damping_n_s_m = 5.0\nstiffness_n_m = 2840.0",
                    )
                }
                _ => with_drive(
                    &study_text(),
                    &format!(
                        "kind = \"bem\"\nfile = {:?}\ndof = \"Heave\"\nradiation = \"constant\"\nmass_kg = 140.0\nwater_density_kg_m3 = 1025.0",
                        bem.display().to_string()
                    ),
                ),
            };
            put("study.toml", &text)
        }
        "sea-state" => put("sea.toml", SEA),
        "sea-state:probability" => put(
            "sea.toml",
            &SEA.replace("hours_per_year = 5000", "probability = 0.6")
                .replace("hours_per_year = 3000", "probability = 0.4"),
        ),
        "sea-state:records" => {
            let month = repo("sea-states/data/mhkit_ndbc_swden_2018-01.txt");
            put(
                "sea.toml",
                &format!(
                    "name = \"m\"\n[[records]]\nkind = \"ndbc\"\nfiles = [{:?}]\nmonths = [1]\nmax_weight_s = 10800.0\n",
                    month.display().to_string()
                ),
            )
        }
        "sea-state:era5" => put(
            "sea.toml",
            &format!(
                "name = \"m\"\n[[records]]\nkind = \"era5\"\nfiles = [{:?}]\nlatitude = 47.1\nlongitude = -53.2\n",
                repo("tests/data/records/era5_d2fd.nc").display().to_string()
            ),
        ),
        "campaign" => {
            use wavepump::calibrate::{synth, SynthOptions};
            let opts = SynthOptions {
                cycles: 2.0,
                runs: SynthOptions::default().runs.into_iter().take(1).collect(),
                ..SynthOptions::default()
            };
            synth::write_campaign(dir, &opts).unwrap()
        }
        other => panic!("docs/limits.md: unknown file `{other}`"),
    }
}

/// Load the file as its kind does; the error's text, or `None` when it loads.
fn load(kind: &str, path: &Path) -> Option<String> {
    let base = kind.split(':').next().unwrap();
    let err = match base {
        "case" => wavepump::config::load_case(path).err(),
        "study" => wavepump::study::load_study(path).err(),
        "sea-state" => wavepump::sea::SeaStateSet::load(path).err(),
        "campaign" => wavepump::calibrate::campaign::load_campaign(path, false).err(),
        other => panic!("unknown kind {other}"),
    };
    err.map(|e| {
        let mut text = e.to_string();
        let mut source = std::error::Error::source(&e);
        while let Some(s) = source {
            text.push_str(": ");
            text.push_str(&s.to_string());
            source = s.source();
        }
        text
    })
}

/// `key` of `table` (dotted, with `[i]` for array elements) set to `value`.
fn set(table: &mut Table, key: &str, value: Value) {
    let parts: Vec<&str> = key.split('.').collect();
    let mut here = table;
    for (n, part) in parts.iter().enumerate() {
        let (name, index) = match part.split_once('[') {
            Some((name, i)) => (
                name,
                Some(i.trim_end_matches(']').parse::<usize>().unwrap()),
            ),
            None => (*part, None),
        };
        let last = n + 1 == parts.len();
        if last && index.is_none() {
            // An optional key the example leaves out is added.
            here.insert(name.to_string(), value);
            return;
        }
        let slot = here
            .get_mut(name)
            .unwrap_or_else(|| panic!("`{key}`: the example has no `{name}`"));
        let slot = match index {
            Some(i) => &mut slot.as_array_mut().unwrap()[i],
            None => slot,
        };
        if last {
            *slot = value;
            return;
        }
        here = slot.as_table_mut().unwrap();
    }
}

/// The error text with array elements' names taken out: `sea_state[0] (a).hs_m` and
/// `run[0] `r`: period_s` read `sea_state[0].hs_m` and `run[0].period_s`.
fn normalised(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("] ") {
        out.push_str(&rest[..=i]);
        let after = &rest[i + 2..];
        let skip = if let Some(a) = after.strip_prefix('(') {
            a.find(").").map(|j| j + 2)
        } else if let Some(a) = after.strip_prefix('`') {
            a.find("`: ").map(|j| j + 3)
        } else {
            None
        };
        match skip {
            Some(j) => {
                out.push('.');
                rest = &after[j + 1..];
            }
            None => {
                out.push(' ');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// The message names `key`: the whole key, or for an element of an array of tables whose
/// check reads the data (a campaign run), the element's name and the key's last part.
fn names_key(message: &str, key: &str, element_name: Option<&str>) -> bool {
    if normalised(message).contains(key) {
        return true;
    }
    let leaf = key.rsplit('.').next().unwrap();
    element_name.is_some_and(|n| message.contains(&format!("`{n}`")) && message.contains(leaf))
}

/// Values outside the row's range (and the non-finite ones for a float key).
fn bad_values(row: &Row) -> Vec<f64> {
    let mut v = vec![
        row.lo - row.lo.abs().max(1.0),
        row.hi + row.hi.abs().max(1.0),
    ];
    if row.lo_open {
        v.push(row.lo);
    }
    if !row.integer {
        v.extend([f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
    }
    v
}

fn value(row: &Row, v: f64) -> Value {
    if row.integer {
        Value::Integer(v as i64)
    } else {
        Value::Float(v)
    }
}

#[test]
fn every_documented_number_is_refused_outside_its_range_naming_the_key() {
    let mut failures = Vec::new();
    let mut checked = 0;
    for row in rows() {
        for kind in &row.files {
            let dir = tempfile::tempdir().unwrap();
            let path = example(kind, dir.path());
            let text = std::fs::read_to_string(&path).unwrap();
            if let Some(e) = load(kind, &path) {
                panic!("the example {kind} does not load: {e}");
            }
            let table: Table = text.parse().unwrap();
            let element_name = row
                .key
                .starts_with("run[")
                .then(|| table["run"][0]["name"].as_str().unwrap().to_string());
            for v in bad_values(&row) {
                let mut t = table.clone();
                set(&mut t, &row.key, value(&row, v));
                std::fs::write(&path, toml::to_string(&t).unwrap()).unwrap();
                checked += 1;
                match load(kind, &path) {
                    None => failures.push(format!("{kind} `{}` = {v}: accepted", row.key)),
                    Some(e) if !names_key(&e, &row.key, element_name.as_deref()) => {
                        failures.push(format!("{kind} `{}` = {v}: {e}", row.key))
                    }
                    Some(_) => {}
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {checked} out-of-range values not refused by name:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn the_normaliser_takes_out_element_names() {
    assert_eq!(
        normalised("f.toml: key `sea_state[0] (a b).hs_m`: bad"),
        "f.toml: key `sea_state[0].hs_m`: bad"
    );
    assert_eq!(
        normalised("c.toml: key `run[2] `r1`: period_s`: bad"),
        "c.toml: key `run[2].period_s`: bad"
    );
    assert!(!names_key(
        "key `pump.rod_diameter_m`",
        "pump.piston_diameter_m",
        None
    ));
}

/// The rows `| entries of `KEY` | `KEY` | N ... |` of the table `## Sizes` of docs/limits.md:
/// (key, N).
fn list_limits() -> Vec<(String, usize)> {
    let text = std::fs::read_to_string(repo("docs/limits.md")).unwrap();
    let start = text
        .find("## Sizes")
        .expect("the Sizes heading in docs/limits.md");
    let section = &text[start..];
    let end = section[3..].find("\n## ").map_or(section.len(), |i| i + 3);
    let mut out = Vec::new();
    for line in section[..end].lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if !line.starts_with("| entries of `") || cells.len() < 5 {
            continue;
        }
        let key = cells[2].trim_matches('`').to_string();
        let n = cells[3].split_whitespace().next().unwrap().parse().unwrap();
        out.push((key, n));
    }
    out
}

#[test]
fn every_documented_list_length_is_refused_beyond_its_limit_naming_the_key() {
    let limits = list_limits();
    let keys: Vec<&str> = limits.iter().map(|(k, _)| k.as_str()).collect();
    assert_eq!(keys, ["regular.periods_s", "regular.heights_m"]);
    for (key, n) in &limits {
        let dir = tempfile::tempdir().unwrap();
        let path = example("study", dir.path());
        let table: Table = std::fs::read_to_string(&path).unwrap().parse().unwrap();
        // Valid entries: periods from 3 s, heights from 0.5 m, 0.01 apart.
        let first = if key.ends_with("periods_s") { 3.0 } else { 0.5 };
        let list = |len: usize| {
            Value::Array(
                (0..len)
                    .map(|i| Value::Float(first + 0.01 * i as f64))
                    .collect(),
            )
        };
        for (len, accepted) in [(*n, true), (n + 1, false)] {
            let mut t = table.clone();
            set(&mut t, key, list(len));
            std::fs::write(&path, toml::to_string(&t).unwrap()).unwrap();
            match load("study", &path) {
                None => assert!(accepted, "`{key}` with {len} entries accepted"),
                Some(e) => {
                    assert!(!accepted, "`{key}` with {len} entries refused: {e}");
                    assert!(
                        e.contains("study.toml") && e.contains(&format!("`{key}`")),
                        "{e}"
                    );
                    assert!(e.contains(&format!("{len} entries")), "{e}");
                }
            }
        }
    }
}

#[test]
fn every_example_of_studies_loads_within_the_limits() {
    let mut loaded = 0;
    for entry in std::fs::read_dir(repo("studies")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let err = if text.lines().any(|l| l.trim() == "[study]") {
            wavepump::study::load_study(&path).err()
        } else {
            wavepump::config::load_case(&path).err()
        };
        assert!(err.is_none(), "{}: {}", path.display(), err.unwrap());
        loaded += 1;
    }
    assert!(loaded >= 11, "only {loaded} examples in studies/");
}

//! The tool as a user drives it: the global `--threads N`, a study's `pump = "FILE"` in place
//! of an inline `[pump]` table.

mod common;

use std::fs;
use std::path::Path;
use std::process::{Command, Output};

use common::folders::small_study;

fn wavepump(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wavepump"))
        .args(args)
        .env_remove("RAYON_NUM_THREADS")
        .output()
        .expect("runs the binary")
}

fn ok(out: &Output) -> String {
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(out.status.success(), "failed: {err}");
    err
}

/// `summary.json` of `dir` without its timing fields (wall times and the thread count).
fn summary_sans_timing(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let timing = v
        .as_object_mut()
        .unwrap()
        .remove("timing")
        .expect("summary.json has its timing");
    assert!(timing.get("threads").is_some(), "{timing}");
    v
}

#[test]
fn threads_flag_gives_the_same_answer_for_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let study = small_study(dir.path(), 11, false);
    let s = study.to_str().unwrap();
    let mut texts = Vec::new();
    for (n, place) in [("1", "before"), ("2", "after")] {
        let out = dir.path().join(format!("t{n}"));
        let o = out.to_str().unwrap();
        // The flag is global: before the subcommand or after it.
        let args: Vec<&str> = if place == "before" {
            vec!["--threads", n, "study", s, "--out", o]
        } else {
            vec!["study", s, "--out", o, "--threads", n]
        };
        ok(&wavepump(&args));
        let summary: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
        assert_eq!(summary["timing"]["threads"], n.parse::<u64>().unwrap());
        texts.push(serde_json::to_string_pretty(&summary_sans_timing(&out)).unwrap());
        for csv in ["matrix_flow.csv", "regular.csv", "sea_states.csv"] {
            texts.push(fs::read_to_string(out.join(csv)).unwrap());
        }
    }
    let half = texts.len() / 2;
    assert_eq!(
        texts[..half],
        texts[half..],
        "outputs differ between 1 and 2 threads"
    );
}

#[test]
fn threads_zero_and_above_the_cap_are_refused_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let study = small_study(dir.path(), 12, false);
    let over = (wavepump::threads::max_threads() + 1).to_string();
    for bad in ["0", over.as_str()] {
        let out = dir.path().join("never");
        let run = wavepump(&[
            "study",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            bad,
        ]);
        let err = String::from_utf8_lossy(&run.stderr);
        assert_eq!(run.status.code(), Some(2), "--threads {bad}: {err}");
        assert!(err.contains("--threads"), "--threads {bad}: {err}");
        assert!(!out.exists(), "--threads {bad} wrote {}", out.display());
    }
    let run = wavepump(&["--threads", "many", "study", study.to_str().unwrap()]);
    assert!(!run.status.success());
    assert!(String::from_utf8_lossy(&run.stderr).contains("--threads"));
}

/// The `[pump]` table of the TOML `text` (its header line through the line before the next
/// table), as written.
fn pump_table(text: &str) -> String {
    let start = text.find("[pump]\n").expect("a [pump] table");
    let rest = &text[start + 7..];
    let end = rest.find("\n[").map_or(rest.len(), |e| e + 1);
    text[start..start + 7 + end].to_string()
}

/// Runs the study `study` into `dir/out_name` and returns its summary (timing aside) and CSVs.
fn study_outputs(study: &Path, dir: &Path, out_name: &str) -> Vec<String> {
    let out = dir.join(out_name);
    ok(&wavepump(&[
        "study",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]));
    // The study file's own path differs by construction.
    let mut summary = summary_sans_timing(&out);
    summary.as_object_mut().unwrap().remove("study_file");
    let mut v = vec![serde_json::to_string_pretty(&summary).unwrap()];
    for csv in ["matrix_flow.csv", "regular.csv", "sea_states.csv"] {
        v.push(fs::read_to_string(out.join(csv)).unwrap());
    }
    v
}

#[test]
fn a_calibrated_pump_file_is_used_as_written_and_equals_pasting_it_inline() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let camp = d.join("camp");
    ok(&wavepump(&[
        "synth-campaign",
        "--out",
        camp.to_str().unwrap(),
    ]));
    let pump = d.join("calibrated-pump.toml");
    ok(&wavepump(&[
        "calibrate",
        camp.join("campaign.toml").to_str().unwrap(),
        "--out",
        d.join("cal").to_str().unwrap(),
        "--write-pump",
        pump.to_str().unwrap(),
    ]));
    let pump_text = fs::read_to_string(&pump).unwrap();
    let study_text = fs::read_to_string(small_study(d, 21, false)).unwrap();
    let inline_pump = pump_table(&study_text);
    // The study names the file (in place of its [pump]) ...
    let by_file = d.join("by-file.toml");
    fs::write(
        &by_file,
        study_text.replace(&inline_pump, "").replacen(
            "name = ",
            "pump = \"calibrated-pump.toml\"\nname = ",
            1,
        ),
    )
    .unwrap();
    // ... or holds the file's [pump] table pasted in.
    let pasted = d.join("pasted.toml");
    fs::write(
        &pasted,
        study_text.replace(&inline_pump, &pump_table(&pump_text)),
    )
    .unwrap();
    let a = study_outputs(&by_file, d, "a");
    let b = study_outputs(&pasted, d, "b");
    assert_eq!(a, b, "pump file and pasted [pump] give different results");
    // The calibrated pump differs from the study's own (the fit moved C and c), so the
    // comparison is not vacuous.
    assert_ne!(pump_table(&pump_text), inline_pump);
    let html = fs::read_to_string(d.join("a/report.html")).unwrap();
    assert!(html.contains("Pump file") && html.contains("calibrated-pump.toml"));
}

#[test]
fn pump_files_are_refused_by_name_when_doubled_missing_strict_or_inside_out() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let study_text = fs::read_to_string(small_study(d, 22, false)).unwrap();
    let inline_pump = pump_table(&study_text);
    let naming = |pump_line: &str, keep_inline: bool| -> String {
        let body = if keep_inline {
            study_text.clone()
        } else {
            study_text.replace(&inline_pump, "")
        };
        body.replacen("name = ", &format!("{pump_line}\nname = "), 1)
    };
    let refused = |name: &str, text: String, out: &Path, needles: &[&str]| {
        let p = d.join(name);
        fs::write(&p, text).unwrap();
        let run = wavepump(&["study", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&run.stderr).to_string();
        assert_eq!(run.status.code(), Some(2), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: {n:?} not in {err}");
        }
    };
    let never = d.join("never");
    fs::write(d.join("pump.toml"), &inline_pump).unwrap();
    refused(
        "both.toml",
        naming("pump = \"pump.toml\"", true),
        &never,
        &["both.toml", "pump", "inline [pump]"],
    );
    refused(
        "missing.toml",
        naming("pump = \"no-such-pump.toml\"", false),
        &never,
        &["no-such-pump.toml"],
    );
    fs::write(
        d.join("strict-pump.toml"),
        inline_pump.replace("[pump]\n", "[pump]\nbore_mm = 63.5\n"),
    )
    .unwrap();
    refused(
        "strict.toml",
        naming("pump = \"strict-pump.toml\"", false),
        &never,
        &["strict-pump.toml", "bore_mm"],
    );
    fs::write(
        d.join("extra-pump.toml"),
        format!("{inline_pump}\n[float]\nradius_m = 0.3\n"),
    )
    .unwrap();
    refused(
        "extra.toml",
        naming("pump = \"extra-pump.toml\"", false),
        &never,
        &["extra-pump.toml", "float"],
    );
    // The pump file is an input: an output folder holding it is refused, naming it.
    let out = d.join("out");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("inside-pump.toml"), &inline_pump).unwrap();
    refused(
        "inside.toml",
        naming("pump = \"out/inside-pump.toml\"", false),
        &out,
        &["inside-pump.toml"],
    );
    assert!(out.join("inside-pump.toml").exists());
    assert!(!never.exists());
    // And the good case runs.
    let good = d.join("good.toml");
    fs::write(&good, naming("pump = \"pump.toml\"", false)).unwrap();
    ok(&wavepump(&[
        "study",
        good.to_str().unwrap(),
        "--out",
        d.join("g").to_str().unwrap(),
    ]));
}

#[test]
fn checked_in_json_schemas_match_the_serde_types() {
    let dir = common::repo("docs/schema");
    let bless = std::env::var_os("WAVEPUMP_BLESS").is_some_and(|v| v == "1");
    let mut stale = Vec::new();
    for (name, schema) in wavepump::schema::file_schemas() {
        let text = wavepump::schema::schema_text(&schema);
        let path = dir.join(name);
        if bless {
            fs::create_dir_all(&dir).unwrap();
            fs::write(&path, &text).unwrap();
        } else if fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
            stale.push(path.display().to_string());
        }
    }
    assert!(
        stale.is_empty(),
        "stale JSON Schemas: {stale:?}; refresh them with \
         `WAVEPUMP_BLESS=1 cargo test --release --locked --test tool checked_in_json_schemas` \
         and commit docs/schema/"
    );
}

#[test]
fn the_schemas_know_every_key_of_the_examples_and_refuse_unknown_ones() {
    let schemas: std::collections::BTreeMap<_, _> = wavepump::schema::file_schemas()
        .into_iter()
        .map(|(n, s)| (n, s.to_value()))
        .collect();
    let kind = |text: &str| {
        if text.contains("\n[study]") {
            "study.schema.json"
        } else if text.contains("[[run]]") {
            "campaign.schema.json"
        } else {
            "case.schema.json"
        }
    };
    let mut checked = 0;
    for entry in fs::read_dir(common::repo("studies")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = fs::read_to_string(&path).unwrap();
        let schema = &schemas[kind(&text)];
        assert_eq!(schema["additionalProperties"], false, "{}", path.display());
        let table: toml::Table = toml::from_str(&text).unwrap();
        for key in table.keys() {
            assert!(
                schema["properties"].get(key).is_some(),
                "{}: key `{key}` missing from {}",
                path.display(),
                kind(&text)
            );
        }
        checked += 1;
    }
    assert!(checked >= 10, "only {checked} example files");
    // `pump` takes a table or a file name.
    let pump = schemas["study.schema.json"]["$defs"]["PumpEntry"].to_string();
    assert!(pump.contains("anyOf") && pump.contains("string"), "{pump}");
}

/// The text between `<!-- example: NAME -->` and the next `<!-- /example -->` in `doc`, and
/// its byte range.
fn example_block(doc: &str, name: &str) -> Option<(std::ops::Range<usize>, String)> {
    let open = format!("<!-- example: {name} -->\n");
    let start = doc.find(&open)? + open.len();
    let end = start + doc[start..].find("<!-- /example -->")?;
    Some((start..end, doc[start..end].to_string()))
}

/// The worked example of docs/optimise.md as the tool gives it now, from `optimum.json`.
fn optimise_example_text(opt: &serde_json::Value) -> String {
    let sqp = &opt["sqp"];
    let x = |i: usize| sqp["x"][i].as_f64().unwrap() * 1e3;
    let active: Vec<String> = opt["optimum"]["constraints"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|c| c["active"] == true)
        .map(|c| {
            let name = c["name"].as_str().unwrap();
            match name {
                "flow" => format!(
                    "flow\n  (d V / d limit = {:.1} m^3 per m^3/s)",
                    c["objective_per_unit_limit"].as_f64().unwrap()
                ),
                "geometry_orifice" => "geometry_orifice (orifice <= 0.5 D)".to_string(),
                other => other.to_string(),
            }
        })
        .collect();
    format!(
        "  {} iterations, {} designs, {} (`{}`). The optimum is\n  D = {:.2} mm and orifice {:.2} mm, with swept volume {:.4e} m^3. Active: {}.\n",
        sqp["iterations"],
        sqp["evaluations"],
        if sqp["converged"] == true { "converged" } else { "not converged" },
        sqp["stop_reason"].as_str().unwrap(),
        x(0),
        x(1),
        sqp["objective"].as_f64().unwrap(),
        active.join(", ")
    )
}

/// The Lord's Cove line of docs/study.md as the tool gives it now, from `summary.json`.
fn study_example_text(s: &serde_json::Value) -> String {
    let f = |p: &str| s.pointer(p).and_then(|v| v.as_f64()).unwrap();
    format!(
        "A = {:.1} kg, B = {:.2} N s/m; the year's mean flow {:.4} L/s, {:.0} m^3/yr, {:.1} % of the year\nmeeting {} L/s.\n",
        f("/drive/added_mass_kg"),
        f("/drive/radiation_damping_n_s_m"),
        f("/year/mean_flow_m3_s") * 1e3,
        f("/year/volume_per_year_m3"),
        f("/year/fraction_meeting_required") * 100.0,
        f("/year/required_min_flow_m3_s") * 1e3
    )
}

/// Compares (or with `WAVEPUMP_BLESS=1` rewrites) the example `name` of the doc `rel`.
fn check_example(rel: &str, name: &str, now: &str) -> Option<String> {
    let doc_path = common::repo(rel);
    let doc = fs::read_to_string(&doc_path).unwrap();
    let (range, quoted) =
        example_block(&doc, name).unwrap_or_else(|| panic!("example markers `{name}` in {rel}"));
    if std::env::var_os("WAVEPUMP_BLESS").is_some_and(|v| v == "1") {
        let mut fresh = doc.clone();
        fresh.replace_range(range, now);
        fs::write(&doc_path, fresh).unwrap();
        return None;
    }
    (quoted != now)
        .then(|| format!("{rel}, example `{name}`:\n  quoted: {quoted:?}\n  now:    {now:?}"))
}

#[test]
fn docs_examples_match_what_the_tool_gives_now() {
    let dir = tempfile::tempdir().unwrap();
    let study_out = dir.path().join("study");
    ok(&wavepump(&[
        "study",
        common::repo("studies/lords-cove.toml").to_str().unwrap(),
        "--out",
        study_out.to_str().unwrap(),
    ]));
    let summary: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(study_out.join("summary.json")).unwrap()).unwrap();
    let out = dir.path().join("opt");
    ok(&wavepump(&[
        "optimise",
        common::repo("studies/optimise-lords-cove.toml")
            .to_str()
            .unwrap(),
        "--solver",
        "sqp",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ]));
    let opt: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("optimum.json")).unwrap()).unwrap();
    let stale: Vec<String> = [
        (
            "docs/optimise.md",
            "optimise-lords-cove",
            optimise_example_text(&opt),
        ),
        (
            "docs/study.md",
            "study-lords-cove",
            study_example_text(&summary),
        ),
    ]
    .iter()
    .filter_map(|(rel, name, now)| check_example(rel, name, now))
    .collect();
    assert!(
        stale.is_empty(),
        "stale docs examples (rewrite them with \
         `WAVEPUMP_BLESS=1 cargo test --release --locked --test tool docs_examples` and commit):\n{}",
        stale.join("\n")
    );
}

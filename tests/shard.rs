//! Shards: three shards merged give the one-machine outputs byte for byte (timing fields
//! aside) for a record study and a scatter study; a missing, duplicated or mismatched shard is
//! refused naming it; a finished shard is not redone.

mod common;

use common::{study_table, STUDY_FLOAT, STUDY_PUMP};
use serde_json::Value;
use std::path::{Path, PathBuf};
use wavepump::study::shard::{merge, run_shard, ShardOutcome, ShardSpec};
use wavepump::study::{load_study, output, record_study};

/// The study's tables besides its name and `[study]`: the example pump on the Lord's Cove
/// float, a 0.5 m^3 tank, no plots.
fn pump_float_tank() -> String {
    format!("{STUDY_PUMP}{STUDY_FLOAT}[tank]\nvolume_m3 = 0.5\n[outputs]\nplots = false\n")
}

fn write_study(dir: &Path, name: &str, sea: &str, realisations: u32) -> PathBuf {
    std::fs::write(dir.join("sea.toml"), sea).unwrap();
    let p = dir.join("study.toml");
    std::fs::write(
        &p,
        format!(
            "name = \"{name}\"\n{}\n{}",
            pump_float_tank(),
            study_table(realisations, 100.0, 3, 0.00021)
        ),
    )
    .unwrap();
    p
}

fn record_sea() -> String {
    let month = std::fs::canonicalize("sea-states/data/mhkit_ndbc_swden_2018-01.txt").unwrap();
    format!(
        "name = \"m\"\n[[records]]\nkind = \"ndbc\"\nfiles = [{:?}]\nend = \"2018-01-01T20:00Z\"\n",
        month.display().to_string()
    )
}

const SCATTER: &str = "name = \"s\"\n[[sea_state]]\nname = \"a\"\nhours_per_year = 3000\nspectrum = \"jonswap\"\nhs_m = 0.8\ntp_s = 6.0\n[[sea_state]]\nname = \"b\"\nhours_per_year = 1000\nspectrum = \"jonswap\"\nhs_m = 1.5\ntp_s = 8.0\n";

fn without_timing(p: &Path) -> Value {
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap();
    v.as_object_mut().unwrap().remove("timing");
    v
}

fn same_outputs(a: &Path, b: &Path) {
    let mut names: Vec<_> = std::fs::read_dir(a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert!(names.len() > 3);
    for n in names {
        let (x, y) = (a.join(&n), b.join(&n));
        if n == "summary.json" {
            assert_eq!(without_timing(&x), without_timing(&y));
        } else {
            assert_eq!(
                std::fs::read(&x).unwrap(),
                std::fs::read(&y).unwrap(),
                "{n:?} differs"
            );
        }
    }
}

fn shards(study: &Path, dir: &Path, n: usize) {
    let st = load_study(study).unwrap();
    for i in 0..n {
        let spec = ShardSpec { index: i, count: n };
        assert!(matches!(
            run_shard(&st, spec, dir, false).unwrap(),
            ShardOutcome::Written(_)
        ));
    }
}

#[test]
fn three_record_shards_merge_to_the_one_machine_run() {
    let d = tempfile::tempdir().unwrap();
    let p = write_study(d.path(), "rec", &record_sea(), 1);
    let st = load_study(&p).unwrap();
    let one = d.path().join("one");
    let r = record_study::run_record_study(&st, false).unwrap();
    record_study::write_record_study(&st, &r, &one).unwrap();
    let sh = d.path().join("sh");
    shards(&p, &sh, 3);
    let merged = d.path().join("merged");
    merge(&merged, std::slice::from_ref(&sh)).unwrap();
    same_outputs(&one, &merged);
    // Resubmitted: finished shards are not redone.
    let again = run_shard(&st, ShardSpec { index: 1, count: 3 }, &sh, false).unwrap();
    assert!(matches!(again, ShardOutcome::AlreadyFinished(_)));
}

#[test]
fn three_scatter_shards_merge_to_the_one_machine_run() {
    let d = tempfile::tempdir().unwrap();
    let p = write_study(d.path(), "sc", SCATTER, 4);
    let st = load_study(&p).unwrap();
    let one = d.path().join("one");
    let r = wavepump::study::run::run_study(&st, false).unwrap();
    output::write_study(&st, &r, &one).unwrap();
    // Shards in three directories (three machines).
    let dirs: Vec<PathBuf> = (0..3).map(|i| d.path().join(format!("node{i}"))).collect();
    for (i, dir) in dirs.iter().enumerate() {
        run_shard(&st, ShardSpec { index: i, count: 3 }, dir, false).unwrap();
    }
    let merged = d.path().join("merged");
    merge(&merged, &dirs).unwrap();
    same_outputs(&one, &merged);
}

#[test]
fn missing_duplicated_and_mismatched_shards_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let p = write_study(d.path(), "sc", SCATTER, 3);
    let sh = d.path().join("sh");
    shards(&p, &sh, 3);
    // Missing.
    let part = d.path().join("part");
    std::fs::create_dir(&part).unwrap();
    for i in [0, 2] {
        let n = format!("shard-{i}-of-3.json");
        std::fs::copy(sh.join(&n), part.join(&n)).unwrap();
    }
    let e = format!(
        "{:#}",
        merge(&d.path().join("o1"), std::slice::from_ref(&part))
            .err()
            .unwrap()
    );
    assert!(e.contains("shard 1/3") && e.contains("missing"), "{e}");
    // Duplicated (the same shard in two directories).
    let dup = d.path().join("dup");
    std::fs::create_dir(&dup).unwrap();
    std::fs::copy(sh.join("shard-1-of-3.json"), dup.join("shard-1-of-3.json")).unwrap();
    let e = format!(
        "{:#}",
        merge(&d.path().join("o2"), &[sh.clone(), dup.clone()])
            .err()
            .unwrap()
    );
    assert!(e.contains("shard 1/3 given twice"), "{e}");
    // Mismatched: a shard of another study.
    let d2 = tempfile::tempdir().unwrap();
    let p2 = write_study(d2.path(), "other", SCATTER, 3);
    let other = d2.path().join("sh");
    shards(&p2, &other, 3);
    let mix = d.path().join("mix");
    std::fs::create_dir(&mix).unwrap();
    for i in 0..3 {
        let n = format!("shard-{i}-of-3.json");
        let src = if i == 2 { other.join(&n) } else { sh.join(&n) };
        std::fs::copy(src, mix.join(&n)).unwrap();
    }
    let e = format!(
        "{:#}",
        merge(&d.path().join("o3"), std::slice::from_ref(&mix))
            .err()
            .unwrap()
    );
    assert!(
        e.contains("shard-2-of-3.json") && e.contains("another study"),
        "{e}"
    );
    // The study changed after the shards ran.
    std::fs::write(
        &p,
        std::fs::read_to_string(&p)
            .unwrap()
            .replace("seed = 3", "seed = 4"),
    )
    .unwrap();
    let e = format!(
        "{:#}",
        merge(&d.path().join("o4"), std::slice::from_ref(&sh))
            .err()
            .unwrap()
    );
    assert!(e.contains("changed"), "{e}");
}

#[test]
fn shard_specs_parse_and_come_from_array_variables() {
    assert_eq!(
        ShardSpec::parse("2/5").unwrap(),
        ShardSpec { index: 2, count: 5 }
    );
    // 1-based numbering wraps: N/N is the first shard, so 1..=N covers every shard once.
    assert_eq!(
        ShardSpec::parse("5/5").unwrap(),
        ShardSpec::parse("0/5").unwrap()
    );
    assert!(ShardSpec::parse("6/5").is_err());
    assert!(ShardSpec::parse("1/0").is_err());
    assert!(ShardSpec::parse("x").is_err());
    let slurm = |k: &str| match k {
        "SLURM_ARRAY_TASK_ID" => Some("4".into()),
        "SLURM_ARRAY_TASK_MIN" => Some("1".into()),
        "SLURM_ARRAY_TASK_COUNT" => Some("4".into()),
        _ => None,
    };
    assert_eq!(
        ShardSpec::auto(&slurm, None).unwrap(),
        ShardSpec { index: 3, count: 4 }
    );
    let aws = |k: &str| (k == "AWS_BATCH_JOB_ARRAY_INDEX").then(|| "0".to_string());
    assert_eq!(
        ShardSpec::auto(&aws, Some(8)).unwrap(),
        ShardSpec { index: 0, count: 8 }
    );
    assert!(ShardSpec::auto(&aws, None).is_err());
    // SLURM_ARRAY_TASK_STEP: `--array=0-12:4` has ids 0, 4, 8, 12, shard id / 4 of 4.
    let step = |id: &'static str| {
        move |k: &str| match k {
            "SLURM_ARRAY_TASK_ID" => Some(id.to_string()),
            "SLURM_ARRAY_TASK_STEP" => Some("4".into()),
            "SLURM_ARRAY_TASK_COUNT" => Some("4".into()),
            _ => None,
        }
    };
    assert_eq!(
        ShardSpec::auto(&step("8"), None).unwrap(),
        ShardSpec { index: 2, count: 4 }
    );
    assert!(ShardSpec::auto(&step("6"), None).is_err());
    assert!(ShardSpec::auto(&step("8"), Some(3)).is_err());
    assert_eq!(
        ShardSpec::resolve("8/4", None, &step("8"))
            .unwrap_err()
            .to_string(),
        "invalid `--shard`: `8/4`: shard index 8 must be in 0..4 (0-based, N >= 1)"
    );
    assert_eq!(
        ShardSpec::resolve("2/4", Some(4), &step("8")).unwrap(),
        ShardSpec { index: 2, count: 4 }
    );
    assert!(ShardSpec::resolve("1/4", None, &step("8")).is_err());
    assert!(ShardSpec::auto(&|_| None, Some(2)).is_err());
    // Every item in exactly one shard.
    let n = 10;
    let mut all: Vec<usize> = (0..3)
        .flat_map(|i| ShardSpec { index: i, count: 3 }.range(n))
        .collect();
    all.sort();
    assert_eq!(all, (0..n).collect::<Vec<_>>());
}

// ---- Issue 18, part 3: verified merges (audit class V, tests/fuzz/audit/cases_merge.py).
// These run the release binary, so that each fails on a binary without the checks.

/// The binary, run in `dir`, without any array variable of the machine running the tests.
fn wavepump_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> std::process::Output {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_wavepump"));
    cmd.current_dir(dir).args(args);
    for k in [
        "SLURM_ARRAY_TASK_ID",
        "SLURM_ARRAY_TASK_MIN",
        "SLURM_ARRAY_TASK_MAX",
        "SLURM_ARRAY_TASK_STEP",
        "SLURM_ARRAY_TASK_COUNT",
        "AWS_BATCH_JOB_ARRAY_INDEX",
    ] {
        cmd.env_remove(k);
    }
    cmd.envs(env.iter().copied());
    cmd.output().expect("runs the binary")
}

/// `wavepump ARGS` in `dir` must succeed; its stdout.
fn cli_ok(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    let out = wavepump_in(dir, args, env);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{args:?} {env:?}: {err}");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// `wavepump ARGS` in `dir` must be refused (exit 2) naming every needle; its stderr.
fn cli_refused(dir: &Path, args: &[&str], env: &[(&str, &str)], needles: &[&str]) -> String {
    let out = wavepump_in(dir, args, env);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(
        out.status.code(),
        Some(2),
        "expected a refusal of {args:?} {env:?}; stdout {} stderr {err}",
        String::from_utf8_lossy(&out.stdout)
    );
    for n in needles {
        assert!(err.contains(n), "the message names `{n}`: {err}");
    }
    err
}

/// Shards 0..n of `study.toml` in `dir`, into `dir/sh`.
fn cli_shards(dir: &Path, n: usize) {
    for i in 0..n {
        let spec = format!("{i}/{n}");
        cli_ok(
            dir,
            &["study", "study.toml", "--shard", &spec, "--out", "sh"],
            &[],
        );
    }
}

/// Rewrite the shard file `name` of `dir/sh` through `edit`; with `rehash` its rows' hash is
/// made to match again (when the format has one), as a careful forger would.
fn tamper(dir: &Path, name: &str, rehash: bool, edit: impl Fn(&mut Vec<Value>)) {
    let path = dir.join("sh").join(name);
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    edit(v["rows"].as_array_mut().unwrap());
    if rehash && v.get("rows_sha256").is_some() {
        let text: String = v["rows"]
            .as_array()
            .unwrap()
            .iter()
            .map(|r| {
                let f: Vec<&str> = r
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_str().unwrap())
                    .collect();
                format!("{}\n", f.join(","))
            })
            .collect();
        v["rows_sha256"] = Value::from(wavepump::content_hash::sha256_hex(text.as_bytes()));
    }
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

fn merge_refused(dir: &Path, needles: &[&str]) -> String {
    let err = cli_refused(dir, &["merge", "out", "sh"], &[], needles);
    assert!(!dir.join("out").exists(), "a refused merge writes nothing");
    err
}

/// A scatter study of 2 sea states x 2 realisations in `dir` (4 items).
fn scatter_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    write_study(dir.path(), "sc", SCATTER, 2);
    dir
}

#[test]
fn a_shard_edited_or_reordered_after_it_was_written_is_refused_naming_it() {
    let dir = scatter_dir();
    let d = dir.path();
    cli_shards(d, 2);
    let keep = std::fs::read(d.join("sh/shard-1-of-2.json")).unwrap();
    // A plausible edit: one flow 1 % higher.
    tamper(d, "shard-1-of-2.json", false, |rows| {
        let q: f64 = rows[0][0].as_str().unwrap().parse().unwrap();
        rows[0][0] = Value::from((q * 1.01).to_string());
    });
    merge_refused(d, &["shard-1-of-2.json", "rows", "SHA-256", "refused"]);
    std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
    tamper(d, "shard-1-of-2.json", false, |rows| rows.swap(0, 1));
    merge_refused(d, &["shard-1-of-2.json", "rows", "reordered"]);
    std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
    tamper(d, "shard-1-of-2.json", false, |rows| {
        rows.pop();
    });
    merge_refused(d, &["shard-1-of-2.json"]);
    std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
    cli_ok(d, &["merge", "out", "sh"], &[]);
}

#[test]
fn non_finite_and_out_of_range_shard_numbers_are_refused_naming_row_and_column() {
    let dir = scatter_dir();
    let d = dir.path();
    cli_shards(d, 2);
    let keep = std::fs::read(d.join("sh/shard-1-of-2.json")).unwrap();
    // (column index, value, column name): even with the rows' hash made to match.
    for (col, value, name) in [
        (0, "NaN", "mean_flow_m3_s"),
        (0, "inf", "mean_flow_m3_s"),
        (0, "-0.001", "mean_flow_m3_s"),
        (1, "-inf", "mean_hydraulic_power_w"),
        (5, "1.5", "cavitation_time_fraction"),
        (8, "7.0", "stroke_used_m"),
        (9, "1e9", "duration_s"),
        (3, "x", "min_abs_chamber_pressure_pa"),
    ] {
        std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
        tamper(d, "shard-1-of-2.json", true, |rows| {
            rows[1][col] = Value::from(value);
        });
        merge_refused(
            d,
            &[
                "shard-1-of-2.json",
                "row 1 (item 3)",
                &format!("column `{name}`"),
                "refused",
            ],
        );
    }
}

#[test]
fn impossible_record_times_and_reordered_records_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    write_study(d, "rec", &record_sea(), 1);
    cli_shards(d, 2);
    let keep = std::fs::read(d.join("sh/shard-1-of-2.json")).unwrap();
    // The year 9166 (a 32-bit minute count wraps onto the year 1000).
    tamper(d, "shard-1-of-2.json", true, |rows| {
        rows[0][0] = Value::from("227081865600");
    });
    merge_refused(
        d,
        &[
            "shard-1-of-2.json",
            "row 0",
            "column `time_s`",
            "not the time of the study's record",
        ],
    );
    std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
    tamper(d, "shard-1-of-2.json", true, |rows| rows.swap(0, 1));
    merge_refused(d, &["shard-1-of-2.json", "row 0", "column `time_s`"]);
    std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
    tamper(d, "shard-1-of-2.json", true, |rows| {
        rows[1][5] = Value::from("7200");
    });
    merge_refused(d, &["row 1", "column `duration_weight_s`"]);
    std::fs::write(d.join("sh/shard-1-of-2.json"), &keep).unwrap();
    cli_ok(d, &["merge", "out", "sh"], &[]);
}

const RAO: &str = "freq_hz,magnitude_n_m,phase_rad\n0.01,2800.0,0.0\n0.1,2600.0,-0.2\n0.3,1500.0,-0.6\n0.6,500.0,-1.2\n1.0,150.0,-1.8\n2.0,20.0,-2.5\n";

#[test]
fn a_file_changed_between_array_tasks_is_refused_and_its_task_recomputes() {
    // The RAO table was not in the fingerprint: a table changed between tasks merged into a
    // silently mixed result, and the resubmitted task said "already finished".
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("sea.toml"), SCATTER).unwrap();
    std::fs::write(d.join("rao.csv"), RAO).unwrap();
    let table = study_table(2, 100.0, 3, 0.00021);
    std::fs::write(
        d.join("study.toml"),
        format!("name = \"rao\"\n{STUDY_PUMP}[drive]\nkind = \"rao\"\nfile = \"rao.csv\"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n[outputs]\nplots = false\n{table}"),
    )
    .unwrap();
    let shard = |i: usize| {
        let spec = format!("{i}/2");
        cli_ok(
            d,
            &["study", "study.toml", "--shard", &spec, "--out", "sh"],
            &[],
        )
    };
    shard(0);
    std::fs::write(d.join("rao.csv"), RAO.replace("2600.0", "2700.0")).unwrap();
    shard(1);
    merge_refused(
        d,
        &[
            "rao.csv",
            "different inputs",
            "SHA-256",
            "in sh/shard-0-of-2.json",
            "in sh/shard-1-of-2.json",
        ],
    );
    let again = shard(0);
    assert!(!again.contains("already finished"), "{again}");
    assert!(shard(1).contains("already finished"));
    cli_ok(d, &["merge", "out", "sh"], &[]);
    std::fs::remove_dir_all(d.join("out")).unwrap();
    std::fs::write(d.join("rao.csv"), RAO).unwrap();
    merge_refused(d, &["rao.csv", "changed since the shards were run", "now"]);
}

#[test]
fn slurm_array_steps_give_the_shard_and_conflicting_flags_are_refused() {
    let dir = scatter_dir();
    let d = dir.path();
    // `--array=1-9:4`: task ids 1, 5, 9 are shards 0, 1, 2 of 3.
    let slurm = |id: &'static str| {
        [
            ("SLURM_ARRAY_TASK_ID", id),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_STEP", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ]
    };
    let auto = ["study", "study.toml", "--shard", "auto", "--out", "sh"];
    for id in ["1", "5", "9"] {
        cli_ok(d, &auto, &slurm(id));
    }
    for i in 0..3 {
        assert!(d.join(format!("sh/shard-{i}-of-3.json")).is_file());
    }
    cli_ok(d, &["merge", "out", "sh"], &[]);
    cli_refused(
        d,
        &auto,
        &slurm("6"),
        &["SLURM_ARRAY_TASK_ID=6", "SLURM_ARRAY_TASK_STEP=4"],
    );
    let with_count = [
        "study",
        "study.toml",
        "--shard",
        "auto",
        "--shard-count",
        "5",
        "--out",
        "sh",
    ];
    cli_refused(
        d,
        &with_count,
        &slurm("5"),
        &["--shard-count 5", "SLURM_ARRAY_TASK_COUNT=3"],
    );
    let explicit = |spec: &'static str| ["study", "study.toml", "--shard", spec, "--out", "sh"];
    cli_refused(
        d,
        &explicit("1/4"),
        &slurm("5"),
        &["`1/4`", "SLURM_ARRAY_TASK_COUNT=3"],
    );
    cli_refused(
        d,
        &explicit("0/3"),
        &slurm("5"),
        &["`0/3`", "SLURM_ARRAY_TASK_ID=5"],
    );
    cli_ok(d, &explicit("1/3"), &slurm("5"));
    let flags = [
        "study",
        "study.toml",
        "--shard",
        "1/3",
        "--shard-count",
        "4",
        "--out",
        "sh",
    ];
    cli_refused(d, &flags, &[], &["`1/3`", "--shard-count 4"]);
    let aws = [("AWS_BATCH_JOB_ARRAY_INDEX", "2")];
    cli_refused(
        d,
        &explicit("1/3"),
        &aws,
        &["`1/3`", "AWS_BATCH_JOB_ARRAY_INDEX=2"],
    );
}

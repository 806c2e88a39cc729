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
    let r = output::run_study(&st, false).unwrap();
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
    assert!(ShardSpec::auto(&|_| None, Some(2)).is_err());
    // Every item in exactly one shard.
    let n = 10;
    let mut all: Vec<usize> = (0..3)
        .flat_map(|i| ShardSpec { index: i, count: 3 }.range(n))
        .collect();
    all.sort();
    assert_eq!(all, (0..n).collect::<Vec<_>>());
}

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

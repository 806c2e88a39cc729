//! Property test (issue 8): the repository's example files, mutated at random with a fixed
//! seed, never panic, hang or give a non-finite answer. Every mutant either runs to a finite
//! result or is refused with a message (exit 2, `error: FILE: ...`). Bounded: a few hundred
//! mutants, well under a minute. The coverage-guided fuzz targets are in tests/fuzz/.

mod common;

use common::repo;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// Replacement values for a number: the edges the probe found bugs at.
const NASTY: [&str; 14] = [
    "0", "-1", "1e308", "-1e308", "1e-9", "inf", "-inf", "nan", "1e9", "1e-300", "4.3e9", "0.01",
    "1e4", "-0.0",
];

/// One random mutation of `text`: a number replaced by a nasty value or scaled, a line
/// deleted or duplicated, or a byte changed.
fn mutate(text: &str, rng: &mut ChaCha8Rng) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let i = rng.random_range(0..lines.len());
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match rng.random_range(0..10) {
        0 => {
            out.remove(i);
        }
        1 => out.insert(i, lines[i].to_string()),
        2 => {
            let mut b = out[i].clone().into_bytes();
            if !b.is_empty() {
                let j = rng.random_range(0..b.len());
                b[j] = b"0123456789.-e=,[]\"x "[rng.random_range(0..20)];
            }
            out[i] = String::from_utf8_lossy(&b).into_owned();
        }
        _ => {
            // A numeric value on a `key = value` line (first number after `=`).
            let numeric: Vec<usize> = (0..out.len())
                .filter(|&k| {
                    out[k].split_once('=').is_some_and(|(_, v)| {
                        v.trim()
                            .starts_with(|c: char| c.is_ascii_digit() || c == '-')
                    })
                })
                .collect();
            if numeric.is_empty() {
                return out.join("\n");
            }
            let k = numeric[rng.random_range(0..numeric.len())];
            let (key, value) = out[k].split_once('=').unwrap();
            let value = value.split('#').next().unwrap().trim();
            let new = if rng.random_bool(0.7) {
                NASTY[rng.random_range(0..NASTY.len())].to_string()
            } else {
                match value.parse::<f64>() {
                    Ok(v) => format!("{:e}", v * 10f64.powi(rng.random_range(-6..=6))),
                    Err(_) => value.to_string(),
                }
            };
            out[k] = format!("{key}= {new}");
        }
    }
    out.join("\n") + "\n"
}

/// Runs `f` on a thread, failing the test when it panics or takes longer than `limit`.
fn bounded<T: Send + 'static>(
    what: &str,
    limit: Duration,
    f: impl FnOnce() -> T + Send + 'static,
) -> T {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
        let _ = tx.send(r);
    });
    match rx.recv_timeout(limit) {
        Ok(Ok(v)) => v,
        Ok(Err(_)) => panic!("{what}: panicked"),
        Err(_) => panic!("{what}: no answer within {limit:?} (hang)"),
    }
}

/// Every number in a CSV file is finite.
fn csv_all_finite(path: &Path) -> bool {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).all(|l| {
        l.split(',')
            .all(|c| c.parse::<f64>().map_or(true, f64::is_finite))
    })
}

#[test]
fn mutated_cases_run_to_a_finite_result_or_are_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261216);
    let sources = [
        "studies/nrc-flow-h3-t5.toml",
        "studies/nrc-force-cosine.toml",
        "studies/nrc-flow-h1-t3.toml",
    ];
    let dir = tempfile::tempdir().unwrap();
    let (mut ran, mut refused) = (0, 0);
    for n in 0..45 {
        let src = sources[n % sources.len()];
        let text = mutate(&std::fs::read_to_string(repo(src)).unwrap(), &mut rng);
        let case = dir.path().join(format!("m{n}.toml"));
        std::fs::write(&case, &text).unwrap();
        let out = dir.path().join(format!("o{n}"));
        let what = format!("mutant {n} of {src}:\n{text}");
        let mut child = Command::new(env!("CARGO_BIN_EXE_wavepump"))
            .args([
                "simulate",
                case.to_str().unwrap(),
                "--no-plots",
                "--out",
                out.to_str().unwrap(),
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut waited = Duration::ZERO;
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if waited > Duration::from_secs(60) {
                let _ = child.kill();
                panic!("{what}\nhangs");
            }
            std::thread::sleep(Duration::from_millis(20));
            waited += Duration::from_millis(20);
        };
        let err = std::io::read_to_string(child.stderr.take().unwrap()).unwrap();
        match status.code() {
            Some(0) => {
                ran += 1;
                assert!(
                    csv_all_finite(&out.join("timeseries.csv")),
                    "{what}\nnon-finite output"
                );
                let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
                let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
                for key in [
                    "mean_flow_m3_s",
                    "peak_rod_force_n",
                    "energy_balance_relative_error",
                ] {
                    assert!(
                        v[key].as_f64().is_some_and(f64::is_finite),
                        "{what}\n{key}: {}",
                        v[key]
                    );
                }
            }
            Some(2) => {
                refused += 1;
                assert!(
                    err.starts_with("error: ") && err.contains(&format!("m{n}.toml")),
                    "{what}\n{err}"
                );
                assert!(!out.exists(), "{what}\nrefused but wrote output");
            }
            other => panic!("{what}\nexit {other:?}: {err}"),
        }
    }
    assert!(
        ran > 3 && refused > 3,
        "both outcomes are exercised: {ran} ran, {refused} refused"
    );
}

#[test]
fn mutated_studies_sea_states_and_campaigns_load_or_are_refused() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let dir = tempfile::tempdir().unwrap();
    // The repository layout, so the examples' relative paths resolve.
    for d in ["studies", "sea-states/data", "camp/runs"] {
        std::fs::create_dir_all(dir.path().join(d)).unwrap();
    }
    std::fs::copy(
        repo("sea-states/data/mhkit_ndbc_swden_2018-01.txt"),
        dir.path()
            .join("sea-states/data/mhkit_ndbc_swden_2018-01.txt"),
    )
    .unwrap();
    let opts = wavepump::calibrate::SynthOptions {
        cycles: 2.0,
        runs: wavepump::calibrate::SynthOptions::default()
            .runs
            .into_iter()
            .take(2)
            .collect(),
        ..Default::default()
    };
    let camp = wavepump::calibrate::synth::write_campaign(&dir.path().join("camp"), &opts).unwrap();
    let camp_text = std::fs::read_to_string(&camp).unwrap();
    let lc_study = std::fs::read_to_string(repo("studies/lords-cove.toml")).unwrap();
    let lc_states = std::fs::read_to_string(repo("sea-states/lords-cove.toml")).unwrap();
    let ndbc_states = std::fs::read_to_string(repo("sea-states/ndbc-jan-2018.toml")).unwrap();
    let run_csv_path = std::fs::read_dir(dir.path().join("camp/runs"))
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    let run_csv = std::fs::read_to_string(&run_csv_path).unwrap();
    let root = dir.path().to_path_buf();
    let limit = Duration::from_secs(30);
    for n in 0..60 {
        // Sea-state files (parametric and NDBC), then the study that reads them.
        std::fs::write(
            root.join("sea-states/lords-cove.toml"),
            mutate(&lc_states, &mut rng),
        )
        .unwrap();
        std::fs::write(
            root.join("sea-states/ndbc-jan-2018.toml"),
            mutate(&ndbc_states, &mut rng),
        )
        .unwrap();
        std::fs::write(root.join("studies/s.toml"), mutate(&lc_study, &mut rng)).unwrap();
        let r = root.clone();
        let results = bounded(&format!("sea-state/study mutant {n}"), limit, move || {
            [
                wavepump::sea::SeaStateSet::load(r.join("sea-states/lords-cove.toml")).err(),
                wavepump::sea::SeaStateSet::load(r.join("sea-states/ndbc-jan-2018.toml")).err(),
                wavepump::study::load_study(&r.join("studies/s.toml")).err(),
            ]
            .map(|e| e.map(|e| e.to_string()))
        });
        for e in results.into_iter().flatten() {
            assert!(
                e.contains(".toml") || e.contains(".txt"),
                "mutant {n}: the message names a file: {e}"
            );
        }
        // Campaigns and their run CSVs.
        std::fs::write(
            root.join("camp/campaign.toml"),
            mutate(&camp_text, &mut rng),
        )
        .unwrap();
        std::fs::write(&run_csv_path, mutate(&run_csv, &mut rng)).unwrap();
        let r = root.clone();
        let e = bounded(&format!("campaign mutant {n}"), limit, move || {
            wavepump::calibrate::load_campaign(&r.join("camp/campaign.toml"), false)
                .err()
                .map(|e| e.to_string())
        });
        if let Some(e) = e {
            assert!(e.contains(".toml") || e.contains(".csv"), "mutant {n}: {e}");
        }
        std::fs::write(&run_csv_path, &run_csv).unwrap();
    }
}

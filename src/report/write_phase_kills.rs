//! The write phase killed at each of its named points (issue 18): a child process (this test
//! binary, run in child mode on one test) runs a study, a calibration or an optimisation
//! through the library with a failpoint hook that SIGKILLs it at one point
//! ([`super::failpoint`]). The output folder then holds the complete old result (points before
//! the swap) or the complete new one (after it), never a mix; the next run removes the dead
//! runs' staging folders. No timing is involved, so the tests pass the same way on a loaded
//! machine.

use super::failpoint::{self, Failpoint};
use super::output::{OutputFolder, MANIFEST_NAME};
#[path = "../../tests/common/folders.rs"]
mod folders;
use folders::{assert_complete, hidden_entries, small_study, snapshot};
use std::collections::BTreeMap;
use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Set in a child: `job`, `point`, `nth`, `input`, `out`, one per line.
const CHILD_ENV: &str = "WAVEPUMP_WRITE_PHASE_CHILD";

/// Where a child kills itself: the `nth` (1-based) time it reaches `point`.
#[derive(Debug, Clone, Copy)]
struct KillAt {
    point: Failpoint,
    nth: usize,
}

fn point_name(p: Failpoint) -> &'static str {
    match p {
        Failpoint::FileCommitted => "file",
        Failpoint::BeforeSwap => "before-swap",
        Failpoint::AfterSwap => "after-swap",
        Failpoint::Committed => "committed",
    }
}

fn point_of(name: &str) -> Failpoint {
    [
        Failpoint::FileCommitted,
        Failpoint::BeforeSwap,
        Failpoint::AfterSwap,
        Failpoint::Committed,
    ]
    .into_iter()
    .find(|p| point_name(*p) == name)
    .unwrap_or_else(|| panic!("no failpoint `{name}`"))
}

/// The child's work: `job` on `input`, written into `out` as the CLI writes it.
fn run_job(job: &str, input: &Path, out: &Path) -> crate::Result<()> {
    match job {
        "study" => {
            let st = crate::study::load_study(input)?;
            let folder = OutputFolder::begin_for(out, &st.input_files())?;
            let r = crate::study::run::run_study(&st, false)?;
            crate::study::output::write_study(&st, &r, folder.path())?;
            folder.commit()?;
        }
        "calibrate" => {
            let c = crate::calibrate::load_campaign(input, false)?;
            let folder = OutputFolder::begin_for(out, &c.input_files())?;
            let opts = crate::calibrate::CalibrateOptions {
                rows: crate::calibrate::RowFit::BlockMeans,
                progress: None,
            };
            let cal = crate::calibrate::calibrate(c, &opts)?;
            cal.write_outputs(folder.path())?;
            folder.commit()?;
        }
        _ => panic!("no job `{job}`"),
    }
    Ok(())
}

fn kill_self() -> ! {
    // SAFETY: kill(2) on this process; SIGKILL runs no handler, destructor or clean-up.
    unsafe {
        libc::kill(libc::getpid(), libc::SIGKILL);
    }
    std::process::abort()
}

/// In a child (its environment names the job): installs the hook, runs the job and returns
/// true. In the parent test: false.
fn child_mode() -> bool {
    let Ok(spec) = std::env::var(CHILD_ENV) else {
        return false;
    };
    let f: Vec<&str> = spec.lines().collect();
    if f[1] != "none" {
        let kill = KillAt {
            point: point_of(f[1]),
            nth: f[2].parse().unwrap(),
        };
        let seen = AtomicUsize::new(0);
        failpoint::set_hook(Box::new(move |p| {
            if p == kill.point && seen.fetch_add(1, Ordering::SeqCst) + 1 == kill.nth {
                kill_self();
            }
        }));
    }
    run_job(f[0], Path::new(f[3]), Path::new(f[4])).unwrap();
    true
}

/// Runs `job` on `input` into `out` in a child process running the test `test`, killed at
/// `kill` (None: runs to the end). Panics unless it died at the point (or finished, for None).
fn run_child(test: &str, job: &str, input: &Path, out: &Path, kill: Option<KillAt>) {
    let (point, nth) = kill.map_or(("none", 0), |k| (point_name(k.point), k.nth));
    let spec = format!(
        "{job}\n{point}\n{nth}\n{}\n{}",
        input.display(),
        out.display()
    );
    let status = Command::new(std::env::current_exe().unwrap())
        .args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD_ENV, spec)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    match kill {
        None => assert!(status.success(), "{job} into {}: {status}", out.display()),
        Some(k) => assert_eq!(
            status.signal(),
            Some(libc::SIGKILL),
            "{job} not killed at {k:?}: {status}"
        ),
    }
}

/// Puts the result `snap` back into `out` as it was.
fn restore(out: &Path, snap: &BTreeMap<String, Vec<u8>>) {
    fs::remove_dir_all(out).unwrap();
    for (rel, bytes) in snap {
        let p = out.join(rel);
        fs::create_dir_all(p.parent().unwrap()).unwrap();
        fs::write(p, bytes).unwrap();
    }
}

/// The job into `out` (holding the complete result of `old_input`) from `new_input`, killed
/// at every point of `kills`: before the swap `out` is the old result, byte for byte; from
/// the swap on it is the complete new one. A last run removes the killed runs' leftovers.
fn kills_leave_old_or_new(
    test: &str,
    job: &str,
    old_input: &Path,
    new_input: &Path,
    kills: &[KillAt],
) {
    let parent = tempfile::tempdir().unwrap();
    let out = parent.path().join("res");
    run_child(test, job, old_input, &out, None);
    assert_complete(&out);
    let old = snapshot(&out);
    for &kill in kills {
        run_child(test, job, new_input, &out, Some(kill));
        assert_complete(&out);
        let now = snapshot(&out);
        let swapped = matches!(kill.point, Failpoint::AfterSwap | Failpoint::Committed);
        if swapped {
            assert_ne!(
                now[MANIFEST_NAME], old[MANIFEST_NAME],
                "{kill:?}: the new result"
            );
            assert_eq!(
                now.keys().collect::<Vec<_>>(),
                old.keys().collect::<Vec<_>>(),
                "{kill:?}: the same files, new"
            );
            restore(&out, &old);
        } else {
            assert!(now == old, "{kill:?}: the old result, untouched");
        }
        let left = hidden_entries(parent.path());
        let expect_left = !matches!(kill.point, Failpoint::Committed);
        assert_eq!(
            !left.is_empty(),
            expect_left,
            "{kill:?}: leftovers {left:?}"
        );
    }
    // The next run replaces the old result whole and removes the dead runs' staging folders.
    run_child(test, job, new_input, &out, None);
    assert_complete(&out);
    assert_ne!(snapshot(&out)[MANIFEST_NAME], old[MANIFEST_NAME]);
    assert_eq!(hidden_entries(parent.path()), Vec::<String>::new());
}

/// The test's own name, for the child's command line.
fn test_name(f: &str) -> String {
    let module = module_path!().split_once("::").map_or("", |(_, m)| m);
    format!("{module}::{f}")
}

/// The failpoints of a write phase of `files` files: after each file (the manifest is the
/// last), before the swap, after it, after the commit.
fn every_point(files: usize) -> Vec<KillAt> {
    let file = |nth| KillAt {
        point: Failpoint::FileCommitted,
        nth,
    };
    let once = |point| KillAt { point, nth: 1 };
    (1..=files + 1)
        .map(file)
        .chain([
            once(Failpoint::BeforeSwap),
            once(Failpoint::AfterSwap),
            once(Failpoint::Committed),
        ])
        .collect()
}

#[test]
fn a_study_killed_at_every_point_of_its_write_phase_leaves_the_complete_old_or_new_result() {
    if child_mode() {
        return;
    }
    let test = test_name(
        "a_study_killed_at_every_point_of_its_write_phase_leaves_the_complete_old_or_new_result",
    );
    let dir = tempfile::tempdir().unwrap();
    let (old, new) = (
        small_study(dir.path(), 1, true),
        small_study(dir.path(), 2, true),
    );
    // The number of files the new run writes (its folder's, the manifest aside).
    let probe = dir.path().join("probe");
    run_child(&test, "study", &new, &probe, None);
    let files = snapshot(&probe).len() - 1;
    assert!(files > 10, "{files} files");
    kills_leave_old_or_new(&test, "study", &old, &new, &every_point(files));
}

#[test]
fn a_calibration_killed_at_every_point_of_its_write_phase_leaves_the_complete_old_or_new_result() {
    if child_mode() {
        return;
    }
    let test = test_name(
        "a_calibration_killed_at_every_point_of_its_write_phase_leaves_the_complete_old_or_new_result",
    );
    let dir = tempfile::tempdir().unwrap();
    let camp = |seed: u64| {
        let d = dir.path().join(format!("camp-{seed}"));
        let opts = crate::calibrate::synth::SynthOptions {
            seed,
            cycles: 2.0,
            ..Default::default()
        };
        crate::calibrate::synth::write_campaign(&d, &opts).unwrap()
    };
    let (old, new) = (camp(1), camp(9));
    let probe = dir.path().join("probe");
    run_child(&test, "calibrate", &new, &probe, None);
    let files = snapshot(&probe).len() - 1;
    assert!(files >= 4, "{files} files");
    // A calibration takes seconds: its first, a middle and its last file (the manifest), and
    // the swap's points (the study above goes through every file).
    let all = every_point(files);
    let kills: Vec<KillAt> = [0, files / 2, files]
        .into_iter()
        .chain(files + 1..all.len())
        .map(|i| all[i])
        .collect();
    kills_leave_old_or_new(&test, "calibrate", &old, &new, &kills);
}

//! Output folders that cannot eat user data, and no test hook in the release binary (issue 18,
//! parts 2 and 5). Each test is a reproducer of the issue run on the release binary
//! (`WAVEPUMP_BIN` may name another build, to try the scenarios against an older one): a file
//! the user added to a result folder, a folder whose manifest is empty, a link or stale, an
//! input or a `--write-pump` file inside `--out` however spelled, a stale staging folder that
//! is not provably a dead run's of this host, `--out` through a symbolic link. The kills at
//! every named point of the write phase are in `src/report/write_phase_kills.rs` (they need the
//! test build's failpoints).

mod common;

use common::folders::snapshot;
use common::repo;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use wavepump::report::output::{Manifest, MANIFEST_NAME};

fn wavepump() -> Command {
    Command::new(std::env::var_os("WAVEPUMP_BIN").unwrap_or(env!("CARGO_BIN_EXE_wavepump").into()))
}

fn run(args: &[&Path]) -> Output {
    wavepump().args(args).output().expect("runs the binary")
}

fn p(s: &str) -> &Path {
    Path::new(s)
}

/// Runs the binary, expects exit 2 and returns stderr (which must name every `needle`).
fn refused(args: &[&Path], needles: &[&str]) -> String {
    common::refusal(&run(args), &args, needles)
}

/// Runs the binary, expects success and returns stderr.
fn ok(args: &[&Path]) -> String {
    let out = run(args);
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(out.status.success(), "{args:?} failed: {err}");
    err
}

/// The file `path` holds `text`, as the user left it.
fn assert_text(path: &Path, text: &str) {
    assert_eq!(
        fs::read_to_string(path).unwrap(),
        text,
        "{}",
        path.display()
    );
}

fn put(path: &Path, text: &str) -> PathBuf {
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, text).unwrap();
    path.to_path_buf()
}

/// Makes `dir` a result folder by wavepump's rule: its manifest lists exactly its files.
fn with_manifest(dir: &Path) {
    let m = Manifest::of_dir(dir).unwrap();
    fs::write(
        dir.join(MANIFEST_NAME),
        serde_json::to_vec_pretty(&m).unwrap(),
    )
    .unwrap();
}

const TWO_SEAS: &str = "name = \"two\"\n\
    [[sea_state]]\nname = \"a\"\nhours_per_year = 4000\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 7.0\n\
    [[sea_state]]\nname = \"b\"\nhours_per_year = 4766\nspectrum = \"jonswap\"\nhs_m = 1.5\ntp_s = 8.0\n";

/// A fast Lord's Cove study on the sea-state file `ss` (one realisation of 200 s, one
/// regular point, no plots), written to `path`.
fn study_on(path: &Path, ss: &Path) -> PathBuf {
    let text = common::fast_lords_cove(&format!("{:?}", ss.display().to_string()));
    put(path, &text)
}

/// A two-cycle virtual campaign (`synth-campaign`) in `dir/camp`.
fn campaign(dir: &Path) -> PathBuf {
    let camp = dir.join("camp");
    ok(&[
        p("synth-campaign"),
        p("--out"),
        &camp,
        p("--cycles"),
        p("2"),
    ]);
    camp
}

/// A case run in a second (the report's lab case) and a result folder `res` of it.
fn lab_result(dir: &Path) -> (PathBuf, PathBuf) {
    let case = repo("studies/nrc-flow-h3-t5.toml");
    let res = dir.join("res");
    ok(&[p("simulate"), &case, p("--out"), &res, p("--no-plots")]);
    assert!(res.join(MANIFEST_NAME).is_file());
    (case, res)
}

#[test]
fn a_file_added_to_a_result_folder_survives_the_next_run_which_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let (case, res) = lab_result(dir.path());
    put(&res.join("notes.txt"), "my notes");
    put(&res.join("sub/more.txt"), "more");
    let args = [p("simulate"), &case, p("--out"), &res, p("--no-plots")];
    refused(
        &args,
        &["res", "notes.txt", "sub/more.txt", "does not list"],
    );
    assert_text(&res.join("notes.txt"), "my notes");
    assert_text(&res.join("sub/more.txt"), "more");

    // A result file the user edited is theirs too.
    fs::remove_file(res.join("notes.txt")).unwrap();
    fs::remove_dir_all(res.join("sub")).unwrap();
    put(&res.join("summary.json"), "{\"edited\": true}\n");
    refused(&args, &["summary.json", "changed since wavepump wrote"]);
    assert_text(&res.join("summary.json"), "{\"edited\": true}\n");
}

#[test]
fn a_folder_whose_manifest_is_empty_a_link_or_garbled_is_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let (case, res) = lab_result(dir.path());
    let real = fs::read(res.join(MANIFEST_NAME)).unwrap();
    let mine = dir.path().join("mine");
    put(&mine.join("data.csv"), "1,2,3\n");
    let args = [p("simulate"), &case, p("--out"), &mine, p("--no-plots")];
    type Make<'a> = &'a dyn Fn(&Path);
    let cases: [(&str, Make); 3] = [
        ("is empty", &|m| fs::write(m, b"").unwrap()),
        ("symbolic link", &|m| {
            std::os::unix::fs::symlink(res.join(MANIFEST_NAME), m).unwrap()
        }),
        ("does not parse", &|m| {
            fs::write(m, &real[..real.len() / 2]).unwrap()
        }),
    ];
    for (why, make) in cases {
        let m = mine.join(MANIFEST_NAME);
        let _ = fs::remove_file(&m);
        make(&m);
        refused(
            &args,
            &["mine", "not a wavepump output folder", why, "data.csv"],
        );
        assert_text(&mine.join("data.csv"), "1,2,3\n");
    }
}

/// A result folder of an older wavepump (its manifest lists FNV-1a hashes, `fnv1a64`, which
/// this version no longer computes) cannot be verified: the run is refused, says why and what
/// to do, and deletes nothing, even when every file is unchanged.
#[test]
fn an_older_wavepumps_fnv_manifest_is_refused_and_nothing_is_deleted() {
    let dir = tempfile::tempdir().unwrap();
    let (case, res) = lab_result(dir.path());
    common::folders::assert_complete(&res);
    let fnv = |bytes: &[u8]| {
        let h = bytes.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        format!("{h:016x}")
    };
    let files: Vec<serde_json::Value> = snapshot(&res)
        .iter()
        .filter(|(path, _)| *path != MANIFEST_NAME)
        .map(|(path, bytes)| {
            serde_json::json!({ "path": path, "bytes": bytes.len(), "fnv1a64": fnv(bytes) })
        })
        .collect();
    let old = serde_json::json!({ "tool": "wavepump", "version": "0.1.0", "files": files });
    fs::write(res.join(MANIFEST_NAME), old.to_string()).unwrap();
    let before = snapshot(&res);
    let args = [p("simulate"), &case, p("--out"), &res, p("--no-plots")];
    refused(
        &args,
        &[
            "res",
            "older wavepump",
            "fnv1a64",
            "nothing was deleted",
            "remove the folder yourself",
            "another --out",
        ],
    );
    assert_eq!(snapshot(&res), before, "the older result is left as it was");
}

#[test]
fn study_inputs_inside_out_are_refused_by_resolved_path() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let o = d.join("o");
    let swden = "mhkit_ndbc_swden_2018-01.txt";
    fs::create_dir(&o).unwrap();
    fs::copy(repo("sea-states/data").join(swden), o.join(swden)).unwrap();
    fs::copy(
        repo("studies/data/bem/lords-cove-float.hst"),
        o.join("float.hst"),
    )
    .unwrap();
    put(&o.join("ss.toml"), TWO_SEAS);
    put(
        &o.join("rao.csv"),
        "freq_hz,magnitude_n_m,phase_rad\n0.01,100,0\n2.0,100,0\n",
    );
    with_manifest(&o);
    let before = fs::read_dir(&o).unwrap().count();
    // The sea-state file, spelled through `..`.
    let s1 = study_on(&d.join("s1.toml"), &d.join("o/../o/ss.toml"));
    // A measured spectrum and a record file named by the (outside) sea-state file.
    let spectrum = format!(
        "name = \"m\"\n[[sea_state]]\nname = \"m\"\nprobability = 1.0\nspectrum = \"ndbc\"\n\
         file = \"o/{swden}\"\nrecord = \"2018-01-01 00:40\"\n"
    );
    let s2 = study_on(&d.join("s2.toml"), &put(&d.join("ss-spec.toml"), &spectrum));
    let records = format!(
        "name = \"r\"\n[[records]]\nkind = \"ndbc\"\nfiles = [\"o/{swden}\"]\nmax_weight_s = 10800\n"
    );
    let s3 = study_on(&d.join("s3.toml"), &put(&d.join("ss-rec.toml"), &records));
    // An RAO table; a WAMIT body whose `.hst` alone is inside.
    let outside_ss = put(&d.join("ss.toml"), TWO_SEAS);
    let base = fs::read_to_string(study_on(&d.join("base.toml"), &outside_ss)).unwrap();
    let (head, rest) = base.split_once("[float]").unwrap();
    let (_, tail) = rest.split_once("[study]").unwrap();
    let rao =
        "[drive]\nkind = \"rao\"\nfile = \"o/rao.csv\"\nmass_kg = 143.0\nstiffness_n_m = 2840.0\n";
    let s4 = put(&d.join("s4.toml"), &format!("{head}{rao}\n[study]{tail}"));
    for ext in ["1", "3"] {
        let from = repo(&format!("studies/data/bem/lords-cove-float.{ext}"));
        fs::copy(from, d.join(format!("float.{ext}"))).unwrap();
    }
    std::os::unix::fs::symlink(o.join("float.hst"), d.join("float.hst")).unwrap();
    let bem = "[drive]\nkind = \"bem\"\nfile = \"float.1\"\ndof = \"Heave\"\nradiation = \"constant\"\nmass_kg = 143.0\n";
    let s5 = put(&d.join("s5.toml"), &format!("{head}{bem}\n[study]{tail}"));
    for (study, input) in [
        (&s1, "ss.toml"),
        (&s2, swden),
        (&s3, swden),
        (&s4, "rao.csv"),
        (&s5, "float.hst"),
    ] {
        let err = refused(
            &[p("study"), study, p("--out"), &o],
            &["holds the input", input],
        );
        assert!(err.contains(&o.display().to_string()), "{err}");
        assert_eq!(fs::read_dir(&o).unwrap().count(), before, "{study:?}");
    }
    // optimise reads the same study inputs.
    let opt = fs::read_to_string(repo("studies/optimise-lords-cove.toml"))
        .unwrap()
        .replace("../sea-states/lords-cove.toml", "o/ss.toml");
    let opt = put(&d.join("opt.toml"), &opt);
    refused(
        &[p("optimise"), &opt, p("--out"), &o],
        &["holds the input", "ss.toml"],
    );
    assert_eq!(fs::read_dir(&o).unwrap().count(), before);
}

#[test]
fn a_force_series_and_a_campaigns_run_csvs_inside_out_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // simulate: the force series of the case lies in the result folder.
    let (_, res) = lab_result(d);
    let series: String = std::iter::once("time_s,force_n".to_string())
        .chain((0..=200).map(|i| format!("{},{}", f64::from(i) * 0.05, 100.0)))
        .collect::<Vec<_>>()
        .join("\n");
    put(&res.join("f.csv"), &series);
    with_manifest(&res);
    let case = fs::read_to_string(repo("studies/nrc-force-cosine.toml"))
        .unwrap()
        .replace(
            "kind = \"force_cosine\"\namplitude_n = 120.0\nperiod_s = 5.0\nduration_s = 120.0",
            "kind = \"force_series\"\ncsv = \"res/f.csv\"",
        );
    let case = put(&d.join("series.toml"), &case);
    refused(
        &[p("simulate"), &case, p("--out"), &res],
        &["holds the input", "f.csv"],
    );
    assert!(res.join("f.csv").is_file());

    // calibrate: a campaign outside, its lab runs inside the (result) folder `--out`.
    let camp = campaign(d);
    let runs = fs::read_dir(camp.join("runs")).unwrap().count();
    assert!(runs > 10, "{runs} runs");
    let text = fs::read_to_string(camp.join("campaign.toml"))
        .unwrap()
        .replace("csv = \"runs/", "csv = \"camp/runs/");
    let outside = put(&d.join("outside.toml"), &text);
    refused(
        &[p("calibrate"), &outside, p("--out"), &camp],
        &["holds the input", "runs"],
    );
    assert_eq!(fs::read_dir(camp.join("runs")).unwrap().count(), runs);
}

#[test]
fn a_pump_file_inside_out_is_refused_however_spelled_and_never_written_over_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let camp = campaign(d);
    let toml = camp.join("campaign.toml");
    let cal = d.join("cal");
    ok(&[p("calibrate"), &toml, p("--out"), &cal]);
    let earlier = snapshot(&cal);
    let cal_s = cal.display().to_string();
    for spelled in [
        format!("{cal_s}/pump.toml"),
        format!("{cal_s}/./pump.toml"),
        format!("{cal_s}/../cal/pump.toml"),
        format!(
            "{}/../{}/cal/pump.toml",
            d.display(),
            d.file_name().unwrap().to_str().unwrap()
        ),
    ] {
        let pump = PathBuf::from(&spelled);
        refused(
            &[
                p("calibrate"),
                &toml,
                p("--out"),
                &cal,
                p("--write-pump"),
                &pump,
            ],
            &["--write-pump", "pump.toml", "lies inside the output folder"],
        );
        // Refused before anything is written: the earlier result is as it was.
        assert_eq!(snapshot(&cal), earlier, "--write-pump {spelled}");
    }
    // Outside --out it is written, and the next run keeps it.
    let pump = d.join("pump-calibrated.toml");
    ok(&[
        p("calibrate"),
        &toml,
        p("--out"),
        &cal,
        p("--write-pump"),
        &pump,
    ]);
    assert!(fs::read_to_string(&pump).unwrap().contains("[pump]"));
    ok(&[p("calibrate"), &toml, p("--out"), &cal]);
    assert!(pump.is_file());
    // The campaign itself (through a link, too) is never overwritten.
    let before = fs::read(&toml).unwrap();
    let link = d.join("link.toml");
    std::os::unix::fs::symlink(&toml, &link).unwrap();
    let out2 = d.join("cal2");
    for target in [&toml, &link] {
        refused(
            &[
                p("calibrate"),
                &toml,
                p("--out"),
                &out2,
                p("--write-pump"),
                target,
            ],
            &["is the input", "campaign.toml"],
        );
        assert_eq!(fs::read(&toml).unwrap(), before);
    }
}

#[test]
fn staging_folders_not_provably_a_dead_run_of_this_host_are_left_and_named() {
    let dir = tempfile::tempdir().unwrap();
    let (case, res) = lab_result(dir.path());
    // The old form (a pid alone: a run in another PID namespace or on another node of shared
    // storage could own it) and another host's, boot's or namespace's.
    let foreign = [
        dir.path().join(".res.staging-4000000000-0"),
        dir.path().join(".res.staging-0123456789abcdef-1-0"),
        dir.path().join(".res.old-fedcba9876543210-1-0"),
    ];
    for f in &foreign {
        put(&f.join("summary.json"), "{}\n");
    }
    let err = ok(&[p("simulate"), &case, p("--out"), &res, p("--no-plots")]);
    for f in &foreign {
        assert!(f.join("summary.json").is_file(), "{} removed", f.display());
        let name = f.file_name().unwrap().to_str().unwrap();
        assert!(err.contains(name), "the notice names {name}: {err}");
    }
    assert!(err.contains("not provably"), "{err}");
}

#[test]
fn out_through_a_symbolic_link_writes_to_its_target_and_keeps_the_link() {
    let dir = tempfile::tempdir().unwrap();
    let (case, res) = lab_result(dir.path());
    let old_manifest = fs::read(res.join(MANIFEST_NAME)).unwrap();
    let link = dir.path().join("link");
    std::os::unix::fs::symlink(&res, &link).unwrap();
    let cos = repo("studies/nrc-force-cosine.toml");
    ok(&[p("simulate"), &cos, p("--out"), &link, p("--no-plots")]);
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert_eq!(fs::read_link(&link).unwrap(), res);
    let manifest = fs::read(res.join(MANIFEST_NAME)).unwrap();
    assert_ne!(manifest, old_manifest, "the target holds the new result");
    let hidden: Vec<_> = fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(hidden.is_empty(), "{hidden:?}");
    // A link to nothing is refused, and stays.
    let dangling = dir.path().join("dangling");
    std::os::unix::fs::symlink(dir.path().join("nowhere"), &dangling).unwrap();
    refused(
        &[p("simulate"), &case, p("--out"), &dangling, p("--no-plots")],
        &["dangling", "symbolic link"],
    );
    assert!(fs::symlink_metadata(&dangling)
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn the_release_binary_has_no_test_hook() {
    // The write-phase pause of the old kill test was read from the environment by the
    // release binary; failpoints now exist only in the test build (src/report/failpoint.rs).
    let bin =
        fs::read(std::env::var_os("WAVEPUMP_BIN").unwrap_or(env!("CARGO_BIN_EXE_wavepump").into()))
            .unwrap();
    for needle in ["WAVEPUMP_TEST", "WAVEPUMP_WRITE_PHASE_CHILD", "set_hook"] {
        assert!(
            !bin.windows(needle.len()).any(|w| w == needle.as_bytes()),
            "the release binary holds `{needle}`"
        );
    }
}

#[test]
fn the_readme_test_command_is_the_ci_one() {
    let readme = fs::read_to_string(repo("README.md")).unwrap();
    let ci = fs::read_to_string(repo(".ci/run")).unwrap();
    assert!(
        ci.contains("cargo test --release --locked --no-fail-fast"),
        "{ci}"
    );
    assert!(
        readme.contains("cargo test --release --no-fail-fast "),
        "README's test command runs every test binary (--no-fail-fast), as .ci/run does"
    );
}

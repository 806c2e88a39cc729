//! Output-folder checks (and the small study whose folder they check) shared by the integration tests (`mod common`) and the library's
//! write-phase kill tests (`#[path]`-included there): the folder's files against its manifest,
//! hashed here with the `sha2` crate directly (not through the library's hashing code).

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The manifest's file name (`report::output::MANIFEST_NAME`).
pub const MANIFEST: &str = ".wavepump-manifest.json";

/// Every file under `dir` (relative path -> bytes).
pub fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(dir: &Path, prefix: &str, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(dir).unwrap() {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            let rel = if prefix.is_empty() {
                name
            } else {
                format!("{prefix}/{name}")
            };
            if e.path().is_dir() {
                walk(&e.path(), &rel, out);
            } else {
                out.insert(rel, fs::read(e.path()).unwrap());
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, "", &mut m);
    m
}

/// SHA-256 of `bytes`, as `sha256sum` prints it.
fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The folder is complete: its files are exactly those of its manifest, with their sizes and
/// hashes.
pub fn assert_complete(dir: &Path) {
    let snap = snapshot(dir);
    let manifest: serde_json::Value =
        serde_json::from_slice(snap.get(MANIFEST).expect("a manifest")).unwrap();
    let files = manifest["files"].as_array().expect("a list of files");
    let listed: Vec<&str> = files.iter().map(|f| f["path"].as_str().unwrap()).collect();
    let present: Vec<&str> = snap
        .keys()
        .map(String::as_str)
        .filter(|k| *k != MANIFEST)
        .collect();
    assert_eq!(listed, present, "files of {}", dir.display());
    for f in files {
        let path = f["path"].as_str().unwrap();
        let bytes = &snap[path];
        assert_eq!(f["bytes"].as_u64(), Some(bytes.len() as u64), "{path}");
        assert_eq!(f["sha256"].as_str(), Some(sha256(bytes).as_str()), "{path}");
    }
}

/// The hidden entries of `parent` (staging and old-result folders), sorted.
pub fn hidden_entries(parent: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(parent)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    v.sort();
    v
}

/// A small, fast study (a few sea states, short records) written into `dir`.
pub fn small_study(dir: &Path, seed: u64, plots: bool) -> PathBuf {
    let ss = dir.join("ss.toml");
    fs::write(
        &ss,
        "name = \"three\"\n\
         [[sea_state]]\nname = \"a\"\nhours_per_year = 4000\nspectrum = \"jonswap\"\nhs_m = 1.0\ntp_s = 7.0\n\
         [[sea_state]]\nname = \"b\"\nhours_per_year = 3000\nspectrum = \"jonswap\"\nhs_m = 1.5\ntp_s = 8.0\n\
         [[sea_state]]\nname = \"c\"\nhours_per_year = 1766\nspectrum = \"jonswap\"\nhs_m = 2.0\ntp_s = 9.0\n",
    )
    .unwrap();
    let text =
        fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("studies/lords-cove.toml"))
            .unwrap();
    let text = text
        .replace("\"../sea-states/lords-cove.toml\"", "\"ss.toml\"")
        .replace("realisations = 8", "realisations = 2")
        .replace("duration_s = 1200.0", "duration_s = 300.0")
        .replace("seed = 20260101", &format!("seed = {seed}"))
        .replace(
            "periods_s = [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 14.0]",
            "periods_s = [5.0, 8.0]",
        )
        .replace(
            "sample_time_series_s = 300.0",
            "sample_time_series_s = 100.0",
        )
        .replace("plots = true", &format!("plots = {plots}"));
    let p = dir.join(format!("study-{seed}.toml"));
    fs::write(&p, text).unwrap();
    p
}

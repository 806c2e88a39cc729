//! The rules that keep an output folder from eating user data (docs/limits.md, "Output
//! folders"): which existing folder a run may replace, which inputs and extra files must stay
//! out of it, and which leftover staging folders a run may remove.

use super::{parent_dir, sha256_file, Manifest, OutputError, MANIFEST_NAME};
use std::collections::BTreeSet;
use std::fs;
use std::io;
use std::path::{Path, PathBuf};

/// Largest manifest read [bytes] (10^5 files of about 200 bytes each is 20 MB).
const MAX_MANIFEST_BYTES: u64 = 64 << 20;
/// Most entries a replaceable folder may hold (bounded before the names are kept).
const MAX_ENTRIES: usize = 200_000;
/// Most names a refusal lists.
const NAMES_SHOWN: usize = 8;

/// `names` for a message: the first few, then how many more.
fn listing(names: &[String]) -> String {
    let shown: Vec<&str> = names.iter().take(NAMES_SHOWN).map(String::as_str).collect();
    match names.len().saturating_sub(NAMES_SHOWN) {
        0 => shown.join(", "),
        more => format!("{} and {more} more", shown.join(", ")),
    }
}

/// Every entry under `dir`, not following symbolic links: files, links and other non-folders
/// by `/`-separated relative path, empty folders as `path/`.
fn entries(dir: &Path, prefix: &str, out: &mut Vec<String>) -> Result<(), String> {
    let read = fs::read_dir(dir).map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
    let mut any = false;
    for entry in read {
        let entry = entry.map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        any = true;
        let name = entry.file_name().to_string_lossy().into_owned();
        let rel = if prefix.is_empty() {
            name
        } else {
            format!("{prefix}/{name}")
        };
        let kind = entry
            .file_type()
            .map_err(|e| format!("cannot read {}: {e}", entry.path().display()))?;
        if kind.is_dir() {
            entries(&entry.path(), &rel, out)?;
        } else {
            out.push(rel);
        }
        if out.len() > MAX_ENTRIES {
            return Err(format!(
                "holds more than {MAX_ENTRIES} entries: not a wavepump output folder"
            ));
        }
    }
    if !any && !prefix.is_empty() {
        out.push(format!("{prefix}/"));
    }
    Ok(())
}

/// Why a folder's manifest does not let a run replace the folder.
#[derive(Debug, PartialEq)]
enum Unreadable {
    /// An older wavepump wrote it (FNV-1a hashes): the files cannot be checked against it.
    Fnv,
    /// It is missing or not a wavepump manifest (the reason).
    Bad(String),
}

impl From<String> for Unreadable {
    fn from(why: String) -> Self {
        Unreadable::Bad(why)
    }
}

impl From<&str> for Unreadable {
    fn from(why: &str) -> Self {
        Unreadable::Bad(why.into())
    }
}

/// The manifest of `target`, which must be a regular file (not a link), not empty, not
/// oversized, and parse as a wavepump manifest. Otherwise what is wrong with it.
fn read_manifest(target: &Path) -> Result<Manifest, Unreadable> {
    let path = target.join(MANIFEST_NAME);
    let meta = match fs::symlink_metadata(&path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Err("is missing".into()),
        Err(e) => return Err(format!("cannot be read: {e}").into()),
    };
    if meta.file_type().is_symlink() {
        return Err("is a symbolic link, not a manifest wavepump wrote".into());
    }
    if !meta.is_file() {
        return Err("is not a regular file".into());
    }
    if meta.len() == 0 {
        return Err("is empty".into());
    }
    if meta.len() > MAX_MANIFEST_BYTES {
        return Err(format!(
            "has {} bytes, above the {MAX_MANIFEST_BYTES} of any manifest wavepump writes",
            meta.len()
        )
        .into());
    }
    let bytes = fs::read(&path).map_err(|e| format!("cannot be read: {e}"))?;
    if is_fnv_manifest(&bytes) {
        return Err(Unreadable::Fnv);
    }
    let manifest: Manifest =
        serde_json::from_slice(&bytes).map_err(|e| format!("does not parse ({e})"))?;
    if manifest.tool != "wavepump" {
        return Err(format!("names the tool `{}`", manifest.tool).into());
    }
    Ok(manifest)
}

/// The manifest `bytes` are an older wavepump's: the tool `wavepump` and a file entry with
/// an `fnv1a64` hash (the format before SHA-256).
fn is_fnv_manifest(bytes: &[u8]) -> bool {
    let Ok(doc) = serde_json::from_slice::<serde_json::Value>(bytes) else {
        return false;
    };
    let files = doc.get("files").and_then(|f| f.as_array());
    doc.get("tool").and_then(|t| t.as_str()) == Some("wavepump")
        && files.is_some_and(|f| f.iter().any(|e| e.get("fnv1a64").is_some()))
}

/// Ok when the existing `target` is a folder a run may replace: empty, or holding exactly the
/// files its manifest lists, unchanged (sizes and hashes), and writable. Returns the manifest
/// (None for an empty folder), else the reason, naming the files that are not the run's.
pub(super) fn check_replaceable(target: &Path) -> Result<Option<Manifest>, String> {
    let meta = fs::symlink_metadata(target).map_err(|e| format!("cannot read it: {e}"))?;
    if !meta.is_dir() {
        return Err("exists and is not a folder".into());
    }
    let mut present = Vec::new();
    entries(target, "", &mut present)?;
    present.retain(|p| p != MANIFEST_NAME);
    let has_manifest = fs::symlink_metadata(target.join(MANIFEST_NAME)).is_ok();
    if present.is_empty() && !has_manifest {
        check_writable(target)?;
        return Ok(None);
    }
    let manifest = read_manifest(target).map_err(|why| match why {
        Unreadable::Fnv => format!(
            "is an output folder of an older wavepump: its {MANIFEST_NAME} lists FNV-1a hashes \
             (`fnv1a64`), which this version no longer computes, so it cannot tell whether the \
             files are still the ones wavepump wrote; nothing was deleted: remove the folder \
             yourself (moving out any file to keep), or give another --out"
        ),
        Unreadable::Bad(why) => format!(
            "is not a wavepump output folder: its {MANIFEST_NAME} {why}; it holds {}: give a \
             new or empty folder, or remove it first",
            listing(&present)
        ),
    })?;
    let listed: BTreeSet<&str> = manifest.files.iter().map(|f| f.path.as_str()).collect();
    let extra: Vec<String> = present
        .iter()
        .filter(|p| !listed.contains(p.as_str()))
        .cloned()
        .collect();
    if !extra.is_empty() {
        return Err(format!(
            "holds {} file(s) its {MANIFEST_NAME} does not list: {}; files added to a result \
             folder are never deleted: move them out, or give another --out",
            extra.len(),
            listing(&extra)
        ));
    }
    let present: BTreeSet<&str> = present.iter().map(String::as_str).collect();
    let missing: Vec<String> = listed
        .iter()
        .filter(|p| !present.contains(*p))
        .map(|p| p.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "lacks {} file(s) its {MANIFEST_NAME} lists: {}; it is not the folder wavepump \
             wrote: remove it or give another --out",
            missing.len(),
            listing(&missing)
        ));
    }
    check_unchanged(target, &manifest)?;
    check_writable(target)?;
    Ok(Some(manifest))
}

/// Every file of `manifest` under `target` has its listed size and hash.
fn check_unchanged(target: &Path, manifest: &Manifest) -> Result<(), String> {
    let mut changed = Vec::new();
    for f in &manifest.files {
        let (bytes, hash) =
            sha256_file(&target.join(&f.path)).map_err(|e| format!("cannot read it: {e}"))?;
        if bytes != f.bytes || hash != f.sha256 {
            changed.push(f.path.clone());
        }
    }
    if changed.is_empty() {
        return Ok(());
    }
    Err(format!(
        "holds {} file(s) changed since wavepump wrote them: {}; an edited result is never \
         deleted: move it out, or give another --out",
        changed.len(),
        listing(&changed)
    ))
}

/// The folder can be written into (permission bits do not tell the whole story: owner, ACLs,
/// read-only mounts): a probe file is created and removed.
fn check_writable(target: &Path) -> Result<(), String> {
    let meta = fs::metadata(target).map_err(|e| format!("cannot read it: {e}"))?;
    if meta.permissions().readonly() {
        return Err("the folder is read-only".into());
    }
    let probe = target.join(format!(".wavepump-probe-{}", std::process::id()));
    fs::write(&probe, b"").map_err(|e| format!("cannot write into it: {e}"))?;
    let _ = fs::remove_file(&probe);
    Ok(())
}

/// `path` with every part that exists resolved (symbolic links, `.`, `..`): the longest
/// existing ancestor canonicalised, the missing rest appended. A `..` after a missing folder
/// cannot be resolved and is refused.
pub(crate) fn resolve(path: &Path) -> io::Result<PathBuf> {
    if let Ok(p) = fs::canonicalize(path) {
        return Ok(p);
    }
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{}: `..` after a folder that does not exist",
                path.display()
            ),
        )
    })?;
    Ok(resolve(parent_dir(path))?.join(name))
}

/// The resolved `input` if it lies inside the resolved folder `target` (or is it).
pub(super) fn inside(target: &Path, input: &Path) -> Result<Option<PathBuf>, OutputError> {
    let i = resolve(input).map_err(|e| OutputError::io(input, e))?;
    Ok(i.starts_with(target).then_some(i))
}

/// This host, boot and PID namespace: the first 16 hex digits of the SHA-256 of the boot id,
/// the host name and the PID namespace of `/proc`. None where they cannot be read: then no staging folder is
/// ever provably a dead run's, and none is removed.
pub(super) fn run_domain() -> Option<&'static str> {
    static DOMAIN: std::sync::OnceLock<Option<String>> = std::sync::OnceLock::new();
    DOMAIN
        .get_or_init(|| {
            let boot = fs::read_to_string("/proc/sys/kernel/random/boot_id").ok()?;
            let host = fs::read_to_string("/proc/sys/kernel/hostname").ok()?;
            let pidns = fs::read_link("/proc/self/ns/pid").ok()?;
            let mut key = format!("{}\0{}\0", boot.trim(), host.trim()).into_bytes();
            key.extend_from_slice(pidns.to_string_lossy().as_bytes());
            Some(crate::content_hash::sha256_hex(&key)[..16].to_string())
        })
        .as_deref()
}

/// The domain part of staging names (`unknown` where [`run_domain`] is None).
pub(super) fn domain_tag() -> &'static str {
    run_domain().unwrap_or("unknown")
}

/// Removes the staging and old-result folders `.<name><tag><domain>-<pid>-<n>` in `parent`
/// that are provably dead runs' of this host, boot and PID namespace (the domain is ours and
/// the process is gone). Returns a notice for every other such folder, which is left.
pub(super) fn remove_dead_staging(parent: &Path, name: &str, tags: &[&str]) -> Vec<String> {
    let Ok(read) = fs::read_dir(parent) else {
        return Vec::new();
    };
    let prefix = format!(".{name}");
    let mut notices = Vec::new();
    for entry in read.flatten() {
        let file = entry.file_name().to_string_lossy().into_owned();
        let Some(tail) = file
            .strip_prefix(&prefix)
            .and_then(|rest| tags.iter().find_map(|t| rest.strip_prefix(t)))
        else {
            continue;
        };
        let mut parts = tail.splitn(3, '-');
        let (domain, pid) = (
            parts.next(),
            parts.next().and_then(|p| p.parse::<u32>().ok()),
        );
        let why = match (run_domain(), domain, pid) {
            (Some(ours), Some(d), Some(pid)) if d == ours => {
                if Path::new(&format!("/proc/{pid}")).exists() {
                    format!("its run (process {pid}) is alive")
                } else if fs::remove_dir_all(entry.path()).is_ok() {
                    continue;
                } else {
                    "it could not be removed".into()
                }
            }
            _ => "it is not provably a dead run's of this host, boot and PID namespace".into(),
        };
        notices.push(format!(
            "left {}: {why}; remove it by hand once no run writes there",
            entry.path().display()
        ));
    }
    notices
}

/// Removes the old result `old` (swapped out of the target): the files its manifest lists,
/// then its folders, which must then be empty. Anything else (added while the run computed)
/// is left, renamed to `kept` so that no later run takes it for a staging folder; the notice
/// says so. Never fails: the new result is already in place.
pub(super) fn remove_old(old: &Path, manifest: Option<&Manifest>, kept: &Path) -> Option<String> {
    let mut dirs = BTreeSet::new();
    let listed = manifest.map_or(&[][..], |m| &m.files[..]);
    for rel in listed
        .iter()
        .map(|f| f.path.as_str())
        .chain(manifest.map(|_| MANIFEST_NAME))
    {
        let _ = fs::remove_file(old.join(rel));
        let mut dir = Path::new(rel).parent();
        while let Some(d) = dir.filter(|d| !d.as_os_str().is_empty()) {
            dirs.insert(d.to_path_buf());
            dir = d.parent();
        }
    }
    // Deepest first; a folder that is not empty stays.
    let mut dirs: Vec<PathBuf> = dirs.into_iter().collect();
    dirs.sort_by_key(|d| std::cmp::Reverse(d.components().count()));
    for d in dirs {
        let _ = fs::remove_dir(old.join(d));
    }
    if fs::remove_dir(old).is_ok() {
        return None;
    }
    let mut left = Vec::new();
    let _ = entries(old, "", &mut left);
    let place = if fs::rename(old, kept).is_ok() {
        kept
    } else {
        old
    };
    Some(format!(
        "kept the old result's leftovers in {}: files added while the run computed ({})",
        place.display(),
        listing(&left)
    ))
}

#[cfg(test)]
mod tests {
    use super::super::{OutputFolder, MANIFEST_NAME};
    use super::*;

    #[test]
    fn a_path_through_a_missing_folder_resolves_only_without_dotdot() {
        let dir = tempfile::tempdir().unwrap();
        let real = fs::canonicalize(dir.path()).unwrap();
        let made = resolve(&dir.path().join("a/./b/../c")).unwrap_err();
        assert!(made.to_string().contains("`..` after a folder"), "{made}");
        assert_eq!(
            resolve(&dir.path().join("new/x.toml")).unwrap(),
            real.join("new/x.toml")
        );
        fs::create_dir(dir.path().join("a")).unwrap();
        assert_eq!(
            resolve(&dir.path().join("a/../a/./y")).unwrap(),
            real.join("a/y")
        );
    }

    #[test]
    fn a_file_added_while_the_run_computes_stops_the_commit_and_survives() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("res");
        let first = OutputFolder::begin(&out).unwrap();
        fs::write(first.path().join("a.csv"), "1\n").unwrap();
        first.commit().unwrap();
        let second = OutputFolder::begin(&out).unwrap();
        fs::write(second.path().join("a.csv"), "2\n").unwrap();
        fs::write(out.join("late.txt"), "mine").unwrap();
        let err = second.commit().unwrap_err().to_string();
        assert!(
            err.contains("late.txt") && err.contains("does not list"),
            "{err}"
        );
        assert_eq!(fs::read_to_string(out.join("a.csv")).unwrap(), "1\n");
        assert_eq!(fs::read_to_string(out.join("late.txt")).unwrap(), "mine");
        let names: Vec<String> = fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            ["res"],
            "the refused run's staging folder is removed"
        );
    }

    #[test]
    fn removing_an_old_result_keeps_what_its_manifest_does_not_list() {
        let dir = tempfile::tempdir().unwrap();
        let old = dir.path().join("old");
        fs::create_dir_all(old.join("runs")).unwrap();
        fs::write(old.join("runs/r.csv"), "x").unwrap();
        fs::write(old.join("s.json"), "{}").unwrap();
        let manifest = Manifest::of_dir(&old).unwrap();
        fs::write(old.join(MANIFEST_NAME), "{}").unwrap();
        assert_eq!(
            remove_old(&old, Some(&manifest), &dir.path().join("k")),
            None
        );
        assert!(!old.exists());

        fs::create_dir_all(old.join("runs")).unwrap();
        fs::write(old.join("runs/r.csv"), "x").unwrap();
        fs::write(old.join("runs/mine.txt"), "mine").unwrap();
        let kept = dir.path().join("kept");
        let note = remove_old(&old, Some(&manifest), &kept).expect("a notice");
        assert!(
            note.contains("runs/mine.txt") && note.contains("kept"),
            "{note}"
        );
        assert_eq!(
            fs::read_to_string(kept.join("runs/mine.txt")).unwrap(),
            "mine"
        );
        assert!(!kept.join("runs/r.csv").exists());
    }

    #[test]
    fn only_this_domains_dead_runs_staging_folders_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        let ours = run_domain().expect("Linux has a boot id, a host name and a PID namespace");
        let alive = std::process::id();
        let names = [
            format!(".res.staging-{ours}-4000000000-0"),
            format!(".res.staging-{ours}-{alive}-0"),
            ".res.staging-4000000000-0".to_string(),
            ".res.old-0000000000000000-4000000000-0".to_string(),
            ".other.staging-0-0".to_string(),
        ];
        for n in &names {
            fs::create_dir(dir.path().join(n)).unwrap();
        }
        let notices = remove_dead_staging(dir.path(), "res", &[".staging-", ".old-"]);
        assert!(!dir.path().join(&names[0]).exists(), "a dead run of ours");
        for n in &names[1..] {
            assert!(dir.path().join(n).exists(), "{n} left");
        }
        assert_eq!(notices.len(), 3, "{notices:?}");
        assert!(
            notices[..].iter().any(|n| n.contains("is alive")),
            "{notices:?}"
        );
    }
}

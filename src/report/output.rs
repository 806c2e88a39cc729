//! Atomic output files: nothing this module writes is ever left half-written.
//!
//! Every writer renders its content to memory first and then calls [`write_atomic`], which
//! writes a temporary file in the target's directory, flushes it to disk (`fsync`) and renames
//! it over the target. A reader therefore sees either the old file or the complete new one, and
//! a failed write leaves neither a temporary file nor a (partial) target behind.

use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;

use super::failpoint::{self, Failpoint};

pub use crate::error::OutputError;

mod guard;
pub(crate) use guard::resolve;

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// The directory that will hold `path` (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Creates a new, uniquely named temporary file beside `path`. The name starts with a dot,
/// contains the target's file name, the process id and a counter, and ends with `suffix`
/// (so that encoders which pick a format from the extension still work).
pub(crate) fn create_temp_beside(
    path: &Path,
    suffix: &str,
) -> Result<(PathBuf, File), OutputError> {
    let file_name = path.file_name().ok_or_else(|| OutputError::InvalidPath {
        path: path.to_path_buf(),
        reason: "the path has no file name".into(),
    })?;
    let dir = parent_dir(path);
    let pid = std::process::id();
    loop {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = std::ffi::OsString::from(".");
        name.push(file_name);
        name.push(format!(".tmp-{pid}-{n}{suffix}"));
        let tmp = dir.join(name);
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, f)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(OutputError::io(&tmp, e)),
        }
    }
}

/// Flushes `tmp` to disk, renames it to `path` and syncs the directory entry. On failure the
/// temporary file is removed. `tmp` must be in the same directory as `path`.
pub(crate) fn commit_temp(tmp: &Path, path: &Path) -> Result<(), OutputError> {
    let result = (|| {
        File::open(tmp)
            .and_then(|f| f.sync_all())
            .map_err(|e| OutputError::io(tmp, e))?;
        fs::rename(tmp, path).map_err(|e| OutputError::io(path, e))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = fs::remove_file(tmp);
        return result;
    }
    sync_dir(parent_dir(path));
    failpoint::hit(Failpoint::FileCommitted);
    Ok(())
}

/// Best-effort sync of a directory so that a rename survives a crash (no-op where directories
/// cannot be opened, e.g. on Windows).
fn sync_dir(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
    #[cfg(not(unix))]
    let _ = dir;
}

/// Writes `bytes` to `path` atomically: a temporary file in the same directory is written,
/// fsynced and renamed over `path`. The parent directory must exist (see [`ensure_dir`]).
/// On error the target is left untouched (not created if it did not exist) and no temporary
/// file remains.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    let (tmp, mut file) = create_temp_beside(path, "")?;
    let written = file
        .write_all(bytes)
        .and_then(|_| file.sync_all())
        .map_err(|e| OutputError::io(&tmp, e));
    drop(file);
    if let Err(e) = written {
        let _ = fs::remove_file(&tmp);
        return Err(e);
    }
    commit_temp(&tmp, path)
}

/// Writes the table of `rows` (a row type of [`super::rows`]: header = its fields, also
/// without rows) to `path` atomically.
pub(crate) fn write_csv<R: Serialize + Default>(
    path: &Path,
    rows: impl IntoIterator<Item = R>,
) -> Result<(), OutputError> {
    let bytes = super::rows::table_bytes(rows, path)?;
    write_atomic(path, &bytes)
}

/// Writes a table whose header is data (`header`, e.g. a matrix's column centres) and whose
/// rows are `rows` (row types of [`super::rows`]), to `path` atomically.
pub(crate) fn write_csv_with_header<R: Serialize>(
    path: &Path,
    header: &[String],
    rows: impl IntoIterator<Item = R>,
) -> Result<(), OutputError> {
    let bytes = super::rows::encode(Some(header), rows, path)?;
    write_atomic(path, &bytes)
}

/// Serialises `value` as pretty-printed JSON (with a trailing newline) and writes it to `path`
/// atomically.
pub fn write_json_atomic<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<(), OutputError> {
    let mut bytes = serde_json::to_vec_pretty(value).map_err(|source| OutputError::Json {
        path: path.to_path_buf(),
        source,
    })?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}

/// Creates directory `path` and its parents if needed. Fails if `path` exists but is not a
/// directory.
pub fn ensure_dir(path: &Path) -> Result<(), OutputError> {
    if path.exists() && !path.is_dir() {
        return Err(OutputError::InvalidPath {
            path: path.to_path_buf(),
            reason: "exists and is not a directory".into(),
        });
    }
    fs::create_dir_all(path).map_err(|e| OutputError::io(path, e))
}

/// Formats an `f64` for output with full precision: Rust's shortest representation that
/// round-trips exactly (`{}`), e.g. `0.1`, `-2.5e-7` is written as `-0.00000025`.
/// Non-finite values are written as `NaN`, `inf` and `-inf`.
pub fn format_f64(v: f64) -> String {
    format!("{v}")
}

/// An in-memory CSV table (header plus rows) written atomically with [`CsvTable::write_atomic`].
///
/// ```
/// use wavepump::report::output::CsvTable;
/// let mut t = CsvTable::new(vec!["t [s]".into(), "x [m]".into()]);
/// t.push_row(&[0.0, 0.1]).unwrap();
/// assert!(t.push_row(&[1.0]).is_err());
/// assert_eq!(t.to_csv_string().unwrap(), "t [s],x [m]\n0,0.1\n");
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct CsvTable {
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl CsvTable {
    /// An empty table with the column names `columns`.
    pub fn with_columns(columns: &[&str]) -> Self {
        Self::new(columns.iter().map(|c| c.to_string()).collect())
    }

    /// A table with the given column names and no rows.
    pub fn new(header: Vec<String>) -> Self {
        CsvTable {
            header,
            rows: Vec::new(),
        }
    }

    /// The column names.
    pub fn header(&self) -> &[String] {
        &self.header
    }

    /// Number of data rows (the header is not counted).
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when there are no data rows.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    fn check_width(&self, got: usize) -> Result<(), OutputError> {
        if got != self.header.len() {
            return Err(OutputError::RowWidth {
                row: self.rows.len(),
                expected: self.header.len(),
                got,
            });
        }
        Ok(())
    }

    /// Appends a row of numbers, formatted with [`format_f64`]. Rejects (and does not add) a
    /// row whose width differs from the header's.
    pub fn push_row(&mut self, values: &[f64]) -> Result<(), OutputError> {
        self.check_width(values.len())?;
        self.rows
            .push(values.iter().map(|&v| format_f64(v)).collect());
        Ok(())
    }

    /// Appends a row of already formatted fields (for mixed text/number rows; format numbers
    /// with [`format_f64`]). Rejects a row whose width differs from the header's.
    pub fn push_record(&mut self, fields: Vec<String>) -> Result<(), OutputError> {
        self.check_width(fields.len())?;
        self.rows.push(fields);
        Ok(())
    }

    fn encode(&self, path: &Path) -> Result<Vec<u8>, OutputError> {
        super::rows::encode(Some(&self.header), &self.rows, path)
    }

    /// The whole table as CSV text (RFC 4180 quoting, `\n` line ends).
    pub fn to_csv_string(&self) -> Result<String, OutputError> {
        let bytes = self.encode(Path::new("<memory>"))?;
        Ok(String::from_utf8(bytes).expect("CSV built from Strings is UTF-8"))
    }

    /// Writes the table to `path` atomically (see [`write_atomic`]).
    pub fn write_atomic(&self, path: &Path) -> Result<(), OutputError> {
        let bytes = self.encode(path)?;
        write_atomic(path, &bytes)
    }
}

/// A CSV file written row by row straight to disk (for tables with a row per record, which
/// would otherwise be held whole in memory), with the guarantees of [`write_atomic`]: rows go
/// to a temporary file beside the target, and only [`CsvFile::commit`] fsyncs and renames it
/// over the target. Dropped without a commit (an error on the way), it removes the temporary
/// file and leaves the target untouched. The bytes equal [`CsvTable`]'s for the same rows.
///
/// ```
/// use wavepump::report::output::CsvFile;
/// let dir = std::env::temp_dir().join(format!("wavepump-csvfile-doc-{}", std::process::id()));
/// std::fs::create_dir_all(&dir).unwrap();
/// let path = dir.join("t.csv");
/// let mut f = CsvFile::create(&path, &["t [s]", "x [m]"]).unwrap();
/// f.write_row(&[0.0, 0.1]).unwrap();
/// assert!(f.write_row(&[1.0]).is_err());
/// f.commit().unwrap();
/// assert_eq!(std::fs::read_to_string(&path).unwrap(), "t [s],x [m]\n0,0.1\n");
/// std::fs::remove_dir_all(&dir).unwrap();
/// ```
pub struct CsvFile {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<csv::Writer<io::BufWriter<File>>>,
    width: usize,
    rows: usize,
}

impl CsvFile {
    /// Starts `path` (its directory must exist) with the header `header`.
    pub fn create<S: AsRef<str>>(path: &Path, header: &[S]) -> Result<Self, OutputError> {
        let mut f = Self::start(path, b"", header.len())?;
        f.write_fields(header.iter().map(|h| h.as_ref()))?;
        f.rows = 0;
        Ok(f)
    }

    /// Starts `path` (its directory must exist) with the header of the row type `R` (its
    /// fields, see [`crate::report::rows`]); rows are added with [`CsvFile::serialize`].
    pub(crate) fn for_rows<R: Serialize + Default>(path: &Path) -> Result<Self, OutputError> {
        let header = super::rows::header_of::<R>(path)?;
        Self::start(path, &header, 0)
    }

    /// The temporary file beside `path`, `head` written, and a row writer of `width` fields.
    fn start(path: &Path, head: &[u8], width: usize) -> Result<Self, OutputError> {
        let (tmp, file) = create_temp_beside(path, "")?;
        let mut buf = io::BufWriter::new(file);
        let written = buf.write_all(head).map_err(|e| OutputError::io(&tmp, e));
        if let Err(e) = written {
            drop(buf);
            let _ = fs::remove_file(&tmp);
            return Err(e);
        }
        let writer = csv::WriterBuilder::new()
            .has_headers(false)
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(buf);
        Ok(CsvFile {
            path: path.to_path_buf(),
            tmp,
            writer: Some(writer),
            width,
            rows: 0,
        })
    }

    /// Appends the row `row` (a row type of [`crate::report::rows`], the type the file was
    /// started [`CsvFile::for_rows`] with).
    pub(crate) fn serialize<R: Serialize>(&mut self, row: &R) -> Result<(), OutputError> {
        let w = self.writer.as_mut().expect("writer present until commit");
        w.serialize(row).map_err(|source| OutputError::Csv {
            path: self.path.clone(),
            source,
        })?;
        self.rows += 1;
        Ok(())
    }

    fn write_fields<I, T>(&mut self, fields: I) -> Result<(), OutputError>
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        let w = self.writer.as_mut().expect("writer present until commit");
        w.write_record(fields).map_err(|source| OutputError::Csv {
            path: self.path.clone(),
            source,
        })?;
        self.rows += 1;
        Ok(())
    }

    /// Appends a row of numbers, formatted with [`format_f64`]; a row whose width differs
    /// from the header's is refused (and not written).
    pub fn write_row(&mut self, values: &[f64]) -> Result<(), OutputError> {
        self.check_width(values.len())?;
        self.write_fields(values.iter().map(|&v| format_f64(v)))
    }

    /// Appends a row of already formatted fields (numbers formatted with [`format_f64`]).
    pub fn write_record<S: AsRef<str>>(&mut self, fields: &[S]) -> Result<(), OutputError> {
        self.check_width(fields.len())?;
        self.write_fields(fields.iter().map(|f| f.as_ref()))
    }

    fn check_width(&self, got: usize) -> Result<(), OutputError> {
        if got != self.width {
            return Err(OutputError::RowWidth {
                row: self.rows,
                expected: self.width,
                got,
            });
        }
        Ok(())
    }

    /// Flushes the rows to disk and renames the file over the target.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let w = self.writer.take().expect("writer present until commit");
        let tmp = &self.tmp;
        let flushed = w
            .into_inner()
            .map_err(|e| OutputError::io(tmp, e.into_error()))
            .and_then(|b| {
                b.into_inner()
                    .map_err(|e| OutputError::io(tmp, e.into_error()))
            })
            .and_then(|file| file.sync_all().map_err(|e| OutputError::io(tmp, e)));
        if let Err(e) = flushed {
            let _ = fs::remove_file(tmp);
            return Err(e);
        }
        commit_temp(tmp, &self.path)
    }
}

impl Drop for CsvFile {
    fn drop(&mut self) {
        if self.writer.take().is_some() {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// The name of the manifest every committed [`OutputFolder`] holds: the files of the run with
/// their sizes and SHA-256 hashes (`sha256sum` prints the same hex). It also marks the folder
/// as a wavepump output folder that a later run may replace (`docs/limits.md`).
pub const MANIFEST_NAME: &str = ".wavepump-manifest.json";

/// One file of a [`Manifest`].
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ManifestEntry {
    /// Path relative to the output folder, `/`-separated.
    pub path: String,
    pub bytes: u64,
    /// SHA-256 of the content, 64 lower-case hex digits (`sha256sum PATH`).
    pub sha256: String,
}

/// The completion manifest of an output folder (written last, see [`OutputFolder::commit`]).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Manifest {
    pub tool: String,
    pub version: String,
    pub files: Vec<ManifestEntry>,
}

/// Size and SHA-256 of the file `path`, read in pieces.
fn sha256_file(path: &Path) -> Result<(u64, String), OutputError> {
    let file = File::open(path).map_err(|e| OutputError::io(path, e))?;
    crate::content_hash::sha256_stream(file).map_err(|e| OutputError::io(path, e))
}

impl Manifest {
    /// The manifest of the files under `dir` (sorted by path; the manifest itself excluded).
    pub fn of_dir(dir: &Path) -> Result<Manifest, OutputError> {
        let mut files = Vec::new();
        collect_files(dir, "", &mut files)?;
        files.sort_by(|a, b| a.path.cmp(&b.path));
        Ok(Manifest {
            tool: "wavepump".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            files,
        })
    }
}

fn collect_files(
    dir: &Path,
    prefix: &str,
    out: &mut Vec<ManifestEntry>,
) -> Result<(), OutputError> {
    for entry in fs::read_dir(dir).map_err(|e| OutputError::io(dir, e))? {
        let entry = entry.map_err(|e| OutputError::io(dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let rel = if prefix.is_empty() {
            name.clone()
        } else {
            format!("{prefix}/{name}")
        };
        let path = entry.path();
        if path.is_dir() {
            collect_files(&path, &rel, out)?;
        } else if rel != MANIFEST_NAME {
            let (bytes, sha256) = sha256_file(&path)?;
            out.push(ManifestEntry {
                path: rel,
                bytes,
                sha256,
            });
        }
    }
    Ok(())
}

/// An output folder written as a transaction.
///
/// [`OutputFolder::begin`] checks that the target can be written (before any computation, so
/// a bad `--out` is refused at once with its own name) and creates a hidden staging folder
/// beside it; the writers write into [`OutputFolder::path`]; [`OutputFolder::commit`] writes
/// the [`Manifest`] last and swaps the staging folder in (an atomic exchange on Linux), then
/// removes the old result. A reader therefore sees the complete old result or the complete new
/// one, never new files beside old ones; a run that fails or is dropped before the commit
/// removes its staging folder, and one that is killed leaves only a hidden staging folder that
/// the next run into the same target removes once it is provably a dead run's (this host,
/// boot and PID namespace, its process gone).
///
/// Nothing a user put there is deleted: an existing target is replaced only when it is empty
/// or holds exactly the unchanged files its manifest lists (otherwise the run is refused,
/// naming the files that are not its own), and [`OutputFolder::begin_for`] refuses a target
/// that holds one of the run's inputs. A target that is a symbolic link is written through:
/// the folder it points to is replaced, the link stays.
#[derive(Debug)]
pub struct OutputFolder {
    /// The folder replaced (a symbolic link's target resolved).
    target: PathBuf,
    /// `target` with every existing part resolved, for the inside-checks.
    resolved: PathBuf,
    staging: PathBuf,
    committed: bool,
}

const STAGING_TAG: &str = ".staging-";
const OLD_TAG: &str = ".old-";
const KEPT_TAG: &str = ".kept-";

/// Prints the notices of an output folder (staging folders left, leftovers kept).
fn notify(notices: impl IntoIterator<Item = String>) {
    for n in notices {
        eprintln!("note: {n}");
    }
}

impl OutputFolder {
    /// Checks `target` and creates the staging folder beside it (see the type's docs).
    pub fn begin(target: &Path) -> Result<OutputFolder, OutputError> {
        Self::begin_for(target, &[] as &[&Path])
    }

    /// [`OutputFolder::begin`], refusing a target that holds one of the run's `inputs`, by
    /// resolved path (the swap would delete it: a campaign's run CSVs, a sea-state file, ...).
    pub fn begin_for<P: AsRef<Path>>(
        target: &Path,
        inputs: &[P],
    ) -> Result<OutputFolder, OutputError> {
        let invalid = |reason: String| OutputError::InvalidPath {
            path: target.to_path_buf(),
            reason,
        };
        let real = through_link(target).map_err(invalid)?;
        let name = real
            .file_name()
            .filter(|n| *n != "." && *n != "..")
            .ok_or_else(|| {
                invalid("the output folder needs a name of its own (not `.` or `..`)".into())
            })?
            .to_string_lossy()
            .into_owned();
        let resolved = resolve(&real).map_err(|e| invalid(e.to_string()))?;
        let mut folder = OutputFolder {
            target: real,
            resolved,
            staging: PathBuf::new(),
            committed: true,
        };
        folder.refuse_inputs(inputs)?;
        if fs::symlink_metadata(&folder.target).is_ok() {
            guard::check_replaceable(&folder.target).map_err(invalid)?;
        }
        let parent = parent_dir(&folder.target);
        fs::create_dir_all(parent).map_err(|e| {
            invalid(format!(
                "cannot create its parent folder {}: {e}",
                parent.display()
            ))
        })?;
        notify(guard::remove_dead_staging(
            parent,
            &name,
            &[STAGING_TAG, OLD_TAG],
        ));
        let staging = parent.join(format!(".{name}{STAGING_TAG}{}", unique_tail()));
        fs::create_dir(&staging).map_err(|e| {
            invalid(format!(
                "cannot write beside it in {}: {e}",
                parent.display()
            ))
        })?;
        folder.staging = staging;
        folder.committed = false;
        Ok(folder)
    }

    /// Refuses every one of `inputs` that lies inside the target, by resolved path (for inputs
    /// known only after the run started, e.g. the study a merge's shards name). The error
    /// names the input.
    pub fn refuse_inputs<P: AsRef<Path>>(&self, inputs: &[P]) -> Result<(), OutputError> {
        for input in inputs.iter().map(AsRef::as_ref) {
            if guard::inside(&self.resolved, input)?.is_some() {
                return Err(OutputError::InvalidPath {
                    path: self.target.clone(),
                    reason: format!(
                        "holds the input {}; the new result would replace it: choose another \
                         folder",
                        input.display()
                    ),
                });
            }
        }
        Ok(())
    }

    /// Checks an extra file the run writes beside its result (e.g. `calibrate --write-pump`).
    /// Refused, by resolved path, when it lies inside the target however it is spelled
    /// (`cal/../cal/pump.toml`, an absolute path, a link: the target is replaced as a whole by
    /// each run, so a file there would not outlive the next one) or is one of `inputs`.
    pub fn check_extra_file<P: AsRef<Path>>(
        &self,
        path: &Path,
        inputs: &[P],
    ) -> Result<(), OutputError> {
        let invalid = |reason: String| OutputError::InvalidPath {
            path: path.to_path_buf(),
            reason,
        };
        let resolved = resolve(path).map_err(|e| invalid(e.to_string()))?;
        for input in inputs.iter().map(AsRef::as_ref) {
            if resolve(input).is_ok_and(|i| i == resolved) {
                return Err(invalid(format!(
                    "is the input {}: writing it would overwrite that file",
                    input.display()
                )));
            }
        }
        match resolved.strip_prefix(&self.resolved) {
            Ok(rel) if rel.as_os_str().is_empty() => {
                Err(invalid("is the output folder itself".into()))
            }
            Ok(_) => Err(invalid(format!(
                "lies inside the output folder {}, which each run replaces as a whole: write \
                 the file outside it",
                self.target.display()
            ))),
            Err(_) => Ok(()),
        }
    }

    /// The folder the writers write into (the staging folder until [`OutputFolder::commit`]).
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// The final output folder (a symbolic link given as `--out` resolved).
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Writes the manifest and swaps the staging folder in as the target.
    pub fn commit(mut self) -> Result<(), OutputError> {
        let manifest = Manifest::of_dir(&self.staging)?;
        write_json_atomic(&self.staging.join(MANIFEST_NAME), &manifest)?;
        sync_dir(&self.staging);
        failpoint::hit(Failpoint::BeforeSwap);
        if fs::symlink_metadata(&self.target).is_ok() {
            // Checked again: the folder may have changed while the run computed.
            let old = guard::check_replaceable(&self.target).map_err(|reason| {
                OutputError::InvalidPath {
                    path: self.target.clone(),
                    reason,
                }
            })?;
            self.swap_in(old.as_ref())?;
        } else {
            fs::rename(&self.staging, &self.target)
                .map_err(|e| OutputError::io(&self.target, e))?;
            self.committed = true;
            failpoint::hit(Failpoint::AfterSwap);
        }
        self.committed = true;
        sync_dir(parent_dir(&self.target));
        failpoint::hit(Failpoint::Committed);
        Ok(())
    }

    /// Replaces the existing target (whose manifest is `old`) by the staging folder: an atomic
    /// exchange where the system has one, else two renames (the old result stays complete
    /// under a hidden name between them). The old result's files are then removed.
    fn swap_in(&mut self, old: Option<&Manifest>) -> Result<(), OutputError> {
        let name = self
            .target
            .file_name()
            .unwrap_or_default()
            .to_string_lossy();
        let parent = parent_dir(&self.target);
        let kept = parent.join(format!(".{name}{KEPT_TAG}{}", unique_tail()));
        let aside = if exchange(&self.staging, &self.target).is_ok() {
            // The staging folder now holds the old result.
            self.staging.clone()
        } else {
            let aside = parent.join(format!(".{name}{OLD_TAG}{}", unique_tail()));
            fs::rename(&self.target, &aside).map_err(|e| OutputError::io(&self.target, e))?;
            if let Err(e) = fs::rename(&self.staging, &self.target) {
                let _ = fs::rename(&aside, &self.target);
                return Err(OutputError::io(&self.target, e));
            }
            aside
        };
        self.committed = true;
        failpoint::hit(Failpoint::AfterSwap);
        notify(guard::remove_old(&aside, old, &kept));
        Ok(())
    }
}

/// `<domain>-<pid>-<n>`: the tail of a staging, old or kept folder's name, unique on this
/// host, boot and PID namespace (see [`guard::remove_dead_staging`]).
fn unique_tail() -> String {
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{}-{}-{n}", guard::domain_tag(), std::process::id())
}

/// The folder an `--out` names: itself, or the folder a symbolic link points to (written
/// through, the link never replaced). A link to nothing is refused.
fn through_link(target: &Path) -> Result<PathBuf, String> {
    match fs::symlink_metadata(target) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(target).map_err(|e| {
            format!("is a symbolic link to a folder that cannot be resolved ({e}): give the folder itself")
        }),
        _ => Ok(target.to_path_buf()),
    }
}

impl Drop for OutputFolder {
    fn drop(&mut self) {
        if !self.committed {
            let _ = fs::remove_dir_all(&self.staging);
        }
    }
}

#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> io::Result<()> {
    use std::os::unix::ffi::OsStrExt;
    let ca = std::ffi::CString::new(a.as_os_str().as_bytes())?;
    let cb = std::ffi::CString::new(b.as_os_str().as_bytes())?;
    // SAFETY: both are valid NUL-terminated paths; renameat2 only reads them.
    let rc = unsafe {
        libc::renameat2(
            libc::AT_FDCWD,
            ca.as_ptr(),
            libc::AT_FDCWD,
            cb.as_ptr(),
            libc::RENAME_EXCHANGE,
        )
    };
    if rc == 0 {
        Ok(())
    } else {
        Err(io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_a: &Path, _b: &Path) -> io::Result<()> {
    Err(io::Error::from(io::ErrorKind::Unsupported))
}

/// `--out` when given, else `out/<folder>` where `folder` is derived from the `name` key of
/// `file`. The name must then make one plain folder name (no path separator, NUL, `.` or
/// `..`): a name such as `../../x` would otherwise put the result outside `out/`.
pub fn out_or_default(
    out: Option<PathBuf>,
    file: &Path,
    name: &str,
    folder: String,
) -> crate::error::Result<PathBuf> {
    if let Some(out) = out {
        return Ok(out);
    }
    let plain = !folder.is_empty()
        && folder != "."
        && folder != ".."
        && !folder.contains(['/', '\\', '\0']);
    if !plain {
        return Err(crate::error::Error::invalid(
            file,
            "name",
            format!(
                "`{name}` cannot name the default output folder out/{folder} (a path separator, \
                 NUL, `.` or `..`): give --out"
            ),
        ));
    }
    Ok(PathBuf::from("out").join(folder))
}

/// Checks, before any computation, that the file `path` can be written: its folder exists and
/// a temporary file can be created beside it (and is removed again). The error names `path`.
pub fn check_writable_file(path: &Path) -> Result<(), OutputError> {
    if path.is_dir() {
        return Err(OutputError::InvalidPath {
            path: path.to_path_buf(),
            reason: "is a folder, not a file".into(),
        });
    }
    let (tmp, file) = create_temp_beside(path, "").map_err(|e| OutputError::InvalidPath {
        path: path.to_path_buf(),
        reason: format!(
            "cannot be written: {}",
            std::error::Error::source(&e).map_or(e.to_string(), |s| s.to_string())
        ),
    })?;
    drop(file);
    let _ = fs::remove_file(tmp);
    Ok(())
}

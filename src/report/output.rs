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
use thiserror::Error;

/// Errors from the output writers. Each variant that concerns a file names its path.
#[derive(Debug, Error)]
pub enum OutputError {
    /// An operating-system I/O operation on `path` failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: io::Error,
    },
    /// A value could not be serialised to JSON for `path`.
    #[error("cannot serialise JSON for {}: {source}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// The CSV encoder failed (for `path`, if known).
    #[error("CSV encoding failed for {}: {source}", path.display())]
    Csv {
        path: PathBuf,
        #[source]
        source: csv::Error,
    },
    /// A CSV row does not have as many fields as the header.
    #[error("CSV row {row} has {got} fields but the header has {expected}")]
    RowWidth {
        /// Zero-based index the rejected row would have had.
        row: usize,
        expected: usize,
        got: usize,
    },
    /// The path cannot be used as an output file or directory.
    #[error("invalid output path {}: {reason}", path.display())]
    InvalidPath { path: PathBuf, reason: String },
}

impl OutputError {
    fn io(path: &Path, source: io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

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
        let csv_err = |source| OutputError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut w = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(Vec::new());
        w.write_record(&self.header).map_err(csv_err)?;
        for r in &self.rows {
            w.write_record(r).map_err(csv_err)?;
        }
        w.into_inner().map_err(|e| OutputError::Io {
            path: path.to_path_buf(),
            source: io::Error::other(e.to_string()),
        })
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

//! Atomic output (write-then-rename) through the shared [`crate::report::output`], with its
//! errors mapped into the library's [`Error`].

use crate::error::{Error, Result};
use std::path::Path;

/// Write `bytes` to `path` atomically.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Some(dir) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    }
    Ok(crate::report::write_atomic(path, bytes)?)
}

/// Serialise `value` as pretty JSON and write it atomically.
pub fn write_json_atomic<T: serde::Serialize>(path: &Path, value: &T) -> Result<()> {
    let text =
        serde_json::to_string_pretty(value).map_err(|e| Error::failed("json", "serialising", e))?;
    write_atomic(path, text.as_bytes())
}

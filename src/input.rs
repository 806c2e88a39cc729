//! Reading input files within bounds: the one place every reader opens a file.
//!
//! * An input must be a regular file (a symlink to one is followed): a FIFO, a device such as
//!   `/dev/zero` or a directory is refused naming the file ("not a regular file"), and never
//!   opened in a way that could block (on Linux the file is opened `O_NONBLOCK` and checked
//!   again on the open handle).
//! * Its size, from its metadata, is checked against the caller's per-file cap before
//!   anything is read (the read itself stops one byte past the cap, so a file growing
//!   meanwhile is refused too).
//! * Text is read in lines of at most [`MAX_LINE_BYTES`]: a longer line (so also a longer
//!   CSV field) is refused naming the file and the line, before the CSV parser sees it.
//!
//! The caps are in `docs/limits.md` ("Input files").

use crate::error::{Error, Result};
use std::fs::File;
use std::io::Read;
use std::path::Path;

/// Longest line (and so CSV field) of a text input [bytes]: 1 MiB, some 3000 times the
/// longest line of the committed examples (an NDBC swden row).
pub const MAX_LINE_BYTES: usize = 1 << 20;

/// Largest TOML file (case, study, sea-state, campaign) [bytes]: 16 MiB (10,000 sea states
/// take about 2 MB).
pub const MAX_TOML_BYTES: u64 = 16 << 20;

/// Largest table file (spectrum CSV, RAO table, NDBC swden month, WAMIT `.1`/`.3`/`.hst`)
/// [bytes]: 256 MiB.
pub(crate) const MAX_TABLE_BYTES: u64 = 256 << 20;

/// Largest data CSV (run CSV, force or position series; at most 2e7 rows) [bytes]: 1 GiB.
pub(crate) const MAX_DATA_CSV_BYTES: u64 = 1 << 30;

/// Largest record file of a sea-state file's `[[records]]` (NDBC swden history, hindcast
/// CSV, SWAN `.spec`) [bytes], on disk and decompressed: 1 GiB.
pub(crate) const MAX_RECORD_FILE_BYTES: u64 = 1 << 30;

/// `path` is a regular file (symlinks followed), else an error naming it.
pub(crate) fn check_regular(path: &Path) -> Result<()> {
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    regular(path, &meta)
}

/// Why `path` cannot be read as an input: `missing` when it does not exist, `is not a
/// regular file (a FIFO)` and the like; `None` for a regular file. For the checks that name
/// the key that gave the path.
pub(crate) fn why_not_regular(path: &Path, missing: &str) -> Option<String> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => None,
        Ok(m) => Some(format!(
            "is not a regular file ({})",
            kind_of(&m.file_type())
        )),
        Err(_) => Some(missing.to_string()),
    }
}

fn kind_of(ft: &std::fs::FileType) -> &'static str {
    if ft.is_dir() {
        "a directory"
    } else {
        kind_of_special(ft)
    }
}

fn regular(path: &Path, meta: &std::fs::Metadata) -> Result<()> {
    if meta.is_file() {
        return Ok(());
    }
    let what = kind_of(&meta.file_type());
    Err(Error::data(
        path,
        "file",
        format!("not a regular file ({what}); inputs must be regular files"),
    ))
}

#[cfg(unix)]
fn kind_of_special(ft: &std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if ft.is_fifo() {
        "a FIFO"
    } else if ft.is_char_device() || ft.is_block_device() {
        "a device"
    } else if ft.is_socket() {
        "a socket"
    } else {
        "a special file"
    }
}

#[cfg(not(unix))]
fn kind_of_special(_: &std::fs::FileType) -> &'static str {
    "a special file"
}

/// Open the regular file `path` of at most `max_bytes` bytes (checked from its metadata,
/// before reading), returning it and its size.
pub(crate) fn open_bounded(path: &Path, max_bytes: u64) -> Result<(File, u64)> {
    check_regular(path)?;
    let file = open_nonblocking(path).map_err(|e| Error::io(path, e))?;
    let meta = file.metadata().map_err(|e| Error::io(path, e))?;
    regular(path, &meta)?;
    if meta.len() > max_bytes {
        return Err(too_large(path, meta.len(), max_bytes));
    }
    Ok((file, meta.len()))
}

#[cfg(target_os = "linux")]
fn open_nonblocking(path: &Path) -> std::io::Result<File> {
    use std::os::unix::fs::OpenOptionsExt;
    // A FIFO swapped in after the check above must not block the open.
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(target_os = "linux"))]
fn open_nonblocking(path: &Path) -> std::io::Result<File> {
    File::open(path)
}

fn too_large(path: &Path, bytes: u64, max_bytes: u64) -> Error {
    Error::data(
        path,
        "file",
        format!("{bytes} bytes, above the limit of {max_bytes} bytes for this kind of input"),
    )
}

/// The UTF-8 text of the regular file `path` (at most `max_bytes`, every line at most
/// [`MAX_LINE_BYTES`]).
pub(crate) fn read_text(path: &Path, max_bytes: u64) -> Result<String> {
    let (file, len) = open_bounded(path, max_bytes)?;
    let bytes = read_capped(path, file, len, max_bytes)?;
    String::from_utf8(bytes)
        .map_err(|e| Error::failed(path.display().to_string(), "not UTF-8 text", e.utf8_error()))
}

/// All of `reader` (the content of `path`; `size_hint` bytes expected), refused naming the
/// file and the line as soon as a line exceeds [`MAX_LINE_BYTES`], or when it holds more
/// than `max_bytes` (for a compressed file: decompressed).
pub(crate) fn read_capped(
    path: &Path,
    reader: impl Read,
    size_hint: u64,
    max_bytes: u64,
) -> Result<Vec<u8>> {
    let mut bytes = Vec::with_capacity(size_hint.min(max_bytes) as usize);
    LineCapped::new(reader, max_bytes)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    Ok(bytes)
}

/// A CSV reader over the regular file `path` (at most `max_bytes`): it streams the file and
/// refuses, naming the file and the line, a line longer than [`MAX_LINE_BYTES`] before the
/// parser buffers it.
pub(crate) fn csv_reader(
    path: &Path,
    max_bytes: u64,
    builder: &csv::ReaderBuilder,
) -> Result<csv::Reader<LineCapped<File>>> {
    let (file, _) = open_bounded(path, max_bytes)?;
    Ok(builder.from_reader(LineCapped::new(file, max_bytes)))
}

/// A reader that fails once a line exceeds [`MAX_LINE_BYTES`] or the whole exceeds a cap
/// (the error's text names the line; the caller names the file).
pub(crate) struct LineCapped<R> {
    inner: R,
    line: usize,
    in_line: usize,
    left: u64,
    max: u64,
}

impl<R: Read> LineCapped<R> {
    fn new(inner: R, max_bytes: u64) -> Self {
        LineCapped {
            inner,
            line: 1,
            in_line: 0,
            left: max_bytes,
            max: max_bytes,
        }
    }
}

impl<R: Read> Read for LineCapped<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        if n as u64 > self.left {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("more than {} bytes (the limit of this kind of input; decompressed, if compressed)", self.max),
            ));
        }
        self.left -= n as u64;
        for b in &buf[..n] {
            if *b == b'\n' {
                self.line += 1;
                self.in_line = 0;
            } else {
                self.in_line += 1;
                if self.in_line > MAX_LINE_BYTES {
                    return Err(std::io::Error::new(
                        std::io::ErrorKind::InvalidData,
                        format!(
                            "line {}: longer than {MAX_LINE_BYTES} bytes (the limit of a line or field of an input file)",
                            self.line
                        ),
                    ));
                }
            }
        }
        Ok(n)
    }
}

/// Read a text file, gunzipping it when it starts with the gzip magic bytes.
pub(crate) fn read_text_maybe_gz(path: &Path) -> Result<String> {
    // A regular file of at most the limit (from its metadata, before reading), read in
    // bounded lines.
    let (f, len) = open_bounded(path, MAX_RECORD_FILE_BYTES)?;
    let mut head = [0u8; 2];
    let gz = {
        let mut r = &f;
        r.read(&mut head).map_err(|e| Error::io(path, e))? == 2 && head == [0x1f, 0x8b]
    };
    let (f, _) = open_bounded(path, MAX_RECORD_FILE_BYTES)?;
    let bytes = if gz {
        let unzip = flate2::read::MultiGzDecoder::new(f);
        read_capped(path, unzip, len, MAX_RECORD_FILE_BYTES)
    } else {
        read_capped(path, f, len, MAX_RECORD_FILE_BYTES)
    }?;
    String::from_utf8(bytes).map_err(|e| {
        Error::parse(
            path,
            0,
            "file",
            format!(
                "not UTF-8 text ({e}); gzip is read when the file starts with the gzip magic bytes"
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_line_or_a_long_file_is_refused_naming_it() {
        let mut text = b"a,b\n1,2\n".to_vec();
        text.extend(std::iter::repeat_n(b'7', MAX_LINE_BYTES + 1));
        let e = read_capped(Path::new("x.csv"), &text[..], 0, 1 << 30).unwrap_err();
        assert!(
            e.to_string().starts_with("x.csv: line 3: longer than"),
            "{e}"
        );
        let ok = read_capped(Path::new("x.csv"), &text[..MAX_LINE_BYTES + 8], 0, 1 << 30);
        assert_eq!(ok.unwrap().len(), MAX_LINE_BYTES + 8);
        let e = read_capped(Path::new("x.csv"), &b"1\n2\n3\n"[..], 0, 5).unwrap_err();
        assert!(e.to_string().contains("more than 5 bytes"), "{e}");
    }
}

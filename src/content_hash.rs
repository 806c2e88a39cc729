//! Content hashes: SHA-256 (FIPS 180-4, the `sha2` crate) as 64 lower-case hex digits, the
//! form `sha256sum` prints, so a user can check a recorded hash by hand.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::io::Read;
use std::path::{Path, PathBuf};

/// Largest input file hashed [bytes]: the largest input any reader accepts (1 GiB).
pub const MAX_HASHED_BYTES: u64 = 1 << 30;

/// SHA-256 of `bytes`, as hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    hex(&Sha256::digest(bytes))
}

/// A running SHA-256 (for text assembled piece by piece).
#[derive(Default)]
pub struct Hasher(Sha256);

impl Hasher {
    /// Add `bytes`.
    pub fn update(&mut self, bytes: &[u8]) {
        self.0.update(bytes);
    }

    /// The hash, as hex.
    pub fn finish(self) -> String {
        hex(&self.0.finalize())
    }
}

fn hex(digest: &[u8]) -> String {
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// An input file and its content hash.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FileHash {
    /// The path as the study names it (relative to the working directory of the run).
    pub path: PathBuf,
    /// Its size [bytes].
    pub bytes: u64,
    /// SHA-256 of its bytes (`sha256sum FILE`).
    pub sha256: String,
}

impl FileHash {
    /// Hash the regular file `path` (streamed; at most [`MAX_HASHED_BYTES`]).
    pub fn of(path: &Path) -> Result<FileHash> {
        let (file, _) = crate::input::open_bounded(path, MAX_HASHED_BYTES)?;
        let (bytes, sha256) =
            sha256_stream(file.take(MAX_HASHED_BYTES + 1)).map_err(|e| Error::io(path, e))?;
        if bytes > MAX_HASHED_BYTES {
            return Err(Error::data(
                path,
                "file",
                format!("grew past {MAX_HASHED_BYTES} bytes while being hashed"),
            ));
        }
        Ok(FileHash {
            path: path.to_path_buf(),
            bytes,
            sha256,
        })
    }
}

/// Size and SHA-256 (hex) of everything `r` yields, read in 64 KiB pieces (a record study's
/// `records.csv` is never held whole in memory).
pub(crate) fn sha256_stream(mut r: impl Read) -> std::io::Result<(u64, String)> {
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    loop {
        let n = match r.read(&mut buf) {
            Ok(0) => return Ok((bytes, hex(&h.finalize()))),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e),
        };
        h.update(&buf[..n]);
        bytes += n as u64;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FIPS 180-4 examples (NIST CSRC, "SHA256.pdf"): "abc" and the empty message.
    #[test]
    fn sha256_matches_the_fips_examples() {
        assert_eq!(
            sha256_hex(b"abc"),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
        assert_eq!(
            sha256_hex(b""),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
        let mut h = Hasher::default();
        h.update(b"a");
        h.update(b"bc");
        assert_eq!(h.finish(), sha256_hex(b"abc"));
        // Streamed across the 64 KiB pieces: FIPS 180-4's million `a`s.
        let million = vec![b'a'; 1_000_000];
        assert_eq!(
            sha256_stream(&million[..]).unwrap(),
            (
                1_000_000,
                "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0".to_string()
            )
        );
    }
}

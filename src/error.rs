//! The library's error type: every error names the file, the key or column, and the reason.

use std::path::PathBuf;

/// Errors of the wavepump library. Messages are meant for people: they say which file, which
/// key (TOML path such as `pump.rod_diameter_m`) or CSV column, and why.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A TOML file could not be parsed (syntax, unknown or missing key, wrong type).
    #[error("{path}: {message}")]
    Parse { path: PathBuf, message: String },
    /// A value is present but not acceptable (non-physical, out of range, inconsistent).
    #[error("{path}: key `{key}`: {reason}")]
    Invalid {
        path: PathBuf,
        key: String,
        reason: String,
    },
    /// A data file (CSV, spectrum) has a bad row or column.
    #[error("{path}: {location}: {reason}")]
    Data {
        path: PathBuf,
        location: String,
        reason: String,
    },
    /// A model or solver input that did not come from a file.
    #[error("{context}: {reason}")]
    Model { context: String, reason: String },
}

impl Error {
    /// An [`Error::Invalid`] for `key` in `path`.
    pub fn invalid(
        path: impl Into<PathBuf>,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Invalid {
            path: path.into(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// An [`Error::Model`] error.
    pub fn model(context: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Model {
            context: context.into(),
            reason: reason.into(),
        }
    }

    /// An [`Error::Io`] error for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

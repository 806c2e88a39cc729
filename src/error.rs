//! The library's error type: every error names the file, the key or column, and the reason.
//!
//! A message such as `sea-states/x.toml: key `sea_state[2].hs_m`: must be positive, got -1`
//! can be acted on without a debugger. The variants are generic so every module reuses them.

use std::path::PathBuf;

/// Errors of the wavepump library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A TOML file could not be parsed (syntax, unknown or missing key, wrong type).
    #[error("{}: {message}", path.display())]
    Toml { path: PathBuf, message: String },
    /// A tabular or line-oriented file has a bad value at a given line and column.
    #[error("{}:{line}: column `{column}`: {reason}", file.display())]
    Parse {
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Column name (or 1-based index when the file has no header).
        column: String,
        reason: String,
    },
    /// A value in a file is present but not acceptable (non-physical, out of range,
    /// inconsistent); `key` is its dotted TOML path such as `pump.rod_diameter_m`.
    #[error("{}: key `{key}`: {reason}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        reason: String,
    },
    /// A data file (CSV, spectrum) has a bad row or column.
    #[error("{}: {location}: {reason}", path.display())]
    Data {
        path: PathBuf,
        location: String,
        reason: String,
    },
    /// A binary data file (NetCDF/HDF5) could not be decoded; the reader's error is the source.
    #[error("{}: {what}: {source}", path.display())]
    Decode {
        path: PathBuf,
        /// What was being read (a variable name, or `file`).
        what: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// An invalid argument or value not tied to a file (`key` with its unit, e.g. `hs_m`).
    #[error("invalid `{key}`: {reason}")]
    Value { key: String, reason: String },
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

    /// The same as [`Error::invalid`] (a key of a configuration file).
    pub fn config(
        file: impl Into<PathBuf>,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::invalid(file, key, reason)
    }

    /// An [`Error::Value`]: a bad argument not tied to a file.
    pub fn value(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Value {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// An [`Error::Parse`] at `line` and `column` of `file`.
    pub fn parse(
        file: impl Into<PathBuf>,
        line: usize,
        column: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Parse {
            file: file.into(),
            line,
            column: column.into(),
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

    /// An [`Error::Decode`] error for `what` in `path`.
    pub fn decode(
        path: impl Into<PathBuf>,
        what: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Error::Decode {
            path: path.into(),
            what: what.into(),
            source: Box::new(source),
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

//! Crate-wide error type.
//!
//! Every variant names *where* the problem is (file, line, key or column) and *why*
//! (`reason`), so that a message such as
//!
//! ```text
//! sea-states/x.toml: key `sea_state[2] (storm).hs_m`: must be finite and positive, got -1
//! ```
//!
//! can be acted on without a debugger. The variants are deliberately generic so that every module of the
//! crate can reuse them.

use std::path::PathBuf;

/// Errors raised by `wavepump`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened or read.
    #[error("{}: cannot read file: {source}", file.display())]
    Io {
        /// The file that failed.
        file: PathBuf,
        /// The underlying I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A tabular or line-oriented file has a bad value at a given line and column.
    #[error("{}:{line}: column `{column}`: {reason}", file.display())]
    Parse {
        /// The file being read.
        file: PathBuf,
        /// 1-based line number.
        line: usize,
        /// Column name (or 1-based index when the file has no header).
        column: String,
        /// What is wrong.
        reason: String,
    },
    /// A key-value (TOML) file has a missing, unknown or invalid key.
    #[error("{}: key `{key}`: {reason}", file.display())]
    Config {
        /// The configuration file.
        file: PathBuf,
        /// Dotted path of the key, e.g. `sea_state[3].hs_m`.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// An invalid argument or value not tied to a file.
    #[error("invalid `{key}`: {reason}")]
    Invalid {
        /// The parameter or field name, with its unit, e.g. `hs_m`.
        key: String,
        /// What is wrong.
        reason: String,
    },
}

/// Crate-wide result alias.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::Config`].
    pub fn config(
        file: impl Into<PathBuf>,
        key: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Config {
            file: file.into(),
            key: key.into(),
            reason: reason.into(),
        }
    }

    /// Shorthand for [`Error::Parse`].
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

    /// Shorthand for [`Error::Io`].
    pub fn io(file: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            file: file.into(),
            source,
        }
    }
}

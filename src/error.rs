//! The library's error type: every error names the file, the key or column, and the reason.
//!
//! A message such as `sea-states/x.toml: key `sea_state[2].hs_m`: must be positive, got -1`
//! can be acted on without a debugger. The variants are generic so every module reuses them;
//! an error raised by another library keeps it as its [`std::error::Error::source`] (the
//! binary prints the chain). The writers' errors ([`OutputError`], [`PlotError`]) live here
//! too, so this module imports nothing of the crate (`report` re-exports them).

use std::path::{Path, PathBuf};

/// Any error another library hands back, kept as the source of an [`Error::Failed`].
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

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
    /// A TOML file could not be parsed (syntax, unknown or missing key, wrong type). The one
    /// way every TOML file is read: [`crate::config::parse_toml`].
    #[error("{}: {}", path.display(), source.to_string().trim_end())]
    Toml {
        path: PathBuf,
        #[source]
        source: toml::de::Error,
    },
    /// A data file (CSV, spectrum, buoy record) has a bad value. With a `line` the message
    /// reads `FILE:LINE: LOCATION: REASON`, without `FILE: LOCATION: REASON`; `location` names
    /// the column (`column `force_n``) or the part of the file (`header`, `rows`).
    #[error("{}{}: {location}: {reason}", path.display(), line.map_or(String::new(), |l| format!(":{l}")))]
    Data {
        path: PathBuf,
        /// 1-based line number, when the error is on one line.
        line: Option<usize>,
        location: String,
        reason: String,
        /// The error of another library (or an inner step) the reason was read from, when
        /// there is one ([`Error::because`]).
        #[source]
        source: Option<BoxError>,
    },
    /// A value in a file is present but not acceptable (non-physical, out of range,
    /// inconsistent); `key` is its dotted TOML path such as `pump.rod_diameter_m`.
    #[error("{}: key `{key}`: {reason}", path.display())]
    Invalid {
        path: PathBuf,
        key: String,
        reason: String,
        /// The error the reason was read from, when there is one ([`Error::because`]).
        #[source]
        source: Option<BoxError>,
    },
    /// An invalid argument or value not tied to a file (`key` with its unit, e.g. `hs_m`).
    #[error("invalid `{key}`: {reason}")]
    Value {
        key: String,
        reason: String,
        /// The error the reason was read from, when there is one ([`Error::because`]).
        #[source]
        source: Option<BoxError>,
    },
    /// A model or solver input that did not come from a file.
    #[error("{context}: {reason}")]
    Model { context: String, reason: String },
    /// A step failed because of another error, kept as the source: a library the model
    /// calls (the QP solver, argmin, a serialiser, a number parser) or a step of this one
    /// (`study.toml: building the excitation: ...`).
    #[error("{context}: {reason}: {source}")]
    Failed {
        context: String,
        reason: String,
        #[source]
        source: BoxError,
    },
    /// Writing an output file failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Drawing a plot failed.
    #[error(transparent)]
    Plot(#[from] PlotError),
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
            source: None,
        }
    }

    /// An [`Error::Value`]: a bad argument not tied to a file.
    pub fn value(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Value {
            key: key.into(),
            reason: reason.into(),
            source: None,
        }
    }

    /// An [`Error::Data`] at `line` and `column` of `file` (`FILE:LINE: column `C`: REASON`).
    pub fn parse(
        file: impl Into<PathBuf>,
        line: usize,
        column: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Data {
            path: file.into(),
            line: Some(line),
            location: format!("column `{}`", column.into()),
            reason: reason.into(),
            source: None,
        }
    }

    /// An [`Error::Data`] at a described `location` of `file` (`FILE: LOCATION: REASON`).
    pub fn data(
        file: impl Into<PathBuf>,
        location: impl Into<String>,
        reason: impl Into<String>,
    ) -> Self {
        Error::Data {
            path: file.into(),
            line: None,
            location: location.into(),
            reason: reason.into(),
            source: None,
        }
    }

    /// An [`Error::Model`] error.
    pub fn model(context: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Model {
            context: context.into(),
            reason: reason.into(),
        }
    }

    /// An [`Error::Failed`]: `context` failed for `reason` because of `source`.
    pub fn failed(
        context: impl Into<String>,
        reason: impl Into<String>,
        source: impl Into<BoxError>,
    ) -> Self {
        Error::Failed {
            context: context.into(),
            reason: reason.into(),
            source: source.into(),
        }
    }

    /// The same error, keeping `cause` as its [`std::error::Error::source`]: the error of
    /// another library (csv, toml, a number parser) or of an inner step whose text the
    /// reason repeats. The message is unchanged (the binary prints a cause the message
    /// already ends with once). Errors of other variants are returned as they are.
    pub fn because(mut self, cause: impl Into<BoxError>) -> Self {
        if let Error::Data { source, .. }
        | Error::Invalid { source, .. }
        | Error::Value { source, .. } = &mut self
        {
            *source = Some(cause.into());
        }
        self
    }

    /// An [`Error::Io`] error for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            source,
        }
    }
}

/// Errors from the output writers. Each variant that concerns a file names its path.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// An operating-system I/O operation on `path` failed.
    #[error("I/O error on {}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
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
    /// The report page's template failed to render for `path`.
    #[error("cannot render {}: {source}", path.display())]
    Template {
        path: PathBuf,
        #[source]
        source: minijinja::Error,
    },
}

impl OutputError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        OutputError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Errors from the plot functions.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The input cannot be plotted (empty, mismatched lengths, ...).
    #[error("cannot plot {title:?}: {reason}")]
    InvalidData { title: String, reason: String },
    /// plotters failed while drawing (its error kept as the source).
    #[error("drawing {title:?} failed: {source}")]
    Draw {
        title: String,
        #[source]
        source: BoxError,
    },
    /// The bundled font could not be parsed.
    #[error("the bundled font src/report/fonts/DejaVuSans.ttf could not be loaded")]
    Font,
    /// Writing an output file failed.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// Result with the library's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    use super::*;

    /// `because` keeps another library's error as the source and leaves the message as the
    /// constructor wrote it.
    #[test]
    fn because_keeps_the_source_and_the_message() {
        let cause = "x1".parse::<f64>().unwrap_err();
        let plain = Error::parse("a.csv", 3, "hs_m", cause.to_string());
        let kept = Error::parse("a.csv", 3, "hs_m", cause.to_string()).because(cause.clone());
        assert_eq!(plain.to_string(), kept.to_string());
        assert_eq!(
            kept.to_string(),
            "a.csv:3: column `hs_m`: invalid float literal"
        );
        let source = std::error::Error::source(&kept).expect("the source is kept");
        assert_eq!(source.to_string(), cause.to_string());
        assert!(std::error::Error::source(&plain).is_none());
        let model = Error::model("plot", "x").because(cause);
        assert!(std::error::Error::source(&model).is_none());
    }
}

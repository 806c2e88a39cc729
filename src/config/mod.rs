//! The files users write, as serde structs (unknown keys refused), and their checked forms.
//!
//! Raw tables (`*Section`) mirror the TOML exactly; `validate` turns them into the physical
//! types of [`crate::pump`] and refuses non-physical values with the file, the key and the
//! reason. See `docs/case-file.md` for the format.

pub mod case;
pub mod limits;
pub mod pump_file;
pub mod sections;

pub use case::{load_case, Case, DriveSpec, SolverSettings};
pub use pump_file::{resolve_pump, PumpEntry, ResolvedPump};
pub use sections::{EffectsSection, FluidSection, HeadsSection, PumpSection};

use crate::error::{Error, Result};
use std::path::Path;

/// Read a TOML file into `T`, with parse errors (unknown key, missing key, wrong type) naming
/// the file, the key and the line.
pub fn read_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    parse_toml(path, &read_text(path)?)
}

/// The whole text of the TOML file `path`: a regular file of at most
/// [`crate::input::MAX_TOML_BYTES`], lines bounded (an I/O error, a FIFO or device, an
/// oversized file or line, or text that is not UTF-8, names the file).
pub fn read_text(path: &Path) -> Result<String> {
    crate::input::read_text(path, crate::input::MAX_TOML_BYTES)
}

/// Parse the TOML `text` of the file `path` into `T`: the one way a TOML error is reported
/// ([`Error::Toml`], with the line, the key and toml's reason).
pub fn parse_toml<T: serde::de::DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|source| Error::Toml {
        path: path.to_path_buf(),
        source,
    })
}

/// Checks a value and names its key in the error.
pub(crate) struct Checker<'a> {
    pub path: &'a Path,
}

impl Checker<'_> {
    pub fn positive(&self, key: &str, value: f64) -> Result<f64> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(Error::invalid(
                self.path,
                key,
                format!("must be a positive number, got {value}"),
            ))
        }
    }

    pub(crate) fn non_negative(&self, key: &str, value: f64) -> Result<f64> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(Error::invalid(
                self.path,
                key,
                format!("must be zero or positive, got {value}"),
            ))
        }
    }

    pub fn within(&self, key: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
        if value.is_finite() && value >= lo && value <= hi {
            Ok(value)
        } else {
            Err(Error::invalid(
                self.path,
                key,
                format!("must lie in [{lo}, {hi}], got {value}"),
            ))
        }
    }

    /// `value` inside the physical `range` of `key` (see [`limits::Range`]).
    pub fn range(&self, key: &str, value: f64, range: limits::Range) -> Result<f64> {
        if range.contains(value) {
            Ok(value)
        } else {
            Err(Error::invalid(self.path, key, range.reason(value)))
        }
    }

    pub fn fail<T>(&self, key: &str, reason: impl Into<String>) -> Result<T> {
        Err(Error::invalid(self.path, key, reason))
    }

    /// A rule across keys: refused at `key` with `reason` when `bad` (a rod no narrower than
    /// its piston, a ramp as long as the record); the reason is written only then.
    pub(crate) fn refuse_if(
        &self,
        bad: bool,
        key: &str,
        reason: impl FnOnce() -> String,
    ) -> Result<()> {
        if bad {
            return self.fail(key, reason());
        }
        Ok(())
    }
}

//! `pump = "FILE"`: a study, case or campaign file names a pump file instead of holding an
//! inline `[pump]` table (`docs/case-file.md`, "Pump files").
//!
//! A pump file is what `calibrate --write-pump` writes: a `[pump]` table, optionally `[fluid]`
//! and `[effects]`, nothing else (unknown keys are refused naming the pump file). Its path is
//! relative to the file that names it. The naming file's own `[fluid]` is used when it has one
//! (the fluid the pump works in is the study's), else the pump file's; the effects of both are
//! combined, and an effect given in both is refused naming both files.

use super::sections::{check_seal_effects, EffectsSection, FluidSection, PumpSection};
use super::{parse_toml, read_text};
use crate::error::{Error, Result};
use crate::pump::{Heads, Pump};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `pump` key: an inline `[pump]` table or the path of a pump file.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum PumpEntry {
    /// `[pump]` in the file itself.
    Inline(Box<PumpSection>),
    /// `pump = "FILE"`, relative to the naming file's folder.
    File(PathBuf),
}

impl<'de> Deserialize<'de> for PumpEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = PumpEntry;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [pump] table or the path of a pump file (pump = \"FILE\")")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<PumpEntry, E> {
                Ok(PumpEntry::File(PathBuf::from(v)))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> std::result::Result<PumpEntry, A::Error> {
                PumpSection::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(|p| PumpEntry::Inline(Box::new(p)))
            }
        }
        d.deserialize_any(V)
    }
}

/// A pump file as `calibrate --write-pump` writes it.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct PumpFile {
    pump: PumpSection,
    fluid: Option<FluidSection>,
    #[serde(default)]
    effects: EffectsSection,
}

/// The pump tables of a file once its `pump` key is resolved, each with the file it came from
/// (the one its errors name).
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedPump {
    pub pump: PumpSection,
    pub pump_path: PathBuf,
    pub fluid: FluidSection,
    pub fluid_path: PathBuf,
    pub effects: EffectsSection,
    /// The pump file, when `pump = "FILE"`: an input of the run.
    pub file: Option<PathBuf>,
}

/// Resolve the `pump` entry of the file `path` with its own `[fluid]` and `[effects]`.
pub fn resolve_pump(
    path: &Path,
    entry: &PumpEntry,
    fluid: Option<&FluidSection>,
    effects: &EffectsSection,
) -> Result<ResolvedPump> {
    let missing_fluid = |hint: &str| {
        Error::invalid(
            path,
            "fluid",
            format!("missing: give a [fluid] table{hint}"),
        )
    };
    match entry {
        PumpEntry::Inline(p) => Ok(ResolvedPump {
            pump: (**p).clone(),
            pump_path: path.to_path_buf(),
            fluid: fluid.cloned().ok_or_else(|| missing_fluid(""))?,
            fluid_path: path.to_path_buf(),
            effects: *effects,
            file: None,
        }),
        PumpEntry::File(rel) => {
            let file = path.parent().unwrap_or(Path::new(".")).join(rel);
            let pf: PumpFile = parse_toml(&file, &read_text(&file)?)?;
            let (fluid, fluid_path) = match (fluid, pf.fluid) {
                (Some(f), _) => (f.clone(), path.to_path_buf()),
                (None, Some(f)) => (f, file.clone()),
                (None, None) => {
                    return Err(missing_fluid(&format!(
                        " (the pump file {} has none either)",
                        file.display()
                    )))
                }
            };
            let effects = effects.combined(&pf.effects).map_err(|name| {
                Error::invalid(
                    path,
                    format!("effects.{name}"),
                    format!(
                        "given both here and in the pump file {}: give it in one of them",
                        file.display()
                    ),
                )
            })?;
            Ok(ResolvedPump {
                pump: pf.pump,
                pump_path: file.clone(),
                fluid,
                fluid_path,
                effects,
                file: Some(file),
            })
        }
    }
}

/// A TOML error of `path` made plain when it is `pump = "FILE"` beside an inline `[pump]`
/// table (toml reports a duplicate key); any other error unchanged.
pub(crate) fn explain_duplicate_pump(path: &Path, e: Error) -> Error {
    match &e {
        Error::Toml { source, .. } if source.message().contains("duplicate key `pump`") => {
            Error::invalid(
                path,
                "pump",
                "given both as a pump file (pump = \"FILE\") and as an inline [pump] table: give one",
            )
        }
        _ => e,
    }
}

/// The checked pump of the case or study file `path` from its `pump` entry, `[fluid]` and
/// `[effects]` (a pump file's resolved by [`resolve_pump`]) and its heads (checked by `heads`,
/// after the fluid and the pump's parameters, before the effects); with the pump file read.
pub(crate) fn checked_pump(
    path: &Path,
    entry: &PumpEntry,
    fluid: Option<&FluidSection>,
    effects: &EffectsSection,
    heads: impl FnOnce() -> Result<Heads>,
) -> Result<(Pump, Option<PathBuf>)> {
    let r = resolve_pump(path, entry, fluid, effects)?;
    let fluid = r.fluid.validate(&r.fluid_path)?;
    let params = r.pump.validate(&r.pump_path, &r.fluid)?;
    let heads = heads()?;
    let effects = r.effects.validate(path, &fluid)?;
    check_seal_effects(&r.pump_path, &params, &effects)?;
    Ok((Pump::new(params, fluid, heads, effects), r.file))
}

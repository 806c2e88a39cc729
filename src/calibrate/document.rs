//! The `calibration.json` document, written by serde and read back as these types (fields:
//! `docs/calibration.md`). Built by [`super::report`] from a [`super::CalibrationRun`]; the
//! HTML page ([`super::page`]) reads it.

use super::campaign::{Channel, SkippedRun};
use super::library::LibraryEffect;
use super::model::{HoseLaw, NCH};
use super::residual::ChannelStructure;
use super::seals::{ClearanceFit, RingsFit};
use crate::report::serde_nan;
use serde::ser::SerializeMap;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;

/// The `calibration.json` document (fields: `docs/calibration.md`), written by serde and read
/// back as this type. serde_json writes a map's keys in sorted order; the nested structs list
/// their fields in that order too, so the document reads the same as when it was built as
/// maps.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    pub campaign: String,
    pub campaign_file: String,
    pub runs: Vec<RunEntry>,
    pub skipped_runs: Vec<SkippedRun>,
    pub channels: Vec<Channel>,
    pub holdout_scheme: String,
    pub selection_rule: String,
    pub noise_floor_force_n: f64,
    #[serde(with = "plain_keys")]
    pub noise_floor: ChannelValues,
    /// Coefficients held fixed by the campaign, by their keys (`effect.parameter`).
    pub held_fixed: BTreeMap<String, f64>,
    pub known_effects: Vec<LibraryEffect>,
    /// The final model's fitted values, by key (`effect.parameter`, or the baseline's own).
    pub fitted: BTreeMap<String, ParameterValue>,
    /// Their standard errors (`null` where unknown).
    pub std_errors: BTreeMap<String, Option<f64>>,
    pub baseline: FitSummary,
    #[serde(rename = "final")]
    pub final_model: FitSummary,
    pub effects: Vec<EffectEntry>,
    pub indistinguishable: Vec<Indistinguishable>,
    /// The refits of earlier effects and the pairs tried when no single candidate was
    /// accepted and a structured residual remained (absent when none was tried).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub interactions: Vec<InteractionEntry>,
    pub implausible: Vec<String>,
    pub unconstrained_baseline: UnconstrainedBaseline,
    pub unexplained_residual: Unexplained,
    pub residual_analysis: ResidualAnalysis,
    /// Per channel (short name), the correlation of the baseline residual with each candidate
    /// parameter's regressor (by key); `null` where undefined.
    pub baseline_signature_correlations: BTreeMap<String, BTreeMap<String, Option<f64>>>,
    /// Ring-sealed campaigns only: the rings' coefficients per metre from the fitted totals.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seal: Option<RingsFit>,
    /// Clearance-sealed campaigns only: the fitted gap, its estimates from the leak and from
    /// the damping, and the laminar check.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance: Option<ClearanceFit>,
}

/// A fitted value: a number (`null` where not finite) or, for cavitation, its limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum ParameterValue {
    Number(f64),
    Limit(CavitationLimit),
    /// For cavitation, what the inlet hose sensor reads during a clamp (`supply_sensor`,
    /// written only when it is not the pump's law).
    HoseSensor(HoseLaw),
    /// A number that was not finite (written as `null`).
    Unknown,
}

impl ParameterValue {
    /// The number, if it is one.
    pub fn as_f64(self) -> Option<f64> {
        match self {
            ParameterValue::Number(v) => Some(v),
            _ => None,
        }
    }
}

impl std::fmt::Display for ParameterValue {
    /// As in the JSON document.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let text = serde_json::to_string(self).map_err(|_| std::fmt::Error)?;
        f.write_str(&text)
    }
}

/// Which limit of the cavitation model the fitted void persistence lies at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CavitationLimit {
    /// Void persistence 1: the void is refilled before the pressure recovers.
    Vaporous,
    /// Void persistence below 1: the pressure floors and recovers with the liquid pressure.
    Gaseous,
}

/// One figure per channel (`None` for a channel not present, by [`Channel::index`]). In
/// `calibration.json` an object of the channels present, keyed as [`ChannelKey`] names them.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChannelValues(pub [Option<f64>; NCH]);

impl ChannelValues {
    /// `value(ch)` for each channel of `present`.
    pub(crate) fn of(present: &[Channel], value: impl Fn(Channel) -> f64) -> Self {
        let mut out = ChannelValues::default();
        for &ch in present {
            out.0[ch.index()] = Some(value(ch));
        }
        out
    }

    /// The figure of `ch`, if present.
    pub fn get(&self, ch: Channel) -> Option<f64> {
        self.0[ch.index()]
    }
}

/// How a channel's figure is keyed in `calibration.json`.
#[derive(Debug, Clone, Copy)]
pub(crate) enum ChannelKey {
    /// `<channel>_<unit>` (the noise floors).
    Plain,
    /// `heldout_<channel>_rmse_<unit>`.
    HeldoutRmse,
    /// `train_<channel>_rmse_<unit>`.
    TrainRmse,
}

impl ChannelKey {
    pub(crate) fn of(self, ch: Channel) -> String {
        match self {
            ChannelKey::Plain => format!("{}_{}", ch.short(), ch.unit()),
            ChannelKey::HeldoutRmse => format!("heldout_{}_rmse_{}", ch.short(), ch.unit()),
            ChannelKey::TrainRmse => format!("train_{}_rmse_{}", ch.short(), ch.unit()),
        }
    }

    /// The channels present as (key, figure) in key order (a figure that is not finite is
    /// written `null`).
    fn serialize<S: Serializer>(
        self,
        v: &ChannelValues,
        s: S,
    ) -> std::result::Result<S::Ok, S::Error> {
        let entries: BTreeMap<String, f64> = Channel::ALL
            .iter()
            .filter_map(|&ch| v.get(ch).map(|x| (self.of(ch), x)))
            .collect();
        let mut map = s.serialize_map(Some(entries.len()))?;
        for (k, x) in &entries {
            map.serialize_entry(k, x)?;
        }
        map.end()
    }

    /// The channels whose keys are present (`null` read as NaN); other keys are left alone.
    fn deserialize<'de, D: Deserializer<'de>>(
        self,
        d: D,
    ) -> std::result::Result<ChannelValues, D::Error> {
        let map = BTreeMap::<String, Option<f64>>::deserialize(d)?;
        let mut out = ChannelValues::default();
        for ch in Channel::ALL {
            if let Some(x) = map.get(&self.of(ch)) {
                out.0[ch.index()] = Some(x.unwrap_or(f64::NAN));
            }
        }
        Ok(out)
    }
}

/// serde `with` modules of [`ChannelValues`] fields, one per [`ChannelKey`].
macro_rules! channel_values_with {
    ($module:ident, $key:expr) => {
        mod $module {
            use super::{ChannelKey, ChannelValues};
            pub fn serialize<S: serde::Serializer>(
                v: &ChannelValues,
                s: S,
            ) -> Result<S::Ok, S::Error> {
                $key.serialize(v, s)
            }
            pub fn deserialize<'de, D: serde::Deserializer<'de>>(
                d: D,
            ) -> Result<ChannelValues, D::Error> {
                $key.deserialize(d)
            }
        }
    };
}
channel_values_with!(plain_keys, ChannelKey::Plain);
channel_values_with!(heldout_rmse_keys, ChannelKey::HeldoutRmse);
channel_values_with!(train_rmse_keys, ChannelKey::TrainRmse);

/// A run as calibrated: what the campaign states and what the fit of its motion found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunEntry {
    pub channels: Vec<Channel>,
    pub fitted_period_s: f64,
    pub fitted_stroke_m: f64,
    pub heldout_samples: usize,
    pub inlet_head_m: f64,
    pub name: String,
    pub outlet_head_m: f64,
    pub period_s: f64,
    pub position_fit_rms_m: f64,
    /// Data rows of the CSV, when they were averaged in blocks (`rows_per_sample` > 1; then
    /// `samples` counts the block means fitted). Absent for a run fitted row by row.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rows_per_sample: Option<usize>,
    pub samples: usize,
    pub stroke_m: f64,
    pub tachometer_gain: f64,
}

/// The figures of one fit (the baseline or the final model): held-out and training RMSE per
/// channel present, chi^2 and sample counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    #[serde(with = "serde_nan")]
    pub cv_chi2: f64,
    #[serde(with = "serde_nan")]
    pub effective_samples: f64,
    /// The final model's accepted effects (the final model only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub effects: Option<Vec<LibraryEffect>>,
    /// The fitted NRC coefficients (the baseline only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fitted: Option<BTreeMap<String, ParameterValue>>,
    pub fitted_parameters: usize,
    /// Held-out RMSE per channel (`heldout_<channel>_rmse_<unit>`).
    #[serde(flatten, with = "heldout_rmse_keys")]
    pub heldout_rmse: ChannelValues,
    /// Standard errors of `fitted` (the baseline only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std_errors: Option<BTreeMap<String, Option<f64>>>,
    #[serde(with = "serde_nan")]
    pub train_chi2: f64,
    /// Training RMSE per channel (`train_<channel>_rmse_<unit>`).
    #[serde(flatten, with = "train_rmse_keys")]
    pub train_rmse: ChannelValues,
    pub train_samples: usize,
}

/// A candidate effect as judged: accepted or rejected, with its fit and the tests' figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EffectEntry {
    pub accepted: bool,
    #[serde(with = "serde_nan")]
    pub cv_chi2_gain: f64,
    #[serde(with = "serde_nan")]
    pub cv_margin: f64,
    #[serde(with = "serde_nan")]
    pub delta_bic: f64,
    pub heldout_chi2_gain: Option<f64>,
    pub heldout_chi2_gain_uncertainty: Option<f64>,
    /// Held-out RMSE per channel of the candidate's fit (`heldout_<channel>_rmse_<unit>`).
    #[serde(flatten, with = "heldout_rmse_keys")]
    pub heldout_rmse: ChannelValues,
    pub indistinguishable_from: Vec<LibraryEffect>,
    /// The held-out gain in the phase or velocity bin where it is largest (`null` when
    /// nothing is held out).
    pub local_evidence: Option<LocalEvidenceEntry>,
    pub name: LibraryEffect,
    /// The nonlinear (inner) parameters' standard errors from the profile chi^2's curvature
    /// in the final model, by their keys within the effect (accepted effects with an inner
    /// search only; absent otherwise).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub nonlinear_std_errors: BTreeMap<String, NonlinearStdError>,
    /// The other member when accepted as a pair (its tests are then over the single with
    /// the other member, its parameters the pair's fit); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pair_with: Option<LibraryEffect>,
    /// The effect's parameters by their keys within the effect.
    pub parameters: BTreeMap<String, ParameterValue>,
    pub rejected_because: Option<String>,
    pub signature: String,
    pub std_errors: BTreeMap<String, Option<f64>>,
    pub step: usize,
    pub wald: Option<f64>,
    pub wald_limit: Option<f64>,
}

/// A candidate's local evidence ([`crate::calibrate::heldout::LocalEvidence`]): the held-out
/// chi^2 gain over the current model in the bin of the residual analysis where it is largest
/// in standard uncertainties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocalEvidenceEntry {
    /// `phase A-B deg` or `velocity A..B of its peak`.
    pub bin: String,
    pub channel: Channel,
    #[serde(with = "serde_nan")]
    pub heldout_chi2_before: f64,
    #[serde(with = "serde_nan")]
    pub heldout_chi2_gain: f64,
    #[serde(with = "serde_nan")]
    pub heldout_chi2_gain_uncertainty: f64,
    pub samples: usize,
    /// Local standard errors of the effect's own linear parameters in the final model, by
    /// their keys within the effect: from the Fisher information of the training samples of
    /// this bin and channel (accepted effects with strong evidence only; absent otherwise).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub std_errors: BTreeMap<String, Option<f64>>,
    /// Whether it is strong enough to stand in for the Wald and passenger tests.
    pub strong: bool,
}

/// A nonlinear parameter's standard error from the curvature of the profile chi^2 (the
/// linear coefficients refitted at each trial value), globally and over the bin of the
/// effect's strong local evidence (`crate::calibrate::profile_se`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NonlinearStdError {
    /// Over the bin of the strong local evidence (absent without it).
    #[serde(flatten, default, skip_serializing_if = "Option::is_none")]
    pub local: Option<LocalCurvature>,
    /// How it was found ([`NONLINEAR_SE_METHOD`]).
    pub method: String,
    /// `null` when unresolved.
    pub std_error: Option<f64>,
    /// The last central-difference step (the parameter's unit).
    pub step: f64,
    /// Steps tried.
    pub steps: usize,
    /// Why there is no standard error (`null` when resolved).
    pub unresolved: Option<Unresolved>,
}

/// Why a nonlinear parameter has no standard error.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unresolved {
    /// The profile chi^2 is flat or falls on one side: the data do not pin the parameter.
    NotConvex,
    /// The step never settled at one standard error, or twice the step gave another curvature.
    NotQuadratic,
    /// The step does not fit between the value and an end of its search range (the fitted
    /// value is within about a standard error of the end: a bound, not an estimate).
    AtRangeEnd,
}

impl std::fmt::Display for Unresolved {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Unresolved::NotConvex => "unresolved: the profile chi^2 is not convex there",
            Unresolved::NotQuadratic => "unresolved: not quadratic over +-2 standard errors",
            Unresolved::AtRangeEnd => "unresolved: within a step of its search range's end",
        })
    }
}

/// The method of [`NonlinearStdError`].
pub const NONLINEAR_SE_METHOD: &str = "profile_chi2_curvature";

/// [`NonlinearStdError`] over the bin of the strong local evidence: the effect's own linear
/// coefficients refitted on its training samples at each trial value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocalCurvature {
    pub local_std_error: Option<f64>,
    pub local_step: f64,
    pub local_steps: usize,
    pub local_unresolved: Option<Unresolved>,
}

/// What an interaction tried ([`crate::calibrate::interactions`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InteractionKind {
    /// A single candidate with the earlier effects' inner parameters searched jointly.
    Refit,
    /// Two candidates added together.
    Pair,
}

/// A refit or a pair tried at a selection step (`interactions[]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InteractionEntry {
    pub accepted: bool,
    /// Cross-validated chi^2 gain over the model of the step.
    #[serde(with = "serde_nan")]
    pub cv_chi2_gain: f64,
    /// Held-out RMSE per channel of the model with the members added.
    #[serde(flatten, with = "heldout_rmse_keys")]
    pub heldout_rmse: ChannelValues,
    pub kind: InteractionKind,
    pub members: Vec<LibraryEffect>,
    pub rejected_because: Option<String>,
    pub step: usize,
}

/// Accepted effect and the candidates it cannot be told apart from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Indistinguishable {
    pub accepted: LibraryEffect,
    pub indistinguishable_from: Vec<LibraryEffect>,
    pub reason: String,
}

/// The baseline fitted without bounds (plausibility check); `None` where not physical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnconstrainedBaseline {
    pub viscous_damping_n_s_m: Option<f64>,
    pub orifice_coefficient: Option<f64>,
}

/// Whether structure remains that no library effect explains, with the evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Unexplained {
    pub value: bool,
    pub evidence: Vec<String>,
}

/// Residual structure per channel of the baseline and the final model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResidualAnalysis {
    pub baseline: Vec<ChannelStructure>,
    #[serde(rename = "final")]
    pub final_model: Vec<ChannelStructure>,
}

impl ParameterValue {
    /// A number; `Unknown` where not finite.
    pub(crate) fn number(v: f64) -> Self {
        if v.is_finite() {
            ParameterValue::Number(v)
        } else {
            ParameterValue::Unknown
        }
    }
}

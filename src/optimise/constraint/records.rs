//! Constraints of a record study: the availability of the supply and the shore tank of the
//! study's `[tank]` table. A record study is required
//! ([`crate::optimise::ProblemSpec::check_records`]).

use super::{enabled_by_default, Basis, Bound, Constraint, ConstraintKind, ConstraintLaw};
use super::{DesignFigures, Label, Sense};
use crate::config::Checker;
use crate::error::Result;
use crate::optimise::confidence::Allowance;
use serde::{Deserialize, Serialize};

/// Default width of the availability's soft step, relative to the required flow [-].
pub(crate) const DEFAULT_AVAILABILITY_SMOOTHING: f64 = 0.05;
/// Default share of the time for `volume_needed_max_m3`: 1, the sequent-peak volume that
/// never runs dry [-].
pub(crate) const DEFAULT_TANK_SHARE: f64 = 1.0;

/// Largest `margin_m3` of the tank table [m^3].
const MAX_VOLUME_MARGIN_M3: f64 = 1e9;
/// The availability table's key.
const AVAILABILITY: &str = "optimise.constraints.availability";
/// The tank table's key.
const TANK: &str = "optimise.constraints.tank";

fn default_availability_smoothing() -> f64 {
    DEFAULT_AVAILABILITY_SMOOTHING
}
fn default_tank_share() -> f64 {
    DEFAULT_TANK_SHARE
}

/// A share of the record's time in (0, 1].
pub(crate) fn share_in_range(ck: &Checker<'_>, key: &str, v: f64) -> Result<f64> {
    if !(v > 0.0 && v <= 1.0) {
        return ck.fail(key, format!("must lie in (0, 1], got {v}"));
    }
    Ok(v)
}

/// `[optimise.constraints.availability]` (record studies): the duration-weighted share of the
/// record's time with flow >= `[study] required_min_flow_m3_s` is at least `min`.
///
/// Availability is a step function of the design (a record's flow crosses the minimum), so
/// the constraint is put on a smooth lower bound of it: each record counts
/// S((q - q_min) / (smoothing q_min)) with S the cubic smoothstep (0 at q_min, 1 at
/// q_min (1 + smoothing)). Meeting it meets the exact availability; `smoothing = 0` is the
/// exact step (use the swarm then).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AvailabilitySection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// Least availability [-, 0..1].
    pub min: f64,
    /// Width of the soft step relative to the required flow [-, 0..1].
    #[serde(default = "default_availability_smoothing")]
    pub smoothing: f64,
    /// Constrain the bound `value - z SE >= min`, z the normal quantile of this one-sided
    /// confidence [-, 0.5..0.9999] (docs/optimise.md, "Constraints with a stated confidence").
    #[serde(default)]
    pub confidence: Option<f64>,
    /// Or constrain `value - margin >= min` [-, 0..1].
    #[serde(default)]
    pub margin: Option<f64>,
}

impl AvailabilitySection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        ck.within(&format!("{AVAILABILITY}.min"), self.min, 0.0, 1.0)?;
        ck.within(
            &format!("{AVAILABILITY}.smoothing"),
            self.smoothing,
            0.0,
            1.0,
        )?;
        self.allowance(ck)?;
        Ok(())
    }

    /// The `confidence` or `margin` key, checked.
    fn allowance(&self, ck: &Checker<'_>) -> Result<Option<Allowance>> {
        let margin = ("margin", self.margin, 1.0);
        Allowance::from_keys(ck, AVAILABILITY, self.confidence, margin)
    }

    pub(crate) fn constraint(&self, ck: &Checker<'_>) -> Result<Constraint> {
        Ok(Constraint::new(Availability {
            min: self.min,
            smoothing: self.smoothing,
            allowance: self.allowance(ck)?,
        }))
    }
}

/// Availability (the soft lower bound of [`AvailabilitySection`]) >= `min` [-].
#[derive(Debug, Clone)]
pub(crate) struct Availability {
    pub min: f64,
    /// Width of the soft step relative to the required flow [-].
    pub smoothing: f64,
    /// `confidence` or `margin` (`None`: the statistic itself is held to `min`).
    pub allowance: Option<Allowance>,
}

impl ConstraintLaw for Availability {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::Availability, "-", Sense::AtLeast)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.min, 1.0)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.soft_availability(self.smoothing)
    }
    fn allowance(&self) -> Option<Allowance> {
        self.allowance
    }
}

/// `[optimise.constraints.tank]` (record studies): the shore tank of the study's `[tank]`
/// table (volume, demand). Give either key or both.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TankConstraintSection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// The `[tank]` volume meets the demand at least this share of the time [-, 0..1].
    #[serde(default)]
    pub demand_met_share_min: Option<f64>,
    /// The tank volume needed to meet the demand `share` of the time is at most this [m^3].
    #[serde(default)]
    pub volume_needed_max_m3: Option<f64>,
    /// Share of the time for `volume_needed_max_m3` [-, (0, 1]]; 1 (default) is the
    /// sequent-peak volume that never runs dry (`volume_needed_m3.p100`).
    #[serde(default = "default_tank_share")]
    pub share: f64,
    /// Constrain both figures' bounds (`share - z SE >= min`, `volume + z SE <= max`), z the
    /// normal quantile of this one-sided confidence [-, 0.5..0.9999].
    #[serde(default)]
    pub confidence: Option<f64>,
    /// Or constrain `share - margin >= demand_met_share_min` [-, 0..1] ...
    #[serde(default)]
    pub margin: Option<f64>,
    /// ... and `volume + margin_m3 <= volume_needed_max_m3` [m^3, 0..1e9].
    #[serde(default)]
    pub margin_m3: Option<f64>,
}

impl TankConstraintSection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        if self.demand_met_share_min.is_none() && self.volume_needed_max_m3.is_none() {
            return ck.fail(
                TANK,
                "give demand_met_share_min, volume_needed_max_m3 or both",
            );
        }
        if let Some(m) = self.demand_met_share_min {
            ck.within(
                "optimise.constraints.tank.demand_met_share_min",
                m,
                0.0,
                1.0,
            )?;
        }
        if let Some(v) = self.volume_needed_max_m3 {
            ck.positive("optimise.constraints.tank.volume_needed_max_m3", v)?;
        }
        share_in_range(ck, "optimise.constraints.tank.share", self.share)?;
        self.allowances(ck)?;
        Ok(())
    }

    /// The allowances of the demand-met share (`confidence` or `margin`) and of the volume
    /// needed (`confidence` or `margin_m3`), checked.
    fn allowances(&self, ck: &Checker<'_>) -> Result<(Option<Allowance>, Option<Allowance>)> {
        let met = Allowance::from_keys(ck, TANK, self.confidence, ("margin", self.margin, 1.0))?;
        let margin_m3 = ("margin_m3", self.margin_m3, MAX_VOLUME_MARGIN_M3);
        let needed = Allowance::from_keys(ck, TANK, self.confidence, margin_m3)?;
        Ok((met, needed))
    }

    /// The demand-met share and the volume needed, each when given.
    pub(crate) fn constraints(&self, ck: &Checker<'_>) -> Result<Vec<Constraint>> {
        let (met_allowance, needed_allowance) = self.allowances(ck)?;
        let met = self.demand_met_share_min.map(|min| {
            Constraint::new(TankDemandMet {
                min,
                allowance: met_allowance,
            })
        });
        let needed = self.volume_needed_max_m3.map(|max_m3| {
            Constraint::new(TankVolumeNeeded {
                max_m3,
                share: self.share,
                allowance: needed_allowance,
            })
        });
        Ok(met.into_iter().chain(needed).collect())
    }
}

/// Share of the time the `[tank]` volume meets the demand >= `min` [-].
#[derive(Debug, Clone)]
pub(crate) struct TankDemandMet {
    pub min: f64,
    /// `confidence` or `margin`.
    pub allowance: Option<Allowance>,
}

impl ConstraintLaw for TankDemandMet {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::TankDemandMetShare, "-", Sense::AtLeast)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.min, 1.0)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.tank_demand_met_share()
    }
    fn allowance(&self) -> Option<Allowance> {
        self.allowance
    }
}

/// Tank volume needed to meet the demand `share` of the time <= `max_m3` [m^3].
#[derive(Debug, Clone)]
pub(crate) struct TankVolumeNeeded {
    pub max_m3: f64,
    /// [-, (0, 1]]
    pub share: f64,
    /// `confidence` or `margin_m3`.
    pub allowance: Option<Allowance>,
}

impl ConstraintLaw for TankVolumeNeeded {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::TankVolumeNeeded, "m^3", Sense::AtMost)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.max_m3, self.max_m3)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.tank_volume_needed_m3(self.share)
    }
    fn allowance(&self) -> Option<Allowance> {
        self.allowance
    }
}

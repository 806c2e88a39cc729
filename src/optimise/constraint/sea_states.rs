//! Constraints on statistics over the sea states: the flow, cavitation, end-stop impacts and
//! the volumetric efficiency.

use super::{enabled_by_default, Basis, Bound, Constraint, ConstraintKind, ConstraintLaw};
use super::{DesignFigures, Label, Sense};
use crate::config::limits::Range;
use crate::config::Checker;
use crate::error::Result;
use crate::optimise::design::mean;
use serde::{Deserialize, Serialize};

/// Default percentile of the cavitation constraint: a low one of the per-realisation minima [%].
pub(crate) const DEFAULT_CAVITATION_PERCENTILE: f64 = 5.0;

fn default_cavitation_percentile() -> f64 {
    DEFAULT_CAVITATION_PERCENTILE
}

/// `[optimise.constraints.flow]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FlowSection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// Required mean flow in each design sea state [m^3/s].
    pub q_min_m3_s: f64,
    /// Indices (0-based) of the design sea states (default: all).
    #[serde(default)]
    pub sea_states: Option<Vec<usize>>,
    /// If given, the constraint is instead: occurrence-weighted share of the year with mean
    /// flow >= q_min is at least this [-, 0..1] (a step function of the design).
    #[serde(default)]
    pub annual_share_min: Option<f64>,
}

impl FlowSection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        // The range of the study's `required_min_flow_m3_s` (a flow of at most 10 m^3/s).
        ck.range(
            "optimise.constraints.flow.q_min_m3_s",
            self.q_min_m3_s,
            Range::positive(10.0),
        )?;
        if let Some(s) = self.annual_share_min {
            ck.within("optimise.constraints.flow.annual_share_min", s, 0.0, 1.0)?;
        }
        Ok(())
    }

    /// The flow floor, or its annual share with `annual_share_min`.
    pub(crate) fn constraint(&self) -> Constraint {
        let q_min_m3_s = self.q_min_m3_s;
        match self.annual_share_min {
            None => Constraint::new(FlowMin {
                q_min_m3_s,
                sea_states: self.sea_states.clone(),
            }),
            Some(share_min) => Constraint::new(FlowAnnualShare {
                q_min_m3_s,
                share_min,
            }),
        }
    }
}

/// Smallest mean flow over the design sea states >= `q_min_m3_s` [m^3/s].
#[derive(Debug, Clone)]
pub(crate) struct FlowMin {
    pub q_min_m3_s: f64,
    /// The design sea states (all when `None`).
    pub sea_states: Option<Vec<usize>>,
}

impl ConstraintLaw for FlowMin {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::Flow, "m^3/s", Sense::AtLeast)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.q_min_m3_s, self.q_min_m3_s)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        let states = self.sea_states.as_deref();
        d.flows()
            .iter()
            .enumerate()
            .filter(|(i, _)| states.is_none_or(|s| s.contains(i)))
            .map(|(_, q)| *q)
            .fold(f64::INFINITY, f64::min)
    }
}

/// Occurrence-weighted share of the year with mean flow >= `q_min_m3_s` is at least
/// `share_min` [-] (a step function of the design: use the swarm).
#[derive(Debug, Clone)]
pub(crate) struct FlowAnnualShare {
    pub q_min_m3_s: f64,
    pub share_min: f64,
}

impl ConstraintLaw for FlowAnnualShare {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::FlowAnnualShare, "-", Sense::AtLeast)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.share_min, 1.0)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.sea_states()
            .iter()
            .zip(d.flows())
            .filter(|(_, f)| **f >= self.q_min_m3_s)
            .map(|(m, _)| m.weight)
            .sum::<f64>()
            / d.weight_sum()
    }
}

/// `[optimise.constraints.cavitation]`.
///
/// The pressure is the smallest absolute chamber pressure the free (unclamped) chamber laws
/// demand: orifice loss and acceleration head below the supply pressure. With the
/// `cavitation` effect on, the simulated chamber is clamped at the vapour pressure; the free
/// value keeps going down, so it measures how far a design is from not cavitating (NPSH
/// available minus required) and has a gradient the SQP can follow.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CavitationSection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// Smallest absolute chamber pressure >= vapour pressure + margin [Pa].
    #[serde(default)]
    pub margin_pa: f64,
    /// Percentile over realisations of the per-realisation minimum (low: e.g. 5) [%].
    #[serde(default = "default_cavitation_percentile")]
    pub percentile: f64,
    /// Indices (0-based) of the sea states in which the pump must not cavitate (default: all;
    /// storms usually cavitate any pump sized for everyday seas).
    #[serde(default)]
    pub sea_states: Option<Vec<usize>>,
}

impl CavitationSection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        ck.within(
            "optimise.constraints.cavitation.percentile",
            self.percentile,
            0.0,
            100.0,
        )?;
        // A margin on an absolute pressure: beyond 10 bar either way it is a typing error.
        ck.range(
            "optimise.constraints.cavitation.margin_pa",
            self.margin_pa,
            Range::closed(-1e6, 1e6),
        )?;
        Ok(())
    }

    pub(crate) fn constraint(&self) -> Constraint {
        Constraint::new(Cavitation {
            margin_pa: self.margin_pa,
            percentile: self.percentile,
            sea_states: self.sea_states.clone(),
        })
    }
}

/// Smallest free absolute chamber pressure (percentile over realisations) over the sea
/// states >= vapour pressure + `margin_pa` [Pa].
#[derive(Debug, Clone)]
pub(crate) struct Cavitation {
    pub margin_pa: f64,
    /// [%]
    pub percentile: f64,
    /// The sea states that must not cavitate (all when `None`).
    pub sea_states: Option<Vec<usize>>,
}

impl ConstraintLaw for Cavitation {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::Cavitation, "Pa", Sense::AtLeast)
    }
    /// 0.1 bar.
    fn bound(&self, basis: &Basis<'_>) -> Bound {
        Bound::new(basis.vapour_pressure_pa + self.margin_pa, 1.0e4)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.least_chamber_pressure_pa(self.percentile, self.sea_states.as_deref())
    }
}

/// `[optimise.constraints.stroke]`: end-stop impacts.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StrokeSection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// Mean impacts per hour, worst sea state [1/h].
    #[serde(default)]
    pub max_impacts_per_hour: f64,
}

impl StrokeSection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        ck.non_negative(
            "optimise.constraints.stroke.max_impacts_per_hour",
            self.max_impacts_per_hour,
        )?;
        Ok(())
    }

    pub(crate) fn constraint(&self) -> Constraint {
        Constraint::new(Stroke {
            max_impacts_per_hour: self.max_impacts_per_hour,
        })
    }
}

/// Mean end-stop impacts per hour, worst sea state <= `max_impacts_per_hour` [1/h].
#[derive(Debug, Clone)]
pub(crate) struct Stroke {
    pub max_impacts_per_hour: f64,
}

impl ConstraintLaw for Stroke {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::Stroke, "1/h", Sense::AtMost)
    }
    /// At least one impact per hour (the limit may be 0).
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(
            self.max_impacts_per_hour,
            self.max_impacts_per_hour.max(1.0),
        )
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.sea_states()
            .iter()
            .map(|m| mean(&m.impacts_per_hour))
            .fold(0.0, f64::max)
    }
}

/// Smallest volumetric efficiency (delivered over swept, mean over realisations) over the
/// sea states >= `min` [-] (`optimise.constraints.volumetric_efficiency_min`).
#[derive(Debug, Clone)]
pub(crate) struct VolumetricEfficiency {
    pub min: f64,
}

impl ConstraintLaw for VolumetricEfficiency {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::VolumetricEfficiency, "-", Sense::AtLeast)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.min, 1.0)
    }
    /// A sealed pump reports no leakage: its efficiency is 1.
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.sea_states()
            .iter()
            .map(|m| 1.0 - mean(&m.leakage_share))
            .fold(1.0, f64::min)
    }
}

//! Constraints on the rod and the geometry: the peak rod force, Euler buckling, the wall
//! between bore and rod, the orifice against the bore, and the float's draft.

use super::{enabled_by_default, Basis, Bound, Constraint, ConstraintKind, ConstraintLaw};
use super::{DesignFigures, Label, Sense};
use crate::config::Checker;
use crate::drive::Drive;
use crate::error::Result;
use crate::optimise::context::StudyContext;
use serde::{Deserialize, Serialize};

/// Default percentile of the peak rod force (the force constraint's and
/// `minimise_peak_force`'s) over realisations [%].
pub(crate) const DEFAULT_FORCE_PERCENTILE: f64 = 95.0;
/// Default effective length factor K of the rod: one end fixed, one free [-].
pub(crate) const DEFAULT_EFFECTIVE_LENGTH_FACTOR: f64 = 2.0;
/// Default safety factor on the Euler load [-].
pub(crate) const DEFAULT_BUCKLING_SAFETY_FACTOR: f64 = 1.0;
/// Default wall between bore and rod [m].
pub(crate) const DEFAULT_WALL_MARGIN_M: f64 = 0.005;
/// Default largest orifice diameter over bore [-].
pub(crate) const DEFAULT_MAX_ORIFICE_TO_BORE: f64 = 0.5;

fn default_force_percentile() -> f64 {
    DEFAULT_FORCE_PERCENTILE
}
fn default_effective_length_factor() -> f64 {
    DEFAULT_EFFECTIVE_LENGTH_FACTOR
}
fn default_buckling_safety_factor() -> f64 {
    DEFAULT_BUCKLING_SAFETY_FACTOR
}
fn default_wall_margin_m() -> f64 {
    DEFAULT_WALL_MARGIN_M
}
fn default_max_orifice_to_bore() -> f64 {
    DEFAULT_MAX_ORIFICE_TO_BORE
}

/// `[optimise.constraints.force.buckling]`: Euler buckling of the rod.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct BucklingSection {
    pub youngs_modulus_pa: f64,
    pub rod_length_m: f64,
    /// Effective length factor K (2: one end fixed, one free) [-].
    #[serde(default = "default_effective_length_factor")]
    pub effective_length_factor: f64,
    #[serde(default = "default_buckling_safety_factor")]
    pub safety_factor: f64,
}

/// `[optimise.constraints.force]`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ForceSection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// Peak rod force limit [N].
    pub max_n: f64,
    /// Percentile over realisations of the per-realisation peak [%].
    #[serde(default = "default_force_percentile")]
    pub percentile: f64,
    #[serde(default)]
    pub buckling: Option<BucklingSection>,
}

impl ForceSection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        ck.positive("optimise.constraints.force.max_n", self.max_n)?;
        ck.within(
            "optimise.constraints.force.percentile",
            self.percentile,
            0.0,
            100.0,
        )?;
        if let Some(b) = &self.buckling {
            for (key, v) in [
                ("youngs_modulus_pa", b.youngs_modulus_pa),
                ("rod_length_m", b.rod_length_m),
                ("effective_length_factor", b.effective_length_factor),
                ("safety_factor", b.safety_factor),
            ] {
                ck.positive(&format!("optimise.constraints.force.buckling.{key}"), v)?;
            }
        }
        Ok(())
    }

    /// The peak force and, with `[...force.buckling]`, the rod's buckling.
    pub(crate) fn constraints(&self) -> Vec<Constraint> {
        let mut out = vec![Constraint::new(PeakForce {
            max_n: self.max_n,
            percentile: self.percentile,
        })];
        out.extend(self.buckling.map(|section| {
            Constraint::new(Buckling {
                max_n: self.max_n,
                section,
            })
        }));
        out
    }
}

/// Peak rod force (percentile over realisations), worst sea state <= `max_n` [N].
#[derive(Debug, Clone)]
pub(crate) struct PeakForce {
    pub max_n: f64,
    /// [%]
    pub percentile: f64,
}

impl ConstraintLaw for PeakForce {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::Force, "N", Sense::AtMost)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.max_n, self.max_n)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.worst_peak_force_n(self.percentile)
    }
}

/// Euler critical load of the rod >= safety factor x `max_n` [N].
#[derive(Debug, Clone)]
pub(crate) struct Buckling {
    /// The force constraint's limit [N].
    pub max_n: f64,
    pub section: BucklingSection,
}

impl ConstraintLaw for Buckling {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::Buckling, "N", Sense::AtLeast)
    }
    /// Safety factor x the force limit, scaled by itself.
    fn bound(&self, _: &Basis<'_>) -> Bound {
        let load = self.max_n * self.section.safety_factor;
        Bound::new(load, load)
    }
    /// pi^2 E I / (K L)^2 with I = pi d^4 / 64 [N].
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        let b = &self.section;
        let i = std::f64::consts::PI * d.params().rod_diameter_m.powi(4) / 64.0;
        let kl = b.effective_length_factor * b.rod_length_m;
        std::f64::consts::PI.powi(2) * b.youngs_modulus_pa * i / (kl * kl)
    }
}

/// `[optimise.constraints.geometry]`.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometrySection {
    #[serde(default = "enabled_by_default")]
    pub enabled: bool,
    /// rod diameter <= piston diameter - wall margin [m].
    #[serde(default = "default_wall_margin_m")]
    pub wall_margin_m: f64,
    /// orifice diameter <= this ratio x bore [-].
    #[serde(default = "default_max_orifice_to_bore")]
    pub max_orifice_to_bore: f64,
}

impl GeometrySection {
    pub(crate) fn check(&self, ck: &Checker<'_>) -> Result<()> {
        ck.non_negative(
            "optimise.constraints.geometry.wall_margin_m",
            self.wall_margin_m,
        )?;
        ck.positive(
            "optimise.constraints.geometry.max_orifice_to_bore",
            self.max_orifice_to_bore,
        )?;
        Ok(())
    }

    /// The wall and the orifice; `piston_max_m` scales the wall (the base bore when `None`).
    pub(crate) fn constraints(&self, piston_max_m: Option<f64>) -> Vec<Constraint> {
        vec![
            Constraint::new(RodWall {
                wall_margin_m: self.wall_margin_m,
                piston_max_m,
            }),
            Constraint::new(OrificeToBore {
                max_ratio: self.max_orifice_to_bore,
            }),
        ]
    }
}

/// Piston diameter minus rod diameter >= `wall_margin_m` [m].
#[derive(Debug, Clone)]
pub(crate) struct RodWall {
    pub wall_margin_m: f64,
    /// The largest bore of the design box (the scale); `None`: the base pump's bore.
    pub piston_max_m: Option<f64>,
}

impl ConstraintLaw for RodWall {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::GeometryRod, "m", Sense::AtLeast)
    }
    fn bound(&self, basis: &Basis<'_>) -> Bound {
        Bound::new(
            self.wall_margin_m,
            self.piston_max_m.unwrap_or(basis.base.piston_diameter_m),
        )
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.params().piston_diameter_m - d.params().rod_diameter_m
    }
}

/// Orifice diameter / piston diameter <= `max_ratio` [-].
#[derive(Debug, Clone)]
pub(crate) struct OrificeToBore {
    pub max_ratio: f64,
}

impl ConstraintLaw for OrificeToBore {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::GeometryOrifice, "-", Sense::AtMost)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.max_ratio, 1.0)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.params().orifice_diameter_m / d.params().piston_diameter_m
    }
}

/// Float draft <= `max_m` (`optimise.constraints.float_draft_max_m`) [m]; a float is required
/// ([`crate::optimise::ProblemSpec::check_float`]).
#[derive(Debug, Clone)]
pub(crate) struct FloatDraft {
    pub max_m: f64,
}

impl ConstraintLaw for FloatDraft {
    fn label(&self) -> Label {
        Label::new(ConstraintKind::FloatDraft, "m", Sense::AtMost)
    }
    fn bound(&self, _: &Basis<'_>) -> Bound {
        Bound::new(self.max_m, self.max_m)
    }
    fn value(&self, d: &dyn DesignFigures) -> f64 {
        d.float()
            .expect("the float draft constraint needs a float (ProblemSpec::check_float)")
            .draft_m
    }
    /// A float to limit, and a limit above 0 and below the water depth.
    fn check_study(&self, ck: &Checker<'_>, study: &StudyContext<'_>) -> Result<()> {
        let key = "optimise.constraints.float_draft_max_m";
        let Drive::Float(f) = study.drive else {
            return ck.fail(key, "limits the draft of a [float]: the study has none");
        };
        let t = ck.positive(key, self.max_m)?;
        if t >= f.water_depth_m {
            return ck.fail(
                key,
                format!(
                    "{t} m reaches the sea bed (water depth {} m)",
                    f.water_depth_m
                ),
            );
        }
        Ok(())
    }
}

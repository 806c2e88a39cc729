//! A trial design and what a model reports of it: the decision variables (pump dimensions,
//! the float's shape), the design they set, and the statistics per sea state that the
//! objective and the constraints are evaluated from.

use crate::config::limits::Range;
use crate::pump::{PumpParams, Seal};
use serde::{Deserialize, Serialize};

/// A decision variable of the design: a pump dimension (or the float radius) [m].
///
/// Read by serde from the keys of `[optimise.variables]` (`piston_diameter_m`, ...); the
/// order of the variants is the order of the variables in the design vector x.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum DesignVariable {
    /// Piston (bore) diameter D [m].
    PistonDiameterM,
    /// Rod diameter d [m].
    RodDiameterM,
    /// Orifice (valve port) diameter [m].
    OrificeDiameterM,
    /// Cylinder length (sets the free travel) [m].
    CylinderLengthM,
    /// Radius of the heaving float [m] (only with a `[float]` drive of default coefficients).
    FloatRadiusM,
    /// Draft of the heaving float [m] (only with a `[float]` drive of default coefficients).
    FloatDraftM,
    /// Radial clearance h of a clearance seal [m] (only with `pump.seal.kind = "clearance"`).
    ClearanceM,
    /// Gap length L of a clearance seal [m] (only with `pump.seal.kind = "clearance"`).
    SealLengthM,
}

impl DesignVariable {
    /// The physical range of the pump (or float) key this variable sets.
    pub fn range(self) -> Range {
        use crate::config::sections::{CYLINDER_LENGTH_M, DIAMETER_M};
        match self {
            DesignVariable::PistonDiameterM
            | DesignVariable::RodDiameterM
            | DesignVariable::OrificeDiameterM => DIAMETER_M,
            DesignVariable::CylinderLengthM => CYLINDER_LENGTH_M,
            DesignVariable::FloatRadiusM => {
                Range::closed(0.01, crate::config::limits::MAX_FLOAT_RADIUS_M)
            }
            DesignVariable::FloatDraftM => {
                Range::closed(0.01, crate::config::limits::MAX_FLOAT_DRAFT_M)
            }
            DesignVariable::ClearanceM => crate::config::sections::SEAL_CLEARANCE_M,
            DesignVariable::SealLengthM => crate::config::sections::SEAL_LENGTH_M,
        }
    }

    /// The key in `[optimise.variables]` and the column name in `history.csv`.
    pub fn name(self) -> &'static str {
        match self {
            DesignVariable::PistonDiameterM => "piston_diameter_m",
            DesignVariable::RodDiameterM => "rod_diameter_m",
            DesignVariable::OrificeDiameterM => "orifice_diameter_m",
            DesignVariable::CylinderLengthM => "cylinder_length_m",
            DesignVariable::FloatRadiusM => "float_radius_m",
            DesignVariable::FloatDraftM => "float_draft_m",
            DesignVariable::ClearanceM => "clearance_m",
            DesignVariable::SealLengthM => "seal_length_m",
        }
    }

    /// Unit of the variable.
    pub fn unit(self) -> &'static str {
        "m"
    }

    /// Whether the variable sizes the float.
    pub fn is_float(self) -> bool {
        matches!(
            self,
            DesignVariable::FloatRadiusM | DesignVariable::FloatDraftM
        )
    }

    /// Set this variable to `value` on the design `d`. The float's variables need a float of
    /// default coefficients ([`super::ProblemSpec::check_float`]); the seal's a clearance seal
    /// ([`super::ProblemSpec::check_seal`]).
    pub(crate) fn apply(self, value: f64, d: &mut Design) {
        let p = &mut d.pump;
        match self {
            DesignVariable::PistonDiameterM => p.piston_diameter_m = value,
            DesignVariable::RodDiameterM => p.rod_diameter_m = value,
            DesignVariable::OrificeDiameterM => p.orifice_diameter_m = value,
            DesignVariable::CylinderLengthM => p.cylinder_length_m = value,
            DesignVariable::FloatRadiusM => {
                if let Some(f) = &mut d.float {
                    f.radius_m = value;
                }
            }
            DesignVariable::FloatDraftM => {
                if let Some(f) = &mut d.float {
                    f.draft_m = value;
                }
            }
            DesignVariable::ClearanceM => {
                if let Seal::Clearance(c) = &mut p.seal {
                    c.clearance_m = value;
                }
            }
            DesignVariable::SealLengthM => {
                if let Seal::Clearance(c) = &mut p.seal {
                    c.length_m = value;
                }
            }
        }
    }
}

/// The shape of a heaving cylinder float [m].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FloatShape {
    pub radius_m: f64,
    pub draft_m: f64,
}

impl FloatShape {
    /// Displaced volume pi r^2 T [m^3] (the float volume of the cost).
    pub fn volume_m3(&self) -> f64 {
        std::f64::consts::PI * self.radius_m * self.radius_m * self.draft_m
    }
}

/// A trial design: the pump's parameters and the float's shape (`None` without a float).
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    pub pump: PumpParams,
    pub float: Option<FloatShape>,
}

impl std::fmt::Display for DesignVariable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Statistics of one design in one sea state, one entry per realisation.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct SeaStateMetrics {
    /// Occurrence weight of the sea state (any scale; normalised over the set).
    pub weight: f64,
    pub mean_flow_m3_s: Vec<f64>,
    pub peak_rod_force_n: Vec<f64>,
    pub min_abs_chamber_pressure_pa: Vec<f64>,
    pub impacts_per_hour: Vec<f64>,
    /// Share of the swept volume leaked past a clearance-sealed piston, per realisation
    /// (empty for a sealed pump: no leak).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub leakage_share: Vec<f64>,
    /// The first realisation that fails its physical checks ([`crate::solve::check`]), named
    /// with its sea state (or record): the design is then infeasible.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub violation: Option<String>,
}

/// Mean of `v` (0 for an empty list).
pub(crate) fn mean(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// Swept volume per double stroke (A1 + A2) x full travel [m^3].
pub fn swept_volume_m3(p: &PumpParams) -> f64 {
    (p.area_upper_m2() + p.area_lower_m2()) * 2.0 * p.half_travel_m()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every variable, in design-vector order.
    const ALL: [DesignVariable; 8] = [
        DesignVariable::PistonDiameterM,
        DesignVariable::RodDiameterM,
        DesignVariable::OrificeDiameterM,
        DesignVariable::CylinderLengthM,
        DesignVariable::FloatRadiusM,
        DesignVariable::FloatDraftM,
        DesignVariable::ClearanceM,
        DesignVariable::SealLengthM,
    ];

    #[test]
    fn names_are_the_serde_names() {
        for v in ALL {
            assert_eq!(
                serde_json::to_string(&v).unwrap(),
                format!("\"{}\"", v.name())
            );
            let back: DesignVariable = serde_json::from_str(&format!("\"{v}\"")).unwrap();
            assert_eq!(back, v);
        }
    }

    #[test]
    fn variable_order_is_the_design_vector_order() {
        let mut sorted = ALL;
        sorted.sort();
        assert_eq!(sorted, ALL);
    }
}

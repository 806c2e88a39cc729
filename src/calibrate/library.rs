//! The effect library: named physical terms with SI parameters that the calibration can add
//! to the NRC model, each with the channels it shows in (its signature).

use super::campaign::Channel;
use super::model::Param;
use serde::{Deserialize, Serialize};

/// A candidate effect of the library.
///
/// Seal kinds: ring seals are fitted as the lumped damping and `CoulombFriction` and split into
/// per-metre coefficients afterwards ([`super::seals`]); a clearance seal (not fitted yet)
/// would become a variant here, its Couette term linear in 1/h and its leak, nonlinear in h,
/// searched like the friction shape, with its Wald null in [`Self::own_params`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum LibraryEffect {
    /// Hose water columns: added mass rho/A_h (L_out A_dis^2 + L_in A_suc^2), acceleration heads
    /// in the chamber and hose pressures.
    FluidInertia,
    /// Seal friction F_c sign(x') in the force only.
    CoulombFriction,
    /// Seal friction with a Stribeck peak and a smooth transition through zero velocity:
    /// (F_c + F_s exp(-(x'/v_s)^2)) tanh(x'/v_reg), in the force only.
    StribeckFriction,
    /// Check-valve cracking pressure: +-p_crack in both chamber pressures, (A1 + A2) p_crack
    /// sign(x') in the force.
    ValveCracking,
    /// Filling chamber clamped at an absolute release pressure, void and lost delivery.
    Cavitation,
    /// Load-cell zero offset.
    ForceOffset,
    /// Flow meter: gain x first-order lag of the delivered flow.
    Flowmeter,
    /// A zero offset on each pressure channel present.
    PressureOffset,
}

impl LibraryEffect {
    pub const ALL: [LibraryEffect; 8] = [
        LibraryEffect::FluidInertia,
        LibraryEffect::CoulombFriction,
        LibraryEffect::StribeckFriction,
        LibraryEffect::ValveCracking,
        LibraryEffect::Cavitation,
        LibraryEffect::ForceOffset,
        LibraryEffect::Flowmeter,
        LibraryEffect::PressureOffset,
    ];

    pub fn name(self) -> &'static str {
        match self {
            LibraryEffect::FluidInertia => "fluid_inertia",
            LibraryEffect::CoulombFriction => "coulomb_friction",
            LibraryEffect::StribeckFriction => "stribeck_friction",
            LibraryEffect::ValveCracking => "valve_cracking",
            LibraryEffect::Cavitation => "cavitation",
            LibraryEffect::ForceOffset => "force_offset",
            LibraryEffect::Flowmeter => "flowmeter",
            LibraryEffect::PressureOffset => "pressure_offset",
        }
    }

    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|e| e.name() == name)
    }

    /// Linear parameters the effect frees, given the channels present.
    pub fn params(self, present: &[Channel]) -> Vec<Param> {
        match self {
            LibraryEffect::FluidInertia => vec![Param::InletLength, Param::OutletLength],
            LibraryEffect::CoulombFriction => vec![Param::Friction],
            // The running friction F_c is freed with it (it may not have been accepted alone).
            LibraryEffect::StribeckFriction => vec![Param::Friction, Param::Stribeck],
            LibraryEffect::ValveCracking => vec![Param::Cracking],
            LibraryEffect::Cavitation => vec![],
            LibraryEffect::ForceOffset => vec![Param::ForceOffset],
            LibraryEffect::Flowmeter => vec![Param::FlowGain],
            LibraryEffect::PressureOffset => present
                .iter()
                .filter(|c| c.is_pressure())
                .filter_map(|&c| Param::offset_of(c))
                .collect(),
        }
    }

    /// The parameters that are the effect's own (its Wald test and run-to-run consistency):
    /// [`Self::params`] without the running friction that the Stribeck form shares.
    pub fn own_params(self, present: &[Channel]) -> Vec<Param> {
        match self {
            LibraryEffect::StribeckFriction => vec![Param::Stribeck],
            _ => self.params(present),
        }
    }

    /// The inner nonlinear parameter: (key, lower bound, upper bound).
    pub fn nonlinear(self) -> Option<(&'static str, f64, f64)> {
        match self {
            LibraryEffect::Cavitation => Some(("cavitation.release_pressure_pa", 0.0, 0.0)),
            LibraryEffect::Flowmeter => Some(("flowmeter.time_constant_s", 0.0, 3.0)),
            _ => None,
        }
    }

    /// Whether the data can show the effect at all.
    pub fn applicable(self, present: &[Channel]) -> bool {
        match self {
            LibraryEffect::Flowmeter => present.contains(&Channel::Flow),
            LibraryEffect::PressureOffset => present.iter().any(|c| c.is_pressure()),
            _ => true,
        }
    }

    /// Channels where the effect leaves its signature.
    pub fn signature(self) -> &'static str {
        match self {
            LibraryEffect::FluidInertia => "force in phase with acceleration (added mass); chamber and hose pressures in phase with acceleration",
            LibraryEffect::CoulombFriction => "force step sign(x') of constant size; no pressure change",
            LibraryEffect::StribeckFriction => "force against the motion rising smoothly through zero velocity, with a breakaway peak at low speed; no pressure change",
            LibraryEffect::ValveCracking => "force step (A1 + A2) p_crack sign(x'); +p_crack on the discharging, -p_crack on the filling chamber",
            LibraryEffect::Cavitation => "filling chamber flat at the release pressure at high speed; force and delivered flow lost until the void collapses",
            LibraryEffect::ForceOffset => "constant force",
            LibraryEffect::Flowmeter => "flow reading scaled and delayed (first-order lag)",
            LibraryEffect::PressureOffset => "constant on one pressure channel",
        }
    }
}

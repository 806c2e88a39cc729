//! Physics the NRC model lacks (report Sections 6 and 9), each switchable and off by default so
//! that the default model is the report's Appendix A exactly.
//!
//! Each effect is a named physical term with SI parameters. The same terms are used by the
//! prescribed-motion (laboratory) evaluation and by the force-driven and float-coupled ODEs,
//! through [`crate::pump::Pump::chamber_terms`].

use serde::{Deserialize, Serialize};

/// Acceleration of the water columns in the hoses (report Section 6, item 1 of Section 9).
///
/// With incompressible water and an open valve, the column of length L and bore A_h carries the
/// chamber's flow q, and accelerating it needs the pressure rho L / A_h dq/dt (the acceleration
/// head). The discharging chamber's pressure rises by rho L_out/A_h dq/dt, the filling chamber's
/// falls by rho L_in/A_h dq/dt. On the piston this is an added mass
/// rho/A_h (L_out A_dis^2 + L_in A_suc^2), in phase with the piston acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FluidInertia {
    /// Length of hose between the supply and the inlet valves [m].
    pub inlet_hose_length_m: f64,
    /// Length of hose between the outlet valves and the delivery point [m].
    pub outlet_hose_length_m: f64,
}

/// Cavitation or gas release in a filling chamber (report Section 7: bubbles below 4 s).
///
/// A chamber's absolute pressure cannot fall below `release_pressure_pa` (the vapour pressure,
/// or a higher gas-release pressure). While a filling chamber is clamped, the inlet passes only
/// q_max = C A_o sqrt(2 (p_in,abs - p_release - p_crack)/rho) and a void of volume
/// (A |x'| - q_max) dt grows; the void collapses at the start of the next discharge stroke before
/// any water is delivered (lost volume). Fluid inertia is ignored while clamped.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cavitation {
    /// Absolute pressure at which the chamber is clamped [Pa].
    pub release_pressure_pa: f64,
}

/// Seal friction of constant magnitude against the motion (Coulomb), F_c sign(x').
///
/// While the piston is stopped, friction holds it against any net force smaller than F_c.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoulombFriction {
    /// Friction force magnitude [N].
    pub force_n: f64,
}

/// Check valves that open only above a cracking pressure difference.
///
/// An open valve adds p_crack to the pressure drop across it: the discharging chamber sits at
/// p_out + p_crack + orifice loss and the filling chamber at p_in - p_crack - orifice loss. In the
/// rod force this looks like Coulomb friction of p_crack (A1 + A2); the chamber pressures tell
/// the two apart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ValveCracking {
    /// Cracking pressure of each check valve [Pa].
    pub cracking_pressure_pa: f64,
}

/// The switchable effects of a pump; `None` is off (the report's model).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Effects {
    pub fluid_inertia: Option<FluidInertia>,
    pub cavitation: Option<Cavitation>,
    pub coulomb_friction: Option<CoulombFriction>,
    pub valve_cracking: Option<ValveCracking>,
}

impl Effects {
    /// Names of the effects that are on, in a fixed order.
    pub fn enabled_names(&self) -> Vec<&'static str> {
        let mut names = Vec::new();
        if self.fluid_inertia.is_some() {
            names.push("fluid_inertia");
        }
        if self.cavitation.is_some() {
            names.push("cavitation");
        }
        if self.coulomb_friction.is_some() {
            names.push("coulomb_friction");
        }
        if self.valve_cracking.is_some() {
            names.push("valve_cracking");
        }
        names
    }
}

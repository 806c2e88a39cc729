//! Checked physical parameters of the pump, the fluid and the static heads (SI units).
//!
//! Values here are already validated (see [`crate::config`]); the structs are plain data so
//! that studies, the optimiser and the calibrator can copy and modify them freely.

use super::seal::Seal;
use serde::{Deserialize, Serialize};

/// Standard gravity used when a file does not give `gravity_m_s2` [m/s^2] (the report's 9.81).
pub(crate) const DEFAULT_GRAVITY_M_S2: f64 = 9.81;
/// Standard atmosphere [Pa].
pub(crate) const DEFAULT_ATMOSPHERIC_PA: f64 = 101_325.0;

/// Geometry and coefficients of the double-acting pump (report Table 1 and Appendix A).
///
/// Chamber 1 is above the piston and annular (the rod passes through it), chamber 2 below.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PumpParams {
    /// Piston (and rod) mass m_p [kg].
    pub piston_mass_kg: f64,
    /// Bore D [m].
    pub piston_diameter_m: f64,
    /// Rod diameter d [m]; the rod passes through chamber 1.
    pub rod_diameter_m: f64,
    /// Inside length of the cylinder [m].
    pub cylinder_length_m: f64,
    /// Axial length of the piston [m]; free travel is cylinder length minus piston length.
    pub piston_length_m: f64,
    /// Diameter of each valve port (orifice) [m].
    pub orifice_diameter_m: f64,
    /// Discharge coefficient C_orifice of the ports [-] (report: 0.4136).
    pub orifice_coefficient: f64,
    /// Linear viscous damping c_visc [N s/m] (report: 1600).
    pub viscous_damping_n_s_m: f64,
    /// Height of the lower valves above the floor [m] (informational, Table 1).
    pub lower_valve_height_m: f64,
    /// Height of the upper valves above the floor [m] (informational, Table 1).
    pub upper_valve_height_m: f64,
    /// Inner diameter of the inlet and outlet hoses [m] (5/8 in = 15.9 mm).
    pub hose_inner_diameter_m: f64,
    /// The seal model (`[pump.seal]`); `fixed` adds nothing to c_visc and the friction.
    #[serde(default, skip_serializing_if = "Seal::is_fixed")]
    pub seal: Seal,
}

impl PumpParams {
    /// The NRC prototype of Table 1 with the report's fitted C_orifice and c_visc.
    pub fn nrc_prototype() -> Self {
        PumpParams {
            piston_mass_kg: 1.8303,
            piston_diameter_m: 0.0635,
            rod_diameter_m: 0.030,
            cylinder_length_m: 0.430,
            piston_length_m: 0.0,
            orifice_diameter_m: 0.0158,
            orifice_coefficient: 0.4136,
            viscous_damping_n_s_m: 1600.0,
            lower_valve_height_m: 0.680,
            upper_valve_height_m: 1.166,
            hose_inner_diameter_m: 0.0159,
            seal: Seal::Fixed,
        }
    }

    /// A2 = pi D^2 / 4, the full-bore area of chamber 2 (below the piston) [m^2].
    pub fn area_lower_m2(&self) -> f64 {
        std::f64::consts::PI * self.piston_diameter_m.powi(2) / 4.0
    }

    /// A1 = pi (D^2 - d^2) / 4, the annular area of chamber 1 (above the piston) [m^2].
    pub fn area_upper_m2(&self) -> f64 {
        std::f64::consts::PI * (self.piston_diameter_m.powi(2) - self.rod_diameter_m.powi(2)) / 4.0
    }

    /// Port area A_orifice [m^2].
    pub(crate) fn orifice_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.orifice_diameter_m.powi(2) / 4.0
    }

    /// Hose bore area [m^2].
    pub(crate) fn hose_area_m2(&self) -> f64 {
        std::f64::consts::PI * self.hose_inner_diameter_m.powi(2) / 4.0
    }

    /// Half of the free travel: the end stops sit at x = +-this from mid-stroke [m].
    pub fn half_travel_m(&self) -> f64 {
        0.5 * (self.cylinder_length_m - self.piston_length_m)
    }
}

/// The pumped fluid and the ambient conditions.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FluidParams {
    /// rho [kg/m^3].
    pub density_kg_m3: f64,
    /// Water temperature [deg C] (sets the vapour pressure unless given).
    pub temperature_c: f64,
    /// Vapour pressure, absolute [Pa].
    pub vapour_pressure_pa: f64,
    /// Atmospheric pressure, absolute [Pa].
    pub atmospheric_pressure_pa: f64,
    /// g [m/s^2].
    pub gravity_m_s2: f64,
}

impl FluidParams {
    /// Fresh water at `temperature_c`, standard atmosphere, g = 9.81.
    pub fn fresh_water(temperature_c: f64) -> Self {
        FluidParams {
            density_kg_m3: 1000.0,
            temperature_c,
            vapour_pressure_pa: vapour_pressure_water_pa(temperature_c),
            atmospheric_pressure_pa: DEFAULT_ATMOSPHERIC_PA,
            gravity_m_s2: DEFAULT_GRAVITY_M_S2,
        }
    }
}

/// Saturation vapour pressure of water over liquid [Pa], Buck (1996):
/// p_v = 611.21 exp((18.678 - T/234.5) (T / (257.14 + T))), T in deg C.
/// Gives 1.94 kPa at 17 C (the report quotes 1.9 kPa for its supply water).
///
/// Source: A. L. Buck, Buck Research CR-1A User's Manual, Appendix 1 (1996); updated from
/// J. Appl. Meteorol. 20 (1981) 1527-1532.
pub(crate) fn vapour_pressure_water_pa(temperature_c: f64) -> f64 {
    let t = temperature_c;
    611.21 * ((18.678 - t / 234.5) * (t / (257.14 + t))).exp()
}

/// Static heads of water at the valves [m] (positive: water surface above the valves).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Heads {
    /// Supply-side head: p_in = rho g h_in (gauge).
    pub inlet_head_m: f64,
    /// Delivery-side head: p_out = rho g h_out (gauge).
    pub outlet_head_m: f64,
}

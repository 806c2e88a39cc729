//! The `[pump]`, `[fluid]`, `[heads]` and `[effects]` tables shared by case, study and campaign
//! files, and their validation.

use super::limits::Range;
use super::Checker;
use crate::error::Result;
use crate::pump::seal::seawater_viscosity_pa_s;
use crate::pump::{
    vapour_pressure_water_pa, Cavitation, ClearanceSeal, CoulombFriction, Effects, FluidInertia,
    FluidParams, Heads, PumpParams, RingSeal, RodSeal, Seal, ValveCracking,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// `[pump]`: geometry and coefficients (report Table 1). `orifice_coefficient` and the damping
/// may be left out only in a calibration campaign (they are then fitted).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PumpSection {
    pub piston_mass_kg: f64,
    pub piston_diameter_m: f64,
    pub rod_diameter_m: f64,
    pub cylinder_length_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston_length_m: Option<f64>,
    pub orifice_diameter_m: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orifice_coefficient: Option<f64>,
    /// c_visc given directly [N s/m] ...
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_damping_n_s_m: Option<f64>,
    /// ... or from the film: c = mu A_s / c_p (report Appendix A), with `[fluid]`
    /// `dynamic_viscosity_pa_s`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sliding_area_m2: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub radial_clearance_m: Option<f64>,
    pub lower_valve_height_m: f64,
    pub upper_valve_height_m: f64,
    pub hose_inner_diameter_m: f64,
    /// `[pump.seal]` (docs/seals.md); `kind = "fixed"` when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seal: Option<SealSection>,
}

/// `[pump.seal]`: the seal model and its coefficients (docs/seals.md). Which keys a kind takes
/// is checked in [`SealSection::validate`].
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SealSection {
    /// `"fixed"` (default), `"rings"` or `"clearance"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    /// `rings`: piston-ring damping per metre of circumference pi D [N s/m^2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston_damping_n_s_m2: Option<f64>,
    /// `rings`: piston-ring Coulomb friction per metre of circumference pi D [N/m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub piston_friction_n_m: Option<f64>,
    /// `rings` and `clearance`: rod-seal damping per metre of circumference pi d_rod [N s/m^2].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rod_damping_n_s_m2: Option<f64>,
    /// `rings` and `clearance`: rod-seal Coulomb friction per metre of circumference pi d_rod [N/m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rod_friction_n_m: Option<f64>,
    /// `clearance`: radial clearance h of the piston gap [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clearance_m: Option<f64>,
    /// `clearance`: axial length L of the piston gap [m].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub length_m: Option<f64>,
    /// `clearance`: eccentricity of the piston in its bore, 0 to 1 (default 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub eccentricity: Option<f64>,
}

/// Range of the seal damping per metre of circumference [N s/m^2].
pub(crate) const SEAL_DAMPING_N_S_M2: Range = Range::closed(0.0, 1e7);
/// Range of the seal friction per metre of circumference [N/m].
pub(crate) const SEAL_FRICTION_N_M: Range = Range::closed(0.0, 1e6);
/// Range of the radial clearance of a clearance seal [m] (also below 5 % of the bore).
pub(crate) const SEAL_CLEARANCE_M: Range = Range::positive(0.01);
/// Range of the gap length of a clearance seal [m].
pub(crate) const SEAL_LENGTH_M: Range = Range::positive(10.0);
/// Largest clearance over bore: the thin-film laws need h << D.
pub(crate) const MAX_CLEARANCE_OVER_BORE: f64 = 0.05;
/// Range of `fluid.salinity_g_kg` (Sharqawy et al. 2010 fit) [g/kg].
pub(crate) const SALINITY_G_KG: Range = Range::closed(0.0, 150.0);

/// `[fluid]`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FluidSection {
    pub density_kg_m3: f64,
    pub temperature_c: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vapour_pressure_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub atmospheric_pressure_pa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub gravity_m_s2: Option<f64>,
    /// Needed only for c_visc from the film (`sliding_area_m2`, `radial_clearance_m`); with a
    /// clearance seal it overrides the viscosity from the temperature and salinity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dynamic_viscosity_pa_s: Option<f64>,
    /// Absolute salinity [g/kg] for the clearance seal's viscosity: 0 (fresh water, the
    /// default) to 150; sea water is about 35.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub salinity_g_kg: Option<f64>,
}

/// `[heads]` (the keys may also stand at the top level of a case file).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct HeadsSection {
    pub inlet_head_m: f64,
    pub outlet_head_m: f64,
}

/// One effect's table; `enabled = false` switches a written-down effect off.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FluidInertiaSection {
    #[serde(default = "enabled_when_written")]
    pub enabled: bool,
    pub inlet_hose_length_m: f64,
    pub outlet_hose_length_m: f64,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CavitationSection {
    #[serde(default = "enabled_when_written")]
    pub enabled: bool,
    /// Absolute clamp pressure [Pa]; the fluid's vapour pressure when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub release_pressure_pa: Option<f64>,
    /// Share of the unfilled volume that stays as a void, in [0, 1]: 1 vaporous (default),
    /// 0 gaseous (the pressure floors and recovers with no void to refill).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub void_persistence: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoulombFrictionSection {
    #[serde(default = "enabled_when_written")]
    pub enabled: bool,
    pub force_n: f64,
    /// Stribeck excess (breakaway minus running friction) [N]; 0 when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stribeck_force_n: Option<f64>,
    /// Stribeck velocity [m/s]; required (> 0) with `stribeck_force_n` > 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stribeck_velocity_m_s: Option<f64>,
    /// Regularisation velocity of the transition through zero velocity [m/s]; 0 (ideal sign)
    /// when left out.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub regularisation_velocity_m_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ValveCrackingSection {
    #[serde(default = "enabled_when_written")]
    pub enabled: bool,
    pub cracking_pressure_pa: f64,
}

/// Heights and heads [m]: valve heights, inlet and outlet heads.
const HEIGHT_M: Range = Range::closed(-1000.0, 1000.0);

/// Hose lengths of the fluid inertia [m].
const HOSE_LENGTH_M: Range = Range::closed(0.0, 1e4);

/// `enabled` of an effect's table when left out: a written-down effect is on.
fn enabled_when_written() -> bool {
    true
}

/// `[effects]`: physics the NRC model lacks, each off unless its table is present.
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EffectsSection {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fluid_inertia: Option<FluidInertiaSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cavitation: Option<CavitationSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb_friction: Option<CoulombFrictionSection>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub valve_cracking: Option<ValveCrackingSection>,
}

impl EffectsSection {
    /// The effects of `self` and `other` together; the name of an effect both give is the
    /// error.
    pub fn combined(&self, other: &EffectsSection) -> std::result::Result<Self, &'static str> {
        fn one<T: Copy>(
            a: Option<T>,
            b: Option<T>,
            name: &'static str,
        ) -> std::result::Result<Option<T>, &'static str> {
            match (a, b) {
                (Some(_), Some(_)) => Err(name),
                (a, b) => Ok(a.or(b)),
            }
        }
        Ok(EffectsSection {
            fluid_inertia: one(self.fluid_inertia, other.fluid_inertia, "fluid_inertia")?,
            cavitation: one(self.cavitation, other.cavitation, "cavitation")?,
            coulomb_friction: one(
                self.coulomb_friction,
                other.coulomb_friction,
                "coulomb_friction",
            )?,
            valve_cracking: one(self.valve_cracking, other.valve_cracking, "valve_cracking")?,
        })
    }
}

impl FluidSection {
    /// Checked fluid; vapour pressure from the temperature (Buck 1996) unless given.
    pub fn validate(&self, path: &Path) -> Result<FluidParams> {
        let c = Checker { path };
        let density = c.range(
            "fluid.density_kg_m3",
            self.density_kg_m3,
            Range::closed(500.0, 2000.0),
        )?;
        let temperature = c.within("fluid.temperature_c", self.temperature_c, -2.0, 100.0)?;
        let atm = c.range(
            "fluid.atmospheric_pressure_pa",
            self.atmospheric_pressure_pa
                .unwrap_or(crate::pump::params::DEFAULT_ATMOSPHERIC_PA),
            Range::positive(1e7),
        )?;
        let vapour = match self.vapour_pressure_pa {
            Some(p) => c.range("fluid.vapour_pressure_pa", p, Range::closed(0.0, 1e7))?,
            None => vapour_pressure_water_pa(temperature),
        };
        c.refuse_if(vapour >= atm, "fluid.vapour_pressure_pa", || {
            format!("vapour pressure {vapour} Pa is not below the atmospheric pressure {atm} Pa")
        })?;
        let g = c.range(
            "fluid.gravity_m_s2",
            self.gravity_m_s2
                .unwrap_or(crate::pump::params::DEFAULT_GRAVITY_M_S2),
            Range::positive(30.0),
        )?;
        if let Some(mu) = self.dynamic_viscosity_pa_s {
            c.range("fluid.dynamic_viscosity_pa_s", mu, Range::positive(10.0))?;
        }
        if let Some(sal) = self.salinity_g_kg {
            c.range("fluid.salinity_g_kg", sal, SALINITY_G_KG)?;
        }
        Ok(FluidParams {
            density_kg_m3: density,
            temperature_c: temperature,
            vapour_pressure_pa: vapour,
            atmospheric_pressure_pa: atm,
            gravity_m_s2: g,
        })
    }
}

/// Range of a pump diameter (piston, orifice; the rod's upper bound) [m].
pub(crate) const DIAMETER_M: Range = Range::positive(2.0);
/// Range of `pump.cylinder_length_m` [m].
pub(crate) const CYLINDER_LENGTH_M: Range = Range::positive(20.0);

/// The checked bore of a pump [m] (a step of [`PumpSection::validate`]).
struct Bore {
    piston_diameter_m: f64,
    rod_diameter_m: f64,
    orifice_diameter_m: f64,
    cylinder_length_m: f64,
    piston_length_m: f64,
}

impl PumpSection {
    /// Checked pump. `orifice_coefficient` and c_visc are required here; a campaign that
    /// fits them fills them in first. `fluid` gives the viscosity for the film damping model.
    pub fn validate(&self, path: &Path, fluid: &FluidSection) -> Result<PumpParams> {
        let c = Checker { path };
        let bore = self.bore(&c)?;
        let coefficient = match self.orifice_coefficient {
            Some(v) => c.within("pump.orifice_coefficient", v, 1e-3, 1.0)?,
            None => {
                return c.fail(
                    "pump.orifice_coefficient",
                    "missing (required outside a calibration campaign)",
                )
            }
        };
        let (seal, damping) = self.seal_and_damping(path, fluid, bore.piston_diameter_m)?;
        Ok(PumpParams {
            piston_mass_kg: c.range(
                "pump.piston_mass_kg",
                self.piston_mass_kg,
                Range::positive(1e4),
            )?,
            piston_diameter_m: bore.piston_diameter_m,
            rod_diameter_m: bore.rod_diameter_m,
            cylinder_length_m: bore.cylinder_length_m,
            piston_length_m: bore.piston_length_m,
            orifice_diameter_m: bore.orifice_diameter_m,
            orifice_coefficient: coefficient,
            viscous_damping_n_s_m: damping,
            lower_valve_height_m: c.range(
                "pump.lower_valve_height_m",
                self.lower_valve_height_m,
                HEIGHT_M,
            )?,
            upper_valve_height_m: c.range(
                "pump.upper_valve_height_m",
                self.upper_valve_height_m,
                HEIGHT_M,
            )?,
            hose_inner_diameter_m: c.range(
                "pump.hose_inner_diameter_m",
                self.hose_inner_diameter_m,
                Range::positive(2.0),
            )?,
            seal,
        })
    }

    /// The checked bore: each diameter and length in its range, the rod narrower than the
    /// piston, the orifice no wider than the bore and the piston shorter than the cylinder.
    fn bore(&self, c: &Checker) -> Result<Bore> {
        let d = c.range("pump.piston_diameter_m", self.piston_diameter_m, DIAMETER_M)?;
        let rod = c.range(
            "pump.rod_diameter_m",
            self.rod_diameter_m,
            Range::closed(0.0, 2.0),
        )?;
        c.refuse_if(rod >= d, "pump.rod_diameter_m", || {
            format!("rod diameter {rod} m must be smaller than the piston diameter {d} m")
        })?;
        let orifice = c.range(
            "pump.orifice_diameter_m",
            self.orifice_diameter_m,
            DIAMETER_M,
        )?;
        c.refuse_if(orifice > d, "pump.orifice_diameter_m", || {
            format!("orifice diameter {orifice} m is wider than the bore {d} m")
        })?;
        let length = c.range(
            "pump.cylinder_length_m",
            self.cylinder_length_m,
            CYLINDER_LENGTH_M,
        )?;
        let piston_length = c.range(
            "pump.piston_length_m",
            self.piston_length_m.unwrap_or(0.0),
            Range::closed(0.0, 20.0),
        )?;
        c.refuse_if(piston_length >= length, "pump.piston_length_m", || {
            format!("piston length {piston_length} m leaves no travel in a {length} m cylinder")
        })?;
        Ok(Bore {
            piston_diameter_m: d,
            rod_diameter_m: rod,
            orifice_diameter_m: orifice,
            cylinder_length_m: length,
            piston_length_m: piston_length,
        })
    }

    /// The checked seal of a piston of diameter `d_m` (fixed when `[pump.seal]` is left out)
    /// and c_visc: rings and clearance seals give damping of their own (c_visc adds to it),
    /// so only a fixed seal needs c_visc.
    fn seal_and_damping(&self, path: &Path, fluid: &FluidSection, d_m: f64) -> Result<(Seal, f64)> {
        let seal = match &self.seal {
            Some(section) => section.validate(path, fluid, d_m)?,
            None => Seal::Fixed,
        };
        let damping = match self.damping(path, fluid)? {
            Some(v) => v,
            None if !seal.is_fixed() => 0.0,
            None => {
                return Checker { path }.fail(
                    "pump.viscous_damping_n_s_m",
                    "missing: give it, or `sliding_area_m2` and `radial_clearance_m` with `fluid.dynamic_viscosity_pa_s`",
                )
            }
        };
        Ok((seal, damping))
    }

    /// c_visc from `viscous_damping_n_s_m`, or mu A_s / c_p; `None` when neither is given.
    pub fn damping(&self, path: &Path, fluid: &FluidSection) -> Result<Option<f64>> {
        let c = Checker { path };
        match (self.viscous_damping_n_s_m, self.sliding_area_m2, self.radial_clearance_m) {
            (Some(v), None, None) => Ok(Some(c.range(
                "pump.viscous_damping_n_s_m",
                v,
                Range::closed(0.0, 1e7),
            )?)),
            (Some(_), _, _) => c.fail(
                "pump.viscous_damping_n_s_m",
                "give either viscous_damping_n_s_m or sliding_area_m2 + radial_clearance_m, not both",
            ),
            (None, Some(area), Some(clearance)) => {
                let area = c.range("pump.sliding_area_m2", area, Range::positive(100.0))?;
                let clearance =
                    c.range("pump.radial_clearance_m", clearance, Range::positive(0.1))?;
                let Some(mu) = fluid.dynamic_viscosity_pa_s else {
                    return c.fail(
                        "fluid.dynamic_viscosity_pa_s",
                        "needed for the film damping model (pump.sliding_area_m2, pump.radial_clearance_m)",
                    );
                };
                Ok(Some(mu * area / clearance))
            }
            (None, Some(_), None) => c.fail("pump.radial_clearance_m", "missing (needed with sliding_area_m2)"),
            (None, None, Some(_)) => c.fail("pump.sliding_area_m2", "missing (needed with radial_clearance_m)"),
            (None, None, None) => Ok(None),
        }
    }
}

impl HeadsSection {
    /// Checked heads; the outlet head must not be below the inlet head (otherwise water flows
    /// straight through both valve pairs and the pump model does not apply).
    pub fn validate(&self, path: &Path, prefix: &str) -> Result<Heads> {
        let c = Checker { path };
        let inlet = c.range(
            &format!("{prefix}inlet_head_m"),
            self.inlet_head_m,
            HEIGHT_M,
        )?;
        let outlet = c.range(
            &format!("{prefix}outlet_head_m"),
            self.outlet_head_m,
            HEIGHT_M,
        )?;
        c.refuse_if(outlet < inlet, &format!("{prefix}outlet_head_m"), || {
                format!("outlet head {outlet} m is below the inlet head {inlet} m: the water would flow through the pump unaided")
        })?;
        Ok(Heads {
            inlet_head_m: inlet,
            outlet_head_m: outlet,
        })
    }
}

/// Checked seal friction: Coulomb force, optional Stribeck peak (excess and velocity, both
/// needed) and regularisation velocity.
fn friction_of(c: &Checker, f: &CoulombFrictionSection) -> Result<CoulombFriction> {
    let force = |key: &str, v: f64| {
        crate::config::limits::checked_force(c.path, key, c.non_negative(key, v)?)
    };
    let mut out = CoulombFriction::coulomb(force("effects.coulomb_friction.force_n", f.force_n)?);
    if let Some(fs) = f.stribeck_force_n {
        out.stribeck_force_n = force("effects.coulomb_friction.stribeck_force_n", fs)?;
    }
    match f.stribeck_velocity_m_s {
        Some(vs) => {
            out.stribeck_velocity_m_s = c.range(
                "effects.coulomb_friction.stribeck_velocity_m_s",
                vs,
                Range::positive(10.0),
            )?
        }
        None if out.stribeck_force_n > 0.0 => {
            return c.fail(
                "effects.coulomb_friction.stribeck_velocity_m_s",
                "is required (> 0) when stribeck_force_n > 0",
            )
        }
        None => {}
    }
    if let Some(vr) = f.regularisation_velocity_m_s {
        out.regularisation_velocity_m_s = c.range(
            "effects.coulomb_friction.regularisation_velocity_m_s",
            vr,
            Range::closed(0.0, 10.0),
        )?;
    }
    Ok(out)
}

impl EffectsSection {
    /// Checked effects; the cavitation release pressure defaults to the vapour pressure.
    pub fn validate(&self, path: &Path, fluid: &FluidParams) -> Result<Effects> {
        let c = Checker { path };
        let mut e = Effects::default();
        if let Some(f) = self.fluid_inertia.filter(|f| f.enabled) {
            e.fluid_inertia = Some(FluidInertia {
                inlet_hose_length_m: c.range(
                    "effects.fluid_inertia.inlet_hose_length_m",
                    f.inlet_hose_length_m,
                    HOSE_LENGTH_M,
                )?,
                outlet_hose_length_m: c.range(
                    "effects.fluid_inertia.outlet_hose_length_m",
                    f.outlet_hose_length_m,
                    HOSE_LENGTH_M,
                )?,
            });
        }
        if let Some(cav) = self.cavitation.filter(|f| f.enabled) {
            let p = match cav.release_pressure_pa {
                Some(p) => c.range(
                    "effects.cavitation.release_pressure_pa",
                    p,
                    Range::closed(0.0, 1e7),
                )?,
                None => fluid.vapour_pressure_pa,
            };
            c.refuse_if(
                p >= fluid.atmospheric_pressure_pa,
                "effects.cavitation.release_pressure_pa",
                || format!("{p} Pa (absolute) is not below the atmosphere"),
            )?;
            let void_persistence = match cav.void_persistence {
                Some(v) => c.within("effects.cavitation.void_persistence", v, 0.0, 1.0)?,
                None => 1.0,
            };
            e.cavitation = Some(Cavitation {
                release_pressure_pa: p,
                void_persistence,
            });
        }
        if let Some(f) = self.coulomb_friction.filter(|f| f.enabled) {
            e.coulomb_friction = Some(friction_of(&c, &f)?);
        }
        if let Some(v) = self.valve_cracking.filter(|f| f.enabled) {
            e.valve_cracking = Some(ValveCracking {
                cracking_pressure_pa: c.range(
                    "effects.valve_cracking.cracking_pressure_pa",
                    v.cracking_pressure_pa,
                    Range::closed(0.0, 1e7),
                )?,
            });
        }
        Ok(e)
    }

    /// The table that writes `effects` back (for `calibrate --write-pump`).
    pub fn from_effects(e: &Effects) -> Self {
        EffectsSection {
            fluid_inertia: e.fluid_inertia.map(|f| FluidInertiaSection {
                enabled: true,
                inlet_hose_length_m: f.inlet_hose_length_m,
                outlet_hose_length_m: f.outlet_hose_length_m,
            }),
            cavitation: e.cavitation.map(|c| CavitationSection {
                enabled: true,
                release_pressure_pa: Some(c.release_pressure_pa),
                void_persistence: (c.void_persistence != 1.0).then_some(c.void_persistence),
            }),
            coulomb_friction: e.coulomb_friction.map(|f| CoulombFrictionSection {
                enabled: true,
                force_n: f.force_n,
                stribeck_force_n: (f.stribeck_force_n != 0.0).then_some(f.stribeck_force_n),
                stribeck_velocity_m_s: (f.stribeck_force_n != 0.0)
                    .then_some(f.stribeck_velocity_m_s),
                regularisation_velocity_m_s: (f.regularisation_velocity_m_s != 0.0)
                    .then_some(f.regularisation_velocity_m_s),
            }),
            valve_cracking: e.valve_cracking.map(|v| ValveCrackingSection {
                enabled: true,
                cracking_pressure_pa: v.cracking_pressure_pa,
            }),
        }
    }
}

impl PumpSection {
    /// The table that writes `p` back (for `calibrate --write-pump`).
    pub(crate) fn from_params(p: &PumpParams) -> Self {
        PumpSection {
            piston_mass_kg: p.piston_mass_kg,
            piston_diameter_m: p.piston_diameter_m,
            rod_diameter_m: p.rod_diameter_m,
            cylinder_length_m: p.cylinder_length_m,
            piston_length_m: Some(p.piston_length_m),
            orifice_diameter_m: p.orifice_diameter_m,
            orifice_coefficient: Some(p.orifice_coefficient),
            viscous_damping_n_s_m: Some(p.viscous_damping_n_s_m),
            sliding_area_m2: None,
            radial_clearance_m: None,
            lower_valve_height_m: p.lower_valve_height_m,
            upper_valve_height_m: p.upper_valve_height_m,
            hose_inner_diameter_m: p.hose_inner_diameter_m,
            seal: SealSection::from_seal(&p.seal),
        }
    }
}

impl SealSection {
    /// The checked seal of a piston of diameter `d_m`; the clearance seal's viscosity from
    /// `fluid` ([`FluidSection::viscosity_pa_s`]).
    pub fn validate(&self, path: &Path, fluid: &FluidSection, d_m: f64) -> Result<Seal> {
        let c = Checker { path };
        let kind = self.kind.as_deref().unwrap_or("fixed");
        let given = |key: &'static str, v: Option<f64>| v.map(|_| key);
        let piston_keys = [
            given(
                "pump.seal.piston_damping_n_s_m2",
                self.piston_damping_n_s_m2,
            ),
            given("pump.seal.piston_friction_n_m", self.piston_friction_n_m),
        ];
        let gap_keys = [
            given("pump.seal.clearance_m", self.clearance_m),
            given("pump.seal.length_m", self.length_m),
            given("pump.seal.eccentricity", self.eccentricity),
        ];
        let rod_keys = [
            given("pump.seal.rod_damping_n_s_m2", self.rod_damping_n_s_m2),
            given("pump.seal.rod_friction_n_m", self.rod_friction_n_m),
        ];
        let refuse = |keys: &[Option<&'static str>], why: &str| -> Result<()> {
            match keys.iter().flatten().next() {
                Some(key) => c.fail(key, format!("not a key of kind = \"{kind}\": {why}")),
                None => Ok(()),
            }
        };
        let per_metre = |key: &str, v: Option<f64>, range: Range| -> Result<f64> {
            c.range(key, v.unwrap_or(0.0), range)
        };
        let rod = || -> Result<RodSeal> {
            Ok(RodSeal {
                rod_damping_n_s_m2: per_metre(
                    "pump.seal.rod_damping_n_s_m2",
                    self.rod_damping_n_s_m2,
                    SEAL_DAMPING_N_S_M2,
                )?,
                rod_friction_n_m: per_metre(
                    "pump.seal.rod_friction_n_m",
                    self.rod_friction_n_m,
                    SEAL_FRICTION_N_M,
                )?,
            })
        };
        match kind {
            "fixed" => {
                let why = "the fixed seal is pump.viscous_damping_n_s_m and [effects] friction";
                refuse(&piston_keys, why)?;
                refuse(&gap_keys, why)?;
                refuse(&rod_keys, why)?;
                Ok(Seal::Fixed)
            }
            "rings" => {
                refuse(&gap_keys, "a ring-sealed piston has no leaking gap")?;
                Ok(Seal::Rings(RingSeal {
                    piston_damping_n_s_m2: per_metre(
                        "pump.seal.piston_damping_n_s_m2",
                        self.piston_damping_n_s_m2,
                        SEAL_DAMPING_N_S_M2,
                    )?,
                    piston_friction_n_m: per_metre(
                        "pump.seal.piston_friction_n_m",
                        self.piston_friction_n_m,
                        SEAL_FRICTION_N_M,
                    )?,
                    rod: rod()?,
                }))
            }
            "clearance" => {
                refuse(&piston_keys, "a clearance seal has no piston ring")?;
                Ok(Seal::Clearance(self.clearance(&c, fluid, d_m, rod()?)?))
            }
            other => c.fail(
                "pump.seal.kind",
                format!("unknown seal kind \"{other}\": use \"fixed\", \"rings\" or \"clearance\""),
            ),
        }
    }

    fn clearance(
        &self,
        c: &Checker<'_>,
        fluid: &FluidSection,
        d_m: f64,
        rod: RodSeal,
    ) -> Result<ClearanceSeal> {
        let Some(h) = self.clearance_m else {
            return c.fail(
                "pump.seal.clearance_m",
                "missing (needed with kind = \"clearance\")",
            );
        };
        let Some(length) = self.length_m else {
            return c.fail(
                "pump.seal.length_m",
                "missing (needed with kind = \"clearance\")",
            );
        };
        let h = c.range("pump.seal.clearance_m", h, SEAL_CLEARANCE_M)?;
        c.refuse_if(
            h > MAX_CLEARANCE_OVER_BORE * d_m,
            "pump.seal.clearance_m",
            || {
                format!(
                    "clearance {h} m is more than {} of the bore {d_m} m: the thin-film laws \
                     need h << D",
                    MAX_CLEARANCE_OVER_BORE
                )
            },
        )?;
        Ok(ClearanceSeal {
            clearance_m: h,
            length_m: c.range("pump.seal.length_m", length, SEAL_LENGTH_M)?,
            eccentricity: c.within(
                "pump.seal.eccentricity",
                self.eccentricity.unwrap_or(0.0),
                0.0,
                1.0,
            )?,
            viscosity_pa_s: fluid.viscosity_pa_s(c.path)?,
            rod,
        })
    }

    /// The table that writes `seal` back; `None` for the default `fixed`.
    pub(crate) fn from_seal(seal: &Seal) -> Option<Self> {
        let mut out = SealSection {
            kind: Some(seal.kind_name().to_string()),
            ..SealSection::default()
        };
        let rod = |out: &mut SealSection, r: &RodSeal| {
            out.rod_damping_n_s_m2 = Some(r.rod_damping_n_s_m2);
            out.rod_friction_n_m = Some(r.rod_friction_n_m);
        };
        match seal {
            Seal::Fixed => return None,
            Seal::Rings(r) => {
                out.piston_damping_n_s_m2 = Some(r.piston_damping_n_s_m2);
                out.piston_friction_n_m = Some(r.piston_friction_n_m);
                rod(&mut out, &r.rod);
            }
            Seal::Clearance(g) => {
                out.clearance_m = Some(g.clearance_m);
                out.length_m = Some(g.length_m);
                out.eccentricity = Some(g.eccentricity);
                rod(&mut out, &g.rod);
            }
        }
        Some(out)
    }
}

impl FluidSection {
    /// The water's dynamic viscosity [Pa s]: `dynamic_viscosity_pa_s` when given, otherwise
    /// Sharqawy et al. (2010) at `temperature_c` and `salinity_g_kg` (0 to 100 C).
    pub fn viscosity_pa_s(&self, path: &Path) -> Result<f64> {
        let c = Checker { path };
        if let Some(mu) = self.dynamic_viscosity_pa_s {
            return c.range("fluid.dynamic_viscosity_pa_s", mu, Range::positive(10.0));
        }
        let t = c.within("fluid.temperature_c", self.temperature_c, 0.0, 100.0)?;
        let s = c.range(
            "fluid.salinity_g_kg",
            self.salinity_g_kg.unwrap_or(0.0),
            SALINITY_G_KG,
        )?;
        Ok(seawater_viscosity_pa_s(t, s))
    }
}

/// The effects a leaking (clearance-sealed) piston cannot have yet: the hose columns and
/// cavitation make the valve flows depend on the chamber accelerations and voids, which the
/// leak's chamber law (docs/seals.md) does not solve. Refused by name.
pub(crate) fn check_seal_effects(
    path: &Path,
    params: &PumpParams,
    effects: &Effects,
) -> Result<()> {
    let c = Checker { path };
    if !matches!(params.seal, Seal::Clearance(_)) {
        return Ok(());
    }
    let why = "is not supported with pump.seal.kind = \"clearance\" (the leaking chamber law \
               is steady: no hose inertia, no cavitation; docs/seals.md)";
    if effects.fluid_inertia.is_some() {
        return c.fail("effects.fluid_inertia", why);
    }
    if effects.cavitation.is_some() {
        return c.fail("effects.cavitation", why);
    }
    Ok(())
}

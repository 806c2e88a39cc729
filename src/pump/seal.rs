//! Seal models (`[pump.seal]`, issue 20): what the piston ring and the rod seal dissipate, and,
//! for a ringless piston in a close-fitting bore, what leaks past it.
//!
//! * `fixed` (the default): the lumped `viscous_damping_n_s_m` and the `[effects]` friction of
//!   the report's model; the seal adds nothing.
//! * `rings`: damping and Coulomb friction per metre of seal circumference, for the piston
//!   ring (circumference pi D) and the rod seal (pi d):
//!   c = c'_p pi D + c'_r pi d,  F_c = f'_p pi D + f'_r pi d.
//! * `clearance`: no piston ring, an annular gap of radial clearance h and length L between the
//!   piston and the bore, relative eccentricity e. Thin-film (Couette) shear gives the damping
//!   c = mu pi D L / h; the pressure difference drives the plane-Poiseuille leakage
//!   Q = pi D h^3 (1 + 1.5 e^2) dp / (12 mu L) from the high- to the low-pressure chamber
//!   (White, *Viscous Fluid Flow*, 3rd ed. (2006), sections 3-2 and 3-3.7; the eccentric
//!   factor 1 + 1.5 e^2 is the lubrication result for an eccentric annulus). The rod seal adds
//!   its terms as for `rings`.
//!
//! The leak enters the chamber law in [`crate::pump::leak`]. The viscosity comes from the
//! water temperature and salinity ([`water_viscosity_pa_s`]).

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// The rod seal's coefficients per metre of rod circumference pi d.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RodSeal {
    /// Damping per metre of rod circumference [N s/m^2].
    pub rod_damping_n_s_m2: f64,
    /// Coulomb friction per metre of rod circumference [N/m].
    pub rod_friction_n_m: f64,
}

impl RodSeal {
    /// Damping of the rod seal on a rod of diameter `d_rod_m` [N s/m].
    pub fn damping_n_s_m(&self, d_rod_m: f64) -> f64 {
        self.rod_damping_n_s_m2 * PI * d_rod_m
    }

    /// Coulomb friction of the rod seal on a rod of diameter `d_rod_m` [N].
    pub fn friction_n(&self, d_rod_m: f64) -> f64 {
        self.rod_friction_n_m * PI * d_rod_m
    }
}

/// `kind = "rings"`: a piston ring and a rod seal, each with damping and friction per metre.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RingSeal {
    /// Damping per metre of piston circumference [N s/m^2].
    pub piston_damping_n_s_m2: f64,
    /// Coulomb friction per metre of piston circumference [N/m].
    pub piston_friction_n_m: f64,
    #[serde(flatten)]
    pub rod: RodSeal,
}

/// `kind = "clearance"`: a ringless piston in an annular gap, with a rod seal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClearanceSeal {
    /// Radial clearance h between the piston and the bore [m].
    pub clearance_m: f64,
    /// Axial length L of the gap (the piston's sealing land) [m].
    pub length_m: f64,
    /// Relative eccentricity e of the piston in the bore, 0 (concentric) to 1 [-].
    pub eccentricity: f64,
    /// Dynamic viscosity mu of the water in the gap [Pa s] (from `[fluid]`).
    pub viscosity_pa_s: f64,
    #[serde(flatten)]
    pub rod: RodSeal,
}

impl ClearanceSeal {
    /// Couette damping of the gap on a piston of diameter `d_m`: mu pi D L / h [N s/m].
    pub(crate) fn couette_damping_n_s_m(&self, d_m: f64) -> f64 {
        self.viscosity_pa_s * PI * d_m * self.length_m / self.clearance_m
    }

    /// Leakage conductance of the gap: G = pi D h^3 (1 + 1.5 e^2) / (12 mu L), so that the
    /// leak is Q = G dp [m^3/(s Pa)].
    pub fn conductance_m3_s_pa(&self, d_m: f64) -> f64 {
        PI * d_m * self.clearance_m.powi(3) * (1.0 + 1.5 * self.eccentricity.powi(2))
            / (12.0 * self.viscosity_pa_s * self.length_m)
    }

    /// Reynolds number of the gap flow, rho U h / mu, with U the mean speed of the water in
    /// the gap relative to the bore: the Poiseuille mean Q / (pi D h) plus half the piston
    /// speed (the Couette mean). Laminar below about 2000 ([`LAMINAR_GAP_REYNOLDS`]).
    pub(crate) fn gap_reynolds(
        &self,
        density_kg_m3: f64,
        d_m: f64,
        leak_m3_s: f64,
        v_m_s: f64,
    ) -> f64 {
        let u = leak_m3_s.abs() / (PI * d_m * self.clearance_m) + 0.5 * v_m_s.abs();
        density_kg_m3 * u * self.clearance_m / self.viscosity_pa_s
    }
}

/// Gap Reynolds number below which the annulus flow is laminar (the laws above hold).
pub(crate) const LAMINAR_GAP_REYNOLDS: f64 = 2000.0;

/// The seal model of the pump (`[pump.seal]`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Seal {
    /// The report's lumped damping and the `[effects]` friction; the seal adds nothing.
    #[default]
    Fixed,
    Rings(RingSeal),
    Clearance(ClearanceSeal),
}

impl Seal {
    /// Whether this is the default `fixed` kind (which writes nothing).
    pub(crate) fn is_fixed(&self) -> bool {
        matches!(self, Seal::Fixed)
    }

    /// The `kind` key's value.
    pub(crate) fn kind_name(&self) -> &'static str {
        match self {
            Seal::Fixed => "fixed",
            Seal::Rings(_) => "rings",
            Seal::Clearance(_) => "clearance",
        }
    }

    /// Damping the seals add on a piston of diameter `d_m` and a rod of `d_rod_m` [N s/m]
    /// (0 for `fixed`).
    pub fn damping_n_s_m(&self, d_m: f64, d_rod_m: f64) -> f64 {
        match self {
            Seal::Fixed => 0.0,
            Seal::Rings(r) => r.piston_damping_n_s_m2 * PI * d_m + r.rod.damping_n_s_m(d_rod_m),
            Seal::Clearance(c) => c.couette_damping_n_s_m(d_m) + c.rod.damping_n_s_m(d_rod_m),
        }
    }

    /// Coulomb friction the seals add [N] (0 for `fixed`).
    pub fn friction_n(&self, d_m: f64, d_rod_m: f64) -> f64 {
        match self {
            Seal::Fixed => 0.0,
            Seal::Rings(r) => r.piston_friction_n_m * PI * d_m + r.rod.friction_n(d_rod_m),
            Seal::Clearance(c) => c.rod.friction_n(d_rod_m),
        }
    }

    /// The leakage conductance past the piston [m^3/(s Pa)]; `None` for a sealed piston.
    pub fn conductance_m3_s_pa(&self, d_m: f64) -> Option<f64> {
        match self {
            Seal::Clearance(c) => Some(c.conductance_m3_s_pa(d_m)),
            _ => None,
        }
    }
}

/// Dynamic viscosity of pure water at 1 atm [Pa s], Sharqawy, Lienhard and Zubair (2010)
/// eq. 22, their fit to the IAPWS 2008 formulation (within 0.05 % for 0-180 C):
/// mu_w = 4.2844e-5 + 1 / (0.157 (t + 64.993)^2 - 91.296), t in deg C.
///
/// Source: M. H. Sharqawy, J. H. Lienhard V, S. M. Zubair, Thermophysical properties of
/// seawater: a review of existing correlations and data, Desalination and Water Treatment 16
/// (2010) 354-380, doi:10.5004/dwt.2010.1079.
pub fn water_viscosity_pa_s(temperature_c: f64) -> f64 {
    let t = temperature_c;
    4.2844e-5 + 1.0 / (0.157 * (t + 64.993).powi(2) - 91.296)
}

/// Dynamic viscosity of sea water [Pa s] at `temperature_c` and absolute salinity
/// `salinity_g_kg`, Sharqawy et al. (2010) eq. 23 (after Isdale et al. 1972; within 1.5 %):
/// mu_sw = mu_w (1 + A S + B S^2), S in kg/kg,
/// A = 1.541 + 1.998e-2 t - 9.52e-5 t^2, B = 7.974 - 7.561e-2 t + 4.724e-4 t^2.
/// Salinity 0 gives [`water_viscosity_pa_s`].
pub fn seawater_viscosity_pa_s(temperature_c: f64, salinity_g_kg: f64) -> f64 {
    let t = temperature_c;
    let s = salinity_g_kg / 1000.0;
    let a = 1.541 + 1.998e-2 * t - 9.52e-5 * t * t;
    let b = 7.974 - 7.561e-2 * t + 4.724e-4 * t * t;
    water_viscosity_pa_s(t) * (1.0 + a * s + b * s * s)
}

/// The seal's figures of a run (`seal` in `simulate`'s summary.json; `rings` and
/// `clearance` only).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SealReport {
    /// `"rings"` or `"clearance"`.
    pub kind: String,
    /// Damping the seals add at this geometry [N s/m].
    pub damping_n_s_m: f64,
    /// Coulomb friction the seals add [N].
    pub friction_n: f64,
    /// Clearance only: the gap conductance G [m^3/(s Pa)].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leak_conductance_m3_s_pa: Option<f64>,
    /// Clearance only: the water's viscosity in the gap [Pa s].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_pa_s: Option<f64>,
    /// Clearance only: the largest gap Reynolds number of the run
    /// ([`ClearanceSeal::gap_reynolds`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_gap_reynolds: Option<f64>,
    /// Clearance only: whether the gap flow stayed laminar (Re below 2000), where the
    /// Couette and Poiseuille laws hold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub laminar: Option<bool>,
}

impl SealReport {
    /// The report of a run of `pump` with `samples`; `None` for the `fixed` seal.
    pub fn of(pump: &super::Pump, samples: &[crate::series::Sample]) -> Option<Self> {
        let p = &pump.params;
        let (d, d_rod) = (p.piston_diameter_m, p.rod_diameter_m);
        let mut report = SealReport {
            kind: p.seal.kind_name().to_string(),
            damping_n_s_m: p.seal.damping_n_s_m(d, d_rod),
            friction_n: p.seal.friction_n(d, d_rod),
            leak_conductance_m3_s_pa: None,
            viscosity_pa_s: None,
            max_gap_reynolds: None,
            laminar: None,
        };
        match p.seal {
            Seal::Fixed => return None,
            Seal::Rings(_) => {}
            Seal::Clearance(c) => {
                let rho = pump.fluid.density_kg_m3;
                let re = samples.iter().fold(0.0_f64, |m, s| {
                    m.max(c.gap_reynolds(rho, d, s.leak_m3_s, s.velocity_m_s))
                });
                report.leak_conductance_m3_s_pa = Some(c.conductance_m3_s_pa(d));
                report.viscosity_pa_s = Some(c.viscosity_pa_s);
                report.max_gap_reynolds = Some(re);
                report.laminar = Some(re < LAMINAR_GAP_REYNOLDS);
            }
        }
        Some(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rings_scale_with_the_circumferences() {
        let seal = Seal::Rings(RingSeal {
            piston_damping_n_s_m2: 2.0,
            piston_friction_n_m: 3.0,
            rod: RodSeal {
                rod_damping_n_s_m2: 5.0,
                rod_friction_n_m: 7.0,
            },
        });
        let c = seal.damping_n_s_m(0.1, 0.02);
        assert!((c - (2.0 * PI * 0.1 + 5.0 * PI * 0.02)).abs() < 1e-12);
        let f = seal.friction_n(0.1, 0.02);
        assert!((f - (3.0 * PI * 0.1 + 7.0 * PI * 0.02)).abs() < 1e-12);
        assert_eq!(seal.conductance_m3_s_pa(0.1), None);
        assert_eq!(Seal::Fixed.damping_n_s_m(0.1, 0.02), 0.0);
    }

    #[test]
    fn a_seal_reads_back_what_it_writes() {
        let seal = Seal::Clearance(ClearanceSeal {
            clearance_m: 1e-4,
            length_m: 0.05,
            eccentricity: 0.3,
            viscosity_pa_s: 1.08e-3,
            rod: RodSeal {
                rod_damping_n_s_m2: 10.0,
                rod_friction_n_m: 2.0,
            },
        });
        let json = serde_json::to_string(&seal).unwrap();
        assert!(json.contains("\"kind\":\"clearance\""), "{json}");
        assert_eq!(serde_json::from_str::<Seal>(&json).unwrap(), seal);
        let mut p = crate::pump::PumpParams::nrc_prototype();
        let fixed = serde_json::to_string(&p).unwrap();
        assert!(
            !fixed.contains("seal"),
            "the fixed seal writes nothing: {fixed}"
        );
        p.seal = seal;
        let back: crate::pump::PumpParams =
            serde_json::from_str(&serde_json::to_string(&p).unwrap()).unwrap();
        assert_eq!(back, p);
    }
}

//! A heaving vertical cylinder (radius r, draft T) rigidly coupled to the piston rod.
//!
//! * Hydrostatic stiffness `k = rho g pi r^2` on the position from mid-stroke.
//! * Froude-Krylov excitation in the long-wave approximation: the undisturbed dynamic
//!   pressure at the flat bottom (depth T) integrated over the waterplane area,
//!
//!   ```text
//!   |X(f)| = rho g pi r^2 cosh(k (h - T)) / cosh(k h)     (finite depth h)
//!   |X(f)| = rho g pi r^2 exp(-k T)                       (deep water)
//!   ```
//!
//!   with k from the linear dispersion relation `omega^2 = g k tanh(k h)`
//!   ([`crate::sea::metrics::wave_number_rad_m`]); in phase with the elevation at the axis.
//!   Diffraction is neglected: valid for k r << 1 (a float small against the wave length;
//!   at r = 0.3 m and T = 3 s, k r = 0.13).
//! * Added mass: default `rho r^3 a(T/r, omega sqrt(r/g))` at the reference frequency
//!   `omega = 2 pi / reference_period_s` (default 8 s), with `a` from a table of heave added
//!   masses of vertical cylinders in deep water computed with Capytaine 3.0.0
//!   ([`super::cylinder_table`]; T/r 0.25 to 4, omega sqrt(r/g) 0.05 to 1). The former
//!   default `(4/3) rho r^3` (half a disc in unbounded fluid) is 1.7x low for the Lord's Cove
//!   float (r 0.3 m, T 0.5 m).
//! * Radiation damping: default the Haskind relation for an axisymmetric body,
//!   `B = k |X|^2 / (4 rho g c_g)` with the Froude-Krylov X above, times the table's ratio of
//!   the BEM damping to that value (deep water), at the reference period, held constant (a
//!   constant-coefficient time-domain model; memory effects neglected). Accuracy against a
//!   full BEM run in 20 m: see `docs/study.md`.
//! * Mass: default `rho pi r^2 T - m_p`, i.e. the float is ballasted so that it floats at its
//!   draft with the piston's weight on it at mid-stroke (the study adds `m_p g` to the rod
//!   force, see [`crate::drive`]).

use super::cylinder_table;
use crate::error::{Error, Result};
use crate::sea::metrics::{group_velocity_m_s, wave_number_rad_m};
use crate::solve::stepper::DriveTerms;
use realfft::num_complex::Complex;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A heaving cylinder float.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Float {
    pub radius_m: f64,
    pub draft_m: f64,
    pub mass_kg: f64,
    pub added_mass_kg: f64,
    pub radiation_damping_n_s_m: f64,
    /// Water depth [m] (`f64::INFINITY`: deep water, null in JSON).
    #[serde(with = "crate::report::serde_inf")]
    pub water_depth_m: f64,
    pub density_kg_m3: f64,
    pub gravity_m_s2: f64,
    /// How the float is sized again at another radius and draft (the optimiser's float
    /// variables): present when mass, added mass and damping all took their defaults.
    #[serde(skip)]
    pub sizing: Option<FloatSizing>,
}

/// Two floats are equal when their physics is: how they were sized (`sizing`, not written
/// to the reports) is not compared, so a float read back from `summary.json` equals the run's.
impl PartialEq for Float {
    fn eq(&self, o: &Self) -> bool {
        self.radius_m == o.radius_m
            && self.draft_m == o.draft_m
            && self.mass_kg == o.mass_kg
            && self.added_mass_kg == o.added_mass_kg
            && self.radiation_damping_n_s_m == o.radiation_damping_n_s_m
            && self.water_depth_m == o.water_depth_m
            && self.density_kg_m3 == o.density_kg_m3
            && self.gravity_m_s2 == o.gravity_m_s2
    }
}

/// What a float of the default coefficients is re-derived from at a new geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FloatSizing {
    /// The period of the table's added mass and damping [s].
    pub reference_period_s: f64,
    /// The piston's mass the ballast rule carries [kg].
    pub piston_mass_kg: f64,
}

impl Float {
    /// A float with the documented defaults for the optional terms: `mass_kg` defaults to the
    /// ballasted mass `rho pi r^2 T - piston_mass_kg`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        radius_m: f64,
        draft_m: f64,
        mass_kg: Option<f64>,
        added_mass_kg: Option<f64>,
        radiation_damping_n_s_m: Option<f64>,
        reference_period_s: f64,
        water_depth_m: f64,
        density_kg_m3: f64,
        gravity_m_s2: f64,
        piston_mass_kg: f64,
    ) -> Result<Self> {
        let mut f = Float {
            radius_m,
            draft_m,
            mass_kg: 0.0,
            added_mass_kg: 0.0,
            radiation_damping_n_s_m: 0.0,
            water_depth_m,
            density_kg_m3,
            gravity_m_s2,
            sizing: None,
        };
        if mass_kg.is_none() && added_mass_kg.is_none() && radiation_damping_n_s_m.is_none() {
            f.sizing = Some(FloatSizing {
                reference_period_s,
                piston_mass_kg,
            });
        }
        f.mass_kg =
            mass_kg.unwrap_or(density_kg_m3 * f.waterplane_area_m2() * draft_m - piston_mass_kg);
        if added_mass_kg.is_none() || radiation_damping_n_s_m.is_none() {
            let Some((a_nd, b_ratio)) =
                Self::table_coefficients(radius_m, draft_m, reference_period_s, gravity_m_s2)
            else {
                let t = cylinder_table::table();
                return Err(Error::value(
                    "float.draft_m",
                    format!(
                        "the default added mass and damping need T/r in {} to {} and omega sqrt(r/g) in {} to {} at the reference period (got T/r {:.3}, omega sqrt(r/g) {:.3}): give added_mass_kg and radiation_damping_n_s_m",
                        t.draft_over_radius[0],
                        t.draft_over_radius[t.draft_over_radius.len() - 1],
                        t.omega_nondim[0],
                        t.omega_nondim[t.omega_nondim.len() - 1],
                        draft_m / radius_m,
                        2.0 * PI / reference_period_s * (radius_m / gravity_m_s2).sqrt()
                    ),
                ));
            };
            f.added_mass_kg = added_mass_kg.unwrap_or(a_nd * density_kg_m3 * radius_m.powi(3));
            f.radiation_damping_n_s_m = radiation_damping_n_s_m
                .unwrap_or_else(|| b_ratio * f.haskind_damping_n_s_m(1.0 / reference_period_s));
        } else {
            f.added_mass_kg = added_mass_kg.unwrap_or_default();
            f.radiation_damping_n_s_m = radiation_damping_n_s_m.unwrap_or_default();
        }
        Ok(f)
    }

    /// The same float at radius `radius_m` and draft `draft_m`: mass by the ballast rule
    /// `rho pi r^2 T - m_p`, added mass and damping from the Capytaine table at the reference
    /// period. `None` when the float's coefficients were given (not defaulted): they hold
    /// for one geometry only. An error outside the table (never extrapolated).
    pub fn resized(&self, radius_m: f64, draft_m: f64) -> Option<Result<Float>> {
        let s = self.sizing?;
        Some(Float::new(
            radius_m,
            draft_m,
            None,
            None,
            None,
            s.reference_period_s,
            self.water_depth_m,
            self.density_kg_m3,
            self.gravity_m_s2,
            s.piston_mass_kg,
        ))
    }

    /// Displaced volume pi r^2 T [m^3].
    pub fn displaced_volume_m3(&self) -> f64 {
        self.waterplane_area_m2() * self.draft_m
    }

    /// The table's (A / (rho r^3), B / B_Haskind-FK) for a cylinder of radius r and draft T
    /// at the reference period, or `None` outside the table.
    pub fn table_coefficients(
        radius_m: f64,
        draft_m: f64,
        reference_period_s: f64,
        gravity_m_s2: f64,
    ) -> Option<(f64, f64)> {
        let omega_nd = 2.0 * PI / reference_period_s * (radius_m / gravity_m_s2).sqrt();
        cylinder_table::table().at(draft_m / radius_m, omega_nd)
    }

    /// Waterplane area pi r^2 [m^2].
    pub(crate) fn waterplane_area_m2(&self) -> f64 {
        PI * self.radius_m * self.radius_m
    }

    /// Hydrostatic stiffness rho g pi r^2 [N/m].
    pub fn stiffness_n_m(&self) -> f64 {
        self.density_kg_m3 * self.gravity_m_s2 * self.waterplane_area_m2()
    }

    /// Depth attenuation cosh(k (h - T)) / cosh(k h) (deep: exp(-k T)), in an overflow-safe
    /// form: exp(-k T) (1 + exp(-2 k (h - T))) / (1 + exp(-2 k h)).
    pub(crate) fn attenuation(&self, f_hz: f64) -> f64 {
        let k = wave_number_rad_m(f_hz, self.water_depth_m, self.gravity_m_s2);
        let t = self.draft_m;
        let h = self.water_depth_m;
        if h.is_infinite() {
            return (-k * t).exp();
        }
        (-k * t).exp() * (1.0 + (-2.0 * k * (h - t)).exp()) / (1.0 + (-2.0 * k * h).exp())
    }

    /// Froude-Krylov excitation per metre of amplitude (real: in phase with the elevation).
    pub fn transfer(&self, f_hz: f64) -> Complex<f64> {
        Complex::new(self.stiffness_n_m() * self.attenuation(f_hz), 0.0)
    }

    /// Haskind radiation damping k |X|^2 / (4 rho g c_g) at `f_hz` [N s/m].
    pub fn haskind_damping_n_s_m(&self, f_hz: f64) -> f64 {
        let k = wave_number_rad_m(f_hz, self.water_depth_m, self.gravity_m_s2);
        let cg = group_velocity_m_s(f_hz, self.water_depth_m, self.gravity_m_s2);
        let x = self.transfer(f_hz).norm();
        k * x * x / (4.0 * self.density_kg_m3 * self.gravity_m_s2 * cg)
    }

    /// Drive terms: mass + added mass, radiation damping, hydrostatic stiffness.
    pub fn terms(&self) -> DriveTerms {
        DriveTerms {
            extra_mass_kg: self.mass_kg + self.added_mass_kg,
            extra_damping_n_s_m: self.radiation_damping_n_s_m,
            stiffness_n_m: self.stiffness_n_m(),
        }
    }
}

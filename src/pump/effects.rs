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
///
/// `void_persistence` spans the two limits: 1 (the default) is vaporous cavitation, whose void
/// must be refilled before the pressure recovers; 0 is gaseous cavitation (dissolved air comes
/// out), where the pressure floors at the release pressure only while the liquid pressure would
/// lie below it and recovers as soon as it rises, with no void to refill and no lost delivery.
/// In between, that share of the unfilled volume stays as a void.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Cavitation {
    /// Absolute pressure at which the chamber is clamped [Pa].
    pub release_pressure_pa: f64,
    /// Share of the unfilled volume that stays as a void, in [0, 1] (1: vaporous, 0: gaseous).
    #[serde(default = "vaporous_persistence", skip_serializing_if = "is_vaporous")]
    pub void_persistence: f64,
}

impl Cavitation {
    /// Vaporous cavitation (void persistence 1) at an absolute release pressure [Pa].
    pub fn vaporous(release_pressure_pa: f64) -> Self {
        Cavitation {
            release_pressure_pa,
            void_persistence: 1.0,
        }
    }

    /// Gaseous cavitation (void persistence 0) at an absolute release pressure [Pa].
    pub fn gaseous(release_pressure_pa: f64) -> Self {
        Cavitation {
            release_pressure_pa,
            void_persistence: 0.0,
        }
    }
}

impl Cavitation {
    /// The void of a clamped filling chamber after it swept `swept_m3` while the inlet passed
    /// `inflow_m3` (q_max dt): `void_persistence` of the unfilled volume stays (vaporous: all of
    /// it; gaseous: none, the chamber never holds a void) [m^3]. With nothing swept it is the
    /// refill of a void at rest. The one void law of the prescribed-motion evaluation and the
    /// force-driven stepper.
    #[inline]
    pub(crate) fn void_after_filling(&self, void_m3: f64, swept_m3: f64, inflow_m3: f64) -> f64 {
        if self.void_persistence == 1.0 {
            (void_m3 + swept_m3 - inflow_m3).max(0.0)
        } else {
            (void_m3 + self.void_persistence * (swept_m3 - inflow_m3)).max(0.0)
        }
    }
}

/// The default void persistence: 1, vaporous cavitation (the void persists until refilled).
fn vaporous_persistence() -> f64 {
    1.0
}

/// A persistence written only when it is not the vaporous default.
fn is_vaporous(v: &f64) -> bool {
    *v == vaporous_persistence()
}

/// `skip_serializing_if` of an optional figure written only when not zero (the crate's one).
pub(crate) fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// The argument from which tanh is exactly +-1 in double precision (see `CoulombFriction::sgn`):
/// the regularised sign is not evaluated beyond it (most samples of a stroke, the friction
/// shape's trials in the calibration).
pub(crate) const TANH_SATURATED: f64 = 20.0;

/// Seal friction against the motion: Coulomb, with an optional Stribeck peak and a
/// regularisation velocity,
///
/// F_f(x') = (F_c + F_s exp(-(x'/v_s)^2)) sgn(x'),  sgn(x') = tanh(x'/v_reg) (sign(x') if v_reg = 0).
///
/// The viscous part of seal friction is the pump's `viscous_damping_n_s_m`. With F_s = 0 and
/// v_reg = 0 (the defaults) this is plain Coulomb friction F_c sign(x'); while the piston is
/// stopped, friction then holds it against any net force smaller than F_c, or the breakaway
/// F_c + F_s with a Stribeck peak ([`CoulombFriction::breakaway_n`]). With v_reg > 0 it is
/// zero at rest and holds nothing. Every mode (prescribed motion and the force-driven
/// stepper) uses this one law.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CoulombFriction {
    /// Running (Coulomb) friction force magnitude F_c [N].
    pub force_n: f64,
    /// Stribeck excess F_s: breakaway minus running friction [N] (0: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub stribeck_force_n: f64,
    /// Stribeck velocity v_s [m/s] (used when `stribeck_force_n` > 0).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub stribeck_velocity_m_s: f64,
    /// Regularisation velocity v_reg of the smooth transition through zero velocity [m/s]
    /// (0: ideal sign function).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub regularisation_velocity_m_s: f64,
}

impl CoulombFriction {
    /// Plain Coulomb friction of magnitude `force_n` [N].
    pub fn coulomb(force_n: f64) -> Self {
        CoulombFriction {
            force_n,
            stribeck_force_n: 0.0,
            stribeck_velocity_m_s: 0.0,
            regularisation_velocity_m_s: 0.0,
        }
    }

    /// Whether this is plain Coulomb friction (no Stribeck peak, no regularisation).
    pub(crate) fn is_plain_coulomb(&self) -> bool {
        self.stribeck_force_n == 0.0 && self.regularisation_velocity_m_s == 0.0
    }

    /// Friction magnitude times the (regularised) sign of the motion, F_f(x') [N]; `s` is the
    /// sign of the regime's direction (used for the ideal sign function, x' = 0 counted up).
    #[inline]
    pub(crate) fn force_at(&self, s: f64, v_m_s: f64) -> f64 {
        let (sgn, peak) = (self.sgn(s, v_m_s), self.peak(v_m_s));
        (self.force_n + peak) * sgn
    }

    /// The two factors of [`Self::force_at`] per unit force: (sgn(x'), exp(-(x'/v_s)^2)), so
    /// that F_f = (F_c + F_s exp(-(x'/v_s)^2)) sgn(x') (the second is 0 without a Stribeck
    /// velocity). The calibration's friction columns are these.
    #[inline]
    pub(crate) fn unit_factors(&self, s: f64, v_m_s: f64) -> (f64, f64) {
        let peak = if self.stribeck_velocity_m_s > 0.0 {
            (-(v_m_s / self.stribeck_velocity_m_s).powi(2)).exp()
        } else {
            0.0
        };
        (self.sgn(s, v_m_s), peak)
    }

    /// F_f(x') of [`Self::force_at`] and its slope dF_f/dx' [N, N s/m] (on either side of
    /// x' = 0 for the ideal sign function, whose jump is not in the slope): the Jacobian the
    /// force-driven stepper linearises with.
    #[inline]
    pub(crate) fn force_and_slope(&self, s: f64, v_m_s: f64) -> (f64, f64) {
        let (sgn, peak) = (self.sgn(s, v_m_s), self.peak(v_m_s));
        let d_sgn = if self.regularisation_velocity_m_s > 0.0 {
            (1.0 - sgn * sgn) / self.regularisation_velocity_m_s
        } else {
            0.0
        };
        let d_peak = if peak != 0.0 {
            -2.0 * v_m_s / (self.stribeck_velocity_m_s * self.stribeck_velocity_m_s) * peak
        } else {
            0.0
        };
        (
            (self.force_n + peak) * sgn,
            (self.force_n + peak) * d_sgn + d_peak * sgn,
        )
    }

    /// The largest net force friction holds a piston at rest against [N]: the breakaway force
    /// F_c + F_s with the ideal sign function; 0 with a regularisation velocity (friction is
    /// then zero at zero velocity and holds nothing).
    #[inline]
    pub(crate) fn breakaway_n(&self) -> f64 {
        if self.regularisation_velocity_m_s > 0.0 {
            0.0
        } else {
            self.force_n + self.peak(0.0)
        }
    }

    /// The (regularised) sign of the motion: tanh(x'/v_reg), which is +-1 in double precision
    /// from |x'/v_reg| = 19.1 on (1 - tanh(20) = 8.5e-18 is below half the spacing of the
    /// doubles below 1, 5.6e-17), so it is not evaluated there ([`TANH_SATURATED`]).
    #[inline]
    fn sgn(&self, s: f64, v_m_s: f64) -> f64 {
        if self.regularisation_velocity_m_s > 0.0 {
            let x = v_m_s / self.regularisation_velocity_m_s;
            if x.abs() >= TANH_SATURATED {
                1f64.copysign(x)
            } else {
                x.tanh()
            }
        } else {
            s
        }
    }

    /// The Stribeck excess F_s exp(-(x'/v_s)^2) [N].
    #[inline]
    fn peak(&self, v_m_s: f64) -> f64 {
        if self.stribeck_force_n != 0.0 {
            self.stribeck_force_n * self.unit_factors(1.0, v_m_s).1
        } else {
            0.0
        }
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The saturated regularised sign is tanh's own value: +-1 exactly from TANH_SATURATED on
    /// (on a dense set of arguments up to 10^4 regularisation velocities), so skipping tanh
    /// there changes no number.
    #[test]
    fn saturated_sign_is_tanh_bit_for_bit() {
        let f = CoulombFriction {
            force_n: 1.0,
            stribeck_force_n: 0.0,
            stribeck_velocity_m_s: 0.0,
            regularisation_velocity_m_s: 0.002,
        };
        assert_eq!(19.1f64.tanh(), 1.0);
        for k in 0..200_000 {
            let x = TANH_SATURATED * (1.0 + k as f64 * 2.5e-3).powf(1.0 + (k % 7) as f64 * 0.1);
            for v in [x * 0.002, -x * 0.002] {
                let want = (v / 0.002).tanh();
                assert_eq!(f.sgn(1.0, v).to_bits(), want.to_bits(), "v = {v}");
            }
        }
        // Below the threshold tanh itself is evaluated.
        for v in [0.0, 1e-6, -3e-4, 0.0399, -0.0399] {
            assert_eq!(f.sgn(1.0, v).to_bits(), (v / 0.002).tanh().to_bits());
        }
    }
}

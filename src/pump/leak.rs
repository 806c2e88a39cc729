//! The chamber law with leakage past a clearance-sealed piston (docs/seals.md derives it).
//!
//! The discharging chamber h (area A_h, shrinking at A_h u, u = |x'|) leaks Q = G (p_h - p_l)
//! into the filling chamber l (area A_l). Conservation of each (incompressible) chamber gives
//! the valve flows q_h = A_h u - Q (outlet) and q_l = A_l u - Q (inlet); the steady orifice
//! law (A.2) with the cracking pressure p_c gives
//!   p_h = p_out + p_c + alpha^2 q_h^2,   p_l = p_in - p_c - alpha^2 q_l^2,
//! so Q solves the quadratic Q = G (dP + alpha^2 (q_h^2 + q_l^2)), dP = p_out - p_in + 2 p_c,
//! whose smaller root lies in [0, A1 u] (A1, the annulus, is the smaller chamber).
//!
//! When the pressures would drive more than A1 u, the annulus chamber 1 passes all its swept
//! flow through the gap and both its valves close (the low-speed case): Q = A1 u, chamber 2
//! passes the rod volume A_r u = (A2 - A1) u through its valve (inlet on the upstroke, outlet
//! on the downstroke) and p1 = p2 + sign(x') A1 u / G. At rest the piston holds no pressure
//! difference: p1 = p2.
//!
//! The power the piston gives the water, -F_p x' with F_p = p2 A2 - p1 A1, splits exactly into
//! p_out q_out - p_in q_in (heads) + p_c (q_out + q_in) (cracking) + alpha^2 (q_out^3 + q_in^3)
//! (orifices) + Q^2 / G (leakage); [`LeakFlow::components`] divides each by x'.

use super::{Direction, Pump};

/// Leakage past the piston: the gap conductance and the chamber constants it needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leak {
    /// G = pi D h^3 (1 + 1.5 e^2) / (12 mu L) [m^3/(s Pa)].
    pub conductance_m3_s_pa: f64,
}

/// The chamber state of a leaking piston at one velocity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LeakFlow {
    /// Chamber gauge pressures [p1, p2] [Pa].
    pub pressures_pa: [f64; 2],
    /// Flow through the open outlet valve (delivered) [m^3/s].
    pub outlet_m3_s: f64,
    /// Flow through the open inlet valve [m^3/s].
    pub inlet_m3_s: f64,
    /// Leak from the discharging to the filling chamber, >= 0 [m^3/s].
    pub leak_m3_s: f64,
    /// Pressure force on the piston p2 A2 - p1 A1 [N].
    pub pressure_force_n: f64,
    /// Its slope in the velocity dF_p/dx' [N s/m].
    pub slope_n_s_m: f64,
}

/// Powers of the pressure force's parts [W]: heads, cracking, orifices, leakage.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LeakPowers {
    pub head_w: f64,
    pub cracking_w: f64,
    pub orifice_w: f64,
    pub leakage_w: f64,
}

impl Pump {
    /// The chamber state at velocity `v_m_s` in `direction` (the direction matters at rest
    /// only: it chooses which valve is about to open), `None` for a sealed piston.
    #[inline]
    pub fn leak_flow(&self, direction: Direction, v_m_s: f64) -> Option<LeakFlow> {
        let leak = self.leak?;
        let g = leak.conductance_m3_s_pa;
        let s = direction.sign();
        let u = v_m_s.abs();
        let [a1, a2] = self.areas_m2();
        let a_rod = a2 - a1;
        let alpha2 = self.alpha * self.alpha;
        let p_c = self.cracking_pa();
        let p_hi = self.outlet_pressure_pa + p_c;
        let p_lo = self.inlet_pressure_pa - p_c;
        let dp = p_hi - p_lo;
        if g * (dp + alpha2 * (a_rod * u).powi(2)) >= a1 * u {
            // Chamber 1 sealed by its valves; chamber 2 passes the rod volume.
            let q = a_rod * u;
            let p2 = if s > 0.0 {
                p_lo - alpha2 * q * q
            } else {
                p_hi + alpha2 * q * q
            };
            let p1 = p2 + s * a1 * u / g;
            let (outlet, inlet) = if s > 0.0 { (0.0, q) } else { (q, 0.0) };
            return Some(LeakFlow {
                pressures_pa: [p1, p2],
                outlet_m3_s: outlet,
                inlet_m3_s: inlet,
                leak_m3_s: a1 * u,
                pressure_force_n: p2 * a2 - p1 * a1,
                slope_n_s_m: -2.0 * alpha2 * a_rod.powi(3) * u - a1 * a1 / g,
            });
        }
        let h = Pump::discharge_chamber(direction);
        let (ah, al) = (self.areas_m2()[h], self.areas_m2()[1 - h]);
        // Smaller root of 2 G a2 Q^2 - (2 G a2 (A_h + A_l) u + 1) Q + G (dP + a2 (A_h^2 + A_l^2) u^2).
        let qa = 2.0 * g * alpha2;
        let qb = qa * (ah + al) * u + 1.0;
        let qc = g * (dp + alpha2 * (ah * ah + al * al) * u * u);
        let leak_q = 2.0 * qc / (qb + (qb * qb - 4.0 * qa * qc).max(0.0).sqrt());
        let (qh, ql) = (ah * u - leak_q, al * u - leak_q);
        let ph = p_hi + alpha2 * qh * qh;
        let pl = p_lo - alpha2 * ql * ql;
        // Implicit derivative of Q in u, then of the pressures.
        let dq = qa * (qh * ah + ql * al) / (1.0 + qa * (qh + ql));
        let dph = 2.0 * alpha2 * qh * (ah - dq);
        let dpl = -2.0 * alpha2 * ql * (al - dq);
        let (pressures, slope) = if s > 0.0 {
            ([ph, pl], a2 * dpl - a1 * dph)
        } else {
            ([pl, ph], -(a2 * dph - a1 * dpl))
        };
        Some(LeakFlow {
            pressures_pa: pressures,
            outlet_m3_s: qh,
            inlet_m3_s: ql,
            leak_m3_s: leak_q,
            pressure_force_n: pressures[1] * a2 - pressures[0] * a1,
            slope_n_s_m: slope,
        })
    }
}

impl LeakFlow {
    /// The powers of the pressure force's parts [W]; they sum to -F_p x'. `pump` is the
    /// leaking pump whose [`Pump::leak_flow`] this is (its conductance G gives Q^2 / G).
    pub(crate) fn powers(&self, pump: &Pump) -> LeakPowers {
        let conductance_m3_s_pa = pump.leak.map_or(f64::INFINITY, |l| l.conductance_m3_s_pa);
        let alpha2 = pump.alpha * pump.alpha;
        let (qo, qi) = (self.outlet_m3_s, self.inlet_m3_s);
        LeakPowers {
            head_w: pump.outlet_pressure_pa * qo - pump.inlet_pressure_pa * qi,
            cracking_w: pump.cracking_pa() * (qo + qi),
            orifice_w: alpha2 * (qo.powi(3) + qi.powi(3)),
            leakage_w: self.leak_m3_s * self.leak_m3_s / conductance_m3_s_pa,
        }
    }
}

//! The pump: the NRC double-acting model of Appendix A, plus the switchable effects.
//!
//! Sign conventions (report Appendix A): x and the rod force F positive up; chamber 1 above the
//! piston (annulus A1, the rod passes through it), chamber 2 below (full bore A2).
//!
//! Every mode of wavepump (prescribed motion, force-driven ODE, float-coupled ODE) uses the
//! chamber terms of [`Pump::regime`], so an effect added here is in all of them.
//!
//! # The chamber model
//! A chamber k (area A_k, force on the piston sigma_k A_k p_k with sigma_1 = -1, sigma_2 = +1)
//! whose outflow q = -sigma_k A_k x' is positive discharges through its outlet valve, otherwise it
//! fills through its inlet valve. With the steady orifice law (A.2-A.4),
//! alpha = sqrt(rho/2) / (C_orifice A_orifice):
//! - discharging: p_k = p_out + p_crack + (alpha A_k x')^2 + rho L_out/A_h dq/dt
//! - filling:     p_k = p_in  - p_crack - (alpha A_k x')^2 - rho L_in/A_h  dq_in/dt
//! - clamped (cavitating, or collapsing a void): p_k = p_release - p_atm (gauge)
//!
//! Without effects this is exactly A.5/A.8 and the head and Bernoulli forces are
//! beta (A.10) and gamma x'^2 sign(x') with gamma = alpha^2 (A1^3 + A2^3) (A.12).

pub mod effects;
pub mod leak;
pub mod params;
pub mod prescribed;
pub mod seal;

pub use effects::{Cavitation, CoulombFriction, Effects, FluidInertia, ValveCracking};
pub use leak::{Leak, LeakFlow, LeakPowers};
pub(crate) use params::vapour_pressure_water_pa;
pub use params::{FluidParams, Heads, PumpParams};
pub use seal::{ClearanceSeal, RingSeal, RodSeal, Seal};

use serde::Serialize;

/// Direction of piston motion. The report counts x' = 0 as upstroke (A.5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Direction {
    Up,
    Down,
}

impl Direction {
    /// +1 for up, -1 for down.
    #[inline]
    pub fn sign(self) -> f64 {
        match self {
            Direction::Up => 1.0,
            Direction::Down => -1.0,
        }
    }

    /// The direction of a velocity, x' >= 0 counted as up (A.5).
    #[inline]
    pub fn of_velocity(v_m_s: f64) -> Self {
        if v_m_s >= 0.0 {
            Direction::Up
        } else {
            Direction::Down
        }
    }
}

/// What one chamber is doing in a regime.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum ChamberRole {
    /// Outlet valve open, water delivered.
    Discharge,
    /// Inlet valve open, water drawn in.
    Suction,
    /// Pressure held at the release pressure (cavitating, or collapsing a void).
    Clamped,
}

/// Pressure law of one chamber in a regime: p_k = static + quad v^2 + inertia a (gauge, Pa).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ChamberLaw {
    pub role: ChamberRole,
    /// Static-head part of the pressure [Pa].
    pub head_pa: f64,
    /// Valve cracking part [Pa].
    pub crack_pa: f64,
    /// Coefficient of v^2 [Pa s^2/m^2].
    pub quad_pa_s2_m2: f64,
    /// Coefficient of the piston acceleration [Pa s^2/m].
    pub inertia_pa_s2_m: f64,
}

impl ChamberLaw {
    /// Gauge pressure at piston velocity `v` and acceleration `a` [Pa].
    #[inline]
    pub(crate) fn pressure_pa(&self, v_m_s: f64, a_m_s2: f64) -> f64 {
        self.head_pa
            + self.crack_pa
            + self.quad_pa_s2_m2 * v_m_s * v_m_s
            + self.inertia_pa_s2_m * a_m_s2
    }
}

/// The pump's forces for one direction and chamber state: everything the ODE needs.
///
/// Net force on the piston (without the rod force and any drive terms):
/// `constant_n - dir * gamma_n_s2_m2 * v^2 - c_visc v`, with effective mass
/// `piston_mass_kg + added_mass_kg`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Regime {
    pub direction: Direction,
    pub chambers: [ChamberLaw; 2],
    /// Fluid added mass from the accelerating hose columns [kg].
    pub added_mass_kg: f64,
    /// Head force beta (A.10) generalised to clamped chambers [N].
    pub head_force_n: f64,
    /// Force of the valve cracking pressures [N].
    pub crack_force_n: f64,
    /// Coulomb friction force, signed against the motion [N].
    pub friction_force_n: f64,
    /// Weight -m_p g [N].
    pub weight_force_n: f64,
    /// Sum of head, cracking, friction and weight forces [N].
    pub constant_n: f64,
    /// gamma of A.12 over the chambers that flow [N s^2/m^2].
    pub gamma_n_s2_m2: f64,
}

/// A pump ready to evaluate: parameters, effects and derived constants.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Pump {
    pub params: PumpParams,
    pub fluid: FluidParams,
    pub heads: Heads,
    pub effects: Effects,
    /// A1 [m^2].
    pub area_upper_m2: f64,
    /// A2 [m^2].
    pub area_lower_m2: f64,
    /// alpha of A.4 [sqrt(kg/m^3) / m^2].
    pub alpha: f64,
    /// gamma of A.12 [N s^2/m^2].
    pub gamma_n_s2_m2: f64,
    /// p_in, gauge [Pa].
    pub inlet_pressure_pa: f64,
    /// p_out, gauge [Pa].
    pub outlet_pressure_pa: f64,
    /// Total viscous damping: `viscous_damping_n_s_m` plus the seal's [N s/m].
    #[serde(skip)]
    damping_n_s_m: f64,
    /// Seal friction: the `[effects]` Coulomb friction with the seal's added to its running
    /// force (`None` when neither has any).
    #[serde(skip)]
    friction: Option<CoulombFriction>,
    /// Leakage past a clearance-sealed piston ([`crate::pump::leak`]).
    #[serde(skip)]
    pub(crate) leak: Option<Leak>,
    regime_up: Regime,
    regime_down: Regime,
    /// The regimes with a chamber clamped, [up, down] x [chamber 1, chamber 2, both]
    /// (cached: the stepper and a study's tally ask for them every cavitating step).
    #[serde(skip)]
    regimes_clamped: [[Regime; 3]; 2],
}

/// The chamber states with a clamp, in the order of the cache `Pump::regimes_clamped`.
const CLAMPED_STATES: [[bool; 2]; 3] = [[true, false], [false, true], [true, true]];

/// Chamber signs sigma_k: the force of chamber k on the piston is sigma_k A_k p_k.
const SIGMA: [f64; 2] = [-1.0, 1.0];

impl Pump {
    /// Build the model. Parameters are assumed validated (see [`crate::config`]).
    pub fn new(params: PumpParams, fluid: FluidParams, heads: Heads, effects: Effects) -> Self {
        let a1 = params.area_upper_m2();
        let a2 = params.area_lower_m2();
        let alpha = (fluid.density_kg_m3 / 2.0).sqrt()
            / (params.orifice_coefficient * params.orifice_area_m2());
        let gamma = alpha * alpha * (a1.powi(3) + a2.powi(3));
        let rho_g = fluid.density_kg_m3 * fluid.gravity_m_s2;
        let (d, d_rod) = (params.piston_diameter_m, params.rod_diameter_m);
        let damping_n_s_m = params.viscous_damping_n_s_m + params.seal.damping_n_s_m(d, d_rod);
        let seal_friction = params.seal.friction_n(d, d_rod);
        let friction = if seal_friction > 0.0 {
            let mut f = effects
                .coulomb_friction
                .unwrap_or(CoulombFriction::coulomb(0.0));
            f.force_n += seal_friction;
            Some(f)
        } else {
            effects.coulomb_friction
        };
        let leak = params.seal.conductance_m3_s_pa(d).map(|g| Leak {
            conductance_m3_s_pa: g,
        });
        let mut pump = Pump {
            params,
            fluid,
            heads,
            effects,
            area_upper_m2: a1,
            area_lower_m2: a2,
            alpha,
            gamma_n_s2_m2: gamma,
            inlet_pressure_pa: rho_g * heads.inlet_head_m,
            outlet_pressure_pa: rho_g * heads.outlet_head_m,
            damping_n_s_m,
            friction,
            leak,
            regime_up: dummy_regime(),
            regime_down: dummy_regime(),
            regimes_clamped: [[dummy_regime(); 3]; 2],
        };
        pump.regime_up = pump.build_regime(Direction::Up, [false, false]);
        pump.regime_down = pump.build_regime(Direction::Down, [false, false]);
        for (d, dir) in [Direction::Up, Direction::Down].into_iter().enumerate() {
            for (c, clamped) in CLAMPED_STATES.into_iter().enumerate() {
                pump.regimes_clamped[d][c] = pump.build_regime(dir, clamped);
            }
        }
        pump
    }

    /// The prototype of the report with no effects, for given heads.
    pub fn nrc(heads: Heads) -> Self {
        Pump::new(
            PumpParams::nrc_prototype(),
            FluidParams::fresh_water(17.0),
            heads,
            Effects::default(),
        )
    }

    /// Chamber areas [A1, A2] [m^2].
    #[inline]
    pub fn areas_m2(&self) -> [f64; 2] {
        [self.area_upper_m2, self.area_lower_m2]
    }

    /// Piston mass [kg].
    #[inline]
    pub fn mass_kg(&self) -> f64 {
        self.params.piston_mass_kg
    }

    /// The drive's ballast m_p g [N]: the constant force that carries the piston's weight at
    /// mid-stroke, added to a zero-mean wave force ([`crate::solve::DriveOptions::ballast`]).
    #[inline]
    pub(crate) fn ballast_n(&self) -> f64 {
        self.params.piston_mass_kg * self.fluid.gravity_m_s2
    }

    /// Viscous damping: c_visc plus the seal's ([`Seal::damping_n_s_m`]) [N s/m].
    #[inline]
    pub fn damping_n_s_m(&self) -> f64 {
        self.damping_n_s_m
    }

    /// The leakage past the piston, `None` for a sealed piston.
    #[inline]
    pub fn leak(&self) -> Option<Leak> {
        self.leak
    }

    /// Release (clamp) pressure, absolute [Pa], if cavitation is on.
    pub(crate) fn release_pressure_abs_pa(&self) -> Option<f64> {
        self.effects.cavitation.map(|c| c.release_pressure_pa)
    }

    /// Cracking pressure of each valve [Pa] (0 when the effect is off).
    #[inline]
    pub(crate) fn cracking_pa(&self) -> f64 {
        self.effects
            .valve_cracking
            .map_or(0.0, |v| v.cracking_pressure_pa)
    }

    /// Coulomb friction magnitude, the effect's plus the seal's [N] (0 when neither).
    #[inline]
    pub fn friction_n(&self) -> f64 {
        self.friction.map_or(0.0, |f| f.force_n)
    }

    /// The regime for `direction` with no clamped chamber (cached).
    #[inline]
    pub(crate) fn regime_free(&self, direction: Direction) -> &Regime {
        match direction {
            Direction::Up => &self.regime_up,
            Direction::Down => &self.regime_down,
        }
    }

    /// The regime for `direction` with the given chambers ([1, 2]) clamped.
    pub fn regime(&self, direction: Direction, clamped: [bool; 2]) -> Regime {
        *self.regime_ref(direction, clamped)
    }

    /// [`Pump::regime`] by reference (every regime is built once, in [`Pump::new`]).
    #[inline]
    pub(crate) fn regime_ref(&self, direction: Direction, clamped: [bool; 2]) -> &Regime {
        let d = match direction {
            Direction::Up => 0,
            Direction::Down => 1,
        };
        match clamped {
            [false, false] => self.regime_free(direction),
            [true, false] => &self.regimes_clamped[d][0],
            [false, true] => &self.regimes_clamped[d][1],
            [true, true] => &self.regimes_clamped[d][2],
        }
    }

    fn build_regime(&self, direction: Direction, clamped: [bool; 2]) -> Regime {
        let s = direction.sign();
        let rho = self.fluid.density_kg_m3;
        let areas = self.areas_m2();
        let hose_area = self.params.hose_area_m2();
        let (l_in, l_out) = self.effects.fluid_inertia.map_or((0.0, 0.0), |f| {
            (f.inlet_hose_length_m, f.outlet_hose_length_m)
        });
        let p_crack = self.cracking_pa();
        let release_gauge = self
            .release_pressure_abs_pa()
            .map_or(0.0, |p| p - self.fluid.atmospheric_pressure_pa);
        let alpha2 = self.alpha * self.alpha;
        let mut chambers = [dummy_law(); 2];
        for k in 0..2 {
            let a = areas[k];
            // Outflow per unit piston velocity: q_out = -sigma_k A_k x'.
            let discharging = -SIGMA[k] * s > 0.0;
            chambers[k] = if clamped[k] {
                ChamberLaw {
                    role: ChamberRole::Clamped,
                    head_pa: release_gauge,
                    crack_pa: 0.0,
                    quad_pa_s2_m2: 0.0,
                    inertia_pa_s2_m: 0.0,
                }
            } else if discharging {
                // dq_out/dt = -sigma_k A_k a.
                ChamberLaw {
                    role: ChamberRole::Discharge,
                    head_pa: self.outlet_pressure_pa,
                    crack_pa: p_crack,
                    quad_pa_s2_m2: alpha2 * a * a,
                    inertia_pa_s2_m: rho * l_out / hose_area * (-SIGMA[k] * a),
                }
            } else {
                // dq_in/dt = sigma_k A_k a.
                ChamberLaw {
                    role: ChamberRole::Suction,
                    head_pa: self.inlet_pressure_pa,
                    crack_pa: -p_crack,
                    quad_pa_s2_m2: -alpha2 * a * a,
                    inertia_pa_s2_m: -rho * l_in / hose_area * (SIGMA[k] * a),
                }
            };
        }
        let sum = |f: &dyn Fn(&ChamberLaw) -> f64| -> f64 {
            (0..2).map(|k| SIGMA[k] * areas[k] * f(&chambers[k])).sum()
        };
        let head_force_n = sum(&|c| c.head_pa);
        let crack_force_n = sum(&|c| c.crack_pa);
        let quad = sum(&|c| c.quad_pa_s2_m2);
        let added_mass_kg = -sum(&|c| c.inertia_pa_s2_m);
        let friction_force_n = -s * self.friction_n();
        let weight_force_n = -self.params.piston_mass_kg * self.fluid.gravity_m_s2;
        Regime {
            direction,
            chambers,
            added_mass_kg,
            head_force_n,
            crack_force_n,
            friction_force_n,
            weight_force_n,
            constant_n: head_force_n + crack_force_n + friction_force_n + weight_force_n,
            gamma_n_s2_m2: -s * quad,
        }
    }

    /// Which chambers would fall below the release pressure at (v, a) in `regime` (only the
    /// filling chambers can); all false when cavitation is off.
    pub fn cavitating(&self, regime: &Regime, v_m_s: f64, a_m_s2: f64) -> [bool; 2] {
        self.cavitating_at(
            regime,
            regime.chambers.map(|law| law.pressure_pa(v_m_s, a_m_s2)),
        )
    }

    /// [`Pump::cavitating`] given the gauge pressures [p1, p2] of `regime`'s chamber laws at
    /// the state (for a caller that has them already: a study's tally) [Pa].
    #[inline]
    pub(crate) fn cavitating_at(&self, regime: &Regime, law_pa: [f64; 2]) -> [bool; 2] {
        let Some(p_rel) = self.release_pressure_abs_pa() else {
            return [false, false];
        };
        let below = |k: usize| {
            regime.chambers[k].role == ChamberRole::Suction
                && self.fluid.atmospheric_pressure_pa + law_pa[k] < p_rel
        };
        [below(0), below(1)]
    }

    /// Whether a chamber under `law` would fall below the release pressure at (v, a): only a
    /// filling chamber can; false when cavitation is off.
    #[inline]
    pub fn cavitates(&self, law: &ChamberLaw, v_m_s: f64, a_m_s2: f64) -> bool {
        self.release_pressure_abs_pa().is_some_and(|p_rel| {
            law.role == ChamberRole::Suction
                && self.absolute_pressure_pa(law, v_m_s, a_m_s2) < p_rel
        })
    }

    /// Absolute pressure of a chamber under `law` at (v, a) [Pa].
    #[inline]
    pub(crate) fn absolute_pressure_pa(&self, law: &ChamberLaw, v_m_s: f64, a_m_s2: f64) -> f64 {
        self.fluid.atmospheric_pressure_pa + law.pressure_pa(v_m_s, a_m_s2)
    }

    /// The clamp law (cavitation on): a chamber is held at the release pressure while it holds
    /// a void, or when it fills and the free orifice law would take it below the release
    /// pressure (`cavitating`, from [`Pump::cavitating`]). The one law of the prescribed-motion
    /// evaluation and the force-driven stepper.
    #[inline]
    pub(crate) fn clamp_law(cavitating: [bool; 2], void_m3: [f64; 2]) -> [bool; 2] {
        [
            cavitating[0] || void_m3[0] > 0.0,
            cavitating[1] || void_m3[1] > 0.0,
        ]
    }

    /// The voids of the `clamped` chambers after a sweep in `dir` of `swept_m3` per chamber
    /// while the inlet passed `inflow_m3`: a filling chamber's void follows
    /// [`Cavitation::void_after_filling`], a discharging chamber's void collapses first.
    /// Returns per chamber the volume collapsed (`Some` for a clamped discharging chamber),
    /// which the delivery loses. The one void sweep of the prescribed-motion evaluation and
    /// the force-driven stepper.
    #[inline]
    pub(crate) fn sweep_voids(
        &self,
        cavitation: &Cavitation,
        dir: Direction,
        clamped: [bool; 2],
        swept_m3: [f64; 2],
        inflow_m3: f64,
        void_m3: &mut [f64; 2],
    ) -> [Option<f64>; 2] {
        let mut collapsed = [None, None];
        for k in 0..2 {
            if !clamped[k] {
                continue;
            }
            match self.regime_free(dir).chambers[k].role {
                ChamberRole::Suction => {
                    void_m3[k] = cavitation.void_after_filling(void_m3[k], swept_m3[k], inflow_m3);
                }
                ChamberRole::Discharge => {
                    let c = void_m3[k].min(swept_m3[k]);
                    void_m3[k] -= c;
                    collapsed[k] = Some(c);
                }
                ChamberRole::Clamped => {}
            }
        }
        collapsed
    }

    /// Largest inflow the inlet can pass into a clamped chamber [m^3/s]:
    /// q_max = sqrt(p_in,abs - p_crack - p_release) / alpha (steady orifice law, A.2).
    pub(crate) fn clamped_inflow_m3_s(&self) -> f64 {
        let Some(p_rel) = self.release_pressure_abs_pa() else {
            return f64::INFINITY;
        };
        let dp = self.fluid.atmospheric_pressure_pa + self.inlet_pressure_pa
            - self.cracking_pa()
            - p_rel;
        dp.max(0.0).sqrt() / self.alpha
    }

    /// Pressure force on the piston sum sigma_k A_k p_k = p2 A2 - p1 A1 [N].
    #[inline]
    pub(crate) fn pressure_force_n(&self, regime: &Regime, v_m_s: f64, a_m_s2: f64) -> f64 {
        if let Some(flow) = self.leak_flow(regime.direction, v_m_s) {
            return flow.pressure_force_n;
        }
        regime.head_force_n + regime.crack_force_n
            - regime.direction.sign() * regime.gamma_n_s2_m2 * v_m_s * v_m_s
            - regime.added_mass_kg * a_m_s2
    }

    /// Chamber gauge pressures [p1, p2] [Pa].
    #[inline]
    pub(crate) fn chamber_pressures_pa(
        &self,
        regime: &Regime,
        v_m_s: f64,
        a_m_s2: f64,
    ) -> [f64; 2] {
        if let Some(flow) = self.leak_flow(regime.direction, v_m_s) {
            return flow.pressures_pa;
        }
        [
            regime.chambers[0].pressure_pa(v_m_s, a_m_s2),
            regime.chambers[1].pressure_pa(v_m_s, a_m_s2),
        ]
    }

    /// Hose pressures [p_supply, p_main_out] (gauge) [Pa]: the common inlet hose before the
    /// inlet valves and the common outlet hose after the outlet valves. Each is its static head
    /// plus the acceleration head of its water column while a chamber flows through it.
    #[inline]
    pub(crate) fn hose_pressures_pa(&self, regime: &Regime, a_m_s2: f64) -> [f64; 2] {
        let column = |role: ChamberRole| {
            regime
                .chambers
                .iter()
                .find(|c| c.role == role)
                .map_or(0.0, |c| c.inertia_pa_s2_m * a_m_s2)
        };
        [
            self.inlet_pressure_pa + column(ChamberRole::Suction),
            self.outlet_pressure_pa + column(ChamberRole::Discharge),
        ]
    }

    /// Seal friction force on the piston at velocity `v` in `regime`, against the motion [N]:
    /// -F_c sign(x') for plain Coulomb friction (the regime's constant), -F_f(x') of
    /// [`CoulombFriction::force_at`] when it has a Stribeck peak or a regularisation velocity.
    #[inline]
    pub(crate) fn friction_force_n(&self, regime: &Regime, v_m_s: f64) -> f64 {
        match self.friction {
            Some(f) if !f.is_plain_coulomb() => -f.force_at(regime.direction.sign(), v_m_s),
            _ => regime.friction_force_n,
        }
    }

    /// The friction law of [`Self::friction_force_n`] and its slope in x' [N, N s/m], for the
    /// force-driven stepper's linearisation: `None` for plain Coulomb friction (or none), whose
    /// constant force is in the regime's `constant_n` and whose stick band is F_c.
    #[inline]
    pub(crate) fn velocity_friction(&self) -> Option<CoulombFriction> {
        self.friction.filter(|f| !f.is_plain_coulomb())
    }

    /// The regime's forces other than friction that do not depend on the motion (head,
    /// cracking, weight) [N]: `constant_n` without the plain Coulomb term.
    #[inline]
    pub(crate) fn static_force_n(regime: &Regime) -> f64 {
        regime.head_force_n + regime.crack_force_n + regime.weight_force_n
    }

    /// Rod force needed for the motion (x', x'') in `regime` (A.1 solved for F, i.e. A.17 with
    /// the effects): F = m_p (g + x'') + c x' + F_f(x') - (p2 A2 - p1 A1) [N].
    #[inline]
    pub(crate) fn rod_force_n(&self, regime: &Regime, v_m_s: f64, a_m_s2: f64) -> f64 {
        self.params.piston_mass_kg * a_m_s2
            - regime.weight_force_n
            - self.friction_force_n(regime, v_m_s)
            + self.damping_n_s_m * v_m_s
            - self.pressure_force_n(regime, v_m_s, a_m_s2)
    }

    /// The force components of the rod force (report Figure 12), which sum to it.
    /// With leakage the pressure force's parts are their powers ([`LeakFlow::powers`]) over
    /// x' (at rest the whole pressure force is the head part).
    pub fn force_components(&self, regime: &Regime, v_m_s: f64, a_m_s2: f64) -> ForceComponents {
        let mut c = self.sealed_components(regime, v_m_s, a_m_s2);
        if let Some(flow) = self.leak_flow(regime.direction, v_m_s) {
            if v_m_s == 0.0 {
                c.head_n = -flow.pressure_force_n;
                (c.bernoulli_n, c.cracking_n) = (0.0, 0.0);
            } else {
                let p = flow.powers(self);
                c.head_n = p.head_w / v_m_s;
                c.cracking_n = p.cracking_w / v_m_s;
                c.bernoulli_n = p.orifice_w / v_m_s;
                c.leakage_n = p.leakage_w / v_m_s;
            }
        }
        c
    }

    fn sealed_components(&self, regime: &Regime, v_m_s: f64, a_m_s2: f64) -> ForceComponents {
        ForceComponents {
            weight_n: -regime.weight_force_n,
            inertia_n: self.params.piston_mass_kg * a_m_s2,
            viscous_n: self.damping_n_s_m * v_m_s,
            bernoulli_n: regime.direction.sign() * regime.gamma_n_s2_m2 * v_m_s * v_m_s,
            head_n: -regime.head_force_n,
            fluid_inertia_n: regime.added_mass_kg * a_m_s2,
            friction_n: -self.friction_force_n(regime, v_m_s),
            cracking_n: -regime.crack_force_n,
            leakage_n: 0.0,
        }
    }

    /// Hydraulic power of a delivered flow: q (p_out - p_in) [W].
    #[inline]
    pub(crate) fn hydraulic_power_w(&self, flow_m3_s: f64) -> f64 {
        flow_m3_s * (self.outlet_pressure_pa - self.inlet_pressure_pa)
    }

    /// Area of the chamber that discharges in `direction` [m^2].
    #[inline]
    pub(crate) fn discharge_area_m2(&self, direction: Direction) -> f64 {
        match direction {
            Direction::Up => self.area_upper_m2,
            Direction::Down => self.area_lower_m2,
        }
    }

    /// Index (0: chamber 1, 1: chamber 2) of the chamber that discharges in `direction`.
    #[inline]
    pub(crate) fn discharge_chamber(direction: Direction) -> usize {
        match direction {
            Direction::Up => 0,
            Direction::Down => 1,
        }
    }
}

/// The parts of the rod force (report Figure 12) [N]; their sum is the rod force.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ForceComponents {
    /// m_p g.
    pub weight_n: f64,
    /// m_p x''.
    pub inertia_n: f64,
    /// c_visc x'.
    pub viscous_n: f64,
    /// gamma x'^2 sign(x') (orifice losses).
    pub bernoulli_n: f64,
    /// -beta (static heads).
    pub head_n: f64,
    /// Hose water columns (effect `fluid_inertia`).
    pub fluid_inertia_n: f64,
    /// Seal friction (effect `coulomb_friction`).
    pub friction_n: f64,
    /// Valve cracking (effect `valve_cracking`).
    pub cracking_n: f64,
    /// Leakage past a clearance-sealed piston (its dissipation Q^2/G over x').
    pub leakage_n: f64,
}

impl ForceComponents {
    /// Sum of the components: the rod force [N].
    pub fn total_n(&self) -> f64 {
        self.weight_n
            + self.inertia_n
            + self.viscous_n
            + self.bernoulli_n
            + self.head_n
            + self.fluid_inertia_n
            + self.friction_n
            + self.cracking_n
            + self.leakage_n
    }
}

fn dummy_law() -> ChamberLaw {
    ChamberLaw {
        role: ChamberRole::Clamped,
        head_pa: 0.0,
        crack_pa: 0.0,
        quad_pa_s2_m2: 0.0,
        inertia_pa_s2_m: 0.0,
    }
}

fn dummy_regime() -> Regime {
    Regime {
        direction: Direction::Up,
        chambers: [dummy_law(); 2],
        added_mass_kg: 0.0,
        head_force_n: 0.0,
        crack_force_n: 0.0,
        friction_force_n: 0.0,
        weight_force_n: 0.0,
        constant_n: 0.0,
        gamma_n_s2_m2: 0.0,
    }
}

#[cfg(test)]
mod regime_cache_tests {
    use super::{Direction, Heads, Pump, CLAMPED_STATES};
    use crate::pump::effects::Effects;

    /// Every cached regime is the one `build_regime` makes, bit for bit.
    #[test]
    fn cached_regimes_are_the_built_ones() {
        let mut pump = Pump::nrc(Heads {
            inlet_head_m: 0.5,
            outlet_head_m: 9.13,
        });
        let effects = Effects {
            cavitation: Some(crate::pump::effects::Cavitation::vaporous(2339.0)),
            ..pump.effects
        };
        pump = Pump::new(pump.params, pump.fluid, pump.heads, effects);
        for dir in [Direction::Up, Direction::Down] {
            for clamped in CLAMPED_STATES.into_iter().chain([[false, false]]) {
                assert_eq!(
                    *pump.regime_ref(dir, clamped),
                    pump.build_regime(dir, clamped),
                    "{dir:?} {clamped:?}"
                );
            }
        }
    }
}

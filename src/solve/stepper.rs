//! The stiff-stable, event-aware stepper (see the module docs of [`crate::solve`]).

use super::moments::{self, Moments};
use super::phi::{phi12_with_exp, Phi};
use crate::pump::{ChamberRole, CoulombFriction, Direction, Leak, Pump, Regime};
use serde::{Deserialize, Serialize};

/// What a drive adds to the piston's equation: a rigidly coupled body (a float) with its mass,
/// damping and stiffness. All zero for a pure rod-force drive (A.13).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DriveTerms {
    /// Mass moving with the piston (float mass plus added mass) [kg].
    pub extra_mass_kg: f64,
    /// Linear damping of the moving body (radiation damping) [N s/m].
    pub extra_damping_n_s_m: f64,
    /// Stiffness on the position from mid-stroke (hydrostatic) [N/m].
    pub stiffness_n_m: f64,
}

impl DriveTerms {
    /// The force the rod carries to the piston when the drive is pushed by `f_n` and moves at
    /// (x, x', x''): F - k x - c x' - m x'' [N]. For a pure rod-force drive it is F itself.
    #[inline]
    pub(crate) fn rod_force_n(&self, f_n: f64, x_m: f64, v_m_s: f64, a_m_s2: f64) -> f64 {
        f_n - self.stiffness_n_m * x_m
            - self.extra_damping_n_s_m * v_m_s
            - self.extra_mass_kg * a_m_s2
    }
}

/// The piston's state of motion.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Mode {
    /// Moving in a direction.
    Moving(Direction),
    /// At rest: the applied force lies inside the band the heads and friction hold, or the
    /// piston is pressed against an end stop.
    Stuck,
}

/// Work and energy terms integrated along the solution [J]; see [`EnergyLedger::residual_j`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EnergyLedger {
    /// Work done by the applied force, integral of F x' dt.
    pub applied_work_j: f64,
    /// Viscous dissipation, integral of c x'^2 dt (pump and drive damping).
    pub viscous_j: f64,
    /// Orifice (Bernoulli) dissipation, integral of gamma |x'|^3 dt.
    pub orifice_j: f64,
    /// Work against the static heads, integral of -beta x' dt.
    pub head_work_j: f64,
    /// Work against the valve cracking pressures.
    pub cracking_j: f64,
    /// Coulomb friction dissipation.
    pub friction_j: f64,
    /// Gravitational potential energy gained, m_p g (x_end - x_start).
    pub potential_j: f64,
    /// Elastic energy of the drive stiffness gained, k (x_end^2 - x_start^2)/2.
    pub elastic_j: f64,
    /// Kinetic energy gained (piston, drive mass and hose water).
    pub kinetic_j: f64,
    /// Kinetic energy lost in end-stop impacts.
    pub impact_j: f64,
    /// Leakage dissipation past a clearance-sealed piston, integral of Q^2 / G dt (written
    /// only when not zero).
    #[serde(default, skip_serializing_if = "crate::pump::effects::is_zero")]
    pub leakage_j: f64,
}

impl EnergyLedger {
    /// Applied work minus every sink: zero for an exact solution.
    pub fn residual_j(&self) -> f64 {
        self.applied_work_j
            - (self.viscous_j
                + self.orifice_j
                + self.head_work_j
                + self.cracking_j
                + self.friction_j
                + self.potential_j
                + self.elastic_j
                + self.kinetic_j
                + self.impact_j
                + self.leakage_j)
    }

    /// |residual| / applied work.
    pub fn relative_residual(&self) -> f64 {
        self.residual_j().abs() / self.applied_work_j.abs().max(f64::MIN_POSITIVE)
    }
}

/// What happened during one step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct StepReport {
    /// Volume delivered during the step [m^3].
    pub delivered_m3: f64,
    /// Time spent at rest during the step [s].
    pub stuck_s: f64,
    /// End-stop impacts during the step.
    pub impacts: u32,
    /// Time with a chamber clamped at the release pressure [s].
    pub clamped_s: f64,
    /// Volume leaked past a clearance-sealed piston during the step [m^3].
    pub leaked_m3: f64,
}

/// Largest number of events (zero crossings, stops, breakaways) handled in one step; beyond it
/// the piston is held for the rest of the step (guards against Zeno sequences).
const MAX_EVENTS_PER_STEP: usize = 16;

/// The stepper: advances the piston by fixed steps of an applied force that is linear between
/// samples.
#[derive(Debug, Clone)]
pub struct Stepper<'a> {
    pump: &'a Pump,
    drive: DriveTerms,
    dt_s: f64,
    x_stop_m: f64,
    damping_n_s_m: f64,
    /// Time [s].
    pub time_s: f64,
    /// Position from mid-stroke [m].
    pub position_m: f64,
    /// Velocity [m/s].
    pub velocity_m_s: f64,
    /// Acceleration at the end of the last step, from the step's linearised solution [m/s^2].
    pub acceleration_m_s2: f64,
    /// Mode of motion.
    pub mode: Mode,
    /// Direction of the last motion (for the chamber pressures at rest).
    pub last_direction: Direction,
    /// Chamber voids [chamber 1, chamber 2] [m^3] (cavitation).
    pub void_m3: [f64; 2],
    /// Clamped chambers in the last moving sub-step.
    pub clamped: [bool; 2],
    /// End-stop impacts so far.
    pub impacts: u64,
    /// Energy ledger (when tracking is on).
    pub energy: Option<EnergyLedger>,
    q_max_m3_s: f64,
    inv_dt_s: f64,
    /// Stribeck or regularised friction (velocity-dependent, in the linearisation); `None`
    /// for plain Coulomb friction, a constant of the regime.
    friction: Option<CoulombFriction>,
    /// Leakage past a clearance-sealed piston: the pressure force is then the leaking chamber
    /// law's ([`Pump::leak_flow`]), in the linearisation with its slope.
    leak: Option<Leak>,
    /// The moving mass of each direction's free regime and its inverse [kg, 1/kg] ([Up,
    /// Down]): [`Self::mass`] of [`Pump::regime_free`], computed once (the same values).
    free_mass: [(f64, f64); 2],
}

/// Closed-form solution of one linearised moving sub-step.
#[derive(Debug, Clone, Copy)]
struct Linear {
    x0: f64,
    v0: f64,
    lambda: f64,
    g0: f64,
    g1: f64,
}

impl Linear {
    /// Position and velocity after tau.
    #[inline]
    fn at(&self, tau: f64) -> (f64, f64) {
        let (x, v, _) = self.at_keeping(tau);
        (x, v)
    }

    /// [`Linear::at`] with the phi functions it evaluated at lambda tau (for the energy
    /// ledger of a sub-step ending at tau: [`moments::sub_step`] continues their recurrence).
    #[inline]
    fn at_keeping(&self, tau: f64) -> (f64, f64, Phi) {
        let phi = Phi::at(self.lambda * tau);
        let (p1, p2, p3) = (phi.p1, phi.p2, phi.p3);
        let t2 = tau * tau;
        let v = self.v0 + tau * p1 * self.g0 + t2 * p2 * self.g1;
        let x = self.x0 + self.v0 * tau + t2 * p2 * self.g0 + t2 * tau * p3 * self.g1;
        (x, v, phi)
    }

    /// The energy quadrature's nodes of a sub-step of `duration` (panel-major, [`GL_NODES`]
    /// on [`GL_PANELS`] panels): their times, weights and the closed form's velocities there.
    ///
    /// For |lambda duration| >= 0.1 the velocity is v0 + d1 g0 + d2 g1 with
    /// d1 = t phi1 = (e - 1) / lambda and d2 = t^2 phi2 = (d1 - t) / lambda (the recurrence of
    /// [`phi123`] multiplied out: one division for every node), and the exponentials
    /// e = e^{lambda t} come from four (the first panel's three nodes times powers of the
    /// panel's). The error is a few ulp of the velocity scale g0 / lambda at every node (the
    /// cancellation in e - 1 at the first nodes is relative to that scale), so the values are
    /// those of [`Linear::at`] to round-off. Nearer zero the Taylor series of
    /// [`phi12_with_exp`], without exponentials.
    /// The nodes are written into `q` (filled in place: no copy of the arrays).
    #[inline]
    fn quadrature_nodes(&self, duration: f64, q: &mut QuadratureNodes) {
        let panel = duration / GL_PANELS as f64;
        for p in 0..GL_PANELS {
            for j in 0..GL_NODES.len() {
                let k = p * GL_NODES.len() + j;
                q.t[k] = (p as f64 + GL_NODES[j]) * panel;
                q.w[k] = GL_WEIGHTS[j] * panel;
            }
        }
        if (self.lambda * duration).abs() < 0.1 {
            for (v, &t) in q.v.iter_mut().zip(&q.t) {
                let (p1, p2) = phi12_with_exp(self.lambda * t, 1.0);
                *v = self.v0 + t * p1 * self.g0 + t * t * p2 * self.g1;
            }
            return;
        }
        let e_panel = (self.lambda * panel).exp();
        let e_node = GL_NODES.map(|node| (self.lambda * node * panel).exp());
        let inv_lambda = 1.0 / self.lambda;
        let mut e_p = 1.0;
        for p in 0..GL_PANELS {
            for (j, e_j) in e_node.iter().enumerate() {
                let k = p * GL_NODES.len() + j;
                let d1 = (e_j * e_p - 1.0) * inv_lambda;
                let d2 = (d1 - q.t[k]) * inv_lambda;
                q.v[k] = self.v0 + d1 * self.g0 + d2 * self.g1;
            }
            e_p *= e_panel;
        }
    }
}

/// Number of nodes of the energy quadrature of a moving sub-step.
const QUADRATURE_NODES: usize = GL_PANELS * GL_NODES.len();

/// The energy quadrature's nodes of one moving sub-step (filled by [`Linear::quadrature_nodes`]).
struct QuadratureNodes {
    /// Times from the sub-step's start [s].
    t: [f64; QUADRATURE_NODES],
    /// Weights [s].
    w: [f64; QUADRATURE_NODES],
    /// Velocities of the closed form [m/s].
    v: [f64; QUADRATURE_NODES],
}

impl<'a> Stepper<'a> {
    /// A stepper at rest at `x0` (or moving at `v0`), step `dt_s`.
    pub fn new(pump: &'a Pump, drive: DriveTerms, dt_s: f64, x0_m: f64, v0_m_s: f64) -> Self {
        let mode = if v0_m_s == 0.0 {
            Mode::Stuck
        } else {
            Mode::Moving(Direction::of_velocity(v0_m_s))
        };
        Stepper {
            pump,
            drive,
            dt_s,
            x_stop_m: pump.params.half_travel_m(),
            damping_n_s_m: pump.damping_n_s_m() + drive.extra_damping_n_s_m,
            time_s: 0.0,
            position_m: x0_m,
            velocity_m_s: v0_m_s,
            acceleration_m_s2: 0.0,
            mode,
            last_direction: Direction::of_velocity(v0_m_s),
            void_m3: [0.0; 2],
            clamped: [false; 2],
            impacts: 0,
            energy: None,
            q_max_m3_s: pump.clamped_inflow_m3_s(),
            inv_dt_s: 1.0 / dt_s,
            friction: pump.velocity_friction(),
            leak: pump.leak(),
            free_mass: [Direction::Up, Direction::Down].map(|d| {
                let m = moving_mass(pump, &drive, pump.regime_free(d));
                (m, 1.0 / m)
            }),
        }
    }

    /// The direction of motion now, or of the last motion while at rest (the chamber laws
    /// at zero velocity, valves shut).
    #[inline]
    pub(crate) fn current_direction(&self) -> Direction {
        match self.mode {
            Mode::Moving(d) => d,
            Mode::Stuck => self.last_direction,
        }
    }

    /// Integrate the energy ledger from now on (costs about 3x per step).
    pub fn track_energy(&mut self) {
        self.energy = Some(EnergyLedger::default());
    }

    /// Step size [s].
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Total moving mass in a regime [kg].
    #[inline(always)]
    fn mass(&self, regime: &Regime) -> f64 {
        moving_mass(self.pump, &self.drive, regime)
    }

    /// Net force on the moving system at (F, x, v) in `regime` [N]. `#[inline(always)]`, as
    /// [`Self::linearise`] and [`Self::stored_energy`]: left out of line by plain `#[inline]`
    /// in the fast path, where the call cost about 10 % of its instructions (callgrind).
    #[inline(always)]
    fn net_force(&self, regime: &Regime, f_n: f64, x: f64, v: f64) -> f64 {
        if self.leak.is_some() {
            return self.net_force_leaking(regime, f_n, x, v).0;
        }
        match self.friction {
            None => {
                f_n - self.drive.stiffness_n_m * x + regime.constant_n
                    - regime.direction.sign() * regime.gamma_n_s2_m2 * v * v
                    - self.damping_n_s_m * v
            }
            Some(friction) => {
                let s = regime.direction.sign();
                f_n - self.drive.stiffness_n_m * x + Pump::static_force_n(regime)
                    - friction.force_at(s, v)
                    - s * regime.gamma_n_s2_m2 * v * v
                    - self.damping_n_s_m * v
            }
        }
    }

    /// [`Self::net_force`] of a leaking piston and its slope in v, less the damping [N, N s/m]:
    /// weight, friction and the leaking chamber law's pressure force.
    #[inline]
    fn net_force_leaking(&self, regime: &Regime, f_n: f64, x: f64, v: f64) -> (f64, f64) {
        let flow = self
            .pump
            .leak_flow(regime.direction, v)
            .expect("a leaking stepper has a leaking pump");
        let force = f_n - self.drive.stiffness_n_m * x
            + regime.weight_force_n
            + self.pump.friction_force_n(regime, v)
            + flow.pressure_force_n
            - self.damping_n_s_m * v;
        (force, flow.slope_n_s_m)
    }

    /// The constant forces [up, down] that hold the piston at rest in the chamber state of
    /// `clamped` (the stick band is `-F - k x` between them): heads, cracking, weight and the
    /// friction a resting piston can hold, F_c (plain Coulomb) or the breakaway F_c + F_s
    /// (Stribeck), nothing with a regularisation velocity.
    fn held_band(&self, clamped: [bool; 2]) -> (f64, f64) {
        let (up, down) = (
            self.pump.regime_ref(Direction::Up, clamped),
            self.pump.regime_ref(Direction::Down, clamped),
        );
        if self.leak.is_some() {
            // A leaking piston holds no pressure difference at rest: p1 = p2 (docs/seals.md).
            let held = self.friction.map_or(0.0, |f| f.breakaway_n());
            let at_rest = |d: Direction, r: &Regime| {
                let flow = self.pump.leak_flow(d, 0.0).expect("leaking pump");
                r.weight_force_n + flow.pressure_force_n
            };
            return match self.friction {
                None => (
                    at_rest(Direction::Up, up) + up.friction_force_n,
                    at_rest(Direction::Down, down) + down.friction_force_n,
                ),
                Some(_) => (
                    at_rest(Direction::Up, up) - held,
                    at_rest(Direction::Down, down) + held,
                ),
            };
        }
        match self.friction {
            None => (up.constant_n, down.constant_n),
            Some(friction) => {
                let held = friction.breakaway_n();
                (
                    Pump::static_force_n(up) - held,
                    Pump::static_force_n(down) + held,
                )
            }
        }
    }

    /// Chambers clamped by a void (they stay at the release pressure until it is gone).
    #[inline]
    fn void_clamps(&self) -> [bool; 2] {
        [self.void_m3[0] > 0.0, self.void_m3[1] > 0.0]
    }

    /// The clamp law (cavitation on): a chamber with a void, or (when `moving` in `dir` at
    /// velocity v and acceleration a) a filling chamber the free orifice law would take below
    /// the release pressure, is clamped at the release pressure. Without cavitation none is.
    #[inline]
    fn clamps(&self, moving: Option<(Direction, f64, f64)>) -> [bool; 2] {
        if self.pump.effects.cavitation.is_none() {
            return [false, false];
        }
        let cav = match moving {
            Some((dir, v, a)) => self.pump.cavitating(self.pump.regime_free(dir), v, a),
            None => [false, false],
        };
        Pump::clamp_law(cav, self.void_m3)
    }

    /// Chambers clamped when moving in `dir` from velocity `v` with applied force `f`.
    #[inline]
    fn moving_clamps(&self, dir: Direction, f_n: f64, x: f64, v: f64) -> [bool; 2] {
        if self.pump.effects.cavitation.is_none() {
            return [false, false];
        }
        let free = self.pump.regime_free(dir);
        self.moving_clamps_at(dir, v, self.net_force(free, f_n, x, v) / self.mass(free))
    }

    /// [`Self::moving_clamps`] given the free regime's acceleration `a` at velocity `v`.
    #[inline(always)]
    fn moving_clamps_at(&self, dir: Direction, v: f64, a: f64) -> [bool; 2] {
        if self.pump.effects.cavitation.is_none() {
            return [false, false];
        }
        self.clamps(Some((dir, v, a)))
    }

    /// Chambers clamped in the present state (the end of the last step), by the clamp law at
    /// its velocity and acceleration, given the gauge pressures [p1, p2] of the free regime's
    /// chamber laws there (the caller has them: they are not evaluated again).
    #[inline]
    pub(crate) fn clamps_now_at(&self, free_law_pa: [f64; 2]) -> [bool; 2] {
        if self.pump.effects.cavitation.is_none() {
            return [false, false];
        }
        let cav = match self.mode {
            Mode::Moving(dir) => self
                .pump
                .cavitating_at(self.pump.regime_free(dir), free_law_pa),
            Mode::Stuck => [false, false],
        };
        Pump::clamp_law(cav, self.void_m3)
    }

    /// Advance one step with the applied force going linearly from `f_start_n` to `f_end_n`.
    pub fn step(&mut self, f_start_n: f64, f_end_n: f64) -> StepReport {
        let dt = self.dt_s;
        let slope = (f_end_n - f_start_n) * self.inv_dt_s;
        if let Some(report) = self.free_step(f_start_n, slope) {
            return report;
        }
        let mut report = StepReport::default();
        let mut tau = 0.0;
        let mut events = 0;
        while tau < dt {
            let f_tau = f_start_n + slope * tau;
            match self.mode {
                Mode::Stuck => {
                    if events >= MAX_EVENTS_PER_STEP {
                        report.stuck_s += dt - tau;
                        break;
                    }
                    match self.rest_until_event(f_tau, slope, dt - tau, &mut report) {
                        None => tau = dt,
                        Some(t) => {
                            tau += t;
                            events += 1;
                        }
                    }
                }
                Mode::Moving(dir) => {
                    let used = self.move_until_event(dir, f_tau, slope, dt - tau, &mut report);
                    tau += used;
                    if !matches!(self.mode, Mode::Moving(_)) {
                        events += 1;
                    }
                }
            }
        }
        self.time_s += dt;
        // Acceleration at the end of the step, for the output and the next cavitation check.
        if self.mode == Mode::Stuck {
            self.acceleration_m_s2 = 0.0;
        }
        report
    }

    /// The fast path of [`Stepper::step`]: moving with no chamber clamped, no leak and no
    /// event in the step. It does exactly the arithmetic of the general path (the energy
    /// ledger's included), so results are the same; `None` (nothing changed) when the step
    /// needs the general path.
    #[inline]
    fn free_step(&mut self, f_start_n: f64, slope: f64) -> Option<StepReport> {
        let Mode::Moving(dir) = self.mode else {
            return None;
        };
        let (x0, v0) = (self.position_m, self.velocity_m_s);
        if self.leak.is_some() {
            return None;
        }
        // The clamp law's acceleration and the linearisation take the same net force (that of
        // [`Self::moving_clamps`] and [`Self::linearise`], evaluated once here).
        let regime = self.pump.regime_free(dir);
        let net = self.net_force(regime, f_start_n, x0, v0);
        let (m, inv_m) = self.free_mass[dir_index(dir)];
        if self.moving_clamps_at(dir, v0, net / m) != [false, false] {
            return None;
        }
        let dt = self.dt_s;
        let lin = self.linear(
            regime,
            (net, inv_m),
            -2.0 * regime.gamma_n_s2_m2 * v0.abs(),
            slope,
        );
        let (x1, v1, phi) = lin.at_keeping(dt);
        let sign = dir.sign();
        if !(sign * v1 > 0.0 && sign * x1 <= self.x_stop_m) {
            return None;
        }
        if let Some(ledger) = self.energy.as_mut() {
            let laws = (self.pump, regime, self.damping_n_s_m);
            accumulate_energy(ledger, laws, (&lin, Some(&phi)), f_start_n, slope, dt);
            self.stored_energy(m, (x0, v0), (x1, v1), 0.0);
        }
        self.position_m = x1;
        self.velocity_m_s = v1;
        self.acceleration_m_s2 = lin.g0 + lin.g1 * dt + lin.lambda * (v1 - v0);
        self.clamped = [false, false];
        self.time_s += dt;
        Some(StepReport {
            delivered_m3: self.pump.discharge_area_m2(dir) * (x1 - x0).abs(),
            ..StepReport::default()
        })
    }

    /// At rest for at most `remaining` under the force `f_n` + `slope` t: the piston stays
    /// until the force leaves the band it holds (it then moves off that way) or a void
    /// refills (the band it held changes there). Returns the time to that event, `None` when
    /// it rests to the end of `remaining`; adds the time at rest to `report`.
    fn rest_until_event(
        &mut self,
        f_n: f64,
        slope: f64,
        remaining: f64,
        report: &mut StepReport,
    ) -> Option<f64> {
        let (next_mode, until) = self.stuck_until(f_n, slope, remaining);
        if let Some((t, k)) = self.rest_void_empties(until) {
            report.stuck_s += t;
            self.refill_voids(t);
            self.void_m3[k] = 0.0;
            return Some(t);
        }
        let Some(dir) = next_mode else {
            report.stuck_s += remaining;
            self.refill_voids(remaining);
            return None;
        };
        report.stuck_s += until;
        self.refill_voids(until);
        self.mode = Mode::Moving(dir);
        self.last_direction = dir;
        Some(until)
    }

    /// Water keeps flowing into a clamped chamber's void while the piston rests.
    fn refill_voids(&mut self, duration_s: f64) {
        if let Some(cavitation) = self.pump.effects.cavitation {
            for v in &mut self.void_m3 {
                if *v > 0.0 {
                    *v = cavitation.void_after_filling(*v, 0.0, self.q_max_m3_s * duration_s);
                }
            }
        }
    }

    /// With a partly persistent void law (0 < persistence < 1), the first instant within
    /// `limit` at which a void refilling at rest is gone, and its chamber (vaporous voids keep
    /// the band of the rest phase's start, as they always did).
    fn rest_void_empties(&self, limit: f64) -> Option<(f64, usize)> {
        let p = self.pump.effects.cavitation?.void_persistence;
        if p == 1.0 || p == 0.0 {
            return None;
        }
        (0..2)
            .filter(|&k| self.void_m3[k] > 0.0)
            .map(|k| (self.void_m3[k] / (p * self.q_max_m3_s), k))
            .filter(|&(t, _)| t < limit)
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }

    /// At rest with applied force `f` now, changing at `slope`: the direction it leaves in and
    /// after how long (within `remaining`), or `None` when it stays at rest.
    fn stuck_until(&self, f_n: f64, slope: f64, remaining: f64) -> (Option<Direction>, f64) {
        let (k_up, k_down) = self.held_band(self.void_clamps());
        let base = f_n - self.drive.stiffness_n_m * self.position_m;
        let net_up = base + k_up;
        let net_down = base + k_down;
        let at_top = self.position_m >= self.x_stop_m;
        let at_bottom = self.position_m <= -self.x_stop_m;
        let scale = 1e-12 * (1.0 + f_n.abs());
        if !at_top && net_up > scale {
            return (Some(Direction::Up), 0.0);
        }
        if !at_bottom && net_down < -scale {
            return (Some(Direction::Down), 0.0);
        }
        let mut best: Option<(Direction, f64)> = None;
        if slope > 0.0 && !at_top {
            let t = (-net_up / slope).max(0.0);
            if t < remaining {
                best = Some((Direction::Up, t));
            }
        }
        if slope < 0.0 && !at_bottom {
            let t = (-net_down / slope).max(0.0);
            if t < remaining && best.is_none_or(|(_, b)| t < b) {
                best = Some((Direction::Down, t));
            }
        }
        match best {
            Some((d, t)) => (Some(d), t),
            None => (None, remaining),
        }
    }

    /// The equation linearised about the current state (exponential Rosenbrock-Euler):
    /// lambda = d(net force)/dv / M, g0 = net force / M, g1 = (dF/dt - k v) / M. A
    /// velocity-dependent friction's slope dF_f/dv is in lambda (with a regularisation
    /// velocity v_r it is F_c / v_r at rest: the stiffest term, solved exactly).
    #[inline(always)]
    fn linearise(&self, regime: &Regime, f_n: f64, slope: f64) -> Linear {
        let (x0, v0) = (self.position_m, self.velocity_m_s);
        let inv_m = 1.0 / self.mass(regime);
        let (net, pressure_slope) = match self.leak {
            None => (
                self.net_force(regime, f_n, x0, v0),
                -2.0 * regime.gamma_n_s2_m2 * v0.abs(),
            ),
            Some(_) => self.net_force_leaking(regime, f_n, x0, v0),
        };
        self.linear(regime, (net, inv_m), pressure_slope, slope)
    }

    /// [`Self::linearise`] given the net force and the inverse mass in `regime` and the
    /// pressure force's slope in v.
    #[inline(always)]
    fn linear(
        &self,
        regime: &Regime,
        (net, inv_m): (f64, f64),
        pressure_slope: f64,
        slope: f64,
    ) -> Linear {
        let (x0, v0) = (self.position_m, self.velocity_m_s);
        let mut damping = self.damping_n_s_m - pressure_slope;
        if let Some(friction) = self.friction {
            damping += friction.force_and_slope(regime.direction.sign(), v0).1;
        }
        Linear {
            x0,
            v0,
            lambda: -damping * inv_m,
            g0: net * inv_m,
            g1: (slope - self.drive.stiffness_n_m * v0) * inv_m,
        }
    }

    /// The earliest event within `remaining` of the motion `lin` in the direction of sign `s`
    /// that ends at `(x1, v1)`: its time and kind, `None` if the sub-step has none.
    fn first_event(
        &self,
        lin: &Linear,
        s: f64,
        remaining: f64,
        x1: f64,
        v1: f64,
    ) -> Option<(f64, Event)> {
        // Velocity zero (s v = 0) or the stop (s x = x_stop).
        let t_zero = (s * v1 <= 0.0).then(|| first_crossing(remaining, |t| s * lin.at(t).1));
        let t_stop = (s * x1 > self.x_stop_m)
            .then(|| first_crossing(remaining, |t| self.x_stop_m - s * lin.at(t).0));
        match (t_zero, t_stop) {
            (Some(tz), Some(ts)) if ts < tz => Some((ts, Event::EndStop)),
            (None, Some(ts)) => Some((ts, Event::EndStop)),
            (Some(tz), _) => Some((tz, Event::Reversal)),
            (None, None) => None,
        }
    }

    /// With a partly persistent or gaseous void law (persistence < 1), the first instant within
    /// `used` of the motion `lin` at which a clamped chamber's void is gone (refilled while
    /// filling, collapsed while discharging), so that the clamp ends exactly there. Vaporous
    /// cavitation (persistence 1) keeps the step-start clamp decision it always had (its
    /// outputs stay as they were).
    fn void_empties(&self, dir: Direction, lin: &Linear, used: f64) -> Option<f64> {
        let cavitation = self.pump.effects.cavitation?;
        if cavitation.void_persistence == 1.0 {
            return None;
        }
        let areas = self.pump.areas_m2();
        let free = self.pump.regime_free(dir);
        let mut first: Option<f64> = None;
        for k in 0..2 {
            let void = self.void_m3[k];
            if !self.clamped[k] || void <= 0.0 {
                continue;
            }
            let left = |t: f64| {
                let vol = areas[k] * (lin.at(t).0 - lin.x0).abs();
                match free.chambers[k].role {
                    ChamberRole::Suction => {
                        cavitation.void_after_filling(void, vol, self.q_max_m3_s * t)
                    }
                    _ => void - vol,
                }
            };
            if left(used) <= 0.0 {
                let t = first_crossing(used, left);
                first = Some(first.map_or(t, |f: f64| f.min(t)));
            }
        }
        first.filter(|&t| t < used)
    }

    /// The voids of the clamped chambers after sweeping `swept` in `dir` over `used`: a
    /// filling chamber's void grows by the swept volume less the inflow, a discharging
    /// chamber's void collapses first and the collapse is taken from `delivered`.
    fn update_voids(&mut self, dir: Direction, swept: f64, used: f64, delivered: &mut f64) {
        let Some(cavitation) = self.pump.effects.cavitation else {
            return;
        };
        let areas = self.pump.areas_m2();
        let collapsed = self.pump.sweep_voids(
            &cavitation,
            dir,
            self.clamped,
            [areas[0] * swept, areas[1] * swept],
            self.q_max_m3_s * used,
            &mut self.void_m3,
        );
        for c in collapsed.into_iter().flatten() {
            *delivered -= c;
        }
    }

    /// Where a moving sub-step of at most `remaining` on `lin` (direction sign `s`) ends:
    /// (time used, position, velocity, event) at the first event (an end stop, or the
    /// velocity through zero), else at `remaining` (then with the phi functions there, for
    /// the ledger: `end`).
    #[inline]
    fn substep_end(
        &self,
        lin: &Linear,
        s: f64,
        remaining: f64,
        end: &mut Option<Phi>,
    ) -> (f64, f64, f64, Option<Event>) {
        let (x1, v1, phi) = lin.at_keeping(remaining);
        match self.first_event(lin, s, remaining, x1, v1) {
            None => {
                *end = Some(phi);
                (remaining, x1, v1, None)
            }
            Some((ts, Event::EndStop)) => (ts, s * self.x_stop_m, 0.0, Some(Event::EndStop)),
            Some((tz, Event::Reversal)) => {
                let (x, _) = lin.at(tz);
                let x = x.clamp(-self.x_stop_m, self.x_stop_m);
                (tz, x, 0.0, Some(Event::Reversal))
            }
        }
    }

    /// The ledger's stored and impact terms of a moving sub-step of mass `m` from (x0, v0)
    /// to (x1, v1) that hits a stop at `v_impact` (0 without an impact); nothing when the
    /// ledger is off.
    #[inline(always)]
    fn stored_energy(&mut self, m: f64, (x0, v0): (f64, f64), (x1, v1): (f64, f64), v_impact: f64) {
        let (ballast, k) = (self.pump.ballast_n(), self.drive.stiffness_n_m);
        let Some(ledger) = self.energy.as_mut() else {
            return;
        };
        ledger.potential_j += ballast * (x1 - x0);
        ledger.elastic_j += 0.5 * k * (x1 * x1 - x0 * x0);
        ledger.kinetic_j += 0.5 * m * (v1 * v1 - v0 * v0);
        if v_impact != 0.0 {
            ledger.impact_j += 0.5 * m * v_impact * v_impact;
        }
    }

    /// Move in `dir` for at most `remaining`, stopping at the first event (velocity zero or an
    /// end stop). Returns the time used; updates the state, the report and the ledger.
    fn move_until_event(
        &mut self,
        dir: Direction,
        f_n: f64,
        slope: f64,
        remaining: f64,
        report: &mut StepReport,
    ) -> f64 {
        let s = dir.sign();
        let (x0, v0) = (self.position_m, self.velocity_m_s);
        let regime: &Regime = if self.pump.effects.cavitation.is_none() {
            self.pump.regime_free(dir)
        } else {
            // Every regime by reference (no copy): the pump keeps them all.
            let regime = self
                .pump
                .regime_ref(dir, self.moving_clamps(dir, f_n, x0, v0));
            self.clamped = [
                regime.chambers[0].role == ChamberRole::Clamped,
                regime.chambers[1].role == ChamberRole::Clamped,
            ];
            regime
        };
        let m = self.mass(regime);
        let lin = self.linearise(regime, f_n, slope);
        let mut end = None;
        let (mut used, mut x_end, mut v_end, mut event) =
            self.substep_end(&lin, s, remaining, &mut end);
        if let Some(t) = self.void_empties(dir, &lin, used) {
            // The chamber's void is gone before the sub-step's end: stop there, still moving,
            // so the next sub-step takes the chamber law without it.
            (used, event, end) = (t, None, None);
            (x_end, v_end) = lin.at(t);
        }
        let mut v_impact = 0.0;
        if event == Some(Event::EndStop) {
            v_impact = lin.at(used).1;
            report.impacts += 1;
            self.impacts += 1;
        }
        let mut leaked = 0.0;
        if self.leak.is_some() {
            let laws = (self.pump, regime, self.damping_n_s_m);
            leaked = integrate_leak(self.energy.as_mut(), laws, &lin, f_n, slope, used);
        } else if let Some(ledger) = self.energy.as_mut() {
            let laws = (self.pump, regime, self.damping_n_s_m);
            accumulate_energy(ledger, laws, (&lin, end.as_ref()), f_n, slope, used);
        }
        self.stored_energy(m, (x0, v0), (x_end, v_end), v_impact);
        // Delivered volume and voids.
        let swept = (x_end - x0).abs();
        // A leaking piston delivers what it sweeps less what leaks past it.
        let mut delivered = self.pump.discharge_area_m2(dir) * swept - leaked;
        report.leaked_m3 += leaked;
        if self.pump.effects.cavitation.is_some() {
            self.update_voids(dir, swept, used, &mut delivered);
            if self.clamped.iter().any(|&c| c) {
                report.clamped_s += used;
            }
        }
        report.delivered_m3 += delivered;
        self.position_m = x_end;
        self.velocity_m_s = v_end;
        // Acceleration of the linearised solution at the sub-step's end: w' = g0 + g1 t + lambda w.
        self.acceleration_m_s2 = lin.g0 + lin.g1 * used + lin.lambda * (v_end - v0);
        if event.is_some() {
            self.mode = Mode::Stuck;
            self.velocity_m_s = 0.0;
        }
        used
    }
}

/// Total moving mass of `pump` on `drive` in `regime` [kg]: the piston and rod, the
/// regime's added fluid mass and the drive's (float) mass.
#[inline(always)]
fn moving_mass(pump: &Pump, drive: &DriveTerms, regime: &Regime) -> f64 {
    pump.mass_kg() + regime.added_mass_kg + drive.extra_mass_kg
}

/// Index of a direction in [`Stepper`]'s per-direction arrays ([Up, Down]).
#[inline(always)]
fn dir_index(dir: Direction) -> usize {
    match dir {
        Direction::Up => 0,
        Direction::Down => 1,
    }
}

/// What ends a sub-step before its end.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Event {
    /// The piston reaches an end stop (an impact).
    EndStop,
    /// The velocity passes through zero.
    Reversal,
}

/// First root in (0, h] of a function positive just after 0 and not positive at h, by the
/// Illinois variant of regula falsi on the closed form (superlinear, bracketing: typically
/// 6-10 evaluations). Returns a time at which the function is not positive.
///
/// Source: Dowell and Jarratt, BIT 11 (1971) 168-174.
fn first_crossing(h: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0, h);
    let mut f_lo = f(lo);
    let mut f_hi = f(hi);
    if f_lo <= 0.0 {
        // Starting exactly at the boundary (from rest): begin the bracket just inside.
        lo = 1e-12 * h;
        f_lo = f(lo);
        if f_lo <= 0.0 {
            return lo;
        }
    }
    if f_hi > 0.0 {
        return hi;
    }
    let mut side = 0;
    let mut last = hi;
    for _ in 0..100 {
        let mut mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo);
        if !(mid > lo && mid < hi) {
            mid = 0.5 * (lo + hi);
        }
        let fm = f(mid);
        if fm > 0.0 {
            lo = mid;
            f_lo = fm;
            if side == -1 {
                f_hi *= 0.5;
            }
            side = -1;
        } else {
            hi = mid;
            f_hi = fm;
            if side == 1 {
                f_lo *= 0.5;
            }
            side = 1;
        }
        if fm == 0.0 || (mid - last).abs() <= 1e-14 * h || hi - lo <= 1e-14 * h {
            break;
        }
        last = mid;
    }
    hi
}

/// 3-point Gauss-Legendre weights and nodes on [0, 1], applied on 8 panels per sub-step.
const GL_NODES: [f64; 3] = [0.112_701_665_379_258_3, 0.5, 0.887_298_334_620_741_7];
const GL_WEIGHTS: [f64; 3] = [5.0 / 18.0, 8.0 / 18.0, 5.0 / 18.0];
const GL_PANELS: usize = 8;

/// For a leaking piston: the volume leaked over a moving sub-step and, with a `ledger`, the
/// power of each force (the pressure force's parts from [`crate::pump::LeakFlow::powers`]),
/// by the quadrature of [`accumulate_energy`] [m^3]. `#[inline]` with [`Pump::leak_flow`]: left
/// to the codegen-unit split, the leak path lost its inlining at abbb401 (seal/clearance 26 ms
/// to 41 ms).
#[inline]
fn integrate_leak(
    mut ledger: Option<&mut EnergyLedger>,
    (pump, regime, damping): (&Pump, &Regime, f64),
    lin: &Linear,
    f_n: f64,
    slope: f64,
    duration: f64,
) -> f64 {
    let panel = duration / GL_PANELS as f64;
    let mut leaked = 0.0;
    for p in 0..GL_PANELS {
        for (node, w) in GL_NODES.iter().zip(GL_WEIGHTS) {
            let t = (p as f64 + node) * panel;
            let (_, v) = lin.at(t);
            let wt = w * panel;
            let flow = pump
                .leak_flow(regime.direction, v)
                .expect("a leaking stepper has a leaking pump");
            leaked += flow.leak_m3_s * wt;
            let Some(ledger) = ledger.as_deref_mut() else {
                continue;
            };
            let powers = flow.powers(pump);
            ledger.applied_work_j += (f_n + slope * t) * v * wt;
            ledger.viscous_j += damping * v * v * wt;
            ledger.orifice_j += powers.orifice_w * wt;
            ledger.head_work_j += powers.head_w * wt;
            ledger.cracking_j += powers.cracking_w * wt;
            ledger.leakage_j += powers.leakage_w * wt;
            ledger.friction_j -= pump.friction_force_n(regime, v) * v * wt;
        }
    }
    leaked
}

/// Integrate the power of each force over a moving sub-step. Each force's coefficient
/// multiplies one of the velocity's moments (`int v`, `int t v`, `int v^2`, `int v^2 |v|`):
/// in closed form ([`moments::sub_step`]) whenever the velocity provably keeps its sign and
/// friction is plain Coulomb (a regime constant), else by [`quadrature_moments`] (a Stribeck
/// or regularised law is integrated node by node there). `end`: the phi functions of `lin`
/// at `duration`, when the caller evaluated them (the closed form continues their recurrence).
fn accumulate_energy(
    ledger: &mut EnergyLedger,
    (pump, regime, damping): (&Pump, &Regime, f64),
    (lin, end): (&Linear, Option<&Phi>),
    f_n: f64,
    slope: f64,
    duration: f64,
) {
    let sign = regime.direction.sign();
    let velocity_friction = pump.velocity_friction();
    let closed = match velocity_friction {
        None => moments::sub_step((lin.v0, lin.g0, lin.g1, lin.lambda), duration, sign, end),
        Some(_) => None,
    };
    let (m, friction_j) = match closed {
        // Plain Coulomb friction (or none): the regime's constant, against the motion.
        Some(m) => (m, -regime.friction_force_n * m.v),
        None => {
            let mut q = QuadratureNodes {
                t: [0.0; QUADRATURE_NODES],
                w: [0.0; QUADRATURE_NODES],
                v: [0.0; QUADRATURE_NODES],
            };
            lin.quadrature_nodes(duration, &mut q);
            let m = quadrature_moments(&q);
            let friction_j = match velocity_friction {
                // A Stribeck or regularised law, node by node.
                Some(f) => (0..QUADRATURE_NODES)
                    .map(|k| f.force_at(sign, q.v[k]) * q.w[k] * q.v[k])
                    .sum::<f64>(),
                None => -regime.friction_force_n * m.v,
            };
            (m, friction_j)
        }
    };
    ledger.applied_work_j += f_n * m.v + slope * m.tv;
    ledger.viscous_j += damping * m.vv;
    ledger.orifice_j += regime.gamma_n_s2_m2 * m.v3;
    ledger.head_work_j -= regime.head_force_n * m.v;
    ledger.cracking_j -= regime.crack_force_n * m.v;
    ledger.friction_j += friction_j;
}

/// The velocity's moments by Gauss-Legendre at the nodes of [`Linear::quadrature_nodes`]
/// (`|v|` node by node, so a sign change inside is integrated too): the weighted powers are
/// summed once, each in four interleaved partial sums so that the loop vectorises.
fn quadrature_moments(q: &QuadratureNodes) -> Moments {
    let mut acc = [[0.0; 4]; 4];
    for k in 0..QUADRATURE_NODES {
        let (v, lane) = (q.v[k], k % 4);
        let wv = q.w[k] * v;
        acc[0][lane] += wv;
        acc[1][lane] += q.t[k] * wv;
        acc[2][lane] += wv * v;
        acc[3][lane] += wv * v * v.abs();
    }
    let [v, tv, vv, v3] = acc.map(|a| (a[0] + a[1]) + (a[2] + a[3]));
    Moments { v, tv, vv, v3 }
}

#[cfg(test)]
mod tests {
    use super::{Linear, QuadratureNodes, QUADRATURE_NODES};

    /// The quadrature's node velocities (one division, exponentials from four) are the closed
    /// form's of [`Linear::at`] to round-off of the velocity scale, on both sides of the
    /// series switch and on the stiff side.
    #[test]
    fn quadrature_node_velocities_match_the_closed_form() {
        for &(lambda, duration) in &[
            (-8.0, 0.05),
            (-1.9, 0.05),
            (-870.0, 0.05),
            (-870.0, 1e-4),
            (-0.5, 0.05),
            (3.0, 0.05),
        ] {
            let lin = Linear {
                x0: 0.01,
                v0: 0.2,
                lambda,
                g0: 4.0,
                g1: -30.0,
            };
            let mut q = QuadratureNodes {
                t: [0.0; QUADRATURE_NODES],
                w: [0.0; QUADRATURE_NODES],
                v: [0.0; QUADRATURE_NODES],
            };
            lin.quadrature_nodes(duration, &mut q);
            let scale = lin.v0.abs() + (lin.g0 / lambda).abs() + (lin.g1 / (lambda * lambda)).abs();
            for k in 0..QUADRATURE_NODES {
                let (_, v) = lin.at(q.t[k]);
                assert!(
                    (q.v[k] - v).abs() <= 1e-14 * scale,
                    "lambda {lambda}, duration {duration}, node {k}: {} vs {v}",
                    q.v[k]
                );
            }
            // The weights integrate 1 and t exactly (to round-off) over the sub-step.
            let (sw, st) = (0..QUADRATURE_NODES)
                .fold((0.0, 0.0), |(a, b), k| (a + q.w[k], b + q.w[k] * q.t[k]));
            assert!((sw - duration).abs() <= 1e-15 * duration);
            assert!((st - 0.5 * duration * duration).abs() <= 1e-15 * duration * duration);
        }
    }
}

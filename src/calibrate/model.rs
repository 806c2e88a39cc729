//! The calibration model: every measured channel as a known part plus a linear combination of
//! the coefficients, `y = known + row . theta`, given the chamber states of each sample.
//!
//! The chamber law is the pump's own ([`crate::pump::Pump::regime`] and its effects): for given
//! chamber states the rod force, chamber pressures and hose pressures of [`Pump`] are affine in
//! theta = (c_visc, u = 1/C_orifice^2, L_in, L_out, F_c, p_crack), so each run keeps a
//! [`Basis`] of pumps, one with every such coefficient zero and one per coefficient set to 1,
//! and the column of a coefficient is the unit pump's value minus the zero pump's. An effect
//! added to the pump reaches the calibrator through it. The sensors add their own terms: a
//! zero offset per channel and the flow meter's gain x first-order lag of the delivered flow.
//! The cavitation release pressure, its void persistence and the flow-meter time constant
//! are inner nonlinear parameters (they change the chamber states, not the columns).

use super::campaign::{Channel, RunData};
use super::clamp_blocks::{columns, ClampBlocks};
use super::kinematics::{fit_motion, MotionFit};
use crate::pump::prescribed::{
    chamber_block_states, chamber_states, chamber_states_at, BlockState, Kinematics,
};
use crate::pump::{
    Cavitation, CoulombFriction, Direction, Effects, FluidInertia, FluidParams, Heads, Pump,
    PumpParams, Regime, ValveCracking,
};
use std::sync::Arc;

/// Number of linear parameters.
pub const NP: usize = 13;
/// Number of channels.
pub const NCH: usize = 6;

/// The linear parameters, by index (declaration order: `Damping` is 0, `Stribeck` 12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    Damping,
    InvC2,
    InletLength,
    OutletLength,
    Friction,
    Cracking,
    ForceOffset,
    P1Offset,
    P2Offset,
    PSupplyOffset,
    PMainOutOffset,
    FlowGain,
    Stribeck,
}

impl Param {
    pub const ALL: [Param; NP] = [
        Param::Damping,
        Param::InvC2,
        Param::InletLength,
        Param::OutletLength,
        Param::Friction,
        Param::Cracking,
        Param::ForceOffset,
        Param::P1Offset,
        Param::P2Offset,
        Param::PSupplyOffset,
        Param::PMainOutOffset,
        Param::FlowGain,
        Param::Stribeck,
    ];

    pub fn index(self) -> usize {
        self as usize
    }

    /// Report key.
    pub fn key(self) -> &'static str {
        match self {
            Param::Damping => "viscous_damping_n_s_m",
            Param::InvC2 => "inverse_orifice_coefficient_squared",
            Param::InletLength => "fluid_inertia.inlet_hose_length_m",
            Param::OutletLength => "fluid_inertia.outlet_hose_length_m",
            Param::Friction => "coulomb_friction.force_n",
            Param::Cracking => "valve_cracking.cracking_pressure_pa",
            Param::ForceOffset => "force_offset.offset_n",
            Param::P1Offset => "pressure_offset.p1_pa",
            Param::P2Offset => "pressure_offset.p2_pa",
            Param::PSupplyOffset => "pressure_offset.p_supply_pa",
            Param::PMainOutOffset => "pressure_offset.p_main_out_pa",
            Param::FlowGain => "flowmeter.gain",
            Param::Stribeck => "stribeck_friction.stribeck_force_n",
        }
    }

    /// The parameter's value when its effect is absent (the null of the Wald test): gain 1
    /// for the flow meter, 0 for lengths, forces, pressures and offsets.
    pub fn null(self) -> f64 {
        match self {
            Param::FlowGain => 1.0,
            _ => 0.0,
        }
    }

    /// Whether the parameter is physically nonnegative (a bound in the QP).
    pub fn nonnegative(self) -> bool {
        !matches!(
            self,
            Param::ForceOffset
                | Param::P1Offset
                | Param::P2Offset
                | Param::PSupplyOffset
                | Param::PMainOutOffset
        )
    }

    /// Offset parameter of a pressure channel.
    pub fn offset_of(ch: Channel) -> Option<Param> {
        match ch {
            Channel::Force => Some(Param::ForceOffset),
            Channel::P1 => Some(Param::P1Offset),
            Channel::P2 => Some(Param::P2Offset),
            Channel::PSupply => Some(Param::PSupplyOffset),
            Channel::PMainOut => Some(Param::PMainOutOffset),
            Channel::Flow => None,
        }
    }
}

/// Where a sample belongs in the hold-out scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Split {
    /// Training sample of cross-validation fold `f`.
    Train(usize),
    /// Held-out (the last whole cycle of its run).
    Holdout,
}

/// A run with its fitted kinematics and hold-out labels.
#[derive(Debug, Clone)]
pub struct PreparedRun {
    pub data: RunData,
    pub motion: MotionFit,
    pub velocity_m_s: Vec<f64>,
    pub acceleration_m_s2: Vec<f64>,
    pub position_fit_m: Vec<f64>,
    pub phase_rad: Vec<f64>,
    pub split: Vec<Split>,
    /// At a velocity reversal (see [`REVERSAL_SHARE`]): left out of fits, errors and tests.
    pub near_reversal: Vec<bool>,
    /// p_in, p_out gauge [Pa].
    pub p_in_pa: f64,
    pub p_out_pa: f64,
    /// Tachometer gain relative to the fitted velocity.
    pub tachometer_gain: f64,
    /// The fitted motion on the sub-steps the cavitation voids are integrated on (see
    /// [`CAVITATION_STEP_S`]), and the index of each sample in it; computed once.
    pub fine_motion: Vec<Kinematics>,
    pub fine_at_sample: Vec<usize>,
    /// The fitted motion at the samples (the states without persistent voids need no more).
    pub sample_motion: Vec<Kinematics>,
    /// The rows with no chamber clamped, computed once ([`super::free_rows`]; `None`: evaluated
    /// as needed). Set by the fit's context, whose fixed pump they are computed with.
    pub free_rows: Option<Arc<FreeRows>>,
}

/// A sample is "at a reversal" when |x'| < REVERSAL_SHARE |x''| dt, i.e. within about half a
/// sample step of the velocity zero: the valve state there is not determined by the model (and the
/// sign of the fitted velocity is not reliable), so such samples are left out of fits and errors.
pub const REVERSAL_SHARE: f64 = 0.6;

/// Largest number of evaluation points per sample interval for the cavitation voids, and the
/// evaluation step they aim at (see [`run_state`]).
pub const CAVITATION_SUBSTEPS: usize = 8;
pub const CAVITATION_STEP_S: f64 = 1.25e-3;

/// Number of cross-validation folds (training cycles are dealt round-robin into them).
pub const FOLDS: usize = 4;

/// Prepare a run: fit the motion, label samples. Hold-out: the last whole cycle of each run
/// with at least two whole cycles; the other samples go to fold (cycle index mod FOLDS).
pub fn prepare(run: RunData, fluid: &FluidParams) -> PreparedRun {
    let motion = fit_motion(&run.time_s, &run.position_m, run.period_s);
    let n = run.time_s.len();
    let whole = motion.whole_cycles(run.time_s[n - 1]);
    let mut v = Vec::with_capacity(n);
    let mut a = Vec::with_capacity(n);
    let mut xf = Vec::with_capacity(n);
    let mut ph = Vec::with_capacity(n);
    let mut split = Vec::with_capacity(n);
    let mut near = Vec::with_capacity(n);
    let dt = (run.time_s[n - 1] - run.time_s[0]) / (n - 1) as f64;
    for &t in &run.time_s {
        let (x, vi, ai) = motion.eval(t);
        v.push(vi);
        a.push(ai);
        xf.push(x);
        ph.push(motion.phase(t));
        let c = motion.cycle(t);
        split.push(if whole >= 2 && c == whole - 1 {
            Split::Holdout
        } else {
            Split::Train(c.rem_euclid(FOLDS as i64) as usize)
        });
        near.push(vi.abs() < REVERSAL_SHARE * ai.abs() * dt);
    }
    let (mut num, mut den) = (0.0, 0.0);
    for (tach, vi) in run.velocity_m_s.iter().zip(&v) {
        num += tach * vi;
        den += vi * vi;
    }
    let rho_g = fluid.density_kg_m3 * fluid.gravity_m_s2;
    let (fine_motion, fine_at_sample) = fine_motion(&run.time_s, &motion, &xf, &v, &a);
    let sample_motion = fine_at_sample.iter().map(|&k| fine_motion[k]).collect();
    PreparedRun {
        fine_motion,
        fine_at_sample,
        sample_motion,
        free_rows: None,
        p_in_pa: rho_g * run.heads.inlet_head_m,
        p_out_pa: rho_g * run.heads.outlet_head_m,
        tachometer_gain: if den > 0.0 { num / den } else { f64::NAN },
        data: run,
        motion,
        velocity_m_s: v,
        acceleration_m_s2: a,
        position_fit_m: xf,
        phase_rad: ph,
        split,
        near_reversal: near,
    }
}

/// The fitted motion on sub-steps of at most [`CAVITATION_STEP_S`] (at most
/// [`CAVITATION_SUBSTEPS`] per sample interval), with the samples' own kinematics at the
/// samples, and the index of each sample in it. The voids are integrated explicitly between
/// these points, so the collapse instants (force and flow steps) are only as accurate as this
/// grid (at the sample rate alone the collapse moves by up to a sample, which leaves a
/// structured residual at high release pressures).
fn fine_motion(
    time_s: &[f64],
    motion: &MotionFit,
    x: &[f64],
    v: &[f64],
    a: &[f64],
) -> (Vec<Kinematics>, Vec<usize>) {
    let n = time_s.len();
    let dt = (time_s[n - 1] - time_s[0]) / (n - 1).max(1) as f64;
    let sub = ((dt / CAVITATION_STEP_S).ceil() as usize).clamp(1, CAVITATION_SUBSTEPS);
    let mut fine: Vec<Kinematics> = Vec::with_capacity(n * sub);
    let mut at_sample = Vec::with_capacity(n);
    for i in 0..n {
        if i > 0 {
            let (ta, tb) = (time_s[i - 1], time_s[i]);
            for j in 1..sub {
                let t = ta + (tb - ta) * j as f64 / sub as f64;
                let (x, v, a) = motion.eval(t);
                fine.push(Kinematics {
                    time_s: t,
                    position_m: x,
                    velocity_m_s: v,
                    acceleration_m_s2: a,
                });
            }
        }
        at_sample.push(fine.len());
        fine.push(Kinematics {
            time_s: time_s[i],
            position_m: x[i],
            velocity_m_s: v[i],
            acceleration_m_s2: a[i],
        });
    }
    (fine, at_sample)
}

/// The values of one sample and channel with no chamber clamped ([`super::free_rows`]): the
/// zero pump's, then the column of each of [`PUMP_PARAMS`] (its unit pump's value minus the
/// zero pump's).
pub(crate) type FreeRow = [f64; 1 + PUMP_PARAMS.len()];

/// The unclamped rows of one run, per channel with data (flow has none: its row is the lagged
/// delivered flow); built by [`super::free_rows`].
#[derive(Debug, Default)]
pub struct FreeRows {
    pub(crate) rows: [Vec<FreeRow>; NCH],
}

impl FreeRows {
    /// The values of channel `ch` at sample `i`, when kept.
    #[inline]
    pub(crate) fn at(&self, ch: Channel, i: usize) -> Option<&FreeRow> {
        self.rows[ch.index()].get(i)
    }
}

/// The pump coefficients of theta (the others are sensor terms).
pub const PUMP_PARAMS: [Param; 7] = [
    Param::Damping,
    Param::InvC2,
    Param::InletLength,
    Param::OutletLength,
    Param::Friction,
    Param::Cracking,
    Param::Stribeck,
];

/// The nonlinear parameters of the seal friction (see [`CoulombFriction`]): Stribeck velocity
/// and regularisation velocity [m/s]; both 0 for plain Coulomb friction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FrictionShape {
    pub stribeck_velocity_m_s: f64,
    pub regularisation_velocity_m_s: f64,
}

/// What the inlet hose's pressure sensor (`p_supply_pa`) reads while the filling chamber is
/// clamped (cavitating): a discrete inner parameter of cavitation, chosen by the fit when the
/// channel is present. The pump's own law ([`Pump::hose_pressures_pa`]) has the hose's static
/// head then (the column no longer accelerates with the piston); a sensor on a long hose can
/// instead show the acceleration head of the column following the piston (the whole column
/// inertia), as when the released gas keeps the liquid in the chamber in contact with the
/// piston. One law for the calibrator and the virtual campaigns.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HoseLaw {
    /// The pump's law: the static head while the filling chamber is clamped.
    #[default]
    StaticHead,
    /// The column's acceleration head also while the filling chamber is clamped.
    FollowsColumn,
}

impl HoseLaw {
    /// The chamber states the inlet hose sensor's reading is taken with when the chambers are
    /// `clamped`.
    #[inline]
    pub fn supply_states(self, clamped: [bool; 2]) -> [bool; 2] {
        match self {
            HoseLaw::StaticHead => clamped,
            HoseLaw::FollowsColumn => [false, false],
        }
    }

    /// Both laws, the pump's first.
    pub const ALL: [HoseLaw; 2] = [HoseLaw::StaticHead, HoseLaw::FollowsColumn];
}

/// Per-run state that depends on the nonlinear parameters: chamber states, delivered flow and
/// its lagged reading, and the basis pumps the rows come from.
#[derive(Debug, Clone)]
pub struct RunState {
    pub clamped: Vec<[bool; 2]>,
    /// Next to a cavitation clamp starting or ending (the chamber's state differs from a
    /// neighbouring sample's): the collapse instant moves by a sample with the smallest change
    /// of the void, so the state there is not determined (the fit picks the neighbours' state
    /// that fits best, see `fit::resolve_ambiguous`).
    pub ambiguous: Vec<bool>,
    /// A run fitted on block means ([`super::blocks`]) with persistent voids: per sample, the
    /// share of its block in each clamp state ([`BlockState::CLAMPS`]) where the block is not
    /// all in one (a void collapsing inside it); empty for a run fitted row by row. The
    /// block's rows are then the share-weighted rows of the states ([`row_of_block`]), and
    /// nothing is ambiguous.
    pub shares: Vec<Option<[f64; 4]>>,
    pub flow_true: Vec<f64>,
    pub flow_lagged: Vec<f64>,
    pub basis: Basis,
    /// What the inlet hose sensor reads during a clamp ([`HoseLaw`]; the pump's law unless the
    /// fit chose otherwise).
    pub hose: HoseLaw,
}

impl RunState {
    /// Give the samples `changes` (index, chambers clamped) their new chamber state, with the
    /// delivered flow of that state: the pump's swept flow of the discharging chamber, nothing
    /// while that chamber is clamped (its void collapsing); the lagged reading follows.
    pub fn set_clamped(
        &mut self,
        run: &PreparedRun,
        changes: &[(usize, [bool; 2])],
        tau_s: Option<f64>,
    ) {
        if changes.is_empty() {
            return;
        }
        let pump = &self.basis.zero.pump;
        for &(i, c) in changes {
            let v = run.velocity_m_s[i];
            let dir = Direction::of_velocity(v);
            self.clamped[i] = c;
            self.flow_true[i] = if c[Pump::discharge_chamber(dir)] {
                0.0
            } else {
                pump.discharge_area_m2(dir) * v.abs()
            };
        }
        self.flow_lagged = first_order_lag(&run.data.time_s, &self.flow_true, tau_s.unwrap_or(0.0));
    }
}

/// First-order lag y' = (q - y) / tau, exact for a piecewise-linear input; y(t0) = q(t0).
pub fn first_order_lag(time_s: &[f64], q: &[f64], tau_s: f64) -> Vec<f64> {
    if tau_s <= 0.0 || q.is_empty() {
        return q.to_vec();
    }
    let mut y = Vec::with_capacity(q.len());
    y.push(q[0]);
    // The decay over a step depends on the step alone, and a uniformly sampled record's steps
    // take a few values (the round-off of the time stamps' differences): each one's decay is
    // computed once (the same number).
    let mut decays = StepDecays::new(tau_s);
    for i in 1..q.len() {
        let h = time_s[i] - time_s[i - 1];
        let e = decays.at(h);
        // Exact response to a ramp from q[i-1] to q[i] over h.
        let slope = (q[i] - q[i - 1]) / h;
        let prev = y[i - 1];
        let yi = q[i] - slope * tau_s + (prev - q[i - 1] + slope * tau_s) * e;
        y.push(yi);
    }
    y
}

/// The first-order lag's decay exp(-h / tau) per time step h, kept in a small direct-mapped
/// table by the bits of h ([`first_order_lag`]): one comparison per step on a hit.
struct StepDecays {
    tau_s: f64,
    /// (bits of h, decay) per slot; a slot not yet filled holds `None`.
    kept: [Option<(u64, f64)>; STEP_DECAYS],
}

/// Slots of [`StepDecays`] (a power of two).
const STEP_DECAYS: usize = 64;

impl StepDecays {
    fn new(tau_s: f64) -> Self {
        StepDecays {
            tau_s,
            kept: [None; STEP_DECAYS],
        }
    }

    #[inline]
    fn at(&mut self, h: f64) -> f64 {
        let bits = h.to_bits();
        // Fibonacci hashing: the top bits of the product mix the low mantissa bits in which
        // a record's steps differ.
        let slot = (bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 58) as usize % STEP_DECAYS;
        match self.kept[slot] {
            Some((b, e)) if b == bits => e,
            _ => {
                let e = (-h / self.tau_s).exp();
                self.kept[slot] = Some((bits, e));
                e
            }
        }
    }
}

/// Build a pump for a run with linear parameters `theta`, the effects implied by them and the
/// given cavitation. u = 1/C^2 = 0 is an ideal orifice (C infinite, no loss).
///
/// Seals: `Param::Damping` is c_visc and `Param::Friction` / `Param::Stribeck` the friction
/// law's coefficients; a rings campaign is fitted through them as the lumped model and split
/// into the rings afterwards ([`super::seals`]), so `base` always holds the fixed seal here. A
/// clearance seal's Couette term, linear in 1/h, would map a `Param` here.
pub fn pump_for(
    base: &PumpParams,
    fluid: &FluidParams,
    heads: Heads,
    theta: &[f64; NP],
    (cavitation, shape): (Option<Cavitation>, FrictionShape),
) -> Pump {
    let mut p = base.clone();
    let t = |q: Param| theta[q.index()];
    p.viscous_damping_n_s_m = t(Param::Damping);
    let u = t(Param::InvC2);
    p.orifice_coefficient = if u > 0.0 {
        1.0 / u.sqrt()
    } else {
        f64::INFINITY
    };
    let mut e = Effects::default();
    let (li, lo) = (t(Param::InletLength), t(Param::OutletLength));
    if li != 0.0 || lo != 0.0 {
        e.fluid_inertia = Some(FluidInertia {
            inlet_hose_length_m: li,
            outlet_hose_length_m: lo,
        });
    }
    if t(Param::Friction) != 0.0 || t(Param::Stribeck) != 0.0 {
        e.coulomb_friction = Some(CoulombFriction {
            force_n: t(Param::Friction),
            stribeck_force_n: t(Param::Stribeck),
            stribeck_velocity_m_s: shape.stribeck_velocity_m_s,
            regularisation_velocity_m_s: shape.regularisation_velocity_m_s,
        });
    }
    if t(Param::Cracking) != 0.0 {
        e.valve_cracking = Some(ValveCracking {
            cracking_pressure_pa: t(Param::Cracking),
        });
    }
    e.cavitation = cavitation;
    Pump::new(p, fluid.clone(), heads, e)
}

/// Index of a regime (direction, clamped chambers) in [`BasisPump::regimes`].
fn regime_index(dir: Direction, clamped: [bool; 2]) -> usize {
    (dir == Direction::Down) as usize * 4 + clamped[0] as usize * 2 + clamped[1] as usize
}

/// A pump with its eight regimes (direction x clamped chambers) built once.
#[derive(Debug, Clone)]
pub struct BasisPump {
    pub pump: Pump,
    regimes: Vec<Regime>,
}

impl BasisPump {
    fn new(pump: Pump) -> Self {
        let mut regimes = Vec::with_capacity(8);
        for dir in [Direction::Up, Direction::Down] {
            for c in [[false, false], [false, true], [true, false], [true, true]] {
                regimes.push(pump.regime(dir, c));
            }
        }
        BasisPump { pump, regimes }
    }

    /// The pump's value of a (non-flow) channel at (v, a) with chambers `clamped`.
    #[inline]
    fn value(&self, ch: Channel, v: f64, a: f64, clamped: [bool; 2]) -> f64 {
        let regime = &self.regimes[regime_index(Direction::of_velocity(v), clamped)];
        match ch {
            Channel::Force => self.pump.rod_force_n(regime, v, a),
            Channel::P1 => regime.chambers[0].pressure_pa(v, a),
            Channel::P2 => regime.chambers[1].pressure_pa(v, a),
            Channel::PSupply => self.pump.hose_pressures_pa(regime, a)[0],
            Channel::PMainOut => self.pump.hose_pressures_pa(regime, a)[1],
            Channel::Flow => 0.0,
        }
    }
}

/// The pump of a run with every pump coefficient zero, and with each set to 1 (the heads,
/// geometry, fluid and cavitation of the run): the columns of the rows.
#[derive(Debug, Clone)]
pub struct Basis {
    zero: BasisPump,
    unit: Vec<(Param, BasisPump)>,
    /// The friction shape of the friction coefficients' unit pumps.
    shape: FrictionShape,
}

impl Basis {
    pub fn new(
        base: &PumpParams,
        fluid: &FluidParams,
        heads: Heads,
        inner: (Option<Cavitation>, FrictionShape),
    ) -> Self {
        let zero = BasisPump::new(pump_for(base, fluid, heads, &[0.0; NP], inner));
        let unit = PUMP_PARAMS
            .iter()
            .map(|&p| {
                let mut theta = [0.0; NP];
                theta[p.index()] = 1.0;
                (
                    p,
                    BasisPump::new(pump_for(base, fluid, heads, &theta, inner)),
                )
            })
            .collect();
        Basis {
            zero,
            unit,
            shape: inner.1,
        }
    }

    /// The values of [`FreeRow`] for a (non-flow) channel at (v, a) with no chamber clamped:
    /// the zero pump's value, then each unit pump's minus it (the columns of [`row_of`]).
    pub(crate) fn free_values(&self, ch: Channel, v: f64, a: f64) -> FreeRow {
        let mut out = [0.0; 1 + PUMP_PARAMS.len()];
        let known = self.zero.value(ch, v, a, [false, false]);
        out[0] = known;
        for (o, (_, b)) in out[1..].iter_mut().zip(&self.unit) {
            *o = b.value(ch, v, a, [false, false]) - known;
        }
        out
    }
}

/// Chamber states and flows of a run for the given parameters, from the pump's own law of the
/// voids ([`chamber_states`], [`chamber_states_at`]) on the run's fine motion.
pub fn run_state(
    run: &PreparedRun,
    base: &PumpParams,
    fluid: &FluidParams,
    theta: &[f64; NP],
    (cavitation, shape): (Option<Cavitation>, FrictionShape),
    tau_s: Option<f64>,
) -> RunState {
    let inner = (cavitation, shape);
    run_state_with(run, (base, fluid), theta, inner, tau_s, None)
}

/// [`run_state`], the chamber states of a release-pressure trial integrated only where they
/// can clamp when `blocks` (the sweep's, [`ClampBlocks`]) are given: bit for bit the same.
pub(crate) fn run_state_with(
    run: &PreparedRun,
    (base, fluid): (&PumpParams, &FluidParams),
    theta: &[f64; NP],
    (cavitation, shape): (Option<Cavitation>, FrictionShape),
    tau_s: Option<f64>,
    blocks: Option<&ClampBlocks>,
) -> RunState {
    let n = run.data.time_s.len();
    let pump = pump_for(base, fluid, run.data.heads, theta, (cavitation, shape));
    // Voids carry state between instants only when they persist; without (gaseous limit) a
    // chamber is clamped exactly while it cavitates, so the samples alone give the states.
    let voids = cavitation.is_some_and(|c| c.void_persistence > 0.0);
    if voids && run.data.rows_per_sample > 1 {
        return block_run_state(run, pump, (base, fluid), (cavitation, shape), tau_s);
    }
    let (clamped, flow) = match (blocks, cavitation) {
        (Some(b), Some(c)) => b.states(&pump, states_motion(run, voids), c.release_pressure_pa),
        _ if voids => columns(chamber_states_at(
            &pump,
            &run.fine_motion,
            &run.fine_at_sample,
        )),
        _ => columns(chamber_states(&pump, &run.sample_motion)),
    };
    let lagged = first_order_lag(&run.data.time_s, &flow, tau_s.unwrap_or(0.0));
    let ambiguous = (0..n)
        .map(|i| {
            (0..2).any(|k| {
                let c = clamped[i][k];
                (i > 0 && clamped[i - 1][k] != c) || (i + 1 < n && clamped[i + 1][k] != c)
            })
        })
        .collect();
    RunState {
        clamped,
        ambiguous,
        shares: Vec::new(),
        flow_true: flow,
        flow_lagged: lagged,
        basis: Basis::new(base, fluid, run.data.heads, (cavitation, shape)),
        hose: HoseLaw::default(),
    }
}

/// The motion a run's chamber states are integrated on and the instants of its samples in it
/// (`None`: every instant): the sub-steps with persistent voids, the samples without.
fn states_motion(run: &PreparedRun, voids: bool) -> (&[Kinematics], Option<&[usize]>) {
    if voids {
        (&run.fine_motion, Some(&run.fine_at_sample))
    } else {
        (&run.sample_motion, None)
    }
}

/// The [`ClampBlocks`] of `run` for the release trials at coefficients `theta`, friction shape
/// `shape` and void persistence `vp` (see [`run_state_with`]); `None` for a run fitted on block
/// means with persistent voids (its states are block means, [`chamber_block_states`]).
pub(crate) fn clamp_blocks_for(
    run: &PreparedRun,
    (base, fluid): (&PumpParams, &FluidParams),
    theta: &[f64; NP],
    shape: FrictionShape,
    vp: f64,
) -> Option<ClampBlocks> {
    if vp > 0.0 && run.data.rows_per_sample > 1 {
        return None;
    }
    let heads = run.data.heads;
    let plain = pump_for(base, fluid, heads, theta, (None, shape));
    let with_release = |p: f64| {
        let cav = Cavitation {
            release_pressure_pa: p,
            void_persistence: vp,
        };
        pump_for(base, fluid, heads, theta, (Some(cav), shape))
    };
    Some(ClampBlocks::new(
        &plain,
        with_release,
        states_motion(run, vp > 0.0),
    ))
}

/// [`run_state`] of a run fitted on block means, with persistent voids: the states as block
/// means ([`chamber_block_states`] on the fine motion), so a void that collapses inside a
/// block gives that block the share-weighted mean of the states, as the averaged rows saw it.
fn block_run_state(
    run: &PreparedRun,
    pump: Pump,
    (base, fluid): (&PumpParams, &FluidParams),
    (cavitation, shape): (Option<Cavitation>, FrictionShape),
    tau_s: Option<f64>,
) -> RunState {
    let blocks = chamber_block_states(&pump, &run.fine_motion, &run.fine_at_sample);
    let flow: Vec<f64> = blocks.iter().map(|b| b.mean_delivered_m3_s).collect();
    RunState {
        clamped: blocks.iter().map(|b| b.centre.clamped).collect(),
        ambiguous: vec![false; blocks.len()],
        shares: blocks.iter().map(|b| b.shares).collect(),
        flow_lagged: first_order_lag(&run.data.time_s, &flow, tau_s.unwrap_or(0.0)),
        flow_true: flow,
        basis: Basis::new(base, fluid, run.data.heads, (cavitation, shape)),
        hose: HoseLaw::default(),
    }
}

/// Known part and row of channel `ch` at sample `i` (all parameters as columns): the basis
/// pumps' values for the pump coefficients, the sensor terms for the others.
pub fn row(run: &PreparedRun, st: &RunState, ch: Channel, i: usize) -> (f64, [f64; NP]) {
    row_of_block(run, st, (ch, i), &[true; NP])
}

/// [`row_of`] at sample `i` in the state's own chamber states: where the sample's block is
/// shared between clamp states ([`RunState::shares`]), the share-weighted mean of the rows
/// (the rows are linear in the coefficients, so this is the block mean of the prediction).
/// Inlined into the hot loops: a sample fitted row by row costs one test more than
/// [`row_of`].
#[inline]
pub fn row_of_block(
    run: &PreparedRun,
    st: &RunState,
    (ch, i): (Channel, usize),
    used: &[bool; NP],
) -> (f64, [f64; NP]) {
    match st.shares.get(i) {
        Some(Some(shares)) => mixed_row(run, st, (ch, i), used, shares),
        _ => row_of(run, st, (ch, i, st.clamped[i]), used),
    }
}

/// The share-weighted row of a block shared between clamp states ([`row_of_block`]).
#[cold]
fn mixed_row(
    run: &PreparedRun,
    st: &RunState,
    (ch, i): (Channel, usize),
    used: &[bool; NP],
    shares: &[f64; 4],
) -> (f64, [f64; NP]) {
    let (mut known, mut r) = (0.0, [0.0; NP]);
    for (c, &w) in BlockState::CLAMPS.iter().zip(shares) {
        if w > 0.0 {
            let (k, rc) = row_of(run, st, (ch, i, *c), used);
            known += w * k;
            for (a, b) in r.iter_mut().zip(rc) {
                *a += w * b;
            }
        }
    }
    (known, r)
}

impl RunState {
    /// Whether sample `i` differs from the state with no chamber clamped (clamped, or a block
    /// partly clamped).
    #[inline]
    pub fn any_clamped(&self, i: usize) -> bool {
        self.clamped[i] != [false, false] || self.shares.get(i).is_some_and(Option::is_some)
    }
}

/// [`row`] with the chambers `c` clamped instead of the state's.
pub fn row_at(
    run: &PreparedRun,
    st: &RunState,
    ch: Channel,
    i: usize,
    c: [bool; 2],
) -> (f64, [f64; NP]) {
    row_of(run, st, (ch, i, c), &[true; NP])
}

/// [`row_at`] of channel `ch` at sample `i` with chambers `c`, with the columns of only the
/// pump coefficients marked `used` (the others are left 0: a fit whose coefficient is fixed
/// at 0 does not need its column).
pub fn row_of(
    run: &PreparedRun,
    st: &RunState,
    (ch, i, c): (Channel, usize, [bool; 2]),
    used: &[bool; NP],
) -> (f64, [f64; NP]) {
    if ch == Channel::Flow {
        return flow_row(st.flow_lagged[i]);
    }
    let mut r = [0.0; NP];
    let (v, a) = (run.velocity_m_s[i], run.acceleration_m_s2[i]);
    let c = channel_states(st, ch, c);
    if let Some(values) = stored_row(run, (ch, i, c)) {
        return free_row(st, (ch, v, a), used, values);
    }
    let known = st.basis.zero.value(ch, v, a, c);
    let g = shaped_friction(st, ch, v, used);
    for (p, b) in &st.basis.unit {
        if used[p.index()] {
            r[p.index()] = match (p, g) {
                (Param::Friction, Some(g)) => g[0],
                (Param::Stribeck, Some(g)) => g[1],
                _ => b.value(ch, v, a, c) - known,
            };
        }
    }
    if let Some(off) = Param::offset_of(ch) {
        r[off.index()] = 1.0;
    }
    (known, r)
}

/// The predictions `known + row . theta` of channel `ch` of `run` at every sample, the rows of
/// [`row_of_block`]: the same products summed in the same order, where an unclamped sample's
/// stored row ([`super::free_rows`]) is read through a column map built once per channel
/// instead of assembling the row sample by sample (what most of a prediction costs).
pub(crate) fn predictions(
    run: &PreparedRun,
    st: &RunState,
    ch: Channel,
    theta: &[f64; NP],
) -> Vec<f64> {
    let n = run.data.time_s.len();
    // The columns of coefficients at 0 are left 0 (they add zeros to the prediction).
    let used: [bool; NP] = std::array::from_fn(|j| theta[j] != 0.0);
    let slow = |i: usize| {
        let (known, r) = row_of_block(run, st, (ch, i), &used);
        known + r.iter().zip(theta.iter()).map(|(a, b)| a * b).sum::<f64>()
    };
    if ch == Channel::Flow || run.free_rows.is_none() {
        return (0..n).map(slow).collect();
    }
    let map = FreeColumns::new(st, ch, theta, &used);
    (0..n)
        .map(|i| {
            // What `row_of_block` reads from the stored rows, read from them here.
            let shared = st.shares.get(i).is_some_and(Option::is_some);
            let c = channel_states(st, ch, st.clamped[i]);
            let Some(values) = stored_row(run, (ch, i, c)).filter(|_| !shared) else {
                return slow(i);
            };
            // The stored row, then 0, 1 and the friction columns at the trial's shape: each
            // coefficient's column is one of them ([`FreeColumns`]).
            let mut ext = [0.0; EXTENDED];
            ext[..values.len()].copy_from_slice(values);
            ext[ONE] = 1.0;
            if let Some(g) = shaped_friction(st, ch, run.velocity_m_s[i], &used) {
                ext[SHAPED] = g[0];
                ext[SHAPED + 1] = g[1];
            }
            // The terms of the coefficients at 0 are zeros: adding a zero to a nonzero partial
            // sum changes nothing, and a zero partial sum only in its sign, which a nonzero
            // term then overrides. So the used terms alone give the same number, but for the
            // sign of a zero result, which the whole sum settles.
            let used_terms = map.used.iter().map(|&(q, b)| ext[q] * b).sum::<f64>();
            let v = values[0] + used_terms;
            if v != 0.0 {
                return v;
            }
            values[0]
                + map
                    .src
                    .iter()
                    .zip(theta.iter())
                    .map(|(&q, b)| ext[q] * b)
                    .sum::<f64>()
        })
        .collect()
}

/// The positions in [`predictions`]' extended row of 0, 1 and the two shaped friction
/// columns, after the stored row, and its length.
const ZERO: usize = 1 + PUMP_PARAMS.len();
const ONE: usize = ZERO + 1;
const SHAPED: usize = ONE + 1;
const EXTENDED: usize = SHAPED + 2;

/// Where each coefficient's column of an unclamped row comes from ([`free_row`]'s rules), as a
/// position in [`predictions`]' extended row: per coefficient, in coefficient order.
struct FreeColumns {
    src: [usize; NP],
    /// (position, coefficient) of the coefficients not at 0, in coefficient order.
    used: Vec<(usize, f64)>,
}

impl FreeColumns {
    /// The map at coefficients `theta`, `used` saying which are not at 0.
    fn new(st: &RunState, ch: Channel, theta: &[f64; NP], used: &[bool; NP]) -> Self {
        let mut src = [ZERO; NP];
        let shaped = ch == Channel::Force && st.basis.shape != FrictionShape::default();
        for (q, (p, _)) in st.basis.unit.iter().enumerate() {
            if used[p.index()] {
                src[p.index()] = match (p, shaped) {
                    (Param::Friction, true) => SHAPED,
                    (Param::Stribeck, true) => SHAPED + 1,
                    _ => 1 + q,
                };
            }
        }
        if let Some(off) = Param::offset_of(ch) {
            src[off.index()] = ONE;
        }
        let used = (0..NP)
            .filter(|&j| used[j])
            .map(|j| (src[j], theta[j]))
            .collect();
        FreeColumns { src, used }
    }
}

/// The chamber states a channel's row is taken at, from the chambers' `c`: the inlet hose
/// sensor's law decides for the supply pressure ([`HoseLaw::supply_states`]).
#[inline]
fn channel_states(st: &RunState, ch: Channel, c: [bool; 2]) -> [bool; 2] {
    match ch {
        Channel::PSupply => st.hose.supply_states(c),
        _ => c,
    }
}

/// The stored row ([`super::free_rows`]) of channel `ch` at sample `i` when its states `c`
/// ([`channel_states`]) clamp nothing and the run keeps its rows.
#[inline]
fn stored_row(run: &PreparedRun, (ch, i, c): (Channel, usize, [bool; 2])) -> Option<&FreeRow> {
    (c == [false, false])
        .then(|| run.free_rows.as_deref().and_then(|f| f.at(ch, i)))
        .flatten()
}

/// [`row_of`] with no chamber clamped from the run's stored values ([`super::free_rows`]): the
/// same numbers (the friction columns at another shape than the stored rows' are evaluated,
/// [`shaped_friction`]).
#[inline]
fn free_row(
    st: &RunState,
    (ch, v, _): (Channel, f64, f64),
    used: &[bool; NP],
    values: &FreeRow,
) -> (f64, [f64; NP]) {
    let mut r = [0.0; NP];
    let known = values[0];
    let g = shaped_friction(st, ch, v, used);
    for ((p, _), &stored) in st.basis.unit.iter().zip(&values[1..]) {
        if used[p.index()] {
            r[p.index()] = match (p, g) {
                (Param::Friction, Some(g)) => g[0],
                (Param::Stribeck, Some(g)) => g[1],
                _ => stored,
            };
        }
    }
    if let Some(off) = Param::offset_of(ch) {
        r[off.index()] = 1.0;
    }
    (known, r)
}

/// The force channel's friction columns at a shape other than the default one (the stored
/// rows' shape): the pump's law per unit force ([`friction_columns`]), evaluated once, where
/// the unit pumps' rod force minus the zero pump's gives the same up to round-off (the
/// friction force depends on the velocity alone, not on the chamber states).
#[inline]
fn shaped_friction(st: &RunState, ch: Channel, v: f64, used: &[bool; NP]) -> Option<[f64; 2]> {
    // Not evaluated when neither friction column is used (a tanh and an exp per sample).
    let needed = used[Param::Friction.index()] || used[Param::Stribeck.index()];
    (ch == Channel::Force && needed && st.basis.shape != FrictionShape::default())
        .then(|| friction_columns(st.basis.shape, v))
}

/// Known part and row of the flow channel: the flow meter's gain times the lagged delivered
/// flow `lagged` [m^3/s].
#[inline]
pub fn flow_row(lagged: f64) -> (f64, [f64; NP]) {
    let mut r = [0.0; NP];
    r[Param::FlowGain.index()] = lagged;
    (0.0, r)
}

/// The force columns of the running and the Stribeck friction coefficients (F_c, F_s) at
/// velocity `v` with friction shape `shape`: the pump's friction law
/// ([`CoulombFriction::force_at`]) with a unit coefficient. They depend on the velocity alone,
/// not on the chamber states.
#[inline]
pub fn friction_columns(shape: FrictionShape, v: f64) -> [f64; 2] {
    let (sgn, peak) = (friction_sign(shape, v), friction_peak(shape, v));
    [sgn, peak * sgn]
}

/// The two factors of the pump's friction law per unit force at velocity `v`
/// ([`CoulombFriction::unit_factors`]): the (regularised) sign of the motion, which depends on
/// the regularisation velocity alone, and the Stribeck peak, which depends on the Stribeck
/// velocity alone (each evaluated without the other, so a search of one velocity can keep the
/// other's factor).
#[inline]
pub(crate) fn friction_sign(shape: FrictionShape, v: f64) -> f64 {
    unit_law(0.0, shape.regularisation_velocity_m_s)
        .unit_factors(Direction::of_velocity(v).sign(), v)
        .0
}

/// The Stribeck factor of [`friction_sign`]'s law.
#[inline]
pub(crate) fn friction_peak(shape: FrictionShape, v: f64) -> f64 {
    unit_law(shape.stribeck_velocity_m_s, 0.0)
        .unit_factors(Direction::of_velocity(v).sign(), v)
        .1
}

/// The friction law with unit forces at the Stribeck and regularisation velocities given.
#[inline]
fn unit_law(stribeck_velocity_m_s: f64, regularisation_velocity_m_s: f64) -> CoulombFriction {
    CoulombFriction {
        force_n: 1.0,
        stribeck_force_n: 1.0,
        stribeck_velocity_m_s,
        regularisation_velocity_m_s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lag with its decays kept per distinct step is the lag with exp(-h / tau) at every
    /// step, bit for bit: on a 100 Hz record's stamps (a few distinct steps, repeated) and on
    /// irregular steps (more distinct ones than are kept).
    #[test]
    fn lag_with_kept_decays_is_the_direct_lag_bit_for_bit() {
        let direct = |t: &[f64], q: &[f64], tau: f64| -> Vec<f64> {
            let mut y = vec![q[0]];
            for i in 1..q.len() {
                let h = t[i] - t[i - 1];
                let e = (-h / tau).exp();
                let slope = (q[i] - q[i - 1]) / h;
                let prev = y[i - 1];
                y.push(q[i] - slope * tau + (prev - q[i - 1] + slope * tau) * e);
            }
            y
        };
        let uniform: Vec<f64> = (0..3000).map(|i| i as f64 * 0.01).collect();
        let irregular: Vec<f64> = (0..3000)
            .scan(0.0, |t, i| {
                *t += 0.01 + 1e-4 * ((i * 37 % 41) as f64);
                Some(*t)
            })
            .collect();
        for t in [uniform, irregular] {
            let q: Vec<f64> = t.iter().map(|&t| (1.3 * t).sin().max(0.0) * 1e-3).collect();
            for tau in [0.05, 0.4, 3.0] {
                let bits = |v: Vec<f64>| v.into_iter().map(f64::to_bits).collect::<Vec<_>>();
                assert_eq!(
                    bits(first_order_lag(&t, &q, tau)),
                    bits(direct(&t, &q, tau))
                );
            }
        }
    }
    use crate::pump::prescribed::{evaluate, sinusoid};

    /// A 0.24 m, 3 s run with no measured channels at the instants of `k`, each standing for
    /// `rows_per_sample` rows.
    fn sinusoid_run(k: &[Kinematics], heads: Heads, rows_per_sample: usize) -> RunData {
        RunData {
            name: "t".into(),
            csv: "t.csv".into(),
            period_s: 3.0,
            stroke_m: 0.24,
            heads,
            time_s: k.iter().map(|k| k.time_s).collect(),
            position_m: k.iter().map(|k| k.position_m).collect(),
            velocity_m_s: k.iter().map(|k| k.velocity_m_s).collect(),
            channels: Default::default(),
            rows: k.len() * rows_per_sample,
            rows_per_sample,
        }
    }

    /// The NRC prototype in fresh water at 17 C, at the lab's heads (0.3 m in, 4.04 m out).
    fn nrc_lab() -> (PumpParams, FluidParams, Heads) {
        let heads = Heads {
            inlet_head_m: 0.3,
            outlet_head_m: 4.04,
        };
        (
            PumpParams::nrc_prototype(),
            FluidParams::fresh_water(17.0),
            heads,
        )
    }

    /// The coefficients of one effect combination: the NRC baseline, plus fluid inertia
    /// (bit 0), Coulomb friction (bit 1), valve cracking (bit 2) and a Stribeck peak (bit 3).
    fn theta_for_mask(mask: u32) -> [f64; NP] {
        let mut theta = [0.0; NP];
        theta[Param::Damping.index()] = 1600.0;
        theta[Param::InvC2.index()] = 1.0 / 0.4136f64.powi(2);
        theta[Param::FlowGain.index()] = 1.0;
        if mask & 1 != 0 {
            theta[Param::InletLength.index()] = 3.0;
            theta[Param::OutletLength.index()] = 5.0;
        }
        if mask & 2 != 0 {
            theta[Param::Friction.index()] = 30.0;
        }
        if mask & 4 != 0 {
            theta[Param::Cracking.index()] = 7000.0;
        }
        if mask & 8 != 0 {
            theta[Param::Stribeck.index()] = 25.0;
        }
        theta
    }

    /// The calibrator's prediction (known + row . theta) equals the pump's prescribed-motion
    /// output for every combination of the pump effects (fluid inertia, friction, cracking,
    /// vaporous and gaseous cavitation), channel by channel.
    #[test]
    fn rows_reproduce_the_pump_model_for_every_effect_combination() {
        let (base, fluid, heads) = nrc_lab();
        let dt = 1e-3;
        let t: Vec<f64> = (0..3000).map(|i| i as f64 * dt).collect();
        let k: Vec<Kinematics> = t.iter().map(|&t| sinusoid(0.24, 3.0, 0.0, t)).collect();
        let mut run = prepare(sinusoid_run(&k, heads, 1), &fluid);
        run.velocity_m_s = k.iter().map(|k| k.velocity_m_s).collect();
        run.acceleration_m_s2 = k.iter().map(|k| k.acceleration_m_s2).collect();
        run.fine_motion = k.clone();
        run.fine_at_sample = (0..k.len()).collect();
        run.sample_motion = k.clone();
        let cavitations = [
            None,
            Some(Cavitation::vaporous(60_000.0)),
            Some(Cavitation::gaseous(60_000.0)),
        ];
        let mut clamped_seen = [false; 3];
        let shapes = [
            FrictionShape::default(),
            FrictionShape {
                stribeck_velocity_m_s: 0.04,
                regularisation_velocity_m_s: 0.01,
            },
        ];
        for mask in 0..16u32 {
            for (ci, cav) in cavitations.iter().enumerate() {
                let theta = theta_for_mask(mask);
                // Stribeck peak with a regularised sign (the pump's full seal-friction law).
                let shape = shapes[(mask >> 3) as usize];
                let pump = pump_for(&base, &fluid, heads, &theta, (*cav, shape));
                let samples = evaluate(&pump, &k);
                let st = run_state(&run, &base, &fluid, &theta, (*cav, shape), None);
                let dot =
                    |r: &[f64; NP]| r.iter().zip(theta.iter()).map(|(a, b)| a * b).sum::<f64>();
                for (i, s) in samples.iter().enumerate() {
                    clamped_seen[ci] |= s.clamped.iter().any(|&c| c);
                    assert_eq!(st.clamped[i], s.clamped, "sample {i}");
                    let regime = pump.regime(Direction::of_velocity(s.velocity_m_s), s.clamped);
                    let [ps, pm] = pump.hose_pressures_pa(&regime, s.acceleration_m_s2);
                    for (ch, want) in [
                        (Channel::Force, s.force_n),
                        (Channel::P1, s.p1_pa),
                        (Channel::P2, s.p2_pa),
                        (Channel::PSupply, ps),
                        (Channel::PMainOut, pm),
                        (Channel::Flow, s.flow_m3_s),
                    ] {
                        let (kn, r) = row(&run, &st, ch, i);
                        if ch == Channel::Force {
                            // The friction columns the shape trials use are the rows' own.
                            let g = friction_columns(shape, s.velocity_m_s);
                            let cols = [r[Param::Friction.index()], r[Param::Stribeck.index()]];
                            assert!(
                                (0..2).all(|c| (cols[c] - g[c]).abs() <= 1e-12),
                                "friction columns at sample {i}: {cols:?} vs {g:?}"
                            );
                        }
                        let got = kn + dot(&r);
                        assert!(
                            (got - want).abs() <= 1e-9 * (1.0 + want.abs()),
                            "{ch:?} at sample {i} (mask {mask}, cavitation {cav:?}): {got} vs {want}"
                        );
                    }
                }
            }
        }
        assert!(
            clamped_seen[1] && clamped_seen[2],
            "cavitation never clamped a chamber"
        );
    }

    /// A release trial's chamber states integrated only where they can clamp
    /// ([`ClampBlocks`]) are the states integrated on the whole motion bit for bit: vaporous,
    /// gaseous and a partly persistent void, release pressures from one that clamps nothing to
    /// 0.95 atm, states, delivered and lagged flows and the ambiguous samples.
    #[test]
    fn skipped_release_trials_give_the_full_states_bit_for_bit() {
        let (base, fluid, heads) = nrc_lab();
        // Four cycles on a 1 ms grid, a sample every 8th instant (the sub-steps between).
        let k: Vec<Kinematics> = (0..12000)
            .map(|i| sinusoid(0.24, 3.0, 0.0, i as f64 * 1e-3))
            .collect();
        let at: Vec<usize> = (0..k.len()).step_by(8).collect();
        let centre: Vec<Kinematics> = at.iter().map(|&i| k[i]).collect();
        let mut run = prepare(sinusoid_run(&centre, heads, 1), &fluid);
        run.velocity_m_s = centre.iter().map(|k| k.velocity_m_s).collect();
        run.acceleration_m_s2 = centre.iter().map(|k| k.acceleration_m_s2).collect();
        run.fine_motion = k;
        run.fine_at_sample = at;
        run.sample_motion = centre;
        let theta = theta_for_mask(1 | 2);
        let shape = FrictionShape::default();
        let bits = |st: &RunState| {
            let f = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            (
                st.clamped.clone(),
                st.ambiguous.clone(),
                f(&st.flow_true),
                f(&st.flow_lagged),
            )
        };
        let mut partly = 0;
        for vp in [1.0, 0.0, 0.5] {
            let blocks = clamp_blocks_for(&run, (&base, &fluid), &theta, shape, vp).unwrap();
            for p in (0..=24).map(|j| 2_000.0 + 4_000.0 * j as f64) {
                let cav = Some(Cavitation {
                    release_pressure_pa: p,
                    void_persistence: vp,
                });
                let tau = Some(0.05);
                let want = run_state(&run, &base, &fluid, &theta, (cav, shape), tau);
                let with = (&base, &fluid);
                let got = run_state_with(&run, with, &theta, (cav, shape), tau, Some(&blocks));
                assert_eq!(bits(&got), bits(&want), "persistence {vp} at {p} Pa");
                let n = want.clamped.iter().filter(|c| c[0] || c[1]).count();
                partly += usize::from(n > 0 && n < want.clamped.len() / 2);
            }
        }
        assert!(
            partly >= 10,
            "too few trials clamp part of the run: {partly}"
        );
    }

    /// On a run fitted on block means with persistent voids, the rows predict each block's
    /// mean of the pump's own output over the block's instants (the voids integrated on a
    /// 1 ms grid, blocks of 11 instants): a void collapsing inside a block gives that block
    /// the share-weighted states, which the centre's state alone misses by a step.
    #[test]
    fn block_rows_predict_block_means_of_the_pump_model() {
        let (base, fluid, heads) = nrc_lab();
        let k: Vec<Kinematics> = (0..12000)
            .map(|i| sinusoid(0.24, 3.0, 0.0, i as f64 * 1e-3))
            .collect();
        // Blocks of 11 instants, symmetric about their sample.
        let at: Vec<usize> = (0..k.len()).step_by(11).collect();
        let centre: Vec<Kinematics> = at.iter().map(|&i| k[i]).collect();
        let mut run = prepare(sinusoid_run(&centre, heads, 11), &fluid);
        run.velocity_m_s = centre.iter().map(|k| k.velocity_m_s).collect();
        run.acceleration_m_s2 = centre.iter().map(|k| k.acceleration_m_s2).collect();
        run.fine_motion = k.clone();
        run.fine_at_sample = at.clone();
        run.sample_motion = centre;
        let mut theta = [0.0; NP];
        theta[Param::Damping.index()] = 1600.0;
        theta[Param::InvC2.index()] = 1.0 / 0.4136f64.powi(2);
        theta[Param::FlowGain.index()] = 1.0;
        let cav = Some(Cavitation::vaporous(70_000.0));
        let pump = pump_for(
            &base,
            &fluid,
            heads,
            &theta,
            (cav, FrictionShape::default()),
        );
        let truth = evaluate(&pump, &k);
        let st = run_state(
            &run,
            &base,
            &fluid,
            &theta,
            (cav, FrictionShape::default()),
            None,
        );
        let dot = |r: &[f64; NP]| r.iter().zip(theta.iter()).map(|(a, b)| a * b).sum::<f64>();
        let (mut mixed, mut worst, mut worst_centre) = (0, 0.0_f64, 0.0_f64);
        for (i, &c) in at.iter().enumerate() {
            // The block of sample i: the instants nearer to it than to its neighbours.
            let lo = if i == 0 {
                0
            } else {
                (at[i - 1] + c).div_ceil(2)
            };
            let hi = at.get(i + 1).map_or(k.len(), |&n| (c + n).div_ceil(2));
            let block = &truth[lo..hi];
            let mean = |f: &dyn Fn(&crate::series::Sample) -> f64| {
                block.iter().map(f).sum::<f64>() / block.len() as f64
            };
            let (kn, r) = row(&run, &st, Channel::Flow, i);
            assert!(
                (kn + dot(&r) - mean(&|s| s.flow_m3_s)).abs() < 1e-12,
                "flow, block {i}"
            );
            if run.near_reversal[i] || i == 0 || i + 1 == at.len() {
                continue;
            }
            mixed += usize::from(st.shares[i].is_some());
            let (kn, r) = row(&run, &st, Channel::Force, i);
            worst = worst.max((kn + dot(&r) - mean(&|s| s.force_n)).abs());
            let (kn, r) = row_at(&run, &st, Channel::Force, i, st.clamped[i]);
            worst_centre = worst_centre.max((kn + dot(&r) - mean(&|s| s.force_n)).abs());
        }
        assert!(mixed >= 4, "only {mixed} blocks saw a state change");
        assert!(
            worst < 0.5,
            "block rows miss the block mean force by {worst} N"
        );
        assert!(
            worst_centre > 10.0 * worst,
            "{worst_centre} N with the centre's state"
        );
    }
}

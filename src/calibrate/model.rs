//! The calibration model: every measured channel as a known part plus a linear combination of
//! the coefficients, `y = known + row . theta`, given the chamber roles of each sample.
//!
//! With the chamber laws of [`crate::pump`] (k = 1 upper, 2 lower; sigma_1 = -1, sigma_2 = +1;
//! s = sign(x'); kq = rho / (2 A_o^2); kh = rho / A_h; u = 1 / C_orifice^2):
//! - discharging chamber: p_k = p_out + p_crack + u kq A_k^2 v^2 + L_out kh s A_k a
//! - filling chamber:     p_k = p_in  - p_crack - u kq A_k^2 v^2 - L_in  kh s A_k a
//! - clamped chamber (cavitation): p_k = p_release - p_atm
//! - rod force: F = m_p (g + a) + c v + F_c s - sum sigma_k A_k p_k + F_offset
//! - supply hose: p_in - L_in kh s A_suction a; outlet hose: p_out + L_out kh s A_discharge a
//! - flow meter: gain * lag_tau(q), q the delivered flow
//!
//! so the model is linear in (c, u, L_in, L_out, F_c, p_crack, offsets, gain); the cavitation
//! release pressure and the flow-meter time constant are inner nonlinear parameters.

use super::campaign::{Channel, RunData};
use super::kinematics::{fit_motion, MotionFit};
use crate::pump::prescribed::{evaluate, Kinematics};
use crate::pump::{ChamberRole, Direction, Effects, FluidParams, Heads, Pump, PumpParams};

/// Number of linear parameters.
pub const NP: usize = 12;
/// Number of channels.
pub const NCH: usize = 6;

/// The linear parameters, by index.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Param {
    Damping = 0,
    InvC2 = 1,
    InletLength = 2,
    OutletLength = 3,
    Friction = 4,
    Cracking = 5,
    ForceOffset = 6,
    P1Offset = 7,
    P2Offset = 8,
    PSupplyOffset = 9,
    PMainOutOffset = 10,
    FlowGain = 11,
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
    for i in 0..n {
        num += run.velocity_m_s[i] * v[i];
        den += v[i] * v[i];
    }
    let rho_g = fluid.density_kg_m3 * fluid.gravity_m_s2;
    PreparedRun {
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

/// Constants of the pump geometry used by the rows.
#[derive(Debug, Clone, Copy)]
pub struct Geometry {
    pub areas: [f64; 2],
    pub kq: f64,
    pub kh: f64,
    pub mass: f64,
    pub g: f64,
    pub p_atm: f64,
}

impl Geometry {
    pub fn new(p: &PumpParams, f: &FluidParams) -> Self {
        let ao = p.orifice_area_m2();
        Geometry {
            areas: [p.area_upper_m2(), p.area_lower_m2()],
            kq: f.density_kg_m3 / (2.0 * ao * ao),
            kh: f.density_kg_m3 / p.hose_area_m2(),
            mass: p.piston_mass_kg,
            g: f.gravity_m_s2,
            p_atm: f.atmospheric_pressure_pa,
        }
    }
}

const SIGMA: [f64; 2] = [-1.0, 1.0];

/// Per-run state that depends on the nonlinear parameters: chamber roles, delivered flow and
/// its lagged reading.
#[derive(Debug, Clone)]
pub struct RunState {
    pub roles: Vec<[ChamberRole; 2]>,
    /// Next to a cavitation clamp starting or ending (the chamber's role differs from a
    /// neighbouring sample's): the collapse instant moves by a sample with the smallest change
    /// of the void, so the state there is not determined (the fit picks the neighbours' state
    /// that fits best, see `fit::resolve_ambiguous`).
    pub ambiguous: Vec<bool>,
    pub flow_true: Vec<f64>,
    pub flow_lagged: Vec<f64>,
}

/// First-order lag y' = (q - y) / tau, exact for a piecewise-linear input; y(t0) = q(t0).
pub fn first_order_lag(time_s: &[f64], q: &[f64], tau_s: f64) -> Vec<f64> {
    if tau_s <= 0.0 || q.is_empty() {
        return q.to_vec();
    }
    let mut y = Vec::with_capacity(q.len());
    y.push(q[0]);
    for i in 1..q.len() {
        let h = time_s[i] - time_s[i - 1];
        let e = (-h / tau_s).exp();
        // Exact response to a ramp from q[i-1] to q[i] over h.
        let slope = (q[i] - q[i - 1]) / h;
        let prev = y[i - 1];
        let yi = q[i] - slope * tau_s + (prev - q[i - 1] + slope * tau_s) * e;
        y.push(yi);
    }
    y
}

/// Build a pump for a run with linear parameters `theta` and the effects implied by them.
pub fn pump_for(
    base: &PumpParams,
    fluid: &FluidParams,
    heads: Heads,
    theta: &[f64; NP],
    release_abs_pa: Option<f64>,
) -> Pump {
    let mut p = base.clone();
    p.viscous_damping_n_s_m = theta[Param::Damping.index()];
    p.orifice_coefficient = 1.0 / theta[Param::InvC2.index()].max(1e-12).sqrt();
    let mut e = Effects::default();
    let (li, lo) = (
        theta[Param::InletLength.index()],
        theta[Param::OutletLength.index()],
    );
    if li != 0.0 || lo != 0.0 {
        e.fluid_inertia = Some(crate::pump::FluidInertia {
            inlet_hose_length_m: li,
            outlet_hose_length_m: lo,
        });
    }
    if theta[Param::Friction.index()] != 0.0 {
        e.coulomb_friction = Some(crate::pump::CoulombFriction {
            force_n: theta[Param::Friction.index()],
        });
    }
    if theta[Param::Cracking.index()] != 0.0 {
        e.valve_cracking = Some(crate::pump::ValveCracking {
            cracking_pressure_pa: theta[Param::Cracking.index()],
        });
    }
    if let Some(pr) = release_abs_pa {
        e.cavitation = Some(crate::pump::Cavitation {
            release_pressure_pa: pr,
        });
    }
    Pump::new(p, fluid.clone(), heads, e)
}

/// Chamber roles and flows of a run for the given parameters.
pub fn run_state(
    run: &PreparedRun,
    base: &PumpParams,
    fluid: &FluidParams,
    theta: &[f64; NP],
    release_abs_pa: Option<f64>,
    tau_s: Option<f64>,
) -> RunState {
    let n = run.data.time_s.len();
    let mut roles = Vec::with_capacity(n);
    let mut flow = Vec::with_capacity(n);
    if release_abs_pa.is_some() {
        let pump = pump_for(base, fluid, run.data.heads, theta, release_abs_pa);
        // The voids are integrated explicitly between the evaluation points, so the collapse
        // instants (force and flow steps) are only as accurate as that grid: evaluate on
        // sub-steps of at most CAVITATION_STEP_S (at most CAVITATION_SUBSTEPS per sample
        // interval) from the fitted motion and keep the states at the samples. (At the sample rate alone the collapse moves by up to a
        // sample, which leaves a structured residual at high release pressures.)
        let sample_at = |i: usize| Kinematics {
            time_s: run.data.time_s[i],
            position_m: run.position_fit_m[i],
            velocity_m_s: run.velocity_m_s[i],
            acceleration_m_s2: run.acceleration_m_s2[i],
        };
        let dt = (run.data.time_s[n - 1] - run.data.time_s[0]) / (n - 1).max(1) as f64;
        let sub = ((dt / CAVITATION_STEP_S).ceil() as usize).clamp(1, CAVITATION_SUBSTEPS);
        let mut motion: Vec<Kinematics> = Vec::with_capacity(n * sub);
        let mut at_sample = Vec::with_capacity(n);
        for i in 0..n {
            if i > 0 {
                let (ta, tb) = (run.data.time_s[i - 1], run.data.time_s[i]);
                for j in 1..sub {
                    let t = ta + (tb - ta) * j as f64 / sub as f64;
                    let (x, v, a) = run.motion.eval(t);
                    motion.push(Kinematics {
                        time_s: t,
                        position_m: x,
                        velocity_m_s: v,
                        acceleration_m_s2: a,
                    });
                }
            }
            at_sample.push(motion.len());
            motion.push(sample_at(i));
        }
        let fine = evaluate(&pump, &motion);
        for s in at_sample.iter().map(|&k| &fine[k]) {
            let dir = Direction::of_velocity(s.velocity_m_s);
            let free = pump.regime_free(dir);
            let mut r = [free.chambers[0].role, free.chambers[1].role];
            for k in 0..2 {
                if s.clamped[k] {
                    r[k] = ChamberRole::Clamped;
                }
            }
            roles.push(r);
            flow.push(s.flow_m3_s);
        }
    } else {
        let areas = [base.area_upper_m2(), base.area_lower_m2()];
        for &v in &run.velocity_m_s {
            let r = if v >= 0.0 {
                [ChamberRole::Discharge, ChamberRole::Suction]
            } else {
                [ChamberRole::Suction, ChamberRole::Discharge]
            };
            roles.push(r);
            flow.push(if v >= 0.0 {
                areas[0] * v
            } else {
                -areas[1] * v
            });
        }
    }
    let lagged = first_order_lag(&run.data.time_s, &flow, tau_s.unwrap_or(0.0));
    let clamped = |r: &[ChamberRole; 2], k: usize| r[k] == ChamberRole::Clamped;
    let ambiguous = (0..n)
        .map(|i| {
            (0..2).any(|k| {
                let c = clamped(&roles[i], k);
                (i > 0 && clamped(&roles[i - 1], k) != c)
                    || (i + 1 < n && clamped(&roles[i + 1], k) != c)
            })
        })
        .collect();
    RunState {
        roles,
        ambiguous,
        flow_true: flow,
        flow_lagged: lagged,
    }
}

/// Known part and row of channel `ch` at sample `i` (all parameters as columns).
pub fn row(
    geo: &Geometry,
    run: &PreparedRun,
    st: &RunState,
    release_abs_pa: Option<f64>,
    ch: Channel,
    i: usize,
) -> (f64, [f64; NP]) {
    let v = run.velocity_m_s[i];
    let a = run.acceleration_m_s2[i];
    let s = if v >= 0.0 { 1.0 } else { -1.0 };
    let roles = st.roles[i];
    let rel_g = release_abs_pa.map_or(0.0, |p| p - geo.p_atm);
    let mut r = [0.0; NP];
    // Chamber pressure laws.
    let chamber = |k: usize| -> (f64, [f64; NP]) {
        let ak = geo.areas[k];
        let mut c = [0.0; NP];
        let known = match roles[k] {
            ChamberRole::Discharge => {
                c[Param::Cracking.index()] = 1.0;
                c[Param::InvC2.index()] = geo.kq * ak * ak * v * v;
                c[Param::OutletLength.index()] = geo.kh * s * ak * a;
                run.p_out_pa
            }
            ChamberRole::Suction => {
                c[Param::Cracking.index()] = -1.0;
                c[Param::InvC2.index()] = -geo.kq * ak * ak * v * v;
                c[Param::InletLength.index()] = -geo.kh * s * ak * a;
                run.p_in_pa
            }
            ChamberRole::Clamped => rel_g,
        };
        (known, c)
    };
    let known = match ch {
        Channel::Force => {
            let mut known = geo.mass * (geo.g + a);
            r[Param::Damping.index()] = v;
            r[Param::Friction.index()] = s;
            r[Param::ForceOffset.index()] = 1.0;
            for k in 0..2 {
                let (kn, c) = chamber(k);
                known -= SIGMA[k] * geo.areas[k] * kn;
                for j in 0..NP {
                    r[j] -= SIGMA[k] * geo.areas[k] * c[j];
                }
            }
            known
        }
        Channel::P1 | Channel::P2 => {
            let k = if ch == Channel::P1 { 0 } else { 1 };
            let (kn, c) = chamber(k);
            r = c;
            r[Param::offset_of(ch).unwrap().index()] = 1.0;
            kn
        }
        Channel::PSupply => {
            let k = if s > 0.0 { 1 } else { 0 };
            if roles[k] == ChamberRole::Suction {
                r[Param::InletLength.index()] = -geo.kh * s * geo.areas[k] * a;
            }
            r[Param::PSupplyOffset.index()] = 1.0;
            run.p_in_pa
        }
        Channel::PMainOut => {
            let k = if s > 0.0 { 0 } else { 1 };
            if roles[k] == ChamberRole::Discharge {
                r[Param::OutletLength.index()] = geo.kh * s * geo.areas[k] * a;
            }
            r[Param::PMainOutOffset.index()] = 1.0;
            run.p_out_pa
        }
        Channel::Flow => {
            r[Param::FlowGain.index()] = st.flow_lagged[i];
            0.0
        }
    };
    (known, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pump::prescribed::sinusoid;

    #[test]
    fn rows_reproduce_the_pump_model() {
        let base = PumpParams::nrc_prototype();
        let fluid = FluidParams::fresh_water(17.0);
        let heads = Heads {
            inlet_head_m: 0.3,
            outlet_head_m: 4.04,
        };
        let mut theta = [0.0; NP];
        theta[Param::Damping.index()] = 1600.0;
        theta[Param::InvC2.index()] = 1.0 / 0.4136f64.powi(2);
        theta[Param::InletLength.index()] = 3.0;
        theta[Param::OutletLength.index()] = 5.0;
        theta[Param::Friction.index()] = 30.0;
        theta[Param::Cracking.index()] = 7000.0;
        theta[Param::FlowGain.index()] = 1.0;
        let pump = pump_for(&base, &fluid, heads, &theta, None);
        let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.01).collect();
        let k: Vec<Kinematics> = t.iter().map(|&t| sinusoid(0.24, 4.0, 0.0, t)).collect();
        let samples = evaluate(&pump, &k);
        let data = RunData {
            name: "t".into(),
            csv: "t.csv".into(),
            period_s: 4.0,
            stroke_m: 0.24,
            heads,
            time_s: t.clone(),
            position_m: k.iter().map(|k| k.position_m).collect(),
            velocity_m_s: k.iter().map(|k| k.velocity_m_s).collect(),
            channels: Default::default(),
        };
        let mut run = prepare(data, &fluid);
        run.velocity_m_s = k.iter().map(|k| k.velocity_m_s).collect();
        run.acceleration_m_s2 = k.iter().map(|k| k.acceleration_m_s2).collect();
        let geo = Geometry::new(&base, &fluid);
        let st = run_state(&run, &base, &fluid, &theta, None, None);
        for i in 0..t.len() {
            let dot = |r: &[f64; NP]| r.iter().zip(theta.iter()).map(|(a, b)| a * b).sum::<f64>();
            let (kf, rf) = row(&geo, &run, &st, None, Channel::Force, i);
            assert!(
                (kf + dot(&rf) - samples[i].force_n).abs()
                    < 1e-6 * (1.0 + samples[i].force_n.abs())
            );
            let (k1, r1) = row(&geo, &run, &st, None, Channel::P1, i);
            assert!(
                (k1 + dot(&r1) - samples[i].p1_pa).abs() < 1e-6 * (1.0 + samples[i].p1_pa.abs())
            );
            let (k2, r2) = row(&geo, &run, &st, None, Channel::P2, i);
            assert!(
                (k2 + dot(&r2) - samples[i].p2_pa).abs() < 1e-6 * (1.0 + samples[i].p2_pa.abs())
            );
            let (kq, rq) = row(&geo, &run, &st, None, Channel::Flow, i);
            assert!((kq + dot(&rq) - samples[i].flow_m3_s).abs() < 1e-12);
        }
    }
}

//! The laboratory drive: prescribed piston motion -> rod force, chamber pressures and flow
//! (report A.16-A.17, with the effects of [`crate::pump::effects`]).

use super::{Direction, Pump};
use crate::series::Sample;

/// Prescribed kinematics at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub time_s: f64,
    pub position_m: f64,
    pub velocity_m_s: f64,
    pub acceleration_m_s2: f64,
}

/// The commanded sinusoid of the report (A.16): x = x0 + a0 sin(w t), with a0 = stroke/2.
pub fn sinusoid(stroke_m: f64, period_s: f64, offset_m: f64, time_s: f64) -> Kinematics {
    let a0 = 0.5 * stroke_m;
    let w = 2.0 * std::f64::consts::PI / period_s;
    let (s, c) = (w * time_s).sin_cos();
    Kinematics {
        time_s,
        position_m: offset_m + a0 * s,
        velocity_m_s: a0 * w * c,
        acceleration_m_s2: -a0 * w * w * s,
    }
}

/// Kinematics of a sampled position series by second-order finite differences on the
/// (possibly non-uniform) grid; one-sided at the ends. Suitable for smooth commanded motion;
/// noisy measured data is smoothed by the calibrator first.
pub(crate) fn kinematics_from_positions(time_s: &[f64], position_m: &[f64]) -> Vec<Kinematics> {
    let n = time_s.len();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let (v, a) = if n < 3 {
            let v = if n == 2 {
                (position_m[1] - position_m[0]) / (time_s[1] - time_s[0])
            } else {
                0.0
            };
            (v, 0.0)
        } else {
            let j = i.clamp(1, n - 2);
            let (t0, t1, t2) = (time_s[j - 1], time_s[j], time_s[j + 1]);
            let (x0, x1, x2) = (position_m[j - 1], position_m[j], position_m[j + 1]);
            let (h0, h1) = (t1 - t0, t2 - t1);
            // Derivatives of the interpolating parabola through the three points, at t_i.
            let d01 = (x1 - x0) / h0;
            let d12 = (x2 - x1) / h1;
            let a = 2.0 * (d12 - d01) / (h0 + h1);
            let v_mid = d01 + 0.5 * a * h0; // slope at t1
            let v = v_mid + a * (time_s[i] - t1);
            (v, a)
        };
        out.push(Kinematics {
            time_s: time_s[i],
            position_m: position_m[i],
            velocity_m_s: v,
            acceleration_m_s2: a,
        });
    }
    out
}

/// Chamber state of the pump at one instant of a prescribed motion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChamberState {
    /// Chambers [1, 2] clamped at the release pressure (cavitating, or collapsing a void).
    pub clamped: [bool; 2],
    /// Delivered flow [m^3/s].
    pub delivered_m3_s: f64,
    /// Leak past a clearance-sealed piston [m^3/s] (0 for a sealed one).
    pub leak_m3_s: f64,
}

/// The chamber states along prescribed kinematics: the law of the voids (see
/// [`crate::pump::Cavitation`]). Without cavitation nothing is clamped and the discharging
/// chamber delivers A |x'|. With it the voids are integrated between the samples: a clamped
/// filling chamber grows a void (`void_persistence` of the volume the inlet cannot pass), which
/// the next discharge stroke collapses before delivering.
pub(crate) fn chamber_states(pump: &Pump, motion: &[Kinematics]) -> Vec<ChamberState> {
    let mut out = Vec::with_capacity(motion.len());
    for_each_state(pump, motion, |_, s| out.push(s));
    out
}

/// [`chamber_states`] kept only at the instants `at` (increasing indices into `motion`): the
/// voids are integrated on every instant of `motion` (e.g. sub-steps between the samples), the
/// states are returned at `at` only.
pub(crate) fn chamber_states_at(
    pump: &Pump,
    motion: &[Kinematics],
    at: &[usize],
) -> Vec<ChamberState> {
    let mut out = Vec::with_capacity(at.len());
    let mut next = at.iter().peekable();
    for_each_state(pump, motion, |k, s| {
        if next.next_if(|&&i| i == k).is_some() {
            out.push(s);
        }
    });
    out
}

/// The chamber states over the blocks around the instants `at` (increasing indices into
/// `motion`): what a sensor that averages over each block sees. Every instant of `motion`
/// belongs to the block of its nearest instant of `at` (a tie to the later one).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BlockState {
    /// The state at the block's own instant.
    pub centre: ChamberState,
    /// The share of the block's instants in each clamp state, by
    /// [`BlockState::clamp_index`]; `None` when every instant is in the centre's state.
    pub shares: Option<[f64; 4]>,
    /// The delivered flow averaged over the block [m^3/s].
    pub mean_delivered_m3_s: f64,
}

impl BlockState {
    /// The clamp states in the order of [`BlockState::shares`].
    pub(crate) const CLAMPS: [[bool; 2]; 4] =
        [[false, false], [false, true], [true, false], [true, true]];

    /// The index of `clamped` in [`BlockState::CLAMPS`].
    pub(crate) fn clamp_index(clamped: [bool; 2]) -> usize {
        usize::from(clamped[0]) * 2 + usize::from(clamped[1])
    }
}

/// [`chamber_states_at`] as block means (see [`BlockState`]): the voids integrated on every
/// instant of `motion`, each block's clamp shares and mean delivered flow kept.
pub(crate) fn chamber_block_states(
    pump: &Pump,
    motion: &[Kinematics],
    at: &[usize],
) -> Vec<BlockState> {
    let mut out = Vec::with_capacity(at.len());
    if at.is_empty() {
        return out;
    }
    // The first instant of the next block: the midpoint to the next sample, rounded up.
    let end_of = |i: usize| {
        at.get(i + 1)
            .map_or(usize::MAX, |&b| (at[i] + b).div_ceil(2))
    };
    let (mut i, mut end) = (0, end_of(0));
    let mut counts = [0usize; 4];
    let (mut delivered, mut centre) = (0.0, None);
    let mut finish =
        |counts: &mut [usize; 4], delivered: &mut f64, centre: Option<ChamberState>| {
            let n: usize = counts.iter().sum();
            let centre = centre.unwrap_or(ChamberState {
                clamped: [false, false],
                delivered_m3_s: 0.0,
                leak_m3_s: 0.0,
            });
            let mixed = counts[BlockState::clamp_index(centre.clamped)] < n;
            out.push(BlockState {
                centre,
                shares: mixed.then(|| counts.map(|c| c as f64 / n as f64)),
                mean_delivered_m3_s: *delivered / n.max(1) as f64,
            });
            *counts = [0; 4];
            *delivered = 0.0;
        };
    for_each_state(pump, motion, |k, s| {
        if i >= at.len() {
            return;
        }
        if k >= end {
            finish(&mut counts, &mut delivered, centre.take());
            i += 1;
            end = end_of(i);
        }
        counts[BlockState::clamp_index(s.clamped)] += 1;
        delivered += s.delivered_m3_s;
        if k == at[i] {
            centre = Some(s);
        }
    });
    if i < at.len() {
        finish(&mut counts, &mut delivered, centre.take());
    }
    out
}

/// The lowest absolute pressure of the filling chamber along `motion` with no chamber clamped
/// [Pa]: a release pressure at or below it clamps nothing ([`chamber_states`] is then the same
/// as without cavitation).
pub(crate) fn lowest_filling_pressure_pa(pump: &Pump, motion: &[Kinematics]) -> f64 {
    motion.iter().fold(f64::INFINITY, |low, m| {
        let (v, a) = (m.velocity_m_s, m.acceleration_m_s2);
        let dir = Direction::of_velocity(v);
        let law = &pump.regime_free(dir).chambers[Pump::discharge_chamber(dir) ^ 1];
        low.min(pump.absolute_pressure_pa(law, v, a))
    })
}

/// The law of the voids: calls `f(k, state)` for every instant k of `motion` in order.
fn for_each_state(pump: &Pump, motion: &[Kinematics], mut f: impl FnMut(usize, ChamberState)) {
    let Some(cavitation) = pump.effects.cavitation else {
        for (k, m) in motion.iter().enumerate() {
            let v = m.velocity_m_s;
            let dir = Direction::of_velocity(v);
            let (delivered_m3_s, leak_m3_s) = match pump.leak_flow(dir, v) {
                Some(flow) => (flow.outlet_m3_s, flow.leak_m3_s),
                None => (pump.discharge_area_m2(dir) * v.abs(), 0.0),
            };
            let clamped = [false, false];
            f(
                k,
                ChamberState {
                    clamped,
                    delivered_m3_s,
                    leak_m3_s,
                },
            );
        }
        return;
    };
    let areas = pump.areas_m2();
    let q_max = pump.clamped_inflow_m3_s();
    let mut void_m3 = [0.0_f64; 2];
    let mut t_prev = motion.first().map_or(0.0, |k| k.time_s);
    for (k, m) in motion.iter().enumerate() {
        let dt = (m.time_s - t_prev).max(0.0);
        t_prev = m.time_s;
        let (v, a) = (m.velocity_m_s, m.acceleration_m_s2);
        let dir = Direction::of_velocity(v);
        let free = pump.regime_free(dir);
        let mut delivered = pump.discharge_area_m2(dir) * v.abs();
        let clamped = Pump::clamp_law(pump.cavitating(free, v, a), void_m3);
        let swept = [areas[0] * v.abs() * dt, areas[1] * v.abs() * dt];
        let collapsed =
            pump.sweep_voids(&cavitation, dir, clamped, swept, q_max * dt, &mut void_m3);
        for (c, swept) in collapsed.into_iter().zip(swept) {
            if let Some(c) = c {
                delivered = if dt > 0.0 { (swept - c) / dt } else { 0.0 };
            }
        }
        f(
            k,
            ChamberState {
                clamped,
                delivered_m3_s: delivered,
                leak_m3_s: 0.0,
            },
        );
    }
}

/// Evaluate the pump along prescribed kinematics: rod force, chamber pressures, delivered flow
/// (A.17, A.5/A.8, q = A1 x' or A2 |x'|), with the chamber states of [`chamber_states`].
pub fn evaluate(pump: &Pump, motion: &[Kinematics]) -> Vec<Sample> {
    let states = chamber_states(pump, motion);
    motion
        .iter()
        .zip(states)
        .map(|(k, st)| {
            let (v, a) = (k.velocity_m_s, k.acceleration_m_s2);
            let regime = pump.regime(Direction::of_velocity(v), st.clamped);
            let [p1, p2] = pump.chamber_pressures_pa(&regime, v, a);
            Sample {
                time_s: k.time_s,
                position_m: k.position_m,
                velocity_m_s: v,
                acceleration_m_s2: a,
                force_n: pump.rod_force_n(&regime, v, a),
                p1_pa: p1,
                p2_pa: p2,
                flow_m3_s: st.delivered_m3_s,
                leak_m3_s: st.leak_m3_s,
                components: pump.force_components(&regime, v, a),
                clamped: st.clamped,
            }
        })
        .collect()
}

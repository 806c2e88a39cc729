//! Time series of a pump run (any drive) and their summary statistics.

use crate::pump::{ForceComponents, Pump};
use serde::{Deserialize, Serialize};

/// One sample of a run. Pressures are gauge; add the atmosphere for absolute values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Sample {
    pub time_s: f64,
    pub position_m: f64,
    pub velocity_m_s: f64,
    pub acceleration_m_s2: f64,
    /// Rod force, positive up [N].
    pub force_n: f64,
    /// Chamber 1 (upper, annular) gauge pressure [Pa].
    pub p1_pa: f64,
    /// Chamber 2 (lower) gauge pressure [Pa].
    pub p2_pa: f64,
    /// Delivered flow [m^3/s].
    pub flow_m3_s: f64,
    /// Leak past a clearance-sealed piston, high- to low-pressure chamber [m^3/s].
    pub leak_m3_s: f64,
    /// Components of the rod force (report Figure 12).
    pub components: ForceComponents,
    /// Chambers [1, 2] clamped at the release pressure.
    pub clamped: [bool; 2],
}

/// Summary of a run (written as `summary.json` by `wavepump simulate`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    pub duration_s: f64,
    pub samples: usize,
    /// Time-mean delivered flow [m^3/s].
    pub mean_flow_m3_s: f64,
    /// Delivered volume [m^3].
    pub delivered_volume_m3: f64,
    /// Time-mean hydraulic power q (p_out - p_in) [W].
    pub mean_hydraulic_power_w: f64,
    /// Largest |rod force| [N].
    pub peak_rod_force_n: f64,
    /// Smallest absolute chamber pressure [Pa].
    pub min_abs_chamber_pressure_pa: f64,
    /// Smallest margin to the vapour (or release) pressure [Pa].
    pub min_cavitation_margin_pa: f64,
    /// Share of time with a chamber clamped at the release pressure [-].
    pub cavitation_time_fraction: f64,
    /// End-stop impacts (force-driven runs; a prescribed motion never hits a stop).
    pub end_stop_impacts: u64,
    /// |work done by the rod force - (dissipation + work against the heads + change of kinetic
    /// and potential energy)| / work done, integrated along the run.
    pub energy_balance_relative_error: f64,
}

/// Summarise samples on a uniform or non-uniform grid (trapezoidal time means). A solver that
/// counts its delivered volume exactly passes it as `delivered_volume_m3`.
pub fn summarise(pump: &Pump, samples: &[Sample], delivered_volume_m3: Option<f64>) -> RunSummary {
    let n = samples.len();
    let p_atm = pump.fluid.atmospheric_pressure_pa;
    let floor = pump
        .release_pressure_abs_pa()
        .unwrap_or(pump.fluid.vapour_pressure_pa);
    let mut volume = 0.0;
    let mut clamped_time = 0.0;
    for w in samples.windows(2) {
        let dt = w[1].time_s - w[0].time_s;
        volume += 0.5 * (w[0].flow_m3_s + w[1].flow_m3_s) * dt;
        if w[1].clamped.iter().any(|&c| c) {
            clamped_time += dt;
        }
    }
    let duration = if n > 1 {
        samples[n - 1].time_s - samples[0].time_s
    } else {
        0.0
    };
    let mut peak = 0.0_f64;
    let mut pmin = f64::INFINITY;
    for s in samples {
        peak = peak.max(s.force_n.abs());
        pmin = pmin.min(s.p1_pa.min(s.p2_pa) + p_atm);
    }
    let volume = delivered_volume_m3.unwrap_or(volume);
    let mean_flow = if duration > 0.0 {
        volume / duration
    } else {
        0.0
    };
    RunSummary {
        duration_s: duration,
        samples: n,
        mean_flow_m3_s: mean_flow,
        delivered_volume_m3: volume,
        mean_hydraulic_power_w: pump.hydraulic_power_w(mean_flow),
        peak_rod_force_n: peak,
        min_abs_chamber_pressure_pa: pmin,
        min_cavitation_margin_pa: pmin - floor,
        cavitation_time_fraction: if duration > 0.0 {
            clamped_time / duration
        } else {
            0.0
        },
        end_stop_impacts: 0,
        energy_balance_relative_error: prescribed_energy_error(pump, samples),
    }
}

/// Energy balance of a sampled run from its force components (trapezoidal work integrals):
/// work of the rod force against viscous, orifice, head, friction and cracking work plus the
/// exact change of potential energy m_p g dx and of kinetic energy (piston and hose water),
/// relative to the work done. Checks that the motion's velocity and acceleration agree and
/// that the components account for the whole force.
fn prescribed_energy_error(pump: &Pump, samples: &[Sample]) -> f64 {
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return 0.0;
    };
    let (mut work, mut sinks) = (0.0, 0.0);
    for w in samples.windows(2) {
        let dt = w[1].time_s - w[0].time_s;
        let trap = |f: &dyn Fn(&Sample) -> f64| {
            0.5 * dt * (f(&w[0]) * w[0].velocity_m_s + f(&w[1]) * w[1].velocity_m_s)
        };
        work += trap(&|s| s.force_n);
        sinks += trap(&|s| {
            let c = &s.components;
            c.viscous_n + c.bernoulli_n + c.head_n + c.friction_n + c.cracking_n + c.leakage_n
        });
    }
    let kinetic = |s: &Sample| {
        let dir = crate::pump::Direction::of_velocity(s.velocity_m_s);
        let mass = pump.mass_kg() + pump.regime(dir, s.clamped).added_mass_kg;
        0.5 * mass * s.velocity_m_s * s.velocity_m_s
    };
    let m_g = pump.mass_kg() * pump.fluid.gravity_m_s2;
    sinks += m_g * (last.position_m - first.position_m) + kinetic(last) - kinetic(first);
    (work - sinks).abs() / work.abs().max(f64::MIN_POSITIVE)
}

//! The outputs of `wavepump simulate` (docs/case-file.md): `timeseries.csv` (one
//! [`TimeseriesRow`] per sample, plus [`LeakColumns`] for a leaking piston), `summary.json`
//! ([`SimulateSummary`]), the time-series plot and `report.html`. Nothing is computed here
//! but the columns derived from a sample (absolute pressures, hydraulic power).

use super::{SimulateSummary, Simulation};
use crate::config::Case;
use crate::error::Result;
use crate::pump::Pump;
use crate::report::output::{write_atomic, write_json_atomic, OutputError};
use crate::report::rows::{table_bytes, Float};
use crate::series::Sample;
use serde::Serialize;
use std::path::Path;

/// One row of `timeseries.csv`: the header is these fields' names, in this order. Pressures
/// `p*_pa` are gauge, `p*_abs_pa` absolute; the `*_n` force components are report Figure
/// 12's; `clamped_*` are 1 while the chamber is clamped at the release pressure.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub(crate) struct TimeseriesRow {
    time_s: Float,
    position_m: Float,
    velocity_m_s: Float,
    acceleration_m_s2: Float,
    force_n: Float,
    p1_pa: Float,
    p2_pa: Float,
    p1_abs_pa: Float,
    p2_abs_pa: Float,
    flow_m3_s: Float,
    power_w: Float,
    weight_n: Float,
    inertia_n: Float,
    viscous_n: Float,
    bernoulli_n: Float,
    head_n: Float,
    fluid_inertia_n: Float,
    friction_n: Float,
    cracking_n: Float,
    clamped_1: u8,
    clamped_2: u8,
}

/// The last columns of `timeseries.csv` for a leaking (clearance-sealed) piston.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub(crate) struct LeakColumns {
    leak_m3_s: Float,
    leakage_n: Float,
}

impl TimeseriesRow {
    /// The row of sample `s` of a run of `pump`.
    pub(crate) fn of(pump: &Pump, s: &Sample) -> Self {
        let p_atm = pump.fluid.atmospheric_pressure_pa;
        let c = &s.components;
        TimeseriesRow {
            time_s: Float(s.time_s),
            position_m: Float(s.position_m),
            velocity_m_s: Float(s.velocity_m_s),
            acceleration_m_s2: Float(s.acceleration_m_s2),
            force_n: Float(s.force_n),
            p1_pa: Float(s.p1_pa),
            p2_pa: Float(s.p2_pa),
            p1_abs_pa: Float(s.p1_pa + p_atm),
            p2_abs_pa: Float(s.p2_pa + p_atm),
            flow_m3_s: Float(s.flow_m3_s),
            power_w: Float(pump.hydraulic_power_w(s.flow_m3_s)),
            weight_n: Float(c.weight_n),
            inertia_n: Float(c.inertia_n),
            viscous_n: Float(c.viscous_n),
            bernoulli_n: Float(c.bernoulli_n),
            head_n: Float(c.head_n),
            fluid_inertia_n: Float(c.fluid_inertia_n),
            friction_n: Float(c.friction_n),
            cracking_n: Float(c.cracking_n),
            clamped_1: u8::from(s.clamped[0]),
            clamped_2: u8::from(s.clamped[1]),
        }
    }
}

impl LeakColumns {
    /// The leak columns of sample `s`.
    pub(crate) fn of(s: &Sample) -> Self {
        LeakColumns {
            leak_m3_s: Float(s.leak_m3_s),
            leakage_n: Float(s.components.leakage_n),
        }
    }
}

/// Writes every output of a checked run `sim` of `case` into the folder `out` (which must
/// exist): `timeseries.csv`, `summary.json`, with `plots` the plot `timeseries.png`/`.svg`,
/// and last `report.html`.
pub fn write_simulation(case: &Case, sim: &Simulation, out: &Path, plots: bool) -> Result<()> {
    write_timeseries(&case.pump, &sim.samples, &out.join("timeseries.csv"))?;
    // The run's figures at the top level; force-driven details (steps, energy ledger) below.
    let json = out.join("summary.json");
    let summary = SimulateSummary::of(case, sim)
        .to_json()
        .map_err(|source| OutputError::Json {
            path: json.clone(),
            source,
        })?;
    write_json_atomic(&json, &summary)?;
    if plots {
        super::page::plot_series(case, sim, out)?;
    }
    super::page::write_simulate_page(case, &summary, out, plots)?;
    Ok(())
}

/// Writes `timeseries.csv` of the samples of a run of `pump` to `path` atomically: a
/// [`TimeseriesRow`] per sample, followed by its [`LeakColumns`] when the piston leaks.
pub(crate) fn write_timeseries(
    pump: &Pump,
    samples: &[Sample],
    path: &Path,
) -> std::result::Result<(), OutputError> {
    let bytes = if pump.leak().is_some() {
        let rows = samples
            .iter()
            .map(|s| (TimeseriesRow::of(pump, s), LeakColumns::of(s)));
        table_bytes(rows, path)?
    } else {
        table_bytes(samples.iter().map(|s| TimeseriesRow::of(pump, s)), path)?
    };
    write_atomic(path, &bytes)
}

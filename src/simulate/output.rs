//! The outputs of `wavepump simulate` (docs/formats.md): `timeseries.csv` (one
//! [`TimeseriesRow`] per sample, plus [`LeakColumns`] for a leaking piston), `summary.json`
//! ([`SimulateSummary`]), the time-series plot and `report.html`. Nothing is computed here
//! but the columns derived from a sample (absolute pressures, hydraulic power).

use super::{SimulateSummary, Simulation};
use crate::config::Case;
use crate::error::Result;
use crate::pump::Pump;
use crate::report::output::{write_atomic, write_json_atomic, OutputError};
use crate::series::Sample;
use serde::{Serialize, Serializer};
use std::path::Path;

/// An `f64` column written as every CSV of the tool writes numbers
/// ([`crate::report::output::format_f64`]: Rust's shortest round-trip form, `0.0000001`,
/// `1`, `NaN`, `inf`), where csv's own serializer would write ryu's (`1e-7`, `1.0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Shortest(pub(crate) f64);

impl Serialize for Shortest {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        serializer.collect_str(&self.0)
    }
}

/// One row of `timeseries.csv`: the header is these fields' names, in this order. Pressures
/// `p*_pa` are gauge, `p*_abs_pa` absolute; the `*_n` force components are report Figure
/// 12's; `clamped_*` are 1 while the chamber is clamped at the release pressure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct TimeseriesRow {
    time_s: Shortest,
    position_m: Shortest,
    velocity_m_s: Shortest,
    acceleration_m_s2: Shortest,
    force_n: Shortest,
    p1_pa: Shortest,
    p2_pa: Shortest,
    p1_abs_pa: Shortest,
    p2_abs_pa: Shortest,
    flow_m3_s: Shortest,
    power_w: Shortest,
    weight_n: Shortest,
    inertia_n: Shortest,
    viscous_n: Shortest,
    bernoulli_n: Shortest,
    head_n: Shortest,
    fluid_inertia_n: Shortest,
    friction_n: Shortest,
    cracking_n: Shortest,
    clamped_1: u8,
    clamped_2: u8,
}

/// The last columns of `timeseries.csv` for a leaking (clearance-sealed) piston.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub(crate) struct LeakColumns {
    leak_m3_s: Shortest,
    leakage_n: Shortest,
}

impl TimeseriesRow {
    /// The row of sample `s` of a run of `pump`.
    pub(crate) fn of(pump: &Pump, s: &Sample) -> Self {
        let p_atm = pump.fluid.atmospheric_pressure_pa;
        let c = &s.components;
        TimeseriesRow {
            time_s: Shortest(s.time_s),
            position_m: Shortest(s.position_m),
            velocity_m_s: Shortest(s.velocity_m_s),
            acceleration_m_s2: Shortest(s.acceleration_m_s2),
            force_n: Shortest(s.force_n),
            p1_pa: Shortest(s.p1_pa),
            p2_pa: Shortest(s.p2_pa),
            p1_abs_pa: Shortest(s.p1_pa + p_atm),
            p2_abs_pa: Shortest(s.p2_pa + p_atm),
            flow_m3_s: Shortest(s.flow_m3_s),
            power_w: Shortest(pump.hydraulic_power_w(s.flow_m3_s)),
            weight_n: Shortest(c.weight_n),
            inertia_n: Shortest(c.inertia_n),
            viscous_n: Shortest(c.viscous_n),
            bernoulli_n: Shortest(c.bernoulli_n),
            head_n: Shortest(c.head_n),
            fluid_inertia_n: Shortest(c.fluid_inertia_n),
            friction_n: Shortest(c.friction_n),
            cracking_n: Shortest(c.cracking_n),
            clamped_1: u8::from(s.clamped[0]),
            clamped_2: u8::from(s.clamped[1]),
        }
    }
}

impl LeakColumns {
    /// The leak columns of sample `s`.
    pub(crate) fn of(s: &Sample) -> Self {
        LeakColumns {
            leak_m3_s: Shortest(s.leak_m3_s),
            leakage_n: Shortest(s.components.leakage_n),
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
    let csv_err = |source| OutputError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let leaking = pump.leak().is_some();
    for s in samples {
        let row = TimeseriesRow::of(pump, s);
        if leaking {
            w.serialize((row, LeakColumns::of(s))).map_err(csv_err)?;
        } else {
            w.serialize(row).map_err(csv_err)?;
        }
    }
    let bytes = w.into_inner().map_err(|e| OutputError::Io {
        path: path.to_path_buf(),
        source: e.into_error(),
    })?;
    write_atomic(path, &bytes)
}

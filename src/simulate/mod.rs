//! Running one case (`wavepump simulate`): the prescribed-motion drive or the force-driven ODE.

use crate::config::{Case, DriveSpec};
use crate::error::{Error, Result};
use crate::pump::prescribed::{self, Kinematics};
use crate::pump::seal::SealReport;
use crate::pump::Direction;
use crate::series::{summarise, RunSummary, Sample};
use crate::solve::check::RunCheck;
use crate::solve::{DriveOptions, EnergyLedger};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

mod force;
mod output;
mod page;

pub use force::{run_force_driven, ForceDrivenRun};
pub use output::write_simulation;

/// `summary.json` of `wavepump simulate` (docs/case-file.md): the case, its drive and effects,
/// the run's figures ([`RunSummary`], at the top level) and the force-driven details.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulateSummary {
    pub case: String,
    pub case_file: PathBuf,
    pub drive: String,
    pub effects: Vec<String>,
    #[serde(flatten)]
    pub figures: RunSummary,
    /// `null` for a prescribed motion.
    pub force_driven: Option<ForceDrivenTotals>,
    /// Volume the discharging chambers sweep, A1 up + A2 down [m^3] (a `rings` or `clearance`
    /// seal only; the `fixed` summary stays as it was).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub swept_volume_m3: Option<f64>,
    /// Volume leaked past the piston [m^3] (a `rings` or `clearance` seal only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leakage_volume_m3: Option<f64>,
    /// The seal's figures (a `rings` or `clearance` seal only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seal: Option<SealReport>,
}

impl SimulateSummary {
    /// The summary of `sim`, a run of `case`.
    pub fn of(case: &Case, sim: &Simulation) -> Self {
        SimulateSummary {
            case: case.name.clone(),
            case_file: case.path.clone(),
            drive: sim.drive.to_string(),
            effects: case
                .pump
                .effects
                .enabled_names()
                .into_iter()
                .map(String::from)
                .collect(),
            figures: sim.summary.clone(),
            force_driven: sim.force_driven.clone(),
            swept_volume_m3: sim.seal.as_ref().map(|_| sim.swept_volume_m3),
            leakage_volume_m3: sim.seal.as_ref().map(|_| sim.leakage_volume_m3),
            seal: sim.seal.clone(),
        }
    }

    /// The JSON document: keys in sorted order at every level, as every report of the tool.
    pub fn to_json(&self) -> serde_json::Result<serde_json::Value> {
        serde_json::to_value(self)
    }
}

/// The outcome of a case.
#[derive(Debug, Clone, Serialize)]
pub struct Simulation {
    pub name: String,
    pub drive: &'static str,
    #[serde(skip)]
    pub samples: Vec<Sample>,
    pub summary: RunSummary,
    /// Force-driven runs only.
    pub force_driven: Option<ForceDrivenTotals>,
    /// The run's physical checks ([`Simulation::check`]).
    #[serde(skip)]
    pub check: RunCheck,
    /// Volume swept by the discharging chambers [m^3]: prescribed, the integral of A |x'| by
    /// the delivered volume's trapezoid rule; force-driven, the sampled path's.
    pub swept_volume_m3: f64,
    /// Volume leaked past the piston [m^3] (0 for a sealed piston).
    pub leakage_volume_m3: f64,
    /// The seal's figures, `None` for the `fixed` seal.
    pub seal: Option<SealReport>,
}

/// Totals of a force-driven run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ForceDrivenTotals {
    pub dt_s: f64,
    pub steps: usize,
    pub end_stop_impacts: u64,
    /// Volume swept by the discharging chambers, A1 (upward travel) + A2 (downward travel) [m^3].
    pub swept_volume_m3: f64,
    pub delivered_volume_m3: f64,
    pub time_at_rest_fraction: f64,
    pub energy: EnergyLedger,
    /// |applied work - sinks| / applied work.
    pub energy_balance_relative_error: f64,
    /// Volume leaked past a clearance-sealed piston [m^3] (written only when not zero).
    #[serde(default, skip_serializing_if = "crate::pump::effects::is_zero")]
    pub leakage_volume_m3: f64,
}

/// The energy-balance tolerance of every run ([`crate::solve::check`]).
pub use crate::solve::check::ENERGY_BALANCE_TOLERANCE;

impl Simulation {
    /// The run of `case` by `drive` from its samples, summary and check: the seal's figures
    /// from the samples, no volumes and no force-driven totals (the caller sets those).
    fn new(
        case: &Case,
        drive: &'static str,
        samples: Vec<Sample>,
        summary: RunSummary,
        check: RunCheck,
    ) -> Self {
        Simulation {
            name: case.name.clone(),
            drive,
            seal: SealReport::of(&case.pump, &samples),
            samples,
            summary,
            force_driven: None,
            check,
            swept_volume_m3: 0.0,
            leakage_volume_m3: 0.0,
        }
    }

    /// Checks the answer before it is written: every sample and figure finite, the energy
    /// balance within [`ENERGY_BALANCE_TOLERANCE`] and, force-driven, the kinematic bounds of
    /// [`RunCheck`]. Errors name the case file.
    pub fn check(&self, case_file: &Path) -> Result<()> {
        let bad = |key: &str, reason: String| Err(Error::invalid(case_file, key, reason));
        let s = &self.summary;
        let figures = [
            ("mean_flow_m3_s", s.mean_flow_m3_s),
            ("delivered_volume_m3", s.delivered_volume_m3),
            ("mean_hydraulic_power_w", s.mean_hydraulic_power_w),
            ("peak_rod_force_n", s.peak_rod_force_n),
            ("min_abs_chamber_pressure_pa", s.min_abs_chamber_pressure_pa),
            (
                "energy_balance_relative_error",
                s.energy_balance_relative_error,
            ),
        ];
        if let Some((name, v)) = figures.iter().find(|(_, v)| !v.is_finite()) {
            return bad("drive", format!("the run gives a non-finite {name} ({v})"));
        }
        if let Some(smp) = self.samples.iter().find(|m| !sample_is_finite(m)) {
            return bad(
                "drive",
                format!("the run gives a non-finite state at t = {} s", smp.time_s),
            );
        }
        // The laws of every run (energy balance; for a force-driven run also the stroke
        // within the travel and the delivered volume within the swept one).
        if let Some(v) = self.check.violation() {
            return bad("solver.dt_s", v.to_string());
        }
        Ok(())
    }
}

fn sample_is_finite(s: &Sample) -> bool {
    [
        s.time_s,
        s.position_m,
        s.velocity_m_s,
        s.acceleration_m_s2,
        s.force_n,
        s.p1_pa,
        s.p2_pa,
        s.flow_m3_s,
    ]
    .iter()
    .all(|v| v.is_finite())
}

/// Run a checked case.
pub fn run_case(case: &Case) -> Simulation {
    match &case.drive {
        DriveSpec::Sinusoid {
            stroke_m,
            period_s,
            offset_m,
            cycles,
            sample_dt_s,
        } => {
            let n = (cycles * period_s / sample_dt_s).round() as usize;
            let motion: Vec<Kinematics> = (0..=n)
                .map(|i| {
                    prescribed::sinusoid(*stroke_m, *period_s, *offset_m, i as f64 * sample_dt_s)
                })
                .collect();
            prescribed_result(case, "sinusoid", &motion)
        }
        DriveSpec::PositionSeries { time_s, position_m } => {
            let motion = prescribed::kinematics_from_positions(time_s, position_m);
            prescribed_result(case, "position_series", &motion)
        }
        DriveSpec::ForceSeries { time_s, force_n } => {
            let t0 = time_s[0];
            let duration = time_s[time_s.len() - 1] - t0;
            let dt = case.solver.dt_s;
            let steps = (duration / dt).floor() as usize;
            let force: Vec<f64> = (0..=steps)
                .map(|i| interpolate(time_s, force_n, t0 + i as f64 * dt))
                .collect();
            force_result(case, "force_series", &force, t0)
        }
        DriveSpec::ForceCosine {
            amplitude_n,
            period_s,
            mean_n,
            duration_s,
        } => {
            let dt = case.solver.dt_s;
            let steps = (duration_s / dt).round() as usize;
            let w = 2.0 * std::f64::consts::PI / period_s;
            let force: Vec<f64> = (0..=steps)
                .map(|i| mean_n + amplitude_n * (w * i as f64 * dt).cos())
                .collect();
            force_result(case, "force_cosine", &force, 0.0)
        }
    }
}

fn prescribed_result(case: &Case, drive: &'static str, motion: &[Kinematics]) -> Simulation {
    let samples = prescribed::evaluate(&case.pump, motion);
    let summary = summarise(&case.pump, &samples, None);
    let check = RunCheck::energy_only(summary.energy_balance_relative_error);
    let (mut swept, mut leaked) = (0.0, 0.0);
    let swept_flow = |s: &Sample| {
        let v = s.velocity_m_s;
        case.pump.discharge_area_m2(Direction::of_velocity(v)) * v.abs()
    };
    for w in samples.windows(2) {
        let dt = w[1].time_s - w[0].time_s;
        swept += 0.5 * (swept_flow(&w[0]) + swept_flow(&w[1])) * dt;
        leaked += 0.5 * (w[0].leak_m3_s + w[1].leak_m3_s) * dt;
    }
    Simulation {
        swept_volume_m3: swept,
        leakage_volume_m3: leaked,
        ..Simulation::new(case, drive, samples, summary, check)
    }
}

fn force_result(case: &Case, drive: &'static str, force: &[f64], t0: f64) -> Simulation {
    let opts = DriveOptions {
        x0_m: case.solver.initial_position_m,
        v0_m_s: case.solver.initial_velocity_m_s,
        track_energy: true,
        ..DriveOptions::default()
    };
    let run = run_force_driven(&case.pump, force, case.solver.dt_s, &opts);
    let mut samples = run.samples;
    for s in &mut samples {
        s.time_s += t0;
    }
    let mut summary = summarise(&case.pump, &samples, Some(run.totals.delivered_volume_m3));
    summary.end_stop_impacts = run.totals.end_stop_impacts;
    summary.energy_balance_relative_error = run.totals.energy_balance_relative_error;
    let (lo, hi) = samples
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
            (lo.min(s.position_m), hi.max(s.position_m))
        });
    let check = RunCheck::new(
        &run.totals.energy,
        hi - lo,
        2.0 * case.pump.params.half_travel_m(),
        run.totals.delivered_volume_m3,
        run.totals.swept_volume_m3,
    );
    Simulation {
        swept_volume_m3: run.totals.swept_volume_m3,
        leakage_volume_m3: run.totals.leakage_volume_m3,
        force_driven: Some(run.totals),
        ..Simulation::new(case, drive, samples, summary, check)
    }
}

/// Linear interpolation in a increasing table (clamped at the ends).
pub(crate) fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    if x <= xs[0] {
        return ys[0];
    }
    let n = xs.len();
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let i = xs.partition_point(|&v| v <= x);
    let (x0, x1) = (xs[i - 1], xs[i]);
    ys[i - 1] + (ys[i] - ys[i - 1]) * (x - x0) / (x1 - x0)
}

//! Running one case (`wavepump simulate`): the prescribed-motion drive or the force-driven ODE.

use crate::config::{Case, DriveSpec};
use crate::error::{Error, Result};
use crate::pump::prescribed::{self, Kinematics};
use crate::pump::seal::SealReport;
use crate::pump::{Direction, Pump};
use crate::series::{summarise, RunSummary, Sample};
use crate::solve::check::{swept_m3, RunCheck};
use crate::solve::{DriveTerms, EnergyLedger, Mode, Stepper};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// `summary.json` of `wavepump simulate` (docs/formats.md): the case, its drive and effects,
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
        name: case.name.clone(),
        drive,
        seal: SealReport::of(&case.pump, &samples),
        samples,
        summary,
        force_driven: None,
        check,
        swept_volume_m3: swept,
        leakage_volume_m3: leaked,
    }
}

fn force_result(case: &Case, drive: &'static str, force: &[f64], t0: f64) -> Simulation {
    let run = run_force_driven(
        &case.pump,
        DriveTerms::default(),
        force,
        case.solver.dt_s,
        case.solver.initial_position_m,
        case.solver.initial_velocity_m_s,
        true,
    );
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
        name: case.name.clone(),
        drive,
        seal: SealReport::of(&case.pump, &samples),
        samples,
        summary,
        swept_volume_m3: run.totals.swept_volume_m3,
        leakage_volume_m3: run.totals.leakage_volume_m3,
        force_driven: Some(run.totals),
        check,
    }
}

/// Result of [`run_force_driven`].
pub struct ForceDrivenRun {
    pub samples: Vec<Sample>,
    pub totals: ForceDrivenTotals,
}

/// Solve the force-driven ODE (A.13, with the pump's effects and the drive terms) for an
/// applied force sampled every `dt_s` (linear between samples), recording every step.
///
/// Samples: position, velocity and acceleration at the step's end, the applied rod force
/// F - k x - c_drive x' - m_drive x'' as seen by the piston, chamber pressures of the current
/// regime (at rest: those of the last direction at zero velocity, valves shut), and the mean
/// delivered flow over the step.
pub fn run_force_driven(
    pump: &Pump,
    drive: DriveTerms,
    force_n: &[f64],
    dt_s: f64,
    x0_m: f64,
    v0_m_s: f64,
    track_energy: bool,
) -> ForceDrivenRun {
    run_force_driven_memory(pump, drive, None, force_n, dt_s, x0_m, v0_m_s, track_energy)
}

/// [`run_force_driven`] with radiation-memory states ([`crate::solve::memory`]) running with
/// the piston; the sampled rod force includes the memory force (and so does the ledger's
/// applied work).
#[allow(clippy::too_many_arguments)]
pub fn run_force_driven_memory(
    pump: &Pump,
    drive: DriveTerms,
    memory: Option<&crate::solve::memory::StateSpace>,
    force_n: &[f64],
    dt_s: f64,
    x0_m: f64,
    v0_m_s: f64,
    track_energy: bool,
) -> ForceDrivenRun {
    let mut mem = memory.map(|m| crate::solve::memory::MemoryStates::new(m, dt_s));
    let mut st = Stepper::new(pump, drive, dt_s, x0_m, v0_m_s);
    if track_energy {
        st.track_energy();
    }
    let areas = pump.areas_m2();
    let mut samples = Vec::with_capacity(force_n.len());
    let mut delivered = 0.0;
    let mut leaked = 0.0;
    let mut swept = 0.0;
    let mut stuck = 0.0;
    samples.push(sample_of(pump, &drive, &st, force_n[0], [0.0, 0.0]));
    for w in force_n.windows(2) {
        let (r, f1) = match mem.as_mut() {
            None => (st.step(w[0], w[1]), w[1]),
            Some(m) => {
                let r = m.step(&mut st, w[0], w[1]);
                (r, w[1] - m.force_n())
            }
        };
        delivered += r.delivered_m3;
        leaked += r.leaked_m3;
        stuck += r.stuck_s;
        let flows = [r.delivered_m3 / dt_s, r.leaked_m3 / dt_s];
        samples.push(sample_of(pump, &drive, &st, f1, flows));
    }
    // Swept volume from the travel of the recorded path (independent of the solver's
    // accounting): upward travel sweeps A1, downward A2. Exact when reversals fall on steps.
    for w in samples.windows(2) {
        swept += swept_m3(areas, w[0].position_m, w[1].position_m);
    }
    let steps = force_n.len() - 1;
    let energy = st.energy.unwrap_or_default();
    ForceDrivenRun {
        samples,
        totals: ForceDrivenTotals {
            dt_s,
            steps,
            end_stop_impacts: st.impacts,
            swept_volume_m3: swept,
            delivered_volume_m3: delivered,
            time_at_rest_fraction: stuck / (steps as f64 * dt_s),
            energy_balance_relative_error: energy.relative_residual(),
            energy,
            leakage_volume_m3: leaked,
        },
    }
}

/// The sample at the stepper's state; `[flow, leak]` are the step's mean delivered and leaked
/// flows [m^3/s].
fn sample_of(
    pump: &Pump,
    drive: &DriveTerms,
    st: &Stepper,
    f_n: f64,
    [flow, leak]: [f64; 2],
) -> Sample {
    let (v, a, x) = (st.velocity_m_s, st.acceleration_m_s2, st.position_m);
    let regime = pump.regime(st.current_direction(), st.clamped);
    let [p1, p2] = pump.chamber_pressures_pa(&regime, v, a);
    let rod = drive.rod_force_n(f_n, x, v, a);
    let mut components = pump.force_components(&regime, v, a);
    if st.mode == Mode::Stuck {
        // At rest the head and friction forces are reactions: report the balance as "head".
        components = Default::default();
        components.weight_n = pump.mass_kg() * pump.fluid.gravity_m_s2;
        components.head_n = rod - components.weight_n;
    }
    Sample {
        time_s: st.time_s,
        position_m: x,
        velocity_m_s: v,
        acceleration_m_s2: a,
        force_n: rod,
        p1_pa: p1,
        p2_pa: p2,
        flow_m3_s: flow,
        leak_m3_s: leak,
        components,
        clamped: st.clamped,
    }
}

/// Linear interpolation in a increasing table (clamped at the ends).
pub fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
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

/// Writes `dir/report.html` of a case from its `summary.json` value `doc` (after the other
/// files; with the time-series plot when `plots`).
pub fn write_simulate_page(
    case: &Case,
    doc: &serde_json::Value,
    dir: &Path,
    plots: bool,
) -> std::result::Result<(), crate::report::OutputError> {
    use crate::report::page::{
        pump_table, write_page, FigureRef, Input, Page, Table, Unit, COUNT, KPA, NEWTON, PERCENT,
        WATT,
    };
    let drive = doc.get("drive").and_then(|d| d.as_str()).unwrap_or("?");
    let mut page = Page::new(
        "simulate",
        format!("Case: {} ({drive} drive)", case.name),
        "summary.json",
    );
    let mut rows = vec![
        ("Duration", "/duration_s", Unit::new(1.0, 3, "s")),
        ("Mean flow", "/mean_flow_m3_s", Unit::new(1e3, 4, "L/s")),
        (
            "Delivered volume",
            "/delivered_volume_m3",
            Unit::new(1e3, 3, "L"),
        ),
        ("Mean hydraulic power", "/mean_hydraulic_power_w", WATT),
        ("Peak rod force", "/peak_rod_force_n", NEWTON),
        (
            "Lowest chamber pressure (abs)",
            "/min_abs_chamber_pressure_pa",
            KPA,
        ),
        (
            "Margin to vapour or gas release",
            "/min_cavitation_margin_pa",
            KPA,
        ),
        ("Time cavitating", "/cavitation_time_fraction", PERCENT),
        ("End-stop impacts", "/end_stop_impacts", COUNT),
    ];
    if doc.get("force_driven").is_some_and(|f| !f.is_null()) {
        rows.extend([
            ("Time step", "/force_driven/dt_s", Unit::new(1e3, 2, "ms")),
            ("Steps", "/force_driven/steps", COUNT),
            (
                "Time at rest",
                "/force_driven/time_at_rest_fraction",
                PERCENT,
            ),
            (
                "Swept volume",
                "/force_driven/swept_volume_m3",
                Unit::new(1e3, 3, "L"),
            ),
        ]);
    }
    page.tables
        .push(Table::of_pointers("The run", doc, &rows)?.note(format!(
            "Energy balance closes to {:.1e} (relative).",
            doc.get("energy_balance_relative_error")
                .and_then(|v| v.as_f64())
                .unwrap_or(f64::NAN)
        )));
    if plots {
        page.figures.push(FigureRef::new(
            "timeseries",
            "Piston position, rod force, chamber pressures and flow over the run.",
        ));
    }
    let effects = case.pump.effects.enabled_names();
    page.details.push(pump_table(&case.pump.params, &effects));
    page.inputs.push(Input::file("Case file", &case.path));
    page.inputs.extend(
        case.pump_file
            .as_deref()
            .map(|p| Input::file("Pump file", p)),
    );
    write_page(&page, dir)?;
    Ok(())
}

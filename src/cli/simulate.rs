//! `wavepump simulate CASE.toml [--out DIR]`.

use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use wavepump::{config, report, simulate};

/// Run one case: writes `timeseries.csv` and `summary.json` and prints a summary.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump simulate studies/nrc-flow-h3-t5.toml
  wavepump simulate studies/nrc-flow-h1-t3.toml --out results/h1-t3

Writes DIR/timeseries.csv (time_s, position_m, velocity_m_s, acceleration_m_s2, force_n,
p1_pa, p2_pa, p1_abs_pa, p2_abs_pa, flow_m3_s, power_w, the force components *_n and the
clamp flags), DIR/summary.json, the plot DIR/timeseries.png/.svg and DIR/report.html (the
run's figures, the plot and the inputs on one page). DIR defaults to out/<case name>.")]
pub struct SimulateArgs {
    /// The case file (TOML; see docs/case-file.md).
    pub case: PathBuf,
    /// Output directory (default: out/<case name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Skip the time-series plot (timeseries.png/.svg).
    #[arg(long)]
    pub no_plots: bool,
}

/// Position, rod force, chamber pressures and flow, stacked on one time axis.
fn plot_series(
    case: &config::Case,
    sim: &simulate::Simulation,
    out: &std::path::Path,
) -> anyhow::Result<()> {
    use report::plot::{stacked_time_series, Panel};
    let col = |f: &dyn Fn(&wavepump::series::Sample) -> f64| {
        sim.samples.iter().map(f).collect::<Vec<f64>>()
    };
    let t = col(&|s| s.time_s);
    let p_atm = case.pump.fluid.atmospheric_pressure_pa;
    let panels = vec![
        Panel {
            y_label: "Position [m]".into(),
            series: vec![("piston position".into(), col(&|s| s.position_m))],
        },
        Panel {
            y_label: "Rod force [N]".into(),
            series: vec![("rod force".into(), col(&|s| s.force_n))],
        },
        Panel {
            y_label: "Pressure abs [kPa]".into(),
            series: vec![
                (
                    "p1 (upper chamber)".into(),
                    col(&|s| (s.p1_pa + p_atm) / 1e3),
                ),
                (
                    "p2 (lower chamber)".into(),
                    col(&|s| (s.p2_pa + p_atm) / 1e3),
                ),
            ],
        },
        Panel {
            y_label: "Flow [L/s]".into(),
            series: vec![("delivered flow".into(), col(&|s| s.flow_m3_s * 1e3))],
        },
    ];
    stacked_time_series(
        &out.join("timeseries"),
        &format!("{} ({} drive)", case.name, sim.drive),
        &t,
        &panels,
    )?;
    Ok(())
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let case = config::load_case(&args.case)?;
    let target = wavepump::report::output::out_or_default(
        args.out,
        &args.case,
        &case.name,
        case.name.clone(),
    )?;
    let folder = report::OutputFolder::begin_for(&target, &case.input_files())?;
    let sim = simulate::run_case(&case);
    sim.check(&case.path)?;
    let out = folder.path().to_path_buf();
    let p_atm = case.pump.fluid.atmospheric_pressure_pa;
    // A leaking piston adds its leak and leakage force as the last columns.
    let leaking = case.pump.leak().is_some();
    let mut header: Vec<String> = [
        "time_s",
        "position_m",
        "velocity_m_s",
        "acceleration_m_s2",
        "force_n",
        "p1_pa",
        "p2_pa",
        "p1_abs_pa",
        "p2_abs_pa",
        "flow_m3_s",
        "power_w",
        "weight_n",
        "inertia_n",
        "viscous_n",
        "bernoulli_n",
        "head_n",
        "fluid_inertia_n",
        "friction_n",
        "cracking_n",
        "clamped_1",
        "clamped_2",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if leaking {
        header.extend(["leak_m3_s".to_string(), "leakage_n".to_string()]);
    }
    let mut table = report::output::CsvTable::new(header);
    for s in &sim.samples {
        let c = &s.components;
        let mut row = vec![
            s.time_s,
            s.position_m,
            s.velocity_m_s,
            s.acceleration_m_s2,
            s.force_n,
            s.p1_pa,
            s.p2_pa,
            s.p1_pa + p_atm,
            s.p2_pa + p_atm,
            s.flow_m3_s,
            case.pump.hydraulic_power_w(s.flow_m3_s),
            c.weight_n,
            c.inertia_n,
            c.viscous_n,
            c.bernoulli_n,
            c.head_n,
            c.fluid_inertia_n,
            c.friction_n,
            c.cracking_n,
            f64::from(u8::from(s.clamped[0])),
            f64::from(u8::from(s.clamped[1])),
        ];
        if leaking {
            row.extend([s.leak_m3_s, c.leakage_n]);
        }
        table.push_row(&row)?;
    }
    table.write_atomic(&out.join("timeseries.csv"))?;
    // The run's figures at the top level; force-driven details (steps, energy ledger) below.
    let summary = simulate::SimulateSummary::of(&case, &sim).to_json()?;
    report::output::write_json_atomic(&out.join("summary.json"), &summary)
        .with_context(|| format!("writing {}", out.display()))?;
    if !args.no_plots {
        plot_series(&case, &sim, &out)?;
    }
    simulate::write_simulate_page(&case, &summary, &out, !args.no_plots)?;
    folder.commit()?;
    print_summary(&case, &sim, &target);
    Ok(())
}

fn print_summary(case: &config::Case, sim: &simulate::Simulation, out: &std::path::Path) {
    let s = &sim.summary;
    let effects = case.pump.effects.enabled_names();
    println!("wavepump simulate: {} ({} drive)", case.name, sim.drive);
    println!(
        "  effects             {}",
        if effects.is_empty() {
            "none (the NRC model)".to_string()
        } else {
            effects.join(", ")
        }
    );
    println!(
        "  duration            {:.3} s, {} samples",
        s.duration_s, s.samples
    );
    println!(
        "  mean flow           {:.4} L/s ({:.3} m3/h)",
        s.mean_flow_m3_s * 1e3,
        s.mean_flow_m3_s * 3600.0
    );
    println!("  hydraulic power     {:.2} W", s.mean_hydraulic_power_w);
    println!("  peak rod force      {:.1} N", s.peak_rod_force_n);
    println!(
        "  min chamber press.  {:.2} kPa abs (margin {:.2} kPa to vapour/release)",
        s.min_abs_chamber_pressure_pa / 1e3,
        s.min_cavitation_margin_pa / 1e3
    );
    println!(
        "  cavitating time     {:.2} %",
        100.0 * s.cavitation_time_fraction
    );
    if let Some(f) = &sim.force_driven {
        println!(
            "  step                {} ms, {} steps",
            f.dt_s * 1e3,
            f.steps
        );
        println!(
            "  at rest             {:.1} % of the time",
            100.0 * f.time_at_rest_fraction
        );
    }
    println!("  end-stop impacts    {}", s.end_stop_impacts);
    println!(
        "  energy balance      {:.2e} relative",
        s.energy_balance_relative_error
    );
    println!(
        "  wrote               {}/timeseries.csv, summary.json, timeseries.png/.svg, report.html",
        out.display()
    );
}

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
    let out = folder.path();
    simulate::write_simulation(&case, &sim, out, !args.no_plots)
        .with_context(|| format!("writing {}", out.display()))?;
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

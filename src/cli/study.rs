//! `wavepump study STUDY.toml [--out DIR]`.

use clap::Args;
use std::path::PathBuf;
use wavepump::study::{self, output};

/// Run a sea-state study: Monte Carlo over realisations of each sea state, regular-wave
/// curves, the Hs x Tp matrix and the year.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump study studies/lords-cove.toml
  wavepump study studies/lords-cove.toml --out results/lc
  wavepump study studies/lords-cove-bem.toml     # the float from a Capytaine file, radiation memory

Writes DIR/sea_states.csv, matrix_flow.csv, matrix_power.csv, regular.csv,
sample_timeseries.csv, summary.json and the plots matrix_flow, regular_flow, regular_power,
sample_timeseries (PNG + SVG). DIR defaults to out/<study name>. See docs/study.md.")]
pub struct StudyArgs {
    /// The study file (TOML; see docs/study.md).
    pub study: PathBuf,
    /// Output directory (default: out/<study name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: StudyArgs) -> anyhow::Result<()> {
    let st = study::load_study(&args.study)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(&st.name));
    let result = output::run_study(&st, true)?;
    output::write_study(&st, &result, &out)?;
    println!(
        "{}: {} sea states x {} realisations of {} s at dt {} s ({})",
        st.name,
        st.sea_states.sea_states.len(),
        st.settings.realisations,
        st.settings.duration_s,
        st.settings.dt_s,
        st.drive.kind()
    );
    if let wavepump::drive::Drive::Bem(b) = &st.drive {
        println!("{}", b.summary_line());
    }
    let w = result
        .sea_states
        .iter()
        .map(|s| s.name.chars().count())
        .max()
        .unwrap_or(9)
        .clamp(9, 60);
    println!(
        "{:<w$} {:>6} {:>5} {:>7} {:>16} {:>8} {:>8} {:>9} {:>7}",
        "sea state",
        "Hs m",
        "Tp s",
        "h/yr",
        "flow L/s (95%)",
        "power W",
        "Fpk90 N",
        "pmin kPa",
        "imp/h"
    );
    for s in &result.sea_states {
        println!(
            "{:<w$} {:>6.2} {:>5.1} {:>7.0} {:>8.3} +-{:<6.3} {:>8.1} {:>8.0} {:>9.1} {:>7.0}",
            s.name.chars().take(w).collect::<String>(),
            s.hs_m,
            s.tp_s,
            s.hours_per_year,
            s.mean_flow_m3_s * 1e3,
            s.flow_ci95_m3_s * 1e3,
            s.mean_hydraulic_power_w,
            s.peak_rod_force_p90_n,
            s.min_abs_chamber_pressure_pa / 1e3,
            s.impacts_per_hour
        );
    }
    let y = &result.year;
    println!(
        "year: mean flow {:.3} L/s, {:.0} m3/yr, hydraulic power {:.1} W; flow >= {:.3} L/s in {:.1} % of the year ({:.0} h)",
        y.mean_flow_m3_s * 1e3,
        y.volume_per_year_m3,
        y.mean_hydraulic_power_w,
        y.required_min_flow_m3_s * 1e3,
        100.0 * y.fraction_meeting_required,
        y.hours_meeting_required
    );
    let t = &result.timing;
    println!(
        "throughput: {:.1} simulated h in {:.2} s (excitation {:.2} s, Monte Carlo {:.2} s, regular {:.2} s; {} threads) = {:.0} simulated h per wall s",
        t.simulated_hours, t.total_s, t.excitation_s, t.monte_carlo_s, t.regular_s, t.threads, t.simulated_hours_per_wall_s
    );
    println!("wrote {}", out.display());
    Ok(())
}

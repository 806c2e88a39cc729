//! `wavepump synth-hindcast --out FILE [--years N] [--start-year Y] [--seed N] ...`.

use clap::Args;
use std::path::PathBuf;
use wavepump::report::output::{check_writable_file, write_atomic};
use wavepump::sea::hindcast::{synth_hindcast_csv, HindcastSpec};

/// Write a labelled SYNTHETIC hourly hindcast CSV (time, hs_m, tp_s) for record studies.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump synth-hindcast --out sea-states/data/synthetic_hindcast_10y.csv
  wavepump synth-hindcast --out /tmp/h.csv --years 2 --start-year 2030 --seed 7 --hs-median-m 1.2

ln Hs is a seasonal mean (winter peak mid-January) plus an AR(1) anomaly whose correlation time
(--persistence-h) makes storms and calms last; Tp = 6.0 Hs^0.33 with its own AR(1) scatter.
The header says SYNTHETIC. Use it with a [[records]] kind = \"csv\" table (docs/sea-states.md).")]
pub struct SynthHindcastArgs {
    /// Output CSV file.
    #[arg(long)]
    pub out: PathBuf,
    /// Years of hourly records.
    #[arg(long, default_value_t = 10)]
    pub years: u32,
    /// First year (records start on its 1 January 00:00 UTC).
    #[arg(long, default_value_t = 2030)]
    pub start_year: i64,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Median Hs [m].
    #[arg(long, default_value_t = 1.5)]
    pub hs_median_m: f64,
    /// Seasonal amplitude of ln Hs.
    #[arg(long, default_value_t = 0.35)]
    pub seasonal_amplitude: f64,
    /// Standard deviation of the ln Hs anomaly.
    #[arg(long, default_value_t = 0.45)]
    pub sigma: f64,
    /// Correlation time of storms and calms [h].
    #[arg(long, default_value_t = 36.0)]
    pub persistence_h: f64,
}

pub fn run(a: SynthHindcastArgs) -> anyhow::Result<()> {
    // --out is checked before any work; the file is written whole (temp beside it, renamed).
    check_writable_file(&a.out)?;
    let text = synth_hindcast_csv(&HindcastSpec {
        start_year: a.start_year,
        years: a.years,
        seed: a.seed,
        hs_median_m: a.hs_median_m,
        seasonal_amplitude: a.seasonal_amplitude,
        sigma: a.sigma,
        persistence_h: a.persistence_h,
    })?;
    write_atomic(&a.out, text.as_bytes())?;
    println!(
        "wrote {} ({} hourly SYNTHETIC records from {}-01-01)",
        a.out.display(),
        text.lines().filter(|l| !l.starts_with('#')).count() - 1,
        a.start_year
    );
    Ok(())
}

//! `wavepump calibrate CAMPAIGN.toml [--out DIR] [--write-pump FILE] [--skip-bad-runs]`.

use clap::Args;
use std::path::PathBuf;
use wavepump::calibrate;

/// Calibrate the pump model against a campaign of measured lab runs.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump synth-campaign --out /tmp/camp --effect fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5
  wavepump calibrate /tmp/camp/campaign.toml --out /tmp/cal --write-pump /tmp/cal/pump.toml

Fits c_visc and C_orifice (unless given), then adds library effects one at a time while the
cross-validated error falls by more than noise explains. Writes DIR/calibration.json,
DIR/calibration.md and plots; DIR defaults to out/calibrate-<campaign name>. Format and
method: docs/calibration.md.")]
pub struct CalibrateArgs {
    /// The campaign file (TOML; see docs/calibration.md).
    pub campaign: PathBuf,
    /// Output directory (default: out/calibrate-<campaign name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the calibrated pump as a case-file [pump]/[fluid]/[effects] fragment.
    #[arg(long, value_name = "FILE")]
    pub write_pump: Option<PathBuf>,
    /// Report and leave out bad runs instead of stopping at the first.
    #[arg(long)]
    pub skip_bad_runs: bool,
}

pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let cal = calibrate::calibrate_file(&args.campaign, args.skip_bad_runs)?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from("out").join(format!("calibrate-{}", cal.campaign.name)));
    cal.write_outputs(&out)?;
    if let Some(p) = &args.write_pump {
        cal.write_pump(p)?;
    }
    print!("{}", cal.summary());
    println!("  wrote {}", out.join("calibration.json").display());
    if let Some(p) = &args.write_pump {
        println!("  wrote {}", p.display());
    }
    Ok(())
}

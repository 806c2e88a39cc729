//! `wavepump calibrate CAMPAIGN.toml [--out DIR] [--write-pump FILE] [--skip-bad-runs]`.

use anyhow::Context;
use clap::Args;
use std::io::IsTerminal;
use std::path::PathBuf;
use wavepump::calibrate;
use wavepump::report::output::check_writable_file;
use wavepump::report::OutputFolder;

/// Calibrate the pump model against a campaign of measured lab runs.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  wavepump synth-campaign --out /tmp/camp --effect fluid_inertia:inlet_hose_length_m=3,outlet_hose_length_m=5
  wavepump calibrate /tmp/camp/campaign.toml --out /tmp/cal --write-pump /tmp/pump-calibrated.toml
  wavepump calibrate /tmp/camp/campaign.toml --out /tmp/cal-rows --every-row

Fits c_visc and C_orifice (unless given), then adds library effects one at a time while the
cross-validated error falls by more than noise explains. Writes DIR/calibration.json,
DIR/calibration.md and plots; DIR defaults to out/calibrate-<campaign name>. A run logged
faster than its motion needs (above 100 Hz and 500 samples per cycle) is fitted on block
means of its rows. With [pump.seal] kind = \"rings\" the total damping and friction are split
into per-metre ring coefficients (the file's ratio, or equal), and --write-pump writes them as
[pump.seal]. With kind = \"clearance\" (a ringless piston leaking through its gap) the
clearance h is fitted from the leak in the flow and chamber pressure channels and from the
Couette damping (gap length, eccentricity and rod-seal damping held at the file's values),
both estimates reported and compared, the gap's Reynolds number checked, and --write-pump
writes the fitted [pump.seal]; a clearance campaign needs flow_m3_s, p_upper_out_pa or
p_lower_out_pa. Format and method: docs/calibration.md.")]
pub struct CalibrateArgs {
    /// The campaign file (TOML; see docs/calibration.md).
    pub campaign: PathBuf,
    /// Output directory (default: out/calibrate-<campaign name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the calibrated pump as a case-file [pump]/[fluid]/[effects] fragment (FILE
    /// may not lie inside --out, which each run replaces whole, nor be one of the inputs).
    #[arg(long, value_name = "FILE")]
    pub write_pump: Option<PathBuf>,
    /// Report and leave out bad runs instead of stopping at the first.
    #[arg(long)]
    pub skip_bad_runs: bool,
    /// Fit every row of an oversampled run as read, instead of its block means (see
    /// docs/calibration.md, "Oversampled runs"; slower, for checking).
    #[arg(long)]
    pub every_row: bool,
}

pub fn run(args: CalibrateArgs) -> anyhow::Result<()> {
    let campaign = calibrate::load_campaign(&args.campaign, args.skip_bad_runs)?;
    let out = wavepump::report::output::out_or_default(
        args.out,
        &args.campaign,
        &campaign.name,
        format!("calibrate-{}", campaign.name),
    )?;
    let inputs = campaign.input_files();
    let folder = OutputFolder::begin_for(&out, &inputs)?;
    // A pump file inside the output folder (however spelled) or equal to an input is refused;
    // it is checked for writability now, before the fit.
    if let Some(p) = &args.write_pump {
        folder
            .check_extra_file(p, &inputs)
            .with_context(|| format!("--write-pump {}", p.display()))?;
        check_writable_file(p)?;
    }
    // What the calibration is doing, on a terminal only (a large campaign takes a while).
    let bar = if std::io::stderr().is_terminal() {
        let bar = indicatif::ProgressBar::new_spinner();
        bar.enable_steady_tick(std::time::Duration::from_millis(120));
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let rows = if args.every_row {
        calibrate::RowFit::EveryRow
    } else {
        calibrate::RowFit::BlockMeans
    };
    let progress = |stage: &str| bar.set_message(format!("calibrating: {stage}"));
    let opts = calibrate::CalibrateOptions {
        rows,
        progress: Some(&progress),
    };
    let cal = calibrate::calibrate(campaign, &opts);
    bar.finish_and_clear();
    let cal = cal?;
    cal.write_outputs(folder.path())?;
    if let Some(p) = &args.write_pump {
        match cal.checked_pump_fragment(p) {
            Ok(text) => {
                if let Some(dir) = p.parent() {
                    std::fs::create_dir_all(dir)?;
                }
                wavepump::report::write_atomic(p, text.as_bytes())?;
            }
            Err(e) => {
                // The report explains the refusal: keep it, then fail.
                folder.commit()?;
                print!("{}", cal.summary());
                return Err(e.into());
            }
        }
    }
    folder.commit()?;
    print!("{}", cal.summary());
    println!("  wrote {}", out.join("calibration.json").display());
    if let Some(p) = &args.write_pump {
        println!("  wrote {}", p.display());
    }
    Ok(())
}

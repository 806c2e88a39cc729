//! The command line (clap): one subcommand per job. Each subcommand's `run` parses nothing
//! itself: it calls the library and prints a summary.

pub mod calibrate;
pub mod merge;
pub mod optimise;
pub mod simulate;
pub mod study;
pub mod synth_campaign;
pub mod synth_hindcast;

use clap::{Parser, Subcommand};

/// wavepump: design wave-driven double-acting reciprocating water pumps.
///
/// Grown from the NRC model (Boileau and Raman-Nair, OCRE-TR-2013-030, 2013): the pump's
/// Appendix A equations plus fluid inertia, cavitation, seal friction and valve cracking; a
/// stiff-stable solver; sea states to flow; design optimisation; calibration against lab data.
#[derive(Debug, Parser)]
#[command(name = "wavepump", version, about, long_about = None, after_help = EXAMPLES)]
pub struct Cli {
    /// Worker threads for every command: 1 to 4 x the available cores (at most 1024).
    /// Default: RAYON_NUM_THREADS when set, else the available cores. Results are
    /// bit-identical for any count.
    #[arg(long, global = true, value_name = "N")]
    pub threads: Option<usize>,
    #[command(subcommand)]
    pub command: Command,
}

const EXAMPLES: &str = "Examples:
  wavepump simulate studies/nrc-flow-h3-t5.toml            one NRC lab case -> out/nrc-flow-h3-t5/
  wavepump simulate studies/nrc-force-cosine.toml --out /tmp/cos
  wavepump synth-campaign --out /tmp/camp && wavepump calibrate /tmp/camp/campaign.toml
  wavepump study studies/lords-cove.toml                    sea-state study -> out/lords-cove/
  wavepump synth-hindcast --out /tmp/h.csv --years 2            synthetic hourly hindcast CSV
  wavepump study studies/synthetic-10y-hindcast.toml        record study -> out/synthetic-10y-hindcast/
  wavepump optimise studies/optimise-lords-cove.toml        design optimisation -> out/optimise-lords-cove-optimise/
  wavepump --threads 1 study studies/lords-cove.toml        the same answer on one thread

Every command writes its folder whole, with report.html: the key tables, the plots and the
inputs on one page to open in a browser. `wavepump <command> --help` lists each command's
files and keys; the file formats are described in the docs/ folder of the source repository.";

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run one case file: prescribed motion (the lab test) or a rod-force series.
    Simulate(simulate::SimulateArgs),
    /// Fit the pump model to measured lab runs and pick the missing physics.
    Calibrate(calibrate::CalibrateArgs),
    /// Write a virtual lab campaign with hidden effects (for testing calibrate).
    SynthCampaign(synth_campaign::SynthCampaignArgs),
    /// Optimise the pump geometry of a study's [optimise] table (SQP and particle swarm).
    Optimise(optimise::OptimiseArgs),
    /// Merge the shard files of `study --shard I/N` into the one-machine outputs.
    Merge(merge::MergeArgs),
    /// Write a labelled synthetic multi-year hourly hindcast CSV.
    SynthHindcast(synth_hindcast::SynthHindcastArgs),
    /// Run a sea-state study: waves -> float -> pump, Monte Carlo, matrix, year.
    Study(study::StudyArgs),
}

/// Run the parsed command (on the global thread pool, built first; docs/limits.md,
/// "Threads").
pub fn run(cli: Cli) -> anyhow::Result<()> {
    let pool = wavepump::threads::init_global_pool(cli.threads)?;
    if let Some(notice) = pool.notice {
        eprintln!("notice: {notice}");
    }
    match cli.command {
        Command::Simulate(args) => simulate::run(args),
        Command::Calibrate(args) => calibrate::run(args),
        Command::SynthCampaign(args) => synth_campaign::run(args),
        Command::Optimise(args) => optimise::run(args),
        Command::Study(args) => study::run(args),
        Command::SynthHindcast(args) => synth_hindcast::run(args),
        Command::Merge(args) => merge::run(args),
    }
}

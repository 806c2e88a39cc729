//! `wavepump merge OUT SHARD_DIR...`.

use clap::Args;
use std::path::PathBuf;
use wavepump::report::OutputFolder;
use wavepump::study::shard::{merge, Merged};

/// Merge the shards of `wavepump study FILE --shard I/N` into the one-machine outputs.
#[derive(Debug, Args)]
#[command(after_help = "Examples:
  for i in 0 1 2; do wavepump study studies/lords-cove.toml --shard $i/3 --out shards/; done
  wavepump merge out/lords-cove shards/
  wavepump merge out/syn node-a/ node-b/ node-c/

Every shard-I-of-N.json of the directories is read; the set must hold each shard 0..N-1 once,
all of one study and one wavepump version, else the merge is refused naming the shard. Each
shard's rows must match their SHA-256; all shards must record the same SHA-256 for every input
file (study, sea states, spectra, records, RAO, BEM), and the files must still have it; every
number must be finite and in its column's range, record times and weights those of the study;
a mismatch is refused naming the file (and row and column). OUT gets exactly the files of a one-machine run
(timing fields aside), written as a transaction (docs/limits.md, \"Output folders\"). See docs/shards.md (with an example sbatch script).")]
pub struct MergeArgs {
    /// Output directory.
    pub out: PathBuf,
    /// Directories holding shard files.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
}

pub fn run(args: MergeArgs) -> anyhow::Result<()> {
    // OUT is written as a transaction (checked first, swapped in at the end), as a
    // one-machine `wavepump study` writes it; it may not hold the shard folders.
    let inputs: Vec<&std::path::Path> = args.dirs.iter().map(PathBuf::as_path).collect();
    let folder = OutputFolder::begin_for(&args.out, &inputs)?;
    let merged = merge(folder.path(), &args.dirs)?;
    // Nor the study the shards name, or its files (known once the shards are read).
    let study = match &merged {
        Merged::Records(st, _) | Merged::Scatter(st, _) => st,
    };
    folder.refuse_inputs(&study.input_files())?;
    folder.commit()?;
    match merged {
        Merged::Records(st, r) => super::study::print_record_summary(&st, &r),
        Merged::Scatter(st, r) => super::study::print_scatter_summary(&st, &r),
    }
    println!("merged into {}", args.out.display());
    Ok(())
}

//! `caudal merge`: shard directories of one sweep joined into what an unsharded run writes.

use super::*;

/// Join shard directories of one sweep into exactly what an unsharded run writes.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// Shard directories (each with shard.json and results.csv).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// `caudal merge`.
pub fn merge(args: MergeArgs, out: &mut dyn Write) -> Result<()> {
    let MergeArgs { dirs, out: out_dir } = args;
    check_dir(&out_dir)?;
    let sum = caudal::report::sweep::merge(&dirs, &out_dir)?;
    writeln!(out, "merged {} shards", dirs.len())?;
    print_sweep(&sum, &out_dir, out)?;
    Ok(())
}

//! `caudal inspect`: a design's derived quantities.

use super::*;

/// Print a design's derived quantities: volume, mass, centres of mass and buoyancy, inertia,
/// the 6x6 added-mass matrix and each fin's planform and lift slope.
#[derive(Debug, Clone, clap::Args)]
pub struct InspectArgs {
    /// Design file (TOML). Default: the built-in McMasterCarp (designs/swimmer/mcmastercarp.toml).
    design: Option<PathBuf>,
    /// Print one JSON object (SI units, `added_mass` as six rows of six).
    #[arg(long)]
    json: bool,
}

/// `caudal inspect`.
pub fn inspect(args: InspectArgs, out: &mut dyn Write) -> Result<()> {
    let InspectArgs { design, json } = args;
    let d = load_design(&design)?;
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(&d.inspect())?)?;
    } else {
        print_inspection(&d, out)?;
    }
    Ok(())
}

//! `caudal identify volterra`: a Volterra series from a tail plate variable to a fin variable.

use super::*;

/// A finite Volterra series from a tail plate variable to a caudal fin variable (thesis
/// section 5.3), fitted by ridge least squares with the regularisation chosen by GCV;
/// writes volterra.json (kernels, NRMSE) and volterra.png (measured against estimated).
#[derive(Debug, Clone, clap::Args)]
pub struct VolterraArgs {
    /// A collection of runs (or one run).
    collection: PathBuf,
    /// theta_tp or h_tp.
    #[arg(long, default_value = "theta_tp")]
    input: String,
    /// theta_cf or h_cf.
    #[arg(long, default_value = "theta_cf")]
    output: String,
    /// Memory in samples (lags 0..N-1).
    #[arg(long, default_value_t = 3)]
    lags: usize,
    /// Polynomial degree (1-3).
    #[arg(long, default_value_t = 2)]
    degree: usize,
    /// Runs to fit on (names); default: all but the test runs.
    #[arg(long, num_args = 1..)]
    train: Vec<String>,
    /// Runs to test on (names); default: the last run, or with one run its last 30 %.
    #[arg(long, num_args = 1..)]
    test: Vec<String>,
    /// An odd series: odd-degree terms only and no constant, so that θ_CF(−θ_TP) = −θ_CF(θ_TP)
    /// exactly, as for the mirror-symmetric swimmer (a series fitted on turns one way then
    /// predicts turns the other way; a full degree-2 series' even kernels push them the wrong
    /// way).
    #[arg(long)]
    odd: bool,
    /// Complete the training runs with their mirror images (−input, −output): the even kernels
    /// are then fitted to what the symmetry says (about zero).
    #[arg(long)]
    mirror: bool,
    /// Output directory. Default: results/volterra-<input>-<output>/.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `caudal identify volterra`.
pub fn identify_volterra(args: VolterraArgs, out: &mut dyn Write) -> Result<()> {
    let VolterraArgs {
        collection,
        input,
        output,
        lags,
        degree,
        train,
        test,
        odd,
        mirror,
        out: out_dir,
    } = args;
    let input = column_name(&input, &["theta_tp_rad", "h_tp_m"]).context("--input")?;
    let output = column_name(&output, &["theta_cf_rad", "h_cf_m"]).context("--output")?;
    let dir =
        out_dir.unwrap_or_else(|| PathBuf::from(format!("results/volterra-{input}-{output}")));
    check_dir(&dir)?;
    let id = caudal::ident::volterra::identify_collection(
        &collection,
        &input,
        &output,
        caudal::ident::volterra::SeriesSpec {
            lags,
            degree,
            options: caudal::ident::volterra::FitOptions {
                symmetry: if odd {
                    caudal::ident::volterra::Symmetry::Odd
                } else {
                    caudal::ident::volterra::Symmetry::Full
                },
                mirror,
            },
        },
        &train,
        &test,
    )?;
    let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
    files.insert(
        "volterra.json",
        (serde_json::to_string_pretty(&id.json)? + "\n").into_bytes(),
    );
    files.insert("volterra.png", caudal::report::figures::volterra_png(&id)?);
    write_dir_atomically(&dir, &files)?;
    let m = &id.model;
    writeln!(
        out,
        "Volterra series {input} -> {output}: {lags} lags, degree {degree}{}{}, {} kernel values from {} samples (GCV lambda {:.2e})",
        if odd { ", odd" } else { "" },
        if mirror {
            ", mirrored training data"
        } else {
            ""
        },
        m.coefficients.len(),
        m.samples,
        m.lambda
    )?;
    for (n, v) in &id.nrmse_train {
        writeln!(out, "  NRMSE train {n:<22} {v:.4}")?;
    }
    for (n, v) in &id.nrmse_test {
        writeln!(out, "  NRMSE test  {n:<22} {v:.4}")?;
    }
    for w in &id.warnings {
        eprintln!("warning: {w}");
    }
    writeln!(
        out,
        "  wrote {}/{{volterra.json, volterra.png}}",
        dir.display()
    )?;
    Ok(())
}

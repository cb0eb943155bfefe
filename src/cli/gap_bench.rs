//! `caudal gap-bench`: the force-domain diagnosis checked blind on truth-generator cases.

use super::diagnose::FitSettings;
use super::*;
use caudal::study::bench::NOMINAL_DRAWS;

/// Check the diagnosis on data whose effect is withheld: generate cases with the truth
/// generator in the kinds a lab meets (no effect, one, two, parameters only, an error outside
/// the catalog; random magnitudes and pilots), calibrate on two nominal collections, diagnose
/// each case from the calibrated design without its labels (training on runs 1-4, holding out
/// 5-6), and score (verdicts and exact-set accuracy per kind and overall, the isolation matrix
/// of true against named effects, false alarms, accuracy against the effect's size in noise
/// units).
#[derive(Debug, Clone, clap::Args)]
pub struct GapBenchArgs {
    /// Cases to generate and diagnose.
    #[arg(long, default_value_t = 20)]
    cases: usize,
    /// Seed of the cases' effects, magnitudes, pilots and noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    fits: FitSettings,
    /// Nominal (effect-free) collections to calibrate on, each drawn with its own pilot and
    /// noise: the calibration's null is taken across them, so more draws estimate its 99th
    /// percentile better (2 to 32).
    #[arg(long, default_value_t = NOMINAL_DRAWS)]
    nominal_draws: usize,
    /// Fail (exit 4) when the exact-set accuracy is below this fraction.
    #[arg(long)]
    min_accuracy: Option<f64>,
    /// Remove one part of the diagnosis, to measure what it is worth: `refit-delta` (δ refitted
    /// on each case's training runs), `no-delta`, `no-stability` (one forward selection),
    /// `no-parametric-fit` (the calibration keeps the design's coefficients; δ and the nulls
    /// as usual).
    #[arg(long)]
    ablate: Option<String>,
    /// Also keep each case's diagnosis (`cases/case-NNN/diagnosis.json`, its `report.html`)
    /// and `labels.json`, to see why a case was missed.
    #[arg(long)]
    keep_diagnoses: bool,
    /// Also keep each case's six runs (`cases/case-NNN/run-0K/`) and the bench's calibration
    /// (`calibration/calibrated.toml`, `discrepancy.json`), so that a case can be diagnosed
    /// again by hand: `caudal diagnose OUT/cases/case-NNN --design
    /// OUT/calibration/calibrated.toml --train run-01 run-02 run-03 run-04 --test run-05 run-06`.
    #[arg(long)]
    keep_cases: bool,
    /// Output directory (gap-bench.json, results.csv, summary.md, accuracy.png, isolation.png).
    #[arg(long)]
    out: PathBuf,
}

/// The bench failed its stated accuracy.
#[derive(Debug, thiserror::Error)]
#[error("gap-bench: exact-set accuracy {accuracy:.2} is below the stated {min:.2}")]
pub struct BelowAccuracy {
    /// Measured.
    pub accuracy: f64,
    /// Stated.
    pub min: f64,
}

/// `caudal gap-bench`.
pub fn gap_bench(args: GapBenchArgs, out: &mut dyn Write) -> Result<()> {
    use caudal::study::bench::{Ablation, Settings};
    let ablate: Option<Ablation> = args
        .ablate
        .as_deref()
        .map(|a| a.parse().map_err(|e| anyhow::anyhow!("--ablate {e}")))
        .transpose()?;
    check_dir(&args.out)?;
    let design = Design::mcmastercarp();
    let (backend, line) = caudal::engine::Backend::select_for_replays(args.fits.backend, &design)?;
    eprintln!("parametric fit: {line}");
    let bench = caudal::study::bench::run(
        &Settings {
            cases: args.cases,
            seed: args.seed,
            nominal_draws: args.nominal_draws,
            ablate,
            backend: &backend,
            max_iter: args.fits.max_iter,
            drive: args.fits.drive,
            keep_diagnoses: args.keep_diagnoses,
            keep_cases: args.keep_cases,
        },
        &|line| eprintln!("{line}"),
    )?;
    let files = caudal::report::gap_bench::files(
        &bench,
        args.seed,
        ablate.map(Ablation::name),
        args.nominal_draws,
    )?;
    let summary = String::from_utf8_lossy(&files["summary.md"]).into_owned();
    write_named(&args.out, &files)?;
    write!(out, "{summary}")?;
    let accuracy = bench.accuracy();
    if let Some(min) = args.min_accuracy
        && accuracy < min
    {
        return Err(BelowAccuracy { accuracy, min }.into());
    }
    Ok(())
}

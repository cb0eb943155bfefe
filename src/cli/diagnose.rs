//! `caudal diagnose` and `caudal gap-bench`: the sim-to-real gap of a collection, measured in
//! the force domain against a frozen calibration (`ident::diagnose::force`).

use super::*;
use caudal::engine::BackendChoice;
use caudal::ident::diagnose::force::Diagnosis;
use caudal::ident::diagnose::pipeline::{DiagnoseRequest, Fits, calibrates, diagnose_collection};
use caudal::ident::replay::Drive;

/// Diagnose the sim-to-real gap of recorded runs in the force domain. From a design without a
/// `[calibration]` (or with `--calibrate`) the collection is taken as effect-free and
/// calibrates: the parametric fit, then the frozen discrepancy and the null distributions,
/// written beside `calibrated.toml`. From a calibrated design it diagnoses: which catalog
/// effect the runs need (or only a parametric shift, nothing, or something no catalog effect
/// explains), where the gap lies, and how far it shrinks on the held-out runs.
#[derive(Debug, Clone, clap::Args)]
pub struct DiagnoseArgs {
    /// A collection of runs.
    collection: PathBuf,
    /// The starting design: a calibrated.toml of an earlier calibration to diagnose from.
    /// Default: the built-in McMasterCarp (which calibrates).
    #[arg(long)]
    design: Option<PathBuf>,
    /// Runs to fit on (names); default: all but the test runs.
    #[arg(long, num_args = 1..)]
    train: Vec<String>,
    /// Runs to hold out (names); default: the last run.
    #[arg(long, num_args = 1..)]
    test: Vec<String>,
    /// Calibrate on this collection even though the design carries a calibration.
    #[arg(long)]
    calibrate: bool,
    #[command(flatten)]
    fits: FitSettings,
    /// Seed of the noise propagation and the bootstrap resamples.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output directory (diagnosis.json, calibrated.toml, discrepancy.json when calibrating,
    /// report.html, gap_map.png, motion_gap_map.png, overlay.png).
    #[arg(long)]
    out: PathBuf,
}

/// How a calibration's parametric fit runs: where its replays run, its output-error
/// iterations, and what drives the replayed fin.
#[derive(Debug, Clone, clap::Args)]
pub struct FitSettings {
    /// Where the parametric fit's replays run: auto, gpu or cpu.
    #[arg(long, default_value_t = BackendChoice::Auto, value_parser = super::backend_choices())]
    pub(super) backend: BackendChoice,
    /// Output-error iterations of the calibration's parametric fit.
    #[arg(long, default_value_t = 60)]
    pub(super) max_iter: usize,
    /// What drives the replayed fin in the parametric fit (as `caudal fit --drive`); the force
    /// residual always takes the tracked fin.
    #[arg(long, default_value_t = Drive::Fin, value_parser = super::drive_choices())]
    pub(super) drive: Drive,
}

/// `caudal diagnose`.
pub fn diagnose(args: DiagnoseArgs, out: &mut dyn Write) -> Result<()> {
    caudal::io::run::collection(&args.collection)?;
    check_dir(&args.out)?;
    let design = load_design(&args.design)?;
    let t0 = std::time::Instant::now();
    let progress = |s: &str| eprintln!("[{:6.1} s] {s}", t0.elapsed().as_secs_f64());
    // A backend (and a GPU) is opened only for a calibration's parametric fit.
    let backend = if calibrates(&design, args.calibrate) {
        let (backend, line) =
            caudal::engine::Backend::select_for_replays(args.fits.backend, &design)?;
        eprintln!("parametric fit: {line}");
        backend
    } else {
        caudal::engine::Backend::Cpu
    };
    let o = diagnose_collection(
        &DiagnoseRequest {
            collection: &args.collection,
            design: &design,
            train: &args.train,
            test: &args.test,
            calibrate: args.calibrate,
            fits: Fits {
                backend: &backend,
                max_iter: args.fits.max_iter,
                drive: args.fits.drive,
                parametric: true,
            },
            seed: args.seed,
            discrepancy: None,
        },
        &progress,
    )?;
    let files =
        caudal::report::diagnosis_report::directory(&o, &args.collection.display().to_string())?;
    let wrote = write_named(&args.out, &files)?;
    print_summary(&o.diagnosis, out)?;
    writeln!(out, "  wrote {wrote} in {:.1} s", o.wall_s)?;
    Ok(())
}

/// The verdict and the groups' table, for the terminal.
pub fn print_summary(d: &Diagnosis, out: &mut dyn Write) -> Result<()> {
    let v = &d.verdict;
    writeln!(out, "verdict: {} {:?}", v.kind, v.effects)?;
    writeln!(out, "  {}", v.words)?;
    for c in &v.cautions {
        writeln!(out, "  caution: {c}")?;
    }
    writeln!(
        out,
        "  group                  statistic   null 99%   frequency   shape"
    )?;
    for g in &d.groups {
        // A group with no null leaves no trace on these runs (wave drag at this Froude number).
        if g.null_p99.is_finite() {
            writeln!(
                out,
                "  {:<22} {:>9.3} {:>10.3} {:>11.2}   {}",
                g.name, g.statistic, g.null_p99, g.inclusion_frequency, g.shape
            )?;
        } else {
            writeln!(
                out,
                "  {:<22}   not observable on these runs (its load leaves no trace)",
                g.name
            )?;
        }
    }
    writeln!(
        out,
        "  parametric             {:>9.3} {:>10.3}   shift {:.1} prior std² (χ² 99 %: {:.1})",
        d.parametric[0], d.parametric[1], d.parametric[2], d.parametric[3]
    )?;
    let f = &d.shrinkage.force;
    writeln!(
        out,
        "  held-out force energy a row, before -> after: X {:.2} -> {:.2}, Y {:.2} -> {:.2}, N {:.2} -> {:.2}",
        f[0][0], f[0][1], f[1][0], f[1][1], f[2][0], f[2][1]
    )?;
    let w = &d.shrinkage.windowed;
    writeln!(
        out,
        "  held-out windowed NRMSE u, v, r: {:.3} {:.3} {:.3} -> {:.3} {:.3} {:.3}",
        w[0][0], w[1][0], w[2][0], w[0][1], w[1][1], w[2][1]
    )?;
    Ok(())
}

//! `caudal diagnose` and `caudal gap-bench`: the sim-to-real gap of a collection, measured in
//! the force domain against a frozen calibration (`ident::diagnose::force`).

use super::*;
use caudal::engine::BackendChoice;
use caudal::ident::diagnose::force::{self, CalibrationReport, Diagnosis, Options};
use caudal::ident::diagnose::pipeline::{Fits, calibration_of, discrepancy_of, load_split};
use caudal::ident::replay::{Drive, Recording};
use caudal::io::run::Run;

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
    let (tr, ho, noise) = load_split(&args.collection, &args.train, &args.test)?;
    let calibrating = args.calibrate || design.calibration.is_none();
    let what = args.collection.display().to_string();
    let (cal, delta, report, in_sample) = if calibrating {
        let (backend, line) =
            caudal::engine::Backend::select_for(args.fits.backend, &design.swimmer().transmission)?;
        eprintln!("parametric fit: {line}");
        let fits = Fits {
            backend: &backend,
            max_iter: args.fits.max_iter,
            drive: args.fits.drive,
        };
        let all: Vec<(Recording, Run)> = tr.iter().chain(&ho).cloned().collect();
        let (d, delta, report) = calibration_of(
            &design,
            &tr,
            &all,
            &vec![0; all.len()],
            &fits,
            args.seed,
            &progress,
        )?;
        (d, delta, Some(report), true)
    } else {
        let delta = discrepancy_of(&design)?;
        (design.clone(), delta, None, false)
    };
    progress("force-domain diagnosis");
    let opts = Options {
        seed: args.seed,
        ..Options::default()
    };
    let mut d =
        force::diagnose(&cal, &delta, &tr, &ho, &noise, opts).map_err(|e| anyhow::anyhow!(e))?;
    if in_sample {
        d.verdict.words = format!(
            "calibrated on these runs (the diagnosis below is in-sample): {}",
            d.verdict.words
        );
    }
    let wall = t0.elapsed().as_secs_f64();
    let names = |r: &[(Recording, Run)]| r.iter().map(|r| r.0.name.clone()).collect::<Vec<_>>();
    let (trn, hon) = (names(&tr), names(&ho));
    let hrec: Vec<Recording> = ho.iter().map(|(r, _)| r.clone()).collect();
    let mut files = outputs(&d, report.as_ref(), &hrec, (&trn, &hon), wall, &what)?;
    let mut cal_design = d.calibrated.clone();
    cal_design.name = format!("{}-calibrated", design.name.trim_end_matches("-calibrated"));
    if calibrating {
        cal_design = cal.clone();
        cal_design.name = format!("{}-calibrated", design.name.trim_end_matches("-calibrated"));
        files.insert(
            "discrepancy.json".into(),
            (serde_json::to_string_pretty(&delta)? + "\n").into_bytes(),
        );
    }
    files.insert(
        "calibrated.toml".to_string(),
        format!(
            "# {} by caudal diagnose on {what}: verdict {} {:?} (see diagnosis.json)\n{}",
            if calibrating {
                "Calibrated"
            } else {
                "Diagnosed"
            },
            d.verdict.kind,
            d.verdict.effects,
            cal_design.to_toml()
        )
        .into_bytes(),
    );
    let refs: BTreeMap<&str, Vec<u8>> =
        files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    write_dir_atomically(&args.out, &refs)?;
    print_summary(&d, out)?;
    writeln!(
        out,
        "  wrote {}/{{{}}} in {wall:.1} s",
        args.out.display(),
        files.keys().cloned().collect::<Vec<_>>().join(", ")
    )?;
    Ok(())
}

/// The files of a diagnosis' output directory, less calibrated.toml and discrepancy.json.
pub fn outputs(
    d: &Diagnosis,
    calibration: Option<&CalibrationReport>,
    heldout: &[Recording],
    runs: (&[String], &[String]),
    wall_s: f64,
    what: &str,
) -> Result<BTreeMap<String, Vec<u8>>> {
    use caudal::report::diagnosis_report as rd;
    let force_png = rd::force_map_png(
        &d.gap_map,
        &format!(
            "Force gap map of {what} (held out): share of each row's residual energy · energy a row"
        ),
    )?;
    let motion_png = rd::gap_map_png(
        &rd::cells(&d.motion.0, &d.motion.1),
        &format!(
            "Motion gap map of {what}: the calibrated model's free runs (share and x noise floor)"
        ),
    )?;
    let overlay = heldout.first().and_then(|h| rd::overlay_png(d, h));
    let mut files = BTreeMap::new();
    files.insert(
        "diagnosis.json".to_string(),
        (serde_json::to_string_pretty(&rd::json(d, calibration, runs, wall_s))? + "\n")
            .into_bytes(),
    );
    files.insert(
        "report.html".to_string(),
        rd::html(
            d,
            &force_png,
            &motion_png,
            overlay.as_deref(),
            &format!("caudal diagnose: {what}"),
        )
        .into_bytes(),
    );
    files.insert("gap_map.png".to_string(), force_png);
    files.insert("motion_gap_map.png".to_string(), motion_png);
    if let Some(o) = overlay {
        files.insert("overlay.png".to_string(), o);
    }
    Ok(files)
}

/// The verdict and the groups' table, for the terminal.
pub fn print_summary(d: &Diagnosis, out: &mut dyn Write) -> Result<()> {
    let v = &d.verdict;
    writeln!(out, "verdict: {} {:?}", v.kind, v.effects)?;
    writeln!(out, "  {}", v.words)?;
    writeln!(
        out,
        "  group                  statistic   null 99%   frequency   shape"
    )?;
    for g in &d.groups {
        writeln!(
            out,
            "  {:<22} {:>9.3} {:>10.3} {:>11.2}   {}",
            g.name, g.statistic, g.null_p99, g.inclusion_frequency, g.shape
        )?;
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

//! `caudal fit`: hydrodynamic coefficients fitted to recorded runs, held-out runs predicted.

use super::*;
use caudal::engine::BackendChoice;
use caudal::ident::replay::Drive;

/// Fit hydrodynamic coefficients to recorded runs: equation error as a bounded least squares
/// (Clarabel QP), then output error over whole training runs; reports NRMSE per channel on
/// training and held-out runs and writes the fitted design and fit.json.
#[derive(Debug, Clone, clap::Args)]
pub struct FitArgs {
    /// A collection of runs.
    collection: PathBuf,
    /// The starting design. Default: the built-in McMasterCarp.
    #[arg(long)]
    design: Option<PathBuf>,
    /// Runs to fit on (names); default: all but the test runs.
    #[arg(long, num_args = 1..)]
    train: Vec<String>,
    /// Runs to hold out (names); default: the last run.
    #[arg(long, num_args = 1..)]
    test: Vec<String>,
    /// Coefficients to fit (design keys, comma-separated). Default, what to fit first: the
    /// body's axial and cross-flow drag scales, the caudal fin's lift-slope scale and the sway
    /// and yaw added-mass scales. Not by default: added_mass.scale.surge (a near-steady surge
    /// barely excites it) and pectoral_fins.cd0 (in straight swimming it acts like u², as the
    /// axial drag does, so the two cannot be told apart). Any key of caudal fit's list may be
    /// given.
    #[arg(long, value_delimiter = ',')]
    free: Vec<String>,
    /// Where the output-error replays run: auto, gpu or cpu.
    #[arg(long, default_value_t = BackendChoice::Auto, value_parser = super::backend_choices())]
    backend: BackendChoice,
    /// Validation windows (s): beside the free-running replay of each held-out run, its replay
    /// in windows of this length, each re-initialised from the recorded state (multiple
    /// shooting), which shows the local dynamics without the heading drift of a whole open-loop
    /// run. Default: 3 s, between two and three tail beats.
    #[arg(long, default_value_t = 3.0, allow_negative_numbers = true, value_parser = finite(0.1, 1e4))]
    window_s: f64,
    /// Fit the output error on those windows, each re-initialised from the recorded state
    /// (multiple shooting), instead of on whole free-running replays.
    #[arg(long)]
    shooting: bool,
    /// Paired runs: a collection of the same runs (same names, same pilot programme) recorded
    /// without the change under study (no tether, the pump off). The starting design's
    /// residual on each of them is subtracted from its twin before fitting, so that what the
    /// model misses in every run is not fitted into the coefficients. Start from a design
    /// calibrated on that collection, free only the change's coefficients, and add
    /// --shooting (the residuals then compare like states).
    #[arg(long)]
    reference: Option<PathBuf>,
    /// The design replayed on the --reference twins (default: --design). It must model the
    /// unchanged swimmer: when the change's coefficient cannot start at "off" (a stall angle,
    /// a lag), give the calibrated design without the effect here.
    #[arg(long, requires = "reference")]
    reference_design: Option<PathBuf>,
    /// Fit and hold out each run (and its twin in --reference) only from this time on (s
    /// from its first frame): the coast of a swim-then-coast run, whose deceleration reads
    /// the body's drag without the fin's thrust.
    #[arg(long, allow_negative_numbers = true, value_parser = finite(0.0, 1e5))]
    from_s: Option<f64>,
    /// The channels the fit compares, comma-separated (u, v, r). A straight coast's sway and
    /// yaw barely vary, so their normalised errors are mostly noise: fit a coast on u.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [Channel::U, Channel::V, Channel::R])]
    channels: Vec<Channel>,
    /// What drives the replayed fin, in both stages and the reports: its tracked pitch and
    /// heave (fin), the tracked tail plate through the design's identified transmission
    /// (tail-plate), or the logged commands through the design's transmission (commands: the
    /// fin the model's servo and tail would make, free of the tracking noise, for runs whose
    /// fin markers were not tracked or a design whose transmission is itself being judged).
    #[arg(long, default_value_t = Drive::Fin, value_parser = super::drive_choices())]
    drive: Drive,
    /// Output-error iterations per start (0 skips the stage).
    #[arg(long, default_value_t = 60)]
    max_iter: usize,
    /// The fitted design file to write.
    #[arg(long)]
    out: PathBuf,
}

/// A velocity channel the fit compares.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Channel {
    /// Surge.
    U,
    /// Sway.
    V,
    /// Yaw rate.
    R,
}

/// `caudal fit`.
pub fn fit(args: FitArgs, out: &mut dyn Write) -> Result<()> {
    let FitArgs {
        collection,
        design,
        train,
        test,
        free,
        window_s,
        shooting,
        reference,
        reference_design,
        from_s,
        channels,
        drive,
        max_iter,
        backend,
        out: out_path,
    } = args;
    // Every input and output path is checked before any work (and before a GPU is opened).
    caudal::io::run::collection(&collection)?;
    if let Some(r) = &reference {
        caudal::io::run::collection(r)?;
    }
    let dir = out_path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    let stem = out_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or("fitted".into());
    let file = out_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or("fitted.toml".into());
    let names = [
        file.clone(),
        format!("{stem}.fit.json"),
        format!("{stem}.heldout.png"),
    ];
    for n in &names {
        check_file(&dir.join(n))?;
    }
    let d = load_design(&design)?;
    let reference_design = match &reference_design {
        Some(_) => Some(load_design(&reference_design)?),
        None => None,
    };
    if reference.is_some() && reference_design.is_none() {
        // The twins' residual is the starting design's: an effect it already carries is then
        // taken to be in the nominal runs too, which biases its estimate (on the tank's flume a
        // sideslip fitted from 0.5 with the residual at 0.5 reads 1.29 of its equivalent, from 0
        // 1.01).
        for name in free.iter().filter(|n| n.starts_with("effects.")) {
            let start = caudal::design::keys::key(name).ok().and_then(|k| k.get(&d));
            if let Some(v) = start.filter(|v| *v != 0.0) {
                eprintln!(
                    "note: --reference: the twins' residual is taken from --design, where {name} = {v}; \
                     if that is the change under study, start it at 0 or give the design without it as --reference-design"
                );
            }
        }
    }
    let (fit_backend, line) = Backend::select_for_replays(backend, &d)?;
    eprintln!("output-error stage: {line}");
    let o = caudal::ident::fit::fit_collection(&caudal::ident::fit::FitRequest {
        collection: &collection,
        design: &d,
        train: &train,
        test: &test,
        free: &free,
        max_iter,
        backend: &fit_backend,
        window_s,
        shooting,
        reference: reference.as_deref(),
        reference_design: reference_design.as_ref(),
        from_s,
        channels: [Channel::U, Channel::V, Channel::R].map(|c| channels.contains(&c)),
        drive,
    })?;
    let mut files = vec![
        (
            file,
            format!(
                "# Fitted by caudal fit on {} (see {stem}.fit.json)\n{}",
                collection.display(),
                o.fitted.to_toml()
            )
            .into_bytes(),
        ),
        (names[1].clone(), o.report.to_json().into_bytes()),
    ];
    if let Some((h, sims)) = &o.overlay {
        let refs: Vec<(&str, &caudal::ident::replay::Replayed)> =
            sims.iter().map(|(n, r)| (n.as_str(), r)).collect();
        let png = caudal::report::figures::overlay_png(
            &format!(
                "held-out {}: recorded, nominal and fitted (fig. 5-16)",
                h.name
            ),
            h,
            &refs,
        )?;
        files.push((names[2].clone(), png));
    }
    write_files_atomically(&dir, &files)?;
    writeln!(
        out,
        "fit of {} on {} ({} equations; Clarabel {}; output error {} iterations) in {:.1} s",
        d.name,
        o.report.train_runs.join(", "),
        o.qp.equations,
        o.qp.status,
        o.output_error.1,
        o.report.wall_s
    )?;
    writeln!(
        out,
        "  coefficient                  estimate ± std (residual autocorrelation {:.2}: variances x{:.1})",
        o.report.uncertainty.residual_lag1_autocorrelation,
        o.report.uncertainty.autocorrelation_inflation
    )?;
    for (j, (c, v)) in o.free.iter().zip(&o.theta).enumerate() {
        let e = &o.qp.free[c.name];
        writeln!(
            out,
            "  {:<28} {:>9.4} ± {:<8.4}{}  (QP {:>9.4} ± {:.4}){}",
            c.name,
            v,
            o.report.uncertainty.std[j],
            o.report.uncertainty.at_bound[j]
                .as_deref()
                .map_or(String::new(), |b| format!(" at its {b} bound")),
            e.value,
            e.std,
            e.note
                .as_ref()
                .map_or(String::new(), |n| format!("  QP: {n}"))
        )?;
    }
    if o.report.directions.len() > 1 {
        writeln!(
            out,
            "  what the training runs determine (coefficients in their scale units, strongest first):"
        )?;
        for d in &o.report.directions {
            if d.determined {
                writeln!(
                    out,
                    "    determined     {:>8.1e}  {}",
                    d.relative_sensitivity,
                    d.statement()
                )?;
            } else {
                writeln!(
                    out,
                    "    NOT determined {:>8.1e}  {}  (the runs barely change the fit along it: its estimate there is not to be trusted)",
                    d.relative_sensitivity,
                    d.describe(),
                )?;
            }
        }
    }
    if !o.report.profiles.is_empty() {
        writeln!(
            out,
            "  95 % profile-likelihood intervals of the least certain (others refitted at each point):"
        )?;
        for p in &o.report.profiles {
            writeln!(out, "    {:<28} {}", p.coefficient, p.describe())?;
        }
    }
    writeln!(
        out,
        "  held-out NRMSE ({}):   u      v      r      psi    x      y",
        o.report.heldout_runs.join(", ")
    )?;
    nrmse_rows(&o.heldout, out)?;
    writeln!(
        out,
        "  held-out NRMSE in {window_s} s windows re-initialised from the recording:"
    )?;
    nrmse_rows(&o.heldout_windowed, out)?;
    writeln!(
        out,
        "  wrote {} and {stem}.fit.json, {stem}.heldout.png beside it",
        out_path.display()
    )?;
    Ok(())
}

/// One line per stage of NRMSE in the order of [`caudal::ident::replay::CHANNELS`].
fn nrmse_rows(rows: &[(&'static str, BTreeMap<String, f64>)], out: &mut dyn Write) -> Result<()> {
    for (name, m) in rows {
        writeln!(
            out,
            "    {name:<14} {}",
            caudal::ident::replay::CHANNELS
                .iter()
                .map(|c| format!("{:>6.3}", m[*c]))
                .collect::<Vec<_>>()
                .join(" ")
        )?;
    }
    Ok(())
}

//! The commands on recorded runs: `caudal track`, `caudal identify volterra`, `caudal replay`
//! and `caudal fit`.

use super::*;
use caudal::engine::BackendChoice;
use caudal::ident::replay::Drive;
use caudal::io::run::run_files;

/// Turn a recorded run's marker blobs (or its frames) into kinematics, as thesis chapters
/// 4-5 do: writes kinematics.csv, derived.csv (u, v, r and their rates), markers.csv,
/// tracking.png and track.json into a new run directory.
#[derive(Debug, Clone, clap::Args)]
pub struct TrackArgs {
    /// The run directory (run.toml, camera.toml, markers.csv or frames/).
    run: PathBuf,
    /// Find the blobs in frames/ (Otsu, connected components) instead of reading markers.csv.
    #[arg(long)]
    from_frames: bool,
    /// The camera's i y at the first frame (m); the LEDs give it only to a multiple of
    /// their spacing. Default: the first frame's camera position is put in [0, spacing).
    #[arg(long, value_parser = finite(-1e3, 1e3))]
    camera_y0_m: Option<f64>,
    /// Output directory. Default: results/track-<run name>/.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `caudal track`.
pub fn track(args: TrackArgs, out: &mut dyn Write) -> Result<()> {
    let TrackArgs {
        run,
        from_frames,
        camera_y0_m,
        out: out_dir,
    } = args;
    if let Some(d) = &out_dir {
        check_dir(d)?;
    }
    let settings = caudal::track::TrackSettings {
        camera_y0_m,
        ..Default::default()
    };
    let o = caudal::track::track_run(&run, from_frames, &settings)?;
    let dir = out_dir.unwrap_or_else(|| PathBuf::from(format!("results/track-{}", o.meta.name)));
    let png = caudal::report::figures::tracking_png(&o)?;
    let report = serde_json::json!({
        "run": run.display().to_string(),
        "blobs_from": if o.from_frames { "frames" } else { "markers.csv" },
        "report": o.tracked.report,
        "rms_against_recorded": o.against_recorded.as_ref().map(|v| v.iter().cloned().collect::<BTreeMap<String, f64>>()),
    });
    let rig = Some((&o.camera, o.blobs.as_slice()));
    let mut files: BTreeMap<&str, Vec<u8>> =
        run_files(&o.meta, &o.kinematics, rig).into_iter().collect();
    files.insert("derived.csv", o.derived.kinematics.to_csv().into_bytes());
    files.insert("tracking.png", png);
    files.insert(
        "track.json",
        (serde_json::to_string_pretty(&report)? + "\n").into_bytes(),
    );
    write_dir_atomically(&dir, &files)?;
    let r = &o.tracked.report;
    writeln!(
        out,
        "tracked {} ({} blobs from {}): {} frames, {} dropped, {} rejected (ambiguous labelling), {} partial, {} without a tank LED",
        o.meta.name,
        o.blobs.len(),
        if o.from_frames {
            "frames/"
        } else {
            "markers.csv"
        },
        r.frames,
        r.dropped,
        r.rejected,
        r.partial,
        r.no_led
    )?;
    writeln!(
        out,
        "  scale check: marker 2-3 distance / known = {:.4} (5-95 %: {:.4}-{:.4})",
        r.scale_ratio_2_3, r.scale_ratio_2_3_p5_p95[0], r.scale_ratio_2_3_p5_p95[1]
    )?;
    writeln!(
        out,
        "  camera i y at the first frame {:.4} m ({})",
        r.camera_y0_m,
        if r.camera_y0_given {
            "from --camera-y0-m"
        } else {
            "assumed in [0, LED spacing): pass --camera-y0-m for the absolute position"
        }
    )?;
    if let Some(e) = &o.against_recorded {
        writeln!(
            out,
            "  rms difference from the run's own kinematics.csv (frames measured in full):"
        )?;
        for (name, v) in e {
            writeln!(out, "    {name:<13} {v:.3e}")?;
        }
    }
    writeln!(
        out,
        "  wrote {}/{{run.toml, camera.toml, markers.csv, kinematics.csv, derived.csv, tracking.png, track.json}}",
        dir.display()
    )?;
    Ok(())
}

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

/// Simulate a recorded run from its recorded initial state, driven by its recorded fin
/// motion, tail plate motion or commands; writes the simulated run, an overlay plot of
/// recorded against simulated x, y, ψ, u, v, r (thesis fig. 5-16) and the NRMSE per channel.
#[derive(Debug, Clone, clap::Args)]
pub struct ReplayArgs {
    /// The recorded run.
    run: PathBuf,
    /// Design file. Default: the built-in McMasterCarp.
    #[arg(long)]
    design: Option<PathBuf>,
    /// fin, tail-plate (through the design's identified transmission) or commands.
    #[arg(long, default_value_t = Drive::Fin, value_parser = super::drive_choices())]
    drive: Drive,
    /// All six degrees of freedom (default: planar, as in the tank).
    #[arg(long)]
    six_dof: bool,
    /// Replay in windows of this length (s), each re-initialised from the recorded state
    /// (multiple shooting: the local dynamics without the heading drift of a whole open-loop
    /// run). Default: one free-running replay of the whole run.
    #[arg(long, value_parser = finite(0.1, 1e4))]
    window_s: Option<f64>,
    /// Output directory. Default: results/replay-<run name>/.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// `caudal replay`.
pub fn replay(args: ReplayArgs, out: &mut dyn Write) -> Result<()> {
    let ReplayArgs {
        run,
        design,
        drive,
        six_dof,
        window_s,
        out: out_dir,
    } = args;
    use caudal::ident::replay::{self, Recording};
    if let Some(d) = &out_dir {
        check_dir(d)?;
    }
    let d = load_design(&design)?;
    let drive_k = drive;
    let drive = drive.name();
    let r = caudal::io::run::Run::load(&run)?;
    let rec = Recording::standard(&r)?;
    let sw = d.swimmer();
    let (sw, inputs) = replay::prepare(&sw, &rec, drive_k, d.caudal_fin.hc_x_m)?;
    let mode = if six_dof { Mode::SixDof } else { Mode::Planar };
    let steps = replay::steps_per_frame(&rec);
    let rp = match window_s {
        None => replay::replay(&sw, &inputs, &rec, mode, steps),
        Some(w) => replay::replay_windowed(
            &sw,
            &inputs,
            &rec,
            mode,
            steps,
            ((w / rec.period_s).round() as usize).max(2),
        ),
    };
    let e = rp.nrmse(&rec);
    let dir = out_dir.unwrap_or_else(|| PathBuf::from(format!("results/replay-{}", r.meta.name)));
    let png = caudal::report::figures::overlay_png(
        &format!(
            "{}: recorded and replayed ({} drive, design {})",
            r.meta.name, drive, d.name
        ),
        &rec,
        &[("simulated", &rp)],
    )?;
    let mut meta = r.meta.clone();
    meta.name = format!("{}-replay", r.meta.name);
    meta.design = Some(d.name.clone());
    meta.notes = Some(format!(
        "replay of {} by caudal {} ({drive} drive)",
        r.meta.name,
        env!("CARGO_PKG_VERSION")
    ));
    let json = serde_json::json!({
        "run": run.display().to_string(), "design": d.name, "drive": drive, "mode": if six_dof { "6dof" } else { "planar" }, "window_s": window_s,
        "nrmse": replay::CHANNELS.iter().zip(e).map(|(c, v)| (c.to_string(), v)).collect::<BTreeMap<String, f64>>(),
        "failure": rp.failure,
    });
    let kinematics = replay::kinematics(&rp, &rec, &sw, &inputs, mode);
    let mut files: BTreeMap<&str, Vec<u8>> =
        run_files(&meta, &kinematics, None).into_iter().collect();
    files.insert("overlay.png", png);
    files.insert(
        "replay.json",
        (serde_json::to_string_pretty(&json)? + "\n").into_bytes(),
    );
    write_dir_atomically(&dir, &files)?;
    writeln!(
        out,
        "replayed {} with {} ({drive} drive, {}): NRMSE per channel",
        r.meta.name,
        d.name,
        if six_dof { "6-DOF" } else { "planar" }
    )?;
    for (c, v) in replay::CHANNELS.iter().zip(e) {
        writeln!(out, "  {c:<4} {v:.3}")?;
    }
    writeln!(
        out,
        "  wrote {}/{{run.toml, kinematics.csv, overlay.png, replay.json}}",
        dir.display()
    )?;
    if let Some(f) = &rp.failure {
        // The replayed frames before the failing step are written (replay.json says where it
        // stopped); nothing after it.
        writeln!(out, "  STOPPED EARLY {f}")?;
        return Err(crate::cli::exit::Diverged {
            what: format!("the replay of {}", r.meta.name),
            why: f.clone(),
        }
        .into());
    }
    Ok(())
}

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
    #[arg(long, default_value_t = 3.0, value_parser = finite(0.1, 1e4))]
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
    #[arg(long, value_parser = finite(0.0, 1e5))]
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
        // taken to be in the nominal runs too (measured on the tank's flume: a sideslip fitted
        // from 0.5 with the residual at 0.5 read 1.29 of its equivalent, from 0 1.01).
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
    let (fit_backend, line) = Backend::select_for(backend, &d.swimmer().transmission)?;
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
        o.runs.0.join(", "),
        o.qp.equations,
        o.qp.status,
        o.output_error.1,
        o.wall_s
    )?;
    writeln!(
        out,
        "  coefficient                  estimate ± std (residual autocorrelation {:.2}: variances x{:.1})",
        o.uncertainty.residual_lag1_autocorrelation, o.uncertainty.autocorrelation_inflation
    )?;
    for (j, (c, v)) in o.free.iter().zip(&o.theta).enumerate() {
        let e = &o.qp.free[c.name];
        writeln!(
            out,
            "  {:<28} {:>9.4} ± {:<8.4}{}  (QP {:>9.4} ± {:.4}){}",
            c.name,
            v,
            o.uncertainty.std[j],
            o.uncertainty.at_bound[j]
                .as_deref()
                .map_or(String::new(), |b| format!(" at its {b} bound")),
            e.value,
            e.std,
            e.note
                .as_ref()
                .map_or(String::new(), |n| format!("  QP: {n}"))
        )?;
    }
    if o.directions.len() > 1 {
        writeln!(
            out,
            "  what the training runs determine (coefficients in their scale units, strongest first):"
        )?;
        for d in &o.directions {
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
                    "    NOT determined {:>8.1e}  {}  (held near the nominal design by the weak prior)",
                    d.relative_sensitivity,
                    d.describe(),
                )?;
            }
        }
    }
    if !o.profiles.is_empty() {
        writeln!(
            out,
            "  95 % profile-likelihood intervals of the least certain (others refitted at each point):"
        )?;
        for p in &o.profiles {
            writeln!(out, "    {:<28} {}", p.coefficient, p.describe())?;
        }
    }
    writeln!(
        out,
        "  held-out NRMSE ({}):   u      v      r      psi    x      y",
        o.runs.1.join(", ")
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

//! `caudal replay`: a recorded run simulated from its recorded start and drive.

use super::*;
use caudal::ident::replay::Drive;
use caudal::io::run::run_files;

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
    #[arg(long, allow_negative_numbers = true, value_parser = finite(0.1, 1e4))]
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
    let (sw, inputs) = replay::prepare(&sw, &rec, drive_k, replay::FinStations::of(&d))?;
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

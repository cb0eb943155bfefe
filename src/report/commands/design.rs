//! `caudal inspect` and `caudal simulate`.

use super::*;

/// Print a design's derived quantities: volume, mass, centres of mass and buoyancy, inertia,
/// the 6x6 added-mass matrix and each fin's planform and lift slope.
#[derive(Debug, Clone, clap::Args)]
pub struct InspectArgs {
    /// Design file (TOML). Default: the built-in McMasterCarp (designs/mcmastercarp.toml).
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

/// Simulate one swimmer from rest and write a swimmer-run/1 run, summary.json and a plot.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// Design file (TOML). Default: the built-in McMasterCarp.
    design: Option<PathBuf>,
    /// Tail beat frequency (Hz). Default: the design's [tail] freq_hz.
    #[arg(long)]
    freq_hz: Option<f64>,
    /// Tail plate amplitude (deg). Default: the design's [tail] amp_deg.
    #[arg(long)]
    amp_deg: Option<f64>,
    /// Tail plate bias (deg). Positive bends the tail towards port (−b y), so the swimmer
    /// turns to port (negative yaw rate). Default: the design's [tail] bias_deg.
    #[arg(long)]
    bias_deg: Option<f64>,
    /// Simulated time (s).
    #[arg(long, default_value_t = 30.0)]
    duration_s: f64,
    /// RK4 step (s); rounded down so whole steps span a frame.
    #[arg(long, default_value_t = 0.002)]
    dt_s: f64,
    /// Output frame rate (Hz).
    #[arg(long, default_value_t = 30.0)]
    frame_rate_hz: f64,
    /// Hold heave, roll and pitch (surge, sway and yaw only), as in the thesis' tank.
    #[arg(long)]
    planar: bool,
    /// Initial heading (deg from i x).
    #[arg(long, default_value_t = 0.0)]
    heading_deg: f64,
    /// Output run directory (replaced atomically).
    #[arg(long)]
    out: PathBuf,
}

/// `caudal simulate`.
pub fn simulate(args: SimulateArgs, out: &mut dyn Write) -> Result<()> {
    let SimulateArgs {
        design,
        freq_hz,
        amp_deg,
        bias_deg,
        duration_s,
        dt_s,
        frame_rate_hz,
        planar,
        heading_deg,
        out: out_dir,
    } = args;
    let d = load_design(&design)?;
    let mut inputs = d.default_inputs();
    if let Some(f) = freq_hz {
        check("freq-hz", f, 0.0, 20.0)?;
        inputs.tail.freq_hz = f;
    }
    if let Some(a) = amp_deg {
        check("amp-deg", a, 0.0, 80.0)?;
        inputs.tail.amp_rad = a.to_radians();
    }
    if let Some(b) = bias_deg {
        check("bias-deg", b, -80.0, 80.0)?;
        inputs.tail.bias_rad = b.to_radians();
    }
    d.swimmer()
        .transmission
        .check(&inputs.tail, d.tail_length_m())
        .map_err(|m| anyhow::anyhow!("--amp-deg/--bias-deg: {m}"))?;
    check("duration-s", duration_s, 1e-3, 1e5)?;
    check("dt-s", dt_s, 1e-6, 0.1)?;
    check("frame-rate-hz", frame_rate_hz, 0.1, 1e4)?;
    let mut initial = rest_state();
    initial[crate::model::swimmer::idx::PSI] = heading_deg.to_radians();
    let cfg = SimConfig {
        duration_s,
        dt_s,
        frame_rate_hz,
        mode: if planar { Mode::Planar } else { Mode::SixDof },
        inputs,
        initial,
    };
    let sw = d.swimmer();
    let started = std::time::Instant::now();
    let tr = run_simulation(&sw, &cfg);
    let wall = started.elapsed().as_secs_f64();
    let summary = summarize(&d, &sw, &cfg, &tr);
    let name = out_dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    let run = to_run(&d, &sw, &cfg, &tr, &name);
    let title = format!(
        "{}: {:.3} Hz, amplitude {:.2}°, bias {:.2}° ({})",
        d.name,
        cfg.inputs.tail.freq_hz,
        cfg.inputs.tail.amp_rad.to_degrees(),
        cfg.inputs.tail.bias_rad.to_degrees(),
        summary.mode
    );
    let png = crate::report::plot::trajectory_png(&tr, &title)?;
    let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
    files.insert("run.toml", run.meta.to_toml().into_bytes());
    files.insert("kinematics.csv", run.kinematics.to_csv().into_bytes());
    files.insert(
        "summary.json",
        (serde_json::to_string_pretty(&summary)? + "\n").into_bytes(),
    );
    files.insert("trajectory.png", png);
    write_dir_atomically(&out_dir, &files)
        .with_context(|| format!("writing {}", out_dir.display()))?;
    print_summary(&summary, &out_dir, wall, out)?;
    Ok(())
}

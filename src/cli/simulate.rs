//! `caudal simulate`: one swimmer from rest, written as a swimmer-run/1 run with its summary and plot.

use super::*;

/// Simulate one swimmer from rest and write a swimmer-run/1 run, summary.json and a plot.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// Design file (TOML). Default: the built-in McMasterCarp.
    design: Option<PathBuf>,
    /// Tail beat frequency (Hz). Default: the design's [tail] freq_hz.
    #[arg(long, allow_negative_numbers = true, value_parser = finite(0.0, 20.0))]
    freq_hz: Option<f64>,
    /// Tail plate amplitude (deg). Default: the design's [tail] amp_deg.
    #[arg(long, allow_negative_numbers = true, value_parser = finite(0.0, 80.0))]
    amp_deg: Option<f64>,
    /// Tail plate bias (deg). Positive bends the tail towards port (−b y), so the swimmer
    /// turns to port (negative yaw rate). Default: the design's [tail] bias_deg.
    #[arg(long, allow_negative_numbers = true, value_parser = finite(-80.0, 80.0))]
    bias_deg: Option<f64>,
    /// Simulated time (s).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true, value_parser = finite(1e-3, 1e5))]
    duration_s: f64,
    /// RK4 step (s, default 0.002); rounded down so whole steps span a frame (and said so when
    /// a given step is changed).
    #[arg(long, allow_negative_numbers = true, value_parser = finite(1e-6, 0.1))]
    dt_s: Option<f64>,
    /// Output frame rate (Hz).
    #[arg(long, default_value_t = 30.0, allow_negative_numbers = true, value_parser = finite(0.1, 1e4))]
    frame_rate_hz: f64,
    /// Hold heave, roll and pitch (surge, sway and yaw only), as in the thesis' tank.
    #[arg(long)]
    planar: bool,
    /// Initial heading (deg from i x).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = finite(-360.0, 360.0))]
    heading_deg: f64,
    /// Output run directory: new, empty, or one caudal wrote (replaced atomically).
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
    check_dir(&out_dir)?;
    let given_dt = dt_s.is_some();
    let dt_s = dt_s.unwrap_or(0.002);
    let d = load_design(&design)?;
    let cfg = caudal::engine::simulate::SimRequest {
        freq_hz,
        amp_deg,
        bias_deg,
        duration_s,
        dt_s,
        frame_rate_hz,
        mode: if planar { Mode::Planar } else { Mode::SixDof },
        heading_deg,
    }
    .config(&d)
    .map_err(|m| {
        // The library names the field (`amp_deg/bias_deg: ...`); the command line, its flags.
        let (field, rest) = m.split_at(m.find([' ', ':']).unwrap_or(0));
        anyhow::anyhow!("--{}{rest}", field.replace('_', "-").replace('/', "/--"))
    })?;
    let (_, dt_used) = cfg.steps_per_frame();
    if given_dt && (dt_used - dt_s).abs() > 1e-9 * dt_s {
        eprintln!(
            "note: --dt-s {dt_s} does not divide the frame period 1/{frame_rate_hz} s: stepping at {dt_used:.6} s, the largest step that does"
        );
    }
    let sw = d.swimmer();
    let started = std::time::Instant::now();
    let tr = run_simulation(&sw, &cfg);
    let wall = started.elapsed().as_secs_f64();
    let summary = summarize(&d, &sw, &cfg, &tr);
    if let Some(f) = &summary.failure {
        // Nothing past the divergence is written as if it were a result: the summary says
        // where and why, and there is no trajectory.
        let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
        files.insert(
            "summary.json",
            (serde_json::to_string_pretty(&summary)? + "\n").into_bytes(),
        );
        write_dir_atomically(&out_dir, &files)?;
        writeln!(
            out,
            "{} ({}): STOPPED {f}; no trajectory written, only {}/summary.json (a smaller --dt-s, or a design nearer the prototype, may keep it in the model's domain)",
            summary.design,
            summary.mode,
            out_dir.display()
        )?;
        return Err(crate::cli::exit::Diverged {
            what: format!("the simulation of {}", summary.design),
            why: f.clone(),
        }
        .into());
    }
    for w in validity_warnings(&summary, &d) {
        eprintln!("warning: {w}");
    }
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
    let png = caudal::report::plot::trajectory_png(&tr, &title)?;
    let mut files: BTreeMap<&str, Vec<u8>> = run.files().into_iter().collect();
    files.insert(
        "summary.json",
        (serde_json::to_string_pretty(&summary)? + "\n").into_bytes(),
    );
    files.insert("trajectory.png", png);
    write_dir_atomically(&out_dir, &files)?;
    print_summary(&summary, &out_dir, wall, out)?;
    Ok(())
}

/// Where a result lies outside the conditions the quasi-steady model of chapter 3 is meant for.
fn validity_warnings(s: &caudal::engine::simulate::Summary, d: &Design) -> Vec<String> {
    let mut w = Vec::new();
    let u = s.steady_surge_speed_m_s;
    if !(u.is_finite() && u > 0.0) {
        return w;
    }
    let st = s.strouhal_conventional;
    if st.is_finite() && !(0.1..=1.0).contains(&st) {
        w.push(format!(
            "Strouhal number 2fH/U = {st:.3} is outside 0.1-1, where flapping-foil propulsion is studied and the quasi-steady fin model is meant to hold"
        ));
    }
    let re = s.reynolds_length;
    if re.is_finite() && !(5e3..=5e6).contains(&re) {
        w.push(format!(
            "body Reynolds number {re:.3e} is outside 5e3-5e6, the range of the model's drag coefficients"
        ));
    }
    // Reduced frequency k = ωc/(2U) of the caudal fin: quasi-steady lift needs k well below 1.
    let c = d.caudal_planform().mac_m();
    let k = std::f64::consts::PI * s.freq_hz * c / u;
    if k > 1.0 {
        w.push(format!(
            "reduced frequency πfc/U = {k:.2} of the caudal fin is above 1: the wake's lag, which the quasi-steady model omits, dominates"
        ));
    }
    w
}

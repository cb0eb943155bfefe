//! The caudal command line: parse, call the library, print.

use anyhow::{Context, Result, bail};
use caudal::engine::Backend;
use caudal::io::output::write_dir_atomically;
use caudal::design::Design;
use caudal::model::swimmer::Mode;
use caudal::engine::record::to_run;
use caudal::engine::simulate::{SimConfig, rest_state, simulate, summarize};
use clap::{Parser, Subcommand};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Design, simulate and identify compliant thunniform swimmers (Wahab 2008).
#[derive(Parser)]
#[command(name = "caudal", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a design's derived quantities: volume, mass, centres of mass and buoyancy, inertia,
    /// the 6x6 added-mass matrix and each fin's planform and lift slope.
    Inspect {
        /// Design file (TOML). Default: the built-in McMasterCarp (designs/mcmastercarp.toml).
        design: Option<PathBuf>,
        /// Print one JSON object (SI units, `added_mass` as six rows of six).
        #[arg(long)]
        json: bool,
    },
    /// Simulate one swimmer from rest and write a swimmer-run/1 run, summary.json and a plot.
    Simulate {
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
    },
    /// Sweep caudal fin aspect ratio against sweep angle (and any other design axis): every
    /// combination simulated as one batch; writes results.csv, summary.json and heatmaps.
    Sweep {
        /// Sweep file (TOML). Default: the built-in designs/sweep-ar-sweep.toml.
        sweep: Option<PathBuf>,
        /// auto (a GPU adapter if one opens, a software Vulkan driver included, else the CPU),
        /// gpu or cpu.
        #[arg(long, default_value = "auto")]
        backend: String,
        /// Output directory. Default: results/<name>/ (results/<name>-shard-I-of-N/ for a shard).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Run only shard I of N (0-based I): the instances whose number is I modulo N.
        #[arg(long)]
        shard: Option<String>,
        /// Also write the trajectories of these instances (comma-separated numbers from
        /// results.csv) as runs under runs/instance-N/, simulated by the f64 CPU reference.
        #[arg(long, value_delimiter = ',')]
        trajectories: Vec<usize>,
    },
    /// Instance-steps per second of the batch runner on McMasterCarp variants (planar RK4).
    Bench {
        /// auto (both side by side when a GPU adapter opens), gpu or cpu.
        #[arg(long, default_value = "auto")]
        backend: String,
        /// Instances (each with its own caudal fin aspect ratio).
        #[arg(long, default_value_t = 256)]
        instances: usize,
        /// RK4 steps per instance.
        #[arg(long, default_value_t = 5000)]
        steps: u64,
        /// Also time the 6-DOF step.
        #[arg(long)]
        six_dof: bool,
    },
    /// Turn a recorded run's marker blobs (or its frames) into kinematics, as thesis chapters
    /// 4-5 do: writes kinematics.csv, derived.csv (u, v, r and their rates), markers.csv,
    /// tracking.png and track.json into a new run directory.
    Track {
        /// The run directory (run.toml, camera.toml, markers.csv or frames/).
        run: PathBuf,
        /// Find the blobs in frames/ (Otsu, connected components) instead of reading markers.csv.
        #[arg(long)]
        from_frames: bool,
        /// The camera's i y at the first frame (m); the LEDs give it only to a multiple of
        /// their spacing. Default: the first frame's camera position is put in [0, spacing).
        #[arg(long)]
        camera_y0_m: Option<f64>,
        /// Output directory. Default: results/track-<run name>/.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Simulate a recorded run from its recorded initial state, driven by its recorded fin
    /// motion, tail plate motion or commands; writes the simulated run, an overlay plot of
    /// recorded against simulated x, y, ψ, u, v, r (thesis fig. 5-16) and the NRMSE per channel.
    Replay {
        /// The recorded run.
        run: PathBuf,
        /// Design file. Default: the built-in McMasterCarp.
        #[arg(long)]
        design: Option<PathBuf>,
        /// fin, tail-plate (through the design's identified transmission) or commands.
        #[arg(long, default_value = "fin")]
        drive: String,
        /// All six degrees of freedom (default: planar, as in the tank).
        #[arg(long)]
        six_dof: bool,
        /// Output directory. Default: results/replay-<run name>/.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Fit hydrodynamic coefficients to recorded runs: equation error as a bounded least squares
    /// (Clarabel QP), then output error over whole training runs; reports NRMSE per channel on
    /// training and held-out runs and writes the fitted design and fit.json.
    Fit {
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
        /// Coefficients to fit (comma-separated); default: axial and lateral drag, added-mass
        /// scale in surge, sway and yaw, caudal fin lift-slope scale, pectoral fin drag.
        #[arg(long, value_delimiter = ',')]
        free: Vec<String>,
        /// Where the output-error replays run: auto, gpu or cpu.
        #[arg(long, default_value = "auto")]
        backend: String,
        /// Output-error iterations per start (0 skips the stage).
        #[arg(long, default_value_t = 60)]
        max_iter: usize,
        /// The fitted design file to write.
        #[arg(long)]
        out: PathBuf,
    },
    /// Identify the tail's kinematic response from recorded runs.
    #[command(subcommand)]
    Identify(Identify),
    /// Join shard directories of one sweep into exactly what an unsharded run writes.
    Merge {
        /// Shard directories (each with shard.json and results.csv).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum Identify {
    /// A finite Volterra series from a tail plate variable to a caudal fin variable (thesis
    /// section 5.3), fitted by ridge least squares with the regularisation chosen by GCV;
    /// writes volterra.json (kernels, NRMSE) and volterra.png (measured against estimated).
    Volterra {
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
        /// Output directory. Default: results/volterra-<input>-<output>/.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn column_name(short: &str, allowed: &[&str]) -> Result<String> {
    let full = match short {
        "theta_tp" | "theta_tp_rad" => "theta_tp_rad",
        "h_tp" | "h_tp_m" => "h_tp_m",
        "theta_cf" | "theta_cf_rad" => "theta_cf_rad",
        "h_cf" | "h_cf_m" => "h_cf_m",
        _ => "",
    };
    if !allowed.contains(&full) {
        bail!("`{short}`: expected one of {}", allowed.join(", "));
    }
    Ok(full.to_string())
}

fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let (i, n) = s
        .split_once('/')
        .with_context(|| format!("--shard {s}: expected I/N, e.g. 0/4"))?;
    let (i, n): (usize, usize) = (
        i.trim()
            .parse()
            .with_context(|| format!("--shard {s}: I is not a whole number"))?,
        n.trim()
            .parse()
            .with_context(|| format!("--shard {s}: N is not a whole number"))?,
    );
    if n == 0 || i >= n {
        bail!("--shard {s}: expected 0 <= I < N");
    }
    Ok((i, n))
}

fn load_design(path: &Option<PathBuf>) -> Result<Design> {
    Ok(match path {
        Some(p) => caudal::design::load(p)?,
        None => Design::mcmastercarp(),
    })
}

fn check(name: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if !(v.is_finite() && v >= lo && v <= hi) {
        bail!("--{name} = {v}: expected a number in [{lo}, {hi}]");
    }
    Ok(())
}

fn print_inspection(d: &Design, out: &mut impl Write) -> Result<()> {
    let i = d.inspect();
    writeln!(out, "design {}", i.name)?;
    writeln!(
        out,
        "  volume            {:.4e} m³  (displaces {:.4} kg)",
        i.volume_m3, i.displaced_mass_kg
    )?;
    writeln!(out, "  mass              {:.4} kg", i.mass_kg)?;
    let v3 = |v: [f64; 3]| format!("({:+.5}, {:+.5}, {:+.5}) m", v[0], v[1], v[2]);
    writeln!(out, "  centre of mass    {}", v3(i.centre_of_mass_m))?;
    writeln!(out, "  centre of buoy.   {}", v3(i.centre_of_buoyancy_m))?;
    writeln!(out, "  wetted area       {:.4e} m²", i.wetted_area_m2)?;
    writeln!(out, "  inertia about O_b [kg·m²]")?;
    for r in i.inertia_kg_m2 {
        writeln!(out, "    {:>11.4e} {:>11.4e} {:>11.4e}", r[0], r[1], r[2])?;
    }
    writeln!(
        out,
        "  equivalent spheroid a = {:.4} m, b = {:.4} m; Lamb k1 = {:.4}, k2 = {:.4}, k' = {:.4}",
        i.equivalent_spheroid_m[0],
        i.equivalent_spheroid_m[1],
        i.lamb_k1_k2_kprime[0],
        i.lamb_k1_k2_kprime[1],
        i.lamb_k1_k2_kprime[2]
    )?;
    writeln!(out, "  added mass (u v w p q r; kg, kg·m, kg·m²)")?;
    for r in i.added_mass {
        writeln!(
            out,
            "    {}",
            r.iter()
                .map(|x| format!("{x:>11.4e}"))
                .collect::<Vec<_>>()
                .join(" ")
        )?;
    }
    writeln!(out, "  tail length       {:.4} m", i.tail_length_m)?;
    for (name, f) in [
        ("caudal fin", Some(&i.caudal_fin)),
        ("pectoral fins", i.pectoral_fins.as_ref()),
    ] {
        let Some(f) = f else { continue };
        writeln!(
            out,
            "  {name}: S = {:.4e} m², b = {:.4} m, AR = {:.3}, taper = {:.3}, t/c = {:.2}",
            f.area_m2, f.span_m, f.aspect_ratio, f.taper, f.thickness
        )?;
        writeln!(
            out,
            "    c_r = {:.4} m, c_t = {:.4} m, MAC = {:.4} m at {:.4} m from the root",
            f.root_chord_m, f.tip_chord_m, f.mac_m, f.mac_span_station_m
        )?;
        writeln!(
            out,
            "    sweep LE {:.2}°, half chord {:.2}°, lift slope {:.4} /rad",
            f.sweep_le_deg, f.sweep_half_chord_deg, f.lift_slope_per_rad
        )?;
    }
    Ok(())
}

fn run() -> Result<()> {
    let cli = Cli::parse();
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    match cli.command {
        Command::Inspect { design, json } => {
            let d = load_design(&design)?;
            if json {
                writeln!(out, "{}", serde_json::to_string_pretty(&d.inspect())?)?;
            } else {
                print_inspection(&d, &mut out)?;
            }
        }
        Command::Simulate {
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
        } => {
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
            initial[caudal::model::swimmer::idx::PSI] = heading_deg.to_radians();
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
            let tr = simulate(&sw, &cfg);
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
            let png = caudal::report::plot::trajectory_png(&tr, &title)?;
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
            print_summary(&summary, &out_dir, wall, &mut out)?;
        }
        Command::Sweep {
            sweep,
            backend,
            out: out_dir,
            shard,
            trajectories,
        } => {
            let sw = caudal::sweep::Sweep::load(sweep.as_deref())?;
            let shard = shard.as_deref().map(parse_shard).transpose()?;
            if let Some(&i) = trajectories.iter().find(|&&i| i >= sw.len()) {
                bail!(
                    "--trajectories {i}: the sweep has instances 0..{}",
                    sw.len()
                );
            }
            let (backend, line) = Backend::select_for(&backend, &sw.base.swimmer().transmission)?;
            eprintln!("{line}");
            let which: Vec<usize> = match shard {
                Some((i, n)) => sw.shard(i, n),
                None => (0..sw.len()).collect(),
            };
            let dir = out_dir.unwrap_or_else(|| match shard {
                Some((i, n)) => PathBuf::from(format!("results/{}-shard-{i}-of-{n}", sw.spec.name)),
                None => PathBuf::from(format!("results/{}", sw.spec.name)),
            });
            let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
            let unit = if backend.name() == "gpu" {
                "steps"
            } else {
                "instances"
            };
            let progress = |done: usize, total: usize| {
                if tty {
                    let width = 40;
                    let filled = (done * width).checked_div(total).unwrap_or(width);
                    eprint!(
                        "\r  [{}{}] {done}/{total} {unit}",
                        "#".repeat(filled),
                        " ".repeat(width - filled)
                    );
                    if done == total {
                        eprintln!();
                    }
                }
            };
            let started = std::time::Instant::now();
            let rows = caudal::sweep::run(&sw, &which, &backend, &progress)?;
            let wall = started.elapsed().as_secs_f64();
            let runs = caudal::sweep::trajectory_files(&sw, &trajectories)?;
            let sum = caudal::sweep::write_results_with_runs(
                &dir,
                &sw,
                &rows,
                wall,
                backend.name(),
                backend.adapter(),
                shard,
                &runs,
            )?;
            print_sweep(&sum, &dir, shard.is_some(), &mut out)?;
        }
        Command::Bench {
            backend,
            instances,
            steps,
            six_dof,
        } => {
            if instances == 0 || steps == 0 {
                bail!("--instances and --steps must be at least 1");
            }
            // auto: both side by side when a GPU adapter opens, else the CPU with the reason.
            let mut backends = Vec::new();
            match backend.as_str() {
                "auto" => {
                    let (b, line) = Backend::select("auto")?;
                    writeln!(out, "{line}")?;
                    if b.name() == "gpu" {
                        backends.push(b);
                    }
                    backends.push(Backend::Cpu);
                }
                other => {
                    let (b, line) = Backend::select(other)?;
                    writeln!(out, "{line}")?;
                    backends.push(b);
                }
            }
            let d = Design::mcmastercarp();
            let jobs: Vec<caudal::engine::Job> = (0..instances)
                .map(|k| {
                    let mut dk = d.clone();
                    dk.caudal_fin.fin.aspect_ratio = 3.0 + 9.0 * k as f64 / instances as f64;
                    caudal::engine::Job::new(dk.swimmer(), dk.default_inputs(), rest_state())
                })
                .collect();
            let modes: &[(Mode, &str)] = if six_dof {
                &[(Mode::Planar, "planar"), (Mode::SixDof, "6-DOF")]
            } else {
                &[(Mode::Planar, "planar")]
            };
            for b in &backends {
                let label = match b.adapter() {
                    Some(a) => format!("gpu, {a}"),
                    None => format!("cpu, {} threads", rayon::current_num_threads()),
                };
                for &(mode, name) in modes {
                    let dt = 0.002;
                    let cfg = caudal::engine::BatchConfig {
                        mode,
                        dt_s: dt,
                        duration_s: steps as f64 * dt,
                    };
                    let started = std::time::Instant::now();
                    let outcomes = b.run(&jobs, &cfg, &|_, _| {})?;
                    let wall = started.elapsed().as_secs_f64();
                    let diverged = outcomes.iter().filter(|o| o.acc.diverged.is_some()).count();
                    let rate = instances as f64 * cfg.steps() as f64 / wall;
                    writeln!(
                        out,
                        "  {name:<6} [{label}] {instances} instances x {} steps in {wall:.3} s: {rate:.3e} instance-steps/s ({diverged} diverged)",
                        cfg.steps()
                    )?;
                }
            }
        }
        Command::Track {
            run,
            from_frames,
            camera_y0_m,
            out: out_dir,
        } => {
            let settings = caudal::track::TrackSettings {
                camera_y0_m,
                ..Default::default()
            };
            let o = caudal::track::track_run(&run, from_frames, &settings)?;
            let dir =
                out_dir.unwrap_or_else(|| PathBuf::from(format!("results/track-{}", o.meta.name)));
            let png = o.plot_png()?;
            let report = serde_json::json!({
                "run": run.display().to_string(),
                "blobs_from": if o.from_frames { "frames" } else { "markers.csv" },
                "report": o.tracked.report,
                "rms_against_recorded": o.against_recorded.as_ref().map(|v| v.iter().cloned().collect::<BTreeMap<String, f64>>()),
            });
            let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
            files.insert("run.toml", o.meta.to_toml().into_bytes());
            files.insert("camera.toml", o.camera.to_toml().into_bytes());
            files.insert(
                "markers.csv",
                caudal::io::markers::to_csv(&o.blobs).into_bytes(),
            );
            files.insert("kinematics.csv", o.kinematics.to_csv().into_bytes());
            files.insert("derived.csv", o.derived.kinematics.to_csv().into_bytes());
            files.insert("tracking.png", png);
            files.insert(
                "track.json",
                (serde_json::to_string_pretty(&report)? + "\n").into_bytes(),
            );
            write_dir_atomically(&dir, &files)
                .with_context(|| format!("writing {}", dir.display()))?;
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
        }
        Command::Identify(Identify::Volterra {
            collection,
            input,
            output,
            lags,
            degree,
            train,
            test,
            out: out_dir,
        }) => {
            let input = column_name(&input, &["theta_tp_rad", "h_tp_m"]).context("--input")?;
            let output = column_name(&output, &["theta_cf_rad", "h_cf_m"]).context("--output")?;
            let id = caudal::ident::volterra::identify_collection(
                &collection,
                &input,
                &output,
                lags,
                degree,
                &train,
                &test,
            )?;
            let dir = out_dir
                .unwrap_or_else(|| PathBuf::from(format!("results/volterra-{input}-{output}")));
            let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
            files.insert(
                "volterra.json",
                (serde_json::to_string_pretty(&id.json)? + "\n").into_bytes(),
            );
            files.insert("volterra.png", id.plot);
            write_dir_atomically(&dir, &files)
                .with_context(|| format!("writing {}", dir.display()))?;
            let m = &id.model;
            writeln!(
                out,
                "Volterra series {input} -> {output}: {lags} lags, degree {degree}, {} kernel values from {} samples (GCV lambda {:.2e})",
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
            writeln!(
                out,
                "  wrote {}/{{volterra.json, volterra.png}}",
                dir.display()
            )?;
        }
        Command::Replay {
            run,
            design,
            drive,
            six_dof,
            out: out_dir,
        } => {
            use caudal::ident::replay::{self, Drive, Recording};
            let d = load_design(&design)?;
            let drive_k = Drive::parse(&drive).with_context(|| {
                format!("--drive {drive}: expected fin, tail-plate or commands")
            })?;
            let r = caudal::io::run::Run::load(&run)?;
            let rec = Recording::from_run(
                &r,
                caudal::track::savgol::SavGol {
                    window: 7,
                    order: 3,
                },
                caudal::track::savgol::SavGol {
                    window: 11,
                    order: 3,
                },
            )?;
            let sw = d.swimmer();
            let (sw, inputs) = replay::prepare(&sw, &rec, drive_k, d.caudal_fin.hc_x_m)?;
            let mode = if six_dof { Mode::SixDof } else { Mode::Planar };
            let steps = ((rec.period_s / 0.002).ceil() as usize).max(1);
            let rp = replay::replay(&sw, &inputs, &rec, mode, steps);
            let e = rp.nrmse(&rec);
            let dir =
                out_dir.unwrap_or_else(|| PathBuf::from(format!("results/replay-{}", r.meta.name)));
            let png = replay::overlay_png(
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
                "run": run.display().to_string(), "design": d.name, "drive": drive, "mode": if six_dof { "6dof" } else { "planar" },
                "nrmse": replay::CHANNELS.iter().zip(e).map(|(c, v)| (c.to_string(), v)).collect::<BTreeMap<String, f64>>(),
                "failure": rp.failure,
            });
            let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
            files.insert("run.toml", meta.to_toml().into_bytes());
            files.insert(
                "kinematics.csv",
                replay::kinematics(&rp, &rec, &sw, &inputs, mode)
                    .to_csv()
                    .into_bytes(),
            );
            files.insert("overlay.png", png);
            files.insert(
                "replay.json",
                (serde_json::to_string_pretty(&json)? + "\n").into_bytes(),
            );
            write_dir_atomically(&dir, &files)
                .with_context(|| format!("writing {}", dir.display()))?;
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
            if let Some(f) = &rp.failure {
                writeln!(out, "  STOPPED EARLY {f}")?;
            }
            writeln!(
                out,
                "  wrote {}/{{run.toml, kinematics.csv, overlay.png, replay.json}}",
                dir.display()
            )?;
        }
        Command::Fit {
            collection,
            design,
            train,
            test,
            free,
            max_iter,
            backend,
            out: out_path,
        } => {
            let d = load_design(&design)?;
            let (fit_backend, line) = Backend::select_for(&backend, &d.swimmer().transmission)?;
            eprintln!("output-error stage: {line}");
            let o = caudal::ident::fit::fit_collection(&caudal::ident::fit::FitRequest {
                collection: &collection,
                design: &d,
                train: &train,
                test: &test,
                free: &free,
                max_iter,
                backend: &fit_backend,
            })?;
            let dir = out_path
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .map(Path::to_path_buf)
                .unwrap_or_else(|| PathBuf::from("."));
            std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
            let stem = out_path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or("fitted".into());
            // Each file through a temporary name renamed into place.
            let write = |name: String, bytes: &[u8]| -> Result<()> {
                let p = dir.join(&name);
                let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
                std::fs::write(&tmp, bytes)
                    .with_context(|| format!("writing {}", tmp.display()))?;
                std::fs::rename(&tmp, &p).with_context(|| format!("writing {}", p.display()))?;
                Ok(())
            };
            let file = out_path
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or("fitted.toml".into());
            write(
                file,
                format!(
                    "# Fitted by caudal fit on {} (see {stem}.fit.json)\n{}",
                    collection.display(),
                    o.fitted.to_toml()
                )
                .as_bytes(),
            )?;
            write(
                format!("{stem}.fit.json"),
                (serde_json::to_string_pretty(&o.json)? + "\n").as_bytes(),
            )?;
            if let Some(png) = &o.plot {
                write(format!("{stem}.heldout.png"), png)?;
            }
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
            for (c, v) in o.free.iter().zip(&o.theta) {
                let e = &o.qp.free[c.name];
                writeln!(
                    out,
                    "  {:<28} {:>9.4}  (QP {:>9.4} ± {:.4}){}",
                    c.name,
                    v,
                    e.value,
                    e.std,
                    e.note
                        .as_ref()
                        .map_or(String::new(), |n| format!("  QP: {n}"))
                )?;
            }
            writeln!(
                out,
                "  held-out NRMSE ({}):   u      v      r      psi    x      y",
                o.runs.1.join(", ")
            )?;
            for (name, m) in &o.heldout {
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
            writeln!(
                out,
                "  wrote {} and {stem}.fit.json, {stem}.heldout.png beside it",
                out_path.display()
            )?;
        }
        Command::Merge { dirs, out: out_dir } => {
            let sum = caudal::sweep::merge(&dirs, &out_dir)?;
            writeln!(out, "merged {} shards", dirs.len())?;
            print_sweep(&sum, &out_dir, false, &mut out)?;
        }
    }
    Ok(())
}

fn print_sweep(
    s: &caudal::sweep::SweepSummary,
    dir: &Path,
    shard: bool,
    out: &mut impl Write,
) -> Result<()> {
    writeln!(
        out,
        "sweep {} over {} ({}): {} instances x {} steps on {} in {:.2} s = {:.3e} instance-steps/s; {} diverged",
        s.name,
        s.design,
        s.mode,
        s.instances,
        s.steps_per_instance,
        s.backend,
        s.wall_s,
        s.instance_steps_per_s,
        s.diverged
    )?;
    for (metric, b) in &s.best {
        let at: Vec<String> = b.point.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        writeln!(
            out,
            "  best {metric:<26} {:>10.4}  at {}",
            b.value,
            at.join(", ")
        )?;
    }
    let files = if shard {
        "results.csv, summary.json, shard.json"
    } else {
        "results.csv, summary.json, heatmap_speed.png, heatmap_efficiency.png"
    };
    writeln!(out, "  wrote {}/{{{files}}}", dir.display())?;
    Ok(())
}

fn print_summary(
    s: &caudal::engine::simulate::Summary,
    dir: &Path,
    wall: f64,
    out: &mut impl Write,
) -> Result<()> {
    writeln!(
        out,
        "{} ({}): {:.3} Hz, tail plate {:.2}° ± bias {:.2}°, fin heave H = {:.4} m",
        s.design, s.mode, s.freq_hz, s.amp_deg, s.bias_deg, s.heave_amplitude_m
    )?;
    writeln!(
        out,
        "  steady surge speed   {:.4} m/s = {:.3} BL/s  (mean over the last {:.2} s{})",
        s.steady_surge_speed_m_s,
        s.steady_surge_speed_bl_s,
        s.window_s,
        if s.steady { "" } else { "; NOT yet steady" }
    )?;
    writeln!(
        out,
        "  Strouhal            H·ω/u = {:.3} (thesis eq. 3.47); 2fH/U = {:.3} (conventional)",
        s.strouhal_thesis, s.strouhal_conventional
    )?;
    writeln!(out, "  Reynolds (length)   {:.0}", s.reynolds_length)?;
    if let Some(r) = s.turning_radius_m {
        writeln!(
            out,
            "  turning radius      {:.3} m (mean yaw rate {:.2}°/s)",
            r,
            s.mean_yaw_rate_rad_s.to_degrees()
        )?;
    }
    if let Some(t) = s.time_to_90pct_s {
        writeln!(out, "  90 % of steady at   {t:.2} s")?;
    }
    writeln!(
        out,
        "  fin power           {:.3e} W (thrust power {:.3e} W): efficiency {:.3}, cost of transport {:.4} J/(kg·m)",
        s.fin_power_w, s.thrust_power_w, s.propulsive_efficiency, s.cost_of_transport_j_kg_m
    )?;
    writeln!(
        out,
        "  max angle of attack {:.1}°",
        s.max_angle_of_attack_deg
    )?;
    if let Some(f) = &s.failure {
        writeln!(out, "  STOPPED EARLY {f}")?;
    }
    writeln!(
        out,
        "  wrote {}/{{run.toml, kinematics.csv, summary.json, trajectory.png}} ({:.2} s)",
        dir.display(),
        wall
    )?;
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        // A closed pipe (e.g. `caudal inspect | head`) is a clean stop.
        if let Some(io) = e.downcast_ref::<std::io::Error>()
            && io.kind() == std::io::ErrorKind::BrokenPipe
        {
            std::process::exit(0);
        }
        let _ = writeln!(std::io::stderr(), "error: {e}");
        for cause in e.chain().skip(1) {
            let _ = writeln!(std::io::stderr(), "  caused by: {cause}");
        }
        std::process::exit(2);
    }
}

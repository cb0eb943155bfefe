//! `caudal sweep`: a sweep file run as one batch, its results, heatmaps and chosen trajectories.

use super::*;
use caudal::engine::BackendChoice;

/// Sweep caudal fin aspect ratio against sweep angle (and any other design axis): every
/// combination simulated as one batch; writes results.csv, summary.json and heatmaps.
#[derive(Debug, Clone, clap::Args)]
pub struct SweepArgs {
    /// Sweep file (TOML). Default: the built-in designs/sweep/ar-sweep.toml.
    sweep: Option<PathBuf>,
    /// auto (a real GPU if one opens, else the CPU, saying why), gpu (any adapter, a software
    /// Vulkan driver included) or cpu.
    #[arg(long, default_value_t = BackendChoice::Auto, value_parser = super::backend_choices())]
    backend: BackendChoice,
    /// The CPU runner's lanes: f64 (the reference's precision) or f32 (twice the lanes a
    /// register, checked against the reference at the GPU kernel's tolerances; the GPU is f32
    /// either way).
    #[arg(long, default_value = "f64", value_parser = ["f64", "f32"])]
    precision: String,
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
    /// Finish an interrupted run of the same sweep (and shard): the chunks it finished are
    /// kept in .NAME.sweep-work/ beside the output and not recomputed. With nothing to
    /// resume, the sweep starts.
    #[arg(long)]
    resume: bool,
    /// Instances per chunk (default: as many as fit half the available memory, at most 16384).
    /// Each finished chunk is kept on disk, so an interrupted sweep resumes after it.
    #[arg(long)]
    chunk: Option<usize>,
}

/// `caudal sweep`.
pub fn sweep(args: SweepArgs, out: &mut dyn Write) -> Result<()> {
    let SweepArgs {
        sweep,
        backend,
        precision,
        out: out_dir,
        shard,
        trajectories,
        resume,
        chunk,
    } = args;
    let sw = caudal::sweep::Sweep::load(sweep.as_deref())?;
    let shard = shard.as_deref().map(parse_shard).transpose()?;
    if let Some(&i) = trajectories.iter().find(|&&i| i >= sw.len()) {
        bail!(
            "--trajectories {i}: the sweep has instances 0..{}",
            sw.len()
        );
    }
    // A shard writes the trajectories of its own instances only; merge joins them.
    let trajectories: Vec<usize> = match shard {
        Some((i, n)) => {
            let (mine, others): (Vec<usize>, Vec<usize>) =
                trajectories.into_iter().partition(|k| k % n == i);
            if !others.is_empty() {
                eprintln!(
                    "note: --trajectories {others:?} belong to other shards than {i}/{n}; their shards write them"
                );
            }
            mine
        }
        None => trajectories,
    };
    let dir = out_dir.unwrap_or_else(|| match shard {
        Some((i, n)) => PathBuf::from(format!("results/{}-shard-{i}-of-{n}", sw.spec.name)),
        None => PathBuf::from(format!("results/{}", sw.spec.name)),
    });
    check_dir(&dir)?;
    let (backend, line) = Backend::select_for(backend, &sw.base.swimmer().transmission)?;
    let (backend, line) =
        backend.at_precision(precision.parse().map_err(anyhow::Error::msg)?, line)?;
    eprintln!("{line}");
    let unit = if backend.name() == "gpu" {
        "steps of the chunk"
    } else {
        "instances"
    };
    // On a terminal, indicatif's bar; otherwise (Slurm logs) a plain line per chunk.
    let tty = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let bar = indicatif::ProgressBar::new(0).with_style(
        indicatif::ProgressStyle::with_template(&format!(
            "  chunk {{prefix}} [{{bar:40}}] {{pos}}/{{len}} {unit} {{elapsed}}"
        ))
        .expect("a valid template")
        .progress_chars("#> "),
    );
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    let name = &sw.spec.name;
    let steps = sw.batch_config().steps();
    let on_event = |e: caudal::sweep::Event| match e {
        caudal::sweep::Event::Planned {
            plan,
            instances,
            resumed,
            estimate_s,
        } => {
            eprintln!(
                "{instances} instances x {steps} steps in {} chunk(s) of up to {}; {:.1} MiB per chunk and {:.1} MiB of results in memory (budget {:.0} MiB){}",
                plan.chunks,
                plan.chunk,
                mib(plan.bytes_per_instance * plan.chunk as u64),
                mib(plan.result_bytes),
                mib(plan.budget),
                if resumed > 0 {
                    format!("; resuming after {resumed} finished chunk(s)")
                } else {
                    String::new()
                }
            );
            if let Some(est) = estimate_s {
                eprintln!(
                    "estimated {} on {} CPU threads (timed from two short batches of the first instances)",
                    duration(est),
                    rayon::current_num_threads()
                );
            }
        }
        caudal::sweep::Event::Progress { chunk, done, total } => {
            bar.set_prefix(format!("{}", chunk + 1));
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        }
        caudal::sweep::Event::ChunkDone {
            chunk,
            chunks,
            rows,
            instances,
            wall_s,
            elapsed_s,
            left_s,
        } => {
            let line = format!(
                "sweep {name}: chunk {}/{chunks} done ({rows} of {instances} instances) in {wall_s:.1} s; {elapsed_s:.0} s elapsed, about {left_s:.0} s left",
                chunk + 1
            );
            if tty {
                bar.println(line);
            } else {
                eprintln!("{line}");
            }
        }
    };
    let finished = caudal::sweep::execute(
        &sw,
        &caudal::sweep::Settings {
            backend: &backend,
            shard,
            chunk,
            out: Some(&dir),
            resume,
            slice_s: None,
        },
        &on_event,
        &|| false,
    )?;
    bar.finish_and_clear();
    let wall = finished.wall_s;
    let runs = caudal::report::sweep::trajectory_files(&sw, &trajectories)?;
    let sum = caudal::report::sweep::write_results_with_runs(
        &dir,
        &sw,
        &finished.rows,
        wall,
        backend.name(),
        backend.adapter(),
        shard,
        &runs,
    )?;
    finished.close()?;
    print_sweep(&sum, &dir, out)?;
    Ok(())
}

/// Seconds as a person reads them.
fn duration(s: f64) -> String {
    if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

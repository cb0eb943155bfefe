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
    let which: Vec<usize> = match shard {
        Some((i, n)) => sw.shard(i, n),
        None => (0..sw.len()).collect(),
    };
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
    let plan = caudal::sweep::plan(&sw, which.len(), chunk)?;
    let mut work =
        caudal::sweep::checkpoint::Work::open(&dir, &sw, shard, plan.chunk, plan.chunks, resume)?;
    let steps = caudal::engine::BatchConfig {
        mode: sw.mode,
        dt_s: sw.spec.dt_s,
        duration_s: sw.spec.duration_s,
    }
    .steps();
    let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
    eprintln!(
        "{} instances x {steps} steps in {} chunk(s) of up to {}; {:.1} MiB per chunk and {:.1} MiB of results in memory (budget {:.0} MiB){}",
        which.len(),
        plan.chunks,
        plan.chunk,
        mib(plan.bytes_per_instance * plan.chunk as u64),
        mib(plan.result_bytes),
        mib(plan.budget),
        if work.checkpoint.done > 0 {
            format!(
                "; resuming after {} finished chunk(s)",
                work.checkpoint.done
            )
        } else {
            String::new()
        }
    );
    // A time estimate before the work starts, timed on this machine: one instance's first
    // steps on the CPU (the GPU's rate is known after its first chunk).
    if backend.name() == "cpu" && work.checkpoint.done < plan.chunks {
        let d = sw.design_of(which[0])?;
        let job = caudal::engine::Job::new(d.swimmer(), d.default_inputs(), rest_state());
        let cal = steps.min(2000);
        let t0 = std::time::Instant::now();
        caudal::engine::run_one(
            &job,
            &caudal::engine::BatchConfig {
                mode: sw.mode,
                dt_s: sw.spec.dt_s,
                duration_s: cal as f64 * sw.spec.dt_s,
            },
        );
        let per_step = t0.elapsed().as_secs_f64() / cal as f64;
        let left = which.len() - work.rows.len();
        let est = per_step * steps as f64 * left as f64 / rayon::current_num_threads() as f64;
        eprintln!(
            "estimated {} on {} CPU threads (timed from one instance's first {cal} steps)",
            if est < 120.0 {
                format!("{est:.0} s")
            } else if est < 7200.0 {
                format!("{:.0} min", est / 60.0)
            } else {
                format!("{:.1} h", est / 3600.0)
            },
            rayon::current_num_threads()
        );
    }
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
    let progress = |done: usize, total: usize| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    };
    let started = std::time::Instant::now();
    let first = work.checkpoint.done;
    for (c, ids) in which.chunks(plan.chunk).enumerate().skip(first) {
        bar.set_prefix(format!("{}/{}", c + 1, plan.chunks));
        let t0 = std::time::Instant::now();
        let rows = caudal::sweep::run(&sw, ids, &backend, &progress)?;
        let dt = t0.elapsed().as_secs_f64();
        work.finish_chunk(&sw, rows, dt)?;
        let done = c + 1 - first;
        let left = plan.chunks - c - 1;
        let elapsed = started.elapsed().as_secs_f64();
        let line = format!(
            "sweep {}: chunk {}/{} done ({} of {} instances) in {dt:.1} s; {elapsed:.0} s elapsed, about {:.0} s left",
            sw.spec.name,
            c + 1,
            plan.chunks,
            work.rows.len(),
            which.len(),
            elapsed / done as f64 * left as f64
        );
        if tty {
            bar.println(line);
        } else {
            eprintln!("{line}");
        }
    }
    bar.finish_and_clear();
    let wall = work.checkpoint.wall_s;
    let rows = std::mem::take(&mut work.rows);
    let runs = caudal::report::sweep::trajectory_files(&sw, &trajectories)?;
    let sum = caudal::report::sweep::write_results_with_runs(
        &dir,
        &sw,
        &rows,
        wall,
        backend.name(),
        backend.adapter(),
        shard,
        &runs,
    )?;
    work.remove()?;
    print_sweep(&sum, &dir, shard.is_some(), out)?;
    Ok(())
}

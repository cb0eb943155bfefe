//! `caudal sweep`, `caudal merge` and `caudal bench`: the batch runner's commands.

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

/// Join shard directories of one sweep into exactly what an unsharded run writes.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// Shard directories (each with shard.json and results.csv).
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
}

/// `caudal merge`.
pub fn merge(args: MergeArgs, out: &mut dyn Write) -> Result<()> {
    let MergeArgs { dirs, out: out_dir } = args;
    check_dir(&out_dir)?;
    let sum = caudal::report::sweep::merge(&dirs, &out_dir)?;
    writeln!(out, "merged {} shards", dirs.len())?;
    print_sweep(&sum, &out_dir, false, out)?;
    Ok(())
}

/// Instance-steps per second of the batch runner on McMasterCarp variants (planar RK4).
#[derive(Debug, Clone, clap::Args)]
pub struct BenchArgs {
    /// auto (the CPU at SIMD width and scalar side by side, and the GPU when a hardware
    /// adapter opens), gpu, cpu (SIMD and scalar side by side) or cpu-scalar.
    #[arg(long, default_value_t = BackendChoice::Auto, value_parser = super::backend_choices())]
    backend: BackendChoice,
    /// Threads for the CPU runners (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Turn the catalog's effects on (every one, at its default coefficients).
    #[arg(long)]
    effects: bool,
    /// Also count one step's floating-point work and report FLOP/s against this core's
    /// measured peak.
    #[arg(long)]
    roofline: bool,
    /// Instances (each with its own caudal fin aspect ratio).
    #[arg(long, default_value_t = 256)]
    instances: usize,
    /// RK4 steps per instance.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
    /// Also time the 6-DOF step.
    #[arg(long)]
    six_dof: bool,
}

/// The bench's RK4 step (s), the prototype's usual one.
const BENCH_DT_S: f64 = 0.002;

/// `caudal bench`.
pub fn bench(args: BenchArgs, out: &mut dyn Write) -> Result<()> {
    let BenchArgs {
        backend,
        threads,
        effects,
        roofline,
        instances,
        steps,
        six_dof,
    } = args;
    if instances == 0 || steps == 0 {
        bail!("--instances and --steps must be at least 1");
    }
    if threads == Some(0) {
        bail!("--threads must be at least 1");
    }
    // Every instance is held at once: refuse what cannot fit rather than abort on it.
    let need =
        (instances as u64).saturating_mul(caudal::sweep::bytes_per_instance(steps, BENCH_DT_S));
    let budget = caudal::sweep::available_memory() / 2;
    if need > budget {
        bail!(
            "--instances {instances} x --steps {steps}: the batch needs {:.1} GiB at once and this machine has {:.1} GiB to spare",
            need as f64 / (1u64 << 30) as f64,
            budget as f64 / (1u64 << 30) as f64
        );
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .stack_size(caudal::engine::WORKER_STACK_BYTES)
        .build()?;
    // The report is buffered: the pool's threads cannot share the caller's writer.
    let mut report = Vec::new();
    let r = pool.install(|| {
        bench_on(
            backend,
            effects,
            roofline,
            instances,
            steps,
            six_dof,
            &mut report,
        )
    });
    out.write_all(&report)?;
    r
}

/// Every catalog effect on, at moderate coefficients, and the fin's large-angle law and arc,
/// for `caudal bench --effects`.
fn every_effect(d: &mut Design) {
    use caudal::design::*;
    let e = &mut d.effects;
    e.skin_friction = Some(SkinFrictionSpec {
        scale: 1.0,
        transition_re: 5e5,
    });
    e.body_sideslip_lift = Some(SideslipSpec {
        cy_beta: 0.5,
        x_cp_m: 0.02,
    });
    e.peduncle_drag = Some(PeduncleSpec {
        cd: 1.2,
        height_m: 0.01,
    });
    e.lift_stall = Some(StallSpec {
        stall_deg: 15.0,
        ..StallSpec::default()
    });
    e.tether = Some(TetherSpec {
        stiffness_n_m: 0.0,
        damping_n_s_m: 0.02,
        anchor_x_m: 0.0,
        attach_x_m: 0.02,
        dolly_lag_s: 0.5,
    });
    e.wave_drag = Some(WaveDragSpec {
        cw: 0.1,
        depth_m: 0.05,
    });
    e.ambient_current = Some(CurrentSpec {
        x_m_s: 0.005,
        y_m_s: -0.005,
    });
    e.tail_inertia = Some(TailInertiaSpec {
        mass_kg: 0.01,
        fin_mass_kg: 0.02,
    });
    e.body_reactive_thrust = Some(ReactiveSpec {
        height_m: 0.01,
        scale: 1.0,
    });
    e.unsteady_lift = Some(UnsteadySpec {
        lag_semichords: 2.0,
    });
    d.caudal_fin.large_angle = Some(LargeAngleSpec { k_v: 1.2 });
    d.caudal_fin.arc = true;
}

#[allow(
    clippy::too_many_arguments,
    reason = "the bench's own settings, unpacked once by `bench`"
)]
fn bench_on(
    backend: BackendChoice,
    effects: bool,
    roofline: bool,
    instances: usize,
    steps: u64,
    six_dof: bool,
    out: &mut dyn Write,
) -> Result<()> {
    // auto and cpu: the CPU at SIMD width and scalar side by side (and auto adds a hardware
    // GPU when one opens).
    let mut backends = Vec::new();
    match backend {
        BackendChoice::Auto | BackendChoice::Cpu => {
            let (b, line) = Backend::select(backend)?;
            writeln!(out, "{line}")?;
            if b.name() == "gpu" {
                backends.push(b);
            }
            backends.push(Backend::Cpu);
            backends.push(Backend::CpuScalar);
        }
        other => {
            let (b, line) = Backend::select(other)?;
            writeln!(out, "{line}")?;
            backends.push(b);
        }
    }
    let mut d = Design::mcmastercarp();
    if effects {
        every_effect(&mut d);
        d.validate(std::path::Path::new("caudal bench --effects"))?;
    }
    let ar = caudal::design::keys::key("caudal_fin.aspect_ratio")?;
    let jobs: Vec<caudal::engine::Job> = (0..instances)
        .map(|k| {
            let mut dk = d.clone();
            ar.set(&mut dk, 3.0 + 9.0 * k as f64 / instances as f64)
                .expect("the prototype has a caudal fin");
            caudal::engine::Job::new(dk.swimmer(), dk.default_inputs(), rest_state())
        })
        .collect();
    let modes: &[(Mode, &str)] = if six_dof {
        &[(Mode::Planar, "planar"), (Mode::SixDof, "6-DOF")]
    } else {
        &[(Mode::Planar, "planar")]
    };
    let threads = rayon::current_num_threads();
    let isa = caudal::engine::simd::Isa::detect();
    let mut rates = Vec::new();
    for b in &backends {
        let label = match b {
            Backend::Gpu(_) => format!("gpu, {}", b.adapter().unwrap_or_default()),
            Backend::Cpu => format!(
                "cpu simd, {} lanes of {}, {threads} threads",
                isa.lanes(),
                isa.name()
            ),
            Backend::CpuScalar => format!("cpu scalar, {threads} threads"),
        };
        for &(mode, name) in modes {
            let dt = BENCH_DT_S;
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
            rates.push((b.name(), mode, rate));
            writeln!(
                out,
                "  {name:<6} [{label}] {instances} instances x {} steps in {wall:.3} s: {rate:.3e} instance-steps/s, {:.3e} per thread ({diverged} diverged)",
                cfg.steps(),
                rate / threads as f64
            )?;
        }
    }
    if roofline {
        let sw = &jobs[0].swimmer;
        let peak = caudal::engine::roofline::peak_flops(isa);
        writeln!(
            out,
            "roofline (one core; peak {:.2e} FLOP/s measured with {} {} lanes of {}, {:.2e} without FMA):",
            peak.flops,
            peak.lanes,
            if peak.fused {
                "FMA"
            } else {
                "multiply-and-add"
            },
            isa.name(),
            peak.unfused()
        )?;
        for &(mode, name) in modes {
            let c = caudal::engine::roofline::step_counts(sw, &jobs[0].inputs, mode, BENCH_DT_S);
            writeln!(
                out,
                "  {name:<6} one RK4 step: {} add, {} mul, {} div, {} sqrt, {} sin_cos, {} atan2, {} exp, {} ln, {} compare/select/abs",
                c.add, c.mul, c.div, c.sqrt, c.sin_cos, c.atan2, c.exp, c.ln, c.other
            )?;
            for &(bn, m, rate) in &rates {
                if m != mode || bn == "gpu" {
                    continue;
                }
                let per_core = rate / threads as f64;
                let flops = per_core * c.arithmetic() as f64;
                writeln!(
                    out,
                    "         {bn:<10} {:.2e} arithmetic FLOP/s per core = {:.1} % of peak ({:.1} % of the no-FMA peak the step can reach)",
                    flops,
                    100.0 * flops / peak.flops,
                    100.0 * flops / peak.unfused()
                )?;
            }
        }
    }
    Ok(())
}

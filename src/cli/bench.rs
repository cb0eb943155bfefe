//! `caudal bench`: the batch runner's throughput, instance-steps per second.

use super::*;
use caudal::engine::BackendChoice;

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

/// Every catalog effect on, at its moderate coefficients (`design::catalog::Effect::moderate`),
/// and the fin's large-angle law and arc, for `caudal bench --effects`.
fn every_effect(d: &mut Design) {
    use caudal::design::LargeAngleSpec;
    for e in &caudal::design::catalog::CATALOG {
        (e.moderate)(d);
    }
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
            backends.push(Backend::CpuF32);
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
            Backend::CpuF32 => format!(
                "cpu simd f32, {} lanes of {}, {threads} threads",
                isa.lanes_of(caudal::engine::simd::Precision::F32),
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
    // What this machine does, one table: each CPU path's instruction set and lanes, its cost
    // per instance-step on one thread, and how it scales to the pool's threads.
    let cpu: Vec<&Backend> = backends.iter().filter(|b| b.name() != "gpu").collect();
    if !cpu.is_empty() {
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .stack_size(caudal::engine::WORKER_STACK_BYTES)
            .build()?;
        let (mode, name) = modes[0];
        writeln!(
            out,
            "{:<22}{:<12} {:>8} {:>6} {:>14} {:>13} {:>14} {:>9}",
            format!("this machine, {name}:"),
            "path",
            "isa",
            "lanes",
            "1 thread /s",
            "ns a step",
            format!("{threads} threads /s"),
            "scaling"
        )?;
        for b in cpu {
            let cfg = caudal::engine::BatchConfig {
                mode,
                dt_s: BENCH_DT_S,
                duration_s: steps as f64 * BENCH_DT_S,
            };
            let started = std::time::Instant::now();
            one.install(|| b.run(&jobs, &cfg, &|_, _| {}))?;
            let single = instances as f64 * cfg.steps() as f64 / started.elapsed().as_secs_f64();
            let pooled = rates
                .iter()
                .find(|(bn, m, _)| *bn == b.name() && *m == mode)
                .map_or(f64::NAN, |r| r.2);
            let (isa_name, lanes) = match b {
                Backend::Cpu => (isa.name(), isa.lanes()),
                Backend::CpuF32 => (
                    isa.name(),
                    isa.lanes_of(caudal::engine::simd::Precision::F32),
                ),
                _ => ("scalar", 1),
            };
            writeln!(
                out,
                "{:<22}{:<12} {isa_name:>8} {lanes:>6} {single:>14.3e} {:>13.1} {pooled:>14.3e} {:>8.2}x",
                "",
                b.name(),
                1e9 / single,
                pooled / single
            )?;
        }
    }
    if roofline {
        let sw = &jobs[0].swimmer;
        let peak = caudal::engine::roofline::peak_flops(isa);
        if threads > 1 {
            let all = caudal::engine::roofline::peak_flops_threads(isa, threads);
            writeln!(
                out,
                "peak of {threads} threads at once: {all:.2e} FLOP/s = {:.2}x one thread's (the ceiling of any step's thread scaling here)",
                all / peak.flops
            )?;
        }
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
                // The f32 lanes' peak: the same FMA instructions on twice the lanes a register
                // (taken as twice the measured f64 peak, not measured itself).
                let scale = if bn == "cpu-f32" { 2.0 } else { 1.0 };
                writeln!(
                    out,
                    "         {bn:<10} {:.2e} arithmetic FLOP/s per core = {:.1} % of {}peak ({:.1} % of the no-FMA peak the step can reach)",
                    flops,
                    100.0 * flops / (scale * peak.flops),
                    if scale > 1.0 { "the f32 " } else { "" },
                    100.0 * flops / (scale * peak.unfused())
                )?;
            }
        }
    }
    Ok(())
}

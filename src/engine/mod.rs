//! Many swimmer instances at once, each with its own design and tail gains.
//!
//! The scalar CPU runner ([`cpu`]) advances every instance with the f64 Rust step on a rayon
//! pool and accumulates the summary metrics of [`metrics`] as it goes; it is the reference the
//! tests trust. The SIMD runner ([`simd`]) advances the same generic step on packs of 4 or 8
//! instances in vector lanes, with the same results to rounding; it is what `--backend cpu`
//! runs. The GPU runner ([`gpu`]) lowers each instance to the f32 layout of [`gpu::layout`]
//! and advances it in `shaders/step.wgsl`.

/// The stack of each batch worker thread (bytes). An unoptimised (dev-profile) build keeps
/// the stepper's per-instance state in large stack frames, and rayon's default of 2 MiB
/// overflowed in `caudal fit`'s output-error batches (measured; the release and test profiles
/// fit in it). Only address space is reserved.
pub const WORKER_STACK_BYTES: usize = 32 << 20;

pub mod cpu;
pub mod gpu;
pub mod roofline;
pub mod simd;

pub mod metrics;
pub mod record;
pub mod simulate;
pub mod stepper;

use crate::model::swimmer::{Inputs, Mode, State, Swimmer};
use metrics::{Accumulator, Windows};

/// One instance: its precomputed swimmer, commands and initial state, and optionally a
/// recorded reference whose tracking error the run accumulates (the fit's output error).
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The swimmer (every design constant precomputed).
    pub swimmer: Swimmer,
    /// Commands, held for the run.
    pub inputs: Inputs,
    /// Initial state.
    pub initial: State,
    /// Measured u, v, r to compare against at every frame, if any.
    pub reference: Option<std::sync::Arc<Reference>>,
}

impl Job {
    /// A job without a reference.
    pub fn new(swimmer: Swimmer, inputs: Inputs, initial: State) -> Self {
        Self {
            swimmer,
            inputs,
            initial,
            reference: None,
        }
    }
}

/// Measured body velocities at frames, for the tracking error of a replay run as a batch job:
/// after every `steps_per_frame` steps, frame f = 1, 2, ... is compared with `uvr[f]` (f = 0 is
/// the initial state). NaN entries are skipped.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// RK4 steps per frame.
    pub steps_per_frame: u64,
    /// (u, v, r) per frame from the initial state's frame on.
    pub uvr: Vec<[f64; 3]>,
    /// Also keep each frame's error (simulated minus measured; NaN where not compared) in
    /// the outcome's `acc.residuals`, for a Gauss-Newton fit's residual vector.
    pub record: bool,
}

/// What every instance of a batch shares.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchConfig {
    /// Degrees of freedom.
    pub mode: Mode,
    /// RK4 step (s).
    pub dt_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
}

impl BatchConfig {
    /// Steps per instance.
    pub fn steps(&self) -> u64 {
        (self.duration_s / self.dt_s).round().max(1.0) as u64
    }
}

/// An instance's result.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The accumulated metrics (with the divergence flag).
    pub acc: Accumulator,
    /// The windows used.
    pub windows: Windows,
    /// The state at the end (or where it diverged).
    pub final_state: State,
}

/// Advances one instance `cfg.steps()` steps through the [`stepper`], accumulating its metrics
/// (and tracking error); what both [`cpu`] and `caudal simulate` use.
pub fn run_one(job: &Job, cfg: &BatchConfig) -> Outcome {
    let steps = cfg.steps();
    let windows = Windows::new(steps, cfg.dt_s, job.inputs.tail.freq_hz);
    let mut acc = Accumulator::default();
    let mut obs = metrics::Observe {
        windows: &windows,
        acc: &mut acc,
        reference: job.reference.as_deref(),
        pivot_x_m: job.swimmer.caudal_fin.pivot_x_m,
    };
    let r = stepper::advance(
        &job.swimmer,
        &job.inputs,
        cfg.mode,
        cfg.dt_s,
        job.initial,
        steps,
        &mut obs,
    );
    acc.diverged = r.failure;
    Outcome {
        acc,
        windows,
        final_state: r.final_state,
    }
}

/// Where a batch runs.
pub enum Backend {
    /// The f64 rayon runner at SIMD width (`engine::simd`).
    Cpu,
    /// The same runner in f32 lanes, twice as many a register ([`simd::Precision::F32`]):
    /// for sweeps and optimiser generations.
    CpuF32,
    /// The scalar f64 rayon runner (`engine::cpu`), the reference.
    CpuScalar,
    /// The wgpu runner on an adapter.
    Gpu(Box<gpu::GpuRunner>),
}

/// Where the user asks a batch to run (`--backend`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum BackendChoice {
    /// A GPU adapter if one opens that is a real device, else the CPU (a software renderer
    /// such as lavapipe is slower than the CPU runner: `gpu` still uses one).
    #[default]
    Auto,
    /// A GPU adapter, or an error.
    Gpu,
    /// The f64 rayon runner at SIMD width.
    Cpu,
    /// The scalar f64 rayon runner, the reference the SIMD one is tested against.
    CpuScalar,
}

impl BackendChoice {
    /// Every choice, in the order `--help` lists them.
    pub const ALL: [Self; 4] = [Self::Auto, Self::Gpu, Self::Cpu, Self::CpuScalar];

    /// `auto`, `gpu`, `cpu` or `cpu-scalar`.
    pub fn name(self) -> &'static str {
        match self {
            BackendChoice::Auto => "auto",
            BackendChoice::Gpu => "gpu",
            BackendChoice::Cpu => "cpu",
            BackendChoice::CpuScalar => "cpu-scalar",
        }
    }
}

impl std::fmt::Display for BackendChoice {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for BackendChoice {
    type Err = String;

    /// From its [`name`](Self::name).
    fn from_str(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Self::ALL.iter().map(|c| c.name()).collect();
                format!("`{s}`: expected one of {}", names.join(", "))
            })
    }
}

/// `--backend` could not be honoured.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BackendError {
    /// `gpu` was asked for and none could be opened.
    #[error("--backend gpu: {0}")]
    NoGpu(gpu::GpuError),
    /// The GPU failed while running.
    #[error(transparent)]
    Gpu(#[from] gpu::GpuError),
    /// f32 was asked of the scalar runner, which is the f64 reference.
    #[error(
        "--precision f32: the scalar runner (cpu-scalar) is the f64 reference; f32 lanes run on --backend cpu (or auto), and the GPU kernel is f32"
    )]
    ScalarIsF64,
}

impl Backend {
    /// Selects a backend: `cpu`, `gpu` (any adapter, a software Vulkan driver included; an
    /// error if none opens), or `auto` (a real GPU when there is one, else the CPU). Returns it
    /// with a line that says what was chosen and, for `auto` on the CPU, why.
    pub fn select(choice: BackendChoice) -> Result<(Self, String), BackendError> {
        let cpu_line = || {
            let isa = simd::Isa::detect();
            format!(
                "backend cpu ({} threads, {} lanes of {})",
                rayon::current_num_threads(),
                isa.lanes(),
                isa.name()
            )
        };
        match choice {
            BackendChoice::Cpu => Ok((Backend::Cpu, cpu_line())),
            BackendChoice::CpuScalar => Ok((
                Backend::CpuScalar,
                format!(
                    "backend cpu-scalar ({} threads)",
                    rayon::current_num_threads()
                ),
            )),
            BackendChoice::Gpu => {
                let g = gpu::GpuRunner::new().map_err(BackendError::NoGpu)?;
                let line = format!("backend gpu on {}", g.adapter_name());
                Ok((Backend::Gpu(Box::new(g)), line))
            }
            BackendChoice::Auto => match gpu::GpuRunner::new() {
                Ok(g) if g.is_software() => Ok((
                    Backend::Cpu,
                    format!(
                        "backend auto: cpu ({} threads); the only GPU adapter, {}, is a software renderer, slower than the CPU runner (--backend gpu uses it anyway)",
                        rayon::current_num_threads(),
                        g.adapter_name()
                    ),
                )),
                Ok(g) => {
                    let line = format!("backend auto: gpu on {}", g.adapter_name());
                    Ok((Backend::Gpu(Box::new(g)), line))
                }
                Err(e) => Ok((
                    Backend::Cpu,
                    format!(
                        "backend auto: {e}; running on the CPU ({} threads)",
                        rayon::current_num_threads()
                    ),
                )),
            },
        }
    }

    /// This backend with the CPU runner's lanes in `precision` (the GPU kernel is f32
    /// whatever is asked), and the line that says so.
    pub fn at_precision(
        self,
        precision: simd::Precision,
        line: String,
    ) -> Result<(Self, String), BackendError> {
        match (self, precision) {
            (Backend::Cpu, simd::Precision::F32) => {
                let isa = simd::Isa::detect();
                let lanes = isa.lanes_of(simd::Precision::F32);
                Ok((
                    Backend::CpuF32,
                    format!("{line}; in f32 lanes ({lanes} of {})", isa.name()),
                ))
            }
            (Backend::CpuScalar, simd::Precision::F32) => Err(BackendError::ScalarIsF64),
            (b, _) => Ok((b, line)),
        }
    }

    /// As [`Backend::select`] for swimmers with `transmission`: the GPU kernel has the linear
    /// and recorded transmissions but no identified (Volterra) one, so for such a design
    /// `auto` takes the CPU and says why, and `gpu` is an error.
    pub fn select_for(
        choice: BackendChoice,
        transmission: &crate::model::caudal_fin::Transmission,
    ) -> Result<(Self, String), BackendError> {
        if matches!(
            transmission,
            crate::model::caudal_fin::Transmission::Volterra(_)
        ) {
            return Self::select_cpu_for(choice, "the design's identified (Volterra) transmission");
        }
        Self::select(choice)
    }

    /// As [`Backend::select_for`] for the replays of recorded runs a fit makes with `design`:
    /// the fin's centre on a recorded tail's chain (`caudal_fin.chain`) is the CPU's alone.
    pub fn select_for_replays(
        choice: BackendChoice,
        design: &crate::design::Design,
    ) -> Result<(Self, String), BackendError> {
        if design.caudal_fin.chain {
            return Self::select_cpu_for(
                choice,
                "the fin's centre on the recorded tail's chain (caudal_fin.chain)",
            );
        }
        Self::select_for(choice, &design.swimmer().transmission)
    }

    /// The CPU for `auto` and `cpu`, saying that `what` is not in the GPU kernel; `gpu` an
    /// error saying so.
    fn select_cpu_for(choice: BackendChoice, what: &str) -> Result<(Self, String), BackendError> {
        match choice {
            BackendChoice::CpuScalar => Self::select(choice),
            BackendChoice::Auto | BackendChoice::Cpu => Ok((
                Backend::Cpu,
                format!(
                    "backend {}: cpu ({} threads); {what} is not in the GPU kernel",
                    choice.name(),
                    rayon::current_num_threads()
                ),
            )),
            BackendChoice::Gpu => Err(BackendError::NoGpu(gpu::GpuError::Unsupported(format!(
                "{what} is not in the GPU kernel: use --backend cpu or auto"
            )))),
        }
    }

    /// `"cpu"`, `"cpu-scalar"` or `"gpu"`.
    pub fn name(&self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::CpuF32 => "cpu-f32",
            Backend::CpuScalar => "cpu-scalar",
            Backend::Gpu(_) => "gpu",
        }
    }

    /// The adapter's name on the GPU.
    pub fn adapter(&self) -> Option<String> {
        match self {
            Backend::Cpu | Backend::CpuF32 | Backend::CpuScalar => None,
            Backend::Gpu(g) => Some(g.adapter_name()),
        }
    }

    /// Runs the jobs; `progress(done, total)` reports instances (CPU) or steps (GPU).
    pub fn run(
        &self,
        jobs: &[Job],
        cfg: &BatchConfig,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<Outcome>, BackendError> {
        match self {
            Backend::Cpu => Ok(simd::run(jobs, cfg, &|done| progress(done, jobs.len()))),
            Backend::CpuF32 => Ok(simd::run_at(
                simd::Isa::detect(),
                simd::Precision::F32,
                jobs,
                cfg,
                &|done| progress(done, jobs.len()),
            )),
            Backend::CpuScalar => Ok(cpu::run(jobs, cfg, &|done| progress(done, jobs.len()))),
            Backend::Gpu(g) => Ok(g.run_with_progress(jobs, cfg, progress)?),
        }
    }
}

//! The GPU runner: wgpu compute, `shaders/step.wgsl` advancing every instance in f32 with its
//! state in registers, many steps per dispatch; only per-instance summaries come back.

pub mod layout;
pub mod wgsl;

use self::layout::{GpuAcc, GpuState, Params, RunUniform};
use super::metrics::{Accumulator, Windows};
use super::{BatchConfig, Job, Outcome};
use crate::model::swimmer::{Mode, StepError};
use wgpu::util::DeviceExt;

/// The kernel's body, without the prelude [`wgsl::prelude`] adds.
pub const STEP_WGSL: &str = include_str!("../../../shaders/step.wgsl");

/// The function probe (see [`GpuRunner::probe`]).
pub const PROBE_WGSL: &str = include_str!("../../../shaders/probe.wgsl");

/// Values the probe writes per instance (`shaders/probe.wgsl` documents their order).
pub const PROBE_OUT: usize = 72;

/// Steps advanced per dispatch (keeps each submission short, for drivers with watchdogs).
pub const STEPS_PER_DISPATCH: u64 = 500;

/// What went wrong on the GPU path.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GpuError {
    /// No adapter: the text says which backends were tried and why each failed.
    #[error("no GPU adapter: {0}")]
    NoAdapter(String),
    /// The adapter cannot run compute shaders or refused the device.
    #[error("GPU device: {0}")]
    Device(String),
    /// The batch does not fit the device's limits.
    #[error("GPU limits: {0}")]
    Limits(String),
    /// A feature the kernel does not have.
    #[error("GPU: {0}")]
    Unsupported(String),
    /// Mapping or polling failed.
    #[error("GPU readback: {0}")]
    Readback(String),
}

/// A device with the step pipelines: the lean kernel (every effect off) built at once, the
/// full one when a batch first needs it.
pub struct GpuRunner {
    device: wgpu::Device,
    queue: wgpu::Queue,
    lean: wgpu::ComputePipeline,
    full: std::sync::OnceLock<wgpu::ComputePipeline>,
    info: wgpu::AdapterInfo,
    limits: wgpu::Limits,
}

/// The step pipeline of `kernel` on `device`.
fn step_pipeline(device: &wgpu::Device, kernel: wgsl::Kernel) -> wgpu::ComputePipeline {
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("step.wgsl"),
        source: wgpu::ShaderSource::Wgsl(wgsl::source_for(kernel).into()),
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(match kernel {
            wgsl::Kernel::Lean => "step (lean)",
            wgsl::Kernel::Full => "step",
        }),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    })
}

impl GpuRunner {
    /// Opens the first adapter wgpu offers (`WGPU_BACKEND` selects backends; a software
    /// Vulkan driver such as lavapipe counts).
    pub fn new() -> Result<Self, GpuError> {
        // The primary backends (Vulkan, Metal, DX12) unless WGPU_BACKEND says otherwise: the GL
        // backend finds no compute-capable GPU that Vulkan would not, and probing it prints
        // "XDG_RUNTIME_DIR is invalid or not set" from the windowing libraries on a headless
        // machine.
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = wgpu::Backends::PRIMARY;
        let instance = wgpu::Instance::new(desc.with_env());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let caps = adapter.get_downlevel_capabilities();
        if !caps.flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS) {
            return Err(GpuError::Device(format!(
                "{} cannot run compute shaders",
                adapter.get_info().name
            )));
        }
        let limits = adapter.limits();
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("caudal"),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        let lean = step_pipeline(&device, wgsl::Kernel::Lean);
        Ok(Self {
            device,
            queue,
            lean,
            full: std::sync::OnceLock::new(),
            info: adapter.get_info(),
            limits,
        })
    }

    /// The pipeline of `kernel`.
    fn pipeline(&self, kernel: wgsl::Kernel) -> &wgpu::ComputePipeline {
        match kernel {
            wgsl::Kernel::Lean => &self.lean,
            wgsl::Kernel::Full => self
                .full
                .get_or_init(|| step_pipeline(&self.device, wgsl::Kernel::Full)),
        }
    }

    /// The kernel a batch of lowered instances runs: the lean one unless some instance's
    /// effect flags are set.
    pub fn kernel_for(params: &[Params]) -> wgsl::Kernel {
        if params.iter().any(|p| p.effects.flags != 0) {
            wgsl::Kernel::Full
        } else {
            wgsl::Kernel::Lean
        }
    }

    /// Whether the adapter is a software renderer on the CPU (lavapipe, llvmpipe, WARP):
    /// correct, and slower than the CPU runner.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// "name (backend, device type)".
    pub fn adapter_name(&self) -> String {
        format!(
            "{} ({:?}, {:?})",
            self.info.name, self.info.backend, self.info.device_type
        )
    }

    /// Runs every job for `cfg.steps()` steps; a diverging instance is flagged, the rest go on.
    pub fn run(&self, jobs: &[Job], cfg: &BatchConfig) -> Result<Vec<Outcome>, GpuError> {
        self.run_with_progress(jobs, cfg, &|_, _| {})
    }

    /// As [`GpuRunner::run`], calling `progress(steps done, steps)` after each dispatch.
    pub fn run_with_progress(
        &self,
        jobs: &[Job],
        cfg: &BatchConfig,
        progress: &(dyn Fn(usize, usize) + Sync),
    ) -> Result<Vec<Outcome>, GpuError> {
        let n = jobs.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        if let Some(k) = jobs.iter().position(|j| {
            matches!(
                j.swimmer.transmission,
                crate::model::caudal_fin::Transmission::Volterra(_)
            )
        }) {
            return Err(GpuError::Unsupported(format!(
                "instance {k} has an identified (Volterra) transmission; the GPU kernel has the linear and recorded ones only: use --backend cpu"
            )));
        }
        if let Some(k) = jobs.iter().position(|j| {
            matches!(&j.swimmer.transmission,
                crate::model::caudal_fin::Transmission::Recorded(r) if r.links_m.iter().any(|&l| l > 0.0))
        }) {
            return Err(GpuError::Unsupported(format!(
                "instance {k} replays a recorded tail's chain with the fin's centre on it (caudal_fin.chain); the GPU kernel's recorded fin has no chain: use --backend cpu"
            )));
        }
        let steps = cfg.steps();
        let windows: Vec<Windows> = jobs
            .iter()
            .map(|j| Windows::new(steps, cfg.dt_s, j.inputs.tail.freq_hz))
            .collect();
        let (params, fin, refs) = lower_jobs(jobs, &windows, cfg.dt_s);
        let states: Vec<GpuState> = jobs
            .iter()
            .map(|j| GpuState::from_state(&j.initial))
            .collect();
        let accs = vec![GpuAcc::zeroed(); n];
        let n_samples = windows
            .iter()
            .map(|w| (steps - 1) / w.sample_every + 1)
            .max()
            .unwrap_or(1) as usize;
        let sample_bytes = (n * n_samples * 4) as u64;
        let max = self.limits.max_storage_buffer_binding_size;
        let param_bytes = (n * std::mem::size_of::<Params>()) as u64;
        if param_bytes > max || sample_bytes > max {
            return Err(GpuError::Limits(format!(
                "{n} instances need {} MB of storage per binding; this adapter allows {} MB: shard the batch",
                param_bytes.max(sample_bytes) >> 20,
                max >> 20
            )));
        }
        if n.div_ceil(layout::WORKGROUP_SIZE as usize)
            > self.limits.max_compute_workgroups_per_dimension as usize
        {
            return Err(GpuError::Limits(format!(
                "{n} instances exceed one dispatch: shard the batch"
            )));
        }
        let d = &self.device;
        let storage = wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_SRC
            | wgpu::BufferUsages::COPY_DST;
        let p_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("params"),
            contents: bytemuck::cast_slice(&params),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let s_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("states"),
            contents: bytemuck::cast_slice(&states),
            usage: storage,
        });
        let a_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("accs"),
            contents: bytemuck::cast_slice(&accs),
            usage: storage,
        });
        let smp_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("samples"),
            size: sample_bytes.max(4),
            usage: storage,
            mapped_at_creation: false,
        });
        let fin_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("fin samples"),
            contents: bytemuck::cast_slice(&fin),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let ref_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("references"),
            contents: bytemuck::cast_slice(&refs),
            usage: wgpu::BufferUsages::STORAGE,
        });
        // NaN where a frame is not compared (the initial one, missing measurements).
        let res_init = vec![f32::NAN; refs.len()];
        let res_buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("residuals"),
            contents: bytemuck::cast_slice(&res_init),
            usage: storage,
        });
        let u_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("run"),
            size: std::mem::size_of::<RunUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let pipeline = self.pipeline(Self::kernel_for(&params));
        let layout = pipeline.get_bind_group_layout(0);
        let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("step"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: p_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: s_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: a_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: smp_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: u_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: fin_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: ref_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 7,
                    resource: res_buf.as_entire_binding(),
                },
            ],
        });
        let mut k0 = 0u64;
        while k0 < steps {
            let k1 = (k0 + STEPS_PER_DISPATCH).min(steps);
            let u = RunUniform {
                k0: k0 as u32,
                k1: k1 as u32,
                n: n as u32,
                planar: u32::from(cfg.mode == Mode::Planar),
                dt: cfg.dt_s as f32,
                n_samples: n_samples as u32,
                _padding0: 0,
                _padding1: 0,
            };
            self.queue.write_buffer(&u_buf, 0, bytemuck::bytes_of(&u));
            let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("step"),
            });
            {
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("step"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, &bind, &[]);
                pass.dispatch_workgroups(n.div_ceil(layout::WORKGROUP_SIZE as usize) as u32, 1, 1);
            }
            self.queue.submit([enc.finish()]);
            // Wait for each chunk, so no single submission runs long.
            d.poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            progress(k1 as usize, steps as usize);
            k0 = k1;
        }
        let states: Vec<GpuState> = self.read(&s_buf)?;
        let accs: Vec<GpuAcc> = self.read(&a_buf)?;
        let record = jobs
            .iter()
            .any(|j| j.reference.as_ref().is_some_and(|r| r.record));
        let residuals: Vec<f32> = if record {
            self.read(&res_buf)?
        } else {
            Vec::new()
        };
        let samples: Vec<f32> = if sample_bytes > 0 {
            self.read(&smp_buf)?
        } else {
            Vec::new()
        };
        Ok((0..n)
            .map(|i| {
                let a = &accs[i];
                let w = windows[i];
                let sums = &a.sums;
                let diverged = (a.diverged_at != 0).then(|| {
                    let why = if a.diverged_kind == self::layout::DIVERGED_GIMBAL_LOCK {
                        StepError::GimbalLock
                    } else {
                        StepError::NonFinite
                    };
                    (u64::from(a.diverged_at - 1), why)
                });
                let taken = diverged.map_or(steps, |(k, _)| k);
                let kept = if taken == 0 {
                    0
                } else {
                    ((taken - 1) / w.sample_every + 1) as usize
                };
                let kept = kept.min(n_samples);
                Outcome {
                    acc: Accumulator {
                        sum_u: sums.u.value(),
                        sum_u_prev: sums.u_prev.value(),
                        sum_speed: sums.speed.value(),
                        sum_r: sums.r.value(),
                        sum_thrust_power: sums.thrust_power.value(),
                        sum_fin_power: sums.fin_power.value(),
                        max_alpha: a.max_alpha as f64,
                        max_hinge_moment: a.max_hinge_moment as f64,
                        u_samples: samples[i * n_samples..i * n_samples + kept]
                            .iter()
                            .map(|&x| x as f64)
                            .collect(),
                        diverged,
                        tracking: [
                            sums.track_u.value(),
                            sums.track_v.value(),
                            sums.track_r.value(),
                        ],
                        tracked_frames: a.tracked.map(u64::from),
                        residuals: match &jobs[i].reference {
                            Some(r) if r.record => {
                                let o = params[i].ref_offset as usize;
                                (0..r.uvr.len())
                                    .map(|k| {
                                        std::array::from_fn(|c| residuals[(o + k) * 3 + c] as f64)
                                    })
                                    .collect()
                            }
                            _ => Vec::new(),
                        },
                    },
                    windows: w,
                    final_state: states[i].to_state(),
                }
            })
            .collect())
    }

    /// Evaluates every device function that has a Rust twin at each job's initial state, with
    /// the job's lowered parameters (`shaders/probe.wgsl` lists them and the output order).
    /// For tests of the kernel function by function.
    pub fn probe(&self, jobs: &[Job]) -> Result<Vec<[f32; PROBE_OUT]>, GpuError> {
        let n = jobs.len();
        if n == 0 {
            return Ok(Vec::new());
        }
        let windows: Vec<Windows> = jobs.iter().map(|_| Windows::new(1, 1.0, 0.0)).collect();
        let (params, fin, _) = lower_jobs(jobs, &windows, 1e-3);
        let states: Vec<GpuState> = jobs
            .iter()
            .map(|j| GpuState::from_state(&j.initial))
            .collect();
        let d = &self.device;
        let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("probe.wgsl"),
            source: wgpu::ShaderSource::Wgsl(wgsl::probe_source().into()),
        });
        let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("probe"),
            layout: None,
            module: &module,
            entry_point: Some("probe"),
            compilation_options: Default::default(),
            cache: None,
        });
        let init = |label, contents: &[u8], usage| {
            d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage,
            })
        };
        let p_buf = init(
            "params",
            bytemuck::cast_slice(&params),
            wgpu::BufferUsages::STORAGE,
        );
        let fin_buf = init(
            "fin samples",
            bytemuck::cast_slice(&fin),
            wgpu::BufferUsages::STORAGE,
        );
        let in_buf = init(
            "probe in",
            bytemuck::cast_slice(&states),
            wgpu::BufferUsages::STORAGE,
        );
        let out_buf = d.create_buffer(&wgpu::BufferDescriptor {
            label: Some("probe out"),
            size: (n * PROBE_OUT * 4) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let bind = d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("probe"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: p_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: fin_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 9,
                    resource: in_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 10,
                    resource: out_buf.as_entire_binding(),
                },
            ],
        });
        let mut enc = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("probe"),
        });
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("probe"),
                timestamp_writes: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind, &[]);
            pass.dispatch_workgroups(n.div_ceil(layout::WORKGROUP_SIZE as usize) as u32, 1, 1);
        }
        self.queue.submit([enc.finish()]);
        let flat: Vec<f32> = self.read(&out_buf)?;
        Ok(flat
            .chunks_exact(PROBE_OUT)
            .map(|c| std::array::from_fn(|k| c[k]))
            .collect())
    }

    fn read<T: bytemuck::Pod>(&self, src: &wgpu::Buffer) -> Result<Vec<T>, GpuError> {
        let size = src.size();
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("readback"),
            });
        enc.copy_buffer_to_buffer(src, 0, &staging, 0, size);
        self.queue.submit([enc.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| GpuError::Readback(e.to_string()))?;
            bytemuck::cast_slice::<u8, T>(&view).to_vec()
        };
        staging.unmap();
        Ok(out)
    }
}

/// Lowers the jobs to their parameter blocks, with the recorded fin motions and tracking
/// references in two flat buffers that each instance's `Params` points into.
fn lower_jobs(jobs: &[Job], windows: &[Windows], dt_s: f64) -> (Vec<Params>, Vec<f32>, Vec<f32>) {
    // Recorded fin motions and tracking references go into two flat buffers; each
    // instance's Params points at its part.
    let mut fin: Vec<f32> = Vec::new();
    let mut refs: Vec<f32> = Vec::new();
    let params: Vec<Params> = jobs
        .iter()
        .zip(windows)
        .map(|(j, w)| {
            let mut p = Params::lower(
                &j.swimmer,
                &j.inputs,
                w,
                j.initial[crate::model::swimmer::idx::PHASE],
                dt_s,
            );
            if let crate::model::caudal_fin::Transmission::Recorded(r) = &j.swimmer.transmission {
                p.fin_offset = (fin.len() / 2) as u32;
                p.fin_len = r.theta.len() as u32;
                for (th, h) in r.theta.iter().zip(&r.h) {
                    fin.push(*th as f32);
                    fin.push(*h as f32);
                }
            }
            if let Some(r) = &j.reference {
                p.ref_offset = (refs.len() / 3) as u32;
                p.ref_len = r.uvr.len() as u32;
                p.ref_steps_per_frame = r.steps_per_frame as u32;
                for m in &r.uvr {
                    refs.extend(m.iter().map(|v| *v as f32));
                }
            }
            p
        })
        .collect();
    if fin.is_empty() {
        fin.push(0.0);
    }
    if refs.is_empty() {
        refs.push(0.0);
    }
    (params, fin, refs)
}

use bytemuck::Zeroable as _;

//! Running a sweep's instances as one batch and turning each outcome into a results row.

use super::{Sweep, SweepError};
use crate::design::Design;
use crate::engine::simulate::{Summary, rest_state, summary_of};
use crate::engine::{Backend, BatchConfig, Job, Outcome};

/// The results columns, each named once: its variant, its `results.csv` header and the
/// [`Summary`] value it takes.
macro_rules! columns {
    ($($(#[$doc:meta])* $v:ident = $name:literal, |$s:ident| $e:expr;)*) => {
        /// A metric column of `results.csv` (the columns after the axes, before `steady` and
        /// `diverged`), in order.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Column {
            $($(#[$doc])* $v,)*
        }

        /// The metric columns' headers, in [`Column`]'s order.
        pub const METRIC_COLUMNS: [&str; Column::ALL.len()] = [$($name),*];

        impl Column {
            /// Every column, in order.
            pub const ALL: [Column; [$($name),*].len()] = [$(Column::$v),*];

            /// Its value in `s` (`None` where undefined: no bias, diverged).
            fn of(self, s: &Summary) -> Option<f64> {
                match self {
                    $(Column::$v => {
                        let $s = s;
                        $e
                    })*
                }
            }
        }
    };
}

/// `x` where it is a number.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

columns! {
    /// Steady surge speed (m/s).
    SteadySurgeSpeed = "steady_surge_speed_m_s", |s| finite(s.steady_surge_speed_m_s);
    /// Steady surge speed (body lengths a second).
    SteadySurgeSpeedBl = "steady_surge_speed_bl_s", |s| finite(s.steady_surge_speed_bl_s);
    /// The thesis' Strouhal number.
    StrouhalThesis = "strouhal_thesis", |s| finite(s.strouhal_thesis);
    /// The Strouhal number 2fH/ū.
    StrouhalConventional = "strouhal_conventional", |s| finite(s.strouhal_conventional);
    /// The length Reynolds number.
    ReynoldsLength = "reynolds_length", |s| finite(s.reynolds_length);
    /// Propulsive efficiency.
    PropulsiveEfficiency = "propulsive_efficiency", |s| finite(s.propulsive_efficiency);
    /// Cost of transport (J/(kg m)).
    CostOfTransport = "cost_of_transport_j_kg_m", |s| finite(s.cost_of_transport_j_kg_m);
    /// Turning radius (m; none without a bias).
    TurningRadius = "turning_radius_m", |s| s.turning_radius_m;
    /// Mean yaw rate (rad/s).
    MeanYawRate = "mean_yaw_rate_rad_s", |s| finite(s.mean_yaw_rate_rad_s);
    /// Time to 90 % of the steady speed (s).
    TimeTo90pct = "time_to_90pct_s", |s| s.time_to_90pct_s;
    /// Peak servo torque (N m).
    ServoTorque = "servo_torque_n_m", |s| finite(s.servo_torque_n_m);
    /// Peak servo rate (rad/s).
    ServoRate = "servo_rate_rad_s", |s| finite(s.servo_rate_rad_s);
}

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Instance number.
    pub index: usize,
    /// Axis values.
    pub point: Vec<f64>,
    /// The metrics, in [`Column`]'s order ([`Row::get`] by name).
    pub values: [Option<f64>; Column::ALL.len()],
    /// Whether the speed had settled.
    pub steady: bool,
    /// Why it diverged, if it did.
    pub failure: Option<String>,
}

impl Row {
    /// Instance `index` at `point` on the axes, from its summary `s`.
    pub fn new(index: usize, point: Vec<f64>, s: &Summary) -> Self {
        Self {
            index,
            point,
            values: Column::ALL.map(|c| c.of(s)),
            steady: s.steady,
            failure: s.failure.as_ref().map(|f| f.replace(',', ";")),
        }
    }

    /// Its value in column `c`.
    pub fn get(&self, c: Column) -> Option<f64> {
        self.values[c as usize]
    }
}

/// Runs the instances `which` of the sweep on the CPU; `progress` gets the count finished.
pub fn run_cpu(
    sweep: &Sweep,
    which: &[usize],
    progress: &(dyn Fn(usize) + Sync),
) -> Result<Vec<Row>, SweepError> {
    run(sweep, which, &Backend::Cpu, &|done, _| progress(done))
}

/// Runs the instances `which` of the sweep on `backend`; `progress(done, total)`.
pub fn run(
    sweep: &Sweep,
    which: &[usize],
    backend: &Backend,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>, SweepError> {
    let designs: Vec<Design> = which
        .iter()
        .map(|&i| sweep.design_of(i))
        .collect::<Result<_, _>>()?;
    let cfg = sweep.batch_config();
    let points: Vec<(usize, Vec<f64>)> = which.iter().map(|&i| (i, sweep.point(i))).collect();
    run_designs(&sweep.base.name, &designs, points, &cfg, backend, progress)
}

/// Runs `designs` from rest with their own commands as one batch on `backend`, one results
/// row each (labelled by `points`, in order): what sweeps and optimiser generations share.
pub fn run_designs(
    name: &str,
    designs: &[Design],
    points: Vec<(usize, Vec<f64>)>,
    cfg: &BatchConfig,
    backend: &Backend,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<Row>, SweepError> {
    let jobs: Vec<Job> = designs
        .iter()
        .map(|d| Job::new(d.swimmer(), d.default_inputs(), rest_state()))
        .collect();
    let outcomes: Vec<Outcome> = backend.run(&jobs, cfg, progress)?;
    Ok(points
        .into_iter()
        .zip(jobs.iter().zip(&outcomes))
        .map(|((i, point), (j, o))| {
            let s = summary_of(
                name, &j.swimmer, &j.inputs, cfg.mode, &o.acc, &o.windows, cfg.dt_s,
            );
            Row::new(i, point, &s)
        })
        .collect())
}

/// How a sweep's instances are split into chunks, and what they need.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Instances per chunk.
    pub chunk: usize,
    /// Chunks.
    pub chunks: usize,
    /// Memory one instance needs while its chunk runs (bytes).
    pub bytes_per_instance: u64,
    /// Memory the results of every instance need until they are written (bytes).
    pub result_bytes: u64,
    /// The memory budget the plan keeps within (bytes).
    pub budget: u64,
}

/// Memory this machine has available (bytes): `MemAvailable` of /proc/meminfo, else 4 GiB.
pub fn available_memory() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find_map(|l| l.strip_prefix("MemAvailable:"))
                .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
        })
        .map_or(4 << 30, |kb| kb * 1024)
}

/// Memory one instance of a batch of `steps` steps needs while it runs (bytes): its job (the
/// lowered swimmer), its design while the job is built, its outcome and its surge samples.
pub fn bytes_per_instance(steps: u64, dt_s: f64) -> u64 {
    let samples = steps
        / ((1.0 / crate::engine::metrics::SAMPLE_HZ / dt_s)
            .round()
            .max(1.0) as u64)
        + 1;
    (std::mem::size_of::<Job>()
        + std::mem::size_of::<Outcome>()
        + 2 * std::mem::size_of::<Design>()
        + 2048) as u64
        + 8 * samples
}

/// The chunks for `instances` of `sweep` (`chunk` given, or as many as fit half the
/// available memory, at most 16384), or why it cannot fit.
pub fn plan(sweep: &Sweep, instances: usize, chunk: Option<usize>) -> Result<Plan, SweepError> {
    let budget = available_memory() / 2;
    let steps = sweep.batch_config().steps();
    let per = bytes_per_instance(steps, sweep.spec.dt_s);
    let gib = |b: u64| b as f64 / (1u64 << 30) as f64;
    if per > budget {
        return Err(SweepError::TooLarge(format!(
            "{steps} steps per instance: one instance needs {:.1} GiB while it runs (mostly its speed samples), and this machine has {:.1} GiB to spare: shorten duration_s or lengthen dt_s",
            gib(per),
            gib(budget)
        )));
    }
    let result_bytes =
        instances as u64 * (std::mem::size_of::<Row>() as u64 + 8 * sweep.axes.len() as u64 + 64);
    if result_bytes > budget {
        return Err(SweepError::TooLarge(format!(
            "{instances} instances: their results need {:.1} GiB until they are written, and this machine has {:.1} GiB to spare: split the sweep with --shard I/N",
            gib(result_bytes),
            gib(budget)
        )));
    }
    let fit = ((budget - result_bytes) / per).max(1) as usize;
    let chunk = chunk.unwrap_or(16384).clamp(1, fit).min(instances.max(1));
    Ok(Plan {
        chunk,
        chunks: instances.div_ceil(chunk),
        bytes_per_instance: per,
        result_bytes,
        budget,
    })
}

/// One chosen instance simulated on its own, with its whole trajectory.
pub struct InstanceTrajectory {
    /// Its index in the sweep.
    pub instance: usize,
    /// As a swimmer-run/1 run named `instance-N`.
    pub run: crate::io::run::Run,
    /// The simulated trajectory.
    pub trajectory: crate::engine::simulate::Trajectory,
}

/// The trajectories of chosen instances, simulated with the f64 CPU reference for the sweep's
/// duration and step from rest (the batch itself keeps only summaries), sampled at 30 fps.
pub fn trajectories(sweep: &Sweep, which: &[usize]) -> Result<Vec<InstanceTrajectory>, SweepError> {
    let mut out = Vec::new();
    for &i in which {
        if i >= sweep.len() {
            return Err(SweepError::Design(format!(
                "--trajectories {i}: the sweep has instances 0..{}",
                sweep.len()
            )));
        }
        let d = sweep.design_of(i)?;
        let sw = d.swimmer();
        let cfg = crate::engine::simulate::SimConfig {
            duration_s: sweep.spec.duration_s,
            dt_s: sweep.spec.dt_s,
            frame_rate_hz: 30.0,
            mode: sweep.mode,
            inputs: d.default_inputs(),
            initial: rest_state(),
        };
        let trajectory = crate::engine::simulate::simulate(&sw, &cfg);
        let run =
            crate::engine::record::to_run(&d, &sw, &cfg, &trajectory, &format!("instance-{i}"));
        out.push(InstanceTrajectory {
            instance: i,
            run,
            trajectory,
        });
    }
    Ok(out)
}

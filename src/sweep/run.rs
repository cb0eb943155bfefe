//! Running a sweep's instances as one batch and turning each outcome into a results row.

use super::{Sweep, SweepError};
use crate::design::Design;
use crate::engine::simulate::{Summary, rest_state, summary_of};
use crate::engine::{Backend, BatchConfig, Job, Outcome};

/// The metric columns of `results.csv`, in order (then `steady` and `diverged`).
pub const METRIC_COLUMNS: [&str; 10] = [
    "steady_surge_speed_m_s",
    "steady_surge_speed_bl_s",
    "strouhal_thesis",
    "strouhal_conventional",
    "reynolds_length",
    "propulsive_efficiency",
    "cost_of_transport_j_kg_m",
    "turning_radius_m",
    "mean_yaw_rate_rad_s",
    "time_to_90pct_s",
];

/// Column numbers into [`Row::values`].
pub mod col {
    /// Steady surge speed (m/s).
    pub const SPEED: usize = 0;
    /// Propulsive efficiency.
    pub const EFFICIENCY: usize = 5;
    /// Cost of transport.
    pub const COT: usize = 6;
    /// Turning radius.
    pub const RADIUS: usize = 7;
    /// Rise time.
    pub const T90: usize = 9;
}

/// One row of `results.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Instance number.
    pub index: usize,
    /// Axis values.
    pub point: Vec<f64>,
    /// The metrics of [`METRIC_COLUMNS`]; `None` where undefined (no bias, diverged).
    pub values: [Option<f64>; 10],
    /// Whether the speed had settled.
    pub steady: bool,
    /// Why it diverged, if it did.
    pub failure: Option<String>,
}

impl Row {
    pub(super) fn new(index: usize, point: Vec<f64>, s: &Summary) -> Self {
        let f = |x: f64| x.is_finite().then_some(x);
        Self {
            index,
            point,
            values: [
                f(s.steady_surge_speed_m_s),
                f(s.steady_surge_speed_bl_s),
                f(s.strouhal_thesis),
                f(s.strouhal_conventional),
                f(s.reynolds_length),
                f(s.propulsive_efficiency),
                f(s.cost_of_transport_j_kg_m),
                s.turning_radius_m,
                f(s.mean_yaw_rate_rad_s),
                s.time_to_90pct_s,
            ],
            steady: s.steady,
            failure: s.failure.as_ref().map(|f| f.replace(',', ";")),
        }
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
    let jobs: Vec<Job> = designs
        .iter()
        .map(|d| Job::new(d.swimmer(), d.default_inputs(), rest_state()))
        .collect();
    let cfg = BatchConfig {
        mode: sweep.mode,
        dt_s: sweep.spec.dt_s,
        duration_s: sweep.spec.duration_s,
    };
    let outcomes: Vec<Outcome> = backend.run(&jobs, &cfg, progress)?;
    Ok(which
        .iter()
        .zip(jobs.iter().zip(&outcomes))
        .map(|(&i, (j, o))| {
            let s = summary_of(
                &sweep.base.name,
                &j.swimmer,
                &j.inputs,
                sweep.mode,
                &o.acc,
                &o.windows,
                cfg.dt_s,
            );
            Row::new(i, sweep.point(i), &s)
        })
        .collect())
}

//! A sweep run to its end: the instances of a shard (or all) planned into chunks that fit the
//! machine's memory, each chunk run as one batch, each finished chunk kept on disk beside the
//! output (`sweep::checkpoint`) so that a run stopped by a kill, a failed node
//! or a cancellation resumes after it, with progress told to the caller and cancellation
//! asked between chunks. `caudal sweep` and Python's `caudal.sweep` both run this; the caller
//! writes the results (`report::sweep`) and then closes the run ([`Finished::close`]), which
//! removes the kept chunks.

use super::checkpoint::Work;
use super::{Plan, Row, Sweep, SweepError, plan, run};
use crate::engine::simulate::rest_state;
use crate::engine::{Backend, BatchConfig, Job};
use std::path::Path;
use std::time::Instant;

/// How to run a sweep.
#[derive(Clone, Copy)]
pub struct Settings<'a> {
    /// The backend every chunk runs on.
    pub backend: &'a Backend,
    /// Only shard `(I, N)`: the instances whose number is I modulo N.
    pub shard: Option<(usize, usize)>,
    /// Instances per chunk (default: as many as fit half the available memory, at most 16384).
    pub chunk: Option<usize>,
    /// The output directory, beside which the finished chunks are kept; `None` keeps nothing
    /// (the rows are returned, and a stopped run starts afresh).
    pub out: Option<&'a Path>,
    /// Finish the run a stopped one of the same sweep, shard, chunk size and backend left
    /// (with nothing to resume, start).
    pub resume: bool,
    /// Run each chunk in slices of about this many seconds, asking `cancelled` between them as
    /// well as between chunks (an interactive caller's Ctrl-C); the rows are the same. `None`:
    /// each chunk as one batch (the GPU's best).
    pub slice_s: Option<f64>,
}

/// What a running sweep tells its caller.
#[derive(Debug, Clone, Copy)]
pub enum Event<'a> {
    /// The plan, before any chunk runs.
    Planned {
        /// Chunks and memory.
        plan: &'a Plan,
        /// Instances of this run (the shard's).
        instances: usize,
        /// Chunks a stopped run had finished, which are not run again.
        resumed: usize,
        /// Seconds the chunks left should take, timed on this machine from two short batches of
        /// the first instances (CPU backends; `None` on the GPU or with nothing left).
        estimate_s: Option<f64>,
    },
    /// A chunk's progress: `done` of `total` (instances on the CPU, steps on the GPU).
    Progress {
        /// The chunk (0-based).
        chunk: usize,
        /// Done.
        done: usize,
        /// Of.
        total: usize,
    },
    /// A chunk finished and, with an output, kept.
    ChunkDone {
        /// The chunk (0-based).
        chunk: usize,
        /// Chunks in all.
        chunks: usize,
        /// Instances finished so far.
        rows: usize,
        /// Instances in all.
        instances: usize,
        /// Seconds the chunk took.
        wall_s: f64,
        /// Seconds since this run started.
        elapsed_s: f64,
        /// Seconds the chunks left should take, at this run's rate so far.
        left_s: f64,
    },
}

/// A sweep run to its end: its rows, and the kept chunks until [`Finished::close`].
#[derive(Debug)]
pub struct Finished {
    /// Every instance's row, in instance order.
    pub rows: Vec<Row>,
    /// Seconds spent simulating, over every run that finished a chunk of it.
    pub wall_s: f64,
    work: Option<Work>,
}

impl Finished {
    /// Removes the kept chunks: call once the results are written.
    pub fn close(self) -> Result<(), SweepError> {
        match self.work {
            Some(w) => w.remove(),
            None => Ok(()),
        }
    }
}

impl Sweep {
    /// The batch settings of every instance.
    pub fn batch_config(&self) -> BatchConfig {
        BatchConfig {
            mode: self.mode,
            dt_s: self.spec.dt_s,
            duration_s: self.spec.duration_s,
        }
    }

    /// The instances of shard `shard` (all without one).
    pub fn instances(&self, shard: Option<(usize, usize)>) -> Vec<usize> {
        match shard {
            Some((i, n)) => self.shard(i, n),
            None => (0..self.len()).collect(),
        }
    }
}

/// Runs `sweep` as `settings` say, telling `on_event` how it goes; `cancelled` is asked before
/// each chunk, and a yes stops the run with [`SweepError::Cancelled`], the finished chunks kept
/// for a resume.
pub fn execute(
    sweep: &Sweep,
    settings: &Settings,
    on_event: &(dyn Fn(Event) + Sync),
    cancelled: &(dyn Fn() -> bool + Sync),
) -> Result<Finished, SweepError> {
    let which = sweep.instances(settings.shard);
    let plan = plan(sweep, which.len(), settings.chunk)?;
    let mut work = match settings.out {
        Some(dir) => {
            crate::io::output::check_dir(dir)?;
            Some(Work::open(
                dir,
                sweep,
                settings.shard,
                plan.chunk,
                plan.chunks,
                settings.backend.name(),
                settings.resume,
            )?)
        }
        None => None,
    };
    let resumed = work.as_ref().map_or(0, |w| w.checkpoint.done);
    let (mut rows, mut wall_s) = match work.as_mut() {
        Some(w) => (std::mem::take(&mut w.rows), w.checkpoint.wall_s),
        None => (Vec::new(), 0.0),
    };
    let estimate_s = (resumed < plan.chunks)
        .then(|| {
            estimate(
                sweep,
                &which[resumed * plan.chunk..],
                plan.chunks - resumed,
                settings.backend,
            )
        })
        .flatten();
    on_event(Event::Planned {
        plan: &plan,
        instances: which.len(),
        resumed,
        estimate_s,
    });
    let started = Instant::now();
    for (c, ids) in which.chunks(plan.chunk).enumerate().skip(resumed) {
        if cancelled() {
            return Err(SweepError::Cancelled {
                done: c,
                chunks: plan.chunks,
                kept: work.as_ref().map(|w| w.dir().to_path_buf()),
            });
        }
        let t0 = Instant::now();
        let mut chunk_rows = Vec::with_capacity(ids.len());
        match settings.slice_s {
            None => {
                chunk_rows = run(sweep, ids, settings.backend, &|done, total| {
                    on_event(Event::Progress {
                        chunk: c,
                        done,
                        total,
                    })
                })?;
            }
            Some(target) => {
                // Slices of a multiple of 64 instances from the chunk's start, so the SIMD
                // packs are the whole chunk's and so are the rows; a cancellation between
                // slices drops the unfinished chunk.
                let mut size = 64usize;
                while chunk_rows.len() < ids.len() {
                    if !chunk_rows.is_empty() && cancelled() {
                        return Err(SweepError::Cancelled {
                            done: c,
                            chunks: plan.chunks,
                            kept: work.as_ref().map(|w| w.dir().to_path_buf()),
                        });
                    }
                    let start = chunk_rows.len();
                    let end = (start + size).min(ids.len());
                    let ts = Instant::now();
                    let part = run(sweep, &ids[start..end], settings.backend, &|done, _| {
                        on_event(Event::Progress {
                            chunk: c,
                            done: start + done,
                            total: ids.len(),
                        })
                    })?;
                    chunk_rows.extend(part);
                    let took = ts.elapsed().as_secs_f64().max(1e-4);
                    size = ((size as f64 * target / took) as usize).clamp(64, 1 << 16) / 64 * 64;
                }
            }
        }
        let dt = t0.elapsed().as_secs_f64();
        match work.as_mut() {
            Some(w) => {
                w.finish_chunk(sweep, &chunk_rows, dt)?;
                wall_s = w.checkpoint.wall_s;
            }
            None => wall_s += dt,
        }
        rows.extend(chunk_rows);
        let elapsed_s = started.elapsed().as_secs_f64();
        on_event(Event::ChunkDone {
            chunk: c,
            chunks: plan.chunks,
            rows: rows.len(),
            instances: which.len(),
            wall_s: dt,
            elapsed_s,
            left_s: elapsed_s / (c + 1 - resumed) as f64 * (plan.chunks - c - 1) as f64,
        });
    }
    Ok(Finished { rows, wall_s, work })
}

/// Seconds `left` should take on a CPU `backend`: a batch of up to 64 of them (enough to fill
/// the SIMD lanes of every thread) run for k and then 3k steps (k a tenth of a run's steps, at
/// most 1000), the step's cost the difference of the two times over 2k steps, so that what a
/// batch costs whatever its length (lowering the designs, starting the threads, warming the
/// caches) does not count as stepping: on short calibration batches it is most of the time.
/// That fixed cost is counted once for each of the `chunks` left.
fn estimate(sweep: &Sweep, left: &[usize], chunks: usize, backend: &Backend) -> Option<f64> {
    if backend.name().starts_with("gpu") || left.is_empty() {
        return None;
    }
    let cfg = sweep.batch_config();
    let steps = cfg.steps();
    let k = (steps / 10).clamp(1, 1000);
    let n = left.len().min(64);
    let jobs: Vec<Job> = left[..n]
        .iter()
        .filter_map(|&i| sweep.design_of(i).ok())
        .map(|d| Job::new(d.swimmer(), d.default_inputs(), rest_state()))
        .collect();
    if jobs.is_empty() {
        return None;
    }
    let timed = |steps: u64| -> Option<f64> {
        let cal = BatchConfig {
            duration_s: steps as f64 * cfg.dt_s,
            ..cfg
        };
        let t0 = Instant::now();
        backend.run(&jobs, &cal, &|_, _| {}).ok()?;
        Some(t0.elapsed().as_secs_f64())
    };
    let (short, long) = (timed(k)?, timed(3 * k)?);
    Some(extrapolate(
        [short, long],
        k,
        jobs.len(),
        steps * left.len() as u64,
        chunks,
    ))
}

/// The seconds of `instance_steps` run in `chunks` batches, from a batch of `jobs` instances
/// timed at k and 3k steps (`timed` = [short, long]): the step's cost per instance from the
/// difference, the fixed cost of a batch from what the short one took beyond its steps.
fn extrapolate(timed: [f64; 2], k: u64, jobs: usize, instance_steps: u64, chunks: usize) -> f64 {
    let [short, long] = timed;
    // A noisy pair (the long batch no slower) falls back to the long batch's own rate.
    let per_step = if long > short {
        (long - short) / (2 * k) as f64
    } else {
        long / (3 * k) as f64
    };
    let fixed = (short - per_step * k as f64).max(0.0);
    per_step / jobs as f64 * instance_steps as f64 + fixed * chunks as f64
}

#[cfg(test)]
mod tests {
    use super::extrapolate;

    /// Batches that cost a fixed 0.4 s plus 2 µs an instance-step: the two timings give the
    /// whole sweep's time exactly, where the short batch's own rate (fixed cost counted as
    /// stepping) would read it several times too long.
    #[test]
    fn the_estimate_separates_a_batchs_fixed_cost_from_its_steps() {
        let (fixed, per, jobs, k) = (0.4, 2e-6, 64usize, 500u64);
        let batch = |steps: u64| fixed + per * (jobs as u64 * steps) as f64;
        let (instance_steps, chunks) = (273 * 7500u64, 5);
        let exact = per * instance_steps as f64 + fixed * chunks as f64;
        let got = extrapolate([batch(k), batch(3 * k)], k, jobs, instance_steps, chunks);
        assert!((got / exact - 1.0).abs() < 1e-9, "{got} against {exact}");
        let naive = batch(k) / (jobs as u64 * k) as f64 * instance_steps as f64;
        assert!(naive > 4.0 * exact, "{naive} against {exact}");
        // A pair whose long batch came out no slower steps at the long batch's rate, the short
        // one's excess over it a fixed cost.
        let noisy = extrapolate([1.0, 0.9], k, jobs, instance_steps, chunks);
        let rate = 0.9 / (3 * k * jobs as u64) as f64;
        let by_long = rate * instance_steps as f64 + (1.0 - 0.3) * chunks as f64;
        assert!((noisy / by_long - 1.0).abs() < 1e-9, "{noisy} against {by_long}");
    }
}

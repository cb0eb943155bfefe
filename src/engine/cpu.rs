//! The CPU batch runner: rayon over instances, each advanced by the f64 Rust step.

use super::{BatchConfig, Job, Outcome, run_one};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Runs every job; `progress` is called with the number of instances finished so far.
/// A diverging instance is flagged in its outcome and the rest go on.
pub fn run(jobs: &[Job], cfg: &BatchConfig, progress: &(dyn Fn(usize) + Sync)) -> Vec<Outcome> {
    let done = AtomicUsize::new(0);
    jobs.par_iter()
        .map(|j| {
            let o = run_one(j, cfg);
            progress(done.fetch_add(1, Ordering::Relaxed) + 1);
            o
        })
        .collect()
}

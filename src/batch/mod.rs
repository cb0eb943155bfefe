//! Many swimmer instances at once, each with its own design and tail gains.
//!
//! The CPU runner ([`cpu`]) advances every instance with the f64 Rust step on a rayon pool and
//! accumulates the summary metrics of [`metrics`] as it goes; it is the reference the tests
//! trust. The GPU runner ([`gpu`]) lowers each instance to the f32 layout of [`layout`] and
//! advances it in `shaders/step.wgsl`.

pub mod cpu;
pub mod gpu;
pub mod layout;
pub mod metrics;

use crate::model::swimmer::{Inputs, Mode, State, Swimmer};
use metrics::{Accumulator, Windows};

/// One instance: its precomputed swimmer, commands and initial state.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The swimmer (every design constant precomputed).
    pub swimmer: Swimmer,
    /// Commands, held for the run.
    pub inputs: Inputs,
    /// Initial state.
    pub initial: State,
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

/// Advances one instance `cfg.steps()` steps, accumulating its metrics; the reference that
/// both [`cpu`] and `caudal simulate` use.
pub fn run_one(job: &Job, cfg: &BatchConfig) -> Outcome {
    let steps = cfg.steps();
    let windows = Windows::new(steps, cfg.dt_s, job.inputs.tail.freq_hz);
    let mut acc = Accumulator::default();
    let mut s = job.initial;
    for k in 0..steps {
        match job
            .swimmer
            .step_rk4_with_loads(&s, &job.inputs, cfg.mode, cfg.dt_s)
        {
            Ok((next, loads)) => {
                acc.observe(&windows, k, &s, &loads);
                s = next;
            }
            Err(e) => {
                acc.diverged = Some((k, e));
                break;
            }
        }
    }
    Outcome {
        acc,
        windows,
        final_state: s,
    }
}

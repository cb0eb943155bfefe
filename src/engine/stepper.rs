//! The one stepping loop: fixed-step RK4 over a [`Swimmer`] from an initial state, with the
//! commands from an [`InputSource`], telling an [`Observer`] about every step. The batch runner
//! (metrics and tracking error), `simulate` (frames of a trajectory) and `replay` (states at the
//! recording's frames) are all this loop with different observers; nothing else in the project
//! steps a swimmer.
//!
//! A step that fails (gimbal lock, a non-finite state) ends the loop: the observer has seen every
//! step before it, and [`Stepped::failure`] says which step failed and why. No state after a
//! failure is ever handed on.

use crate::model::swimmer::{Inputs, Loads, Mode, State, StepError, Swimmer};

/// The commands at each step.
pub trait InputSource {
    /// The inputs held over step `k`.
    fn at(&self, k: u64) -> &Inputs;
}

/// Commands held for the whole run.
impl InputSource for Inputs {
    #[inline(always)]
    fn at(&self, _k: u64) -> &Inputs {
        self
    }
}

/// Commands per frame of a recording: step `k` takes frame `k / steps_per_frame`'s (the last
/// frame's past the end).
#[derive(Debug, Clone, Copy)]
pub struct PerFrame<'a> {
    /// Inputs per frame, from the loop's first frame on.
    pub inputs: &'a [Inputs],
    /// RK4 steps per frame (≥ 1).
    pub steps_per_frame: u64,
}

impl InputSource for PerFrame<'_> {
    #[inline]
    fn at(&self, k: u64) -> &Inputs {
        let f = (k / self.steps_per_frame) as usize;
        &self.inputs[f.min(self.inputs.len() - 1)]
    }
}

/// What a caller records while the loop steps.
pub trait Observer {
    /// Step `k` went from `before` to `after`; `loads` are those of its first RK4 stage (at
    /// `before`).
    fn step(&mut self, k: u64, before: &State, loads: &Loads, after: &State);
}

/// Observes nothing.
impl Observer for () {
    #[inline(always)]
    fn step(&mut self, _: u64, _: &State, _: &Loads, _: &State) {}
}

/// Two observers, in order.
impl<A: Observer, B: Observer> Observer for (A, B) {
    #[inline(always)]
    fn step(&mut self, k: u64, before: &State, loads: &Loads, after: &State) {
        self.0.step(k, before, loads, after);
        self.1.step(k, before, loads, after);
    }
}

/// Keeps the state after every `every` steps (a frame), after the initial one.
#[derive(Debug, Clone, PartialEq)]
pub struct Frames {
    /// Steps per frame (≥ 1).
    pub every: u64,
    /// The states at frames 0 (initial), 1, 2, ...
    pub states: Vec<State>,
}

impl Frames {
    /// Starting from `initial`, with room for `frames` more.
    pub fn new(initial: State, every: u64, frames: usize) -> Self {
        let mut states = Vec::with_capacity(frames + 1);
        states.push(initial);
        Self {
            every: every.max(1),
            states,
        }
    }
}

impl Observer for Frames {
    #[inline]
    fn step(&mut self, k: u64, _: &State, _: &Loads, after: &State) {
        if (k + 1).is_multiple_of(self.every) {
            self.states.push(*after);
        }
    }
}

/// How the loop ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stepped {
    /// The last good state (the initial one if the first step failed).
    pub final_state: State,
    /// `Some((k, why))` if step `k` failed.
    pub failure: Option<(u64, StepError)>,
}

/// Advances `steps` RK4 steps of `dt` seconds from `initial` in `mode`, the inputs of step `k`
/// from `inputs.at(k)`, telling `observer` about each.
#[inline]
pub fn advance<I: InputSource + ?Sized, O: Observer + ?Sized>(
    sw: &Swimmer,
    inputs: &I,
    mode: Mode,
    dt: f64,
    initial: State,
    steps: u64,
    observer: &mut O,
) -> Stepped {
    let mut s = initial;
    for k in 0..steps {
        match sw.step_rk4_with_loads(&s, inputs.at(k), mode, dt) {
            Ok((next, loads)) => {
                observer.step(k, &s, &loads, &next);
                s = next;
            }
            Err(e) => {
                return Stepped {
                    final_state: s,
                    failure: Some((k, e)),
                };
            }
        }
    }
    Stepped {
        final_state: s,
        failure: None,
    }
}

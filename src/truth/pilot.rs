//! The pilot: a person at a radio stick who follows a run's plan late and irregularly.
//!
//! - Decides at irregular moments (every 0.3-1.0 s, uniformly), from what the swimmer was
//!   doing then; each decision reaches the stick after a reaction delay drawn log-normally
//!   around the case's median (σ_ln = 0.3; human choice reaction times, Luce 1986).
//! - Each decision carries its own irregularity: the plan's frequency and amplitude times
//!   1 + ε·N(0, 1).
//! - On straight legs the pilot holds the heading with small bias corrections (a gain of 0.3
//!   rad of bias per rad of heading error, at most 0.05 rad); in a turn the bias stays until
//!   the heading has come round by the plan's angle.
//! - The stick moves at finite rates (1 Hz/s, 0.6 rad/s of amplitude, 0.4 rad/s of bias) and
//!   its values are quantised (0.005 Hz, 0.0025 rad), as a radio's trims are: the recorded
//!   `cmd_*` columns are these values.

use super::sim::Stick;
use crate::io::rng::Rng;

/// What a run asks of the pilot.
#[derive(Debug, Clone, PartialEq)]
pub enum Plan {
    /// Swim straight at one frequency and amplitude.
    Straight {
        /// Frequency (Hz).
        freq_hz: f64,
        /// Amplitude (rad).
        amp_rad: f64,
    },
    /// Swim straight, then at `at_s` bias the tail until the heading has turned by `angle_rad`
    /// (positive bias turns to port, ψ decreasing), then hold the new heading.
    Turn {
        /// Frequency (Hz).
        freq_hz: f64,
        /// Amplitude (rad).
        amp_rad: f64,
        /// Bias (rad), its sign the turn's direction.
        bias_rad: f64,
        /// When the turn starts (s).
        at_s: f64,
        /// How far to turn (rad).
        angle_rad: f64,
    },
    /// The frequency swept linearly from `freq_hz[0]` to `freq_hz[1]` and back over the swim.
    Sweep {
        /// Low and high frequency (Hz).
        freq_hz: [f64; 2],
        /// Amplitude (rad).
        amp_rad: f64,
    },
}

/// The pilot's character.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PilotSpec {
    /// Median reaction delay (s).
    pub reaction_s: f64,
    /// Relative irregularity ε of frequency and amplitude.
    pub irregularity: f64,
    /// Whether the pilot holds the heading on straight legs.
    pub heading_hold: bool,
}

impl Default for PilotSpec {
    fn default() -> Self {
        Self {
            reaction_s: 0.35,
            irregularity: 0.03,
            heading_hold: true,
        }
    }
}

/// A pilot flying one run.
#[derive(Debug, Clone)]
pub struct Pilot {
    plan: Plan,
    spec: PilotSpec,
    swim_s: f64,
    heading: f64,
    turned: bool,
    next_decision: f64,
    pending: Vec<(f64, Stick)>,
    wanted: Stick,
    stick: Stick,
    rng: Rng,
}

fn quantise(v: f64, q: f64) -> f64 {
    (v / q).round() * q
}

fn toward(v: f64, target: f64, max_step: f64) -> f64 {
    v + (target - v).clamp(-max_step, max_step)
}

impl Pilot {
    /// A pilot for `plan`, swimming until `swim_s` and then coasting, starting at heading
    /// `heading`.
    pub fn new(plan: Plan, spec: PilotSpec, swim_s: f64, heading: f64, seed: u64) -> Self {
        Self {
            plan,
            spec,
            swim_s,
            heading,
            turned: false,
            next_decision: 0.0,
            pending: Vec::new(),
            wanted: Stick::default(),
            stick: Stick::default(),
            rng: Rng::new(seed),
        }
    }

    fn planned(&self, t: f64) -> (f64, f64, f64) {
        match &self.plan {
            Plan::Straight { freq_hz, amp_rad } => (*freq_hz, *amp_rad, 0.0),
            Plan::Turn {
                freq_hz,
                amp_rad,
                bias_rad,
                at_s,
                ..
            } => {
                let b = if t >= *at_s && !self.turned {
                    *bias_rad
                } else {
                    0.0
                };
                (*freq_hz, *amp_rad, b)
            }
            Plan::Sweep { freq_hz, amp_rad } => {
                let x = (t / self.swim_s).clamp(0.0, 1.0);
                let tri = 1.0 - (2.0 * x - 1.0).abs();
                (freq_hz[0] + (freq_hz[1] - freq_hz[0]) * tri, *amp_rad, 0.0)
            }
        }
    }

    /// The stick at time `t` (s), the swimmer's heading being `psi` (rad); call once a frame,
    /// frames `dt` (s) apart.
    pub fn stick(&mut self, t: f64, psi: f64, dt: f64) -> Stick {
        if t >= self.next_decision {
            if let Plan::Turn {
                at_s, angle_rad, ..
            } = self.plan
                && t >= at_s
                && !self.turned
                && (psi - self.heading).abs() >= angle_rad.abs()
            {
                self.turned = true;
                self.heading = psi;
            }
            let (f, a, b) = self.planned(t);
            let turning = b != 0.0;
            let hold = if self.spec.heading_hold && !turning {
                (0.3 * (psi - self.heading)).clamp(-0.05, 0.05)
            } else {
                0.0
            };
            let irr = self.spec.irregularity;
            let mut want = Stick {
                freq_hz: f * (1.0 + irr * self.rng.normal()),
                amp_rad: a * (1.0 + irr * self.rng.normal()),
                bias_rad: b + hold,
            };
            if t >= self.swim_s {
                want.amp_rad = 0.0;
                want.bias_rad = 0.0;
            }
            let delay = if t == 0.0 {
                0.0
            } else {
                self.spec.reaction_s * (0.3 * self.rng.normal()).exp()
            };
            self.pending.push((t + delay, want));
            self.next_decision = t + 0.3 + 0.7 * self.rng.uniform();
        }
        // Coasting starts on time: the pilot lets go of the stick at the plan's end.
        if t >= self.swim_s {
            self.pending.clear();
            self.wanted.amp_rad = 0.0;
            self.wanted.bias_rad = 0.0;
        }
        while let Some(k) = self.pending.iter().position(|(at, _)| *at <= t) {
            self.wanted = self.pending.remove(k).1;
        }
        let s = &mut self.stick;
        s.freq_hz = toward(s.freq_hz, self.wanted.freq_hz, 1.0 * dt);
        s.amp_rad = toward(s.amp_rad, self.wanted.amp_rad, 0.6 * dt);
        s.bias_rad = toward(s.bias_rad, self.wanted.bias_rad, 0.4 * dt);
        if t == 0.0 {
            s.freq_hz = self.wanted.freq_hz;
        }
        Stick {
            freq_hz: quantise(s.freq_hz, 0.005),
            amp_rad: quantise(s.amp_rad, 0.0025),
            bias_rad: quantise(s.bias_rad, 0.0025),
        }
    }
}

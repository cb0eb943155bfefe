//! Summary metrics accumulated while stepping, so a batch reads back per-instance summaries,
//! not trajectories: windowed means of surge speed, speed over ground, yaw rate, thrust power
//! and fin power, coarse surge samples for the rise time, and the divergence flag.
//!
//! The window is the last whole tail beats of the run: five, or as many as fit in a third of
//! it (a third of the run when the tail is still). The window before it gives the steadiness
//! check. Powers use the loads of each RK4 step's first stage:
//!
//! ```text
//! thrust power  P_T = F_x,fin · u          (useful work on the body)
//! fin power     P_F = −F_y,fin · ḣ_T        (what the tail spends heaving the fin)
//! efficiency    η = ⟨P_T⟩ / ⟨P_F⟩            cost of transport  ⟨P_F⟩ / (m·ū)  (J/(kg·m))
//! ```

use crate::model::num::Real;
use crate::model::swimmer::{Loads, STATE_LEN, State, StepError, idx};

/// The stepping loop's observer that accumulates an instance's metrics (and, given a
/// reference, its tracking error) as it steps.
pub struct Observe<'a> {
    /// The windows.
    pub windows: &'a Windows,
    /// The sums.
    pub acc: &'a mut Accumulator,
    /// The recorded velocities to track, if any.
    pub reference: Option<&'a super::Reference>,
    /// The tail plate's pivot x (m), for the hinge moment.
    pub pivot_x_m: f64,
}

impl super::stepper::Observer for Observe<'_> {
    #[inline(always)]
    fn step(&mut self, k: u64, before: &State, loads: &Loads, after: &State) {
        self.acc
            .observe(self.windows, k, before, loads, self.pivot_x_m);
        if let Some(r) = self.reference {
            self.acc.track(r, k + 1, after);
        }
    }
}

/// Coarse surge-speed sampling rate for the rise time (Hz).
pub const SAMPLE_HZ: f64 = 10.0;

/// The step counts that define the windows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Windows {
    /// Total steps.
    pub steps: u64,
    /// First step of the averaging window.
    pub window_start: u64,
    /// First step of the window before it (for the steadiness check).
    pub prev_start: u64,
    /// Steps between surge samples.
    pub sample_every: u64,
    /// Surge samples in one tail beat (1 with the tail still), for the rise time.
    pub beat_samples: u64,
}

impl Windows {
    /// For a run of `steps` steps of `dt` seconds at tail frequency `freq_hz`.
    pub fn new(steps: u64, dt: f64, freq_hz: f64) -> Self {
        let total = steps as f64 * dt;
        let mut window = total / 3.0;
        if freq_hz > 0.0 {
            let beats = 5.0_f64.min((total / 3.0 * freq_hz).floor()).max(1.0);
            window = (beats / freq_hz).min(total / 2.0);
        }
        let w = ((window / dt).round() as u64).clamp(1, steps.max(1));
        Self {
            steps,
            window_start: steps - w,
            prev_start: steps.saturating_sub(2 * w),
            sample_every: ((1.0 / SAMPLE_HZ / dt).round() as u64).max(1),
            beat_samples: if freq_hz > 0.0 {
                ((SAMPLE_HZ / freq_hz).round() as u64).max(1)
            } else {
                1
            },
        }
    }

    /// Length of the window (steps).
    pub fn window_steps(&self) -> u64 {
        self.steps - self.window_start
    }
}

/// Running sums for one instance.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Accumulator {
    /// Σu over the window.
    pub sum_u: f64,
    /// Σu over the window before.
    pub sum_u_prev: f64,
    /// Σ|(u, v)| over the window.
    pub sum_speed: f64,
    /// Σr over the window.
    pub sum_r: f64,
    /// ΣP_T over the window.
    pub sum_thrust_power: f64,
    /// ΣP_F over the window.
    pub sum_fin_power: f64,
    /// max |α| over the window (rad).
    pub max_alpha: f64,
    /// max |moment of the fin's load about the tail plate's pivot| over the window (N·m).
    pub max_hinge_moment: f64,
    /// u every `sample_every` steps from step 0.
    pub u_samples: Vec<f64>,
    /// Step and cause of divergence.
    pub diverged: Option<(u64, StepError)>,
    /// Σ squared tracking error of u, v, r against a reference, and the frames compared.
    pub tracking: [f64; 3],
    /// Frames compared per channel.
    pub tracked_frames: [u64; 3],
    /// With a recording reference: the (u, v, r) error at every reference frame (NaN where
    /// not compared).
    pub residuals: Vec<[f64; 3]>,
}

/// What the window sums take from one step that started from `s` with first-stage loads `l`:
/// `[u, |(u, v)|, r, P_T, P_F, |α|, |hinge moment|]` (the last two are peaks, the rest sums),
/// in every lane: the scalar and the SIMD runners both use it.
#[inline(always)]
pub fn step_terms<T: Real>(s: &[T; STATE_LEN], l: &Loads<T>, pivot_x_m: T) -> [T; 7] {
    let (u, v) = (s[idx::U], s[idx::V]);
    [
        u,
        (u * u + v * v).sqrt(),
        s[idx::R],
        l.fin.fx * u,
        -(l.fin.fy * l.motion.h_dot),
        l.fin.alpha.abs(),
        l.fin.hinge_moment(pivot_x_m).abs(),
    ]
}

impl Accumulator {
    /// Records step `k` that started from `s` with first-stage loads `l`.
    #[inline]
    pub fn observe(&mut self, w: &Windows, k: u64, s: &State, l: &Loads, pivot_x_m: f64) {
        let u = s[idx::U];
        if k.is_multiple_of(w.sample_every) {
            self.u_samples.push(u);
        }
        if k >= w.window_start {
            self.add_window(&step_terms(s, l, pivot_x_m));
        } else if k >= w.prev_start {
            self.sum_u_prev += u;
        }
    }

    /// Adds one window step's [`step_terms`].
    #[inline(always)]
    pub fn add_window(&mut self, t: &[f64; 7]) {
        self.sum_u += t[0];
        self.sum_speed += t[1];
        self.sum_r += t[2];
        self.sum_thrust_power += t[3];
        self.sum_fin_power += t[4];
        self.max_alpha = self.max_alpha.max(t[5]);
        self.max_hinge_moment = self.max_hinge_moment.max(t[6]);
    }
}

impl Accumulator {
    /// After step count `done`, compares the state with the reference at frame boundaries.
    #[inline]
    pub fn track(&mut self, r: &super::Reference, done: u64, s: &State) {
        if !done.is_multiple_of(r.steps_per_frame) {
            return;
        }
        let f = (done / r.steps_per_frame) as usize;
        if r.record && self.residuals.is_empty() {
            self.residuals = vec![[f64::NAN; 3]; r.uvr.len()];
        }
        if let Some(m) = r.uvr.get(f) {
            for (c, k) in [idx::U, idx::V, idx::R].into_iter().enumerate() {
                if m[c].is_finite() {
                    let e = s[k] - m[c];
                    self.tracking[c] += e * e;
                    self.tracked_frames[c] += 1;
                    if r.record {
                        self.residuals[f][c] = e;
                    }
                }
            }
        }
    }
}

/// The metrics of one instance, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Metrics {
    /// Mean surge speed ū over the window (m/s).
    pub mean_u_m_s: f64,
    /// Whether ū differs from the window before by under 2 %.
    pub steady: bool,
    /// Mean speed over ground (m/s).
    pub mean_speed_m_s: f64,
    /// Mean yaw rate (rad/s).
    pub mean_r_rad_s: f64,
    /// Mean thrust power (W).
    pub thrust_power_w: f64,
    /// Mean fin power (W).
    pub fin_power_w: f64,
    /// Peak |α| of the caudal fin in the window (rad).
    pub max_alpha_rad: f64,
    /// Peak |moment of the fin's load about the tail plate's pivot| in the window (N·m): the
    /// torque the servo must hold.
    pub max_hinge_moment_n_m: f64,
    /// First time u reached 90 % of ū (s), at the sampling rate's resolution.
    pub time_to_90pct_s: Option<f64>,
    /// The window (s).
    pub window_s: f64,
}

impl Accumulator {
    /// The metrics; `None` for a diverged instance.
    pub fn finish(&self, w: &Windows, dt: f64) -> Option<Metrics> {
        if self.diverged.is_some() {
            return None;
        }
        let n = w.window_steps() as f64;
        let n_prev = (w.window_start - w.prev_start).max(1) as f64;
        let u = self.sum_u / n;
        let u_prev = self.sum_u_prev / n_prev;
        Some(Metrics {
            mean_u_m_s: u,
            steady: ((u - u_prev) / u).abs() < 0.02,
            mean_speed_m_s: self.sum_speed / n,
            mean_r_rad_s: self.sum_r / n,
            thrust_power_w: self.sum_thrust_power / n,
            fin_power_w: self.sum_fin_power / n,
            max_alpha_rad: self.max_alpha,
            max_hinge_moment_n_m: self.max_hinge_moment,
            time_to_90pct_s: rise_time(&self.u_samples, w.beat_samples as usize, u)
                .map(|i| i as f64 * w.sample_every as f64 * dt),
            window_s: n * dt,
        })
    }
}

/// The first sample from which the surge speed, averaged over a tail beat centred on each
/// sample, stays at or above 90 % of `steady`: a start-up overshoot or a dip within the beat
/// does not count as having reached it.
fn rise_time(samples: &[f64], beat: usize, steady: f64) -> Option<usize> {
    if steady.is_nan() || steady <= 0.0 || samples.is_empty() {
        return None;
    }
    let h = beat / 2;
    let mut prefix = vec![0.0; samples.len() + 1];
    for (i, x) in samples.iter().enumerate() {
        prefix[i + 1] = prefix[i] + x;
    }
    let smooth = |i: usize| {
        let (a, b) = (i.saturating_sub(h), (i + h + 1).min(samples.len()));
        (prefix[b] - prefix[a]) / (b - a) as f64
    };
    match (0..samples.len()).rev().find(|&i| smooth(i) < 0.9 * steady) {
        None => Some(0),
        Some(last) if last + 1 < samples.len() => Some(last + 1),
        Some(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::rise_time;

    #[test]
    fn an_overshoot_is_not_the_rise() {
        // Rises, overshoots at samples 2-3, falls back below 90 %, then settles from 8 on.
        let u = [0.0, 0.5, 1.0, 0.95, 0.6, 0.6, 0.7, 0.8, 0.95, 1.0, 1.0, 1.0];
        assert_eq!(rise_time(&u, 1, 1.0), Some(8));
        // An oscillation within a beat does not hold it back once the beat's mean is there.
        let v: Vec<f64> = (0..40)
            .map(|i| (i as f64 / 10.0).min(1.0) + 0.15 * if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let t = rise_time(&v, 2, 1.0).unwrap();
        assert!((8..=10).contains(&t), "{t}");
        assert_eq!(rise_time(&[0.0, 0.1], 1, 1.0), None);
    }
}

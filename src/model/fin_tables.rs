//! The caudal fin's table-driven transmissions: the identified Volterra series (thesis
//! section 5.3) and a recorded fin motion for replays (Catmull-Rom between samples). Both are
//! read lane by lane in a SIMD pack (`Transmission::motion`).

use super::caudal_fin::{FinMotion, TailCommand};

/// A finite Volterra series from the tail plate angle (thesis section 5.3), as identified by
/// `data::volterra`: ŷ(t) = Σ_terms c·Π u(t − i·T) over the term's lags i.
#[derive(Debug, Clone, PartialEq)]
pub struct VolterraKernel {
    /// Memory (lags 0..lags−1), at most [`MAX_LAGS`].
    pub lags: usize,
    /// Sample period T (s).
    pub sample_period_s: f64,
    /// Each term's lag indices (empty: the constant).
    pub terms: Vec<Vec<usize>>,
    /// Each term's coefficient.
    pub coefficients: Vec<f64>,
}

/// The longest memory a Volterra transmission may have.
pub const MAX_LAGS: usize = 64;

impl VolterraKernel {
    /// Output and its rate for lagged inputs `u[i] = u(t − i·T)` and their rates.
    #[inline]
    pub fn eval_with_rate(&self, u: &[f64], udot: &[f64]) -> (f64, f64) {
        let (mut y, mut yd) = (0.0, 0.0);
        for (t, c) in self.terms.iter().zip(&self.coefficients) {
            let mut v = 1.0;
            for &i in t {
                v *= u[i];
            }
            y += c * v;
            for (a, &i) in t.iter().enumerate() {
                let mut others = 1.0;
                for (b, &j) in t.iter().enumerate() {
                    if b != a {
                        others *= u[j];
                    }
                }
                yd += c * udot[i] * others;
            }
        }
        (y, yd)
    }
}

/// The identified transmission: Volterra series from the tail plate angle θ_TP to the fin's
/// pitch θ_CF and to its lateral displacement at marker 7, h_CF; the heave at the fin's
/// hydrodynamic centre follows along the rigid fin, h_T = h_CF + d·sin θ_CF with d the
/// hydrodynamic centre's x minus marker 7's. Under a constant command the tail plate angle at
/// the lags is known exactly from the phase, θ_TP(t − iT) = A·sin(φ − ωiT) + B, so the series
/// needs no stored history.
#[derive(Debug, Clone, PartialEq)]
pub struct VolterraTransmission {
    /// θ_TP → θ_CF.
    pub pitch: VolterraKernel,
    /// θ_TP → h_CF (marker 7).
    pub heave: VolterraKernel,
    /// d = x_T − x_7 (m).
    pub marker7_to_hc_m: f64,
}

/// A recorded caudal fin motion, sampled at a fixed period, for replaying a run: the fin is
/// driven by what it did in the tank. Between samples it is interpolated by cubic Hermite
/// (Catmull-Rom) pieces, which also give the heave rate.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedFin {
    /// Sample period (s).
    pub period_s: f64,
    /// Tail plate angle θ_TP per sample (rad), reported but not used for the loads.
    pub theta_tp: Vec<f64>,
    /// Fin pitch θ_T per sample (rad).
    pub theta: Vec<f64>,
    /// Heave of the hydrodynamic centre h_T per sample (m).
    pub h: Vec<f64>,
}

/// The segment of a Catmull-Rom spline through samples `v` (period `period`) that holds time
/// `t` (clamped to the samples): its four control values and the fraction f into it, with
/// the tangents m1, m2; `None` for fewer than two samples.
fn catmull_rom_segment(v: &[f64], period: f64, t: f64) -> Option<(f64, f64, f64, f64, f64)> {
    let n = v.len();
    if n < 2 {
        return None;
    }
    let x = (t / period).clamp(0.0, (n - 1) as f64);
    let i = (x.floor() as usize).min(n - 2);
    let p = |k: i64| v[k.clamp(0, n as i64 - 1) as usize];
    let (p0, p1, p2, p3) = (
        p(i as i64 - 1),
        p(i as i64),
        p(i as i64 + 1),
        p(i as i64 + 2),
    );
    Some((x - i as f64, p1, p2, 0.5 * (p2 - p0), 0.5 * (p3 - p1)))
}

/// The second derivative of [`catmull_rom`] (piecewise linear: the spline is C¹, not C²).
pub(crate) fn catmull_rom_second(v: &[f64], period: f64, t: f64) -> f64 {
    let Some((f, p1, p2, m1, m2)) = catmull_rom_segment(v, period, t) else {
        return 0.0;
    };
    let d2 = (12.0 * f - 6.0) * p1
        + (6.0 * f - 4.0) * m1
        + (-12.0 * f + 6.0) * p2
        + (6.0 * f - 2.0) * m2;
    d2 / (period * period)
}

pub(crate) fn catmull_rom(v: &[f64], period: f64, t: f64) -> (f64, f64) {
    let Some((f, p1, p2, m1, m2)) = catmull_rom_segment(v, period, t) else {
        return (v.first().copied().unwrap_or(0.0), 0.0);
    };
    let (f2, f3) = (f * f, f * f * f);
    let value = (2.0 * f3 - 3.0 * f2 + 1.0) * p1
        + (f3 - 2.0 * f2 + f) * m1
        + (-2.0 * f3 + 3.0 * f2) * p2
        + (f3 - f2) * m2;
    let d = (6.0 * f2 - 6.0 * f) * p1
        + (3.0 * f2 - 4.0 * f + 1.0) * m1
        + (-6.0 * f2 + 6.0 * f) * p2
        + (3.0 * f2 - 2.0 * f) * m2;
    (value, d / period)
}

impl VolterraTransmission {
    /// The fin motion for tail phase `phase` (rad) under `cmd`.
    pub fn motion(&self, cmd: &TailCommand, phase: f64) -> FinMotion {
        let omega = 2.0 * std::f64::consts::PI * cmd.freq_hz;
        let n = self.pitch.lags.max(self.heave.lags).min(MAX_LAGS);
        let (mut u, mut ud) = ([0.0; MAX_LAGS], [0.0; MAX_LAGS]);
        for i in 0..n {
            let (s, c) = (phase - omega * i as f64 * self.pitch.sample_period_s).sin_cos();
            u[i] = cmd.amp_rad * s + cmd.bias_rad;
            ud[i] = cmd.amp_rad * omega * c;
        }
        let (theta, theta_dot) = self.pitch.eval_with_rate(&u, &ud);
        let (h7, h7_dot) = self.heave.eval_with_rate(&u, &ud);
        let (st, ct) = theta.sin_cos();
        FinMotion {
            theta_tp: u[0],
            h: h7 + self.marker7_to_hc_m * st,
            h_dot: h7_dot + self.marker7_to_hc_m * ct * theta_dot,
            theta,
        }
    }

    /// ḧ_T by a central difference of the heave rate over 1e-4 s.
    pub fn heave_acceleration(&self, cmd: &TailCommand, phase: f64) -> f64 {
        let omega = 2.0 * std::f64::consts::PI * cmd.freq_hz;
        let dt = 1e-4;
        let a = self.motion(cmd, phase + omega * dt).h_dot;
        let b = self.motion(cmd, phase - omega * dt).h_dot;
        (a - b) / (2.0 * dt)
    }
}

impl RecordedFin {
    /// The recorded motion at time `t` (s) from the first sample.
    pub fn motion(&self, t: f64) -> FinMotion {
        let (theta, _) = catmull_rom(&self.theta, self.period_s, t);
        let (h, h_dot) = catmull_rom(&self.h, self.period_s, t);
        let (theta_tp, _) = catmull_rom(&self.theta_tp, self.period_s, t);
        FinMotion {
            theta_tp,
            h,
            h_dot,
            theta,
        }
    }
}

//! The transmission: how the pilot's tail command becomes the caudal fin's heave and pitch.
//! The linear law of thesis section 3.6.2, the identified Volterra series of section 5.3, and a
//! recorded fin motion for replays (Catmull-Rom between samples); the tables are read lane by
//! lane in a SIMD pack ([`Transmission::motion`]). The fin's loads are in
//! [`caudal_fin`](crate::model::caudal_fin).
//!
//! ## Kinematics (eq. 3.44-3.46)
//!
//! The tail command drives the tail plate angle `θ_TP = A·sin φ + B` with the tail phase
//! `φ̇ = 2π f`. The default [`LinearTransmission`] (section 3.6.2) turns it into the fin's
//! heave at its hydrodynamic centre and its pitch:
//!
//! ```text
//! h_T = −L_t·θ_TP = H_To·sin(φ + π) + h_Tb      H_To = L_t·A,  h_Tb = −L_t·B
//! θ_T = −κ·A·sin(φ + φ_T) + g_b·B
//! ```
//!
//! with `L_t` the tail length (tail plate to fin hydrodynamic centre), `κ` the pitch/heave
//! ratio (pitch amplitude over heave amplitude in tail lengths, Θ_To = κ·H_To/L_t) and `φ_T` the
//! phase by which pitch leads heave (about 90°). Signs follow the run format: θ is the angle of
//! the forward-pointing chord from b x, positive towards +b y, so a tail bent towards +b y has
//! h > 0 and θ < 0, and a rigid tail held at a bias has θ_T = B (g_b = 1).
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.6.2, 5.3 and 5.4 (figure 5-15).

use crate::model::num::{Gather, Real};

/// The pilot's tail command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TailCommand<T = f64> {
    /// Tail beat frequency f (Hz, ≥ 0).
    pub freq_hz: T,
    /// Tail plate amplitude A (rad).
    pub amp_rad: T,
    /// Tail plate bias B (rad).
    pub bias_rad: T,
}

crate::model::num::gather_fields!(TailCommand {
    freq_hz,
    amp_rad,
    bias_rad
});

impl<T: Real> TailCommand<T> {
    /// Lane `i`'s command.
    #[inline]
    pub fn lane(&self, i: usize) -> TailCommand {
        TailCommand {
            freq_hz: self.freq_hz.lane(i),
            amp_rad: self.amp_rad.lane(i),
            bias_rad: self.bias_rad.lane(i),
        }
    }
}

/// The fin's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinMotion<T = f64> {
    /// Tail plate angle θ_TP (rad).
    pub theta_tp: T,
    /// Heave h_T of the fin's hydrodynamic centre (m).
    pub h: T,
    /// Heave rate ḣ_T (m/s).
    pub h_dot: T,
    /// Pitch θ_T (rad).
    pub theta: T,
    /// Forward shift of the hydrodynamic centre from its station x_T as the tail bends (m; 0
    /// where the motion carries no chain geometry).
    pub x: T,
    /// Its rate (m/s).
    pub x_dot: T,
    /// 1 where `x` and `x_dot` come from the tail's recorded chain (which then replaces the
    /// single hinge's arc, `FinArc`), 0 elsewhere.
    pub chain: T,
}

impl<T: Real> FinMotion<T> {
    /// From each lane's motion (on the stack: the scalar replay calls this every evaluation).
    #[inline(always)]
    pub fn from_lanes(f: impl Fn(usize) -> FinMotion) -> Self {
        const { assert!(T::LANES <= crate::model::num::MAX_LANES) };
        let mut m = [FinMotion::default(); crate::model::num::MAX_LANES];
        for (i, mi) in m.iter_mut().enumerate().take(T::LANES) {
            *mi = f(i);
        }
        Self {
            theta_tp: T::from_lanes(|i| m[i].theta_tp),
            h: T::from_lanes(|i| m[i].h),
            h_dot: T::from_lanes(|i| m[i].h_dot),
            theta: T::from_lanes(|i| m[i].theta),
            x: T::from_lanes(|i| m[i].x),
            x_dot: T::from_lanes(|i| m[i].x_dot),
            chain: T::from_lanes(|i| m[i].chain),
        }
    }

    /// `m` in every lane.
    #[inline(always)]
    pub fn splat(m: FinMotion) -> Self {
        Self {
            theta_tp: T::c(m.theta_tp),
            h: T::c(m.h),
            h_dot: T::c(m.h_dot),
            theta: T::c(m.theta),
            x: T::c(m.x),
            x_dot: T::c(m.x_dot),
            chain: T::c(m.chain),
        }
    }

    /// Lane `i`'s motion.
    #[inline]
    pub fn lane(&self, i: usize) -> FinMotion {
        FinMotion {
            theta_tp: self.theta_tp.lane(i),
            h: self.h.lane(i),
            h_dot: self.h_dot.lane(i),
            theta: self.theta.lane(i),
            x: self.x.lane(i),
            x_dot: self.x_dot.lane(i),
            chain: self.chain.lane(i),
        }
    }
}

/// The linear transmission of section 3.6.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTransmission<T = f64> {
    /// Tail length L_t from the tail plate to the fin's hydrodynamic centre (m, > 0).
    pub tail_length_m: T,
    /// Pitch/heave ratio κ = Θ_To/(H_To/L_t) (dimensionless, ≥ 0).
    pub pitch_heave_ratio: T,
    /// Phase φ_T by which pitch leads heave (rad).
    pub pitch_phase_rad: T,
    /// Static pitch per unit tail plate bias g_b (1 for a rigid tail).
    pub pitch_bias_gain: T,
    /// cos φ_T, precomputed by [`LinearTransmission::new`].
    pub pitch_phase_cos: T,
    /// sin φ_T, precomputed by [`LinearTransmission::new`].
    pub pitch_phase_sin: T,
}

crate::model::num::gather_fields!(LinearTransmission {
    tail_length_m,
    pitch_heave_ratio,
    pitch_phase_rad,
    pitch_bias_gain,
    pitch_phase_cos,
    pitch_phase_sin,
});

impl LinearTransmission {
    /// From the tail length (m), pitch/heave ratio, pitch phase lead (rad) and bias gain.
    pub fn new(
        tail_length_m: f64,
        pitch_heave_ratio: f64,
        pitch_phase_rad: f64,
        pitch_bias_gain: f64,
    ) -> Self {
        Self {
            tail_length_m,
            pitch_heave_ratio,
            pitch_phase_rad,
            pitch_bias_gain,
            pitch_phase_cos: pitch_phase_rad.cos(),
            pitch_phase_sin: pitch_phase_rad.sin(),
        }
    }
}

/// Turns tail plate motion into caudal fin heave and pitch; swappable.
#[derive(Debug, Clone, PartialEq)]
pub enum Transmission<T = f64> {
    /// Section 3.6.2.
    Linear(LinearTransmission<T>),
    /// Identified from recorded runs (section 5.3).
    Volterra(Box<VolterraTransmission>),
    /// A recorded fin motion (replay). The tail phase state carries the time since the first
    /// sample: run it with a tail frequency of 1/(2π) Hz, so that φ̇ = 1.
    Recorded(Box<RecordedFin>),
}

impl<T: Real> Transmission<T> {
    /// The fin motion for tail phase `phase` (rad) under `cmd` (the identified and recorded
    /// transmissions lane by lane: they read tables).
    #[inline(always)]
    pub fn motion(&self, cmd: &TailCommand<T>, phase: T) -> FinMotion<T> {
        match self {
            Transmission::Linear(t) => {
                let (s, c) = phase.sin_cos();
                let omega = cmd.freq_hz * (2.0 * std::f64::consts::PI);
                let theta_tp = cmd.amp_rad * s + cmd.bias_rad;
                FinMotion {
                    theta_tp,
                    h: -t.tail_length_m * theta_tp,
                    h_dot: -t.tail_length_m * cmd.amp_rad * omega * c,
                    // sin(φ + φ_T) expanded: φ_T is fixed by the design.
                    theta: -t.pitch_heave_ratio
                        * cmd.amp_rad
                        * (s * t.pitch_phase_cos + c * t.pitch_phase_sin)
                        + t.pitch_bias_gain * cmd.bias_rad,
                    x: T::zero(),
                    x_dot: T::zero(),
                    chain: T::zero(),
                }
            }
            // A pack replays one recording; its lanes (candidate designs of a fit) usually
            // share the time, and then read the splines once.
            Transmission::Recorded(r) => match same_in_every_lane(phase) {
                Some(t) => FinMotion::splat(r.motion(t)),
                None => FinMotion::from_lanes(|i| r.motion(phase.lane(i))),
            },
            Transmission::Volterra(v) => {
                FinMotion::from_lanes(|i| v.motion(&cmd.lane(i), phase.lane(i)))
            }
        }
    }

    /// The fin's heave acceleration ḧ_T (m/s²) for tail phase `phase` under `cmd`: exact for
    /// the linear transmission, the spline's second derivative for a recorded fin, a central
    /// difference of the heave rate (over 1e-4 s) for an identified one.
    #[inline(always)]
    pub fn heave_acceleration(&self, cmd: &TailCommand<T>, phase: T) -> T {
        match self {
            Transmission::Linear(t) => {
                let omega = cmd.freq_hz * (2.0 * std::f64::consts::PI);
                t.tail_length_m * cmd.amp_rad * omega * omega * phase.sin()
            }
            Transmission::Recorded(r) => match same_in_every_lane(phase) {
                Some(t) => T::c(catmull_rom_second(&r.h, r.period_s, t)),
                None => T::from_lanes(|i| catmull_rom_second(&r.h, r.period_s, phase.lane(i))),
            },
            Transmission::Volterra(v) => {
                T::from_lanes(|i| v.heave_acceleration(&cmd.lane(i), phase.lane(i)))
            }
        }
    }
}

/// The value of `x` if every lane holds the same.
#[inline(always)]
fn same_in_every_lane<T: Real>(x: T) -> Option<f64> {
    let first = x.lane(0);
    (1..T::LANES)
        .all(|i| x.lane(i).to_bits() == first.to_bits())
        .then_some(first)
}

impl Gather for Transmission {
    type Packed<V: Real> = Transmission<V>;
    /// Linear transmissions pack lane by lane; a recorded or identified one only when every
    /// instance has the same.
    fn gather<V: Real>(items: &[&Self]) -> Option<Transmission<V>> {
        match items[0] {
            Transmission::Linear(_) => {
                let l: Option<Vec<&LinearTransmission>> = items
                    .iter()
                    .map(|t| match t {
                        Transmission::Linear(l) => Some(l),
                        _ => None,
                    })
                    .collect();
                Some(Transmission::Linear(LinearTransmission::gather::<V>(&l?)?))
            }
            Transmission::Recorded(r) => items
                .iter()
                .all(|t| matches!(t, Transmission::Recorded(o) if o == r))
                .then(|| Transmission::Recorded(r.clone())),
            Transmission::Volterra(v) => items
                .iter()
                .all(|t| matches!(t, Transmission::Volterra(o) if o == v))
                .then(|| Transmission::Volterra(v.clone())),
        }
    }
}

impl Transmission {
    /// Heave amplitude H_To (m) for a tail plate amplitude `amp_rad` (for an identified
    /// transmission, half the peak-to-peak heave over a cycle of 1 Hz and no bias).
    pub fn heave_amplitude_m(&self, amp_rad: f64) -> f64 {
        match self {
            Transmission::Linear(t) => t.tail_length_m * amp_rad.abs(),
            Transmission::Recorded(r) => {
                let (lo, hi) =
                    r.h.iter()
                        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                            (a.min(x), b.max(x))
                        });
                0.5 * (hi - lo)
            }
            Transmission::Volterra(_) => {
                let cmd = TailCommand {
                    freq_hz: 1.0,
                    amp_rad,
                    bias_rad: 0.0,
                };
                let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
                for k in 0..256 {
                    let h = self
                        .motion(&cmd, std::f64::consts::TAU * k as f64 / 256.0)
                        .h;
                    lo = lo.min(h);
                    hi = hi.max(h);
                }
                0.5 * (hi - lo)
            }
        }
    }

    /// For an identified transmission, checks that the fin's motion under `cmd` stays
    /// physical (|θ_CF| ≤ 80°, |h| ≤ `tail_length_m`) over a cycle: a Volterra series has
    /// finite memory, so it cannot go unstable, but its polynomial can run away outside the
    /// amplitudes it was fitted on. The linear transmission always passes.
    pub fn check(&self, cmd: &TailCommand, tail_length_m: f64) -> Result<(), String> {
        if let Transmission::Volterra(_) = self {
            for k in 0..256 {
                let m = self.motion(cmd, std::f64::consts::TAU * k as f64 / 256.0);
                if !(m.theta.abs() <= 80f64.to_radians() && m.h.abs() <= tail_length_m) {
                    return Err(format!(
                        "the identified transmission gives fin pitch {:.1}° and heave {:.4} m at tail plate amplitude {:.1}° and bias {:.1}° (limits 80° and the tail length {:.4} m): the series extrapolates beyond its training data; refit on runs that cover this command, or use fewer lags or a lower degree",
                        m.theta.to_degrees(),
                        m.h,
                        cmd.amp_rad.to_degrees(),
                        cmd.bias_rad.to_degrees(),
                        tail_length_m
                    ));
                }
            }
        }
        Ok(())
    }
}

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
    /// The tail's chain, where the recording gives it: the tail plate's link (its marker to
    /// the fin's root marker, m) and the fin's (the root marker to the hydrodynamic centre,
    /// m); 0 for none.
    pub links_m: [f64; 2],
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
            x: 0.0,
            x_dot: 0.0,
            chain: 0.0,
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
        let (theta, theta_dot) = catmull_rom(&self.theta, self.period_s, t);
        let (h, h_dot) = catmull_rom(&self.h, self.period_s, t);
        let (theta_tp, theta_tp_dot) = catmull_rom(&self.theta_tp, self.period_s, t);
        let mut m = FinMotion {
            theta_tp,
            h,
            h_dot,
            theta,
            ..Default::default()
        };
        // The centre of a chain of two straight links, the tail plate's at θ_TP and the fin's
        // at θ_T, lies L_p(1 − cos θ_TP) + L_f(1 − cos θ_T) ahead of its straight-tail station.
        let [lp, lf] = self.links_m;
        if lp > 0.0 || lf > 0.0 {
            let (stp, ctp) = theta_tp.sin_cos();
            let (st, ct) = theta.sin_cos();
            m.x = lp * (1.0 - ctp) + lf * (1.0 - ct);
            m.x_dot = lp * stp * theta_tp_dot + lf * st * theta_dot;
            m.chain = 1.0;
        }
        m
    }
}

//! The caudal fin: a swept, tapered lifting surface driven in heave and pitch (thesis section
//! 3.6), and the transmission that turns tail plate motion into those fin motions.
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
//! ## Loads
//!
//! The fin's hydrodynamic centre at `(x_T, h_T)` moves through the water with
//! `V = (u − r·h_T, v + r·x_T + ḣ_T)`: the body's sway and yaw rate at the fin's station plus the
//! heave rate. Its path angle is `β = atan2(V_y, V_x)` and the angle of attack
//! `α = θ_T − β`, which for V_x = u and small r is eq. 3.46, `−atan(ḣ/u) + θ`. Quasi-steady lift
//! `C_L = a·α` (eq. 3.51-3.52) acts normal to V, drag `C_D0 + C_L²/(π·AR·e)` (eq. 3.53) along
//! −V, both on `½ρ|V|²S`. Projected onto the body axes the force acts at the hydrodynamic
//! centre, so its yaw moment about O_b is `N = x_T·F_y − h_T·F_x`: the recoil that yaws the
//! body. The fin is a vertical surface; flow along its span (heave w, pitch q) is ignored.
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.6.2-3.6.3 and 5.4 (figure 5-15).

use super::lifting_surface::induced_drag_coefficient;
pub use crate::model::effects::fin::{STALL_SHARPNESS, Stall, Unsteady};

/// The pilot's tail command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TailCommand {
    /// Tail beat frequency f (Hz, ≥ 0).
    pub freq_hz: f64,
    /// Tail plate amplitude A (rad).
    pub amp_rad: f64,
    /// Tail plate bias B (rad).
    pub bias_rad: f64,
}

/// The fin's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinMotion {
    /// Tail plate angle θ_TP (rad).
    pub theta_tp: f64,
    /// Heave h_T of the fin's hydrodynamic centre (m).
    pub h: f64,
    /// Heave rate ḣ_T (m/s).
    pub h_dot: f64,
    /// Pitch θ_T (rad).
    pub theta: f64,
}

/// The linear transmission of section 3.6.2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearTransmission {
    /// Tail length L_t from the tail plate to the fin's hydrodynamic centre (m, > 0).
    pub tail_length_m: f64,
    /// Pitch/heave ratio κ = Θ_To/(H_To/L_t) (dimensionless, ≥ 0).
    pub pitch_heave_ratio: f64,
    /// Phase φ_T by which pitch leads heave (rad).
    pub pitch_phase_rad: f64,
    /// Static pitch per unit tail plate bias g_b (1 for a rigid tail).
    pub pitch_bias_gain: f64,
    /// cos φ_T, precomputed by [`LinearTransmission::new`].
    pub pitch_phase_cos: f64,
    /// sin φ_T, precomputed by [`LinearTransmission::new`].
    pub pitch_phase_sin: f64,
}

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
fn catmull_rom_second(v: &[f64], period: f64, t: f64) -> f64 {
    let Some((f, p1, p2, m1, m2)) = catmull_rom_segment(v, period, t) else {
        return 0.0;
    };
    let d2 = (12.0 * f - 6.0) * p1
        + (6.0 * f - 4.0) * m1
        + (-12.0 * f + 6.0) * p2
        + (6.0 * f - 2.0) * m2;
    d2 / (period * period)
}

fn catmull_rom(v: &[f64], period: f64, t: f64) -> (f64, f64) {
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

/// Turns tail plate motion into caudal fin heave and pitch; swappable.
#[derive(Debug, Clone, PartialEq)]
pub enum Transmission {
    /// Section 3.6.2.
    Linear(LinearTransmission),
    /// Identified from recorded runs (section 5.3).
    Volterra(Box<VolterraTransmission>),
    /// A recorded fin motion (replay). The tail phase state carries the time since the first
    /// sample: run it with a tail frequency of 1/(2π) Hz, so that φ̇ = 1.
    Recorded(Box<RecordedFin>),
}

impl Transmission {
    /// The fin motion for tail phase `phase` (rad) under `cmd`.
    #[inline]
    pub fn motion(&self, cmd: &TailCommand, phase: f64) -> FinMotion {
        match self {
            Transmission::Linear(t) => {
                let (s, c) = phase.sin_cos();
                let omega = 2.0 * std::f64::consts::PI * cmd.freq_hz;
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
                }
            }
            Transmission::Recorded(r) => {
                let (theta, _) = catmull_rom(&r.theta, r.period_s, phase);
                let (h, h_dot) = catmull_rom(&r.h, r.period_s, phase);
                let (theta_tp, _) = catmull_rom(&r.theta_tp, r.period_s, phase);
                FinMotion {
                    theta_tp,
                    h,
                    h_dot,
                    theta,
                }
            }
            Transmission::Volterra(v) => {
                let omega = 2.0 * std::f64::consts::PI * cmd.freq_hz;
                let n = v.pitch.lags.max(v.heave.lags).min(MAX_LAGS);
                let (mut u, mut ud) = ([0.0; MAX_LAGS], [0.0; MAX_LAGS]);
                for i in 0..n {
                    let (s, c) = (phase - omega * i as f64 * v.pitch.sample_period_s).sin_cos();
                    u[i] = cmd.amp_rad * s + cmd.bias_rad;
                    ud[i] = cmd.amp_rad * omega * c;
                }
                let (theta, theta_dot) = v.pitch.eval_with_rate(&u, &ud);
                let (h7, h7_dot) = v.heave.eval_with_rate(&u, &ud);
                let (st, ct) = theta.sin_cos();
                FinMotion {
                    theta_tp: u[0],
                    h: h7 + v.marker7_to_hc_m * st,
                    h_dot: h7_dot + v.marker7_to_hc_m * ct * theta_dot,
                    theta,
                }
            }
        }
    }

    /// The fin's heave acceleration ḧ_T (m/s²) for tail phase `phase` under `cmd`: exact for
    /// the linear transmission, the spline's second derivative for a recorded fin, a central
    /// difference of the heave rate (over 1e-4 s) for an identified one.
    pub fn heave_acceleration(&self, cmd: &TailCommand, phase: f64) -> f64 {
        match self {
            Transmission::Linear(t) => {
                let omega = 2.0 * std::f64::consts::PI * cmd.freq_hz;
                t.tail_length_m * cmd.amp_rad * omega * omega * phase.sin()
            }
            Transmission::Recorded(r) => catmull_rom_second(&r.h, r.period_s, phase),
            Transmission::Volterra(_) => {
                let omega = 2.0 * std::f64::consts::PI * cmd.freq_hz;
                let dt = 1e-4;
                let a = self.motion(cmd, phase + omega * dt).h_dot;
                let b = self.motion(cmd, phase - omega * dt).h_dot;
                (a - b) / (2.0 * dt)
            }
        }
    }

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

/// The caudal fin's precomputed constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaudalFin {
    /// Body-frame x of the hydrodynamic centre x_T (m, negative: behind O_b).
    pub x_m: f64,
    /// ½ρS (kg/m).
    pub half_rho_s: f64,
    /// Lift-curve slope a (per rad, eq. 3.51), times the design's lift-slope scale.
    pub lift_slope_per_rad: f64,
    /// Aspect ratio.
    pub aspect_ratio: f64,
    /// Oswald factor e in (0, 1].
    pub oswald: f64,
    /// Zero-lift (profile) drag coefficient C_D0 (≥ 0).
    pub cd0: f64,
    /// Body-frame x of the tail plate's pivot (m): the servo holds the fin's load about it.
    pub pivot_x_m: f64,
    /// The `lift_stall` effect, if the design enables it.
    pub stall: Option<Stall>,
    /// The `unsteady_lift` effect, if the design enables it.
    pub unsteady: Option<Unsteady>,
}

impl FinLoad {
    /// The moment of the fin's load about the tail plate's pivot at (`pivot_x_m`, 0): what the
    /// servo must hold (N·m; the tail's own inertia and the fin's moment about its
    /// hydrodynamic centre left out, as in the thesis' quasi-steady fin, section 3.6).
    #[inline]
    pub fn hinge_moment(&self, pivot_x_m: f64) -> f64 {
        self.n - pivot_x_m * self.fy
    }
}

/// The fin's forces with the quantities the summaries need.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinLoad {
    /// Force along b x (N).
    pub fx: f64,
    /// Force along b y (N).
    pub fy: f64,
    /// Yaw moment about O_b (N·m).
    pub n: f64,
    /// Quasi-steady angle of attack α (rad).
    pub alpha: f64,
    /// The fin's speed through the water U (m/s).
    pub speed: f64,
}

impl CaudalFin {
    /// Loads for body velocities u, v, yaw rate r and the fin motion `m` (quasi-steady).
    #[inline]
    pub fn load(&self, u: f64, v: f64, r: f64, m: &FinMotion) -> FinLoad {
        self.load_at(u, v, r, m, None)
    }

    /// [`CaudalFin::load`] with the lift at the effective angle `alpha_e` where
    /// `unsteady_lift` gives one.
    #[inline]
    pub fn load_at(&self, u: f64, v: f64, r: f64, m: &FinMotion, alpha_e: Option<f64>) -> FinLoad {
        let vx = u - r * m.h;
        let vy = v + r * self.x_m + m.h_dot;
        let v2 = vx * vx + vy * vy;
        if v2 < 1e-24 {
            return FinLoad::default();
        }
        let speed = v2.sqrt();
        let (ex, ey) = (vx / speed, vy / speed);
        let beta = vy.atan2(vx);
        // Wrap θ − β to (−π, π] so a fin moving backwards meets its trailing edge first.
        let mut alpha = m.theta - beta;
        if alpha > std::f64::consts::PI {
            alpha -= 2.0 * std::f64::consts::PI;
        } else if alpha < -std::f64::consts::PI {
            alpha += 2.0 * std::f64::consts::PI;
        }
        let al = alpha_e.unwrap_or(alpha);
        let cl = self.lift_slope_per_rad * al;
        let cd = self.cd0 + induced_drag_coefficient(cl, self.aspect_ratio, self.oswald);
        let (cl, cd) = match &self.stall {
            None => (cl, cd),
            Some(st) => st.blend(al, cl, cd),
        };
        let q = self.half_rho_s * v2;
        // Lift along the motion direction turned +90° about b z: (−e_y, e_x); drag along −e.
        let fx = q * (-cl * ey - cd * ex);
        let fy = q * (cl * ex - cd * ey);
        FinLoad {
            fx,
            fy,
            n: self.x_m * fy - m.h * fx,
            alpha,
            speed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    /// The hinge moment is the fin force's moment about the pivot from the lever arms: the
    /// force acts at the hydrodynamic centre (x_T, h), so about (x_p, 0) it is
    /// (x_T − x_p)·F_y − h·F_x.
    #[test]
    fn hinge_moment_is_the_moment_about_the_pivot() {
        let f = fin();
        let m = FinMotion {
            theta_tp: 0.2,
            h: 0.012,
            h_dot: 0.08,
            theta: 0.15,
        };
        let l = f.load(0.3, 0.01, 0.2, &m);
        let want = (f.x_m - f.pivot_x_m) * l.fy - m.h * l.fx;
        assert!(l.fy.abs() > 1e-3);
        assert_relative_eq!(l.hinge_moment(f.pivot_x_m), want, max_relative = 1e-12);
    }

    fn fin() -> CaudalFin {
        CaudalFin {
            pivot_x_m: -0.05,
            stall: None,
            unsteady: None,
            x_m: -0.15,
            half_rho_s: 0.5 * 1000.0 * 0.0012,
            lift_slope_per_rad: 4.35,
            aspect_ratio: 7.2,
            oswald: 0.8,
            cd0: 0.0,
        }
    }

    /// Eq. 3.46: α = −atan(ḣ/u) + θ when the body neither sways nor yaws.
    #[test]
    fn angle_of_attack_is_eq_3_46() {
        let m = FinMotion {
            theta_tp: 0.0,
            h: 0.01,
            h_dot: 0.08,
            theta: 0.3,
        };
        let l = fin().load(0.1, 0.0, 0.0, &m);
        assert_relative_eq!(
            l.alpha,
            -(0.08_f64 / 0.1).atan() + 0.3,
            max_relative = 1e-14
        );
    }

    /// Lift is normal to the fin's velocity and the drag opposes it: the fin's force does
    /// negative work on the fluid-relative motion, F·V = −D·|V|.
    #[test]
    fn lift_normal_drag_along() {
        let m = FinMotion {
            theta_tp: 0.0,
            h: -0.02,
            h_dot: -0.1,
            theta: 0.4,
        };
        let (u, v, r) = (0.07, 0.01, -0.3);
        let f = fin();
        let l = f.load(u, v, r, &m);
        let vx = u - r * m.h;
        let vy = v + r * f.x_m + m.h_dot;
        let speed = (vx * vx + vy * vy).sqrt();
        let cl = f.lift_slope_per_rad * l.alpha;
        let drag = f.half_rho_s * speed * speed * induced_drag_coefficient(cl, 7.2, 0.8);
        assert_relative_eq!(l.fx * vx + l.fy * vy, -drag * speed, max_relative = 1e-12);
        assert_relative_eq!(l.n, f.x_m * l.fy - m.h * l.fx);
    }

    /// A heaving fin with pitch leading by 90° and feathering below the path angle thrusts
    /// on average (Read, Hover & Triantafyllou 2003).
    #[test]
    fn pitch_leading_heave_thrusts() {
        let t = Transmission::Linear(LinearTransmission::new(0.0856, 2.0, PI / 2.0, 1.0));
        let cmd = TailCommand {
            freq_hz: 1.0,
            amp_rad: 0.3,
            bias_rad: 0.0,
        };
        let f = fin();
        let n = 1000;
        let mut fx = 0.0;
        let mut fy = 0.0;
        for k in 0..n {
            let m = t.motion(&cmd, 2.0 * PI * k as f64 / n as f64);
            let l = f.load(0.1, 0.0, 0.0, &m);
            fx += l.fx / n as f64;
            fy += l.fy / n as f64;
        }
        assert!(fx > 0.0, "mean thrust {fx}");
        assert!(fy.abs() < 1e-9 * fx.abs().max(1.0), "mean side force {fy}");
    }

    /// The recorded fin is interpolated through its samples, with the heave rate.
    #[test]
    fn recorded_fin_interpolates() {
        let period = 0.1;
        let h: Vec<f64> = (0..40).map(|k| (0.5 * k as f64 * period).sin()).collect();
        let t = Transmission::Recorded(Box::new(RecordedFin {
            period_s: period,
            theta_tp: vec![0.0; 40],
            theta: h.clone(),
            h,
        }));
        let cmd = TailCommand {
            freq_hz: 1.0 / std::f64::consts::TAU,
            amp_rad: 0.0,
            bias_rad: 0.0,
        };
        let m = t.motion(&cmd, 1.23);
        assert!((m.h - (0.5f64 * 1.23).sin()).abs() < 1e-4);
        assert!((m.h_dot - 0.5 * (0.5f64 * 1.23).cos()).abs() < 2e-3);
        assert_relative_eq!(t.motion(&cmd, 2.0).h, (1.0f64).sin(), max_relative = 1e-12);
    }

    #[test]
    fn linear_transmission_signs() {
        let t = Transmission::Linear(LinearTransmission::new(0.1, 1.5, PI / 2.0, 1.0));
        // A static bias towards +y of the forward tangent (tail to −y): h < 0, θ = B.
        let m = t.motion(
            &TailCommand {
                freq_hz: 0.0,
                amp_rad: 0.0,
                bias_rad: 0.2,
            },
            0.7,
        );
        assert_relative_eq!(m.h, -0.02);
        assert_relative_eq!(m.theta, 0.2);
        assert_relative_eq!(t.heave_amplitude_m(-0.3), 0.03);
        // ḣ is the derivative of h along the phase.
        let cmd = TailCommand {
            freq_hz: 0.9,
            amp_rad: 0.25,
            bias_rad: 0.05,
        };
        let (p, d) = (1.1, 1e-6);
        let w = 2.0 * PI * cmd.freq_hz;
        let dh = (t.motion(&cmd, p + d).h - t.motion(&cmd, p - d).h) / (2.0 * d) * w;
        assert_relative_eq!(t.motion(&cmd, p).h_dot, dh, max_relative = 1e-8);
    }
}

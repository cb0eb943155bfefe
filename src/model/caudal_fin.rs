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
//! A design may replace the linear law with the large-angle one ([`LargeAngle`]: lift
//! (a/2)·sin 2α and a cross-flow normal force on the chord, the same slope at α → 0).
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.6.2-3.6.3 and 5.4 (figure 5-15).

use super::fin_tables::catmull_rom_second;
pub use super::fin_tables::{MAX_LAGS, RecordedFin, VolterraKernel, VolterraTransmission};
use super::lifting_surface::induced_drag_coefficient;
use super::num::{Gather, Real};
pub use crate::model::effects::fin::{
    DEFAULT_STALL_FLOOR, DEFAULT_STALL_LAG_SEMICHORDS, FinArc, LargeAngle, STALL_SHARPNESS, Stall,
    Unsteady, WAGNER_INSTANT,
};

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
}

impl<T: Real> FinMotion<T> {
    /// From each lane's motion (on the stack: the scalar replay calls this every evaluation).
    #[inline]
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
                }
            }
            Transmission::Recorded(r) => FinMotion::from_lanes(|i| r.motion(phase.lane(i))),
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
            Transmission::Recorded(r) => {
                T::from_lanes(|i| catmull_rom_second(&r.h, r.period_s, phase.lane(i)))
            }
            Transmission::Volterra(v) => {
                T::from_lanes(|i| v.heave_acceleration(&cmd.lane(i), phase.lane(i)))
            }
        }
    }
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

/// The caudal fin's precomputed constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CaudalFin<T = f64> {
    /// Body-frame x of the hydrodynamic centre x_T (m, negative: behind O_b).
    pub x_m: T,
    /// ½ρS (kg/m).
    pub half_rho_s: T,
    /// Lift-curve slope a (per rad, eq. 3.51), times the design's lift-slope scale.
    pub lift_slope_per_rad: T,
    /// Aspect ratio.
    pub aspect_ratio: T,
    /// Oswald factor e in (0, 1].
    pub oswald: T,
    /// Zero-lift (profile) drag coefficient C_D0 (≥ 0).
    pub cd0: T,
    /// Body-frame x of the tail plate's pivot (m): the servo holds the fin's load about it.
    pub pivot_x_m: T,
    /// The `lift_stall` effect, if the design enables it.
    pub stall: Option<Stall<T>>,
    /// The `unsteady_lift` effect, if the design enables it.
    pub unsteady: Option<Unsteady<T>>,
    /// The large-angle law (`[caudal_fin.large_angle]`), if the design chooses it.
    pub large_angle: Option<LargeAngle<T>>,
    /// The centre's arc (`caudal_fin.arc`), if the design chooses it.
    pub arc: Option<FinArc<T>>,
}

crate::model::num::gather_fields!(CaudalFin {
    x_m,
    half_rho_s,
    lift_slope_per_rad,
    aspect_ratio,
    oswald,
    cd0,
    pivot_x_m,
    stall,
    unsteady,
    large_angle,
    arc,
});

impl<T: Real> FinLoad<T> {
    /// The moment of the fin's load about the tail plate's pivot at (`pivot_x_m`, 0): what the
    /// servo must hold (N·m; the tail's own inertia and the fin's moment about its
    /// hydrodynamic centre left out, as in the thesis' quasi-steady fin, section 3.6).
    #[inline(always)]
    pub fn hinge_moment(&self, pivot_x_m: T) -> T {
        self.n - pivot_x_m * self.fy
    }
}

/// The fin's forces with the quantities the summaries need.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FinLoad<T = f64> {
    /// Force along b x (N).
    pub fx: T,
    /// Force along b y (N).
    pub fy: T,
    /// Yaw moment about O_b (N·m).
    pub n: T,
    /// Quasi-steady angle of attack α (rad).
    pub alpha: T,
    /// The fin's speed through the water U (m/s).
    pub speed: T,
    /// `lift_stall`: the rate of the separated share dσ_d/dt (1/s; 0 without the stall, and
    /// 0 at the steady share of the quasi-steady load).
    pub separation_rate: T,
}

impl<T: Real> FinLoad<T> {
    /// Lane `i`'s load.
    #[inline]
    pub fn lane(&self, i: usize) -> FinLoad {
        FinLoad {
            fx: self.fx.lane(i),
            fy: self.fy.lane(i),
            n: self.n.lane(i),
            alpha: self.alpha.lane(i),
            speed: self.speed.lane(i),
            separation_rate: self.separation_rate.lane(i),
        }
    }
}

impl<T: Real> CaudalFin<T> {
    /// Loads for body velocities u, v, yaw rate r and the fin motion `m` (quasi-steady).
    #[inline(always)]
    pub fn load(&self, u: T, v: T, r: T, m: &FinMotion<T>) -> FinLoad<T> {
        self.load_at(u, v, r, m, None, None)
    }

    /// [`CaudalFin::load`] with the lift at the effective angle α_e = α/2 + `lagged` where
    /// `unsteady_lift` gives its lagging half (`Unsteady::effective`), and the potential lift
    /// scaled by `lift_stall`'s factor at the separated share `separated` (`Stall::factor`;
    /// at its steady share where `separated` is None, the quasi-steady load).
    #[inline(always)]
    pub fn load_at(
        &self,
        u: T,
        v: T,
        r: T,
        m: &FinMotion<T>,
        lagged: Option<T>,
        separated: Option<T>,
    ) -> FinLoad<T> {
        use std::f64::consts::PI;
        let mut vx = u - r * m.h;
        if let Some(a) = &self.arc {
            vx += a.x_dot(m.h, m.h_dot);
        }
        let vy = v + r * self.x_m + m.h_dot;
        let v2 = vx * vx + vy * vy;
        // A fin at rest in the water has no load (a lane select: the other lanes go on).
        let still = v2.lt(T::c(1e-24));
        let speed = v2.sqrt();
        let beta = vy.atan2(vx);
        // Wrap θ − β to (−π, π] so a fin moving backwards meets its trailing edge first.
        let a0 = m.theta - beta;
        let alpha = T::select(
            a0.gt(T::c(PI)),
            a0 - 2.0 * PI,
            T::select(a0.lt(T::c(-PI)), a0 + 2.0 * PI, a0),
        );
        let effective = lagged.map(|x| Unsteady::effective(alpha, x));
        let al = effective.unwrap_or(alpha);
        // lift_stall: the potential lift's slope carries the separation's factor, at its
        // steady share where no state is given (the quasi-steady load), and the share's rate,
        // driven by the angle the potential lift sees (α_e under unsteady_lift). (Computed
        // here, beside the load, rather than in the derivative: there the stall's code, though
        // not run, cost 10 % more instructions a SIMD step with every effect off.)
        let (a, separation_rate) = match &self.stall {
            Some(st) => {
                let x = separated.unwrap_or_else(|| st.steady(al));
                (
                    self.lift_slope_per_rad * st.factor(x),
                    st.rate(al, x, speed),
                )
            }
            None => (self.lift_slope_per_rad, T::zero()),
        };
        let (cl, cd) = match &self.large_angle {
            None => {
                let cl = a * al;
                (
                    cl,
                    self.cd0 + induced_drag_coefficient(cl, self.aspect_ratio, self.oswald),
                )
            }
            Some(la) => la.coefficients(
                alpha,
                effective,
                a,
                self.cd0,
                induced_drag_coefficient(T::c(1.0), self.aspect_ratio, self.oswald),
            ),
        };
        // Lift along the motion direction turned +90° about b z: (−e_y, e_x); drag along −e,
        // on q = ½ρS|V|², with e = V/|V|: q·e = ½ρS|V|·V, no division.
        let k = self.half_rho_s * speed;
        let fx = k * (-cl * vy - cd * vx);
        let fy = k * (cl * vx - cd * vy);
        let z = T::zero();
        FinLoad {
            fx: T::select(still, z, fx),
            fy: T::select(still, z, fy),
            n: T::select(still, z, self.x_m * fy - m.h * fx),
            alpha: T::select(still, z, alpha),
            speed: T::select(still, z, speed),
            separation_rate: T::select(still, z, separation_rate),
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

    /// A rigid tail of length L swung to angle φ at rate φ̇, the body at rest in still water:
    /// its centre at h = L sin φ moves along the circle's tangent, L·φ̇·(sin φ, cos φ), so the
    /// flow meets it from β = π/2 − φ (from π/2, straight across, on the thesis' line), at
    /// the speed L·φ̇ (L·φ̇·cos φ on the line).
    #[test]
    fn on_its_arc_the_centre_moves_along_the_circles_tangent() {
        let (l, phi, phi_dot, theta) = (0.0856, 0.3, 2.0, -0.2);
        let m = FinMotion {
            theta_tp: 0.0,
            h: l * phi.sin(),
            h_dot: l * phi.cos() * phi_dot,
            theta,
        };
        let line = fin();
        let arc = CaudalFin {
            arc: Some(FinArc { radius_m: l }),
            ..fin()
        };
        let on_arc = arc.load_at(0.0, 0.0, 0.0, &m, None, None);
        assert_relative_eq!(
            on_arc.alpha,
            theta - (std::f64::consts::FRAC_PI_2 - phi),
            max_relative = 1e-12
        );
        assert_relative_eq!(on_arc.speed, l * phi_dot, max_relative = 1e-12);
        let on_line = line.load_at(0.0, 0.0, 0.0, &m, None, None);
        assert_relative_eq!(
            on_line.alpha,
            theta - std::f64::consts::FRAC_PI_2,
            max_relative = 1e-12
        );
        assert_relative_eq!(on_line.speed, l * phi_dot * phi.cos(), max_relative = 1e-12);
        // Forward at u, the arc adds its ẋ to the centre's surge.
        let ahead = arc.load_at(0.1, 0.0, 0.0, &m, None, None);
        let vx = 0.1 + l * phi_dot * phi.sin();
        assert_relative_eq!(ahead.speed, vx.hypot(m.h_dot), max_relative = 1e-12);
    }

    fn fin() -> CaudalFin {
        CaudalFin {
            pivot_x_m: -0.05,
            stall: None,
            unsteady: None,
            large_angle: None,
            arc: None,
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

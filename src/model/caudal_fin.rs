//! The caudal fin: a swept, tapered lifting surface driven in heave and pitch (thesis section
//! 3.6), and its loads.
//!
//! The tail command and the transmission that turns it into fin motion, and the tail's
//! geometry, are in [`tail`](super::tail) (eq. 3.44-3.45).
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
//! The force law is a [`FinLaw`]: the thesis' linear law, or the large-angle one
//! ([`LargeAngle`]: lift (a/2)·sin 2α and a cross-flow normal force on the chord, the same
//! slope at α → 0). A new law is one variant, its WGSL twin (`fin_coefficients` in
//! `shaders/step.wgsl`) and its test.
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.6.2-3.6.3 and 5.4 (figure 5-15).

use super::lifting_surface::induced_drag_coefficient;
use super::num::Real;
use super::num::Gather;
pub use super::tail::FinArc;
pub use super::tail::transmission::{
    FinMotion, LinearTransmission, MAX_LAGS, RecordedFin, TailCommand, Transmission,
    VolterraKernel, VolterraTransmission,
};
pub use crate::model::effects::fin::{
    DEFAULT_STALL_FLOOR, DEFAULT_STALL_LAG_SEMICHORDS, STALL_SHARPNESS, Stall, Unsteady,
    WAGNER_INSTANT,
};

/// The fin's force law: its lift and drag coefficients at an angle of attack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FinLaw<T = f64> {
    /// The thesis' C_L = a·α with its induced drag C_D = C_D0 + C_L²/(π e AR) (eq. 3.51-3.53),
    /// for small angles.
    Linear,
    /// [`LargeAngle`] (`[caudal_fin.large_angle]`).
    LargeAngle(LargeAngle<T>),
}

impl Gather for FinLaw<f64> {
    type Packed<V: Real> = FinLaw<V>;
    /// A pack holds one law.
    fn gather<V: Real>(items: &[&Self]) -> Option<FinLaw<V>> {
        let large: Vec<&LargeAngle> = items
            .iter()
            .filter_map(|l| match l {
                FinLaw::LargeAngle(la) => Some(la),
                FinLaw::Linear => None,
            })
            .collect();
        if large.is_empty() {
            Some(FinLaw::Linear)
        } else if large.len() == items.len() {
            LargeAngle::gather::<V>(&large).map(FinLaw::LargeAngle)
        } else {
            None
        }
    }
}

impl<T: Real> FinLaw<T> {
    /// C_L and C_D at angle of attack `alpha` for lift slope `a`, profile drag `cd0`, aspect
    /// ratio `ar` and Oswald factor `e`, the potential lift at `effective` where
    /// `unsteady_lift` gives an effective angle.
    #[inline(always)]
    pub fn coefficients(&self, alpha: T, effective: Option<T>, a: T, cd0: T, ar: T, e: T) -> (T, T) {
        match self {
            Self::Linear => {
                let cl = a * effective.unwrap_or(alpha);
                (cl, cd0 + induced_drag_coefficient(cl, ar, e))
            }
            Self::LargeAngle(la) => la.coefficients(
                alpha,
                effective,
                a,
                cd0,
                induced_drag_coefficient(T::c(1.0), ar, e),
            ),
        }
    }
}

/// The fin's lift at large angles of attack (`[caudal_fin.large_angle]`, a design option of the
/// base model, not a catalog effect): the thesis' C_L = a·α (eq. 3.52) holds for small α only,
/// and a fin starting from rest, or turning hard, meets the flow at tens of degrees. A flapping
/// low-aspect-ratio wing keeps a leading-edge vortex attached through its stroke, so it does not
/// stall in the steady wing's way: its measured quasi-steady lift goes as sin 2α, peaking near
/// 45° (Dickinson, Lehmann & Sane 1999, Science 284, fig. 3; Wang, Birch & Dickinson 2004,
/// J. Exp. Biol. 207, eq. 4: C_L = 1.2·sin 2α), and a tuna-like caudal fin carries such a
/// vortex too (Borazjani & Daghooghi 2013, Proc. R. Soc. B 280, 20122071). The law keeps the
/// thesis' slope a (eq. 3.51) at α → 0 in a lift (a/2)·sin 2α perpendicular to the flow with its
/// induced drag (eq. 3.53), and adds the separated cross-flow's normal force on the chord
/// (Polhamus 1966, NASA TN D-3767, its vortex term K_v·sin² α; Hoerner 1965, ch. 3, in its
/// cross-flow form), odd in α, whose drag is its own component along the flow:
///
/// ```text
/// C_L,p = a·sin α·cos α,   C_N,v = K_v·sin α·|sin α|
/// C_L = C_L,p + C_N,v·cos α,   C_D = C_D0 + C_L,p²/(π e AR) + C_N,v·sin α
/// ```
///
/// At 90° the fin is a plate broadside to the flow, C_L = 0 and C_D = C_D0 + K_v, so K_v is
/// also its broadside normal force coefficient (Hoerner 1965, *Fluid-Dynamic Drag*, ch. 3: 1.2
/// for a finite plate to 2 in 2-D). With `lift_stall` on, the stall scales this law's potential
/// lift (the slope `a` passed in carries its factor) and leaves K_v's normal force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LargeAngle<T = f64> {
    /// Polhamus' vortex-lift (cross-flow normal force) coefficient K_v (≥ 0).
    pub k_v: T,
}

crate::model::num::gather_fields!(LargeAngle { k_v });

impl<T: Real> LargeAngle<T> {
    /// C_L and C_D at angle `alpha` for lift slope `a`, profile drag `cd0` and induced-drag
    /// factor `1/(π e AR)` = `k_i`, the potential lift at `effective`, the effective angle
    /// where `unsteady_lift` gives one (at `alpha` otherwise). Wagner's lag is the
    /// circulation's; the separated flow's normal force is not circulatory and stays at the
    /// instantaneous angle, as the attached and vortex parts are split in Beddoes-Leishman's
    /// model (Leishman 2006, §10.7).
    #[inline(always)]
    pub fn coefficients(&self, alpha: T, effective: Option<T>, a: T, cd0: T, k_i: T) -> (T, T) {
        let (s, c) = alpha.sin_cos();
        let (sp, cp) = effective.map_or((s, c), |e| e.sin_cos());
        let cl_p = a * sp * cp;
        let cn_v = self.k_v * s * s.abs();
        (cl_p + cn_v * c, cd0 + k_i * cl_p * cl_p + cn_v * s)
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
    /// The force law (`[caudal_fin.large_angle]` chooses the large-angle one).
    pub law: FinLaw<T>,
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
    law,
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
        // On a recorded chain (`caudal_fin.chain`) the centre's station and surge are the
        // chain's (0 for any other motion), and replace the single hinge's arc.
        let mut vx = u - r * m.h + m.x_dot;
        let x_m = self.x_m + m.x;
        if let Some(a) = &self.arc {
            vx += (T::c(1.0) - m.chain) * a.x_dot(m.h, m.h_dot);
        }
        let vy = v + r * x_m + m.h_dot;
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
        // driven by the angle the potential lift sees (α_e under unsteady_lift). Computed here,
        // beside the load, not in the derivative, where the stall's code, though not run, costs
        // about 10 % more instructions a SIMD step with every effect off.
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
        let (cl, cd) =
            self.law
                .coefficients(alpha, effective, a, self.cd0, self.aspect_ratio, self.oswald);
        // Lift along the motion direction turned +90° about b z: (−e_y, e_x); drag along −e,
        // on q = ½ρS|V|², with e = V/|V|: q·e = ½ρS|V|·V, no division.
        let k = self.half_rho_s * speed;
        let fx = k * (-cl * vy - cd * vx);
        let fy = k * (cl * vx - cd * vy);
        let z = T::zero();
        FinLoad {
            fx: T::select(still, z, fx),
            fy: T::select(still, z, fy),
            n: T::select(still, z, x_m * fy - m.h * fx),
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
            ..Default::default()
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
            ..Default::default()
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

    /// On a recorded chain the centre's own surge and station replace the single hinge's: the
    /// load is that of a fin on the thesis' line at the shifted station x_T + x, met by the
    /// flow at u + ẋ, with or without the arc.
    #[test]
    fn on_a_recorded_chain_the_centre_surges_and_moves_as_the_chain_says() {
        let chained = FinMotion {
            theta_tp: 0.6,
            h: 0.07,
            h_dot: 0.15,
            theta: 0.9,
            x: 0.02,
            x_dot: 0.06,
            chain: 1.0,
        };
        let arc = CaudalFin {
            arc: Some(FinArc { radius_m: 0.0856 }),
            ..fin()
        };
        let shifted = CaudalFin {
            x_m: fin().x_m + chained.x,
            ..fin()
        };
        let plain = FinMotion {
            x: 0.0,
            x_dot: 0.0,
            chain: 0.0,
            ..chained
        };
        for (u, v, r) in [(0.05, 0.01, 0.3), (0.0, 0.0, 0.0), (0.12, -0.02, -0.5)] {
            let b = shifted.load_at(u + chained.x_dot, v, r, &plain, None, None);
            for f in [&arc, &fin()] {
                let a = f.load_at(u, v, r, &chained, None, None);
                for (x, y) in [(a.fx, b.fx), (a.fy, b.fy), (a.n, b.n), (a.alpha, b.alpha)] {
                    assert_relative_eq!(x, y, max_relative = 1e-12, epsilon = 1e-15);
                }
            }
        }
    }

    /// The large-angle law: the thesis' a·α and its induced drag as α → 0, the lift
    /// a/2 + K_v·sin² α·cos α at 45°, where without the vortex term it peaks (as the flapping
    /// wings' measured sin 2α does), a broadside plate (C_L = 0, C_D = C_D0 + K_v) at 90°, lift
    /// odd and drag even in α, and the vortex term's force normal to the chord.
    #[test]
    fn large_angle_law_keeps_the_thesis_slope_and_turns_broadside() {
        let (a, cd0, ar, e) = (4.0, 0.01, 6.0, 0.8);
        let k_i = 1.0 / (PI * e * ar);
        let la = LargeAngle { k_v: 1.2 };
        let (cl, cd) = la.coefficients(1e-4, None, a, cd0, k_i);
        assert_relative_eq!(cl, a * 1e-4, max_relative = 1e-4);
        assert_relative_eq!(cd, cd0 + k_i * (a * 1e-4f64).powi(2), max_relative = 1e-6);
        let h = 0.5f64.sqrt();
        let (cl45, cd45) = la.coefficients(PI / 4.0, None, a, cd0, k_i);
        assert_relative_eq!(cl45, 0.5 * a + 1.2 * 0.5 * h, max_relative = 1e-12);
        assert_relative_eq!(
            cd45,
            cd0 + k_i * (0.5 * a).powi(2) + 1.2 * 0.5 * h,
            max_relative = 1e-12
        );
        let potential = LargeAngle { k_v: 0.0 };
        let peak = (0..1500)
            .map(|k| k as f64 * 0.001)
            .max_by(|x, y| {
                let c = |al: f64| potential.coefficients(al, None, a, cd0, k_i).0;
                c(*x).total_cmp(&c(*y))
            })
            .unwrap();
        assert!((peak - PI / 4.0).abs() < 2e-3, "peak at {peak}");
        let (cl90, cd90) = la.coefficients(PI / 2.0, None, a, cd0, k_i);
        assert!(cl90.abs() < 1e-12);
        assert_relative_eq!(cd90, cd0 + 1.2, max_relative = 1e-12);
        for al in [0.1, 0.7, 2.0] {
            let (p, q) = (
                la.coefficients(al, None, a, cd0, k_i),
                la.coefficients(-al, None, a, cd0, k_i),
            );
            assert_relative_eq!(p.0, -q.0, max_relative = 1e-12);
            assert_relative_eq!(p.1, q.1, max_relative = 1e-12);
            // The vortex term alone (a = 0, C_D0 = 0), with the flow along x and lift along
            // +y: its force (−C_D, C_L) has no component along the chord (cos α, sin α), and
            // points along its normal (−sin α, cos α).
            let (l, d) = la.coefficients(al, None, 0.0, 0.0, k_i);
            assert!((-d * al.cos() + l * al.sin()).abs() < 1e-12);
            assert!(l * al.cos() + d * al.sin() > 0.0);
        }
    }

    /// Under `unsteady_lift` only the potential lift takes the effective angle: the vortex
    /// term alone does not see it, and the potential part alone sees nothing else.
    #[test]
    fn the_lag_reaches_the_potential_lift_only() {
        let (a, cd0, k_i) = (4.0, 0.01, 0.05);
        let (vortex, potential) = (LargeAngle { k_v: 1.2 }, LargeAngle { k_v: 0.0 });
        for (al, ae) in [(0.6, 0.35), (-0.9, -0.2), (0.2, 0.5)] {
            let (l, d) = vortex.coefficients(al, Some(ae), 0.0, 0.0, k_i);
            let (l0, d0) = vortex.coefficients(al, None, 0.0, 0.0, k_i);
            assert_relative_eq!(l, l0, max_relative = 1e-12);
            assert_relative_eq!(d, d0, max_relative = 1e-12);
            let (l, d) = potential.coefficients(al, Some(ae), a, cd0, k_i);
            let (l1, d1) = potential.coefficients(ae, None, a, cd0, k_i);
            assert_relative_eq!(l, l1, max_relative = 1e-12);
            assert_relative_eq!(d, d1, max_relative = 1e-12);
            assert_relative_eq!(l, a * ae.sin() * ae.cos(), max_relative = 1e-12);
        }
    }

    fn fin() -> CaudalFin {
        CaudalFin {
            pivot_x_m: -0.05,
            stall: None,
            unsteady: None,
            law: FinLaw::Linear,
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
            ..Default::default()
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
            ..Default::default()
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
            links_m: [0.0; 2],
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

    /// A recorded tail's chain: the tail plate's link at θ_TP and the fin's at θ_T put the
    /// centre L_p(1 − cos θ_TP) + L_f(1 − cos θ_T) ahead of its station, moving at that
    /// expression's rate; with no links, no chain.
    #[test]
    fn a_recorded_chain_shortens_as_its_links_turn() {
        let (period, lp, lf) = (1.0 / 30.0, 0.065, 0.02075);
        let tp = |t: f64| 0.9 * (2.0 * t).sin();
        let th = |t: f64| 1.4 * (2.0 * t + 0.7).sin();
        let fin = |links_m| RecordedFin {
            period_s: period,
            theta_tp: (0..120).map(|k| tp(k as f64 * period)).collect(),
            theta: (0..120).map(|k| th(k as f64 * period)).collect(),
            h: vec![0.0; 120],
            links_m,
        };
        let chain = fin([lp, lf]);
        let x = |t: f64| lp * (1.0 - tp(t).cos()) + lf * (1.0 - th(t).cos());
        for t in [0.5, 1.234, 2.9] {
            let m = chain.motion(t);
            assert_eq!(m.chain, 1.0);
            assert!((m.x - x(t)).abs() < 2e-4, "x at {t}: {} against {}", m.x, x(t));
            let rate = (x(t + 1e-5) - x(t - 1e-5)) / 2e-5;
            assert!((m.x_dot - rate).abs() < 0.02 * rate.abs().max(0.01), "ẋ at {t}: {} against {rate}", m.x_dot);
        }
        let none = fin([0.0; 2]).motion(1.234);
        assert_eq!((none.x, none.x_dot, none.chain), (0.0, 0.0, 0.0));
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

//! The tail's own dynamics, which the thesis' quasi-steady fin leaves out: the tail plate's
//! servo sweeps the peduncle and fin sideways, its lateral displacement growing linearly from 0
//! at the pivot x_p to the fin's heave h at its hydrodynamic centre (x_p − L_t), so a point a
//! fraction s along the tail moves sideways by s·h and accelerates by s·ḧ.
//!
//! `tail_inertia`: the recoil of the tail segments' accelerations on the body, for a tail of
//! mass m_t (its own and its lateral added mass) spread evenly along it:
//!
//! ```text
//! Y = −∫ μ·s·ḧ ds = −m_t·ḧ/2,   N = −∫ μ·s·ḧ·x(s) ds = −m_t·ḧ·(x_p/2 − L_t/3)
//! ```
//!
//! and, its second coefficient, the caudal fin's own reaction (`fin_mass_kg`, m_f): the fin
//! is a plate, whose added mass acts normal to its chord (a plate of span b and area S has
//! m_f = ρπ/4·b·S, the strip theory of a 2-D plate ρπ(b/2)² per unit chord; Newman 1977, §4.13),
//! carried with its own mass on the fin's centre at (x_T, h), pitched θ. Its heave accelerates
//! it along b y, so along the chord's normal n = (−sin θ, cos θ) by a_n = ḧ·cos θ, and the
//! body feels
//!
//! ```text
//! F = −m_f·a_n·n:   X = m_f·ḧ·cos θ·sin θ,   Y = −m_f·ḧ·cos²θ,   N = x_T·Y − h·X
//! ```
//!
//! A fin moving edgewise (θ = ±90°) feels none of it. Left out, as second order at this
//! robot's beats: the pitch's own acceleration θ̈ at the plate's centroid behind the centre and
//! the arc's surge acceleration. Left out as well: the body's own acceleration at the fin,
//! whose share is inertia rather than a load (m_f·n nᵀ in the apparent mass matrix,
//! n = e_v + x_T·e_r at θ = 0, in the accelerations only, since a plate's Munk couple would
//! count its lift's moment twice): with it, on the `kutta_fin` tank the calibration of
//! `tests/all/truth_recovery.rs`
//! `on_the_kutta_tank_the_fins_own_recoil_calibrates_it_closer` costs 0.977 against 0.728
//! without it, the fin's mass reads 0.032 kg (0.037 without), and the lateral drag (1.24) and
//! yaw added mass (0.82) leave the test's 20 %. (The tank's fin hangs on its compliant
//! peduncle and root; whether that is why was not measured.) The thesis' fin (eq. 3.47-3.52)
//! is quasi-steady and has no added mass; the tank of `caudal truth` carries the fin plate's
//! added mass in its chain's mass matrix, and against its runs the tail's recoil alone leaves
//! the fin's lift doing the work of this reaction.
//!
//! `body_reactive_thrust`: Lighthill's elongated-body theory (1960, J. Fluid Mech. 9; 1970,
//! J. Fluid Mech. 44, eqs. 11-12) at the peduncle's trailing edge, where it meets the fin: the
//! section moves sideways relative to the water by w = ∂h/∂t + U·∂h/∂x with Lighthill's x
//! running aft, that is w = ∂h/∂t − u·∂h/∂x_b on the body's forward x_b, and the straight
//! tail's slope there is ∂h/∂x_b = −h/L_t. Lighthill's h is the displacement from the mean
//! path, so ∂h/∂t is the section's whole lateral velocity through the water, the body's
//! sway and yaw there with the tail's heave: ∂h/∂t = v + x_T·r + ḣ, and
//! w = v + x_T·r + ḣ + u·h/L_t. Its
//! virtual mass per length is m_a = scale·πρ(h_p/2)² (the 2-D added mass of a plate of height
//! h_p). The reactive loads are the momentum the trailing edge sheds into the wake, its thrust
//! and its lateral force (the rate of change of the lateral momentum still carried along the
//! tail belongs to the tail's added mass, in `tail_inertia`):
//!
//! ```text
//! X = m_a·(w·∂h/∂t − w²/2),   Y = −u·m_a·w,   N = x_T·Y
//! ```
//!
//! whose cycle mean on a body that does not recoil is Lighthill's
//! ⟨X⟩ = ½m_a(⟨ḣ²⟩ − u²⟨(h/L_t)²⟩). Two details decide the form. The sign of u·h/L_t follows
//! from Lighthill's x running aft: with the body's forward x instead, the cycle-mean thrust is
//! the same but the lateral force pushes a tail held at an angle further out instead of back.
//! And ∂h/∂t is the section's whole lateral velocity, the body's recoil included: the recoil
//! at the trailing edge runs against the heave, and on the tank's own frames a w of the heave
//! alone is 17 times the tank's RMS slip, its mean thrust 80 times the tank's, against 2 and
//! 2.5 times with the recoil (`tests/all/truth_forms.rs`).

use crate::model::num::{Mask, Real};

/// `tail_inertia`, lowered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TailInertia<T = f64> {
    /// The tail's mass with its lateral added mass m_t (kg).
    pub mass_kg: T,
    /// The pivot's x (m).
    pub pivot_x_m: T,
    /// The tail's length L_t (m).
    pub tail_length_m: T,
    /// The fin's mass with its plate's added mass normal to its chord m_f (kg).
    pub fin_mass_kg: T,
    /// The fin centre's x, x_T (m).
    pub fin_x_m: T,
}

crate::model::num::gather_fields!(TailInertia {
    mass_kg,
    pivot_x_m,
    tail_length_m,
    fin_mass_kg,
    fin_x_m
});

impl<T: Real> TailInertia<T> {
    /// Surge force, side force and yaw moment at heave acceleration `h_ddot`, the fin's
    /// centre at heave `h` and pitch `theta`.
    #[inline(always)]
    pub fn load(&self, h_ddot: T, h: T, theta: T) -> [T; 3] {
        // The fin's plate, where any lane carries one: a design with the tail's mass alone
        // (the usual) takes no sine of the fin's pitch for it.
        let (fx, fy) = if self.fin_mass_kg.gt(T::zero()).any() {
            let (sn, cs) = theta.sin_cos();
            let f = self.fin_mass_kg * h_ddot * cs;
            (f * sn, -(f * cs))
        } else {
            (T::zero(), T::zero())
        };
        let y = T::c(-0.5) * self.mass_kg * h_ddot + fy;
        let n = -self.mass_kg * h_ddot * (T::c(0.5) * self.pivot_x_m - self.tail_length_m / 3.0)
            + self.fin_x_m * fy
            - h * fx;
        [fx, y, n]
    }
}

/// `body_reactive_thrust`, lowered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReactiveThrust<T = f64> {
    /// m_a at the trailing edge (kg/m).
    pub m_a: T,
    /// The fin's x, where the peduncle ends (m).
    pub fin_x_m: T,
    /// The tail's length L_t (m).
    pub tail_length_m: T,
}

crate::model::num::gather_fields!(ReactiveThrust {
    m_a,
    fin_x_m,
    tail_length_m
});

impl<T: Real> ReactiveThrust<T> {
    /// X, Y, N at surge and sway speeds relative to the water `u`, `v`, yaw rate `r`, the
    /// fin's heave `h` and rate `h_dot`.
    #[inline(always)]
    pub fn load(&self, u: T, v: T, r: T, h: T, h_dot: T) -> [T; 3] {
        let lateral = v + self.fin_x_m * r + h_dot;
        let w = lateral + u * h / self.tail_length_m;
        let x = self.m_a * (w * lateral - T::c(0.5) * w * w);
        let y = -u * self.m_a * w;
        [x, y, self.fin_x_m * y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A uniform rod pinned at x_p: its resultant acts at its centroid, half way, and its
    /// moment about O_b is the integral ∫ s·x(s) over it (x_p/2 − L/3 per unit m·ḧ).
    #[test]
    fn recoil_of_a_uniform_rod() {
        let t = TailInertia {
            mass_kg: 0.04,
            pivot_x_m: -0.06,
            tail_length_m: 0.09,
            fin_mass_kg: 0.0,
            fin_x_m: -0.15,
        };
        // The rod alone: the fin's pitch and heave change nothing.
        assert_eq!(t.load(2.0, 0.0, 0.0), t.load(2.0, 0.03, 0.7));
        let [x, y, n] = t.load(2.0, 0.0, 0.0);
        assert_eq!(x, 0.0);
        assert_relative_eq!(y, -0.04, max_relative = 1e-12);
        // Midpoint sum of the rod in 10⁵ pieces.
        let k = 100_000;
        let (mut fy, mut mz) = (0.0, 0.0);
        for i in 0..k {
            let s = (i as f64 + 0.5) / k as f64;
            let f = -0.04 / k as f64 * s * 2.0;
            fy += f;
            mz += f * (-0.06 - s * 0.09);
        }
        assert_relative_eq!(y, fy, max_relative = 1e-9);
        assert_relative_eq!(n, mz, max_relative = 1e-8);
    }

    /// A flat plate's added-mass reaction acts normal to the plate: its resultant is the
    /// normal acceleration's, m_f·a_n, whatever the plate's pitch, it points along the chord's
    /// normal, and a plate moving edgewise feels none. Its moment about O_b is that of the
    /// force at the fin's centre (x_T, h).
    #[test]
    fn a_pitched_plate_recoils_normal_to_its_chord() {
        let t = TailInertia {
            mass_kg: 0.0,
            pivot_x_m: -0.06,
            tail_length_m: 0.09,
            fin_mass_kg: 0.05,
            fin_x_m: -0.15,
        };
        let (h_ddot, h) = (3.0, 0.02);
        for deg in [0.0f64, 20.0, -35.0, 60.0, 90.0, 135.0] {
            let th = deg.to_radians();
            let [x, y, n] = t.load(h_ddot, h, th);
            // |F| = m_f·ḧ·|cos θ|, and F · chord = 0.
            assert_relative_eq!(x.hypot(y), 0.05 * h_ddot * th.cos().abs(), epsilon = 1e-12);
            assert!((x * th.cos() + y * th.sin()).abs() < 1e-12, "{deg}°");
            // r × F with r = (x_T, h).
            assert_relative_eq!(n, -0.15 * y - h * x, epsilon = 1e-12);
        }
        // Broadside (θ = 0), the whole m_f·ḧ opposes the heave; edgewise, nothing.
        let [x, y, _] = t.load(h_ddot, h, 0.0);
        assert_eq!(x, 0.0);
        assert_relative_eq!(y, -0.15, max_relative = 1e-12);
        let [x, y, _] = t.load(h_ddot, h, std::f64::consts::FRAC_PI_2);
        assert!(x.abs() < 1e-15 && y.abs() < 1e-15);
    }

    /// Lighthill's mean thrust for h = H sin ωt at speed U: ½m_a·(H²ω²/2 − U²H²/(2L²)).
    #[test]
    fn lighthill_mean_thrust() {
        let r = ReactiveThrust {
            m_a: 0.3,
            fin_x_m: -0.15,
            tail_length_m: 0.09,
        };
        let (hh, om, u) = (0.02, 2.0 * std::f64::consts::PI, 0.1);
        let n = 10_000;
        let mean = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                let (s, c) = (om * t).sin_cos();
                r.load(u, 0.0, 0.0, hh * s, hh * om * c)[0]
            })
            .sum::<f64>()
            / n as f64;
        let want = 0.5 * 0.3 * (0.5 * hh * hh * om * om - u * u * hh * hh / (2.0 * 0.09 * 0.09));
        assert_relative_eq!(mean, want, max_relative = 1e-9);
        assert!(mean > 0.0, "a fast enough beat thrusts");
        // The lateral force is the shed lateral momentum, −u·m_a·w, in newtons.
        let l = r.load(0.1, 0.0, 0.0, 0.01, 0.2);
        let w = 0.2 + 0.1 * 0.01 / 0.09;
        assert_relative_eq!(l[1], -0.1 * 0.3 * w, max_relative = 1e-12);
        assert_relative_eq!(l[2], -0.15 * l[1], max_relative = 1e-12);
    }

    /// A tail held at an angle, moving forward: the trailing edge's velocity across the
    /// tail's own line, taken from the geometry (the section at the fin, x_p − L_t along the
    /// body and h across, swept forward at u), gives the shed momentum's force, which acts
    /// against the inclination like a weathervane's.
    #[test]
    fn an_inclined_tail_is_pushed_back_straight() {
        let r: ReactiveThrust = ReactiveThrust {
            m_a: 0.3,
            fin_x_m: -0.15,
            tail_length_m: 0.09,
        };
        let (u, h) = (0.1, 0.012);
        // The tail's line from the pivot to the fin, its unit normal towards +y, and the
        // section's velocity (u, 0) across it.
        let (dx, dy) = (-r.tail_length_m, h);
        let len = dx.hypot(dy);
        let normal = [dy / len, -dx / len];
        let w_geometric = u * normal[0];
        let l = r.load(u, 0.0, 0.0, h, 0.0);
        // Small-slope form: w = u·h/L_t against the exact cross speed u·sin(slope).
        assert_relative_eq!(-l[1] / (u * r.m_a), w_geometric, max_relative = 0.01);
        assert!(
            l[1] < 0.0,
            "the fin is out to +y, its reaction must pull it back"
        );
        assert!(r.load(u, 0.0, 0.0, -h, 0.0)[1] > 0.0);
    }

    /// Lighthill's h is the displacement from the mean path, so the body's own sway and yaw
    /// at the trailing edge count as the tail's heave does: a rigid straight body swaying at v
    /// and yawing at r, its tail still, sheds the same momentum as a tail heaving at
    /// v + x_T·r on a body that does neither; and a tail that heaves exactly against the
    /// body's recoil there sheds none.
    #[test]
    fn the_body_recoil_counts_as_heave() {
        let r: ReactiveThrust = ReactiveThrust {
            m_a: 0.3,
            fin_x_m: -0.15,
            tail_length_m: 0.09,
        };
        let (u, h, v, yaw) = (0.1, 0.004, 0.02, 0.3);
        let lateral = v + r.fin_x_m * yaw;
        let body = r.load(u, v, yaw, h, 0.0);
        let tail = r.load(u, 0.0, 0.0, h, lateral);
        for k in 0..3 {
            assert_relative_eq!(body[k], tail[k], max_relative = 1e-12);
        }
        let cancelled = r.load(u, v, yaw, 0.0, -lateral);
        assert_eq!(cancelled, [0.0, 0.0, 0.0]);
    }
}

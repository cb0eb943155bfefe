//! Pectoral fins: rigid lifting surfaces pitched about their span axis by collective and
//! differential commands, at their hydrodynamic centres (thesis section 3.7, eq. 3.54-3.55).
//!
//! Each fin sits at `(x_P, ±y_P, 0)` and sees the body's motion there,
//! `u_k = u − r·y_k`, `w_k = w + p·y_k − q·x_P`. The flow angle `α_f = atan2(w_k, u_k)`, and the
//! fin, pitched nose-up by `δ_k`, meets the flow at `α = δ_k + α_f`. Lift `C_L = a·α`, drag
//! the composite of section 3.7: a flat plate on the fin's area projected normal to the flow,
//! `C_D,plate·|sin α|`, plus the induced drag `C_L²/(π·AR·e)` (eq. 3.53) and a profile term
//! C_D0. With `q_k = ½ρ(u_k² + w_k²)` on each fin's area S/2 (eq. 3.54-3.55):
//!
//! ```text
//! X_k = q_k·S/2·(C_L sin α_f − C_D cos α_f)     Z_k = q_k·S/2·(−C_L cos α_f − C_D sin α_f)
//! ```
//!
//! no lateral load (no dihedral, sideslip taken as zero), and moments r_k × F about O_b:
//! `K = y_k·Z_k`, `M = −x_P·Z_k`, `N = −y_k·X_k`. The right fin (+b y) is pitched by
//! collective + differential, the left by collective − differential. The lift slope uses the
//! aspect ratio of the pair (the Table 4.1 convention: span tip to tip).
//!
//! ## Reference
//!
//! Wahab (2008), sections 3.7-3.8.

use super::lifting_surface::induced_drag_coefficient;
use super::num::{Mask, Real};

/// The pectoral fin command.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PectoralCommand<T = f64> {
    /// Collective pitch (rad, nose up positive).
    pub collective_rad: T,
    /// Differential pitch (rad): right fin +, left fin −.
    pub differential_rad: T,
}

crate::model::num::gather_fields!(PectoralCommand {
    collective_rad,
    differential_rad
});

/// The pectoral pair's precomputed constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PectoralFins<T = f64> {
    /// Body-frame x of the hydrodynamic centres (m).
    pub x_m: T,
    /// Lateral offset |y| of each fin's hydrodynamic centre (m).
    pub y_m: T,
    /// ½ρ·S/2 per fin (kg/m).
    pub half_rho_s_each: T,
    /// Lift-curve slope a (per rad).
    pub lift_slope_per_rad: T,
    /// Aspect ratio of the pair.
    pub aspect_ratio: T,
    /// Oswald factor.
    pub oswald: T,
    /// Flat-plate normal-force drag coefficient (on projected area).
    pub plate_cd: T,
    /// Profile drag coefficient at zero lift.
    pub cd0: T,
}

crate::model::num::gather_fields!(PectoralFins {
    x_m,
    y_m,
    half_rho_s_each,
    lift_slope_per_rad,
    aspect_ratio,
    oswald,
    plate_cd,
    cd0,
});

/// Each fin's pitch δ_k (right, left) with its sine and cosine. The command is held over an
/// RK4 step, so the step takes them once for its four evaluations
/// ([`PectoralCommand::pitch`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PectoralPitch<T = f64> {
    /// δ_k (rad): collective + differential on the right fin, collective − differential on
    /// the left.
    pub delta: [T; 2],
    /// sin δ_k.
    pub sin: [T; 2],
    /// cos δ_k.
    pub cos: [T; 2],
}

impl<T: Real> PectoralCommand<T> {
    /// The two fins' pitch angles and their sines and cosines.
    #[inline(always)]
    pub fn pitch(&self) -> PectoralPitch<T> {
        let delta = [
            self.collective_rad + self.differential_rad,
            self.collective_rad - self.differential_rad,
        ];
        let (s0, c0) = delta[0].sin_cos();
        let (s1, c1) = delta[1].sin_cos();
        PectoralPitch {
            delta,
            sin: [s0, s1],
            cos: [c0, c1],
        }
    }
}

impl<T: Real> PectoralFins<T> {
    /// Six-axis loads for ν = (u, v, w, p, q, r).
    #[inline(always)]
    pub fn load(&self, v: [T; 3], w: [T; 3], cmd: &PectoralCommand<T>) -> [T; 6] {
        self.load_pitched(v, w, &cmd.pitch())
    }

    /// [`PectoralFins::load`] with the fins' pitch and its sines given.
    ///
    /// The plate term needs |sin α|, α = δ_k + α_f. It is taken from the angle-sum identity,
    /// |V|·sin α = sin δ_k·u_k + cos δ_k·w_k (cos α_f = u_k/|V|, sin α_f = w_k/|V|), so the
    /// step makes no sine call per evaluation, and on q·(sin α_f, cos α_f) = ½ρS/2·|V|·(w_k, u_k)
    /// its |V| cancels: the plate's share of (X, Z) is −C_D,plate·½ρS/2·|V sin α|·(u_k, w_k).
    /// Exact where atan2 is (α_f = π for a fin moving backwards, level, gives the same
    /// −sin δ_k).
    #[inline(always)]
    pub fn load_pitched(&self, v: [T; 3], w: [T; 3], pitch: &PectoralPitch<T>) -> [T; 6] {
        let mut out = [T::zero(); 6];
        for k in 0..2 {
            let y_k = if k == 0 { self.y_m } else { -self.y_m };
            let uk = v[0] - w[2] * y_k;
            let wk = v[2] + w[0] * y_k - w[1] * self.x_m;
            let v2 = uk * uk + wk * wk;
            // No load below 1e-12 m/s (a lane select: the other lanes go on).
            let still = v2.lt(T::c(1e-24));
            // Level flight (always, in planar mode) has α_f = atan2(0, u > 0) = 0 exactly,
            // so sin α_f = 0 and cos α_f = 1.
            let level = !wk.abs().gt(T::zero()) & uk.gt(T::zero());
            // Where every lane is level (always, forward in planar mode), atan2 is skipped.
            let af = if level.all() {
                T::zero()
            } else {
                T::select(level, T::zero(), wk.atan2(uk))
            };
            let alpha = pitch.delta[k] + af;
            let cl = self.lift_slope_per_rad * alpha;
            let cd = self.cd0 + induced_drag_coefficient(cl, self.aspect_ratio, self.oswald);
            // q·(sin α_f, cos α_f) with q = ½ρS|V|²/2: ½ρS/2·|V|·(w, u), no division.
            let k_v = self.half_rho_s_each * v2.sqrt();
            let qs = T::select(level, T::zero(), k_v * wk);
            let qc = T::select(level, self.half_rho_s_each * v2, k_v * uk);
            // The plate: C_D,plate·|sin α|·q·(sin α_f, cos α_f) = C_D,plate·½ρS/2·|V sin α|·(w, u).
            let vs = pitch.sin[k] * uk + pitch.cos[k] * wk;
            let pq = self.plate_cd * self.half_rho_s_each * vs.abs();
            let fx = T::select(still, T::zero(), cl * qs - cd * qc - pq * uk);
            let fz = T::select(still, T::zero(), -cl * qc - cd * qs - pq * wk);
            out[0] += fx;
            out[2] += fz;
            out[3] += y_k * fz;
            out[4] -= self.x_m * fz;
            out[5] -= y_k * fx;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn fins() -> PectoralFins {
        PectoralFins {
            x_m: 0.042,
            y_m: 0.029,
            half_rho_s_each: 0.0,
            lift_slope_per_rad: 3.956,
            aspect_ratio: 5.8,
            oswald: 0.8,
            plate_cd: 1.2,
            cd0: 0.0,
        }
        .with_area(0.0126)
    }

    impl PectoralFins {
        fn with_area(mut self, s: f64) -> Self {
            self.half_rho_s_each = 0.5 * 1000.0 * s / 2.0;
            self
        }
    }

    /// Nose-up collective at forward speed lifts (−z) and drags; no roll or yaw moment.
    #[test]
    fn collective_lifts() {
        let f = fins();
        let cmd = PectoralCommand {
            collective_rad: 0.1,
            differential_rad: 0.0,
        };
        let l = f.load([0.2, 0.0, 0.0], [0.0; 3], &cmd);
        let q = 2.0 * f.half_rho_s_each * 0.04;
        let cl = 0.3956;
        assert_relative_eq!(l[2], -q * cl, max_relative = 1e-12);
        assert!(l[0] < 0.0);
        assert!(l[3].abs() < 1e-15 && l[5].abs() < 1e-15);
    }

    /// The plate term from the angle-sum identity is eq. 3.54-3.55 as written: the loads with
    /// α = δ_k + atan2(w_k, u_k) and C_D,plate·|sin α| on q·(sin α_f, cos α_f), forwards and
    /// backwards, climbing and level, each fin alone.
    #[test]
    fn the_plate_term_from_the_angle_sum_is_the_sine_of_alpha() {
        let f = fins();
        let direct = |v: [f64; 3], w: [f64; 3], cmd: &PectoralCommand| {
            let mut out = [0.0; 6];
            for (y_k, delta) in [
                (f.y_m, cmd.collective_rad + cmd.differential_rad),
                (-f.y_m, cmd.collective_rad - cmd.differential_rad),
            ] {
                let uk = v[0] - w[2] * y_k;
                let wk = v[2] + w[0] * y_k - w[1] * f.x_m;
                let af = wk.atan2(uk);
                let alpha = delta + af;
                let cl = f.lift_slope_per_rad * alpha;
                let cd = f.cd0
                    + f.plate_cd * alpha.sin().abs()
                    + cl * cl / (std::f64::consts::PI * f.aspect_ratio * f.oswald);
                let q = f.half_rho_s_each * (uk * uk + wk * wk);
                let fx = q * (cl * af.sin() - cd * af.cos());
                let fz = q * (-cl * af.cos() - cd * af.sin());
                out[0] += fx;
                out[2] += fz;
                out[3] += y_k * fz;
                out[4] -= f.x_m * fz;
                out[5] -= y_k * fx;
            }
            out
        };
        let cmd = PectoralCommand {
            collective_rad: 0.3,
            differential_rad: -0.12,
        };
        for (v, w) in [
            ([0.2, 0.0, 0.0], [0.0; 3]),
            ([-0.15, 0.0, 0.0], [0.0; 3]),
            ([0.1, 0.02, 0.07], [0.4, -0.3, 0.2]),
            ([-0.05, 0.0, -0.09], [0.0, 0.5, -0.1]),
            ([0.0, 0.0, 0.2], [0.0; 3]),
        ] {
            let got = f.load(v, w, &cmd);
            let want = direct(v, w, &cmd);
            for k in 0..6 {
                assert_relative_eq!(got[k], want[k], max_relative = 1e-12, epsilon = 1e-15);
            }
        }
    }

    /// Differential rolls; rolling is damped (a roll rate meets a resisting moment).
    #[test]
    fn differential_rolls_and_roll_is_damped() {
        let f = fins();
        let diff = PectoralCommand {
            collective_rad: 0.0,
            differential_rad: 0.1,
        };
        let l = f.load([0.2, 0.0, 0.0], [0.0; 3], &diff);
        // Right fin lifts (−z at +y): K = y·Z < 0 rolls port side down.
        assert!(l[3] < 0.0);
        let l = f.load(
            [0.2, 0.0, 0.0],
            [0.5, 0.0, 0.0],
            &PectoralCommand::default(),
        );
        assert!(l[3] < 0.0, "roll damping {}", l[3]);
        // Pure heave is resisted.
        let l = f.load([0.2, 0.0, 0.05], [0.0; 3], &PectoralCommand::default());
        assert!(l[2] < 0.0);
    }
}

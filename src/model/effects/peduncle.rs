//! `peduncle_drag`: the resistive cross-flow drag of the moving peduncle. The body drag
//! (eq. 3.40) treats the hull as rigid; behind the tail plate the peduncle sweeps sideways with
//! the tail, its lateral displacement growing from 0 at the plate's pivot to the fin's heave h at
//! its hydrodynamic centre, a straight line of length L_t inclined at φ = −atan(h/L_t) to the
//! body's axis (its forward tangent (cos φ, sin φ)). At stations x_i with fraction s_i of that
//! displacement (y_i = s_i·h), each section meets the flow normal to its own axis, and pushes
//! back normal to it with its cross-flow drag (Taylor's resistive theory of a swimming slender
//! body: Taylor 1952, Proc. R. Soc. A 214, eqs. 1-3 with the tangential coefficient left to the
//! hull's friction; Hoerner 1965, ch. 3, the cross-flow principle for an inclined body):
//!
//! ```text
//! w_i = v + x_i·r + s_i·ḣ,   w_n,i = −(u − r·y_i)·sin φ + w_i·cos φ
//! f_i = ½ρ·C_d·h_p·Δx·|w_n,i|·w_n,i
//! X = Σ f_i·sin φ,   Y = −Σ f_i·cos φ,   N = Σ (x_i·Y_i − y_i·X_i)
//! ```
//!
//! with h_p the peduncle's height, C_d its cross-flow drag coefficient (about 1.2 for a flat,
//! rounded section: Hoerner 1965, ch. 3), and the stations the midpoints of
//! [`PEDUNCLE_STATIONS`] equal segments from the pivot to the fin. The normal slip w_n at the
//! fin is Lighthill's w = ḣ + u·h/L_t of `body_reactive_thrust` (to first order in h/L_t). A
//! section moving back towards the axis is pushed forward and one moving out held back, so
//! the body's recoil, which shifts the tail's sway against its heave, leaves a resistive
//! thrust over the beat. The term adds to the hull's rigid cross-flow drag aft of the tail
//! plate, which `drag.aft_scale` scales: a design whose peduncle is the hull's tail sets that
//! scale to 0 and leaves the whole aft cross-flow to this term; one with a keel or a deeper
//! peduncle than the hull's keeps both.
//!
//! Beside the drag of `caudal truth`'s moving tail links on the tank's own frames, this form
//! follows the tank's X, Y and N at correlations of 0.91, 0.99 and 0.98, with least-squares C_d
//! of 1.83, 1.78 and 1.65 for the tank's 1.9 (`tests/all/truth_forms.rs`). Its axial force
//! matters: the tank's links, each pushed normal to its own axis, give a mean thrust of
//! 1.6e-4 N on a straight swim, and the tank's swimmer swims 2-4 mm/s faster with the drag. An
//! increment over the rigid hull's drag (zero for a still tail) runs against the tank's
//! (correlation −0.99), and the whole cross-flow along the body's y alone has no thrust.

use crate::model::num::Real;

/// Stations along the peduncle.
pub const PEDUNCLE_STATIONS: usize = 8;

/// The lowered term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeduncleDrag<T = f64> {
    /// Station x (m).
    pub x: [T; PEDUNCLE_STATIONS],
    /// Station fraction of the fin's lateral displacement.
    pub s: [T; PEDUNCLE_STATIONS],
    /// ½ρ·C_d·h_p·Δx per station (kg/m).
    pub k: T,
    /// The straight tail's length L_t from the pivot to the fin (m).
    pub len: T,
}

crate::model::num::gather_fields!(PeduncleDrag { x, s, k, len });

impl PeduncleDrag {
    /// From density, C_d, the peduncle height, the pivot's x and the fin's hydrodynamic
    /// centre's x.
    pub fn new(rho: f64, cd: f64, height_m: f64, pivot_x_m: f64, fin_x_m: f64) -> Self {
        let len = pivot_x_m - fin_x_m;
        let dx = len / PEDUNCLE_STATIONS as f64;
        Self {
            x: std::array::from_fn(|i| pivot_x_m - (i as f64 + 0.5) * dx),
            s: std::array::from_fn(|i| (i as f64 + 0.5) / PEDUNCLE_STATIONS as f64),
            k: 0.5 * rho * cd * height_m * dx,
            len,
        }
    }
}

impl<T: Real> PeduncleDrag<T> {
    /// Surge force X (N), side force Y (N) and yaw moment N (N·m) at surge u, sway v, yaw rate
    /// r, fin heave h and heave rate ḣ.
    #[inline(always)]
    pub fn load(&self, u: T, v: T, r: T, h: T, h_dot: T) -> [T; 3] {
        // The straight tail's inclination: sin φ = −h/ℓ, cos φ = L_t/ℓ, ℓ = √(L_t² + h²).
        let inv = T::c(1.0) / (self.len * self.len + h * h).sqrt();
        let (sp, cp) = (-h * inv, self.len * inv);
        let (mut x_f, mut y_f, mut n) = (T::zero(), T::zero(), T::zero());
        for i in 0..PEDUNCLE_STATIONS {
            let y = self.s[i] * h;
            let w = v + self.x[i] * r + self.s[i] * h_dot;
            let wn = w * cp - (u - r * y) * sp;
            let f = self.k * wn.abs() * wn;
            let (fx, fy) = (f * sp, -(f * cp));
            x_f += fx;
            y_f += fy;
            n += self.x[i] * fy - y * fx;
        }
        [x_f, y_f, n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// A still body with a heaving tail: Y = −½ρ C_d h_p ḣ|ḣ| ∫₀^L (x/L)² dx = −½ρ C_d h_p ḣ|ḣ|
    /// L/3, which the 8 midpoint stations give to 0.4 % (Σ s_i²/8 = 170/512 against 1/3);
    /// its moment arm is ∫ x s² dx / ∫ s² dx, 3/4 of the way to the fin.
    #[test]
    fn heaving_peduncle_in_still_water() {
        let (rho, cd, h, xp, xf) = (1000.0, 1.2, 0.02, -0.06, -0.15);
        let p = PeduncleDrag::new(rho, cd, h, xp, xf);
        let l: f64 = xp - xf;
        for hd in [0.1, -0.25] {
            let [x, y, n] = p.load(0.0, 0.0, 0.0, 0.0, hd);
            assert_eq!(x, 0.0);
            let want = -0.5 * rho * cd * h * hd * f64::abs(hd) * l / 3.0;
            assert_relative_eq!(y, want, max_relative = 5e-3);
            assert_relative_eq!(n / y, xp - 0.75 * l, max_relative = 5e-3);
        }
    }

    /// A rigid body swaying at v with the tail still: every section sees v, so
    /// Y = −½ρ C_d h_p L |v|v at the peduncle's midpoint; yawing at r > 0 about O_b, each
    /// section (x < 0) sees w = x·r and pushes with ½ρ C_d h_p x² r², so that over [x_f, x_p]
    /// Y = ½ρ C_d h_p r² (x_p³ − x_f³)/3 and N = ½ρ C_d h_p r² (x_p⁴ − x_f⁴)/4 < 0, which the
    /// midpoints give to 1 %.
    #[test]
    fn a_still_tail_resists_sway_and_yaw() {
        let (rho, cd, h, xp, xf) = (1000.0, 1.2, 0.02, -0.06, -0.15);
        let p = PeduncleDrag::new(rho, cd, h, xp, xf);
        let l: f64 = xp - xf;
        let k = 0.5 * rho * cd * h;
        let v = 0.03;
        let [_, y, n] = p.load(0.0, v, 0.0, 0.0, 0.0);
        assert_relative_eq!(y, -k * l * v * v, max_relative = 1e-12);
        assert_relative_eq!(n / y, xp - 0.5 * l, max_relative = 1e-12);
        let r = 0.4;
        let [_, y, n] = p.load(0.0, 0.0, r, 0.0, 0.0);
        // w = x r < 0 behind O_b, so the force is +y there: Y = k r² ∫ x² dx.
        assert_relative_eq!(
            y,
            k * r * r * (xp.powi(3) - xf.powi(3)) / 3.0,
            max_relative = 1e-2
        );
        assert_relative_eq!(
            n,
            k * r * r * (xp.powi(4) - xf.powi(4)) / 4.0,
            max_relative = 1e-2
        );
        assert!(n < 0.0, "it damps the yaw rate");
    }

    /// The cross-flow principle: a still tail held at heave h in a stream u meets it at
    /// φ = atan(h/L_t) and is pushed normal to its axis with ½ρ C_d h_p u² sin² φ per unit
    /// length (Hoerner 1965, ch. 3): along (−sin|φ|, −cos φ) for h > 0, a drag and a side force
    /// towards −y; the moment is that force's at the stations, the lever arm of Σ(x_i, y_i).
    #[test]
    fn an_inclined_still_tail_feels_the_cross_flow_normal_force() {
        let (rho, cd, hp, xp, xf) = (1000.0, 1.2, 0.02, -0.06, -0.15);
        let p = PeduncleDrag::new(rho, cd, hp, xp, xf);
        let l: f64 = xp - xf;
        let (u, h) = (0.1, 0.03);
        let [x, y, n] = p.load(u, 0.0, 0.0, h, 0.0);
        let sin = h / l.hypot(h);
        let cos = l / l.hypot(h);
        let normal = 0.5 * rho * cd * hp * l * u * u * sin * sin;
        assert_relative_eq!(x, -normal * sin, max_relative = 1e-12);
        assert_relative_eq!(y, -normal * cos, max_relative = 1e-12);
        let arm_x = (xp + xf) / 2.0;
        let arm_y = h / 2.0;
        assert_relative_eq!(n, arm_x * y - arm_y * x, max_relative = 1e-12);
    }

    /// Resistive thrust: with the tail at h > 0, swinging back towards the axis (ḣ < 0) pushes
    /// the body forward, swinging out holds it back by as much, each Σ f_i sin φ with
    /// f_i = k (s_i ḣ cos φ)|s_i ḣ cos φ| (u = v = r = 0; the midpoints' Σ s_i² = 170/64); over a
    /// rigid pitching beat in still water the two cancel.
    #[test]
    fn a_tail_swinging_back_to_the_axis_pushes_forward() {
        let (rho, cd, hp, xp, xf) = (1000.0, 1.2, 0.02, -0.06, -0.15);
        let p = PeduncleDrag::new(rho, cd, hp, xp, xf);
        let l: f64 = xp - xf;
        let h = 0.025;
        let (sin, cos) = (-h / l.hypot(h), l / l.hypot(h));
        for hd in [-0.2, 0.2] {
            let [x, _, _] = p.load(0.0, 0.0, 0.0, h, hd);
            let want = p.k * hd * f64::abs(hd) * cos * cos * sin * 170.0 / 64.0;
            assert_relative_eq!(x, want, max_relative = 1e-12);
            assert_eq!(x > 0.0, hd < 0.0, "ḣ {hd}: X {x}");
        }
        let beat: f64 = (0..1000)
            .map(|k| {
                let t = std::f64::consts::TAU * (k as f64 + 0.5) / 1000.0;
                p.load(0.0, 0.0, 0.0, h * t.sin(), h * t.cos())[0]
            })
            .sum();
        let scale = p.load(0.0, 0.0, 0.0, h, -h)[0].abs() * 1000.0;
        assert!(beat.abs() < 1e-9 * scale, "{beat} against {scale}");
    }
}

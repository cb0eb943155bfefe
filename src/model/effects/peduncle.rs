//! `peduncle_drag`: the resistive cross-flow drag of the moving peduncle. The body drag
//! (eq. 3.40) treats the hull as rigid; behind the tail plate the peduncle sweeps sideways with
//! the tail, its lateral displacement growing from 0 at the plate's pivot to the fin's heave at
//! its hydrodynamic centre. At stations x_i with fraction s_i of that displacement, the local
//! cross-flow is w_i = v + x_i·r + s_i·ḣ, and each section meets it with its own cross-flow
//! drag (Taylor's resistive theory of a swimming slender body: Taylor 1952, Proc. R. Soc. A
//! 214; Lighthill 1960's "resistive" complement):
//!
//! ```text
//! Y = −Σ ½ρ·C_d·h_p·Δx·|w_i|·w_i,   N = Σ x_i·Y_i
//! ```
//!
//! with h_p the peduncle's height, C_d its cross-flow drag coefficient (about 1.2 for a flat,
//! rounded section: Hoerner 1965, ch. 3), and the stations the midpoints of
//! [`PEDUNCLE_STATIONS`] equal segments from the pivot to the fin. It adds to the hull's rigid
//! cross-flow drag aft of the tail plate, which `drag.aft_scale` scales: a design whose
//! peduncle is the hull's tail sets that scale to 0 and leaves the whole aft cross-flow to this
//! term; one with a keel or a deeper peduncle than the hull's keeps both.
//!
//! (The first form was the increment over the rigid hull, −Σ½ρC_d h_pΔx(|w_i|w_i − |w⁰_i|w⁰_i)
//! with w⁰_i = v + x_i·r, so that a still tail added nothing. That is the peduncle's drag only
//! where the hull's own drag there has the peduncle's coefficient, and with the aft hull left to
//! the tail it dropped the peduncle's resistance to the body's own sway and yaw. Set beside
//! the drag of `caudal truth`'s moving tail links on the tank's own frames, that increment ran
//! against it (correlation −0.99, a least-squares C_d of −0.29 for the tank's 1.9); this form
//! follows it (0.97 and 1.6, `tests/truth_forms.rs`).)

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
}

crate::model::num::gather_fields!(PeduncleDrag { x, s, k });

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
        }
    }
}

impl<T: Real> PeduncleDrag<T> {
    /// Side force Y (N) and yaw moment N (N·m) at sway v, yaw rate r and fin heave rate ḣ.
    #[inline(always)]
    pub fn load(&self, v: T, r: T, h_dot: T) -> [T; 2] {
        let (mut y, mut n) = (T::zero(), T::zero());
        for i in 0..PEDUNCLE_STATIONS {
            let w = v + self.x[i] * r + self.s[i] * h_dot;
            let f = -self.k * w.abs() * w;
            y += f;
            n += self.x[i] * f;
        }
        [y, n]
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
            let [y, n] = p.load(0.0, 0.0, hd);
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
        let [y, n] = p.load(v, 0.0, 0.0);
        assert_relative_eq!(y, -k * l * v * v, max_relative = 1e-12);
        assert_relative_eq!(n / y, xp - 0.5 * l, max_relative = 1e-12);
        let r = 0.4;
        let [y, n] = p.load(0.0, r, 0.0);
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
}

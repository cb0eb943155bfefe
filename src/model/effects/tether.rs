//! `tether`: a cable from the swimmer to the camera dolly. The dolly runs along the tank's y
//! axis at x = x_anchor and keeps the swimmer centred in its view, so the cable's far end
//! moves with the swimmer in y and pulls in the tank's x only, as a spring-damper on the
//! attachment point's x (a taut, light cable; its own drag and sag left out):
//!
//! ```text
//! F = −k·(x_att − x_anchor) − c·ẋ_att        (along the inertial x axis)
//! x_att = x + R₀₀·x_a,   ẋ_att = R₀₀·u + R₁₀·(v + r·x_a) + R₂₀·(w − q·x_a)
//! F_b = ᵇR_i·(F, 0, 0),   M_b = (x_a, 0, 0) × F_b
//! ```
//!
//! with ᵇR_i the body-from-inertial rotation (eq. 3.6; rows R₀, R₁, R₂) and the attachment at
//! x_a on the body's axis. Fossen (2011), *Handbook of Marine Craft Hydrodynamics and Motion
//! Control*, §11.3 (a mooring line as a spring-damper on its fairlead).

use crate::model::num::Real;

use crate::model::frames::Mat3;

/// The lowered term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tether<T = f64> {
    /// Stiffness k (N/m).
    pub stiffness: T,
    /// Damping c (N·s/m).
    pub damping: T,
    /// The dolly's line x (m).
    pub anchor_x_m: T,
    /// The attachment's body-frame x (m).
    pub attach_x_m: T,
}

crate::model::num::gather_fields!(Tether {
    stiffness,
    damping,
    anchor_x_m,
    attach_x_m
});

impl<T: Real> Tether<T> {
    /// Loads `[X, Y, Z, K, M, N]` at inertial x `x`, body velocities `v`, `w` and rotation `r`
    /// (body from inertial).
    #[inline(always)]
    pub fn load(&self, x: T, v: [T; 3], w: [T; 3], r: &Mat3<T>) -> [T; 6] {
        let xa = self.attach_x_m;
        let x_att = x + r[0][0] * xa;
        let xd = r[0][0] * v[0] + r[1][0] * (v[1] + w[2] * xa) + r[2][0] * (v[2] - w[1] * xa);
        let f = -self.stiffness * (x_att - self.anchor_x_m) - self.damping * xd;
        let fb = [r[0][0] * f, r[1][0] * f, r[2][0] * f];
        [fb[0], fb[1], fb[2], T::zero(), -xa * fb[2], xa * fb[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::frames::body_from_inertial;
    use approx::assert_relative_eq;

    /// At rest, a displacement Δ past the anchor pulls back with k·Δ along −x in the tank:
    /// seen from a body yawed by ψ that is (−kΔ cos ψ, kΔ sin ψ), with moment x_a·F_y.
    #[test]
    fn spring_pulls_back_along_the_tank_x() {
        let t = Tether {
            stiffness: 2.0,
            damping: 0.5,
            anchor_x_m: 0.1,
            attach_x_m: 0.05,
        };
        let psi: f64 = 0.7;
        let r = body_from_inertial(0.0, 0.0, psi);
        // The attachment 0.3 m past the anchor.
        let x = 0.1 + 0.3 - 0.05 * psi.cos();
        let l = t.load(x, [0.0; 3], [0.0; 3], &r);
        assert_relative_eq!(l[0], -2.0 * 0.3 * psi.cos(), max_relative = 1e-12);
        assert_relative_eq!(l[1], 2.0 * 0.3 * psi.sin(), max_relative = 1e-12);
        assert_relative_eq!(l[5], 0.05 * l[1], max_relative = 1e-12);
        assert_eq!(l[2], 0.0);
        // Moving at 0.2 m/s along the tank's x, at the anchor: the damper alone, −c·0.2.
        let x0 = 0.1 - 0.05 * psi.cos();
        let vb = [0.2 * psi.cos(), -0.2 * psi.sin(), 0.0];
        let l = t.load(x0, vb, [0.0; 3], &r);
        assert_relative_eq!(l[0], -0.5 * 0.2 * psi.cos(), max_relative = 1e-12);
    }
}

//! `tether`: a cable from the swimmer to the camera dolly. The dolly runs along the tank's y
//! axis on the line x = x_anchor and keeps the cable's attachment in view, trailing it: its
//! operator follows as a first-order lag of time τ_d, ẏ_d = (y_att − y_d)/τ_d, whose steady
//! tracking error is y_att − y_d = τ_d·ẏ_att. Taken quasi-steadily (the swimmer's speed along
//! the tank changes slowly against τ_d; the τ_d·ÿ terms are left out), the cable runs from the
//! attachment to (x_anchor, y_att − τ_d·ẏ_att) and is a taut, light spring of zero rest length
//! with a damper along its axis (its own drag and sag left out):
//!
//! ```text
//! d = (x_att − x_anchor,  τ_d·ẏ_att),   ḋ = (ẋ_att, 0)   (the attachment from the dolly)
//! F = −k·d − c·(d·ḋ/|d|²)·d                             (F = −c·ḋ along the cable's axis)
//! x_att = x + R₀₀·x_a,   ẋ_att = R₀₀·u + R₁₀·(v + r·x_a) + R₂₀·(w − q·x_a)
//! ẏ_att = R₀₁·u + R₁₁·(v + r·x_a) + R₂₁·(w − q·x_a)
//! F_b = ᵇR_i·(F_x, F_y, 0),   M_b = (x_a, 0, 0) × F_b
//! ```
//!
//! with ᵇR_i the body-from-inertial rotation (eq. 3.6; rows R₀, R₁, R₂) and the attachment at
//! x_a on the body's axis. With τ_d = 0 the cable lies across the tank and this is a
//! spring-damper on x alone. The lag matters: a swimmer at 0.1 m/s with τ_d = 0.6 s puts 6 cm
//! of cable along the tank. (The truth tank's operator follows O_b instead, so there a cable
//! attached ahead of O_b also pulls back by k·x_a·sin ψ: a richer form this one leaves out.)
//! Fossen (2011), *Handbook of Marine Craft Hydrodynamics and Motion Control*, §11.3 (a mooring
//! line as a spring-damper on its fairlead).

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
    /// The dolly's lag τ_d behind the attachment along the tank (s).
    pub dolly_lag_s: T,
}

crate::model::num::gather_fields!(Tether {
    stiffness,
    damping,
    anchor_x_m,
    attach_x_m,
    dolly_lag_s
});

impl<T: Real> Tether<T> {
    /// Loads `[X, Y, Z, K, M, N]` at inertial x `x`, body velocities `v`, `w` and rotation `r`
    /// (body from inertial).
    #[inline(always)]
    pub fn load(&self, x: T, v: [T; 3], w: [T; 3], r: &Mat3<T>) -> [T; 6] {
        let xa = self.attach_x_m;
        let (vy, vz) = (v[1] + w[2] * xa, v[2] - w[1] * xa);
        let dx = x + r[0][0] * xa - self.anchor_x_m;
        let ddx = r[0][0] * v[0] + r[1][0] * vy + r[2][0] * vz;
        let dy = self.dolly_lag_s * (r[0][1] * v[0] + r[1][1] * vy + r[2][1] * vz);
        let d2 = dx * dx + dy * dy;
        // At the dolly itself the cable has no direction, and the damper no force.
        let along = T::select(d2.lt(T::c(1e-12)), T::zero(), self.damping * dx * ddx / d2);
        let fx = -(self.stiffness + along) * dx;
        let fy = -(self.stiffness + along) * dy;
        let fb = [
            r[0][0] * fx + r[0][1] * fy,
            r[1][0] * fx + r[1][1] * fy,
            r[2][0] * fx + r[2][1] * fy,
        ];
        [fb[0], fb[1], fb[2], T::zero(), -xa * fb[2], xa * fb[1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::frames::body_from_inertial;
    use approx::assert_relative_eq;

    fn tether(lag: f64) -> Tether {
        Tether {
            stiffness: 2.0,
            damping: 0.5,
            anchor_x_m: 0.1,
            attach_x_m: 0.05,
            dolly_lag_s: lag,
        }
    }

    /// At rest, a displacement Δ past the anchor pulls back with k·Δ along −x in the tank: seen
    /// from a body yawed by ψ that is (−kΔ cos ψ, kΔ sin ψ), with moment x_a·F_y; at rest the
    /// dolly is right over the attachment, whatever its lag.
    #[test]
    fn spring_pulls_back_along_the_tank_x() {
        let t = tether(0.6);
        let psi: f64 = 0.7;
        let r = body_from_inertial(0.0, 0.0, psi);
        // The attachment 0.3 m past the anchor.
        let x = 0.1 + 0.3 - 0.05 * psi.cos();
        let l = t.load(x, [0.0; 3], [0.0; 3], &r);
        assert_relative_eq!(l[0], -2.0 * 0.3 * psi.cos(), max_relative = 1e-12);
        assert_relative_eq!(l[1], 2.0 * 0.3 * psi.sin(), max_relative = 1e-12);
        assert_relative_eq!(l[5], 0.05 * l[1], max_relative = 1e-12);
        assert_eq!(l[2], 0.0);
    }

    /// The damper acts along the cable: moving at 0.2 m/s along the tank's x with the cable
    /// across it (heading along x, so the dolly is over the attachment), −c·0.2 along x and
    /// nothing along y.
    #[test]
    fn damper_acts_along_the_cable() {
        let t = Tether {
            attach_x_m: 0.0,
            ..tether(0.6)
        };
        let r = body_from_inertial(0.0, 0.0, 0.0);
        let l = t.load(0.4, [0.2, 0.0, 0.0], [0.0; 3], &r);
        assert_relative_eq!(l[0], -2.0 * 0.3 - 0.5 * 0.2, max_relative = 1e-12);
        assert_eq!(l[1], 0.0);
    }

    /// Swimming steadily at V along the tank (heading +y) on the dolly's line, the dolly trails
    /// the attachment by τ_d·V: the cable pulls back along −y with k·τ_d·V; with no lag it
    /// pulls nothing.
    #[test]
    fn a_lagging_dolly_pulls_the_swimmer_back_along_the_tank() {
        let t = tether(0.6);
        let r = body_from_inertial(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let l = t.load(0.1, [0.1, 0.0, 0.0], [0.0; 3], &r);
        assert_relative_eq!(l[0], -2.0 * 0.6 * 0.1, max_relative = 1e-12);
        assert!(l[1].abs() < 1e-15, "{}", l[1]);
        let still = tether(0.0).load(0.1, [0.1, 0.0, 0.0], [0.0; 3], &r);
        assert!(still.iter().all(|f| f.abs() < 1e-15), "{still:?}");
    }
}

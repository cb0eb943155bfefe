//! `body_sideslip_lift`: the side force of the body in sideslip, which the thesis names but
//! does not model (section 3.5.2: the tail's recoil yaws the body, a lateral flow component
//! appears, "called the side slip angle β ... the lateral angle of attack"). Linear in sin β
//! at the body's speed, acting at a centre of pressure x_cp:
//!
//! ```text
//! Y = −½ρ·S_ref·C_Yβ·U²·sin β = −½ρ·S_ref·C_Yβ·U·v,   U = √(u² + v²),   N = x_cp·Y
//! S_ref = (π/4)·l·h   (the lateral projected area of the elliptic-planform hull)
//! ```
//!
//! A slender body's potential side force vanishes (its Munk moment is in the added-mass
//! Kirchhoff terms) and its viscous cross-flow force is quadratic (in the body drag), so this
//! term is the part linear in β that real bodies show at small β: Hoerner & Borst (1985),
//! *Fluid-Dynamic Lift*, ch. 19 (C_Yβ of streamlined bodies about 0.1-1 per rad on S_ref);
//! Fossen (2011), *Handbook of Marine Craft Hydrodynamics and Motion Control*, §6.4 (the same
//! form for a hull's lift in drift).

use crate::model::num::Real;

/// The lowered term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SideslipLift<T = f64> {
    /// ½ρ·S_ref·C_Yβ (kg/m).
    pub k: T,
    /// The centre of pressure x_cp (m).
    pub x_cp_m: T,
}

crate::model::num::gather_fields!(SideslipLift { k, x_cp_m });

impl<T: Real> SideslipLift<T> {
    /// Side force Y (N) and yaw moment N (N·m) at body velocities u, v.
    #[inline(always)]
    pub fn load(&self, u: T, v: T) -> [T; 2] {
        let y = -self.k * (u * u + v * v).sqrt() * v;
        [y, self.x_cp_m * y]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// At sideslip β and speed U: Y = −½ρ S C_Yβ U² sin β, and N = x_cp·Y.
    #[test]
    fn side_force_is_linear_in_sin_beta() {
        let s = SideslipLift {
            k: 0.5 * 1000.0 * 0.02 * 0.8,
            x_cp_m: 0.03,
        };
        for (speed, beta) in [(0.3f64, 0.05f64), (0.1, -0.3), (1.0, 1.2)] {
            let [y, n] = s.load(speed * beta.cos(), speed * beta.sin());
            let want = -0.5 * 1000.0 * 0.02 * 0.8 * speed * speed * beta.sin();
            assert_relative_eq!(y, want, max_relative = 1e-12);
            assert_relative_eq!(n, 0.03 * want, max_relative = 1e-12);
        }
    }
}

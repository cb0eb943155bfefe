//! Hydrostatics: weight at the centre of mass and buoyancy at the centre of buoyancy (thesis
//! eq. 3.27-3.32).
//!
//! Σi has i z along gravity (down), so ⁱg = (0, 0, +g). (Eq. 3.27 prints −g with the same
//! axes, which would make the weight point up; with 3.29's minus sign and 3.32's leading minus
//! the two slips cancel in the thesis' own result. Here the loads are written as applied:)
//!
//! ```text
//! ᵇF_W = ᵇR_i·(0, 0, m g)        ᵇF_B = ᵇR_i·(0, 0, −ρ V g)
//! F = ᵇF_W + ᵇF_B                M = ᵇr_m × ᵇF_W + ᵇr_B × ᵇF_B
//! ```
//!
//! ## Reference
//!
//! Wahab (2008), section 3.4.

use super::frames::Mat3;
use super::num::Real;
use super::rigid_body::cross;

/// Weight and buoyancy with their points of action.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydrostatics<T = f64> {
    /// Weight m·g (N).
    pub weight_n: T,
    /// Buoyancy ρ·V·g (N).
    pub buoyancy_n: T,
    /// Centre of mass ᵇr_m (m).
    pub com_m: [T; 3],
    /// Centre of buoyancy ᵇr_B (m).
    pub cob_m: [T; 3],
}

crate::model::num::gather_fields!(Hydrostatics {
    weight_n,
    buoyancy_n,
    com_m,
    cob_m
});

impl<T: Real> Hydrostatics<T> {
    /// Body-frame force and moment about O_b for the rotation `r` = ᵇR_i (eq. 3.32).
    #[inline(always)]
    pub fn load(&self, r: &Mat3<T>) -> [T; 6] {
        // ᵇR_i·(0, 0, 1) is the third column of ᵇR_i: the direction of gravity in Σb.
        let down = [r[0][2], r[1][2], r[2][2]];
        let fw = down.map(|d| d * self.weight_n);
        let fb = down.map(|d| -d * self.buoyancy_n);
        let mw = cross(self.com_m, fw);
        let mb = cross(self.cob_m, fb);
        [
            fw[0] + fb[0],
            fw[1] + fb[1],
            fw[2] + fb[2],
            mw[0] + mb[0],
            mw[1] + mb[1],
            mw[2] + mb[2],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::frames::body_from_inertial;
    use approx::assert_relative_eq;

    #[test]
    fn level_body_feels_net_weight_only() {
        let h = Hydrostatics {
            weight_n: 3.0,
            buoyancy_n: 3.5,
            com_m: [0.0, 0.0, 0.01],
            cob_m: [0.0; 3],
        };
        let l = h.load(&body_from_inertial(0.0, 0.0, 1.2));
        assert_relative_eq!(l[2], -0.5);
        for k in [0, 1, 3, 4, 5] {
            assert_relative_eq!(l[k], 0.0, epsilon = 1e-15);
        }
    }

    /// With the centre of mass below the centre of buoyancy, a roll or pitch is restored with
    /// the moment W·z_m·sin(angle) (a pendulum).
    #[test]
    fn low_centre_of_mass_restores() {
        let h = Hydrostatics {
            weight_n: 3.0,
            buoyancy_n: 3.0,
            com_m: [0.0, 0.0, 0.01],
            cob_m: [0.0; 3],
        };
        let roll = 0.3_f64;
        let l = h.load(&body_from_inertial(roll, 0.0, 0.0));
        assert_relative_eq!(l[3], -3.0 * 0.01 * roll.sin(), max_relative = 1e-12);
        let pitch = -0.2_f64;
        let l = h.load(&body_from_inertial(0.0, pitch, 0.0));
        assert_relative_eq!(l[4], -3.0 * 0.01 * pitch.sin(), max_relative = 1e-12);
    }
}

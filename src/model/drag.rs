//! Body pressure drag of elliptic sections (thesis eq. 3.38-3.40), integrated along the body.
//!
//! A section of half-extent R_n normal to the flow and R_a along it has, at subcritical
//! Reynolds number and on its frontal (projected) area, `C_D ≈ 1.1·R_n/R_a` (eq. 3.40 with the
//! reading note of REFERENCES.md): 1.1 for a circle, falling with fineness as measured elliptic
//! cylinder data do. Per unit length the cross-flow drag is `½ρ·C_D·2R_n·|w|·w` where the local
//! cross-flow includes the rotation: sway `v + r·x` (face 2rz, C_D = 1.1·rz/ry) and heave
//! `w − q·x` (face 2ry, C_D = 1.1·ry/rz). The axial form treats the body as elliptic in the b x-
//! b z plane: `C_D,x = 1.1·R3/(l/2)` on the maximum frontal area (eq. 3.40's last sentence).
//!
//! Skin friction is omitted as the thesis does (eq. 3.38 note); it is a later, optional term.
//! Roll drag of the body is neglected: the pectoral fins damp roll.
//!
//! The slices of the hull are merged into [`DRAG_STATIONS`] stations so the per-step loop is
//! short; each station keeps the drag-weighted x of its slices.
//!
//! ## Reference
//!
//! Wahab (2008), section 3.5.3; Hoerner, *Fluid-Dynamic Drag* (1965), ch. 3.

use super::hull::Hull;
use super::num::Real;

/// Stations the cross-flow drag is evaluated at per step.
pub const DRAG_STATIONS: usize = 16;

/// Precomputed body drag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyDrag<T = f64> {
    /// Axial ½ρ·C_D,x·A_front (kg/m).
    pub k_axial: T,
    /// Station x (m).
    pub x: [T; DRAG_STATIONS],
    /// Lateral ½ρ·C_D·2rz·dx per station (kg/m).
    pub k_lateral: [T; DRAG_STATIONS],
    /// Vertical ½ρ·C_D·2ry·dx per station (kg/m).
    pub k_vertical: [T; DRAG_STATIONS],
}

crate::model::num::gather_fields!(BodyDrag {
    k_axial,
    x,
    k_lateral,
    k_vertical
});

impl BodyDrag {
    /// From the hull, fluid density `rho` and scale factors on the lateral (sway, yaw, heave,
    /// pitch) and axial coefficients (1 = thesis model); `aft` = (x_p, s_aft) scales the sway
    /// and yaw drag of the slices aft of the tail plate at x_p once more by s_aft.
    ///
    /// The thesis integrates eq. 3.40 over the whole hull as one rigid body. On its prototype
    /// (and the robots built like it) the hull aft of the tail plate is the peduncle the plate
    /// swings: its cross-flow is the tail's, s·ḣ, not the body's v + r·x, and with r·x at the
    /// hull's far end it is the body's largest yaw damper. s_aft = 0 leaves it to the tail's
    /// terms (`peduncle_drag`). The thesis' own comparison found the model over-damped
    /// (REFERENCES.md, chapter 5); see the README's measurement of this key.
    pub fn from_hull(
        hull: &Hull,
        rho: f64,
        lateral_scale: f64,
        axial_scale: f64,
        aft: (f64, f64),
    ) -> Self {
        let c_axial = 1.1 * hull.max_rz_m / (0.5 * hull.length_m);
        let k_axial = 0.5 * rho * c_axial * hull.frontal_area_m2() * axial_scale;
        let mut x = [0.0; DRAG_STATIONS];
        let mut k_lateral = [0.0; DRAG_STATIONS];
        let mut k_vertical = [0.0; DRAG_STATIONS];
        let mut xl = [0.0; DRAG_STATIONS];
        let n = hull.sections.len();
        for (i, s) in hull.sections.iter().enumerate() {
            let j = i * DRAG_STATIONS / n;
            if s.ry <= 0.0 || s.rz <= 0.0 {
                continue;
            }
            // eq. 3.40 times the face 2R_n: 1.1·(R_n/R_a)·2R_n
            let side = if s.x < aft.0 { aft.1 } else { 1.0 };
            let kl = 0.5 * rho * 1.1 * s.rz / s.ry * 2.0 * s.rz * s.dx * lateral_scale * side;
            let kv = 0.5 * rho * 1.1 * s.ry / s.rz * 2.0 * s.ry * s.dx * lateral_scale;
            k_lateral[j] += kl;
            k_vertical[j] += kv;
            xl[j] += kl * s.x;
            x[j] += s.x; // fallback when a station carries no drag
        }
        let per = n as f64 / DRAG_STATIONS as f64;
        for j in 0..DRAG_STATIONS {
            x[j] = if k_lateral[j] > 0.0 {
                xl[j] / k_lateral[j]
            } else {
                x[j] / per
            };
        }
        Self {
            k_axial,
            x,
            k_lateral,
            k_vertical,
        }
    }
}

impl<T: Real> BodyDrag<T> {
    /// Planar loads (X, Y, N) for body velocities u, v, r.
    #[inline(always)]
    pub fn load_planar(&self, u: T, v: T, r: T) -> [T; 3] {
        let mut y = T::zero();
        let mut n = T::zero();
        for j in 0..DRAG_STATIONS {
            let vl = v + r * self.x[j];
            let f = -self.k_lateral[j] * vl.abs() * vl;
            y += f;
            n += f * self.x[j];
        }
        [-self.k_axial * u.abs() * u, y, n]
    }

    /// Six-axis loads for ν = (u, v, w, p, q, r).
    #[inline(always)]
    pub fn load(&self, v: [T; 3], w: [T; 3]) -> [T; 6] {
        let [x, y, n] = self.load_planar(v[0], v[1], w[2]);
        let mut z = T::zero();
        let mut m = T::zero();
        for j in 0..DRAG_STATIONS {
            let wl = v[2] - w[1] * self.x[j];
            let f = -self.k_vertical[j] * wl.abs() * wl;
            z += f;
            m -= f * self.x[j];
        }
        [x, y, z, T::zero(), m, n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hull::Profile;
    use approx::assert_relative_eq;

    /// A circular cylinder-like body in pure sway: D = ½ρ·1.1·d·l·v² (frontal-area basis).
    #[test]
    fn circular_sections_give_c_d_1_1() {
        let p = Profile::Stations {
            x_frac: vec![0.0, 1.0],
            radius_frac: vec![1.0, 1.0],
        };
        let hull = Hull::new(0.5, 0.25, 0.04, 0.04, &p, 64);
        let d = BodyDrag::from_hull(&hull, 1000.0, 1.0, 1.0, (-1.0, 1.0));
        let [_, y, n] = d.load_planar(0.0, 0.2, 0.0);
        assert_relative_eq!(
            y,
            -0.5 * 1000.0 * 1.1 * 0.04 * 0.5 * 0.04,
            max_relative = 1e-12
        );
        assert!(n.abs() < 1e-12);
        // Pure yaw about the mid-length: no net side force, a resisting moment
        // ∫ k |r x| r x · x dx = ½ρ C_D d r² · 2 (l/2)⁴/4.
        let [_, y, n] = d.load_planar(0.0, 0.0, 0.5);
        assert!(y.abs() < 1e-12);
        let exact = -0.5 * 1000.0 * 1.1 * 0.04 * 0.25 * 2.0 * 0.25_f64.powi(4) / 4.0;
        assert_relative_eq!(n, exact, max_relative = 2e-2); // 16 stations vs the integral
    }

    /// With the slices aft of x_p = 0 left to the tail (s_aft = 0), the cylinder's sway drag is
    /// its fore half's, ½ρ·1.1·d·(l/2)·v², at that half's centre x = l/4; the vertical drag is
    /// untouched; and s_aft = 1 is the whole rigid hull, exactly.
    #[test]
    fn the_hull_aft_of_the_tail_plate_can_be_left_to_the_tail() {
        let p = Profile::Stations {
            x_frac: vec![0.0, 1.0],
            radius_frac: vec![1.0, 1.0],
        };
        let hull = Hull::new(0.5, 0.25, 0.04, 0.04, &p, 64);
        let whole = BodyDrag::from_hull(&hull, 1000.0, 1.0, 1.0, (-1.0, 1.0));
        assert_eq!(
            BodyDrag::from_hull(&hull, 1000.0, 1.0, 1.0, (0.0, 1.0)),
            whole
        );
        let fore = BodyDrag::from_hull(&hull, 1000.0, 1.0, 1.0, (0.0, 0.0));
        let [_, y, n] = fore.load_planar(0.0, 0.2, 0.0);
        let exact = -0.5 * 1000.0 * 1.1 * 0.04 * 0.25 * 0.04;
        assert_relative_eq!(y, exact, max_relative = 1e-12);
        assert_relative_eq!(n, exact * 0.125, max_relative = 1e-9);
        assert_eq!(fore.k_vertical, whole.k_vertical);
        // Pure yaw: the aft half's damping is gone, by symmetry half of the whole's.
        let (nf, nw) = (
            fore.load_planar(0.0, 0.0, 0.5)[2],
            whole.load_planar(0.0, 0.0, 0.5)[2],
        );
        assert_relative_eq!(nf, 0.5 * nw, max_relative = 1e-9);
    }

    /// Flatter sections broadside to the flow drag more (C_D ∝ R_n/R_a).
    #[test]
    fn fineness_dependence() {
        let tall = Hull::new(0.3, 0.15, 0.04, 0.08, &Profile::Ellipsoid, 64);
        let d = BodyDrag::from_hull(&tall, 1000.0, 1.0, 1.0, (-1.0, 1.0));
        let s: f64 = d.k_lateral.iter().sum();
        let v: f64 = d.k_vertical.iter().sum();
        // Lateral face 2rz with C_D = 1.1·2 vs vertical face 2ry with C_D = 1.1/2: ratio 8.
        assert_relative_eq!(s / v, 8.0, max_relative = 1e-12);
    }

    #[test]
    fn drag_opposes_motion() {
        let hull = Hull::new(0.3, 0.1, 0.05, 0.07, &Profile::Ellipsoid, 64);
        let d = BodyDrag::from_hull(&hull, 1000.0, 1.0, 1.0, (-1.0, 1.0));
        let v = [0.2, -0.1, 0.05];
        let w = [0.0, 0.3, -0.4];
        let l = d.load(v, w);
        let power = l[0] * v[0] + l[1] * v[1] + l[2] * v[2] + l[4] * w[1] + l[5] * w[2];
        assert!(power < 0.0);
    }
}

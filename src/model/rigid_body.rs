//! Rigid-body mass properties and the Newton-Euler equations about O_b with the centre of mass
//! off the origin (thesis eq. 3.14-3.21), the mass and inertia tensor from lumped masses along
//! the body (eq. 3.22-3.25).
//!
//! The body's material mass is distributed over the hull slices in proportion to their volume
//! (uniform density), plus point masses (servos, ballast) the design lists. Eq. 3.25 treats each
//! lumped mass as a point; a point on the b x axis has no roll inertia, so each slice also
//! carries the inertia of an elliptic lamina of its own (m(ry²+rz²)/4 about b x).
//!
//! In matrix form (Fossen's notation) the equations are `M_RB·ν̇ + C_RB(ν)·ν = τ` with
//! ν = (u, v, w, p, q, r):
//!
//! ```text
//! M_RB = [ m·1        −m·[r_m]× ]     C_RB·ν = [ m(ω×v + ω×(ω×r_m))   ]
//!        [ m·[r_m]×    I_b      ]              [ ω×(I_b ω) + m r_m×(ω×v) ]
//! ```
//!
//! which expand to eq. 3.14 and, component by component, 3.19-3.21. (The extracted text of
//! 3.15 is garbled: its last term reads `m r_m × ω(ω·r_m)`; the form above is the standard
//! one, and the expanded moments 3.19-3.21 agree with it.)
//!
//! ## Reference
//!
//! Wahab (2008), section 3.2.2 and 3.3; Fossen, *Handbook of Marine Craft Hydrodynamics and
//! Motion Control* (2011), eq. 3.44-3.60.

use super::frames::Mat3;
use super::hull::Hull;
use super::num::Real;

/// A point mass (kg) at a body-frame position (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMass {
    /// Mass (kg).
    pub mass_kg: f64,
    /// Body-frame position (m).
    pub position_m: [f64; 3],
}

/// Mass, centre of mass and inertia tensor about O_b.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties<T = f64> {
    /// Total mass m_b (kg, eq. 3.22).
    pub mass_kg: T,
    /// Centre of mass ᵇr_m (m).
    pub com_m: [T; 3],
    /// Inertia tensor I_b about O_b (kg·m², eq. 3.25).
    pub inertia_kg_m2: Mat3<T>,
}

crate::model::num::gather_fields!(MassProperties {
    mass_kg,
    com_m,
    inertia_kg_m2
});

impl MassProperties {
    /// From the lumped masses of eq. 3.24: the material mass `total_mass_kg − Σ points` spread
    /// over the hull slices by volume, plus the point masses. `None` when the points weigh
    /// more than the total.
    pub fn from_lumped_masses(
        hull: &Hull,
        total_mass_kg: f64,
        points: &[PointMass],
    ) -> Option<Self> {
        let point_total: f64 = points.iter().map(|p| p.mass_kg).sum();
        let material = total_mass_kg - point_total;
        if material <= 0.0 {
            return None;
        }
        let density = material / hull.volume_m3();
        let mut mass = 0.0;
        let mut first = [0.0; 3];
        let mut inertia = [[0.0; 3]; 3];
        let mut add_point = |m: f64, r: [f64; 3], own: [f64; 3]| {
            mass += m;
            let r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
            for a in 0..3 {
                first[a] += m * r[a];
                for b in 0..3 {
                    let delta = if a == b { 1.0 } else { 0.0 };
                    // eq. 3.25: I_ab = Σ m_k (r_k² δ_ab − r_ka r_kb)
                    inertia[a][b] += m * (r2 * delta - r[a] * r[b]);
                }
                inertia[a][a] += own[a];
            }
        };
        for s in &hull.sections {
            let m = density * s.area_m2() * s.dx;
            let own = [
                m * (s.ry * s.ry + s.rz * s.rz) / 4.0,
                m * (s.rz * s.rz / 4.0 + s.dx * s.dx / 12.0),
                m * (s.ry * s.ry / 4.0 + s.dx * s.dx / 12.0),
            ];
            add_point(m, [s.x, 0.0, 0.0], own);
        }
        for p in points {
            add_point(p.mass_kg, p.position_m, [0.0; 3]);
        }
        Some(Self {
            mass_kg: mass,
            com_m: [first[0] / mass, first[1] / mass, first[2] / mass],
            inertia_kg_m2: inertia,
        })
    }

    /// The 6x6 rigid-body mass matrix M_RB about O_b.
    pub fn mass_matrix(&self) -> [[f64; 6]; 6] {
        let m = self.mass_kg;
        let [xg, yg, zg] = self.com_m;
        // m·[r_m]× with [a]× b = a × b
        let s = [[0.0, -zg, yg], [zg, 0.0, -xg], [-yg, xg, 0.0]];
        let mut out = [[0.0; 6]; 6];
        for i in 0..3 {
            out[i][i] = m;
            for j in 0..3 {
                out[i][3 + j] = -m * s[i][j];
                out[3 + i][j] = m * s[i][j];
                out[3 + i][3 + j] = self.inertia_kg_m2[i][j];
            }
        }
        out
    }
}

impl<T: Real> MassProperties<T> {
    /// The Coriolis and centripetal terms C_RB(ν)·ν (the velocity-dependent parts of eq. 3.14
    /// and 3.19-3.21), to be moved to the right-hand side with a minus sign.
    #[inline(always)]
    pub fn coriolis(&self, v: [T; 3], w: [T; 3]) -> [T; 6] {
        let m = self.mass_kg;
        let wv = cross(w, v);
        let wwr = cross(w, cross(w, self.com_m));
        let iw = mat_vec(&self.inertia_kg_m2, w);
        let wiw = cross(w, iw);
        let rwv = cross(self.com_m, wv);
        [
            m * (wv[0] + wwr[0]),
            m * (wv[1] + wwr[1]),
            m * (wv[2] + wwr[2]),
            wiw[0] + m * rwv[0],
            wiw[1] + m * rwv[1],
            wiw[2] + m * rwv[2],
        ]
    }
}

impl<T: Real> MassProperties<T> {
    /// The surge, sway and yaw rows of [`MassProperties::coriolis`] when heave, roll and
    /// pitch are held (w = p = q = 0): the same terms with the zero products left out.
    #[inline(always)]
    pub fn coriolis_planar(&self, u: T, v: T, r: T) -> [T; 3] {
        let m = self.mass_kg;
        let [xg, yg, _] = self.com_m;
        // m(ω×v + ω×(ω×r_m)) and the z part of ω×(Iω) + m r_m×(ω×v), with ω = (0, 0, r).
        [
            m * (-r * v - r * r * xg),
            m * (r * u - r * r * yg),
            m * r * (xg * u + yg * v),
        ]
    }
}

/// a × b.
#[inline(always)]
pub fn cross<T: Real>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

#[inline(always)]
fn mat_vec<T: Real>(m: &Mat3<T>, x: [T; 3]) -> [T; 3] {
    super::frames::mul(m, x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hull::Profile;
    use approx::assert_relative_eq;

    /// A uniform solid ellipsoid: I = m(b²+c²)/5 etc. about its centre.
    #[test]
    fn solid_ellipsoid_inertia() {
        let hull = Hull::new(0.4, 0.2, 0.1, 0.06, &Profile::Ellipsoid, 4000);
        let mp = MassProperties::from_lumped_masses(&hull, 2.0, &[]).unwrap();
        let (a, b, c) = (0.2, 0.05, 0.03);
        assert_relative_eq!(mp.mass_kg, 2.0, max_relative = 1e-12);
        assert_relative_eq!(mp.com_m[0], 0.0, epsilon = 1e-12);
        assert_relative_eq!(
            mp.inertia_kg_m2[0][0],
            2.0 * (b * b + c * c) / 5.0,
            max_relative = 1e-5
        );
        assert_relative_eq!(
            mp.inertia_kg_m2[1][1],
            2.0 * (a * a + c * c) / 5.0,
            max_relative = 1e-5
        );
        assert_relative_eq!(
            mp.inertia_kg_m2[2][2],
            2.0 * (a * a + b * b) / 5.0,
            max_relative = 1e-5
        );
        assert_relative_eq!(mp.inertia_kg_m2[0][1], 0.0, epsilon = 1e-15);
    }

    /// A point mass moves the centre of mass and adds m·(r²δ − r r) (parallel axes).
    #[test]
    fn point_mass_offsets_com() {
        let hull = Hull::new(0.4, 0.2, 0.1, 0.1, &Profile::Ellipsoid, 400);
        let base = MassProperties::from_lumped_masses(&hull, 1.0, &[]).unwrap();
        let p = PointMass {
            mass_kg: 0.25,
            position_m: [0.1, 0.0, 0.02],
        };
        let mp = MassProperties::from_lumped_masses(&hull, 1.25, &[p]).unwrap();
        assert_relative_eq!(mp.com_m[0], 0.025 / 1.25, max_relative = 1e-12);
        assert_relative_eq!(mp.com_m[2], 0.005 / 1.25, max_relative = 1e-12);
        assert_relative_eq!(
            mp.inertia_kg_m2[1][1] - base.inertia_kg_m2[1][1],
            0.25 * (0.01 + 0.0004),
            max_relative = 1e-10
        );
        assert_relative_eq!(
            mp.inertia_kg_m2[0][2],
            -0.25 * 0.1 * 0.02,
            max_relative = 1e-10
        );
        assert!(MassProperties::from_lumped_masses(&hull, 0.2, &[p]).is_none());
    }

    /// The planar form is the general one's surge, sway and yaw rows.
    #[test]
    fn planar_coriolis_is_the_general_one() {
        let mp = MassProperties {
            mass_kg: 0.7,
            com_m: [0.01, -0.004, 0.006],
            inertia_kg_m2: [
                [0.002, 1e-4, -2e-4],
                [1e-4, 0.005, 3e-4],
                [-2e-4, 3e-4, 0.006],
            ],
        };
        let g = mp.coriolis([0.3, -0.1, 0.0], [0.0, 0.0, 0.7]);
        let p = mp.coriolis_planar(0.3, -0.1, 0.7);
        for (a, b) in [g[0], g[1], g[5]].iter().zip(p) {
            assert_relative_eq!(*a, b, max_relative = 1e-13, epsilon = 1e-18);
        }
    }

    /// The matrix form reproduces eq. 3.21 (yaw) term by term.
    #[test]
    fn yaw_equation_matches_eq_3_21() {
        let mp = MassProperties {
            mass_kg: 0.7,
            com_m: [0.01, -0.004, 0.006],
            inertia_kg_m2: [
                [0.002, 1e-4, -2e-4],
                [1e-4, 0.005, 3e-4],
                [-2e-4, 3e-4, 0.006],
            ],
        };
        let (u, v, w, p, q, r) = (0.3, -0.1, 0.05, 0.2, -0.4, 0.7);
        let acc = [0.1, 0.2, -0.3, 0.4, -0.5, 0.6];
        let mrb = mp.mass_matrix();
        let c = mp.coriolis([u, v, w], [p, q, r]);
        let n_matrix: f64 = (0..6).map(|j| mrb[5][j] * acc[j]).sum::<f64>() + c[5];
        // eq. 3.21 as printed, with the tensor entries of eq. 3.18/3.25.
        let i = mp.inertia_kg_m2;
        let (ixx, iyy, izz) = (i[0][0], i[1][1], i[2][2]);
        let (ixy, iyz, ixz) = (i[0][1], i[1][2], i[0][2]);
        let [xm, ym, _] = mp.com_m;
        let m = mp.mass_kg;
        let (ud, vd, pd, qd, rd) = (acc[0], acc[1], acc[3], acc[4], acc[5]);
        let n_eq = i[2][0] * pd
            + i[2][1] * qd
            + izz * rd
            + (iyy - ixx) * p * q
            + ixy * (p * p - q * q)
            + iyz * p * r
            - ixz * q * r
            + m * (xm * (vd + r * u - p * w) - ym * (ud + q * w - r * v));
        assert_relative_eq!(n_matrix, n_eq, max_relative = 1e-12);
    }
}

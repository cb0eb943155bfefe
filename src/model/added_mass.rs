//! Added mass: the 6x6 matrix by slender-body strip theory over the body's elliptic sections
//! (thesis eq. 3.36-3.37), the axial term from Lamb's k1 of the equivalent prolate spheroid, an
//! end correction, and the Kirchhoff force and moment terms (eq. 3.33-3.34) that include the
//! Munk moment.
//!
//! ## Strip theory
//!
//! The 2-D added mass of an ellipse translating along one of its axes is πρ·b², with b the
//! half-axis *normal* to the motion (Newman, *Marine Hydrodynamics*, table 4.2). Eq. 3.37 prints
//! it as πρ·R_i·R_j with R_2 the lateral and R_3 the vertical half-axis, which for sway would use
//! the half-axis along the motion; that assignment is the wrong way round, and this module uses
//! the classical result: sway `m22' = πρ rz²`, heave `m33' = πρ ry²`, roll
//! `m44' = πρ(ry² − rz²)²/8`. Integrated along the body (eq. 3.36):
//!
//! ```text
//! m22 = ∫m22' dx   m33 = ∫m33' dx   m44 = ∫m44' dx
//! m26 = ∫m22' x dx m35 = −∫m33' x dx m66 = ∫m22' x² dx  m55 = ∫m33' x² dx
//! ```
//!
//! Strip theory gives nothing for surge; m11 = k1·ρ·V with Lamb's k1 of the prolate spheroid of
//! the same length and volume.
//!
//! ## End correction
//!
//! For a spheroid strip theory gives k2 = 1 and k' = a²/(a²+b²) (that is, m66 = ρ∫πb²x²dx),
//! where Lamb's exact values are lower (REFERENCES.md table): the 3-D flow escapes round the
//! ends. With the correction on (the default), the transverse terms m22, m33, m26, m35 are scaled
//! by Lamb's k2 and the rotational terms m55, m66 by k'(a²+b²)/a², both for the equivalent
//! spheroid. For a spheroidal body this reproduces Lamb's coefficients exactly (up to
//! quadrature), and for other bodies it removes the end effect of a body of the same fineness.
//!
//! ## Kirchhoff terms
//!
//! With p = M_A·ν split into the linear part p₁ and the angular part p₂, eq. 3.33-3.34 read
//! `F = −M_A ν̇ − ω × p₁` and `M = −M_A ν̇ − ω × p₂ − v × p₁`; the last term holds the Munk
//! moment −(m22 − m11)·u·v about b z. (The Levi-Civita symbol of eq. 3.35 lists (2,3,1) for
//! −1 by mistake; it is (3,2,1), (1,3,2), (2,1,3).) The −M_A ν̇ part is not evaluated here: M_A
//! joins the rigid-body mass in the apparent mass matrix that the integrator inverts, so the
//! added mass acts on the same step's acceleration.
//!
//! ## Reference
//!
//! Wahab (2008), section 3.5.1; Lamb, *Hydrodynamics* (1932), §373; Newman (1977), §4.13.

use super::hull::{Hull, Section};
use super::num::Real;
use std::f64::consts::PI;

/// Lamb's added-mass coefficients of a prolate spheroid.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LambCoefficients {
    /// Axial k1.
    pub k1: f64,
    /// Transverse k2 (= k3).
    pub k2: f64,
    /// Rotation about a transverse axis k'.
    pub k_prime: f64,
}

impl LambCoefficients {
    /// For a spheroid of semi-axes a ≥ b = c (any units); a sphere's limit when a = b.
    pub fn of_prolate_spheroid(a: f64, b: f64) -> Self {
        let ratio = (b / a).min(1.0);
        let e2 = 1.0 - ratio * ratio;
        if e2 < 1e-8 {
            // Sphere: k1 = k2 = 1/2, k' = 0.
            return Self {
                k1: 0.5,
                k2: 0.5,
                k_prime: 0.0,
            };
        }
        let e = e2.sqrt();
        let l = ((1.0 + e) / (1.0 - e)).ln();
        let alpha0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * l - e);
        let beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e2 * e) * l;
        let k1 = alpha0 / (2.0 - alpha0);
        let k2 = beta0 / (2.0 - beta0);
        let d = beta0 - alpha0;
        let k_prime = e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d));
        Self { k1, k2, k_prime }
    }
}

/// The 6x6 added-mass matrix, ν = (u, v, w, p, q, r), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AddedMass<T = f64> {
    /// The symmetric matrix M_A.
    pub m: [[T; 6]; 6],
}

crate::model::num::gather_fields!(AddedMass { m });

impl AddedMass {
    /// Lamb's exact added mass of a prolate spheroid with semi-axes `a` (along b x) and `b`,
    /// centred at O_b, in fluid of density `rho`.
    pub fn from_prolate_spheroid(a: f64, b: f64, rho: f64) -> Self {
        let k = LambCoefficients::of_prolate_spheroid(a, b);
        let v = 4.0 / 3.0 * PI * a * b * b;
        let i_f = rho * v * (a * a + b * b) / 5.0;
        let mut m = [[0.0; 6]; 6];
        m[0][0] = k.k1 * rho * v;
        m[1][1] = k.k2 * rho * v;
        m[2][2] = k.k2 * rho * v;
        m[4][4] = k.k_prime * i_f;
        m[5][5] = k.k_prime * i_f;
        Self { m }
    }

    /// Strip theory over the hull's sections (eq. 3.36-3.37) with m11 from Lamb's k1 of the
    /// equivalent spheroid; with `end_correction`, scaled as the module notes say.
    pub fn from_strip_theory(hull: &Hull, rho: f64, end_correction: bool) -> Self {
        let mut m = [[0.0; 6]; 6];
        for s in &hull.sections {
            let m22 = sway_strip(s, rho);
            let m33 = PI * rho * s.ry * s.ry * s.dx;
            let d = s.ry * s.ry - s.rz * s.rz;
            m[1][1] += m22;
            m[2][2] += m33;
            m[3][3] += PI * rho * d * d / 8.0 * s.dx;
            m[1][5] += m22 * s.x;
            m[2][4] -= m33 * s.x;
            m[5][5] += m22 * s.x * s.x;
            m[4][4] += m33 * s.x * s.x;
        }
        let (a, b) = equivalent_spheroid(hull);
        let lamb = LambCoefficients::of_prolate_spheroid(a, b);
        m[0][0] = lamb.k1 * rho * hull.volume_m3();
        if end_correction {
            let kt = lamb.k2;
            let kr = lamb.k_prime * (a * a + b * b) / (a * a);
            for (i, j) in [(1, 1), (2, 2), (1, 5), (2, 4)] {
                m[i][j] *= kt;
            }
            m[4][4] *= kr;
            m[5][5] *= kr;
        }
        m[5][1] = m[1][5];
        m[4][2] = m[2][4];
        Self { m }
    }
}

impl<T: Real> AddedMass<T> {
    /// The Kirchhoff terms −C_A(ν)·ν of eq. 3.33-3.34 (everything but −M_A·ν̇).
    #[inline(always)]
    pub fn kirchhoff(&self, v: [T; 3], w: [T; 3]) -> [T; 6] {
        let nu = [v[0], v[1], v[2], w[0], w[1], w[2]];
        let mut p = [T::zero(); 6];
        for (i, row) in self.m.iter().enumerate() {
            let mut acc = row[0] * nu[0];
            for k in 1..6 {
                acc += row[k] * nu[k];
            }
            p[i] = acc;
        }
        kirchhoff_of(v, w, [p[0], p[1], p[2]], [p[3], p[4], p[5]])
    }
}

/// Strip theory's nonzero entries of M_A (eq. 3.36-3.37 with m11): the diagonal and the
/// sway-yaw and heave-pitch couplings.
const STRIP: [(usize, usize); 10] = [
    (0, 0),
    (1, 1),
    (2, 2),
    (3, 3),
    (4, 4),
    (5, 5),
    (1, 5),
    (5, 1),
    (2, 4),
    (4, 2),
];

/// Whether every entry of `m` outside strip theory's pattern is zero.
pub fn has_strip_pattern(m: &[[f64; 6]; 6]) -> bool {
    (0..6).all(|i| (0..6).all(|j| STRIP.contains(&(i, j)) || m[i][j] == 0.0))
}

impl<T: Real> AddedMass<T> {
    /// [`AddedMass::kirchhoff`] for a matrix with strip theory's pattern
    /// ([`has_strip_pattern`]): the same products, those with a zero entry left out (the same
    /// value but for the sign of a zero).
    #[inline(always)]
    pub fn kirchhoff_strip(&self, v: [T; 3], w: [T; 3]) -> [T; 6] {
        let m = &self.m;
        let p1 = [
            m[0][0] * v[0],
            m[1][1] * v[1] + m[1][5] * w[2],
            m[2][2] * v[2] + m[2][4] * w[1],
        ];
        let p2 = [
            m[3][3] * w[0],
            m[4][2] * v[2] + m[4][4] * w[1],
            m[5][1] * v[1] + m[5][5] * w[2],
        ];
        kirchhoff_of(v, w, p1, p2)
    }

    /// The surge, sway and yaw rows of [`AddedMass::kirchhoff`] when heave, roll and pitch are
    /// held (w = p = q = 0): the same terms with the zero products left out.
    #[inline(always)]
    pub fn kirchhoff_planar(&self, u: T, v: T, r: T) -> [T; 3] {
        let m = &self.m;
        let p1x = m[0][0] * u + m[0][1] * v + m[0][5] * r;
        let p1y = m[1][0] * u + m[1][1] * v + m[1][5] * r;
        // −ω×p₁ with ω = (0, 0, r); −(ω×p₂ + v×p₁)_z, where ω×p₂ has no z part.
        [r * p1y, -r * p1x, -(u * p1y - v * p1x)]
    }
}

/// −(ω × p₁, ω × p₂ + v × p₁) for the fluid's momenta p = M_A·ν (eq. 3.33-3.34).
#[inline(always)]
fn kirchhoff_of<T: Real>(v: [T; 3], w: [T; 3], p1: [T; 3], p2: [T; 3]) -> [T; 6] {
    let f = super::rigid_body::cross(w, p1);
    let m1 = super::rigid_body::cross(w, p2);
    let m2 = super::rigid_body::cross(v, p1);
    [
        -f[0],
        -f[1],
        -f[2],
        -m1[0] - m2[0],
        -m1[1] - m2[1],
        -m1[2] - m2[2],
    ]
}

/// One slice's sway added mass, strip theory (eq. 3.36): the 2-D added mass ρπr_z² of an
/// elliptic section moving along b y, over the slice's thickness (kg).
pub fn sway_strip(s: &Section, rho: f64) -> f64 {
    PI * rho * s.rz * s.rz * s.dx
}

/// Semi-axes (a, b) of the prolate spheroid with the hull's length and volume.
pub fn equivalent_spheroid(hull: &Hull) -> (f64, f64) {
    let a = 0.5 * hull.length_m;
    let b = (3.0 * hull.volume_m3() / (4.0 * PI * a)).sqrt();
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::hull::Profile;
    use approx::assert_relative_eq;

    /// Lamb's coefficients against the published table of REFERENCES.md.
    #[test]
    fn lamb_table() {
        let table = [
            (1.5, 0.3037, 0.6221, 0.0951),
            (2.0, 0.2100, 0.7042, 0.2394),
            (3.0, 0.1220, 0.8039, 0.4657),
            (4.0, 0.0816, 0.8598, 0.6079),
            (5.0, 0.0591, 0.8943, 0.6999),
            (6.0, 0.0452, 0.9171, 0.7623),
            (8.0, 0.0293, 0.9447, 0.8394),
            (10.0, 0.0207, 0.9602, 0.8835),
        ];
        for (ld, k1, k2, kp) in table {
            let k = LambCoefficients::of_prolate_spheroid(ld, 1.0);
            assert!((k.k1 - k1).abs() < 6e-5, "k1 at {ld}: {}", k.k1);
            assert!((k.k2 - k2).abs() < 6e-5, "k2 at {ld}: {}", k.k2);
            assert!((k.k_prime - kp).abs() < 6e-5, "k' at {ld}: {}", k.k_prime);
        }
    }

    /// Strip theory on a spheroidal hull, with the end correction, gives Lamb's added mass.
    /// Tolerance 2e-4 relative: the midpoint rule on 800 slices integrates b(x)² = b²(1 − s²)
    /// with relative error ≈ h²/(4 a²) ≈ 4e-7 in V, and b(x)²x² ≈ 1e-6; the end cells, where
    /// b → 0 with infinite slope, dominate the rest. Without the correction the transverse term
    /// is ρV (k2 → 1), the classical slender-body limit.
    #[test]
    fn strip_theory_matches_lamb_for_spheroids() {
        for ld in [3.0, 5.0, 8.0] {
            let a = 0.2;
            let b = a / ld;
            let rho = 1000.0;
            let hull = Hull::new(2.0 * a, a, 2.0 * b, 2.0 * b, &Profile::Ellipsoid, 800);
            let strip = AddedMass::from_strip_theory(&hull, rho, true);
            let lamb = AddedMass::from_prolate_spheroid(a, b, rho);
            for i in 0..6 {
                for j in 0..6 {
                    let scale = lamb.m[i][i].max(lamb.m[j][j]).max(1e-30);
                    assert!(
                        (strip.m[i][j] - lamb.m[i][j]).abs() <= 2e-4 * scale,
                        "L/D {ld} m{}{}: {} vs {}",
                        i + 1,
                        j + 1,
                        strip.m[i][j],
                        lamb.m[i][j]
                    );
                }
            }
            let raw = AddedMass::from_strip_theory(&hull, rho, false);
            let v = 4.0 / 3.0 * PI * a * b * b;
            assert_relative_eq!(raw.m[1][1], rho * v, max_relative = 1e-5);
        }
    }

    /// A 2-D ellipse: the sway term uses the half-axis normal to the motion.
    #[test]
    fn ellipse_sections_use_normal_half_axis() {
        let hull = Hull::new(1.0, 0.5, 0.2, 0.1, &Profile::Ellipsoid, 400);
        let am = AddedMass::from_strip_theory(&hull, 1000.0, false);
        // Sway on a section of half-width ry = 0.1·f, half-height rz = 0.05·f: πρ rz².
        // Heave: πρ ry², four times larger.
        assert_relative_eq!(am.m[2][2] / am.m[1][1], 4.0, max_relative = 1e-12);
        assert!(am.m[3][3] > 0.0);
    }

    /// The Kirchhoff terms do no work: νᵀ·(−C_A ν) = 0 for any ν.
    #[test]
    fn kirchhoff_terms_are_conservative() {
        let hull = Hull::new(0.3, 0.12, 0.06, 0.08, &Profile::Ellipsoid, 200);
        let am = AddedMass::from_strip_theory(&hull, 998.0, true);
        let v = [0.3, -0.2, 0.1];
        let w = [0.5, -0.7, 1.3];
        let k = am.kirchhoff(v, w);
        let power =
            v[0] * k[0] + v[1] * k[1] + v[2] * k[2] + w[0] * k[3] + w[1] * k[4] + w[2] * k[5];
        assert!(power.abs() < 1e-15, "{power}");
    }

    /// The planar form is the general one's surge, sway and yaw rows.
    #[test]
    fn planar_kirchhoff_is_the_general_one() {
        let hull = Hull::new(0.3, 0.12, 0.05, 0.07, &Profile::Ellipsoid, 200);
        let mut am = AddedMass::from_strip_theory(&hull, 998.0, true);
        am.m[0][1] = 0.01; // asymmetric couplings too
        am.m[1][0] = 0.01;
        let g = am.kirchhoff([0.3, -0.1, 0.0], [0.0, 0.0, 0.7]);
        let p = am.kirchhoff_planar(0.3, -0.1, 0.7);
        for (a, b) in [g[0], g[1], g[5]].iter().zip(p) {
            assert_relative_eq!(*a, b, max_relative = 1e-14, epsilon = 1e-18);
        }
    }

    /// The Munk moment: surge and sway give N = −(m22 − m11)·u·v.
    #[test]
    fn munk_moment() {
        let hull = Hull::new(0.3, 0.15, 0.06, 0.06, &Profile::Ellipsoid, 200);
        let am = AddedMass::from_strip_theory(&hull, 998.0, true);
        let k = am.kirchhoff([0.4, 0.1, 0.0], [0.0; 3]);
        assert_relative_eq!(
            k[5],
            -(am.m[1][1] - am.m[0][0]) * 0.04,
            max_relative = 1e-12
        );
    }
}

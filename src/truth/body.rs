//! The tank's swimmer: a planar chain of four rigid links (the fore-body, the tail plate, the
//! compliant peduncle and the fin's rigid core), each with its own mass, its own strip-theory
//! added mass and its own fluid loads, written as a multibody system in generalised coordinates
//! q = (x, y, ψ, φ1, φ2, φ3): O_b's position, the heading, and the three joint angles (φ1 the
//! servo-driven tail plate, φ2 and φ3 viscoelastic).
//!
//! This is deliberately **not** caudal's model (`crate::model`): there the whole body is one
//! rigid body with lumped coefficients and the fin's motion is prescribed by a transmission;
//! here the tail's motion comes out of the chain's dynamics, the recoil of every link acts on
//! the body, the added mass is per link with its Kirchhoff (Munk) terms (under `kutta_fin`
//! the fin plate's on its accelerations only, [`Link::plate`]), and the cross-flow drag is
//! integrated strip by strip with each strip's own velocity. From `crate::model` it takes only
//! geometry (the hull's sections, the fin's planform), as a real prototype would be built from
//! the same drawings.
//!
//! ## Equations
//!
//! Each link k has a frame at its joint P_k with angle β_k = ψ + φ1 + … + φk. A point at link
//! coordinate ξ (forward positive) is P = P_k + ξ·e(β_k). The point's Jacobian column for a
//! rotational coordinate j ≤ k is J·(P − P_j), J the 90° rotation (P_0 = O_b for ψ); the
//! velocity-product acceleration is −Σ_m β̇_m² w_m over the chain's segment vectors w_m.
//!
//! Per link, in its frame at its centre of mass, with ν = (u, v, ω), ν_r = ν − (Rᵀ V_c, 0)
//! the velocity relative to a uniform current V_c, M_RB = diag(m, m, I) and the link's added
//! mass M_A: the force the link needs is M_RB ν̇ + C(M_RB ν, ν) + M_A ν̇_r + C(M_A ν_r, ν_r),
//! with C(p, ν) = (−ω p_y, ω p_x, u p_y − v p_x) (Kirchhoff's equations in the plane; Fossen
//! 2011, eq. 6.43 and 6.117; Newman 1977, section 4.13); in C(M_A ν_r, ν_r) the link's
//! `plate` share of M_A is left out (the fin plate's under `kutta_fin`). Summed through each
//! link's Jacobian Aₖ (ν = Aₖ q̇) this gives M(q) q̈ = Σ Aₖᵀ(fₖ − hₖ) + Q: the mass matrix
//! Σ AₖᵀMₖAₖ plus the servo's rotor inertia, solved by Cholesky each evaluation.

use crate::model::hull::Hull;
use nalgebra::{SMatrix, SVector};

/// Generalised coordinates: x, y, ψ, φ1, φ2, φ3.
pub const NQ: usize = 6;

/// A strip of a link: its link coordinate, length and section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Strip {
    /// Link coordinate ξ of the strip's centre (m, forward positive, from the link's joint).
    pub xi: f64,
    /// Strip length (m).
    pub ds: f64,
    /// Section half-width (m, along the link's lateral axis).
    pub ry: f64,
    /// Section half-height (m).
    pub rz: f64,
    /// Distance from the nose along the undeformed body (m), for the local Reynolds number.
    pub from_nose: f64,
}

impl Strip {
    /// Wetted perimeter of the elliptic section (Ramanujan's first approximation).
    pub fn perimeter(&self) -> f64 {
        let (a, b) = (self.ry, self.rz);
        std::f64::consts::PI * (3.0 * (a + b) - ((3.0 * a + b) * (a + 3.0 * b)).sqrt())
    }
}

/// Whether a link's strips are the fore-body's or the tail's.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StripKind {
    /// The rigid fore-body.
    ForeBody,
    /// A tail link.
    Tail,
}

/// One rigid link of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Link coordinate of the next joint (m): for the fore-body the tail plate's pivot, for a
    /// tail link minus its length.
    pub next_joint_xi: f64,
    /// Mass (kg), centre of mass ξ_g (m) and inertia about it (kg m²).
    pub mass: f64,
    /// Centre of mass ξ_g (m).
    pub xi_g: f64,
    /// Inertia about the centre of mass (kg m²).
    pub inertia: f64,
    /// Added mass about the centre of mass in the link frame: m11, m22, m26, m66.
    pub added: [f64; 4],
    /// The share of `added` (m11 = 0, m22, m26, m66 about ξ_g) that acts on the link's
    /// accelerations only, left out of Kirchhoff's velocity-product terms: on the fin's core
    /// the fin plate's as [`chain`] builds it, which `truth::tank` zeros unless
    /// `TankEffects::kutta_fin`; zero on the other links. The fin's steady loads are its
    /// circulatory lift at the hydrodynamic centre (`Loads::generalised`), and
    /// with the Kutta condition a plate in steady translation has no non-circulatory couple
    /// besides it (Theodorsen 1935, NACA 496; Bisplinghoff, Ashley & Halfman 1955, §5-6), so
    /// its Munk couple −(m22 − m11)·u·v counts the lift's moment twice.
    pub plate: [f64; 4],
    /// Strips for the distributed loads.
    pub strips: Vec<Strip>,
    /// What the strips are (fore-body or tail).
    pub kind: StripKind,
}

/// The chain's geometry and inertia.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Links: fore-body, tail plate, peduncle, fin core.
    pub links: [Link; 4],
    /// Servo rotor inertia reflected to the tail plate joint (kg m²).
    pub rotor_inertia: f64,
}

/// Positions, velocities and velocity-product accelerations of the chain at one (q, q̇).
pub struct Pose {
    /// Joint positions P_0 = O_b … P_3 (m).
    pub joint: [[f64; 2]; 4],
    /// Link angles β_k (rad) and their cos, sin.
    pub beta: [f64; 4],
    /// (cos β_k, sin β_k).
    pub e: [[f64; 2]; 4],
    /// Link angular rates β̇_k (rad/s).
    pub beta_dot: [f64; 4],
    qd: [f64; NQ],
}

fn rot90(v: [f64; 2]) -> [f64; 2] {
    [-v[1], v[0]]
}

impl Pose {
    /// The chain's pose at `q`, `qd`.
    pub fn new(chain: &Chain, q: &[f64; NQ], qd: &[f64; NQ]) -> Self {
        let mut joint = [[q[0], q[1]]; 4];
        let mut beta = [q[2]; 4];
        let mut beta_dot = [qd[2]; 4];
        for k in 1..4 {
            beta[k] = beta[k - 1] + q[2 + k];
            beta_dot[k] = beta_dot[k - 1] + qd[2 + k];
        }
        let e = beta.map(|b| [b.cos(), b.sin()]);
        for k in 1..4 {
            let d = chain.links[k - 1].next_joint_xi;
            joint[k] = [
                joint[k - 1][0] + d * e[k - 1][0],
                joint[k - 1][1] + d * e[k - 1][1],
            ];
        }
        Self {
            joint,
            beta,
            e,
            beta_dot,
            qd: *qd,
        }
    }

    /// Position of link coordinate `xi` on link `k`.
    pub fn point(&self, k: usize, xi: f64) -> [f64; 2] {
        [
            self.joint[k][0] + xi * self.e[k][0],
            self.joint[k][1] + xi * self.e[k][1],
        ]
    }

    /// The point's Jacobian: columns ∂P/∂q_c (zero for joints beyond link k).
    pub fn jacobian(&self, k: usize, p: [f64; 2]) -> [[f64; 2]; NQ] {
        let mut c = [[0.0; 2]; NQ];
        c[0] = [1.0, 0.0];
        c[1] = [0.0, 1.0];
        for j in 0..=k {
            c[2 + j] = rot90([p[0] - self.joint[j][0], p[1] - self.joint[j][1]]);
        }
        c
    }

    /// The point's velocity (m/s).
    pub fn velocity(&self, jac: &[[f64; 2]; NQ]) -> [f64; 2] {
        let mut v = [0.0; 2];
        for (c, qd) in jac.iter().zip(self.qd) {
            v[0] += c[0] * qd;
            v[1] += c[1] * qd;
        }
        v
    }

    /// The point's acceleration at q̈ = 0: −Σ β̇_m² w_m over the chain's segments (m/s²).
    pub fn bias_acceleration(&self, k: usize, p: [f64; 2]) -> [f64; 2] {
        let mut a = [0.0; 2];
        for m in 0..=k {
            let end = if m == k { p } else { self.joint[m + 1] };
            let w2 = self.beta_dot[m] * self.beta_dot[m];
            a[0] -= w2 * (end[0] - self.joint[m][0]);
            a[1] -= w2 * (end[1] - self.joint[m][1]);
        }
        a
    }

    /// Inertial vector `v` in link k's frame.
    pub fn to_link(&self, k: usize, v: [f64; 2]) -> [f64; 2] {
        let [c, s] = self.e[k];
        [c * v[0] + s * v[1], -s * v[0] + c * v[1]]
    }

    /// Link k's frame vector `v` in the inertial frame.
    pub fn out_of_link(&self, k: usize, v: [f64; 2]) -> [f64; 2] {
        let [c, s] = self.e[k];
        [c * v[0] - s * v[1], s * v[0] + c * v[1]]
    }
}

/// Adds the generalised force of an inertial force `f` applied at a point with Jacobian `jac`.
pub fn add_point_force(q: &mut [f64; NQ], jac: &[[f64; 2]; NQ], f: [f64; 2]) {
    for (qc, c) in q.iter_mut().zip(jac) {
        *qc += c[0] * f[0] + c[1] * f[1];
    }
}

fn kirchhoff(p: [f64; 3], nu: [f64; 3]) -> [f64; 3] {
    [-nu[2] * p[1], nu[2] * p[0], nu[0] * p[1] - nu[1] * p[0]]
}

fn mul3(m: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2])
}

impl Link {
    fn rigid(&self) -> [[f64; 3]; 3] {
        [
            [self.mass, 0.0, 0.0],
            [0.0, self.mass, 0.0],
            [0.0, 0.0, self.inertia],
        ]
    }
    fn added_matrix(&self) -> [[f64; 3]; 3] {
        let [m11, m22, m26, m66] = self.added;
        [[m11, 0.0, 0.0], [0.0, m22, m26], [0.0, m26, m66]]
    }
    /// The added mass in Kirchhoff's velocity-product terms: all of it but the fin plate's.
    fn kirchhoff_matrix(&self) -> [[f64; 3]; 3] {
        let mut m = self.added_matrix();
        let [_, p22, p26, p66] = self.plate;
        m[1][1] -= p22;
        m[1][2] -= p26;
        m[2][1] -= p26;
        m[2][2] -= p66;
        m
    }
}

impl Chain {
    /// q̈ for the generalised forces `q_ext` (joint torques and every fluid load but the
    /// added mass), in a uniform current `current` (m/s, inertial). None if the mass matrix
    /// is not positive definite (it always is for positive masses).
    pub fn accelerations(
        &self,
        pose: &Pose,
        q_ext: &[f64; NQ],
        current: [f64; 2],
    ) -> Option<[f64; NQ]> {
        let mut m = SMatrix::<f64, NQ, NQ>::zeros();
        let mut rhs = SVector::<f64, NQ>::from_row_slice(q_ext);
        for (k, link) in self.links.iter().enumerate() {
            let g = pose.point(k, link.xi_g);
            let jac = pose.jacobian(k, g);
            // A_k: rows u, v (link frame) and ω.
            let mut a = [[0.0; NQ]; 3];
            for c in 0..NQ {
                let l = pose.to_link(k, jac[c]);
                a[0][c] = l[0];
                a[1][c] = l[1];
            }
            a[2][2..=2 + k].fill(1.0);
            let vel = pose.to_link(k, pose.velocity(&jac));
            let w = pose.beta_dot[k];
            let nu = [vel[0], vel[1], w];
            let ab = pose.to_link(k, pose.bias_acceleration(k, g));
            let b = [ab[0] + w * vel[1], ab[1] - w * vel[0], 0.0];
            let c_link = pose.to_link(k, current);
            let nu_r = [nu[0] - c_link[0], nu[1] - c_link[1], w];
            let (mrb, ma) = (link.rigid(), link.added_matrix());
            let mut mt = mrb;
            for i in 0..3 {
                for j in 0..3 {
                    mt[i][j] += ma[i][j];
                }
            }
            // h = M_tot b + C(M_RB ν, ν) + M_A (d/dt of the current in the link frame)
            //     + C(M_A ν_r, ν_r)
            let mb = mul3(&mt, b);
            let crb = kirchhoff(mul3(&mrb, nu), nu);
            let dc = mul3(&ma, [-w * c_link[1], w * c_link[0], 0.0]);
            let ca = kirchhoff(mul3(&link.kirchhoff_matrix(), nu_r), nu_r);
            let h = [0, 1, 2].map(|i| mb[i] + crb[i] + dc[i] + ca[i]);
            for r in 0..NQ {
                let ar = [a[0][r], a[1][r], a[2][r]];
                rhs[r] -= ar[0] * h[0] + ar[1] * h[1] + ar[2] * h[2];
                for c in 0..NQ {
                    let ac = mul3(&mt, [a[0][c], a[1][c], a[2][c]]);
                    m[(r, c)] += ar[0] * ac[0] + ar[1] * ac[1] + ar[2] * ac[2];
                }
            }
        }
        m[(3, 3)] += self.rotor_inertia;
        let sol = m.cholesky()?.solve(&rhs);
        let mut out = [0.0; NQ];
        out.copy_from_slice(sol.as_slice());
        Some(out)
    }
}

/// Splits of the tail (pivot to tail end) into the tail plate, the peduncle and the fin core.
pub const TAIL_SPLIT: [f64; 3] = [0.30, 0.25, 0.45];

/// Strips per link for the distributed loads: fore-body, then each tail link.
const STRIPS: [usize; 4] = [24, 6, 6, 8];

/// Builds the chain of a body `hull` whose tail plate pivots at body x `pivot_x`, of total
/// mass `mass_kg` with `points` (body x, kg) on the fore-body and the rest spread by volume,
/// fluid density `rho`, a fin `(fin_x, fin_mass, fin_added)` (its centre's body x, its mass
/// and its plate's added mass, kg) and the servo rotor's reflected inertia.
pub fn chain(
    hull: &Hull,
    pivot_x: f64,
    mass_kg: f64,
    points: &[(f64, f64)],
    rho: f64,
    fin: (f64, f64, f64),
    rotor_inertia: f64,
) -> Chain {
    let (fin_x, fin_mass, fin_added) = fin;
    let tail_end = hull.nose_x_m - hull.length_m;
    let tail_len = pivot_x - tail_end;
    let point_mass: f64 = points.iter().map(|p| p.1).sum();
    let body_mass = (mass_kg - point_mass - fin_mass).max(0.0);
    let density = body_mass / hull.volume_m3();
    // Link k spans body x in (lo, hi]; its joint is at hi (the fore-body's frame is O_b, x = 0).
    let mut bounds = [(pivot_x, hull.nose_x_m), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)];
    let mut hi = pivot_x;
    for k in 1..4 {
        let lo = hi - TAIL_SPLIT[k - 1] * tail_len;
        bounds[k] = (if k == 3 { tail_end } else { lo }, hi);
        hi = lo;
    }
    let section = |x: f64| {
        // The hull's slice nearest x (the hull has hundreds).
        let s = hull
            .sections
            .iter()
            .min_by(|a, b| (a.x - x).abs().total_cmp(&(b.x - x).abs()))
            .expect("a hull has sections");
        (s.ry, s.rz)
    };
    let links = std::array::from_fn(|k| {
        let (lo, hi) = bounds[k];
        let origin = if k == 0 { 0.0 } else { hi };
        let n = STRIPS[k];
        let ds = (hi - lo) / n as f64;
        let strips: Vec<Strip> = (0..n)
            .map(|i| {
                let x = hi - (i as f64 + 0.5) * ds;
                let (ry, rz) = section(x);
                Strip {
                    xi: x - origin,
                    ds,
                    ry,
                    rz,
                    from_nose: hull.nose_x_m - x,
                }
            })
            .collect();
        let mut m = 0.0;
        let mut mx = 0.0;
        let mut mxx = 0.0;
        for s in hull.sections.iter().filter(|s| s.x > lo && s.x <= hi) {
            let dm = density * s.area_m2() * s.dx;
            let xi = s.x - origin;
            m += dm;
            mx += dm * xi;
            mxx += dm * (xi * xi + (s.ry * s.ry) / 4.0);
        }
        let mut add = |dm: f64, xi: f64| {
            m += dm;
            mx += dm * xi;
            mxx += dm * xi * xi;
        };
        if k == 0 {
            for &(x, pm) in points {
                add(pm, x);
            }
        }
        if k == 3 {
            add(fin_mass, fin_x - origin);
        }
        let xi_g = mx / m;
        let inertia = mxx - m * xi_g * xi_g;
        // Strip-theory added mass about ξ_g: lateral ρπ rz² per length (an ellipse moving
        // across its vertical axis; Newman 1977, table 4.2), the fin's plate on the last link.
        let (mut m22, mut m26, mut m66) = (0.0, 0.0, 0.0);
        let mut lateral = |ma: f64, xi: f64| {
            m22 += ma;
            m26 += ma * (xi - xi_g);
            m66 += ma * (xi - xi_g) * (xi - xi_g);
        };
        for s in &strips {
            lateral(rho * std::f64::consts::PI * s.rz * s.rz * s.ds, s.xi);
        }
        let mut plate = [0.0; 4];
        if k == 3 {
            let d = fin_x - origin - xi_g;
            plate = [0.0, fin_added, fin_added * d, fin_added * d * d];
            lateral(fin_added, fin_x - origin);
        }
        // Axial added mass of the fore-body: Lamb's k1 for a spheroid of its fineness.
        let m11 = if k == 0 {
            let e2 = 1.0 - (2.0 * hull.max_rz_m.max(hull.max_ry_m) / hull.length_m).powi(2);
            let e = e2.max(1e-6).sqrt();
            let a0 = 2.0 * (1.0 - e2) / (e2 * e) * (0.5 * ((1.0 + e) / (1.0 - e)).ln() - e);
            let k1 = a0 / (2.0 - a0);
            k1 * rho * hull.volume_m3()
        } else {
            0.0
        };
        Link {
            next_joint_xi: if k == 0 { pivot_x } else { lo - hi },
            mass: m,
            xi_g,
            inertia,
            added: [m11, m22, m26, m66],
            plate,
            strips,
            kind: if k == 0 {
                StripKind::ForeBody
            } else {
                StripKind::Tail
            },
        }
    });
    Chain {
        links,
        rotor_inertia,
    }
}

//! Reference frames: ZYX Euler angles, the rotation between the inertial and body frames
//! (thesis eq. 3.6) and the Euler-rate transform (thesis eq. 3.10-3.11).
//!
//! Σi is fixed to the tank with i z along gravity (down); Σb has b x forward, b y lateral and
//! b z ventral. The attitude is `φ, θ, ψ` (roll, pitch, heading), applied in the order ψ about
//! i z, then θ about the new y, then φ about the new x.
//!
//! ## Pitch near ±90°
//!
//! The Euler-rate transform (3.11) is singular at θ = ±90°. The swimmer's pitch is kept as an
//! Euler angle, as in the thesis, and [`euler_rates`] returns `None` once |θ| exceeds
//! [`PITCH_LIMIT_RAD`] (85°): the simulator flags the run as having left the model's domain
//! (the drag and fin models assume a swimmer near level) instead of integrating through gimbal
//! lock. Planar runs hold θ = 0 and never meet the limit.
//!
//! ## Reference
//!
//! Wahab (2008), section 3.2.1, eqs. 3.4-3.11.

/// The largest |pitch| the Euler-angle state accepts (rad): 85°.
pub const PITCH_LIMIT_RAD: f64 = 85.0 * std::f64::consts::PI / 180.0;

use super::num::Real;

/// A 3x3 matrix as rows.
pub type Mat3<T = f64> = [[T; 3]; 3];

/// The rotation `ᵇR_i` of eq. 3.6 that maps inertial components to body components
/// (`ᵇv = ᵇR_i · ⁱṙ`, eq. 3.4). The thesis names it `ⁱR_b`; its rows are those printed in 3.6.
#[inline(always)]
pub fn body_from_inertial<T: Real>(phi: T, theta: T, psi: T) -> Mat3<T> {
    body_from_inertial_sc(&Attitude::of(phi, theta, psi))
}

/// The sines and cosines of an attitude, computed once for the rotation and the Euler rates.
#[derive(Debug, Clone, Copy)]
pub struct Attitude<T> {
    /// sin φ, cos φ.
    pub phi: (T, T),
    /// sin θ, cos θ.
    pub theta: (T, T),
    /// sin ψ, cos ψ.
    pub psi: (T, T),
}

impl<T: Real> Attitude<T> {
    /// Of roll `phi`, pitch `theta` and heading `psi`.
    #[inline(always)]
    pub fn of(phi: T, theta: T, psi: T) -> Self {
        Self {
            phi: phi.sin_cos(),
            theta: theta.sin_cos(),
            psi: psi.sin_cos(),
        }
    }
}

/// [`body_from_inertial`] from the attitude's sines and cosines.
#[inline(always)]
pub fn body_from_inertial_sc<T: Real>(a: &Attitude<T>) -> Mat3<T> {
    let ((sf, cf), (st, ct), (sp, cp)) = (a.phi, a.theta, a.psi);
    [
        [cp * ct, sp * ct, -st],
        [-sp * cf + cp * st * sf, cp * cf + sp * st * sf, sf * ct],
        [sp * sf + cp * st * cf, -cp * sf + sp * st * cf, cf * ct],
    ]
}

/// `R · x`.
#[inline(always)]
pub fn mul<T: Real>(r: &Mat3<T>, x: [T; 3]) -> [T; 3] {
    [
        r[0][0] * x[0] + r[0][1] * x[1] + r[0][2] * x[2],
        r[1][0] * x[0] + r[1][1] * x[1] + r[1][2] * x[2],
        r[2][0] * x[0] + r[2][1] * x[1] + r[2][2] * x[2],
    ]
}

/// `Rᵀ · x` (eq. 3.7: the inverse of an orthonormal matrix is its transpose).
#[inline(always)]
pub fn mul_transpose<T: Real>(r: &Mat3<T>, x: [T; 3]) -> [T; 3] {
    [
        r[0][0] * x[0] + r[1][0] * x[1] + r[2][0] * x[2],
        r[0][1] * x[0] + r[1][1] * x[1] + r[2][1] * x[2],
        r[0][2] * x[0] + r[1][2] * x[1] + r[2][2] * x[2],
    ]
}

/// The matrix `ᵇL` of eq. 3.11 with `ω = L · φ̇` (eq. 3.10).
pub fn euler_rate_matrix(phi: f64, theta: f64) -> Mat3 {
    let (sf, cf) = phi.sin_cos();
    let (st, ct) = theta.sin_cos();
    [[1.0, 0.0, -st], [0.0, cf, ct * sf], [0.0, -sf, ct * cf]]
}

/// The Euler rates `(φ̇, θ̇, ψ̇)` from the body rates `(p, q, r)`: the inverse of eq. 3.10.
/// `None` when |θ| > [`PITCH_LIMIT_RAD`] (see the module notes).
#[inline]
pub fn euler_rates(phi: f64, theta: f64, pqr: [f64; 3]) -> Option<[f64; 3]> {
    let (rates, locked) = euler_rates_masked(phi, theta, pqr);
    if locked { None } else { Some(rates) }
}

/// [`euler_rates`] per lane: the rates, and where |θ| > [`PITCH_LIMIT_RAD`] (those lanes'
/// rates are meaningless).
#[inline(always)]
pub fn euler_rates_masked<T: Real>(phi: T, theta: T, pqr: [T; 3]) -> ([T; 3], T::Mask) {
    euler_rates_sc(theta, phi.sin_cos(), theta.sin_cos(), pqr)
}

/// [`euler_rates_masked`] from the sines and cosines of φ and θ (and θ for the limit).
#[inline(always)]
pub fn euler_rates_sc<T: Real>(
    theta: T,
    (sf, cf): (T, T),
    (st, ct): (T, T),
    pqr: [T; 3],
) -> ([T; 3], T::Mask) {
    let locked = theta.abs().gt(T::c(PITCH_LIMIT_RAD));
    let [p, q, r] = pqr;
    let a = q * sf + r * cf;
    let inv_ct = T::c(1.0) / ct;
    ([p + a * st * inv_ct, q * cf - r * sf, a * inv_ct], locked)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn matmul(a: &Mat3, b: &Mat3) -> Mat3 {
        let mut c = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                for k in 0..3 {
                    c[i][j] += a[i][k] * b[k][j];
                }
            }
        }
        c
    }

    fn transpose(a: &Mat3) -> Mat3 {
        let mut t = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                t[i][j] = a[j][i];
            }
        }
        t
    }

    fn det(a: &Mat3) -> f64 {
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    }

    /// Elementary rotations, composed independently of eq. 3.6.
    fn rx(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        [[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]]
    }
    fn ry(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]
    }
    fn rz(a: f64) -> Mat3 {
        let (s, c) = a.sin_cos();
        [[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]
    }

    #[test]
    fn rotation_is_orthonormal_and_proper() {
        for &(f, t, p) in &[(0.3, -0.7, 2.1), (-1.2, 0.4, -0.3), (2.9, 1.4, 5.0)] {
            let r = body_from_inertial(f, t, p);
            let i = matmul(&r, &transpose(&r));
            for (a, row) in i.iter().enumerate() {
                for (b, &v) in row.iter().enumerate() {
                    assert_relative_eq!(v, if a == b { 1.0 } else { 0.0 }, epsilon = 1e-14);
                }
            }
            assert_relative_eq!(det(&r), 1.0, epsilon = 1e-14);
        }
    }

    #[test]
    fn rotation_is_zyx_composition() {
        let (f, t, p) = (0.3, -0.7, 2.1);
        let expected = matmul(&rx(f), &matmul(&ry(t), &rz(p)));
        let r = body_from_inertial(f, t, p);
        for i in 0..3 {
            for j in 0..3 {
                assert_relative_eq!(r[i][j], expected[i][j], epsilon = 1e-14);
            }
        }
    }

    #[test]
    fn heading_rotates_forward_axis() {
        // A body heading ψ = 90° swims along +i y: its b x axis is i y.
        let r = body_from_inertial(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        let bx_in_inertial = mul_transpose(&r, [1.0, 0.0, 0.0]);
        assert_relative_eq!(bx_in_inertial[1], 1.0, epsilon = 1e-15);
        assert_relative_eq!(bx_in_inertial[0], 0.0, epsilon = 1e-15);
    }

    #[test]
    fn euler_rates_invert_eq_3_10() {
        let (f, t) = (0.4, -0.9);
        let l = euler_rate_matrix(f, t);
        let pqr = [0.3, -1.1, 0.7];
        let rates = euler_rates(f, t, pqr).unwrap();
        let back = mul(&l, rates);
        for k in 0..3 {
            assert_relative_eq!(back[k], pqr[k], epsilon = 1e-14);
        }
    }

    /// The body rates are the angular velocity: dR/dt = -[ω]× R, checked by differencing R.
    #[test]
    fn euler_rates_match_rotation_derivative() {
        let (f, t, p) = (0.2, 0.5, -1.0);
        let pqr = [0.4, -0.3, 0.8];
        let d = euler_rates(f, t, pqr).unwrap();
        let h = 1e-6;
        let rp = body_from_inertial(f + h * d[0], t + h * d[1], p + h * d[2]);
        let rm = body_from_inertial(f - h * d[0], t - h * d[1], p - h * d[2]);
        let r = body_from_inertial(f, t, p);
        let [wp, wq, wr] = pqr;
        let skew = [[0.0, -wr, wq], [wr, 0.0, -wp], [-wq, wp, 0.0]];
        let sr = matmul(&skew, &r);
        for i in 0..3 {
            for j in 0..3 {
                let dr = (rp[i][j] - rm[i][j]) / (2.0 * h);
                assert_relative_eq!(dr, -sr[i][j], epsilon = 1e-8);
            }
        }
    }

    #[test]
    fn gimbal_lock_is_refused() {
        assert!(euler_rates(0.0, 1.5, [0.0, 0.0, 1.0]).is_none());
        assert!(euler_rates(0.0, -1.5, [0.0, 0.0, 1.0]).is_none());
        assert!(euler_rates(0.0, 1.4, [0.0, 0.0, 1.0]).is_some());
    }
}

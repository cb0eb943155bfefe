//! `skin_friction`: the friction drag of the wetted surface, which the thesis omits (eq. 3.38:
//! "much smaller than either the form or induced drag"), as a flat plate of the body's length:
//!
//! ```text
//! X = −½ρ·S_wet·(1 + k)·C_f(Re)·u·|u|·scale,   Re = |u|·l/ν
//! C_f = 1.328/√Re                      (laminar, Blasius)             Re < Re_tr
//! C_f = 0.074·Re^(−1/5) − A/Re          (turbulent with a laminar start, Prandtl)  Re ≥ Re_tr
//! A = Re_tr·(0.074·Re_tr^(−1/5) − 1.328·Re_tr^(−1/2))   (C_f continuous at Re_tr; 1742 for 5e5)
//! k = 1.5·(d/l)^1.5 + 7·(d/l)³         (Hoerner's form factor of a streamlined body)
//! ```
//!
//! Schlichting & Gersten (2017), *Boundary-Layer Theory*, eqs. 2.11 and 18.99 (Prandtl's
//! 0.074·Re^(−1/5) − 1700/Re for Re_tr = 5·10⁵); Hoerner (1965), *Fluid-Dynamic Drag*, ch. 6,
//! eq. 6-27. At McMasterCarp's Re of 2-5·10⁴ the flow is laminar and C_f is 0.006-0.009.

use crate::model::num::Real;

/// The lowered term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkinFriction<T = f64> {
    /// ½ρ·S_wet·(1 + k)·scale (kg/m).
    pub k: T,
    /// l/ν (s/m).
    pub l_over_nu: T,
    /// The transition Reynolds number.
    pub transition_re: T,
    /// Prandtl's A for that transition.
    pub a: T,
}

crate::model::num::gather_fields!(SkinFriction {
    k,
    l_over_nu,
    transition_re,
    a
});

/// The friction coefficient of a flat plate at Reynolds number `re` with transition at `re_tr`.
pub fn friction_coefficient(re: f64, re_tr: f64) -> f64 {
    if re < re_tr {
        1.328 / re.sqrt()
    } else {
        0.074 * re.powf(-0.2) - prandtl_a(re_tr) / re
    }
}

/// Prandtl's laminar-start correction A that makes C_f continuous at `re_tr`.
pub fn prandtl_a(re_tr: f64) -> f64 {
    re_tr * (0.074 * re_tr.powf(-0.2) - 1.328 / re_tr.sqrt())
}

/// Hoerner's form factor 1 + k for a body of diameter (mean of width and height) `d` and length
/// `l`.
pub fn form_factor(d: f64, l: f64) -> f64 {
    let f = d / l;
    1.0 + 1.5 * f.powf(1.5) + 7.0 * f.powi(3)
}

impl SkinFriction {
    /// From density, wetted area, length, kinematic viscosity, body diameter, the scale and
    /// the transition Reynolds number.
    pub fn new(rho: f64, wetted_m2: f64, l: f64, nu: f64, d: f64, scale: f64, re_tr: f64) -> Self {
        Self {
            k: 0.5 * rho * wetted_m2 * form_factor(d, l) * scale,
            l_over_nu: l / nu,
            transition_re: re_tr,
            a: prandtl_a(re_tr),
        }
    }
}

impl<T: Real> SkinFriction<T> {
    /// The axial force X (N) at surge speed `u`.
    #[inline(always)]
    pub fn load(&self, u: T) -> T {
        let au = u.abs();
        let re = au * self.l_over_nu;
        // u·|u|·C_f without dividing by a vanishing Re: the laminar law as u·√|u|·1.328/√(l/ν).
        // Both laws are evaluated and the lane's selected (the turbulent one is meaningless
        // below the transition, down to Re = 0).
        let laminar = T::c(1.328) * u * au.sqrt() / self.l_over_nu.sqrt();
        let turbulent = u * au * (re.powf(-0.2) * 0.074 - self.a / re);
        -self.k * T::select(re.lt(self.transition_re), laminar, turbulent)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Published values: Blasius 1.328/√Re at 10⁵ is 0.0042; Prandtl's mixed law at 10⁶ with
    /// transition at 5·10⁵ is 0.074/10^(6/5) − 1700/10⁶ = 0.00297 (Schlichting's 1700 against
    /// the continuous 1742 here); Prandtl's A for 5·10⁵ is Schlichting's 1700 to 2.5 %.
    #[test]
    fn flat_plate_laws() {
        assert_relative_eq!(
            friction_coefficient(1e5, 5e5),
            0.0041995,
            max_relative = 1e-4
        );
        assert_relative_eq!(
            friction_coefficient(1e6, 5e5),
            0.002956,
            max_relative = 0.02
        );
        assert_relative_eq!(prandtl_a(5e5), 1700.0, max_relative = 0.025);
        let below = friction_coefficient(5e5 * (1.0 - 1e-9), 5e5);
        let above = friction_coefficient(5e5, 5e5);
        assert_relative_eq!(below, above, max_relative = 1e-6);
    }

    /// The force is the law times ½ρS(1+k)u², opposes u, and is odd in u.
    #[test]
    fn force_is_the_law_times_dynamic_pressure() {
        let s = SkinFriction::new(1000.0, 0.05, 0.3, 1e-6, 0.05, 1.0, 5e5);
        for u in [0.01, 0.1, 0.5, 3.0] {
            let re = u * 0.3 / 1e-6;
            let want = -0.5
                * 1000.0
                * 0.05
                * form_factor(0.05, 0.3)
                * friction_coefficient(re, 5e5)
                * u
                * u;
            assert_relative_eq!(s.load(u), want, max_relative = 1e-12);
            assert_relative_eq!(s.load(-u), -want, max_relative = 1e-12);
        }
        assert_eq!(s.load(0.0), 0.0);
        // Hoerner's form factor of a 6:1 body: 1 + 1.5/6^1.5 + 7/216 = 1.134.
        assert_relative_eq!(form_factor(1.0, 6.0), 1.1345, max_relative = 1e-3);
    }
}

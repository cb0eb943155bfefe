//! `wave_drag`: the resistance of the waves a body makes swimming near the free surface (the
//! thesis leaves it out, section 3.5.3: "it may be introduced via (3.38)"). A body at depth h
//! makes waves of length λ = 2πU²/g whose amplitude decays as exp(−2πh/λ) = exp(−gh/U²) with
//! depth, so their energy, and the drag, as its square:
//!
//! ```text
//! X = −½ρ·A·C_w·u·|u|·exp(−2gh/u²)
//! ```
//!
//! with A the body's frontal area and C_w the wave drag coefficient at the surface (about 0.1-0.5
//! at body-length Froude numbers 0.3-0.5: Hoerner 1965, ch. 11, fig. 22). The exponential is
//! Havelock's (1932, Proc. R. Soc. A 138) far-field decay for a submerged source; Newman
//! (1977), *Marine Hydrodynamics*, §6.19.

use crate::model::num::Real;

/// The lowered term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaveDrag<T = f64> {
    /// ½ρ·A·C_w (kg/m).
    pub k: T,
    /// 2·g·h (m²/s²).
    pub two_g_h: T,
}

crate::model::num::gather_fields!(WaveDrag { k, two_g_h });

impl<T: Real> WaveDrag<T> {
    /// The axial force X (N) at surge speed `u`.
    #[inline(always)]
    pub fn load(&self, u: T) -> T {
        let u2 = u * u;
        let x = -self.k * u * u.abs() * (-self.two_g_h / u2).exp();
        T::select(u2.lt(T::c(1e-12)), T::zero(), x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// The closed form, its decay with depth (e-fold per u²/(2g) of depth), and zero at rest.
    #[test]
    fn decays_with_depth() {
        let g = 9.81;
        let at = |h: f64| WaveDrag {
            k: 0.5 * 1000.0 * 0.002 * 0.3,
            two_g_h: 2.0 * g * h,
        };
        let u: f64 = 0.4;
        assert_relative_eq!(
            at(0.01).load(u),
            -0.3 * u * u * (-2.0 * g * 0.01 / (u * u)).exp(),
            max_relative = 1e-12
        );
        let e = u * u / (2.0 * g);
        assert_relative_eq!(
            at(0.02 + e).load(u) / at(0.02).load(u),
            (-1.0f64).exp(),
            max_relative = 1e-12
        );
        assert_eq!(at(0.05).load(0.0), 0.0);
        assert!(at(0.05).load(-u) > 0.0);
    }
}

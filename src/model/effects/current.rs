//! `ambient_current`: a uniform, steady current (V_x, V_y) in the tank's frame. The fluid's
//! loads depend on the body's velocity relative to the water, ν_r = ν − (ᵇR_i·V, 0), and the
//! added mass responds to the relative acceleration, ν̇_r = ν̇ + (ω × ᵇR_i·V, 0) (the current
//! is constant in the tank, so seen from the turning body it turns the other way). The
//! equations of motion (Fossen 2011, *Handbook of Marine Craft Hydrodynamics and Motion
//! Control*, §10.3, eq. 10.37) are then
//!
//! ```text
//! (M_RB + M_A)·ν̇ = τ(ν_r) − C_RB(ν)·ν − C_A(ν_r)·ν_r − M_A·(ω × ᵇR_i·V, 0)
//! ```
//!
//! with every hydrodynamic term (drag, fins, Kirchhoff, the other effects) at ν_r and the
//! rigid body's own Coriolis terms, gravity and buoyancy at ν. A tether keeps the ground
//! velocity. Its test is Galilean invariance: in the current, a swimmer that starts at rest
//! relative to the water follows the still-water trajectory carried along by V·t.

use crate::model::num::Real;

use crate::model::frames::{Mat3, mul};

/// The lowered term.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Current<T = f64> {
    /// The current along the tank's x and y (m/s).
    pub v: [T; 3],
}

crate::model::num::gather_fields!(Current { v });

impl<T: Real> Current<T> {
    /// The current in the body frame, ᵇR_i·V.
    #[inline(always)]
    pub fn in_body(&self, rot: &Mat3<T>) -> [T; 3] {
        mul(rot, self.v)
    }

    /// ω × ᵇR_i·V, the relative acceleration's extra term (with `cb` = ᵇR_i·V).
    #[inline(always)]
    pub fn turning(w: [T; 3], cb: [T; 3]) -> [T; 3] {
        [
            w[1] * cb[2] - w[2] * cb[1],
            w[2] * cb[0] - w[0] * cb[2],
            w[0] * cb[1] - w[1] * cb[0],
        ]
    }
}

//! The tail: its geometry, the pivot at the tail plate and the fin's hydrodynamic centre a
//! tail length L_t behind it (`Design::tail_length_m`), the path that centre takes as the
//! tail swings ([`FinArc`], a base-model option), and the [`transmission`] from the pilot's
//! command to the fin's heave and pitch (thesis section 3.6.2). The tail's own loads are the
//! catalog's (`effects::tail`: its recoil and Lighthill's reactive loads; `effects::peduncle`:
//! its cross-flow drag); the hull's drag behind the tail plate is `drag`'s.
//!
//! A new tail option (a second link, a flexible plate) is a variant or a field here, read by
//! `transmission` or by the fin's velocity in `caudal_fin::CaudalFin::load_at`, its WGSL twin
//! in `shaders/step.wgsl` and its test.

pub mod transmission;

use crate::model::num::Real;

/// The fin's hydrodynamic centre on an arc (`caudal_fin.arc = true`). Eq. 3.44-3.46 heave the
/// centre along b y at a fixed x_T, which holds for small tail angles only. A tail of length
/// L_t swung about the tail plate's pivot carries it on the circle (x_p − x)² + h² = L_t², so
/// relative to the body it also moves forward as it heaves, at
///
/// ```text
/// ẋ = h·ḣ / √(L_t² − h²)
/// ```
///
/// which adds to the centre's speed through the water, `V_x = u − r·h + ẋ`. At McMasterCarp's
/// heave (h up to 0.3 L_t) and speed that is up to about 4 cm/s (estimated from the recorded
/// heave, 17 mm RMS at 0.85 Hz), as large as the forward speed it adds to. Only the velocity is
/// kept: the centre's x and the lever arm of its force stay x_T, a change of L_t·(1 − cos)
/// (under 5 % of L_t at 0.3 L_t).
///
/// A recorded tail is not one hinge: its markers give a chain of two straight links, the tail
/// plate's (marker 5 to the fin's root, marker 7, at θ_TP: the recorded h_7 − h_5 follows
/// −L_p·sin θ_TP with a least-squares gain of 1.03-1.10 and 1.5-2.2 mm RMS left, against 14-26
/// mm of signal, on three runs of `../shared/data/nominal-campaign`) and
/// the fin's (marker 7 to the centre, at θ_T), and its fin heaves further than L_t in a turn,
/// where the single hinge has no solution. In a replay of such a run (`transmission::RecordedFin`
/// with `links_m`), the centre lies `x = L_p(1 − cos θ_TP) + L_f(1 − cos θ_T)` ahead of x_T and
/// surges at `ẋ = L_p sin θ_TP·θ̇_TP + L_f sin θ_T·θ̇_T`: both are kept, x in the lever arm of the
/// fin's force as well, and replace the arc's (`CaudalFin::load_at`). A transmission has no
/// chain, and the arc's ẋ stands there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FinArc<T = f64> {
    /// The arc's radius L_t, the pivot to the hydrodynamic centre (m, > 0).
    pub radius_m: T,
}

crate::model::num::gather_fields!(FinArc { radius_m });

impl<T: Real> FinArc<T> {
    /// ẋ of the centre at heave `h` and rate `h_dot` (the root clamped at 10⁻³ L_t, past
    /// which a heave as large as the tail is not a swing).
    #[inline(always)]
    pub fn x_dot(&self, h: T, h_dot: T) -> T {
        let r2 = self.radius_m * self.radius_m;
        let c = (r2 - h * h).max(r2 * 1e-6).sqrt();
        h * h_dot / c
    }
}


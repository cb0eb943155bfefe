//! The effect catalog: physics the thesis' model leaves out, each an optional load term with
//! one to three coefficients (units, physical bounds, a default), off unless the design enables
//! it (`[effects.NAME]`), so that a fit can say which of them the recordings need.
//!
//! | name | file | what |
//! |---|---|---|
//! | `skin_friction` | [`skin_friction`] | flat-plate friction on the wetted area, laminar and turbulent, with a form factor |
//! | `body_sideslip_lift` | [`sideslip`] | the body's side force in sideslip, at a centre of pressure (thesis 3.5.2) |
//! | `peduncle_drag` | [`peduncle`] | resistive cross-flow drag of the peduncle's own lateral motion |
//! | `lift_stall` | [`fin`] ([`fin::Stall`]) | the caudal fin's potential lift falling past a stall angle to a separated floor, its separation lagging (Øye's dynamic stall; an added state) |
//! | `tether` | [`tether`] | a cable to the camera dolly, a spring-damper in the tank's x |
//! | `wave_drag` | [`wave_drag`] | the free surface's wave resistance at shallow depth |
//! | `ambient_current` | [`current`] | a uniform current in the tank: the fluid's loads at the velocity relative to the water |
//! | `tail_inertia` | [`tail`] | the recoil of the tail segments' lateral accelerations, and of the fin's normal to its chord (its plate's added mass) |
//! | `body_reactive_thrust` | [`tail`] | Lighthill's reactive (added-mass) loads at the peduncle's trailing edge |
//!
//! Each term has a unit test against a closed form, cited in its file, and a WGSL twin in
//! `shaders/step.wgsl` tested against it (`tests/all/gpu_functions.rs`).

pub mod current;
pub mod fin;
pub mod peduncle;
pub mod sideslip;
pub mod skin_friction;
pub mod tail;
pub mod tether;
pub mod wave_drag;

use crate::model::tail::transmission::FinMotion;
use crate::model::frames::Mat3;
use crate::model::num::Real;

pub use current::Current;
pub use peduncle::PeduncleDrag;
pub use sideslip::SideslipLift;
pub use skin_friction::SkinFriction;
pub use tail::{ReactiveThrust, TailInertia};
pub use tether::Tether;
pub use wave_drag::WaveDrag;

/// Each term's bit in the GPU kernel's effect flags (`engine::gpu::layout::EffectsGpu::flags`;
/// the WGSL constants are generated from these).
pub mod flags {
    /// `skin_friction`.
    pub const SKIN_FRICTION: u32 = 1;
    /// `body_sideslip_lift`.
    pub const SIDESLIP: u32 = 2;
    /// `peduncle_drag`.
    pub const PEDUNCLE: u32 = 4;
    /// `lift_stall`.
    pub const STALL: u32 = 8;
    /// `tether`.
    pub const TETHER: u32 = 16;
    /// `wave_drag`.
    pub const WAVE: u32 = 32;
    /// `ambient_current`.
    pub const CURRENT: u32 = 64;
    /// `tail_inertia`.
    pub const TAIL_INERTIA: u32 = 128;
    /// `body_reactive_thrust`.
    pub const REACTIVE: u32 = 256;
    /// `unsteady_lift`.
    pub const UNSTEADY: u32 = 512;
    /// The caudal fin's large-angle law (a base-model option, not a catalog effect).
    pub const LARGE_ANGLE: u32 = 1024;
    /// The caudal fin's arc (a base-model option, not a catalog effect).
    pub const FIN_ARC: u32 = 2048;
}

/// The additive effects a swimmer has enabled (`lift_stall` lives in the caudal fin).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Effects<T = f64> {
    /// `skin_friction`.
    pub skin_friction: Option<SkinFriction<T>>,
    /// `body_sideslip_lift`.
    pub body_sideslip_lift: Option<SideslipLift<T>>,
    /// `peduncle_drag`.
    pub peduncle_drag: Option<PeduncleDrag<T>>,
    /// `tether`.
    pub tether: Option<Tether<T>>,
    /// `wave_drag`.
    pub wave_drag: Option<WaveDrag<T>>,
    /// `ambient_current`.
    pub ambient_current: Option<Current<T>>,
    /// `tail_inertia`.
    pub tail_inertia: Option<TailInertia<T>>,
    /// `body_reactive_thrust`.
    pub body_reactive_thrust: Option<ReactiveThrust<T>>,
}

crate::model::num::gather_fields!(Effects {
    skin_friction,
    body_sideslip_lift,
    peduncle_drag,
    tether,
    wave_drag,
    ambient_current,
    tail_inertia,
    body_reactive_thrust,
});

impl<T: Real> Effects<T> {
    /// Whether any additive effect is on.
    #[inline]
    pub fn any(&self) -> bool {
        self.skin_friction.is_some()
            || self.body_sideslip_lift.is_some()
            || self.peduncle_drag.is_some()
            || self.tether.is_some()
            || self.wave_drag.is_some()
            || self.ambient_current.is_some()
            || self.tail_inertia.is_some()
            || self.body_reactive_thrust.is_some()
    }

    /// Whether a term needs the fin's heave acceleration.
    #[inline]
    pub fn needs_heave_acceleration(&self) -> bool {
        self.tail_inertia.is_some()
    }

    /// Their summed loads in the body frame `[X, Y, Z, K, M, N]` at inertial x `x`, body
    /// velocity relative to the water `v` (the ground velocity `vg` for the tether), angular
    /// velocity `w`, rotation `rot` (body from inertial), the fin's motion `m` and its heave
    /// acceleration `h_ddot` (used only where [`Effects::needs_heave_acceleration`]).
    #[inline(always)]
    #[allow(
        clippy::too_many_arguments,
        reason = "the state's parts the terms read, passed as the loads already have them"
    )]
    pub fn load(
        &self,
        x: T,
        v: [T; 3],
        vg: [T; 3],
        w: [T; 3],
        rot: &Mat3<T>,
        m: &FinMotion<T>,
        h_ddot: T,
    ) -> [T; 6] {
        let mut out = [T::zero(); 6];
        if let Some(s) = &self.skin_friction {
            out[0] += s.load(v[0]);
        }
        if let Some(s) = &self.wave_drag {
            out[0] += s.load(v[0]);
        }
        if let Some(t) = &self.tail_inertia {
            let [x, y, n] = t.load(h_ddot, m.h, m.theta);
            out[0] += x;
            out[1] += y;
            out[5] += n;
        }
        if let Some(r) = &self.body_reactive_thrust {
            let [x, y, n] = r.load(v[0], v[1], w[2], m.h, m.h_dot);
            out[0] += x;
            out[1] += y;
            out[5] += n;
        }
        if let Some(t) = &self.tether {
            let l = t.load(x, vg, w, rot);
            for k in 0..6 {
                out[k] += l[k];
            }
        }
        if let Some(s) = &self.body_sideslip_lift {
            let [y, n] = s.load(v[0], v[1]);
            out[1] += y;
            out[5] += n;
        }
        if let Some(p) = &self.peduncle_drag {
            let [x, y, n] = p.load(v[0], v[1], w[2], m.h, m.h_dot);
            out[0] += x;
            out[1] += y;
            out[5] += n;
        }
        out
    }
}

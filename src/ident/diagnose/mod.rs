//! `caudal diagnose`: where the sim-to-real gap lies, which unmodelled effect causes it, and
//! how far it shrinks, judged on runs the fits did not see, in the force domain
//! ([`force`]): the weak-form residual of [`crate::ident::weak`] against a frozen calibration
//! ([`library`] its discrepancy's terms), the catalog's effects as column groups ([`groups`]),
//! selected by null-calibrated forward selection with stability selection ([`stats`]). The
//! motion-domain gap map of the calibrated model's free runs is [`gap`]'s.

pub mod calibration;
pub mod force;
pub mod gap;
pub mod groups;
pub mod library;
pub mod pipeline;
pub mod select;
pub mod stats;

use crate::design::Design;
use crate::design::{
    CurrentSpec, PeduncleSpec, ReactiveSpec, SideslipSpec, SkinFrictionSpec, StallSpec,
    TailInertiaSpec, TetherSpec, UnsteadySpec, WaveDragSpec,
};
use crate::ident::fit::DEFAULT_FREE;

/// A catalog effect as a diagnosis candidate: its coefficients to fit, and how to switch it on
/// at a neutral start.
pub struct Candidate {
    /// The catalog's name.
    pub name: &'static str,
    /// The design keys fitted with it.
    pub keys: &'static [&'static str],
    /// Switches it on at its start values; `mean_x` is the training runs' mean i x.
    pub enable: fn(&mut Design, f64),
}

impl Candidate {
    /// Whether the design already enables it: its first key has a value (the key registry's
    /// test, as `Problem::new` makes it).
    pub fn enabled(&self, d: &Design) -> bool {
        crate::design::keys::key(self.keys[0]).is_ok_and(|k| k.get(d).is_some())
    }
}

/// The ten candidates, in the catalog's order.
pub const CANDIDATES: [Candidate; 10] = [
    Candidate {
        name: "skin_friction",
        keys: &["effects.skin_friction.scale"],
        enable: |d, _| {
            d.effects.skin_friction = Some(SkinFrictionSpec {
                scale: 0.5,
                transition_re: 5e5,
            })
        },
    },
    Candidate {
        name: "lift_stall",
        keys: &["effects.lift_stall.stall_deg"],
        enable: |d, _| {
            d.effects.lift_stall = Some(StallSpec {
                stall_deg: 25.0,
                ..StallSpec::default()
            })
        },
    },
    Candidate {
        name: "unsteady_lift",
        keys: &["effects.unsteady_lift.lag_semichords"],
        enable: |d, _| {
            d.effects.unsteady_lift = Some(UnsteadySpec {
                lag_semichords: 1.0,
            })
        },
    },
    Candidate {
        name: "body_sideslip_lift",
        keys: &["effects.body_sideslip_lift.cy_beta"],
        enable: |d, _| {
            d.effects.body_sideslip_lift = Some(SideslipSpec {
                cy_beta: 0.2,
                x_cp_m: 0.0,
            })
        },
    },
    Candidate {
        name: "tether",
        keys: &[
            "effects.tether.stiffness_n_m",
            "effects.tether.damping_n_s_m",
            "effects.tether.anchor_x_m",
        ],
        enable: |d, x| {
            d.effects.tether = Some(TetherSpec {
                stiffness_n_m: 0.02,
                damping_n_s_m: 0.01,
                anchor_x_m: x,
                attach_x_m: 0.04,
                dolly_lag_s: 0.0,
            })
        },
    },
    Candidate {
        name: "ambient_current",
        keys: &[
            "effects.ambient_current.x_m_s",
            "effects.ambient_current.y_m_s",
        ],
        enable: |d, _| {
            d.effects.ambient_current = Some(CurrentSpec {
                x_m_s: 0.0,
                y_m_s: 0.0,
            })
        },
    },
    Candidate {
        name: "wave_drag",
        keys: &["effects.wave_drag.cw"],
        enable: |d, _| {
            d.effects.wave_drag = Some(WaveDragSpec {
                cw: 0.1,
                depth_m: 0.02,
            })
        },
    },
    Candidate {
        name: "body_reactive_thrust",
        keys: &["effects.body_reactive_thrust.scale"],
        enable: |d, _| {
            d.effects.body_reactive_thrust = Some(ReactiveSpec {
                height_m: 0.015,
                scale: 0.3,
            })
        },
    },
    Candidate {
        name: "tail_inertia",
        keys: &["effects.tail_inertia.mass_kg"],
        enable: |d, _| {
            d.effects.tail_inertia = Some(TailInertiaSpec {
                mass_kg: 0.005,
                fin_mass_kg: 0.0,
            })
        },
    },
    Candidate {
        name: "peduncle_drag",
        keys: &["effects.peduncle_drag.cd"],
        enable: |d, _| {
            d.effects.peduncle_drag = Some(PeduncleSpec {
                cd: 0.3,
                height_m: 0.015,
            })
        },
    },
];

/// The free coefficients of a design: the default set and those of the effects it enables.
pub fn base_free(d: &Design) -> Vec<String> {
    let mut free: Vec<String> = DEFAULT_FREE.iter().map(|s| s.to_string()).collect();
    for c in CANDIDATES.iter().filter(|c| c.enabled(d)) {
        free.extend(c.keys.iter().map(|k| k.to_string()));
    }
    free
}

//! The effect catalog's one description of each effect: its name, where its load acts, its
//! GPU flag, which of its design keys a fit and a calibration free, the diagnosis' plausible
//! range for each coefficient it fits, its shape grid, and how it is switched on (at the
//! diagnosis' neutral start, and at moderate values for `caudal bench --effects`).
//!
//! Everything else is derived from [`CATALOG`]: the keys and their bounds are the key
//! registry's ([`Effect::keys`], [`super::keys::KEYS`]), validation checks them from there,
//! `caudal fit --free` takes [`Effect::fittable`], a calibration frees [`Effect::calibrated`]
//! once the effect is on, the diagnosis' candidate groups take their names, bounds and grids
//! from here, and [`super::EffectsSpec::enabled`] lists the sections in this order. The physics
//! of each is one function in `model::effects` (its WGSL twin in `shaders/step.wgsl`); its
//! lowering is `Design::lower_effects`.

use super::keys::{KEYS, Key};
use super::{
    CurrentSpec, Design, EffectsSpec, PeduncleSpec, ReactiveSpec, SideslipSpec, SkinFrictionSpec,
    StallSpec, TailInertiaSpec, TetherSpec, UnsteadySpec, WaveDragSpec,
};
use crate::model::effects::flags;

/// Where an effect's load comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// The flow relative to the body, or the body's own motion: a body-frame model error can
    /// mimic it.
    Body,
    /// The tank: the swimmer's position or heading in it (a cable, a current).
    World,
}

/// How a diagnosis makes an effect's columns (the weak-form load's change per unit of each
/// coefficient, at each shape of [`Effect::grid`]) and how fitted coefficients set the design.
/// The coefficients are the [`Effect::plausible`] keys unless said otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Columns {
    /// A load linear in each coefficient: a column per key, its load at `unit` of it with the
    /// others at zero, divided by `unit`.
    Linear {
        /// The value the column is taken at.
        unit: f64,
    },
    /// A load not linear in its one parameter, spanned by the grid: a column a shape, the
    /// effect at that value, with an amplitude in [0, `max`] (1 is the catalog's law).
    Amplitude {
        /// The amplitude's upper bound.
        max: f64,
    },
    /// A load of a velocity offset (a current): a column per key by central differences of
    /// ±`h` about zero.
    Central {
        /// The step.
        h: f64,
    },
    /// A load linear in its first key and acting at a station: columns for the first key at 1
    /// (the station at its reference), for the first key times the station's offset from its
    /// reference (a centre of pressure, an anchor), bounded by `lever`, then for each further
    /// plausible key at 1. The reference is 0, or the runs' mean i x where `from_mean_x`.
    Lever {
        /// The station's key.
        station: &'static str,
        /// Whether the station is measured from the runs' mean i x (else from 0).
        from_mean_x: bool,
        /// Bounds on the product (the first key's unit times m).
        lever: [f64; 2],
        /// What the product is, for reports.
        label: &'static str,
    },
}

/// One catalog effect.
#[derive(Debug)]
pub struct Effect {
    /// The catalog's name, the design file's `[effects.NAME]`.
    pub name: &'static str,
    /// What it is, in a line.
    pub doc: &'static str,
    /// Where its load comes from.
    pub frame: Frame,
    /// Its bit of the GPU kernel's effect flags (`engine::gpu::layout::EffectsGpu::flags`).
    pub gpu_flag: u32,
    /// The keys `caudal fit --free` may name for it.
    pub fittable: &'static [&'static str],
    /// The keys a calibration fits with the base coefficients once the design has the effect
    /// on; the first also tells whether a design has it on.
    pub calibrated: &'static [&'static str],
    /// The diagnosis' search range for each key its candidate group fits, within the key's
    /// registry bounds: what a tank could plausibly show.
    pub plausible: &'static [(&'static str, f64, f64)],
    /// A shape parameter the diagnosis spans by a grid (the key and its values), where the
    /// effect's load is not linear in it.
    pub grid: Option<(&'static str, &'static [f64])>,
    /// How the diagnosis' candidate group makes its columns from the effect's load.
    pub columns: Columns,
    /// Switches it on at the diagnosis' neutral start; `mean_x` is the training runs' mean i x
    /// (a tether's anchor's reference).
    pub start: fn(&mut Design, f64),
    /// Switches it on at moderate coefficients, for `caudal bench --effects`.
    pub moderate: fn(&mut Design),
    present: fn(&EffectsSpec) -> bool,
}

impl Effect {
    /// Whether `e` has it on.
    pub fn is_on(&self, e: &EffectsSpec) -> bool {
        (self.present)(e)
    }

    /// Its keys in the registry (`effects.NAME.*`), with their units and bounds.
    pub fn keys(&self) -> impl Iterator<Item = &'static Key> + '_ {
        KEYS.iter().filter(move |k| {
            k.name
                .strip_prefix("effects.")
                .and_then(|r| r.strip_prefix(self.name))
                .is_some_and(|r| r.starts_with('.'))
        })
    }

    /// The plausible range of `key` (which it fits).
    pub fn plausible_of(&self, key: &str) -> Option<[f64; 2]> {
        self.plausible
            .iter()
            .find(|(k, _, _)| *k == key)
            .map(|&(_, lo, hi)| [lo, hi])
    }
}

impl EffectsSpec {
    /// The names of those enabled, in the catalog's order ([`CATALOG`]).
    pub fn enabled(&self) -> Vec<&'static str> {
        CATALOG
            .iter()
            .filter(|e| e.is_on(self))
            .map(|e| e.name)
            .collect()
    }
}

/// The effect named `name`.
pub fn effect(name: &str) -> Option<&'static Effect> {
    CATALOG.iter().find(|e| e.name == name)
}

/// The stall's static angle grid (deg).
pub const STALL_GRID_DEG: [f64; 8] = [8.0, 10.0, 12.0, 14.0, 17.0, 20.0, 24.0, 28.0];
/// The circulation lag's grid (semichords).
pub const LAG_GRID: [f64; 4] = [0.5, 1.0, 2.0, 4.0];
/// The dolly's lag behind the tether's attachment (s).
pub const DOLLY_GRID_S: [f64; 2] = [0.0, 0.6];

/// The catalog, in its order.
pub static CATALOG: [Effect; 10] = [
    Effect {
        name: "skin_friction",
        doc: "flat-plate friction on the wetted area, laminar and turbulent, with a form factor",
        frame: Frame::Body,
        gpu_flag: flags::SKIN_FRICTION,
        fittable: &["effects.skin_friction.scale"],
        calibrated: &["effects.skin_friction.scale"],
        plausible: &[("effects.skin_friction.scale", 0.0, 10.0)],
        grid: None,
        columns: Columns::Linear { unit: 1.0 },
        start: |d, _| {
            d.effects.skin_friction = Some(SkinFrictionSpec {
                scale: 0.5,
                transition_re: 5e5,
            })
        },
        moderate: |d| {
            d.effects.skin_friction = Some(SkinFrictionSpec {
                scale: 1.0,
                transition_re: 5e5,
            })
        },
        present: |e| e.skin_friction.is_some(),
    },
    Effect {
        name: "lift_stall",
        doc: "the caudal fin's potential lift falling past a stall angle, its separation lagging",
        frame: Frame::Body,
        gpu_flag: flags::STALL,
        fittable: &[
            "effects.lift_stall.stall_deg",
            "effects.lift_stall.floor",
            "effects.lift_stall.lag_semichords",
        ],
        calibrated: &["effects.lift_stall.stall_deg"],
        plausible: &[],
        grid: Some(("effects.lift_stall.stall_deg", &STALL_GRID_DEG)),
        columns: Columns::Amplitude { max: 2.0 },
        start: |d, _| {
            d.effects.lift_stall = Some(StallSpec {
                stall_deg: 25.0,
                ..StallSpec::default()
            })
        },
        moderate: |d| {
            d.effects.lift_stall = Some(StallSpec {
                stall_deg: 15.0,
                ..StallSpec::default()
            })
        },
        present: |e| e.lift_stall.is_some(),
    },
    Effect {
        name: "unsteady_lift",
        doc: "the caudal fin's circulation lagging its angle of attack (Wagner)",
        frame: Frame::Body,
        gpu_flag: flags::UNSTEADY,
        fittable: &["effects.unsteady_lift.lag_semichords"],
        calibrated: &["effects.unsteady_lift.lag_semichords"],
        plausible: &[],
        grid: Some(("effects.unsteady_lift.lag_semichords", &LAG_GRID)),
        columns: Columns::Amplitude { max: 2.0 },
        start: |d, _| {
            d.effects.unsteady_lift = Some(UnsteadySpec {
                lag_semichords: 1.0,
            })
        },
        moderate: |d| {
            d.effects.unsteady_lift = Some(UnsteadySpec {
                lag_semichords: 2.0,
            })
        },
        present: |e| e.unsteady_lift.is_some(),
    },
    Effect {
        name: "body_sideslip_lift",
        doc: "the body's side force in sideslip, at a centre of pressure (thesis 3.5.2)",
        frame: Frame::Body,
        gpu_flag: flags::SIDESLIP,
        fittable: &[
            "effects.body_sideslip_lift.cy_beta",
            "effects.body_sideslip_lift.x_cp_m",
        ],
        calibrated: &["effects.body_sideslip_lift.cy_beta"],
        plausible: &[("effects.body_sideslip_lift.cy_beta", 0.0, 10.0)],
        grid: None,
        columns: Columns::Lever {
            station: "effects.body_sideslip_lift.x_cp_m",
            from_mean_x: false,
            lever: [-5.0, 5.0],
            label: "cy_beta × x_cp_m (m)",
        },
        start: |d, _| {
            d.effects.body_sideslip_lift = Some(SideslipSpec {
                cy_beta: 0.2,
                x_cp_m: 0.0,
            })
        },
        moderate: |d| {
            d.effects.body_sideslip_lift = Some(SideslipSpec {
                cy_beta: 0.5,
                x_cp_m: 0.02,
            })
        },
        present: |e| e.body_sideslip_lift.is_some(),
    },
    Effect {
        name: "tether",
        doc: "a cable to the camera dolly, a spring-damper in the tank's x",
        frame: Frame::World,
        gpu_flag: flags::TETHER,
        fittable: &[
            "effects.tether.stiffness_n_m",
            "effects.tether.damping_n_s_m",
            "effects.tether.anchor_x_m",
            "effects.tether.dolly_lag_s",
        ],
        calibrated: &[
            "effects.tether.stiffness_n_m",
            "effects.tether.damping_n_s_m",
            "effects.tether.anchor_x_m",
        ],
        plausible: &[
            ("effects.tether.stiffness_n_m", 0.0, 5.0),
            ("effects.tether.damping_n_s_m", 0.0, 5.0),
        ],
        grid: Some(("effects.tether.dolly_lag_s", &DOLLY_GRID_S)),
        columns: Columns::Lever {
            station: "effects.tether.anchor_x_m",
            from_mean_x: true,
            lever: [-2.0, 2.0],
            label: "stiffness × anchor offset from the runs' mean x (N)",
        },
        start: |d, x| {
            d.effects.tether = Some(TetherSpec {
                stiffness_n_m: 0.02,
                damping_n_s_m: 0.01,
                anchor_x_m: x,
                attach_x_m: 0.04,
                dolly_lag_s: 0.0,
            })
        },
        moderate: |d| {
            d.effects.tether = Some(TetherSpec {
                stiffness_n_m: 0.0,
                damping_n_s_m: 0.02,
                anchor_x_m: 0.0,
                attach_x_m: 0.02,
                dolly_lag_s: 0.5,
            })
        },
        present: |e| e.tether.is_some(),
    },
    Effect {
        name: "ambient_current",
        doc: "a uniform current in the tank: the fluid's loads at the velocity relative to the water",
        frame: Frame::World,
        gpu_flag: flags::CURRENT,
        fittable: &[
            "effects.ambient_current.x_m_s",
            "effects.ambient_current.y_m_s",
        ],
        calibrated: &[
            "effects.ambient_current.x_m_s",
            "effects.ambient_current.y_m_s",
        ],
        plausible: &[
            ("effects.ambient_current.x_m_s", -0.1, 0.1),
            ("effects.ambient_current.y_m_s", -0.1, 0.1),
        ],
        grid: None,
        columns: Columns::Central { h: 0.01 },
        start: |d, _| {
            d.effects.ambient_current = Some(CurrentSpec {
                x_m_s: 0.0,
                y_m_s: 0.0,
            })
        },
        moderate: |d| {
            d.effects.ambient_current = Some(CurrentSpec {
                x_m_s: 0.005,
                y_m_s: -0.005,
            })
        },
        present: |e| e.ambient_current.is_some(),
    },
    Effect {
        name: "wave_drag",
        doc: "the free surface's wave resistance at shallow depth",
        frame: Frame::Body,
        gpu_flag: flags::WAVE,
        fittable: &["effects.wave_drag.cw"],
        calibrated: &["effects.wave_drag.cw"],
        plausible: &[("effects.wave_drag.cw", 0.0, 2.0)],
        grid: None,
        columns: Columns::Linear { unit: 1.0 },
        start: |d, _| {
            d.effects.wave_drag = Some(WaveDragSpec {
                cw: 0.1,
                depth_m: 0.02,
            })
        },
        moderate: |d| {
            d.effects.wave_drag = Some(WaveDragSpec {
                cw: 0.1,
                depth_m: 0.05,
            })
        },
        present: |e| e.wave_drag.is_some(),
    },
    Effect {
        name: "body_reactive_thrust",
        doc: "Lighthill's reactive (added-mass) loads at the peduncle's trailing edge",
        frame: Frame::Body,
        gpu_flag: flags::REACTIVE,
        fittable: &["effects.body_reactive_thrust.scale"],
        calibrated: &["effects.body_reactive_thrust.scale"],
        plausible: &[("effects.body_reactive_thrust.scale", 0.0, 5.0)],
        grid: None,
        columns: Columns::Linear { unit: 1.0 },
        start: |d, _| {
            d.effects.body_reactive_thrust = Some(ReactiveSpec {
                height_m: 0.015,
                scale: 0.3,
            })
        },
        moderate: |d| {
            d.effects.body_reactive_thrust = Some(ReactiveSpec {
                height_m: 0.01,
                scale: 1.0,
            })
        },
        present: |e| e.body_reactive_thrust.is_some(),
    },
    Effect {
        name: "tail_inertia",
        doc: "the recoil of the tail segments' lateral accelerations, and of the fin's normal to its chord",
        frame: Frame::Body,
        gpu_flag: flags::TAIL_INERTIA,
        fittable: &[
            "effects.tail_inertia.mass_kg",
            "effects.tail_inertia.fin_mass_kg",
        ],
        calibrated: &["effects.tail_inertia.mass_kg"],
        plausible: &[
            ("effects.tail_inertia.mass_kg", 0.0, 0.2),
            ("effects.tail_inertia.fin_mass_kg", 0.0, 0.2),
        ],
        grid: None,
        columns: Columns::Linear { unit: 0.01 },
        start: |d, _| {
            d.effects.tail_inertia = Some(TailInertiaSpec {
                mass_kg: 0.005,
                fin_mass_kg: 0.0,
            })
        },
        moderate: |d| {
            d.effects.tail_inertia = Some(TailInertiaSpec {
                mass_kg: 0.01,
                fin_mass_kg: 0.02,
            })
        },
        present: |e| e.tail_inertia.is_some(),
    },
    Effect {
        name: "peduncle_drag",
        doc: "resistive cross-flow drag of the peduncle's own lateral motion",
        frame: Frame::Body,
        gpu_flag: flags::PEDUNCLE,
        fittable: &["effects.peduncle_drag.cd"],
        calibrated: &["effects.peduncle_drag.cd"],
        plausible: &[("effects.peduncle_drag.cd", 0.0, 5.0)],
        grid: None,
        columns: Columns::Linear { unit: 1.0 },
        start: |d, _| {
            d.effects.peduncle_drag = Some(PeduncleSpec {
                cd: 0.3,
                height_m: 0.015,
            })
        },
        moderate: |d| {
            d.effects.peduncle_drag = Some(PeduncleSpec {
                cd: 1.2,
                height_m: 0.01,
            })
        },
        present: |e| e.peduncle_drag.is_some(),
    },
];

/// The bounds of `key` in `design`: the registry's, narrowed where other keys set them (a
/// station on the body, a height below the body's, a mass below the body's with its added
/// mass). Validation checks these; a fit and a diagnosis keep to them.
pub fn bounds_in(design: &Design, key: &Key) -> [f64; 2] {
    let b = &design.body;
    let on_body = [b.nose_x_m - b.length_m, b.nose_x_m];
    match key.name {
        "effects.body_sideslip_lift.x_cp_m" | "effects.tether.attach_x_m" => on_body,
        "effects.peduncle_drag.height_m" | "effects.body_reactive_thrust.height_m" => {
            [0.0, b.max_height_m]
        }
        "effects.tail_inertia.mass_kg" => {
            // At most the whole body's mass with its strip-theory lateral added mass
            // (eq. 3.36).
            let lateral = crate::model::added_mass::AddedMass::from_strip_theory(
                &design.hull(),
                design.fluid.density_kg_m3,
                false,
            )
            .m[1][1];
            [0.0, design.mass.mass_kg + lateral]
        }
        "effects.tail_inertia.fin_mass_kg" => [0.0, design.mass.mass_kg],
        _ => key.bounds,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each effect's keys are registered, the fitted ones among its own, and its plausible
    /// ranges inside their bounds.
    #[test]
    fn every_effect_is_described_consistently() {
        for e in &CATALOG {
            let own: Vec<&str> = e.keys().map(|k| k.name).collect();
            assert!(!own.is_empty(), "{}: no keys", e.name);
            for k in e.fittable.iter().chain(e.calibrated) {
                assert!(own.contains(k), "{}: {k} is not its key", e.name);
            }
            for k in e.calibrated {
                assert!(e.fittable.contains(k), "{}: {k} calibrated, not fittable", e.name);
            }
            for &(k, lo, hi) in e.plausible {
                let key = super::super::keys::key(k).unwrap();
                assert!(
                    lo < hi && key.bounds[0] <= lo && hi <= key.bounds[1],
                    "{}: plausible [{lo}, {hi}] outside {k}'s bounds {:?}",
                    e.name,
                    key.bounds
                );
            }
            if let Some((k, grid)) = e.grid {
                let key = super::super::keys::key(k).unwrap();
                assert!(own.contains(&k) && grid.iter().all(|&v| key.admits(v)));
            }
            let mut d = Design::mcmastercarp();
            assert!(!e.is_on(&d.effects));
            (e.start)(&mut d, 0.3);
            assert!(e.is_on(&d.effects));
            assert_eq!(d.effects.enabled(), vec![e.name]);
        }
        let flags: u32 = CATALOG.iter().map(|e| e.gpu_flag).fold(0, |a, f| {
            assert_eq!(a & f, 0, "a GPU flag used twice");
            a | f
        });
        assert_eq!(flags.count_ones(), CATALOG.len() as u32);
    }
}

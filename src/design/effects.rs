//! The `[effects.NAME]` sections of a design: which terms of the effect catalog
//! (`model::effects`) it enables, with their coefficients.

use serde::{Deserialize, Serialize};

fn default_one() -> f64 {
    1.0
}

/// A coefficient whose default follows from the rest of the design (the hull, the tail): not
/// a number until [`Design::fill_derived_defaults`] sets it, right after parsing.
fn derived() -> f64 {
    f64::NAN
}

/// `[effects.skin_friction]` (see `model::effects::skin_friction`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SkinFrictionSpec {
    /// Scale on the flat-plate law (default 1), [0, 10].
    #[serde(default = "default_one")]
    pub scale: f64,
    /// Laminar-turbulent transition Reynolds number (default 5e5), [1e4, 1e7].
    #[serde(default = "default_transition_re")]
    pub transition_re: f64,
}

fn default_transition_re() -> f64 {
    5e5
}

/// `[effects.body_sideslip_lift]` (see `model::effects::sideslip`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SideslipSpec {
    /// Side-force slope C_Yβ on (π/4)·l·h (per rad, default 0.5: the middle of Hoerner &
    /// Borst's 0.1-1 for streamlined bodies), [0, 10].
    #[serde(default = "default_cy_beta")]
    pub cy_beta: f64,
    /// Centre of pressure x_cp (m, default a quarter of the body's length behind the nose),
    /// on the body.
    #[serde(default = "derived")]
    pub x_cp_m: f64,
}

/// `[effects.peduncle_drag]` (see `model::effects::peduncle`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeduncleSpec {
    /// Cross-flow drag coefficient (default 1.2), [0, 5].
    #[serde(default = "default_peduncle_cd")]
    pub cd: f64,
    /// The peduncle's height (m, default the hull's mean height between the tail plate and the
    /// fin's hydrodynamic centre), (0, body.max_height_m].
    #[serde(default = "derived")]
    pub height_m: f64,
}

fn default_cy_beta() -> f64 {
    0.5
}

fn default_peduncle_cd() -> f64 {
    1.2
}

/// `[effects.lift_stall]` (see `model::caudal_fin::Stall`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StallSpec {
    /// Stall angle, the steady curve's maximum lift (deg, default 15), [5, 45].
    #[serde(default = "default_stall_deg")]
    pub stall_deg: f64,
    /// The potential lift's fully separated share r (default 1/4, Kirchhoff's), [0, 0.9].
    #[serde(default = "default_stall_floor")]
    pub floor: f64,
    /// The separation's lag τ (semichords, default 3, Leishman & Beddoes' T_f), [0.5, 20].
    #[serde(default = "default_stall_lag")]
    pub lag_semichords: f64,
}

fn default_stall_deg() -> f64 {
    15.0
}
fn default_stall_floor() -> f64 {
    crate::model::caudal_fin::DEFAULT_STALL_FLOOR
}
fn default_stall_lag() -> f64 {
    crate::model::caudal_fin::DEFAULT_STALL_LAG_SEMICHORDS
}

impl Default for StallSpec {
    fn default() -> Self {
        Self {
            stall_deg: default_stall_deg(),
            floor: default_stall_floor(),
            lag_semichords: default_stall_lag(),
        }
    }
}

/// `[effects.tether]` (see `model::effects::tether`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetherSpec {
    /// Stiffness k (N/m, default 0: a slack cable, a value to set or to fit with `--free`),
    /// [0, 100].
    #[serde(default)]
    pub stiffness_n_m: f64,
    /// Damping c (N·s/m, default 0), [0, 100].
    #[serde(default)]
    pub damping_n_s_m: f64,
    /// The dolly's line in the tank's x (m, default 0), [−100, 100].
    #[serde(default)]
    pub anchor_x_m: f64,
    /// The attachment's body-frame x (m, default 0), on the body.
    #[serde(default)]
    pub attach_x_m: f64,
    /// The dolly's lag τ_d behind the attachment along the tank (s, default 0: right over
    /// it), [0, 10].
    #[serde(default)]
    pub dolly_lag_s: f64,
}

/// `[effects.wave_drag]` (see `model::effects::wave_drag`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveDragSpec {
    /// Wave drag coefficient at the surface on the frontal area (default 0.3: the middle of
    /// Hoerner's 0.1-0.5), [0, 2].
    #[serde(default = "default_cw")]
    pub cw: f64,
    /// Depth of the body's axis below the surface (m, default the body's maximum height: its
    /// back half a height under the surface), (0, 100].
    #[serde(default = "derived")]
    pub depth_m: f64,
}

fn default_cw() -> f64 {
    0.3
}

/// `[effects.ambient_current]` (see `model::effects::current`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentSpec {
    /// The current along the tank's x (m/s), [−2, 2].
    #[serde(default)]
    pub x_m_s: f64,
    /// Along the tank's y (m/s), [−2, 2].
    #[serde(default)]
    pub y_m_s: f64,
}

/// `[effects.tail_inertia]` (see `model::effects::tail`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TailInertiaSpec {
    /// The tail's mass with its lateral added mass (kg, default the hull's slices between the
    /// tail plate and the fin's hydrodynamic centre: their share of the body's mass by volume
    /// and their strip-theory lateral added mass ρπr_z², eq. 3.36), (0, mass.mass_kg + the
    /// whole body's lateral added mass].
    #[serde(default = "derived")]
    pub mass_kg: f64,
    /// The caudal fin's mass with its plate's added mass normal to its chord (kg, default 0:
    /// the rod alone), [0, mass.mass_kg]. A plate of span b and area S has ρπ/4·b·S.
    #[serde(default)]
    pub fin_mass_kg: f64,
}

/// `[effects.body_reactive_thrust]` (see `model::effects::tail`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReactiveSpec {
    /// The peduncle's height at its trailing edge (m, default the hull's height at the fin's
    /// hydrodynamic centre), (0, body.max_height_m].
    #[serde(default = "derived")]
    pub height_m: f64,
    /// Scale on its 2-D added mass πρ(h/2)² (default 1), [0, 5].
    #[serde(default = "default_one")]
    pub scale: f64,
}

/// `[effects.unsteady_lift]` (see `model::caudal_fin::Unsteady`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnsteadySpec {
    /// The lag k in semichords travelled (default 5, the one-exponential fit of Wagner's
    /// function), [0.1, 20].
    #[serde(default = "default_lag")]
    pub lag_semichords: f64,
}

fn default_lag() -> f64 {
    crate::model::effects::fin::DEFAULT_LAG_SEMICHORDS
}

/// The effect catalog's terms a design enables (`[effects.NAME]`); all off by default.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EffectsSpec {
    /// Skin friction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub skin_friction: Option<SkinFrictionSpec>,
    /// The body's side force in sideslip.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_sideslip_lift: Option<SideslipSpec>,
    /// The moving peduncle's cross-flow drag.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peduncle_drag: Option<PeduncleSpec>,
    /// The caudal fin's stall.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lift_stall: Option<StallSpec>,
    /// A cable to the camera dolly.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tether: Option<TetherSpec>,
    /// Wave resistance near the surface.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wave_drag: Option<WaveDragSpec>,
    /// A uniform current in the tank.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ambient_current: Option<CurrentSpec>,
    /// The tail segments' recoil.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tail_inertia: Option<TailInertiaSpec>,
    /// Lighthill's reactive loads at the peduncle's trailing edge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub body_reactive_thrust: Option<ReactiveSpec>,
    /// The fin's circulation lag.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unsteady_lift: Option<UnsteadySpec>,
}

impl EffectsSpec {
    /// Whether none is enabled.
    pub fn is_empty(&self) -> bool {
        *self == Self::default()
    }

}

/// The coefficients whose default follows from the rest of the design, and the rule.
pub const DERIVED_DEFAULTS: [(&str, &str); 5] = [
    (
        "effects.body_sideslip_lift.x_cp_m",
        "body.nose_x_m − body.length_m/4",
    ),
    (
        "effects.peduncle_drag.height_m",
        "the hull's mean height from tail.plate_x_m to caudal_fin.hc_x_m",
    ),
    ("effects.wave_drag.depth_m", "body.max_height_m"),
    (
        "effects.tail_inertia.mass_kg",
        "the hull's slices from tail.plate_x_m to caudal_fin.hc_x_m: mass by volume + ρπr_z²",
    ),
    (
        "effects.body_reactive_thrust.height_m",
        "the hull's height at caudal_fin.hc_x_m",
    ),
];

impl super::Design {
    /// Sets every derived default ([`DERIVED_DEFAULTS`]) an effect section left out. A body that cannot
    /// be sliced is left to validation, which names what is wrong with it.
    pub(super) fn fill_derived_defaults(&mut self) {
        let e = &self.effects;
        if e.body_sideslip_lift.is_none()
            && e.peduncle_drag.is_none()
            && e.wave_drag.is_none()
            && e.tail_inertia.is_none()
            && e.body_reactive_thrust.is_none()
        {
            return;
        }
        let b = &self.body;
        let stations_ok = match b.profile {
            super::ProfileKind::Ellipsoid => true,
            super::ProfileKind::Stations => match (&b.station_x_frac, &b.station_radius_frac) {
                (Some(x), Some(f)) => x.len() >= 2 && x.len() == f.len(),
                _ => false,
            },
        };
        if !stations_ok || b.slices == 0 || b.length_m.is_nan() || b.length_m <= 0.0 {
            return;
        }
        let hull = self.hull();
        let (aft, fore) = (self.caudal_fin.hc_x_m, self.tail.plate_x_m);
        let tail: Vec<_> = hull
            .sections
            .iter()
            .filter(|s| s.x >= aft && s.x <= fore)
            .collect();
        let rho = self.fluid.density_kg_m3;
        let body_density = self.mass.mass_kg / hull.volume_m3();
        let mean_height = if tail.is_empty() {
            0.0
        } else {
            tail.iter().map(|s| 2.0 * s.rz).sum::<f64>() / tail.len() as f64
        };
        let tail_mass: f64 = tail
            .iter()
            .map(|s| {
                body_density * s.area_m2() * s.dx + crate::model::added_mass::sway_strip(s, rho)
            })
            .sum();
        let height_at_fin = hull
            .sections
            .iter()
            .min_by(|a, b| (a.x - aft).abs().total_cmp(&(b.x - aft).abs()))
            .map_or(0.0, |s| 2.0 * s.rz);
        let (nose, length, max_height) = (b.nose_x_m, b.length_m, b.max_height_m);
        let fill = |v: &mut f64, d: f64| {
            if v.is_nan() {
                *v = d;
            }
        };
        let e = &mut self.effects;
        if let Some(s) = &mut e.body_sideslip_lift {
            fill(&mut s.x_cp_m, nose - 0.25 * length);
        }
        if let Some(p) = &mut e.peduncle_drag {
            fill(&mut p.height_m, mean_height);
        }
        if let Some(w) = &mut e.wave_drag {
            fill(&mut w.depth_m, max_height);
        }
        if let Some(t) = &mut e.tail_inertia {
            fill(&mut t.mass_kg, tail_mass);
        }
        if let Some(r) = &mut e.body_reactive_thrust {
            fill(&mut r.height_m, height_at_fin);
        }
    }
}

//! What `caudal inspect` reports of a design: the derived quantities.

use super::{Design, FinSpec};
use crate::model::added_mass::{AddedMass, LambCoefficients, equivalent_spheroid};
use crate::model::lifting_surface::Naca4;
use serde::Serialize;

/// Derived planform quantities of a fin, for `caudal inspect`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FinReport {
    /// Planform area S (m²).
    pub area_m2: f64,
    /// Span b (m).
    pub span_m: f64,
    /// Aspect ratio.
    pub aspect_ratio: f64,
    /// Taper ratio.
    pub taper: f64,
    /// Root chord (m).
    pub root_chord_m: f64,
    /// Tip chord (m).
    pub tip_chord_m: f64,
    /// Mean hydrodynamic chord (m).
    pub mac_m: f64,
    /// Spanwise station of the MAC from the root (m).
    pub mac_span_station_m: f64,
    /// Leading-edge sweep (deg).
    pub sweep_le_deg: f64,
    /// Half-chord sweep (deg).
    pub sweep_half_chord_deg: f64,
    /// Finite-wing lift slope (per rad, eq. 3.51, with the design's scale).
    pub lift_slope_per_rad: f64,
    /// Section thickness t/c.
    pub thickness: f64,
}

/// Everything `caudal inspect` prints.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Inspection {
    /// Design name.
    pub name: String,
    /// Displaced volume (m³).
    pub volume_m3: f64,
    /// Displaced mass ρV (kg).
    pub displaced_mass_kg: f64,
    /// Mass (kg).
    pub mass_kg: f64,
    /// Centre of mass (m).
    pub centre_of_mass_m: [f64; 3],
    /// Centre of buoyancy (m).
    pub centre_of_buoyancy_m: [f64; 3],
    /// Inertia tensor about O_b (kg·m²).
    pub inertia_kg_m2: [[f64; 3]; 3],
    /// The 6x6 added-mass matrix used (SI; surge, sway, heave, roll, pitch, yaw).
    pub added_mass: [[f64; 6]; 6],
    /// Strip theory without the end correction, for comparison.
    pub added_mass_strip_uncorrected: [[f64; 6]; 6],
    /// Semi-axes (a, b) of the equivalent spheroid (m).
    pub equivalent_spheroid_m: [f64; 2],
    /// Lamb's (k1, k2, k') of the equivalent spheroid.
    pub lamb_k1_k2_kprime: [f64; 3],
    /// Wetted area of the body (m²).
    pub wetted_area_m2: f64,
    /// Tail length from tail plate to fin hydrodynamic centre (m).
    pub tail_length_m: f64,
    /// Caudal fin.
    pub caudal_fin: FinReport,
    /// Pectoral fins.
    pub pectoral_fins: Option<FinReport>,
}

impl Design {
    fn fin_report(f: &FinSpec) -> FinReport {
        let p = Self::planform(f);
        FinReport {
            area_m2: p.area_m2,
            span_m: p.span_m,
            aspect_ratio: p.aspect_ratio,
            taper: p.taper,
            root_chord_m: p.root_chord_m(),
            tip_chord_m: p.tip_chord_m(),
            mac_m: p.mac_m(),
            mac_span_station_m: p.mac_span_station_m(),
            sweep_le_deg: f.sweep_le_deg,
            sweep_half_chord_deg: p.sweep_half_chord_rad().to_degrees(),
            lift_slope_per_rad: p.lift_slope_per_rad(f.section_lift_slope_per_rad)
                * f.lift_slope_scale,
            thickness: Naca4::parse(&f.naca).map_or(f64::NAN, |n| n.thickness),
        }
    }

    /// The derived quantities `caudal inspect` reports.
    pub fn inspect(&self) -> Inspection {
        let hull = self.hull();
        let sw = self.swimmer();
        let (a, b) = equivalent_spheroid(&hull);
        let k = LambCoefficients::of_prolate_spheroid(a, b);
        Inspection {
            name: self.name.clone(),
            volume_m3: hull.volume_m3(),
            displaced_mass_kg: self.fluid.density_kg_m3 * hull.volume_m3(),
            mass_kg: sw.mass.mass_kg,
            centre_of_mass_m: sw.mass.com_m,
            centre_of_buoyancy_m: hull.centre_of_buoyancy_m(),
            inertia_kg_m2: sw.mass.inertia_kg_m2,
            added_mass: sw.added_mass.m,
            added_mass_strip_uncorrected: AddedMass::from_strip_theory(
                &hull,
                self.fluid.density_kg_m3,
                false,
            )
            .m,
            equivalent_spheroid_m: [a, b],
            lamb_k1_k2_kprime: [k.k1, k.k2, k.k_prime],
            wetted_area_m2: hull.wetted_area_m2,
            tail_length_m: self.tail_length_m(),
            caudal_fin: Self::fin_report(&self.caudal_fin.fin),
            pectoral_fins: self
                .pectoral_fins
                .as_ref()
                .map(|p| Self::fin_report(&p.fin)),
        }
    }
}

/// The registry as `caudal keys --json` prints it: one object a key with its `key`, `unit`,
/// `lower`, `upper`, `lower_open`, `narrowed_by_other_keys`, `default` (null where the built-in
/// design has none), `default_source`, `meaning`, and for a catalog effect's key its `effect`
/// and the diagnosis' `plausible` range (null otherwise).
pub fn registry_json() -> serde_json::Value {
    let rows = super::keys::KEYS
        .iter()
        .map(|k| {
            let (default, source) = match super::keys::default_of(k) {
                super::keys::KeyDefault::Builtin(v) => (serde_json::json!(v), "builtin:mcmastercarp".into()),
                super::keys::KeyDefault::Effect(v) => (serde_json::json!(v), "effect default".into()),
                super::keys::KeyDefault::Derived { value, rule } => {
                    (serde_json::json!(value), format!("derived: {rule}"))
                }
                super::keys::KeyDefault::Absent => (
                    serde_json::Value::Null,
                    "absent from the built-in design".to_string(),
                ),
            };
            let effect = super::catalog::CATALOG
                .iter()
                .find(|e| e.keys().any(|o| o.name == k.name));
            serde_json::json!({
                "key": k.name, "unit": k.unit, "lower": k.bounds[0], "upper": k.bounds[1],
                "lower_open": k.open_low, "narrowed_by_other_keys": k.dependent,
                "default": default, "default_source": source, "meaning": k.doc,
                "effect": effect.map(|e| e.name),
                "plausible": effect.and_then(|e| e.plausible_of(k.name)),
            })
        })
        .collect();
    serde_json::Value::Array(rows)
}

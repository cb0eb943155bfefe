//! The design-key registry: every numeric value a sweep, a fit or an optimiser may vary,
//! addressed by one dotted name everywhere (the TOML path of the design file; an element of an
//! array by its axis name, `added_mass.scale.sway`, `pectoral_fins.hc_m.x`), with its unit, its
//! physical bounds and a getter and setter on [`Design`]. A sweep instance or a fit candidate is
//! the base design with keys set, then validated and lowered: never a TOML re-parse.
//!
//! The bounds are those [`Design::validate`] enforces for a key on its own; where the allowed
//! range depends on other keys (`tail.plate_x_m`, `caudal_fin.hc_x_m`, the pectoral fins'
//! station), `bounds` is the widest range and validation says the rest. A test sets every key
//! just outside its bounds and checks that validation names it.

use super::Design;

/// One numeric design key.
#[derive(Clone, Copy)]
pub struct Key {
    /// Dotted name.
    pub name: &'static str,
    /// SI unit (or `1` for a dimensionless value, `deg` for degrees).
    pub unit: &'static str,
    /// What it is.
    pub doc: &'static str,
    /// Physical bounds `[lower, upper]` on its own.
    pub bounds: [f64; 2],
    /// Whether the lower bound is excluded.
    pub open_low: bool,
    /// Whether other keys narrow the range (validation says how).
    pub dependent: bool,
    get: fn(&Design) -> Option<f64>,
    set: fn(&mut Design, f64) -> bool,
}

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Key({})", self.name)
    }
}

impl PartialEq for Key {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

/// A key could not be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum KeyError {
    /// Not in the registry.
    #[error("`{name}` is not a numeric design key{}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
    Unknown {
        /// The name given.
        name: String,
        /// The closest registered name, if one is close.
        suggestion: Option<String>,
    },
    /// The design has no such value (no pectoral fins; a fin given by area has no `span_m`).
    #[error("`{0}`: the design has no such value (its table or the value is absent)")]
    Absent(String),
}

impl Key {
    /// The design's value, `None` where the design has none.
    pub fn get(&self, d: &Design) -> Option<f64> {
        (self.get)(d)
    }

    /// Sets the value (unvalidated: call [`Design::validate`] after setting).
    pub fn set(&self, d: &mut Design, v: f64) -> Result<(), KeyError> {
        if (self.set)(d, v) {
            Ok(())
        } else {
            Err(KeyError::Absent(self.name.to_string()))
        }
    }

    /// Whether `v` lies within the key's own bounds.
    pub fn admits(&self, v: f64) -> bool {
        let [lo, hi] = self.bounds;
        v.is_finite() && v <= hi && if self.open_low { v > lo } else { v >= lo }
    }
}

/// The key named `name`, with a suggestion when there is none.
pub fn key(name: &str) -> Result<&'static Key, KeyError> {
    KEYS.iter()
        .find(|k| k.name == name)
        .ok_or_else(|| KeyError::Unknown {
            name: name.to_string(),
            suggestion: KEYS
                .iter()
                .map(|k| (edit_distance(k.name, name), k.name))
                .filter(|(d, k)| *d <= 3.max(k.len() / 5))
                .min()
                .map(|(_, k)| k.to_string()),
        })
}

/// Levenshtein distance, for suggestions.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != *cb))
                .min(prev[j + 1] + 1)
                .min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

macro_rules! k {
    ($name:expr, $unit:literal, $doc:literal, [$lo:expr, $hi:expr] $(, $flag:ident)*; |$d:ident| $place:expr) => {
        Key {
            name: $name,
            unit: $unit,
            doc: $doc,
            bounds: [$lo, $hi],
            open_low: k!(@has open_low $($flag)*),
            dependent: k!(@has dependent $($flag)*),
            get: |$d: &Design| Some($place),
            set: |$d: &mut Design, v: f64| {
                $place = v;
                true
            },
        }
    };
    // A value inside an optional table or an optional value.
    ($name:expr, $unit:literal, $doc:literal, [$lo:expr, $hi:expr] $(, $flag:ident)*; opt |$d:ident| $opt:expr => |$p:ident| $place:expr) => {
        Key {
            name: $name,
            unit: $unit,
            doc: $doc,
            bounds: [$lo, $hi],
            open_low: k!(@has open_low $($flag)*),
            dependent: k!(@has dependent $($flag)*),
            get: |$d: &Design| $opt.as_ref().and_then(|$p| Some($place)),
            set: |$d: &mut Design, v: f64| match $opt.as_mut() {
                Some($p) => {
                    $place = v;
                    true
                }
                None => false,
            },
        }
    };
    (@has $want:ident) => { false };
    (@has open_low open_low $($rest:ident)*) => { true };
    (@has dependent dependent $($rest:ident)*) => { true };
    (@has $want:ident $other:ident $($rest:ident)*) => { k!(@has $want $($rest)*) };
}

macro_rules! fin_keys {
    ($t:literal, $($field:tt)+) => {
        vec![
            k!(concat!($t, ".aspect_ratio"), "1", "aspect ratio b²/S", [0.5, 30.0]; |d| d.$($field)+.aspect_ratio),
            k!(concat!($t, ".taper"), "1", "taper ratio c_t/c_r", [0.0, 1.0]; |d| d.$($field)+.taper),
            k!(concat!($t, ".sweep_le_deg"), "deg", "leading-edge sweep", [-10.0, 70.0]; |d| d.$($field)+.sweep_le_deg),
            k!(concat!($t, ".oswald"), "1", "Oswald efficiency factor", [0.0, 1.0], open_low; |d| d.$($field)+.oswald),
            k!(concat!($t, ".section_lift_slope_per_rad"), "1/rad", "section lift-curve slope a0", [1.0, 7.0]; |d| d.$($field)+.section_lift_slope_per_rad),
            k!(concat!($t, ".lift_slope_scale"), "1", "scale on the finite-wing lift slope", [0.0, 2.0]; |d| d.$($field)+.lift_slope_scale),
            k!(concat!($t, ".cd0"), "1", "zero-lift profile drag coefficient", [0.0, 1.0]; |d| d.$($field)+.cd0),
            k!(concat!($t, ".span_m"), "m", "span tip to tip (when the fin is given by span)", [0.0, 20.0], open_low; opt |d| d.$($field)+.span_m => |x| *x),
            k!(concat!($t, ".area_m2"), "m²", "planform area (when the fin is given by area)", [0.0, 100.0], open_low; opt |d| d.$($field)+.area_m2 => |x| *x),
        ]
    };
}

/// A pectoral fin key (the table is optional).
macro_rules! pec {
    ($name:literal, $unit:literal, $doc:literal, [$lo:expr, $hi:expr] $(, $flag:ident)*; |$p:ident| $place:expr) => {
        k!($name, $unit, $doc, [$lo, $hi] $(, $flag)*; opt |d| d.pectoral_fins => |$p| $place)
    };
}

/// Every numeric design key.
pub static KEYS: std::sync::LazyLock<Vec<Key>> = std::sync::LazyLock::new(|| {
    let mut v = vec![
        k!("fluid.density_kg_m3", "kg/m³", "fluid density ρ", [500.0, 2000.0]; |d| d.fluid.density_kg_m3),
        k!("fluid.kinematic_viscosity_m2_s", "m²/s", "kinematic viscosity ν", [1e-7, 1e-3]; |d| d.fluid.kinematic_viscosity_m2_s),
        k!("fluid.gravity_m_s2", "m/s²", "gravitational acceleration g", [0.0, 30.0]; |d| d.fluid.gravity_m_s2),
        k!("body.length_m", "m", "overall length l", [0.01, 20.0]; |d| d.body.length_m),
        k!("body.nose_x_m", "m", "body-frame x of the nose, in [0, l]", [0.0, 20.0], dependent; |d| d.body.nose_x_m),
        k!("body.max_width_m", "m", "maximum width, below l", [0.0, 20.0], open_low, dependent; |d| d.body.max_width_m),
        k!("body.max_height_m", "m", "maximum height, below l", [0.0, 20.0], open_low, dependent; |d| d.body.max_height_m),
        k!("mass.mass_kg", "kg", "total mass m_b, above the point masses'", [0.0, 1e4], open_low, dependent; |d| d.mass.mass_kg),
        k!("added_mass.scale.surge", "1", "scale on the surge added mass", [0.0, 10.0]; |d| d.added_mass.scale[0]),
        k!("added_mass.scale.sway", "1", "scale on the sway added mass", [0.0, 10.0]; |d| d.added_mass.scale[1]),
        k!("added_mass.scale.heave", "1", "scale on the heave added mass", [0.0, 10.0]; |d| d.added_mass.scale[2]),
        k!("added_mass.scale.roll", "1", "scale on the roll added inertia", [0.0, 10.0]; |d| d.added_mass.scale[3]),
        k!("added_mass.scale.pitch", "1", "scale on the pitch added inertia", [0.0, 10.0]; |d| d.added_mass.scale[4]),
        k!("added_mass.scale.yaw", "1", "scale on the yaw added inertia", [0.0, 10.0]; |d| d.added_mass.scale[5]),
        k!("drag.lateral_scale", "1", "scale on the cross-flow section drag", [0.0, 100.0]; |d| d.drag.lateral_scale),
        k!("drag.axial_scale", "1", "scale on the axial drag", [0.0, 100.0]; |d| d.drag.axial_scale),
        k!("drag.aft_scale", "1", "scale on the sway and yaw drag of the hull aft of the tail plate (0: it swings with the tail)", [0.0, 10.0]; |d| d.drag.aft_scale),
        k!("tail.plate_x_m", "m", "body-frame x of the tail plate, behind O_b and ahead of the tail end", [-20.0, 0.0], dependent; |d| d.tail.plate_x_m),
        k!("tail.pitch_heave_ratio", "1", "pitch/heave ratio κ = Θ_To/(H_To/L_t)", [0.0, 10.0]; |d| d.tail.pitch_heave_ratio),
        k!("tail.pitch_phase_deg", "deg", "phase by which fin pitch leads heave", [-180.0, 180.0]; |d| d.tail.pitch_phase_deg),
        k!("tail.pitch_bias_gain", "1", "static fin pitch per unit tail plate bias", [-5.0, 5.0]; |d| d.tail.pitch_bias_gain),
        k!("tail.freq_hz", "Hz", "tail beat frequency", [0.0, 20.0]; |d| d.tail.freq_hz),
        k!("tail.amp_deg", "deg", "tail plate amplitude", [0.0, 80.0]; |d| d.tail.amp_deg),
        k!("tail.bias_deg", "deg", "tail plate bias", [-80.0, 80.0]; |d| d.tail.bias_deg),
        k!("caudal_fin.hc_x_m", "m", "body-frame x of the fin's hydrodynamic centre, behind the tail plate", [-40.0, 0.0], dependent; |d| d.caudal_fin.hc_x_m),
        k!("caudal_fin.large_angle.k_v", "1", "the fin's vortex-lift (broadside normal force) coefficient of the large-angle law", [0.0, 3.0]; opt |d| d.caudal_fin.large_angle => |l| l.k_v),
    ];
    v.extend(fin_keys!("caudal_fin", caudal_fin.fin));
    v.extend(pectoral());
    v
});

fn pectoral() -> Vec<Key> {
    vec![
        pec!("pectoral_fins.aspect_ratio", "1", "aspect ratio of the pair", [0.5, 30.0]; |p| p.fin.aspect_ratio),
        pec!("pectoral_fins.taper", "1", "taper ratio", [0.0, 1.0]; |p| p.fin.taper),
        pec!("pectoral_fins.sweep_le_deg", "deg", "leading-edge sweep", [-10.0, 70.0]; |p| p.fin.sweep_le_deg),
        pec!("pectoral_fins.oswald", "1", "Oswald efficiency factor", [0.0, 1.0], open_low; |p| p.fin.oswald),
        pec!("pectoral_fins.section_lift_slope_per_rad", "1/rad", "section lift-curve slope a0", [1.0, 7.0]; |p| p.fin.section_lift_slope_per_rad),
        pec!("pectoral_fins.lift_slope_scale", "1", "scale on the finite-wing lift slope", [0.0, 2.0]; |p| p.fin.lift_slope_scale),
        pec!("pectoral_fins.cd0", "1", "zero-lift profile drag coefficient", [0.0, 1.0]; |p| p.fin.cd0),
        Key {
            name: "pectoral_fins.span_m",
            unit: "m",
            doc: "span of the pair tip to tip (when given by span)",
            bounds: [0.0, 20.0],
            open_low: true,
            dependent: false,
            get: |d| d.pectoral_fins.as_ref().and_then(|p| p.fin.span_m),
            set: |d, v| match d.pectoral_fins.as_mut().and_then(|p| p.fin.span_m.as_mut()) {
                Some(x) => {
                    *x = v;
                    true
                }
                None => false,
            },
        },
        Key {
            name: "pectoral_fins.area_m2",
            unit: "m²",
            doc: "planform area of the pair (when given by area)",
            bounds: [0.0, 100.0],
            open_low: true,
            dependent: false,
            get: |d| d.pectoral_fins.as_ref().and_then(|p| p.fin.area_m2),
            set: |d, v| match d
                .pectoral_fins
                .as_mut()
                .and_then(|p| p.fin.area_m2.as_mut())
            {
                Some(x) => {
                    *x = v;
                    true
                }
                None => false,
            },
        },
        pec!("pectoral_fins.hc_m.x", "m", "body-frame x of each fin's hydrodynamic centre", [-20.0, 20.0], dependent; |p| p.hc_m[0]),
        pec!("pectoral_fins.hc_m.y", "m", "|y| of each fin's hydrodynamic centre", [0.0, 20.0], open_low, dependent; |p| p.hc_m[1]),
        pec!("pectoral_fins.plate_cd", "1", "flat-plate drag coefficient on the projected area", [0.0, 3.0]; |p| p.plate_cd),
        pec!("pectoral_fins.collective_deg", "deg", "collective pitch command", [-45.0, 45.0]; |p| p.collective_deg),
        pec!("pectoral_fins.differential_deg", "deg", "differential pitch command", [-45.0, 45.0]; |p| p.differential_deg),
        k!("effects.skin_friction.scale", "1", "scale on the flat-plate skin friction law", [0.0, 10.0]; opt |d| d.effects.skin_friction => |e| e.scale),
        k!("effects.skin_friction.transition_re", "1", "laminar-turbulent transition Reynolds number", [1e4, 1e7]; opt |d| d.effects.skin_friction => |e| e.transition_re),
        k!("effects.body_sideslip_lift.cy_beta", "1/rad", "body side-force slope C_Yβ on (π/4)·l·h", [0.0, 10.0]; opt |d| d.effects.body_sideslip_lift => |e| e.cy_beta),
        k!("effects.body_sideslip_lift.x_cp_m", "m", "body-frame x of the side force's centre of pressure, on the body", [-20.0, 20.0], dependent; opt |d| d.effects.body_sideslip_lift => |e| e.x_cp_m),
        k!("effects.peduncle_drag.cd", "1", "cross-flow drag coefficient of the moving peduncle", [0.0, 5.0]; opt |d| d.effects.peduncle_drag => |e| e.cd),
        k!("effects.peduncle_drag.height_m", "m", "the peduncle's height, at most the body's", [0.0, 20.0], open_low, dependent; opt |d| d.effects.peduncle_drag => |e| e.height_m),
        k!("effects.lift_stall.stall_deg", "deg", "caudal fin stall angle, at the steady curve's maximum lift", [5.0, 45.0]; opt |d| d.effects.lift_stall => |e| e.stall_deg),
        k!("effects.tether.stiffness_n_m", "N/m", "tether stiffness", [0.0, 100.0]; opt |d| d.effects.tether => |e| e.stiffness_n_m),
        k!("effects.tether.damping_n_s_m", "N·s/m", "tether damping", [0.0, 100.0]; opt |d| d.effects.tether => |e| e.damping_n_s_m),
        k!("effects.tether.anchor_x_m", "m", "the dolly's line in the tank's x", [-100.0, 100.0]; opt |d| d.effects.tether => |e| e.anchor_x_m),
        k!("effects.tether.attach_x_m", "m", "body-frame x of the tether's attachment, on the body", [-20.0, 20.0], dependent; opt |d| d.effects.tether => |e| e.attach_x_m),
        k!("effects.tether.dolly_lag_s", "s", "the camera dolly's lag behind the swimmer along the tank", [0.0, 10.0]; opt |d| d.effects.tether => |e| e.dolly_lag_s),
        k!("effects.wave_drag.cw", "1", "wave drag coefficient at the surface on the frontal area", [0.0, 2.0]; opt |d| d.effects.wave_drag => |e| e.cw),
        k!("effects.wave_drag.depth_m", "m", "depth of the body's axis below the surface", [0.0, 100.0], open_low; opt |d| d.effects.wave_drag => |e| e.depth_m),
        k!("effects.ambient_current.x_m_s", "m/s", "uniform current along the tank's x", [-2.0, 2.0]; opt |d| d.effects.ambient_current => |e| e.x_m_s),
        k!("effects.ambient_current.y_m_s", "m/s", "uniform current along the tank's y", [-2.0, 2.0]; opt |d| d.effects.ambient_current => |e| e.y_m_s),
        k!("effects.tail_inertia.mass_kg", "kg", "the tail's mass with its lateral added mass, at most the body's mass with its own", [0.0, 1e4], open_low, dependent; opt |d| d.effects.tail_inertia => |e| e.mass_kg),
        k!("effects.tail_inertia.fin_mass_kg", "kg", "the caudal fin's mass with its plate's added mass normal to its chord, at most the body's", [0.0, 1e4], dependent; opt |d| d.effects.tail_inertia => |e| e.fin_mass_kg),
        k!("effects.body_reactive_thrust.height_m", "m", "the peduncle's height at its trailing edge, at most the body's", [0.0, 20.0], open_low, dependent; opt |d| d.effects.body_reactive_thrust => |e| e.height_m),
        k!("effects.body_reactive_thrust.scale", "1", "scale on the trailing edge's 2-D added mass", [0.0, 5.0]; opt |d| d.effects.body_reactive_thrust => |e| e.scale),
        k!("effects.unsteady_lift.lag_semichords", "1", "the fin's circulation lag in semichords travelled", [0.1, 20.0]; opt |d| d.effects.unsteady_lift => |e| e.lag_semichords),
        k!("effects.lift_stall.floor", "1", "the fin's potential lift kept once fully separated", [0.0, 0.9]; opt |d| d.effects.lift_stall => |e| e.floor),
        k!("effects.lift_stall.lag_semichords", "1", "the fin's separation lag in semichords travelled", [0.5, 20.0]; opt |d| d.effects.lift_stall => |e| e.lag_semichords),
    ]
}

/// What a key takes where a design file does not give it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KeyDefault {
    /// The built-in design's value (`builtin:mcmastercarp`).
    Builtin(f64),
    /// The effect's documented default, taken when its `[effects.NAME]` section omits the key.
    Effect(f64),
    /// An effect's default that follows from the rest of the design by `rule`; `value` is the
    /// built-in design's.
    Derived {
        /// On the built-in design.
        value: f64,
        /// How it follows.
        rule: &'static str,
    },
    /// The built-in design has no such table (no value to show).
    Absent,
}

/// The default of `k`: read from the built-in design, or, for a catalog effect's key, from an
/// empty `[effects.NAME]` section added to the built-in design.
pub fn default_of(k: &Key) -> KeyDefault {
    let base = Design::mcmastercarp();
    if let Some(v) = k.get(&base) {
        return KeyDefault::Builtin(v);
    }
    let Some((section, _)) = k
        .name
        .strip_prefix("effects.")
        .and_then(|r| r.split_once('.'))
    else {
        return KeyDefault::Absent;
    };
    let text = format!(
        "{}\n[effects.{section}]\n",
        super::MCMASTERCARP_TOML.trim_end()
    );
    let Ok(d) = Design::parse_unresolved(&text, std::path::Path::new("<keys>")) else {
        return KeyDefault::Absent;
    };
    match (
        k.get(&d),
        super::effects::DERIVED_DEFAULTS
            .iter()
            .find(|(n, _)| *n == k.name),
    ) {
        (Some(value), Some((_, rule))) => KeyDefault::Derived { value, rule },
        (Some(v), None) => KeyDefault::Effect(v),
        (None, _) => KeyDefault::Absent,
    }
}

//! The design file: a swimmer's geometry, mass, fins, tail gains and fluid, in TOML with units
//! in the key names, validated with errors that name the file, the key, the value and the
//! allowed range.
//!
//! A value that can be derived from others is given once: a fin is given by its aspect ratio
//! and either its span or its area (all three is an error); the centre of mass follows from the
//! lumped masses, the centre of buoyancy and volume from the body profile, the root chord and
//! mean hydrodynamic chord from the planform. See `designs/swimmer/mcmastercarp.toml` for every key
//! with its meaning.

pub mod catalog;
mod effects;
mod inspect;
pub mod keys;
mod load;
mod lower;
mod validate;

pub use effects::{
    CurrentSpec, DERIVED_DEFAULTS, EffectsSpec, PeduncleSpec, ReactiveSpec, SideslipSpec,
    SkinFrictionSpec, StallSpec, TailInertiaSpec, TetherSpec, UnsteadySpec, WaveDragSpec,
};
pub use inspect::{FinReport, Inspection, registry_json};
pub use load::{load, load_text};

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The design of the thesis prototype (Table 4.1), built into the binary.
pub const MCMASTERCARP_TOML: &str = include_str!("../../designs/swimmer/mcmastercarp.toml");

/// The design format this version reads.
pub const FORMAT: &str = "caudal-design/1";

/// What went wrong with a design file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DesignError {
    /// The file could not be read.
    #[error("{path}: cannot read the design file: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// TOML syntax, a missing or unknown key, or a value of the wrong type.
    #[error("{path}: {message}")]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The TOML parser's message, with line and column.
        message: String,
    },
    /// A value outside its allowed range.
    #[error("{path}: key `{key}` = {value}: expected {expected}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Dotted key.
        key: String,
        /// The value given.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// Keys that contradict each other, or a physically impossible combination.
    #[error("{path}: {message}")]
    Contradiction {
        /// The file.
        path: PathBuf,
        /// What contradicts what.
        message: String,
    },
}

/// The keys of a fin table's planform (flattened into `[caudal_fin]` and `[pectoral_fins]`).
const FIN_KEYS: [&str; 10] = [
    "naca",
    "span_m",
    "area_m2",
    "aspect_ratio",
    "taper",
    "sweep_le_deg",
    "oswald",
    "section_lift_slope_per_rad",
    "lift_slope_scale",
    "cd0",
];

/// The fin tables and their own keys beside the planform's.
const FIN_TABLES: &[(&str, &[&str])] = &[
    ("caudal_fin", &["hc_x_m", "large_angle", "arc", "chain"]),
    (
        "pectoral_fins",
        &["hc_m", "plate_cd", "collective_deg", "differential_deg"],
    ),
];

/// Keys a design once had, with what took their place: an old design file gets told, not
/// just refused.
const REMOVED_KEYS: [(&str, &str); 1] = [(
    "cd90",
    "`effects.lift_stall.cd90` was removed when the stall became Øye's dynamic stall: the lift \
     kept once separated is `floor`, the separation's lag `lag_semichords`, and the separated \
     flow's normal force is `[caudal_fin.large_angle] k_v`",
)];

/// " (did you mean `x`?)" for the nearest of `known`, if one is near.
fn did_you_mean(given: &str, known: &[&str]) -> String {
    known
        .iter()
        .map(|k| (keys::edit_distance(k, given), *k))
        .filter(|(d, k)| *d <= 2.max(k.len() / 4))
        .min()
        .map_or(String::new(), |(_, k)| format!(" (did you mean `{k}`?)"))
}

/// The 1-based line of `key = ...` in table `[table]` of `text`, if found.
fn line_of(text: &str, table: &str, key: &str) -> Option<usize> {
    let mut inside = false;
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with('[') {
            inside = t == format!("[{table}]");
        } else if inside
            && t.strip_prefix(key)
                .is_some_and(|r| r.trim_start().starts_with('='))
        {
            return Some(i + 1);
        }
    }
    None
}

/// Fluid properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fluid {
    /// Density ρ (kg/m³), 500-2000.
    pub density_kg_m3: f64,
    /// Kinematic viscosity ν (m²/s), 1e-7 to 1e-3.
    pub kinematic_viscosity_m2_s: f64,
    /// Gravitational acceleration g (m/s², default 9.81), 0-30.
    #[serde(default = "default_g")]
    pub gravity_m_s2: f64,
}

fn default_g() -> f64 {
    9.81
}
fn default_slices() -> usize {
    400
}
fn default_true() -> bool {
    true
}
fn default_one() -> f64 {
    1.0
}
fn default_oswald() -> f64 {
    0.8
}
fn default_a0() -> f64 {
    2.0 * std::f64::consts::PI
}
fn default_phase() -> f64 {
    90.0
}
fn default_plate_cd() -> f64 {
    1.2
}

/// The body profile kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProfileKind {
    /// sqrt(1 − (2ξ−1)²).
    Ellipsoid,
    /// Piecewise linear through `station_x_frac`, `station_radius_frac`.
    Stations,
}

/// The body: elliptic sections along b x.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Overall length l (m), 0.01-20.
    pub length_m: f64,
    /// Body-frame x of the nose (m); O_b is marker 3 on the actuation module. In [0, l].
    pub nose_x_m: f64,
    /// Maximum width (girth) (m), > 0 and < l.
    pub max_width_m: f64,
    /// Maximum height (m), > 0 and < l.
    pub max_height_m: f64,
    /// Profile kind (default ellipsoid).
    #[serde(default = "default_profile")]
    pub profile: ProfileKind,
    /// Stations from the nose (0) to the tail (1), strictly increasing; with `stations`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station_x_frac: Option<Vec<f64>>,
    /// Local half-extent over the maximum at each station, in [0, 1] with maximum 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station_radius_frac: Option<Vec<f64>>,
    /// Slices for the mass, volume and added-mass integrals (default 400), 32-100000.
    #[serde(default = "default_slices")]
    pub slices: usize,
}

fn default_profile() -> ProfileKind {
    ProfileKind::Ellipsoid
}

/// A lumped point mass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointMassSpec {
    /// What it is (free text).
    #[serde(default)]
    pub name: String,
    /// Mass (kg), > 0.
    pub mass_kg: f64,
    /// Body-frame position (m).
    pub position_m: [f64; 3],
}

/// Mass properties.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Mass {
    /// Total mass m_b (kg), > 0.
    pub mass_kg: f64,
    /// Point masses (servos, ballast); the rest is spread over the body by volume.
    #[serde(default)]
    pub points: Vec<PointMassSpec>,
}

/// Added-mass options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AddedMassSpec {
    /// Apply the equivalent-spheroid end correction to strip theory (default true).
    #[serde(default = "default_true")]
    pub end_correction: bool,
    /// Scale on the added mass per axis (surge, sway, heave, roll, pitch, yaw) (default 1),
    /// each in [0, 10]; a coupling term is scaled by the geometric mean of its two axes.
    #[serde(default = "default_scale6")]
    pub scale: [f64; 6],
}

fn default_scale6() -> [f64; 6] {
    [1.0; 6]
}

impl Default for AddedMassSpec {
    fn default() -> Self {
        Self {
            end_correction: true,
            scale: [1.0; 6],
        }
    }
}

/// Body drag coefficient scales (1 = the thesis model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSpec {
    /// Scale on the cross-flow (sway, yaw, heave, pitch) section drag, [0, 100].
    #[serde(default = "default_one")]
    pub lateral_scale: f64,
    /// Scale on the axial drag, [0, 100].
    #[serde(default = "default_one")]
    pub axial_scale: f64,
    /// Scale on the sway and yaw cross-flow drag of the hull's slices aft of the tail plate,
    /// [0, 10]: 1 treats them as the rigid body's (the thesis); 0 as the tail's, which they are
    /// on a robot whose tail plate swings the peduncle (their drag then belongs to
    /// `peduncle_drag`).
    #[serde(default = "default_one")]
    pub aft_scale: f64,
}

impl Default for DragSpec {
    fn default() -> Self {
        Self {
            lateral_scale: 1.0,
            axial_scale: 1.0,
            aft_scale: 1.0,
        }
    }
}

/// The tail: where the tail plate is, the transmission's gains, and the default command.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tail {
    /// Body-frame x of the tail plate (m), behind O_b and ahead of the fin.
    pub plate_x_m: f64,
    /// Transmission kind: `linear` (thesis section 3.6.2, default) or `volterra` (identified,
    /// section 5.3, from `volterra_pitch` and `volterra_heave`).
    #[serde(default)]
    pub transmission: TransmissionKind,
    /// With `volterra`: the θ_TP → θ_CF series, a volterra.json of `caudal identify volterra`
    /// (path relative to the design file).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volterra_pitch: Option<String>,
    /// With `volterra`: the θ_TP → h_CF series.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub volterra_heave: Option<String>,
    /// Pitch/heave ratio κ = Θ_To/(H_To/L_t), [0, 10].
    pub pitch_heave_ratio: f64,
    /// Phase by which fin pitch leads heave (deg, default 90), [-180, 180].
    #[serde(default = "default_phase")]
    pub pitch_phase_deg: f64,
    /// Static fin pitch per unit tail plate bias (default 1: a rigid tail), [-5, 5].
    #[serde(default = "default_one")]
    pub pitch_bias_gain: f64,
    /// Default tail beat frequency (Hz), [0, 20].
    pub freq_hz: f64,
    /// Default tail plate amplitude (deg), [0, 80].
    pub amp_deg: f64,
    /// Default tail plate bias (deg, default 0), [-80, 80].
    #[serde(default)]
    pub bias_deg: f64,
}

/// How the tail plate drives the fin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TransmissionKind {
    /// The linear transmission of thesis section 3.6.2.
    #[default]
    Linear,
    /// The identified Volterra series of section 5.3.
    Volterra,
}

/// A lifting surface's planform and section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FinSpec {
    /// NACA 4-digit symmetric section, e.g. "0030".
    pub naca: String,
    /// Full span tip to tip (m); give this or `area_m2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub span_m: Option<f64>,
    /// Planform area of the full span (m²); give this or `span_m`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub area_m2: Option<f64>,
    /// Aspect ratio b²/S, [0.5, 30].
    pub aspect_ratio: f64,
    /// Taper ratio c_t/c_r, [0, 1].
    pub taper: f64,
    /// Leading-edge sweep (deg), [-10, 70].
    pub sweep_le_deg: f64,
    /// Oswald efficiency factor (default 0.8), (0, 1].
    #[serde(default = "default_oswald")]
    pub oswald: f64,
    /// Section lift-curve slope a0 (per rad, default 2π), [1, 7].
    #[serde(default = "default_a0")]
    pub section_lift_slope_per_rad: f64,
    /// Scale on the finite-wing lift slope (default 1), [0, 2].
    #[serde(default = "default_one")]
    pub lift_slope_scale: f64,
    /// Zero-lift profile drag coefficient (default 0: skin friction omitted, eq. 3.38), [0, 1].
    #[serde(default)]
    pub cd0: f64,
}

/// The caudal fin: its planform and the body-frame x of its hydrodynamic centre.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaudalFinSpec {
    /// Planform and section.
    #[serde(flatten)]
    pub fin: FinSpec,
    /// Body-frame x of the mean hydrodynamic centre (m), behind the tail plate.
    pub hc_x_m: f64,
    /// `[caudal_fin.large_angle]`: the fin's lift by the large-angle law instead of the thesis'
    /// linear one (see `model::caudal_fin::LargeAngle`); absent, the thesis' law.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub large_angle: Option<LargeAngleSpec>,
    /// The fin's hydrodynamic centre carried on an arc of the tail's length about the tail
    /// plate's pivot, so that it also moves along x as it heaves (see
    /// `model::caudal_fin::FinArc`); false, the thesis' straight heave at a fixed x.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub arc: bool,
    /// In replays of recorded runs whose markers give the tail's two links (the tail plate's
    /// and the fin's), the fin's centre at its place on that chain, moving with it (see
    /// `model::tail`); it replaces the arc there. The batch runners' transmissions have no
    /// chain: it changes fits, diagnoses and transfer checks, not free simulations.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub chain: bool,
}

/// `[caudal_fin.large_angle]`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LargeAngleSpec {
    /// The cross-flow normal force coefficient K_v (Polhamus' vortex lift), the broadside
    /// plate's (default 1.2, Hoerner's finite plate), [0, 3].
    #[serde(default = "default_k_v")]
    pub k_v: f64,
}

fn default_k_v() -> f64 {
    1.2
}

/// The pectoral fin pair.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PectoralFinSpec {
    /// Planform of the pair (span tip to tip) and section.
    #[serde(flatten)]
    pub fin: FinSpec,
    /// Body-frame (x, |y|) of each fin's hydrodynamic centre (m).
    pub hc_m: [f64; 2],
    /// Flat-plate drag coefficient on the projected area (default 1.2, Hoerner), [0, 3].
    #[serde(default = "default_plate_cd")]
    pub plate_cd: f64,
    /// Default collective pitch (deg, nose up), [-45, 45].
    #[serde(default)]
    pub collective_deg: f64,
    /// Default differential pitch (deg, right fin +), [-45, 45].
    #[serde(default)]
    pub differential_deg: f64,
}

/// Marker stations for runs written from simulations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Markers {
    /// Undeformed body-frame x of markers 1..8 (m), decreasing; marker 3 is O_b (0).
    pub body_x_m: Vec<f64>,
}

/// `[calibration]`: the frozen discrepancy a calibrating `caudal diagnose` wrote beside the
/// design (a `caudal-discrepancy/1` file), which later diagnoses from this design use.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    /// The discrepancy file, relative to the design file's folder or absolute (read as
    /// absolute once loaded).
    pub discrepancy: String,
}

/// The tail servo: the torque and rate it can give the tail plate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Servo {
    /// What it is (free text).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub model: Option<String>,
    /// Torque it can hold (N·m), (0, 100].
    pub torque_limit_n_m: f64,
    /// Rate it can turn the tail plate at (rad/s), (0, 100].
    pub rate_limit_rad_s: f64,
}

/// A swimmer design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// `"caudal-design/1"`.
    pub format: String,
    /// Design name.
    pub name: String,
    /// Fluid.
    pub fluid: Fluid,
    /// Body.
    pub body: Body,
    /// Mass.
    pub mass: Mass,
    /// Added-mass options.
    #[serde(default)]
    pub added_mass: AddedMassSpec,
    /// Drag scales.
    #[serde(default)]
    pub drag: DragSpec,
    /// Tail.
    pub tail: Tail,
    /// Caudal fin.
    pub caudal_fin: CaudalFinSpec,
    /// Pectoral fins (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pectoral_fins: Option<PectoralFinSpec>,
    /// Markers (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub markers: Option<Markers>,
    /// The tail servo's limits (optional): what `caudal optimize` holds a design to.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub servo: Option<Servo>,
    /// The effect catalog's terms it enables (none by default).
    #[serde(default, skip_serializing_if = "EffectsSpec::is_empty")]
    pub effects: EffectsSpec,
    /// What `caudal diagnose` calibrated it with (optional): its frozen discrepancy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<Calibration>,
    /// The identified transmission, loaded from the `[tail]` volterra files by `parse`.
    #[serde(skip)]
    pub volterra: Option<Box<crate::model::caudal_fin::VolterraTransmission>>,
}

impl Design {
    /// The embedded McMasterCarp design.
    pub fn mcmastercarp() -> Self {
        Self::parse(
            MCMASTERCARP_TOML,
            Path::new("<embedded designs/swimmer/mcmastercarp.toml>"),
        )
        .expect("the embedded design is valid (checked by tests)")
    }

    /// Parses and validates design text; `origin` names it in errors. Reads no file: a design
    /// whose `[tail]` names Volterra series files is read with [`load`] or `load_text`.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, DesignError> {
        let d = Self::parse_unresolved(text, origin)?;
        d.validate(origin)?;
        Ok(d)
    }

    /// Parses design text into the schema without validating it or reading the files it
    /// names.
    pub fn parse_unresolved(text: &str, origin: &Path) -> Result<Self, DesignError> {
        let syntax = |message: String| DesignError::Syntax {
            path: origin.to_path_buf(),
            message,
        };
        // The fin tables flatten a shared planform, where serde cannot refuse unknown keys:
        // they are checked here first, so a typo is named rather than reported as a missing
        // key.
        if let Ok(table) = text.parse::<toml::Table>() {
            for (name, extra) in FIN_TABLES {
                let Some(toml::Value::Table(t)) = table.get(*name) else {
                    continue;
                };
                for k in t.keys() {
                    if !FIN_KEYS.contains(&k.as_str()) && !extra.contains(&k.as_str()) {
                        let known: Vec<&str> =
                            FIN_KEYS.iter().chain(extra.iter()).copied().collect();
                        return Err(syntax(format!(
                            "{}unknown key `{name}.{k}`{}; the keys of [{name}] are {}",
                            line_of(text, name, k).map_or(String::new(), |l| format!("line {l}: ")),
                            did_you_mean(k, &known),
                            known.join(", ")
                        )));
                    }
                }
            }
            // A derived default stands in for a left-out key, so `nan` may not stand for one.
            for (key, _) in DERIVED_DEFAULTS {
                let mut parts = key.split('.').skip(1);
                let (Some(section), Some(field)) = (parts.next(), parts.next()) else {
                    continue;
                };
                let v = table
                    .get("effects")
                    .and_then(|e| e.get(section))
                    .and_then(|t| t.get(field));
                if let Some(toml::Value::Float(x)) = v
                    && x.is_nan()
                {
                    return Err(DesignError::Invalid {
                        path: origin.to_path_buf(),
                        key: key.to_string(),
                        value: "nan".into(),
                        expected: "a number (or leave the key out for its default)".into(),
                    });
                }
            }
        }
        let mut d: Design = toml::from_str(text).map_err(|e| {
            let mut m = e.to_string().trim_end().to_string();
            // serde's "unknown field `x`, expected one of `a`, `b`": add the nearest.
            if let Some(rest) = m.split("unknown field `").nth(1)
                && let Some((field, tail)) = rest.split_once('`')
            {
                let known: Vec<&str> = tail.split('`').skip(1).step_by(2).collect();
                match REMOVED_KEYS.iter().find(|(k, _)| *k == field) {
                    Some((_, why)) => m.push_str(&format!(" ({why})")),
                    None => m.push_str(&did_you_mean(field, &known)),
                }
            }
            syntax(m)
        })?;
        d.fill_derived_defaults();
        Ok(d)
    }

    /// Writes the design as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a design serialises")
    }
}

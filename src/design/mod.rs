//! The design file: a swimmer's geometry, mass, fins, tail gains and fluid, in TOML with units
//! in the key names, validated with errors that name the file, the key, the value and the
//! allowed range.
//!
//! A value that can be derived from others is given once: a fin is given by its aspect ratio
//! and either its span or its area (all three is an error); the centre of mass follows from the
//! lumped masses, the centre of buoyancy and volume from the body profile, the root chord and
//! mean hydrodynamic chord from the planform. See `designs/mcmastercarp.toml` for every key
//! with its meaning.

use crate::model::added_mass::{AddedMass, LambCoefficients, equivalent_spheroid};
use crate::model::caudal_fin::{CaudalFin, LinearTransmission, TailCommand, Transmission};
use crate::model::drag::BodyDrag;
use crate::model::hull::{Hull, Profile};
use crate::model::hydrostatics::Hydrostatics;
use crate::model::lifting_surface::{Naca4, Planform};
use crate::model::pectoral_fin::{PectoralCommand, PectoralFins};
use crate::model::rigid_body::{MassProperties, PointMass};
use crate::model::swimmer::{Inputs, Swimmer};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The design of the thesis prototype (Table 4.1), built into the binary.
pub const MCMASTERCARP_TOML: &str = include_str!("../../designs/mcmastercarp.toml");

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
}

impl Default for DragSpec {
    fn default() -> Self {
        Self {
            lateral_scale: 1.0,
            axial_scale: 1.0,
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
    #[serde(default = "default_transmission")]
    pub transmission: String,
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

fn default_transmission() -> String {
    "linear".to_string()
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
    /// The identified transmission, loaded from the `[tail]` volterra files by `parse`.
    #[serde(skip)]
    pub volterra: Option<Box<crate::model::caudal_fin::VolterraTransmission>>,
}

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

struct Checker<'a> {
    path: &'a Path,
}

impl Checker<'_> {
    fn range(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), DesignError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(key, v, format!("a number in [{lo}, {hi}]")))
        }
    }

    fn open_low(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), DesignError> {
        if v.is_finite() && v > lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(key, v, format!("a number in ({lo}, {hi}]")))
        }
    }

    fn invalid(&self, key: &str, v: impl std::fmt::Display, expected: String) -> DesignError {
        DesignError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            value: v.to_string(),
            expected,
        }
    }

    fn contradiction(&self, message: String) -> DesignError {
        DesignError::Contradiction {
            path: self.path.to_path_buf(),
            message,
        }
    }

    fn fin(&self, table: &str, f: &FinSpec) -> Result<Planform, DesignError> {
        if Naca4::parse(&f.naca).is_none() {
            return Err(self.invalid(
                &format!("{table}.naca"),
                format!("\"{}\"", f.naca),
                "a symmetric NACA 4-digit section \"00tt\" with tt in 01..99".into(),
            ));
        }
        self.range(&format!("{table}.aspect_ratio"), f.aspect_ratio, 0.5, 30.0)?;
        self.range(&format!("{table}.taper"), f.taper, 0.0, 1.0)?;
        self.range(
            &format!("{table}.sweep_le_deg"),
            f.sweep_le_deg,
            -10.0,
            70.0,
        )?;
        self.open_low(&format!("{table}.oswald"), f.oswald, 0.0, 1.0)?;
        self.range(
            &format!("{table}.section_lift_slope_per_rad"),
            f.section_lift_slope_per_rad,
            1.0,
            7.0,
        )?;
        self.range(
            &format!("{table}.lift_slope_scale"),
            f.lift_slope_scale,
            0.0,
            2.0,
        )?;
        self.range(&format!("{table}.cd0"), f.cd0, 0.0, 1.0)?;
        let sweep = f.sweep_le_deg.to_radians();
        match (f.span_m, f.area_m2) {
            (Some(_), Some(_)) => Err(self.contradiction(format!(
                "[{table}] gives both span_m and area_m2 with aspect_ratio: the three are tied by \
                 AR = b²/S, so give aspect_ratio and one of span_m or area_m2"
            ))),
            (None, None) => Err(self.contradiction(format!(
                "[{table}] needs span_m or area_m2 (with aspect_ratio)"
            ))),
            (Some(b), None) => {
                self.open_low(&format!("{table}.span_m"), b, 0.0, 20.0)?;
                Ok(Planform::from_span(b, f.aspect_ratio, f.taper, sweep))
            }
            (None, Some(s)) => {
                self.open_low(&format!("{table}.area_m2"), s, 0.0, 100.0)?;
                Ok(Planform::from_area(s, f.aspect_ratio, f.taper, sweep))
            }
        }
    }
}

impl Design {
    /// Reads and validates a design file.
    pub fn load(path: &Path) -> Result<Self, DesignError> {
        let text = std::fs::read_to_string(path).map_err(|source| DesignError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// The embedded McMasterCarp design.
    pub fn mcmastercarp() -> Self {
        Self::parse(
            MCMASTERCARP_TOML,
            Path::new("<embedded designs/mcmastercarp.toml>"),
        )
        .expect("the embedded design is valid (checked by tests)")
    }

    /// Parses and validates design text; `origin` names it in errors.
    pub fn parse(text: &str, origin: &Path) -> Result<Self, DesignError> {
        let mut d: Design = toml::from_str(text).map_err(|e| DesignError::Syntax {
            path: origin.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        d.load_volterra(origin)?;
        d.validate(origin)?;
        Ok(d)
    }

    /// Resolves the `[tail]` volterra paths against the design file's folder (rewriting them
    /// as absolute paths, so the design can be written out and read back anywhere) and loads
    /// the series.
    fn load_volterra(&mut self, origin: &Path) -> Result<(), DesignError> {
        let c = Checker { path: origin };
        if self.tail.transmission != "volterra" {
            return Ok(());
        }
        let base = origin.parent().unwrap_or(Path::new("."));
        let load = |key: &str,
                    slot: &mut Option<String>,
                    output: &str|
         -> Result<crate::model::caudal_fin::VolterraKernel, DesignError> {
            let Some(p) = slot.clone() else {
                return Err(c.contradiction(format!("[tail] transmission = \"volterra\" needs `tail.{key}`, a volterra.json from `caudal identify volterra`")));
            };
            let path = if Path::new(&p).is_absolute() {
                PathBuf::from(&p)
            } else {
                base.join(&p)
            };
            let text = std::fs::read_to_string(&path).map_err(|source| DesignError::Io {
                path: path.clone(),
                source,
            })?;
            let v: serde_json::Value =
                serde_json::from_str(&text).map_err(|e| DesignError::Syntax {
                    path: path.clone(),
                    message: e.to_string(),
                })?;
            let model = v.get("model").cloned().unwrap_or(v);
            let m: crate::ident::volterra::Volterra =
                serde_json::from_value(model).map_err(|e| DesignError::Syntax {
                    path: path.clone(),
                    message: format!("not a Volterra series: {e}"),
                })?;
            if m.input != "theta_tp_rad" || m.output != output {
                return Err(c.invalid(
                    &format!("tail.{key}"),
                    format!("a series {} -> {}", m.input, m.output),
                    format!("a series theta_tp_rad -> {output}"),
                ));
            }
            if m.lags > crate::model::caudal_fin::MAX_LAGS
                || !(m.sample_period_s.is_finite() && m.sample_period_s > 0.0)
                || m.terms.len() != m.coefficients.len()
                || m.terms.iter().flatten().any(|&i| i >= m.lags)
            {
                return Err(c.invalid(
                    &format!("tail.{key}"),
                    path.display(),
                    format!(
                        "a consistent series with at most {} lags",
                        crate::model::caudal_fin::MAX_LAGS
                    ),
                ));
            }
            *slot = Some(
                std::fs::canonicalize(&path)
                    .unwrap_or(path)
                    .display()
                    .to_string(),
            );
            Ok(m.kernel())
        };
        let mut pitch_path = self.tail.volterra_pitch.clone();
        let mut heave_path = self.tail.volterra_heave.clone();
        let pitch = load("volterra_pitch", &mut pitch_path, "theta_cf_rad")?;
        let heave = load("volterra_heave", &mut heave_path, "h_cf_m")?;
        self.tail.volterra_pitch = pitch_path;
        self.tail.volterra_heave = heave_path;
        let x7 = self.markers.as_ref().map(|m| m.body_x_m[6]).ok_or_else(|| c.contradiction("[tail] transmission = \"volterra\" needs [markers] body_x_m: the series give h_CF at marker 7".into()))?;
        self.volterra = Some(Box::new(crate::model::caudal_fin::VolterraTransmission {
            pitch,
            heave,
            marker7_to_hc_m: self.caudal_fin.hc_x_m - x7,
        }));
        Ok(())
    }

    /// Writes the design as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a design serialises")
    }

    /// Checks every range and cross-key constraint; `origin` names the file in errors.
    pub fn validate(&self, origin: &Path) -> Result<(), DesignError> {
        let c = Checker { path: origin };
        if self.format != FORMAT {
            return Err(c.invalid(
                "format",
                format!("\"{}\"", self.format),
                format!("\"{FORMAT}\""),
            ));
        }
        c.range(
            "fluid.density_kg_m3",
            self.fluid.density_kg_m3,
            500.0,
            2000.0,
        )?;
        c.range(
            "fluid.kinematic_viscosity_m2_s",
            self.fluid.kinematic_viscosity_m2_s,
            1e-7,
            1e-3,
        )?;
        c.range("fluid.gravity_m_s2", self.fluid.gravity_m_s2, 0.0, 30.0)?;
        let b = &self.body;
        c.range("body.length_m", b.length_m, 0.01, 20.0)?;
        c.range("body.nose_x_m", b.nose_x_m, 0.0, b.length_m)?;
        c.open_low("body.max_width_m", b.max_width_m, 0.0, b.length_m)?;
        c.open_low("body.max_height_m", b.max_height_m, 0.0, b.length_m)?;
        if !(32..=100_000).contains(&b.slices) {
            return Err(c.invalid("body.slices", b.slices, "an integer in [32, 100000]".into()));
        }
        match b.profile {
            ProfileKind::Ellipsoid => {
                if b.station_x_frac.is_some() || b.station_radius_frac.is_some() {
                    return Err(c.contradiction(
                        "[body] profile = \"ellipsoid\" takes no station_x_frac or \
                         station_radius_frac (use profile = \"stations\")"
                            .into(),
                    ));
                }
            }
            ProfileKind::Stations => {
                let (Some(x), Some(r)) = (&b.station_x_frac, &b.station_radius_frac) else {
                    return Err(c.contradiction(
                        "[body] profile = \"stations\" needs station_x_frac and \
                         station_radius_frac"
                            .into(),
                    ));
                };
                if x.len() != r.len() || x.len() < 2 {
                    return Err(c.contradiction(format!(
                        "[body] station_x_frac has {} values and station_radius_frac {}: they \
                         need the same length, at least 2",
                        x.len(),
                        r.len()
                    )));
                }
                if x[0] != 0.0 || x[x.len() - 1] != 1.0 || x.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(c.invalid(
                        "body.station_x_frac",
                        format!("{x:?}"),
                        "strictly increasing values from 0 to 1".into(),
                    ));
                }
                for (k, &f) in r.iter().enumerate() {
                    c.range(&format!("body.station_radius_frac[{k}]"), f, 0.0, 1.0)?;
                }
                let max = r.iter().copied().fold(0.0, f64::max);
                if (max - 1.0).abs() > 1e-9 {
                    return Err(c.contradiction(format!(
                        "[body] station_radius_frac peaks at {max}, but it is a fraction of \
                         max_width_m and max_height_m, so its maximum must be 1"
                    )));
                }
            }
        }
        c.open_low("mass.mass_kg", self.mass.mass_kg, 0.0, 1e4)?;
        for (k, p) in self.mass.points.iter().enumerate() {
            c.open_low(&format!("mass.points[{k}].mass_kg"), p.mass_kg, 0.0, 1e4)?;
            for (a, &x) in p.position_m.iter().enumerate() {
                c.range(
                    &format!("mass.points[{k}].position_m[{a}]"),
                    x,
                    -b.length_m,
                    b.length_m,
                )?;
            }
        }
        let pts: f64 = self.mass.points.iter().map(|p| p.mass_kg).sum();
        if pts >= self.mass.mass_kg {
            return Err(c.contradiction(format!(
                "[mass] the point masses weigh {pts} kg, not less than mass_kg = {}: nothing is \
                 left for the body material",
                self.mass.mass_kg
            )));
        }
        for (k, &s) in self.added_mass.scale.iter().enumerate() {
            c.range(&format!("added_mass.scale[{k}]"), s, 0.0, 10.0)?;
        }
        c.range("drag.lateral_scale", self.drag.lateral_scale, 0.0, 100.0)?;
        c.range("drag.axial_scale", self.drag.axial_scale, 0.0, 100.0)?;
        let t = &self.tail;
        let tail_end = b.nose_x_m - b.length_m;
        c.range("tail.plate_x_m", t.plate_x_m, tail_end, 0.0)?;
        if t.transmission != "linear" && t.transmission != "volterra" {
            return Err(c.invalid(
                "tail.transmission",
                format!("\"{}\"", t.transmission),
                "\"linear\" or \"volterra\"".into(),
            ));
        }
        if t.transmission == "volterra" && self.volterra.is_none() {
            return Err(c.contradiction("[tail] transmission = \"volterra\": the series are not loaded (read the design with Design::load or parse)".into()));
        }
        c.range("tail.pitch_heave_ratio", t.pitch_heave_ratio, 0.0, 10.0)?;
        c.range("tail.pitch_phase_deg", t.pitch_phase_deg, -180.0, 180.0)?;
        c.range("tail.pitch_bias_gain", t.pitch_bias_gain, -5.0, 5.0)?;
        c.range("tail.freq_hz", t.freq_hz, 0.0, 20.0)?;
        c.range("tail.amp_deg", t.amp_deg, 0.0, 80.0)?;
        c.range("tail.bias_deg", t.bias_deg, -80.0, 80.0)?;
        c.fin("caudal_fin", &self.caudal_fin.fin)?;
        let x = self.caudal_fin.hc_x_m;
        if !(x.is_finite() && x < t.plate_x_m && x >= tail_end - b.length_m) {
            return Err(c.invalid(
                "caudal_fin.hc_x_m",
                x,
                format!(
                    "a station behind tail.plate_x_m = {} and within a body length of the tail \
                     end",
                    t.plate_x_m
                ),
            ));
        }
        if let Some(p) = &self.pectoral_fins {
            c.fin("pectoral_fins", &p.fin)?;
            c.range("pectoral_fins.hc_m[0]", p.hc_m[0], tail_end, b.nose_x_m)?;
            c.open_low("pectoral_fins.hc_m[1]", p.hc_m[1], 0.0, b.length_m)?;
            c.range("pectoral_fins.plate_cd", p.plate_cd, 0.0, 3.0)?;
            c.range(
                "pectoral_fins.collective_deg",
                p.collective_deg,
                -45.0,
                45.0,
            )?;
            c.range(
                "pectoral_fins.differential_deg",
                p.differential_deg,
                -45.0,
                45.0,
            )?;
        }
        if let Some(m) = &self.markers {
            if m.body_x_m.len() != 8 {
                return Err(c.invalid(
                    "markers.body_x_m",
                    format!("{} values", m.body_x_m.len()),
                    "8 values (markers 1..8)".into(),
                ));
            }
            if m.body_x_m.windows(2).any(|w| w[1] >= w[0]) || m.body_x_m[2] != 0.0 {
                return Err(c.invalid(
                    "markers.body_x_m",
                    format!("{:?}", m.body_x_m),
                    "strictly decreasing stations with marker 3 at 0 (O_b)".into(),
                ));
            }
        }
        // The physics must assemble: an apparent mass matrix that is positive definite.
        let Some(sw) = self.swimmer_unchecked() else {
            return Err(c.contradiction(
                "the apparent mass matrix (rigid body plus added mass) is not positive definite; \
                 check mass, points and added_mass.scale"
                    .into(),
            ));
        };
        sw.transmission
            .check(&self.default_inputs().tail, self.tail_length_m())
            .map_err(|m| c.contradiction(format!("[tail] {m}")))?;
        Ok(())
    }

    /// The body as slices.
    pub fn hull(&self) -> Hull {
        let b = &self.body;
        let profile = match b.profile {
            ProfileKind::Ellipsoid => Profile::Ellipsoid,
            ProfileKind::Stations => Profile::Stations {
                x_frac: b.station_x_frac.clone().unwrap_or_default(),
                radius_frac: b.station_radius_frac.clone().unwrap_or_default(),
            },
        };
        Hull::new(
            b.length_m,
            b.nose_x_m,
            b.max_width_m,
            b.max_height_m,
            &profile,
            b.slices,
        )
    }

    fn planform(f: &FinSpec) -> Planform {
        let sweep = f.sweep_le_deg.to_radians();
        match (f.span_m, f.area_m2) {
            (Some(b), _) => Planform::from_span(b, f.aspect_ratio, f.taper, sweep),
            (None, Some(s)) => Planform::from_area(s, f.aspect_ratio, f.taper, sweep),
            (None, None) => Planform::from_span(f64::NAN, f.aspect_ratio, f.taper, sweep),
        }
    }

    /// Caudal fin planform.
    pub fn caudal_planform(&self) -> Planform {
        Self::planform(&self.caudal_fin.fin)
    }

    /// Tail length L_t from the tail plate to the fin's hydrodynamic centre (m).
    pub fn tail_length_m(&self) -> f64 {
        self.tail.plate_x_m - self.caudal_fin.hc_x_m
    }

    /// The design's default commands.
    pub fn default_inputs(&self) -> Inputs {
        Inputs {
            tail: TailCommand {
                freq_hz: self.tail.freq_hz,
                amp_rad: self.tail.amp_deg.to_radians(),
                bias_rad: self.tail.bias_deg.to_radians(),
            },
            pectoral: self
                .pectoral_fins
                .as_ref()
                .map(|p| PectoralCommand {
                    collective_rad: p.collective_deg.to_radians(),
                    differential_rad: p.differential_deg.to_radians(),
                })
                .unwrap_or_default(),
        }
    }

    fn mass_properties(&self, hull: &Hull) -> Option<MassProperties> {
        let points: Vec<PointMass> = self
            .mass
            .points
            .iter()
            .map(|p| PointMass {
                mass_kg: p.mass_kg,
                position_m: p.position_m,
            })
            .collect();
        MassProperties::from_lumped_masses(hull, self.mass.mass_kg, &points)
    }

    fn added_mass(&self, hull: &Hull) -> AddedMass {
        let mut am = AddedMass::from_strip_theory(
            hull,
            self.fluid.density_kg_m3,
            self.added_mass.end_correction,
        );
        let s = self.added_mass.scale;
        for (i, row) in am.m.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v *= (s[i] * s[j]).sqrt();
            }
        }
        am
    }

    /// The swimmer with every constant the step needs precomputed.
    pub fn swimmer(&self) -> Swimmer {
        self.swimmer_unchecked()
            .expect("a validated design assembles (validate() checks this)")
    }

    fn swimmer_unchecked(&self) -> Option<Swimmer> {
        let hull = self.hull();
        let rho = self.fluid.density_kg_m3;
        let mass = self.mass_properties(&hull)?;
        let added = self.added_mass(&hull);
        let hydro = Hydrostatics {
            weight_n: mass.mass_kg * self.fluid.gravity_m_s2,
            buoyancy_n: rho * hull.volume_m3() * self.fluid.gravity_m_s2,
            com_m: mass.com_m,
            cob_m: hull.centre_of_buoyancy_m(),
        };
        let drag = BodyDrag::from_hull(&hull, rho, self.drag.lateral_scale, self.drag.axial_scale);
        let cf = &self.caudal_fin.fin;
        let cp = self.caudal_planform();
        let caudal = CaudalFin {
            x_m: self.caudal_fin.hc_x_m,
            half_rho_s: 0.5 * rho * cp.area_m2,
            lift_slope_per_rad: cp.lift_slope_per_rad(cf.section_lift_slope_per_rad)
                * cf.lift_slope_scale,
            aspect_ratio: cp.aspect_ratio,
            oswald: cf.oswald,
            cd0: cf.cd0,
        };
        let transmission = match &self.volterra {
            Some(v) if self.tail.transmission == "volterra" => Transmission::Volterra(v.clone()),
            _ => Transmission::Linear(LinearTransmission::new(
                self.tail_length_m(),
                self.tail.pitch_heave_ratio,
                self.tail.pitch_phase_deg.to_radians(),
                self.tail.pitch_bias_gain,
            )),
        };
        let pectoral = self.pectoral_fins.as_ref().map(|p| {
            let pf = Self::planform(&p.fin);
            PectoralFins {
                x_m: p.hc_m[0],
                y_m: p.hc_m[1],
                half_rho_s_each: 0.5 * rho * pf.area_m2 / 2.0,
                lift_slope_per_rad: pf.lift_slope_per_rad(p.fin.section_lift_slope_per_rad)
                    * p.fin.lift_slope_scale,
                aspect_ratio: pf.aspect_ratio,
                oswald: p.fin.oswald,
                plate_cd: p.plate_cd,
                cd0: p.fin.cd0,
            }
        });
        Swimmer::new(
            mass,
            added,
            hydro,
            drag,
            caudal,
            transmission,
            pectoral,
            self.body.length_m,
            self.fluid.kinematic_viscosity_m2_s,
        )
    }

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

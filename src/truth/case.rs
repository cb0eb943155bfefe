//! Truth case files (`caudal-truth/1`): which swimmer, which effects at which magnitudes,
//! which runs, and how the rig measures them. Every key is checked: an unknown key or effect
//! is an error naming it (a misspelt magnitude would otherwise silently do nothing).
//!
//! ```toml
//! format = "caudal-truth/1"
//! design = "mcmastercarp"      # the built-in design, or a design file relative to this one
//! seed = 1                     # `--seed` overrides
//! frames = false               # also write PNG frames
//!
//! [measurement]                # all optional; the defaults are the thesis rig's
//! position_noise_m = 3.0e-4
//! heading_noise_rad = 6.0e-3
//! tail_noise_rad = 1.3e-2
//! pixel_noise_px = 0.3
//! drop_rate = 0.01
//!
//! [pilot]
//! reaction_s = 0.35
//! irregularity = 0.03
//! heading_hold = true
//!
//! [tank]                       # the tank's own baseline
//! kutta_fin = false            # true: no Munk couple on the fin plate (below)
//! tail_stiffness_scale = 1.0   # the silicone joints' stiffness times this, [0.01, 100]
//!
//! [effects.tether]             # any of the catalog's ten names
//! stiffness_n_m = 0.3
//!
//! [[run]]
//! name = "run-01"
//! kind = "straight"            # straight | turn | sweep
//! swim_s = 14.0
//! coast_s = 5.0
//! freq_hz = 0.85               # a sweep takes [low, high]
//! amp_deg = 17.0
//! start = [0.30, 0.25, 90.0]   # i x, i y (m) and heading (deg)
//! # turn: bias_deg = 25.0 (positive to port), turn_at_s = 3.0, turn_deg = 180.0
//! ```
//!
//! `kutta_fin` (`TankEffects::kutta_fin`): by default the fin plate's added mass carries its
//! Kirchhoff terms like every other link's, so the plate's Munk couple acts on top of the fin's
//! lift at its hydrodynamic centre, which counts the lift's moment twice. `true` leaves that added mass to the
//! accelerations, as the Kutta condition does (Theodorsen 1935). The default stays until the
//! recoveries, measured on the default, are measured again.
//!
//! `tail_stiffness_scale` (`TankEffects::tail_stiffness_scale`): the peduncle's and the fin
//! root's silicone joints (`PEDUNCLE_STIFFNESS`, `FIN_STIFFNESS`, both assumptions) with their
//! Maxwell arms scaled by it, their damping kept at the same fraction of critical. At 30 the
//! fin pitches with the tail plate, as a robot whose silicone joints are swapped for rigid
//! ones would, so a lab can ask what of a recovery the compliance is responsible for.

use super::loads::TankEffects;
use super::pilot::{PilotSpec, Plan};
use std::path::{Path, PathBuf};

/// A case file's error: the file, the key and what was expected.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {key}: {expected}")]
pub struct CaseError {
    /// The case file.
    pub path: PathBuf,
    /// The key (dotted).
    pub key: String,
    /// What was expected.
    pub expected: String,
}

/// A case file could not be read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CaseFileError {
    /// The file is unreadable.
    #[error("reading {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The text is not TOML.
    #[error("{}: not valid TOML: {message}", path.display())]
    Syntax {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        message: String,
    },
    /// A key is missing, unknown or out of range.
    #[error(transparent)]
    Key(#[from] CaseError),
    /// The design it names.
    #[error(transparent)]
    Design(#[from] crate::design::DesignError),
}

/// How the rig measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Noise on x, y and the tail displacements (m).
    pub position_noise_m: f64,
    /// Noise on ψ (rad).
    pub heading_noise_rad: f64,
    /// Noise on the tail angles (rad).
    pub tail_noise_rad: f64,
    /// Noise on every blob centroid (px).
    pub pixel_noise_px: f64,
    /// Fraction of frames dropped.
    pub drop_rate: f64,
}

impl Default for Measurement {
    fn default() -> Self {
        Self {
            position_noise_m: 3.0e-4,
            heading_noise_rad: 6.0e-3,
            tail_noise_rad: 1.3e-2,
            pixel_noise_px: 0.3,
            drop_rate: 0.01,
        }
    }
}

/// One run of a case.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Directory name.
    pub name: String,
    /// What the pilot does.
    pub plan: Plan,
    /// Swimming time (s), then coasting time (s).
    pub swim_s: f64,
    /// Coasting time (s).
    pub coast_s: f64,
    /// Start: i x, i y (m), heading (rad).
    pub start: [f64; 3],
}

/// A truth case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    /// The design (already loaded).
    pub design: crate::design::Design,
    /// Seed.
    pub seed: u64,
    /// Whether to write PNG frames.
    pub frames: bool,
    /// Measurement.
    pub measurement: Measurement,
    /// Pilot.
    pub pilot: PilotSpec,
    /// Effects.
    pub effects: TankEffects,
    /// Runs.
    pub runs: Vec<RunSpec>,
}

struct Reader<'a> {
    path: &'a Path,
    prefix: String,
    table: &'a toml::Table,
}

impl<'a> Reader<'a> {
    fn err(&self, key: &str, expected: impl Into<String>) -> CaseError {
        CaseError {
            path: self.path.to_path_buf(),
            key: format!("{}{key}", self.prefix),
            expected: expected.into(),
        }
    }
    fn only(&self, keys: &[&str]) -> Result<(), CaseError> {
        for k in self.table.keys() {
            if !keys.contains(&k.as_str()) {
                return Err(self.err(
                    k,
                    format!("unknown key; expected one of {}", keys.join(", ")),
                ));
            }
        }
        Ok(())
    }
    fn num(&self, key: &str, default: Option<f64>, lo: f64, hi: f64) -> Result<f64, CaseError> {
        let v = match self.table.get(key) {
            None => default.ok_or_else(|| self.err(key, "missing; a number is required"))?,
            Some(toml::Value::Float(f)) => *f,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(_) => return Err(self.err(key, "expected a number")),
        };
        if !(lo..=hi).contains(&v) {
            return Err(self.err(key, format!("{v} is outside [{lo}, {hi}]")));
        }
        Ok(v)
    }
    fn nums(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>, CaseError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Array(a)) if a.len() == n => a
                .iter()
                .map(|v| match v {
                    toml::Value::Float(f) => Ok(*f),
                    toml::Value::Integer(i) => Ok(*i as f64),
                    _ => Err(self.err(key, format!("expected an array of {n} numbers"))),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(_) => Err(self.err(key, format!("expected an array of {n} numbers"))),
        }
    }
    fn string(&self, key: &str) -> Result<Option<&'a str>, CaseError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::String(s)) => Ok(Some(s)),
            Some(_) => Err(self.err(key, "expected a string")),
        }
    }
    fn boolean(&self, key: &str, default: bool) -> Result<bool, CaseError> {
        match self.table.get(key) {
            None => Ok(default),
            Some(toml::Value::Boolean(b)) => Ok(*b),
            Some(_) => Err(self.err(key, "expected true or false")),
        }
    }
    fn sub(&self, key: &str) -> Result<Option<Reader<'a>>, CaseError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(toml::Value::Table(t)) => Ok(Some(Reader {
                path: self.path,
                prefix: format!("{}{key}.", self.prefix),
                table: t,
            })),
            Some(_) => Err(self.err(key, "expected a table")),
        }
    }
}

/// The catalog's effect names, as a case's `[effects.NAME]` takes them.
pub const EFFECT_NAMES: [&str; 10] = [
    "skin_friction",
    "lift_stall",
    "unsteady_lift",
    "body_sideslip_lift",
    "tether",
    "ambient_current",
    "wave_drag",
    "body_reactive_thrust",
    "tail_inertia",
    "peduncle_drag",
];

fn effects(r: &Reader) -> Result<TankEffects, CaseError> {
    let mut e = TankEffects::default();
    r.only(&EFFECT_NAMES)?;
    for name in EFFECT_NAMES {
        let Some(t) = r.sub(name)? else { continue };
        match name {
            "skin_friction" => {
                t.only(&["scale", "transition_re"])?;
                e.skin_friction = Some((
                    t.num("scale", Some(1.0), 0.0, 20.0)?,
                    t.num("transition_re", Some(5e5), 1e3, 1e8)?,
                ));
            }
            "lift_stall" => {
                t.only(&["stall_deg"])?;
                e.lift_stall = Some(t.num("stall_deg", Some(12.0), 2.0, 60.0)?.to_radians());
            }
            "unsteady_lift" => {
                t.only(&["scale"])?;
                e.unsteady_lift = Some(t.num("scale", Some(1.0), 0.05, 20.0)?);
            }
            "body_sideslip_lift" => {
                t.only(&["cy"])?;
                e.body_sideslip_lift = Some(t.num("cy", Some(1.0), 0.0, 10.0)?);
            }
            "tether" => {
                t.only(&[
                    "stiffness_n_m",
                    "damping_n_s_m",
                    "slack_m",
                    "anchor_x_m",
                    "attach_x_m",
                ])?;
                e.tether = Some([
                    t.num("stiffness_n_m", None, 0.0, 100.0)?,
                    t.num("damping_n_s_m", Some(0.05), 0.0, 100.0)?,
                    t.num("slack_m", Some(0.05), 0.0, 10.0)?,
                    t.num("anchor_x_m", Some(0.3), -10.0, 10.0)?,
                    t.num("attach_x_m", Some(0.04), -1.0, 1.0)?,
                ]);
            }
            "ambient_current" => {
                t.only(&["speed_m_s", "direction_deg", "shear"])?;
                e.ambient_current = Some([
                    t.num("speed_m_s", None, 0.0, 1.0)?,
                    t.num("direction_deg", Some(-90.0), -360.0, 360.0)?
                        .to_radians(),
                    t.num("shear", Some(0.2), -1.0, 1.0)?,
                ]);
            }
            "wave_drag" => {
                t.only(&["cw", "depth_m"])?;
                e.wave_drag = Some((
                    t.num("cw", None, 0.0, 10.0)?,
                    t.num("depth_m", Some(0.02), 0.0002, 10.0)?,
                ));
            }
            "body_reactive_thrust" => {
                t.only(&["height_m"])?;
                e.body_reactive_thrust = Some(t.num("height_m", None, 0.0, 0.2)?);
            }
            "tail_inertia" => {
                t.only(&["mass_kg"])?;
                e.tail_inertia = Some(t.num("mass_kg", None, 0.0, 1.0)?);
            }
            "peduncle_drag" => {
                t.only(&["cd", "height_m"])?;
                e.peduncle_drag = Some((
                    t.num("cd", Some(1.9), 0.0, 10.0)?,
                    t.num("height_m", None, 0.0, 0.2)?,
                ));
            }
            _ => unreachable!("EFFECT_NAMES are matched above"),
        }
    }
    Ok(e)
}

fn run(r: &Reader, k: usize) -> Result<RunSpec, CaseError> {
    r.only(&[
        "name",
        "kind",
        "swim_s",
        "coast_s",
        "freq_hz",
        "amp_deg",
        "start",
        "bias_deg",
        "turn_at_s",
        "turn_deg",
    ])?;
    let name = r
        .string("name")?
        .map(str::to_string)
        .unwrap_or_else(|| format!("run-{:02}", k + 1));
    if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
        return Err(r.err(
            "name",
            "a directory name (no slashes, not starting with '.')",
        ));
    }
    let kind = r.string("kind")?.unwrap_or("straight");
    let amp = r.num("amp_deg", Some(17.0), 0.0, 80.0)?.to_radians();
    let freq = |r: &Reader| r.num("freq_hz", Some(0.85), 0.05, 10.0);
    let plan = match kind {
        "straight" => {
            r.only(&[
                "name", "kind", "swim_s", "coast_s", "freq_hz", "amp_deg", "start",
            ])?;
            Plan::Straight {
                freq_hz: freq(r)?,
                amp_rad: amp,
            }
        }
        "turn" => Plan::Turn {
            freq_hz: freq(r)?,
            amp_rad: amp,
            bias_rad: r.num("bias_deg", Some(25.0), -80.0, 80.0)?.to_radians(),
            at_s: r.num("turn_at_s", Some(3.0), 0.0, 1e4)?,
            angle_rad: r.num("turn_deg", Some(180.0), 1.0, 3600.0)?.to_radians(),
        },
        "sweep" => {
            r.only(&[
                "name", "kind", "swim_s", "coast_s", "freq_hz", "amp_deg", "start",
            ])?;
            let f = r
                .nums("freq_hz", 2)?
                .ok_or_else(|| r.err("freq_hz", "a sweep needs freq_hz = [low, high]"))?;
            if !(f[0] > 0.0 && f[1] > 0.0) {
                return Err(r.err("freq_hz", "positive frequencies"));
            }
            Plan::Sweep {
                freq_hz: [f[0], f[1]],
                amp_rad: amp,
            }
        }
        other => {
            return Err(r.err(
                "kind",
                format!("\"{other}\"; expected \"straight\", \"turn\" or \"sweep\""),
            ));
        }
    };
    let start = r.nums("start", 3)?.unwrap_or(vec![0.3, 0.25, 90.0]);
    Ok(RunSpec {
        name,
        plan,
        swim_s: r.num("swim_s", Some(14.0), 0.0, 1e4)?,
        coast_s: r.num("coast_s", Some(5.0), 0.0, 1e4)?,
        start: [start[0], start[1], start[2].to_radians()],
    })
}

impl Case {
    /// Reads a case file.
    pub fn load(path: &Path) -> Result<Self, CaseFileError> {
        let text = std::fs::read_to_string(path).map_err(|source| CaseFileError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Parses a case file's text; `path` names it in errors and anchors a relative design.
    pub fn parse(text: &str, path: &Path) -> Result<Self, CaseFileError> {
        let table: toml::Table =
            text.parse()
                .map_err(|e: toml::de::Error| CaseFileError::Syntax {
                    path: path.to_path_buf(),
                    message: e.to_string().trim_end().to_string(),
                })?;
        let r = Reader {
            path,
            prefix: String::new(),
            table: &table,
        };
        r.only(&[
            "format",
            "design",
            "seed",
            "frames",
            "measurement",
            "pilot",
            "tank",
            "effects",
            "run",
        ])?;
        if r.string("format")? != Some("caudal-truth/1") {
            return Err(r.err("format", "must be \"caudal-truth/1\"").into());
        }
        let design = match r.string("design")?.unwrap_or("mcmastercarp") {
            "mcmastercarp" => crate::design::Design::mcmastercarp(),
            p => {
                let full = path.parent().unwrap_or(Path::new(".")).join(p);
                crate::design::load(&full)?
            }
        };
        let seed = r.num("seed", Some(1.0), 0.0, 2f64.powi(53))? as u64;
        let mut measurement = Measurement::default();
        if let Some(m) = r.sub("measurement")? {
            m.only(&[
                "position_noise_m",
                "heading_noise_rad",
                "tail_noise_rad",
                "pixel_noise_px",
                "drop_rate",
            ])?;
            let d = measurement;
            measurement = Measurement {
                position_noise_m: m.num("position_noise_m", Some(d.position_noise_m), 0.0, 0.1)?,
                heading_noise_rad: m.num(
                    "heading_noise_rad",
                    Some(d.heading_noise_rad),
                    0.0,
                    1.0,
                )?,
                tail_noise_rad: m.num("tail_noise_rad", Some(d.tail_noise_rad), 0.0, 1.0)?,
                pixel_noise_px: m.num("pixel_noise_px", Some(d.pixel_noise_px), 0.0, 20.0)?,
                drop_rate: m.num("drop_rate", Some(d.drop_rate), 0.0, 0.5)?,
            };
        }
        let mut pilot = PilotSpec::default();
        if let Some(p) = r.sub("pilot")? {
            p.only(&["reaction_s", "irregularity", "heading_hold"])?;
            pilot = PilotSpec {
                reaction_s: p.num("reaction_s", Some(pilot.reaction_s), 0.0, 10.0)?,
                irregularity: p.num("irregularity", Some(pilot.irregularity), 0.0, 0.5)?,
                heading_hold: p.boolean("heading_hold", pilot.heading_hold)?,
            };
        }
        let mut effects = match r.sub("effects")? {
            Some(e) => effects(&e)?,
            None => TankEffects::default(),
        };
        if let Some(t) = r.sub("tank")? {
            t.only(&["kutta_fin", "tail_stiffness_scale"])?;
            effects.kutta_fin = t.boolean("kutta_fin", false)?;
            effects.tail_stiffness_scale = t
                .table
                .contains_key("tail_stiffness_scale")
                .then(|| t.num("tail_stiffness_scale", None, 0.01, 100.0))
                .transpose()?;
        }
        let runs = match table.get("run") {
            Some(toml::Value::Array(a)) if !a.is_empty() => a
                .iter()
                .enumerate()
                .map(|(k, v)| match v {
                    toml::Value::Table(t) => run(
                        &Reader {
                            path,
                            prefix: format!("run[{k}]."),
                            table: t,
                        },
                        k,
                    ),
                    _ => Err(r.err("run", "[[run]] tables")),
                })
                .collect::<Result<Vec<_>, _>>()?,
            _ => return Err(r.err("run", "at least one [[run]] table").into()),
        };
        let mut names: Vec<&str> = runs.iter().map(|r| r.name.as_str()).collect();
        names.sort_unstable();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(r
                .err("run", format!("two runs are named \"{}\"", w[0]))
                .into());
        }
        Ok(Self {
            design,
            seed,
            frames: r.boolean("frames", false)?,
            measurement,
            pilot,
            effects,
            runs,
        })
    }
}

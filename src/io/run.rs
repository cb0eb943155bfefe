//! The swimmer-run/1 format (`docs/run-format.md`): `run.toml` and `kinematics.csv`.
//!
//! Reading checks everything a later stage relies on and names the file, the line and column
//! or the key on failure; a missing value (an empty field or `NaN`) is kept as NaN, never zero.
//! Unknown keys and extra columns are kept, so a run read and written back is unchanged.
//! Writing goes to a temporary directory renamed into place, so a failed write leaves nothing
//! half-written.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The format string in `run.toml`.
pub const FORMAT: &str = "swimmer-run/1";

pub use super::table::RunError;
use super::table::{csv_fields, csv_lines};

/// Fluid properties of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFluid {
    /// ρ (kg/m³).
    pub density_kg_m3: f64,
    /// ν (m²/s).
    pub kinematic_viscosity_m2_s: f64,
}

/// The tank.
#[derive(Debug, Clone, PartialEq)]
pub struct Tank {
    /// Along i x (m).
    pub width_m: f64,
    /// Along i y (m).
    pub length_m: f64,
}

/// `run.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunMeta {
    /// Run name.
    pub name: String,
    /// The nominal design's name, if given.
    pub design: Option<String>,
    /// Frame rate (Hz).
    pub frame_rate_hz: f64,
    /// Fluid.
    pub fluid: RunFluid,
    /// Tank, if given.
    pub tank: Option<Tank>,
    /// Marker stations 1..8 (m), if given.
    pub marker_body_x_m: Option<Vec<f64>>,
    /// Free-text notes.
    pub notes: Option<String>,
    /// Every other key, kept as read.
    pub extra: toml::Table,
}

/// The columns of `kinematics.csv` this format names.
pub const REQUIRED_COLUMNS: [&str; 8] = [
    "t_s",
    "x_m",
    "y_m",
    "psi_rad",
    "theta_tp_rad",
    "h_tp_m",
    "theta_cf_rad",
    "h_cf_m",
];

/// The optional command columns.
pub const COMMAND_COLUMNS: [&str; 3] = ["cmd_freq_hz", "cmd_amp_rad", "cmd_bias_rad"];

/// `kinematics.csv` as columns; NaN marks a missing value.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Kinematics {
    /// Columns by name, in file order; the required ones always present.
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Kinematics {
    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |c| c.1.len())
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Metadata.
    pub meta: RunMeta,
    /// Kinematics.
    pub kinematics: Kinematics,
}

fn bits_eq(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

impl Kinematics {
    /// Equality that counts NaN as equal to NaN (a missing value round-trips as missing).
    pub fn same_as(&self, other: &Self) -> bool {
        self.columns.len() == other.columns.len()
            && self
                .columns
                .iter()
                .zip(&other.columns)
                .all(|((n, a), (m, b))| n == m && bits_eq(a, b))
    }
}

fn key_err(path: &Path, key: &str, expected: &str) -> RunError {
    RunError::Key {
        path: path.to_path_buf(),
        key: key.to_string(),
        expected: expected.to_string(),
    }
}

fn get_f64(t: &toml::Table, path: &Path, key: &str, dotted: &str) -> Result<f64, RunError> {
    match t.get(key) {
        Some(toml::Value::Float(f)) => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        Some(_) => Err(key_err(path, dotted, "expected a number")),
        None => Err(key_err(path, dotted, "missing (required)")),
    }
}

/// A number in (0, `hi`]: positive, finite and of a sensible magnitude.
fn get_positive(
    t: &toml::Table,
    path: &Path,
    key: &str,
    dotted: &str,
    hi: f64,
) -> Result<f64, RunError> {
    let v = get_f64(t, path, key, dotted)?;
    if v.is_finite() && v > 0.0 && v <= hi {
        Ok(v)
    } else {
        Err(key_err(
            path,
            dotted,
            &format!("expected a positive number up to {hi}, found {v}"),
        ))
    }
}

impl RunMeta {
    /// Parses `run.toml` text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RunError> {
        let mut t: toml::Table = toml::from_str(text).map_err(|e| RunError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        match t.remove("format") {
            Some(toml::Value::String(f)) if f == FORMAT => {}
            Some(toml::Value::String(f)) => {
                return Err(key_err(
                    path,
                    "format",
                    &format!("unknown format version \"{f}\", expected \"{FORMAT}\""),
                ));
            }
            Some(_) => {
                return Err(key_err(
                    path,
                    "format",
                    "expected the string \"swimmer-run/1\"",
                ));
            }
            None => return Err(key_err(path, "format", "missing (required)")),
        }
        let name = match t.remove("name") {
            Some(toml::Value::String(s)) => s,
            Some(_) => return Err(key_err(path, "name", "expected a string")),
            None => return Err(key_err(path, "name", "missing (required)")),
        };
        let design = match t.remove("design") {
            Some(toml::Value::String(s)) => Some(s),
            Some(_) => return Err(key_err(path, "design", "expected a string")),
            None => None,
        };
        let frame_rate_hz = get_positive(&t, path, "frame_rate_hz", "frame_rate_hz", 1e5)?;
        t.remove("frame_rate_hz");
        let fluid = match t.remove("fluid") {
            Some(toml::Value::Table(f)) => RunFluid {
                density_kg_m3: get_positive(&f, path, "density_kg_m3", "fluid.density_kg_m3", 1e4)?,
                kinematic_viscosity_m2_s: get_positive(
                    &f,
                    path,
                    "kinematic_viscosity_m2_s",
                    "fluid.kinematic_viscosity_m2_s",
                    1.0,
                )?,
            },
            Some(_) => return Err(key_err(path, "fluid", "expected a table")),
            None => return Err(key_err(path, "fluid", "missing (required table [fluid])")),
        };
        let tank = match t.remove("tank") {
            Some(toml::Value::Table(f)) => Some(Tank {
                width_m: get_positive(&f, path, "width_m", "tank.width_m", 1e4)?,
                length_m: get_positive(&f, path, "length_m", "tank.length_m", 1e4)?,
            }),
            Some(_) => return Err(key_err(path, "tank", "expected a table")),
            None => None,
        };
        let marker_body_x_m = match t.remove("markers") {
            Some(toml::Value::Table(m)) => match m.get("body_x_m") {
                Some(toml::Value::Array(a)) if a.len() == 8 => {
                    let mut out = Vec::with_capacity(8);
                    for v in a {
                        match v {
                            toml::Value::Float(f) => out.push(*f),
                            toml::Value::Integer(i) => out.push(*i as f64),
                            _ => return Err(key_err(path, "markers.body_x_m", "expected numbers")),
                        }
                    }
                    Some(out)
                }
                _ => {
                    return Err(key_err(
                        path,
                        "markers.body_x_m",
                        "expected an array of 8 numbers",
                    ));
                }
            },
            Some(_) => return Err(key_err(path, "markers", "expected a table")),
            None => None,
        };
        let notes = match t.remove("notes") {
            Some(toml::Value::Table(n)) => match n.get("text") {
                Some(toml::Value::String(s)) => Some(s.clone()),
                None => None,
                Some(_) => return Err(key_err(path, "notes.text", "expected a string")),
            },
            Some(_) => return Err(key_err(path, "notes", "expected a table")),
            None => None,
        };
        Ok(Self {
            name,
            design,
            frame_rate_hz,
            fluid,
            tank,
            marker_body_x_m,
            notes,
            extra: t,
        })
    }

    /// `run.toml` text.
    pub fn to_toml(&self) -> String {
        let mut t = toml::Table::new();
        t.insert("format".into(), FORMAT.into());
        t.insert("name".into(), self.name.clone().into());
        if let Some(d) = &self.design {
            t.insert("design".into(), d.clone().into());
        }
        t.insert("frame_rate_hz".into(), self.frame_rate_hz.into());
        let mut f = toml::Table::new();
        f.insert("density_kg_m3".into(), self.fluid.density_kg_m3.into());
        f.insert(
            "kinematic_viscosity_m2_s".into(),
            self.fluid.kinematic_viscosity_m2_s.into(),
        );
        t.insert("fluid".into(), f.into());
        if let Some(k) = &self.tank {
            let mut f = toml::Table::new();
            f.insert("width_m".into(), k.width_m.into());
            f.insert("length_m".into(), k.length_m.into());
            t.insert("tank".into(), f.into());
        }
        if let Some(m) = &self.marker_body_x_m {
            let mut f = toml::Table::new();
            f.insert(
                "body_x_m".into(),
                toml::Value::Array(m.iter().map(|&x| x.into()).collect()),
            );
            t.insert("markers".into(), f.into());
        }
        if let Some(n) = &self.notes {
            let mut f = toml::Table::new();
            f.insert("text".into(), n.clone().into());
            t.insert("notes".into(), f.into());
        }
        for (k, v) in &self.extra {
            t.insert(k.clone(), v.clone());
        }
        toml::to_string(&t).expect("a table serialises")
    }
}

/// A kinematics field: a finite number, or missing (empty or `NaN`); an infinity is refused.
fn parse_field(s: &str) -> Option<f64> {
    let s = s.trim();
    if s.is_empty() || s.eq_ignore_ascii_case("nan") {
        return Some(f64::NAN);
    }
    s.parse::<f64>().ok().filter(|v| v.is_finite())
}

impl Kinematics {
    /// Parses `kinematics.csv` text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RunError> {
        let err = |line: usize, column: Option<usize>, message: String| RunError::Csv {
            path: path.to_path_buf(),
            line,
            column,
            message,
        };
        let (names, rows) = csv_lines(text, path)?;
        let header = names.join(",");
        for req in REQUIRED_COLUMNS {
            if !names.iter().any(|n| n == req) {
                return Err(err(
                    1,
                    None,
                    format!(
                        "bad header: required column `{req}` is missing (found {})",
                        header.trim()
                    ),
                ));
            }
        }
        for (i, n) in names.iter().enumerate() {
            if n.is_empty() || names[..i].contains(n) {
                return Err(err(
                    1,
                    Some(i + 1),
                    format!("bad header: column name `{n}` is empty or repeated"),
                ));
            }
        }
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        for (lineno, line) in rows {
            let fields = csv_fields(&line, lineno, names.len(), path)?;
            for (c, f) in fields.iter().enumerate() {
                let v = parse_field(f).ok_or_else(|| {
                    err(
                        lineno,
                        Some(c + 1),
                        format!(
                            "column `{}`: expected a finite number, empty or NaN, found `{}`",
                            names[c],
                            f.trim()
                        ),
                    )
                })?;
                cols[c].push(v);
            }
        }
        let t_idx = names
            .iter()
            .position(|n| n == "t_s")
            .expect("checked above");
        let t = &cols[t_idx];
        if t.is_empty() {
            return Err(err(2, None, "no data rows".into()));
        }
        for k in 0..t.len() {
            if !t[k].is_finite() {
                return Err(err(
                    k + 2,
                    Some(t_idx + 1),
                    "column `t_s`: time must be given on every row".into(),
                ));
            }
            if k > 0 && t[k] <= t[k - 1] {
                return Err(err(
                    k + 2,
                    Some(t_idx + 1),
                    format!(
                        "column `t_s`: time must increase, but {} follows {}",
                        t[k],
                        t[k - 1]
                    ),
                ));
            }
        }
        Ok(Self {
            columns: names.into_iter().zip(cols).collect(),
        })
    }

    /// `kinematics.csv` text; NaN written as `NaN`, numbers in their shortest exact form.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let names: Vec<&str> = self.columns.iter().map(|(n, _)| n.as_str()).collect();
        out.push_str(&names.join(","));
        out.push('\n');
        for r in 0..self.len() {
            for (c, (_, col)) in self.columns.iter().enumerate() {
                if c > 0 {
                    out.push(',');
                }
                let v = col[r];
                if v.is_nan() {
                    out.push_str("NaN");
                } else {
                    let _ = write!(out, "{v}");
                }
            }
            out.push('\n');
        }
        out
    }
}

fn read(path: &Path) -> Result<String, RunError> {
    std::fs::read_to_string(path).map_err(|source| RunError::Io {
        path: path.to_path_buf(),
        source,
    })
}

impl Run {
    /// Reads a run directory.
    pub fn load(dir: &Path) -> Result<Self, RunError> {
        let meta_path = dir.join("run.toml");
        let meta = RunMeta::parse(&read(&meta_path)?, &meta_path)?;
        let kin_path = dir.join("kinematics.csv");
        let kinematics = Kinematics::parse(&read(&kin_path)?, &kin_path)?;
        Ok(Self { meta, kinematics })
    }

    /// The run's files (run.toml, kinematics.csv), named relative to its directory.
    pub fn files(&self) -> Vec<(&'static str, Vec<u8>)> {
        run_files(&self.meta, &self.kinematics, None)
    }

    /// Writes the run to `dir` atomically (a temporary sibling renamed into place), with any
    /// `extra_files` (name, bytes) beside it.
    pub fn save(
        &self,
        dir: &Path,
        extra_files: &[(&str, Vec<u8>)],
    ) -> Result<(), crate::io::output::OutputError> {
        let mut files: BTreeMap<&str, Vec<u8>> = self.files().into_iter().collect();
        for (n, b) in extra_files {
            files.insert(n, b.clone());
        }
        crate::io::output::write_dir_atomically(dir, &files)
    }
}

/// The files of one swimmer-run/1 directory, named relative to it: run.toml and
/// kinematics.csv, and with a rig's recording its camera.toml and markers.csv. Every writer of
/// a run (simulate, replay, track, truth, a sweep's trajectories) writes a run through this;
/// frames and reports are the caller's own extra files.
pub fn run_files(
    meta: &RunMeta,
    kinematics: &Kinematics,
    rig: Option<(&crate::io::camera::Camera, &[crate::io::markers::Blob])>,
) -> Vec<(&'static str, Vec<u8>)> {
    let mut files = vec![
        ("run.toml", meta.to_toml().into_bytes()),
        ("kinematics.csv", kinematics.to_csv().into_bytes()),
    ];
    if let Some((camera, blobs)) = rig {
        files.push(("camera.toml", camera.to_toml().into_bytes()));
        files.push((
            "markers.csv",
            crate::io::markers::to_csv(blobs).into_bytes(),
        ));
    }
    files
}

/// The runs of a collection directory (its sub-directories with a run.toml, by name), or the
/// directory itself when it is a run.
pub fn collection(dir: &Path) -> Result<Vec<PathBuf>, RunError> {
    if dir.join("run.toml").is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let entries = std::fs::read_dir(dir).map_err(|source| RunError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut runs: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("run.toml").is_file())
        .collect();
    runs.sort();
    if runs.is_empty() {
        return Err(RunError::Key {
            path: dir.to_path_buf(),
            key: "run.toml".into(),
            expected:
                "a run directory or a collection of them (no run.toml here or in any sub-directory)"
                    .into(),
        });
    }
    Ok(runs)
}

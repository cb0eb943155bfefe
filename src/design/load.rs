//! Reading a design file and the files it names (the `[tail]` Volterra series, through
//! [`crate::io::volterra`]). [`Design`] itself reads no file.

use super::validate::Checker;
use super::{Design, DesignError};
use std::path::{Path, PathBuf};

/// Reads a design file, the files it names, and validates it.
pub fn load(path: &Path) -> Result<Design, DesignError> {
    let text = std::fs::read_to_string(path).map_err(|source| DesignError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    load_text(&text, path)
}

/// Parses design text, reads the files it names (relative to `origin`'s folder) and validates
/// it; `origin` names it in errors.
pub fn load_text(text: &str, origin: &Path) -> Result<Design, DesignError> {
    let merged = with_base(text, origin, 0)?;
    let mut d = match &merged {
        Some(full) => Design::parse_unresolved(full, origin).map_err(|e| match e {
            DesignError::Syntax { path, message } => DesignError::Syntax {
                path,
                message: format!(
                    "{} (in the design with its `base` merged in)",
                    without_place(&message)
                ),
            },
            e => e,
        })?,
        None => Design::parse_unresolved(text, origin)?,
    };
    d.load_volterra(origin)?;
    if let Some(c) = &mut d.calibration {
        let p = Path::new(&c.discrepancy);
        let path = if p.is_absolute() {
            p.to_path_buf()
        } else {
            origin.parent().unwrap_or(Path::new(".")).join(p)
        };
        if !path.is_file() {
            return Err(DesignError::Io {
                path: path.clone(),
                source: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "calibration.discrepancy: no such file (the discrepancy.json `caudal diagnose` wrote beside the calibrated design)",
                ),
            });
        }
        c.discrepancy = std::fs::canonicalize(&path)
            .unwrap_or(path)
            .display()
            .to_string();
    }
    d.validate(origin)?;
    Ok(d)
}

/// How deep `base` files may nest (a deeper chain is taken for a cycle).
const MAX_BASE_DEPTH: usize = 8;

/// A design file that states only what differs from another: `base = "builtin:mcmastercarp"`
/// or `base = "PATH"` (relative to the file's folder). The file's tables are merged into the
/// base's key by key (a table into a table, anything else, arrays included, replacing the
/// base's value), and the result is the design. `None` when the text names no base (or does
/// not parse: [`Design::parse_unresolved`] reports that with its line).
fn with_base(text: &str, origin: &Path, depth: usize) -> Result<Option<String>, DesignError> {
    let syntax = |message: String| DesignError::Syntax {
        path: origin.to_path_buf(),
        message,
    };
    let Ok(mut table) = text.parse::<toml::Table>() else {
        return Ok(None);
    };
    let Some(base) = table.remove("base") else {
        return Ok(None);
    };
    let Some(base) = base.as_str() else {
        return Err(syntax(
            "key `base`: expected a string, \"builtin:mcmastercarp\" or a design file's path"
                .into(),
        ));
    };
    if depth >= MAX_BASE_DEPTH {
        return Err(syntax(format!(
            "key `base` = \"{base}\": bases nest more than {MAX_BASE_DEPTH} deep (does one name itself?)"
        )));
    }
    let (base_text, base_origin) = match base.strip_prefix("builtin:") {
        Some("mcmastercarp") => (
            super::MCMASTERCARP_TOML.to_string(),
            PathBuf::from("<embedded designs/swimmer/mcmastercarp.toml>"),
        ),
        Some(other) => {
            return Err(syntax(format!(
                "key `base` = \"{base}\": no built-in design `{other}` (the built-in is builtin:mcmastercarp)"
            )));
        }
        None => {
            let p = Path::new(base);
            let path = if p.is_absolute() {
                p.to_path_buf()
            } else {
                origin.parent().unwrap_or(Path::new(".")).join(p)
            };
            let t = std::fs::read_to_string(&path).map_err(|source| DesignError::Io {
                path: path.clone(),
                source,
            })?;
            (t, path)
        }
    };
    let base_text = with_base(&base_text, &base_origin, depth + 1)?.unwrap_or(base_text);
    let mut merged: toml::Table =
        base_text
            .parse()
            .map_err(|e: toml::de::Error| DesignError::Syntax {
                path: base_origin.clone(),
                message: e.to_string().trim_end().to_string(),
            })?;
    if base.strip_prefix("builtin:").is_none() {
        rebase_paths(&mut merged, base_origin.parent().unwrap_or(Path::new(".")));
    }
    overlay(&mut merged, table);
    Ok(Some(
        toml::to_string(&merged).expect("a TOML table serialises"),
    ))
}

/// The keys that name files, each relative to the folder of the file that gives it.
const PATH_KEYS: [(&str, &str); 3] = [
    ("tail", "volterra_pitch"),
    ("tail", "volterra_heave"),
    ("calibration", "discrepancy"),
];

/// A base file's relative file names made relative to nothing: joined to its `folder`, so
/// that they name the same files from the design that builds on it.
fn rebase_paths(table: &mut toml::Table, folder: &Path) {
    for (section, key) in PATH_KEYS {
        if let Some(toml::Value::Table(t)) = table.get_mut(section)
            && let Some(toml::Value::String(p)) = t.get_mut(key)
            && Path::new(p.as_str()).is_relative()
        {
            *p = folder.join(p.as_str()).display().to_string();
        }
    }
}

/// A parser's message without the line number and column it gives (they point into the
/// merged text, which no file holds), keeping the excerpt's text, which names the key.
fn without_place(message: &str) -> String {
    let last = message
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty())
        .unwrap_or(message);
    let last = match last.strip_prefix("line ").and_then(|r| r.split_once(": ")) {
        Some((n, rest)) if n.bytes().all(|b| b.is_ascii_digit()) => rest,
        _ => last,
    };
    let excerpt = message.lines().find_map(|l| {
        let (n, code) = l.split_once(" | ")?;
        (!n.trim().is_empty() && n.trim().bytes().all(|b| b.is_ascii_digit())).then(|| code.trim())
    });
    match excerpt {
        Some(code) if !code.is_empty() => format!("{last}, at `{code}`"),
        _ => last.to_string(),
    }
}

/// `over`'s keys into `base`: tables merged key by key, any other value replacing the base's.
fn overlay(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => overlay(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

impl Design {
    /// Resolves the `[tail]` volterra paths against the design file's folder (rewriting them
    /// as absolute paths, so the design can be written out and read back anywhere) and loads
    /// the series.
    fn load_volterra(&mut self, origin: &Path) -> Result<(), DesignError> {
        let c = Checker { path: origin };
        if self.tail.transmission != super::TransmissionKind::Volterra {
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
            let m: crate::io::volterra::Volterra =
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
}

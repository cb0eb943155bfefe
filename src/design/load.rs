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
    let mut d = Design::parse_unresolved(text, origin)?;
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

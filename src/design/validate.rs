//! Validation of a design: every range and cross-key constraint, with errors that name the
//! file, the key, the value and what is allowed.

use super::{Design, DesignError, FORMAT, FinSpec, ProfileKind, TransmissionKind};
use crate::model::lifting_surface::{Naca4, Planform};
use std::path::Path;

pub(super) struct Checker<'a> {
    pub(super) path: &'a Path,
}

impl Checker<'_> {
    pub(super) fn range(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), DesignError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(key, v, format!("a number in [{lo}, {hi}]")))
        }
    }

    pub(super) fn open_low(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<(), DesignError> {
        if v.is_finite() && v > lo && v <= hi {
            Ok(())
        } else {
            Err(self.invalid(key, v, format!("a number in ({lo}, {hi}]")))
        }
    }

    pub(super) fn invalid(
        &self,
        key: &str,
        v: impl std::fmt::Display,
        expected: String,
    ) -> DesignError {
        DesignError::Invalid {
            path: self.path.to_path_buf(),
            key: key.to_string(),
            value: v.to_string(),
            expected,
        }
    }

    pub(super) fn contradiction(&self, message: String) -> DesignError {
        DesignError::Contradiction {
            path: self.path.to_path_buf(),
            message,
        }
    }

    pub(super) fn fin(&self, table: &str, f: &FinSpec) -> Result<Planform, DesignError> {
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
        c.range("drag.aft_scale", self.drag.aft_scale, 0.0, 10.0)?;
        c.range("drag.axial_scale", self.drag.axial_scale, 0.0, 100.0)?;
        let t = &self.tail;
        let tail_end = b.nose_x_m - b.length_m;
        c.range("tail.plate_x_m", t.plate_x_m, tail_end, 0.0)?;
        if t.transmission == TransmissionKind::Volterra && self.volterra.is_none() {
            return Err(c.contradiction("[tail] transmission = \"volterra\": the series are not loaded (read the design with design::load or design::load_text)".into()));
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
        if let Some(l) = &self.caudal_fin.large_angle {
            c.range("caudal_fin.large_angle.k_v", l.k_v, 0.0, 3.0)?;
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
        // The catalog's keys, each within its bounds in this design (the registry's, narrowed
        // by the keys they depend on: `catalog::bounds_in`).
        for effect in super::catalog::CATALOG.iter().filter(|e| e.is_on(&self.effects)) {
            for k in effect.keys() {
                let Some(v) = k.get(self) else { continue };
                let [lo, hi] = super::catalog::bounds_in(self, k);
                if k.open_low {
                    c.open_low(k.name, v, lo, hi)?;
                } else {
                    c.range(k.name, v, lo, hi)?;
                }
            }
        }
        if let Some(s) = &self.servo {
            c.open_low("servo.torque_limit_n_m", s.torque_limit_n_m, 0.0, 100.0)?;
            c.open_low("servo.rate_limit_rad_s", s.rate_limit_rad_s, 0.0, 100.0)?;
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
}

//! `camera.toml`: the Plumb Bob camera model of thesis appendix A (Bouguet's toolbox; OpenCV's
//! k1, k2, p1, p2, k3 model is the same) and the rig geometry, with distortion and its inverse.
//!
//! Normalised coordinates x = X/Z, y = Y/Z; r² = x² + y²; with kc = [kc1, kc2, kc3, kc4, kc5]:
//!
//! ```text
//! radial = 1 + kc1·r² + kc2·r⁴ + kc5·r⁶
//! x_d = radial·x + 2·kc3·x·y + kc4·(r² + 2x²)
//! y_d = radial·y + kc3·(r² + 2y²) + 2·kc4·x·y
//! px  = fx·(x_d + skew·y_d) + cx        py = fy·y_d + cy
//! ```
//!
//! Undistortion inverts this by fixed-point iteration (Bouguet's `comp_distortion_oulu`, as
//! OpenCV's `undistortPoints` does), run here to convergence.

use super::table::RunError;
use std::path::Path;

/// Which inertial axis an image direction runs along.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// +i x.
    PlusX,
    /// −i x.
    MinusX,
    /// +i y.
    PlusY,
    /// −i y.
    MinusY,
}

impl Axis {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "ix" | "+ix" => Axis::PlusX,
            "-ix" => Axis::MinusX,
            "iy" | "+iy" => Axis::PlusY,
            "-iy" => Axis::MinusY,
            _ => return None,
        })
    }

    fn name(self) -> &'static str {
        match self {
            Axis::PlusX => "ix",
            Axis::MinusX => "-ix",
            Axis::PlusY => "iy",
            Axis::MinusY => "-iy",
        }
    }
}

/// `camera.toml`.
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    /// Image size (px).
    pub image_size_px: [u32; 2],
    /// Focal lengths (px).
    pub focal_px: [f64; 2],
    /// Principal point (px).
    pub principal_point_px: [f64; 2],
    /// Skew coefficient.
    pub skew: f64,
    /// Distortion [kc1, kc2, kc3, kc4, kc5].
    pub kc: [f64; 5],
    /// Optical centre to the marker plane (m).
    pub marker_plane_depth_m: f64,
    /// Inertial axes of the image's px and py directions.
    pub axis_map: [Axis; 2],
    /// px range of the tank markers.
    pub tank_margin_px: [f64; 2],
    /// Spacing of the tank LEDs along i y (m).
    pub tank_marker_spacing_m: f64,
    /// i x of the LED row (m).
    pub tank_marker_x_m: f64,
}

fn err(path: &Path, key: &str, expected: &str) -> RunError {
    RunError::Key {
        path: path.to_path_buf(),
        key: key.to_string(),
        expected: expected.to_string(),
    }
}

fn nums<const N: usize>(
    t: &toml::Table,
    path: &Path,
    key: &str,
    dotted: &str,
) -> Result<[f64; N], RunError> {
    let a = match t.get(key) {
        Some(toml::Value::Array(a)) if a.len() == N => a,
        Some(_) => {
            return Err(err(
                path,
                dotted,
                &format!("expected an array of {N} numbers"),
            ));
        }
        None => return Err(err(path, dotted, "missing (required)")),
    };
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(a) {
        *o = match v {
            toml::Value::Float(f) => *f,
            toml::Value::Integer(i) => *i as f64,
            _ => {
                return Err(err(
                    path,
                    dotted,
                    &format!("expected an array of {N} numbers"),
                ));
            }
        };
    }
    if out.iter().any(|x| !x.is_finite()) {
        return Err(err(path, dotted, "expected finite numbers"));
    }
    Ok(out)
}

fn num(t: &toml::Table, path: &Path, key: &str, dotted: &str) -> Result<f64, RunError> {
    match t.get(key) {
        Some(toml::Value::Float(f)) if f.is_finite() => Ok(*f),
        Some(toml::Value::Integer(i)) => Ok(*i as f64),
        Some(_) => Err(err(path, dotted, "expected a finite number")),
        None => Err(err(path, dotted, "missing (required)")),
    }
}

impl Camera {
    /// Parses `camera.toml` text; `path` names it in errors.
    pub fn parse(text: &str, path: &Path) -> Result<Self, RunError> {
        let t: toml::Table = toml::from_str(text).map_err(|e| RunError::Toml {
            path: path.to_path_buf(),
            message: e.to_string().trim_end().to_string(),
        })?;
        let size = nums::<2>(&t, path, "image_size_px", "image_size_px")?;
        let focal = nums::<2>(&t, path, "focal_px", "focal_px")?;
        if focal.iter().any(|f| *f <= 0.0) || size.iter().any(|s| *s < 1.0) {
            return Err(err(
                path,
                "focal_px",
                "expected positive focal lengths and image size",
            ));
        }
        let rig = match t.get("rig") {
            Some(toml::Value::Table(r)) => r,
            Some(_) => return Err(err(path, "rig", "expected a table")),
            None => return Err(err(path, "rig", "missing (required table [rig])")),
        };
        let axis_map = match rig.get("axis_map") {
            Some(toml::Value::Array(a)) if a.len() == 2 => {
                let p = |v: &toml::Value| v.as_str().and_then(Axis::parse);
                match (p(&a[0]), p(&a[1])) {
                    (Some(x), Some(y))
                        if (matches!(x, Axis::PlusX | Axis::MinusX))
                            != (matches!(y, Axis::PlusX | Axis::MinusX)) =>
                    {
                        [x, y]
                    }
                    _ => {
                        return Err(err(
                            path,
                            "rig.axis_map",
                            "expected two of \"ix\", \"-ix\", \"iy\", \"-iy\", one for each inertial axis",
                        ));
                    }
                }
            }
            _ => {
                return Err(err(
                    path,
                    "rig.axis_map",
                    "expected an array of two axis names",
                ));
            }
        };
        let cam = Self {
            image_size_px: [size[0] as u32, size[1] as u32],
            focal_px: focal,
            principal_point_px: nums::<2>(&t, path, "principal_point_px", "principal_point_px")?,
            skew: num(&t, path, "skew", "skew")?,
            kc: nums::<5>(&t, path, "kc", "kc")?,
            marker_plane_depth_m: num(
                rig,
                path,
                "marker_plane_depth_m",
                "rig.marker_plane_depth_m",
            )?,
            axis_map,
            tank_margin_px: nums::<2>(rig, path, "tank_margin_px", "rig.tank_margin_px")?,
            tank_marker_spacing_m: num(
                rig,
                path,
                "tank_marker_spacing_m",
                "rig.tank_marker_spacing_m",
            )?,
            tank_marker_x_m: num(rig, path, "tank_marker_x_m", "rig.tank_marker_x_m")?,
        };
        // Sensible magnitudes, so an absurd calibration is refused here rather than met as
        // nonsense kinematics later.
        let within = |key: &str, vals: &[f64], lo: f64, hi: f64| {
            if vals.iter().all(|v| (lo..=hi).contains(v)) {
                Ok(())
            } else {
                Err(err(path, key, &format!("expected values in [{lo}, {hi}]")))
            }
        };
        let (w, h) = (size[0], size[1]);
        within("image_size_px", &size, 1.0, 1e5)?;
        within("focal_px", &focal, 1e-3, 1e6)?;
        within(
            "principal_point_px",
            &[cam.principal_point_px[0] / w, cam.principal_point_px[1] / h],
            -1.0,
            2.0,
        )?;
        within("skew", &[cam.skew], -1.0, 1.0)?;
        within("kc", &cam.kc, -100.0, 100.0)?;
        within(
            "rig.marker_plane_depth_m",
            &[cam.marker_plane_depth_m],
            0.0,
            1e3,
        )?;
        within(
            "rig.tank_marker_spacing_m",
            &[cam.tank_marker_spacing_m],
            0.0,
            1e3,
        )?;
        within("rig.tank_marker_x_m", &[cam.tank_marker_x_m], -1e4, 1e4)?;
        within("rig.tank_margin_px", &cam.tank_margin_px, -w, 2.0 * w)?;
        if cam.marker_plane_depth_m <= 0.0 {
            return Err(err(
                path,
                "rig.marker_plane_depth_m",
                "expected a positive depth",
            ));
        }
        if cam.tank_marker_spacing_m <= 0.0 {
            return Err(err(
                path,
                "rig.tank_marker_spacing_m",
                "expected a positive spacing",
            ));
        }
        if cam.tank_margin_px[1] <= cam.tank_margin_px[0] {
            return Err(err(
                path,
                "rig.tank_margin_px",
                "expected [low, high] with low < high",
            ));
        }
        Ok(cam)
    }

    /// Reads `camera.toml`.
    pub fn load(path: &Path) -> Result<Self, RunError> {
        let text = std::fs::read_to_string(path).map_err(|source| RunError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// `camera.toml` text.
    pub fn to_toml(&self) -> String {
        let a = |x: &[f64]| {
            format!(
                "[{}]",
                x.iter()
                    .map(|v| format!("{v:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        };
        format!(
            "image_size_px = [{}, {}]\n# Plumb Bob model (thesis appendix A): kc = [kc1, kc2, kc3, kc4, kc5], kc3/kc4 tangential\nfocal_px = {}\nprincipal_point_px = {}\nskew = {:?}\nkc = {}\n\n[rig]\nmarker_plane_depth_m = {:?}\naxis_map = [\"{}\", \"{}\"]\ntank_margin_px = {}\ntank_marker_spacing_m = {:?}\ntank_marker_x_m = {:?}\n",
            self.image_size_px[0],
            self.image_size_px[1],
            a(&self.focal_px),
            a(&self.principal_point_px),
            self.skew,
            a(&self.kc),
            self.marker_plane_depth_m,
            self.axis_map[0].name(),
            self.axis_map[1].name(),
            a(&self.tank_margin_px),
            self.tank_marker_spacing_m,
            self.tank_marker_x_m,
        )
    }

    /// Pixel coordinates of normalised coordinates (x, y) (the forward model).
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.kc;
        let r2 = x * x + y * y;
        let radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
        let xd = radial * x + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
        let yd = radial * y + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
        (
            self.focal_px[0] * (xd + self.skew * yd) + self.principal_point_px[0],
            self.focal_px[1] * yd + self.principal_point_px[1],
        )
    }

    /// Normalised coordinates of a distorted pixel (the inverse model), by fixed-point
    /// iteration to 1e-12 (at most 100 iterations).
    pub fn undistort(&self, px: f64, py: f64) -> (f64, f64) {
        let [k1, k2, p1, p2, k3] = self.kc;
        let yd = (py - self.principal_point_px[1]) / self.focal_px[1];
        let xd = (px - self.principal_point_px[0]) / self.focal_px[0] - self.skew * yd;
        let (mut x, mut y) = (xd, yd);
        for _ in 0..100 {
            let r2 = x * x + y * y;
            let radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
            let dx = 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
            let dy = p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
            let (nx, ny) = ((xd - dx) / radial, (yd - dy) / radial);
            let done = (nx - x).abs() < 1e-12 && (ny - y).abs() < 1e-12;
            x = nx;
            y = ny;
            if done {
                break;
            }
        }
        (x, y)
    }

    /// A distorted pixel's position in the marker plane relative to the camera, as inertial
    /// (Δx, Δy) in metres (through `axis_map`).
    pub fn to_plane(&self, px: f64, py: f64) -> (f64, f64) {
        let (x, y) = self.undistort(px, py);
        let (a, b) = (x * self.marker_plane_depth_m, y * self.marker_plane_depth_m);
        let mut out = (0.0, 0.0);
        for (axis, v) in [(self.axis_map[0], a), (self.axis_map[1], b)] {
            match axis {
                Axis::PlusX => out.0 = v,
                Axis::MinusX => out.0 = -v,
                Axis::PlusY => out.1 = v,
                Axis::MinusY => out.1 = -v,
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const THESIS: &str = "image_size_px = [640, 480]\nfocal_px = [865.005, 857.146]\nprincipal_point_px = [403.856, 198.571]\nskew = 0.0\nkc = [-0.4651, 0.5075, 0.004789, -0.009708, 0.0]\n[rig]\nmarker_plane_depth_m = 0.80\naxis_map = [\"ix\", \"iy\"]\ntank_margin_px = [600, 640]\ntank_marker_spacing_m = 0.10\ntank_marker_x_m = 0.58\n";

    #[test]
    fn undistort_inverts_distort_over_the_image() {
        let c = Camera::parse(THESIS, Path::new("camera.toml")).unwrap();
        for px in (0..=640).step_by(40) {
            for py in (0..=480).step_by(40) {
                let (x, y) = c.undistort(px as f64, py as f64);
                let (qx, qy) = c.distort(x, y);
                assert!(
                    (qx - px as f64).abs() < 1e-8 && (qy - py as f64).abs() < 1e-8,
                    "({px}, {py}) -> ({qx}, {qy})"
                );
            }
        }
        let back = Camera::parse(&c.to_toml(), Path::new("again.toml")).unwrap();
        assert_eq!(back, c);
    }

    #[test]
    fn camera_errors_name_the_key() {
        let e = Camera::parse(
            &THESIS.replace(
                "kc = [-0.4651, 0.5075, 0.004789, -0.009708, 0.0]",
                "kc = [1, 2]",
            ),
            Path::new("camera.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("camera.toml") && e.contains("`kc`") && e.contains("5 numbers"),
            "{e}"
        );
        let e = Camera::parse(
            &THESIS.replace("[\"ix\", \"iy\"]", "[\"ix\", \"ix\"]"),
            Path::new("camera.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("rig.axis_map"), "{e}");
        let e = Camera::parse(
            &THESIS.replace("tank_marker_x_m = 0.58\n", ""),
            Path::new("camera.toml"),
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("rig.tank_marker_x_m") && e.contains("missing"),
            "{e}"
        );
    }
}

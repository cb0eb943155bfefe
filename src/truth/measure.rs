//! The rig: what the camera and the tracker make of the tank swimmer. The IR markers at their
//! stations along the deforming centreline, the tank-edge LEDs, the dolly's camera with the
//! operator's jitter, the thesis' Plumb Bob distortion (appendix A), blob noise, dropped
//! frames, body markers hidden in the LED margin, and optionally the 8-bit frames themselves
//! (Gaussian blobs on a dark, noisy background). `kinematics.csv` holds what a perfect
//! tracker would report plus the stated noise; `markers.csv` what the camera saw.

use super::case::Measurement;
use super::sim::{Tank, TankState};
use crate::io::camera::Camera;
use crate::io::markers::Blob;
use crate::io::rng::Rng;

/// The thesis rig's calibration (appendix A; the camera of the example runs).
pub const THESIS_CAMERA: &str = r#"image_size_px = [640, 480]
focal_px = [865.005, 857.146]
principal_point_px = [403.856, 198.571]
skew = 0.0
kc = [-0.4651, 0.5075, 0.004789, -0.009708, 0.0]

[rig]
marker_plane_depth_m = 0.80
axis_map = ["ix", "iy"]
tank_margin_px = [600, 640]
tank_marker_spacing_m = 0.10
tank_marker_x_m = 0.58
"#;

/// The camera's optical axis over the tank, i x (m).
pub const CAMERA_X_M: f64 = 0.37;

/// The blob's Gaussian radius in the frames (px).
const BLOB_SIGMA_PX: f64 = 1.6;

/// One frame of the truth, as the rig sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct TruthFrame {
    /// Time (s).
    pub t: f64,
    /// θ_TP, h_TP, θ_CF, h_CF.
    pub tail: [f64; 4],
    /// The fin's quasi-steady and effective (lagged) angles of attack (rad).
    pub fin_alpha: [f64; 2],
    /// The markers' inertial positions (m).
    pub markers: Vec<[f64; 2]>,
    /// The pilot's stick as applied: frequency (Hz), amplitude and bias (rad).
    pub stick: [f64; 3],
    /// The tank swimmer's whole state (`Tank::pose` gives its links and their loads).
    pub state: TankState,
}

impl TruthFrame {
    /// x, y, ψ of O_b.
    pub fn pose(&self) -> [f64; 3] {
        [self.state[0], self.state[1], self.state[2]]
    }

    /// The true joint angles φ1 (the tail plate), φ2, φ3 (rad).
    pub fn joints(&self) -> [f64; 3] {
        [self.state[3], self.state[4], self.state[5]]
    }

    /// The dolly's i y (m).
    pub fn dolly_y(&self) -> f64 {
        Tank::dolly(&self.state)
    }
}

/// What was measured: the kinematics columns, the blobs, and which frames were dropped.
pub struct Measured {
    /// `kinematics.csv` columns in the swimmer-run/1 order.
    pub columns: Vec<(String, Vec<f64>)>,
    /// Blobs for `markers.csv`.
    pub blobs: Vec<Blob>,
    /// Dropped frames.
    pub dropped: Vec<bool>,
}

/// `kinematics.csv`'s columns: the format's own, then the pilot's commands.
fn columns() -> impl Iterator<Item = &'static str> {
    crate::io::run::REQUIRED_COLUMNS
        .into_iter()
        .chain(crate::io::run::COMMAND_COLUMNS)
}

/// Measures `frames` with `m`'s noise through `cam`, from the random stream `rng`.
pub fn measure(frames: &[TruthFrame], m: &Measurement, cam: &Camera, rng: &mut Rng) -> Measured {
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(frames.len()); columns().count()];
    let mut blobs = Vec::new();
    let mut dropped = Vec::with_capacity(frames.len());
    let (ph1, ph2) = (rng.uniform() * 6.3, rng.uniform() * 6.3);
    for (k, f) in frames.iter().enumerate() {
        let drop = k > 5 && rng.uniform() < m.drop_rate;
        dropped.push(drop);
        let mut noisy = |v: f64, sd: f64| {
            if drop {
                f64::NAN
            } else {
                v + sd * rng.normal()
            }
        };
        let row = [
            f.t,
            noisy(f.pose()[0], m.position_noise_m),
            noisy(f.pose()[1], m.position_noise_m),
            noisy(f.pose()[2], m.heading_noise_rad),
            noisy(f.tail[0], m.tail_noise_rad),
            noisy(f.tail[1], m.position_noise_m),
            noisy(f.tail[2], m.tail_noise_rad),
            noisy(f.tail[3], m.position_noise_m),
            f.stick[0],
            f.stick[1],
            f.stick[2],
        ];
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(v);
        }
        if drop {
            continue;
        }
        // The operator's hand on the dolly: a slow sway and a faster tremor.
        let cam_y =
            f.dolly_y() + 0.004 * (0.7 * f.t + ph1).sin() + 0.0015 * (2.3 * f.t + ph2).sin();
        photograph(
            &f.markers,
            cam,
            cam_y,
            (k, f.t),
            m.pixel_noise_px,
            rng,
            &mut blobs,
        );
    }
    Measured {
        columns: columns().map(str::to_string).zip(cols).collect(),
        blobs,
        dropped,
    }
}

/// One frame through the rig's camera, at the tank's (`CAMERA_X_M`, `cam_y`) looking down: the
/// body markers `body` (tank frame, m) and the tank LEDs in view, each projected through the
/// camera's lens model (`Camera::distort`) with `pixel_noise_px` of noise, appended to `blobs`
/// as frame `at.0` at time `at.1`. A marker outside the image is not seen, and a body marker in
/// the LED margin is not reported (docs/run-format.md).
pub fn photograph(
    body: &[[f64; 2]],
    cam: &Camera,
    cam_y: f64,
    at: (usize, f64),
    pixel_noise_px: f64,
    rng: &mut Rng,
    blobs: &mut Vec<Blob>,
) {
    let spacing = cam.tank_marker_spacing_m;
    let first = ((cam_y - 0.45) / spacing).floor() as i64;
    let leds = (first..first + (0.9 / spacing) as i64 + 2)
        .map(|j| [cam.tank_marker_x_m, j as f64 * spacing]);
    let n_body = body.len();
    for (i, p) in body.iter().copied().chain(leds).enumerate() {
        let (xn, yn) = (
            (p[0] - CAMERA_X_M) / cam.marker_plane_depth_m,
            (p[1] - cam_y) / cam.marker_plane_depth_m,
        );
        let (px, py) = cam.distort(xn, yn);
        let [w, h] = cam.image_size_px.map(f64::from);
        // In the field of view: a ray well outside it would be folded back into the image by
        // the distortion polynomial, which holds only inside. A margin of a quarter of the
        // pinhole image's size keeps every ray the lens can bend in.
        let pin = (
            cam.focal_px[0] * xn + cam.principal_point_px[0],
            cam.focal_px[1] * yn + cam.principal_point_px[1],
        );
        let in_view =
            (-0.25 * w..1.25 * w).contains(&pin.0) && (-0.25 * h..1.25 * h).contains(&pin.1);
        let in_image = in_view && (3.0..w - 3.0).contains(&px) && (3.0..h - 3.0).contains(&py);
        let in_margin = (cam.tank_margin_px[0]..=cam.tank_margin_px[1]).contains(&px);
        if in_image && (i >= n_body || !in_margin) {
            blobs.push(Blob {
                frame: at.0,
                t_s: at.1,
                px: px + pixel_noise_px * rng.normal(),
                py: py + pixel_noise_px * rng.normal(),
                area_px: 2.0 * std::f64::consts::PI * BLOB_SIGMA_PX * BLOB_SIGMA_PX,
            });
        }
    }
}

/// The PNG of frame `k`: each of its blobs a Gaussian spot, on a dark background with the
/// sensor's read noise.
pub fn frame_png(blobs: &[Blob], size: [u32; 2], rng: &mut Rng) -> Vec<u8> {
    let [w, h] = size;
    let mut img = image::GrayImage::new(w, h);
    for p in img.pixels_mut() {
        p.0[0] = (8.0 + 2.0 * rng.normal()).clamp(0.0, 255.0) as u8;
    }
    let reach = (4.0 * BLOB_SIGMA_PX).ceil() as i64;
    for b in blobs {
        let (cx, cy) = (b.px.round() as i64, b.py.round() as i64);
        for y in (cy - reach).max(0)..=(cy + reach).min(h as i64 - 1) {
            for x in (cx - reach).max(0)..=(cx + reach).min(w as i64 - 1) {
                let d2 = (x as f64 - b.px).powi(2) + (y as f64 - b.py).powi(2);
                let v = 230.0 * (-d2 / (2.0 * BLOB_SIGMA_PX * BLOB_SIGMA_PX)).exp();
                let p = img.get_pixel_mut(x as u32, y as u32);
                p.0[0] = p.0[0].max(v.min(255.0) as u8);
            }
        }
    }
    let mut out = Vec::new();
    image::DynamicImage::ImageLuma8(img)
        .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .expect("encoding a PNG in memory");
    out
}

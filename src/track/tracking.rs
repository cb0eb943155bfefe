//! From marker blobs to kinematics (thesis sections 4.1.3, 5.1 and 5.2), each step its own
//! function:
//!
//! 1. [`split_tank_markers`]: the tank LEDs lie in a known px margin (camera.toml).
//! 2. [`Camera::to_plane`]: inverse Plumb Bob undistortion (appendix A), then the marker plane.
//! 3. [`camera_position`]: each visible LED gives the camera's i y modulo the LED spacing, a
//!    sawtooth as the LED passes through the frame; the visible LEDs are averaged (so a LED
//!    leaving the frame hands over to the others without a jump) and the sawtooth unwrapped.
//!    The LED index itself, that is the camera's absolute i y to a multiple of the spacing,
//!    cannot be seen in the frames: it is `camera_y0_m` when given, else the camera starts in
//!    [0, spacing) and the report says so. The camera's i x is the LED row's i x minus theirs.
//! 4. [`label_body_markers`]: the eight body markers are ordered along their principal axis and
//!    matched, forwards or backwards, to the known spacing (the anterior markers are further
//!    apart, section 5.1); a frame whose labelling is ambiguous is rejected and counted.
//! 5. The metric scale (depth over focal length) is checked against the known marker 2-3
//!    distance; heading ψ is the direction from marker 3 to marker 2 (section 5.2.1).
//! 6. Dropped and rejected frames are filled by cubic splines and flagged; every coordinate is
//!    smoothed by a Savitzky-Golay filter (section 5.1).
//! 7. [`tail_angles`]: per frame, the posterior cubic spline through markers 3-7 in the body
//!    frame, slope 0 at marker 3 (fixed to the actuation module) and the fin's pitch (marker 8
//!    to 7) at marker 7, gives θ_TP (its slope at marker 5) and h_TP; θ_CF and h_CF come from
//!    markers 7 and 8 (section 5.2.3). The anterior spline (markers 1-2, natural at 1, slope 0
//!    at 2) is fitted for the body envelope.
//! 8. [`derive`]: body velocities u, v, r and their rates by Savitzky-Golay differentiation of
//!    the inertial track, in which the camera's own motion has already been added back
//!    (section 5.2.4).

use crate::io::camera::Camera;
use crate::io::markers::Blob;
use crate::io::run::Kinematics;
use crate::track::savgol::SavGol;
use crate::track::spline::{End, Spline, fill_gaps};
use std::f64::consts::TAU;

/// Tracking settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackSettings {
    /// Smoothing of marker coordinates (default window 7, order 3).
    pub smooth: SavGol,
    /// Differentiation for velocities and accelerations (default window 11, order 3).
    pub differentiate: SavGol,
    /// The camera's i y at the first frame (m), which the LEDs know only to a multiple of
    /// their spacing; `None`: the start is put in [0, spacing).
    pub camera_y0_m: Option<f64>,
    /// Largest rms relative mismatch of the marker gaps to the known spacing (default 0.35).
    pub spacing_tolerance: f64,
}

impl Default for TrackSettings {
    fn default() -> Self {
        Self {
            smooth: crate::track::savgol::SMOOTH,
            differentiate: crate::track::savgol::DIFFERENTIATE,
            camera_y0_m: None,
            spacing_tolerance: 0.35,
        }
    }
}

/// What went wrong tracking a run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrackError {
    /// A file of the run.
    #[error(transparent)]
    Run(#[from] crate::io::run::RunError),
    /// A frame.
    #[error(transparent)]
    Frame(#[from] super::vision::FrameError),
    /// Something the run lacks.
    #[error("{0}")]
    Missing(String),
    /// Too few usable frames.
    #[error("{0}")]
    Unusable(String),
}

/// Counts and checks of one tracking run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrackReport {
    /// Frames in the record.
    pub frames: usize,
    /// Frames with no blobs at all (dropped by the camera).
    pub dropped: usize,
    /// Frames whose body markers could not be labelled (wrong count or spacing).
    pub rejected: usize,
    /// Frames labelled with markers missing at an end (those filled by spline).
    pub partial: usize,
    /// Frames without a tank LED.
    pub no_led: usize,
    /// Median over frames of the measured marker 2-3 distance over the known one.
    pub scale_ratio_2_3: f64,
    /// Its 5 % and 95 % quantiles.
    pub scale_ratio_2_3_p5_p95: [f64; 2],
    /// The camera's i y at the first frame (m) and whether it was given or assumed.
    pub camera_y0_m: f64,
    /// True when `camera_y0_m` was given; false when put in [0, spacing).
    pub camera_y0_given: bool,
}

/// Blobs split into (tank LEDs, body markers) by the px margin.
pub fn split_tank_markers<'a>(blobs: &[&'a Blob], cam: &Camera) -> (Vec<&'a Blob>, Vec<&'a Blob>) {
    blobs
        .iter()
        .partition(|b| b.px >= cam.tank_margin_px[0] && b.px <= cam.tank_margin_px[1])
}

/// The camera's (i x, i y mod spacing) from the LEDs' positions in the marker plane; `None`
/// without LEDs.
pub fn camera_position(leds: &[(f64, f64)], cam: &Camera) -> Option<(f64, f64)> {
    if leds.is_empty() {
        return None;
    }
    let s = cam.tank_marker_spacing_m;
    let x = cam.tank_marker_x_m - leds.iter().map(|l| l.0).sum::<f64>() / leds.len() as f64;
    let (mut sn, mut cs) = (0.0, 0.0);
    for l in leds {
        let a = TAU * (-l.1).rem_euclid(s) / s;
        sn += a.sin();
        cs += a.cos();
    }
    Some((x, (s * sn.atan2(cs) / TAU).rem_euclid(s)))
}

/// Markers 1..8 of one frame in the marker plane, `None` where hidden.
type Labelled = [Option<(f64, f64)>; 8];

/// The fewest body markers a frame may show and still be labelled.
pub const MIN_LABELLED: usize = 5;

/// Orders the body markers nose (marker 1) to tail (marker 8) by matching their gaps to the
/// known spacing `gaps` (7 values, nose to tail). With markers missing at an end (hidden, e.g.
/// in the LED margin near a wall), down to [`MIN_LABELLED`] of them, the run of consecutive
/// markers that fits best is chosen and the missing ones are `None`. `None` when the count is
/// out of range or the match is poor or ambiguous.
pub fn label_body_markers(
    points: &[(f64, f64)],
    gaps: &[f64],
    tolerance: f64,
) -> Option<Vec<Option<(f64, f64)>>> {
    let full = gaps.len() + 1;
    if points.len() > full || points.len() < MIN_LABELLED {
        return None;
    }
    let n = points.len() as f64;
    let (mx, my) = (
        points.iter().map(|p| p.0).sum::<f64>() / n,
        points.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p.0 - mx, p.1 - my);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let (ax, ay) = (angle.cos(), angle.sin());
    let mut sorted = points.to_vec();
    sorted.sort_by(|a, b| (a.0 * ax + a.1 * ay).total_cmp(&(b.0 * ax + b.1 * ay)));
    let measured: Vec<f64> = sorted
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .collect();
    let misfit = |m: &[f64], e: &[f64]| -> f64 {
        let s: f64 = m.iter().zip(e).map(|(g, e)| (g / e - 1.0).powi(2)).sum();
        (s / e.len() as f64).sqrt()
    };
    let reversed: Vec<f64> = measured.iter().rev().copied().collect();
    // Candidates: (misfit, reversed?, index of the first marker).
    let mut cands: Vec<(f64, bool, usize)> = Vec::new();
    for o in 0..=full - points.len() {
        let e = &gaps[o..o + measured.len()];
        cands.push((misfit(&measured, e), false, o));
        cands.push((misfit(&reversed, e), true, o));
    }
    cands.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (best, other) = (cands[0], cands[1]);
    if best.0 > tolerance || other.0 < 1.5 * best.0 {
        return None;
    }
    if best.1 {
        sorted.reverse();
    }
    let mut out = vec![None; full];
    for (i, p) in sorted.into_iter().enumerate() {
        out[best.2 + i] = Some(p);
    }
    Some(out)
}

/// Tail plate and caudal fin kinematics from the eight markers in the body frame (b x, b y):
/// (θ_TP, h_TP, θ_CF, h_CF), or `None` if the posterior spline cannot be fitted.
///
/// The posterior spline runs through markers 3-7 as a parametric cubic (x(s), y(s)) in the
/// chord length s, tangent to b x at marker 3 and to the fin's chord (marker 7 to 8) at marker
/// 7, so that a strongly bent tail (the tail plate passes 60° in tight turns, where y(x) would
/// need an infinite slope) is fitted as well as a straight one. θ_TP is the direction of the
/// forward-pointing tangent at marker 5, which equals atan(dy/dx) wherever that is finite.
pub fn tail_angles(body: &[(f64, f64)]) -> Option<(f64, f64, f64, f64)> {
    let (p7, p8) = (body[6], body[7]);
    let theta_cf = (p7.1 - p8.1).atan2(p7.0 - p8.0);
    let knots = &body[2..7];
    let mut sv = vec![0.0];
    for w in knots.windows(2) {
        sv.push(sv[sv.len() - 1] + (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1));
    }
    let xs: Vec<f64> = knots.iter().map(|p| p.0).collect();
    let ys: Vec<f64> = knots.iter().map(|p| p.1).collect();
    // Going aft: at marker 3 along −b x; at marker 7 along the fin, from 7 towards 8.
    let (tx, ty) = (theta_cf.cos(), theta_cf.sin());
    let sx = Spline::new(&sv, &xs, End::Slope(-1.0), End::Slope(-tx))?;
    let sy = Spline::new(&sv, &ys, End::Slope(0.0), End::Slope(-ty))?;
    let s5 = sv[2];
    let theta_tp = (-sy.slope(s5)).atan2(-sx.slope(s5));
    Some((theta_tp, body[4].1, theta_cf, p7.1))
}

/// The tracked run.
#[derive(Debug, Clone, PartialEq)]
pub struct Tracked {
    /// Frame times (s).
    pub t: Vec<f64>,
    /// Marker positions in Σi per frame, markers 1..8 (filled and smoothed).
    pub markers: Vec<[(f64, f64); 8]>,
    /// Camera position in Σi per frame.
    pub camera: Vec<(f64, f64)>,
    /// Heading ψ, unwrapped (rad).
    pub psi: Vec<f64>,
    /// Markers 1..8 in the body frame per frame.
    pub body: Vec<[(f64, f64); 8]>,
    /// (θ_TP, h_TP, θ_CF, h_CF) per frame.
    pub tail: Vec<(f64, f64, f64, f64)>,
    /// Frames filled by splines (dropped, rejected, or with a marker missing).
    pub filled: Vec<bool>,
    /// Counts and checks.
    pub report: TrackReport,
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Tracks a run from its blobs. `frames` is the record's length, `frame_rate_hz` its rate,
/// `marker_body_x_m` the undeformed stations of markers 1..8.
pub fn track(
    blobs: &[Blob],
    frames: usize,
    frame_rate_hz: f64,
    cam: &Camera,
    marker_body_x_m: &[f64],
    settings: &TrackSettings,
) -> Result<Tracked, TrackError> {
    if marker_body_x_m.len() != 8 {
        return Err(TrackError::Missing(
            "run.toml needs [markers] body_x_m with 8 stations".into(),
        ));
    }
    let gaps: Vec<f64> = marker_body_x_m.windows(2).map(|w| w[0] - w[1]).collect();
    let known_23 = gaps[1];
    let t: Vec<f64> = (0..frames).map(|k| k as f64 / frame_rate_hz).collect();
    let mut raw: Vec<Option<Labelled>> = vec![None; frames];
    let mut cam_raw: Vec<Option<(f64, f64)>> = vec![None; frames];
    let (mut dropped, mut rejected, mut no_led, mut partial) = (0, 0, 0, 0);
    let mut ratios = Vec::new();
    let mut start = 0;
    for k in 0..frames {
        while start < blobs.len() && blobs[start].frame < k {
            start += 1;
        }
        let mut end = start;
        while end < blobs.len() && blobs[end].frame == k {
            end += 1;
        }
        let here: Vec<&Blob> = blobs[start..end].iter().collect();
        start = end;
        if here.is_empty() {
            dropped += 1;
            continue;
        }
        let (leds, body) = split_tank_markers(&here, cam);
        let leds: Vec<(f64, f64)> = leds.iter().map(|b| cam.to_plane(b.px, b.py)).collect();
        match camera_position(&leds, cam) {
            Some(c) => cam_raw[k] = Some(c),
            None => no_led += 1,
        }
        let pts: Vec<(f64, f64)> = body.iter().map(|b| cam.to_plane(b.px, b.py)).collect();
        match label_body_markers(&pts, &gaps, settings.spacing_tolerance) {
            Some(m) => {
                if let (Some(a), Some(b)) = (m[1], m[2]) {
                    ratios.push((a.0 - b.0).hypot(a.1 - b.1) / known_23);
                }
                if m.iter().any(Option::is_none) {
                    partial += 1;
                }
                raw[k] = Some(std::array::from_fn(|i| m[i]));
            }
            None => rejected += 1,
        }
    }
    if raw.iter().flatten().count() < settings.smooth.window.max(settings.differentiate.window) {
        return Err(TrackError::Unusable(format!(
            "only {} of {frames} frames could be labelled ({dropped} dropped, {rejected} rejected)",
            raw.iter().flatten().count()
        )));
    }
    // Camera: unwrap the sawtooth over the frames that saw a LED, then fill the rest.
    let s = cam.tank_marker_spacing_m;
    let mut cx = vec![f64::NAN; frames];
    let mut cy = vec![f64::NAN; frames];
    let mut prev: Option<f64> = None;
    for k in 0..frames {
        if let Some((x, y)) = cam_raw[k] {
            let y = match prev {
                Some(p) => y + s * ((p - y) / s).round(),
                None => y,
            };
            cx[k] = x;
            cy[k] = y;
            prev = Some(y);
        }
    }
    let first = cy
        .iter()
        .copied()
        .find(|v| v.is_finite())
        .ok_or_else(|| TrackError::Unusable("no frame shows a tank LED".into()))?;
    let shift = match settings.camera_y0_m {
        Some(y0) => s * ((y0 - first) / s).round(),
        None => 0.0,
    };
    for v in cy.iter_mut() {
        *v += shift;
    }
    let (cx, _) = fill_gaps(&t, &cx);
    let (cy, _) = fill_gaps(&t, &cy);
    let cx = settings.smooth.apply(&cx, 0, 1.0);
    let cy = settings.smooth.apply(&cy, 0, 1.0);
    let filled: Vec<bool> = raw
        .iter()
        .map(|m| m.is_none_or(|m| m.iter().any(Option::is_none)))
        .collect();
    // Markers in Σi: camera plus plane offset; fill, smooth.
    let mut series = vec![vec![f64::NAN; frames]; 16];
    for k in 0..frames {
        if let Some(m) = &raw[k] {
            for (i, p) in m.iter().enumerate() {
                if let Some(p) = p {
                    series[2 * i][k] = cx[k] + p.0;
                    series[2 * i + 1][k] = cy[k] + p.1;
                }
            }
        }
    }
    let series: Vec<Vec<f64>> = series
        .into_iter()
        .map(|v| settings.smooth.apply(&fill_gaps(&t, &v).0, 0, 1.0))
        .collect();
    let markers: Vec<[(f64, f64); 8]> = (0..frames)
        .map(|k| std::array::from_fn(|i| (series[2 * i][k], series[2 * i + 1][k])))
        .collect();
    let mut psi: Vec<f64> = markers
        .iter()
        .map(|m| (m[1].1 - m[2].1).atan2(m[1].0 - m[2].0))
        .collect();
    for k in 1..frames {
        psi[k] += TAU * ((psi[k - 1] - psi[k]) / TAU).round();
    }
    let body: Vec<[(f64, f64); 8]> = markers
        .iter()
        .zip(&psi)
        .map(|(m, &a)| {
            let (sn, cs) = a.sin_cos();
            std::array::from_fn(|i| {
                let (dx, dy) = (m[i].0 - m[2].0, m[i].1 - m[2].1);
                (cs * dx + sn * dy, -sn * dx + cs * dy)
            })
        })
        .collect();
    let tail: Vec<(f64, f64, f64, f64)> = body
        .iter()
        .map(|b| tail_angles(b).unwrap_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN)))
        .collect();
    let mut r5 = ratios.clone();
    let (p5, p95) = (quantile(&mut r5, 0.05), quantile(&mut r5, 0.95));
    let median = quantile(&mut ratios, 0.5);
    Ok(Tracked {
        t,
        camera: cx.into_iter().zip(cy).collect(),
        psi,
        body,
        tail,
        filled,
        markers,
        report: TrackReport {
            frames,
            dropped,
            rejected,
            partial,
            no_led,
            scale_ratio_2_3: median,
            scale_ratio_2_3_p5_p95: [p5, p95],
            camera_y0_m: first + shift,
            camera_y0_given: settings.camera_y0_m.is_some(),
        },
    })
}

impl Tracked {
    /// The run's kinematics.csv columns (with a `filled` flag), keeping the command columns of
    /// `recorded` when it has as many rows.
    pub fn kinematics(&self, recorded: Option<&Kinematics>) -> Kinematics {
        let col = |f: &dyn Fn(usize) -> f64| (0..self.t.len()).map(f).collect::<Vec<f64>>();
        let mut columns = vec![
            ("t_s".to_string(), self.t.clone()),
            ("x_m".into(), col(&|k| self.markers[k][2].0)),
            ("y_m".into(), col(&|k| self.markers[k][2].1)),
            ("psi_rad".into(), self.psi.clone()),
            ("theta_tp_rad".into(), col(&|k| self.tail[k].0)),
            ("h_tp_m".into(), col(&|k| self.tail[k].1)),
            ("theta_cf_rad".into(), col(&|k| self.tail[k].2)),
            ("h_cf_m".into(), col(&|k| self.tail[k].3)),
        ];
        if let Some(r) = recorded.filter(|r| r.len() == self.t.len()) {
            for name in crate::io::run::COMMAND_COLUMNS {
                if let Some(c) = r.column(name) {
                    columns.push((name.to_string(), c.to_vec()));
                }
            }
        }
        columns.push((
            "filled".into(),
            col(&|k| f64::from(u8::from(self.filled[k]))),
        ));
        Kinematics { columns }
    }
}

/// Body velocities and accelerations by Savitzky-Golay differentiation.
#[derive(Debug, Clone, PartialEq)]
pub struct Derived {
    /// Columns: t_s, u, v, r, u̇, v̇, ṙ, camera x, y, camera ẋ, ẏ.
    pub kinematics: Kinematics,
}

/// Differentiates an inertial track (x, y, ψ at spacing `dt`) into body velocities u, v, r and
/// their rates; the camera's position and velocity are kept beside them.
pub fn derive(
    t: &[f64],
    x: &[f64],
    y: &[f64],
    psi: &[f64],
    camera: &[(f64, f64)],
    sg: &SavGol,
) -> Derived {
    let dt = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    let (xd, yd, r) = (sg.apply(x, 1, dt), sg.apply(y, 1, dt), sg.apply(psi, 1, dt));
    let u: Vec<f64> = (0..t.len())
        .map(|k| psi[k].cos() * xd[k] + psi[k].sin() * yd[k])
        .collect();
    let v: Vec<f64> = (0..t.len())
        .map(|k| -psi[k].sin() * xd[k] + psi[k].cos() * yd[k])
        .collect();
    let (ud, vd, rd) = (
        sg.apply(&u, 1, dt),
        sg.apply(&v, 1, dt),
        sg.apply(&r, 1, dt),
    );
    let cxs: Vec<f64> = camera.iter().map(|c| c.0).collect();
    let cys: Vec<f64> = camera.iter().map(|c| c.1).collect();
    let (cvx, cvy) = (sg.apply(&cxs, 1, dt), sg.apply(&cys, 1, dt));
    Derived {
        kinematics: Kinematics {
            columns: vec![
                ("t_s".into(), t.to_vec()),
                ("u_m_s".into(), u),
                ("v_m_s".into(), v),
                ("r_rad_s".into(), r),
                ("udot_m_s2".into(), ud),
                ("vdot_m_s2".into(), vd),
                ("rdot_rad_s2".into(), rd),
                ("camera_x_m".into(), cxs),
                ("camera_y_m".into(), cys),
                ("camera_vx_m_s".into(), cvx),
                ("camera_vy_m_s".into(), cvy),
            ],
        },
    }
}

/// Everything `caudal track` writes for a run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackOutput {
    /// The run's metadata (as read).
    pub meta: crate::io::run::RunMeta,
    /// The camera.
    pub camera: Camera,
    /// The blobs used (from markers.csv, or found in frames/).
    pub blobs: Vec<Blob>,
    /// Whether the blobs came from the frames.
    pub from_frames: bool,
    /// The tracked run.
    pub tracked: Tracked,
    /// kinematics.csv.
    pub kinematics: Kinematics,
    /// derived.csv.
    pub derived: Derived,
    /// RMS difference per channel against the run's own kinematics.csv, where it has one,
    /// over the frames measured in full; y after removing the multiple of the LED spacing
    /// the frames cannot see.
    pub against_recorded: Option<Vec<(String, f64)>>,
}

/// Tracks a run directory: blobs from `frames/` when `from_frames` (else from markers.csv),
/// then [`track`] and [`derive()`].
pub fn track_run(
    dir: &std::path::Path,
    from_frames: bool,
    settings: &TrackSettings,
) -> Result<TrackOutput, TrackError> {
    use crate::io::run::RunMeta;
    let meta_path = dir.join("run.toml");
    let text =
        std::fs::read_to_string(&meta_path).map_err(|source| crate::io::run::RunError::Io {
            path: meta_path.clone(),
            source,
        })?;
    let meta = RunMeta::parse(&text, &meta_path)?;
    let stations = meta.marker_body_x_m.clone().ok_or_else(|| {
        TrackError::Missing(format!(
            "{}: key `markers.body_x_m`: missing (tracking needs the marker stations)",
            meta_path.display()
        ))
    })?;
    let camera = Camera::load(&dir.join("camera.toml"))?;
    let kin_path = dir.join("kinematics.csv");
    let recorded = if kin_path.exists() {
        let t =
            std::fs::read_to_string(&kin_path).map_err(|source| crate::io::run::RunError::Io {
                path: kin_path.clone(),
                source,
            })?;
        Some(Kinematics::parse(&t, &kin_path)?)
    } else {
        None
    };
    let blobs = if from_frames {
        let fdir = dir.join("frames");
        let mut names: Vec<(usize, std::path::PathBuf)> = std::fs::read_dir(&fdir)
            .map_err(|source| crate::io::run::RunError::Io {
                path: fdir.clone(),
                source,
            })?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter_map(|p| {
                let stem = p.file_stem()?.to_str()?.parse::<usize>().ok()?;
                (p.extension()? == "png").then_some((stem, p))
            })
            .collect();
        names.sort();
        if names.is_empty() {
            return Err(TrackError::Missing(format!(
                "{}: no NNNNNN.png frames",
                fdir.display()
            )));
        }
        let mut all = Vec::new();
        for (k, p) in names {
            let f = super::vision::Frame::load(&p)?;
            let b = super::vision::blobs(&f, k, k as f64 / meta.frame_rate_hz, 4);
            if b.is_empty() {
                return Err(TrackError::Unusable(format!(
                    "{}: no markers in this frame (Otsu found no blob)",
                    p.display()
                )));
            }
            all.extend(b);
        }
        all
    } else {
        crate::io::markers::load(&dir.join("markers.csv"))?
    };
    let last = blobs.last().map_or(0, |b| b.frame + 1);
    let frames = recorded.as_ref().map_or(last, |r| r.len().max(last));
    let tracked = track(
        &blobs,
        frames,
        meta.frame_rate_hz,
        &camera,
        &stations,
        settings,
    )?;
    let kinematics = tracked.kinematics(recorded.as_ref());
    let x: Vec<f64> = tracked.markers.iter().map(|m| m[2].0).collect();
    let y: Vec<f64> = tracked.markers.iter().map(|m| m[2].1).collect();
    let derived = derive(
        &tracked.t,
        &x,
        &y,
        &tracked.psi,
        &tracked.camera,
        &settings.differentiate,
    );
    let against_recorded = recorded.as_ref().filter(|r| r.len() == frames).map(|r| {
        let filled = kinematics.column("filled").unwrap_or(&[]).to_vec();
        crate::io::run::REQUIRED_COLUMNS[1..]
            .iter()
            .map(|name| {
                let a = kinematics.column(name).unwrap_or(&[]);
                let b = r.column(name).unwrap_or(&[]);
                let pairs: Vec<(f64, f64)> = a
                    .iter()
                    .zip(b)
                    .zip(&filled)
                    .filter(|((p, q), f)| p.is_finite() && q.is_finite() && **f == 0.0)
                    .map(|((p, q), _)| (*p, *q))
                    .collect();
                let mut offset = 0.0;
                if *name == "y_m" && !pairs.is_empty() {
                    let s = camera.tank_marker_spacing_m;
                    let mean = pairs.iter().map(|(p, q)| p - q).sum::<f64>() / pairs.len() as f64;
                    offset = s * (mean / s).round();
                }
                let rms = (pairs
                    .iter()
                    .map(|(p, q)| (p - offset - q).powi(2))
                    .sum::<f64>()
                    / pairs.len().max(1) as f64)
                    .sqrt();
                (name.to_string(), rms)
            })
            .collect()
    });
    Ok(TrackOutput {
        meta,
        camera,
        blobs,
        from_frames,
        tracked,
        kinematics,
        derived,
        against_recorded,
    })
}

//! The tracking chain on the open example with frames: blobs from frames against the run's
//! own markers.csv, and (below) markers to kinematics against its true kinematics.

use crate::common;

use caudal::io::markers;
use caudal::track::vision::{Frame, blobs};
use std::path::{Path, PathBuf};

/// The runs with frames: the tests' own rig recording, and the example run where
/// `../shared/data` is beside the checkout.
fn frames_runs() -> Vec<PathBuf> {
    let mut v = vec![common::rig_fixtures().join("with-frames")];
    v.extend(common::shared("open-frames/run-01"));
    v
}

fn frames_run() -> PathBuf {
    common::rig_fixtures().join("with-frames")
}

/// Every frame gives as many blobs as markers.csv records, each within 2 px of a recorded one
/// and 0.3 px rms (the example's stated blob noise); the worst cases are blobs cut by the
/// image edge, where any centroid is biased.
#[test]
fn frames_give_the_recorded_blobs() {
    for run in frames_runs() {
        blobs_match(&run);
    }
}

fn blobs_match(run: &Path) {
    let recorded = markers::load(&run.join("markers.csv")).unwrap();
    let mut worst: f64 = 0.0;
    let mut sum2 = 0.0;
    let mut n = 0usize;
    let mut frames = 0;
    for frame in (0..180).step_by(7) {
        let path = run.join("frames").join(format!("{frame:06}.png"));
        let want: Vec<_> = recorded.iter().filter(|b| b.frame == frame).collect();
        if !path.exists() {
            assert!(want.is_empty(), "frame {frame} has no PNG but has markers");
            continue;
        }
        frames += 1;
        let f = Frame::load(&path).unwrap();
        let got = blobs(&f, frame, 0.0, 4);
        assert_eq!(
            got.len(),
            want.len(),
            "frame {frame}: {} blobs found, {} recorded",
            got.len(),
            want.len()
        );
        for w in &want {
            let d = got
                .iter()
                .map(|g| (g.px - w.px).hypot(g.py - w.py))
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
            sum2 += d * d;
            n += 1;
        }
    }
    let rms = (sum2 / n as f64).sqrt();
    eprintln!("{frames} frames, {n} blobs: centroid distance rms {rms:.3} px, worst {worst:.3} px");
    assert!(rms < 0.3, "rms centroid distance {rms} px");
    assert!(worst < 2.0, "worst centroid distance {worst} px");
}

use caudal::io::camera::Camera;
use caudal::io::run::Run;
use caudal::track::{TrackSettings, track};

/// RMS error per channel of a tracked run against the run's own kinematics, over the frames
/// measured in full (not filled); y after removing the multiple of the LED spacing that the
/// frames cannot see.
fn errors(run_dir: &Path) -> (Vec<(&'static str, f64)>, caudal::track::TrackReport) {
    let run = Run::load(run_dir).unwrap();
    let cam = Camera::load(&run_dir.join("camera.toml")).unwrap();
    let blobs = markers::load(&run_dir.join("markers.csv")).unwrap();
    let n = run.kinematics.len();
    let tr = track(
        &blobs,
        n,
        run.meta.frame_rate_hz,
        &cam,
        run.meta.marker_body_x_m.as_ref().unwrap(),
        &TrackSettings::default(),
    )
    .unwrap();
    let ours = tr.kinematics(Some(&run.kinematics));
    let mut out = Vec::new();
    for name in [
        "x_m",
        "y_m",
        "psi_rad",
        "theta_tp_rad",
        "h_tp_m",
        "theta_cf_rad",
        "h_cf_m",
    ] {
        let a = ours.column(name).unwrap();
        let b = run.kinematics.column(name).unwrap();
        let filled = ours.column("filled").unwrap();
        let pairs: Vec<(f64, f64)> = a
            .iter()
            .zip(b)
            .zip(filled)
            .filter(|((x, y), f)| x.is_finite() && y.is_finite() && **f == 0.0)
            .map(|((x, y), _)| (*x, *y))
            .collect();
        let mut offset = 0.0;
        if name == "y_m" {
            let mean = pairs.iter().map(|(x, y)| x - y).sum::<f64>() / pairs.len() as f64;
            offset = cam.tank_marker_spacing_m * (mean / cam.tank_marker_spacing_m).round();
        }
        let rms = (pairs
            .iter()
            .map(|(x, y)| (x - offset - y).powi(2))
            .sum::<f64>()
            / pairs.len() as f64)
            .sqrt();
        out.push((name, rms));
    }
    (out, tr.report)
}

/// Markers to kinematics on every example run, against the runs' own kinematics (true values
/// plus the stated noise: about 0.3 mm, 6 mrad for ψ, 12-15 mrad for the tail angles).
#[test]
fn markers_give_the_recorded_kinematics() {
    let mut runs: Vec<PathBuf> = vec![
        common::rig_fixtures().join("with-frames"),
        common::rig_fixtures().join("turn"),
    ];
    for r in [
        "open-frames/run-01",
        "open-nominal/run-01",
        "open-nominal/run-02",
        "open-nominal/run-03",
    ] {
        runs.extend(common::shared(r));
    }
    for path in runs {
        let run = path.display().to_string();
        let (e, report) = errors(&path);
        eprintln!("{run}: {report:?}");
        assert!(
            report.rejected + report.dropped < report.frames / 20,
            "{run}: too many frames lost"
        );
        eprintln!("{run}: rms error {e:?}");
        assert!(
            (report.scale_ratio_2_3 - 1.0).abs() < 0.03,
            "{run}: scale check {}",
            report.scale_ratio_2_3
        );
        let fixture = path.starts_with(common::rig_fixtures());
        for (name, rms) in e {
            // About twice what the four example runs give (x, y 0.35 mm; ψ 8 mrad; θ_TP 37-43
            // mrad; θ_CF 17-20 mrad; h_TP 0.6 mm; h_CF 0.9-1.0 mm). On the tests' own rig
            // recordings θ_TP is worse (80 mrad): their tail plate turns rigidly about marker 5
            // while the posterior spline through markers 3-7 bends smoothly.
            let tol = match name {
                "x_m" | "y_m" => 1e-3,
                "h_tp_m" | "h_cf_m" => 2e-3,
                "psi_rad" => 0.02,
                "theta_cf_rad" => 0.04,
                "theta_tp_rad" if fixture => 0.16,
                _ => 0.08,
            };
            assert!(rms < tol, "{run}: {name} rms error {rms} (tolerance {tol})");
        }
    }
}

/// Frames to kinematics in one go (`caudal track --from-frames`): as close to the truth as from
/// the recorded blobs.
#[test]
fn frames_to_kinematics_end_to_end() {
    for run in frames_runs() {
        frames_to_kinematics(&run);
    }
}

fn frames_to_kinematics(run: &Path) {
    let o = caudal::track::track_run(run, true, &TrackSettings::default()).unwrap();
    assert!(o.from_frames);
    let e = o.against_recorded.clone().unwrap();
    eprintln!("from frames: {e:?}");
    for (name, rms) in e {
        let tol = if name.starts_with("theta") {
            0.08
        } else if name == "psi_rad" {
            0.02
        } else {
            2e-3
        };
        assert!(rms < tol, "{name}: {rms}");
    }
    assert!(
        caudal::report::figures::tracking_png(&o)
            .unwrap()
            .starts_with(b"\x89PNG")
    );
}

/// A frame in which Otsu finds no marker is a clear error naming the frame.
#[test]
fn a_frame_without_markers_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let src = frames_run();
    for f in ["run.toml", "camera.toml"] {
        std::fs::copy(src.join(f), dir.path().join(f)).unwrap();
    }
    std::fs::create_dir(dir.path().join("frames")).unwrap();
    std::fs::copy(
        src.join("frames/000000.png"),
        dir.path().join("frames/000000.png"),
    )
    .unwrap();
    let black = image::GrayImage::new(640, 480);
    black.save(dir.path().join("frames/000001.png")).unwrap();
    let e = caudal::track::track_run(dir.path(), true, &TrackSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("000001.png") && e.contains("no markers"), "{e}");
    // And without the marker stations, tracking says what it needs.
    let mut meta: toml::Table = std::fs::read_to_string(dir.path().join("run.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert!(meta.remove("markers").is_some());
    std::fs::write(dir.path().join("run.toml"), toml::to_string(&meta).unwrap()).unwrap();
    let e = caudal::track::track_run(dir.path(), true, &TrackSettings::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("markers.body_x_m"), "{e}");
}

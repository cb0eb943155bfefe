//! Otsu's threshold, Savitzky-Golay filters, cubic splines and undistortion against peer
//! libraries (scikit-image, SciPy, OpenCV), whose outputs `tools/golden.py` computed once into
//! `tests/golden/peers.json`.

use caudal::track::savgol::SavGol;
use caudal::track::spline::{End, Spline};
use caudal::track::vision::{Frame, otsu_threshold};
use serde_json::Value;

use crate::common;

fn golden() -> Value {
    serde_json::from_str(&std::fs::read_to_string("tests/golden/peers.json").unwrap()).unwrap()
}

fn floats(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn otsu_matches_scikit_image() {
    let g = golden();
    // The golden thresholds of the example frames, where they are beside the checkout; the
    // synthetic image below always.
    let frames = common::shared("open-frames/run-01/frames");
    for (name, t) in g["otsu"]["frames"].as_object().unwrap() {
        let Some(frames) = &frames else { break };
        let f = Frame::load(&frames.join(name)).unwrap();
        assert_eq!(
            otsu_threshold(&f.pixels),
            Some(t.as_u64().unwrap() as u8),
            "{name}"
        );
    }
    let px: Vec<u8> = g["otsu"]["synthetic"]["pixels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as u8)
        .collect();
    assert_eq!(
        otsu_threshold(&px),
        Some(g["otsu"]["synthetic"]["threshold"].as_u64().unwrap() as u8)
    );
}

#[test]
fn savgol_matches_scipy() {
    let g = golden();
    let y = floats(&g["savgol"]["y"]);
    let delta = g["savgol"]["delta"].as_f64().unwrap();
    for c in g["savgol"]["cases"].as_array().unwrap() {
        let sg = SavGol {
            window: c["window"].as_u64().unwrap() as usize,
            order: c["order"].as_u64().unwrap() as usize,
        };
        let deriv = c["deriv"].as_u64().unwrap() as usize;
        let want = floats(&c["out"]);
        let got = sg.apply(&y, deriv, delta);
        let scale = want.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (k, (a, b)) in got.iter().zip(&want).enumerate() {
            assert!(
                (a - b).abs() <= 1e-9 * scale.max(1.0),
                "{sg:?} deriv {deriv} sample {k}: {a} vs SciPy {b}"
            );
        }
    }
}

#[test]
fn splines_match_scipy() {
    let g = &golden()["spline"];
    let (x, y, at) = (floats(&g["x"]), floats(&g["y"]), floats(&g["at"]));
    let nat = Spline::new(&x, &y, End::Natural, End::Natural).unwrap();
    let first = g["clamped_first_slope"].as_f64().unwrap();
    let last = g["clamped_last_slope"].as_f64().unwrap();
    let cl = Spline::new(&x, &y, End::Slope(first), End::Slope(last)).unwrap();
    for (k, t) in at.iter().enumerate() {
        assert!((nat.value(*t) - floats(&g["natural"])[k]).abs() < 1e-12);
        assert!((nat.slope(*t) - floats(&g["natural_slope"])[k]).abs() < 1e-10);
        assert!((cl.value(*t) - floats(&g["clamped"])[k]).abs() < 1e-12);
        assert!((cl.slope(*t) - floats(&g["clamped_slope"])[k]).abs() < 1e-10);
    }
}

#[test]
fn undistortion_matches_opencv() {
    let g = &golden()["undistort"];
    let cam = common::camera();
    for (p, n) in g["pixels"]
        .as_array()
        .unwrap()
        .iter()
        .zip(g["normalised"].as_array().unwrap())
    {
        let (p, n) = (floats(p), floats(n));
        let (x, y) = cam.undistort(p[0], p[1]);
        // OpenCV iterates to its own criteria; agreement to 1e-6 in normalised units is
        // 1e-3 px at the image corners.
        assert!(
            (x - n[0]).abs() < 1e-6 && (y - n[1]).abs() < 1e-6,
            "pixel {p:?}: ({x}, {y}) vs OpenCV {n:?}"
        );
    }
}

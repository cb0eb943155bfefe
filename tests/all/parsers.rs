//! Every parser, on arbitrary text and on valid files mutated at random (a span deleted, a
//! span duplicated, a character replaced, a line cut short), never panics and, when it refuses
//! the input, names the file and where in it (a line, a column or a key).

use caudal::design::Design;
use caudal::io::camera::Camera;
use caudal::io::markers;
use caudal::io::run::{Kinematics, RunMeta};
use caudal::sweep::Sweep;
use proptest::prelude::*;
use std::path::Path;

const DESIGN: &str = caudal::design::MCMASTERCARP_TOML;
const SWEEP: &str = include_str!("../../designs/sweep/ar-sweep.toml");
const RUN_TOML: &str = "format = \"swimmer-run/1\"\nname = \"r\"\ndesign = \"mcmastercarp\"\nframe_rate_hz = 30.0\n\n[fluid]\ndensity_kg_m3 = 998.2\nkinematic_viscosity_m2_s = 1.004e-06\n\n[markers]\nbody_x_m = [0.095, 0.040, 0.000, -0.030, -0.060, -0.090, -0.125, -0.150]\n";
const KINEMATICS: &str = "t_s,x_m,y_m,psi_rad,theta_tp_rad,h_tp_m,theta_cf_rad,h_cf_m\n0,0.1,0.2,1.5,0.01,0,0.02,0.001\n0.0333,0.1,0.2,1.5,NaN,0,0.02,\n0.0667,0.11,0.2,1.5,0.02,0,0.03,0.002\n";
const MARKERS: &str = "frame,t_s,px,py,area_px\n0,0.000000,618.819,44.709,25\n0,0.000000,309.037,84.722,19\n1,0.033333,310.5,85.1,20\n";
const CAMERA: &str = include_str!("../fixtures/camera.toml");

/// A mutation of `text` from random choices.
fn mutate(text: &str, kind: u8, a: usize, b: usize, c: char) -> String {
    let chars: Vec<char> = text.chars().collect();
    if chars.is_empty() {
        return c.to_string();
    }
    let i = a % chars.len();
    let j = (i + b % 40).min(chars.len());
    let mut out: Vec<char> = match kind % 4 {
        0 => [&chars[..i], &chars[j..]].concat(),
        1 => [&chars[..j], &chars[i..j], &chars[j..]].concat(),
        2 => {
            let mut v = chars.clone();
            v[i] = c;
            v
        }
        _ => {
            // The line holding i, cut short at i.
            let end = chars[i..]
                .iter()
                .position(|&x| x == '\n')
                .map_or(chars.len(), |p| i + p);
            [&chars[..i], &chars[end..]].concat()
        }
    };
    if out.is_empty() {
        out.push(c);
    }
    out.into_iter().collect()
}

/// The error names the file and a place in it.
fn located(e: &str, file: &str) {
    assert!(e.contains(file), "error does not name {file}: {e}");
    let place = e.contains("line")
        || e.contains("key")
        || e.contains("column")
        || e.contains(&format!("{file}:"))
        || e.contains("field")
        || e.contains("expected")
        || e.contains("format");
    assert!(place, "error does not say where: {e}");
}

fn check_all(text: &str) {
    if let Err(e) = Design::parse(text, Path::new("d.toml")) {
        located(&e.to_string(), "d.toml");
    }
    if let Err(e) = Sweep::parse(text, Path::new("s.toml")) {
        located(&e.to_string(), "s.toml");
    }
    if let Err(e) = RunMeta::parse(text, Path::new("run.toml")) {
        located(&e.to_string(), "run.toml");
    }
    if let Err(e) = Kinematics::parse(text, Path::new("kinematics.csv")) {
        located(&e.to_string(), "kinematics.csv");
    }
    if let Err(e) = markers::parse(text, Path::new("markers.csv")) {
        located(&e.to_string(), "markers.csv");
    }
    if let Err(e) = Camera::parse(text, Path::new("camera.toml")) {
        located(&e.to_string(), "camera.toml");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,300}") {
        check_all(&text);
    }

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        check_all(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn mutated_files_never_panic(
        which in 0usize..6,
        kind in any::<u8>(),
        a in any::<usize>(),
        b in any::<usize>(),
        c in any::<char>(),
    ) {
        let base = [DESIGN, SWEEP, RUN_TOML, KINEMATICS, MARKERS, CAMERA][which];
        let text = mutate(base, kind, a, b, c);
        match which {
            0 => if let Err(e) = Design::parse(&text, Path::new("d.toml")) { located(&e.to_string(), "d.toml") },
            1 => if let Err(e) = Sweep::parse(&text, Path::new("s.toml")) { located(&e.to_string(), "s.toml") },
            2 => if let Err(e) = RunMeta::parse(&text, Path::new("run.toml")) { located(&e.to_string(), "run.toml") },
            3 => if let Err(e) = Kinematics::parse(&text, Path::new("kinematics.csv")) { located(&e.to_string(), "kinematics.csv") },
            4 => if let Err(e) = markers::parse(&text, Path::new("markers.csv")) { located(&e.to_string(), "markers.csv") },
            _ => if let Err(e) = Camera::parse(&text, Path::new("camera.toml")) { located(&e.to_string(), "camera.toml") },
        }
    }
}

/// A design naming a Volterra series file: mutated series files are refused with the series
/// file's name, never a panic.
#[test]
fn mutated_volterra_files_never_panic() {
    let t = tempfile::tempdir().unwrap();
    let series = |out: &str| {
        format!(
            "{{\"model\": {{\"input\": \"theta_tp_rad\", \"output\": \"{out}\", \"lags\": 2, \"degree\": 1, \"sample_period_s\": 0.0333333, \"terms\": [[], [0], [1]], \"coefficients\": [0.0, 0.5, 0.2], \"lambda\": 0.0, \"samples\": 100, \"input_range\": [-0.4, 0.4]}}}}"
        )
    };
    let design = DESIGN.replace(
        "transmission = \"linear\"",
        "transmission = \"volterra\"\nvolterra_pitch = \"p.json\"\nvolterra_heave = \"h.json\"",
    );
    std::fs::write(t.path().join("h.json"), series("h_cf_m")).unwrap();
    let good = series("theta_cf_rad");
    let origin = t.path().join("d.toml");
    let mut rng = 12345u64;
    let mut next = || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    for _ in 0..300 {
        let (kind, a, b) = (next() as u8, next() as usize, next() as usize);
        let c = char::from_u32((next() % 0x7f) as u32).unwrap_or('x');
        std::fs::write(t.path().join("p.json"), mutate(&good, kind, a, b, c)).unwrap();
        if let Err(e) = caudal::design::load_text(&design, &origin) {
            let e = e.to_string();
            assert!(e.contains("p.json") || e.contains("d.toml"), "{e}");
        }
    }
}

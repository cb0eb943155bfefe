//! swimmer-run/1: round trips, the example runs, and the malformed-input paths.

use caudal::design::Design;
use caudal::engine::record::to_run;
use caudal::engine::simulate::{SimConfig, rest_state, simulate};
use caudal::io::run::{Kinematics, Run, RunMeta};
use caudal::model::swimmer::Mode;
use std::path::Path;

use crate::common;

#[test]
fn simulated_run_round_trips_exactly() {
    let d = Design::mcmastercarp();
    let sw = d.swimmer();
    for mode in [Mode::Planar, Mode::SixDof] {
        let cfg = SimConfig {
            duration_s: 4.0,
            dt_s: 0.002,
            frame_rate_hz: 30.0,
            mode,
            inputs: d.default_inputs(),
            initial: rest_state(),
        };
        let tr = simulate(&sw, &cfg);
        let mut run = to_run(&d, &sw, &cfg, &tr, "rt");
        // A missing value must survive as missing.
        run.kinematics.columns[1].1[5] = f64::NAN;
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("rt");
        run.save(&out, &[]).unwrap();
        let back = Run::load(&out).unwrap();
        assert_eq!(run.meta, back.meta);
        assert!(run.kinematics.same_as(&back.kinematics));
        assert!(back.kinematics.columns[1].1[5].is_nan());
        // Nothing but the run is left in the parent directory.
        let names: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("rt")]);
        // Writing again replaces it atomically.
        run.save(&out, &[]).unwrap();
        assert!(Run::load(&out).unwrap().kinematics.same_as(&run.kinematics));
    }
}

/// Recorded runs load, keep dropped frames as NaN, and read back unchanged: the tests' own
/// collection always, and the example collections where `../shared/data` is beside the
/// checkout.
#[test]
fn example_runs_load() {
    let t = tempfile::tempdir().unwrap();
    let own = common::collection(t.path());
    assert_eq!(check_collection(&own, "fixture-swimmer"), 3);
    let mut n = 0;
    for coll in ["open-nominal", "open-skin-friction", "open-frames"] {
        if let Some(dir) = common::shared(coll) {
            n += check_collection(&dir, "mcmastercarp");
        }
    }
    if common::shared("").is_some() {
        assert_eq!(n, 7, "the example collections hold 7 runs");
    }
}

fn check_collection(root: &Path, design: &str) -> usize {
    let mut n = 0;
    {
        for entry in std::fs::read_dir(root).unwrap() {
            let dir = entry.unwrap().path();
            if !dir.is_dir() {
                continue;
            }
            let run = Run::load(&dir).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(run.meta.design.as_deref(), Some(design));
            assert_eq!(run.meta.frame_rate_hz, 30.0);
            assert!(run.kinematics.len() > 100);
            let x = run.kinematics.column("x_m").unwrap();
            // Dropped frames are NaN, never zero, and time is always present.
            assert!(
                x.iter().any(|v| v.is_nan()),
                "{}: expected a dropped frame",
                dir.display()
            );
            assert!(x.iter().all(|v| v.is_nan() || *v != 0.0));
            assert!(
                run.kinematics
                    .column("cmd_amp_rad")
                    .unwrap()
                    .iter()
                    .all(|v| v.is_finite())
            );
            // Read and written back unchanged (numbers in shortest exact form).
            let text = run.kinematics.to_csv();
            let again = Kinematics::parse(&text, Path::new("again.csv")).unwrap();
            assert!(again.same_as(&run.kinematics));
            let meta = RunMeta::parse(&run.meta.to_toml(), Path::new("again.toml")).unwrap();
            assert_eq!(meta, run.meta);
            n += 1;
        }
    }
    n
}

const GOOD: &str = "t_s,x_m,y_m,psi_rad,theta_tp_rad,h_tp_m,theta_cf_rad,h_cf_m\n\
                    0.0,1,2,3,4,5,6,7\n\
                    0.1,1,,3,NaN,5,6,7\n";

fn csv_err(text: &str) -> String {
    Kinematics::parse(text, Path::new("k.csv"))
        .unwrap_err()
        .to_string()
}

#[test]
fn kinematics_errors_name_line_and_column() {
    let k = Kinematics::parse(GOOD, Path::new("k.csv")).unwrap();
    assert!(k.column("y_m").unwrap()[1].is_nan());
    assert!(k.column("theta_tp_rad").unwrap()[1].is_nan());
    let e = csv_err(&GOOD.replace("h_cf_m", "h_cf"));
    assert!(
        e.starts_with("k.csv:1") && e.contains("bad header") && e.contains("`h_cf_m`"),
        "{e}"
    );
    let e = csv_err(&GOOD.replace("0.1,1,,3", "0.1,1,3"));
    assert!(
        e.starts_with("k.csv:3") && e.contains("expected 8 fields") && e.contains("found 7"),
        "{e}"
    );
    let e = csv_err(&GOOD.replace("0.1,1,,3", "0.0,1,,3"));
    assert!(
        e.starts_with("k.csv:3:1") && e.contains("time must increase"),
        "{e}"
    );
    let e = csv_err(&GOOD.replace("0.1,1,,3", "0.1,1,abc,3"));
    assert!(
        e.starts_with("k.csv:3:3") && e.contains("`y_m`") && e.contains("`abc`"),
        "{e}"
    );
    let e = csv_err(&GOOD.replace("0.1,1", ",1"));
    assert!(
        e.starts_with("k.csv:3:1") && e.contains("time must be given"),
        "{e}"
    );
    let e = csv_err("t_s,x_m,y_m,psi_rad,theta_tp_rad,h_tp_m,theta_cf_rad,h_cf_m\n");
    assert!(e.contains("no data rows"), "{e}");
    let e = csv_err("");
    assert!(e.contains("header"), "{e}");
    let e = csv_err(&GOOD.replace("h_tp_m", "x_m"));
    assert!(e.contains("repeated") || e.contains("missing"), "{e}");
}

const META: &str = "format = \"swimmer-run/1\"\nname = \"r\"\nframe_rate_hz = 30.0\n\
                    [fluid]\ndensity_kg_m3 = 998.2\nkinematic_viscosity_m2_s = 1.0e-6\n";

fn meta_err(text: &str) -> String {
    RunMeta::parse(text, Path::new("run.toml"))
        .unwrap_err()
        .to_string()
}

#[test]
fn run_toml_errors_name_the_key() {
    let m = RunMeta::parse(
        &format!("{META}[extra]\nwho = \"kept\"\n"),
        Path::new("run.toml"),
    )
    .unwrap();
    assert!(m.extra.contains_key("extra"), "unknown keys are kept");
    let e = meta_err(&META.replace("swimmer-run/1", "swimmer-run/2"));
    assert!(
        e.contains("run.toml") && e.contains("`format`") && e.contains("unknown format version"),
        "{e}"
    );
    let e = meta_err(&META.replace("name = \"r\"\n", ""));
    assert!(e.contains("`name`") && e.contains("missing"), "{e}");
    let e = meta_err(&META.replace("frame_rate_hz = 30.0", "frame_rate_hz = -30.0"));
    assert!(
        e.contains("`frame_rate_hz`") && e.contains("positive"),
        "{e}"
    );
    let e = meta_err(&META.replace("density_kg_m3 = 998.2\n", ""));
    assert!(e.contains("`fluid.density_kg_m3`"), "{e}");
    let e = meta_err(&format!("{META}[markers]\nbody_x_m = [1.0, 2.0]\n"));
    assert!(
        e.contains("`markers.body_x_m`") && e.contains("8 numbers"),
        "{e}"
    );
    let e = meta_err("format = ");
    assert!(e.contains("run.toml") && e.contains("line"), "{e}");
}

#[test]
fn missing_run_files_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let e = Run::load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("run.toml"), "{e}");
    std::fs::write(dir.path().join("run.toml"), META).unwrap();
    let e = Run::load(dir.path()).unwrap_err().to_string();
    assert!(e.contains("kinematics.csv"), "{e}");
}

/// Floats read from run.toml and camera.toml are finite and of sensible magnitude, or the
/// error names the file and the key.
#[test]
fn absurd_magnitudes_are_refused_with_the_key() {
    let cam = include_str!("../fixtures/camera.toml");
    for (from, to, key) in [
        (
            "focal_px = [865.005, 857.146]",
            "focal_px = [8.6e300, 857.146]",
            "focal_px",
        ),
        (
            "marker_plane_depth_m = 0.80",
            "marker_plane_depth_m = 1e9",
            "rig.marker_plane_depth_m",
        ),
        ("kc = [-0.4651,", "kc = [-465100.0,", "kc"),
    ] {
        assert!(cam.contains(from), "{from}");
        let e = caudal::io::camera::Camera::parse(&cam.replace(from, to), Path::new("c.toml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("c.toml") && e.contains(key), "{e}");
    }
    let meta = "format = \"swimmer-run/1\"\nname = \"r\"\nframe_rate_hz = 1e9\n\n[fluid]\ndensity_kg_m3 = 998.2\nkinematic_viscosity_m2_s = 1.004e-06\n";
    let e = RunMeta::parse(meta, Path::new("run.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("run.toml") && e.contains("frame_rate_hz"), "{e}");
    let k = "t_s,x_m,y_m,psi_rad,theta_tp_rad,h_tp_m,theta_cf_rad,h_cf_m\n0,inf,0,0,0,0,0,0\n";
    let e = Kinematics::parse(k, Path::new("k.csv"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("k.csv:2:2"), "{e}");
}

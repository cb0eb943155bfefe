//! The identified (Volterra) tail transmission: fitted on simulated recordings, plugged into
//! the simulator through a design file, and checked for stability and extrapolation.

use caudal::design::Design;
use caudal::engine::simulate::{SimConfig, rest_state, simulate, summarize};
use caudal::ident::volterra::{Volterra, nrmse};
use caudal::io::run::{Run, collection};
use caudal::model::swimmer::Mode;
use std::path::Path;

mod common;

/// The tests' own collection of simulated runs (straight, and turning both ways).
fn runs() -> Vec<Run> {
    static DIR: std::sync::OnceLock<tempfile::TempDir> = std::sync::OnceLock::new();
    let dir = DIR.get_or_init(|| {
        let t = tempfile::tempdir().unwrap();
        common::collection(t.path());
        t
    });
    collection(dir.path())
        .unwrap()
        .iter()
        .map(|d| Run::load(d).unwrap())
        .collect()
}

fn fit(runs: &[Run], output: &str) -> Volterra {
    let pairs: Vec<(Vec<f64>, Vec<f64>)> = runs[..2]
        .iter()
        .map(|r| {
            (
                r.kinematics.column("theta_tp_rad").unwrap().to_vec(),
                r.kinematics.column(output).unwrap().to_vec(),
            )
        })
        .collect();
    Volterra::fit(
        "theta_tp_rad",
        output,
        &pairs,
        3,
        2,
        1.0 / runs[0].meta.frame_rate_hz,
    )
    .unwrap()
}

/// Fitted on runs 1-2, the series predict run 3's fin motion far better than its mean (the
/// thesis' figures 5-11 and 5-12 relationships).
#[test]
fn kernels_predict_a_held_out_run() {
    // On the tests' own runs the fin's pitch reaches 0.7 rad, so h_CF (with sin θ) is further
    // from a degree-2 series than on the example runs.
    predict_held_out(&runs(), [0.35, 0.25]);
    if let Some(d) = common::shared("open-nominal") {
        let r: Vec<Run> = collection(&d)
            .unwrap()
            .iter()
            .map(|p| Run::load(p).unwrap())
            .collect();
        predict_held_out(&r, [0.35, 0.15]);
    }
}

fn predict_held_out(r: &[Run], limits: [f64; 2]) {
    for (output, limit) in [("theta_cf_rad", limits[0]), ("h_cf_m", limits[1])] {
        let m = fit(r, output);
        let u = r[2].kinematics.column("theta_tp_rad").unwrap();
        let e = nrmse(r[2].kinematics.column(output).unwrap(), &m.predict(u));
        eprintln!("{output}: held-out NRMSE {e:.4}");
        assert!(e < limit, "{output}: NRMSE {e}");
    }
}

fn volterra_design(dir: &Path) -> String {
    let r = runs();
    for (name, output) in [("pitch.json", "theta_cf_rad"), ("heave.json", "h_cf_m")] {
        let m = fit(&r, output);
        std::fs::write(
            dir.join(name),
            serde_json::to_string(&serde_json::json!({ "model": m })).unwrap(),
        )
        .unwrap();
    }
    caudal::design::MCMASTERCARP_TOML.replace(
        "transmission = \"linear\"",
        "transmission = \"volterra\"\nvolterra_pitch = \"pitch.json\"\nvolterra_heave = \"heave.json\"",
    )
}

/// A swimmer driven through its measured transmission stays stable over 30 s and swims.
#[test]
fn identified_transmission_swims_stably() {
    let dir = tempfile::tempdir().unwrap();
    let text = volterra_design(dir.path());
    std::fs::write(dir.path().join("fitted.toml"), &text).unwrap();
    let d = caudal::design::load(&dir.path().join("fitted.toml")).unwrap();
    let sw = d.swimmer();
    assert!(matches!(
        sw.transmission,
        caudal::model::caudal_fin::Transmission::Volterra(_)
    ));
    let mut inputs = d.default_inputs();
    inputs.tail.amp_rad = 0.28; // the example runs' amplitude
    for mode in [Mode::Planar, Mode::SixDof] {
        let cfg = SimConfig {
            duration_s: 30.0,
            dt_s: 0.002,
            frame_rate_hz: 30.0,
            mode,
            inputs,
            initial: rest_state(),
        };
        let tr = simulate(&sw, &cfg);
        assert!(tr.failure.is_none(), "{mode:?}: {:?}", tr.failure);
        let s = summarize(&d, &sw, &cfg, &tr);
        assert!(
            s.steady && s.steady_surge_speed_m_s > 0.02,
            "{mode:?}: {s:?}"
        );
        eprintln!(
            "{mode:?}: {:.4} m/s through the identified transmission",
            s.steady_surge_speed_m_s
        );
    }
    // The design, written out, reads back from anywhere (paths are made absolute).
    let again =
        caudal::design::load_text(&d.to_toml(), Path::new("/elsewhere/again.toml")).unwrap();
    assert_eq!(again.volterra, d.volterra);
}

/// Far outside its training amplitudes the series' polynomial runs away: the design (or the
/// command) is refused with a clear message rather than simulated.
#[test]
fn extrapolating_kernel_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let text = volterra_design(dir.path()).replace("amp_deg = 18.27", "amp_deg = 75.0");
    std::fs::write(dir.path().join("far.toml"), &text).unwrap();
    let e = caudal::design::load(&dir.path().join("far.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("far.toml") && e.contains("extrapolates"), "{e}");
    let missing = caudal::design::MCMASTERCARP_TOML
        .replace("transmission = \"linear\"", "transmission = \"volterra\"");
    let e = caudal::design::load_text(&missing, Path::new("m.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("tail.volterra_pitch"), "{e}");
    // Design::parse reads no file: it says the series are not loaded.
    let e = Design::parse(&missing, Path::new("m.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("m.toml") && e.contains("not loaded"), "{e}");
}

/// A sweep over a design with the identified transmission runs (on the CPU, saying why, when
/// auto would have picked a GPU adapter).
#[test]
fn sweep_over_an_identified_design() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("fitted.toml"), volterra_design(dir.path())).unwrap();
    std::fs::write(
        dir.path().join("sweep.toml"),
        "format = \"caudal-sweep/1\"\nname = \"v\"\ndesign = \"fitted.toml\"\nmode = \"planar\"\nduration_s = 6.0\ndt_s = 0.004\nhold = \"span\"\n[[axis]]\nkey = \"caudal_fin.aspect_ratio\"\nvalues = [5.0, 7.2]\n[[axis]]\nkey = \"caudal_fin.sweep_le_deg\"\nvalues = [20.0, 35.0]\n",
    )
    .unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_caudal"))
        .arg("sweep")
        .arg(dir.path().join("sweep.toml"))
        .arg("--out")
        .arg(dir.path().join("res"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("res/summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["backend"], "cpu");
    assert_eq!(s["diverged"], 0);
}

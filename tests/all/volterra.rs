//! The identified (Volterra) tail transmission: fitted on simulated recordings, plugged into
//! the simulator through a design file, and checked for stability and extrapolation.

use caudal::design::Design;
use caudal::engine::simulate::{SimConfig, rest_state, simulate, summarize};
use caudal::ident::volterra::{Volterra, nrmse};
use caudal::io::run::{Run, collection};
use caudal::model::swimmer::Mode;
use std::path::Path;

use crate::common;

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
    // A design in another folder that builds on it finds the series beside the base file,
    // where the base names them, not beside itself.
    std::fs::create_dir(dir.path().join("other")).unwrap();
    let child = dir.path().join("other/child.toml");
    std::fs::write(&child, "base = \"../fitted.toml\"\n[tail]\nfreq_hz = 1.0\n").unwrap();
    let c = caudal::design::load(&child).unwrap();
    assert_eq!(c.volterra, d.volterra);
    assert_eq!(c.tail.freq_hz, 1.0);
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

/// The swimmer is mirror symmetric. A series fitted on turns to one side only: the full
/// degree-2 series' even kernels predict a turn to the other side worse than an odd series or
/// one fitted on mirrored data; the odd series is exactly antisymmetric; and the test run's
/// bias outside the training envelope is reported.
#[test]
fn symmetric_series_predict_the_other_turn() {
    use caudal::ident::volterra::{FitOptions, SeriesSpec, Symmetry, identify_collection};
    let t = tempfile::tempdir().unwrap();
    let d = common::other_swimmer();
    for (name, bias, seed) in [
        ("port-1", 10.0f64, 1u64),
        ("port-2", 6.0, 2),
        ("starboard", -8.0, 3),
    ] {
        let cmd = caudal::model::caudal_fin::TailCommand {
            freq_hz: 0.9,
            amp_rad: 18.27f64.to_radians(),
            bias_rad: bias.to_radians(),
        };
        common::synthetic(&d, name, cmd, 12.0, seed)
            .save(&t.path().join(name), &[])
            .unwrap();
    }
    let train = ["port-1".to_string(), "port-2".to_string()];
    let test = ["starboard".to_string()];
    let run = |degree, symmetry, mirror| {
        identify_collection(
            t.path(),
            "theta_tp_rad",
            "theta_cf_rad",
            SeriesSpec {
                lags: 3,
                degree,
                options: FitOptions { symmetry, mirror },
            },
            &train,
            &test,
        )
        .unwrap()
    };
    let full = run(2, Symmetry::Full, false);
    let odd = run(3, Symmetry::Odd, false);
    let mirrored = run(2, Symmetry::Full, true);
    let e = |id: &caudal::ident::volterra::Identified| id.nrmse_test["starboard"];
    eprintln!(
        "starboard NRMSE: full {:.3}, odd {:.3}, mirrored {:.3}",
        e(&full),
        e(&odd),
        e(&mirrored)
    );
    assert!(
        e(&odd) < 0.8 * e(&full),
        "odd {} vs full {}",
        e(&odd),
        e(&full)
    );
    assert!(
        e(&mirrored) < 0.8 * e(&full),
        "mirrored {} vs full {}",
        e(&mirrored),
        e(&full)
    );
    // The odd series is antisymmetric to the last bit of arithmetic.
    let u: Vec<f64> = (0..50)
        .map(|k| 0.3 * (0.4 * k as f64).sin() + 0.05)
        .collect();
    let neg: Vec<f64> = u.iter().map(|x| -x).collect();
    for (a, b) in odd.model.predict(&u).iter().zip(odd.model.predict(&neg)) {
        assert!(a.is_nan() && b.is_nan() || (a + b).abs() < 1e-12, "{a} {b}");
    }
    assert!(odd.model.terms.iter().all(|t| t.len() % 2 == 1));
    // Trained on port turns, the starboard run's bias is outside the envelope, and said so;
    // with mirrored data it is inside.
    assert!(
        full.warnings
            .iter()
            .any(|w| w.contains("starboard") && w.contains("bias")),
        "{:?}",
        full.warnings
    );
    assert!(
        !mirrored.warnings.iter().any(|w| w.contains("bias")),
        "{:?}",
        mirrored.warnings
    );
}

//! The command line as a user meets it.

use std::path::Path;
use std::process::Command;

use crate::common;

fn caudal() -> Command {
    Command::new(env!("CARGO_BIN_EXE_caudal"))
}

#[test]
fn inspect_json_has_the_documented_fields() {
    let out = caudal()
        .args(["inspect", "designs/swimmer/mcmastercarp.toml", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "volume_m3",
        "mass_kg",
        "centre_of_mass_m",
        "centre_of_buoyancy_m",
        "inertia_kg_m2",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let am = v["added_mass"].as_array().unwrap();
    assert_eq!(am.len(), 6);
    assert!(am.iter().all(|r| r.as_array().unwrap().len() == 6));
    for fin in ["caudal_fin", "pectoral_fins"] {
        for key in [
            "area_m2",
            "aspect_ratio",
            "taper",
            "mac_m",
            "sweep_half_chord_deg",
            "lift_slope_per_rad",
        ] {
            assert!(v[fin][key].is_number(), "{fin}.{key}");
        }
    }
    assert!((v["mass_kg"].as_f64().unwrap() - 0.325).abs() < 1e-12);
    // The embedded default is the same design.
    let out2 = caudal().args(["inspect", "--json"]).output().unwrap();
    assert_eq!(out.stdout, out2.stdout);
}

#[test]
fn simulate_writes_a_run_a_summary_and_a_plot() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("straight");
    let out = caudal()
        .args([
            "simulate",
            "--freq-hz",
            "0.85",
            "--amp-deg",
            "18.27",
            "--duration-s",
            "12",
            "--planar",
            "--out",
        ])
        .arg(&run)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("steady surge speed") && text.contains("Strouhal"),
        "{text}"
    );
    for f in [
        "run.toml",
        "kinematics.csv",
        "summary.json",
        "trajectory.png",
    ] {
        assert!(run.join(f).is_file(), "{f} missing");
    }
    let png = std::fs::read(run.join("trajectory.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run.join("summary.json")).unwrap()).unwrap();
    let u = s["steady_surge_speed_m_s"].as_f64().unwrap();
    assert!(u > 0.0);
    let bl = s["steady_surge_speed_bl_s"].as_f64().unwrap();
    assert!((bl - u / 0.265).abs() < 1e-12);
    // The two Strouhal numbers differ by exactly π (H·ω/u against 2·f·H/u).
    let (st_t, st_c) = (
        s["strouhal_thesis"].as_f64().unwrap(),
        s["strouhal_conventional"].as_f64().unwrap(),
    );
    assert!((st_t / st_c - std::f64::consts::PI).abs() < 1e-12);
    assert!(
        s["turning_radius_m"].is_null(),
        "no bias, no turning radius"
    );
    caudal::io::run::Run::load(&run).unwrap();

    let turn = dir.path().join("turn");
    let out = caudal()
        .args([
            "simulate",
            "--bias-deg",
            "10",
            "--duration-s",
            "20",
            "--planar",
            "--out",
        ])
        .arg(&turn)
        .output()
        .unwrap();
    assert!(out.status.success());
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(turn.join("summary.json")).unwrap()).unwrap();
    assert!(s["turning_radius_m"].as_f64().unwrap() > 0.0);
}

#[test]
fn bad_input_is_a_clear_error_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let run = dir.path().join("never");
    let out = caudal()
        .args(["simulate", "--amp-deg", "100", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--amp-deg") && err.contains("[0, 80]"),
        "{err}"
    );
    assert!(!run.exists());
    // A gap-bench calibrates on at least two nominal draws (its null is taken across them).
    let out = caudal()
        .args(["gap-bench", "--nominal-draws", "1", "--out"])
        .arg(&run)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--nominal-draws 1") && err.contains("2 to 32"),
        "{err}"
    );
    assert!(!run.exists());

    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        caudal::design::MCMASTERCARP_TOML.replace("taper = 0.24", "taper = 2.0"),
    )
    .unwrap();
    let out = caudal()
        .arg("simulate")
        .arg(&bad)
        .arg("--out")
        .arg(&run)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("caudal_fin.taper"),
        "{err}"
    );
    assert!(!run.exists());
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        1,
        "only bad.toml is left"
    );

    let out = caudal().args(["inspect", "no/such.toml"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.toml"));
    assert!(Path::new("designs/swimmer/mcmastercarp.toml").exists());
}

#[test]
fn bench_and_sweep_commands() {
    let out = caudal()
        .args(["bench", "--instances", "4", "--steps", "200", "--six-dof"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("planar") && text.contains("6-DOF") && text.contains("instance-steps/s"),
        "{text}"
    );
    // The machine's table: a row for each CPU path, after its header.
    let table = text
        .split("this machine, planar:")
        .nth(1)
        .unwrap_or_else(|| panic!("no machine table in {text}"));
    for path in ["cpu ", "cpu-f32 ", "cpu-scalar "] {
        assert!(table.contains(path), "{path}: {text}");
    }
    // An unknown backend is a usage error naming the choices, not a silent CPU run.
    let out = caudal()
        .args(["sweep", "--backend", "quantum"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values: auto, gpu, cpu"));
    let dir = tempfile::tempdir().unwrap();
    let res = dir.path().join("small");
    let out = caudal()
        .args([
            "sweep",
            "tests/fixtures/small-sweep.toml",
            "--trajectories",
            "0,5",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(&res)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "results.csv",
        "summary.json",
        "heatmap_speed.png",
        "heatmap_efficiency.png",
    ] {
        assert!(res.join(f).is_file(), "{f}");
    }
    // The asked-for trajectories are runs that load, with the instance's own design.
    for i in [0, 5] {
        let run = caudal::io::run::Run::load(&res.join(format!("runs/instance-{i}"))).unwrap();
        assert!(run.kinematics.len() > 100);
    }
    assert!(!res.join("runs/instance-1").exists());
    let out = caudal()
        .args([
            "sweep",
            "tests/fixtures/small-sweep.toml",
            "--trajectories",
            "99",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("instances 0..12"));
    let out = caudal().args(["sweep", "--shard", "3/2"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("0 <= I < N"));
}

/// `--precision f32` runs the sweep in f32 lanes (the summary says `cpu-f32`) with speeds
/// within the GPU agreement's 1e-3 of the f64 run's; the scalar reference refuses it.
#[test]
fn a_sweep_in_f32_lanes_agrees_with_f64() {
    let dir = tempfile::tempdir().unwrap();
    let speeds = |precision: &str| -> Vec<f64> {
        let res = dir.path().join(precision);
        let out = caudal()
            .args([
                "sweep",
                "tests/fixtures/small-sweep.toml",
                "--backend",
                "cpu",
            ])
            .args(["--precision", precision, "--out"])
            .arg(&res)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let sum: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(res.join("summary.json")).unwrap())
                .unwrap();
        let want = if precision == "f32" { "cpu-f32" } else { "cpu" };
        assert_eq!(sum["backend"], want);
        let csv = std::fs::read_to_string(res.join("results.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let col = header
            .iter()
            .position(|h| *h == "steady_surge_speed_m_s")
            .unwrap();
        csv.lines()
            .skip(1)
            .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
            .collect()
    };
    let (a, b) = (speeds("f64"), speeds("f32"));
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert!((x - y).abs() <= 1e-3 * x.abs(), "f64 {x} against f32 {y}");
    }
    let out = caudal()
        .args([
            "sweep",
            "tests/fixtures/small-sweep.toml",
            "--backend",
            "cpu-scalar",
        ])
        .args(["--precision", "f32", "--out"])
        .arg(dir.path().join("scalar"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("f64 reference"));
}

/// Replay and fit on the tests' own collection, and on the example collection where
/// `../shared/data` is beside the checkout.
#[test]
fn replay_and_fit_commands() {
    let own = tempfile::tempdir().unwrap();
    let data = common::collection(own.path());
    replay_and_fit(&data);
    paired_fit(&data);
    if let Some(d) = common::shared("open-nominal") {
        replay_and_fit(&d);
    }
}

/// A collection paired with itself: its twins become the starting design's own replays, so
/// the paired fit must return the starting design (its output error is zero there), also on
/// the runs' later parts and on u alone. A reference without a run's twin is refused with the
/// run's name, and so is a run that ends before --from-s.
fn paired_fit(data: &Path) {
    let dir = tempfile::tempdir().unwrap();
    let fit_with = |reference: &Path, out: &str, extra: &[&str]| {
        caudal()
            .arg("fit")
            .arg(data)
            .args(extra)
            .args([
                "--free",
                "drag.axial_scale,drag.lateral_scale,caudal_fin.lift_slope_scale",
                "--max-iter",
                "8",
                "--shooting",
                "--backend",
                "cpu",
                "--reference",
            ])
            .arg(reference)
            .arg("--out")
            .arg(dir.path().join(out))
            .output()
            .unwrap()
    };
    let fit = |reference: &Path, out: &str| fit_with(reference, out, &[]);
    // A fit against `data` itself that must succeed: its fit.json.
    let fitted = |out: &str, extra: &[&str]| -> serde_json::Value {
        let o = fit_with(data, &format!("{out}.toml"), extra);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&std::fs::read(dir.path().join(format!("{out}.fit.json"))).unwrap())
            .unwrap()
    };
    let j = fitted("c", &["--from-s", "2", "--channels", "u"]);
    assert_eq!(j["from_s"], serde_json::json!(2.0));
    assert_eq!(j["channels"], serde_json::json!(["u"]));
    let v = j["free"]["drag.axial_scale"]["value"].as_f64().unwrap();
    assert!((v - 1.0).abs() < 1e-6, "from 2 s on u: axial {v}");
    // Driven by the logged commands, the twins' residuals are the commanded replays', so the
    // start comes back just the same; fit.json says which drive.
    let j = fitted("d", &["--drive", "commands"]);
    assert_eq!(j["drive"], serde_json::json!("commands"));
    let v = j["free"]["drag.lateral_scale"]["value"].as_f64().unwrap();
    assert!((v - 1.0).abs() < 1e-6, "commands drive: lateral {v}");
    // With the twins' residual from another design (--reference-design), the runs become
    // that design's replays, so the fit returns its coefficients, whatever it starts from.
    let mut other = caudal::design::Design::mcmastercarp();
    other.drag.lateral_scale = 1.3;
    let other_path = dir.path().join("other.toml");
    std::fs::write(&other_path, other.to_toml()).unwrap();
    let j = fitted("r", &["--reference-design", other_path.to_str().unwrap()]);
    let at = |k: &str| j["free"][k]["value"].as_f64().unwrap();
    assert!(
        (at("drag.lateral_scale") - 1.3).abs() < 1e-3
            && (at("drag.axial_scale") - 1.0).abs() < 1e-3,
        "{}",
        j["free"]
    );
    assert_eq!(j["reference_design"], serde_json::json!(other.name));
    // An effect the starting design already carries, fitted against --reference without
    // --reference-design: a note that the twins' residual carries it too.
    let mut tethered = caudal::design::Design::mcmastercarp();
    tethered.effects.tether = Some(caudal::design::TetherSpec {
        stiffness_n_m: 0.02,
        damping_n_s_m: 0.0,
        anchor_x_m: 0.3,
        attach_x_m: 0.0,
        dolly_lag_s: 0.0,
    });
    let tethered_path = dir.path().join("tethered.toml");
    std::fs::write(&tethered_path, tethered.to_toml()).unwrap();
    let note = |extra: &[&str]| {
        let out = caudal()
            .arg("fit")
            .arg(data)
            .args(["--design", tethered_path.to_str().unwrap()])
            .args(["--free", "effects.tether.stiffness_n_m", "--max-iter", "0"])
            .args(["--backend", "cpu", "--reference"])
            .arg(data)
            .args(extra)
            .arg("--out")
            .arg(dir.path().join("t.toml"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        std::fs::remove_file(dir.path().join("t.toml")).unwrap();
        std::fs::remove_file(dir.path().join("t.fit.json")).unwrap();
        let _ = std::fs::remove_file(dir.path().join("t.heldout.png"));
        String::from_utf8_lossy(&out.stderr).contains("note: --reference")
    };
    assert!(note(&[]));
    assert!(!note(&["--reference-design", other_path.to_str().unwrap()]));
    // The tail-plate drive needs an identified transmission: refused, naming the run, before
    // any stage runs, and nothing written.
    let out = fit_with(data, "e.toml", &["--drive", "tail-plate"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run-0") && err.contains("volterra"), "{err}");
    assert!(!dir.path().join("e.toml").exists());
    let out = fit_with(data, "e.toml", &["--from-s", "1000"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--from-s") && err.contains("run-0") && err.contains("ends at"),
        "{err}"
    );
    let out = fit_with(data, "e.toml", &["--channels", "w"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--channels"));
    assert!(!dir.path().join("e.toml").exists());
    let out = fit(data, "p.toml");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("p.fit.json")).unwrap()).unwrap();
    assert_eq!(
        j["reference"],
        serde_json::json!(data.display().to_string())
    );
    for k in [
        "drag.axial_scale",
        "drag.lateral_scale",
        "caudal_fin.lift_slope_scale",
    ] {
        let v = j["free"][k]["value"].as_f64().unwrap();
        assert!((v - 1.0).abs() < 1e-6, "{k} = {v}");
    }
    let out = fit(&data.join("run-01"), "q.toml");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("run-02") && err.contains("reference"), "{err}");
    assert!(!dir.path().join("q.toml").exists());
}

fn replay_and_fit(data: &Path) {
    let dir = tempfile::tempdir().unwrap();
    let rp = dir.path().join("replay");
    let out = caudal()
        .arg("replay")
        .arg(data.join("run-01"))
        .args(["--drive", "commands", "--out"])
        .arg(&rp)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_slice(&std::fs::read(rp.join("replay.json")).unwrap()).unwrap();
    for c in ["u", "v", "r", "psi", "x", "y"] {
        assert!(j["nrmse"][c].is_number(), "{c}");
    }
    caudal::io::run::Run::load(&rp).unwrap();
    assert!(rp.join("overlay.png").is_file());
    // A linear design cannot be driven by the tail plate record: a clear error.
    let out = caudal()
        .arg("replay")
        .arg(data.join("run-01"))
        .args(["--drive", "tail-plate", "--out"])
        .arg(dir.path().join("x"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("identified transmission"));

    let fitted = dir.path().join("fit/fitted.toml");
    let out = caudal()
        .arg("fit")
        .arg(data)
        .args([
            "--free",
            "drag.axial_scale,drag.lateral_scale,caudal_fin.lift_slope_scale",
            "--max-iter",
            "8",
            "--out",
        ])
        .arg(&fitted)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report_path = dir.path().join("fit/fitted.fit.json");
    let text = std::fs::read_to_string(&report_path).unwrap();
    let j: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(
        j["schema"],
        serde_json::json!(caudal::ident::fit::FIT_SCHEMA)
    );
    // The typed report (what the optimiser's robust mode reads) loses nothing: read back and
    // written again, it is the same bytes.
    let report = caudal::ident::fit::FitReport::read(&report_path).unwrap();
    assert_eq!(report.to_json(), text);
    assert_eq!(report.free_order.len(), report.uncertainty.std.len());
    for k in ["value", "lower", "upper", "std"] {
        assert!(j["free"]["drag.lateral_scale"][k].is_number(), "free.*.{k}");
    }
    for stage in ["nominal", "qp", "output_error"] {
        for c in ["u", "v", "r", "psi", "x", "y"] {
            assert!(j["heldout"][stage][c].is_number(), "heldout.{stage}.{c}");
            assert!(j["train"][stage][c].is_number(), "train.{stage}.{c}");
        }
    }
    assert!(j["solver_status"].is_string() && j["wall_s"].is_number());
    // The fitted design is one that simulate accepts.
    let out = caudal()
        .arg("simulate")
        .arg(&fitted)
        .args(["--duration-s", "3", "--planar", "--out"])
        .arg(dir.path().join("sim"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = caudal()
        .arg("fit")
        .arg(data.join("run-01"))
        .arg("--out")
        .arg(dir.path().join("f.toml"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("at least two runs"));
}

/// `caudal keys --json` lists every registry key once, with the built-in design's value where
/// it has one and, for a catalog effect, the default its section's documentation gives (read
/// here from the design file's doc comments, not from the code that computes them).
#[test]
fn keys_lists_every_key_with_its_default() {
    let out = caudal().args(["keys", "--json"]).output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let rows = v.as_array().unwrap();
    let names: Vec<&str> = rows.iter().map(|r| r["key"].as_str().unwrap()).collect();
    let registry: Vec<&str> = caudal::design::keys::KEYS.iter().map(|k| k.name).collect();
    assert_eq!(names, registry);
    let row = |name: &str| rows.iter().find(|r| r["key"] == name).unwrap();
    let base = caudal::design::Design::mcmastercarp();
    assert_eq!(row("body.length_m")["default"], base.body.length_m);
    assert_eq!(row("caudal_fin.aspect_ratio")["default"], 7.2);
    // Documented defaults (design/effects.rs doc comments, the thesis' and Leishman's values).
    assert_eq!(row("effects.skin_friction.transition_re")["default"], 5e5);
    assert_eq!(row("effects.skin_friction.scale")["default"], 1.0);
    assert_eq!(row("effects.lift_stall.stall_deg")["default"], 15.0);
    assert_eq!(row("effects.peduncle_drag.cd")["default"], 1.2);
    assert_eq!(row("effects.tether.damping_n_s_m")["default"], 0.0);
    assert_eq!(row("effects.tether.stiffness_n_m")["default"], 0.0);
    // A default that follows from the body: the built-in's value, and the rule.
    let depth = row("effects.wave_drag.depth_m");
    assert_eq!(depth["default"], base.body.max_height_m);
    assert_eq!(depth["default_source"], "derived: body.max_height_m");
    // Every effect's key has a default (its own, or one derived from the design).
    for r in rows
        .iter()
        .filter(|r| r["key"].as_str().unwrap().starts_with("effects."))
    {
        assert!(r["default"].is_number(), "{}", r["key"]);
    }
    for r in rows {
        let lo = r["lower"].as_f64().unwrap();
        let hi = r["upper"].as_f64().unwrap();
        assert!(lo < hi, "{}", r["key"]);
        if let Some(d) = r["default"].as_f64() {
            assert!(
                (lo..=hi).contains(&d),
                "{} default {d} outside [{lo}, {hi}]",
                r["key"]
            );
        }
        assert!(!r["meaning"].as_str().unwrap().is_empty());
    }
    // The text form has a line a key.
    let text = caudal().arg("keys").output().unwrap();
    let text = String::from_utf8(text.stdout).unwrap();
    for name in registry {
        assert!(text.lines().any(|l| l.starts_with(name)), "{name}");
    }
}

/// A negative number is a value, not a flag: `--bias-deg -5` turns the swimmer the other way
/// from `--bias-deg 5` (positive bias turns to port, a negative yaw rate), and a negative value out of range is the range's error.
#[test]
fn negative_numbers_are_flag_values() {
    let t = tempfile::tempdir().unwrap();
    let yaw_rate = |bias: &str| -> f64 {
        let out = t.path().join(format!("bias{bias}"));
        let o = caudal()
            .args([
                "simulate",
                "--planar",
                "--duration-s",
                "6",
                "--bias-deg",
                bias,
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        s["mean_yaw_rate_rad_s"].as_f64().unwrap()
    };
    let (minus, plus) = (yaw_rate("-5"), yaw_rate("5"));
    assert!(minus > 0.0 && plus < 0.0, "{minus} {plus}");
    let o = caudal()
        .args(["simulate", "--freq-hz", "-1", "--out"])
        .arg(t.path().join("bad"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("--freq-hz -1: expected a finite number in [0, 20]"),
        "{err}"
    );
}

/// The diagnosis' report reads as a page: no NaN (an unobservable group says so), no
/// magnitude too long for its cell (a ratio to a near-zero noise floor is "over" it), and the
/// parametric group's coefficients said to be shifts, as calibrated.toml holds the values.
#[test]
fn the_diagnosis_report_prints_no_nan_no_runaway_numbers_and_names_the_shifts() {
    let t = tempfile::tempdir().unwrap();
    let data = t.path().join("nominal");
    let o = caudal()
        .args(["truth", "designs/truth/nominal.toml", "--out"])
        .arg(&data)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cal = t.path().join("CAL");
    let o = caudal()
        .arg("diagnose")
        .arg(&data)
        .args(["--backend", "cpu", "--out"])
        .arg(&cal)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains("NaN"), "{stdout}");
    let html = std::fs::read_to_string(cal.join("report.html")).unwrap();
    // The page's text, figures (base64) left out.
    let text: String = html
        .split("data:image/png;base64,")
        .enumerate()
        .map(|(i, part)| {
            if i == 0 {
                part
            } else {
                part.split_once('"').map_or("", |p| p.1)
            }
        })
        .collect();
    assert!(!text.contains("NaN"), "NaN in report.html");
    let longest = text
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .map(|w| w.split('.').next().unwrap_or("").len())
        .max()
        .unwrap_or(0);
    assert!(longest <= 6, "a number of {longest} digits in report.html");
    assert!(
        text.contains("drag.axial_scale (shift)"),
        "the shifts are not named"
    );
}

/// The Slurm test replaces the machine's Slurm configuration and daemons: outside CI, without
/// being told it may, it refuses and says why, touching nothing.
#[test]
fn the_slurm_test_refuses_a_machine_it_does_not_own() {
    let before = std::fs::read("/etc/slurm/slurm.conf").ok();
    let o = Command::new("bash")
        .arg(".ci/slurm-test.sh")
        .arg(env!("CARGO_BIN_EXE_caudal"))
        .env_remove("CI")
        .env_remove("CAUDAL_SLURM_TEST_OWNS_MACHINE")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("refusing") && err.contains("CAUDAL_SLURM_TEST_OWNS_MACHINE"),
        "{err}"
    );
    assert_eq!(std::fs::read("/etc/slurm/slurm.conf").ok(), before);
}

/// `caudal calibrate --check` and `caudal transfer` refuse a split that names a run the check
/// collection lacks, or that leaves no run to fit on, before any work, naming the flag, the run
/// and the runs there are; nothing is written.
#[test]
fn a_transfer_split_naming_a_missing_run_is_refused_before_work() {
    let own = tempfile::tempdir().unwrap();
    let data = common::collection(own.path());
    let out_dir = own.path().join("cal");
    let out = caudal()
        .arg("calibrate")
        .arg(&data)
        .arg("--check")
        .arg(&data)
        .args(["--split", "run-01,run-09", "--backend", "cpu", "--out"])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--split run-01,run-09")
            && err.contains("`run-09`")
            && err.contains("run-01, run-02, run-03"),
        "{err}"
    );
    assert!(!out_dir.exists());
    let out = caudal()
        .arg("calibrate")
        .arg(&data)
        .arg("--check")
        .arg(&data)
        .args([
            "--split",
            "run-01,run-02,run-03",
            "--backend",
            "cpu",
            "--out",
        ])
        .arg(&out_dir)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("every run is held out"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!out_dir.exists());
}

/// A selection's bad option or fold is refused before any fit, naming the flag and what it
/// expected.
#[test]
fn a_selection_naming_an_unknown_option_or_a_missing_run_is_refused_before_work() {
    let own = tempfile::tempdir().unwrap();
    let data = common::collection(own.path());
    let out_dir = own.path().join("cal");
    for (args, expect) in [
        (
            vec!["--select", "--options", "tail_inertia,tail_inrtia"],
            vec!["--options tail_inrtia", "tail_inertia, peduncle_drag"],
        ),
        (
            vec!["--select", "--fold", "run-09"],
            vec!["--fold run-09", "`run-09`", "run-01, run-02, run-03"],
        ),
    ] {
        let out = caudal()
            .arg("calibrate")
            .arg(&data)
            .args(&args)
            .args(["--backend", "cpu", "--out"])
            .arg(&out_dir)
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(expect.iter().all(|e| err.contains(e)), "{args:?}: {err}");
        assert!(!err.contains("structure:"), "{args:?} started work: {err}");
        assert!(!out_dir.exists());
    }
}

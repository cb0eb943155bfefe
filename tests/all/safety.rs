//! Nothing lost, nothing silently wrong: on every command that writes, an output path that holds
//! something caudal did not write is refused (exit 5) and left untouched, before any work; an
//! output caudal wrote is replaced; each exit code is what `caudal --help` documents. The
//! inputs are made here (simulated runs), so nothing outside the checkout is needed.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn caudal(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_caudal"))
        .args(args)
        .env("WGPU_BACKEND", "vulkan")
        .output()
        .unwrap()
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A directory holding a user's file.
fn users_dir(root: &Path, name: &str) -> PathBuf {
    let d = root.join(name);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(d.join("thesis.tex"), "a user's work").unwrap();
    d
}

fn intact(d: &Path) {
    assert_eq!(
        std::fs::read_to_string(d.join("thesis.tex")).unwrap(),
        "a user's work"
    );
    let names: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["thesis.tex"], "{}", d.display());
}

fn refused(o: &Output, d: &Path) {
    assert_eq!(o.status.code(), Some(5), "{}", text(o));
    assert!(text(o).contains("refusing to write"), "{}", text(o));
    intact(d);
}

/// Two short simulated runs as a collection.
fn collection(root: &Path) -> PathBuf {
    let c = root.join("runs");
    for (name, bias) in [("a", "0"), ("b", "5")] {
        let o = caudal(&[
            "simulate",
            "--planar",
            "--duration-s",
            "4",
            "--bias-deg",
            bias,
            "--out",
            c.join(name).to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
    }
    c
}

#[test]
fn every_writing_command_refuses_what_caudal_did_not_write() {
    let t = tempfile::tempdir().unwrap();
    let root = t.path();
    let runs = collection(root);
    let run_a = runs.join("a");
    let s = |p: &Path| p.to_str().unwrap().to_string();

    let d = users_dir(root, "sim");
    refused(&caudal(&["simulate", "--planar", "--out", &s(&d)]), &d);

    let d = users_dir(root, "sweep");
    refused(
        &caudal(&[
            "sweep",
            "tests/fixtures/small-sweep.toml",
            "--backend",
            "cpu",
            "--out",
            &s(&d),
        ]),
        &d,
    );

    let d = users_dir(root, "merge");
    refused(&caudal(&["merge", &s(&d), "--out", &s(&d)]), &d);

    let d = users_dir(root, "track");
    refused(&caudal(&["track", &s(&run_a), "--out", &s(&d)]), &d);

    let d = users_dir(root, "replay");
    refused(&caudal(&["replay", &s(&run_a), "--out", &s(&d)]), &d);

    let d = users_dir(root, "volterra");
    refused(
        &caudal(&["identify", "volterra", &s(&runs), "--out", &s(&d)]),
        &d,
    );

    let d = users_dir(root, "optimize");
    refused(
        &caudal(&[
            "optimize",
            "designs/optimize/fin.toml",
            "--backend",
            "cpu",
            "--out",
            &s(&d),
        ]),
        &d,
    );
    assert!(
        !root.join(".optimize.optimize-work").exists(),
        "no work left behind"
    );

    let d = users_dir(root, "truth");
    refused(
        &caudal(&["truth", "designs/truth/nominal.toml", "--out", &s(&d)]),
        &d,
    );

    let d = users_dir(root, "diagnose");
    refused(
        &caudal(&["diagnose", &s(&runs), "--backend", "cpu", "--out", &s(&d)]),
        &d,
    );

    let d = users_dir(root, "gap-bench");
    refused(
        &caudal(&[
            "gap-bench",
            "--cases",
            "1",
            "--backend",
            "cpu",
            "--out",
            &s(&d),
        ]),
        &d,
    );

    // The fit writes files: one caudal did not write is refused, and so is a directory, both
    // before the fit runs (and before any GPU is opened).
    let d = users_dir(root, "fit");
    std::fs::rename(d.join("thesis.tex"), d.join("fitted.toml")).unwrap();
    let o = caudal(&[
        "fit",
        &s(&runs),
        "--backend",
        "cpu",
        "--out",
        &s(&d.join("fitted.toml")),
    ]);
    assert_eq!(o.status.code(), Some(5), "{}", text(&o));
    assert_eq!(
        std::fs::read_to_string(d.join("fitted.toml")).unwrap(),
        "a user's work"
    );
    let o = caudal(&["fit", &s(&runs), "--out", &s(&d)]);
    assert_eq!(o.status.code(), Some(5), "{}", text(&o));
    assert!(text(&o).contains("is a directory"), "{}", text(&o));

    // An existing file where a directory goes is refused and kept.
    let f = root.join("afile");
    std::fs::write(&f, "x").unwrap();
    let o = caudal(&["simulate", "--planar", "--out", &s(&f)]);
    assert_eq!(o.status.code(), Some(5), "{}", text(&o));
    assert_eq!(std::fs::read_to_string(&f).unwrap(), "x");
}

#[test]
fn outputs_caudal_wrote_are_replaced_and_leave_no_litter() {
    let t = tempfile::tempdir().unwrap();
    let out = t.path().join("sim");
    for _ in 0..2 {
        let o = caudal(&[
            "simulate",
            "--planar",
            "--duration-s",
            "2",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", text(&o));
    }
    let names: Vec<String> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["sim"], "temporary litter beside the output");
    assert!(out.join(caudal::io::output::MANIFEST).is_file());
}

#[test]
fn exit_codes() {
    let t = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    // 2: usage or input.
    let o = caudal(&[
        "simulate",
        "--freq-hz",
        "nan",
        "--out",
        &s(&t.path().join("x")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("--freq-hz nan: expected a finite number in [0, 20]"));
    let o = caudal(&[
        "simulate",
        "--freq-hz",
        "1e300",
        "--out",
        &s(&t.path().join("x")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = caudal(&[
        "track",
        "no/such/run",
        "--camera-y0-m",
        "inf",
        "--out",
        &s(&t.path().join("x")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let o = caudal(&[
        "fit",
        "no/such/collection",
        "--out",
        &s(&t.path().join("f.toml")),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        !text(&o).contains("output-error stage"),
        "the collection is checked before the backend is chosen: {}",
        text(&o)
    );
    // 3: a diverging simulation writes its summary, no trajectory, and says so.
    let bad = t.path().join("thin.toml");
    std::fs::write(
        &bad,
        caudal::design::MCMASTERCARP_TOML.replace("max_width_m = 0.051675", "max_width_m = 1e-7"),
    )
    .unwrap();
    let out = t.path().join("thin");
    let o = caudal(&["simulate", &s(&bad), "--out", &s(&out)]);
    assert_eq!(o.status.code(), Some(3), "{}", text(&o));
    assert!(text(&o).contains("diverged"), "{}", text(&o));
    assert!(out.join("summary.json").is_file());
    assert!(!out.join("kinematics.csv").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["failure"].is_string());
    // 2: a bad truth case names the file and the key.
    let case = t.path().join("case.toml");
    std::fs::write(
        &case,
        "format = \"caudal-truth/1\"\n[effects.tether]\n[[run]]\n",
    )
    .unwrap();
    let o = caudal(&["truth", &s(&case), "--out", &s(&t.path().join("tr"))]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("effects.tether.stiffness_n_m"),
        "{}",
        text(&o)
    );
    assert!(!t.path().join("tr").exists());
    // 4: a gap-bench below its stated accuracy and a solver failure are the mapping's
    // (src/cli/exit.rs tests it: neither is provoked cheaply from the command line).
    // 5: checked above, and here through the mapping too.
    let o = caudal(&["simulate", "--out", "/proc/caudal-cannot-write-here"]);
    assert_eq!(o.status.code(), Some(5), "{}", text(&o));
    // 0.
    let o = caudal(&["inspect"]);
    assert_eq!(o.status.code(), Some(0));
}

#[test]
fn the_cause_is_not_printed_twice() {
    let o = caudal(&[
        "simulate",
        "no/such/design.toml",
        "--out",
        "/tmp/unused-caudal",
    ]);
    let t = text(&o);
    assert_eq!(o.status.code(), Some(2), "{t}");
    let lines: Vec<&str> = t.lines().collect();
    let mut unique = lines.clone();
    unique.dedup();
    assert_eq!(lines, unique, "{t}");
    assert!(!t.contains("caused by"), "{t}");
}

/// `--trajectories` under `--shard` writes only the shard's own instances, and `caudal merge`
/// joins the shards' `runs/` into exactly what one unsharded run writes.
#[test]
fn sharded_trajectories_merge_into_the_unsharded_ones() {
    let t = tempfile::tempdir().unwrap();
    let s = |p: &Path| p.to_str().unwrap().to_string();
    let sweep = "tests/fixtures/small-sweep.toml";
    let whole = t.path().join("whole");
    let o = caudal(&[
        "sweep",
        sweep,
        "--backend",
        "cpu",
        "--trajectories",
        "0,3",
        "--out",
        &s(&whole),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let mut shards = Vec::new();
    for i in 0..2 {
        let d = t.path().join(format!("shard{i}"));
        let o = caudal(&[
            "sweep",
            sweep,
            "--backend",
            "cpu",
            "--shard",
            &format!("{i}/2"),
            "--trajectories",
            "0,3",
            "--out",
            &s(&d),
        ]);
        assert!(o.status.success(), "{}", text(&o));
        shards.push(d);
    }
    // Instance 0 belongs to shard 0, instance 3 to shard 1.
    assert!(shards[0].join("runs/instance-0/kinematics.csv").is_file());
    assert!(!shards[0].join("runs/instance-3").exists());
    assert!(shards[1].join("runs/instance-3/kinematics.csv").is_file());
    assert!(!shards[1].join("runs/instance-0").exists());
    let merged = t.path().join("merged");
    let o = caudal(&[
        "merge",
        &s(&shards[0]),
        &s(&shards[1]),
        "--out",
        &s(&merged),
    ]);
    assert!(o.status.success(), "{}", text(&o));
    for f in [
        "results.csv",
        "runs/instance-0/kinematics.csv",
        "runs/instance-0/run.toml",
        "runs/instance-3/kinematics.csv",
        "runs/instance-3/trajectory.png",
    ] {
        assert_eq!(
            std::fs::read(merged.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
}

/// A GPU probe on a headless machine says nothing about windowing: the GL backend (whose
/// libraries complain that XDG_RUNTIME_DIR is unset) is not tried unless asked for, and `auto`
/// says which backend it took and why.
#[test]
fn backend_auto_is_quiet_and_says_why() {
    let o = Command::new(env!("CARGO_BIN_EXE_caudal"))
        .args(["bench", "--instances", "4", "--steps", "10"])
        .env_remove("XDG_RUNTIME_DIR")
        .env_remove("WGPU_BACKEND")
        .output()
        .unwrap();
    let t = text(&o);
    assert!(o.status.success(), "{t}");
    assert!(!t.contains("XDG_RUNTIME_DIR"), "{t}");
    assert!(
        t.contains("backend auto:") || t.contains("backend auto"),
        "{t}"
    );
}

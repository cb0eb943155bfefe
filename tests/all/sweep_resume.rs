//! A sweep killed part way through leaves the previous results intact, `--resume` finishes it
//! without recomputing the finished chunks, and the results are exactly an uninterrupted run's;
//! a run that needs more memory than the machine has is refused before it starts.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn caudal() -> Command {
    Command::new(env!("CARGO_BIN_EXE_caudal"))
}

const SWEEP: &str = r#"format = "caudal-sweep/1"
name = "resume"
design = "builtin:mcmastercarp"
mode = "planar"
duration_s = 30.0
dt_s = 0.002
hold = "span"

[[axis]]
key = "caudal_fin.aspect_ratio"
from = 3.0
to = 10.0
steps = 20

[[axis]]
key = "caudal_fin.sweep_le_deg"
from = 0.0
to = 50.0
steps = 20
"#;

fn without_timing(summary: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("instance_steps_per_s");
    v
}

fn sweep(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    caudal()
        .arg("sweep")
        .arg(file)
        .args(["--backend", "cpu", "--chunk", "10", "--out"])
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

#[test]
fn a_killed_sweep_resumes_to_the_uninterrupted_results() {
    let t = tempfile::tempdir().unwrap();
    let file = t.path().join("resume.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let whole = t.path().join("whole");
    let o = sweep(&file, &whole, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // --resume with nothing to resume starts the run (a requeued cluster task passes it on
    // every start): the same results as without it.
    let out = t.path().join("out");
    let o = sweep(&file, &out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let before = std::fs::read(out.join("results.csv")).unwrap();
    assert_eq!(before, std::fs::read(whole.join("results.csv")).unwrap());

    // The same sweep into an output that already holds results: killed after a few chunks.
    let mut child = caudal()
        .arg("sweep")
        .arg(&file)
        .args(["--backend", "cpu", "--chunk", "10", "--out"])
        .arg(&out)
        .stderr(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let work = t.path().join(".out.sweep-work");
    let started = Instant::now();
    loop {
        let done = std::fs::read_to_string(work.join("checkpoint.json"))
            .ok()
            .and_then(|s| serde_json::from_str::<serde_json::Value>(&s).ok())
            .and_then(|v| v["done"].as_u64())
            .unwrap_or(0);
        if done >= 3 {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the sweep never reached its third chunk"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep finished before it could be interrupted"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    // The previous results are intact; the finished chunks are on disk.
    assert_eq!(std::fs::read(out.join("results.csv")).unwrap(), before);
    assert!(work.join("rows.csv").is_file());
    // Without --resume the interrupted run is not thrown away.
    let o = sweep(&file, &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--resume"));
    // A leftover of a write killed half way (a dead process's temporary) is cleaned up too.
    let stale = t.path().join(".out.tmp-999999999");
    std::fs::create_dir(&stale).unwrap();
    std::fs::write(
        stale.join(caudal::io::output::MANIFEST),
        "# caudal output manifest v1: the files caudal wrote here\n",
    )
    .unwrap();
    let o = sweep(&file, &out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(log.contains("resuming after"), "{log}");
    // Exactly the uninterrupted results.
    for f in ["results.csv", "heatmap_speed.png", "heatmap_efficiency.png"] {
        assert_eq!(
            std::fs::read(out.join(f)).unwrap(),
            std::fs::read(whole.join(f)).unwrap(),
            "{f}"
        );
    }
    assert_eq!(
        without_timing(&out.join("summary.json")),
        without_timing(&whole.join("summary.json"))
    );
    // No litter: the work directory and the temporaries are gone.
    let mut names: Vec<String> = std::fs::read_dir(t.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["out", "resume.toml", "whole"]);
}

#[test]
fn what_cannot_fit_is_refused_before_it_starts() {
    let t = tempfile::tempdir().unwrap();
    let started = Instant::now();
    for (from, to, why) in [
        // An axis of 1e11 values (the allocation alone would be 800 GB).
        (
            "steps = 20\n\n[[axis]]",
            "steps = 100000000000\n\n[[axis]]",
            "at most",
        ),
        // 1e6 x 1e6 instances: their results could never be held.
        (
            "steps = 20\n\n[[axis]]",
            "steps = 1000000\n\n[[axis]]",
            "instances",
        ),
    ] {
        let text = SWEEP.replacen(from, to, 1);
        let text = if why == "instances" {
            text.replace("to = 50.0\nsteps = 20", "to = 50.0\nsteps = 1000000")
        } else {
            text
        };
        let file = t.path().join("huge.toml");
        std::fs::write(&file, text).unwrap();
        let o = caudal()
            .arg("sweep")
            .arg(&file)
            .args(["--backend", "cpu", "--out"])
            .arg(t.path().join("x"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("huge.toml") && err.contains(why), "{err}");
        assert!(!t.path().join("x").exists());
    }
    // The bench's instances are held at once: far too many are refused, not aborted on.
    let o = caudal()
        .args(["bench", "--backend", "cpu", "--instances", "100000000000"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("GiB"), "{err}");
    assert!(started.elapsed() < Duration::from_secs(20));
}

/// The library's orchestration, as Python calls it: cancelled between chunks it keeps the
/// finished ones; a resume on another backend (the f32 lanes) is refused, since its numbers
/// would mix with theirs; resumed on the same one, it gives exactly an uninterrupted run's rows.
#[test]
fn a_cancelled_sweep_resumes_only_on_its_own_backend() {
    use caudal::engine::Backend;
    use caudal::sweep::{Settings, SweepError, execute};
    use std::sync::atomic::{AtomicUsize, Ordering};
    let t = tempfile::tempdir().unwrap();
    let sw = caudal::sweep::Sweep::parse(
        &SWEEP.replace("duration_s = 30.0", "duration_s = 4.0"),
        Path::new("resume.toml"),
    )
    .unwrap();
    let out = t.path().join("out");
    let settings = |backend, resume| Settings {
        backend,
        shard: None,
        chunk: Some(50),
        out: Some(&out),
        resume,
        slice_s: None,
    };
    let asked = AtomicUsize::new(0);
    let stop_at_third = || asked.fetch_add(1, Ordering::Relaxed) >= 2;
    let err = execute(
        &sw,
        &settings(&Backend::Cpu, false),
        &|_| {},
        &stop_at_third,
    )
    .unwrap_err();
    match &err {
        SweepError::Cancelled { done, chunks, kept } => {
            assert_eq!((*done, *chunks), (2, 8));
            assert_eq!(
                kept.as_deref(),
                Some(t.path().join(".out.sweep-work").as_path())
            );
        }
        e => panic!("{e}"),
    }
    assert!(err.to_string().contains("resume"), "{err}");
    let f32_resume = execute(&sw, &settings(&Backend::CpuF32, true), &|_| {}, &|| false);
    match f32_resume {
        Err(SweepError::Resume(m)) => assert!(m.contains("cpu-f32") && m.contains("cpu"), "{m}"),
        other => panic!("{other:?}"),
    }
    let chunks = AtomicUsize::new(0);
    let count = |e: caudal::sweep::Event| {
        if let caudal::sweep::Event::ChunkDone { .. } = e {
            chunks.fetch_add(1, Ordering::Relaxed);
        }
    };
    let resumed = execute(&sw, &settings(&Backend::Cpu, true), &count, &|| false).unwrap();
    assert_eq!(
        chunks.load(Ordering::Relaxed),
        6,
        "the two finished chunks are not run again"
    );
    let whole = execute(
        &sw,
        &Settings {
            out: None,
            ..settings(&Backend::Cpu, false)
        },
        &|_| {},
        &|| false,
    )
    .unwrap();
    assert_eq!(resumed.rows, whole.rows);
    resumed.close().unwrap();
    assert!(!t.path().join(".out.sweep-work").exists());

    // In slices of 64 (the shortest), the rows are the whole batch's; a cancellation inside
    // the first chunk keeps nothing of it, and the next run starts afresh without resume.
    fn sliced(out: Option<&Path>, chunk: usize) -> Settings<'_> {
        Settings {
            backend: &Backend::Cpu,
            shard: None,
            chunk: Some(chunk),
            out,
            resume: false,
            slice_s: Some(1e-9),
        }
    }
    let s = execute(&sw, &sliced(None, 400), &|_| {}, &|| false).unwrap();
    assert_eq!(s.rows, whole.rows);
    let asked = AtomicUsize::new(0);
    let second = || asked.fetch_add(1, Ordering::Relaxed) >= 1;
    let e = execute(&sw, &sliced(Some(&out), 200), &|_| {}, &second).unwrap_err();
    assert!(
        matches!(
            e,
            SweepError::Cancelled {
                done: 0,
                chunks: 2,
                ..
            }
        ),
        "{e}"
    );
    let again = execute(&sw, &sliced(Some(&out), 200), &|_| {}, &|| false).unwrap();
    assert_eq!(again.rows, whole.rows);
    again.close().unwrap();
}

/// One process at a time: a second sweep onto an output a running one is writing is refused at
/// start, naming the holder (with or without --resume), and the running one is unharmed;
/// killed, its lock goes with it and --resume finishes the run. A run stopped before its first
/// chunk leaves nothing to resume: the next one starts without --resume.
#[test]
fn a_second_sweep_onto_a_running_ones_output_is_refused_naming_it() {
    let t = tempfile::tempdir().unwrap();
    let file = t.path().join("resume.toml");
    std::fs::write(&file, SWEEP).unwrap();
    let out = t.path().join("out");
    let mut child = caudal()
        .arg("sweep")
        .arg(&file)
        .args(["--backend", "cpu", "--chunk", "10", "--out"])
        .arg(&out)
        .stderr(Stdio::null())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let work = t.path().join(".out.sweep-work");
    let started = Instant::now();
    while !work.join("checkpoint.json").is_file() {
        assert!(started.elapsed() < Duration::from_secs(60), "no checkpoint");
        assert!(child.try_wait().unwrap().is_none(), "finished too soon");
        std::thread::sleep(Duration::from_millis(5));
    }
    for extra in [&[][..], &["--resume"][..]] {
        let o = sweep(&file, &out, extra);
        assert_eq!(o.status.code(), Some(5), "{extra:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("in use by a running caudal")
                && err.contains(&format!("pid {}", child.id()))
                && err.contains(" UTC"),
            "{err}"
        );
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the running sweep was disturbed"
    );
    child.kill().unwrap();
    child.wait().unwrap();
    let o = sweep(&file, &out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!work.exists() && out.join("results.csv").is_file());

    // A work directory with no finished chunk is not an interrupted run.
    let sw = caudal::sweep::Sweep::load(Some(&file)).unwrap();
    let other = t.path().join("other");
    let w = caudal::sweep::checkpoint::Work::open(&other, &sw, None, 10, 40, "cpu", false).unwrap();
    drop(w);
    assert!(t.path().join(".other.sweep-work").is_dir());
    let o = sweep(&file, &other, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// A disk that fills mid-sweep: the sweep stops with the output's error naming the file and
/// "No space left on device" (exit 5), writes no results, and keeps its finished chunks; made
/// read-only, a resume is refused the same way and loses nothing; writable with room again,
/// --resume finishes it to exactly an uninterrupted run's results. A small tmpfs is
/// the disk: mounting one needs root, which CI has (under CI=true a failed mount fails the
/// test; elsewhere it says it did not run).
#[test]
fn a_full_disk_stops_a_sweep_cleanly_and_resume_finishes_it_once_there_is_room() {
    let t = tempfile::tempdir().unwrap();
    let disk = t.path().join("disk");
    std::fs::create_dir(&disk).unwrap();
    let Some(_unmount) = crate::common::small_tmpfs(&disk, "48k") else {
        return;
    };
    let file = t.path().join("resume.toml");
    std::fs::write(
        &file,
        SWEEP.replace("duration_s = 30.0", "duration_s = 4.0"),
    )
    .unwrap();
    let whole = t.path().join("whole");
    let o = sweep(&file, &whole, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let out = disk.join("out");
    let o = sweep(&file, &out, &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(5), "{err}");
    assert!(
        err.contains("No space left on device") && err.contains(&disk.display().to_string()),
        "{err}"
    );
    assert!(!out.exists(), "results were written");
    let work = disk.join(".out.sweep-work");
    let cp: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("checkpoint.json")).unwrap())
            .unwrap();
    assert!(cp["done"].as_u64().unwrap() > 0, "no chunk was kept: {cp}");

    let remount = |opts: &str| {
        assert!(
            Command::new("mount")
                .args(["-o", &format!("remount,{opts}")])
                .arg(&disk)
                .status()
                .unwrap()
                .success()
        )
    };
    // Read-only now: the resume is refused with the output's error, and loses nothing.
    remount("ro");
    let o = sweep(&file, &out, &["--resume"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(5), "{err}");
    assert!(err.contains("Read-only file system"), "{err}");
    let cp2: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(work.join("checkpoint.json")).unwrap())
            .unwrap();
    assert_eq!(cp2["done"], cp["done"]);
    remount("rw,size=16m");
    let o = sweep(&file, &out, &["--resume"]);
    let log = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && log.contains("resuming after"),
        "{log}"
    );
    assert_eq!(
        std::fs::read(out.join("results.csv")).unwrap(),
        std::fs::read(whole.join("results.csv")).unwrap()
    );
    assert!(!work.exists());
}

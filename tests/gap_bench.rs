//! The small gap-bench CI runs: four truth-generator cases (seed 2) diagnosed blind after
//! calibrating on a nominal collection. The stated floor is the exact-set accuracy this
//! bench measured when it was written (1 of 4: the effect-free case, and no false alarm), a
//! guard against regressions of the whole chain (truth, tracking-free runs, fits, selection,
//! verdict), not a claim of quality: the README gives the full table.

use std::process::Command;

#[test]
fn a_small_gap_bench_keeps_its_stated_accuracy_and_raises_no_false_alarm() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("bench");
    let run = Command::new(env!("CARGO_BIN_EXE_caudal"))
        .args([
            "gap-bench",
            "--cases",
            "4",
            "--seed",
            "2",
            "--backend",
            "cpu",
            "--max-iter",
            "30",
            "--candidate-iter",
            "15",
            "--min-accuracy",
            "0.25",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let j: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("gap-bench.json")).unwrap())
            .unwrap();
    assert_eq!(j["scores"]["cases"], 4);
    assert_eq!(j["scores"]["false_alarms"], 0, "{text}");
    // Every case's labels are in the bench's output, none in what diagnose read.
    assert!(
        j["cases"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["labels"].is_array())
    );
    assert!(dir.join("accuracy.png").is_file() && dir.join("summary.md").is_file());
}

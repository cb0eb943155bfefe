//! The small gap-bench CI runs: five truth-generator cases (seed 1: no effect, a peduncle drag,
//! two effects, a reactive thrust, a lateral added-mass change) diagnosed blind after
//! calibrating on four nominal collections (`--nominal-draws 4`; the default, 8, triples the
//! calibration's time). It guards the whole chain (truth, runs,
//! calibration, selection, verdict, outputs) and the one figure this bench holds when it was
//! written: no false alarm on its effect-free case; and that its kept cases and calibration
//! (`--keep-cases`) give the same verdicts through `caudal diagnose`. Its exact-set accuracy was 0 of 5 then;
//! the README gives the full table.

use std::process::Command;

#[test]
fn a_small_gap_bench_runs_blind_and_raises_no_false_alarm() {
    let out = tempfile::tempdir().unwrap();
    let dir = out.path().join("bench");
    let run = Command::new(env!("CARGO_BIN_EXE_caudal"))
        .args([
            "gap-bench",
            "--cases",
            "5",
            "--seed",
            "1",
            "--backend",
            "cpu",
            "--max-iter",
            "30",
            "--nominal-draws",
            "4",
            "--keep-cases",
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
    assert_eq!(j["scores"]["cases"], 5);
    assert_eq!(j["scores"]["false_alarms"], 0, "{text}");
    assert_eq!(j["scores"]["effect_free"], 1, "{text}");
    // Every case's kind and labels are in the bench's output, none in what diagnose read.
    assert!(
        j["cases"]
            .as_array()
            .unwrap()
            .iter()
            .all(|c| c["labels"].is_array()
                && c["kind"].is_string()
                && c["verdict"]["kind"].is_string())
    );
    assert!(dir.join("accuracy.png").is_file() && dir.join("summary.md").is_file());
    // The kept runs and calibration give each case's verdict again through `caudal diagnose`,
    // as a user rediagnosing a missed case would (the bench diagnoses from memory).
    for case in j["cases"].as_array().unwrap() {
        let n = case["case"].as_u64().unwrap();
        let d = out.path().join(format!("again-{n}"));
        let again = Command::new(env!("CARGO_BIN_EXE_caudal"))
            .arg("diagnose")
            .arg(dir.join(format!("cases/case-{n:03}")))
            .arg("--design")
            .arg(dir.join("calibration/calibrated.toml"))
            .args(["--train", "run-01", "run-02", "run-03", "run-04"])
            .args(["--test", "run-05", "run-06", "--backend", "cpu", "--out"])
            .arg(&d)
            .output()
            .unwrap();
        assert!(
            again.status.success(),
            "case {n}: {}",
            String::from_utf8_lossy(&again.stderr)
        );
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("diagnosis.json")).unwrap())
                .unwrap();
        assert_eq!(v["verdict"]["kind"], case["verdict"]["kind"], "case {n}");
        assert_eq!(
            v["verdict"]["effects"], case["verdict"]["effects"],
            "case {n}"
        );
    }
}

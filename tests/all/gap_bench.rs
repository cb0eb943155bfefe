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
    assert!(dir.join("isolation.png").is_file());
    // Calibrated on four nominal collections, its nulls leave each collection out in turn.
    let cal: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("calibration/discrepancy.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(cal["null_folds"], "collections");
    // Scored per kind as well as overall, and every case in the isolation matrix: each
    // case's true classes (its effects, or its kind) times its named ones.
    let per_kind = j["scores"]["per_kind"].as_object().unwrap();
    assert_eq!(
        per_kind
            .values()
            .map(|v| v[0].as_u64().unwrap())
            .sum::<u64>(),
        5
    );
    let exact: u64 = per_kind.values().map(|v| v[1].as_u64().unwrap()).sum();
    assert_eq!(exact, j["scores"]["exact"].as_u64().unwrap());
    let pairs: u64 = j["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| {
            let t = c["labels"].as_array().unwrap().len().max(1) as u64;
            let p = c["predicted"].as_array().unwrap().len().max(1) as u64;
            t * p
        })
        .sum();
    let counted: u64 = j["scores"]["isolation"]
        .as_object()
        .unwrap()
        .values()
        .flat_map(|m| m.as_object().unwrap().values())
        .map(|n| n.as_u64().unwrap())
        .sum();
    assert_eq!(counted, pairs);
    assert!(
        text.contains("exact-set accuracy") && text.contains("Isolation"),
        "{text}"
    );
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

//! What `caudal gap-bench` writes: `gap-bench.json` (every case's verdict, groups and
//! shrinkage, the scores, the calibration), `results.csv` (a row a case), `summary.md` (the
//! scores by kind, per effect and as an isolation matrix, then every case), `accuracy.png`
//! (exact-set accuracy against the effect's size), `isolation.png` (the isolation matrix),
//! and with the bench's keep settings each case's runs, diagnosis and labels and the
//! calibration.

use super::ReportError;
use crate::study::bench::Bench;
use crate::study::gap_bench as gb;
use std::collections::BTreeMap;

/// A case as `gap-bench.json` lists it.
fn case_json(i: usize, c: &crate::study::bench::CaseResult) -> serde_json::Value {
    let d = &c.diagnosis;
    serde_json::json!({
        "case": i + 1, "kind": c.kind, "withheld": c.withheld, "labels": c.labels,
        "signal_over_noise": c.signal_over_noise, "verdict": d.verdict, "predicted": d.verdict.effects,
        "exact": gb::exact(&c.outcome),
        "groups": d.groups, "shrinkage": d.shrinkage, "diagnosis_s": c.diagnosis_s,
        "pilot": {"reaction_s": c.pilot.0, "irregularity": c.pilot.1},
    })
}

/// Every file of the bench's output directory, by its relative name: `seed` and `ablate` as
/// the bench ran, `nominal_draws` its calibration's collections.
pub fn files(
    b: &Bench,
    seed: u64,
    ablate: Option<&str>,
    nominal_draws: usize,
) -> Result<BTreeMap<String, Vec<u8>>, ReportError> {
    let rows: Vec<serde_json::Value> = b
        .cases
        .iter()
        .enumerate()
        .map(|(i, c)| case_json(i, c))
        .collect();
    let delta = &b.delta;
    let diag_s: Vec<f64> = b.cases.iter().map(|c| c.diagnosis_s).collect();
    let json = serde_json::json!({
        "format": "caudal-gap-bench/3", "seed": seed, "ablate": ablate, "cases": rows, "scores": b.scores,
        "exact_set_accuracy": b.accuracy(), "calibration": b.calibration,
        "discrepancy": {"prior_std": delta.prior_std, "parametric": delta.parametric, "row_inflation": delta.row_inflation, "leftover_energy": delta.leftover_energy, "ridge": delta.ridge,
            "null_p99": delta.null_groups.iter().map(|(k, n)| (k.clone(), n.p99)).collect::<BTreeMap<_, _>>(), "null_parametric_p99": delta.null_parametric.p99, "null_energy_p99": delta.null_energy.p99},
        "ranges": gb::RANGES.iter().map(|(n, k, lo, hi)| serde_json::json!({"effect": n, "key": k, "from": lo, "to": hi})).collect::<Vec<_>>(),
        "wall_s": b.wall_s,
    });
    let mut files: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    files.insert(
        "gap-bench.json".into(),
        (serde_json::to_string_pretty(&json).expect("serialises") + "\n").into_bytes(),
    );
    files.insert(
        "summary.md".into(),
        bench_summary(&b.scores, &rows, b.wall_s, &diag_s).into_bytes(),
    );
    let mut csv =
        String::from("case,kind,withheld,true_effects,signal_over_noise,verdict,predicted,exact\n");
    for (r, c) in rows.iter().zip(&b.cases) {
        let o = &c.outcome;
        csv.push_str(&format!(
            "{},{},\"{}\",{},{:.1},{},{},{}\n",
            r["case"],
            o.kind,
            c.withheld,
            o.truth.join("+"),
            c.signal_over_noise,
            o.verdict,
            o.predicted.join("+"),
            gb::exact(o)
        ));
    }
    files.insert("results.csv".into(), csv.into_bytes());
    files.insert("accuracy.png".into(), accuracy_png(&rows)?);
    files.insert("isolation.png".into(), isolation_png(&b.scores)?);
    for (i, c) in b.cases.iter().enumerate() {
        let Some(k) = &c.kept else { continue };
        let case = format!("cases/case-{:03}", i + 1);
        for (rel, bytes) in &k.files {
            files.insert(format!("{case}/{rel}"), bytes.clone());
        }
        let report = super::diagnosis_report::files(
            &c.diagnosis,
            None,
            &k.heldout,
            (&k.names.0, &k.names.1),
            c.diagnosis_s,
            &format!("case {}", i + 1),
        )?;
        for name in ["diagnosis.json", "report.html"] {
            files.insert(format!("{case}/{name}"), report[name].clone());
        }
        files.insert(
            format!("{case}/labels.json"),
            serde_json::to_vec_pretty(
                &serde_json::json!({"kind": c.kind, "withheld": c.withheld, "labels": c.labels}),
            )
            .expect("serialises"),
        );
    }
    if b.keep_calibration {
        files.insert(
            "calibration/discrepancy.json".into(),
            (serde_json::to_string_pretty(&b.delta).expect("serialises") + "\n").into_bytes(),
        );
        files.insert(
            "calibration/calibrated.toml".into(),
            format!(
                "# Calibrated by caudal gap-bench (seed {seed}) on {nominal_draws} nominal collections\n{}",
                b.calibrated.to_toml()
            )
            .into_bytes(),
        );
    }
    Ok(files)
}

/// `summary.md`.
pub fn bench_summary(
    s: &gb::Scores,
    rows: &[serde_json::Value],
    wall: f64,
    diag_s: &[f64],
) -> String {
    let mean_diag = diag_s.iter().sum::<f64>() / diag_s.len().max(1) as f64;
    let max_diag = diag_s.iter().copied().fold(0.0, f64::max);
    let by_kind: Vec<String> = gb::KINDS
        .iter()
        .filter_map(|(k, _)| s.per_kind.get(*k).map(|(n, e)| format!("{k} {e}/{n}")))
        .collect();
    let mut t = format!(
        "# caudal gap-bench\n\n{} cases in {:.0} s (a diagnosis: mean {:.1} s, longest {:.1} s): exact-set accuracy {}/{} = {:.2} ({}); false alarms {}/{} effect-free cases\n\n",
        s.cases,
        wall,
        mean_diag,
        max_diag,
        s.exact,
        s.cases,
        s.exact as f64 / s.cases.max(1) as f64,
        by_kind.join(", "),
        s.false_alarms,
        s.effect_free
    );
    t.push_str("Verdicts by case kind (expected: none -> none, one and two -> effects, parameters -> parametric_only, outside -> unexplained):\n\n| kind | cases | none | effects | parametric_only | unexplained | exact |\n|---|---|---|---|---|---|---|\n");
    for (kind, _) in gb::KINDS {
        let Some(m) = s.verdicts.get(kind) else {
            continue;
        };
        let n: usize = m.values().sum();
        let g = |v: &str| m.get(v).copied().unwrap_or(0);
        t.push_str(&format!(
            "| {kind} | {n} | {} | {} | {} | {} | {} |\n",
            g("none"),
            g("effects"),
            g("parametric_only"),
            g("unexplained"),
            s.per_kind.get(kind).map_or(0, |k| k.1)
        ));
    }
    t.push_str("\n| effect | cases with it | detected |\n|---|---|---|\n");
    for (e, (n, k)) in &s.per_effect {
        t.push_str(&format!("| {e} | {n} | {k} |\n"));
    }
    let (rows_l, cols_l, counts) = isolation_table(s);
    t.push_str("\nIsolation (rows: the true effects, or the case's kind where it holds none; columns: the named effects, or the verdict where it names none; a case with two counts in every pair):\n\n| true \\ named |");
    for c in &cols_l {
        t.push_str(&format!(" {c} |"));
    }
    t.push_str("\n|---|");
    for _ in &cols_l {
        t.push_str("---|");
    }
    t.push('\n');
    for (r, row) in rows_l.iter().zip(&counts) {
        t.push_str(&format!("| {r} |"));
        for n in row {
            t.push_str(&format!(" {n} |"));
        }
        t.push('\n');
    }
    t.push_str("\n| case | kind | withheld | signal / noise | verdict | exact |\n|---|---|---|---|---|---|\n");
    for r in rows {
        t.push_str(&format!(
            "| {} | {} | {} | {:.0} | {} {} | {} |\n",
            r["case"],
            r["kind"].as_str().unwrap_or(""),
            r["withheld"].as_str().unwrap_or(""),
            r["signal_over_noise"].as_f64().unwrap_or(f64::NAN),
            r["verdict"]["kind"].as_str().unwrap_or(""),
            r["predicted"],
            if r["exact"].as_bool().unwrap_or(false) {
                "yes"
            } else {
                "no"
            }
        ));
    }
    t
}

/// The isolation matrix's labels and counts: the no-effect classes first in [`gb::KINDS`]
/// order (rows: the kinds; columns: their verdicts), then every effect that occurs on either
/// side, alphabetically, so that an effect is on the diagonal where it is both true and named.
fn isolation_table(s: &gb::Scores) -> (Vec<String>, Vec<String>, Vec<Vec<usize>>) {
    let no_effect = |l: &str| gb::KINDS.iter().any(|(k, v)| l == *k || l == *v);
    let effects: std::collections::BTreeSet<&String> = s
        .isolation
        .iter()
        .flat_map(|(r, m)| std::iter::once(r).chain(m.keys()))
        .filter(|l| !no_effect(l))
        .collect();
    let named: std::collections::BTreeSet<&String> =
        s.isolation.values().flat_map(|m| m.keys()).collect();
    let mut verdicts: Vec<&str> = gb::KINDS.iter().map(|k| k.1).collect();
    verdicts.dedup();
    let rows: Vec<String> = gb::KINDS
        .iter()
        .map(|k| k.0)
        .chain(effects.iter().map(|e| e.as_str()))
        .filter(|l| s.isolation.contains_key(*l))
        .map(String::from)
        .collect();
    let cols: Vec<String> = verdicts
        .into_iter()
        .chain(effects.iter().map(|e| e.as_str()))
        .filter(|l| named.iter().any(|n| n == l))
        .map(String::from)
        .collect();
    let counts = rows
        .iter()
        .map(|r| {
            cols.iter()
                .map(|c| s.isolation.get(r).and_then(|m| m.get(c)).copied().unwrap_or(0))
                .collect()
        })
        .collect();
    (rows, cols, counts)
}

fn isolation_png(s: &gb::Scores) -> Result<Vec<u8>, ReportError> {
    let (rows, cols, counts) = isolation_table(s);
    // Each row's right answer: a kind's expected verdict, an effect named as itself.
    let expected: Vec<Option<usize>> = rows
        .iter()
        .map(|r| {
            let want = gb::KINDS
                .iter()
                .find(|k| k.0 == r)
                .map_or(r.as_str(), |k| k.1);
            cols.iter().position(|c| c == want)
        })
        .collect();
    Ok(super::plot::matrix_png(
        "gap-bench: isolation (true class against named class)",
        "true effect, or the case's kind",
        &rows,
        "named effect, or the verdict",
        &cols,
        &counts,
        &expected,
    )?)
}

fn accuracy_png(rows: &[serde_json::Value]) -> Result<Vec<u8>, ReportError> {
    // Per effect case: (log10 signal over noise, 1 if its set was found exactly).
    let mut pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r["labels"].as_array().is_some_and(|a| !a.is_empty()))
        .filter_map(|r| {
            let snr = r["signal_over_noise"].as_f64()?;
            let mut t: Vec<String> = r["labels"]
                .as_array()?
                .iter()
                .filter_map(|l| l["name"].as_str().map(String::from))
                .collect();
            let mut p: Vec<String> = r["predicted"]
                .as_array()?
                .iter()
                .filter_map(|x| x.as_str().map(String::from))
                .collect();
            t.sort();
            p.sort();
            Some((snr.max(1e-3).log10(), if t == p { 1.0 } else { 0.0 }))
        })
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    // Accuracy in bins of about four cases along the signal.
    let binned: Vec<(f64, f64)> = pts
        .chunks(4)
        .map(|c| {
            let n = c.len() as f64;
            (
                c.iter().map(|p| p.0).sum::<f64>() / n,
                c.iter().map(|p| p.1).sum::<f64>() / n,
            )
        })
        .collect();
    let groups = vec![
        ("each case (1 found, 0 not)".to_string(), None, 4, pts),
        ("accuracy in bins of 4".to_string(), Some(0), 6, binned),
    ];
    Ok(super::plot::scatter_png(
        "gap-bench: exact-set accuracy against the effect's size",
        "log10 (effect's path difference / position noise)",
        "found",
        &groups,
        true,
    )?)
}

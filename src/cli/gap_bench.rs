//! `caudal gap-bench`: the force-domain diagnosis checked blind on truth-generator cases.

use super::diagnose::FitSettings;
use super::*;
use caudal::ident::diagnose::force::{self, Options};
use caudal::ident::diagnose::pipeline::{Fits, calibration_of, load_split};
use caudal::ident::replay::Recording;
use caudal::io::run::Run;

/// Check the diagnosis on data whose effect is withheld: generate cases with the truth
/// generator in the kinds a lab meets (no effect, one, two, parameters only, an error outside
/// the catalog; random magnitudes and pilots), calibrate on two nominal collections, diagnose
/// each case from the calibrated design without its labels (training on runs 1-4, holding out
/// 5-6), and score (verdicts per kind, confusion matrix, exact-set accuracy, false alarms,
/// accuracy against the effect's size in noise units).
#[derive(Debug, Clone, clap::Args)]
pub struct GapBenchArgs {
    /// Cases to generate and diagnose.
    #[arg(long, default_value_t = 20)]
    cases: usize,
    /// Seed of the cases' effects, magnitudes, pilots and noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    fits: FitSettings,
    /// Nominal (effect-free) collections to calibrate on, each drawn with its own pilot and
    /// noise: the calibration's null is taken across them, so more draws estimate its 99th
    /// percentile better (2 to 32).
    #[arg(long, default_value_t = NOMINAL_DRAWS)]
    nominal_draws: usize,
    /// Fail (exit 4) when the exact-set accuracy is below this fraction.
    #[arg(long)]
    min_accuracy: Option<f64>,
    /// Remove one part of the diagnosis, to measure what it is worth: `refit-delta` (δ refitted
    /// on each case's training runs), `no-delta`, `no-stability` (one forward selection),
    /// `no-parametric-fit` (the calibration keeps the design's coefficients; δ and the nulls
    /// as usual).
    #[arg(long)]
    ablate: Option<String>,
    /// Also keep each case's diagnosis (`cases/case-NNN/diagnosis.json`, its `report.html`)
    /// and `labels.json`, to see why a case was missed.
    #[arg(long)]
    keep_diagnoses: bool,
    /// Also keep each case's six runs (`cases/case-NNN/run-0K/`) and the bench's calibration
    /// (`calibration/calibrated.toml`, `discrepancy.json`), so that a case can be diagnosed
    /// again by hand: `caudal diagnose OUT/cases/case-NNN --design
    /// OUT/calibration/calibrated.toml --train run-01 run-02 run-03 run-04 --test run-05 run-06`.
    #[arg(long)]
    keep_cases: bool,
    /// Output directory (gap-bench.json, results.csv, summary.md, accuracy.png).
    #[arg(long)]
    out: PathBuf,
}

/// The bench failed its stated accuracy.
#[derive(Debug, thiserror::Error)]
#[error("gap-bench: exact-set accuracy {accuracy:.2} is below the stated {min:.2}")]
pub struct BelowAccuracy {
    /// Measured.
    pub accuracy: f64,
    /// Stated.
    pub min: f64,
}

fn write_case(
    case: &caudal::truth::Case,
    dir: &Path,
    fault: Option<caudal::study::gap_bench::CameraScale>,
) -> Result<()> {
    let files = caudal::truth::generate(case, case.seed)?;
    for (name, bytes) in files {
        let p = dir.join(&name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&p, bytes)?;
    }
    if let Some(f) = fault {
        for run in caudal::io::run::collection(dir)? {
            let mut r = Run::load(&run)?;
            caudal::study::gap_bench::scale_lengths(&mut r.kinematics, f.0);
            std::fs::write(run.join("kinematics.csv"), r.kinematics.to_csv())?;
        }
    }
    Ok(())
}

/// Nominal collections the bench calibrates on by default: each a fold of the calibration's
/// null, so the null spans other pilots' and draws' effect-free runs, not only resamples of one.
pub const NOMINAL_DRAWS: usize = 8;

/// `caudal gap-bench`.
pub fn gap_bench(args: GapBenchArgs, out: &mut dyn Write) -> Result<()> {
    use caudal::io::rng::Rng;
    use caudal::study::gap_bench as gb;
    if !(2..=32).contains(&args.nominal_draws) {
        bail!("--nominal-draws {}: expected 2 to 32", args.nominal_draws);
    }
    check_dir(&args.out)?;
    let opts = match args.ablate.as_deref() {
        None => Options::default(),
        Some("refit-delta") => Options {
            refit_delta: true,
            ..Options::default()
        },
        Some("no-delta") => Options {
            no_delta: true,
            ..Options::default()
        },
        Some("no-stability") => Options {
            no_stability: true,
            ..Options::default()
        },
        Some("no-parametric-fit") => Options::default(),
        Some(other) => {
            bail!(
                "--ablate {other}: expected one of refit-delta, no-delta, no-stability, no-parametric-fit"
            )
        }
    };
    let design = Design::mcmastercarp();
    let (backend, line) =
        caudal::engine::Backend::select_for(args.fits.backend, &design.swimmer().transmission)?;
    eprintln!("parametric fit: {line}");
    let t0 = std::time::Instant::now();
    let work = tempfile_dir()?;
    let mut rng = Rng::new(args.seed);
    let fits = Fits {
        backend: &backend,
        max_iter: args.fits.max_iter,
        drive: args.fits.drive,
        parametric: args.ablate.as_deref() != Some("no-parametric-fit"),
    };
    // A case whose swimmer would leave the tank is drawn again (new pilot and starts): the
    // truth generator's own error for it, matched by type.
    let draw = |rng: &mut Rng,
                effects: &caudal::truth::loads::TankEffects,
                fault: Option<gb::CameraScale>,
                dir: &Path|
     -> Result<caudal::truth::Case> {
        let mut last = String::new();
        for _ in 0..12 {
            let c = gb::six_run_case(&design, effects.clone(), rng);
            match write_case(&c, dir, fault) {
                Ok(()) => return Ok(c),
                Err(e)
                    if e.chain().any(|c| {
                        matches!(
                            c.downcast_ref::<caudal::truth::GenerateError>(),
                            Some(caudal::truth::GenerateError::Run(_))
                        )
                    }) =>
                {
                    last = e.to_string();
                    if dir.exists() {
                        std::fs::remove_dir_all(dir)?;
                    }
                }
                Err(e) => return Err(e),
            }
        }
        bail!("gap-bench: no draw of the case kept the swimmer in the tank (the last: {last})")
    };
    let mut nominal: Vec<(Recording, Run)> = Vec::new();
    let mut collection = Vec::new();
    for k in 0..args.nominal_draws {
        let dir = work.path.join(format!("nominal-{}", k + 1));
        draw(&mut rng, &Default::default(), None, &dir)?;
        let (mut a, b, _) = load_split(&dir, &[], &[])?;
        a.extend(b);
        for (r, _) in a.iter_mut() {
            r.name = format!("nominal-{}/{}", k + 1, r.name);
        }
        collection.extend(std::iter::repeat_n(k, a.len()));
        nominal.extend(a);
    }
    eprintln!(
        "[{:6.1} s] calibrating on {} nominal collections ({} runs)",
        t0.elapsed().as_secs_f64(),
        args.nominal_draws,
        nominal.len()
    );
    let (calibrated, delta, cal_report) = calibration_of(
        &design,
        &nominal,
        &nominal,
        &collection,
        &fits,
        args.seed,
        &|_| {},
    )?;
    let mut rows = Vec::new();
    let mut results = Vec::new();
    let mut kept: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    if args.keep_cases {
        kept.insert(
            "calibration/discrepancy.json".into(),
            (serde_json::to_string_pretty(&delta)? + "\n").into_bytes(),
        );
        kept.insert(
            "calibration/calibrated.toml".into(),
            format!(
                "# Calibrated by caudal gap-bench (seed {}) on {} nominal collections\n{}",
                args.seed,
                args.nominal_draws,
                calibrated.to_toml()
            )
            .into_bytes(),
        );
    }
    let train: Vec<String> = (1..=4).map(|i| format!("run-{i:02}")).collect();
    let test: Vec<String> = (5..=6).map(|i| format!("run-{i:02}")).collect();
    let mut diag_s = Vec::new();
    for i in 0..args.cases {
        let kind = gb::PATTERN[i % gb::PATTERN.len()];
        let (labels, effects, fault, words) = gb::draw_kind(kind, &mut rng);
        let dir = work.path.join(format!("case-{:03}", i + 1));
        let case = draw(&mut rng, &effects, fault, &dir)?;
        let snr = gb::signal_over_noise(&case);
        let td = std::time::Instant::now();
        let (tr, ho, noise) = load_split(&dir, &train, &test)?;
        let d = force::diagnose(&calibrated, &delta, &tr, &ho, &noise, opts)
            .map_err(|e| anyhow::anyhow!(e))?;
        diag_s.push(td.elapsed().as_secs_f64());
        let truth: Vec<String> = labels.iter().map(|l| l.name.to_string()).collect();
        let outcome = gb::Outcome {
            kind: kind.into(),
            truth: truth.clone(),
            verdict: d.verdict.kind.into(),
            predicted: d.verdict.effects.clone(),
        };
        eprintln!(
            "[{:6.1} s] case {}/{} ({kind}: {words}; signal {:.0}x noise): verdict {} {:?}{}",
            t0.elapsed().as_secs_f64(),
            i + 1,
            args.cases,
            snr,
            d.verdict.kind,
            d.verdict.effects,
            if gb::exact(&outcome) { "" } else { "  MISSED" }
        );
        rows.push(serde_json::json!({
            "case": i + 1, "kind": kind, "withheld": words, "labels": labels,
            "signal_over_noise": snr, "verdict": d.verdict, "predicted": d.verdict.effects,
            "exact": gb::exact(&outcome),
            "groups": d.groups, "shrinkage": d.shrinkage, "diagnosis_s": diag_s[i],
            "pilot": {"reaction_s": case.pilot.reaction_s, "irregularity": case.pilot.irregularity},
        }));
        if args.keep_cases {
            for rel in caudal::io::output::files_under(&dir)? {
                kept.insert(
                    format!("cases/case-{:03}/{rel}", i + 1),
                    std::fs::read(dir.join(&rel))?,
                );
            }
        }
        if args.keep_diagnoses || args.keep_cases {
            let names =
                |r: &[(Recording, Run)]| r.iter().map(|r| r.0.name.clone()).collect::<Vec<_>>();
            let hrec: Vec<Recording> = ho.iter().map(|(r, _)| r.clone()).collect();
            let files = caudal::report::diagnosis_report::files(
                &d,
                None,
                &hrec,
                (&names(&tr), &names(&ho)),
                diag_s[i],
                &format!("case {}", i + 1),
            )?;
            for name in ["diagnosis.json", "report.html"] {
                kept.insert(
                    format!("cases/case-{:03}/{name}", i + 1),
                    files[name].clone(),
                );
            }
            kept.insert(
                format!("cases/case-{:03}/labels.json", i + 1),
                serde_json::to_vec_pretty(
                    &serde_json::json!({"kind": kind, "withheld": words, "labels": labels}),
                )?,
            );
        }
        results.push(outcome);
    }
    let scores = gb::score(&results);
    let accuracy = scores.exact as f64 / scores.cases.max(1) as f64;
    let wall = t0.elapsed().as_secs_f64();
    let summary = bench_summary(&scores, &rows, wall, &diag_s);
    let json = serde_json::json!({
        "format": "caudal-gap-bench/2", "seed": args.seed, "ablate": args.ablate, "cases": rows, "scores": scores,
        "exact_set_accuracy": accuracy, "calibration": cal_report,
        "discrepancy": {"prior_std": delta.prior_std, "parametric": delta.parametric, "row_inflation": delta.row_inflation, "leftover_energy": delta.leftover_energy, "ridge": delta.ridge,
            "null_p99": delta.null_groups.iter().map(|(k, n)| (k.clone(), n.p99)).collect::<BTreeMap<_, _>>(), "null_parametric_p99": delta.null_parametric.p99, "null_energy_p99": delta.null_energy.p99},
        "ranges": gb::RANGES.iter().map(|(n, k, lo, hi)| serde_json::json!({"effect": n, "key": k, "from": lo, "to": hi})).collect::<Vec<_>>(),
        "wall_s": wall,
    });
    let png = accuracy_png(&rows)?;
    let mut files: BTreeMap<&str, Vec<u8>> = BTreeMap::new();
    files.insert(
        "gap-bench.json",
        (serde_json::to_string_pretty(&json)? + "\n").into_bytes(),
    );
    files.insert("summary.md", summary.clone().into_bytes());
    let mut csv =
        String::from("case,kind,withheld,true_effects,signal_over_noise,verdict,predicted,exact\n");
    for (r, o) in rows.iter().zip(&results) {
        csv.push_str(&format!(
            "{},{},\"{}\",{},{:.1},{},{},{}\n",
            r["case"],
            o.kind,
            r["withheld"].as_str().unwrap_or(""),
            o.truth.join("+"),
            r["signal_over_noise"].as_f64().unwrap_or(f64::NAN),
            o.verdict,
            o.predicted.join("+"),
            gb::exact(o)
        ));
    }
    files.insert("results.csv", csv.into_bytes());
    files.insert("accuracy.png", png);
    for (k, v) in &kept {
        files.insert(k.as_str(), v.clone());
    }
    write_dir_atomically(&args.out, &files)?;
    drop(work);
    write!(out, "{summary}")?;
    if let Some(min) = args.min_accuracy
        && accuracy < min
    {
        return Err(BelowAccuracy { accuracy, min }.into());
    }
    Ok(())
}

/// A temporary directory caudal made (and removes, with everything in it, when dropped).
struct TempDir {
    path: PathBuf,
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

fn tempfile_dir() -> Result<TempDir> {
    let path = std::env::temp_dir().join(format!("caudal-gap-bench-{}", std::process::id()));
    if path.exists() {
        bail!(
            "{} exists: another gap-bench of this process id is running, or left it",
            path.display()
        );
    }
    std::fs::create_dir_all(&path)?;
    Ok(TempDir { path })
}

fn bench_summary(
    s: &caudal::study::gap_bench::Scores,
    rows: &[serde_json::Value],
    wall: f64,
    diag_s: &[f64],
) -> String {
    let mean_diag = diag_s.iter().sum::<f64>() / diag_s.len().max(1) as f64;
    let max_diag = diag_s.iter().copied().fold(0.0, f64::max);
    let mut t = format!(
        "# caudal gap-bench\n\n{} cases in {:.0} s (a diagnosis: mean {:.1} s, longest {:.1} s): exact-set accuracy {}/{} = {:.2}; false alarms {}/{} effect-free cases\n\n",
        s.cases,
        wall,
        mean_diag,
        max_diag,
        s.exact,
        s.cases,
        s.exact as f64 / s.cases.max(1) as f64,
        s.false_alarms,
        s.effect_free
    );
    t.push_str("Verdicts by case kind (expected: none -> none, one and two -> effects, parameters -> parametric_only, outside -> unexplained):\n\n| kind | cases | none | effects | parametric_only | unexplained |\n|---|---|---|---|---|---|\n");
    for (kind, _) in caudal::study::gap_bench::KINDS {
        let Some(m) = s.verdicts.get(kind) else {
            continue;
        };
        let n: usize = m.values().sum();
        let g = |v: &str| m.get(v).copied().unwrap_or(0);
        t.push_str(&format!(
            "| {kind} | {n} | {} | {} | {} | {} |\n",
            g("none"),
            g("effects"),
            g("parametric_only"),
            g("unexplained")
        ));
    }
    t.push_str("\n| effect | cases with it | detected |\n|---|---|---|\n");
    for (e, (n, k)) in &s.per_effect {
        t.push_str(&format!("| {e} | {n} | {k} |\n"));
    }
    t.push_str("\nConfusion (rows: true effects, columns: predicted; \"none\" for no effect):\n\n");
    let cols: std::collections::BTreeSet<&String> =
        s.confusion.values().flat_map(|m| m.keys()).collect();
    t.push_str("| true \\ predicted |");
    for c in &cols {
        t.push_str(&format!(" {c} |"));
    }
    t.push_str("\n|---|");
    for _ in &cols {
        t.push_str("---|");
    }
    t.push('\n');
    for (r, m) in &s.confusion {
        t.push_str(&format!("| {r} |"));
        for c in &cols {
            t.push_str(&format!(" {} |", m.get(*c).copied().unwrap_or(0)));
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

fn accuracy_png(rows: &[serde_json::Value]) -> Result<Vec<u8>> {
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
    Ok(caudal::report::plot::scatter_png(
        "gap-bench: exact-set accuracy against the effect's size",
        "log10 (effect's path difference / position noise)",
        "found",
        &groups,
        true,
    )?)
}

//! `caudal diagnose`: the sim-to-real gap of a collection, measured.

use super::*;
use crate::engine::BackendChoice;
use crate::ident::diagnose::{Diagnosis, Request, diagnose as run_diagnose, gap};
use crate::ident::replay::{Drive, Recording};

/// Diagnose the sim-to-real gap of recorded runs: where it lies (gap map), which catalog
/// effect causes it (each refitted alone, then a joint sparse selection), how far it shrinks
/// on held-out runs, and the calibrated design.
#[derive(Debug, Clone, clap::Args)]
pub struct DiagnoseArgs {
    /// A collection of runs.
    collection: PathBuf,
    /// The starting design (for example a calibrated.toml of an earlier diagnosis). Default:
    /// the built-in McMasterCarp.
    #[arg(long)]
    design: Option<PathBuf>,
    /// Runs to fit on (names); default: all but the test runs.
    #[arg(long, num_args = 1..)]
    train: Vec<String>,
    /// Runs to hold out (names); default: the last run.
    #[arg(long, num_args = 1..)]
    test: Vec<String>,
    #[command(flatten)]
    fits: FitSettings,
    /// A collection of the unchanged prototype (for example the one the design was calibrated
    /// on): each candidate is diagnosed there too, and credited here only with what it explains
    /// beyond what it explains in the reference, where nothing changed.
    #[arg(long)]
    reference: Option<PathBuf>,
    /// Output directory (diagnosis.json, calibrated.toml, report.html, gap_map.png, overlay.png).
    #[arg(long)]
    out: PathBuf,
}

/// How a diagnosis fits: where the replays run and the output-error iterations.
#[derive(Debug, Clone, clap::Args)]
pub struct FitSettings {
    /// Where the fits' replays run: auto, gpu or cpu.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Output-error iterations of each parametric fit.
    #[arg(long, default_value_t = 60)]
    max_iter: usize,
    /// Output-error iterations of each candidate's refit.
    #[arg(long, default_value_t = 25)]
    candidate_iter: usize,
    /// What drives the replayed fin in every fit: the tracked fin, the tracked tail plate
    /// through the design's identified transmission, or the pilot's recorded commands through
    /// the design's transmission (as `caudal fit --drive`).
    #[arg(long, value_enum, default_value_t = Drive::Fin)]
    drive: Drive,
}

/// The recordings of a collection split into training and held-out runs as `caudal fit`
/// splits them (`ident::fit::split_collection`), with the raw noise of each held-out run's
/// x, y and ψ.
#[allow(clippy::type_complexity, reason = "a private tuple of the split")]
pub fn load_split(
    collection: &Path,
    train: &[String],
    test: &[String],
) -> Result<(Vec<Recording>, Vec<Recording>, Vec<[f64; 3]>)> {
    let (tr, ho) = crate::ident::fit::split_collection(collection, train, test, "a diagnosis")?;
    let noise = ho
        .iter()
        .map(|(rec, run)| {
            let col = |c: &str| {
                run.kinematics
                    .column(c)
                    .map(|v| v.to_vec())
                    .unwrap_or_default()
            };
            [
                gap::raw_noise(&col("x_m"), rec.period_s),
                gap::raw_noise(&col("y_m"), rec.period_s),
                gap::raw_noise(&col("psi_rad"), rec.period_s),
            ]
        })
        .collect();
    Ok((
        tr.into_iter().map(|(r, _)| r).collect(),
        ho.into_iter().map(|(r, _)| r).collect(),
        noise,
    ))
}

/// [`FitSettings`] resolved: where the replays run, the output-error iterations of the
/// parametric fit and of each candidate's refit, and what drives the replayed fin.
pub struct Fits<'a> {
    /// Where the batches run.
    pub backend: &'a crate::engine::Backend,
    /// Output-error iterations of the parametric fit and of each candidate.
    pub iters: (usize, usize),
    /// What drives the replayed fin.
    pub drive: Drive,
}

/// A diagnosis of `collection` from `design`, with progress on stderr, judged against the
/// candidates' criteria on a `reference` collection if given.
pub fn diagnosis_of(
    collection: &Path,
    design: &Design,
    train: &[String],
    test: &[String],
    fits: &Fits,
    quiet: bool,
    reference: Option<&BTreeMap<String, f64>>,
) -> Result<(Diagnosis, Vec<Recording>, Vec<Recording>)> {
    let (tr, ho, noise) = load_split(collection, train, test)?;
    let t0 = std::time::Instant::now();
    let progress = move |s: &str| {
        if !quiet {
            eprintln!("[{:6.1} s] {s}", t0.elapsed().as_secs_f64());
        }
    };
    let d = run_diagnose(&Request {
        train: &tr,
        heldout: &ho,
        noise: &noise,
        design,
        base_iter: fits.iters.0,
        candidate_iter: fits.iters.1,
        backend: fits.backend,
        progress: &progress,
        reference,
        drive: fits.drive,
    })?;
    Ok((d, tr, ho))
}

/// `caudal diagnose`.
pub fn diagnose(args: DiagnoseArgs, out: &mut dyn Write) -> Result<()> {
    crate::io::run::collection(&args.collection)?;
    check_dir(&args.out)?;
    let design = load_design(&args.design)?;
    let (backend, line) =
        crate::engine::Backend::select_for(args.fits.backend, &design.swimmer().transmission)?;
    eprintln!("fits: {line}");
    let t0 = std::time::Instant::now();
    let fits = Fits {
        backend: &backend,
        iters: (args.fits.max_iter, args.fits.candidate_iter),
        drive: args.fits.drive,
    };
    let reference = match &args.reference {
        Some(r) => {
            eprintln!("reference: diagnosing {} from the same design", r.display());
            let (d, _, _) = diagnosis_of(r, &design, &[], &[], &fits, false, None)?;
            Some(d.criteria)
        }
        None => None,
    };
    let (d, tr, ho) = diagnosis_of(
        &args.collection,
        &design,
        &args.train,
        &args.test,
        &fits,
        false,
        reference.as_ref(),
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let names = |r: &[Recording]| r.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
    let (trn, hon) = (names(&tr), names(&ho));
    let files = outputs(
        &d,
        &ho,
        (&trn, &hon),
        wall,
        &args.collection.display().to_string(),
    )?;
    let refs: BTreeMap<&str, Vec<u8>> =
        files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    write_dir_atomically(&args.out, &refs)?;
    print_summary(&d, out)?;
    writeln!(
        out,
        "  wrote {}/{{diagnosis.json, calibrated.toml, report.html, gap_map.png, overlay.png}} in {wall:.1} s",
        args.out.display()
    )?;
    Ok(())
}

/// The files of a diagnosis' output directory.
pub fn outputs(
    d: &Diagnosis,
    heldout: &[Recording],
    runs: (&[String], &[String]),
    wall_s: f64,
    what: &str,
) -> Result<BTreeMap<String, Vec<u8>>> {
    use crate::report::diagnose as rd;
    let cells = rd::cells(&d.base.energies, &d.noise_floor);
    let gap_png = rd::gap_map_png(
        &cells,
        &format!(
            "Gap map of {what}: share of each channel's held-out residual energy (and x noise floor)"
        ),
    )?;
    let overlay = heldout.first().and_then(|h| rd::overlay_png(d, h));
    let mut files = BTreeMap::new();
    files.insert(
        "diagnosis.json".to_string(),
        (serde_json::to_string_pretty(&rd::json(d, runs, wall_s))? + "\n").into_bytes(),
    );
    let mut cal = d.calibrated.clone();
    cal.name = format!(
        "{}-calibrated",
        d.base.design.name.trim_end_matches("-calibrated")
    );
    files.insert(
        "calibrated.toml".to_string(),
        format!(
            "# Calibrated by caudal diagnose on {what}: verdict {} {:?} (see diagnosis.json)\n{}",
            d.verdict.kind,
            d.verdict.effects,
            cal.to_toml()
        )
        .into_bytes(),
    );
    files.insert(
        "report.html".to_string(),
        rd::html(
            d,
            &gap_png,
            overlay.as_deref(),
            &format!("caudal diagnose: {what}"),
        )
        .into_bytes(),
    );
    files.insert("gap_map.png".to_string(), gap_png);
    if let Some(o) = overlay {
        files.insert("overlay.png".to_string(), o);
    }
    Ok(files)
}

/// The verdict and the candidates' table, for the terminal.
pub fn print_summary(d: &Diagnosis, out: &mut dyn Write) -> Result<()> {
    use crate::report::diagnose as rd;
    let v = &d.verdict;
    writeln!(
        out,
        "verdict: {} {:?} (confidence {:.2})",
        v.kind, v.effects, v.confidence
    )?;
    writeln!(out, "  {}", v.words)?;
    for w in rd::in_words(&rd::cells(&d.base.energies, &d.noise_floor)) {
        writeln!(out, "  gap: {w}")?;
    }
    writeln!(
        out,
        "  model                      held-out cost   shrinkage u      v      r"
    )?;
    let mut rows = vec![&d.base];
    rows.extend(d.candidates.iter());
    if let Some(j) = &d.joint {
        rows.push(j);
    }
    for f in rows {
        let s = rd::shrinkage(f, &d.base);
        writeln!(
            out,
            "  {:<26} {:>10.4}      {:>+6.1}% {:>+6.1}% {:>+6.1}%",
            f.name,
            f.heldout_cost,
            100.0 * s[0],
            100.0 * s[1],
            100.0 * s[2]
        )?;
    }
    Ok(())
}

/// Check the diagnosis on data whose effect is withheld: generate cases with the truth
/// generator (random effects: none, one or two, random magnitudes and pilots), calibrate on a
/// nominal collection, diagnose each case from the calibrated design without its labels, and
/// score (confusion matrix, exact-set accuracy, false alarms, shrinkage, accuracy against the
/// effect's size in noise units).
#[derive(Debug, Clone, clap::Args)]
pub struct GapBenchArgs {
    /// Cases to generate and diagnose.
    #[arg(long, default_value_t = 12)]
    cases: usize,
    /// Seed of the cases' effects, magnitudes, pilots and noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    #[command(flatten)]
    fits: FitSettings,
    /// Fail (exit 4) when the exact-set accuracy is below this fraction.
    #[arg(long)]
    min_accuracy: Option<f64>,
    /// Also keep each case's diagnosis (`cases/case-NNN/diagnosis.json`, its `report.html`)
    /// and `labels.json`, to see why a case was missed.
    #[arg(long)]
    keep_diagnoses: bool,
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

fn write_case(case: &crate::truth::Case, dir: &Path) -> Result<()> {
    let files = crate::truth::generate(case, case.seed)?;
    for (name, bytes) in files {
        let p = dir.join(name);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)?;
        }
        std::fs::write(&p, bytes)?;
    }
    Ok(())
}

/// `caudal gap-bench`.
pub fn gap_bench(args: GapBenchArgs, out: &mut dyn Write) -> Result<()> {
    use crate::io::rng::Rng;
    use crate::report::gapbench as gb;
    check_dir(&args.out)?;
    let design = Design::mcmastercarp();
    let (backend, line) =
        crate::engine::Backend::select_for(args.fits.backend, &design.swimmer().transmission)?;
    eprintln!("fits: {line}");
    let t0 = std::time::Instant::now();
    let work = tempfile_dir()?;
    let mut rng = Rng::new(args.seed);
    let fits = Fits {
        backend: &backend,
        iters: (args.fits.max_iter, args.fits.candidate_iter),
        drive: args.fits.drive,
    };
    // A case whose swimmer would leave the tank is drawn again (new pilot and starts).
    let draw = |rng: &mut Rng,
                effects: &crate::truth::loads::TankEffects,
                dir: &Path|
     -> Result<crate::truth::Case> {
        let mut last = String::new();
        for _ in 0..12 {
            let c = gb::case_of(&design, effects.clone(), rng);
            match write_case(&c, dir) {
                Ok(()) => return Ok(c),
                Err(e) if e.to_string().contains("left the") => {
                    last = e.to_string();
                    let _ = std::fs::remove_dir_all(dir);
                }
                Err(e) => return Err(e),
            }
        }
        bail!("gap-bench: no draw of the case kept the swimmer in the tank (the last: {last})")
    };
    let nominal_dir = work.path.join("nominal");
    draw(&mut rng, &Default::default(), &nominal_dir)?;
    eprintln!(
        "[{:6.1} s] calibrating on the nominal collection",
        t0.elapsed().as_secs_f64()
    );
    let (cal, _, _) = diagnosis_of(&nominal_dir, &design, &[], &[], &fits, true, None)?;
    let calibrated = cal.calibrated.clone();
    let mut rows = Vec::new();
    let mut results = Vec::new();
    let mut kept: BTreeMap<String, Vec<u8>> = BTreeMap::new();
    for i in 0..args.cases {
        let labels = gb::draw_labels(&mut rng);
        let mut effects = crate::truth::loads::TankEffects::default();
        for l in &labels {
            gb::apply(&mut effects, l, &mut rng);
        }
        let dir = work.path.join(format!("case-{:03}", i + 1));
        let case = draw(&mut rng, &effects, &dir)?;
        let snr = gb::signal_over_noise(&case);
        let (d, _, _) = diagnosis_of(&dir, &calibrated, &[], &[], &fits, true, None)?;
        let truth: Vec<String> = labels.iter().map(|l| l.name.to_string()).collect();
        let pred = d.verdict.effects.clone();
        let shrink = |f: Option<&crate::ident::diagnose::Fitted>| {
            f.map(|f| {
                let s = crate::report::diagnose::shrinkage(f, &d.base);
                (s[0] + s[1] + s[2]) / 3.0
            })
        };
        let true_model = (truth.len() == 1)
            .then(|| d.candidates.iter().find(|c| c.name == truth[0]))
            .flatten();
        let pred_model = d.joint.as_ref().filter(|_| d.verdict.kind == "effects");
        eprintln!(
            "[{:6.1} s] case {}/{}: truth {:?} (signal {:.0}x noise), verdict {} {:?}",
            t0.elapsed().as_secs_f64(),
            i + 1,
            args.cases,
            truth,
            snr,
            d.verdict.kind,
            pred
        );
        rows.push(serde_json::json!({
            "case": i + 1, "labels": labels, "signal_over_noise": snr,
            "verdict": d.verdict, "predicted": pred,
            "true_effect_shrinkage": shrink(true_model), "predicted_shrinkage": shrink(pred_model),
            "pilot": {"reaction_s": case.pilot.reaction_s, "irregularity": case.pilot.irregularity},
        }));
        if args.keep_diagnoses {
            let names = |r: &[Recording]| r.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
            let (tr, ho) = load_split(&dir, &[], &[]).map(|(a, b, _)| (names(&a), b))?;
            let files = outputs(&d, &ho, (&tr, &names(&ho)), 0.0, &format!("case {}", i + 1))?;
            for name in ["diagnosis.json", "report.html"] {
                kept.insert(
                    format!("cases/case-{:03}/{name}", i + 1),
                    files[name].clone(),
                );
            }
            kept.insert(
                format!("cases/case-{:03}/labels.json", i + 1),
                serde_json::to_vec_pretty(&labels)?,
            );
        }
        results.push((truth, pred));
    }
    let scores = gb::score(&results);
    let accuracy = scores.exact as f64 / scores.cases.max(1) as f64;
    let wall = t0.elapsed().as_secs_f64();
    let summary = bench_summary(&scores, &rows, wall);
    let json = serde_json::json!({
        "format": "caudal-gap-bench/1", "seed": args.seed, "cases": rows, "scores": scores,
        "exact_set_accuracy": accuracy, "calibration": {"verdict": cal.verdict},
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
        String::from("case,true_effects,magnitudes,signal_over_noise,verdict,predicted,exact\n");
    for (r, (t, p)) in rows.iter().zip(&results) {
        let mags: Vec<String> = r["labels"]
            .as_array()
            .map(|a| {
                a.iter()
                    .map(|l| format!("{:.3}", l["magnitude"].as_f64().unwrap_or(f64::NAN)))
                    .collect()
            })
            .unwrap_or_default();
        let (mut ts, mut ps) = (t.clone(), p.clone());
        ts.sort();
        ps.sort();
        csv.push_str(&format!(
            "{},{},{},{:.1},{},{},{}\n",
            r["case"],
            t.join("+"),
            mags.join("+"),
            r["signal_over_noise"].as_f64().unwrap_or(f64::NAN),
            r["verdict"]["kind"].as_str().unwrap_or(""),
            p.join("+"),
            ts == ps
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
    s: &crate::report::gapbench::Scores,
    rows: &[serde_json::Value],
    wall: f64,
) -> String {
    let mut t = format!(
        "# caudal gap-bench\n\n{} cases in {:.0} s: exact-set accuracy {}/{} = {:.2}; false alarms {}/{} effect-free cases\n\n| effect | cases with it | detected |\n|---|---|---|\n",
        s.cases,
        wall,
        s.exact,
        s.cases,
        s.exact as f64 / s.cases.max(1) as f64,
        s.false_alarms,
        s.effect_free
    );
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
    let pairs: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| {
            Some((
                r["true_effect_shrinkage"].as_f64()?,
                r["predicted_shrinkage"].as_f64()?,
            ))
        })
        .collect();
    if !pairs.is_empty() {
        let mae = pairs.iter().map(|(a, b)| (a - b).abs()).sum::<f64>() / pairs.len() as f64;
        t.push_str(&format!(
            "\nPredicted against true-effect shrinkage (mean of u, v, r; single-effect cases with a verdict): mean |difference| {mae:.3} over {} cases\n",
            pairs.len()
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
    Ok(crate::report::plot::scatter_png(
        "gap-bench: exact-set accuracy against the effect's size",
        "log10 (effect's path difference / position noise)",
        "found",
        &groups,
        true,
    )?)
}

//! `caudal diagnose`: the sim-to-real gap of a collection, measured.

use super::*;
use crate::engine::BackendChoice;
use crate::ident::diagnose::{Diagnosis, Request, diagnose as run_diagnose, gap};
use crate::ident::replay::Recording;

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
    /// Where the fits' replays run: auto, gpu or cpu.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Output-error iterations of the parametric fit.
    #[arg(long, default_value_t = 40)]
    max_iter: usize,
    /// Output-error iterations of each candidate's refit.
    #[arg(long, default_value_t = 15)]
    candidate_iter: usize,
    /// Output directory (diagnosis.json, calibrated.toml, report.html, gap_map.png, overlay.png).
    #[arg(long)]
    out: PathBuf,
}

/// The recordings of a collection split into training and held-out runs (held out: `test`,
/// or the last run), with the raw noise of each held-out run's x, y and ψ.
#[allow(clippy::type_complexity, reason = "a private tuple of the split")]
pub fn load_split(
    collection: &Path,
    train: &[String],
    test: &[String],
) -> Result<(Vec<Recording>, Vec<Recording>, Vec<[f64; 3]>)> {
    let mut recs = Vec::new();
    let mut noise = Vec::new();
    for dir in crate::io::run::collection(collection)? {
        let run = crate::io::run::Run::load(&dir)?;
        let mut rec = Recording::standard(&run)?;
        rec.name = dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or(run.meta.name.clone());
        let col = |c: &str| run.kinematics.column(c).map(|v| v.to_vec()).unwrap_or_default();
        let dt = rec.period_s;
        noise.push([
            gap::raw_noise(&col("x_m"), dt),
            gap::raw_noise(&col("y_m"), dt),
            gap::raw_noise(&col("psi_rad"), dt),
        ]);
        recs.push(rec);
    }
    for n in train.iter().chain(test) {
        if !recs.iter().any(|r| &r.name == n) {
            bail!("run `{n}` is not in {}", collection.display());
        }
    }
    if recs.len() < 2 && test.is_empty() {
        bail!(
            "{}: a diagnosis needs at least two runs (one held out); give --test to choose",
            collection.display()
        );
    }
    let held_names: Vec<String> = if test.is_empty() {
        vec![recs[recs.len() - 1].name.clone()]
    } else {
        test.to_vec()
    };
    let mut tr = Vec::new();
    let mut ho = Vec::new();
    let mut hn = Vec::new();
    for (r, n) in recs.into_iter().zip(noise) {
        if held_names.contains(&r.name) {
            ho.push(r);
            hn.push(n);
        } else if train.is_empty() || train.contains(&r.name) {
            tr.push(r);
        }
    }
    Ok((tr, ho, hn))
}

/// A diagnosis of `collection` from `design`, with progress on stderr.
pub fn diagnosis_of(
    collection: &Path,
    design: &Design,
    train: &[String],
    test: &[String],
    backend: &crate::engine::Backend,
    iters: (usize, usize),
    quiet: bool,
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
        base_iter: iters.0,
        candidate_iter: iters.1,
        backend,
        progress: &progress,
    })?;
    Ok((d, tr, ho))
}

/// `caudal diagnose`.
pub fn diagnose(args: DiagnoseArgs, out: &mut dyn Write) -> Result<()> {
    crate::io::run::collection(&args.collection)?;
    check_dir(&args.out)?;
    let design = load_design(&args.design)?;
    let (backend, line) =
        crate::engine::Backend::select_for(args.backend, &design.swimmer().transmission)?;
    eprintln!("fits: {line}");
    let t0 = std::time::Instant::now();
    let (d, tr, ho) = diagnosis_of(
        &args.collection,
        &design,
        &args.train,
        &args.test,
        &backend,
        (args.max_iter, args.candidate_iter),
        false,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    let names = |r: &[Recording]| r.iter().map(|r| r.name.clone()).collect::<Vec<_>>();
    let (trn, hon) = (names(&tr), names(&ho));
    let files = outputs(&d, &ho, (&trn, &hon), wall, &args.collection.display().to_string())?;
    let refs: BTreeMap<&str, Vec<u8>> = files.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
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
        &format!("Gap map of {what}: share of each channel's held-out residual energy (and x noise floor)"),
    )?;
    let overlay = heldout.first().and_then(|h| rd::overlay_png(d, h));
    let mut files = BTreeMap::new();
    files.insert(
        "diagnosis.json".to_string(),
        (serde_json::to_string_pretty(&rd::json(d, runs, wall_s))? + "\n").into_bytes(),
    );
    let mut cal = d.calibrated.clone();
    cal.name = format!("{}-calibrated", d.base.design.name.trim_end_matches("-calibrated"));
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
        rd::html(d, &gap_png, overlay.as_deref(), &format!("caudal diagnose: {what}")).into_bytes(),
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
    writeln!(out, "verdict: {} {:?} (confidence {:.2})", v.kind, v.effects, v.confidence)?;
    writeln!(out, "  {}", v.words)?;
    for w in rd::in_words(&rd::cells(&d.base.energies, &d.noise_floor)) {
        writeln!(out, "  gap: {w}")?;
    }
    writeln!(out, "  model                      held-out cost   shrinkage u      v      r")?;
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
